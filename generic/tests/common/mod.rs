// Shared helpers of the integration tests (included with `#[path]`).
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use mpc_spec::Problem;
use serde_json::Value;

pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

pub fn load(spec: &str) -> Problem {
    mpc_spec::load(root().join("generated/specs").join(spec)).expect("reference spec loads")
}

pub fn flat(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(flat).collect(),
        Value::Number(n) => vec![n.as_f64().unwrap()],
        _ => panic!("not numeric: {v}"),
    }
}

pub fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// `[a][b]` nested array transposed to `[b][a]`, flat.
pub fn transpose(v: &Value) -> Vec<f64> {
    let rows = v.as_array().unwrap();
    if rows.is_empty() {
        return Vec::new();
    }
    let cols = rows[0].as_array().unwrap().len();
    let mut out = Vec::new();
    for c in 0..cols {
        for r in rows {
            out.push(r[c].as_f64().unwrap());
        }
    }
    out
}

pub struct Fixture {
    pub name: String,
    pub instance: Value,
    pub ipopt: Value,
}

pub fn fixtures() -> Vec<Fixture> {
    let dir = root().join("tests/fixtures/crosscheck");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter_map(|n| n.strip_suffix(".instance.json").map(str::to_string))
        .collect();
    names.sort();
    names
        .into_iter()
        .map(|n| Fixture {
            instance: read_json(&dir.join(format!("{n}.instance.json"))),
            ipopt: read_json(&dir.join(format!("{n}.ipopt.json"))),
            name: n,
        })
        .collect()
}
