//! The command line of `mpc`, declared with clap's derive: one struct per subcommand, its help
//! in the doc comments (`mpc help <command>`, `mpc <command> --help`), the checks of single
//! values in value parsers and the few rules across flags in [`parse`]. What the commands read
//! is the flat [`Args`], the same for every command.

use std::ffi::OsString;
use std::path::PathBuf;

use clap::builder::{PossibleValue, TypedValueParser};
use clap::error::{ContextKind, ContextValue, ErrorKind};
use clap::{Arg, CommandFactory, Parser, Subcommand, ValueEnum};
use clap_complete::Shell;
use mpc_runtime::perception::SlotOrder;
use mpc_runtime::solver::{MuStrategy, Preset, ShiftPolicy, WarmStep};

use crate::near::edits;

/// What a command reads from its command line, whichever command it is (`None`: not given).
#[derive(Debug, Default, Clone)]
pub(crate) struct Args {
    /// `check`, `generate`, `solve`, `simulate`, `bench`, `fk`, `instance`, `spheres` or
    /// `completions`.
    pub command: String,
    pub spec: Option<PathBuf>,
    pub out: Option<PathBuf>,
    pub urdf: Option<PathBuf>,
    pub instance: Option<PathBuf>,
    pub world: Option<PathBuf>,
    pub repeat: usize,
    pub horizon: Option<usize>,
    /// `generated` or `generic`.
    pub backend: Option<String>,
    pub mu_strategy: Option<MuStrategy>,
    /// The generic backend's configuration: `tuned` (one Clarabel solver kept across solves)
    /// instead of today's.
    pub generic_tuned: bool,
    pub seed: Option<u64>,
    pub noise: Option<f64>,
    pub duration: Option<f64>,
    /// The closed loop's warm-start shift (`simulate`, `bench`).
    pub shift: Option<ShiftPolicy>,
    /// The closed loop's obstacle slot order (`simulate`, `bench`).
    pub slot_order: Option<SlotOrder>,
    /// The closed loop's warm line-search start (`simulate`, `bench`).
    pub warm_step: Option<WarmStep>,
    /// The closed loop's barrier strategy for its cold first solve (`simulate`, `bench`;
    /// `None`: `mu_strategy`'s).
    pub cold_mu_strategy: Option<MuStrategy>,
    /// `--preset`: the warm-start choices the flags above start from (`solve`, `simulate`,
    /// `bench`); the loop's four are resolved with it at parsing.
    pub preset: Preset,
    pub steps: Option<usize>,
    pub horizons: Option<Vec<usize>>,
    pub state: Option<String>,
    pub json: bool,
    /// `solve`, `simulate` and `bench --set NAME=VALUE` (repeatable): run-time values of the spec.
    pub set: Vec<(String, f64)>,
    /// `fk --link NAME` (repeatable): more links of the URDF.
    pub links: Vec<String>,
    /// `instance --reference V1,...`: the reference state of every stage.
    pub reference: Option<String>,
    /// `instance --target X,Y,Z[,QW,QX,QY,QZ]`: the end-effector target of every stage.
    pub target: Option<String>,
    /// `instance --obstacle X,Y[,Z]` (repeatable): static obstacle points.
    pub obstacles: Vec<String>,
    /// `fk --all`: every link of the URDF.
    pub all_links: bool,
    /// `spheres --tolerance` (m) and `--max` (spheres per primitive).
    pub sphere_tolerance: Option<f64>,
    pub sphere_max: Option<usize>,
    /// `reach`.
    pub scenario: Option<String>,
    /// `simulate --scenario FILE.yaml` (repeatable): scenario files run on `--spec`.
    pub scenario_files: Vec<PathBuf>,
    /// `simulate --seeds A..B`: every seed from A to B (inclusive), each a run.
    pub seeds: Option<(u64, u64)>,
    /// No progress lines (runs in parallel).
    pub quiet: bool,
    pub tol: Option<f64>,
    pub max_iter: Option<usize>,
    pub time_limit: Option<f64>,
    /// The shell of `completions`.
    pub shell: Option<Shell>,
}

impl Args {
    /// The run-time solver settings given on the command line.
    pub(crate) fn solve_options(&self) -> crate::instance::SolveOptions {
        crate::instance::SolveOptions {
            mu_strategy: self.mu_strategy,
            preset: self.preset,
            generic_tuned: self.generic_tuned,
            tolerance: self.tol,
            max_iterations: self.max_iter,
            time_limit: self.time_limit,
            tuning: self.set.clone(),
        }
    }
}

const ANY_SPEC: &str =
    "Any valid spec works with solve, simulate and bench: a spec that is not compiled into this \
binary is generated and built once (release, with cargo) into a driver in the cache directory \
($MPC_CACHE_DIR, else $XDG_CACHE_HOME/wbmpc, else ~/.cache/wbmpc; with none of them set, \
set MPC_CACHE_DIR), which later calls reuse. The cache must be yours alone: see SECURITY.md.";

/// The whole-body MPC compiler: check a spec, generate its Rust module, solve an instance, run
/// the closed-loop demo, or compare the generated solver with the generic one
#[derive(Debug, Parser)]
#[command(
    name = "mpc",
    bin_name = "mpc",
    version,
    max_term_width = 100,
    propagate_version = true,
    subcommand_required = true,
    arg_required_else_help = true,
    after_help = ANY_SPEC
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    Check(Check),
    Generate(Generate),
    Solve(Solve),
    Simulate(Simulate),
    Bench(Bench),
    Fk(Fk),
    Instance(InstanceCmd),
    Spheres(crate::spheres::SpheresCmd),
    Completions(Completions),
}

/// The spec of `check` and `generate`: positional, or `--spec` as for the other commands.
#[derive(Debug, clap::Args)]
struct SpecArg {
    /// The spec (YAML)
    #[arg(value_name = "SPEC", required_unless_present = "spec_flag", value_parser = path())]
    spec: Option<PathBuf>,
    /// The same as SPEC
    #[arg(
        long = "spec",
        id = "spec_flag",
        value_name = "SPEC",
        conflicts_with = "spec",
        hide = true,
        value_parser = path()
    )]
    spec_flag: Option<PathBuf>,
}

impl SpecArg {
    fn path(self) -> Option<PathBuf> {
        self.spec.or(self.spec_flag)
    }
}

/// `--urdf`, which every command takes.
#[derive(Debug, clap::Args)]
pub(crate) struct Urdf {
    /// Use this URDF instead of the spec's `urdf:` (relative to the working directory, not to
    /// the spec)
    #[arg(long, value_name = "URDF", value_parser = path())]
    pub(crate) urdf: Option<PathBuf>,
}

/// `--horizon`, for the commands that load one problem.
#[derive(Debug, clap::Args)]
struct Horizon {
    /// Compile the problem at horizon N instead of the spec's (the problem `<robot>_n<N>`)
    ///
    /// The seed's spec has its N = 40 and 80 variants compiled in; any other spec or horizon is
    /// built on the fly into a driver.
    #[arg(long, value_name = "N", value_parser = horizon)]
    horizon: Option<usize>,
}

/// The run-time solver settings of `solve` and `bench` (default: the spec's `solver` section).
#[derive(Debug, clap::Args)]
struct Settings {
    /// Convergence tolerance, positive and finite [default: the spec's]
    #[arg(long, value_name = "TOL", value_parser = tolerance)]
    tol: Option<f64>,
    /// Newton steps at most, at least 1 [default: the spec's]
    #[arg(long, value_name = "K", value_parser = max_iter)]
    max_iter: Option<usize>,
    /// Wall-clock limit of one solve in seconds, positive, or `inf` [default: the spec's]
    #[arg(long, value_name = "SECONDS", value_parser = time_limit)]
    time_limit: Option<f64>,
}

/// The closed loop of `simulate` and `bench`: world, seed, noise and duration.
#[derive(Debug, clap::Args)]
struct Loop {
    /// The world: `walls` and `boxes` (see sim/src/world.rs) [default: the demo's room]
    #[arg(long, value_name = "WORLD.yaml", value_parser = path())]
    world: Option<PathBuf>,
    /// Seed of the sensor noise [default: 0; 1 for --scenario reach]
    #[arg(long, value_name = "S")]
    seed: Option<u64>,
    /// Standard deviation of the range noise in metres, 0 to 1 [default: 0.01 for the LIDAR;
    /// 0.005 for the depth camera of --scenario reach]
    #[arg(long, value_name = "SIGMA", value_parser = noise)]
    noise: Option<f64>,
    /// Simulated time in seconds, at least one control step and at most 3600 s (and 100,000
    /// steps) [default: 16; 15 for --scenario reach and for bench]
    #[arg(long, value_name = "SECONDS", value_parser = duration)]
    duration: Option<f64>,
    /// The warm-start choices the four flags below start from: `default`, the best measured
    /// on every reference loop (hold-tail, stable, per-component, monotone), or `seed`, the
    /// seed's (classic, nearest-first, uniform, monotone) [default: default]
    #[arg(long, value_name = "NAME", value_parser = OneOf::<PresetArg>::new("--preset"))]
    preset: Option<PresetArg>,
    /// How the solver's previous solution becomes the next cycle's warm start (Settings::shift)
    /// [default: the preset's, hold-tail]
    #[arg(long, value_name = "POLICY", value_parser = OneOf::<Shift>::new("--shift"))]
    shift: Option<Shift>,
    /// The order of the obstacle rows from scan to scan (the pipeline's SlotOrder): the same
    /// problem either way [default: the preset's, stable]
    #[arg(long, value_name = "ORDER", value_parser = OneOf::<Slots>::new("--slot-order"))]
    slot_order: Option<Slots>,
    /// Where a warm-started solve's line search starts when the fraction to the boundary cuts
    /// the step (Settings::warm_step) [default: the preset's, per-component]
    #[arg(long, value_name = "STEP", value_parser = OneOf::<Step>::new("--warm-step"))]
    warm_step: Option<Step>,
    /// The barrier strategy of the loop's first solve, which starts cold; the warm-started
    /// cycles keep monotone (Settings::cold_mu_strategy) [default: the preset's, monotone]
    #[arg(long, value_name = "STRATEGY", value_parser = OneOf::<Mu>::new("--cold-mu-strategy"))]
    cold_mu_strategy: Option<Mu>,
}

/// Validate SPEC and print the resolved problem
///
/// Prints the states and controls with their kinds, weights, bounds and wrapping, the horizon,
/// slacks and obstacles, the run-time solver values, the sizes, the structural nonzeros of every
/// block, the operation count of every kernel and the generation time; or the spec's
/// diagnostics (exit code 1).
#[derive(Debug, clap::Args)]
struct Check {
    #[command(flatten)]
    spec: SpecArg,
    #[command(flatten)]
    urdf: Urdf,
    #[command(flatten)]
    horizon: Horizon,
}

/// Write the generated Rust module of SPEC to FILE
///
/// The file is written only when its bytes change, so that cargo sees nothing new otherwise.
#[derive(Debug, clap::Args)]
struct Generate {
    #[command(flatten)]
    spec: SpecArg,
    /// The Rust file to write (atomically; never one of the inputs)
    #[arg(short, long, value_name = "FILE", required = true, value_parser = path())]
    out: Option<PathBuf>,
    #[command(flatten)]
    urdf: Urdf,
    #[command(flatten)]
    horizon: Horizon,
}

/// Solve one instance and print its status, objective, KKT residuals and solve time
///
/// The instance file (docs/formats.md) is checked against the spec; the problem whose
/// generated code matches the spec solves it. Exit code 1 unless the status is `converged` or
/// `acceptable`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true, after_help = ANY_SPEC)]
struct Solve {
    /// The spec (YAML)
    #[arg(long, value_name = "SPEC", value_parser = path())]
    spec: PathBuf,
    /// The instance to solve (docs/formats.md): x0, xref, obstacles (fewer than the spec's
    /// count are padded as inactive), and targets when the spec has an end_effector task; xref,
    /// targets and each obstacle may be one row for the whole horizon
    #[arg(long, value_name = "FILE.json", value_parser = path())]
    instance: PathBuf,
    /// Write the solution file here (docs/formats.md; atomically, never one of the inputs)
    #[arg(short, long, value_name = "OUT.json", value_parser = path())]
    out: Option<PathBuf>,
    /// Solve the same instance K more times (at most 100,000) and report the median solve time
    #[arg(long, value_name = "K", default_value_t = 0, value_parser = repeat)]
    repeat: usize,
    #[command(flatten)]
    horizon: Horizon,
    /// The solver: the generated one, or the generic Clarabel SQP (sizes known only at run time)
    #[arg(long, value_name = "BACKEND", value_parser = OneOf::<Backend>::new("--backend"))]
    backend: Option<Backend>,
    /// The generated solver's barrier strategy, for every solve [default: monotone]
    ///
    /// `adaptive` takes fewer Newton steps on one-shot solves; only with the generated backend.
    #[arg(long, value_name = "STRATEGY", value_parser = OneOf::<Mu>::new("--mu-strategy"))]
    mu_strategy: Option<Mu>,
    /// The generated solver's preset, for a warm start with multipliers: `default`
    /// (per-component warm steps) or `seed` (uniform ones) [default: default]
    #[arg(long, value_name = "NAME", value_parser = OneOf::<PresetArg>::new("--preset"))]
    preset: Option<PresetArg>,
    /// The generic backend's configuration [default: baseline]
    ///
    /// `baseline`: Clarabel set up at every solve (today's); `tuned`: one Clarabel solver kept
    /// across SQP iterations and solves, its data updated in place (the fair opponent: what
    /// `--repeat` then times is a solve without the set-up). Only with `--backend generic`.
    #[arg(long, value_name = "CONFIG", value_parser = OneOf::<GenericConfigArg>::new("--generic-config"))]
    generic_config: Option<GenericConfigArg>,
    /// A run-time value of the spec for this solve (repeatable): one of the names `mpc check`
    /// lists (weights `Q.<state>`, `R.<control>`, `terminal.<state>`, `obstacles.d_safe`,
    /// `end_effector.position_weight`, ...), no rebuild; only with the generated backend
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = tuning_pair)]
    set: Vec<(String, f64)>,
    #[command(flatten)]
    settings: Settings,
    #[command(flatten)]
    urdf: Urdf,
}

/// Run the closed-loop demo and write its summary.json, plots and replay.html
///
/// Without --scenario: Fetch drives through a room past two boxes with a simulated LIDAR;
/// without --spec, the safe Fetch spec (generated/specs/fetch_safe.yaml), reported next to the
/// seed's (plots in docs/demo and docs/demo/fetch_seed). With --scenario reach: TIAGo's
/// whole-body reach past a table and a shelf with a depth camera, against drive-then-reach
/// (summary.json in docs/reach). Every run writes replay.html beside its summary: the run in
/// 3-D, one self-contained page to open in a browser (docs/replay.md).
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true, after_help = ANY_SPEC)]
struct Simulate {
    /// The spec (YAML); without --scenario: a differential base, 2-D obstacle points and no
    /// end_effector [default: generated/specs/fetch_safe.yaml, next to fetch_seed.yaml]
    #[arg(long, value_name = "SPEC", value_parser = path())]
    spec: Option<PathBuf>,
    /// A scenario file (YAML, docs/scenarios.md: world, start, targets, sensor, duration) run
    /// on --spec; or `reach`: TIAGo's whole-body reach past a table and a shelf, against
    /// drive-then-reach (its own spec, generated/specs/tiago_wb.yaml: not with --spec)
    #[arg(long, value_name = "reach|FILE.yaml", value_parser = path(), action = clap::ArgAction::Append)]
    scenario: Vec<PathBuf>,
    /// Runs every seed from A to B (inclusive, at most 1,000 runs) of each --scenario file, in
    /// parallel on all cores: one summary per run under --out and a sweep.json table
    #[arg(long, value_name = "A..B", value_parser = seeds)]
    seeds: Option<(u64, u64)>,
    #[command(flatten)]
    sim: Loop,
    /// A run-time value of the spec for every solve of the run (repeatable): one of the names
    /// `mpc check` lists, no rebuild (as `solve --set`)
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = tuning_pair)]
    set: Vec<(String, f64)>,
    /// The directory of summary.json, the plots and replay.html (each written atomically)
    /// [default: docs/demo; docs/reach for --scenario reach]
    #[arg(short, long, value_name = "DIR", value_parser = path())]
    out: Option<PathBuf>,
    #[command(flatten)]
    horizon: Horizon,
    #[command(flatten)]
    urdf: Urdf,
}

/// Compare the generated solver with the generic one, the ratio decomposed
///
/// At every step of a closed loop driven by the generated solver (the demo's, or for a spec
/// without its layout the model loop on the spec's own dynamics), the generated solver and the
/// generic one in today's and in the tuned configuration solve the same instance, and the stage
/// kernels are timed against the generic path's tapes. One table: solve-time median / p90 /
/// p99 / max, iterations, objective and U agreement, allocations per solve; then the kernel
/// ratio, today's / tuned, the tapes' share and the whole-solve ratios, each per step with
/// median, p10 and p90, from the same run. Default: the seed's spec at N = 20, 40, 80; a spec's
/// own N otherwise.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true, after_help = ANY_SPEC)]
struct Bench {
    /// The spec (YAML) [default: generated/specs/fetch_seed.yaml]
    #[arg(long, value_name = "SPEC", value_parser = path())]
    spec: Option<PathBuf>,
    /// Closed-loop steps per horizon, 1 to 100,000 [default: 15 s of steps, or --duration]
    #[arg(long, value_name = "K", value_parser = steps)]
    steps: Option<usize>,
    /// The horizons to compare, comma-separated [default: 20,40,80 for the seed's spec, else
    /// the spec's own]
    #[arg(long, value_name = "N,...", value_delimiter = ',', value_parser = horizon)]
    horizons: Option<Vec<usize>>,
    #[command(flatten)]
    settings: Settings,
    #[command(flatten)]
    sim: Loop,
    /// A run-time value of the spec for every solve of both backends (repeatable), as `solve --set`
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = tuning_pair)]
    set: Vec<(String, f64)>,
    #[command(flatten)]
    urdf: Urdf,
}

/// Write an instance file for SPEC: a state, a reference, a target and obstacle points
///
/// Each is one row for the whole horizon (docs/formats.md): `--state` is x0, `--reference`
/// the reference state of every stage (default: the state), `--target` the end-effector target
/// (a spec with an end_effector task; default: the end effector's pose at the state), and each
/// `--obstacle` a static point (fewer than the spec's count are padded as inactive). The sizes
/// N, nx and nu are written too, so that `mpc solve` checks them.
#[derive(Debug, clap::Args)]
struct InstanceCmd {
    /// The spec (YAML)
    #[arg(long, value_name = "SPEC", value_parser = path())]
    spec: PathBuf,
    /// The state x0: exactly NX comma-separated numbers, in the order `mpc check` lists them
    #[arg(long, value_name = "V1,V2,...", allow_hyphen_values = true)]
    state: Option<String>,
    /// The reference state of every stage, as --state [default: the state]
    #[arg(long, value_name = "V1,V2,...", allow_hyphen_values = true)]
    reference: Option<String>,
    /// The end-effector target of every stage: a map-frame position, or a position and a unit
    /// quaternion (w, x, y, z) [default: the end effector's pose at the state]
    #[arg(long, value_name = "X,Y,Z[,QW,QX,QY,QZ]", allow_hyphen_values = true)]
    target: Option<String>,
    /// A static obstacle point in the map frame (repeatable): X,Y, or X,Y,Z for a spec with
    /// `obstacles.dimension: 3`
    #[arg(long = "obstacle", value_name = "X,Y[,Z]", allow_hyphen_values = true)]
    obstacles: Vec<String>,
    /// Write the instance here (atomically) [default: standard output]
    #[arg(short, long, value_name = "OUT.json", value_parser = path())]
    out: Option<PathBuf>,
    #[command(flatten)]
    horizon: Horizon,
    #[command(flatten)]
    urdf: Urdf,
}

/// Print the map-frame poses of the spec's end-effector and sphere links (or any link) at one state
///
/// Evaluated from the problem's own expression graph: position, quaternion (w, x, y, z) and
/// roll-pitch-yaw of every link the spec uses, the end-effector point and the sphere centres
/// with their radii.
#[derive(Debug, clap::Args)]
struct Fk {
    /// The spec (YAML), with end_effector or collision_spheres (any spec with a URDF for --link
    /// and --all)
    #[arg(long, value_name = "SPEC", value_parser = path())]
    spec: PathBuf,
    /// The state: exactly NX comma-separated numbers, in the order `mpc check` lists the states
    #[arg(long, value_name = "V1,V2,...", allow_hyphen_values = true)]
    state: Option<String>,
    /// Print JSON: {"state_names", "links": {link: {"position", "quaternion"}}, "end_effector",
    /// "spheres", ...}
    #[arg(long)]
    json: bool,
    /// Also this link of the URDF (repeatable): any link of its tree, placed as the spec drives
    /// the joints above it (a joint no state drives at 0)
    #[arg(long = "link", value_name = "NAME")]
    links: Vec<String>,
    /// Also every link of the URDF
    #[arg(long)]
    all: bool,
    #[command(flatten)]
    urdf: Urdf,
}

/// Print the completion script of SHELL to stdout
#[derive(Debug, clap::Args)]
#[command(after_help = "For example:
  mpc completions bash > ~/.local/share/bash-completion/completions/mpc
  mpc completions zsh > ~/.zfunc/_mpc      # with fpath+=~/.zfunc before compinit
  mpc completions fish > ~/.config/fish/completions/mpc.fish")]
struct Completions {
    /// The shell
    #[arg(value_enum)]
    shell: Shell,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Backend {
    /// The generated solver, compiled from the spec
    Generated,
    /// The generic Clarabel SQP, sizes known only at run time
    Generic,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum GenericConfigArg {
    /// A Clarabel solver set up at every solve
    Baseline,
    /// One Clarabel solver kept across SQP iterations and solves, its data updated in place
    Tuned,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Mu {
    /// Fiacco-McCormick: the barrier parameter decreases once a barrier problem is solved
    Monotone,
    /// Mehrotra's predictor-corrector: fewer Newton steps on one-shot solves
    Adaptive,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum PresetArg {
    /// The best measured on every reference loop (Settings::for_problem)
    Default,
    /// The seed's choices (Settings::seed_compatible, SlotOrder::NearestFirst)
    Seed,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Shift {
    /// Every stage's controls and slacks move one stage forward (acados' shift)
    Classic,
    /// Past the CBF horizon's last stage the controls and slacks stay in place: fewer Newton
    /// steps on the demo loops; it can pick another local solution round an obstacle
    HoldTail,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Slots {
    /// Nearest first at every scan, the seed's order
    NearestFirst,
    /// Each obstacle keeps its row while it moves less than a voxel: a better warm start
    Stable,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Step {
    /// The step cut to the nearest bound (IPOPT's fraction to the boundary)
    Uniform,
    /// The whole step, each component floored near its bound: fewer Newton steps when bounds
    /// become active
    PerComponent,
}

/// A value of `E` whose error names every value ("`--backend` is `generated` or `generic`, not
/// `fast`"); its values appear in the help and the completions as clap's own enum parser's do.
#[derive(Clone)]
struct OneOf<E: ValueEnum + Clone + Send + Sync + 'static> {
    flag: &'static str,
    inner: clap::builder::EnumValueParser<E>,
}

impl<E: ValueEnum + Clone + Send + Sync + 'static> OneOf<E> {
    fn new(flag: &'static str) -> Self {
        Self { flag, inner: clap::builder::EnumValueParser::new() }
    }
}

impl<E: ValueEnum + Clone + Send + Sync + 'static> TypedValueParser for OneOf<E> {
    type Value = E;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<E, clap::Error> {
        self.inner.parse_ref(cmd, arg, value).map_err(|_| {
            let names: Vec<String> = E::value_variants()
                .iter()
                .filter_map(E::to_possible_value)
                .map(|v| format!("`{}`", v.get_name()))
                .collect();
            cmd.clone().error(
                ErrorKind::InvalidValue,
                format!("`{}` is {}, not `{}`", self.flag, names.join(" or "), value.to_string_lossy()),
            )
        })
    }

    fn possible_values(&self) -> Option<Box<dyn Iterator<Item = PossibleValue> + '_>> {
        self.inner.possible_values()
    }
}

/// `--tol`: the spec's range of `solver.tolerance`.
fn tolerance(v: &str) -> Result<f64, String> {
    use mpc_spec::{MAX_TOLERANCE, MIN_TOLERANCE};
    let t: f64 = v.parse().map_err(|_| "expected a tolerance like 1e-8".to_string())?;
    if (MIN_TOLERANCE..=MAX_TOLERANCE).contains(&t) {
        Ok(t)
    } else {
        Err(format!("`--tol` must be in [{MIN_TOLERANCE:e}, {MAX_TOLERANCE}] (the spec's `solver.tolerance`), not `{v}`"))
    }
}

/// `--horizon` and each of `--horizons`: the spec's range of `horizon.steps` (a horizon below
/// the spec's CBF stages is refused once the spec is read).
fn horizon(v: &str) -> Result<usize, String> {
    use mpc_spec::MAX_HORIZON;
    match v.parse::<usize>() {
        Ok(n) if (1..=MAX_HORIZON).contains(&n) => Ok(n),
        _ => Err(format!("a horizon is a whole number of steps from 1 to {MAX_HORIZON} (the spec's `horizon.steps`), not `{v}`")),
    }
}

/// The most runs of one `--seeds` range.
pub(crate) const MAX_SEEDS: u64 = 1_000;

/// `--seeds A..B`: A to B inclusive, A <= B, at most [`MAX_SEEDS`] of them.
fn seeds(v: &str) -> Result<(u64, u64), String> {
    let bad = || {
        format!("`--seeds` is a range `A..B` of whole numbers, A <= B, at most {MAX_SEEDS} seeds, not `{v}`")
    };
    let (a, b) = v.split_once("..").ok_or_else(bad)?;
    let (a, b): (u64, u64) = (a.trim().parse().map_err(|_| bad())?, b.trim().parse().map_err(|_| bad())?);
    if a > b || b - a >= MAX_SEEDS {
        return Err(bad());
    }
    Ok((a, b))
}

/// `--max-iter`: the spec's range of `solver.max_iterations`.
fn max_iter(v: &str) -> Result<usize, String> {
    use mpc_spec::MAX_ITERATIONS;
    match v.parse::<usize>() {
        Ok(m) if (1..=MAX_ITERATIONS).contains(&m) => Ok(m),
        _ => Err(format!(
            "`--max-iter` must be a whole number from 1 to {MAX_ITERATIONS} (the spec's `solver.max_iterations`), not `{v}`"
        )),
    }
}

fn time_limit(v: &str) -> Result<f64, String> {
    let t: f64 = v.parse().map_err(|_| "expected a number of seconds (or inf)".to_string())?;
    if t.is_nan() || t <= 0.0 {
        Err(format!("`--time-limit` must be positive (s), not `{t}`"))
    } else {
        Ok(t)
    }
}

/// A path that is not empty (`--out ""` would mean the working directory).
pub(crate) fn path() -> impl TypedValueParser<Value = PathBuf> {
    clap::builder::OsStringValueParser::new().try_map(|v| {
        if v.is_empty() {
            Err("a path cannot be empty")
        } else {
            Ok(PathBuf::from(v))
        }
    })
}

/// The largest `--noise` (m): a metre of range noise is already no sensor.
pub(crate) const MAX_NOISE: f64 = 1.0;

/// The largest `--duration` (s).
pub(crate) const MAX_DURATION: f64 = 3600.0;

/// The largest `bench --steps` and `solve --repeat`.
pub(crate) const MAX_STEPS: usize = mpc_sim::run::MAX_STEPS;

fn noise(v: &str) -> Result<f64, String> {
    let n: f64 = v.parse().map_err(|_| "expected a standard deviation in metres like 0.01".to_string())?;
    if n.is_finite() && (0.0..=MAX_NOISE).contains(&n) {
        Ok(n)
    } else {
        Err(format!("`--noise` must be finite, from 0 to {MAX_NOISE} m, not `{v}`"))
    }
}

fn duration(v: &str) -> Result<f64, String> {
    let d: f64 = v.parse().map_err(|_| "expected a number of seconds like 16".to_string())?;
    if d.is_finite() && d > 0.0 && d <= MAX_DURATION {
        Ok(d)
    } else {
        Err(format!("`--duration` must be positive and at most {MAX_DURATION} s, not `{v}`"))
    }
}

fn steps(v: &str) -> Result<usize, String> {
    match v.parse::<usize>() {
        Ok(k) if (1..=MAX_STEPS).contains(&k) => Ok(k),
        _ => Err(format!("`--steps` must be a whole number from 1 to {MAX_STEPS}, not `{v}`")),
    }
}

/// `--set NAME=VALUE`: a name and a finite number.
fn tuning_pair(v: &str) -> Result<(String, f64), String> {
    let (name, value) =
        v.split_once('=').ok_or_else(|| format!("`--set` takes NAME=VALUE (`Q.x=2`), not `{v}`"))?;
    match value.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && !name.trim().is_empty() => Ok((name.trim().to_string(), x)),
        _ => Err(format!("`--set {v}`: the value must be a finite number, after a name")),
    }
}

fn repeat(v: &str) -> Result<usize, String> {
    match v.parse::<usize>() {
        Ok(k) if k <= MAX_STEPS => Ok(k),
        _ => Err(format!("`--repeat` must be a whole number from 0 to {MAX_STEPS}, not `{v}`")),
    }
}

/// The `clap` command of `mpc`, for the completions and the errors of [`parse`].
fn command() -> clap::Command {
    let mut cmd = Cli::command();
    // Sets the subcommands' names as `mpc solve`, for their usage lines.
    cmd.build();
    cmd
}

/// A usage error of subcommand `name`, as clap prints its own.
pub(crate) fn usage_error(name: &str, message: &str) -> clap::Error {
    let mut cmd = command();
    match cmd.find_subcommand_mut(name) {
        Some(sub) => sub.error(ErrorKind::ArgumentConflict, message),
        None => cmd.error(ErrorKind::ArgumentConflict, message),
    }
}

/// The usage errors of `simulate --scenario` and `--seeds`; whether it is the `reach` short name.
fn check_scenarios(c: &Simulate) -> Result<bool, clap::Error> {
    let reach = c.scenario.iter().any(|s| s == std::path::Path::new("reach"));
    if reach && c.scenario.len() > 1 {
        return Err(usage_error("simulate", "`--scenario reach` runs alone, not beside other scenarios"));
    }
    if c.seeds.is_some() && (c.scenario.is_empty() || reach) {
        return Err(usage_error("simulate", "`--seeds` runs scenario files: give `--scenario FILE.yaml`"));
    }
    if reach && c.spec.is_some() {
        return Err(usage_error(
            "simulate",
            "`--scenario reach` runs TIAGo's own spec and cannot be used with `--spec`; a scenario file (`--scenario FILE.yaml`) runs on any `--spec`",
        ));
    }
    // A bare word that is no file is a misspelt short name, not a scenario file.
    if let Some(bad) = c.scenario.iter().find(|p| {
        *p != std::path::Path::new("reach")
            && !p.exists()
            && !p.extension().is_some_and(|e| e == "yaml" || e == "yml")
    }) {
        return Err(usage_error(
            "simulate",
            &format!(
                "`--scenario` is `reach`, not `{}` (or a scenario file, FILE.yaml: docs/scenarios.md)",
                bad.display()
            ),
        ));
    }
    if !c.scenario.is_empty() && !reach && c.spec.is_none() {
        return Err(usage_error(
            "simulate",
            "`--scenario FILE.yaml` runs on a spec: give it with `--spec SPEC`",
        ));
    }
    Ok(reach)
}

/// Parses the command line `raw` (without the program's name).
///
/// # Errors
/// A usage error, `--help` or `--version`: clap's error, which prints itself (to stdout for
/// the help and the version) and has the exit code (2 for a usage error, 0 otherwise).
pub(crate) fn parse<I, T>(raw: I) -> Result<Args, clap::Error>
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let raw: Vec<OsString> = raw.into_iter().map(Into::into).collect();
    let argv = std::iter::once(OsString::from("mpc")).chain(raw.iter().cloned());
    let cli = Cli::try_parse_from(argv).map_err(|e| suggest_more(e, &raw))?;
    let settings = |s: Settings, a: &mut Args| {
        (a.tol, a.max_iter, a.time_limit) = (s.tol, s.max_iter, s.time_limit);
    };
    let sim = |l: Loop, a: &mut Args| {
        (a.world, a.seed, a.noise, a.duration) = (l.world, l.seed, l.noise, l.duration);
        a.preset = l.preset.map(preset).unwrap_or_default();
        let (shift, slots, step, cold) = preset_choices(a.preset);
        a.shift = Some(l.shift.map_or(shift, |p| match p {
            Shift::Classic => ShiftPolicy::Classic,
            Shift::HoldTail => ShiftPolicy::HoldTail,
        }));
        a.slot_order = Some(l.slot_order.map_or(slots, |o| match o {
            Slots::NearestFirst => SlotOrder::NearestFirst,
            Slots::Stable => SlotOrder::Stable,
        }));
        a.warm_step = Some(l.warm_step.map_or(step, |w| match w {
            Step::Uniform => WarmStep::Uniform,
            Step::PerComponent => WarmStep::PerComponent,
        }));
        a.cold_mu_strategy = l.cold_mu_strategy.map(mu).or(cold);
    };
    let a = match cli.command {
        Command::Check(c) => Args {
            command: "check".into(),
            spec: c.spec.path(),
            urdf: c.urdf.urdf,
            horizon: c.horizon.horizon,
            ..Args::default()
        },
        Command::Generate(c) => Args {
            command: "generate".into(),
            spec: c.spec.path(),
            out: c.out,
            urdf: c.urdf.urdf,
            horizon: c.horizon.horizon,
            ..Args::default()
        },
        Command::Solve(c) => {
            if c.mu_strategy.is_some() && matches!(c.backend, Some(Backend::Generic)) {
                return Err(usage_error(
                    "solve",
                    "`--mu-strategy` applies to `solve` with the generated backend, not with `--backend generic`",
                ));
            }
            if c.generic_config.is_some() && !matches!(c.backend, Some(Backend::Generic)) {
                return Err(usage_error(
                    "solve",
                    "`--generic-config` applies to `solve --backend generic`, not to the generated backend",
                ));
            }
            let mut a = Args {
                command: "solve".into(),
                spec: Some(c.spec),
                instance: Some(c.instance),
                out: c.out,
                repeat: c.repeat,
                set: c.set,
                horizon: c.horizon.horizon,
                backend: c.backend.map(|b| name(&b)),
                mu_strategy: c.mu_strategy.map(mu),
                preset: c.preset.map(preset).unwrap_or_default(),
                generic_tuned: matches!(c.generic_config, Some(GenericConfigArg::Tuned)),
                urdf: c.urdf.urdf,
                ..Args::default()
            };
            settings(c.settings, &mut a);
            a
        }
        Command::Simulate(c) => {
            let reach = check_scenarios(&c)?;
            let mut a = Args {
                command: "simulate".into(),
                spec: c.spec,
                scenario: reach.then(|| "reach".to_string()),
                scenario_files: if reach { Vec::new() } else { c.scenario },
                seeds: c.seeds,
                set: c.set,
                out: c.out,
                horizon: c.horizon.horizon,
                urdf: c.urdf.urdf,
                ..Args::default()
            };
            sim(c.sim, &mut a);
            a
        }
        Command::Bench(c) => {
            let mut a = Args {
                command: "bench".into(),
                spec: c.spec,
                steps: c.steps,
                horizons: c.horizons,
                set: c.set,
                urdf: c.urdf.urdf,
                ..Args::default()
            };
            settings(c.settings, &mut a);
            sim(c.sim, &mut a);
            a
        }
        Command::Fk(c) => Args {
            command: "fk".into(),
            spec: Some(c.spec),
            state: c.state,
            json: c.json,
            links: c.links,
            all_links: c.all,
            urdf: c.urdf.urdf,
            ..Args::default()
        },
        Command::Instance(c) => Args {
            command: "instance".into(),
            spec: Some(c.spec),
            state: c.state,
            reference: c.reference,
            target: c.target,
            obstacles: c.obstacles,
            out: c.out,
            horizon: c.horizon.horizon,
            urdf: c.urdf.urdf,
            ..Args::default()
        },
        Command::Spheres(c) => c.into_args(),
        Command::Completions(c) => {
            Args { command: "completions".into(), shell: Some(c.shell), ..Args::default() }
        }
    };
    Ok(a)
}

/// `e` with more "similar arguments" when it is an unknown flag. clap ranks its suggestions by
/// Jaro similarity, which misses one-letter typos of short names: for `--tl` it suggests
/// `--time-limit`, not `--tol` (Jaro matches letters only at about the same place, and the
/// window is empty for names of three letters). So the flags of the command within one edit
/// (two for names of six letters or more) come first, then clap's own suggestion.
fn suggest_more(mut e: clap::Error, raw: &[OsString]) -> clap::Error {
    if e.kind() != ErrorKind::UnknownArgument {
        return e;
    }
    let Some(ContextValue::String(given)) = e.get(ContextKind::InvalidArg) else { return e };
    let Some(typed) = given.strip_prefix("--").map(|g| g.split('=').next().unwrap_or(g).to_string()) else {
        return e;
    };
    let mut cmd = command();
    // The subcommand: the first argument that is not a flag (`mpc` itself has no valued flags).
    let name = raw.iter().filter_map(|a| a.to_str()).find(|a| !a.starts_with('-'));
    let sub = match name.and_then(|n| cmd.find_subcommand_mut(n)) {
        Some(sub) => sub,
        None => &mut cmd,
    };
    let limit = if typed.chars().count() >= 6 { 2 } else { 1 };
    let mut near: Vec<(usize, String)> = sub
        .get_arguments()
        .filter_map(Arg::get_long)
        .map(|l| (edits(&typed, l), format!("--{l}")))
        .filter(|(d, _)| *d <= limit)
        .collect();
    if near.is_empty() {
        return e;
    }
    near.sort();
    let mut all: Vec<String> = near.into_iter().map(|(_, l)| l).collect();
    match e.get(ContextKind::SuggestedArg) {
        Some(ContextValue::String(s)) => all.push(s.clone()),
        Some(ContextValue::Strings(v)) => all.extend(v.iter().cloned()),
        _ => {}
    }
    let mut seen = Vec::new();
    all.retain(|l| {
        !seen.contains(l) && {
            seen.push(l.clone());
            true
        }
    });
    e.insert(ContextKind::SuggestedArg, ContextValue::Strings(all));
    // clap's usage line shows the flag it suggested; the command's own is plainer.
    e.insert(ContextKind::Usage, ContextValue::StyledStr(sub.render_usage()));
    e
}

/// The runtime's barrier strategy of a `--mu-strategy` or `--cold-mu-strategy` value.
fn preset(p: PresetArg) -> Preset {
    match p {
        PresetArg::Default => Preset::Default,
        PresetArg::Seed => Preset::Seed,
    }
}

/// The loop's four warm-start choices under `preset`: shift, obstacle slots, warm step and the
/// cold solve's barrier strategy, the runtime's own.
fn preset_choices(preset: Preset) -> (ShiftPolicy, SlotOrder, WarmStep, Option<MuStrategy>) {
    (preset.shift(), preset.slot_order(), preset.warm_step(), preset.cold_mu_strategy())
}

fn mu(m: Mu) -> MuStrategy {
    match m {
        Mu::Monotone => MuStrategy::Monotone,
        Mu::Adaptive => MuStrategy::Adaptive,
    }
}

/// The name of a value as it is written on the command line.
fn name<E: ValueEnum>(v: &E) -> String {
    v.to_possible_value().map(|p| p.get_name().to_string()).unwrap_or_default()
}

/// The completion script of `shell` for `mpc`.
pub(crate) fn completions(shell: Shell) -> Vec<u8> {
    let mut script = Vec::new();
    clap_complete::generate(shell, &mut command(), "mpc", &mut script);
    script
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Result<Args, String> {
        parse(s.split_whitespace()).map_err(|e| e.to_string())
    }

    #[test]
    fn the_command_line_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn parses_the_commands() {
        let a = args("check spec.yaml --urdf r.urdf").unwrap();
        assert_eq!(
            (a.command.as_str(), a.spec.unwrap(), a.urdf.unwrap()),
            ("check", "spec.yaml".into(), "r.urdf".into())
        );
        let a = args("check --spec spec.yaml").unwrap();
        assert_eq!(a.spec.unwrap(), PathBuf::from("spec.yaml"));
        let a = args("generate spec.yaml -o out.rs").unwrap();
        assert_eq!(a.out.unwrap(), PathBuf::from("out.rs"));
        let a = args("generate spec.yaml --out out.rs --horizon 40").unwrap();
        assert_eq!((a.out.unwrap(), a.horizon), ("out.rs".into(), Some(40)));
        let a =
            args("solve --spec s.yaml --instance i.json --repeat 20 -o o.json --backend generic").unwrap();
        assert_eq!(
            (a.repeat, a.instance.unwrap(), a.backend.unwrap()),
            (20, "i.json".into(), "generic".into())
        );
        let a = args("solve --spec s.yaml --instance i.json").unwrap();
        assert_eq!((a.repeat, a.backend, a.mu_strategy, a.generic_tuned), (0, None, None, false));
        let a =
            args("solve --spec s.yaml --instance i.json --backend generic --generic-config tuned").unwrap();
        assert!(a.generic_tuned && a.solve_options().generic_tuned);
        let a = args("solve --spec s.yaml --instance i.json --backend generic --generic-config baseline")
            .unwrap();
        assert!(!a.generic_tuned);
        let a = args("simulate").unwrap();
        assert!(a.spec.is_none() && a.scenario.is_none());
        let a = args("simulate --scenario reach --duration 6 --noise 0 --seed 3 --out d").unwrap();
        assert_eq!(
            (a.scenario.as_deref(), a.duration, a.noise, a.seed, a.out),
            (Some("reach"), Some(6.0), Some(0.0), Some(3), Some("d".into()))
        );
        let a = args("simulate --scenario reach --noise 1").unwrap();
        assert_eq!(a.noise, Some(1.0));
        let a = args("bench --horizons 20,40 --steps 30").unwrap();
        assert_eq!((a.horizons.unwrap(), a.steps), (vec![20, 40], Some(30)));
        let a = args("fk --spec s.yaml --state 0,-1.5,2 --json").unwrap();
        assert_eq!((a.state.as_deref(), a.json), (Some("0,-1.5,2"), true));
        let a = args("fk --spec s.yaml --state -1,0,2").unwrap();
        assert_eq!(a.state.as_deref(), Some("-1,0,2"));
        let a = args("spheres --spec s.yaml --link a --link b --tolerance 0.005 --max 12").unwrap();
        assert_eq!((a.command.as_str(), a.links.len()), ("spheres", 2));
        assert_eq!((a.sphere_tolerance, a.sphere_max), (Some(0.005), Some(12)));
        let a = args("solve --spec s.yaml --instance i.json --mu-strategy adaptive").unwrap();
        assert_eq!(a.mu_strategy, Some(MuStrategy::Adaptive));
        let a = args("solve --spec s.yaml --instance i.json --tol 1e-10 --max-iter 200 --time-limit inf")
            .unwrap();
        let o = a.solve_options();
        assert_eq!(
            (o.tolerance, o.max_iterations, o.time_limit),
            (Some(1e-10), Some(200), Some(f64::INFINITY))
        );
        let s = o.apply(mpc_runtime::solver::Settings::for_problem::<mpc_generated::FetchSeed>());
        assert_eq!((s.tolerance, s.warm_mu_init, s.max_iterations), (1e-10, 1e-10 / 10.0, 200));
        assert!(s.validate().is_ok());
        let a = args("bench --tol 1e-8").unwrap();
        assert_eq!(a.tol, Some(1e-8));
        let a = args("simulate --warm-step per-component").unwrap();
        assert_eq!(a.warm_step, Some(WarmStep::PerComponent));
        let a = args("bench --warm-step uniform").unwrap();
        assert_eq!(a.warm_step, Some(WarmStep::Uniform));
        let a = args("simulate --cold-mu-strategy adaptive").unwrap();
        assert_eq!((a.cold_mu_strategy, a.mu_strategy), (Some(MuStrategy::Adaptive), None));
        let a = args("bench --cold-mu-strategy monotone").unwrap();
        assert_eq!(a.cold_mu_strategy, Some(MuStrategy::Monotone));
        let a = args("simulate --shift classic --slot-order nearest-first").unwrap();
        assert_eq!((a.shift, a.slot_order), (Some(ShiftPolicy::Classic), Some(SlotOrder::NearestFirst)));
        // The defaults are the best measured; `--preset seed` is the seed's, and a flag beside
        // a preset wins.
        let choices = |a: &Args| (a.shift, a.slot_order, a.warm_step, a.cold_mu_strategy);
        let best = (Some(ShiftPolicy::HoldTail), Some(SlotOrder::Stable), Some(WarmStep::PerComponent), None);
        let seed = (Some(ShiftPolicy::Classic), Some(SlotOrder::NearestFirst), Some(WarmStep::Uniform), None);
        for cmd in ["simulate", "bench", "simulate --preset default", "bench --preset default"] {
            assert_eq!(choices(&args(cmd).unwrap()), best, "{cmd}");
        }
        for cmd in ["simulate --preset seed", "bench --preset seed"] {
            assert_eq!(choices(&args(cmd).unwrap()), seed, "{cmd}");
        }
        let a = args("simulate --preset seed --shift hold-tail --cold-mu-strategy adaptive").unwrap();
        assert_eq!(
            choices(&a),
            (
                Some(ShiftPolicy::HoldTail),
                Some(SlotOrder::NearestFirst),
                Some(WarmStep::Uniform),
                Some(MuStrategy::Adaptive)
            )
        );
        // `solve`: the preset's choices; `--mu-strategy` names the strategy of every solve.
        let settings = |cmd: &str| {
            let o = args(cmd).unwrap().solve_options();
            let s = o.apply(mpc_runtime::solver::Settings::for_problem::<mpc_generated::FetchSeed>());
            (s.mu_strategy, s.cold_mu_strategy, s.shift)
        };
        let solve = "solve --spec s.yaml --instance i.json";
        assert_eq!(settings(solve), (MuStrategy::Monotone, None, ShiftPolicy::HoldTail));
        assert_eq!(
            settings(&format!("{solve} --preset seed")),
            (MuStrategy::Monotone, None, ShiftPolicy::Classic)
        );
        assert_eq!(
            settings(&format!("{solve} --mu-strategy adaptive")),
            (MuStrategy::Adaptive, None, ShiftPolicy::HoldTail)
        );
        let a = args("completions zsh").unwrap();
        assert_eq!((a.command.as_str(), a.shell), ("completions", Some(Shell::Zsh)));
    }

    #[test]
    fn rejects_what_it_cannot_run() {
        let fails = |s: &str, what: &str| {
            let e = parse(s.split_whitespace()).err().unwrap_or_else(|| panic!("`{s}` was accepted"));
            assert_eq!(e.exit_code(), 2, "{s}: {e}");
            let e = e.to_string();
            assert!(e.contains(what), "`{s}`: `{what}` not in {e}");
        };
        fails("generate spec.yaml", "--out <FILE>");
        fails("solve --spec s.yaml", "--instance <FILE.json>");
        fails("solve --spec s.yaml --instance i.json --repeat x", "--repeat");
        fails("solve --spec s.yaml --instance i.json --backend fast", "`generated` or `generic`, not `fast`");
        fails("frobnicate s.yaml", "unrecognized subcommand 'frobnicate'");
        fails("solve --spec s.yaml --instance i.json --mu-strategy fast", "`monotone` or `adaptive`");
        fails("simulate --cold-mu-strategy fast", "`--cold-mu-strategy` is `monotone` or `adaptive`");
        fails(
            "solve --spec s.yaml --instance i.json --backend generic --mu-strategy adaptive",
            "generated backend",
        );
        fails("bench --mu-strategy adaptive", "--mu-strategy");
        fails("simulate --shift hold", "`--shift` is `classic` or `hold-tail`, not `hold`");
        fails("simulate --preset fast", "`--preset` is `default` or `seed`, not `fast`");
        fails("bench --warm-step clipped", "`--warm-step` is `uniform` or `per-component`, not `clipped`");
        fails("bench --slot-order sorted", "`--slot-order` is `nearest-first` or `stable`, not `sorted`");
        fails("solve --spec s.yaml --instance i.json --shift hold-tail", "--shift");
        fails("check a.yaml b.yaml", "unexpected argument 'b.yaml'");
        fails("check a.yaml --spec b.yaml", "cannot be used with");
        fails("check", "<SPEC>");
        fails("bench --horizons 20,x", "--horizons");
        fails("fk --state 0,0", "--spec <SPEC>");
        fails("fk --spec s.yaml --state", "--state");
        fails("simulate --scenario fly.yaml", "give it with `--spec SPEC`");
        for bad in ["1", "3..1", "0..1000", "a..b", "1..-2"] {
            fails(&format!("simulate --spec s.yaml --scenario f.yaml --seeds {bad}"), "`--seeds` is a range");
        }
        fails("simulate --seeds 1..8", "give `--scenario FILE.yaml`");
        let a = args("simulate --spec s.yaml --scenario a.yaml --scenario b.yaml --seeds 1..8").unwrap();
        assert_eq!((a.scenario_files.len(), a.seeds), (2, Some((1, 8))));
        // The reach scenario runs TIAGo's own spec: a --spec beside it was silently ignored.
        fails(
            "simulate --scenario reach --spec generated/specs/stretch.yaml",
            "cannot be used with `--spec`",
        );
        for bad in ["nan", "-1", "inf", "1.5", "-0.01", "x"] {
            fails(&format!("simulate --noise {bad}"), "--noise");
            fails(&format!("bench --noise {bad}"), "--noise");
        }
        for bad in ["0", "-1", "nan", "inf", "1e9", "1e20", "3600.5", "x"] {
            fails(&format!("simulate --duration {bad}"), "--duration");
        }
        for bad in ["0", "-1", "100001", "1e9", "x"] {
            fails(&format!("bench --steps {bad}"), "--steps");
        }
        fails("solve --spec s.yaml --instance i.json --repeat 100001", "--repeat");
        for bad in ["0", "1001", "99999999999", "x"] {
            fails(&format!("generate s.yaml -o m.rs --horizon {bad}"), "from 1 to 1000");
            fails(&format!("bench --horizons 20,{bad}"), "from 1 to 1000");
        }
        fails("simulate --out", "--out");
        for flag in ["--out", "--world", "--spec", "--urdf"] {
            let e = parse(["simulate", flag, ""]).expect_err("an empty path");
            assert_eq!(e.exit_code(), 2);
            assert!(e.to_string().contains("cannot be empty"), "{e}");
        }
        let e = parse(["generate", "s.yaml", "-o", ""]).expect_err("an empty path");
        assert!(e.to_string().contains("cannot be empty"), "{e}");
        for bad in [
            "--tol 0",
            "--tol -1",
            "--tol nan",
            "--tol inf",
            "--tol 5e-324",
            "--tol 1e-300",
            "--tol 2",
            "--max-iter 0",
            "--max-iter 1000001",
            "--max-iter 1000000000",
            "--max-iter -1",
            "--time-limit 0",
            "--time-limit -1",
            "--time-limit nan",
        ] {
            let flag = bad.split(' ').next().unwrap();
            fails(&format!("solve --spec s.yaml --instance i.json {bad}"), &format!("`{flag}` must be"));
        }
        let e = parse("solve --spec s.yaml --instance i.json --max-iter 1000001".split(' ')).unwrap_err();
        assert!(e.to_string().contains("from 1 to 1000000"), "{e}");
        let e = parse("solve --spec s.yaml --instance i.json --tol 5e-324".split(' ')).unwrap_err();
        assert!(e.to_string().contains("[1e-15, 1]"), "{e}");
        for ok in ["--max-iter 1000000", "--tol 1e-15", "--tol 1"] {
            assert!(parse(format!("solve --spec s.yaml --instance i.json {ok}").split(' ')).is_ok(), "{ok}");
        }
        for flag in ["--tol 1e-8", "--max-iter 5", "--time-limit 1"] {
            fails(&format!("simulate {flag}"), "unexpected argument");
            fails(&format!("check s.yaml {flag}"), "unexpected argument");
        }
        fails("solve --spec s.yaml --instance i.json --tl 1e-8", "'--tol', '--time-limit'");
        fails("bench --horizon 40", "'--horizons'");
        fails("fk --spec s.yaml --jsn", "'--json'");
        fails("chek s.yaml", "similar subcommand exists: 'check'");
    }

    #[test]
    fn help_and_version_are_not_errors() {
        for s in ["--help", "--version", "solve --help", "help solve", "-V"] {
            let e = parse(s.split_whitespace()).err().unwrap_or_else(|| panic!("`{s}` ran a command"));
            assert_eq!(e.exit_code(), 0, "{s}");
        }
        assert_eq!(parse(Vec::<String>::new()).err().map(|e| e.exit_code()), Some(2));
    }

    #[test]
    fn completions_name_every_command() {
        let bash = String::from_utf8(completions(Shell::Bash)).unwrap();
        for c in
            ["check", "generate", "solve", "simulate", "bench", "fk", "spheres", "--mu-strategy", "adaptive"]
        {
            assert!(bash.contains(c), "{c}");
        }
    }
}
