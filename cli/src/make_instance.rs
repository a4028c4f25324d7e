//! `mpc instance`: writes an instance file (docs/formats.md) for a spec from a state, an
//! optional reference state, an end-effector target and a list of obstacle points, each one row
//! for the whole horizon, so that nobody writes `(N + 1) x n_obs x D` arrays by hand.

use std::process::ExitCode;

use mpc_spec::{LoadOptions, Problem};
use serde_json::{json, Value};

use crate::out::{outln, Failure};
use crate::Args;

/// Runs `mpc instance`, printing its output or its error; returns the exit code.
pub fn main(args: &Args) -> ExitCode {
    crate::out::exit_code(run(args))
}

fn run(args: &Args) -> Result<(), Failure> {
    let usage = |m: &str| Failure::Usage(format!("error: {m}"));
    let spec = args.spec.as_ref().ok_or_else(|| usage("`instance` needs `--spec SPEC`"))?;
    let opts = LoadOptions { urdf_override: args.urdf.clone() };
    let problem = mpc_spec::load_with(spec, &opts).map_err(|r| Failure::Error(r.to_string()))?;
    let raw = args.state.as_deref().ok_or_else(|| {
        Failure::Usage(format!(
            "error: `instance` needs `--state v1,v2,...`{}",
            crate::fk::expected(&problem)
        ))
    })?;
    let x0 = crate::fk::parse_state("--state", raw, &problem).map_err(Failure::Usage)?;
    let xref = match args.reference.as_deref() {
        Some(r) => crate::fk::parse_state("--reference", r, &problem).map_err(Failure::Usage)?,
        None => x0.clone(),
    };
    let horizon = args.horizon.unwrap_or(problem.horizon);
    let mut fields = vec![
        ("N", json!(horizon)),
        ("nx", json!(problem.nx())),
        ("nu", json!(problem.nu())),
        ("x0", json!(x0)),
        ("xref", json!([xref])),
        ("obstacles", Value::Array(obstacles(args, &problem).map_err(Failure::Usage)?)),
    ];
    if let Some(target) = target(args, &problem, &x0).map_err(Failure::Usage)? {
        fields.push(("targets", json!([target])));
    }
    // One field a line, each value compact: short enough to read and to edit by hand.
    let lines: Vec<String> = fields.iter().map(|(k, v)| format!("  \"{k}\": {v}")).collect();
    let text = format!("{{\n{}\n}}\n", lines.join(",\n"));
    match &args.out {
        Some(path) => {
            crate::publish::write_file(path, text.as_bytes()).map_err(Failure::Error)?;
            crate::out::errln!("wrote {}", path.display());
        }
        None => outln!("{}", text.trim_end()),
    }
    Ok(())
}

/// The `--obstacle` points, each one row (a static point): at most the spec's count, each with
/// the spec's dimension.
fn obstacles(args: &Args, problem: &Problem) -> Result<Vec<Value>, String> {
    let Some(obs) = &problem.obstacles else {
        if args.obstacles.is_empty() {
            return Ok(Vec::new());
        }
        return Err("error: `--obstacle`: the spec has no `obstacles` section".into());
    };
    if args.obstacles.len() > obs.count {
        return Err(format!(
            "error: {} `--obstacle` points, the spec takes at most {} (`obstacles.count`); the rest are padded as inactive",
            args.obstacles.len(),
            obs.count
        ));
    }
    let d = obs.dimension;
    let what = if d == 2 { "X,Y" } else { "X,Y,Z" };
    let mut rows = Vec::new();
    for (i, raw) in args.obstacles.iter().enumerate() {
        let p = numbers(raw).map_err(|e| format!("error: `--obstacle {raw}` (point {}): {e}", i + 1))?;
        if p.len() != d {
            return Err(format!(
                "error: `--obstacle {raw}` (point {}) has {} coordinates, the spec's points have {d}: `{what}` (`obstacles.dimension: {d}`)",
                i + 1,
                p.len()
            ));
        }
        rows.push(json!([p]));
    }
    Ok(rows)
}

/// The end-effector target `[x, y, z, qw, qx, qy, qz]`: `--target` (a position, or a position
/// and a quaternion, normalized), or the end effector's pose at the state; `None` for a spec
/// without an end-effector task.
fn target(args: &Args, problem: &Problem, x0: &[f64]) -> Result<Option<[f64; 7]>, String> {
    let Some(ee) = crate::fk::EndEffector::new(problem) else {
        if args.target.is_some() {
            return Err("error: `--target`: the spec has no `end_effector` task".into());
        }
        return Ok(None);
    };
    let here = ee.pose(x0);
    let Some(raw) = args.target.as_deref() else {
        return Ok(Some(here));
    };
    let v = numbers(raw).map_err(|e| format!("error: `--target {raw}`: {e}"))?;
    let mut t = here;
    match v.len() {
        3 => t[..3].copy_from_slice(&v),
        7 => {
            let norm = v[3..].iter().map(|q| q * q).sum::<f64>().sqrt();
            if norm <= 1e-9 || !norm.is_finite() {
                return Err(format!(
                    "error: `--target {raw}`: the quaternion (qw, qx, qy, qz) is zero or too large to normalize"
                ));
            }
            t[..3].copy_from_slice(&v[..3]);
            for (a, q) in t[3..].iter_mut().zip(&v[3..]) {
                *a = q / norm;
            }
        }
        n => {
            return Err(format!(
                "error: `--target {raw}` has {n} numbers: `X,Y,Z` (the orientation of the end effector at --state) or `X,Y,Z,QW,QX,QY,QZ`"
            ))
        }
    }
    Ok(Some(t))
}

/// Comma-separated finite numbers.
fn numbers(raw: &str) -> Result<Vec<f64>, String> {
    raw.split(',')
        .map(str::trim)
        .enumerate()
        .map(|(i, s)| match s.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(format!("entry {} is `{s}`, not a finite number", i + 1)),
        })
        .collect()
}
