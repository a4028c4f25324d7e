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

/// The smallest clearance over every stage of a solution file, from `mpc fk --json` (the spheres'
/// centres at each stage's state) and the instance's obstacle points: the base centre at
/// `base_radius` in the plane, the spheres at their radius plus `margin` in space. Returns
/// `(smallest, its stage, smallest over the states x_0 .. x_M)`.
fn clearance_from_fk(
    spec: &std::path::Path,
    sol: &Value,
    instance: &Value,
    base_radius: f64,
    margin: f64,
) -> (f64, usize, f64) {
    // The CBF stages from the instance (fixtures) or the spec (`mpc instance` writes no M_CBF).
    let m = instance["M_CBF"]
        .as_u64()
        .map(|m| m as usize)
        .unwrap_or_else(|| spec_value(&std::fs::read_to_string(spec).unwrap(), "cbf_stages") as usize);
    let n_obs = instance["obstacles"].as_array().unwrap().len();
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
            if o[0].abs() > 100.0 {
                continue; // padding, far away
            }
            let mut clearances = vec![((bx - o[0]).powi(2) + (by - o[1]).powi(2)).sqrt() - base_radius];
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
    (min, at, cbf_min)
}

fn solve(spec: &std::path::Path, inst: &std::path::Path, out: &std::path::Path) -> String {
    let o = mpc(&[
        "solve",
        "--spec",
        spec.to_str().unwrap(),
        "--instance",
        inst.to_str().unwrap(),
        "--time-limit",
        "10",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn the_plan_clearance_is_the_one_fk_gives_at_every_stage() {
    let r = root();
    let spec = r.join("generated/specs/tiago_wb.yaml");
    let text = std::fs::read_to_string(&spec).unwrap();
    let (d_safe, margin) = (spec_value(&text, "d_safe"), spec_value(&text, "sphere_margin"));
    let dir = std::env::temp_dir().join(format!("mpc-plan-clearance-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A table beside the arm: without the clearance rows (the spec's default) the plan is clear
    // on the CBF stages and enters the margin past them.
    let inst = r.join("tests/fixtures/wholebody/01_table_side_reach_cold.instance.json");
    let out = dir.join("s.json");
    let stdout = solve(&spec, &inst, &out);
    let sol = json(&out);
    assert_eq!(sol["status"], "converged", "{stdout}");
    let instance = json(&inst);
    let m = instance["M_CBF"].as_u64().unwrap() as usize;
    let (min, at, cbf_min) = clearance_from_fk(&spec, &sol, &instance, d_safe, margin);
    let reported = sol["plan_clearance_min_m"].as_f64().unwrap();
    assert!((reported - min).abs() < 1e-5, "reported {reported}, from fk {min}");
    assert_eq!(sol["plan_clearance_min_stage"].as_u64(), Some(at as u64));
    let cbf = sol["cbf_clearance_min_m"].as_f64().unwrap();
    assert!((cbf - cbf_min).abs() < 1e-5, "reported {cbf}, from fk {cbf_min}");
    // What issue 34 is about: clear over the CBF stages, inside the margin past them.
    assert!(cbf > 0.0 && min < 0.0 && at > m, "{cbf} over the CBF stages, {min} at stage {at} (M = {m})");
    assert!(
        stdout.contains(&format!("plan clearance: {reported:.4} m at its closest (stage {at}, ")),
        "{stdout}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A post in the base's way, reached only after the CBF stages: a differential base (TIAGo) and
/// an omnidirectional one (HSR-B) keep clear of it over the whole plan with the default weights
/// and `obstacles.clearance_rows: true`, where without the clearance rows (the spec as it is)
/// the plan drives into it.
#[test]
#[ignore = "work in progress (issue 34): the checker does not read the obstacle layout `mpc instance` writes yet"]
fn a_post_past_the_cbf_stages_is_kept_clear() {
    let r = root();
    let dir = std::env::temp_dir().join(format!("mpc-plan-post-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // (spec, base radius key, state length, goal x, post x): the post sits where the base is
    // past stage M = 5 at full speed (TIAGo 0.8 m/s, HSR-B 0.3 m/s).
    for (name, radius_key, post_x, goal_x) in
        [("tiago_wb", "d_safe", 1.0, 2.0), ("hsrb", "radius", 0.55, 1.0)]
    {
        let spec = r.join(format!("generated/specs/{name}.yaml"));
        let text = std::fs::read_to_string(&spec).unwrap();
        let radius = if radius_key == "d_safe" {
            spec_value(&text, "d_safe")
        } else {
            let line = text.lines().find(|l| l.contains("name: base")).unwrap();
            line.split("radius:").nth(1).unwrap().trim_end_matches(['}', ' ']).trim().parse().unwrap()
        };
        let margin = spec_value(&text, "sphere_margin");
        let check = mpc(&["check", "--spec", spec.to_str().unwrap()]);
        assert!(check.status.success());
        let nx = String::from_utf8_lossy(&check.stdout)
            .lines()
            .find_map(|l| {
                l.trim()
                    .strip_prefix("states (NX = ")
                    .map(|r| r.split(')').next().unwrap().parse::<usize>().unwrap())
            })
            .unwrap_or_else(|| panic!("{}", String::from_utf8_lossy(&check.stdout)));
        let mut state = vec!["0".to_string(); nx];
        let x0 = state.join(",");
        state[0] = goal_x.to_string();
        let reference = state.join(",");
        let post: Vec<String> = [0.2, 0.5, 0.8, 1.1].iter().map(|z| format!("{post_x},0.03,{z}")).collect();
        let inst = dir.join(format!("{name}.instance.json"));
        let mut args =
            vec!["instance", "--spec", spec.to_str().unwrap(), "--state", &x0, "--reference", &reference];
        for p in &post {
            args.extend(["--obstacle", p.as_str()]);
        }
        args.extend(["-o", inst.to_str().unwrap()]);
        let o = mpc(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        // With the clearance rows: a copy of the spec (its URDF path made absolute).
        let on = dir.join(format!("{name}_clear.yaml"));
        let urdf_dir = r.join("generated/specs");
        let text_on = text
            .replace("urdf: ../", &format!("urdf: {}/../", urdf_dir.display()))
            .replace("  cbf_stages: 5", "  cbf_stages: 5\n  clearance_rows: true");
        assert_ne!(text_on, text);
        std::fs::write(&on, text_on).unwrap();
        let out = dir.join(format!("{name}.solution.json"));
        let stdout = solve(&on, &inst, &out);
        let (sol, instance) = (json(&out), json(&inst));
        assert_eq!(sol["status"], "converged", "{name}: {stdout}");
        let (min, at, _) = clearance_from_fk(&on, &sol, &instance, radius, margin);
        let reported = sol["plan_clearance_min_m"].as_f64().unwrap();
        eprintln!("{name} with clearance rows: {min:.4} m at stage {at} (reported {reported:.4}): {stdout}");
        assert!((reported - min).abs() < 1e-5, "{name}: reported {reported}, from fk {min}");
        assert!(min >= -0.005, "{name}: {min} m at stage {at}");
        // Without them (the spec as it is) the plan goes into the post past the CBF stages.
        let out_off = dir.join(format!("{name}_off.solution.json"));
        let stdout = solve(&spec, &inst, &out_off);
        let sol_off = json(&out_off);
        let (min_off, at_off, _) = clearance_from_fk(&spec, &sol_off, &instance, radius, margin);
        eprintln!("{name} without clearance rows: {min_off:.4} m at stage {at_off}: {stdout}");
        assert!(min_off < -0.02 && at_off > 5, "{name} without clearance rows: {min_off} at stage {at_off}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
