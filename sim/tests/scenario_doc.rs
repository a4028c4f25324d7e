//! docs/scenarios.md against the decoder: every `yaml` block decodes, every example passes
//! `check` against the spec its first line names, the TIAGo and Fetch examples are today's
//! scenarios (`mpc_sim::reach`, `mpc_sim::plan`, `mpc_sim::run`), every key of the decoder has a
//! row in the doc, and the error the doc shows is the decoder's output.

mod scenario_facts;

use mpc_sim::camera::CameraConfig;
use mpc_sim::lidar::LidarConfig;
use mpc_sim::plan::{Plan, REACH, TUCKED};
use mpc_sim::reach::{ReachConfig, REACH_WORLD_YAML};
use mpc_sim::run::SimConfig;
use mpc_sim::scenario::{Compare, Scenario, SensorKind};
use mpc_sim::world::World;

use scenario_facts::{blocks, facts, spec_of, DOC};

fn example(spec: &str) -> Scenario {
    let (line, text) = blocks(DOC, "yaml")
        .into_iter()
        .find(|(_, t)| spec_of(t).as_deref() == Some(spec))
        .unwrap_or_else(|| panic!("no example for {spec}"));
    Scenario::from_yaml(&text, format!("docs/scenarios.md:{line}")).unwrap()
}

#[test]
fn the_facts_are_the_specs() {
    // By hand from generated/specs/tiago_wb.yaml (the chain base_footprint -> arm_tool_link) and
    // fetch_safe.yaml (joints.list).
    let tiago = facts("tiago_wb");
    let mut names = vec!["x", "y", "theta", "torso_lift_joint"];
    let arm: Vec<String> = (1..=7).map(|i| format!("arm_{i}_joint")).collect();
    names.extend(arm.iter().map(String::as_str));
    assert_eq!(tiago.state_names, names);
    assert!(tiago.moving_base && tiago.end_effector && tiago.obstacle_dim == 3);
    for link in
        ["base_footprint", "arm_tool_link", "gripper_grasping_frame", "head_2_link", "base_laser_link"]
    {
        assert!(tiago.links.iter().any(|l| l == link), "{link}");
    }
    assert_eq!(tiago.links.len(), 54);
    let fetch = facts("fetch_safe");
    let joints = [
        "torso_lift_joint",
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "upperarm_roll_joint",
        "elbow_flex_joint",
        "forearm_roll_joint",
        "wrist_flex_joint",
        "wrist_roll_joint",
    ];
    assert_eq!(fetch.state_names[3..], joints);
    let text = std::fs::read_to_string(&fetch.spec).unwrap();
    for j in joints {
        assert!(text.contains(&format!("name: {j},")), "{j} in fetch_safe.yaml");
    }
    assert!(fetch.moving_base && !fetch.end_effector && fetch.obstacle_dim == 2 && fetch.links.is_empty());
}

#[test]
fn every_yaml_block_of_the_doc_decodes_and_every_example_checks() {
    let all = blocks(DOC, "yaml");
    assert_eq!(all.len(), 4, "the four examples");
    let mut specs = Vec::new();
    for (line, text) in &all {
        let s = Scenario::from_yaml(text, format!("docs/scenarios.md:{line}"))
            .unwrap_or_else(|e| panic!("the block at line {line} does not decode:\n{e}"));
        let spec = spec_of(text).unwrap_or_else(|| panic!("the block at line {line} names no spec"));
        let f = facts(&spec);
        s.check(&f).unwrap_or_else(|e| panic!("the block at line {line} fails against {spec}:\n{e}"));
        specs.push(spec);
    }
    assert_eq!(specs, ["stretch", "hsrb", "tiago_wb", "fetch_safe"]);

    let stretch = example("stretch");
    assert_eq!(stretch.sensor.kind, SensorKind::Lidar2d);
    assert_eq!(stretch.sensor.link.as_ref().unwrap().value, "laser");
    assert_eq!((stretch.sensor.rate_hz, stretch.sensor.range), (10.0, 12.0));
    assert_eq!(stretch.base_goal.unwrap().x, 4.0);
    let hsrb = example("hsrb");
    assert_eq!(hsrb.targets.len(), 2);
    assert_eq!((hsrb.targets[0].tolerance, hsrb.targets[0].hold), (0.02, 0.5));
    assert_eq!((hsrb.targets[1].tolerance, hsrb.targets[1].hold), (0.03, 1.0));
    assert_eq!(hsrb.sensor.kind, SensorKind::DepthCamera);
    assert_eq!(hsrb.sensor.resolution, [80, 60]);
    assert_eq!(hsrb.sensor.link.as_ref().unwrap().value, "head_tilt_link");
}

#[test]
fn the_tiago_example_is_the_reach_scenario() {
    let s = example("tiago_wb");
    let c = ReachConfig::tiago();
    assert_eq!(s.world, World::from_yaml(REACH_WORLD_YAML).unwrap());
    let names = &facts("tiago_wb").state_names[3..];
    let start: Vec<(String, f64)> = s.start.iter().map(|a| a.value.clone()).collect();
    let home: Vec<(String, f64)> = names.iter().cloned().zip(c.home.iter().copied()).collect();
    assert_eq!(start, home);
    assert_eq!(s.targets.len(), 1);
    assert_eq!(s.targets[0].position, c.target);
    assert_eq!(s.targets[0].orientation, Some(c.quaternion));
    let goal = s.base_goal.unwrap();
    assert_eq!([goal.x, goal.y, goal.theta], [c.base_stop, 0.0, 0.0]);
    assert_eq!(s.reference.base_speed, Some(c.base_speed));
    assert_eq!(s.reference.motion_time, None);
    let cam = CameraConfig::default();
    assert_eq!(s.sensor.kind, SensorKind::DepthCamera);
    assert_eq!(s.sensor.link, None);
    assert_eq!(s.sensor.offset, cam.mount);
    assert_eq!(s.sensor.rpy, [0.0, cam.pitch, 0.0]);
    assert_eq!((s.sensor.range, s.sensor.noise), (cam.range_max, cam.noise_std));
    assert_eq!(s.sensor.fov_deg, [58.0, 45.0]);
    assert_eq!(s.sensor.resolution, [cam.cols, cam.rows]);
    // Perception every 2 steps of 0.1 s, 150 steps.
    assert_eq!(s.sensor.rate_hz, 1.0 / (c.perception_every as f64 * 0.1));
    assert_eq!(s.duration, c.steps as f64 * 0.1);
    assert_eq!(s.seed, c.seed);
    assert_eq!(s.compare, Some(Compare::DriveThenReach));
}

#[test]
fn the_fetch_example_is_the_demo() {
    let s = example("fetch_safe");
    let (plan, sim) = (Plan::default(), SimConfig::default());
    assert_eq!(s.world, World::default_world());
    let arm = &facts("fetch_safe").state_names[4..];
    let start: Vec<(String, f64)> = s.start.iter().map(|a| a.value.clone()).collect();
    let tucked: Vec<(String, f64)> = arm.iter().cloned().zip(TUCKED).collect();
    assert_eq!(start, tucked);
    let goal = s.base_goal.unwrap();
    assert_eq!([goal.x, goal.y, goal.theta], [plan.travel, 0.0, 0.0]);
    assert_eq!(s.reference.base_speed, None);
    assert_eq!(s.reference.motion_time, Some(plan.motion_time));
    let joints: Vec<(String, f64)> = s.reference.joints.iter().map(|a| a.value.clone()).collect();
    let mut goal_joints = vec![("torso_lift_joint".to_string(), plan.torso_rise)];
    goal_joints.extend(arm.iter().cloned().zip(REACH));
    assert_eq!(joints, goal_joints);
    assert!(s.targets.is_empty());
    let lidar = LidarConfig::default();
    assert_eq!(s.sensor.kind, SensorKind::Lidar2d);
    assert_eq!(s.sensor.link, None);
    assert_eq!(s.sensor.offset, [0.0, 0.0, lidar.height]);
    assert_eq!(s.sensor.rpy, [0.0; 3]);
    assert_eq!((s.sensor.range, s.sensor.noise), (lidar.range_max, lidar.noise_std));
    assert_eq!(s.sensor.fov_deg, [270.0, 0.0]);
    assert_eq!(s.sensor.resolution, [819, 1], "270° at 0.33°: the LIDAR's 819 beams");
    assert_eq!(s.sensor.rate_hz, 1.0 / (sim.perception_every as f64 * 0.1));
    assert_eq!(s.duration, sim.duration);
    assert_eq!(s.seed, sim.seed);
    assert_eq!(s.compare, None);
}

/// The `expected` of an unknown key in a section: the decoder's list of its keys.
fn keys_of(text: &str) -> Vec<String> {
    let e = Scenario::from_yaml(text, "keys.yaml").unwrap_err();
    let list = e.expected.unwrap();
    let list = list.strip_prefix("one of ").unwrap_or(&list).to_string();
    list.split(", ").map(str::to_string).collect()
}

#[test]
fn every_key_of_the_decoder_has_a_row_in_the_doc() {
    let sections = [
        "bogus_key: 1\n",
        "duration: 1\ntargets: [{ bogus_key: 1 }]\n",
        "duration: 1\nbase_goal: { bogus_key: 1 }\n",
        "duration: 1\nreference: { bogus_key: 1 }\n",
        "duration: 1\nsensor: { bogus_key: 1 }\n",
        "duration: 1\nworld: { bogus_key: 1 }\n",
    ];
    let mut n = 0;
    for text in sections {
        let keys = keys_of(text);
        assert!(keys.len() >= 3, "{text}: {keys:?}");
        for k in keys {
            assert!(DOC.contains(&format!("| `{k}` |")), "`{k}` has no row in docs/scenarios.md");
            n += 1;
        }
    }
    assert_eq!(n, 9 + 4 + 3 + 3 + 9 + 3);
}

#[test]
fn the_error_the_doc_shows_is_the_decoders() {
    let errors = &DOC[DOC.find("\n## Errors").expect("an Errors section")..];
    let texts = blocks(errors, "text");
    assert!(texts.len() >= 2, "the input and the error");
    let e = Scenario::from_yaml(&texts[0].1, "reach.yaml").unwrap_err();
    assert_eq!(e.to_string(), texts[1].1.trim_end(), "docs/scenarios.md shows another error");
    assert_eq!((e.at.line, e.at.col), (3, 35));
}
