//! The reference specs of the repository load, with the values they describe.

// The TIAGo limits are written as in the URDF (some are rounded multiples of pi).
#![allow(clippy::approx_constant)]

use std::path::{Path, PathBuf};

use mpc_spec::{BaseKind, ControlKind, JointType, PointLocation, Problem, StateKind};

fn load(path: &str) -> Problem {
    match mpc_spec::load(path) {
        Ok(p) => p,
        Err(report) => panic!("{path} does not load:\n{report}"),
    }
}

/// Equal up to the 6 decimals of the SOURCE.md table.
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6
}

#[test]
fn fetch_seed() {
    let p = load("../generated/specs/fetch_seed.yaml");
    assert_eq!(p.name, "fetch_seed");
    assert_eq!(p.spec_path, Path::new("../generated/specs/fetch_seed.yaml"));
    assert_eq!(p.inputs, vec![PathBuf::from("../generated/specs/fetch_seed.yaml")]);
    assert_eq!(p.base, BaseKind::Differential);
    assert_eq!((p.nx(), p.nu()), (11, 10));
    let names: Vec<&str> = p.states.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "x",
            "y",
            "theta",
            "torso_lift_joint",
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "upperarm_roll_joint",
            "elbow_flex_joint",
            "forearm_roll_joint",
            "wrist_flex_joint",
            "wrist_roll_joint"
        ]
    );
    let q: Vec<f64> = p.states.iter().map(|s| s.weight).collect();
    assert_eq!(q, [10.0, 10.0, 5.0, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]);
    let r: Vec<f64> = p.controls.iter().map(|c| c.weight).collect();
    assert_eq!(r, [0.1, 0.1, 0.1, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05]);
    let controls: Vec<&str> = p.controls.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(&controls[..3], ["v", "omega", "torso_lift_joint"]);
    assert_eq!(&controls[3..], &names[4..]);
    assert_eq!(p.controls[0].kind, ControlKind::BaseForward);
    assert_eq!(p.controls[1].kind, ControlKind::BaseYawRate);
    for (i, c) in p.controls.iter().enumerate().skip(2) {
        assert_eq!(c.kind, ControlKind::JointVelocity { state: i + 1 });
        assert_eq!(c.name, p.states[i + 1].name);
    }
    let upper: Vec<f64> = p.controls.iter().map(|c| c.upper).collect();
    assert_eq!(upper, [1.0, 1.5, 0.1, 1.256, 1.454, 1.571, 1.521, 1.571, 2.268, 2.268]);
    assert!(p.controls.iter().all(|c| c.lower == -c.upper));
    let wraps: Vec<&str> = p.states.iter().filter(|s| s.wraps).map(|s| s.name.as_str()).collect();
    assert_eq!(wraps, ["theta", "upperarm_roll_joint", "forearm_roll_joint", "wrist_roll_joint"]);
    assert!(p.states.iter().all(|s| !s.bounded));
    assert_eq!(p.states[0].kind, StateKind::BaseX);
    assert_eq!(p.states[1].kind, StateKind::BaseY);
    assert_eq!(p.states[2].kind, StateKind::BaseHeading);
    assert_eq!(p.states[3].kind, StateKind::Joint(JointType::Prismatic));
    assert_eq!(p.states[6].kind, StateKind::Joint(JointType::Continuous));
    assert_eq!((p.states[3].position_lower, p.states[3].position_upper), (0.0, 0.38615));
    assert_eq!((p.states[5].position_lower, p.states[5].position_upper), (-1.221, 1.518));
    assert_eq!(p.states[6].position_lower, f64::NEG_INFINITY);
    assert_eq!(p.states[6].position_upper, f64::INFINITY);
    assert_eq!(p.states[0].position_lower, f64::NEG_INFINITY);
    assert_eq!((p.horizon, p.dt), (20, 0.1));
    assert!(!p.has_terminal_cost);
    assert!(p.states.iter().all(|s| s.terminal_weight == 0.0));
    let slack = p.dynamics_slack.expect("dynamics slack");
    assert_eq!((slack.lower, slack.upper, slack.weight), (0.0, 1.0, 1e4));
    let o = p.obstacles.as_ref().expect("obstacles");
    assert_eq!((o.count, o.d_safe, o.gamma, o.stages, o.slack_weight), (10, 0.45, 0.3, 5, 1e3));
    assert_eq!(o.voxel_size, 0.2);
    assert_eq!(o.points.len(), 1);
    assert_eq!(o.points[0].name, "base_center");
    assert_eq!(o.points[0].location, PointLocation::BaseFrame { x: 0.0, y: 0.0 });
    assert_eq!(p.solver, mpc_spec::SolverSettings::default());
    assert!(p.mimics.is_empty());
}

#[test]
fn tiago() {
    let p = load("../generated/specs/tiago.yaml");
    assert_eq!(p.name, "tiago");
    assert_eq!(p.base, BaseKind::Differential);
    assert_eq!(
        p.inputs,
        vec![
            PathBuf::from("../generated/specs/tiago.yaml"),
            PathBuf::from("../generated/specs/../robots/tiago/tiago.urdf")
        ]
    );
    assert!(p.inputs.iter().all(|i| i.is_relative()));
    assert_eq!((p.nx(), p.nu()), (11, 10));
    let joints: Vec<&str> = p.states[3..].iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        joints,
        [
            "torso_lift_joint",
            "arm_1_joint",
            "arm_2_joint",
            "arm_3_joint",
            "arm_4_joint",
            "arm_5_joint",
            "arm_6_joint",
            "arm_7_joint"
        ]
    );
    // name, type, lower, upper, velocity limit (SOURCE.md; torso overridden to 0.05).
    let table: [(&str, JointType, f64, f64, f64); 8] = [
        ("torso_lift_joint", JointType::Prismatic, 0.0, 0.35, 0.05),
        ("arm_1_joint", JointType::Revolute, 0.0, 2.748894, 1.95),
        ("arm_2_joint", JointType::Revolute, -1.570796, 1.090831, 1.95),
        ("arm_3_joint", JointType::Revolute, -3.534292, 1.570796, 2.35),
        ("arm_4_joint", JointType::Revolute, -0.392699, 2.356194, 2.35),
        ("arm_5_joint", JointType::Revolute, -2.094395, 2.094395, 1.95),
        ("arm_6_joint", JointType::Revolute, -1.413717, 1.413717, 1.76),
        ("arm_7_joint", JointType::Revolute, -2.094395, 2.094395, 1.76),
    ];
    for (i, (name, ty, lower, upper, vel)) in table.into_iter().enumerate() {
        let s = &p.states[3 + i];
        let c = &p.controls[2 + i];
        assert_eq!(s.name, name);
        assert_eq!(s.kind, StateKind::Joint(ty));
        assert!(close(s.position_lower, lower), "{name} lower {}", s.position_lower);
        assert!(close(s.position_upper, upper), "{name} upper {}", s.position_upper);
        assert!(s.bounded, "{name} bounded");
        assert!(!s.wraps);
        assert_eq!(c.name, name);
        assert_eq!(c.kind, ControlKind::JointVelocity { state: 3 + i });
        assert!(close(c.upper, vel) && close(c.lower, -vel), "{name} velocity {}", c.upper);
    }
    assert!(p.states[..3].iter().all(|s| !s.bounded));
    let q: Vec<f64> = p.states.iter().map(|s| s.weight).collect();
    assert_eq!(q, [10.0, 10.0, 5.0, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]);
    let terminal: Vec<f64> = p.states.iter().map(|s| s.terminal_weight).collect();
    assert_eq!(terminal, [20.0, 20.0, 10.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0]);
    assert!(p.has_terminal_cost);
    let r: Vec<f64> = p.controls.iter().map(|c| c.weight).collect();
    assert_eq!(r, [0.1, 0.1, 0.1, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05]);
    assert_eq!((p.controls[0].upper, p.controls[1].upper), (1.0, 1.0));
    assert!(p.mimics.is_empty());
    assert_eq!((p.horizon, p.dt), (20, 0.1));
    assert!(p.obstacles.is_some() && p.dynamics_slack.is_some());
}

#[test]
fn urdf_override_replaces_the_spec_urdf() {
    let opts =
        mpc_spec::LoadOptions { urdf_override: Some(PathBuf::from("../generated/robots/tiago/tiago.urdf")) };
    let p = match mpc_spec::load_with("../generated/specs/tiago.yaml", &opts) {
        Ok(p) => p,
        Err(r) => panic!("{r}"),
    };
    assert_eq!(p.inputs[1], PathBuf::from("../generated/robots/tiago/tiago.urdf"));
    assert_eq!(p.nx(), 11);

    let opts = mpc_spec::LoadOptions { urdf_override: Some(PathBuf::from("tests/ui/no-such.urdf")) };
    let report = mpc_spec::load_with("../generated/specs/tiago.yaml", &opts).expect_err("missing URDF");
    assert_eq!(report.kinds(), [mpc_spec::ErrorKind::UrdfUnreadable]);
    assert!(report.inputs.contains(&PathBuf::from("tests/ui/no-such.urdf")));
}

#[test]
fn load_str_resolves_the_urdf_next_to_the_spec_name() {
    let source = match std::fs::read_to_string("../generated/specs/tiago.yaml") {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    let p = match mpc_spec::load_str(Path::new("../generated/specs/x.yaml"), &source, &Default::default()) {
        Ok(p) => p,
        Err(r) => panic!("{r}"),
    };
    assert_eq!(p.spec_path, Path::new("../generated/specs/x.yaml"));
    assert_eq!(p.nx(), 11);
}
