//! Issue 12, item 2: `mpc solve --tol 1e-10` on the fetch_seed cross-check instances matches
//! IPOPT's reference solutions (`tests/fixtures/crosscheck/*.ipopt.json`, `tests/ipopt/README.md`)
//! from the command line: the objective within 1e-6 relative, X and U within 1e-5, on every
//! fixture. Run from a directory outside the workspace.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn read(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn flat(v: &serde_json::Value) -> Vec<f64> {
    match v {
        serde_json::Value::Array(a) => a.iter().flat_map(flat).collect(),
        serde_json::Value::Number(n) => vec![n.as_f64().unwrap()],
        _ => vec![],
    }
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

#[test]
fn solve_tol_1e_10_matches_ipopt_on_every_crosscheck_fixture() {
    let fixtures = repo().join("tests/fixtures/crosscheck");
    let spec = repo().join("generated/specs/fetch_seed.yaml");
    let dir = std::env::temp_dir().join(format!("mpc-tol-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut names: Vec<PathBuf> = std::fs::read_dir(&fixtures)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with(".instance.json"))
        .collect();
    names.sort();
    assert!(names.len() >= 30, "{} fixtures", names.len());
    let (mut worst_j, mut worst_x) = (0.0f64, 0.0f64);
    for inst in &names {
        let stem = inst.file_name().unwrap().to_string_lossy().replace(".instance.json", "");
        let out = dir.join(format!("{stem}.json"));
        let o = Command::new(env!("CARGO_BIN_EXE_mpc"))
            .current_dir(&dir)
            .args(["solve", "--spec"])
            .arg(&spec)
            .arg("--instance")
            .arg(inst)
            .args(["--tol", "1e-10", "--max-iter", "200", "-o"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{stem}: {}", String::from_utf8_lossy(&o.stderr));
        let (s, r) = (read(&out), read(&fixtures.join(format!("{stem}.ipopt.json"))));
        assert_eq!(s["status"], "converged", "{stem}");
        let (j, jr) = (s["objective"].as_f64().unwrap(), r["objective"].as_f64().unwrap());
        let dj = (j - jr).abs() / jr.abs().max(1.0);
        let dx = max_diff(&flat(&s["X"]), &flat(&r["X"])).max(max_diff(&flat(&s["U"]), &flat(&r["U"])));
        assert!(dj <= 1e-6, "{stem}: objective {j} against IPOPT's {jr} ({dj:.2e})");
        assert!(dx <= 1e-5, "{stem}: X/U differ by {dx:.2e}");
        worst_j = worst_j.max(dj);
        worst_x = worst_x.max(dx);
    }
    println!(
        "{} fixtures: objective within {worst_j:.2e} (relative), X and U within {worst_x:.2e}",
        names.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
}
