//! Any spec at the command line: `mpc solve | simulate | bench --spec ANY.yaml` with the
//! generated backend.
//!
//! The `mpc` binary has the reference problems compiled in. For any other spec, the problem's
//! module is generated (as `mpc generate` would) into a small **driver crate**: a `main` that is
//! [`main_with`](crate::main_with) with that problem's [`entry`](crate::entry), i.e. this same
//! command with one more problem compiled in. The driver is built with cargo in release mode
//! once, and the command line is handed over to it; later calls on the same spec find it built
//! and start it at once.
//!
//! # Where things go
//! - The driver crates: `<cache>/drivers/<key>/` (`Cargo.toml`, `Cargo.lock`, `src/`, and the
//!   stamp `built`), where `<cache>` is `$MPC_CACHE_DIR`, else `$XDG_CACHE_HOME/wbmpc`, else
//!   `$HOME/.cache/wbmpc`; with none of the three set, `mpc` refuses (no shared fallback such as
//!   the temp directory). `<key>` is the FNV-1a hash of the generated modules' `FINGERPRINT`s
//!   (16 hex digits): the same generated code, the same driver.
//! - The build: the target directory this `mpc` was built in when it runs from one (`cargo run`
//!   or `target/release/mpc` of a checkout) and that directory is the user's own, so that the
//!   runtime, the simulator and the generic solver are not compiled a second time; else
//!   `<cache>/target`, shared by every driver. `$MPC_DRIVER_TARGET_DIR` overrides both.
//! - The sources: the driver depends on this checkout's crates by path (`mpc-cli`,
//!   `mpc-runtime`), found where this binary was built from, or at `$MPC_SOURCE_DIR`, with its
//!   `Cargo.lock` so that every dependency has the version the project was tested with.
//!
//! # What is trusted (SECURITY.md, "The driver cache")
//! - The cache, every directory of it on the way to a driver, and the target directory's
//!   `release/` are the current user's and writable by no one else ([`crate::trust`]); no
//!   symbolic link is followed in them. Anything else is refused with the path and the fix.
//! - A driver directory holds exactly the files `mpc` writes ([`crate_files`] and the stamp): it
//!   is written whole into a fresh directory and swapped into place, and any other file found in
//!   it (a `build.rs`, a `.cargo/`) is a refusal, never something cargo gets to build.
//! - The stamp records the SHA-256 of the built binary and of every file of the crate, and the
//!   `mpc` it was built by. A driver runs only when all of them match; otherwise it is rebuilt
//!   from a fresh copy (a damaged binary is rebuilt, not run).

use std::collections::BTreeMap;
use std::ffi::OsString;
use std::io::{BufRead, IsTerminal};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, ExitStatus, Stdio};
use std::time::Instant;

use mpc_codegen::Generated;

use crate::publish::StagedDir;
use crate::trust;
use crate::Args;

/// Set in a driver's environment: a driver never builds another one.
const IN_DRIVER: &str = "MPC_DRIVER";

/// The stamp's file name in a driver directory.
const STAMP: &str = "built";

/// How many of cargo's last lines a failed build reports.
const CARGO_TAIL: usize = 30;

/// The generated problems that the command needs and that this binary lacks, or `None` when it
/// has them all (or the command needs none: the generic backend, the reach scenario, the
/// default runs of the reference specs). Every other input of the command (`--instance`,
/// `--world`, the outputs) is read and checked first, so that a mistake in one is reported
/// before a driver build of a minute.
///
/// # Errors
/// The spec's diagnostics when it does not load, or what is wrong with another input.
pub(crate) fn needed(args: &Args) -> Result<Option<Vec<Generated>>, String> {
    let Some(spec) = args.spec.as_deref() else { return Ok(None) };
    let generated = match args.command.as_str() {
        "solve" if args.backend.as_deref() != Some("generic") => {
            let g = crate::load(args, Some(spec))?;
            crate::solve_inputs(args, &g)?;
            vec![g]
        }
        "simulate" if !args.scenario_files.is_empty() => {
            let g = crate::load(args, Some(spec))?;
            // The scenarios are read and checked against the spec before a driver is built.
            crate::scenario::load_all(args, &g.problem)?;
            vec![g]
        }
        "simulate" if args.scenario.is_none() => {
            let g = crate::load(args, Some(spec))?;
            // Refused before a driver is built for it (a minute or more for a new spec).
            spec_layout(&g.problem).check(&g.problem.name).map_err(|e| format!("error: {e}"))?;
            crate::world(args)?;
            crate::sim_config(args, &g.problem)?;
            vec![g]
        }
        "bench" => {
            let base = crate::load(args, Some(spec))?;
            crate::world(args)?;
            let mut all = Vec::new();
            for n in crate::bench::horizons(args, &base.problem) {
                all.push(crate::bench::variant(args, spec, n)?);
            }
            all
        }
        _ => return Ok(None),
    };
    if generated.iter().all(|g| crate::find(g).is_ok()) {
        return Ok(None);
    }
    if std::env::var_os(IN_DRIVER).is_some() {
        // The driver lacks a problem its parent compiled it for: report it as `find` does.
        return Err(generated.iter().find_map(|g| crate::find(g).err()).unwrap_or_default());
    }
    Ok(Some(generated))
}

/// The [`Layout`](mpc_sim::run::Layout) of a validated spec, known before its solver is built
/// (`mpc_sim::run::demo_layout` takes it from the generated problem).
fn spec_layout(p: &mpc_spec::Problem) -> mpc_sim::run::Layout {
    let obstacles = p.obstacles.as_ref();
    mpc_sim::run::Layout {
        differential: p.base == mpc_spec::BaseKind::Differential,
        obstacles: obstacles.map_or(0, |o| o.count),
        obstacle_dim: obstacles.map_or(2, |o| o.dimension),
        end_effector: p.kinematics.as_ref().is_some_and(|k| k.end_effector.is_some()),
    }
}

/// Builds (or reuses) the driver of `generated` and runs the command line `raw` in it; its exit
/// status is the command's (128 + the signal's number, with a message, when a signal ended it).
pub(crate) fn hand_over(generated: &[Generated], raw: &[OsString]) -> ExitCode {
    if let Some(e) = generated.iter().find_map(|g| mpc_codegen::emit::unsupported(&g.problem)) {
        crate::out::errln!("error: {e}");
        return ExitCode::FAILURE;
    }
    let bin = match build(generated) {
        Ok(bin) => bin,
        Err(e) => {
            crate::out::errln!("{e}");
            return ExitCode::FAILURE;
        }
    };
    match Command::new(&bin).args(raw).env(IN_DRIVER, "1").status() {
        Ok(status) => match status.code() {
            Some(0) => ExitCode::SUCCESS,
            Some(c) => ExitCode::from(u8::try_from(c).unwrap_or(1)),
            None => {
                crate::out::errln!("error: the driver `{}` {}", bin.display(), ended(status));
                ExitCode::from(signal_exit_code(status))
            }
        },
        Err(e) => {
            crate::out::errln!("error: cannot start the driver `{}`: {e}", bin.display());
            ExitCode::FAILURE
        }
    }
}

/// How a process that did not exit ended: "was killed by signal 9 (SIGKILL)".
pub(crate) fn ended(status: ExitStatus) -> String {
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if let Some(sig) = status.signal() {
            let name = match sig {
                1 => "SIGHUP",
                2 => "SIGINT",
                3 => "SIGQUIT",
                4 => "SIGILL",
                6 => "SIGABRT",
                7 => "SIGBUS",
                8 => "SIGFPE",
                9 => "SIGKILL",
                11 => "SIGSEGV",
                13 => "SIGPIPE",
                15 => "SIGTERM",
                24 => "SIGXCPU",
                25 => "SIGXFSZ",
                _ => "",
            };
            let core = if status.core_dumped() { ", core dumped" } else { "" };
            return if name.is_empty() {
                format!("was killed by signal {sig}{core}")
            } else {
                format!("was killed by signal {sig} ({name}){core}")
            };
        }
    }
    format!("ended without an exit code ({status})")
}

/// The exit code that reports a process ended by a signal: 128 + its number, as a shell does.
fn signal_exit_code(status: ExitStatus) -> u8 {
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if let Some(sig) = status.signal() {
            return u8::try_from(128 + sig).unwrap_or(1);
        }
    }
    let _ = status;
    1
}

/// The FNV-1a hash of the modules' fingerprints: the driver's key.
pub fn key(fingerprints: &[u64]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for f in fingerprints {
        for b in f.to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

/// The cache directory (see the module docs), not yet checked.
///
/// # Errors
/// When none of `MPC_CACHE_DIR`, `XDG_CACHE_HOME` and `HOME` is set: there is no directory of
/// the user's own to build in.
pub fn cache_dir() -> Result<PathBuf, String> {
    let env = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty()).map(PathBuf::from);
    env("MPC_CACHE_DIR")
        .or_else(|| env("XDG_CACHE_HOME").map(|d| d.join("wbmpc")))
        .or_else(|| env("HOME").map(|d| d.join(".cache").join("wbmpc")))
        .ok_or_else(|| {
            "error: no cache directory for the driver of this spec: MPC_CACHE_DIR, XDG_CACHE_HOME and HOME are all unset\n  = hint: set MPC_CACHE_DIR to a directory of your own (`mpc` never builds or runs a driver from a shared directory such as /tmp)".to_string()
        })
}

/// The checkout whose crates the driver depends on.
fn source_dir() -> Result<PathBuf, String> {
    let dir = std::env::var_os("MPC_SOURCE_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join(".."));
    if dir.join("runtime").join("Cargo.toml").is_file() && dir.join("cli").join("Cargo.toml").is_file() {
        Ok(dir.canonicalize().unwrap_or(dir))
    } else {
        Err(format!(
            "error: the project's sources are not at `{}`, and a spec that is not compiled into `mpc` needs them\n  = hint: set MPC_SOURCE_DIR to a checkout of this project (the one `mpc` was built from)",
            dir.display()
        ))
    }
}

/// The target directory of the driver build (see the module docs), checked: it and its
/// `release/` are the user's own.
fn target_dir(cache: &Path) -> Result<PathBuf, String> {
    if let Some(d) = std::env::var_os("MPC_DRIVER_TARGET_DIR").filter(|v| !v.is_empty()) {
        let d = PathBuf::from(d);
        trust::private_dir(&d)?;
        trust::private_dir(&d.join("release"))?;
        return Ok(d);
    }
    // `<target>/release/mpc`: cargo marks its target directories with CACHEDIR.TAG. Used when
    // it is the user's own (a checkout built by someone else is not).
    let exe = std::env::current_exe().ok();
    let from_exe = exe.as_deref().and_then(Path::parent).and_then(Path::parent);
    if let Some(t) = from_exe.filter(|t| t.join("CACHEDIR.TAG").is_file()) {
        if trust::private_dir(t).is_ok() && trust::private_dir(&t.join("release")).is_ok() {
            return Ok(t.to_path_buf());
        }
    }
    let t = cache.join("target");
    trust::private_dir(&t)?;
    trust::private_dir(&t.join("release"))?;
    Ok(t)
}

/// `s` as a TOML basic string, quotes included: every `"` and `\` escaped, every control
/// character as `\uXXXX`, so that no path ends the string or the line.
pub fn toml_str(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => out.push_str(&format!("\\u{:04X}", u32::from(c))),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// The driver crate's `Cargo.toml`.
fn manifest(name: &str, src: &Path) -> String {
    // A backslash is a separator on Windows only: elsewhere it is part of a name.
    let path = |c: &str| {
        let p = src.join(c).display().to_string();
        toml_str(&if cfg!(windows) { p.replace('\\', "/") } else { p })
    };
    format!(
        "# Written by `mpc`: the `mpc` command with one more problem compiled in (see\n\
         # mpc_cli::driver). Rewritten when needed; do not edit.\n\
         [package]\n\
         name = {name}\n\
         version = \"0.1.0\"\n\
         edition = \"2021\"\n\
         publish = false\n\
         # Nothing of the crate runs at build time.\n\
         build = false\n\n\
         [[bin]]\n\
         name = {name}\n\
         path = \"src/main.rs\"\n\n\
         [dependencies]\n\
         mpc-cli = {{ path = {} }}\n\
         mpc-runtime = {{ path = {} }}\n\n\
         # Its own workspace, whatever directory holds the cache.\n\
         [workspace]\n\n\
         # The project's release profile, so that the dependencies it built are reused.\n\
         [profile.release]\n\
         debug = 1\n",
        path("cli"),
        path("runtime"),
        name = toml_str(name),
    )
}

/// The driver crate's `src/main.rs`. The spec's path is any string (a newline, `*/`, quotes):
/// it stays inside its `//` comment, escaped.
fn main_rs(generated: &[Generated]) -> String {
    let mut s = String::from(
        "//! Written by `mpc`: the `mpc` command with these problems compiled in (see mpc_cli::driver).\n\n",
    );
    for g in generated {
        s.push_str(&format!(
            "// From the spec `{}` (robot `{}`, N = {}).\ninclude!(\"{}.rs\");\n",
            g.problem.spec_path.display().to_string().escape_debug(),
            g.problem.name.escape_debug(),
            g.problem.horizon,
            g.module.escape_debug()
        ));
    }
    s.push_str("\nfn main() -> std::process::ExitCode {\n    mpc_cli::main_with(vec![\n");
    for g in generated {
        s.push_str(&format!(
            "        mpc_cli::entry::<{0}::{1}>({0}::FINGERPRINT),\n",
            g.module, g.type_name
        ));
    }
    s.push_str("    ])\n}\n");
    s
}

/// The files of the driver crate of `generated` (relative path, contents), `Cargo.lock` aside,
/// as `mpc` writes them: `Cargo.toml` (crate `name`, depending on the checkout at `src`),
/// `src/main.rs` and one `src/<module>.rs` per problem.
pub fn crate_files(name: &str, src: &Path, generated: &[Generated]) -> Vec<(String, String)> {
    let mut files = vec![("Cargo.toml".to_string(), manifest(name, src))];
    files.push(("src/main.rs".into(), main_rs(generated)));
    for g in generated {
        files.push((format!("src/{}.rs", g.module), g.source.clone()));
    }
    files
}

/// The identity of the running `mpc`: its modification time (ns) and length. A driver built by
/// another `mpc` is rebuilt.
fn exe_identity() -> String {
    let m = std::env::current_exe().and_then(std::fs::metadata).ok();
    let t =
        m.as_ref().and_then(|m| m.modified().ok()).and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok());
    format!("{} {}", t.map_or(0, |t| t.as_nanos()), m.map_or(0, |m| m.len()))
}

/// What a driver's stamp records.
#[derive(Debug, Default, PartialEq, Eq)]
struct Stamp {
    /// The `mpc` that built it ([`exe_identity`]).
    exe: String,
    /// SHA-256 of the binary.
    binary: String,
    /// SHA-256 of each file of the crate, by relative path.
    files: BTreeMap<String, String>,
}

impl Stamp {
    fn text(&self) -> String {
        let mut s =
            String::from("# Written by `mpc` after the driver's build (see mpc_cli::driver); do not edit.\n");
        s.push_str(&format!("exe {}\nbinary {}\n", self.exe, self.binary));
        for (path, d) in &self.files {
            s.push_str(&format!("file {d} {path}\n"));
        }
        s
    }

    fn parse(text: &str) -> Stamp {
        let mut st = Stamp::default();
        for line in text.lines() {
            if let Some(e) = line.strip_prefix("exe ") {
                st.exe = e.to_string();
            } else if let Some(b) = line.strip_prefix("binary ") {
                st.binary = b.to_string();
            } else if let Some((d, p)) = line.strip_prefix("file ").and_then(|r| r.split_once(' ')) {
                st.files.insert(p.to_string(), d.to_string());
            }
        }
        st
    }
}

/// What is found at a driver's directory.
enum Found {
    /// Built by this `mpc`, from exactly these files, and the binary is the one built.
    Fresh,
    /// To be written anew and built (missing, built by another `mpc`, edited, damaged).
    Stale(&'static str),
}

/// Checks the driver directory `dir` against the crate `files` and the binary `bin`.
///
/// # Errors
/// A refusal: a path that is not the user's own, a symbolic link, or a file `mpc` did not write.
fn inspect(dir: &Path, files: &[(String, String)], bin: &Path) -> Result<Found, String> {
    if std::fs::symlink_metadata(dir).is_err() {
        return Ok(Found::Stale("not built yet"));
    }
    trust::private_dir(dir)?;
    let mut allowed: Vec<&str> = files.iter().map(|(p, _)| p.as_str()).collect();
    allowed.extend(["Cargo.lock", "src", STAMP]);
    let mut found = Vec::new();
    list(dir, "", &mut found)?;
    for (rel, is_dir) in &found {
        let path = dir.join(rel);
        if !allowed.contains(&rel.as_str()) || (*is_dir && rel != "src") || (!*is_dir && rel == "src") {
            return Err(format!(
                "error: refusing to build the driver in `{}`: it holds `{rel}`, which `mpc` did not write there (a driver directory holds only Cargo.toml, Cargo.lock, src/ and the stamp `built`)\n  = hint: remove the directory (`rm -rf '{}'`); `mpc` writes it anew",
                dir.display(),
                dir.display()
            ));
        }
        if *is_dir {
            trust::private_dir(&path)?;
        } else {
            trust::private_file(&path)?;
        }
    }
    let Ok(stamp) = std::fs::read_to_string(dir.join(STAMP)) else {
        return Ok(Found::Stale("not built yet"));
    };
    let stamp = Stamp::parse(&stamp);
    if trust::private_file(bin).is_err() || trust::digest_file(bin).ok().as_ref() != Some(&stamp.binary) {
        return Ok(Found::Stale("its binary is missing or is not the one built (damaged or replaced)"));
    }
    if stamp.exe != exe_identity() {
        return Ok(Found::Stale("built by another `mpc`"));
    }
    for (rel, text) in files {
        let on_disk = std::fs::read(dir.join(rel)).ok();
        if on_disk.as_deref() != Some(text.as_bytes())
            || stamp.files.get(rel) != Some(&trust::digest(text.as_bytes()))
        {
            return Ok(Found::Stale("its sources differ from what `mpc` writes"));
        }
    }
    let lock = trust::digest_file(&dir.join("Cargo.lock")).ok();
    if lock.is_none() || stamp.files.get("Cargo.lock") != lock.as_ref() {
        return Ok(Found::Stale("its Cargo.lock differs from the one it was built with"));
    }
    Ok(Found::Fresh)
}

/// Every entry under `dir` (relative path, is a directory), refusing symbolic links.
fn list(dir: &Path, rel: &str, out: &mut Vec<(String, bool)>) -> Result<(), String> {
    let entries =
        std::fs::read_dir(dir).map_err(|e| format!("error: cannot read `{}`: {e}", dir.display()))?;
    for e in entries {
        let e = e.map_err(|e| format!("error: cannot read `{}`: {e}", dir.display()))?;
        let name = e.file_name().to_string_lossy().into_owned();
        let r = if rel.is_empty() { name } else { format!("{rel}/{name}") };
        let t = e.file_type().map_err(|err| format!("error: cannot read `{}`: {err}", e.path().display()))?;
        if t.is_symlink() {
            return Err(format!(
                "error: refusing to use the driver directory `{}`: `{r}` is a symbolic link (`mpc` follows none in its cache)\n  = hint: remove the directory (`rm -rf '{}'`); `mpc` writes it anew",
                dir.display(),
                dir.display()
            ));
        }
        out.push((r.clone(), t.is_dir()));
        if t.is_dir() {
            list(&e.path(), &r, out)?;
        }
    }
    Ok(())
}

/// Writes the crate into a fresh directory and swaps it into `dir`'s place.
fn write_fresh(dir: &Path, files: &[(String, String)], lock: Option<&str>) -> Result<(), String> {
    let names: Vec<String> = files.iter().map(|(p, _)| p.clone()).collect();
    let ours = move |p: &Path| {
        let p = p.to_string_lossy();
        names.iter().any(|n| *n == p) || ["Cargo.lock", "src", STAMP].contains(&p.as_ref())
    };
    let stage = StagedDir::new(dir, &ours)?;
    let put = |rel: &str, bytes: &[u8]| -> Result<(), String> {
        let path = stage.path().join(rel);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)
                .map_err(|e| format!("error: cannot create `{}`: {e}", parent.display()))?;
        }
        use std::io::Write;
        std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
            .and_then(|mut f| f.write_all(bytes))
            .map_err(|e| format!("error: cannot write `{}`: {e}", path.display()))
    };
    for (rel, text) in files {
        put(rel, text.as_bytes())?;
    }
    if let Some(lock) = lock {
        put("Cargo.lock", lock.as_bytes())?;
    }
    stage.commit()
}

/// Runs cargo on the crate at `dir`; on a failure, the error has cargo's last lines.
fn cargo_build(dir: &Path, target: &Path, what: &str) -> Result<(), String> {
    let terminal = std::io::stderr().is_terminal();
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.arg("build").arg("--release").arg("--manifest-path").arg(dir.join("Cargo.toml"));
    cmd.env("CARGO_TARGET_DIR", target).stdout(Stdio::null()).stderr(Stdio::piped());
    if !terminal {
        // Piped: no progress, only warnings and errors.
        cmd.arg("--quiet");
    }
    let mut child = cmd.spawn().map_err(|e| format!("error: cannot run cargo: {e}\n  = hint: `mpc` builds the solver of a new spec with cargo; install Rust (rustup.rs) or set CARGO"))?;
    let mut tail = std::collections::VecDeque::with_capacity(CARGO_TAIL);
    if let Some(err) = child.stderr.take() {
        for line in std::io::BufReader::new(err).lines() {
            let Ok(line) = line else { break };
            if terminal {
                crate::out::errln!("{line}");
            }
            if tail.len() == CARGO_TAIL {
                tail.pop_front();
            }
            tail.push_back(line);
        }
    }
    let status = child.wait().map_err(|e| format!("error: cargo: {e}"))?;
    if status.success() {
        return Ok(());
    }
    let how = match status.code() {
        Some(c) => format!("exit code {c}"),
        None => ended(status),
    };
    let lines: Vec<String> = tail.into_iter().map(|l| format!("  | {l}")).collect();
    Err(format!(
        "error: the driver for {what} did not build (cargo: {how}); its crate is in `{}`{}{}",
        dir.display(),
        if lines.is_empty() { "" } else { "\n  = cargo's last lines:\n" },
        lines.join("\n")
    ))
}

/// The driver binary of `generated`, checked and built if needed (see the module docs).
fn build(generated: &[Generated]) -> Result<PathBuf, String> {
    let fingerprints: Vec<u64> = generated.iter().map(|g| g.stats.fingerprint).collect();
    let name = format!("mpc-driver-{:016x}", key(&fingerprints));
    let cache = cache_dir()?;
    trust::safe_ancestors(&cache)?;
    trust::private_dir(&cache)?;
    let drivers = cache.join("drivers");
    trust::private_dir(&drivers)?;
    let dir = drivers.join(&name);
    let target = target_dir(&cache)?;
    let bin = target.join("release").join(format!("{name}{}", std::env::consts::EXE_SUFFIX));
    let src = source_dir()?;
    let files = crate_files(&name, &src, generated);
    let why = match inspect(&dir, &files, &bin)? {
        Found::Fresh => return Ok(bin),
        Found::Stale(why) => why,
    };
    let lock = std::fs::read_to_string(src.join("Cargo.lock")).ok();
    write_fresh(&dir, &files, lock.as_deref())?;
    // The old binary is removed, so that a damaged one is never linked or run again.
    let _ = std::fs::remove_file(&bin);
    let names: Vec<String> =
        generated.iter().map(|g| format!("{} (N = {})", g.problem.name, g.problem.horizon)).collect();
    crate::out::errln!(
        "mpc: {} not compiled into this binary ({why}): building its solver in {} (release; the first build of a cache also compiles the runtime, later specs only their module)",
        names.join(", "),
        dir.display()
    );
    let start = Instant::now();
    cargo_build(&dir, &target, &names.join(", "))?;
    let mut stamp = Stamp { exe: exe_identity(), ..Stamp::default() };
    stamp.binary =
        trust::digest_file(&bin).map_err(|e| format!("error: cargo built no `{}`: {e}", bin.display()))?;
    for (rel, text) in &files {
        stamp.files.insert(rel.clone(), trust::digest(text.as_bytes()));
    }
    if let Ok(d) = trust::digest_file(&dir.join("Cargo.lock")) {
        stamp.files.insert("Cargo.lock".into(), d);
    }
    crate::publish::write_file(&dir.join(STAMP), stamp.text().as_bytes())?;
    crate::out::errln!("mpc: built in {:.1} s: {}", start.elapsed().as_secs_f64(), bin.display());
    match inspect(&dir, &files, &bin)? {
        Found::Fresh => Ok(bin),
        Found::Stale(why) => {
            Err(format!("error: the driver just built in `{}` does not check: {why}", dir.display()))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_key_depends_on_every_fingerprint_and_their_order() {
        let a = key(&[1, 2]);
        assert_ne!(a, key(&[2, 1]));
        assert_ne!(a, key(&[1]));
        assert_eq!(a, key(&[1, 2]));
    }

    #[test]
    fn toml_strings_escape_quotes_backslashes_and_control_characters() {
        assert_eq!(toml_str("a\"b\\c\nd\u{7f}"), "\"a\\\"b\\\\c\\u000Ad\\u007F\"");
        assert_eq!(toml_str("é☃"), "\"é☃\"");
    }

    #[test]
    fn a_stamp_reads_back_what_it_wrote() {
        let mut s = Stamp { exe: "12 34".into(), binary: "ab".into(), files: BTreeMap::new() };
        s.files.insert("src/main.rs".into(), "cd".into());
        s.files.insert("Cargo.lock".into(), "ef".into());
        assert_eq!(Stamp::parse(&s.text()), s);
    }

    #[cfg(unix)]
    #[test]
    fn a_signal_is_named() {
        let st = Command::new("sh").arg("-c").arg("kill -9 $$").status().unwrap();
        assert_eq!(ended(st), "was killed by signal 9 (SIGKILL)");
        assert_eq!(signal_exit_code(st), 137);
        let st = Command::new("sh").arg("-c").arg("kill -TERM $$").status().unwrap();
        assert_eq!(ended(st), "was killed by signal 15 (SIGTERM)");
    }
}
