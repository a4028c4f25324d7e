//! `plan_clearance_min_m` in the solution file (issue 34): the smallest clearance the plan
//! predicts over every stage, body and obstacle point, checked against an independent
//! computation from `mpc fk --json` at every stage of the solution.

use std::path::PathBuf;
use std::process::Command;

use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn mpc(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_mpc")).args(args).current_dir(std::env::temp_dir()).output().unwrap()
}

fn json(path: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// `tiago_wb.yaml`'s base clearance (`obstacles.d_safe`, one point at the base centre) and sphere
/// margin, read from the spec's text so that a changed spec cannot pass silently.
fn spec_value(spec: &str, key: &str) -> f64 {
    let line = spec.lines().find(|l| l.trim_start().starts_with(&format!("{key}:"))).unwrap();
    line.split(':').nth(1).unwrap().split('#').next().unwrap().trim().parse().unwrap()
}

#[test]
fn the_plan_clearance_is_the_one_fk_gives_at_every_stage() {
    let r = root();
    let spec = r.join("generated/specs/tiago_wb.yaml");
    let text = std::fs::read_to_string(&spec).unwrap();
    let (d_safe, margin) = (spec_value(&text, "d_safe"), spec_value(&text, "sphere_margin"));
    let dir = std::env::temp_dir().join(format!("mpc-plan-clearance-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A table beside the arm: the plan is clear on the CBF stages and enters the margin later.
    let inst = r.join("tests/fixtures/wholebody/01_table_side_reach_cold.instance.json");
    let out = dir.join("s.json");
    let o = mpc(&[
        "solve",
        "--spec",
        spec.to_str().unwrap(),
        "--instance",
        inst.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let sol = json(&out);
    let instance = json(&inst);
    let (n_obs, m) =
        (instance["n_obs"].as_u64().unwrap() as usize, instance["M_CBF"].as_u64().unwrap() as usize);
    let (mut min, mut at, mut cbf_min) = (f64::INFINITY, 0, f64::INFINITY);
    for (k, x) in sol["X"].as_array().unwrap().iter().enumerate() {
        let state: Vec<String> =
            x.as_array().unwrap().iter().map(|v| v.as_f64().unwrap().to_string()).collect();
        let fk = mpc(&["fk", "--spec", spec.to_str().unwrap(), "--state", &state.join(","), "--json"]);
        assert!(fk.status.success(), "{}", String::from_utf8_lossy(&fk.stderr));
        let fk: Value = serde_json::from_slice(&fk.stdout).unwrap();
        let (bx, by) = (x[0].as_f64().unwrap(), x[1].as_f64().unwrap());
        for j in 0..n_obs {
            let o: Vec<f64> =
                instance["obstacles"][j][k].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
            let mut clearances = vec![((bx - o[0]).powi(2) + (by - o[1]).powi(2)).sqrt() - d_safe];
            for s in fk["spheres"].as_array().unwrap() {
                let c: Vec<f64> =
                    s["center"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
                let dist = (0..3).map(|i| (c[i] - o[i]).powi(2)).sum::<f64>().sqrt();
                clearances.push(dist - s["radius"].as_f64().unwrap() - margin);
            }
            for c in clearances {
                if c < min {
                    (min, at) = (c, k);
                }
                if k <= m {
                    cbf_min = cbf_min.min(c);
                }
            }
        }
    }
    let reported = sol["plan_clearance_min_m"].as_f64().unwrap();
    assert!((reported - min).abs() < 1e-5, "reported {reported}, from fk {min}");
    assert_eq!(sol["plan_clearance_min_stage"].as_u64(), Some(at as u64));
    let cbf = sol["cbf_clearance_min_m"].as_f64().unwrap();
    assert!((cbf - cbf_min).abs() < 1e-5, "reported {cbf}, from fk {cbf_min}");
    // What issue 34 is about: clear over the CBF stages, inside the margin past them.
    assert!(cbf > 0.0 && min < 0.0 && at > m, "{cbf} over the CBF stages, {min} at stage {at}");
    assert!(
        stdout.contains(&format!("plan clearance: {reported:.4} m at its closest (stage {at}, ")),
        "{stdout}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
