//! Issue 13, "Hostile inputs", spec side: each reproducer of the campaign as a named regression
//! test. Each asserts a located error (or a clean load) and bounded work; none times itself (the
//! figures are printed, for the closing note, not asserted).

use std::path::Path;
use std::time::Instant;

use mpc_spec::{load_str, Diagnostic, ErrorKind, LoadOptions, Report, MAX_JOINTS};

const BASE: &str = "base: { type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.0 }";

/// A valid listed spec with `line` replacing the `horizon` line when it starts with `horizon`,
/// else appended.
fn spec(replace: &[(&str, &str)]) -> String {
    let mut s = format!(
        "robot: demo\n{BASE}\njoints:\n  list:\n    - {{ name: lift, type: prismatic, lower: 0.0, upper: 0.4, max_velocity: 0.1 }}\n    - {{ name: wrist, type: continuous, max_velocity: 2.0 }}\nhorizon: {{ steps: 10, dt: 0.1 }}\ncost:\n  Q: {{ \"*\": 1.0 }}\n  R: {{ \"*\": 0.1 }}\n"
    );
    for (from, to) in replace {
        assert!(s.contains(from), "{from}");
        s = s.replacen(from, to, 1);
    }
    s
}

fn load(src: &str) -> Result<mpc_spec::Problem, Report> {
    load_str(Path::new("hostile.yaml"), src, &LoadOptions::default())
}

fn fail(src: &str) -> Report {
    match load(src) {
        Ok(_) => panic!("loaded but should fail:\n{src}"),
        Err(r) => r,
    }
}

/// The one diagnostic of `kind` in the report, which must be located (line, column, path).
fn located(report: &Report, kind: ErrorKind) -> &Diagnostic {
    let d =
        report.diagnostics.iter().find(|d| d.kind == kind).unwrap_or_else(|| panic!("no {kind}: {report}"));
    assert!(d.line.is_some() && d.column.is_some(), "unlocated: {report}");
    d
}

/// Defect 1: `dt: 1e154`, a weight >= 9e307, `d_safe: 1e155` passed the spec and overflowed
/// in codegen (`codegen/src/sym.rs:123: non-finite constant inf`, exit 101). Each is now an
/// `out-of-range` error at the number, with the expected range and a hint.
#[test]
fn defect_01_large_finite_numbers_are_out_of_range() {
    let obst = "obstacles: { count: 2, d_safe: 0.5, gamma: 0.2, cbf_stages: 4, slack_weight: 10.0 }\n";
    let with_obst = |from: &str, to: &str| {
        let mut s = spec(&[]);
        s.push_str(&obst.replace(from, to));
        s
    };
    let cases: Vec<(String, &str)> = vec![
        (spec(&[("dt: 0.1", "dt: 1e154")]), "horizon.dt"),
        (spec(&[("dt: 0.1", "dt: 11")]), "horizon.dt"),
        (spec(&[("Q: { \"*\": 1.0 }", "Q: { \"*\": 9e307 }")]), "cost.Q.*"),
        (spec(&[("R: { \"*\": 0.1 }", "R: { \"*\": 1e13 }")]), "cost.R.*"),
        (spec(&[("max_linear_velocity: 1.0", "max_linear_velocity: 1e200")]), "base.max_linear_velocity"),
        (spec(&[("max_velocity: 2.0", "max_velocity: 1e4")]), "joints.list[1].max_velocity"),
        (spec(&[("upper: 0.4", "upper: 1e300")]), "joints.list[0].upper"),
        (with_obst("d_safe: 0.5", "d_safe: 1e155"), "obstacles.d_safe"),
        (with_obst("slack_weight: 10.0", "slack_weight: 1e300"), "obstacles.slack_weight"),
        (
            format!("{}dynamics_slack: {{ lower: -1e200, upper: 1.0, weight: 1.0 }}\n", spec(&[])),
            "dynamics_slack.lower",
        ),
        (format!("{}solver: {{ time_limit: 1e10 }}\n", spec(&[])), "solver.time_limit"),
    ];
    for (src, path) in &cases {
        let r = fail(src);
        let d = located(&r, ErrorKind::OutOfRange);
        assert_eq!(d.yaml_path, *path, "{r}");
        assert!(d.expected.contains(" in "), "{r}");
        assert!(d.hint.as_deref().is_some_and(|h| h.contains("Limits")), "{r}");
        assert_eq!(r.diagnostics.len(), 1, "{r}");
    }
    // The ends of the ranges are accepted.
    let edge = spec(&[
        ("dt: 0.1", "dt: 10"),
        ("Q: { \"*\": 1.0 }", "Q: { \"*\": 1e12 }"),
        ("max_linear_velocity: 1.0", "max_linear_velocity: 1e3"),
        ("upper: 0.4", "upper: 1e4"),
    ]);
    if let Err(r) = load(&edge) {
        panic!("{r}");
    }
}

/// Generates a listed spec of `joints` joints.
fn joints_spec(joints: usize) -> String {
    let mut s = format!("robot: many\n{BASE}\njoints:\n  list:\n");
    for i in 0..joints {
        s.push_str(&format!(
            "    - {{ name: j{i}, type: revolute, lower: -1.0, upper: 1.0, max_velocity: 1.0 }}\n"
        ));
    }
    s.push_str("horizon: { steps: 20, dt: 0.1 }\ncost:\n  Q: { \"*\": 1.0 }\n  R: { \"*\": 0.1 }\n");
    s
}

/// Defect 4a: 500 / 1,000 / 2,000 joints took 4 s / 18 s / 104 s in `check` (150 KB spec).
/// Joints are now capped at `MAX_JOINTS` with a located `out-of-range` error; the cap itself
/// loads (its generation is timed in `mpc-codegen`'s `hostile` test).
#[test]
fn defect_04a_joints_are_capped() {
    let t = Instant::now();
    let r = fail(&joints_spec(2000));
    let d = located(&r, ErrorKind::OutOfRange);
    assert_eq!(d.yaml_path, "joints.list", "{r}");
    assert!(d.message.contains(&MAX_JOINTS.to_string()), "{r}");
    println!("2000 joints rejected in {:?}", t.elapsed());
    let t = Instant::now();
    let p = load(&joints_spec(MAX_JOINTS)).unwrap_or_else(|r| panic!("{r}"));
    assert_eq!(p.nx(), 3 + MAX_JOINTS);
    println!("{MAX_JOINTS} joints loaded in {:?}", t.elapsed());
    assert!(load(&joints_spec(MAX_JOINTS + 1)).is_err());
}

/// Defect 4b: a long YAML line cost quadratic time (`yaml.rs` copied the rest of the line per
/// event): a 200 KB flow list took 16 s. Lines over 64 KiB are now a located `yaml-syntax`
/// error, and a line just under the cap is parsed in linear time.
#[test]
fn defect_04b_long_lines_are_linear_and_capped() {
    let flow = |bytes: usize| {
        let items = vec!["1"; bytes / 3].join(", ");
        spec(&[("dt: 0.1 }", &format!("dt: 0.1, extra: [{items}] }}"))])
    };
    let t = Instant::now();
    let r = fail(&flow(200_000));
    let d = located(&r, ErrorKind::YamlSyntax);
    assert_eq!(d.line, Some(7), "{r}");
    println!("200 KB line rejected in {:?}", t.elapsed());
    let t = Instant::now();
    let r = fail(&flow(60_000));
    let d = located(&r, ErrorKind::UnknownKey);
    assert_eq!(d.yaml_path, "horizon.extra", "{r}");
    println!("60 KB flow list parsed in {:?}", t.elapsed());
    // A line of many nodes that are each located and reported (60 KB, 6,000 errors).
    let keys: Vec<String> = (0..6000).map(|i| format!("k{i}: 1")).collect();
    let src = spec(&[("Q: { \"*\": 1.0 }", &format!("Q: {{ \"*\": 1.0, {} }}", keys.join(", ")))]);
    let t = Instant::now();
    let r = fail(&src);
    assert_eq!(r.diagnostics.len(), 6000);
    println!("6,000 errors on one 60 KB line in {:?}", t.elapsed());
}

/// Defect 4c: a diagnostic reprinted a 500 KB line in full. The quoted line is now cut around
/// the column, the carets still under the offending text.
#[test]
fn defect_04c_long_lines_are_cut_in_diagnostics() {
    let pad = "x".repeat(30_000);
    let src = spec(&[("dt: 0.1 }", &format!("dt: 0.1, note: {pad}, bad: 1 }}"))]);
    let r = fail(&src);
    let d = r.diagnostics.iter().find(|d| d.yaml_path == "horizon.bad").unwrap_or_else(|| panic!("{r}"));
    let shown = d.source_line.as_deref().unwrap_or("");
    assert!(shown.chars().count() < 300, "{shown}");
    assert!(shown.starts_with('…') && shown.contains("bad: 1"), "{shown}");
    let text = r.to_string();
    assert!(text.len() < 2000, "{text}");
    // The carets sit under `note` and under `bad` (characters, not bytes: `…` is 3 bytes).
    let lines: Vec<&str> = text.lines().collect();
    let mut under = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        if let Some(col) = l.chars().position(|c| c == '^') {
            let word: String = lines[i - 1].chars().skip(col).take(3).collect();
            under.push(word);
        }
    }
    assert_eq!(under, ["not", "bad"], "{text}");
}

/// A whole file over the cap is refused before it is parsed.
#[test]
fn defect_04_spec_size_is_capped() {
    let mut src = spec(&[]);
    src.push_str(&format!("# {}\n", "y".repeat(1 << 20)));
    let r = fail(&src);
    assert_eq!(r.kinds(), [ErrorKind::SpecUnreadable], "{r}");
    assert!(r.to_string().contains(&mpc_spec::MAX_SPEC_BYTES.to_string()));
}

/// Deep nesting is a located error, not a stack overflow when the tree is dropped.
#[test]
fn defect_04_deep_nesting_is_capped() {
    let deep = format!("{}{}", "[".repeat(20_000), "]".repeat(20_000));
    let r = fail(&spec(&[("dt: 0.1 }", &format!("dt: 0.1, extra: {deep} }}"))]));
    let m = &located(&r, ErrorKind::YamlSyntax).message;
    assert!(m.contains("nest") || m.contains("recursion limit"), "{r}");
    // Under the parser's own limit, our cap on the tree's depth holds.
    let deep = format!("{}{}", "[".repeat(100), "]".repeat(100));
    let r = fail(&spec(&[("dt: 0.1 }", &format!("dt: 0.1, extra: {deep} }}"))]));
    assert!(located(&r, ErrorKind::YamlSyntax).message.contains("nest"), "{r}");
}

/// Defect 10: `robot: n` (and `N`, `m`, `N_X`) collided with a generated const (E0428);
/// `robot: "Self"` or a joint named `Theta` collided without a location. Each is now a located
/// `name-collision` or `invalid-name` error at `check`.
#[test]
fn defect_10_generated_name_collisions_are_located() {
    for robot in ["n", "N", "m", "N_X", "n_x", "NTUNE", "D_T", "ok", "some", "f64", "core"] {
        let r = fail(&spec(&[("robot: demo", &format!("robot: {robot}"))]));
        let d = located(&r, ErrorKind::NameCollision);
        assert_eq!(d.yaml_path, "robot", "{r}");
    }
    for robot in ["\"Self\"", "self", "crate", "super", "Fn", "_1", "__"] {
        let r = fail(&spec(&[("robot: demo", &format!("robot: {robot}"))]));
        let d = located(&r, ErrorKind::InvalidName);
        assert_eq!(d.yaml_path, "robot", "{r}");
    }
    for joint in ["Theta", "OMEGA", "V", "Lift", "LIFT"] {
        let r = fail(&spec(&[("name: wrist", &format!("name: {joint}"))]));
        let d = located(&r, ErrorKind::NameCollision);
        assert!(d.yaml_path.ends_with(".name"), "{r}");
    }
}

/// `robot: mpc_cli` passed `check` and `generate`, but its module `pub mod mpc_cli { ... }` at
/// the root of a driver crate (whose `main` calls `mpc_cli::main_with`) shadowed the crate, and
/// the driver did not compile. Every robot whose module (its lower case) is a crate the
/// generated code, a driver or a firmware crate names at its root, or a primitive type, is now a
/// `name-collision` at the name, naming the reserved list, with another name as the hint.
#[test]
fn reserved_robot_names_are_refused_at_the_name() {
    let crates = [
        "std",
        "core",
        "alloc",
        "proc_macro",
        "test",
        "mpc_runtime",
        "mpc_cli",
        "mpc_codegen",
        "mpc_spec",
        "mpc_sim",
        "mpc_generic",
        "mpc_generated",
    ];
    for c in crates {
        assert!(mpc_spec::names::RESERVED_MODULES.contains(&c), "{c} is not reserved");
    }
    let list = mpc_spec::names::RESERVED_MODULES.join(", ");
    for name in mpc_spec::names::RESERVED_MODULES {
        for robot in [name.to_string(), name.to_uppercase()] {
            let r = fail(&spec(&[("robot: demo", &format!("robot: {robot}"))]));
            assert_eq!(r.kinds(), [ErrorKind::NameCollision], "{r}");
            let d = located(&r, ErrorKind::NameCollision);
            assert_eq!((d.line, d.column, d.yaml_path.as_str()), (Some(1), Some(8), "robot"), "{r}");
            assert!(d.message.contains(&format!("robot name `{robot}`")), "{r}");
            assert!(d.message.contains(&format!("its module `{name}`")), "{r}");
            assert!(d.message.contains(&format!("(reserved module names: {list})")), "{r}");
            assert_eq!(d.hint.as_deref(), Some(format!("try `{robot}_robot`").as_str()), "{r}");
        }
    }
    for near in ["mpc_cli2", "MPC_CLI2", "mpc_cli_robot", "mpc", "tests", "std2", "testbot", "core_arm"] {
        let src = spec(&[("robot: demo", &format!("robot: {near}"))]);
        let p = load(&src).unwrap_or_else(|r| panic!("`{near}` was refused:\n{r}"));
        assert_eq!(p.name, near);
    }
}

/// `solver.tolerance: 5.0e-324` passed the range (0, 1] and failed in the solver (its tenth, the
/// warm start's barrier parameter, is 0). The tolerances' range is now [1e-15, 1]
/// (`MIN_TOLERANCE`, `MAX_TOLERANCE`), an `out-of-range` error at the number naming it; the
/// solver's ranges are exported for the command line's flags.
#[test]
fn tolerances_below_1e_15_are_out_of_range() {
    use mpc_spec::{MAX_ITERATIONS, MAX_TIME_LIMIT, MAX_TOLERANCE, MIN_TOLERANCE};
    assert_eq!(
        (MIN_TOLERANCE, MAX_TOLERANCE, MAX_ITERATIONS, MAX_TIME_LIMIT),
        (1e-15, 1.0, 1_000_000, 3600.0)
    );
    for (solver, key, value) in [
        ("{ tolerance: 5.0e-324 }", "tolerance", "5.0e-324"),
        ("{ tolerance: 1.0e-16 }", "tolerance", "1.0e-16"),
        ("{ tolerance: 0.0 }", "tolerance", "0.0"),
        ("{ tolerance: 1.5 }", "tolerance", "1.5"),
        ("{ tolerance: 1.0e-6, acceptable_tolerance: 5.0e-324 }", "acceptable_tolerance", "5.0e-324"),
    ] {
        let src = spec(&[]) + &format!("solver: {solver}\n");
        let r = fail(&src);
        assert_eq!(r.kinds(), [ErrorKind::OutOfRange], "{r}");
        let d = located(&r, ErrorKind::OutOfRange);
        let line = src.lines().position(|l| l.starts_with("solver:")).expect("solver line") + 1;
        let column = src.lines().nth(line - 1).and_then(|l| l.find(&format!("{key}: {value}"))).expect("key")
            + key.len()
            + 3;
        assert_eq!((d.line, d.column), (Some(line), Some(column)), "{r}");
        assert_eq!(d.yaml_path, format!("solver.{key}"), "{r}");
        assert_eq!(d.message, format!("`solver.{key}` must be in [1e-15, 1], found {value}"), "{r}");
        assert_eq!(d.expected, "a number in [1e-15, 1]", "{r}");
    }
    for solver in [
        "{ tolerance: 1.0e-15 }",
        "{ tolerance: 1.0e-15, acceptable_tolerance: 1.0e-15 }",
        "{ tolerance: 1.0, acceptable_tolerance: 1.0 }",
        "{ max_iterations: 1000000, time_limit: 3600 }",
    ] {
        let p = load(&(spec(&[]) + &format!("solver: {solver}\n")))
            .unwrap_or_else(|r| panic!("`solver: {solver}` was refused:\n{r}"));
        assert!(p.solver.tolerance >= MIN_TOLERANCE && p.solver.acceptable_tolerance >= p.solver.tolerance);
    }
    let p = load(&(spec(&[]) + "solver: { tolerance: 1.0e-15 }\n")).expect("loads");
    assert_eq!((p.solver.tolerance, p.solver.acceptable_tolerance), (1e-15, 1e-4));
    let r = fail(&(spec(&[]) + "solver: { max_iterations: 1000001 }\n"));
    assert_eq!(
        located(&r, ErrorKind::OutOfRange).expected,
        format!("an integer in 1..={MAX_ITERATIONS}"),
        "{r}"
    );
}

/// Defect 11 (spec part): a non-UTF-8 spec got no byte or line. Now the error names the byte
/// offset, line and column of the first invalid byte.
#[test]
fn defect_11_non_utf8_spec_is_located() {
    let dir = std::env::temp_dir().join(format!("mpc-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    let path = dir.join("latin1.yaml");
    let mut bytes = spec(&[]).into_bytes();
    let at = bytes.windows(4).position(|w| w == b"lift").unwrap_or(0);
    bytes[at + 1] = 0xe9; // `l\xe9ft`, Latin-1
    std::fs::write(&path, &bytes).unwrap_or_else(|e| panic!("{e}"));
    let r = mpc_spec::load(&path).expect_err("not UTF-8");
    let d = &r.diagnostics[0];
    assert_eq!(d.kind, ErrorKind::SpecUnreadable, "{r}");
    assert_eq!(d.line, Some(5), "{r}");
    let line_start = bytes[..at].iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    assert_eq!(d.column, Some(at + 1 - line_start + 1), "{r}");
    assert!(d.message.contains(&format!("byte offset {}", at + 1)), "{r}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Minor: reading `/dev/zero` ran until memory was exhausted, a FIFO blocked forever. Specs
/// that are not regular files are refused without being opened.
#[cfg(unix)]
#[test]
fn minor_devices_and_fifos_are_refused() {
    for dev in ["/dev/zero", "/dev/null"] {
        if Path::new(dev).exists() {
            let r = mpc_spec::load(dev).expect_err(dev);
            assert_eq!(r.kinds(), [ErrorKind::SpecUnreadable], "{r}");
            assert!(r.to_string().contains("not a regular file"), "{r}");
        }
    }
    let dir = std::env::temp_dir().join(format!("mpc-hostile-fifo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    let fifo = dir.join("spec.yaml");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status().is_ok_and(|s| s.success());
    if made {
        let r = mpc_spec::load(&fifo).expect_err("fifo");
        assert!(r.to_string().contains("not a regular file"), "{r}");
    }
    let r = mpc_spec::load(&dir).expect_err("directory");
    assert!(r.to_string().contains("directory"), "{r}");
    let _ = std::fs::remove_dir_all(&dir);
}
