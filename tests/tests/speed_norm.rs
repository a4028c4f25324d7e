//! The omnidirectional base's speed-norm limit (`base.max_speed`): a hard inequality
//! `sqrt(vx^2 + vy^2) <= V` of every stage, on top of the per-axis box.
//!
//! - In a closed loop driving diagonally (`mpc_sim::detour`, the reference far faster than the
//!   base), the speed norm of every command stays within `V` while it rides on the limit for
//!   most of the run; the same spec without `max_speed` (`specs/omni_detour.yaml`, the per-axis
//!   box alone) commands close to `sqrt(2)` times the box's limit.
//! - HSR-B (`generated/specs/hsrb.yaml`, `max_speed: 0.3` inside `max_vx: 0.3`, `max_vy: 0.2`)
//!   reaching diagonally: the norm is active on the plan's stages and held there, with neither
//!   axis at its own bound. The cross-check of that instance against the generic solver (which
//!   keeps the limit as a smooth inequality row of its SQP) is in `solver_wholebody.rs`.
//! - Solving with the limit allocates nothing.

use mpc_generated::Hsrb;
use mpc_runtime::alloc_count::{allocations, CountingAllocator};
use mpc_runtime::solver::{Params, Settings, Solver, Status, WarmStart};
use mpc_runtime::Ocp;
use mpc_sim::detour::{self, DetourConfig, Route};
use mpc_sim::world::Aabb;
use mpc_tests::variants::omni_detour::OmniDetour;
use mpc_tests::variants::omni_speed_norm::{self, OmniSpeedNorm};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// The largest relative excess of a command's speed norm over the limit that the test accepts.
/// The solver keeps the row as `c(w) - tn = 0` with the slack `tn > 0` (as IPOPT keeps a
/// nonlinear inequality), so `c = (V^2 - |v|^2) / (2 V)`, about `V - |v|`, is met to the
/// primal tolerance (1e-6 here): `|v|` may pass `V` by about that much. Measured: at most
/// 3.5e-10 m/s past it (the hostile starts), 0.599999999421 m/s in the closed loop.
const NORM_SLACK: f64 = 2e-6;

/// A diagonal drive from (0, 0) to (6, 6), 8.5 m in 6 s of minimum-jerk reference (a peak of
/// about 2.7 m/s, far beyond both limits), an obstacle out of the way, the heading held at 0 (so
/// that the base moves along its body's diagonal).
fn diagonal() -> DetourConfig {
    DetourConfig {
        start: [0.0, 0.0],
        goal: [6.0, 6.0],
        route: Route::Straight,
        heading_aware: false,
        obstacle: Aabb::floor(-4.0, -3.8, 5.0, 5.2),
        motion_time: 6.0,
        duration: 20.0,
        ..DetourConfig::default()
    }
}

fn speed(u: &[f64]) -> f64 {
    u[0].hypot(u[1])
}

#[test]
fn a_closed_loop_holds_the_speed_norm_where_the_box_alone_does_not() {
    let v = omni_speed_norm::SPEED_NORM.expect("the spec has max_speed").max;
    assert_eq!(v, 0.6);
    let limited = detour::run::<OmniSpeedNorm>(&diagonal()).expect("runs");
    let boxed = detour::run::<OmniDetour>(&diagonal()).expect("runs");
    let norms: Vec<f64> = limited.steps.iter().map(|s| speed(&s.u)).collect();
    let max = norms.iter().copied().fold(0.0, f64::max);
    let on_limit = norms.iter().filter(|&&s| s >= 0.99 * v).count();
    let box_max = boxed.steps.iter().map(|s| speed(&s.u)).fold(0.0, f64::max);
    let newton = limited.steps.iter().map(|s| s.iterations).max().unwrap_or(0);
    println!(
        "speed norm: max {max:.12} m/s (limit {v}), {on_limit} of {} steps within 1% of it; box only: max {box_max:.3} m/s; statuses {:?}, at most {newton} Newton steps; final distance {:.4} m",
        norms.len(),
        limited.statuses(),
        limited.final_goal_distance()
    );
    assert!(max <= v * (1.0 + NORM_SLACK), "the norm reached {max} > {v}");
    // 8.5 m at 0.6 m/s is 14 s of the 20 s run: most of it rides on the limit (measured 140 of
    // 200 steps; the bound leaves a margin of about a quarter).
    assert!(on_limit >= 100, "only {on_limit} steps near the limit: the test does not exercise it");
    // The per-axis box (1.0 m/s each) lets a diagonal reach sqrt(2) m/s: measured 1.41.
    assert!(box_max >= 1.3, "the box-only run peaked at {box_max} m/s");
    assert!(limited.steps.iter().all(|s| s.status == Status::Converged), "{:?}", limited.statuses());
    assert!(limited.final_goal_distance() < 0.02, "{} m from the goal", limited.final_goal_distance());
}

/// HSR-B with its hand going for a point ahead and to the left, 1.5 m away: the base must drive
/// diagonally for the whole horizon.
fn hsrb_diagonal_reach() -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let (n, nx, d) = (Hsrb::N, Hsrb::NX, Hsrb::OBS_DIM);
    let x0 = vec![0.0, 0.0, 0.0, 0.1, -0.5, 0.0, -1.0, 0.0];
    let xref: Vec<f64> = x0.iter().copied().cycle().take((n + 1) * nx).collect();
    let goal = [1.3, 0.8, 0.7];
    let targets: Vec<f64> = (0..=n).flat_map(|_| [goal[0], goal[1], goal[2], 1.0, 0.0, 0.0, 0.0]).collect();
    let far: Vec<f64> =
        (0..Hsrb::NOBS).flat_map(|j| (0..=n).flat_map(move |_| [100.0 + j as f64, 100.0, 0.0])).collect();
    assert_eq!(far.len(), Hsrb::NOBS * (n + 1) * d);
    (x0, xref, far, targets)
}

#[test]
fn hsrb_plans_on_its_speed_norm_not_on_its_axes() {
    let sn = Hsrb::SPEED_NORM.expect("hsrb.yaml has max_speed");
    let (x0, xref, obstacles, targets) = hsrb_diagonal_reach();
    let mut settings = Settings::for_problem::<Hsrb>();
    settings.tolerance = 1e-9;
    settings.max_iterations = 300;
    settings.time_limit = 1e6;
    let mut solver = Solver::<Hsrb>::new(settings).expect("settings");
    let params = Params { x0: &x0, xref: &xref, obstacles: &obstacles, targets: &targets };
    let r = solver.solve(&params, WarmStart::Cold);
    assert_eq!(r.status, Status::Converged, "{r:?}");
    let (nu, ix, iy) = (Hsrb::NU, sn.vx - Hsrb::NX, sn.vy - Hsrb::NX);
    let u = &solver.solution().u;
    let stages: Vec<(f64, f64, f64)> =
        u.chunks_exact(nu).map(|c| (c[ix], c[iy], c[ix].hypot(c[iy]))).collect();
    let max = stages.iter().map(|s| s.2).fold(0.0, f64::max);
    // Stages on the limit, within the solver's tolerance (the limit's slack is at most
    // about mu / z there).
    let active: Vec<&(f64, f64, f64)> = stages.iter().filter(|s| s.2 >= sn.max - 1e-6).collect();
    println!(
        "hsrb: {} of {} stages on |v| = {} (max {max:.12}), e.g. (vx, vy) = {:?}; {} iterations",
        active.len(),
        stages.len(),
        sn.max,
        active.first(),
        r.iterations
    );
    assert!(max <= sn.max * (1.0 + NORM_SLACK), "the norm reached {max}");
    assert!(active.len() >= Hsrb::N / 2, "only {} stages on the limit", active.len());
    // On the limit, neither axis is at its own bound: the norm, not the box, holds the base.
    let (max_vx, max_vy) = (Hsrb::W_UPPER[sn.vx], Hsrb::W_UPPER[sn.vy]);
    for &&(a, b, _) in &active {
        assert!(a.abs() < max_vx - 1e-3 && b.abs() < max_vy - 1e-3, "(vx, vy) = ({a}, {b}) is on the box");
        assert!(b.abs() > 0.05, "vy = {b}: not a diagonal motion");
    }
}

#[test]
fn solving_with_the_speed_norm_allocates_nothing() {
    let (n, nx) = (OmniSpeedNorm::N, OmniSpeedNorm::NX);
    let mut solver =
        Solver::<OmniSpeedNorm>::new(Settings::for_problem::<OmniSpeedNorm>()).expect("settings");
    let mut x0 = vec![0.0; nx];
    let mut xref = vec![0.0; (n + 1) * nx];
    let obstacles: Vec<f64> =
        (0..OmniSpeedNorm::NOBS * (n + 1)).flat_map(|j| [50.0 + j as f64, 50.0]).collect();
    let mut counted = 0;
    for step in 0..30 {
        // The reference runs diagonally at 1 m/s: beyond the norm limit from the start.
        for k in 0..=n {
            let t = (step + k) as f64 * OmniSpeedNorm::DT;
            xref[k * nx] = t;
            xref[k * nx + 1] = t;
        }
        let params = Params { x0: &x0, xref: &xref, obstacles: &obstacles, targets: &[] };
        let warm = if step == 0 { WarmStart::Cold } else { WarmStart::Previous };
        let before = allocations();
        let r = solver.solve(&params, warm);
        solver.shift();
        counted += allocations() - before;
        assert_eq!(r.status, Status::Converged, "step {step}: {r:?}");
        let u = solver.u0();
        x0[0] += OmniSpeedNorm::DT * u[0];
        x0[1] += OmniSpeedNorm::DT * u[1];
    }
    assert_eq!(counted, 0, "solve + shift allocated {counted} times");
}

/// Hostile starts on the norm-limited base: a guess with every speed at 1e6 m/s (far outside the
/// disk and the box), an `x0` 1e4 m from the reference, a heading many turns away. Every solve
/// ends converged (the guess is pulled into the disk first) and holds the limit.
#[test]
fn hostile_starts_are_pulled_into_the_disk() {
    use mpc_runtime::solver::Guess;
    let (n, nx, nu) = (OmniSpeedNorm::N, OmniSpeedNorm::NX, OmniSpeedNorm::NU);
    let v = omni_speed_norm::SPEED_NORM.expect("max_speed").max;
    let obstacles: Vec<f64> =
        (0..OmniSpeedNorm::NOBS * (n + 1)).flat_map(|j| [50.0 + j as f64, 50.0]).collect();
    let xref = vec![0.0; (n + 1) * nx];
    let mut solver =
        Solver::<OmniSpeedNorm>::new(Settings::for_problem::<OmniSpeedNorm>()).expect("settings");
    for (case, (x0, vguess)) in
        [([3.0, -2.0, 40.0, 0.1], 1e6), ([1e4, 1e4, 0.0, 0.2], 0.0), ([-5.0, 0.0, -1e3, 0.0], -1e6)]
            .iter()
            .enumerate()
    {
        let gx: Vec<f64> = x0.iter().copied().cycle().take((n + 1) * nx).collect();
        let gu: Vec<f64> = (0..n * nu).map(|i| if i % nu < 2 { *vguess } else { 0.0 }).collect();
        let guess = Guess { x: &gx, u: &gu, slack: &[], sigma: &[], lam: &[] };
        let params = Params { x0, xref: &xref, obstacles: &obstacles, targets: &[] };
        let r = solver.solve(&params, WarmStart::Guess(guess));
        let max = solver.solution().u.chunks_exact(nu).map(speed).fold(0.0, f64::max);
        println!("case {case}: {:?} after {} iterations, max |v| {max:.12}", r.status, r.iterations);
        assert!(matches!(r.status, Status::Converged | Status::Acceptable), "case {case}: {r:?}");
        assert!(max <= v * (1.0 + NORM_SLACK), "case {case}: |v| = {max}");
    }
}
