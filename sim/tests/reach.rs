//! The reach scenario (`mpc_sim::reach`) on TIAGo's whole-body spec, both modes, shortened to
//! 120 steps: the grasp frame reaches the target within 2 cm and stays; in either mode no body's
//! true clearance goes below its margin minus 0.02 m; every solve converges (or is
//! acceptable); whole-body is at least 25% faster than drive-then-reach; `summary.json` has the
//! keys issue 11 names. A regression in any of these fails here.

use mpc_generated::tiago_wb::fk;
use mpc_generated::TiagoWb;
use mpc_runtime::solver::{Settings, Status};
use mpc_runtime::Ocp;
use mpc_sim::reach::{compare, run_reach, Kinematics, Mode, ReachConfig, REACH_WORLD_YAML};
use mpc_sim::World;

const KIN: Kinematics = mpc_sim::kinematics!(mpc_generated::tiago_wb, d_safe: 0.35, base_radius: 0.27);

fn config() -> ReachConfig {
    ReachConfig { steps: 120, ..ReachConfig::tiago() }
}

#[test]
fn whole_body_reaches_sooner_than_drive_then_reach() {
    let world = World::from_yaml(REACH_WORLD_YAML).unwrap();
    let settings = Settings::for_problem::<TiagoWb>();
    let (wb, seq, summary) = compare::<TiagoWb>(&world, &KIN, &config(), settings).unwrap();
    println!("{summary}");
    let json = summary.to_json();
    for key in mpc_sim::reach::SUMMARY_KEYS {
        assert!(json.get(key).is_some(), "summary.json lacks {key}");
    }
    let margins: Vec<f64> =
        std::iter::once(0.35 - 0.27).chain(fk::SPHERE_RADII.iter().map(|_| fk::SPHERE_MARGIN)).collect();
    for run in [&wb, &seq] {
        let t = run.reach_time(0.02);
        let last = run.steps.last().unwrap();
        let mut per_body = vec![f64::INFINITY; margins.len()];
        for s in &run.steps {
            for (m, c) in per_body.iter_mut().zip(&s.clearance) {
                *m = m.min(*c);
            }
        }
        let mut its: Vec<usize> = run.steps.iter().map(|s| s.iterations).collect();
        its.sort_unstable();
        println!(
            "{:?}: reach {t:?} s, final error {:.4} m, clearance per body {per_body:.3?}, Newton median {} max {}",
            run.mode,
            last.ee_error,
            its[its.len() / 2],
            its[its.len() - 1]
        );
        assert!(t.is_some(), "{:?}: the target is not reached and held", run.mode);
        // Every body stays above its margin minus 0.02 m (issue 11, item 1), in both modes: no
        // clearance is lost for the time gained (item 2). Measured over these 120 steps: the
        // smallest is 0.057 m whole-body (sphere 1, margin 0.02), 0.036 m drive-then-reach (the
        // gripper over the table's edge).
        for (b, (c, m)) in per_body.iter().zip(&margins).enumerate() {
            assert!(*c >= m - 0.02, "{:?}: body {b} at {c:.3} m, margin {m}", run.mode);
        }
        for (i, s) in run.steps.iter().enumerate() {
            assert!(
                matches!(s.status, Status::Converged | Status::Acceptable),
                "{:?} step {i}: {:?}",
                run.mode,
                s.status
            );
        }
    }
    let (t_wb, t_seq) = (wb.reach_time(0.02).unwrap(), seq.reach_time(0.02).unwrap());
    println!(
        "whole-body {t_wb:.1} s against drive-then-reach {t_seq:.1} s ({:.0}% shorter)",
        100.0 * (1.0 - t_wb / t_seq)
    );
    assert!(t_wb <= 0.75 * t_seq, "whole-body {t_wb} s, sequential {t_seq} s");
    assert_eq!(TiagoWb::NX, 11);
}

#[test]
fn a_reach_run_is_deterministic_for_a_seed() {
    let world = World::from_yaml(REACH_WORLD_YAML).unwrap();
    let settings = Settings::for_problem::<TiagoWb>();
    let mut c = config();
    c.steps = 30;
    let a = run_reach::<TiagoWb>(&world, &KIN, &c, Mode::WholeBody, settings).unwrap();
    let b = run_reach::<TiagoWb>(&world, &KIN, &c, Mode::WholeBody, settings).unwrap();
    for (i, (sa, sb)) in a.steps.iter().zip(&b.steps).enumerate() {
        assert_eq!(sa.x, sb.x, "step {i}");
        assert_eq!(sa.clearance, sb.clearance, "step {i}");
    }
}
