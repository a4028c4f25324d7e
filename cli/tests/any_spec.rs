//! Issue 12, item 1: from a directory outside the workspace, with a spec and a URDF that are not
//! in the project, `mpc solve`, `mpc bench` and `mpc simulate` run with the generated backend.
//! The first call builds the spec's driver (`mpc_cli::driver`) in a cache directory of the
//! test's own; the second call on the same spec reuses it (it prints no build line). The
//! generated solution is checked against the generic backend on the same instance.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;

use common::{instance, N, SPEC, URDF};

fn mpc(dir: &Path, cache: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mpc"))
        .args(args)
        .current_dir(dir)
        .env("MPC_CACHE_DIR", cache)
        .output()
        .expect("mpc runs")
}

fn ok(o: &Output, what: &str) -> String {
    let (out, err) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "{what}: {}\nstdout:\n{out}\nstderr:\n{err}", o.status);
    format!("{out}{err}")
}

fn solution(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn a_spec_outside_the_project_solves_benches_and_simulates() {
    let dir: PathBuf = std::env::temp_dir().join(format!("mpc-any-spec-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let cache = dir.join("cache");
    std::fs::write(dir.join("testbot.urdf"), URDF).unwrap();
    std::fs::write(dir.join("robot.yaml"), SPEC).unwrap();
    std::fs::write(dir.join("i.json"), instance().to_string()).unwrap();

    // First call: the driver is built, then solves.
    let first = ok(
        &mpc(&dir, &cache, &["solve", "--spec", "robot.yaml", "--instance", "i.json", "-o", "s.json"]),
        "solve",
    );
    assert!(first.contains("building its solver"), "{first}");
    let s = solution(&dir.join("s.json"));
    assert_eq!(s["status"], "converged", "{s}");
    assert!(s["solver"].as_str().is_some_and(|n| n.contains("generated")), "{s}");
    assert_eq!(s["U"].as_array().map(Vec::len), Some(N));

    // Second call: the same driver, no build.
    let second = ok(
        &mpc(&dir, &cache, &["solve", "--spec", "robot.yaml", "--instance", "i.json", "-o", "s2.json"]),
        "solve again",
    );
    assert!(!second.contains("building"), "{second}");
    assert_eq!(solution(&dir.join("s2.json"))["objective"], s["objective"]);

    // A second new spec (the horizon one stage shorter) and a one-weight change (its default
    // is in the generated module, so it is a new driver too): each builds its module and the
    // driver only, in the target directory the first build filled. The times are reported,
    // not asserted (timing belongs to benchmarks). Measured (2026-12-24, 2 cores, the target
    // directory of `target/release/mpc`): first 43.5 s, second new spec 6.5 s, one-weight
    // change 6.1 s, a spec already built 0.075 s.
    let x0: Vec<String> =
        instance()["x0"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap().to_string()).collect();
    std::fs::write(dir.join("robot14.yaml"), SPEC.replace("steps: 15", "steps: 14")).unwrap();
    std::fs::write(dir.join("robotw.yaml"), SPEC.replace("x: 10.0, y: 10.0", "x: 20.0, y: 10.0")).unwrap();
    let make = ["instance", "--spec", "robot14.yaml", "--state", &x0.join(","), "-o", "i14.json"];
    ok(&mpc(&dir, &cache, &make), "instance for N = 14");
    let shorter = ok(
        &mpc(&dir, &cache, &["solve", "--spec", "robot14.yaml", "--instance", "i14.json", "-o", "s14.json"]),
        "solve, second spec",
    );
    let weight = ok(
        &mpc(&dir, &cache, &["solve", "--spec", "robotw.yaml", "--instance", "i.json", "-o", "sw.json"]),
        "solve, one weight changed",
    );
    let built = |out: &str| {
        out.lines()
            .find_map(|l| l.strip_prefix("mpc: built in "))
            .and_then(|r| r.split(' ').next())
            .and_then(|t| t.parse::<f64>().ok())
            .unwrap_or_else(|| panic!("no build line in {out}"))
    };
    println!(
        "driver builds: first {} s, a second new spec {} s, a one-weight change {} s",
        built(&first),
        built(&shorter),
        built(&weight)
    );
    for f in ["s14.json", "sw.json"] {
        assert_eq!(solution(&dir.join(f))["status"], "converged", "{f}");
    }

    // At a tight run-time tolerance, the generic backend on the same spec and instance agrees
    // with the generated one (1e-6 in the objective, as in tests/tests/generic_vs_generated.rs).
    let solve = ["solve", "--spec", "robot.yaml", "--instance", "i.json", "--tol", "1e-10", "-o"];
    ok(&mpc(&dir, &cache, &[&solve[..], &["t.json"]].concat()), "solve --tol 1e-10");
    ok(
        &mpc(&dir, &cache, &[&solve[..], &["g.json", "--backend", "generic"]].concat()),
        "solve --backend generic",
    );
    let (t, g) = (solution(&dir.join("t.json")), solution(&dir.join("g.json")));
    assert_eq!((t["status"].as_str(), g["status"].as_str()), (Some("converged"), Some("converged")));
    let (jg, jc) = (g["objective"].as_f64().unwrap(), t["objective"].as_f64().unwrap());
    assert!((jg - jc).abs() <= 1e-6 * jc.abs().max(1.0), "generated {jc}, generic {jg}");
    // The tuned configuration (one Clarabel solver kept across the repeats) reaches the same
    // point, and the solution file says which configuration solved it.
    let tuned =
        [&solve[..], &["gt.json", "--backend", "generic", "--generic-config", "tuned", "--repeat", "3"]];
    ok(&mpc(&dir, &cache, &tuned.concat()), "solve --backend generic --generic-config tuned");
    let gt = solution(&dir.join("gt.json"));
    assert_eq!(gt["status"].as_str(), Some("converged"), "{gt}");
    assert_eq!(
        (g["solver"].as_str(), gt["solver"].as_str()),
        (Some("generic (Clarabel SQP)"), Some("generic (Clarabel SQP, tuned)"))
    );
    let jt = gt["objective"].as_f64().unwrap();
    assert!((jt - jc).abs() <= 1e-6 * jc.abs().max(1.0), "generated {jc}, generic tuned {jt}");
    // The tolerance reached the solver: tighter residuals than at the spec's 1e-6.
    assert!(t["kkt"]["complementarity"].as_f64().unwrap() <= 1e-10, "{t}");

    // bench: the generated-vs-generic table for this robot.
    let bench = ok(&mpc(&dir, &cache, &["bench", "--spec", "robot.yaml", "--steps", "5"]), "bench");
    assert!(bench.contains("testbot") && bench.contains("generic/generated"), "{bench}");
    assert!(!bench.contains("building"), "{bench}");

    // simulate: the closed loop, its summary and plots.
    let sim = ok(
        &mpc(&dir, &cache, &["simulate", "--spec", "robot.yaml", "--duration", "1.0", "--out", "sim"]),
        "simulate",
    );
    assert!(sim.contains("testbot"), "{sim}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sim").join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["steps"].as_u64(), Some(10), "{summary}");
    let _ = std::fs::remove_dir_all(&dir);
}
