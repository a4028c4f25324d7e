//! The reach scenario (`mpc_sim::reach`) on TIAGo's whole-body spec, both modes, shortened to
//! 120 steps: the grasp frame reaches the target within 2 cm and stays; no body's true clearance
//! goes below its margin minus 0.02 m; every solve converges (or is acceptable); whole-body is at
//! least 25% faster than drive-then-reach. A regression in any of these fails here.

use mpc_generated::tiago_wb::fk;
use mpc_generated::TiagoWb;
use mpc_runtime::solver::{Settings, Status};
use mpc_runtime::Ocp;
use mpc_sim::camera::CameraConfig;
use mpc_sim::reach::{run_reach, Kinematics, Mode, ReachConfig, REACH_WORLD_YAML};
use mpc_sim::World;

fn end_effector(x: &[f64]) -> [f64; 7] {
    fk::end_effector(x.try_into().expect("TIAGo's 11 states"))
}

fn sphere_centers(x: &[f64], c: &mut [f64]) {
    fk::sphere_centers(x.try_into().expect("TIAGo's 11 states"), c.try_into().expect("5 spheres"));
}

const KIN: Kinematics = Kinematics {
    end_effector,
    sphere_centers,
    radii: &fk::SPHERE_RADII,
    margin: fk::SPHERE_MARGIN,
    d_safe: 0.35,
    base_radius: 0.27,
};

fn config() -> ReachConfig {
    ReachConfig {
        steps: 120,
        target: [2.3, 0.75, 0.9],
        quaternion: [0.0, 1.0, 0.0, 0.0],
        home: vec![0.15, 0.2, -1.0, -0.2, 1.9, -1.57, 1.2, 0.0],
        base_stop: 2.0,
        base_speed: 0.3,
        // Where the whole-body run's base ends: the same final configuration region for both.
        pregrasp: [1.65, 0.33, 0.08],
        camera: CameraConfig::default(),
        perception_every: 2,
        voxel_size: 0.2,
        seed: 1,
        substeps: 4,
    }
}

#[test]
fn whole_body_reaches_sooner_than_drive_then_reach() {
    let world = World::from_yaml(REACH_WORLD_YAML).unwrap();
    let settings = Settings::for_problem::<TiagoWb>();
    let wb = run_reach::<TiagoWb>(&world, &KIN, &config(), Mode::WholeBody, settings).unwrap();
    let seq = run_reach::<TiagoWb>(&world, &KIN, &config(), Mode::Sequential, settings).unwrap();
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
