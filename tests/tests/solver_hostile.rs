//! Issue 10, acceptance 3: hostile but feasible inputs end `Converged` or `Acceptable` within
//! the iteration limit, never `LocallyInfeasible`; a problem whose hard bounds contradict ends
//! `LocallyInfeasible`, in a bounded number of Newton steps.
//!
//! The seed's problem (`fetch_seed`) has no state bounds, so it is always feasible: X held at x0
//! with u = 0 is a feasible point, and the CBF rows have free slacks. 1,500 instances, each with
//! one kind of damage: x0 up to 1e5 m from the reference, headings up to 1e6 rad, references that
//! jump by up to 100 at random stages, obstacle points on the robot, a joint 1e3 rad off, random
//! references and obstacles everywhere, and far + turned + surrounded at once. Each is solved
//! with the spec's settings (100 Newton steps; the time limit raised so that a loaded machine
//! cannot turn a solve into `TimeLimit`) from one of: a cold start, a garbage primal guess
//! (states of 1e3, controls of 1e2), or the previous solution of the nominal instance (a running
//! controller when the hostile input arrives). What carries these solves is the restoration phase
//! (forward simulation of the inputs), the objective's gradient-based scaling, and the
//! multipliers estimated at a restoration's point; see `Settings::restoration_mu`.
//!
//! Measured (2026-12-15): 1,500 of 1,500 converged; Newton steps median 25, p90 46, max 83. The
//! solver before the restoration phase (c35ed9d), on the same 1,500: 613 converged, 553 at the
//! iteration limit, 334 `LocallyInfeasible`.

#[path = "solver_common.rs"]
mod common;

use common::{put_obstacle, stage_params, stage_w, straight, Instance};
use mpc_generated::FetchSeed;
use mpc_runtime::solver::{Guess, Solver, Status, WarmStart};
use mpc_runtime::Ocp;
use mpc_tests::rng::Rng;
use mpc_tests::variants::contradicting_bounds::ContradictingBounds;

type P = FetchSeed;

/// The kinds of damage, in the order [`hostile`] numbers them.
const KINDS: [&str; 7] = [
    "x0 far away",
    "heading turns",
    "references jump",
    "obstacles on the robot",
    "joint far off",
    "random references and obstacles",
    "far, turned and surrounded",
];

fn pick(rng: &mut Rng, len: usize) -> usize {
    (rng.next_u64() % len.max(1) as u64) as usize
}

/// The nominal instance: the robot at rest, the reference along +x at 0.5 m/s, one obstacle
/// beside the path.
fn nominal() -> Instance {
    let x0 = [0.0, 0.0, 0.0, 0.2, 0.0, 0.5, 0.0, 1.0, 0.0, 0.5, 0.0];
    let mut inst = straight::<P>(&x0, 0.5, 0.3);
    put_obstacle::<P>(&mut inst, 0, 1.2, 0.4);
    inst
}

/// The nominal instance with damage of kind `kind` (see [`KINDS`]).
fn hostile(rng: &mut Rng, kind: usize) -> Instance {
    let mut inst = nominal();
    let (n, nx) = (P::N, P::NX);
    match kind {
        0 => {
            let d = 10f64.powf(rng.uniform(0.0, 5.0));
            let a = rng.uniform(-std::f64::consts::PI, std::f64::consts::PI);
            inst.x0[0] += d * a.cos();
            inst.x0[1] += d * a.sin();
        }
        1 => {
            inst.x0[2] = rng.uniform(-1e6, 1e6);
            if pick(rng, 2) == 0 {
                for k in 0..=n {
                    inst.xref[k * nx + 2] = rng.uniform(-1e6, 1e6);
                }
            }
        }
        2 => {
            for k in 0..=n {
                if pick(rng, 3) == 0 {
                    for i in 0..nx {
                        inst.xref[k * nx + i] += rng.uniform(-100.0, 100.0);
                    }
                }
            }
        }
        3 => {
            let (bx, by) = (inst.x0[0], inst.x0[1]);
            for j in 0..=pick(rng, P::NOBS) {
                let (ox, oy) = (bx + rng.uniform(-0.3, 0.3), by + rng.uniform(-0.3, 0.3));
                put_obstacle::<P>(&mut inst, j.min(P::NOBS - 1), ox, oy);
            }
        }
        4 => {
            let i = 3 + pick(rng, nx - 3);
            inst.x0[i] += rng.uniform(-1e3, 1e3);
        }
        5 => {
            for v in inst.xref.iter_mut() {
                *v = rng.uniform(-100.0, 100.0);
            }
            for v in inst.obstacles.iter_mut() {
                *v = rng.uniform(-3.0, 3.0);
            }
        }
        _ => {
            inst.x0[0] += 10f64.powf(rng.uniform(0.0, 5.0));
            inst.x0[2] = rng.uniform(-1e6, 1e6);
            let (bx, by) = (inst.x0[0], inst.x0[1]);
            for j in 0..P::NOBS {
                let (ox, oy) = (bx + rng.uniform(-1.0, 1.0), by + rng.uniform(-1.0, 1.0));
                put_obstacle::<P>(&mut inst, j, ox, oy);
            }
        }
    }
    inst
}

/// The largest dynamics residual `|phi(w_k) - x_{k+1}|` of `solver`'s solution, recomputed with
/// the kernels, relative to `1 + |x_{k+1}|`; and the largest violation of an input's bounds.
fn independent_check<Q: Ocp>(inst: &Instance, solver: &Solver<Q>) -> (f64, f64) {
    let sol = solver.solution();
    let (mut phi, mut g) = (vec![0.0; Q::NX], vec![0.0; Q::NG]);
    let (mut dynamics, mut bounds) = (0.0f64, 0.0f64);
    for k in 0..Q::N {
        let w = stage_w::<Q>(sol, k);
        Q::stage_values(&w, &stage_params::<Q>(inst, k), &mut phi, &mut g);
        for (i, p) in phi.iter().enumerate() {
            let x = sol.x[(k + 1) * Q::NX + i];
            dynamics = dynamics.max((p - x).abs() / (1.0 + x.abs()));
        }
        for (i, &v) in w.iter().enumerate().skip(Q::NX) {
            bounds = bounds.max(Q::W_LOWER[i] - v).max(v - Q::W_UPPER[i]);
        }
    }
    (dynamics, bounds)
}

#[test]
fn hostile_but_feasible_instances_converge() {
    let settings = common::settings::<P>();
    assert_eq!(settings.max_iterations, 100, "the spec's iteration limit");
    let mut solver = Solver::<P>::new(settings).unwrap();
    let base = nominal();
    let garbage_x: Vec<f64> = (0..(P::N + 1) * P::NX).map(|i| (i as f64).sin() * 1e3).collect();
    let garbage_u: Vec<f64> = (0..P::N * P::NU).map(|i| (i as f64).cos() * 1e2).collect();
    let mut rng = Rng::new(11);
    let (mut iterations, mut restored) = (Vec::new(), 0usize);
    let mut per_kind = [[0usize; 2]; KINDS.len()];
    let mut worst = (0.0f64, 0.0f64);
    for call in 0..1500 {
        let kind = pick(&mut rng, KINDS.len());
        let inst = hostile(&mut rng, kind);
        let start = pick(&mut rng, 3);
        if start == 1 {
            let r = solver.solve(&base.params(), WarmStart::Cold);
            assert_eq!(r.status, Status::Converged, "call {call}: the nominal instance");
        }
        let warm = match start {
            0 => WarmStart::Cold,
            1 => WarmStart::Previous,
            _ => WarmStart::Guess(Guess { x: &garbage_x, u: &garbage_u, slack: &[], sigma: &[], lam: &[] }),
        };
        let r = solver.solve(&inst.params(), warm);
        assert!(
            matches!(r.status, Status::Converged | Status::Acceptable),
            "call {call} ({}, start {start}): {r:?}",
            KINDS[kind]
        );
        let (dynamics, bounds) = independent_check(&inst, &solver);
        let tol =
            if r.status == Status::Converged { settings.tolerance } else { settings.acceptable_tolerance };
        assert!(
            dynamics <= tol && bounds <= 0.0,
            "call {call} ({}): dynamics {dynamics:e}, bounds {bounds:e}",
            KINDS[kind]
        );
        worst = (worst.0.max(dynamics), worst.1.max(bounds));
        iterations.push(r.iterations);
        restored += usize::from(r.restorations > 0);
        per_kind[kind][0] += 1;
        per_kind[kind][1] = per_kind[kind][1].max(r.iterations);
    }
    iterations.sort_unstable();
    let at = |q: f64| iterations[((iterations.len() - 1) as f64 * q) as usize];
    println!(
        "1,500 hostile fetch_seed instances: all converged or acceptable; Newton steps median {}, p90 {}, max {}; \
         {restored} went through the restoration phase; worst dynamics residual {:.1e} (relative), bound violation {:.1e}",
        at(0.5),
        at(0.9),
        at(1.0),
        worst.0,
        worst.1
    );
    for (name, [count, max]) in KINDS.iter().zip(per_kind) {
        println!("  {name:34} {count:4} instances, at most {max} Newton steps");
    }
    // The restoration phase is what this test exercises: far starts and garbage guesses need it.
    assert!(restored >= 100, "only {restored} solves went through the restoration phase");
}

#[test]
fn contradicting_bounds_are_locally_infeasible() {
    type Q = ContradictingBounds;
    // Every step moves each state up by at least 0.5 (the slack's lower bound) minus one step
    // at its velocity limit; the torso (0.1 m/s) cannot stay below 0.38615.
    assert!(Q::W_LOWER[Q::NX + Q::NU] >= 0.5, "the dynamics slacks' lower bound");
    let settings = common::settings::<Q>();
    let mut solver = Solver::<Q>::new(settings).unwrap();
    let mut rng = Rng::new(3);
    let mut steps = Vec::new();
    for case in 0..20 {
        let mut x0 = vec![0.0; Q::NX];
        x0[0] = rng.uniform(-5.0, 5.0);
        x0[1] = rng.uniform(-5.0, 5.0);
        x0[2] = rng.uniform(-3.0, 3.0);
        x0[3] = rng.uniform(0.01, 0.38);
        x0[4] = rng.uniform(-1.5, 1.5);
        x0[5] = rng.uniform(-3.0, 3.0);
        let mut inst = straight::<Q>(&x0, 0.5, 0.1);
        if case % 2 == 1 {
            put_obstacle::<Q>(&mut inst, 0, x0[0] + 0.3, x0[1]);
        }
        let warm = if case % 4 == 3 { WarmStart::Previous } else { WarmStart::Cold };
        let r = solver.solve(&inst.params(), warm);
        assert_eq!(r.status, Status::LocallyInfeasible, "case {case}: {r:?}");
        assert!(r.kkt.primal > 0.1, "case {case}: the returned point's violation {:e}", r.kkt.primal);
        steps.push(r.iterations);
    }
    steps.sort_unstable();
    println!(
        "contradicting bounds: locally infeasible in every case; Newton steps median {}, max {}",
        steps[steps.len() / 2],
        steps[steps.len() - 1]
    );
    // Bounded: well below the iteration limit (100). Measured: median 20, at most 33 (three
    // restorations that cannot reduce the violation); the bound leaves 1.5x.
    assert!(steps[steps.len() - 1] <= 50, "steps {steps:?}");
}
