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

mod bench;
mod check;
pub mod driver;
mod fk;
mod instance;
mod reach;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::OnceLock;

use mpc_codegen::{Builder, Generated};
use mpc_generated::{FetchSafe, FetchSeed, FetchSeedN40, FetchSeedN80, Tiago};
use mpc_runtime::solver::MuStrategy;
use mpc_runtime::Ocp;
use mpc_sim::{Run, SimConfig, SimError, Summary, World};

use instance::{InstanceFile, SolutionFile};

/// Counts allocations, for `bench`'s allocations-per-solve column.
#[global_allocator]
static ALLOCATOR: mpc_runtime::alloc_count::CountingAllocator = mpc_runtime::alloc_count::CountingAllocator;

const USAGE: &str = "usage:
  mpc check SPEC [--urdf URDF]              validate SPEC and print the resolved problem
  mpc generate SPEC -o FILE [--urdf URDF]   write the generated Rust module to FILE
  mpc solve --spec SPEC --instance FILE.json [-o OUT.json] [--repeat K] [--horizon N]
            [--backend generated|generic] [--mu-strategy monotone|adaptive]
            [--tol TOL] [--max-iter K] [--time-limit SECONDS]
                                            solve one instance; --repeat K solves it K more
                                            times and reports the median solve time;
                                            --mu-strategy: the generated solver's barrier
                                            strategy (default monotone; adaptive takes fewer
                                            Newton steps on one-shot solves); --tol,
                                            --max-iter, --time-limit: run-time solver settings
                                            (default: the spec's)
  mpc simulate [--spec SPEC] [--world WORLD.yaml] [--out DIR] [--seed S] [--noise SIGMA]
               [--duration SECONDS]         the closed-loop demo (default: the safe Fetch spec,
                                            reported next to the seed's; plots in docs/demo)
  mpc simulate --scenario reach [--world WORLD.yaml] [--out DIR] [--seed S] [--noise SIGMA]
               [--duration SECONDS]         TIAGo's whole-body reach past a table and a shelf,
                                            against drive-then-reach (summary.json in docs/reach)
  mpc bench [--spec SPEC] [--steps K] [--horizons 20,40,80] [--tol TOL] [--max-iter K]
            [--time-limit SECONDS]          generated vs generic solver on the same closed loop
                                            (default: the seed's spec at N = 20, 40, 80; a
                                            spec's own N otherwise)

Any valid spec works with solve, simulate and bench: a spec that is not compiled into this
binary is generated and built once (release, with cargo) into a driver in the cache directory
($MPC_CACHE_DIR, else ~/.cache/wbmpc), which later calls reuse.
  mpc fk --spec SPEC --state v1,v2,... [--json] [--urdf URDF]
                                            map-frame poses of the spec's end-effector and
                                            sphere links at one state (NX values)";

/// The reference specs, for the defaults of `simulate` and `bench`.
const SPECS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../generated/specs");

/// How a spec path is shown: the reference specs as `generated/specs/<file>`, others as given.
pub(crate) fn shown(spec: &Path) -> String {
    match (spec.strip_prefix(SPECS), spec.file_name()) {
        (Ok(_), Some(f)) => format!("generated/specs/{}", f.to_string_lossy()),
        _ => spec.display().to_string(),
    }
}

#[derive(Debug, Default)]
struct Args {
    command: String,
    spec: Option<PathBuf>,
    out: Option<PathBuf>,
    urdf: Option<PathBuf>,
    instance: Option<PathBuf>,
    world: Option<PathBuf>,
    repeat: usize,
    horizon: Option<usize>,
    backend: Option<String>,
    mu_strategy: Option<MuStrategy>,
    seed: Option<u64>,
    noise: Option<f64>,
    duration: Option<f64>,
    steps: Option<usize>,
    horizons: Option<Vec<usize>>,
    state: Option<String>,
    json: bool,
    scenario: Option<String>,
    tol: Option<f64>,
    max_iter: Option<usize>,
    time_limit: Option<f64>,
}

impl Args {
    /// The run-time solver settings given on the command line.
    pub(crate) fn solve_options(&self) -> instance::SolveOptions {
        instance::SolveOptions {
            mu_strategy: self.mu_strategy.unwrap_or_default(),
            tolerance: self.tol,
            max_iterations: self.max_iter,
            time_limit: self.time_limit,
        }
    }
}

fn parse(mut it: impl Iterator<Item = String>) -> Result<Args, String> {
    let command = it.next().ok_or("no command given")?;
    if !["check", "generate", "solve", "simulate", "bench", "fk"].contains(&command.as_str()) {
        return Err(format!("unknown command `{command}`"));
    }
    let mut a = Args { command, ..Args::default() };
    fn value<T: std::str::FromStr>(v: Option<String>, flag: &str, what: &str) -> Result<T, String> {
        let v = v.ok_or(format!("`{flag}` needs {what}"))?;
        v.parse().map_err(|_| format!("`{flag}` needs {what}, found `{v}`"))
    }
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "-o" | "--out" => a.out = Some(value(it.next(), "-o", "a path")?),
            "--urdf" => a.urdf = Some(value(it.next(), "--urdf", "a file")?),
            "--spec" => a.spec = Some(value(it.next(), "--spec", "a file")?),
            "--instance" => a.instance = Some(value(it.next(), "--instance", "a file")?),
            "--world" => a.world = Some(value(it.next(), "--world", "a file")?),
            "--repeat" => a.repeat = value(it.next(), "--repeat", "a whole number")?,
            "--horizon" => a.horizon = Some(value(it.next(), "--horizon", "a whole number")?),
            "--backend" => a.backend = Some(value(it.next(), "--backend", "generated or generic")?),
            "--mu-strategy" => {
                let v: String = value(it.next(), "--mu-strategy", "monotone or adaptive")?;
                a.mu_strategy = Some(match v.as_str() {
                    "monotone" => MuStrategy::Monotone,
                    "adaptive" => MuStrategy::Adaptive,
                    _ => return Err(format!("`--mu-strategy` is `monotone` or `adaptive`, not `{v}`")),
                });
            }
            "--seed" => a.seed = Some(value(it.next(), "--seed", "a whole number")?),
            "--noise" => a.noise = Some(value(it.next(), "--noise", "a number (m)")?),
            "--duration" => a.duration = Some(value(it.next(), "--duration", "a number (s)")?),
            "--steps" => a.steps = Some(value(it.next(), "--steps", "a whole number")?),
            "--state" => a.state = Some(value(it.next(), "--state", "a list like 0,0,0.5")?),
            "--json" => a.json = true,
            "--tol" => {
                let t: f64 = value(it.next(), "--tol", "a tolerance like 1e-8")?;
                if !(t > 0.0 && t.is_finite()) {
                    return Err(format!("`--tol` must be positive and finite, not `{t}`"));
                }
                a.tol = Some(t);
            }
            "--max-iter" => {
                let m: usize = value(it.next(), "--max-iter", "a whole number")?;
                if m == 0 {
                    return Err("`--max-iter` must be at least 1".into());
                }
                a.max_iter = Some(m);
            }
            "--time-limit" => {
                let t: f64 = value(it.next(), "--time-limit", "a number of seconds (or inf)")?;
                if t.is_nan() || t <= 0.0 {
                    return Err(format!("`--time-limit` must be positive (s), not `{t}`"));
                }
                a.time_limit = Some(t);
            }
            "--scenario" => {
                let v: String = value(it.next(), "--scenario", "reach")?;
                if v != "reach" {
                    return Err(format!("`--scenario` is `reach` (the whole-body reach demo), not `{v}`"));
                }
                a.scenario = Some(v);
            }
            "--horizons" => {
                let v: String = value(it.next(), "--horizons", "a list like 20,40,80")?;
                let list: Result<Vec<usize>, _> = v.split(',').map(str::parse).collect();
                a.horizons =
                    Some(list.map_err(|_| format!("`--horizons` needs a list like 20,40,80, found `{v}`"))?);
            }
            s if s.starts_with('-') => return Err(format!("unknown option `{s}`")),
            s if a.spec.is_none() && (a.command == "check" || a.command == "generate") => {
                a.spec = Some(PathBuf::from(s))
            }
            s => return Err(format!("unexpected argument `{s}`")),
        }
    }
    match a.command.as_str() {
        "check" | "generate" | "solve" | "fk" if a.spec.is_none() => return Err("no SPEC given".into()),
        "generate" if a.out.is_none() => return Err("`generate` needs `-o FILE`".into()),
        "solve" if a.instance.is_none() => return Err("`solve` needs `--instance FILE.json`".into()),
        _ => {}
    }
    if let Some(b) = &a.backend {
        if b != "generated" && b != "generic" {
            return Err(format!("`--backend` is `generated` or `generic`, not `{b}`"));
        }
    }
    if a.mu_strategy.is_some() && (a.command != "solve" || a.backend.as_deref() == Some("generic")) {
        return Err("`--mu-strategy` applies to `solve` with the generated backend".into());
    }
    if (a.tol.is_some() || a.max_iter.is_some() || a.time_limit.is_some())
        && a.command != "solve"
        && a.command != "bench"
    {
        return Err("`--tol`, `--max-iter` and `--time-limit` apply to `solve` and `bench`".into());
    }
    Ok(a)
}

/// The problems compiled into this binary besides the reference ones (a driver's).
static EXTRA: OnceLock<Vec<Compiled>> = OnceLock::new();

/// The `mpc` command with the reference problems and `extra` compiled in: parses the process's
/// arguments and runs the command. A spec that matches none of them is built into a driver
/// (once, then cached) which runs the command instead ([`driver`]).
pub fn main_with(extra: Vec<Compiled>) -> ExitCode {
    let _ = EXTRA.set(extra);
    let raw: Vec<String> = std::env::args().skip(1).collect();
    if raw.is_empty() || raw.iter().any(|a| a == "-h" || a == "--help") {
        println!("{USAGE}");
        return if raw.is_empty() { ExitCode::from(2) } else { ExitCode::SUCCESS };
    }
    let args = match parse(raw.clone().into_iter()) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    if args.command == "fk" {
        return fk::main(&args);
    }
    // A spec that no problem of this binary matches: its driver runs the command.
    match driver::needed(&args) {
        Ok(None) => {}
        Ok(Some(generated)) => return driver::hand_over(&generated, &raw),
        Err(e) => {
            eprintln!("{e}");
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
            eprintln!("{e}");
            ExitCode::FAILURE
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
    mpc_codegen::write_if_changed(out, &generated.source).map_err(|e| e.to_string())?;
    println!(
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
    pub(crate) bench: fn(
        &World,
        &SimConfig,
        Option<&mpc_spec::Problem>,
        &instance::SolveOptions,
    ) -> Result<bench::Row, String>,
}

/// The entry of problem `P`, whose generated module has this `FINGERPRINT`.
pub fn entry<P: Ocp>(fingerprint: u64) -> Compiled {
    Compiled {
        name: P::NAME,
        fingerprint,
        solve: instance::solve::<P>,
        simulate: mpc_sim::simulate::<P>,
        bench: bench::row::<P>,
    }
}

/// Every problem compiled into this binary: the reference ones, then a driver's.
pub(crate) fn compiled() -> Vec<Compiled> {
    let mut all = vec![
        entry::<FetchSeed>(mpc_generated::fetch_seed::FINGERPRINT),
        entry::<FetchSafe>(mpc_generated::fetch_safe::FINGERPRINT),
        entry::<Tiago>(mpc_generated::tiago::FINGERPRINT),
        entry::<FetchSeedN40>(mpc_generated::fetch_seed_n40::FINGERPRINT),
        entry::<FetchSeedN80>(mpc_generated::fetch_seed_n80::FINGERPRINT),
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

fn solve(args: &Args, generated: &Generated) -> Result<(), String> {
    let path = args.instance.as_ref().ok_or("error: no --instance")?;
    let text =
        std::fs::read_to_string(path).map_err(|e| format!("error: cannot read `{}`: {e}", path.display()))?;
    let inst: InstanceFile = serde_json::from_str(&text)
        .map_err(|e| format!("error: `{}` is not an instance file: {e}", path.display()))?;
    let sol = match args.backend.as_deref() {
        Some("generic") => solve_generic(generated, &inst, args.repeat, &args.solve_options()),
        _ => (find(generated)?.solve)(&inst, args.repeat, &args.solve_options()),
    }
    .map_err(|errors| {
        errors.iter().map(|e| format!("error: {}: {e}", path.display())).collect::<Vec<_>>().join("\n")
    })?;
    println!(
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
        println!("U[0] = {u0:?}");
    }
    if let Some(out) = &args.out {
        let json = serde_json::to_string_pretty(&sol)
            .map_err(|e| format!("error: cannot encode the solution: {e}"))?;
        std::fs::write(out, json + "\n")
            .map_err(|e| format!("error: cannot write `{}`: {e}", out.display()))?;
        println!("wrote {}", out.display());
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
    let mut config =
        SimConfig { d_safe: obstacles.d_safe, voxel_size: obstacles.voxel_size, ..SimConfig::default() };
    if let Some(s) = args.seed {
        config.seed = s;
    }
    if let Some(n) = args.noise {
        config.lidar.noise_std = n;
    }
    if let Some(d) = args.duration {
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

fn simulate(args: &Args) -> Result<(), String> {
    if args.scenario.is_some() {
        return reach::simulate(args);
    }
    let world = world(args)?;
    let default_run = args.spec.is_none();
    let main_spec = args.spec.clone().unwrap_or_else(|| Path::new(SPECS).join("fetch_safe.yaml"));
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("docs/demo"));
    let mut specs = vec![(main_spec, out.clone())];
    if default_run {
        // The seed-exact spec, reported next to the safe one.
        specs.push((Path::new(SPECS).join("fetch_seed.yaml"), out.join("fetch_seed")));
    }
    let mut summaries = Vec::new();
    for (spec, dir) in &specs {
        let generated = load(args, Some(spec))?;
        let compiled = find(&generated)?;
        let config = sim_config(args, &generated.problem)?;
        let run = (compiled.simulate)(&world, &config).map_err(|e| format!("error: {e}"))?;
        let summary = Summary::of(&run);
        println!("== {} ({})", compiled.name, shown(spec));
        println!("{summary}");
        let json = summary.write_json(dir).map_err(|e| format!("error: cannot write summary.json: {e}"))?;
        let plots = mpc_sim::plot::write_plots(&run, dir).map_err(|e| format!("error: {}", e.0))?;
        println!("wrote {} and {} plots in {}", json.display(), plots.len(), dir.display());
        println!();
        summaries.push(summary);
    }
    if summaries.len() == 2 {
        let (a, b) = (&summaries[0], &summaries[1]);
        println!("{:<28} {:>14} {:>14}", "", a.problem, b.problem);
        println!("{:<28} {:>14.3} {:>14.3}", "min clearance (m)", a.clearance_min_m, b.clearance_min_m);
        println!("{:<28} {:>14} {:>14}", "steps inside d_safe", a.steps_inside_d_safe, b.steps_inside_d_safe);
        let goal = |s: &Summary| s.goal_time_s.map_or("not reached".into(), |t| format!("{t:.1} s"));
        println!("{:<28} {:>14} {:>14}", "goal reached", goal(a), goal(b));
        println!(
            "{:<28} {:>14.3} {:>14.3}",
            "mean base error away (m)", a.mean_base_error_away_m, b.mean_base_error_away_m
        );
        println!("{:<28} {:>14.3} {:>14.3}", "base RMS (m)", a.rms_base_position_m, b.rms_base_position_m);
        println!(
            "{:<28} {:>14.3} {:>14.3}",
            "solve median (ms)",
            a.solve_time_median_s * 1e3,
            b.solve_time_median_s * 1e3
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Result<Args, String> {
        parse(s.split_whitespace().map(String::from))
    }

    #[test]
    fn parses_the_commands() {
        let a = args("check spec.yaml --urdf r.urdf").unwrap();
        assert_eq!(
            (a.command.as_str(), a.spec.unwrap(), a.urdf.unwrap()),
            ("check", "spec.yaml".into(), "r.urdf".into())
        );
        let a = args("generate spec.yaml -o out.rs").unwrap();
        assert_eq!(a.out.unwrap(), PathBuf::from("out.rs"));
        let a =
            args("solve --spec s.yaml --instance i.json --repeat 20 -o o.json --backend generic").unwrap();
        assert_eq!(
            (a.repeat, a.instance.unwrap(), a.backend.unwrap()),
            (20, "i.json".into(), "generic".into())
        );
        let a = args("simulate").unwrap();
        assert!(a.spec.is_none());
        let a = args("bench --horizons 20,40 --steps 30").unwrap();
        assert_eq!((a.horizons.unwrap(), a.steps), (vec![20, 40], Some(30)));
        let a = args("fk --spec s.yaml --state 0,-1.5,2 --json").unwrap();
        assert_eq!((a.state.as_deref(), a.json), (Some("0,-1.5,2"), true));
        let a = args("solve --spec s.yaml --instance i.json --mu-strategy adaptive").unwrap();
        assert_eq!(a.mu_strategy, Some(MuStrategy::Adaptive));
        let a = args("solve --spec s.yaml --instance i.json --tol 1e-10 --max-iter 200 --time-limit inf")
            .unwrap();
        let o = a.solve_options();
        assert_eq!(
            (o.tolerance, o.max_iterations, o.time_limit),
            (Some(1e-10), Some(200), Some(f64::INFINITY))
        );
        let s = o.apply(mpc_runtime::solver::Settings::for_problem::<FetchSeed>());
        assert_eq!((s.tolerance, s.warm_mu_init, s.max_iterations), (1e-10, 1e-10 / 10.0, 200));
        assert!(s.validate().is_ok());
        let a = args("bench --tol 1e-8").unwrap();
        assert_eq!(a.tol, Some(1e-8));
    }

    #[test]
    fn rejects_what_it_cannot_run() {
        assert!(args("generate spec.yaml").unwrap_err().contains("-o FILE"));
        assert!(args("solve --spec s.yaml").unwrap_err().contains("--instance"));
        assert!(args("solve --spec s.yaml --instance i.json --repeat x")
            .unwrap_err()
            .contains("whole number"));
        assert!(args("solve --spec s.yaml --instance i.json --backend fast")
            .unwrap_err()
            .contains("generic"));
        assert!(args("frobnicate s.yaml").unwrap_err().contains("unknown command"));
        assert!(args("solve --spec s.yaml --instance i.json --mu-strategy fast")
            .unwrap_err()
            .contains("`monotone` or `adaptive`"));
        assert!(args("solve --spec s.yaml --instance i.json --backend generic --mu-strategy adaptive")
            .unwrap_err()
            .contains("generated backend"));
        assert!(args("check a.yaml b.yaml").unwrap_err().contains("unexpected"));
        assert!(args("bench --horizons 20,x").unwrap_err().contains("list"));
        assert!(args("fk --state 0,0").unwrap_err().contains("SPEC"));
        assert!(args("fk --spec s.yaml --state").unwrap_err().contains("--state"));
        for bad in [
            "--tol 0",
            "--tol -1",
            "--tol nan",
            "--tol inf",
            "--max-iter 0",
            "--time-limit 0",
            "--time-limit nan",
        ] {
            let e = args(&format!("solve --spec s.yaml --instance i.json {bad}")).unwrap_err();
            assert!(e.contains(bad.split(' ').next().unwrap()), "{bad}: {e}");
        }
        assert!(args("simulate --tol 1e-8").unwrap_err().contains("apply to `solve` and `bench`"));
    }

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
