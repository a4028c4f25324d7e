//! Self-collision pairs (issue 34) as a user sees them: `mpc check` lists the declared pairs
//! with their spheres' names and links, `mpc fk --json` names each sphere (`null` when unnamed),
//! and the independent checker of `common/self_clearance.rs` finds the smallest self-clearance
//! of a plan, here against a hand computation of the test robot's forward kinematics.

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
#[path = "common/self_clearance.rs"]
mod self_clearance;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// `mpc ARGS` run from `dir`, which must succeed; its stdout.
fn mpc(dir: &Path, args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_mpc")).args(args).current_dir(dir).output().expect("run mpc");
    assert!(o.status.success(), "mpc {args:?}: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).expect("UTF-8 output")
}

/// The test robot with spheres on its base, torso, upper arm (unnamed), forearm and hand, every
/// pair two or more joints apart taken, and no obstacles: in a fresh directory outside the
/// workspace.
fn testbot(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mpc-self-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("testbot.urdf"), common::URDF).unwrap();
    let spec = common::SPEC.replace("obstacles: {", "# obstacles: {")
        + "collision_spheres:
  - { name: body, link: base_link, center: [0, 0, 0.2], radius: 0.15 }
  - { name: chest, link: torso, center: [0, 0, 0.15], radius: 0.1 }
  - { link: upper, center: [0.15, 0, 0], radius: 0.05 }
  - { name: fore, link: fore, center: [0.1, 0, 0], radius: 0.05 }
  - { name: hand, link: hand, center: [0.05, 0, 0], radius: 0.05 }
self_collision: { auto: true, margin: 0.03 }
";
    std::fs::write(dir.join("robot.yaml"), spec).unwrap();
    dir
}

/// The test robot's sphere centres by hand, in the base frame, at `(lift, shoulder, elbow)`: the
/// lift raises the torso from 0.4 m; the shoulder (0.1, 0, 0.3) above the torso and the elbow
/// 0.3 m along the upper arm turn about y, so a link's x axis points along
/// `(cos a, 0, -sin a)` at the sum `a` of the angles above it; the wrist rolls about that axis,
/// which does not move the hand sphere on it.
fn centres_by_hand(lift: f64, shoulder: f64, elbow: f64) -> [[f64; 3]; 5] {
    let along = |a: f64| [a.cos(), 0.0, -a.sin()];
    let at = |p: [f64; 3], d: [f64; 3], l: f64| [p[0] + l * d[0], p[1] + l * d[1], p[2] + l * d[2]];
    let shoulder_at = [0.1, 0.0, 0.4 + lift + 0.3];
    let (u, f) = (along(shoulder), along(shoulder + elbow));
    let elbow_at = at(shoulder_at, u, 0.3);
    let wrist_at = at(elbow_at, f, 0.25);
    [
        [0.0, 0.0, 0.2],
        [0.0, 0.0, 0.4 + lift + 0.15],
        at(shoulder_at, u, 0.15),
        at(elbow_at, f, 0.1),
        at(wrist_at, f, 0.05),
    ]
}

#[test]
fn check_lists_the_pairs_with_names_and_links() {
    let dir = testbot("check");
    let out = mpc(&dir, &["check", "robot.yaml"]);
    let pairs = self_clearance::pairs(&dir.join("robot.yaml"));
    // Pairs two or more movable joints apart: not chest-upper (the shoulder), nor upper-fore
    // (the elbow), fore-hand (the wrist), body-chest (the lift).
    assert_eq!(pairs, [(0, 2), (0, 3), (0, 4), (1, 3), (1, 4), (2, 4)]);
    let heading = format!(
        "self-collision pairs ({} pairs; each keeps |c_a - c_b| >= r_a + r_b + margin, margin 0.03 m):",
        pairs.len()
    );
    let table: Vec<&str> = out.lines().skip_while(|l| *l != heading).skip(1).take(pairs.len() + 1).collect();
    assert!(!table.is_empty(), "no `{heading}` in\n{out}");
    let cells = |l: &str| l.split_whitespace().map(str::to_string).collect::<Vec<_>>();
    assert_eq!(cells(table[0]), ["#", "sphere", "link", "sphere", "link", "joints", "apart"]);
    let rows: Vec<Vec<String>> = table[1..].iter().map(|l| cells(l)).collect();
    let expected = [
        ["0", "body", "base_link", "#2", "upper", "2"],
        ["1", "body", "base_link", "fore", "fore", "3"],
        ["2", "body", "base_link", "hand", "hand", "4"],
        ["3", "chest", "torso", "fore", "fore", "2"],
        ["4", "chest", "torso", "hand", "hand", "3"],
        ["5", "#2", "upper", "hand", "hand", "2"],
    ];
    assert_eq!(rows, expected, "{out}");
    // The spheres' table has a name column, empty for the unnamed one; no obstacle rows.
    assert!(out.contains("collision spheres (5; no obstacles: they keep clear of each other):"), "{out}");
    let upper = out.lines().find(|l| l.trim_start().starts_with("2 ") && l.contains("upper")).unwrap();
    assert_eq!(cells(upper)[1], "upper", "{upper}");
    assert!(out.contains("obstacles: none"), "{out}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fk_json_names_each_sphere_or_gives_null() {
    let dir = testbot("fk");
    let out = mpc(&dir, &["fk", "--spec", "robot.yaml", "--state", "0,0,0,0,0,0,0", "--json"]);
    let fk: serde_json::Value = serde_json::from_str(&out).unwrap();
    let names: Vec<serde_json::Value> =
        fk["spheres"].as_array().unwrap().iter().map(|s| s["name"].clone()).collect();
    assert_eq!(
        names,
        [serde_json::json!("body"), "chest".into(), serde_json::Value::Null, "fore".into(), "hand".into()]
    );
    // A spec without names: every sphere's `name` is null, the key is there.
    let wb = mpc(
        &dir,
        &[
            "fk",
            "--spec",
            root().join("generated/specs/tiago_wb.yaml").to_str().unwrap(),
            "--state",
            &["0"; 11].join(","),
            "--json",
        ],
    );
    let wb: serde_json::Value = serde_json::from_str(&wb).unwrap();
    let spheres = wb["spheres"].as_array().unwrap();
    assert_eq!(spheres.len(), 5);
    assert!(spheres.iter().all(|s| s.as_object().unwrap().get("name") == Some(&serde_json::Value::Null)));
    // Every key of a sphere is documented in docs/formats.md's section on `mpc fk --json`.
    let doc = include_str!("../../docs/formats.md");
    let section = doc.split("## `mpc fk --json`").nth(1).unwrap().split("\n## ").next().unwrap();
    for key in fk["spheres"][0].as_object().unwrap().keys() {
        assert!(section.contains(&format!("`spheres[].{key}`")), "`spheres[].{key}` is not documented");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The checker against the hand computation: a plan of three states, the arm straight ahead, then
/// folded down and back into the body (and the base moved and turned, which moves every sphere
/// alike), then half folded. The smallest clearance is the folded one's, negative, with its stage
/// and pair.
#[test]
fn the_checker_finds_the_fold_into_the_body() {
    let dir = testbot("checker");
    let spec = dir.join("robot.yaml");
    let pairs = self_clearance::pairs(&spec);
    let radii = [0.15, 0.1, 0.05, 0.05, 0.05];
    // (x, y, theta, lift, shoulder, elbow, wrist)
    let states = vec![
        vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        vec![1.0, -0.5, 0.7, 0.0, 1.5, 1.0, 0.3],
        vec![0.2, 0.1, -0.3, 0.2, 0.8, 1.2, -1.0],
    ];
    let found = self_clearance::of_states(&spec, &states, &pairs);
    let mut by_hand = (f64::INFINITY, 0, (0, 0));
    for (k, x) in states.iter().enumerate() {
        let c = centres_by_hand(x[3], x[4], x[5]);
        for &(a, b) in &pairs {
            let d = (0..3).map(|i| (c[a][i] - c[b][i]).powi(2)).sum::<f64>().sqrt() - radii[a] - radii[b];
            if d < by_hand.0 {
                by_hand = (d, k, (a, b));
            }
        }
    }
    assert!((found.min_m - by_hand.0).abs() < 1e-9, "checker {found:?}, by hand {by_hand:?}");
    assert_eq!((found.stage, found.pair), (by_hand.1, by_hand.2), "{found:?}");
    // The hand sphere sits in the body sphere: centre (-0.119, 0, 0.221) against (0, 0, 0.2).
    assert_eq!((found.stage, found.pair), (1, (0, 4)));
    assert_eq!(found.names, (Some("body".into()), Some("hand".into())));
    assert!(found.min_m < -0.05, "{found:?}");
    // Straight ahead, the arm is clear of the body.
    let ahead = self_clearance::of_states(&spec, &states[..1], &pairs);
    assert!(ahead.min_m > 0.0, "{ahead:?}");
    // Through a solution file, as a test of a solve reads it.
    let solution = dir.join("solution.json");
    std::fs::write(&solution, serde_json::json!({ "X": states }).to_string()).unwrap();
    assert_eq!(self_clearance::of_solution(&spec, &solution), found);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The TIAGo test spec with torso, mast and base spheres passes `mpc check`, from outside the
/// workspace, with every declared pair listed.
#[test]
fn tiago_self_checks_and_lists_its_pairs() {
    let spec = root().join("tests/specs/tiago_self.yaml");
    let out = mpc(&std::env::temp_dir(), &["check", spec.to_str().unwrap()]);
    let pairs = self_clearance::pairs(&spec);
    let heading = format!("self-collision pairs ({} pairs;", pairs.len());
    assert!(out.contains(&heading), "{out}");
    let p = mpc_spec::load(&spec).unwrap();
    let k = p.kinematics.as_ref().unwrap();
    let name = |i: usize| k.spheres[i].name.clone().unwrap();
    // Every arm sphere against every torso, mast and base sphere; the skipped pairs are not there.
    let body = ["torso", "mast_1", "mast_2", "mast_3", "mast_4", "base"];
    for arm in ["upper_arm", "elbow", "forearm", "wrist", "gripper"] {
        for b in body {
            assert!(
                pairs
                    .iter()
                    .any(|&(i, j)| (name(i) == arm && name(j) == b) || (name(j) == arm && name(i) == b)),
                "{arm} - {b} is not a pair"
            );
        }
    }
    for (a, b) in [("elbow", "wrist"), ("forearm", "wrist")] {
        assert!(!pairs.iter().any(|&(i, j)| name(i) == a && name(j) == b), "{a} - {b} is skipped");
    }
    for (i, &(a, b)) in pairs.iter().enumerate() {
        let row = format!("{i}  {}", name(a));
        assert!(
            out.lines().any(|l| l.trim_start().starts_with(&row) && l.contains(&name(b))),
            "no row {row} .. {}",
            name(b)
        );
    }
}

/// The start posture of `tests/specs/tiago_self_beside.instance.json` (the tucked arm of the
/// whole-body fixtures) is clear of every declared pair by more than the spec's margin: no pair
/// starts violated (docs/porting.md, "Self-collision").
#[test]
fn tiago_self_starts_clear_of_itself() {
    let spec = root().join("tests/specs/tiago_self.yaml");
    let instance: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("tests/specs/tiago_self_beside.instance.json")).unwrap(),
    )
    .unwrap();
    let x0: Vec<f64> = instance["x0"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let margin = mpc_spec::load(&spec).unwrap().kinematics.unwrap().self_margin;
    let start = self_clearance::of_states(&spec, &[x0], &self_clearance::pairs(&spec));
    assert!(start.min_m > margin, "{start:?}, margin {margin}");
    // The target is beside and behind the torso, on the arm's side.
    let t = &instance["targets"][0];
    assert!(t[0].as_f64().unwrap() < -0.062 && t[1].as_f64().unwrap() < -0.115, "{t}");
}
