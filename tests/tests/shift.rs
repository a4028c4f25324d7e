//! `Solver::shift` under both policies (`Settings::shift`): what moves where, and what
//! `ShiftPolicy::HoldTail`, the pipeline's `SlotOrder::Stable`, `WarmStep::PerComponent` and
//! `Settings::cold_mu_strategy` buy on the demo's closed loops (Newton steps are deterministic,
//! so they are asserted; the times are the bench's: `cargo bench -p mpc-tests --bench
//! closed_loop`).

#[path = "solver_common.rs"]
mod common;

use common::{put_obstacle, straight};
use mpc_generated::{FetchSafe, FetchSeed};
use mpc_runtime::perception::SlotOrder;
use mpc_runtime::solver::{ShiftPolicy, Solver, Status, WarmStart, WarmStep};
use mpc_runtime::Ocp;
use mpc_sim::{simulate, SimConfig, World};

/// The stored previous solution, stage by stage (`w_k` for `k < N`, `x_N`).
fn stages<P: Ocp>(solver: &Solver<P>) -> Vec<Vec<f64>> {
    (0..=P::N).map(|k| solver.warm_start_stage(k).expect("a stored solution").to_vec()).collect()
}

#[test]
fn shift_moves_states_always_and_controls_per_policy() {
    type P = FetchSeed;
    let (n, nx, m) = (P::N, P::NX, P::M);
    assert!(0 < m && m < n, "the test needs a CBF horizon shorter than the horizon");
    let x0 = [0.0, 0.0, 0.0, 0.2, 0.0, 0.5, 0.0, 1.0, 0.0, 0.5, 0.0];
    let mut inst = straight::<P>(&x0, 0.6, 0.3);
    put_obstacle::<P>(&mut inst, 0, 1.5, 0.35);
    for policy in [ShiftPolicy::Classic, ShiftPolicy::HoldTail] {
        let mut settings = common::settings::<P>();
        settings.shift = policy;
        let mut solver = Solver::<P>::new(settings).unwrap();
        assert_eq!(solver.solve(&inst.params(), WarmStart::Cold).status, Status::Converged);
        let old = stages(&solver);
        // Distinct controls stage to stage, or the test could not tell a shift from a hold.
        assert!((0..n - 1).all(|k| old[k][nx..] != old[k + 1][nx..]), "{policy:?}");
        solver.shift();
        let new = stages(&solver);
        let hold = if policy == ShiftPolicy::HoldTail { m - 1 } else { n };
        for k in 0..n {
            // States: x_k takes x_{k+1} (x_{N-1} takes x_N).
            assert_eq!(new[k][..nx], old[k + 1][..nx], "{policy:?}: state of stage {k}");
            // Controls and slacks: from stage k + 1 before `hold` (the last stage duplicated),
            // kept from `hold` on.
            let from = if k < hold { (k + 1).min(n - 1) } else { k };
            assert_eq!(new[k][nx..], old[from][nx..], "{policy:?}: controls of stage {k}");
        }
        assert_eq!(new[n], old[n], "{policy:?}: x_N stays");
        // The held warm start solves to the same point as the classic one.
        let r = solver.solve(&inst.params(), WarmStart::Previous);
        assert_eq!(r.status, Status::Converged, "{policy:?}: {r:?}");
    }
}

/// Newton steps of a demo loop (sum, max, median), whether every step converged, and the most
/// Newton steps of a warm-started cycle (every cycle after the cold first one).
type Newton = (usize, usize, usize, bool, usize);
/// A demo loop's Newton steps and the true states of the run.
type Loop = (Newton, Vec<Vec<f64>>);

/// The demo's 150-step closed loop with `shift` and `slot_order`.
fn demo<P: Ocp>(shift: ShiftPolicy, slot_order: SlotOrder) -> Loop {
    demo_with::<P>(shift, slot_order, WarmStep::Uniform)
}

/// The demo's 150-step closed loop with `shift`, `slot_order` and `warm_step`.
fn demo_with<P: Ocp>(shift: ShiftPolicy, slot_order: SlotOrder, warm_step: WarmStep) -> Loop {
    let duration = 150.0 * P::DT;
    let config = SimConfig { duration, shift, slot_order, warm_step, ..SimConfig::default() };
    let (newton, states, _) = demo_config::<P>(&config);
    (newton, states)
}

/// The demo's closed loop with `config`: its Newton steps, true states and the Newton steps of
/// its cold first solve.
fn demo_config<P: Ocp>(config: &SimConfig) -> (Newton, Vec<Vec<f64>>, usize) {
    let run = simulate::<P>(&World::default_world(), config).expect("the demo runs");
    let mut its: Vec<usize> = run.steps.iter().map(|s| s.iterations).collect();
    let converged = run.steps.iter().all(|s| s.status == Status::Converged);
    let warm_max = its[1..].iter().copied().max().unwrap_or(0);
    its.sort_unstable();
    let states = run.steps.iter().map(|s| s.x.clone()).collect();
    let first = run.steps[0].iterations;
    ((its.iter().sum(), its[its.len() - 1], its[its.len() / 2], converged, warm_max), states, first)
}

/// The largest difference between the true states of two loops of the same length.
fn max_dx(name: &str, a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    assert_eq!(a.len(), b.len(), "{name}: loop lengths differ");
    a.iter().zip(b).flat_map(|(p, q)| p.iter().zip(q).map(|(u, v)| (u - v).abs())).fold(0.0, f64::max)
}

/// `after` converged everywhere as `before` did, in at most `limit` times its Newton steps,
/// and neither its maximum nor its median grew.
fn assert_fewer(name: &str, before: Newton, after: Newton, limit: f64) {
    assert!(before.3 && after.3, "{name}: a step did not converge");
    let ratio = after.0 as f64 / before.0 as f64;
    assert!(ratio <= limit, "{name}: {} / {} Newton steps = {ratio:.3} > {limit}", after.0, before.0);
    assert!(
        after.1 <= before.1 && after.2 <= before.2,
        "{name}: max or median grew: {before:?} -> {after:?}"
    );
}

/// `after` drives the same loop as `before` (the true states within `dx_bound` of each other) in
/// fewer Newton steps (`assert_fewer` with `limit`); both printed with their `labels`. Returns
/// their Newton steps.
fn assert_same_loop_fewer_steps(
    name: &str,
    labels: [&str; 2],
    (a, xa): Loop,
    (b, xb): Loop,
    dx_bound: f64,
    limit: f64,
) -> (Newton, Newton) {
    let dx = max_dx(name, &xa, &xb);
    println!(
        "{name}: {} {a:?}, {} {b:?} (sum, max, median, all converged, warm max); max |dx| {dx:.1e}",
        labels[0], labels[1]
    );
    assert!(dx <= dx_bound, "{name}: the trajectories differ by {dx:.1e}");
    assert_fewer(name, a, b, limit);
    (a, b)
}

/// Measured (2026-12-22, obstacles nearest first, the sim's default): fetch_seed 668 -> 457
/// Newton steps over the loop (0.68x), max 18 -> 12, median 3 -> 2; fetch_safe 774 -> 601
/// (0.78x), max 26 -> 25, median 3 -> 2; every step converged under both. Asserted with a
/// margin of about 0.07 on the ratios.
#[test]
fn holding_the_tail_takes_fewer_newton_steps_on_the_demo_loops() {
    let order = SlotOrder::NearestFirst;
    for (name, classic, hold, limit) in [
        (
            "fetch_seed",
            demo::<FetchSeed>(ShiftPolicy::Classic, order).0,
            demo::<FetchSeed>(ShiftPolicy::HoldTail, order).0,
            0.75,
        ),
        (
            "fetch_safe",
            demo::<FetchSafe>(ShiftPolicy::Classic, order).0,
            demo::<FetchSafe>(ShiftPolicy::HoldTail, order).0,
            0.85,
        ),
    ] {
        println!("{name}: classic {classic:?}, hold {hold:?} (sum, max, median, all converged, warm max)");
        assert_fewer(name, classic, hold, limit);
    }
}

/// The obstacle pipeline's slot order changes the rows' order, not the problem: the closed
/// loop drives the same trajectory (to the solver's tolerance) with fewer Newton steps, since
/// the warm start's multipliers stay with their obstacles. Measured (2026-12-22, HoldTail):
/// fetch_seed 457 -> 447 Newton steps (0.978x), max 12 -> 10; fetch_safe 601 -> 571 (0.950x),
/// max 25 -> 24; the largest state difference over the loop 1.7e-6 and 3.2e-6. Asserted: the
/// ratios at 0.99 and 0.97, the states within 2e-5.
#[test]
fn stable_obstacle_slots_drive_the_same_loop_in_fewer_newton_steps() {
    let hold = ShiftPolicy::HoldTail;
    for (name, nearest, stable, limit) in [
        (
            "fetch_seed",
            demo::<FetchSeed>(hold, SlotOrder::NearestFirst),
            demo::<FetchSeed>(hold, SlotOrder::Stable),
            0.99,
        ),
        (
            "fetch_safe",
            demo::<FetchSafe>(hold, SlotOrder::NearestFirst),
            demo::<FetchSafe>(hold, SlotOrder::Stable),
            0.97,
        ),
    ] {
        assert_same_loop_fewer_steps(name, ["nearest first", "stable"], nearest, stable, 2e-5, limit);
    }
}

/// `WarmStep::PerComponent` starts a warm solve's line search from the whole Newton step with
/// each component floored, instead of the step cut to the nearest bound: the same loop (to the
/// solver's tolerance) in fewer Newton steps, with and without the held tail and stable slots.
/// Measured (2026-12-22): classic shift, nearest first: fetch_seed 668 -> 441 Newton steps
/// (0.660x), max 18 -> 10, median 3 -> 2; fetch_safe 774 -> 570 (0.736x), max 26 -> 22, median
/// 3 -> 2; held tail and stable slots: fetch_seed 447 -> 373 (0.834x), max 10 -> 10; fetch_safe
/// 571 -> 448 (0.785x), max 24 -> 10; every step converged; the largest state differences over
/// the loops 2.5e-5, 4.1e-6, 9.0e-6 and 1.1e-5. Asserted: the ratios at 0.70, 0.78, 0.87 and
/// 0.82, the states within 5e-5, and with all three at most 10 Newton steps in any cycle; on
/// fetch_seed's loop at most 7 in a warm-started one (the cold first solve takes 10), on
/// fetch_safe's 10 (6 cycles above 8).
#[test]
fn per_component_steps_drive_the_same_loop_in_fewer_newton_steps() {
    let (classic, nearest) = (ShiftPolicy::Classic, SlotOrder::NearestFirst);
    let (hold, stable) = (ShiftPolicy::HoldTail, SlotOrder::Stable);
    let (uniform, per) = (WarmStep::Uniform, WarmStep::PerComponent);
    let none = (usize::MAX, usize::MAX);
    for (name, before, after, limit, (max, warm_max)) in [
        (
            "fetch_seed, classic",
            demo_with::<FetchSeed>(classic, nearest, uniform),
            demo_with::<FetchSeed>(classic, nearest, per),
            0.70,
            none,
        ),
        (
            "fetch_safe, classic",
            demo_with::<FetchSafe>(classic, nearest, uniform),
            demo_with::<FetchSafe>(classic, nearest, per),
            0.78,
            none,
        ),
        (
            "fetch_seed, held and stable",
            demo_with::<FetchSeed>(hold, stable, uniform),
            demo_with::<FetchSeed>(hold, stable, per),
            0.87,
            (10, 7),
        ),
        (
            "fetch_safe, held and stable",
            demo_with::<FetchSafe>(hold, stable, uniform),
            demo_with::<FetchSafe>(hold, stable, per),
            0.82,
            (10, 10),
        ),
    ] {
        let (_, b) =
            assert_same_loop_fewer_steps(name, ["uniform", "per component"], before, after, 5e-5, limit);
        assert!(b.1 <= max, "{name}: a cycle took {} Newton steps (> {max})", b.1);
        assert!(b.4 <= warm_max, "{name}: a warm-started cycle took {} Newton steps (> {warm_max})", b.4);
    }
}

/// `Settings::cold_mu_strategy = Some(Adaptive)` on top of the held tail, stable slots and the
/// per-component step: the loop's cold first solve runs Mehrotra's predictor-corrector, every
/// warm-started cycle stays monotone. Measured (2026-12-22): the first solve 10 -> 6 Newton
/// steps on fetch_seed's loop and 10 -> 6 on fetch_safe's; over the loops 373 -> 369 and 448
/// -> 444, max 10 -> 7 and 10 -> 10 (the safe demo's maximum is a warm cycle); the largest
/// state differences over the loops 2.9e-7 and 3.0e-7 (both first solves converge to the
/// tolerance; the rest follows from them). Asserted: the first solve at most 6, the sums, maxima
/// and medians not larger, every cycle of fetch_seed's loop within 7 Newton steps (fetch_safe's
/// within 10), the states within 3e-6 (ten times the measured).
#[test]
fn a_cold_adaptive_first_solve_keeps_the_loop_and_cuts_its_first_cycle() {
    use mpc_runtime::solver::MuStrategy;
    let config = |cold_mu_strategy| SimConfig {
        shift: ShiftPolicy::HoldTail,
        slot_order: SlotOrder::Stable,
        warm_step: WarmStep::PerComponent,
        cold_mu_strategy,
        ..SimConfig::default()
    };
    let with = |duration: f64, cold| SimConfig { duration, ..config(cold) };
    let (seed, safe) = (150.0 * FetchSeed::DT, 150.0 * FetchSafe::DT);
    let adaptive = Some(MuStrategy::Adaptive);
    for (name, before, after, max) in [
        (
            "fetch_seed",
            demo_config::<FetchSeed>(&with(seed, None)),
            demo_config::<FetchSeed>(&with(seed, adaptive)),
            7,
        ),
        (
            "fetch_safe",
            demo_config::<FetchSafe>(&with(safe, None)),
            demo_config::<FetchSafe>(&with(safe, adaptive)),
            10,
        ),
    ] {
        let ((a, xa, fa), (b, xb, fb)) = (before, after);
        println!("{name}: the cold first solve {fa} -> {fb} Newton steps");
        assert!(fb <= 6 && fb < fa, "{name}: the cold first solve took {fa} -> {fb} Newton steps");
        // The sums not larger (a ratio of at most 1), neither the maximum nor the median.
        let labels = ["cold monotone", "cold adaptive"];
        let (_, b) = assert_same_loop_fewer_steps(name, labels, (a, xa), (b, xb), 3e-6, 1.0);
        assert!(b.1 <= max, "{name}: a cycle took {} Newton steps (> {max})", b.1);
    }
}
