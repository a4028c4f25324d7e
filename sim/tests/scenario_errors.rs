//! One test per kind of scenario error: located (line and column exactly), with what was
//! expected and a hint where the decoder promises one.

use std::path::PathBuf;

use mpc_sim::scenario::{
    Loc, Scenario, ScenarioError, SensorKind, SpecFacts, MAX_SCENARIO_BYTES, MAX_TARGETS,
};

fn decode(text: &str) -> Result<Scenario, ScenarioError> {
    Scenario::from_yaml(text, "s.yaml")
}

/// The error of `text`, asserted at `line:col` with `message` in its message.
fn error(text: &str, line: usize, col: usize, message: &str) -> ScenarioError {
    let e = decode(text).expect_err(text);
    assert_eq!((e.at.line, e.at.col), (line, col), "{text}\n{e}");
    assert!(e.message.contains(message), "{text}\n{e}\n(wanted `{message}`)");
    assert_eq!(e.path, PathBuf::from("s.yaml"));
    e
}

fn expected(e: &ScenarioError) -> &str {
    e.expected.as_deref().unwrap_or_else(|| panic!("no `expected`: {e}"))
}

fn hint(e: &ScenarioError) -> &str {
    e.hint.as_deref().unwrap_or_else(|| panic!("no hint: {e}"))
}

/// TIAGo whole body (generated/specs/tiago_wb.yaml), links written out from its URDF (a few).
fn tiago() -> SpecFacts {
    let mut names: Vec<String> = ["x", "y", "theta", "torso_lift_joint"].map(String::from).to_vec();
    names.extend((1..=7).map(|i| format!("arm_{i}_joint")));
    let links =
        ["base_footprint", "base_link", "torso_lift_link", "head_1_link", "head_2_link", "arm_tool_link"];
    SpecFacts {
        spec: "generated/specs/tiago_wb.yaml".into(),
        robot: "tiago_wb".into(),
        state_names: names,
        moving_base: true,
        end_effector: true,
        obstacle_dim: 3,
        links: links.map(String::from).to_vec(),
    }
}

/// The safe Fetch spec (generated/specs/fetch_safe.yaml): no URDF, no end effector, 2-D obstacles.
fn fetch() -> SpecFacts {
    let joints = ["torso_lift_joint", "shoulder_pan_joint", "wrist_roll_joint"];
    SpecFacts {
        spec: "generated/specs/fetch_safe.yaml".into(),
        robot: "fetch_safe".into(),
        state_names: ["x", "y", "theta"].iter().chain(&joints).map(|s| s.to_string()).collect(),
        moving_base: true,
        end_effector: false,
        obstacle_dim: 2,
        links: Vec::new(),
    }
}

fn check(text: &str, facts: &SpecFacts) -> Result<(), ScenarioError> {
    decode(text).unwrap_or_else(|e| panic!("{text}\n{e}")).check(facts)
}

fn check_error(text: &str, facts: &SpecFacts, line: usize, col: usize, message: &str) -> ScenarioError {
    let e = check(text, facts).expect_err(text);
    assert_eq!((e.at.line, e.at.col), (line, col), "{text}\n{e}");
    assert!(e.message.contains(message), "{text}\n{e}\n(wanted `{message}`)");
    e
}

#[test]
fn a_minimal_scenario_decodes_with_the_defaults() {
    let s = decode("duration: 10\n").unwrap();
    assert_eq!(s.duration, 10.0);
    assert_eq!((s.seed, s.compare, s.base_goal, s.targets.len()), (0, None, None, 0));
    assert_eq!(s.sensor.kind, SensorKind::Lidar2d);
    assert_eq!(s.sensor.at, Loc { line: 1, col: 1 });
    assert_eq!(s.reference.base_speed, None);
    // Nulls are empty sections.
    let s = decode("world:\nstart:\ntargets:\nduration: 1\n").unwrap();
    assert!(s.start.is_empty() && s.targets.is_empty() && s.world.walls.is_empty());
    // A flow mapping at the top, quoted keys, an alias.
    let s = decode("{\"duration\": 2, seed: 0x10, start: &s { x: 1 }, reference: { joints: *s } }").unwrap();
    assert_eq!((s.duration, s.seed, s.reference.joints[0].value.1), (2.0, 16, 1.0));
    assert_eq!(decode("duration: 1\nseed: 18446744073709551615\n").unwrap().seed, u64::MAX);
}

#[test]
fn an_unknown_key_is_located_with_did_you_mean() {
    let e = error(
        "duration: 15\ntargets:\n  - position: [1, 2, 3]\n    tolrance: 0.1\n",
        4,
        5,
        "unknown key `tolrance`",
    );
    assert!(e.message.contains("in `targets[0]`"), "{e}");
    assert_eq!(expected(&e), "one of position, orientation, tolerance, hold");
    assert_eq!(hint(&e), "did you mean `tolerance`?");
    let e = error("duraton: 15\n", 1, 1, "unknown key `duraton`");
    assert_eq!(hint(&e), "did you mean `duration`?");
    assert!(
        expected(&e).contains("world, start, targets, base_goal, reference, sensor, duration, seed, compare")
    );
    let e = error("duration: 1\nsensor: { type: lidar_2d, rnage: 5 }\n", 2, 27, "unknown key `rnage`");
    assert_eq!(hint(&e), "did you mean `range`?");
    // `rate` is two edits from `range` and three characters shorter than `rate_hz`.
    assert_eq!(error("duration: 1\nsensor: { type: lidar_2d, rate: 5 }\n", 2, 27, "unknown key").hint, None);
    // Inside the world: the world's keys, located in the scenario file.
    let e = error("duration: 1\nworld:\n  wals: []\n", 3, 3, "world: unknown key `wals`");
    assert_eq!((expected(&e), hint(&e)), ("walls, wall_height, boxes", "did you mean `walls`?"));
    // No suggestion when nothing is close.
    assert_eq!(error("duration: 1\nvelocity: 1\n", 2, 1, "unknown key").hint, None);
}

#[test]
fn a_duplicate_key_is_located_at_the_second() {
    let e = error("duration: 15\nseed: 1\nseed: 2\n", 3, 1, "duplicate key `seed`");
    assert_eq!(hint(&e), "the first `seed` is at line 2");
    error("duration: 1\nstart: { x: 1, x: 2 }\n", 2, 16, "duplicate key `x` in `start`");
    error("duration: 1\nworld:\n  walls: []\n  walls: []\n", 4, 3, "world: duplicate key `walls`");
}

#[test]
fn a_wrong_type_is_located_at_the_value() {
    let e = error("duration: fast\n", 1, 11, "`duration` must be a number, not `fast`");
    assert_eq!(expected(&e), "a number in (0, 3600] (s)");
    let e = error("duration: \"15\"\n", 1, 11, "must be a number");
    assert_eq!(hint(&e), "write it without quotes: 15");
    let e = error(
        "duration: 1\ntargets:\n  - { position: { x: 1 } }\n",
        3,
        17,
        "`targets[0].position` must be a list",
    );
    assert!(expected(&e).contains("[x, y, z]"), "{e}");
    error("duration: 1\ntargets: { position: [1, 2, 3] }\n", 2, 10, "`targets` must be a list");
    error("duration: 1\nsensor: lidar_2d\n", 2, 9, "`sensor` must be a mapping");
    error("- duration: 1\n", 1, 1, "a scenario is a mapping of keys");
    error("duration: 1\nseed: 1.5\n", 2, 7, "`seed` must be an integer");
    error("duration: 1\nstart: { x: [1] }\n", 2, 13, "`start.x` must be a number");
}

#[test]
fn a_number_out_of_range_is_located_with_the_range() {
    let e =
        error("duration: 15\ntargets:\n  - { position: [0, 0, 1], tolerance: 2 }\n", 3, 39, "out of range");
    assert_eq!(expected(&e), "a number in (0, 1] (m)");
    let e = error("duration: 0\n", 1, 11, "`duration` is `0`, out of range");
    assert_eq!(expected(&e), "a number in (0, 3600] (s)");
    error("duration: 3601\n", 1, 11, "out of range");
    let e = error("duration: 1\nreference: { base_speed: 11 }\n", 2, 26, "`reference.base_speed` is `11`");
    assert_eq!(expected(&e), "a number in (0, 10] (m/s)");
    error("duration: 1\ntargets: [{ position: [0, 0, 0], hold: -1 }]\n", 2, 40, "`targets[0].hold`");
    error("duration: 1\nsensor: { type: lidar_2d, noise: 2 }\n", 2, 34, "`sensor.noise`");
    error("duration: 1\nsensor: { type: lidar_2d, rate_hz: 0 }\n", 2, 36, "`sensor.rate_hz`");
    let e = error(
        "duration: 1\nsensor: { type: depth_camera, fov_deg: [180, 45] }\n",
        2,
        41,
        "`sensor.fov_deg[0]`",
    );
    assert_eq!(expected(&e), "a number in (0, 180) (degrees)");
    error("duration: 1\nsensor: { type: lidar_2d, fov_deg: [361] }\n", 2, 37, "`sensor.fov_deg[0]`");
    let e = error("duration: 1\nsensor: { type: lidar_2d, fov_deg: [270, 10] }\n", 2, 42, "must be 0");
    assert!(hint(&e).contains("depth_camera"), "{e}");
    error("duration: 1\nseed: -1\n", 2, 7, "`seed` is `-1`, out of range");
    error("duration: 1\nseed: 18446744073709551616\n", 2, 7, "out of range");
    let e = error(
        "duration: 1\nworld:\n  boxes:\n    - { x: [1, 0], y: [0, 1] }\n",
        4,
        7,
        "world.boxes[0]: each range",
    );
    assert_eq!(expected(&e), "[min, max] with min < max");
}

#[test]
fn a_non_finite_number_is_located() {
    let e = error("duration: .inf\n", 1, 11, "`duration` is not finite: `.inf`");
    assert_eq!(expected(&e), "a number in (0, 3600] (s)");
    error("duration: 15\nsensor: { type: lidar_2d, range: .nan }\n", 2, 34, "`sensor.range` is not finite");
    error("duration: 1\nstart: { x: nan }\n", 2, 13, "`start.x` is not finite");
    error("duration: 1\nbase_goal: { x: 1e999, y: 0 }\n", 2, 17, "`base_goal.x` is not finite");
    error(
        "duration: 1\ntargets: [{ position: [0, -.inf, 0] }]\n",
        2,
        27,
        "`targets[0].position[1]` is not finite",
    );
    error("duration: 1\nworld:\n  walls: [[0, 0, .inf, 1]]\n", 3, 18, "world.walls[0][2]: not finite");
}

#[test]
fn a_missing_duration_is_located_at_the_file() {
    let e = error("seed: 1\n", 1, 1, "missing `duration`");
    assert!(expected(&e).contains("(0, 3600]"), "{e}");
    assert_eq!(hint(&e), "add a line `duration: 15`");
    error("", 1, 1, "missing `duration`");
    error("# only a comment\n", 1, 1, "missing `duration`");
    error("\n\nseed: 1\n", 3, 1, "missing `duration`");
}

#[test]
fn a_missing_position_is_located_at_the_target() {
    let e = error("duration: 15\ntargets:\n  - { tolerance: 0.1 }\n", 3, 5, "`targets[0]` has no `position`");
    assert_eq!(expected(&e), "position: [x, y, z] (m, in the map frame)");
    error(
        "duration: 15\ntargets:\n  - position: [1, 2, 3]\n  - hold: 1\n",
        4,
        5,
        "`targets[1]` has no `position`",
    );
    error("duration: 1\nbase_goal: { y: 1 }\n", 2, 12, "`base_goal` has no `x`");
    error("duration: 1\nsensor: { link: base_link }\n", 2, 9, "`sensor` has no `type`");
}

#[test]
fn a_quaternion_off_its_norm_is_refused_and_a_near_one_normalized() {
    let e = error(
        "duration: 15\ntargets:\n  - position: [1, 2, 3]\n    orientation: [1, 0, 0, 0.1]\n",
        4,
        18,
        "`targets[0].orientation` has norm 1.004988, not 1",
    );
    assert_eq!(expected(&e), "a unit quaternion [w, x, y, z] (norm within 1e-6 of 1)");
    assert_eq!(hint(&e), "normalized, it is [0.995037, 0, 0, 0.099504]");
    let e = error(
        "duration: 1\ntargets: [{ position: [0, 0, 0], orientation: [0, 0, 0, 0] }]\n",
        2,
        47,
        "norm 0",
    );
    assert!(hint(&e).contains("identity"), "{e}");
    error(
        "duration: 1\ntargets: [{ position: [0, 0, 0], orientation: [1, 0, 0] }]\n",
        2,
        47,
        "has 3 numbers, not 4",
    );
    let s = decode("duration: 1\ntargets: [{ position: [0, 0, 0], orientation: [0, 1.0000005, 0, 0] }]\n")
        .unwrap();
    assert_eq!(s.targets[0].orientation, Some([0.0, 1.0, 0.0, 0.0]));
}

#[test]
fn base_speed_and_motion_time_together_are_refused() {
    let e = error(
        "duration: 15\nreference: { base_speed: 0.3, motion_time: 12 }\n",
        2,
        31,
        "`reference` has both `base_speed` and `motion_time`",
    );
    assert_eq!(expected(&e), "one of base_speed (m/s) or motion_time (s)");
    assert!(hint(&e).starts_with("keep one"), "{e}");
    error("duration: 15\nreference:\n  motion_time: 12\n  joints: {}\n  base_speed: 1\n", 5, 3, "both");
}

#[test]
fn an_unknown_sensor_type_is_located_at_the_value() {
    let e = error(
        "duration: 15\nsensor:\n  type: lidar2d\n",
        3,
        9,
        "`sensor.type` is `lidar2d`, not one of lidar_2d, depth_camera",
    );
    assert_eq!(expected(&e), "lidar_2d or depth_camera");
    assert_eq!(hint(&e), "did you mean `lidar_2d`?");
    assert_eq!(error("duration: 1\nsensor: { type: sonar }\n", 2, 17, "`sensor.type`").hint, None);
    error("duration: 1\ncompare: drive_and_reach\n", 2, 10, "`compare` is `drive_and_reach`");
}

#[test]
fn a_bad_resolution_is_located() {
    let e = error(
        "duration: 15\nsensor: { type: depth_camera, resolution: [1024, 1024] }\n",
        2,
        43,
        "`sensor.resolution` is 1024 x 1024 = 1048576 rays, more than 65536",
    );
    assert_eq!(expected(&e), "[w, h], each in 1..=1024, w h <= 65536");
    error(
        "duration: 1\nsensor: { type: depth_camera, resolution: [0, 48] }\n",
        2,
        44,
        "`sensor.resolution[0]` is `0`",
    );
    error(
        "duration: 1\nsensor: { type: depth_camera, resolution: [64, 2048] }\n",
        2,
        48,
        "`sensor.resolution[1]`",
    );
    error(
        "duration: 1\nsensor: { type: depth_camera, resolution: [64.0, 48] }\n",
        2,
        44,
        "must be an integer",
    );
    error("duration: 1\nsensor: { type: depth_camera, resolution: [64] }\n", 2, 43, "has 1 numbers, not 2");
    let e =
        error("duration: 1\nsensor: { type: lidar_2d, resolution: [64, 48] }\n", 2, 27, "a depth_camera key");
    assert!(hint(&e).contains("0.33°"), "{e}");
    let s = decode("duration: 1\nsensor: { type: depth_camera, resolution: [256, 256] }\n").unwrap();
    assert_eq!(s.sensor.resolution, [256, 256]);
}

#[test]
fn a_second_document_is_refused() {
    let e = error("duration: 15\n---\nduration: 16\n", 3, 1, "a second YAML document");
    assert!(hint(&e).contains("---"), "{e}");
    error("duration: 15\n--- 3\n", 2, 5, "a second YAML document");
}

#[test]
fn too_many_targets_are_refused_at_the_list() {
    let one = "  - { position: [1, 0, 1] }\n";
    let text = format!("duration: 1\ntargets:\n{}", one.repeat(MAX_TARGETS + 1));
    let e = error(&text, 3, 3, "`targets` has 1001 targets, more than 1000");
    assert_eq!(expected(&e), "at most 1000 targets");
    let text = format!("duration: 1\ntargets:\n{}", one.repeat(MAX_TARGETS));
    assert_eq!(decode(&text).unwrap().targets.len(), MAX_TARGETS);
    let s = decode("targets: [{ position: [1, 0, 1] }]\nduration: 1\ncompare: drive_then_reach\n").unwrap();
    assert_eq!(s.compare, Some(mpc_sim::scenario::Compare::DriveThenReach));
    error("duration: 1\ncompare: drive_then_reach\n", 2, 10, "`compare: drive_then_reach` needs `targets`");
}

#[test]
fn targets_for_a_spec_without_an_end_effector_are_refused_at_the_first() {
    let text = "duration: 15\nbase_goal: { x: 1, y: 0 }\ntargets:\n  - { position: [1, 0, 1] }\n  - { position: [2, 0, 1] }\n";
    let e = check_error(text, &fetch(), 4, 5, "the spec `fetch_safe` has no end_effector");
    assert!(hint(&e).contains("add an `end_effector` section to generated/specs/fetch_safe.yaml"), "{e}");
    assert!(check(text, &tiago()).is_ok());
}

#[test]
fn a_start_name_that_is_not_a_state_is_refused_at_the_name() {
    let text =
        "duration: 15\nbase_goal: { x: 1, y: 0 }\nstart:\n  torso_lift_joint: 0.1\n  arm_8_joint: 0.1\n";
    let e = check_error(text, &tiago(), 5, 3, "`arm_8_joint` is not a state of the spec `tiago_wb`");
    assert_eq!(hint(&e), "did you mean `arm_7_joint`?");
    assert!(expected(&e).starts_with("a state name: x, y, theta, torso_lift_joint, arm_1_joint"), "{e}");
    let e = check_error(
        "duration: 1\nbase_goal: { x: 1, y: 0 }\nreference: { joints: { x: 1 } }\n",
        &tiago(),
        3,
        24,
        "`x` is a base state",
    );
    assert_eq!(hint(&e), "the base's goal is `base_goal`");
    check_error(
        "duration: 1\nbase_goal: { x: 1, y: 0 }\nreference:\n  joints: { torso: 1 }\n",
        &tiago(),
        4,
        13,
        "not a joint state",
    );
}

#[test]
fn a_sensor_link_the_urdf_lacks_is_refused_at_the_link() {
    let text = "duration: 15\nbase_goal: { x: 1, y: 0 }\nsensor: { type: depth_camera, link: head_2_lnk }\n";
    let e =
        check_error(text, &tiago(), 3, 37, "`head_2_lnk` is not a link of the URDF of the spec `tiago_wb`");
    assert_eq!(hint(&e), "did you mean `head_2_link`?");
    assert!(expected(&e).contains("head_1_link, head_2_link"), "{e}");
    let ok = "duration: 15\nbase_goal: { x: 1, y: 0 }\nsensor: { type: depth_camera, link: head_2_link }\n";
    assert!(check(ok, &tiago()).is_ok());
    // No URDF: no link at all.
    let e = check_error(
        "duration: 1\nbase_goal: { x: 1, y: 0 }\nsensor: { type: lidar_2d, link: base_link }\n",
        &fetch(),
        3,
        33,
        "names no URDF",
    );
    assert!(hint(&e).contains("leave out `link`"), "{e}");
}

#[test]
fn a_depth_camera_on_a_2d_spec_is_refused_at_the_sensor() {
    let text = "duration: 15\nbase_goal: { x: 1, y: 0 }\nsensor:\n  type: depth_camera\n";
    let e = check_error(text, &fetch(), 4, 3, "a depth_camera needs 3-D obstacle points");
    assert!(e.message.contains("obstacles.dimension 2"), "{e}");
    assert!(hint(&e).contains("lidar_2d"), "{e}");
    assert!(check(text, &tiago()).is_ok());
    assert!(check("duration: 1\nbase_goal: { x: 1, y: 0 }\nsensor: { type: lidar_2d }\n", &tiago()).is_ok());
}

#[test]
fn the_other_checks_against_the_spec() {
    // A spec without obstacles takes no sensor section, and is fine without one.
    let bare = SpecFacts { obstacle_dim: 0, ..fetch() };
    check_error(
        "duration: 1\nbase_goal: { x: 1, y: 0 }\nsensor: { type: lidar_2d }\n",
        &bare,
        3,
        9,
        "has no obstacles",
    );
    assert!(check("duration: 1\nbase_goal: { x: 1, y: 0 }\n", &bare).is_ok());
    // A moving base needs somewhere to go.
    let e = check_error("duration: 1\n", &fetch(), 1, 1, "gives it nowhere to go");
    assert_eq!(expected(&e), "a `base_goal` or `targets`");
    // A fixed base takes no base goal and no comparison.
    let panda = SpecFacts {
        robot: "panda".into(),
        state_names: (1..=7).map(|i| format!("panda_joint{i}")).collect(),
        moving_base: false,
        ..tiago()
    };
    check_error("duration: 1\nbase_goal: { x: 1, y: 0 }\n", &panda, 2, 12, "has a fixed base");
    assert!(check("duration: 1\n", &panda).is_ok());
    let text = "duration: 1\ntargets: [{ position: [0.5, 0, 0.5] }]\ncompare: drive_then_reach\n";
    check_error(text, &panda, 2, 11, "`compare: drive_then_reach` needs a moving base");
    assert!(check(text, &tiago()).is_ok());
}

#[test]
fn load_reads_regular_utf8_files_within_the_cap() {
    let dir = std::env::temp_dir().join(format!("mpc-sim-scenario-errors-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("good.yaml");
    std::fs::write(&good, "duration: 3\n").unwrap();
    let s = Scenario::load(&good).unwrap();
    assert_eq!((s.duration, s.path.clone()), (3.0, good.clone()));
    let bad = dir.join("latin1.yaml");
    std::fs::write(&bad, b"duration: 3\nseed: 1 # \xe9\n").unwrap();
    let e = Scenario::load(&bad).unwrap_err();
    assert_eq!((e.at.line, e.at.col, e.path.clone()), (2, 11, bad.clone()));
    assert!(e.message.contains("not UTF-8 (byte 22)"), "{e}");
    let e = Scenario::load(&dir).unwrap_err();
    assert!(e.message.contains("not a regular file") && e.at == Loc { line: 1, col: 1 }, "{e}");
    let big = dir.join("big.yaml");
    std::fs::write(&big, format!("duration: 1\n# {}\n", "x".repeat(MAX_SCENARIO_BYTES as usize))).unwrap();
    assert!(Scenario::load(&big).unwrap_err().message.contains("larger than"));
    assert!(Scenario::load(dir.join("missing.yaml")).unwrap_err().message.contains("cannot read"));
    let e = Scenario::load(&bad).unwrap_err().to_string();
    assert!(e.starts_with("error: not UTF-8") && e.contains("latin1.yaml:2:11"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_yaml_caps_hold() {
    let mut text = String::from(
        "duration: 1\nstart: &a { x: 1, y: 2, theta: 3, a: 4, b: 5, c: 6, d: 7, e: 8, f: 9, g: 10 }\n",
    );
    let names = ["a", "b", "c", "d", "e", "f", "g"];
    text.push_str("targets:\n");
    for (i, w) in names.windows(2).enumerate() {
        let refs = vec![format!("*{}", w[0]); 10].join(", ");
        text.push_str(&format!("  - &{} [{refs}]\n", w[1]));
        let _ = i;
    }
    let e = decode(&text).unwrap_err();
    assert!(e.message.contains("more than 100000 YAML nodes"), "{e}");
    assert!(e.at.line >= 3, "{e}");
    // 40 levels: the decoder's cap (the top mapping and 31 lists fit: the 32nd `[`, column 8 + 31);
    // 1,000: the parser's own.
    let deep = format!("duration: 1\nstart: {}{}\n", "[".repeat(40), "]".repeat(40));
    error(&deep, 2, 39, "lists and mappings nested deeper than 32");
    let deep = format!("duration: 1\nstart: {}{}\n", "[".repeat(1000), "]".repeat(1000));
    let e = decode(&deep).unwrap_err();
    assert!(e.at.line == 2 && e.at.col > 8, "{e}");
    error("duration: [1\n", 2, 1, "");
}
