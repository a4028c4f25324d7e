//! `mpc solve --set NAME=VALUE` (issue 32): a run-time value of the spec for one solve, no
//! rebuild. It changes the objective as the weight says; an unknown name or a value out of its
//! range is a usage error (exit code 2) with the nearest name and the list, or the range.

use std::path::PathBuf;
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn solve(more: &[&str]) -> Output {
    let r = root();
    let (spec, inst) = (
        r.join("generated/specs/tiago_wb.yaml"),
        r.join("tests/fixtures/wholebody/00_free_reach_cold.instance.json"),
    );
    Command::new(env!("CARGO_BIN_EXE_mpc"))
        .args(["solve", "--spec", spec.to_str().unwrap(), "--instance", inst.to_str().unwrap()])
        .args(more)
        .current_dir(std::env::temp_dir())
        .output()
        .unwrap()
}

/// The objective printed on the first line.
fn objective(o: &Output) -> f64 {
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{text}{}", String::from_utf8_lossy(&o.stderr));
    let after = text.split("objective ").nth(1).unwrap_or_else(|| panic!("{text}"));
    after.split(',').next().unwrap().trim().parse().unwrap()
}

#[test]
fn set_changes_the_objective_and_refuses_unknown_names() {
    let spec_value = objective(&solve(&[]));
    // The spec's own value (50) reproduces the solve exactly; 5 weighs the task less.
    assert_eq!(objective(&solve(&["--set", "end_effector.position_weight=50"])), spec_value);
    let lighter = objective(&solve(&["--set", "end_effector.position_weight=5"]));
    assert!(lighter < spec_value, "{lighter} vs {spec_value}");
    let two = objective(&solve(&["--set", "end_effector.position_weight=5", "--set", "Q.x=0.5"]));
    assert_ne!(two, lighter);

    let o = solve(&["--set", "end_effector.positon_weight=5"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("did you mean `end_effector.position_weight`?") && err.contains("its values: Q.x"),
        "{err}"
    );
    let o = solve(&["--set", "obstacles.gamma=2"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("must be in (0, 1]") && err.contains("the spec's value: 0.3"), "{err}");
    let o = solve(&["--set", "Q.x"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("NAME=VALUE"));
}

fn simulate_reach(out: &std::path::Path, more: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mpc"))
        .args(["simulate", "--scenario", "reach", "--duration", "3", "--out", out.to_str().unwrap()])
        .args(more)
        .current_dir(std::env::temp_dir())
        .output()
        .unwrap()
}

/// `simulate --set` applies to every solve of the run: a lighter end-effector weight leaves the
/// gripper farther from the target after 3 s; a misspelt name stops before any run (exit 2).
#[test]
fn simulate_takes_set_too() {
    let dir = std::env::temp_dir().join(format!("mpc-set-sim-{}", std::process::id()));
    let error = |name: &str, more: &[&str]| -> f64 {
        let out = dir.join(name);
        let o = simulate_reach(&out, more);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        s["ee_error_final_m"].as_f64().unwrap()
    };
    let (spec, lighter) =
        (error("spec", &[]), error("lighter", &["--set", "end_effector.position_weight=0.5"]));
    assert!(lighter > spec, "{lighter} vs {spec}");
    let o = simulate_reach(&dir.join("typo"), &["--set", "end_efector.position_weight=5"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("did you mean `end_effector.position_weight`?") && !dir.join("typo").exists(),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs `mpc bench` on the seed's spec for a short loop and returns its stdout.
fn bench(more: &[&str]) -> Output {
    let spec = root().join("generated/specs/fetch_seed.yaml");
    Command::new(env!("CARGO_BIN_EXE_mpc"))
        .args(["bench", "--spec", spec.to_str().unwrap(), "--horizons", "20", "--steps", "12"])
        .args(more)
        .current_dir(std::env::temp_dir())
        .output()
        .unwrap()
}

/// The generated row's `dJ/J` median of a generic configuration (`generic` or `generic tuned`):
/// how far that backend's objective is from the generated one's on the same instances.
fn agreement(text: &str, solver: &str) -> f64 {
    let line = text
        .lines()
        .find(|l| l.starts_with("fetch_seed") && l.contains(&format!(" {solver} ")) && l.contains('/'))
        .unwrap_or_else(|| panic!("no `{solver}` row in\n{text}"));
    let cols: Vec<&str> = line.split_whitespace().collect();
    let dj = cols[cols.len() - 2];
    dj.split('/').next().unwrap().parse().unwrap_or_else(|_| panic!("{line}"))
}

/// `bench --set` tunes both backends alike: with `Q.x` raised 100-fold, the generic solvers still
/// agree with the generated one (a value applied to one side only would part them), the header
/// says what was set, and a misspelt name is a usage error before any loop runs.
#[test]
fn bench_sets_both_backends() {
    let o = bench(&["--set", "Q.x=1000", "--set", "obstacles.d_safe=0.6"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{text}{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        text.contains("run-time values set for every solver (--set): Q.x = 1000, obstacles.d_safe = 0.6"),
        "{text}"
    );
    for solver in ["generic", "generic tuned"] {
        let dj = agreement(&text, solver);
        assert!(dj < 1e-3, "{solver}: dJ/J median {dj}\n{text}");
    }
    let o = bench(&["--set", "Q.xx=2"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("did you mean `Q.x`?") && o.stdout.is_empty(), "{err}");
}

/// `solve --backend generic --set` solves the problem the generated backend solves with the same
/// value: the two objectives agree at a tight tolerance, and both differ from the spec's.
#[test]
fn generic_solve_takes_set() {
    let objective_of = |more: &[&str]| {
        let r = root();
        let (spec, inst) = (
            r.join("generated/specs/fetch_seed.yaml"),
            r.join("tests/fixtures/crosscheck/00_free_straight_cold.instance.json"),
        );
        let o = Command::new(env!("CARGO_BIN_EXE_mpc"))
            .args(["solve", "--spec", spec.to_str().unwrap(), "--instance", inst.to_str().unwrap()])
            .args(["--tol", "1e-9"])
            .args(more)
            .current_dir(std::env::temp_dir())
            .output()
            .unwrap();
        objective(&o)
    };
    let set = ["--set", "Q.x=20"];
    let generated = objective_of(&set);
    let generic = objective_of(&[&set[..], &["--backend", "generic"]].concat());
    let spec_value = objective_of(&["--backend", "generic"]);
    assert!((generated - generic).abs() <= 1e-6 * generated.abs(), "{generated} vs {generic}");
    assert!((generic - spec_value).abs() > 1e-4 * spec_value.abs(), "{generic} vs the spec's {spec_value}");
}
