//! Closed loop with warm start and shift: the robot applies `U[0]` through the generated dynamics
//! (zero slack) and the solver is warm started from its shifted previous solution.

#[path = "solver_common.rs"]
mod common;

use common::{check_first_order, put_obstacle, straight, Instance};
use mpc_generated::FetchSeed;
use mpc_runtime::solver::{Preset, Settings, ShiftPolicy, Solver, Status, WarmStart};
use mpc_runtime::Ocp;

/// Applies `u` at `x` with zero dynamics slack.
pub fn simulate<P: Ocp>(x: &mut [f64], u: &[f64], p: &[f64], w: &mut [f64], phi: &mut [f64], g: &mut [f64]) {
    w.fill(0.0);
    w[..P::NX].copy_from_slice(x);
    w[P::NX..P::NX + P::NU].copy_from_slice(u);
    P::stage_values(w, p, phi, g);
    x.copy_from_slice(phi);
}

/// Moves the reference window to start at the robot's time `step`.
fn advance(inst: &mut Instance, x: &[f64], step: usize) {
    let nx = FetchSeed::NX;
    inst.x0.copy_from_slice(x);
    for k in 0..=FetchSeed::N {
        inst.xref[k * nx] = 0.6 * FetchSeed::DT * (step + k) as f64;
    }
}

/// 30 warm-started cycles past two obstacles, each solution checked against a cold solve of the
/// same instance, under both presets. Measured, the most Newton steps of a warm cycle: 14 with
/// the seed's choices, 39 with the defaults (cycle 21, with a restoration, where the held tail
/// starts the stages past the CBF horizon from their own earlier plan; the defaults' sum, 121,
/// is below the seed's 132). Bounds: 25 and 45.
#[test]
fn warm_started_closed_loop_converges_in_few_iterations() {
    closed_loop(Preset::Seed, 25);
    closed_loop(Preset::Default, 45);
}

fn closed_loop(preset: Preset, max_warm: usize) {
    let x0 = [0.0, 0.0, 0.0, 0.2, 0.0, 0.5, 0.0, 1.0, 0.0, 0.5, 0.0];
    let mut inst = straight::<FetchSeed>(&x0, 0.6, 0.3);
    put_obstacle::<FetchSeed>(&mut inst, 0, 1.5, 0.35);
    put_obstacle::<FetchSeed>(&mut inst, 1, 2.5, -0.4);
    let mut solver = Solver::<FetchSeed>::new(common::settings::<FetchSeed>().with_preset(preset)).unwrap();
    let cold = solver.solve(&inst.params(), WarmStart::Cold);
    assert_eq!(cold.status, Status::Converged);
    let mut x = x0.to_vec();
    let (mut w, mut phi, mut g) =
        (vec![0.0; FetchSeed::NW], vec![0.0; FetchSeed::NX], vec![0.0; FetchSeed::NG]);
    let p = common::stage_params::<FetchSeed>(&inst, 0);
    let mut warm_iters = Vec::new();
    let mut times = Vec::new();
    for step in 1..=30 {
        let u0 = solver.u0().to_vec();
        simulate::<FetchSeed>(&mut x, &u0, &p, &mut w, &mut phi, &mut g);
        advance(&mut inst, &x, step);
        solver.shift();
        let before = solver.clone();
        let r = solver.solve(&inst.params(), WarmStart::Previous);
        assert_eq!(r.status, Status::Converged, "step {step}: {r:?}");
        assert!(check_first_order::<FetchSeed>(&inst, solver.solution()) <= 1e-5, "step {step}");
        warm_iters.push(r.iterations);
        times.push(r.solve_time);
        // The same instance solved from cold gives the same solution. At the spec's tolerance
        // (1e-6, ending at mu = 1e-7) both carry the barrier's bias, up to sqrt(mu / r) ~ 1e-3 on
        // a control at a weakly active bound and about n mu ~ 1e-4 relative in the objective, and
        // two such solutions differ by that much; so the tight comparison solves the warm start
        // (the solver as it stood before this cycle's solve) and a cold start at tolerance 1e-10.
        if step % 10 == 0 {
            let mut tight = common::settings::<FetchSeed>();
            tight.tolerance = 1e-10;
            tight.acceptable_tolerance = 1e-8;
            let mut warm_tight = before.clone();
            warm_tight.set_settings(tight).unwrap();
            let rw = warm_tight.solve(&inst.params(), WarmStart::Previous);
            let mut fresh = Solver::<FetchSeed>::new(tight).unwrap();
            let rc = fresh.solve(&inst.params(), WarmStart::Cold);
            assert_eq!((rw.status, rc.status), (Status::Converged, Status::Converged));
            let du = |a: &Solver<FetchSeed>, b: &Solver<FetchSeed>| {
                a.solution().u.iter().zip(&b.solution().u).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
            };
            let d = du(&fresh, &warm_tight);
            assert!(d < 1e-5, "step {step}: warm and cold solutions (tol 1e-10) differ by {d:e}");
            let rel = (rw.objective - rc.objective).abs() / rc.objective.abs().max(1.0);
            assert!(rel < 1e-8, "step {step}: objectives (tol 1e-10) differ by {rel:e} relative");
            // At the spec's tolerance, within the barrier's bias.
            let mut fresh_loose = Solver::<FetchSeed>::new(common::settings::<FetchSeed>()).unwrap();
            let rl = fresh_loose.solve(&inst.params(), WarmStart::Cold);
            assert_eq!(rl.status, Status::Converged);
            let d = du(&fresh_loose, &solver);
            assert!(d < 1e-3, "step {step}: warm and cold solutions (tol 1e-6) differ by {d:e}");
            let rel = (r.objective - rl.objective).abs() / rl.objective.abs().max(1.0);
            assert!(rel < 1e-3, "step {step}: objectives (tol 1e-6) differ by {rel:e} relative");
            eprintln!("step {step}: warm {} iterations, cold {}", r.iterations, rc.iterations);
        }
    }
    times.sort_by(f64::total_cmp);
    eprintln!(
        "warm solve time (informational): median {:.3} ms, max {:.3} ms",
        times[times.len() / 2] * 1e3,
        times[times.len() - 1] * 1e3
    );
    let mean = warm_iters.iter().sum::<usize>() as f64 / warm_iters.len() as f64;
    eprintln!(
        "{preset:?}: cold {} iterations; warm iterations {warm_iters:?}, mean {mean:.1}",
        cold.iterations
    );
    assert!(mean < cold.iterations as f64, "warm starts should need fewer iterations than a cold start");
    assert!(*warm_iters.iter().max().unwrap() <= max_warm, "{preset:?}: {warm_iters:?}");
}

#[test]
fn shift_moves_every_stage_forward() {
    let (n, nx) = (FetchSeed::N, FetchSeed::NX);
    let x0 = [0.0, 0.0, 0.0, 0.2, 0.0, 0.5, 0.0, 1.0, 0.0, 0.5, 0.0];
    let inst = straight::<FetchSeed>(&x0, 0.6, 0.3);
    // The classic shift (the seed's; the held tail is `tests/tests/shift.rs`'s).
    let settings = Settings { shift: ShiftPolicy::Classic, ..common::settings::<FetchSeed>() };
    let mut solver = Solver::<FetchSeed>::new(settings).unwrap();
    assert!(!solver.has_warm_start() && solver.warm_start_stage(0).is_none());
    let r = solver.solve(&inst.params(), WarmStart::Cold);
    assert_eq!(r.status, Status::Converged);
    let before: Vec<Vec<f64>> = (0..=n).map(|k| solver.warm_start_stage(k).unwrap().to_vec()).collect();
    assert_eq!(&before[0][..nx], &x0[..], "the stored solution starts at x0");
    solver.shift();
    for k in 0..n - 1 {
        assert_eq!(solver.warm_start_stage(k).unwrap(), &before[k + 1][..], "stage {k}");
    }
    let last = solver.warm_start_stage(n - 1).unwrap();
    assert_eq!(&last[..nx], &before[n][..], "x_(N-1) takes x_N");
    assert_eq!(&last[nx..], &before[n - 1][nx..], "the last controls are duplicated");
    assert_eq!(solver.warm_start_stage(n).unwrap(), &before[n][..]);
    // The shifted start solves the next cycle; resetting it falls back to a cold start.
    let mut next = inst.clone();
    next.x0.copy_from_slice(&before[1][..nx]);
    let rw = solver.solve(&next.params(), WarmStart::Previous);
    assert_eq!(rw.status, Status::Converged);
    solver.reset_warm_start();
    assert!(solver.warm_start_stage(0).is_none());
    let rc = solver.solve(&next.params(), WarmStart::Previous);
    assert_eq!(rc.status, Status::Converged);
}
