//! Short instances (issue 32): fewer obstacle points than the spec's `obstacles.count` (the rest
//! padded as inactive, as the perception pipeline pads them), and `xref`, `targets` and each
//! obstacle as one row for the whole horizon. The short instance solves to exactly the solution
//! of the instance written out in full.

use std::path::PathBuf;
use std::process::Command;

use serde_json::{json, Value};

fn solve(dir: &std::path::Path, name: &str, instance: &Value) -> Value {
    let spec = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../generated/specs/tiago_wb.yaml");
    let file = dir.join(format!("{name}.json"));
    std::fs::write(&file, instance.to_string()).unwrap();
    let out = dir.join(format!("{name}.solution.json"));
    let o = Command::new(env!("CARGO_BIN_EXE_mpc"))
        .args(["solve", "--spec"])
        .arg(&spec)
        .arg("--instance")
        .arg(&file)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap()
}

#[test]
fn three_obstacle_points_and_one_target_row_solve_as_the_full_instance() {
    let dir = std::env::temp_dir().join(format!("mpc-short-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (n, nobs) = (20usize, 10usize);
    let x0 = json!([0.0, 0.0, 0.0, 0.15, 0.2, -1.0, -0.2, 1.9, -1.57, 1.2, 0.0]);
    let xref = json!([[0.5, 0.0, 0.0, 0.15, 0.2, -1.0, -0.2, 1.9, -1.57, 1.2, 0.0]]);
    let points = [[1.4, 0.6, 0.7], [1.2, -0.5, 0.3], [0.2, 0.9, 1.1]];
    let target = json!([[0.9, 0.1, 0.9, 1.0, 0.0, 0.0, 0.0]]);
    let short = json!({
        "x0": x0,
        "xref": xref,
        "obstacles": points.iter().map(|p| json!([p])).collect::<Vec<_>>(),
        "targets": target,
    });
    let rows = |v: &Value| -> Value { Value::Array(vec![v[0].clone(); n + 1]) };
    let mut full_obstacles: Vec<Value> = points.iter().map(|p| json!(vec![p; n + 1])).collect();
    for _ in points.len()..nobs {
        full_obstacles.push(json!(vec![[1000.0, 0.0, 0.0]; n + 1]));
    }
    let full = json!({
        "x0": x0, "xref": rows(&xref), "obstacles": full_obstacles, "targets": rows(&target), "n_obs": nobs,
    });
    let (a, b) = (solve(&dir, "short", &short), solve(&dir, "full", &full));
    assert_eq!(a["status"], "converged", "{a}");
    assert_eq!(a["objective"], b["objective"]);
    assert_eq!(a["X"], b["X"]);
    assert_eq!(a["U"], b["U"]);
    let _ = std::fs::remove_dir_all(&dir);
}
