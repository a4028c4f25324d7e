//! `mpc-codegen`: compiles a whole-body MPC spec (YAML + URDF) into a specialized Rust module.
//!
//! The pipeline is spec → [`mpc_spec::Problem`] → expression graphs of the stage functions with
//! exact derivatives ([`ocp`], over the symbolic layer [`sym`]) → straight-line Rust ([`emit`]).
//! The emitted module implements `mpc_runtime::Ocp`; the solver lives in `mpc-runtime`.
//!
//! # In `build.rs`
//! ```text
//! // build.rs
//! fn main() {
//!     mpc_codegen::compile("specs/robot.yaml");
//! }
//! ```
//! and in the crate, `include!(concat!(env!("OUT_DIR"), "/mpc/robot.rs"));` where `robot` is the
//! spec's `robot:` name. [`compile`] is shorthand for
//! `Builder::new().spec(path).compile()`; on an error it prints the report and exits with status 1
//! (no panic, no backtrace). It prints `cargo:rerun-if-changed` for every file it read.

pub mod emit;
pub mod fk;
pub mod ocp;
pub mod self_collision;
pub mod sym;
pub mod tail;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

pub use emit::{EmitError, EmitStats, OpCount};
pub use mpc_spec::{LoadOptions, Problem, Report};

/// Why generation failed.
#[derive(Debug)]
pub enum Error {
    /// The spec (or its URDF) is invalid; the report lists every problem found.
    Spec(Report),
    /// The generator could not emit code.
    Emit(EmitError),
    /// A file could not be written.
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        source: std::io::Error,
    },
    /// The builder was not given what it needs.
    Config(String),
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Error::Spec(report) => write!(f, "{report}"),
            Error::Emit(e) => write!(f, "error: {e}"),
            Error::Io { path, source } => write!(f, "error: cannot write `{}`: {source}", path.display()),
            Error::Config(s) => write!(f, "error: {s}"),
        }
    }
}

impl std::error::Error for Error {}

/// A generated module in memory.
#[derive(Debug, Clone)]
pub struct Generated {
    /// The validated problem.
    pub problem: Problem,
    /// The formatted Rust source.
    pub source: String,
    /// Module name (`include!` file stem) and type name.
    pub module: String,
    /// The type implementing `mpc_runtime::Ocp`.
    pub type_name: String,
    /// Block sizes, nonzeros and operation counts.
    pub stats: EmitStats,
    /// Nodes in the expression graph.
    pub graph_nodes: usize,
    /// Time spent loading the spec.
    pub load_time: Duration,
    /// Time spent building, differentiating and emitting.
    pub generate_time: Duration,
}

/// Configures one generation: spec, URDF override, output directory.
#[derive(Debug, Clone, Default)]
pub struct Builder {
    spec: Option<PathBuf>,
    urdf: Option<PathBuf>,
    out_dir: Option<PathBuf>,
    cargo_directives: Option<bool>,
    name: Option<String>,
    horizon: Option<usize>,
    runtime_tuning: Option<bool>,
}

impl Builder {
    /// A builder with no spec; [`Builder::spec`] is required.
    pub fn new() -> Self {
        Self::default()
    }

    /// The spec file (YAML).
    pub fn spec(mut self, path: impl AsRef<Path>) -> Self {
        self.spec = Some(path.as_ref().to_path_buf());
        self
    }

    /// Use this URDF instead of the one the spec names.
    pub fn urdf(mut self, path: impl AsRef<Path>) -> Self {
        self.urdf = Some(path.as_ref().to_path_buf());
        self
    }

    /// Where [`Builder::compile`] writes `mpc/<robot>.rs`; default `$OUT_DIR`.
    pub fn out_dir(mut self, path: impl AsRef<Path>) -> Self {
        self.out_dir = Some(path.as_ref().to_path_buf());
        self
    }

    /// Generate under this robot name (module `name`, file `mpc/<name>.rs`) instead of the spec's.
    ///
    /// With [`Builder::horizon`] this compiles variants of one spec side by side, e.g. for a sweep
    /// over N.
    pub fn name(mut self, name: impl Into<String>) -> Self {
        self.name = Some(name.into());
        self
    }

    /// Override the spec's horizon N (it must stay at least the number of CBF stages).
    pub fn horizon(mut self, steps: usize) -> Self {
        self.horizon = Some(steps);
        self
    }

    /// Whether the weights, d_safe, gamma and margins are run-time data of the solver
    /// (`true`, the default: `Solver::set_tuning` changes them between solves) or constants
    /// baked into the kernels (`false`: no `NTUNE` parameters).
    pub fn runtime_tuning(mut self, on: bool) -> Self {
        self.runtime_tuning = Some(on);
        self
    }

    /// Whether to print `cargo:rerun-if-changed` lines; default: when `OUT_DIR` is set (in build.rs).
    pub fn cargo_directives(mut self, on: bool) -> Self {
        self.cargo_directives = Some(on);
        self
    }

    /// Loads, validates and generates in memory.
    ///
    /// # Errors
    /// [`Error::Spec`] with every problem of the spec; [`Error::Emit`] if code cannot be emitted.
    pub fn generate(&self) -> Result<Generated, Error> {
        let spec = self.spec.as_ref().ok_or_else(|| Error::Config("no spec given to the builder".into()))?;
        let t0 = Instant::now();
        let opts = LoadOptions { urdf_override: self.urdf.clone() };
        let loaded = mpc_spec::load_with(spec, &opts);
        if self.directives() {
            let inputs = match &loaded {
                Ok(p) => p.inputs.clone(),
                Err(r) => r.inputs.clone(),
            };
            let mut inputs = inputs;
            if !inputs.contains(spec) {
                inputs.insert(0, spec.clone());
            }
            for input in inputs {
                println!("cargo:rerun-if-changed={}", input.display());
            }
        }
        let mut problem = loaded.map_err(Error::Spec)?;
        self.apply_overrides(&mut problem)?;
        let load_time = t0.elapsed();
        let t1 = Instant::now();
        let funcs = ocp::build_with(&problem, self.runtime_tuning.unwrap_or(true));
        let label =
            spec.file_name().map_or_else(|| spec.display().to_string(), |n| n.to_string_lossy().into_owned());
        let (source, stats) = emit::emit(&problem, &funcs, &label).map_err(Error::Emit)?;
        let (module, type_name) = emit::names(&problem);
        Ok(Generated {
            graph_nodes: funcs.graph.len(),
            problem,
            source,
            module,
            type_name,
            stats,
            load_time,
            generate_time: t1.elapsed(),
        })
    }

    /// Generates and writes `<out_dir>/mpc/<robot>.rs` (only if its bytes change); returns its path.
    ///
    /// # Errors
    /// As [`Builder::generate`], plus [`Error::Io`] and [`Error::Config`] (no out dir).
    pub fn compile(&self) -> Result<PathBuf, Error> {
        let generated = self.generate()?;
        if let Some(e) = emit::unsupported(&generated.problem) {
            return Err(Error::Emit(e));
        }
        let out_dir = match &self.out_dir {
            Some(d) => d.clone(),
            None => std::env::var_os("OUT_DIR").map(PathBuf::from).ok_or_else(|| {
                Error::Config("no out dir: set Builder::out_dir or run from build.rs".into())
            })?,
        };
        let dir = out_dir.join("mpc");
        std::fs::create_dir_all(&dir).map_err(|source| Error::Io { path: dir.clone(), source })?;
        let path = dir.join(format!("{}.rs", generated.module));
        write_if_changed(&path, &generated.source)?;
        Ok(path)
    }

    fn apply_overrides(&self, problem: &mut Problem) -> Result<(), Error> {
        if let Some(name) = &self.name {
            let ok = name.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
                && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
            if !ok {
                return Err(Error::Config(format!(
                    "Builder::name(`{name}`): expected ASCII letters, digits and `_`, not starting with a digit"
                )));
            }
            if let Some(
                mpc_spec::names::NameProblem::Invalid(why) | mpc_spec::names::NameProblem::Collision(why),
            ) = mpc_spec::names::robot_problem(name)
            {
                return Err(Error::Config(format!("Builder::name(`{name}`): {why}")));
            }
            problem.name = name.clone();
        }
        if let Some(n) = self.horizon {
            let m = problem.obstacles.as_ref().map_or(0, |o| o.stages);
            if n == 0 || n < m || n > 1000 {
                return Err(Error::Config(format!(
                    "Builder::horizon({n}): expected 1..=1000 and at least the spec's {m} CBF stages"
                )));
            }
            problem.horizon = n;
        }
        Ok(())
    }

    fn directives(&self) -> bool {
        self.cargo_directives.unwrap_or_else(|| std::env::var_os("OUT_DIR").is_some())
    }
}

/// Writes `contents` to `path` unless the file already holds exactly these bytes; the write is
/// atomic ([`write_atomic`]).
///
/// # Errors
/// [`Error::Io`] when the file cannot be written (the old file, if any, is then intact).
pub fn write_if_changed(path: &Path, contents: &str) -> Result<(), Error> {
    if std::fs::read(path).is_ok_and(|old| old == contents.as_bytes()) {
        return Ok(());
    }
    write_atomic(path, contents.as_bytes()).map_err(|source| Error::Io { path: path.to_path_buf(), source })
}

/// Writes `bytes` to `path` atomically: into a new temporary file in the same directory
/// (`.<name>.<pid>.<n>.tmp`), flushed to disk, then renamed over `path`. A reader sees the old
/// file or the new one, never a part; on any error the temporary file is removed and the old
/// file is left as it was. A symbolic link at `path` is followed (its target is replaced), and
/// the new file keeps the old one's permissions; an existing `path` that is not a regular file
/// (a directory, a device, a FIFO) is an error.
///
/// # Errors
/// Any I/O error of creating, writing, syncing or renaming the temporary file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_atomic_observed(path, bytes, &mut |_, _| {})
}

/// [`write_atomic`], telling `temp` about its temporary file: `temp(path, true)` before the file
/// is created, `temp(path, false)` once it is renamed into place or removed. A command that
/// removes its temporary files when it is interrupted (`mpc` on SIGTERM) keeps this list.
///
/// # Errors
/// As [`write_atomic`].
pub fn write_atomic_observed(
    path: &Path,
    bytes: &[u8],
    temp: &mut dyn FnMut(&Path, bool),
) -> std::io::Result<()> {
    use std::io::Write;
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNT: AtomicU64 = AtomicU64::new(0);
    if path.as_os_str().is_empty() {
        return Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, "empty path"));
    }
    // Replace the target of a link, not the link.
    let path = match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => std::fs::canonicalize(path)?,
        _ => path.to_path_buf(),
    };
    let name = path
        .file_name()
        .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file name"))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let old = std::fs::metadata(&path).ok();
    if old.as_ref().is_some_and(std::fs::Metadata::is_dir) {
        return Err(std::io::Error::new(std::io::ErrorKind::IsADirectory, "is a directory"));
    }
    // Never rename over a device, a FIFO or a socket (`-o /dev/null` as root would replace it).
    if old.as_ref().is_some_and(|m| !m.is_file()) {
        return Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a regular file"));
    }
    let n = COUNT.fetch_add(1, Ordering::Relaxed);
    let tmp = dir.join(format!(".{}.{}.{n}.tmp", name.to_string_lossy(), std::process::id()));
    temp(&tmp, true);
    let mut file = match std::fs::OpenOptions::new().write(true).create_new(true).open(&tmp) {
        Ok(f) => f,
        Err(e) => {
            temp(&tmp, false);
            return Err(e);
        }
    };
    let written = file
        .write_all(bytes)
        .and_then(|()| file.sync_all())
        .and_then(|()| match &old {
            Some(m) => file.set_permissions(m.permissions()),
            None => Ok(()),
        })
        .and_then(|()| {
            drop(file);
            std::fs::rename(&tmp, &path)
        });
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    temp(&tmp, false);
    written
}

/// The one-line build.rs entry: generates the module for `spec` into `$OUT_DIR/mpc/`.
///
/// On an error it prints the full report to stderr and exits the build script with status 1
/// (cargo shows the report; there is no panic backtrace).
pub fn compile(spec: impl AsRef<Path>) -> PathBuf {
    match Builder::new().spec(spec).compile() {
        Ok(path) => path,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    }
}

/// The README's examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
