//! Issue 28: the closed loop of any spec on a scenario ([`mpc_sim::scenario_run`]), built here
//! in Rust so that it is checked apart from the scenario decoder: TIAGo's whole-body reach (the
//! same world, target and camera as `mpc_sim::reach`) with drive-then-reach beside it, and the
//! Fetch demo's differential base on a LIDAR with a base goal. The geometry comes from the
//! generated modules' `fk`.

use std::path::PathBuf;
use std::sync::Arc;

use mpc_generated::{FetchSafe, TiagoWb};
use mpc_runtime::solver::Settings;
use mpc_sim::scenario::{At, BaseGoal, Compare, Loc, Reference, Scenario, Sensor, SensorKind, Target};
use mpc_sim::scenario_run::{run_compared, BasePoint, Geometry, RunOptions};
use mpc_sim::scenario_summary::RunFigures;
use mpc_sim::World;

fn at<T>(value: T) -> At<T> {
    At { value, at: Loc::default() }
}

fn camera() -> Sensor {
    let c = mpc_sim::camera::CameraConfig::default();
    Sensor {
        kind: SensorKind::DepthCamera,
        link: None,
        offset: c.mount,
        rpy: [0.0, c.pitch, 0.0],
        rate_hz: 5.0,
        range: c.range_max,
        noise: c.noise_std,
        fov_deg: [c.hfov.to_degrees(), c.vfov.to_degrees()],
        resolution: [c.cols, c.rows],
        at: Loc::default(),
    }
}

fn lidar() -> Sensor {
    let l = mpc_sim::lidar::LidarConfig::default();
    Sensor {
        kind: SensorKind::Lidar2d,
        link: None,
        offset: [0.0, 0.0, l.height],
        rpy: [0.0; 3],
        rate_hz: 5.0,
        range: l.range_max,
        noise: l.noise_std,
        fov_deg: [l.fov.to_degrees(), 0.0],
        resolution: [0, 0],
        at: Loc::default(),
    }
}

fn tiago_reach(duration: f64) -> Scenario {
    let home = mpc_sim::reach::ReachConfig::tiago().home;
    let names = &mpc_generated::tiago_wb::STATE_NAMES[3..];
    Scenario {
        path: PathBuf::from("tiago_reach (in Rust)"),
        world: World::from_yaml(mpc_sim::reach::REACH_WORLD_YAML).unwrap(),
        start: names.iter().zip(&home).map(|(n, v)| at((n.to_string(), *v))).collect(),
        targets: vec![Target {
            position: [2.3, 0.75, 0.9],
            orientation: Some([0.0, 1.0, 0.0, 0.0]),
            tolerance: 0.02,
            hold: 0.5,
            at: Loc::default(),
        }],
        base_goal: Some(BaseGoal { x: 2.0, y: 0.0, theta: 0.0, at: Loc::default() }),
        reference: Reference {
            base_speed: Some(0.3),
            motion_time: None,
            joints: Vec::new(),
            at: Loc::default(),
        },
        sensor: camera(),
        duration,
        seed: 1,
        compare: Some(Compare::DriveThenReach),
    }
}

fn tiago_geometry() -> Geometry {
    use mpc_generated::tiago_wb as m;
    let arr = |x: &[f64]| -> [f64; m::NX] { x[..m::NX].try_into().unwrap() };
    Geometry {
        end_effector: Some(Arc::new(move |x: &[f64]| m::fk::end_effector(&arr(x)))),
        spheres: Some(Arc::new(move |x: &[f64]| {
            let mut c = [0.0; 3 * m::fk::NSPHERE];
            m::fk::sphere_centers(&arr(x), &mut c);
            c.to_vec()
        })),
        sphere_radii: m::fk::SPHERE_RADII.to_vec(),
        sphere_margin: m::fk::SPHERE_MARGIN,
        base_points: vec![BasePoint { name: "base".into(), offset: [0.0, 0.0], radius: 0.35 }],
        sensor_link: None,
        voxel_size: 0.2,
    }
}

/// TIAGo's reach as a scenario: every step converges, every body keeps clear of the true
/// world (clearance >= -0.02 m, as the issue asks; the base's is taken to its d_safe circle),
/// the gripper ends within 3 cm, whole-body reaches at least 25% sooner than drive-then-reach.
#[test]
fn tiago_reaches_in_the_scenario_loop_sooner_than_drive_then_reach() {
    let scenario = tiago_reach(15.0);
    let (wb, seq) = run_compared::<TiagoWb>(
        &scenario,
        &tiago_geometry(),
        Settings::for_problem::<TiagoWb>(),
        &RunOptions::default(),
    )
    .unwrap();
    let seq = seq.expect("compared");
    let (a, b) = (RunFigures::of(&wb, &scenario), RunFigures::of(&seq, &scenario));
    for (name, f) in [("whole-body", &a), ("drive-then-reach", &b)] {
        println!(
            "{name}: reached {:?}, ee final {:?}, clearance {:.3} (plan {:.3}), inside {}, Newton {:?}, {:?}",
            f.reach_time_s,
            f.ee_error_final_m,
            f.clearance_min_m,
            f.plan_clearance_min_m,
            f.steps_inside_margin,
            f.newton,
            f.statuses
        );
        for (body, c, m) in &f.per_body {
            println!("  {body}: {c:.3} (margin {m})");
        }
    }
    for f in [&a, &b] {
        assert!(f.all_converged(), "{:?}", f.statuses);
        assert!(f.clearance_min_m >= -0.02, "{}", f.clearance_min_m);
        assert_eq!(f.steps_inside_margin, 0);
        assert!(f.ee_error_final_m.is_some_and(|e| e <= 0.03), "{:?}", f.ee_error_final_m);
    }
    let (ta, tb) =
        (a.reach_time_s.expect("whole-body reaches"), b.reach_time_s.expect("drive-then-reach reaches"));
    assert!(ta <= 0.75 * tb, "whole-body {ta} s, drive-then-reach {tb} s");
}

/// Fetch's safe spec, a LIDAR on the base, a base goal 6 m ahead through the default world's
/// boxes, the arm from tucked to reaching over 12 s (the demo's plan as a scenario).
#[test]
fn fetch_drives_to_its_base_goal_in_the_scenario_loop() {
    let names = &mpc_generated::fetch_safe::STATE_NAMES;
    let mut start: Vec<At<(String, f64)>> = Vec::new();
    let mut joints = Vec::new();
    for (k, (a, b)) in mpc_sim::plan::TUCKED.iter().zip(mpc_sim::plan::REACH).enumerate() {
        start.push(at((names[4 + k].to_string(), *a)));
        joints.push(at((names[4 + k].to_string(), b)));
    }
    joints.push(at((names[3].to_string(), 0.3)));
    let scenario = Scenario {
        path: PathBuf::from("fetch_demo (in Rust)"),
        world: World::default_world(),
        start,
        targets: Vec::new(),
        base_goal: Some(BaseGoal { x: 6.0, y: 0.0, theta: 0.0, at: Loc::default() }),
        reference: Reference { base_speed: None, motion_time: Some(12.0), joints, at: Loc::default() },
        sensor: lidar(),
        duration: 16.0,
        seed: 0,
        compare: None,
    };
    let geometry = Geometry {
        end_effector: None,
        spheres: None,
        sphere_radii: Vec::new(),
        sphere_margin: 0.0,
        base_points: vec![BasePoint { name: "base".into(), offset: [0.0, 0.0], radius: 0.45 }],
        sensor_link: None,
        voxel_size: 0.2,
    };
    let options = RunOptions { substeps: 10, ..RunOptions::default() };
    let (run, none) =
        run_compared::<FetchSafe>(&scenario, &geometry, Settings::for_problem::<FetchSafe>(), &options)
            .unwrap();
    assert!(none.is_none());
    let f = RunFigures::of(&run, &scenario);
    println!(
        "fetch: base error {:?}, clearance {:.3} (plan {:.3}), inside {}, Newton {:?}, {:?}",
        f.base_error_final_m,
        f.clearance_min_m,
        f.plan_clearance_min_m,
        f.steps_inside_margin,
        f.newton,
        f.statuses
    );
    assert!(f.all_converged(), "{:?}", f.statuses);
    assert!(f.base_error_final_m.is_some_and(|e| e < 0.1), "{:?}", f.base_error_final_m);
    assert!(f.clearance_min_m >= -0.1, "{}", f.clearance_min_m);
}

/// A target out of reach (4 m up) ends the run at its duration with the target not reached,
/// every step still solved.
#[test]
fn a_target_out_of_reach_ends_unreached() {
    let mut scenario = tiago_reach(3.0);
    scenario.targets[0].position = [2.3, 0.75, 4.0];
    scenario.compare = None;
    let (wb, _) = run_compared::<TiagoWb>(
        &scenario,
        &tiago_geometry(),
        Settings::for_problem::<TiagoWb>(),
        &RunOptions::default(),
    )
    .unwrap();
    let f = RunFigures::of(&wb, &scenario);
    assert_eq!(wb.steps.len(), 30);
    assert_eq!(f.reach_time_s, None);
    assert_eq!(f.targets[0].time_s, None);
    assert!(f.ee_error_final_m.is_some_and(|e| e > 2.0), "{:?}", f.ee_error_final_m);
}
