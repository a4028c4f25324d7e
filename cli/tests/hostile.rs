//! Hostile command lines and files against the release `mpc` (issue 13, defects 5 to 9 and the
//! minor ones): no panic, no abort, no hang, nothing lost. Each reproducer is a named test;
//! `argument_vectors_never_panic` is the command-line campaign.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn spec(name: &str) -> String {
    root().join("generated/specs").join(name).display().to_string()
}

fn instance() -> String {
    root().join("tests/fixtures/crosscheck/22_loop_c5.instance.json").display().to_string()
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mpc-hostile-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `cmd`, killed after `limit`: its output, or `None` on a timeout.
fn run_for(mut cmd: Command, limit: Duration) -> Option<Output> {
    let mut child =
        cmd.stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().expect("run");
    let (mut out, mut err) = (child.stdout.take().unwrap(), child.stderr.take().unwrap());
    let reader = std::thread::spawn(move || {
        let mut b = Vec::new();
        let _ = out.read_to_end(&mut b);
        b
    });
    let err_reader = std::thread::spawn(move || {
        let mut b = Vec::new();
        let _ = err.read_to_end(&mut b);
        b
    });
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let (stdout, stderr) = (reader.join().unwrap(), err_reader.join().unwrap());
            return Some(Output { status, stdout, stderr });
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn mpc_in(args: &[&str], limit: Duration) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_mpc"));
    cmd.args(args).current_dir(root()).env("MPC_CACHE_DIR", std::env::temp_dir().join("mpc-hostile-cache"));
    run_for(cmd, limit).unwrap_or_else(|| panic!("mpc {} did not finish within {limit:?}", args.join(" ")))
}

/// Runs `mpc args` (60 s at most), expects exit code `code`; returns stderr.
fn exits(args: &[&str], code: i32) -> String {
    let o = mpc_in(args, Duration::from_secs(60));
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(code), "mpc {}\nstderr:\n{err}", args.join(" "));
    assert!(!err.contains("panicked"), "{err}");
    err
}

fn is_root() -> bool {
    Command::new("id").arg("-u").output().is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

/// `mpc simulate` with a whole-body spec (3-D obstacle points, an end-effector task) ran 160
/// steps of `InvalidInput`, the robot standing still, and exited 0 with a summary ("goal not
/// reached"). It is an error now, with a hint, and writes nothing: for a spec compiled into
/// the binary (TIAGo's) and for one that is not (Stretch's), refused from its validated spec
/// before a driver is built for it.
#[test]
fn simulate_refuses_a_spec_the_demo_loop_cannot_feed() {
    for (file, name) in [("tiago_wb.yaml", "tiago_wb"), ("stretch.yaml", "stretch")] {
        let dir = tmp(&format!("wb-simulate-{name}"));
        let out = dir.join("out");
        let err = exits(
            &["simulate", "--spec", &spec(file), "--duration", "0.5", "--out", &out.display().to_string()],
            1,
        );
        let what = format!("error: simulate: `{name}` has 3-D obstacle points and an end-effector task");
        assert!(err.contains(&what), "{err}");
        assert!(
            err.contains(
                "hint: give it a scenario of your own, `mpc simulate --spec SPEC --scenario FILE.yaml`"
            ) && err.contains("or `mpc bench --spec` for its model loop"),
            "{err}"
        );
        assert!(!err.contains("building its solver"), "a driver was built:\n{err}");
        assert!(!out.exists(), "{} was written", out.display());
    }
}

/// Defect 5: "The world file has no alias or node cap. A 463-byte world exhausted 6 GB."
#[test]
fn world_alias_bomb_is_refused() {
    let dir = tmp("bomb");
    let mut text = String::from("a: &a [x, x, x, x, x, x, x, x, x, x]\n");
    let names = ["a", "b", "c", "d", "e", "f", "g", "h", "i"];
    for w in names.windows(2) {
        text.push_str(&format!("{}: &{} [{}]\n", w[1], w[1], vec![format!("*{}", w[0]); 10].join(", ")));
    }
    text.push_str("walls: [*i]\n");
    let world = dir.join("bomb.yaml");
    std::fs::write(&world, text).unwrap();
    let start = Instant::now();
    let w = world.to_str().unwrap();
    let out = dir.join("out");
    let err = exits(&["simulate", "--world", w, "--duration", "1", "--out", out.to_str().unwrap()], 1);
    assert!(err.contains("bomb.yaml`:") && err.contains("more than 100000 YAML nodes"), "{err}");
    let err = exits(&["simulate", "--scenario", "reach", "--world", w, "--duration", "1"], 1);
    assert!(err.contains("YAML nodes"), "{err}");
    assert!(start.elapsed() < Duration::from_secs(10), "{:?}", start.elapsed());
    assert!(!out.exists(), "nothing written");
    let _ = std::fs::remove_dir_all(dir);
}

/// Minor: "reading /dev/zero runs until memory is exhausted, a FIFO blocks forever" (the world
/// and the instance files).
#[test]
fn world_and_instance_reads_refuse_devices_fifos_and_huge_files() {
    let dir = tmp("devices");
    let fifo = dir.join("fifo");
    let have_fifo = Command::new("mkfifo").arg(&fifo).status().is_ok_and(|s| s.success());
    let big = dir.join("big.json");
    std::fs::write(&big, vec![b' '; (16 << 20) + 1]).unwrap();
    let mut paths = vec!["/dev/zero".to_string(), dir.display().to_string()];
    if have_fifo {
        paths.push(fifo.display().to_string());
    }
    for p in &paths {
        let err = exits(
            &["simulate", "--world", p, "--duration", "1", "--out", dir.join("o").to_str().unwrap()],
            1,
        );
        assert!(err.contains("not a regular file"), "{p}: {err}");
        let err = exits(&["solve", "--spec", &spec("fetch_seed.yaml"), "--instance", p], 1);
        assert!(err.contains("not a regular file"), "{p}: {err}");
    }
    let err = exits(&["solve", "--spec", &spec("fetch_seed.yaml"), "--instance", big.to_str().unwrap()], 1);
    assert!(err.contains("larger than 16777216 bytes"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}

/// Defect 6: "`--duration` and `bench --steps` are unbounded. `1e9` aborts on a 1.6 TB
/// allocation, `1e20` panics with a capacity overflow, and `0.04` runs 0 steps and exits 0 with
/// a null clearance."
#[test]
fn duration_and_steps_are_bounded() {
    let dir = tmp("duration");
    let out = dir.join("o");
    let o = out.to_str().unwrap();
    for d in ["1e9", "1e20", "0", "-1", "nan", "inf", "3601", "x"] {
        let err = exits(&["simulate", "--duration", d, "--out", o], 2);
        assert!(err.contains("--duration"), "{d}: {err}");
        exits(&["bench", "--duration", d], 2);
        exits(&["simulate", "--scenario", "reach", "--duration", d, "--out", o], 2);
    }
    // Shorter than one step of the spec's dt (0.1 s): a usage error once the spec is known.
    let err = exits(&["simulate", "--duration", "0.04", "--out", o], 2);
    assert!(err.contains("at least one step") && err.contains("dt = 0.1 s"), "{err}");
    exits(&["bench", "--duration", "0.04"], 2);
    exits(&["simulate", "--scenario", "reach", "--duration", "0.04", "--out", o], 2);
    for k in ["1e9", "0", "-1", "100001", "18446744073709551616", "x"] {
        let err = exits(&["bench", "--steps", k], 2);
        assert!(err.contains("--steps"), "{k}: {err}");
    }
    exits(
        &[
            "solve",
            "--spec",
            &spec("fetch_seed.yaml"),
            "--instance",
            &instance(),
            "--repeat",
            "18446744073709551615",
        ],
        2,
    );
    assert!(!out.exists(), "nothing written");
    // One step is a run.
    exits(&["simulate", "--spec", &spec("fetch_seed.yaml"), "--duration", "0.1", "--out", o], 0);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(summary["clearance_min_m"].as_f64().is_some(), "a clearance, not null: {summary}");
    let _ = std::fs::remove_dir_all(dir);
}

/// Defect 7: "A wall from -1e308 to 1e308 sends plotters' key-point computation spinning
/// forever, and the LIDAR cannot see that wall."
#[test]
fn a_huge_wall_is_plotted_and_seen() {
    let dir = tmp("huge");
    let world = dir.join("huge.yaml");
    std::fs::write(&world, "walls:\n  - [-1e308, 2.0, 1e308, 2.0]\n").unwrap();
    let out = dir.join("o");
    let args = [
        "simulate",
        "--spec",
        &spec("fetch_seed.yaml"),
        "--world",
        world.to_str().unwrap(),
        "--duration",
        "2",
        "--out",
        out.to_str().unwrap(),
    ];
    let start = Instant::now();
    exits(&args, 0);
    assert!(start.elapsed() < Duration::from_secs(30), "{:?}", start.elapsed());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let c = summary["clearance_min_m"].as_f64().expect("a clearance");
    assert!(c > 1.5 && c <= 2.0 + 1e-9, "the wall is 2 m from the path: {c}");
    for f in ["map.svg", "overview.svg"] {
        assert!(std::fs::metadata(out.join(f)).unwrap().len() > 1000, "{f}");
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// Defect 8: "`--noise` is not validated. NaN and -1 act as 0. `inf` blinds the LIDAR and the
/// robot enters d_safe, with exit 0."
#[test]
fn noise_is_validated() {
    for n in ["nan", "NaN", "-1", "inf", "-inf", "1.01", "1e308", "x", ""] {
        let err = exits(&["simulate", "--noise", n], 2);
        // `-inf` is not a number to clap: an unexpected argument, a usage error all the same.
        assert!(err.contains("--noise") || n == "-inf", "{n}: {err}");
        exits(&["bench", "--noise", n], 2);
        exits(&["simulate", "--scenario", "reach", "--noise", n], 2);
    }
    for s in ["-1", "18446744073709551616", "1.5", "nan", ""] {
        exits(&["simulate", "--seed", s], 2);
    }
    let dir = tmp("noise");
    let o = dir.join("o");
    for n in ["0", "1"] {
        exits(
            &[
                "simulate",
                "--spec",
                &spec("fetch_seed.yaml"),
                "--noise",
                n,
                "--duration",
                "0.2",
                "--out",
                o.to_str().unwrap(),
            ],
            0,
        );
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// No temporary file left in `dir`.
fn no_temp_files(dir: &Path) {
    for e in std::fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.ends_with(".tmp"), "a temporary file is left: {name}");
    }
}

/// `mpc args` in `sh` with a file-size limit of 4 blocks (2 KiB) and SIGXFSZ ignored, so that a
/// write past it fails with EFBIG, as a full disk would.
fn mpc_limited(args: &[&str]) -> Output {
    let mut cmd = Command::new("sh");
    cmd.arg("-c")
        .arg("trap '' XFSZ; ulimit -f 4 && exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_mpc"))
        .args(args)
        .current_dir(root());
    run_for(cmd, Duration::from_secs(60)).expect("mpc under a file-size limit")
}

/// Defect 9: "Writes are not atomic. A write that fails halfway leaves a truncated `solve -o` or
/// `generate -o` file in place of the old one." A failed write leaves the previous output intact.
#[test]
fn a_failed_write_leaves_the_old_output_intact() {
    let dir = tmp("atomic");
    let old = "the previous output\n";
    let rs = dir.join("fetch.rs");
    let json = dir.join("solution.json");
    std::fs::write(&rs, old).unwrap();
    std::fs::write(&json, old).unwrap();
    // The new files are larger than 2 KiB: the write fails halfway.
    let o = mpc_limited(&["generate", &spec("fetch_seed.yaml"), "-o", rs.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("cannot write"), "{err}");
    assert_eq!(std::fs::read_to_string(&rs).unwrap(), old, "generate -o");
    let o = mpc_limited(&[
        "solve",
        "--spec",
        &spec("fetch_seed.yaml"),
        "--instance",
        &instance(),
        "-o",
        json.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read_to_string(&json).unwrap(), old, "solve -o");
    let sim = dir.join("sim");
    std::fs::create_dir_all(&sim).unwrap();
    std::fs::write(sim.join("map.svg"), old).unwrap();
    let o = mpc_limited(&[
        "simulate",
        "--spec",
        &spec("fetch_seed.yaml"),
        "--duration",
        "0.2",
        "--out",
        sim.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read_to_string(sim.join("map.svg")).unwrap(), old, "simulate --out");
    no_temp_files(&dir);
    no_temp_files(&sim);
    // A directory where the temporary file cannot be created: read-only (which binds only when
    // not root), or below a regular file (which binds for everyone).
    if !is_root() {
        use std::os::unix::fs::PermissionsExt;
        let ro = dir.join("ro");
        std::fs::create_dir_all(&ro).unwrap();
        std::fs::write(ro.join("fetch.rs"), old).unwrap();
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
        let err =
            exits(&["generate", &spec("fetch_seed.yaml"), "-o", ro.join("fetch.rs").to_str().unwrap()], 1);
        assert!(err.contains("cannot write"), "{err}");
        assert_eq!(std::fs::read_to_string(ro.join("fetch.rs")).unwrap(), old);
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    let below = rs.join("x.rs");
    let err = exits(&["generate", &spec("fetch_seed.yaml"), "-o", below.to_str().unwrap()], 1);
    assert!(err.contains("cannot write"), "{err}");
    assert_eq!(std::fs::read_to_string(&rs).unwrap(), old);
    // Without a limit, the same commands write the new files in place of the old ones.
    exits(&["generate", &spec("fetch_seed.yaml"), "-o", rs.to_str().unwrap()], 0);
    assert!(std::fs::read_to_string(&rs).unwrap().contains("fn "), "the new module");
    no_temp_files(&dir);
    let _ = std::fs::remove_dir_all(dir);
}

/// Defect 9: "`generate spec.yaml -o spec.yaml` overwrites its own input": no output may be an
/// input of the same call, by name, through a link or a hard link.
#[test]
fn an_output_is_never_an_input() {
    let dir = tmp("inputs");
    let s = dir.join("spec.yaml");
    let text = std::fs::read_to_string(spec("fetch_seed.yaml")).unwrap();
    // The spec's relative `urdf:` (if any) must resolve from the copy: write it next to the original.
    let s_orig = PathBuf::from(spec("fetch_seed.yaml"));
    std::fs::copy(&s_orig, &s).unwrap();
    let spec_text = || std::fs::read_to_string(&s).unwrap();
    let ss = s.to_str().unwrap();
    let err = exits(&["generate", ss, "-o", ss], 1);
    assert!(err.contains("refusing to write over it"), "{err}");
    assert_eq!(spec_text(), text);
    let link = dir.join("link.rs");
    std::os::unix::fs::symlink(&s, &link).unwrap();
    exits(&["generate", ss, "-o", link.to_str().unwrap()], 1);
    let hard = dir.join("hard.rs");
    std::fs::hard_link(&s, &hard).unwrap();
    exits(&["generate", ss, "-o", hard.to_str().unwrap()], 1);
    exits(
        &[
            "generate",
            "--spec",
            ss,
            "-o",
            dir.join("../").join(dir.file_name().unwrap()).join("spec.yaml").to_str().unwrap(),
        ],
        1,
    );
    assert_eq!(spec_text(), text);
    // solve: the spec and the instance.
    let inst = dir.join("i.json");
    std::fs::copy(instance(), &inst).unwrap();
    let before = std::fs::read(&inst).unwrap();
    exits(
        &[
            "solve",
            "--spec",
            &spec("fetch_seed.yaml"),
            "--instance",
            inst.to_str().unwrap(),
            "-o",
            inst.to_str().unwrap(),
        ],
        1,
    );
    exits(&["solve", "--spec", ss, "--instance", inst.to_str().unwrap(), "-o", ss], 1);
    assert_eq!(std::fs::read(&inst).unwrap(), before);
    assert_eq!(spec_text(), text);
    // simulate: the world is summary.json in the output directory.
    let out = dir.join("o");
    std::fs::create_dir_all(&out).unwrap();
    let world = out.join("summary.json");
    std::fs::write(&world, "walls: []\n").unwrap();
    let err = exits(
        &[
            "simulate",
            "--spec",
            &spec("fetch_seed.yaml"),
            "--world",
            world.to_str().unwrap(),
            "--duration",
            "0.2",
            "--out",
            out.to_str().unwrap(),
        ],
        1,
    );
    assert!(err.contains("refusing"), "{err}");
    assert_eq!(std::fs::read_to_string(&world).unwrap(), "walls: []\n");
    let _ = std::fs::remove_dir_all(dir);
}

/// Minor: "`--out \"\"` writes into the current directory": every path flag refuses "".
#[test]
fn empty_paths_are_usage_errors() {
    for args in [
        &["simulate", "--out", ""][..],
        &["simulate", "--world", ""],
        &["simulate", "--spec", ""],
        &["simulate", "--urdf", ""],
        &["generate", "", "-o", "x.rs"],
        &["generate", &spec("fetch_seed.yaml"), "-o", ""],
        &["solve", "--spec", &spec("fetch_seed.yaml"), "--instance", ""],
        &["solve", "--spec", &spec("fetch_seed.yaml"), "--instance", &instance(), "-o", ""],
        &["check", ""],
        &["bench", "--world", ""],
        &["fk", "--spec", ""],
    ] {
        let err = exits(args, 2);
        assert!(err.contains("cannot be empty"), "{args:?}: {err}");
    }
}

/// "eprintln! to a closed stderr can panic": an error with stderr closed exits 1, not 101.
#[test]
fn a_closed_stderr_does_not_panic() {
    for args in ["check /nonexistent.yaml", "simulate --world /nonexistent.yaml --duration 0.1"] {
        let o = Command::new("sh")
            .arg("-c")
            .arg(format!("exec 2>&- \"$0\" {args}"))
            .arg(env!("CARGO_BIN_EXE_mpc"))
            .current_dir(root())
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{args}");
    }
}

/// A cheap deterministic generator (splitmix64).
struct Gen(u64);

impl Gen {
    fn below(&mut self, n: usize) -> usize {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) % n.max(1) as u64) as usize
    }
}

/// The command-line campaign: 160 mutations of valid command lines (wrong, huge, negative,
/// NaN and infinite numbers, missing values, unknown flags, empty strings, directories,
/// devices and missing files as paths). None may panic or exit with another code than 0, 1 or
/// 2, or run over 10 s (the runs that are valid are 1 to 5 steps long).
#[test]
fn argument_vectors_never_panic() {
    let dir = tmp("argv");
    let out = dir.join("out");
    let sol = dir.join("sol.json");
    let rs = dir.join("gen.rs");
    let (seed, safe, wb) = (spec("fetch_seed.yaml"), spec("fetch_safe.yaml"), spec("tiago_wb.yaml"));
    let inst = instance();
    let (o, s, r) = (out.to_str().unwrap(), sol.to_str().unwrap(), rs.to_str().unwrap());
    let bases: Vec<Vec<&str>> = vec![
        vec!["check", &seed],
        vec!["generate", &seed, "-o", r],
        vec!["solve", "--spec", &seed, "--instance", &inst, "-o", s, "--repeat", "1"],
        vec![
            "solve",
            "--spec",
            &seed,
            "--instance",
            &inst,
            "--tol",
            "1e-8",
            "--max-iter",
            "50",
            "--time-limit",
            "1",
        ],
        vec!["simulate", "--spec", &seed, "--duration", "0.3", "--noise", "0.01", "--seed", "3", "--out", o],
        vec!["simulate", "--spec", &safe, "--duration", "0.2", "--out", o],
        vec!["bench", "--spec", &seed, "--steps", "2", "--horizons", "40"],
        vec!["fk", "--spec", &wb, "--json"],
        vec!["completions", "bash"],
    ];
    let values = [
        "",
        "0",
        "-0",
        "-1",
        "1e9",
        "1e20",
        "1e308",
        "-1e308",
        "nan",
        "NaN",
        "inf",
        "-inf",
        "18446744073709551616",
        "0x10",
        "1,2",
        "abc",
        "/",
        "/dev/zero",
        "/dev/null",
        "/nonexistent/x",
        ".",
        "0.04",
        "3e-324",
        "--",
        "-",
    ];
    let flags = [
        "--duration",
        "--noise",
        "--seed",
        "--steps",
        "--repeat",
        "--tol",
        "--max-iter",
        "--time-limit",
        "--horizon",
        "--horizons",
        "--world",
        "--out",
        "--spec",
        "--urdf",
        "--instance",
        "--state",
        "--backend",
        "--mu-strategy",
        "--scenario",
        "--frobnicate",
        "-x",
        "--json",
    ];
    let mut g = Gen(2024);
    let (mut counts, mut slowest) = ([0usize; 3], Duration::ZERO);
    for i in 0..160 {
        let base = &bases[i % bases.len()];
        let mut argv: Vec<String> = base.iter().map(|a| a.to_string()).collect();
        match g.below(5) {
            // A value replaced.
            0 | 1 => {
                let at = 1 + g.below(argv.len() - 1);
                argv[at] = values[g.below(values.len())].to_string();
            }
            // A flag with a hostile value added (or replacing the one given).
            2 => {
                let f = flags[g.below(flags.len())];
                if let Some(p) = argv.iter().position(|a| a == f) {
                    argv.drain(p..(p + 2).min(argv.len()));
                }
                argv.push(f.to_string());
                argv.push(values[g.below(values.len())].to_string());
            }
            // A value dropped (a flag without its value), or the last argument.
            3 => {
                let at = 1 + g.below(argv.len() - 1);
                argv.remove(at);
            }
            // A flag without a value at the end, or twice.
            _ => {
                let f = flags[g.below(flags.len())];
                argv.push(f.to_string());
                if g.below(2) == 0 {
                    argv.push(f.to_string());
                }
            }
        }
        // A valid horizon other than the compiled ones would build a driver (minutes): keep
        // `--horizon` and `--horizons` to hostile values.
        for w in 0..argv.len().saturating_sub(1) {
            if matches!(argv[w].as_str(), "--horizon" | "--horizons")
                && argv[w + 1].parse::<usize>().is_ok_and(|n| (1..=1000).contains(&n))
            {
                argv[w + 1] = "1001".into();
            }
            // Outputs go into the test's directory (or fail): never into the checkout or `/`.
            let failing = ["", "/dev/zero", "/dev/null", "/nonexistent/x"].contains(&argv[w + 1].as_str())
                || (argv[w + 1] == "/" && argv[0] != "simulate");
            if matches!(argv[w].as_str(), "--out" | "-o") && !failing {
                argv[w + 1] = dir.join(format!("o{i}")).display().to_string();
            }
            // A valid run longer than a few steps would only be slow.
            if argv[w] == "--duration" && argv[w + 1].parse::<f64>().is_ok_and(|d| d > 0.5) {
                argv[w + 1] = "0.5".into();
            }
            if argv[w] == "--steps" && argv[w + 1].parse::<usize>().is_ok_and(|k| k > 5) {
                argv[w + 1] = "1e9".into();
            }
            if argv[w] == "--repeat" && argv[w + 1].parse::<usize>().is_ok_and(|k| k > 5) {
                argv[w + 1] = "-1".into();
            }
        }
        // A simulate without --duration runs 16 s of steps, and bench without --steps 15 s.
        if argv[0] == "simulate" && !argv.iter().any(|a| a == "--duration") {
            argv.extend(["--duration".into(), "0.3".into()]);
        }
        if argv[0] == "bench" && !argv.iter().any(|a| a == "--steps") {
            argv.extend(["--steps".into(), "2".into()]);
        }
        let args: Vec<&str> = argv.iter().map(String::as_str).collect();
        let start = Instant::now();
        let o = mpc_in(&args, Duration::from_secs(10));
        let took = start.elapsed();
        slowest = slowest.max(took);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.contains("panicked"), "mpc {argv:?} panicked:\n{err}");
        let code = o.status.code().unwrap_or_else(|| panic!("mpc {argv:?} was killed by a signal:\n{err}"));
        assert!((0..=2).contains(&code), "mpc {argv:?}: exit code {code}\n{err}");
        counts[code as usize] += 1;
    }
    println!(
        "160 argument vectors: {} ok, {} failures, {} usage errors; slowest {slowest:?}",
        counts[0], counts[1], counts[2]
    );
    assert!(
        counts[2] > 20 && counts[1] > 5,
        "{counts:?}: the vectors reach both the parser and the commands"
    );
    let _ = std::fs::remove_dir_all(dir);
}
