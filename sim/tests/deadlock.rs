//! The CBF deadlock of `docs/porting.md`, measured on the safe demo's differential base
//! (`mpc_generated::FetchSafe`: d_safe 0.45 m, gamma 0.3, 10 CBF stages, alpha2 1e5): a post
//! 0.2 m square, its centre 0.1 m left of a straight 6 m reference, exact perception (the 10
//! nearest points of its outline, every step).
//!
//! - With the straight reference the base stops short of the post and stays there, every solve
//!   converging: the CBF keeps h from shrinking faster than (1 - gamma) per step, the tracking
//!   cost pulls straight through the post, and a differential base cannot step sideways.
//! - With a via point beside the post (the reference heading along the path) it gets past and
//!   reaches the goal.
//!
//! The omnidirectional base is in `tests/tests/deadlock.rs` (its problem is compiled there). The
//! figures the guide states are printed here; the bounds below carry the stated margins.

use mpc_generated::FetchSafe;
use mpc_runtime::solver::{ShiftPolicy, Status, WarmStep};
use mpc_sim::detour::{run, trace, DetourConfig, DetourRun, Route};

const DT: f64 = mpc_generated::fetch_safe::DT;
const D_SAFE: f64 = 0.45;

/// The first time (s) from which the base stays within 1 cm of where the run ends.
fn settled_at(r: &DetourRun) -> f64 {
    let end = &r.steps.last().unwrap().x;
    let moved = |s: &mpc_sim::detour::DetourStep| (s.x[0] - end[0]).hypot(s.x[1] - end[1]) > 0.01;
    r.steps.iter().rposition(moved).map_or(0.0, |i| r.steps[i + 1].t)
}

fn newton_steps(r: &DetourRun, from: f64) -> (usize, usize) {
    let mut it: Vec<usize> = r.steps.iter().filter(|s| s.t >= from).map(|s| s.iterations).collect();
    it.sort_unstable();
    (it[it.len() / 2], *it.last().unwrap())
}

fn report(name: &str, r: &DetourRun) {
    println!("== {name} ({})\n{}", r.problem, trace(r, DT));
    let end = &r.steps.last().unwrap().x;
    let (median, max) = newton_steps(r, settled_at(r));
    println!(
        "{name}: final base ({:.3}, {:.3}), {:.3} m from the goal, passed {}, settled from t = {:.1} s, \
         moved {:.2e} m over the last 10 s, min clearance {:.3} m, statuses {:?}, Newton steps once settled median {median} max {max}",
        end[0],
        end[1],
        r.final_goal_distance(),
        r.passed(),
        settled_at(r),
        r.motion_over_last(10.0, DT),
        r.min_clearance(),
        r.statuses()
    );
}

#[test]
fn a_straight_reference_through_an_obstacle_stalls_the_differential_base() {
    let config = DetourConfig::default();
    let r = run::<FetchSafe>(&config).unwrap();
    report("straight", &r);
    // Every solve converged: the stall is the problem's answer, not a solver failure.
    assert!(r.steps.iter().all(|s| s.status == Status::Converged), "{:?}", r.statuses());
    // Measured: the base ends at x = 2.454 m, 3.546 m short of the goal (bound: 3.0 m, a margin
    // of 0.5 m), never past the post ...
    assert!(!r.passed());
    assert!(r.final_goal_distance() > 3.0, "{}", r.final_goal_distance());
    // ... and stays: settled from t = 5.4 s (bound 8 s), moving 3.3e-6 m over the last 10 s
    // (bound 1 mm), while the reference reached the goal at t = 10 s.
    assert!(settled_at(&r) < 8.0, "settled at {}", settled_at(&r));
    assert!(r.motion_over_last(10.0, DT) < 1e-3, "{}", r.motion_over_last(10.0, DT));
    // It stops at the CBF's distance: clearance 0.446 m, d_safe 0.45 (bound: 2 cm either way).
    let last = r.steps.last().unwrap();
    assert!((last.clearance - D_SAFE).abs() < 0.02, "clearance {}", last.clearance);
    // Sideways it has not moved: 1 mm (bound 1 cm), heading 0.
    assert!(last.x[1].abs() < 0.01 && last.x[2].abs() < 0.01, "{:?}", &last.x[..3]);
}

#[test]
fn a_via_point_beside_the_obstacle_gets_the_differential_base_past() {
    let config = DetourConfig { route: Route::Via([3.0, -0.9]), ..DetourConfig::default() };
    let r = run::<FetchSafe>(&config).unwrap();
    report("via point", &r);
    assert!(r.steps.iter().all(|s| s.status == Status::Converged), "{:?}", r.statuses());
    // Measured: past the post, 3 mm from the goal at the end (bound 2 cm), smallest clearance
    // 0.756 m (bound: d_safe), settled from t = 9.5 s (bound 12 s).
    assert!(r.passed());
    assert!(r.final_goal_distance() < 0.02, "{}", r.final_goal_distance());
    assert!(r.min_clearance() > D_SAFE, "{}", r.min_clearance());
    assert!(settled_at(&r) < 12.0, "settled at {}", settled_at(&r));
}

/// The via point with the reference heading held at 0: the position goes round, the heading
/// does not. The base gets past but is left beside the goal, creeping: a differential base needs
/// a heading error for every sideways correction.
#[test]
fn a_via_point_needs_a_heading_along_the_path() {
    let config =
        DetourConfig { route: Route::Via([3.0, -0.9]), heading_aware: false, ..DetourConfig::default() };
    let r = run::<FetchSafe>(&config).unwrap();
    report("via point, heading 0", &r);
    assert!(r.steps.iter().all(|s| s.status == Status::Converged), "{:?}", r.statuses());
    // Measured: past, smallest clearance 0.663 m, but 0.111 m from the goal at 20 s (bound:
    // more than 5 cm) and still moving, 2.9 cm over the last 10 s (bound: more than 1 cm).
    assert!(r.passed() && r.min_clearance() > D_SAFE, "{}", r.min_clearance());
    assert!(r.final_goal_distance() > 0.05, "{}", r.final_goal_distance());
    assert!(r.motion_over_last(10.0, DT) > 0.01, "{}", r.motion_over_last(10.0, DT));
}

/// The seed's warm-start choices (`Preset::Seed`): the classic shift and the uniform step.
fn seed_choices() -> DetourConfig {
    DetourConfig { shift: ShiftPolicy::Classic, warm_step: WarmStep::Uniform, ..DetourConfig::default() }
}

/// The straight reference with `WarmStep::PerComponent` under the classic shift: another local
/// solution. The whole floored step lets the warm start cross into the soft CBFs' penalty, and
/// the base squeezes past the post inside d_safe instead of stopping in front of it (why the
/// per-component step is the default only with the held tail, below).
#[test]
fn per_component_warm_steps_squeeze_the_differential_base_past_the_post() {
    let config = DetourConfig { warm_step: WarmStep::PerComponent, ..seed_choices() };
    let r = run::<FetchSafe>(&config).unwrap();
    report("straight, per-component warm steps", &r);
    assert!(r.steps.iter().all(|s| s.status == Status::Converged), "{:?}", r.statuses());
    // Measured: past, 0.058 m from the goal at the end (bound 0.1 m), at a smallest clearance
    // of 0.365 m, 8.5 cm inside d_safe (bound: more than 5 cm inside).
    assert!(r.passed());
    assert!(r.final_goal_distance() < 0.1, "{}", r.final_goal_distance());
    assert!(r.min_clearance() < D_SAFE - 0.05, "{}", r.min_clearance());
}

/// The stall costs Newton steps with the classic shift: at every cycle it moves the plan of
/// stage M (planned without CBFs, through the post) into the CBF horizon, whose last stage's
/// rows it then violates by about 0.1 (alpha2 = 1e5), and the solve spends its steps getting
/// that stage back out. The held tail keeps each stage's own plan there: the same stall, in 2
/// or 3 Newton steps per cycle; with the per-component warm step too (the defaults), the same:
/// the defaults are no worse than the seed's choices on the deadlock.
#[test]
fn the_held_tail_keeps_the_stall_and_its_newton_steps_low() {
    let classic = run::<FetchSafe>(&seed_choices()).unwrap();
    let held = run::<FetchSafe>(&DetourConfig { shift: ShiftPolicy::HoldTail, ..seed_choices() }).unwrap();
    let both = run::<FetchSafe>(&DetourConfig::default()).unwrap();
    assert_eq!((both.config.shift, both.config.warm_step), (ShiftPolicy::HoldTail, WarmStep::PerComponent));
    let from = settled_at(&classic);
    let (c, h, b) = (newton_steps(&classic, from), newton_steps(&held, from), newton_steps(&both, from));
    println!(
        "Newton steps once settled (median, max): classic {c:?}, held {h:?}, held + per component {b:?}"
    );
    // Measured: the same stall, 4.4e-6 and 3.1e-6 m from the classic shift's (bound 1 mm), at
    // the same clearance 0.446 m; once settled the classic shift takes a median of 30 Newton
    // steps per cycle (max 33), the held tail 2 (max 3), with the per-component step too 2 (max
    // 3). Bounds: a median of at least 20 against a max of at most 3.
    for (name, r) in [("held", &held), ("held + per component", &both)] {
        assert!(r.steps.iter().all(|s| s.status == Status::Converged), "{name}: {:?}", r.statuses());
        let (a, z) = (&classic.steps.last().unwrap().x, &r.steps.last().unwrap().x);
        let d = (a[0] - z[0]).hypot(a[1] - z[1]);
        println!(
            "{name}: ends {d:.1e} m from the classic shift's stall, min clearance {:.3} m",
            r.min_clearance()
        );
        assert!(!r.passed() && d < 1e-3, "{name}: ends at {:?}", &z[..3]);
    }
    assert!(c.0 >= 20, "classic: {c:?}");
    assert!(h.1 <= 3 && b.1 <= 3, "held {h:?}, held + per component {b:?}");
}
