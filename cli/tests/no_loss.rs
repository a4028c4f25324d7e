//! Issue 27, "no output lost": the file first, then the report; a closed stdout that loses a
//! result is an error; `simulate --out` publishes its directory whole, and an interrupted run
//! leaves neither temporary files nor a mix of old and new files.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mpc-no-loss-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `mpc args` with a standard output whose reader is already gone; (exit code, stderr).
#[allow(clippy::incompatible_msrv)]
fn with_closed_stdout(args: &[&str], cwd: &Path) -> (Option<i32>, String) {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let o = Command::new(env!("CARGO_BIN_EXE_mpc"))
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stdout(writer)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!err.contains("panicked"), "{err}");
    (o.status.code(), err)
}

/// Defect "`mpc solve -o FILE | head -1` exits 0 and never writes FILE": the file is written
/// before anything is printed, so a closed stdout loses only the report, and the exit code is
/// the solve's. A command whose result is its stdout (`check`, `fk`) exits 141 with a message
/// instead of 0 when that result is lost.
#[test]
fn a_closed_stdout_loses_no_file_and_is_an_error_where_it_loses_the_result() {
    let dir = scratch("stdout");
    let spec = root().join("generated/specs/fetch_seed.yaml");
    let inst = root().join("tests/fixtures/crosscheck/07_box_ahead_cbf_cold.instance.json");
    let out = dir.join("sol.json");
    let (code, err) = with_closed_stdout(
        &[
            "solve",
            "--spec",
            &spec.to_string_lossy(),
            "--instance",
            &inst.to_string_lossy(),
            "-o",
            &out.to_string_lossy(),
        ],
        &dir,
    );
    assert_eq!(code, Some(0), "{err}");
    let sol: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).expect("the file is written")).unwrap();
    assert_eq!(sol["status"], "converged");
    let gen = dir.join("m.rs");
    let (code, err) =
        with_closed_stdout(&["generate", &spec.to_string_lossy(), "-o", &gen.to_string_lossy()], &dir);
    assert_eq!(code, Some(0), "{err}");
    assert!(std::fs::read_to_string(&gen).unwrap().starts_with("// @generated"));
    for args in [vec!["check", "generated/specs/fetch_seed.yaml"], vec!["completions", "bash"]] {
        let (code, err) = with_closed_stdout(&args, &root());
        assert_eq!(code, Some(141), "{args:?}: {err}");
        assert!(err.contains("standard output was closed"), "{args:?}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every file and directory under `dir`, relative, sorted.
fn tree(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let p = e.path();
            out.push(p.strip_prefix(dir).unwrap().display().to_string());
            if p.is_dir() {
                stack.push(p);
            }
        }
    }
    out.sort();
    out
}

/// The `simulate` outputs of the default run, written as "old" files.
fn old_outputs(out: &Path) {
    for d in [out.to_path_buf(), out.join("fetch_seed")] {
        std::fs::create_dir_all(&d).unwrap();
        for f in [
            "summary.json",
            "map.svg",
            "clearance.svg",
            "joints.svg",
            "solve_time.svg",
            "overview.svg",
            "replay.html",
        ] {
            std::fs::write(d.join(f), "OLD").unwrap();
        }
    }
}

/// Whether every file under `out` is old (`Some(true)`), none is (`Some(false)`), or a mix.
fn all_old(out: &Path) -> Option<bool> {
    let files: Vec<PathBuf> = tree(out).iter().map(|r| out.join(r)).filter(|p| p.is_file()).collect();
    let old = files.iter().filter(|p| std::fs::read(p).is_ok_and(|b| b == b"OLD")).count();
    if old == files.len() {
        Some(true)
    } else if old == 0 {
        Some(false)
    } else {
        None
    }
}

/// Temporary files of ours beside or inside `out`.
fn temporaries(parent: &Path) -> Vec<String> {
    tree(parent).into_iter().filter(|p| p.contains(".mpc-tmp-") || p.ends_with(".tmp")).collect()
}

/// Defects "`simulate --out` replaces its files one by one" and "a kill can leave a `.tmp` file
/// beside an output": runs interrupted by SIGTERM at 40 moments from the start to past the end
/// leave the old directory or the new one, never a mix, and no temporary file; a run killed by
/// SIGKILL cannot clean up, and the next run removes what it left.
#[test]
fn simulate_publishes_its_directory_whole_even_when_interrupted() {
    let parent = scratch("simulate");
    let out = parent.join("out");
    let simulate = |out: &Path| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_mpc"));
        c.args(["simulate", "--duration", "10", "--out"]).arg(out).current_dir(root());
        c.stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::null());
        c
    };
    // How long a whole run takes here.
    old_outputs(&out);
    let start = std::time::Instant::now();
    assert!(simulate(&out).status().unwrap().success());
    let whole = start.elapsed();
    assert_eq!(all_old(&out), Some(false));
    let new_tree = tree(&out);
    let mut outcomes = [0usize; 2];
    for i in 0..40 {
        old_outputs(&out);
        let mut child = simulate(&out).spawn().unwrap();
        std::thread::sleep(whole.mul_f64(f64::from(i) / 32.0));
        let _ = Command::new("kill").args(["-TERM", &child.id().to_string()]).status();
        let status = child.wait().unwrap();
        let old = all_old(&out)
            .unwrap_or_else(|| panic!("a mix after SIGTERM at {i}/32 of a run: {:?}", tree(&out)));
        outcomes[usize::from(old)] += 1;
        if !old {
            assert_eq!(tree(&out), new_tree, "the new directory is whole");
        }
        assert_eq!(temporaries(&parent), Vec::<String>::new(), "after SIGTERM at {i}/32 ({status})");
    }
    eprintln!(
        "SIGTERM: {} runs left the old directory, {} the new one (a run takes {whole:?})",
        outcomes[1], outcomes[0]
    );
    assert!(outcomes[1] > 0, "no run was interrupted before it published");

    old_outputs(&out);
    let mut child = simulate(&out).spawn().unwrap();
    std::thread::sleep(whole.mul_f64(0.5));
    let _ = child.kill();
    let _ = child.wait();
    assert!(all_old(&out).is_some(), "a mix after SIGKILL: {:?}", tree(&out));
    assert!(simulate(&out).status().unwrap().success());
    assert_eq!(temporaries(&parent), Vec::<String>::new(), "the next run removes what SIGKILL left");
    assert_eq!(all_old(&out), Some(false));

    // A directory of the user's own files is not replaced.
    let mine = parent.join("mine");
    std::fs::create_dir_all(&mine).unwrap();
    std::fs::write(mine.join("notes.md"), "mine").unwrap();
    let o = simulate(&mine).stderr(Stdio::piped()).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("`notes.md`") && err.contains("refusing to replace it"), "{err}");
    assert_eq!(tree(&mine), vec!["notes.md".to_string()]);
    let _ = std::fs::remove_dir_all(&parent);
}
