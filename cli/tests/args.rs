//! The command line of `mpc` as a user meets it: `--version`, the help of every command, "did
//! you mean" for misspelled flags and commands, shell completions, the usage errors (exit code
//! 2) and failures (exit code 1), no panic on a closed stdout, no progress when stderr is piped.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn mpc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mpc")).args(args).current_dir(root()).output().expect("run mpc")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs `mpc args`, expects exit code `code`, and returns stdout and stderr.
fn exits(args: &[&str], code: i32) -> (String, String) {
    let o = mpc(args);
    assert_eq!(
        o.status.code(),
        Some(code),
        "mpc {}\nstdout:\n{}\nstderr:\n{}",
        args.join(" "),
        stdout(&o),
        stderr(&o)
    );
    (stdout(&o), stderr(&o))
}

#[test]
fn version_is_the_crates() {
    for flag in ["--version", "-V"] {
        let (out, err) = exits(&[flag], 0);
        assert_eq!(out, format!("mpc {}\n", env!("CARGO_PKG_VERSION")));
        assert!(err.is_empty(), "{err}");
    }
    // Every subcommand has it too.
    let (out, _) = exits(&["solve", "--version"], 0);
    assert!(out.contains(env!("CARGO_PKG_VERSION")), "{out}");
}

#[test]
fn every_command_has_its_help() {
    for cmd in ["check", "generate", "solve", "simulate", "bench", "fk", "completions"] {
        let (long, _) = exits(&["help", cmd], 0);
        let (flag, _) = exits(&[cmd, "--help"], 0);
        assert_eq!(long, flag, "`mpc help {cmd}` and `mpc {cmd} --help`");
        assert!(long.contains(&format!("Usage: mpc {cmd}")), "{long}");
        let (short, _) = exits(&[cmd, "-h"], 0);
        assert!(short.len() < long.len() || cmd == "completions", "{cmd}: -h is the summary");
    }
    let (solve, _) = exits(&["help", "solve"], 0);
    for flag in
        ["--tol", "--max-iter", "--time-limit", "--mu-strategy", "--backend", "--repeat", "--instance"]
    {
        assert!(solve.contains(flag), "{flag} not in\n{solve}");
    }
    // The explanations that were in the usage text, now per flag.
    assert!(solve.contains("median solve time") && solve.contains("fewer Newton steps"), "{solve}");
    assert!(solve.contains("monotone") && solve.contains("adaptive"), "{solve}");
    let (out, _) = exits(&["solve", "--help"], 0);
    assert!(out.contains("--tol <TOL>"), "{out}");
    let (sim, _) = exits(&["help", "simulate"], 0);
    assert!(sim.contains("--scenario") && sim.contains("reach") && sim.contains("docs/demo"), "{sim}");
    let (bench, _) = exits(&["help", "bench"], 0);
    assert!(bench.contains("--horizons") && bench.contains("20, 40, 80"), "{bench}");
    let (top, _) = exits(&["--help"], 0);
    for cmd in ["check", "generate", "solve", "simulate", "bench", "fk", "completions", "$MPC_CACHE_DIR"] {
        assert!(top.contains(cmd), "{cmd} not in\n{top}");
    }
}

#[test]
fn no_command_is_a_usage_error() {
    let (out, err) = exits(&[], 2);
    assert!(out.is_empty(), "{out}");
    assert!(err.contains("Usage: mpc <COMMAND>") && err.contains("solve"), "{err}");
}

#[test]
fn misspellings_get_a_suggestion() {
    let (out, err) = exits(&["solve", "--tl", "1e-8", "--spec", "s.yaml", "--instance", "i.json"], 2);
    assert!(out.is_empty());
    assert!(err.contains("unexpected argument '--tl'") && err.contains("'--tol'"), "{err}");
    let (_, err) = exits(&["solve", "--spec", "s.yaml", "--instance", "i.json", "--max-itr", "5"], 2);
    assert!(err.contains("'--max-iter'"), "{err}");
    let (_, err) = exits(&["chek", "generated/specs/fetch_seed.yaml"], 2);
    assert!(err.contains("unrecognized subcommand 'chek'") && err.contains("'check'"), "{err}");
    let (_, err) = exits(&["simulate", "--scenario", "reahc"], 2);
    assert!(err.contains("`--scenario` is `reach`, not `reahc`"), "{err}");
}

#[test]
fn completions_are_scripts_on_stdout() {
    let (bash, err) = exits(&["completions", "bash"], 0);
    assert!(err.is_empty(), "{err}");
    for word in ["_mpc()", "solve", "simulate", "--mu-strategy", "adaptive", "--horizons"] {
        assert!(bash.contains(word), "{word} not in the bash script");
    }
    let (zsh, _) = exits(&["completions", "zsh"], 0);
    assert!(zsh.starts_with("#compdef mpc") && zsh.contains("solve"), "{}", &zsh[..zsh.len().min(200)]);
    let (fish, _) = exits(&["completions", "fish"], 0);
    assert!(fish.contains("complete -c mpc") && fish.contains("solve"));
    let (_, err) = exits(&["completions", "tcsh"], 2);
    assert!(err.contains("possible values") && err.contains("bash"), "{err}");
}

#[test]
fn the_old_rules_are_still_usage_errors() {
    let solve = ["solve", "--spec", "generated/specs/fetch_seed.yaml", "--instance", "i.json"];
    for (bad, what) in [
        (&["--tol", "-1"][..], "`--tol` must be in [1e-15, 1]"),
        (&["--tol", "0"], "`--tol` must be in [1e-15, 1]"),
        (&["--tol", "inf"], "`--tol` must be in [1e-15, 1]"),
        (&["--tol", "5e-324"], "`--tol` must be in [1e-15, 1]"),
        (&["--tol", "x"], "a tolerance like 1e-8"),
        (&["--max-iter", "0"], "`--max-iter` must be a whole number from 1 to 1000000"),
        (&["--max-iter", "1000000000"], "`--max-iter` must be a whole number from 1 to 1000000"),
        (&["--time-limit", "0"], "`--time-limit` must be positive"),
        (&["--time-limit", "nan"], "`--time-limit` must be positive"),
        (&["--backend", "fast"], "`--backend` is `generated` or `generic`, not `fast`"),
        (&["--mu-strategy", "fast"], "`--mu-strategy` is `monotone` or `adaptive`"),
        (&["--backend", "generic", "--mu-strategy", "adaptive"], "with the generated backend"),
        (&["--generic-config", "tuned"], "applies to `solve --backend generic`"),
        (&["--backend", "generated", "--generic-config", "tuned"], "applies to `solve --backend generic`"),
        (
            &["--backend", "generic", "--generic-config", "fast"],
            "`--generic-config` is `baseline` or `tuned`",
        ),
        (&["--repeat", "x"], "--repeat"),
        (&["extra"], "unexpected argument 'extra'"),
    ] {
        let (out, err) = exits(&[&solve[..], bad].concat(), 2);
        assert!(out.is_empty(), "{bad:?}: {out}");
        assert!(err.contains(what), "{bad:?}: `{what}` not in\n{err}");
    }
    for args in [
        &["bench", "--mu-strategy", "adaptive"][..],
        &["simulate", "--tol", "1e-8"],
        &["simulate", "--max-iter", "5"],
        &["check", "generated/specs/fetch_seed.yaml", "--time-limit", "1"],
        &["fk", "--spec", "generated/specs/tiago_wb.yaml", "--tol", "1e-8"],
    ] {
        let (_, err) = exits(args, 2);
        assert!(err.contains("unexpected argument"), "{args:?}: {err}");
    }
    let (_, err) = exits(&["solve", "--spec", "s.yaml"], 2);
    assert!(err.contains("--instance <FILE.json>"), "{err}");
    let (_, err) = exits(&["generate", "generated/specs/fetch_seed.yaml"], 2);
    assert!(err.contains("--out <FILE>"), "{err}");
    let (_, err) = exits(&["check"], 2);
    assert!(err.contains("<SPEC>"), "{err}");
    let (_, err) = exits(&["check", "a.yaml", "b.yaml"], 2);
    assert!(err.contains("unexpected argument 'b.yaml'"), "{err}");
    let (_, err) = exits(&["bench", "--horizons", "20,x"], 2);
    assert!(err.contains("--horizons"), "{err}");
    // A command that runs and fails is exit code 1, not a usage error.
    let (_, err) = exits(&["check", "no/such/spec.yaml"], 1);
    assert!(err.contains("no/such/spec.yaml"), "{err}");
}

#[test]
fn positional_and_flag_spec_are_the_same_for_check() {
    let (a, _) = exits(&["check", "generated/specs/fetch_seed.yaml"], 0);
    let (b, _) = exits(&["check", "--spec", "generated/specs/fetch_seed.yaml"], 0);
    let strip = |s: &str| s.lines().filter(|l| !l.contains(" ms")).collect::<Vec<_>>().join("\n");
    assert_eq!(strip(&a), strip(&b));
    assert!(a.contains("fetch_seed"), "{a}");
}

/// `mpc ... | true`: a reader that is gone is no panic (`println!` would panic with "failed
/// printing to stdout: Broken pipe"). A command whose result is its stdout has lost it: exit
/// code 141 (128 + SIGPIPE) and a line on stderr (issue 27; `cli/tests/no_loss.rs` has the
/// commands that write a file first). The help is clap's, printed as clap prints it.
#[test]
fn a_closed_stdout_is_not_a_panic() {
    for args in [
        &["check", "generated/specs/fetch_seed.yaml"][..],
        &[
            "fk",
            "--spec",
            "generated/specs/tiago_wb.yaml",
            "--state",
            "0,0,0,0.2,0.2,-1.0,-0.2,1.9,-1.57,1.2,0",
        ],
        &["completions", "bash"],
        &["help", "solve"],
    ] {
        for _ in 0..3 {
            let mut child = Command::new(env!("CARGO_BIN_EXE_mpc"))
                .args(args)
                .current_dir(root())
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .expect("run mpc");
            drop(child.stdout.take());
            let mut err = String::new();
            child.stderr.take().expect("stderr").read_to_string(&mut err).unwrap();
            let status = child.wait().unwrap();
            assert!(!err.contains("panicked"), "{args:?}: {err}");
            if args[0] == "help" {
                assert!(status.success(), "{args:?}: {status}: {err}");
            } else {
                assert_eq!(status.code(), Some(141), "{args:?}: {err}");
                assert!(err.contains("standard output was closed"), "{args:?}: {err}");
            }
        }
    }
}

/// Progress is for a terminal: with stderr piped, neither stream has a redrawn line.
#[test]
fn no_progress_when_piped() {
    let (out, err) = exits(&["bench", "--steps", "3", "--horizons", "20"], 0);
    assert!(out.contains("generic/generated"), "{out}");
    assert!(!out.contains('\r') && !err.contains('\r'), "{err:?}");
}
