//! The generated fetch_seed kernels against an independent, hand-written evaluation of the seed's
//! formulas (shared seed 000_4e9777b1dde0ba94, sections 2.2, 2.3, 3.5), at random points, to 1e-12.
//!
//! Nothing here reads the spec or the generator: the numbers are the seed's, typed in again.

use mpc_generated::fetch_seed::{self, kernels};
use mpc_tests::rng::Rng;

const NX: usize = 11;
const NU: usize = 10;
const N_OBS: usize = 10;
const DT: f64 = 0.1;
const Q: [f64; NX] = [10.0, 10.0, 5.0, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0];
const R: [f64; NU] = [0.1, 0.1, 0.1, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05];
const ALPHA1: f64 = 1e4;
const ALPHA2: f64 = 1e3;
const GAMMA: f64 = 0.3;
const D_SAFE: f64 = 0.45;
const MAX_V: f64 = 1.0;
const MAX_W: f64 = 1.5;
/// Fetch's joint velocity limits: torso, shoulder pan, shoulder lift, upperarm roll, elbow flex,
/// forearm roll, wrist flex, wrist roll.
const MAX_QDOT: [f64; 8] = [0.1, 1.256, 1.454, 1.571, 1.521, 1.571, 2.268, 2.268];

/// The seed's `dx` and `X[:, i+1] == x + dx * dt + slack`.
fn seed_dynamics(x: &[f64], u: &[f64], s: &[f64]) -> [f64; NX] {
    let mut dx = [0.0; NX];
    dx[0] = u[0] * x[2].cos();
    dx[1] = u[0] * x[2].sin();
    dx[2] = u[1];
    dx[3] = u[2];
    dx[4..].copy_from_slice(&u[3..]);
    let mut next = [0.0; NX];
    for i in 0..NX {
        next[i] = x[i] + dx[i] * DT + s[i];
    }
    next
}

/// One stage of J: (x - xref)' Q (x - xref) + u' R u + alpha1 ||s||^2.
fn seed_stage_cost(x: &[f64], xref: &[f64], u: &[f64], s: &[f64]) -> f64 {
    let mut j = 0.0;
    for i in 0..NX {
        j += Q[i] * (x[i] - xref[i]).powi(2);
    }
    for i in 0..NU {
        j += R[i] * u[i].powi(2);
    }
    j + ALPHA1 * s.iter().map(|v| v * v).sum::<f64>()
}

/// `h(x_, y_) = (x_[0] - y_[0])**2 + (x_[1] - y_[1])**2 - safe_distance**2`.
fn h(p: &[f64], o: &[f64]) -> f64 {
    (p[0] - o[0]).powi(2) + (p[1] - o[1]).powi(2) - D_SAFE * D_SAFE
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1.0)
}

#[test]
fn sizes_and_bounds_are_the_seeds() {
    assert_eq!((fetch_seed::N, fetch_seed::NX, fetch_seed::NU, fetch_seed::NS), (20, NX, NU, NX));
    assert_eq!((fetch_seed::NOBS, fetch_seed::NG, fetch_seed::M), (N_OBS, N_OBS, 5));
    assert_eq!(fetch_seed::DT, DT);
    assert_eq!(fetch_seed::G_SOFT_WEIGHT, ALPHA2);
    let (lo, hi) = (fetch_seed::W_LOWER, fetch_seed::W_UPPER);
    for i in 0..NX {
        assert_eq!((lo[i], hi[i]), (f64::NEG_INFINITY, f64::INFINITY), "the seed has no state bounds");
        assert_eq!((lo[NX + NU + i], hi[NX + NU + i]), (0.0, 1.0), "dynamics slack in [0, 1]");
    }
    let umax = [[MAX_V, MAX_W].as_slice(), MAX_QDOT.as_slice()].concat();
    for i in 0..NU {
        assert_eq!((lo[NX + i], hi[NX + i]), (-umax[i], umax[i]));
    }
}

#[test]
fn generated_values_equal_the_seeds_formulas() {
    let mut rng = Rng::new(42);
    let mut worst = 0.0f64;
    for _ in 0..10_000 {
        let mut w = [0.0; fetch_seed::NW];
        for v in &mut w[..NX] {
            *v = rng.uniform(-4.0, 4.0);
        }
        let umax = [[MAX_V, MAX_W].as_slice(), MAX_QDOT.as_slice()].concat();
        for i in 0..NU {
            w[NX + i] = rng.uniform(-umax[i], umax[i]);
        }
        for v in &mut w[NX + NU..] {
            *v = rng.uniform(0.0, 1.0);
        }
        let mut p = [0.0; fetch_seed::NP];
        p[fetch_seed::P_TUNE..].copy_from_slice(&fetch_seed::TUNING_DEFAULTS);
        // |x - xref| < pi everywhere, where wrapped and unwrapped errors agree.
        for i in 0..NX {
            p[i] = w[i] + rng.uniform(-3.0, 3.0);
        }
        let mut obs = [[0.0; 2]; N_OBS];
        let mut obs_next = [[0.0; 2]; N_OBS];
        for j in 0..N_OBS {
            obs[j] = [w[0] + rng.uniform(-2.0, 2.0), w[1] + rng.uniform(-2.0, 2.0)];
            obs_next[j] = [obs[j][0] + rng.uniform(-0.1, 0.1), obs[j][1] + rng.uniform(-0.1, 0.1)];
            p[fetch_seed::P_OBS + 2 * j..][..2].copy_from_slice(&obs[j]);
            p[fetch_seed::P_OBS_NEXT + 2 * j..][..2].copy_from_slice(&obs_next[j]);
        }
        let (x, u, s) = (&w[..NX], &w[NX..NX + NU], &w[NX + NU..]);

        let mut phi = [0.0; NX];
        let mut g = [0.0; N_OBS];
        let cost = kernels::stage_values(&w, &p, &mut phi, &mut g);

        let next = seed_dynamics(x, u, s);
        for i in 0..NX {
            worst = worst.max(rel(phi[i], next[i]));
        }
        worst = worst.max(rel(cost, seed_stage_cost(x, &p[..NX], u, s)));
        for j in 0..N_OBS {
            // h(robot_next, obs_next) - (1 - gamma_k) h(robot_curr, obs_curr) >= -cbf_slack
            let seed_row = h(&next[..2], &obs_next[j]) - (1.0 - GAMMA) * h(&x[..2], &obs[j]);
            worst = worst.max(rel(g[j], seed_row));
        }
        assert_eq!(
            kernels::terminal_value(&w[..NX].try_into().unwrap(), &p),
            0.0,
            "the seed has no terminal cost"
        );
    }
    eprintln!("largest relative difference over 10,000 points: {worst:e}");
    assert!(worst <= 1e-12, "largest relative difference {worst:e}");
}
