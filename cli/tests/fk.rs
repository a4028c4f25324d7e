//! `mpc fk`: the link poses it prints, checked against an independent forward kinematics written
//! here from `urdf_rs` and nalgebra, and its errors; and `mpc solve --mu-strategy` (the binary's
//! newest flags share these helpers).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use serde_json::Value;
use urdf_rs::JointType;

const TIAGO_STATE: &str = "0,0,0,0.2,0.2,-1.0,-0.2,1.9,-1.57,1.2,0";
const TIAGO_LINKS: [&str; 5] =
    ["gripper_grasping_frame", "arm_3_link", "arm_4_link", "arm_6_link", "gripper_link"];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn spec(name: &str) -> PathBuf {
    root().join("generated/specs").join(name)
}

fn mpc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mpc")).args(args).current_dir(root()).output().expect("run mpc")
}

fn fk(spec_file: &str, state: &str, json: bool) -> Output {
    let s = spec(spec_file);
    let mut args = vec!["fk", "--spec", s.to_str().unwrap(), "--state", state];
    if json {
        args.push("--json");
    }
    mpc(&args)
}

/// `mpc fk --json`, parsed; panics with its stderr if it failed.
fn fk_json(spec_file: &str, state: &str) -> Value {
    let out = fk(spec_file, state, true);
    assert!(out.status.success(), "mpc fk failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("mpc fk --json prints JSON")
}

fn array<const N: usize>(v: &Value) -> [f64; N] {
    let a = v.as_array().unwrap_or_else(|| panic!("not an array: {v}"));
    assert_eq!(a.len(), N, "{v}");
    std::array::from_fn(|i| a[i].as_f64().expect("a number"))
}

fn state_of(s: &str) -> Vec<f64> {
    s.split(',').map(|v| v.parse().unwrap()).collect()
}

/// An independent forward kinematics: the pose of `link` in the frame of `root_link`, with the
/// joints at `q` (by name; mimic joints follow their leaders, absent joints are at 0).
fn reference(urdf: &Path, root_link: &str, link: &str, q: &HashMap<String, f64>) -> Isometry3<f64> {
    let robot = urdf_rs::read_file(urdf).expect("the URDF parses");
    let value = |name: &str| -> f64 {
        let (mut mult, mut off, mut at) = (1.0, 0.0, name.to_string());
        loop {
            let j = robot.joints.iter().find(|j| j.name == at).expect("a joint");
            match &j.mimic {
                None => return mult * q.get(&at).copied().unwrap_or(0.0) + off,
                Some(m) => {
                    off += mult * m.offset.unwrap_or(0.0);
                    mult *= m.multiplier.unwrap_or(1.0);
                    at = m.joint.clone();
                }
            }
        }
    };
    let mut pose = Isometry3::identity();
    let mut at = link.to_string();
    while at != root_link {
        let j = robot
            .joints
            .iter()
            .find(|j| j.child.link == at)
            .unwrap_or_else(|| panic!("`{at}` has no parent"));
        let [x, y, z] = *j.origin.xyz;
        let [r, p, yaw] = *j.origin.rpy;
        let origin =
            Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::from_euler_angles(r, p, yaw));
        let [ax, ay, az] = *j.axis.xyz;
        let axis = Unit::new_normalize(Vector3::new(ax, ay, az));
        let motion = match j.joint_type {
            JointType::Revolute | JointType::Continuous => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&axis, value(&j.name)),
            ),
            JointType::Prismatic => Isometry3::from_parts(
                Translation3::from(axis.into_inner() * value(&j.name)),
                UnitQuaternion::identity(),
            ),
            _ => Isometry3::identity(),
        };
        pose = origin * motion * pose;
        at = j.parent.link.clone();
    }
    pose
}

/// The reference pose of `link` in the map frame for a spec's state: a planar base pose from the
/// states `x, y, theta` (if present) times the URDF's chain.
fn expected(urdf: &str, root_link: &str, link: &str, names: &[String], state: &[f64]) -> Isometry3<f64> {
    expected_with(urdf, root_link, link, names, state, &[])
}

/// [`expected`], with joints that the spec couples to a state (`joints.couplings`): each
/// `(follower, leader)` moves as its leader (multiplier 1, offset 0).
fn expected_with(
    urdf: &str,
    root_link: &str,
    link: &str,
    names: &[String],
    state: &[f64],
    coupled: &[(&str, &str)],
) -> Isometry3<f64> {
    let mut q: HashMap<String, f64> = names.iter().cloned().zip(state.iter().copied()).collect();
    for (follower, leader) in coupled {
        q.insert(follower.to_string(), q[*leader]);
    }
    let base = match (q.get("x"), q.get("y"), q.get("theta")) {
        (Some(&x), Some(&y), Some(&th)) => {
            Isometry3::new(Vector3::new(x, y, 0.0), Vector3::new(0.0, 0.0, th))
        }
        _ => Isometry3::identity(),
    };
    base * reference(&root().join(urdf), root_link, link, &q)
}

fn state_names(json: &Value) -> Vec<String> {
    json["state_names"]
        .as_array()
        .expect("state_names")
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect()
}

/// Every link's position and orientation in `json` matches the reference to 1e-9.
fn check_links(json: &Value, urdf: &str, root_link: &str, state: &[f64]) -> usize {
    check_links_with(json, urdf, root_link, state, &[])
}

/// [`check_links`] with coupled joints (see [`expected_with`]).
fn check_links_with(
    json: &Value,
    urdf: &str,
    root_link: &str,
    state: &[f64],
    coupled: &[(&str, &str)],
) -> usize {
    let names = state_names(json);
    let links = json["links"].as_object().expect("links");
    for (link, pose) in links {
        let p = array::<3>(&pose["position"]);
        let q = array::<4>(&pose["quaternion"]);
        let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt();
        assert!((norm - 1.0).abs() < 1e-12, "`{link}`: |q| = {norm}");
        let want = expected_with(urdf, root_link, link, &names, state, coupled);
        let t = want.translation.vector;
        let dp = (Vector3::from(p) - t).amax();
        assert!(dp <= 1e-9, "`{link}`: position {p:?}, expected {t}");
        // The same rotation: q and the reference quaternion agree up to sign.
        let w = want.rotation;
        let dot = q[0] * w.w + q[1] * w.i + q[2] * w.j + q[3] * w.k;
        assert!((dot.abs() - 1.0).abs() <= 1e-9, "`{link}`: quaternion {q:?}, expected {w:?}");
    }
    links.len()
}

#[test]
fn tiago_wb_link_poses_match_an_independent_fk() {
    for state in [TIAGO_STATE, "0.4,-0.3,0.7,0.31,1.1,0.4,-2.0,1.2,0.5,-1.0,1.7"] {
        let json = fk_json("tiago_wb.yaml", state);
        let names = state_names(&json);
        assert_eq!(names.len(), 11);
        assert_eq!(&names[..4], ["x", "y", "theta", "torso_lift_joint"]);
        assert_eq!(names[10], "arm_7_joint");
        for l in TIAGO_LINKS {
            assert!(json["links"].get(l).is_some(), "no link `{l}` in {}", json["links"]);
        }
        let x = state_of(state);
        assert_eq!(
            check_links(&json, "generated/robots/tiago/tiago.urdf", "base_footprint", &x),
            TIAGO_LINKS.len()
        );

        // arm_4_link on its own, as the acceptance asks.
        let p = array::<3>(&json["links"]["arm_4_link"]["position"]);
        let want = expected("generated/robots/tiago/tiago.urdf", "base_footprint", "arm_4_link", &names, &x);
        assert!((Vector3::from(p) - want.translation.vector).amax() <= 1e-9);

        // The end effector has no offset: it is the grasp frame; the elbow sphere is arm_4_link's origin.
        let ee = &json["end_effector"];
        assert_eq!(ee["link"], "gripper_grasping_frame");
        assert_eq!(
            array::<3>(&ee["position"]),
            array::<3>(&json["links"]["gripper_grasping_frame"]["position"])
        );
        let spheres = json["spheres"].as_array().expect("spheres");
        assert_eq!(spheres.len(), 5);
        assert_eq!(spheres[1]["link"], "arm_4_link");
        assert_eq!(array::<3>(&spheres[1]["center"]), p);
        assert_eq!(spheres[1]["radius"].as_f64(), Some(0.07));
    }
}

#[test]
fn moving_the_base_by_one_metre_in_x_shifts_every_link_by_one_metre() {
    let zero = fk_json("tiago_wb.yaml", "0,0,0,0,0,0,0,0,0,0,0");
    let moved = fk_json("tiago_wb.yaml", "1.0,0,0,0,0,0,0,0,0,0,0");
    let (a, b) = (zero["links"].as_object().unwrap(), moved["links"].as_object().unwrap());
    assert_eq!(a.len(), TIAGO_LINKS.len());
    for (link, pa) in a {
        let (p0, p1) = (array::<3>(&pa["position"]), array::<3>(&b[link]["position"]));
        assert!((p1[0] - p0[0] - 1.0).abs() <= 1e-12, "`{link}`: {p0:?} -> {p1:?}");
        assert_eq!((p1[1], p1[2]), (p0[1], p0[2]), "`{link}`");
        assert_eq!(pa["quaternion"], b[link]["quaternion"], "`{link}`");
    }
    let (s0, s1) = (zero["spheres"].as_array().unwrap(), moved["spheres"].as_array().unwrap());
    for (a, b) in s0.iter().zip(s1) {
        let (c0, c1) = (array::<3>(&a["center"]), array::<3>(&b["center"]));
        assert!((c1[0] - c0[0] - 1.0).abs() <= 1e-12 && c1[1] == c0[1] && c1[2] == c0[2]);
    }
}

#[test]
fn panda_fixed_base_link_poses_match_an_independent_fk() {
    let state = "0.3,-0.4,0.2,-1.9,0.5,1.6,0.78";
    let json = fk_json("panda.yaml", state);
    assert_eq!(state_names(&json), (1..=7).map(|i| format!("panda_joint{i}")).collect::<Vec<_>>());
    let n = check_links(&json, "generated/robots/panda/panda.urdf", "root", &state_of(state));
    assert_eq!(n, 6, "panda_hand_tcp and the five sphere links");
    assert!(json["links"].get("panda_hand_tcp").is_some());
}

/// Stretch's telescoping arm is one state, `joint_arm_l3`; the spec couples l2, l1 and l0 to
/// it. The independent FK moves all four segments by the leader's value: the arm's tip moves
/// out by 4 x joint_arm_l3.
#[test]
fn stretch_coupled_arm_moves_all_four_segments() {
    let coupled = [
        ("joint_arm_l2", "joint_arm_l3"),
        ("joint_arm_l1", "joint_arm_l3"),
        ("joint_arm_l0", "joint_arm_l3"),
    ];
    let urdf = "generated/robots/stretch/stretch.urdf";
    for state in ["0,0,0,0.5,0,0,0,0", "0.3,-0.2,0.4,0.8,0.11,0.9,-0.6,1.2"] {
        let json = fk_json("stretch.yaml", state);
        let names = state_names(&json);
        assert_eq!(
            names,
            [
                "x",
                "y",
                "theta",
                "joint_lift",
                "joint_arm_l3",
                "joint_wrist_yaw",
                "joint_wrist_pitch",
                "joint_wrist_roll"
            ]
        );
        let n = check_links_with(&json, urdf, "base_link", &state_of(state), &coupled);
        assert_eq!(n, 3, "link_grasp_center and the two other sphere links");
    }
    // Extending the leader by 0.1 m moves the arm's tip segment by 0.4 m along the arm.
    let (a, b) =
        (fk_json("stretch.yaml", "0,0,0,0.5,0,0,0,0"), fk_json("stretch.yaml", "0,0,0,0.5,0.1,0,0,0"));
    let (p0, p1) = (
        array::<3>(&a["links"]["link_arm_l0"]["position"]),
        array::<3>(&b["links"]["link_arm_l0"]["position"]),
    );
    let moved = (Vector3::from(p1) - Vector3::from(p0)).norm();
    assert!((moved - 0.4).abs() <= 1e-12, "the tip segment moved {moved} m");
}

#[test]
fn hsrb_link_poses_match_an_independent_fk() {
    let state = "0.2,0.1,-0.5,0.3,-1.0,0.4,-0.7,1.1";
    let json = fk_json("hsrb.yaml", state);
    let names = state_names(&json);
    assert_eq!(&names[..4], ["x", "y", "theta", "arm_lift_joint"]);
    let n = check_links(&json, "generated/robots/hsrb/hsrb.urdf", "base_footprint", &state_of(state));
    assert_eq!(n, 3, "hand_palm_link and the two other sphere links (two spheres on arm_flex_link)");
}

#[test]
fn the_table_names_every_link_the_end_effector_and_the_spheres() {
    let out = fk("tiago_wb.yaml", TIAGO_STATE, false);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    for l in TIAGO_LINKS {
        assert!(text.contains(l), "`{l}` missing:\n{text}");
    }
    assert!(text.contains("end effector: `gripper_grasping_frame`"), "{text}");
    assert!(text.contains("collision spheres"), "{text}");
    assert!(text.contains("arm_4_joint = 1.9"), "{text}");
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn a_state_of_the_wrong_length_is_a_usage_error_naming_the_states() {
    let out = fk("tiago_wb.yaml", "0,0,0", true);
    assert_eq!(out.status.code(), Some(2));
    let e = stderr(&out);
    assert!(e.contains("has 3 values") && e.contains("11"), "{e}");
    assert!(e.contains("x, y, theta, torso_lift_joint") && e.contains("arm_7_joint"), "{e}");
    assert!(out.stdout.is_empty());

    let out = fk("panda.yaml", TIAGO_STATE, true);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("has 11 values, the spec has 7 states"), "{}", stderr(&out));
}

#[test]
fn a_state_that_is_not_numbers_is_a_usage_error() {
    for (state, what) in [
        ("0,0,0,0.2,0.2,-1.0,-0.2,1.9,-1.57,1.2,abc", "`abc`, not a number"),
        ("0,0,0,0,0,0,0,0,0,0,inf", "not a finite number"),
        ("0,0,,0,0,0,0,0,0,0,0", "entry 3"),
    ] {
        let out = fk("tiago_wb.yaml", state, false);
        assert_eq!(out.status.code(), Some(2), "{state}");
        assert!(stderr(&out).contains(what), "{state}: {}", stderr(&out));
    }
    let s = spec("tiago_wb.yaml");
    let out = mpc(&["fk", "--spec", s.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("needs `--state"), "{}", stderr(&out));
}

#[test]
fn a_spec_without_kinematics_is_an_error() {
    let out = fk("tiago.yaml", "0,0,0", true);
    assert_eq!(out.status.code(), Some(1));
    let e = stderr(&out);
    assert!(e.contains("the spec has no kinematics: add end_effector or collision_spheres"), "{e}");
}

/// `mpc solve --mu-strategy`: on a seed fixture cut from a closed loop, both strategies converge
/// to the same objective, the adaptive one in fewer Newton steps (the spec-tolerance test in
/// `tests/tests/solver_crosscheck.rs` measures this over all fixtures).
#[test]
fn solve_takes_the_barrier_strategy() {
    let s = spec("fetch_seed.yaml");
    let inst = root().join("tests/fixtures/crosscheck/22_loop_c5.instance.json");
    let solve = |strategy: &str| {
        mpc(&[
            "solve",
            "--spec",
            s.to_str().unwrap(),
            "--instance",
            inst.to_str().unwrap(),
            "--mu-strategy",
            strategy,
        ])
    };
    let run = |strategy: &str| {
        let out = solve(strategy);
        let text = String::from_utf8_lossy(&out.stdout).to_string();
        assert!(out.status.success(), "{strategy}: {text} {}", String::from_utf8_lossy(&out.stderr));
        let iterations: usize = text
            .split(" in ")
            .nth(1)
            .and_then(|r| r.split(' ').next())
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("{strategy}: no iteration count in {text}"));
        let objective: f64 = text
            .split("objective ")
            .nth(1)
            .and_then(|r| r.split(',').next())
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("{strategy}: no objective in {text}"));
        (iterations, objective)
    };
    let (mono, adaptive) = (run("monotone"), run("adaptive"));
    println!("monotone {mono:?}, adaptive {adaptive:?}");
    assert!((mono.1 - adaptive.1).abs() <= 1e-4 * mono.1.abs().max(1.0), "{mono:?} vs {adaptive:?}");
    assert!(adaptive.0 < mono.0, "{mono:?} vs {adaptive:?}");
    // The solution file says how many states of x0 were outside their bounds (none here),
    let out = std::env::temp_dir().join(format!("mpc-solve-{}.json", std::process::id()));
    let o = mpc(&[
        "solve",
        "--spec",
        s.to_str().unwrap(),
        "--instance",
        inst.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let sol: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    std::fs::remove_file(&out).unwrap();
    assert_eq!(sol["x0_outside"].as_u64(), Some(0), "{sol}");
    // And what the restoration phase and the objective scaling did (nothing, on this instance).
    assert_eq!(sol["restorations"].as_u64(), Some(0), "{sol}");
    assert_eq!(sol["objective_scale"].as_f64(), Some(1.0), "{sol}");
    let bad = solve("x");
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("`monotone` or `adaptive`"));
}

/// `mpc fk --json` with more arguments, parsed.
fn fk_json_with(spec_file: &str, state: &str, more: &[&str]) -> Value {
    let s = spec(spec_file);
    let mut args = vec!["fk", "--spec", s.to_str().unwrap(), "--state", state, "--json"];
    args.extend(more);
    let out = mpc(&args);
    assert!(out.status.success(), "mpc fk failed: {}", stderr(&out));
    serde_json::from_slice(&out.stdout).expect("mpc fk --json prints JSON")
}

/// `--all` places every link of the URDF (not only those the spec uses), each matching the
/// independent FK, the coupled Stretch arm included; `--link head_2_link` adds that one link.
#[test]
fn fk_of_any_link_matches_an_independent_fk() {
    let tiago = "generated/robots/tiago/tiago.urdf";
    let state = "0.4,-0.3,0.7,0.31,1.1,0.4,-2.0,1.2,0.5,-1.0,1.7";
    let all = fk_json_with("tiago_wb.yaml", state, &["--all"]);
    assert_eq!(check_links(&all, tiago, "base_footprint", &state_of(state)), 54, "TIAGo's 54 links");
    let one = fk_json_with("tiago_wb.yaml", state, &["--link", "head_2_link"]);
    let spec_links = fk_json("tiago_wb.yaml", state)["links"].as_object().unwrap().len();
    assert_eq!(one["links"].as_object().unwrap().len(), spec_links + 1);
    assert_eq!(one["links"]["head_2_link"], all["links"]["head_2_link"]);
    check_links(&one, tiago, "base_footprint", &state_of(state));
    let coupled = [
        ("joint_arm_l2", "joint_arm_l3"),
        ("joint_arm_l1", "joint_arm_l3"),
        ("joint_arm_l0", "joint_arm_l3"),
    ];
    let s = "0.3,-0.2,0.4,0.8,0.11,0.9,-0.6,1.2";
    let json = fk_json_with("stretch.yaml", s, &["--all"]);
    let n =
        check_links_with(&json, "generated/robots/stretch/stretch.urdf", "base_link", &state_of(s), &coupled);
    assert!(n > 50, "{n} links");
}

/// A link the URDF lacks is a usage error (exit 2) with the nearest name and the list.
#[test]
fn an_unknown_link_gets_a_suggestion_and_the_list() {
    let s = spec("tiago_wb.yaml");
    let out = mpc(&["fk", "--spec", s.to_str().unwrap(), "--state", TIAGO_STATE, "--link", "head_2_lnk"]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("did you mean `head_2_link`?")
            && err.contains("its links: ")
            && err.contains("base_footprint"),
        "{err}"
    );
}

/// `base.root_offset: [0, 0, 0.05]` lifts every link of TIAGo by 0.05 m (to 1e-12), moves none
/// sideways and turns none, at a state with the base moved and turned.
#[test]
fn a_root_offset_lifts_every_link() {
    let dir = std::env::temp_dir().join(format!("mpc-root-offset-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = root().join("generated/robots/tiago/tiago.urdf");
    let text = std::fs::read_to_string(spec("tiago_wb.yaml")).unwrap();
    let text = text.replace("urdf: ../robots/tiago/tiago.urdf", &format!("urdf: {}", urdf.display()));
    assert!(text.contains(&format!("urdf: {}", urdf.display())), "the spec names its URDF");
    let lifted = text.replacen("base:\n", "base:\n  root_offset: [0, 0, 0.05]\n", 1);
    assert_ne!(lifted, text);
    std::fs::write(dir.join("flat.yaml"), &text).unwrap();
    std::fs::write(dir.join("lifted.yaml"), &lifted).unwrap();
    let state = "0.4,-0.3,0.7,0.31,1.1,0.4,-2.0,1.2,0.5,-1.0,1.7";
    let run = |name: &str| -> Value {
        let s = dir.join(name);
        let out = mpc(&["fk", "--spec", s.to_str().unwrap(), "--state", state, "--all", "--json"]);
        assert!(out.status.success(), "{}", stderr(&out));
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let (a, b) = (run("flat.yaml"), run("lifted.yaml"));
    let links = a["links"].as_object().unwrap();
    assert_eq!(links.len(), 54);
    for (name, pose) in links {
        let (p, q) = (array::<3>(&pose["position"]), array::<3>(&b["links"][name]["position"]));
        let d = [q[0] - p[0], q[1] - p[1], q[2] - p[2] - 0.05];
        assert!(d.iter().all(|v| v.abs() <= 1e-12), "`{name}`: {p:?} -> {q:?}");
        assert_eq!(pose["quaternion"], b["links"][name]["quaternion"], "`{name}` turned");
    }
    let ee = |v: &Value| array::<3>(&v["end_effector"]["position"])[2];
    assert!((ee(&b) - ee(&a) - 0.05).abs() <= 1e-12);
    let _ = std::fs::remove_dir_all(&dir);
}
