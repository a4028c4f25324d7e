//! `mpc`: check a whole-body MPC spec, generate its Rust module, solve an instance, run the
//! closed-loop demo, or compare the generated solver with the generic one.
//!
//! The CLI lives in its own crate because `solve`, `simulate` and `bench` link the problems that
//! `mpc-generated` compiles with `mpc-codegen` at build time; `mpc-codegen` cannot depend on them.
//!
//! It is a library with a thin binary (`src/main.rs`) so that the same command can be built
//! with more problems compiled in: for a spec that is not one of the reference problems,
//! `solve`, `simulate` and `bench` generate its module and a driver crate whose `main` is
//! [`main_with`] and the spec's problem ([`entry`]), build it once in a cache directory keyed
//! by the fingerprints (see [`driver`]), and hand the command line over to it.

mod args;
mod bench;
mod check;
mod cover;
pub mod driver;
mod fk;
mod geometry;
mod instance;
mod make_instance;
mod near;
mod out;
mod plan_clearance;
mod publish;
mod reach;
mod replay_model;
mod scenario;
mod self_pairs;
mod spheres;
mod trust;

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

use mpc_codegen::{Builder, Generated};
use mpc_generated::{FetchSafe, FetchSeed, FetchSeedN40, FetchSeedN80, Tiago, TiagoWb};
use mpc_runtime::Ocp;
use mpc_sim::{Run, SimConfig, SimError, Summary, World};

use args::Args;
use instance::{InstanceFile, SolutionFile};
use out::{outln, Progress};

/// Counts allocations, for `bench`'s allocations-per-solve column.
#[global_allocator]
static ALLOCATOR: mpc_runtime::alloc_count::CountingAllocator = mpc_runtime::alloc_count::CountingAllocator;

/// The reference specs, for the defaults of `simulate` and `bench`.
const SPECS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../generated/specs");

/// How a spec path is shown: the reference specs as `generated/specs/<file>`, others as given.
pub(crate) fn shown(spec: &Path) -> String {
    match (spec.strip_prefix(SPECS), spec.file_name()) {
        (Ok(_), Some(f)) => format!("generated/specs/{}", f.to_string_lossy()),
        _ => spec.display().to_string(),
    }
}

/// Set when the command failed on a usage error found only once its spec was loaded (a
/// `--duration` shorter than the spec's dt): the exit code is then 2, as for clap's own.
static USAGE: AtomicBool = AtomicBool::new(false);

/// The usage error `message` of subcommand `command`, as clap prints it; the exit code will be 2.
pub(crate) fn usage(command: &str, message: &str) -> String {
    USAGE.store(true, Ordering::Relaxed);
    args::usage_error(command, message).to_string().trim_end().to_string()
}

/// At most this many bytes are read from an instance file.
pub const MAX_INSTANCE_BYTES: u64 = 16 << 20;

/// Whether `a` and `b` are the same file: the same device and inode (hard and symbolic links
/// included), or the same canonical path. A path that does not exist is no file.
pub(crate) fn same_file(a: &Path, b: &Path) -> bool {
    let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) else { return false };
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if (ma.dev(), ma.ino()) == (mb.dev(), mb.ino()) {
            return true;
        }
    }
    let _ = (ma, mb);
    matches!((std::fs::canonicalize(a), std::fs::canonicalize(b)), (Ok(x), Ok(y)) if x == y)
}

/// An error unless every output is distinct from every input of the call.
pub(crate) fn not_an_input(outputs: &[PathBuf], inputs: &[PathBuf]) -> Result<(), String> {
    for out in outputs {
        if let Some(input) = inputs.iter().find(|i| same_file(out, i)) {
            return Err(format!(
                "error: `{}` is an input of this command (`{}`): refusing to write over it",
                out.display(),
                input.display()
            ));
        }
    }
    Ok(())
}

/// The files this call reads besides the spec's own inputs: `--urdf`, `--instance`, `--world`.
pub(crate) fn given_inputs(args: &Args) -> Vec<PathBuf> {
    [&args.spec, &args.urdf, &args.instance, &args.world]
        .into_iter()
        .flatten()
        .chain(&args.scenario_files)
        .cloned()
        .collect()
}

/// The problems compiled into this binary besides the reference ones (a driver's).
static EXTRA: OnceLock<Vec<Compiled>> = OnceLock::new();

/// The `mpc` command with the reference problems and `extra` compiled in: parses the process's
/// arguments and runs the command. A spec that matches none of them is built into a driver
/// (once, then cached) which runs the command instead ([`driver`]).
pub fn main_with(extra: Vec<Compiled>) -> ExitCode {
    let _ = EXTRA.set(extra);
    // An interrupted `mpc` removes its temporary files (publish).
    publish::on_signals();
    // Handed over unchanged to a driver, if one runs the command.
    let raw: Vec<OsString> = std::env::args_os().skip(1).collect();
    let args = match args::parse(raw.iter().cloned()) {
        Ok(a) => a,
        Err(e) => {
            // The help and the version on stdout (exit code 0), usage errors on stderr (2).
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    if let Some(shell) = args.shell {
        out::bytes(&args::completions(shell));
        return ExitCode::SUCCESS;
    }
    // The spec and the URDF are read whole: never a device or a FIFO (`/dev/zero` runs until
    // memory is exhausted, a FIFO blocks forever). A missing file is reported by the loader.
    for p in [&args.spec, &args.urdf].into_iter().flatten() {
        if std::fs::metadata(p).is_ok_and(|m| !m.is_file()) {
            crate::out::errln!("error: cannot read `{}`: not a regular file", p.display());
            return ExitCode::FAILURE;
        }
    }
    if args.command == "fk" {
        return fk::main(&args);
    }
    if args.command == "instance" {
        return make_instance::main(&args);
    }
    if args.command == "spheres" {
        return spheres::main(&args);
    }
    // A spec that no problem of this binary matches: its driver runs the command.
    match driver::needed(&args) {
        Ok(None) => {}
        Ok(Some(generated)) => return driver::hand_over(&generated, &raw),
        Err(e) => {
            crate::out::errln!("{e}");
            return ExitCode::FAILURE;
        }
    }
    let result = match args.command.as_str() {
        "generate" => load(&args, args.spec.as_deref()).and_then(|g| generate(&args, &g)),
        "solve" => load(&args, args.spec.as_deref()).and_then(|g| solve(&args, &g)),
        "simulate" => simulate(&args),
        "bench" => bench::run(&args),
        _ => load(&args, args.spec.as_deref()).map(|g| {
            // The spec's path as the user gave it.
            let given = args.spec.as_deref().map(|p| p.display().to_string()).unwrap_or_default();
            check::print_check(&g, &given)
        }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            crate::out::errln!("{e}");
            if USAGE.load(Ordering::Relaxed) {
                ExitCode::from(2)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}

/// Loads and generates `spec` in memory (with the `--urdf` and `--horizon` overrides).
fn load(args: &Args, spec: Option<&Path>) -> Result<Generated, String> {
    let spec = spec.ok_or("error: no spec")?;
    let mut builder = Builder::new().spec(spec).cargo_directives(false);
    if let Some(u) = &args.urdf {
        builder = builder.urdf(u);
    }
    if let Some(n) = args.horizon {
        // Horizon variants are compiled under `<robot>_n<N>` (see generated/build.rs).
        let stem = mpc_spec::load(spec).map(|p| p.name).unwrap_or_default();
        builder = builder.horizon(n).name(format!("{stem}_n{n}"));
    }
    builder.generate().map_err(|e| e.to_string())
}

fn generate(args: &Args, generated: &Generated) -> Result<(), String> {
    let out = args.out.as_ref().ok_or("error: no -o FILE")?;
    let mut inputs = generated.problem.inputs.clone();
    inputs.extend(given_inputs(args));
    not_an_input(std::slice::from_ref(out), &inputs)?;
    if std::fs::read(out).ok().as_deref() != Some(generated.source.as_bytes()) {
        publish::write_file(out, generated.source.as_bytes())?;
    }
    out::delivered();
    outln!(
        "wrote {} ({} lines, module `{}`, type `{}`) in {:.1} ms",
        out.display(),
        generated.stats.lines,
        generated.module,
        generated.type_name,
        (generated.load_time + generated.generate_time).as_secs_f64() * 1e3
    );
    Ok(())
}

/// A problem compiled into the `mpc` binary: its name, fingerprint and the commands' entry
/// points, made by [`entry`].
#[derive(Clone, Copy)]
pub struct Compiled {
    pub(crate) name: &'static str,
    pub(crate) fingerprint: u64,
    pub(crate) solve: fn(&InstanceFile, usize, &instance::SolveOptions) -> Result<SolutionFile, Vec<String>>,
    pub(crate) simulate: fn(&World, &SimConfig) -> Result<Run, SimError>,
    pub(crate) bench: bench::RowFn,
    pub(crate) scenario: fn(
        &Args,
        &mpc_sim::scenario::Scenario,
        &mpc_sim::scenario_run::Geometry,
    ) -> Result<scenario::Runs, String>,
}

/// The entry of problem `P`, whose generated module has this `FINGERPRINT`.
pub fn entry<P: Ocp>(fingerprint: u64) -> Compiled {
    Compiled {
        name: P::NAME,
        fingerprint,
        solve: instance::solve::<P>,
        simulate: simulate_shown::<P>,
        bench: bench::row::<P>,
        scenario: scenario::run::<P>,
    }
}

/// [`mpc_sim::simulate`], with its progress on a terminal.
fn simulate_shown<P: Ocp>(world: &World, config: &SimConfig) -> Result<Run, SimError> {
    let steps = (config.duration / P::DT).round() as usize;
    let mut progress = Progress::new(format!("simulate {}", P::NAME), steps);
    mpc_sim::simulate_observed::<P, _>(world, config, |step, _, _| progress.set(step + 1))
}

/// Every problem compiled into this binary: the reference ones, then a driver's.
pub(crate) fn compiled() -> Vec<Compiled> {
    let mut all = vec![
        entry::<FetchSeed>(mpc_generated::fetch_seed::FINGERPRINT),
        entry::<FetchSafe>(mpc_generated::fetch_safe::FINGERPRINT),
        entry::<Tiago>(mpc_generated::tiago::FINGERPRINT),
        entry::<FetchSeedN40>(mpc_generated::fetch_seed_n40::FINGERPRINT),
        entry::<FetchSeedN80>(mpc_generated::fetch_seed_n80::FINGERPRINT),
        // The whole-body spec, so that `bench --spec generated/specs/tiago_wb.yaml` (and `solve`)
        // need no driver build.
        entry::<TiagoWb>(mpc_generated::tiago_wb::FINGERPRINT),
    ];
    all.extend(EXTRA.get().into_iter().flatten().copied());
    all
}

/// The compiled problem whose generated code is exactly what `generated` holds.
pub(crate) fn find(generated: &Generated) -> Result<Compiled, String> {
    let all = compiled();
    let names: Vec<&str> = all.iter().map(|c| c.name).collect();
    let same_name = names.contains(&generated.problem.name.as_str());
    all.into_iter().find(|c| c.fingerprint == generated.stats.fingerprint).ok_or_else(|| {
        format!(
            "error: no compiled problem matches `{}`{}\n  = compiled into this binary: {}\n  = hint: `mpc` builds a driver for any spec (see `driver`); this is the driver itself, built from another version of the spec?",
            generated.problem.spec_path.display(),
            if same_name { " (one of that name is compiled, from a different spec: edited since the build?)" } else { "" },
            names.join(", ")
        )
    })
}

/// The instance of `solve`, read and checked against the spec's sizes, and its `-o` checked
/// (not an input): all of it before a solver is built or run.
///
/// # Errors
/// What is wrong, naming the file and the field.
pub(crate) fn solve_inputs(args: &Args, generated: &Generated) -> Result<InstanceFile, String> {
    let path = args.instance.as_ref().ok_or("error: no --instance")?;
    if let Some(out) = &args.out {
        let mut inputs = generated.problem.inputs.clone();
        inputs.extend(given_inputs(args));
        not_an_input(std::slice::from_ref(out), &inputs)?;
        if std::fs::metadata(out).is_ok_and(|m| !m.is_file()) {
            return Err(format!("error: cannot write `{}`: not a regular file", out.display()));
        }
    }
    let bytes = mpc_sim::files::read_capped(path, MAX_INSTANCE_BYTES)
        .map_err(|e| format!("error: cannot read `{}`: {e}", path.display()))?;
    let inst: InstanceFile = serde_json::from_slice(&bytes)
        .map_err(|e| format!("error: `{}` is not an instance file: {e}", path.display()))?;
    let dims = instance::Dims::of_sizes(&mpc_codegen::ocp::Sizes::of(&generated.problem));
    inst.flatten(dims).map_err(|errors| {
        errors.iter().map(|e| format!("error: {}: {e}", path.display())).collect::<Vec<_>>().join("\n")
    })?;
    Ok(inst)
}

/// Checks `--set NAME=VALUE` against the spec's run-time values: an unknown name gets the
/// nearest one and the list, a value out of its range the range (usage errors, exit code 2).
pub(crate) fn check_tuning(
    command: &str,
    set: &[(String, f64)],
    problem: &mpc_spec::Problem,
) -> Result<(), String> {
    let layout = mpc_codegen::ocp::tuning_layout(problem);
    for (name, value) in set {
        let Some(e) = layout.iter().find(|e| e.name == *name) else {
            let hint = near::nearest(name, layout.iter().map(|e| e.name.as_str()))
                .map_or(String::new(), |n| format!(" (did you mean `{n}`?)"));
            let names: Vec<&str> = layout.iter().map(|e| e.name.as_str()).collect();
            let list = if names.is_empty() { "none".into() } else { names.join(", ") };
            return Err(usage(
                command,
                &format!("`--set {name}`: the spec has no run-time value `{name}`{hint}; its values: {list}"),
            ));
        };
        if !e.kind.accepts(*value) {
            return Err(usage(
                command,
                &format!(
                    "`--set {name}={value}`: `{name}` must be {} (the spec's value: {})",
                    e.kind.range(),
                    e.default
                ),
            ));
        }
    }
    Ok(())
}

fn solve(args: &Args, generated: &Generated) -> Result<(), String> {
    let path = args.instance.as_ref().ok_or("error: no --instance")?;
    check_tuning("solve", &args.set, &generated.problem)?;
    let inst = solve_inputs(args, generated)?;
    let mut sol = match args.backend.as_deref() {
        Some("generic") => solve_generic(generated, &inst, args.repeat, &args.solve_options()),
        _ => (find(generated)?.solve)(&inst, args.repeat, &args.solve_options()),
    }
    .map_err(|errors| {
        errors.iter().map(|e| format!("error: {}: {e}", path.display())).collect::<Vec<_>>().join("\n")
    })?;
    let dims = instance::Dims::of_sizes(&mpc_codegen::ocp::Sizes::of(&generated.problem));
    if let Ok(flat) = inst.flatten(dims) {
        let x: Vec<f64> = sol.x.concat();
        // The obstacle points the instance gives, not the inactive padding.
        let given = instance::Dims { nobs: inst.obstacles.len().min(dims.nobs), ..dims };
        let points = &flat.obstacles[..given.nobs * (dims.n + 1) * dims.obs_dim];
        if let Some(c) = plan_clearance::of(&generated.problem, given, &x, points, &args.set) {
            sol.plan_clearance_min_m = Some(c.min_m);
            sol.plan_clearance_min_stage = Some(c.stage);
            sol.plan_clearance_min_body = Some(c.body);
            sol.cbf_clearance_min_m = Some(c.cbf_min_m);
        }
    }
    // The file first: a closed stdout (`| head -1`) must not lose it.
    if let Some(out) = &args.out {
        let json = serde_json::to_string_pretty(&sol)
            .map_err(|e| format!("error: cannot encode the solution: {e}"))?;
        publish::write_file(out, (json + "\n").as_bytes())?;
        out::delivered();
    }
    outln!(
        "{}: {} in {} iterations, objective {:.12e}, KKT primal {:.2e} dual {:.2e} compl {:.2e}, solve {:.1} us{}",
        sol.solver,
        sol.status,
        sol.iterations,
        sol.objective,
        sol.kkt.primal,
        sol.kkt.dual,
        sol.kkt.complementarity,
        sol.solve_time_s * 1e6,
        sol.solve_time_median_s
            .map(|m| format!(" (median of {} repeats {:.1} us)", args.repeat, m * 1e6))
            .unwrap_or_default()
    );
    if let Some(u0) = sol.u.first() {
        outln!("U[0] = {u0:?}");
    }
    if let Some(n) = sol.x0_outside.filter(|n| *n > 0) {
        outln!(
            "note: {n} state(s) of x0 outside their position bounds: their bounds were relaxed along the first stages to what their rate limits recover (`x0_outside`; docs/solver.md)"
        );
    }
    if let (Some(c), Some(k), Some(b), Some(cbf)) = (
        sol.plan_clearance_min_m,
        sol.plan_clearance_min_stage,
        &sol.plan_clearance_min_body,
        sol.cbf_clearance_min_m,
    ) {
        outln!("plan clearance: {c:.4} m at its closest (stage {k}, {b}); {cbf:.4} m over the CBF stages");
    }
    if let Some(out) = &args.out {
        outln!("wrote {}", out.display());
    }
    if sol.status == "converged" || sol.status == "acceptable" {
        Ok(())
    } else {
        Err(format!("the solve ended with status `{}`", sol.status))
    }
}

#[cfg(feature = "generic")]
fn solve_generic(
    generated: &Generated,
    inst: &InstanceFile,
    repeat: usize,
    options: &instance::SolveOptions,
) -> Result<SolutionFile, Vec<String>> {
    instance::solve_generic(&generated.problem, inst, repeat, options)
}

#[cfg(not(feature = "generic"))]
fn solve_generic(
    _: &Generated,
    _: &InstanceFile,
    _: usize,
    _: &instance::SolveOptions,
) -> Result<SolutionFile, Vec<String>> {
    Err(vec!["this binary was built without the `generic` feature".into()])
}

/// The simulation settings of a spec: d_safe and the voxel size come from it.
pub(crate) fn sim_config(args: &Args, problem: &mpc_spec::Problem) -> Result<SimConfig, String> {
    let obstacles = problem
        .obstacles
        .as_ref()
        .ok_or_else(|| format!("error: `{}` has no obstacles to simulate against", problem.name))?;
    check_tuning(&args.command, &args.set, problem)?;
    let mut config = SimConfig {
        d_safe: obstacles.d_safe,
        voxel_size: obstacles.voxel_size,
        tuning: args.set.clone(),
        ..SimConfig::default()
    };
    if let Some(s) = args.seed {
        config.seed = s;
    }
    if let Some(n) = args.noise {
        config.lidar.noise_std = n;
    }
    if let Some(p) = args.shift {
        config.shift = p;
    }
    if let Some(o) = args.slot_order {
        config.slot_order = o;
    }
    if let Some(w) = args.warm_step {
        config.warm_step = w;
    }
    config.cold_mu_strategy = args.cold_mu_strategy;
    if let Some(d) = args.duration {
        let dt = problem.dt;
        if d < dt || mpc_sim::run::steps_of(d, dt).is_err() {
            return Err(usage(
                &args.command,
                &format!(
                    "`--duration` must be at least one step of `{}` (dt = {dt} s) and at most {} steps, not `{d}`",
                    problem.name,
                    mpc_sim::run::MAX_STEPS
                ),
            ));
        }
        config.duration = d;
    }
    Ok(config)
}

pub(crate) fn world(args: &Args) -> Result<World, String> {
    match &args.world {
        Some(p) => World::load(p).map_err(|e| format!("error: {e}")),
        None => Ok(World::default_world()),
    }
}

/// Whether `rel` (relative to a `simulate --out` directory) is a file or directory that a
/// `simulate` run writes there: the summary, the plots of either demo, and the default run's
/// `fetch_seed/` with its own.
pub(crate) fn simulate_output(rel: &Path) -> bool {
    let file = |p: &Path| {
        p.to_str().is_some_and(|f| {
            f == "summary.json"
                || mpc_sim::plot::FILES.contains(&f)
                || mpc_sim::reach_plot::FILES.contains(&f)
                || mpc_sim::scenario_run::PLOT_FILES.contains(&f)
                || f == mpc_sim::scenario_run::PLAN_PLOT
                || f == mpc_sim::replay::FILE
        })
    };
    // A sweep's run directories: `<stem>-seed<k>`.
    let run_dir = |c: &std::ffi::OsStr| {
        c.to_str()
            .and_then(|c| c.rsplit_once("-seed"))
            .is_some_and(|(_, k)| !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()))
    };
    let mut parts = rel.components().map(|c| c.as_os_str());
    match (parts.next(), parts.next(), parts.next()) {
        (Some(f), None, None) => file(Path::new(f)) || f == "sweep.json" || f == "fetch_seed" || run_dir(f),
        (Some(d), Some(f), None) => (d == "fetch_seed" || run_dir(d)) && file(Path::new(f)),
        _ => false,
    }
}

/// What a simulate run prints once its files are in place.
struct Report {
    name: &'static str,
    spec: String,
    summary: Summary,
    plots: usize,
    dir: PathBuf,
}

fn simulate(args: &Args) -> Result<(), String> {
    if args.scenario.is_some() {
        return reach::simulate(args);
    }
    if !args.scenario_files.is_empty() {
        return scenario::simulate(args);
    }
    let world = world(args)?;
    let default_run = args.spec.is_none();
    let main_spec = args.spec.clone().unwrap_or_else(|| Path::new(SPECS).join("fetch_safe.yaml"));
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("docs/demo"));
    let mut specs = vec![(main_spec, PathBuf::new())];
    if default_run {
        // The seed-exact spec, reported next to the safe one.
        specs.push((Path::new(SPECS).join("fetch_seed.yaml"), PathBuf::from("fetch_seed")));
    }
    let mut runs = Vec::new();
    for (spec, rel) in &specs {
        let generated = load(args, Some(spec))?;
        let mut inputs = generated.problem.inputs.clone();
        inputs.extend(given_inputs(args));
        let outputs: Vec<PathBuf> = ["summary.json", mpc_sim::replay::FILE]
            .into_iter()
            .chain(mpc_sim::plot::FILES)
            .map(|f| out.join(rel).join(f))
            .collect();
        not_an_input(&outputs, &inputs)?;
        let compiled = find(&generated)?;
        let config = sim_config(args, &generated.problem)?;
        let robot = replay_model::robot(&generated.problem).map_err(|e| format!("error: {e}"))?;
        runs.push((spec, rel, compiled, config, robot));
    }
    // Every file goes into a stage that replaces `out` whole, once all are written.
    let stage = publish::StagedDir::new(&out, &simulate_output)?;
    let mut reports = Vec::new();
    for (spec, rel, compiled, config, robot) in runs {
        let run = (compiled.simulate)(&world, &config).map_err(|e| format!("error: {e}"))?;
        let summary = Summary::of(&run);
        let dir = stage.path().join(rel);
        summary.write_json(&dir).map_err(|e| format!("error: cannot write summary.json: {e}"))?;
        let plots = mpc_sim::plot::write_plots(&run, &dir).map_err(|e| format!("error: {}", e.0))?;
        let replay = mpc_sim::replay::Replay {
            title: format!("{}: {}", compiled.name, shown(spec)),
            robot,
            world: world.clone(),
            targets: Vec::new(),
            tracks: vec![mpc_sim::replay::from_runs::demo(&run)],
        };
        replay.write(&dir).map_err(|e| format!("error: cannot write {}: {e}", mpc_sim::replay::FILE))?;
        reports.push(Report {
            name: compiled.name,
            spec: shown(spec),
            summary,
            plots: plots.len(),
            dir: out.join(rel),
        });
    }
    stage.commit()?;
    out::delivered();
    for r in &reports {
        outln!("== {} ({})", r.name, r.spec);
        outln!("{}", r.summary);
        outln!("wrote {} and {} plots in {}", r.dir.join("summary.json").display(), r.plots, r.dir.display());
        outln!("replay: open {} in a browser", r.dir.join(mpc_sim::replay::FILE).display());
        outln!();
    }
    if let [a, b] = &reports[..] {
        compare_summaries(&a.summary, &b.summary);
    }
    Ok(())
}

/// The default run's table: the safe spec beside the seed's.
fn compare_summaries(a: &Summary, b: &Summary) {
    outln!("{:<28} {:>14} {:>14}", "", a.problem, b.problem);
    outln!("{:<28} {:>14.3} {:>14.3}", "min clearance (m)", a.clearance_min_m, b.clearance_min_m);
    outln!("{:<28} {:>14} {:>14}", "steps inside d_safe", a.steps_inside_d_safe, b.steps_inside_d_safe);
    let goal = |s: &Summary| s.goal_time_s.map_or("not reached".into(), |t| format!("{t:.1} s"));
    outln!("{:<28} {:>14} {:>14}", "goal reached", goal(a), goal(b));
    outln!(
        "{:<28} {:>14.3} {:>14.3}",
        "mean base error away (m)",
        a.mean_base_error_away_m,
        b.mean_base_error_away_m
    );
    outln!("{:<28} {:>14.3} {:>14.3}", "base RMS (m)", a.rms_base_position_m, b.rms_base_position_m);
    outln!(
        "{:<28} {:>14.3} {:>14.3}",
        "solve median (ms)",
        a.solve_time_median_s * 1e3,
        b.solve_time_median_s * 1e3
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_compiled_problem_has_a_distinct_fingerprint() {
        let p = compiled();
        for i in 0..p.len() {
            for j in 0..i {
                assert_ne!(p[i].fingerprint, p[j].fingerprint, "{} and {}", p[i].name, p[j].name);
            }
        }
    }

    #[test]
    fn the_reference_specs_match_their_compiled_problems() {
        let a = Args::default();
        for (spec, name) in
            [("fetch_seed.yaml", "fetch_seed"), ("fetch_safe.yaml", "fetch_safe"), ("tiago.yaml", "tiago")]
        {
            let g = load(&a, Some(&Path::new(SPECS).join(spec))).unwrap();
            assert_eq!(find(&g).map(|c| c.name), Ok(name));
        }
        let a = Args { horizon: Some(40), ..Args::default() };
        let g = load(&a, Some(&Path::new(SPECS).join("fetch_seed.yaml"))).unwrap();
        assert_eq!(find(&g).map(|c| c.name), Ok("fetch_seed_n40"));
        let a = Args { horizon: Some(30), ..Args::default() };
        let g = load(&a, Some(&Path::new(SPECS).join("fetch_seed.yaml"))).unwrap();
        assert!(find(&g).err().is_some_and(|e| e.contains("no compiled problem")));
    }
}
