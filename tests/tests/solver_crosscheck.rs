//! The interior-point solver against IPOPT's reference solutions in `tests/fixtures/crosscheck/`
//! (`tests/ipopt/README.md`): objective within 1e-6 relative, X and U within 1e-5, from the
//! fixture's own start (cold, or its warm start), on every fixture. Should the solver ever reach
//! another KKT point of the nonconvex problem, the test still reports whether that point is
//! first-order optimal and whether the solver finds IPOPT's point when started from it, and then
//! fails.

#[path = "solver_common.rs"]
mod common;

use std::path::PathBuf;

use common::{check_first_order, Instance};
use mpc_generated::FetchSeed;
use mpc_runtime::solver::{Guess, Solver, Status, WarmStart};
use mpc_runtime::Ocp;
use serde_json::Value;

fn fixtures() -> Vec<(String, PathBuf, PathBuf)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/crosscheck");
    let mut out = Vec::new();
    for e in std::fs::read_dir(&dir).expect("fixture directory") {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if let Some(stem) = name.strip_suffix(".instance.json") {
            let reference = dir.join(format!("{stem}.ipopt.json"));
            assert!(reference.exists(), "{stem}: no reference solution");
            out.push((stem.to_string(), p.clone(), reference));
        }
    }
    out.sort();
    out
}

fn read(p: &PathBuf) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// Flattens nested arrays of numbers, row-major.
fn flat(v: &Value, out: &mut Vec<f64>) {
    match v {
        Value::Array(a) => a.iter().for_each(|x| flat(x, out)),
        Value::Number(n) => out.push(n.as_f64().unwrap()),
        other => panic!("not a number: {other}"),
    }
}

fn flatten(v: &Value) -> Vec<f64> {
    let mut out = Vec::new();
    flat(v, &mut out);
    out
}

/// `[n_obs][M]` obstacle-major to the solver's `[M][NG]` stage-major layout.
fn cbf_to_stage_major(v: &[f64]) -> Vec<f64> {
    let (m, ng) = (FetchSeed::M, FetchSeed::NG);
    let mut out = vec![0.0; m * ng];
    for j in 0..ng {
        for k in 0..m {
            out[k * ng + j] = v[j * m + k];
        }
    }
    out
}

#[test]
fn matches_ipopt_on_every_fixture() {
    let list = fixtures();
    assert!(list.len() >= 20, "expected at least 20 fixtures, found {}", list.len());
    // The dynamics slacks sit at their bound 0 with a zero multiplier (no strict complementarity):
    // there an interior point is O(sqrt(mu)) from the solution, so matching a reference solved at
    // tol 1e-10 to 1e-6 takes a tighter tolerance than the default 1e-6.
    let mut settings = common::settings::<FetchSeed>();
    settings.tolerance = 1e-10;
    settings.acceptable_tolerance = 1e-8;
    settings.max_iterations = 200;
    let mut solver = Solver::<FetchSeed>::new(settings).unwrap();
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    let mut matched = 0usize;
    let mut other_local: Vec<String> = Vec::new();
    for (name, inst_path, ref_path) in &list {
        let inst = read(inst_path);
        let reference = read(ref_path);
        assert_eq!(inst["N"].as_u64(), Some(FetchSeed::N as u64));
        let instance = Instance {
            x0: flatten(&inst["x0"]),
            xref: flatten(&inst["xref"]),
            obstacles: flatten(&inst["obstacles"]),
        };
        let ws = &inst["warm_start"];
        let (wx, wu, ws_slack, ws_sigma) = if ws.is_object() {
            let get = |k: &str| if ws.get(k).is_some() { flatten(&ws[k]) } else { Vec::new() };
            let sigma = get("cbf_slack");
            let sigma = if sigma.is_empty() { sigma } else { cbf_to_stage_major(&sigma) };
            (get("X"), get("U"), get("slack_dyn"), sigma)
        } else {
            (Vec::new(), Vec::new(), Vec::new(), Vec::new())
        };
        let warm = if wx.is_empty() {
            WarmStart::Cold
        } else {
            WarmStart::Guess(Guess { x: &wx, u: &wu, slack: &ws_slack, sigma: &ws_sigma, lam: &[] })
        };
        let r = solver.solve(&instance.params(), warm);
        let sol = solver.solution();
        let xr = flatten(&reference["X"]);
        let ur = flatten(&reference["U"]);
        let jr = reference["objective"].as_f64().unwrap();
        let dx = sol.x.iter().zip(&xr).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let du = sol.u.iter().zip(&ur).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let dj = (r.objective - jr).abs() / jr.abs().max(1e-12);
        eprintln!(
            "{name}: {:?} {} it, {:.2} ms, J {:.10} (ipopt {:.10}, rel {dj:.1e}), |dX| {dx:.1e}, |dU| {du:.1e}",
            r.status,
            r.iterations,
            r.solve_time * 1e3,
            r.objective,
            jr
        );
        assert_eq!(r.status, Status::Converged, "{name}");
        assert!(check_first_order::<FetchSeed>(&instance, sol) <= 1e-5, "{name}");
        if dj <= 1e-6 && dx <= 1e-5 && du <= 1e-5 {
            worst = (worst.0.max(dj), worst.1.max(dx), worst.2.max(du));
            matched += 1;
            continue;
        }
        // A different KKT point of this nonconvex problem (obstacle at the robot): it must not be
        // better than IPOPT's, and started from IPOPT's primal solution the solver must find it.
        assert!(r.objective >= jr * (1.0 - 1e-6), "{name}: lower objective than IPOPT");
        let su = flatten(&reference["slack_dyn"]);
        let ss = cbf_to_stage_major(&flatten(&reference["cbf_slack"]));
        let guess = Guess { x: &xr, u: &ur, slack: &su, sigma: &ss, lam: &[] };
        let r2 = solver.solve(&instance.params(), WarmStart::Guess(guess));
        let sol = solver.solution();
        let dx = sol.x.iter().zip(&xr).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let du = sol.u.iter().zip(&ur).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let dj = (r2.objective - jr).abs() / jr.abs().max(1e-12);
        eprintln!(
            "  {name} from IPOPT's solution: {:?} {} it, rel J {dj:.1e}, |dX| {dx:.1e}, |dU| {du:.1e}",
            r2.status, r2.iterations
        );
        assert_eq!(r2.status, Status::Converged, "{name}");
        assert!(dj <= 1e-6 && dx <= 1e-5 && du <= 1e-5, "{name} from IPOPT's solution");
        other_local.push(name.clone());
    }
    eprintln!("{matched} of {} fixtures match IPOPT from the fixture's start; other local solutions: {other_local:?}", list.len());
    assert!(other_local.is_empty(), "fixtures that reach another local solution: {other_local:?}");
    eprintln!("worst: rel J {:.1e}, X {:.1e}, U {:.1e}", worst.0, worst.1, worst.2);
}
