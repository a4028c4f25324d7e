//! Issue 14, acceptance 2: the `no_std` solver gives the std solver's solutions on the IPOPT
//! cross-check fixtures. The no_std side is `examples/firmware` (built on its own, outside this
//! workspace, so that mpc-runtime really is compiled without `std`: libm's math, no default
//! clock, a test clock given): its `solve_stdin` example is built and run by cargo from here, the
//! fixtures are sent to it, and each solution it returns is compared with this process's std
//! solver (the same spec, fetch_seed, compiled by `generated/`; the same settings, the same order
//! of solves). Every status and iteration count must be equal and every state, control and
//! objective equal to 1e-14 (relative, absolute below 1); how many are equal bit for bit is
//! printed. libm and the platform's math library differ in the last bit for some inputs (see
//! `mpc_runtime::math`), which is why bit equality is not required.
//!
//! The firmware build goes to `<target>/firmware` (CI's firmware step builds the same artifacts
//! there first, so this test only runs them).

#[path = "solver_common.rs"]
mod common;

use std::io::Write;
use std::process::{Command, Stdio};

use common::{fixture_paths, Fixture};
use mpc_generated::FetchSeed;
use mpc_runtime::solver::{Settings, Solver};

fn hex(v: &[f64]) -> String {
    v.iter().map(|x| format!("{:x}", x.to_bits())).collect::<Vec<_>>().join(" ")
}

fn unhex(field: &str) -> Vec<f64> {
    field.split_whitespace().map(|h| f64::from_bits(u64::from_str_radix(h, 16).unwrap())).collect()
}

/// `|a - b| / max(1, |b|)`, the largest over the entries.
fn worst(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs() / y.abs().max(1.0)).fold(0.0, f64::max)
}

#[test]
fn nostd_solver_matches_std_on_every_crosscheck_fixture() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf();
    let target = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).parent().unwrap().join("firmware");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut child = Command::new(cargo)
        .args(["run", "--quiet", "--release", "--locked", "--example", "solve_stdin", "--manifest-path"])
        .arg(root.join("examples/firmware/Cargo.toml"))
        .env("CARGO_TARGET_DIR", &target)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("cargo runs");

    let mut settings = Settings::for_problem::<FetchSeed>();
    settings.tolerance = 1e-10;
    settings.acceptable_tolerance = 1e-8;
    settings.max_iterations = 200;
    settings.time_limit = 1e6;
    let fixtures: Vec<Fixture> =
        fixture_paths().iter().map(|(n, p)| Fixture::load::<FetchSeed>(n, p)).collect();
    assert!(fixtures.len() >= 20, "{} fixtures", fixtures.len());
    let mut input = format!(
        "settings {:x} {:x} {}\n",
        settings.tolerance.to_bits(),
        settings.acceptable_tolerance.to_bits(),
        settings.max_iterations
    );
    for f in &fixtures {
        let i = &f.instance;
        assert!(i.targets.is_empty());
        input += &format!(
            "{}|{}|{}|{}|{}|{}|{}|{}\n",
            f.name,
            hex(&i.x0),
            hex(&i.xref),
            hex(&i.obstacles),
            hex(&f.x),
            hex(&f.u),
            hex(&f.slack),
            hex(&f.sigma)
        );
    }
    // Written from another thread: the child answers while it reads, and both pipes are finite.
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || stdin.write_all(input.as_bytes()));
    let out = child.wait_with_output().expect("the firmware example runs");
    writer.join().unwrap().expect("the instances are sent");
    assert!(out.status.success(), "solve_stdin failed: {:?}", out.status);
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();

    let build = lines.next().expect("a build line");
    println!("no_std side: {build}");
    // Built without `std`: no default clock (with `std` it would be `std_clock`).
    assert!(build.contains("default_clock=none"), "{build}");
    let std_solver = Solver::<FetchSeed>::new(settings).unwrap();
    assert!(std_solver.clock().is_some(), "this side has std");
    assert!(
        build.contains(&format!("workspace_bytes={} ", std_solver.workspace_bytes())),
        "the same buffers: {build}"
    );

    let mut solver = std_solver;
    let (mut identical, mut max_dev) = (0usize, 0.0f64);
    let mut count = 0;
    for (f, line) in fixtures.iter().zip(lines.by_ref()) {
        count += 1;
        let r = solver.solve(&f.instance.params(), f.generated_start());
        let sol = solver.solution();
        let fields: Vec<&str> = line.split('|').collect();
        let head: Vec<&str> = fields[0].split_whitespace().collect();
        assert_eq!(head[0], f.name);
        assert_eq!(head[1], format!("{:?}", r.status), "{}: status", f.name);
        assert_eq!(head[2], r.iterations.to_string(), "{}: iterations", f.name);
        let objective = f64::from_bits(u64::from_str_radix(head[3], 16).unwrap());
        let solve_time: f64 = head[4].parse().unwrap();
        assert!(solve_time > 0.0, "{}: the test clock is read", f.name);
        let (x, u) = (unhex(fields[1]), unhex(fields[2]));
        let dev = worst(&x, &sol.x).max(worst(&u, &sol.u)).max(worst(&[objective], &[r.objective]));
        assert!(dev <= 1e-14, "{}: no_std differs from std by {dev:e}", f.name);
        max_dev = max_dev.max(dev);
        identical += (objective.to_bits() == r.objective.to_bits() && x == sol.x && u == sol.u) as usize;
    }
    assert_eq!(count, fixtures.len(), "one solution per fixture");
    assert!(lines.next().is_none());
    println!("{count} fixtures: {identical} bit for bit identical, largest relative difference {max_dev:e}");
}
