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
//! - The driver crates: `<cache>/drivers/<key>/` (`Cargo.toml`, `Cargo.lock`, `src/`), where
//!   `<cache>` is `$MPC_CACHE_DIR`, else `$XDG_CACHE_HOME/wbmpc`, else `$HOME/.cache/wbmpc`, and
//!   `<key>` is the FNV-1a hash of the generated modules' `FINGERPRINT`s (16 hex digits): the same
//!   generated code, the same driver.
//! - The build: the target directory this `mpc` was built in when it runs from one (`cargo run`
//!   or `target/release/mpc` of a checkout), so that the runtime, the simulator and the generic
//!   solver are not compiled a second time; else `<cache>/target`, shared by every driver.
//!   `$MPC_DRIVER_TARGET_DIR` overrides both.
//! - The sources: the driver depends on this checkout's crates by path (`mpc-cli`,
//!   `mpc-runtime`), found where this binary was built from, or at `$MPC_SOURCE_DIR`, with its
//!   `Cargo.lock` so that every dependency has the version the project was tested with.
//!
//! A driver is rebuilt (cargo decides what changed) when the `mpc` binary is newer than its last
//! build, so a rebuilt `mpc` never runs against an old driver; otherwise it is started directly.

use std::ffi::OsString;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::{Instant, SystemTime};

use mpc_codegen::Generated;

use crate::Args;

/// Set in a driver's environment: a driver never builds another one.
const IN_DRIVER: &str = "MPC_DRIVER";

/// The generated problems that the command needs and that this binary lacks, or `None` when it
/// has them all (or the command needs none: the generic backend, the reach scenario, the
/// default runs of the reference specs).
///
/// # Errors
/// The spec's diagnostics when it does not load.
pub(crate) fn needed(args: &Args) -> Result<Option<Vec<Generated>>, String> {
    let Some(spec) = args.spec.as_deref() else { return Ok(None) };
    let generated = match args.command.as_str() {
        "solve" if args.backend.as_deref() != Some("generic") => vec![crate::load(args, Some(spec))?],
        "simulate" if args.scenario.is_none() => {
            let g = crate::load(args, Some(spec))?;
            // Refused before a driver is built for it (a minute or more for a new spec).
            spec_layout(&g.problem).check(&g.problem.name).map_err(|e| format!("error: {e}"))?;
            vec![g]
        }
        "bench" => {
            let base = crate::load(args, Some(spec))?;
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
/// status is the command's.
pub(crate) fn hand_over(generated: &[Generated], raw: &[OsString]) -> ExitCode {
    match build(generated) {
        Ok(bin) => match Command::new(&bin).args(raw).env(IN_DRIVER, "1").status() {
            Ok(status) => match status.code() {
                Some(0) => ExitCode::SUCCESS,
                Some(c) => ExitCode::from(u8::try_from(c).unwrap_or(1)),
                None => ExitCode::FAILURE,
            },
            Err(e) => {
                crate::out::errln!("error: cannot start the driver `{}`: {e}", bin.display());
                ExitCode::FAILURE
            }
        },
        Err(e) => {
            crate::out::errln!("{e}");
            ExitCode::FAILURE
        }
    }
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

/// The cache directory (see the module docs).
pub fn cache_dir() -> PathBuf {
    let env = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty()).map(PathBuf::from);
    env("MPC_CACHE_DIR")
        .or_else(|| env("XDG_CACHE_HOME").map(|d| d.join("wbmpc")))
        .or_else(|| env("HOME").map(|d| d.join(".cache").join("wbmpc")))
        .unwrap_or_else(|| std::env::temp_dir().join("wbmpc"))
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

/// The target directory of the driver build (see the module docs).
fn target_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("MPC_DRIVER_TARGET_DIR").filter(|v| !v.is_empty()) {
        return PathBuf::from(d);
    }
    // `<target>/release/mpc`: cargo marks its target directories with CACHEDIR.TAG.
    let exe = std::env::current_exe().ok();
    let from_exe = exe.as_deref().and_then(Path::parent).and_then(Path::parent);
    match from_exe {
        Some(t) if t.join("CACHEDIR.TAG").is_file() => t.to_path_buf(),
        _ => cache_dir().join("target"),
    }
}

fn modified(p: &Path) -> Option<SystemTime> {
    std::fs::metadata(p).and_then(|m| m.modified()).ok()
}

/// Writes a file only when its content differs (cargo then sees nothing new).
fn write(path: &Path, text: &str) -> Result<(), String> {
    if std::fs::read_to_string(path).ok().as_deref() == Some(text) {
        return Ok(());
    }
    mpc_codegen::write_atomic(path, text.as_bytes())
        .map_err(|e| format!("error: cannot write `{}`: {e}", path.display()))
}

/// The driver crate's `Cargo.toml`.
fn manifest(name: &str, src: &Path) -> String {
    let path = |c: &str| src.join(c).display().to_string().replace('\\', "/");
    format!(
        "# Written by `mpc`: the `mpc` command with one more problem compiled in (see\n\
         # mpc_cli::driver). Rewritten when needed; do not edit.\n\
         [package]\n\
         name = \"{name}\"\n\
         version = \"0.1.0\"\n\
         edition = \"2021\"\n\
         publish = false\n\n\
         [[bin]]\n\
         name = \"{name}\"\n\
         path = \"src/main.rs\"\n\n\
         [dependencies]\n\
         mpc-cli = {{ path = \"{}\" }}\n\
         mpc-runtime = {{ path = \"{}\" }}\n\n\
         # Its own workspace, whatever directory holds the cache.\n\
         [workspace]\n\n\
         # The project's release profile, so that the dependencies it built are reused.\n\
         [profile.release]\n\
         debug = 1\n",
        path("cli"),
        path("runtime"),
    )
}

/// The driver crate's `src/main.rs`.
fn main_rs(generated: &[Generated]) -> String {
    let mut s = String::from(
        "//! Written by `mpc`: the `mpc` command with these problems compiled in (see mpc_cli::driver).\n\n",
    );
    for g in generated {
        s.push_str(&format!(
            "// From the spec `{}` (robot `{}`, N = {}).\ninclude!(\"{}.rs\");\n",
            g.problem.spec_path.display(),
            g.problem.name,
            g.problem.horizon,
            g.module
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

/// The driver binary of `generated`, built if needed.
fn build(generated: &[Generated]) -> Result<PathBuf, String> {
    let fingerprints: Vec<u64> = generated.iter().map(|g| g.stats.fingerprint).collect();
    let name = format!("mpc-driver-{:016x}", key(&fingerprints));
    let dir = cache_dir().join("drivers").join(&name);
    let target = target_dir();
    let bin = target.join("release").join(format!("{name}{}", std::env::consts::EXE_SUFFIX));
    // Written after every successful build: cargo leaves the binary alone when nothing changed.
    let stamp = dir.join("built");
    let exe = std::env::current_exe().ok();
    let fresh = bin.is_file()
        && match (modified(&stamp), exe.as_deref().and_then(modified)) {
            (Some(b), Some(e)) => b >= e,
            (Some(_), None) => true,
            _ => false,
        };
    if fresh {
        return Ok(bin);
    }
    let src = source_dir()?;
    std::fs::create_dir_all(dir.join("src"))
        .map_err(|e| format!("error: cannot create `{}`: {e}", dir.display()))?;
    write(&dir.join("Cargo.toml"), &manifest(&name, &src))?;
    if let Ok(lock) = std::fs::read_to_string(src.join("Cargo.lock")) {
        if !dir.join("Cargo.lock").is_file() {
            write(&dir.join("Cargo.lock"), &lock)?;
        }
    }
    for g in generated {
        write(&dir.join("src").join(format!("{}.rs", g.module)), &g.source)?;
    }
    write(&dir.join("src").join("main.rs"), &main_rs(generated))?;
    let names: Vec<String> =
        generated.iter().map(|g| format!("{} (N = {})", g.problem.name, g.problem.horizon)).collect();
    let terminal = std::io::stderr().is_terminal();
    crate::out::errln!(
        "mpc: {} not compiled into this binary: building its solver in {} (release; the first build of a cache also compiles the runtime, later specs only their module)",
        names.join(", "),
        dir.display()
    );
    let start = Instant::now();
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.arg("build").arg("--release").arg("--manifest-path").arg(dir.join("Cargo.toml"));
    cmd.env("CARGO_TARGET_DIR", &target);
    if !terminal {
        // Piped: no progress bar, only errors.
        cmd.arg("--quiet");
    }
    let status = cmd.status().map_err(|e| format!("error: cannot run cargo: {e}\n  = hint: `mpc` builds the solver of a new spec with cargo; install Rust (rustup.rs) or set CARGO"))?;
    if !status.success() {
        return Err(format!(
            "error: the driver for {} did not build (cargo: {status}); its crate is in `{}`",
            names.join(", "),
            dir.display()
        ));
    }
    mpc_codegen::write_atomic(&stamp, format!("{}\n", bin.display()).as_bytes())
        .map_err(|e| format!("error: cannot write `{}`: {e}", stamp.display()))?;
    crate::out::errln!("mpc: built in {:.1} s: {}", start.elapsed().as_secs_f64(), bin.display());
    Ok(bin)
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
}
