//! An independent check of a plan's self-clearance (issue 34): at every stage of a solution, each
//! sphere centre from `mpc fk --json` (run as a user runs it, outside the workspace), and over the
//! spec's declared pairs (`self_collision`) the smallest `|c_a - c_b| - r_a - r_b` (m; the
//! margin is not subtracted: below 0 the spheres overlap).
#![allow(dead_code)]

use std::path::Path;
use std::process::Command;

use serde_json::Value;

/// The smallest self-clearance of a plan, and where it is.
#[derive(Debug, Clone, PartialEq)]
pub struct SelfClearance {
    /// `|c_a - c_b| - r_a - r_b` (m) at its smallest over the stages and pairs.
    pub min_m: f64,
    /// The stage of the smallest.
    pub stage: usize,
    /// The pair's spheres (indices into `collision_spheres`).
    pub pair: (usize, usize),
    /// The pair's names as `mpc fk --json` gives them (`None` for an unnamed sphere).
    pub names: (Option<String>, Option<String>),
}

/// The declared pairs of `spec` (sphere indices), as the spec decodes.
pub fn pairs(spec: &Path) -> Vec<(usize, usize)> {
    let p = mpc_spec::load(spec).unwrap_or_else(|r| panic!("{r}"));
    p.kinematics.map(|k| k.self_pairs).unwrap_or_default()
}

/// Each sphere's name, map-frame centre and radius at `state`, from `mpc fk --json`.
pub fn spheres(spec: &Path, state: &[f64]) -> Vec<(Option<String>, [f64; 3], f64)> {
    let state: Vec<String> = state.iter().map(|v| v.to_string()).collect();
    let o = Command::new(env!("CARGO_BIN_EXE_mpc"))
        .args(["fk", "--json", "--spec"])
        .arg(spec)
        .args(["--state", &state.join(",")])
        .current_dir(std::env::temp_dir())
        .output()
        .expect("run mpc fk");
    assert!(o.status.success(), "mpc fk: {}", String::from_utf8_lossy(&o.stderr));
    let fk: Value = serde_json::from_slice(&o.stdout).expect("fk --json is JSON");
    fk["spheres"]
        .as_array()
        .expect("fk --json has `spheres`")
        .iter()
        .map(|s| {
            let c: Vec<f64> = s["center"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
            (s["name"].as_str().map(str::to_string), [c[0], c[1], c[2]], s["radius"].as_f64().unwrap())
        })
        .collect()
}

/// The smallest self-clearance over `pairs` at every state of `states` (stage k = row k).
pub fn of_states(spec: &Path, states: &[Vec<f64>], pairs: &[(usize, usize)]) -> SelfClearance {
    assert!(!pairs.is_empty(), "`{}` declares no self-collision pair", spec.display());
    let mut best: Option<SelfClearance> = None;
    for (k, x) in states.iter().enumerate() {
        let s = spheres(spec, x);
        for &(a, b) in pairs {
            let d = (0..3).map(|i| (s[a].1[i] - s[b].1[i]).powi(2)).sum::<f64>().sqrt();
            let c = d - s[a].2 - s[b].2;
            if best.as_ref().is_none_or(|b| c < b.min_m) {
                best = Some(SelfClearance {
                    min_m: c,
                    stage: k,
                    pair: (a, b),
                    names: (s[a].0.clone(), s[b].0.clone()),
                });
            }
        }
    }
    best.expect("at least one state")
}

/// The smallest self-clearance of a solution file's plan (its `X`, stages 0..N) over the spec's
/// declared pairs.
pub fn of_solution(spec: &Path, solution: &Path) -> SelfClearance {
    let text = std::fs::read_to_string(solution).unwrap_or_else(|e| panic!("{}: {e}", solution.display()));
    let sol: Value = serde_json::from_str(&text).expect("a solution file is JSON");
    let states: Vec<Vec<f64>> = sol["X"]
        .as_array()
        .expect("a solution has `X`")
        .iter()
        .map(|x| x.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect())
        .collect();
    of_states(spec, &states, &pairs(spec))
}
