//! Behaviour of the loader beyond the reference specs: chain options, base types, defaults,
//! several mistakes at once, and robustness on arbitrary input.

use std::path::{Path, PathBuf};

use mpc_spec::{
    BaseKind, ControlKind, ErrorKind, JointType, LoadOptions, PointLocation, Problem, Report, StateKind,
};

/// A spec named as if it sat in tests/ui/ (so `urdf: arm.urdf` is the test URDF).
fn spec(text: &str) -> Result<Problem, Report> {
    mpc_spec::load_str(Path::new("tests/ui/inline.yaml"), text, &LoadOptions::default())
}

fn ok(text: &str) -> Problem {
    match spec(text) {
        Ok(p) => p,
        Err(r) => panic!("spec fails:\n{r}\n--- spec\n{text}"),
    }
}

fn err(text: &str) -> Report {
    match spec(text) {
        Ok(p) => panic!("spec loads but should fail: {p:#?}\n--- spec\n{text}"),
        Err(r) => r,
    }
}

const TAIL: &str = "horizon: { steps: 10, dt: 0.1 }\ncost:\n  Q: { \"*\": 1.0 }\n  R: { \"*\": 0.1 }\n";

fn chain_spec(joints: &str) -> String {
    format!(
        "robot: demo\nurdf: arm.urdf\nbase: {{ type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.0 }}\njoints:\n{joints}{TAIL}"
    )
}

fn names(p: &Problem) -> Vec<&str> {
    p.states.iter().map(|s| s.name.as_str()).collect()
}

#[test]
fn chain_from_the_test_urdf() {
    let p = ok(&chain_spec("  chain: { root: base_link, tip: tool }\n  position_bounds: true\n"));
    assert_eq!(names(&p), ["x", "y", "theta", "shoulder", "elbow", "wrist"]);
    assert_eq!(p.inputs, [PathBuf::from("tests/ui/inline.yaml"), PathBuf::from("tests/ui/arm.urdf")]);
    let wrist = &p.states[5];
    assert_eq!(wrist.kind, StateKind::Joint(JointType::Continuous));
    assert!(wrist.wraps && !wrist.bounded);
    assert_eq!((wrist.position_lower, wrist.position_upper), (f64::NEG_INFINITY, f64::INFINITY));
    assert!(p.states[3].bounded && p.states[4].bounded);
    assert_eq!((p.states[4].position_lower, p.states[4].position_upper), (-2.0, 2.0));
    let limits: Vec<f64> = p.controls.iter().map(|c| c.upper).collect();
    assert_eq!(limits, [1.0, 1.0, 1.2, 1.5, 2.0]);
}

#[test]
fn mimic_joints_are_recorded_not_controlled() {
    let p = ok(&chain_spec("  chain: { root: base_link, tip: finger_mimic_link }\n"));
    assert_eq!(names(&p)[3..], ["shoulder", "elbow", "wrist", "finger_joint"]);
    assert_eq!(p.mimics.len(), 1);
    let m = &p.mimics[0];
    assert_eq!(
        (m.name.as_str(), m.leader.as_str(), m.multiplier, m.offset),
        ("finger_mimic_joint", "finger_joint", -1.0, 0.01)
    );
}

#[test]
fn skip_and_overrides_fix_chain_quirks() {
    let p = ok(&chain_spec("  chain: { root: base_link, tip: dummy_link }\n  skip: [dummy_joint]\n"));
    assert_eq!(p.nx(), 3);
    let p = ok(&chain_spec(
        "  chain: { root: base_link, tip: caster_link }\n  overrides:\n    caster_joint: { max_velocity: 3.0 }\n",
    ));
    assert_eq!(names(&p)[3..], ["caster_joint"]);
    assert_eq!(p.controls[2].upper, 3.0);
    let p = ok(&chain_spec(
        "  chain: { root: base_link, tip: tool }\n  position_bounds: true\n  overrides:\n    elbow: { lower: -1.0, upper: 0.5, max_velocity: 0.7 }\n",
    ));
    assert_eq!((p.states[4].position_lower, p.states[4].position_upper), (-1.0, 0.5));
    assert_eq!(p.controls[3].upper, 0.7);
    // A zero-range joint becomes usable with overridden limits.
    let p = ok(&chain_spec(
        "  chain: { root: base_link, tip: dummy_link }\n  overrides:\n    dummy_joint: { lower: -0.1, upper: 0.1 }\n",
    ));
    assert_eq!(names(&p)[3..], ["dummy_joint"]);
}

#[test]
fn chain_mistakes_are_all_reported() {
    let r = err(&chain_spec(
        "  chain: { root: base_link, tip: tool }\n  skip: [head_pan, elbw]\n  overrides:\n    wrist: { lower: 0.0 }\n    shoulder: { lower: 1.0, upper: -1.0 }\n    head_pan: { max_velocity: 1.0 }\n",
    ));
    assert_eq!(
        r.kinds(),
        [
            ErrorKind::UnknownJoint,
            ErrorKind::UnknownJoint,
            ErrorKind::ForbiddenKey,
            ErrorKind::InvalidBounds,
            ErrorKind::UnknownJoint
        ],
        "{r}"
    );
    assert!(r.diagnostics[0].hint.as_deref().is_some_and(|h| h.contains("not on the chain")), "{r}");
    assert_eq!(r.diagnostics[1].hint.as_deref(), Some("did you mean `elbow`?"));
    assert!(r.diagnostics[4].hint.as_deref().is_some_and(|h| h.contains("not on the chain")), "{r}");
    // The URDF was read: build scripts can rerun when it changes.
    assert!(r.inputs.contains(&PathBuf::from("tests/ui/arm.urdf")));
}

#[test]
fn urdf_chain_naming_problems() {
    let r = err(&chain_spec("  chain: { root: base_link, tip: weird_link }\n"));
    assert_eq!(r.kinds(), [ErrorKind::InvalidName]);
    assert_eq!(r.diagnostics[0].file, Path::new("tests/ui/arm.urdf"));
    let r = err(&chain_spec("  chain: { root: base_link, tip: x_link }\n"));
    assert_eq!(r.kinds(), [ErrorKind::NameCollision]);
    let r = err(&chain_spec("  chain: { root: base_link, tip: nowhere }\n"));
    assert_eq!(r.kinds(), [ErrorKind::UnknownLink]);
    let r = err(&chain_spec("  chain: { root: head, tip: tool }\n"));
    assert_eq!(r.kinds(), [ErrorKind::NoChain]);
    let r = err(&chain_spec("  chain: { root: base_link }\n"));
    assert_eq!(r.kinds(), [ErrorKind::MissingKey]);
    assert_eq!(r.diagnostics[0].yaml_path, "joints.chain");
}

#[test]
fn base_types() {
    let joints = "joints:\n  list:\n    - { name: lift, type: prismatic, lower: 0.0, upper: 0.4, max_velocity: 0.1 }\n";
    let p = ok(&format!(
        "robot: omni\nbase: {{ type: omnidirectional, max_linear_velocity: 0.5, max_angular_velocity: 2.0 }}\n{joints}{TAIL}"
    ));
    assert_eq!(p.base, BaseKind::Omnidirectional);
    let c: Vec<(&str, ControlKind, f64)> =
        p.controls.iter().map(|c| (c.name.as_str(), c.kind, c.upper)).collect();
    assert_eq!(
        c,
        [
            ("vx", ControlKind::BaseVx, 0.5),
            ("vy", ControlKind::BaseVy, 0.5),
            ("omega", ControlKind::BaseYawRate, 2.0),
            ("lift", ControlKind::JointVelocity { state: 3 }, 0.1)
        ]
    );
    let p = ok(&format!("robot: arm\nbase: {{ type: fixed }}\n{joints}{TAIL}"));
    assert_eq!(p.base, BaseKind::Fixed);
    assert_eq!(names(&p), ["lift"]);
    assert_eq!(p.controls[0].kind, ControlKind::JointVelocity { state: 0 });
    let r = err(&format!("robot: arm\nbase: {{ type: fixed, max_linear_velocity: 1.0 }}\n{joints}{TAIL}"));
    assert_eq!(r.kinds(), [ErrorKind::ForbiddenKey]);
    let r =
        err(&format!("robot: d\nbase: {{ type: differential, max_angular_velocity: 0 }}\n{joints}{TAIL}"));
    assert_eq!(r.kinds(), [ErrorKind::MissingKey, ErrorKind::OutOfRange], "{r}");
}

const LIST: &str = "robot: demo\nbase: { type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.0 }\njoints:\n  list:\n    - { name: lift, type: prismatic, lower: 0.0, upper: 0.4, max_velocity: 0.1 }\n    - { name: wrist, type: continuous, max_velocity: 2.0 }\n";

#[test]
fn optional_sections_and_defaults() {
    let p = ok(&format!("{LIST}{TAIL}"));
    assert_eq!(p.solver, mpc_spec::SolverSettings::default());
    assert!(p.dynamics_slack.is_none() && p.obstacles.is_none() && !p.has_terminal_cost);
    let p = ok(&format!(
        "{LIST}{TAIL}obstacles:\n  count: 3\n  d_safe: 0.5\n  gamma: 1\n  cbf_stages: 10\n  slack_weight: 100\n  points:\n    - {{ name: front, x: 0.3, y: 0 }}\n    - {{ name: back, x: -0.3, y: 0 }}\nsolver:\n  tolerance: 1e-3\n  max_iterations: 30\n"
    ));
    let o = p.obstacles.expect("obstacles");
    assert_eq!((o.count, o.stages, o.gamma, o.voxel_size, o.slack_weight), (3, 10, 1.0, 0.2, 100.0));
    assert_eq!(o.points[1].location, PointLocation::BaseFrame { x: -0.3, y: 0.0 });
    assert_eq!(
        (p.solver.tolerance, p.solver.acceptable_tolerance, p.solver.max_iterations),
        (1e-3, 1e-3, 30)
    );
}

#[test]
fn section_value_mistakes() {
    let r = err(&format!(
        "{LIST}{TAIL}obstacles:\n  count: 65\n  d_safe: 0\n  gamma: 1.5\n  cbf_stages: 11\n  slack_weight: 1\n  points: []\ndynamics_slack: {{ lower: 1, upper: 0, weight: 1 }}\nsolver: {{ tolerance: 1e-3, acceptable_tolerance: 1e-4, time_limit: \"0.1\" }}\n"
    ));
    assert_eq!(
        r.kinds(),
        [
            ErrorKind::OutOfRange,
            ErrorKind::OutOfRange,
            ErrorKind::OutOfRange,
            ErrorKind::OutOfRange,
            ErrorKind::InvalidValue,
            ErrorKind::InvalidBounds,
            ErrorKind::InvalidBounds,
            ErrorKind::WrongType
        ],
        "{r}"
    );
    assert!(r.diagnostics[3].hint.as_deref().is_some_and(|h| h.contains("horizon.steps")), "{r}");
    assert_eq!(r.diagnostics[7].hint.as_deref(), Some("remove the quotes"));
    let r = err(&format!("{LIST}{TAIL}solver: {{ tolerance: 1e-3, acceptable_tolerance: 1e-4 }}\n"));
    assert_eq!(r.kinds(), [ErrorKind::InvalidBounds]);
}

#[test]
fn cost_maps() {
    let costs = "horizon: { steps: 10, dt: 0.1 }\ncost:\n  Q: { x: 1, y: 1, theta: 1, lift: 1, wrist: 0 }\n  R: { v: 0.1, omega: 0.1, lift: 1, wrist: 1 }\n  terminal: { \"*\": 3 }\n";
    let p = ok(&format!("{LIST}{costs}"));
    assert_eq!(p.states[4].weight, 0.0);
    assert!(p.has_terminal_cost && p.states.iter().all(|s| s.terminal_weight == 3.0));
    let r = err(&format!(
        "{LIST}horizon: {{ steps: 10, dt: 0.1 }}\ncost:\n  Q: {{ x: -1, \"*\": 1 }}\n  R: {{ theta: 1, v: 0, \"*\": 0.1 }}\n  terminal: {{ x: 1 }}\n"
    ));
    assert_eq!(
        r.kinds(),
        [
            ErrorKind::OutOfRange,
            ErrorKind::UnknownVariable,
            ErrorKind::ZeroControlWeight,
            ErrorKind::MissingWeight
        ],
        "{r}"
    );
    assert_eq!(r.diagnostics[1].hint.as_deref(), Some("`theta` is a state: its weight goes in `cost.Q`"));
    let r = err(&format!("{LIST}horizon: {{ steps: 10, dt: 0.1 }}\n"));
    assert_eq!(r.kinds(), [ErrorKind::MissingKey]);
    assert_eq!(r.diagnostics[0].yaml_path, "");
}

#[test]
fn list_form_mistakes() {
    let r = err(
        "robot: demo\nbase: { type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.0 }\njoints:\n  list:\n    - { name: a, type: fixed, max_velocity: 1 }\n    - { name: 1b, type: revolute, lower: 0, max_velocity: 1 }\n    - { type: continuous, max_velocity: -1 }\n    - 42\n  skip: [a]\n  overrides: { c: { max_velocity: 1 } }\nhorizon: { steps: 0, dt: 0.1 }\ncost:\n  Q: { \"*\": 1.0 }\n  R: { \"*\": 0.1 }\n",
    );
    assert_eq!(
        r.kinds(),
        [
            ErrorKind::InvalidValue,
            ErrorKind::MissingKey,
            ErrorKind::InvalidName,
            ErrorKind::MissingKey,
            ErrorKind::OutOfRange,
            ErrorKind::WrongType,
            ErrorKind::ForbiddenKey,
            ErrorKind::UnknownJoint,
            ErrorKind::OutOfRange
        ],
        "{r}"
    );
    assert!(r.diagnostics[0].hint.as_deref().is_some_and(|h| h.contains("not decision variables")));
    let r = err(&format!("{LIST}  overrides: {{ wrist: {{ upper: 1 }}, lift: {{ lower: 0.5 }} }}\n{TAIL}"));
    assert_eq!(r.kinds(), [ErrorKind::ForbiddenKey, ErrorKind::InvalidBounds], "{r}");
    let r = err(&format!("{}    - {{ name: type, type: continuous, max_velocity: 2.0 }}\n{TAIL}", LIST));
    assert_eq!(r.kinds(), [ErrorKind::InvalidName]);
}

#[test]
fn yaml_level_mistakes() {
    let r = err(&format!("{LIST}{TAIL}---\nrobot: again\n"));
    assert_eq!(r.kinds(), [ErrorKind::YamlSyntax]);
    let r = err("");
    assert_eq!(r.kinds(), [ErrorKind::WrongType]);
    let r = err("- a\n- b\n");
    assert_eq!(r.kinds(), [ErrorKind::WrongType]);
    assert_eq!(r.diagnostics[0].line, Some(1));
    let r = err(&format!("{LIST}{TAIL}robot: twice\n"));
    assert_eq!(r.kinds(), [ErrorKind::DuplicateKey]);
    let r = err("robot: a\n\tbase: 1\n");
    assert_eq!(r.kinds(), [ErrorKind::YamlSyntax]);
    // Anchors and aliases work, with paths of where the alias is used.
    let p = ok(&format!(
        "{LIST}horizon: {{ steps: 10, dt: 0.1 }}\ncost:\n  Q: &w {{ \"*\": 1.0 }}\n  R: {{ \"*\": 0.1 }}\n  terminal: *w\n"
    ));
    assert!(p.has_terminal_cost);
}

#[test]
fn report_rendering() {
    let r = err(&format!(
        "{LIST}horizon: {{ steps: 10, dt: 0 }}\ncost:\n  Q: {{ \"*\": 1.0 }}\n  R: {{ \"*\": 0.1 }}\n"
    ));
    let text = r.to_string();
    assert_eq!(
        text,
        "error[out-of-range]: `horizon.dt` must be in (0, 10], found 0\n --> tests/ui/inline.yaml:7:27 (horizon.dt)\n  |\n7 | horizon: { steps: 10, dt: 0 }\n  |                           ^\n  = expected: a number in (0, 10]\n\nerror: 1 error in tests/ui/inline.yaml"
    );
    let e: &dyn std::error::Error = &r;
    assert!(e.to_string().contains("out-of-range"));
}

/// No input makes the loader panic.
#[test]
fn arbitrary_input_never_panics() {
    let inputs = [
        "",
        "~",
        "[",
        "{",
        "\"",
        "robot:",
        "robot: [1, {a: *b}]",
        "? [a, b]\n: c\n",
        "robot: \u{e9}l\u{e0}n\nbase: { type: 3 }\njoints: { chain: 1, list: 2 }\n",
        "joints: { chain: { root: [], tip: {} } }\nurdf: 5\n",
        "joints: { chain: { root: a, tip: b } }\nurdf: \"\"\n",
        "joints: { chain: { root: a, tip: b } }\nurdf: arm.urdf\n",
        "joints: { list: {}, overrides: [], skip: {} }\n",
        "joints: { list: [[], {}, ~], position_bounds: maybe }\n",
        "horizon: { steps: 1e400, dt: 1e400 }\n",
        "horizon: { steps: 99999999999999999999999, dt: -.inf }\n",
        "cost: { Q: [], R: 1, terminal: ~ }\n",
        "obstacles: { count: -1, points: [ { name: [], x: a } ] }\n",
        "solver: { max_iterations: 1.5 }\n",
        "a: &x [*x]\n",
        "\u{feff}robot: bom\n",
        "robot: x\r\nbase:\r\n  type: fixed\r\n",
        "%YAML 1.2\n---\nrobot: x\n...\n",
        "robot: !!int 3\nbase: !custom { type: fixed }\n",
        "k: |\n  multi\n  line\nrobot: 'it''s'\n",
    ];
    for input in inputs {
        let result = std::panic::catch_unwind(|| spec(input));
        match result {
            Ok(Ok(p)) => panic!("{input:?} should not load: {p:?}"),
            Ok(Err(r)) => {
                assert!(!r.diagnostics.is_empty(), "{input:?}");
                let _ = r.to_string();
            }
            Err(_) => panic!("panic on {input:?}"),
        }
    }
}

#[test]
fn a_broken_section_does_not_hide_the_others() {
    let r = err(&chain_spec(
        "  chain: { root: base_link, tip: tool }\n  position_bounds: yes\n  overrides: { elbow: { max_velocity: 0 } }\n",
    )
    .replace("max_angular_velocity: 1.0", "max_angular_velocity: fast")
    .replace("Q: { \"*\": 1.0 }", "Q: { x: 1, wrist: -2, \"*\": 1 }")
    .replace("R: { \"*\": 0.1 }", "R: { v: 1 }"));
    assert_eq!(
        r.kinds(),
        [
            ErrorKind::WrongType,
            ErrorKind::WrongType,
            ErrorKind::OutOfRange,
            ErrorKind::OutOfRange,
            ErrorKind::MissingWeight
        ],
        "{r}"
    );
    assert!(r.diagnostics[1].hint.as_deref().is_some_and(|h| h.contains("`true`")), "{r}");
    assert!(r.diagnostics[4].message.contains("`omega`, `shoulder`, `elbow`, `wrist`"), "{r}");
}

/// The TIAGo chain with extra top-level sections, as if the spec sat in tests/ui/.
fn tiago_spec(extra: &str) -> String {
    format!(
        "robot: tiago\nurdf: ../../../generated/robots/tiago/tiago.urdf\nbase: {{ type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.0 }}\njoints:\n  chain: {{ root: base_footprint, tip: arm_tool_link }}\n{TAIL}{extra}"
    )
}

const OBSTACLES_3D: &str =
    "obstacles: { count: 2, d_safe: 0.4, gamma: 0.3, cbf_stages: 3, slack_weight: 100.0, dimension: 3, sphere_margin: 0.01 }\n";

#[test]
fn end_effector_and_spheres_resolve_link_paths() {
    let p = ok(&tiago_spec(&format!(
        "end_effector: {{ link: gripper_grasping_frame, offset: [0.0, 0.0, 0.01], position_weight: 10.0, orientation_weight: 1.0 }}\ncollision_spheres:\n  - {{ link: arm_4_link, radius: 0.07 }}\n  - {{ link: gripper_link, center: [0.0, 0.0, -0.06], radius: 0.07 }}\n{OBSTACLES_3D}"
    )));
    let k = p.kinematics.as_ref().expect("kinematics");
    assert_eq!(k.root, "base_footprint");
    let links: Vec<&str> = k.links.iter().map(|l| l.link.as_str()).collect();
    assert_eq!(links, ["gripper_grasping_frame", "arm_4_link", "gripper_link"]);
    let e = k.end_effector.as_ref().expect("end effector");
    assert_eq!((e.link, e.offset, e.position_weight, e.orientation_weight), (0, [0.0, 0.0, 0.01], 10.0, 1.0));
    assert_eq!((e.terminal_position_weight, e.terminal_orientation_weight), (0.0, 0.0));
    assert_eq!(k.spheres.len(), 2);
    assert_eq!((k.spheres[0].link, k.spheres[0].center, k.spheres[0].radius), (1, [0.0; 3], 0.07));
    // The arm_4_link path: torso and arm_1..arm_4 move (states 3..=7), the rest are fixed joints.
    let moving: Vec<usize> = k.links[1]
        .joints
        .iter()
        .filter_map(|j| match j.motion {
            mpc_spec::JointMotion::Revolute { var, .. } | mpc_spec::JointMotion::Prismatic { var, .. } => {
                Some(var)
            }
            mpc_spec::JointMotion::Fixed => None,
        })
        .collect();
    assert_eq!(moving, [3, 4, 5, 6, 7]);
    let o = p.obstacles.as_ref().expect("obstacles");
    assert_eq!((o.dimension, o.sphere_margin, o.points.len()), (3, 0.01, 1));
}

#[test]
fn kinematics_mistakes_are_located() {
    let r = err(&tiago_spec(&format!(
        "end_effector: {{ link: gripper_grasp_frame, position_weight: 10.0 }}\ncollision_spheres:\n  - {{ link: arm_4_link, radius: 0.0 }}\n  - {{ link: arm_4_link, center: [0.0, 0.0], radius: 0.1 }}\n  - {{ link: base_footprint, radius: -1 }}\n{OBSTACLES_3D}"
    )));
    let text = r.to_string();
    assert!(text.contains("link `gripper_grasp_frame` is not in the URDF"), "{text}");
    assert!(text.contains("did you mean `gripper_grasping_frame`?"), "{text}");
    assert_eq!(r.kinds().iter().filter(|k| **k == ErrorKind::OutOfRange).count(), 2, "{text}");
    assert!(text.contains("(collision_spheres[0].radius)"), "{text}");
    assert!(text.contains("a sphere's `center` has 2 numbers"), "{text}");
    // Spheres need obstacles; an end effector alone does not.
    let r = err(&tiago_spec("collision_spheres:\n  - { link: arm_4_link, radius: 0.07 }\n"));
    assert_eq!(r.kinds(), [ErrorKind::MissingKey], "{r}");
    ok(&tiago_spec("end_effector: { link: arm_tool_link, position_weight: 1.0 }\n"));
    // A link that is not below the chain's root.
    let text = format!(
        "robot: tiago\nurdf: ../../../generated/robots/tiago/tiago.urdf\nbase: {{ type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.0 }}\njoints:\n  chain: {{ root: torso_lift_link, tip: arm_tool_link }}\n{TAIL}end_effector: {{ link: base_link, position_weight: 1.0 }}\n"
    );
    let r = err(&text);
    assert_eq!(r.kinds(), [ErrorKind::LinkOffChain], "{r}");
    assert!(r.to_string().contains("link `base_link` is not below the chain root `torso_lift_link`"), "{r}");
    // Every weight zero tracks nothing.
    let r = err(&tiago_spec("end_effector: { link: arm_tool_link, position_weight: 0.0 }\n"));
    assert_eq!(r.kinds(), [ErrorKind::OutOfRange], "{r}");
}

#[test]
fn a_fixed_arm_may_carry_spheres_against_obstacles() {
    let p = ok("robot: panda\nurdf: ../../../generated/robots/panda/panda.urdf\nbase: { type: fixed }\njoints:\n  chain: { root: root, tip: panda_hand }\nhorizon: { steps: 10, dt: 0.1 }\ncost:\n  Q: { \"*\": 1.0 }\n  R: { \"*\": 0.1 }\ncollision_spheres:\n  - { link: panda_link4, radius: 0.08 }\nobstacles: { count: 3, d_safe: 0.1, gamma: 0.3, cbf_stages: 3, slack_weight: 100.0, dimension: 3 }\n");
    assert!(
        p.obstacles.as_ref().is_some_and(|o| o.points.is_empty()),
        "a fixed base has no base clearance point"
    );
    assert_eq!(p.nx(), 7);
}

/// A `urdf:` beside `joints.list` would be ignored: it is an error at the key, not silence.
#[test]
fn a_urdf_with_a_joint_list_is_an_error() {
    let list = "  list:\n    - { name: lift, type: prismatic, lower: 0.0, upper: 0.3, max_velocity: 0.1 }\n";
    let r = err(&chain_spec(list));
    assert_eq!(r.kinds(), [ErrorKind::ForbiddenKey], "{r}");
    let d = &r.diagnostics[0];
    assert_eq!((d.line, d.column), (Some(2), Some(1)), "{r}");
    assert!(d.message.contains("`urdf` is only read with `joints.chain`"), "{r}");
    assert!(d.hint.as_deref().is_some_and(|h| h.contains("remove `urdf`")), "{r}");
    // Without `urdf:` the same list loads.
    let text = chain_spec(list).replace("urdf: arm.urdf\n", "");
    assert_eq!(names(&ok(&text))[..3], ["x", "y", "theta"]);
}

/// `joints.couplings`: a movable joint of the chain follows another, as a URDF `<mimic>` does,
/// and leaves the decision variables.
#[test]
fn a_coupled_joint_follows_its_leader() {
    let p = ok(&chain_spec(
        "  chain: { root: base_link, tip: tool }\n  couplings:\n    elbow: { follows: shoulder, multiplier: -0.5, offset: 0.1 }\n",
    ));
    assert_eq!(names(&p), ["x", "y", "theta", "shoulder", "wrist"]);
    assert_eq!(p.mimics.len(), 1);
    let m = &p.mimics[0];
    assert_eq!(
        (m.name.as_str(), m.leader.as_str(), m.multiplier, m.offset),
        ("elbow", "shoulder", -0.5, 0.1)
    );
    // Defaults: multiplier 1, offset 0.
    let p = ok(&chain_spec(
        "  chain: { root: base_link, tip: tool }\n  couplings:\n    elbow: { follows: shoulder }\n",
    ));
    assert_eq!((p.mimics[0].multiplier, p.mimics[0].offset), (1.0, 0.0));
}

#[test]
fn coupling_mistakes_are_located_and_explained() {
    let chain = "  chain: { root: base_link, tip: tool }\n";
    // A follower that is not a movable joint of the chain.
    let r = err(&chain_spec(&format!("{chain}  couplings:\n    elbo: {{ follows: shoulder }}\n")));
    assert_eq!(r.kinds(), [ErrorKind::UnknownJoint], "{r}");
    assert!(r.diagnostics[0].hint.as_deref().is_some_and(|h| h.contains("elbow")), "{r}");
    // A leader that is not a state (here: itself a follower).
    let r = err(&chain_spec(&format!(
        "{chain}  couplings:\n    elbow: {{ follows: shoulder }}\n    wrist: {{ follows: elbow }}\n"
    )));
    assert_eq!(r.kinds(), [ErrorKind::BadMimic], "{r}");
    let d = &r.diagnostics[0];
    assert_eq!(d.line, Some(8), "{r}");
    assert!(d.hint.as_deref().is_some_and(|h| h.contains("follows another joint itself")), "{r}");
    // Following itself, and a zero multiplier.
    let r = err(&chain_spec(&format!("{chain}  couplings:\n    elbow: {{ follows: elbow }}\n")));
    assert_eq!(r.kinds(), [ErrorKind::BadMimic], "{r}");
    let r = err(&chain_spec(&format!(
        "{chain}  couplings:\n    elbow: {{ follows: shoulder, multiplier: 0 }}\n"
    )));
    assert_eq!(r.kinds(), [ErrorKind::OutOfRange], "{r}");
    // An override of a follower: it is not a decision variable any more.
    let r = err(&chain_spec(&format!(
        "{chain}  couplings:\n    elbow: {{ follows: shoulder }}\n  overrides:\n    elbow: {{ max_velocity: 1.0 }}\n"
    )));
    assert_eq!(r.kinds(), [ErrorKind::UnknownJoint], "{r}");
    assert!(r.diagnostics[0].hint.as_deref().is_some_and(|h| h.contains("follows another joint")), "{r}");
    // Couplings need the chain's kinematics.
    let list = "  list:\n    - { name: lift, type: prismatic, lower: 0.0, upper: 0.3, max_velocity: 0.1 }\n  couplings:\n    lift: { follows: lift }\n";
    let r = err(&chain_spec(list).replace("urdf: arm.urdf\n", ""));
    assert_eq!(r.kinds(), [ErrorKind::ForbiddenKey], "{r}");
}

/// `type: continuous` as an override: a revolute joint with huge limits becomes a wrapping
/// joint without position bounds.
#[test]
fn an_override_makes_a_revolute_joint_continuous() {
    let chain = "  chain: { root: base_link, tip: tool }\n  position_bounds: true\n";
    let p = ok(&chain_spec(&format!(
        "{chain}  overrides:\n    elbow: {{ type: continuous, max_velocity: 0.9 }}\n"
    )));
    let elbow = &p.states[4];
    assert_eq!(elbow.kind, StateKind::Joint(JointType::Continuous));
    assert!(elbow.wraps && !elbow.bounded);
    assert_eq!((elbow.position_lower, elbow.position_upper), (f64::NEG_INFINITY, f64::INFINITY));
    assert_eq!(p.controls[3].upper, 0.9);
    // Limits beside it, a prismatic joint, and another type are errors.
    let r =
        err(&chain_spec(&format!("{chain}  overrides:\n    elbow: {{ type: continuous, lower: -1.0 }}\n")));
    assert_eq!(r.kinds(), [ErrorKind::ForbiddenKey], "{r}");
    let text = chain_spec(
        "  chain: { root: base_link, tip: finger }\n  overrides:\n    finger_joint: { type: continuous }\n",
    );
    let r = err(&text);
    assert_eq!(r.kinds(), [ErrorKind::InvalidValue], "{r}");
    assert!(r.to_string().contains("the prismatic joint `finger_joint` cannot be continuous"), "{r}");
    let r = err(&chain_spec(&format!("{chain}  overrides:\n    elbow: {{ type: continous }}\n")));
    assert_eq!(r.kinds(), [ErrorKind::InvalidValue], "{r}");
    assert!(r.diagnostics[0].hint.as_deref().is_some_and(|h| h.contains("continuous")), "{r}");
}

/// Omnidirectional limits per axis, each defaulting to `max_linear_velocity`.
#[test]
fn omnidirectional_limits_per_axis() {
    let joints = "joints:\n  list:\n    - { name: lift, type: prismatic, lower: 0.0, upper: 0.3, max_velocity: 0.1 }\n";
    let with_base = |base: &str| format!("robot: demo\nbase: {base}\n{joints}{TAIL}");
    let bounds =
        |p: &Problem| -> Vec<(f64, f64)> { p.controls[..3].iter().map(|c| (c.lower, c.upper)).collect() };
    let p = ok(&with_base("{ type: omnidirectional, max_vx: 0.4, max_vy: 0.2, max_angular_velocity: 1.0 }"));
    assert_eq!(bounds(&p), [(-0.4, 0.4), (-0.2, 0.2), (-1.0, 1.0)]);
    let p = ok(&with_base(
        "{ type: omnidirectional, max_linear_velocity: 0.5, max_vy: 0.2, max_angular_velocity: 1.0 }",
    ));
    assert_eq!(bounds(&p), [(-0.5, 0.5), (-0.2, 0.2), (-1.0, 1.0)]);
    // One axis alone needs the other's limit; a differential base has no vy.
    let r = err(&with_base("{ type: omnidirectional, max_vx: 0.4, max_angular_velocity: 1.0 }"));
    assert_eq!(r.kinds(), [ErrorKind::MissingKey], "{r}");
    assert!(
        r.diagnostics[0].hint.as_deref().is_some_and(|h| h.contains("both `max_vx` and `max_vy`")),
        "{r}"
    );
    let r = err(&with_base(
        "{ type: differential, max_linear_velocity: 0.5, max_vy: 0.2, max_angular_velocity: 1.0 }",
    ));
    assert_eq!(r.kinds(), [ErrorKind::ForbiddenKey], "{r}");
}

/// `max_speed` limits the omnidirectional base's speed norm; no other base reads it.
#[test]
fn omnidirectional_speed_norm() {
    let joints = "joints:\n  list:\n    - { name: lift, type: prismatic, lower: 0.0, upper: 0.3, max_velocity: 0.1 }\n";
    let with_base = |base: &str| format!("robot: demo\nbase: {base}\n{joints}{TAIL}");
    let omni =
        "{ type: omnidirectional, max_vx: 0.4, max_vy: 0.2, max_speed: 0.35, max_angular_velocity: 1.0 }";
    let p = ok(&with_base(omni));
    assert_eq!(p.max_speed, Some(0.35));
    // The box is unchanged by it.
    assert_eq!((p.controls[0].upper, p.controls[1].upper), (0.4, 0.2));
    let p = ok(&with_base(&omni.replace("max_speed: 0.35, ", "")));
    assert_eq!(p.max_speed, None);
    let r = err(&with_base(&omni.replace("0.35", "0.0")));
    assert_eq!(r.kinds(), [ErrorKind::OutOfRange], "{r}");
    let r = err(&with_base(&omni.replace("0.35", "fast")));
    assert_eq!(r.kinds(), [ErrorKind::WrongType], "{r}");
    let r = err(&with_base(
        "{ type: differential, max_linear_velocity: 0.5, max_speed: 0.4, max_angular_velocity: 1.0 }",
    ));
    assert_eq!(r.kinds(), [ErrorKind::ForbiddenKey], "{r}");
    assert!(r.to_string().contains("`max_speed` is only read for an omnidirectional base"), "{r}");
    let r = err(&with_base("{ type: fixed, max_speed: 0.4 }"));
    assert!(r.kinds().contains(&ErrorKind::ForbiddenKey), "{r}");
}

/// A clearance point with a radius is a footprint circle: it keeps clear at its radius.
#[test]
fn footprint_circles_carry_their_radius() {
    let text = chain_spec("  chain: { root: base_link, tip: tool }\n")
        + "obstacles:\n  count: 2\n  d_safe: 0.3\n  gamma: 0.3\n  cbf_stages: 3\n  slack_weight: 100.0\n  points:\n    - { name: front, x: 0.2, y: 0.0, radius: 0.35 }\n    - { name: rear, x: -0.2, y: 0.0 }\n";
    let p = ok(&text);
    let o = p.obstacles.as_ref().unwrap();
    assert_eq!(o.points[0].radius, Some(0.35));
    assert_eq!((o.points[0].clearance(o.d_safe), o.points[1].clearance(o.d_safe)), (0.35, 0.3));
    assert_eq!(o.points[0].location, PointLocation::BaseFrame { x: 0.2, y: 0.0 });
    let r = err(&text.replace("radius: 0.35", "radius: -0.1"));
    assert_eq!(r.kinds(), [ErrorKind::OutOfRange], "{r}");
}

/// `base.root_offset`: three numbers (m), `[0, 0, 0]` by default, for every base type; two
/// numbers are an error at the key's value.
#[test]
fn root_offset_is_three_numbers_in_the_base_frame() {
    let joints = "joints:\n  list:\n    - { name: lift, type: prismatic, lower: 0.0, upper: 0.3, max_velocity: 0.1 }\n";
    let with_base = |base: &str| format!("robot: demo\nbase: {base}\n{joints}{TAIL}");
    let p = ok(&with_base("{ type: differential, max_linear_velocity: 0.5, max_angular_velocity: 1.0, root_offset: [0.01, 0, 0.026] }"));
    assert_eq!(p.root_offset, [0.01, 0.0, 0.026]);
    let p = ok(&with_base("{ type: differential, max_linear_velocity: 0.5, max_angular_velocity: 1.0 }"));
    assert_eq!(p.root_offset, [0.0; 3]);
    let r = err(&with_base(
        "{ type: differential, max_linear_velocity: 0.5, max_angular_velocity: 1.0, root_offset: [0, 0.1] }",
    ));
    assert!(r.to_string().contains("`base.root_offset` has 2 numbers"), "{r}");
}
