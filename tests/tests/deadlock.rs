//! The CBF deadlock of `docs/porting.md`, its omnidirectional half: the safe demo's formulation
//! on an omnidirectional base (`specs/omni_detour.yaml`: fetch_safe's weights, dynamics slacks
//! and CBF, d_safe 0.45 m) driven by the same straight reference at the same post as the
//! differential base of `sim/tests/deadlock.rs` (`mpc_sim::detour`, exact perception). The
//! differential base stalls there; the omnidirectional one moves sideways at no heading cost
//! and gets past, also with the post centred on the path. The figures the guide states are
//! printed here; the bounds below carry the stated margins.

use mpc_runtime::solver::{ShiftPolicy, Status, WarmStep};
use mpc_sim::detour::{run, trace, DetourConfig, DetourRun};
use mpc_sim::world::Aabb;
use mpc_tests::variants::omni_detour::{self, OmniDetour};

const DT: f64 = omni_detour::DT;
const D_SAFE: f64 = 0.45;

/// The first time (s) from which the base stays within 1 cm of where the run ends.
fn settled_at(r: &DetourRun) -> f64 {
    let end = &r.steps.last().unwrap().x;
    let moved = |s: &mpc_sim::detour::DetourStep| (s.x[0] - end[0]).hypot(s.x[1] - end[1]) > 0.01;
    r.steps.iter().rposition(moved).map_or(0.0, |i| r.steps[i + 1].t)
}

/// The largest sideways excursion (m) of the base from the straight path y = 0.
fn largest_sideways(r: &DetourRun) -> f64 {
    r.steps.iter().map(|s| s.x[1]).fold(0.0, |m: f64, y| if y.abs() > m.abs() { y } else { m })
}

fn report(name: &str, r: &DetourRun) {
    println!("== {name} ({})\n{}", r.problem, trace(r, DT));
    let end = &r.steps.last().unwrap().x;
    println!(
        "{name}: final base ({:.4}, {:.4}), {:.4} m from the goal, passed {}, largest sideways {:.3} m, settled from t = {:.1} s, \
         min clearance {:.3} m, statuses {:?}",
        end[0],
        end[1],
        r.final_goal_distance(),
        r.passed(),
        largest_sideways(r),
        settled_at(r),
        r.min_clearance(),
        r.statuses()
    );
}

/// Every solve converged; past the post and at the goal (measured: 0.0000 m to the printed
/// digits; bound 2 cm), never closer than `clearance` (d_safe, or below it where stated), and
/// at rest from t = 9.5 s (bound 12 s, the straight reference ends at 10 s).
fn check(r: &DetourRun, clearance: f64) {
    assert!(r.steps.iter().all(|s| s.status == Status::Converged), "{:?}", r.statuses());
    assert!(r.passed());
    assert!(r.final_goal_distance() < 0.02, "{}", r.final_goal_distance());
    assert!(r.min_clearance() > clearance, "{}", r.min_clearance());
    assert!(settled_at(r) < 12.0, "settled at {}", settled_at(r));
}

/// The seed's warm-start choices (`Preset::Seed`): the classic shift and the uniform step.
fn seed_choices(config: DetourConfig) -> DetourConfig {
    DetourConfig { shift: ShiftPolicy::Classic, warm_step: WarmStep::Uniform, ..config }
}

/// The straight reference past the post left of it. Both presets go round on the post's free
/// side; the defaults (held tail, per-component steps) find another local solution of the soft
/// CBFs on the way, 2.3 cm inside d_safe at its closest (docs/solver.md, "Defaults and
/// presets").
#[test]
fn an_omnidirectional_base_gets_past_on_the_straight_reference() {
    // The reference heading stays 0: an omnidirectional base need not face its path.
    let config = DetourConfig { heading_aware: false, ..DetourConfig::default() };
    let seed = run::<OmniDetour>(&seed_choices(config.clone())).unwrap();
    report("omni, straight, seed's choices", &seed);
    // Measured: never inside d_safe (0.471 m); round the right, -0.511 m at most (bound: more
    // than d_safe - 0.1 m to the right).
    check(&seed, D_SAFE);
    assert!(largest_sideways(&seed) < -(D_SAFE - 0.1), "{}", largest_sideways(&seed));
    let r = run::<OmniDetour>(&config).unwrap();
    report("omni, straight, defaults", &r);
    // Measured: 0.427 m at the closest (bound: d_safe - 3 cm); round the right, -0.640 m.
    check(&r, D_SAFE - 0.03);
    assert!(largest_sideways(&r) < -(D_SAFE - 0.1), "{}", largest_sideways(&r));
}

#[test]
fn an_omnidirectional_base_gets_past_a_post_centred_on_the_path() {
    let config = DetourConfig {
        heading_aware: false,
        obstacle: Aabb::floor(2.9, 3.1, -0.1, 0.1),
        ..DetourConfig::default()
    };
    // Measured, with both presets: never inside d_safe (0.466 m), round the left, 0.612 m at
    // most; no side is preferred by the problem, so only the size is bounded (more than d_safe).
    for (name, config) in [("defaults", config.clone()), ("seed's choices", seed_choices(config))] {
        let r = run::<OmniDetour>(&config).unwrap();
        report(&format!("omni, straight, post centred, {name}"), &r);
        check(&r, D_SAFE);
        assert!(largest_sideways(&r).abs() > D_SAFE, "{}", largest_sideways(&r));
    }
}
