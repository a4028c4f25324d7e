//! `mpc instance` (issue 32): an instance file from a state, a reference, a target and obstacle
//! points, run from a directory outside the workspace. What it writes is the instance of
//! docs/formats.md that `mpc solve` reads: one row for every field, the sizes for `solve` to
//! check; its errors name the flag, the sizes and the fix, with exit code 2.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn spec(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../generated/specs").join(name)
}

fn mpc(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mpc")).args(args).current_dir(dir).output().unwrap()
}

fn outside(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mpc-instance-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `instance` then `solve` on its file: the instance and the solution.
fn instance_and_solve(dir: &Path, spec: &Path, flags: &[&str]) -> (Value, Value) {
    let s = spec.to_str().unwrap();
    let o = mpc(dir, &[&["instance", "--spec", s, "-o", "i.json"], flags].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = mpc(dir, &["solve", "--spec", s, "--instance", "i.json", "-o", "s.json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let read =
        |f: &str| -> Value { serde_json::from_str(&std::fs::read_to_string(dir.join(f)).unwrap()).unwrap() };
    (read("i.json"), read("s.json"))
}

#[test]
fn a_whole_body_instance_with_three_points_and_a_target_solves() {
    let dir = outside("wb");
    let state = "0,0,0,0.15,0.2,-1.0,-0.2,1.9,-1.57,1.2,0";
    let flags = [
        "--state",
        state,
        "--reference",
        "0.5,0,0,0.15,0.2,-1.0,-0.2,1.9,-1.57,1.2,0",
        "--target",
        "0.9,0.1,0.9,2,0,0,0",
        "--obstacle",
        "1.4,0.6,0.7",
        "--obstacle",
        "1.2,-0.5,0.3",
        "--obstacle",
        "0.2,0.9,1.1",
    ];
    let (inst, sol) = instance_and_solve(&dir, &spec("tiago_wb.yaml"), &flags);
    assert_eq!(
        (inst["N"].as_u64(), inst["nx"].as_u64(), inst["nu"].as_u64()),
        (Some(20), Some(11), Some(10))
    );
    assert_eq!(inst["xref"].as_array().unwrap().len(), 1);
    assert_eq!(inst["obstacles"].as_array().unwrap().len(), 3);
    assert_eq!(inst["obstacles"][0], serde_json::json!([[1.4, 0.6, 0.7]]));
    // The quaternion is normalized: (2, 0, 0, 0) is the identity.
    assert_eq!(inst["targets"], serde_json::json!([[0.9, 0.1, 0.9, 1.0, 0.0, 0.0, 0.0]]));
    assert_eq!(sol["status"], "converged", "iterations {}", sol["iterations"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_default_target_is_the_end_effectors_pose_and_the_default_reference_the_state() {
    let dir = outside("default");
    let state = "0,0,0,0.15,0.2,-1.0,-0.2,1.9,-1.57,1.2,0";
    let (inst, sol) = instance_and_solve(&dir, &spec("tiago_wb.yaml"), &["--state", state]);
    assert_eq!(inst["xref"][0], inst["x0"]);
    let o = mpc(&dir, &["fk", "--spec", spec("tiago_wb.yaml").to_str().unwrap(), "--state", state, "--json"]);
    let fk: Value = serde_json::from_slice(&o.stdout).unwrap();
    let (t, p) = (&inst["targets"][0], &fk["end_effector"]["position"]);
    for i in 0..3 {
        let (a, b) = (t[i].as_f64().unwrap(), p[i].as_f64().unwrap());
        assert!((a - b).abs() < 1e-12, "target {t} against fk's {p}");
    }
    assert_eq!(sol["status"], "converged", "iterations {}", sol["iterations"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_planar_instance_solves_and_goes_to_standard_output() {
    let dir = outside("planar");
    let s = spec("fetch_seed.yaml");
    let state = "0,0,0,0.2,0,0.5,0,1,0,0.5,0";
    let o =
        mpc(&dir, &["instance", "--spec", s.to_str().unwrap(), "--state", state, "--obstacle", "1.5,0.35"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let inst: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(inst["obstacles"], serde_json::json!([[[1.5, 0.35]]]));
    assert!(inst.get("targets").is_none());
    let (_, sol) = instance_and_solve(&dir, &s, &["--state", state, "--obstacle", "1.5,0.35"]);
    assert_eq!(sol["status"], "converged", "iterations {}", sol["iterations"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_input_is_a_usage_error_that_names_the_flag() {
    let dir = outside("errors");
    let (seed, wb) = (spec("fetch_seed.yaml"), spec("tiago_wb.yaml"));
    let (seed, wb) = (seed.to_str().unwrap(), wb.to_str().unwrap());
    let state = "0,0,0,0.2,0,0.5,0,1,0,0.5,0";
    let eleven_points: Vec<String> = (0..11).map(|i| format!("--obstacle={i},1")).collect();
    let many: Vec<&str> = eleven_points.iter().map(String::as_str).collect();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--spec", seed, "--state", "0,0"], "`--state` has 2 values, the spec has 11 states"),
        (vec!["--spec", seed], "`instance` needs `--state v1,v2,...`"),
        (vec!["--spec", seed, "--state", state, "--reference", "1,x"], "`--reference` entry 2 is `x`"),
        (vec!["--spec", seed, "--state", state, "--target", "1,2,3"], "the spec has no `end_effector` task"),
        (
            vec!["--spec", seed, "--state", state, "--obstacle", "1,2,3"],
            "has 3 coordinates, the spec's points have 2",
        ),
        (
            [&["--spec", seed, "--state", state][..], &many].concat(),
            "11 `--obstacle` points, the spec takes at most 10",
        ),
        (
            vec!["--spec", wb, "--state", "0,0,0,0.15,0.2,-1.0,-0.2,1.9,-1.57,1.2,0", "--target", "1,2"],
            "has 2 numbers",
        ),
        (
            vec![
                "--spec",
                wb,
                "--state",
                "0,0,0,0.15,0.2,-1.0,-0.2,1.9,-1.57,1.2,0",
                "--target",
                "1,2,3,0,0,0,0",
            ],
            "the quaternion (qw, qx, qy, qz) is zero",
        ),
    ];
    for (args, what) in cases {
        let o = mpc(&dir, &[&["instance"][..], &args].concat());
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(e.contains(what), "{args:?}: `{what}` not in {e}");
        assert!(o.stdout.is_empty(), "{args:?}");
    }
    assert!(std::fs::read_dir(&dir).unwrap().next().is_none(), "nothing written on an error");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A state outside its bounds is solved (its bounds relaxed along the first stages) and `solve`
/// says so on the terminal, not only in the file's `x0_outside`: TIAGo's torso 0.1 m below its
/// lower limit (0 m). Without obstacle points given, the solution has no plan clearance (the
/// padding is not an obstacle).
#[test]
fn a_state_outside_its_bounds_is_reported() {
    let dir = outside("outside");
    let s = spec("tiago_wb.yaml");
    let s = s.to_str().unwrap();
    let state = "0,0,0,-0.1,0.2,-1.0,-0.2,1.9,-1.57,1.2,0";
    let o = mpc(&dir, &["instance", "--spec", s, "--state", state, "-o", "i.json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = mpc(&dir, &["solve", "--spec", s, "--instance", "i.json", "-o", "s.json"]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout}{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("note: 1 state(s) of x0 outside their position bounds"), "{stdout}");
    assert!(!stdout.contains("plan clearance"), "{stdout}");
    let sol: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("s.json")).unwrap()).unwrap();
    assert_eq!(sol["x0_outside"].as_u64(), Some(1));
    assert!(sol.get("plan_clearance_min_m").is_none(), "{sol}");
    let _ = std::fs::remove_dir_all(&dir);
}
