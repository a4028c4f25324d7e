//! Every generated Jacobian and Hessian block against central finite differences of the generated
//! function values, at 1,000 seeded random points per spec.
//!
//! Jacobians are checked against differences of `stage_values` / `terminal_value`; the Lagrangian
//! Hessian against differences of the Lagrangian gradient assembled from the (already checked)
//! generated Jacobians. Tolerance: `|analytic - fd| <= 1e-6 * max(1, |analytic|, |fd|)`.
//! Structural zeros are checked too: an entry outside the emitted pattern must have a zero
//! difference quotient.

use mpc_generated::{FetchSeed, Hsrb, Panda, Stretch, Tiago, TiagoWb};
use mpc_runtime::Ocp;
use mpc_tests::footprint::FootprintCircles;
use mpc_tests::rng::Rng;

const POINTS: usize = 1000;
const REL: f64 = 1e-6;

/// A random stage point: states near a workspace, bounded controls, slacks in their box,
/// obstacles around the robot, random multipliers.
struct Point {
    w: Vec<f64>,
    p: Vec<f64>,
    lam_phi: Vec<f64>,
    lam_g: Vec<f64>,
}

fn point<P: Ocp>(rng: &mut Rng) -> Point {
    let mut w = vec![0.0; P::NW];
    for (i, wi) in w.iter_mut().enumerate() {
        let (lo, hi) = (P::W_LOWER[i], P::W_UPPER[i]);
        *wi = if lo.is_finite() && hi.is_finite() { rng.uniform(lo, hi) } else { rng.uniform(-3.0, 3.0) };
    }
    let mut p = vec![0.0; P::NP];
    // The run-time problem data, each within a factor of 2 of the spec's value (gamma within
    // (0, 1]): the derivatives hold for any of them.
    for (i, (&d, kind)) in P::TUNING_DEFAULTS.iter().zip(P::TUNING_KINDS).enumerate() {
        let v = d * rng.uniform(0.5, 2.0);
        p[P::P_TUNE + i] = if *kind == mpc_runtime::TuningKind::Decay { v.min(1.0) } else { v };
    }
    for i in 0..P::NX {
        p[P::P_XREF + i] = w[i] + rng.uniform(-1.0, 1.0);
    }
    let d = P::OBS_DIM;
    for j in 0..P::NOBS {
        for (off, spread) in [(P::P_OBS, 1.5), (P::P_OBS_NEXT, 1.5)] {
            p[off + d * j] = w[0] + rng.uniform(-spread, spread);
            p[off + d * j + 1] = w[1] + rng.uniform(-spread, spread);
            if d == 3 {
                p[off + d * j + 2] = rng.uniform(0.0, 1.5);
            }
        }
    }
    if P::NT == 7 {
        // A target near the robot, with a random unit quaternion.
        for c in 0..3 {
            p[P::P_TARGET + c] = rng.uniform(-1.5, 1.5);
        }
        let q: Vec<f64> = (0..4).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        for c in 0..4 {
            p[P::P_TARGET + 3 + c] = q[c] / n;
        }
    }
    let lam_phi = (0..P::NX).map(|_| rng.uniform(-50.0, 50.0)).collect();
    let lam_g = (0..P::NG.max(P::NG_TAIL)).map(|_| rng.uniform(-50.0, 50.0)).collect();
    Point { w, p, lam_phi, lam_g }
}

fn step(x: f64) -> f64 {
    1e-4 * x.abs().max(1.0)
}

fn close(analytic: f64, fd: f64, what: &str) {
    let scale = analytic.abs().max(fd.abs()).max(1.0);
    assert!(
        (analytic - fd).abs() <= REL * scale,
        "{what}: analytic {analytic:e} vs central difference {fd:e} (rel error {:e})",
        (analytic - fd).abs() / scale
    );
}

/// Soft rows of a stage: the CBF stages' (`tail: false`) or the clearance rows past them.
fn rows<P: Ocp>(tail: bool) -> usize {
    if tail {
        P::NG_TAIL
    } else {
        P::NG
    }
}

/// Values of the stage at `w`: cost, phi, g (of the CBF stages, or `tail`: of the stages past them).
fn values<P: Ocp>(w: &[f64], p: &[f64], tail: bool) -> (f64, Vec<f64>, Vec<f64>) {
    let mut phi = vec![0.0; P::NX];
    let mut g = vec![0.0; rows::<P>(tail)];
    let c = if tail {
        P::stage_values_tail(w, p, &mut phi, &mut g)
    } else {
        P::stage_values(w, p, &mut phi, &mut g)
    };
    (c, phi, g)
}

struct Jacobians {
    grad: Vec<f64>,
    phi_jac: Vec<f64>,
    g_jac: Vec<f64>,
}

fn jacobians<P: Ocp>(w: &[f64], p: &[f64], tail: bool) -> Jacobians {
    let mut j = Jacobians {
        grad: vec![0.0; P::NW],
        phi_jac: vec![0.0; P::NX * P::NW],
        g_jac: vec![0.0; rows::<P>(tail) * P::NW],
    };
    if tail {
        P::stage_jacobians_tail(w, p, &mut j.grad, &mut j.phi_jac, &mut j.g_jac);
    } else {
        P::stage_jacobians(w, p, &mut j.grad, &mut j.phi_jac, &mut j.g_jac);
    }
    j
}

/// Gradient of `l + lam_phi' phi + lam_g' g` from the generated Jacobians.
fn lagrangian_gradient<P: Ocp>(w: &[f64], pt: &Point, tail: bool) -> Vec<f64> {
    let j = jacobians::<P>(w, &pt.p, tail);
    (0..P::NW)
        .map(|c| {
            let mut s = j.grad[c];
            for r in 0..P::NX {
                s += pt.lam_phi[r] * j.phi_jac[r * P::NW + c];
            }
            for r in 0..rows::<P>(tail) {
                s += pt.lam_g[r] * j.g_jac[r * P::NW + c];
            }
            s
        })
        .collect()
}

/// The stage kernels of the CBF stages and of the stages past them against finite differences.
fn check_stage<P: Ocp>(seed: u64) {
    check_family::<P>(seed, false);
    check_family::<P>(seed + 1000, true);
}

fn check_family<P: Ocp>(seed: u64, tail: bool) {
    let mut rng = Rng::new(seed);
    let in_pattern =
        |nz: &[(u16, u16)], r: usize, c: usize| nz.iter().any(|&(a, b)| (a as usize, b as usize) == (r, c));
    let (ng, g_nz, hess_nz) =
        if tail { (P::NG_TAIL, P::G_TAIL_JAC_NZ, P::HESS_TAIL_NZ) } else { (P::NG, P::G_JAC_NZ, P::HESS_NZ) };
    for k in 0..POINTS {
        let pt = point::<P>(&mut rng);
        let jac = jacobians::<P>(&pt.w, &pt.p, tail);
        let mut hess = vec![0.0; P::NW * P::NW];
        if tail {
            P::stage_hessian_tail(&pt.w, &pt.p, &pt.lam_phi, &pt.lam_g[..ng], &mut hess);
        } else {
            P::stage_hessian(&pt.w, &pt.p, &pt.lam_phi, &pt.lam_g[..ng], &mut hess);
        }
        for c in 0..P::NW {
            let h = step(pt.w[c]);
            let mut wp = pt.w.clone();
            let mut wm = pt.w.clone();
            wp[c] += h;
            wm[c] -= h;
            let (cp, phip, gp) = values::<P>(&wp, &pt.p, tail);
            let (cm, phim, gm) = values::<P>(&wm, &pt.p, tail);
            let d = wp[c] - wm[c];
            close(jac.grad[c], (cp - cm) / d, &format!("{} point {k}: d cost / d w[{c}]", P::NAME));
            for r in 0..P::NX {
                let fd = (phip[r] - phim[r]) / d;
                close(
                    jac.phi_jac[r * P::NW + c],
                    fd,
                    &format!("{} point {k}: d phi[{r}] / d w[{c}]", P::NAME),
                );
                if !in_pattern(P::PHI_JAC_NZ, r, c) {
                    assert_eq!(jac.phi_jac[r * P::NW + c], 0.0);
                    assert!(
                        fd.abs() < 1e-9,
                        "{}: d phi[{r}]/d w[{c}] is outside the pattern but {fd:e}",
                        P::NAME
                    );
                }
            }
            for r in 0..ng {
                let fd = (gp[r] - gm[r]) / d;
                close(jac.g_jac[r * P::NW + c], fd, &format!("{} point {k}: d g[{r}] / d w[{c}]", P::NAME));
                if !in_pattern(g_nz, r, c) {
                    assert!(
                        fd.abs() < 1e-9,
                        "{}: d g[{r}]/d w[{c}] is outside the pattern but {fd:e}",
                        P::NAME
                    );
                }
            }
            // Hessian column c from differences of the Lagrangian gradient.
            let gp = lagrangian_gradient::<P>(&wp, &pt, tail);
            let gm = lagrangian_gradient::<P>(&wm, &pt, tail);
            for r in 0..P::NW {
                let fd = (gp[r] - gm[r]) / d;
                close(hess[r * P::NW + c], fd, &format!("{} point {k}: Hessian [{r}][{c}]", P::NAME));
                assert_eq!(hess[r * P::NW + c], hess[c * P::NW + r], "{}: Hessian not symmetric", P::NAME);
                let (a, b) = if r >= c { (r, c) } else { (c, r) };
                if !in_pattern(hess_nz, a, b) {
                    assert!(
                        fd.abs() < 1e-7,
                        "{}: Hessian [{r}][{c}] outside the pattern but {fd:e}",
                        P::NAME
                    );
                }
            }
        }
    }
}

fn check_terminal<P: Ocp>(seed: u64) {
    let mut rng = Rng::new(seed);
    for k in 0..POINTS {
        let pt = point::<P>(&mut rng);
        let x = &pt.w[..P::NX];
        let mut grad = vec![0.0; P::NX];
        let mut hess = vec![0.0; P::NX * P::NX];
        P::terminal_gradient(x, &pt.p, &mut grad);
        P::terminal_hessian(x, &pt.p, &mut hess);
        for c in 0..P::NX {
            let h = step(x[c]);
            let mut xp = x.to_vec();
            let mut xm = x.to_vec();
            xp[c] += h;
            xm[c] -= h;
            let d = xp[c] - xm[c];
            let fd = (P::terminal_value(&xp, &pt.p) - P::terminal_value(&xm, &pt.p)) / d;
            close(grad[c], fd, &format!("{} point {k}: terminal gradient [{c}]", P::NAME));
            let mut gp = vec![0.0; P::NX];
            let mut gm = vec![0.0; P::NX];
            P::terminal_gradient(&xp, &pt.p, &mut gp);
            P::terminal_gradient(&xm, &pt.p, &mut gm);
            for r in 0..P::NX {
                close(
                    hess[r * P::NX + c],
                    (gp[r] - gm[r]) / d,
                    &format!("{} point {k}: terminal Hessian [{r}][{c}]", P::NAME),
                );
            }
        }
    }
}

#[test]
fn fetch_seed_stage_derivatives_match_finite_differences() {
    check_stage::<FetchSeed>(1);
}

#[test]
fn tiago_stage_derivatives_match_finite_differences() {
    check_stage::<Tiago>(2);
}

#[test]
fn fetch_seed_terminal_derivatives_match_finite_differences() {
    check_terminal::<FetchSeed>(3);
}

#[test]
fn tiago_terminal_derivatives_match_finite_differences() {
    check_terminal::<Tiago>(4);
}

#[test]
fn tiago_wb_stage_derivatives_match_finite_differences() {
    check_stage::<TiagoWb>(5);
}

#[test]
fn tiago_wb_terminal_derivatives_match_finite_differences() {
    check_terminal::<TiagoWb>(6);
}

#[test]
fn panda_stage_derivatives_match_finite_differences() {
    check_stage::<Panda>(7);
}

#[test]
fn panda_terminal_derivatives_match_finite_differences() {
    check_terminal::<Panda>(8);
}

/// Stretch: three arm segments follow `joint_arm_l3` through `joints.couplings`.
#[test]
fn stretch_stage_derivatives_match_finite_differences() {
    check_stage::<Stretch>(9);
}

#[test]
fn stretch_terminal_derivatives_match_finite_differences() {
    check_terminal::<Stretch>(10);
}

/// HSR-B: the omnidirectional base and its arm.
#[test]
fn hsrb_stage_derivatives_match_finite_differences() {
    check_stage::<Hsrb>(11);
}

#[test]
fn hsrb_terminal_derivatives_match_finite_differences() {
    check_terminal::<Hsrb>(12);
}

/// Footprint circles: each with its own (run-time) radius.
#[test]
fn footprint_circles_stage_derivatives_match_finite_differences() {
    check_stage::<FootprintCircles>(13);
}

#[test]
fn tiago_wb_tail_kernels_share_cost_and_dynamics() {
    check_tail_shares::<TiagoWb>(33);
}

#[test]
fn patterns_are_sorted_unique_and_in_range() {
    fn check<P: Ocp>() {
        let ok = |nz: &[(u16, u16)], rows: usize, cols: usize, lower: bool| {
            assert!(nz.windows(2).all(|w| w[0] < w[1]), "{}: pattern not sorted/unique", P::NAME);
            assert!(nz
                .iter()
                .all(|&(r, c)| (r as usize) < rows && (c as usize) < cols && (!lower || r >= c)));
        };
        ok(P::PHI_JAC_NZ, P::NX, P::NW, false);
        ok(P::G_JAC_NZ, P::NG, P::NW, false);
        ok(P::HESS_NZ, P::NW, P::NW, true);
        ok(P::G_TAIL_JAC_NZ, P::NG_TAIL, P::NW, false);
        ok(P::HESS_TAIL_NZ, P::NW, P::NW, true);
        ok(P::TERMINAL_HESS_NZ, P::NX, P::NX, true);
    }
    check::<FetchSeed>();
    check::<Tiago>();
    check::<TiagoWb>();
    check::<Panda>();
    check::<Stretch>();
    check::<Hsrb>();
}

/// The kernels of the stages past the CBF stages (`k >= M`) share the cost and the dynamics
/// with the CBF stages' kernels: equal values, gradients, dynamics Jacobians, and Hessians at
/// zero soft-row multipliers, to rounding (the same expressions with other soft rows). Every
/// Hessian entry the tail kernel writes is in its pattern.
fn check_tail_shares<P: Ocp>(seed: u64) {
    let mut rng = Rng::new(seed);
    let close = |a: f64, b: f64, what: &str| {
        let scale = a.abs().max(b.abs()).max(1.0);
        assert!((a - b).abs() <= 1e-12 * scale, "{what}: {a:e} vs {b:e}");
    };
    let (nw, nx, ng, nt) = (P::NW, P::NX, P::NG, P::NG_TAIL);
    for _ in 0..POINTS {
        let pt = point::<P>(&mut rng);
        let (mut phi, mut g, mut phi_ns, mut g_ns) =
            (vec![0.0; nx], vec![0.0; ng], vec![f64::NAN; nx], vec![0.0; nt]);
        let c = P::stage_values(&pt.w, &pt.p, &mut phi, &mut g);
        let c_ns = P::stage_values_tail(&pt.w, &pt.p, &mut phi_ns, &mut g_ns);
        close(c_ns, c, "tail stage cost");
        for (a, b) in phi_ns.iter().zip(&phi) {
            close(*a, *b, "tail phi");
        }
        let (mut grad, mut jac, mut gj) = (vec![0.0; nw], vec![0.0; nx * nw], vec![0.0; ng * nw]);
        let (mut grad_ns, mut jac_ns, mut gj_ns) = (vec![0.0; nw], vec![0.0; nx * nw], vec![0.0; nt * nw]);
        P::stage_jacobians(&pt.w, &pt.p, &mut grad, &mut jac, &mut gj);
        P::stage_jacobians_tail(&pt.w, &pt.p, &mut grad_ns, &mut jac_ns, &mut gj_ns);
        for (a, b) in grad_ns.iter().zip(&grad).chain(jac_ns.iter().zip(&jac)) {
            close(*a, *b, "tail first derivatives");
        }
        let (mut h, mut h_ns) = (vec![0.0; nw * nw], vec![0.0; nw * nw]);
        P::stage_hessian(&pt.w, &pt.p, &pt.lam_phi, &vec![0.0; ng], &mut h);
        P::stage_hessian_tail(&pt.w, &pt.p, &pt.lam_phi, &vec![0.0; nt], &mut h_ns);
        for (a, b) in h_ns.iter().zip(&h) {
            close(*a, *b, "tail Hessian at zero soft-row multipliers");
        }
        let mut h_t = vec![0.0; nw * nw];
        P::stage_hessian_tail(&pt.w, &pt.p, &pt.lam_phi, &pt.lam_g[..nt], &mut h_t);
        for (i, &v) in h_t.iter().enumerate() {
            let (r, c) = ((i / nw).max(i % nw) as u16, (i / nw).min(i % nw) as u16);
            assert!(v == 0.0 || P::HESS_TAIL_NZ.contains(&(r, c)), "unlisted tail entry {r},{c}");
        }
    }
}

#[test]
fn fetch_seed_tail_kernels_share_cost_and_dynamics() {
    check_tail_shares::<FetchSeed>(31);
}

#[test]
fn tiago_tail_kernels_share_cost_and_dynamics() {
    check_tail_shares::<Tiago>(32);
}
