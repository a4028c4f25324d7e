//! The instruction-count gate's workloads (`tools/instructions.sh`, docs/benchmarks.md): the
//! solver with its default settings (`Settings::for_problem`, only `time_limit` infinite, so
//! nothing depends on the clock) in three closed loops, every run the same instructions. Only
//! `Solver::solve` is counted, every cycle (`shift`, about 2,200 instructions a cycle on
//! tiago_wb, is not):
//!
//! - `fetch_seed`, `fetch_safe`: the demo's closed loop as `mpc bench --horizons 20 --steps 150`
//!   runs it (`mpc_sim::simulate_observed` in the default world, LIDAR and voxel pipeline, the
//!   spec's d_safe and voxel size, [`FETCH_CYCLES`] cycles): the simulator's solver drives the
//!   plant and, as `mpc bench` does, a second solver solves every cycle's instance, warm-started
//!   from its own previous solution; only that second solver's `solve` runs inside
//!   [`measured`], the part callgrind counts (`--toggle-collect='*measured*'`). The simulator's
//!   solver gets the same settings, so both take the same Newton steps (checked every cycle);
//! - `tiago_wb`: the whole-body run of the reach scenario as `mpc simulate --scenario reach`
//!   runs it (`mpc_sim::reach::run_reach` in `Mode::WholeBody`, the scenario's world and
//!   depth camera, [`REACH_CYCLES`] cycles). The loop owns its solver and has no observer, so
//!   callgrind counts the solver's own entry point instead
//!   (`--toggle-collect='*Solver<*>::solve'`). That needs `solve` to be a function of its own in
//!   this binary, called from the loop: were it inlined there, callgrind would count nothing, and
//!   `tools/instructions.sh` fails on a count of 0.
//!
//! Each prints `LOOP: CYCLES cycles, NEWTON Newton steps`. `compare BASELINE NOW` compares two
//! records (`mpc_tests::instructions`) and exits 1 when a gated figure rose more than 3%.

use std::path::Path;
use std::process::ExitCode;

use mpc_generated::{FetchSafe, FetchSeed, TiagoWb};
use mpc_runtime::solver::{Params, Report, Settings, Solver, WarmStart};
use mpc_runtime::Ocp;
use mpc_sim::reach::{run_reach, Kinematics, Mode, ReachConfig, REACH_WORLD_YAML};
use mpc_sim::{SimConfig, World};
use mpc_tests::instructions::{compare, Record, MARGIN};

/// Closed-loop cycles of the demo's loops: `mpc bench --steps 150`.
const FETCH_CYCLES: usize = 150;
/// Closed-loop cycles of the reach loop: the scenario's 150 (`ReachConfig::tiago`).
const REACH_CYCLES: usize = 150;

/// TIAGo's geometry as `mpc simulate --scenario reach` gives it (`cli/src/reach.rs`): the
/// spec's spheres and margin, d_safe 0.35 m, the base's radius 0.27 m.
const TIAGO: Kinematics = mpc_sim::kinematics!(mpc_generated::tiago_wb, d_safe: 0.35, base_radius: 0.27);

/// The part callgrind counts (`--toggle-collect='*measured*'`).
#[inline(never)]
fn measured<R>(f: impl FnOnce() -> R) -> R {
    std::hint::black_box(f())
}

/// The solver's defaults, without the wall-clock limit.
fn untimed<P: Ocp>() -> Settings {
    let mut s = Settings::for_problem::<P>();
    s.time_limit = f64::INFINITY;
    s
}

/// The demo's closed loop of `P` (see the module docs): cycles and Newton steps.
fn demo_loop<P: Ocp>(spec: &str) -> Result<(usize, usize), String> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../generated/specs").join(spec);
    let problem = mpc_spec::load(&path).map_err(|r| r.to_string())?;
    let obstacles = problem.obstacles.as_ref().ok_or("the spec has no obstacles")?;
    let settings = untimed::<P>();
    // `mpc bench`'s configuration without flags (cli's `sim_config`), with the simulator's
    // solver on the same settings as the measured one.
    let config = SimConfig {
        d_safe: obstacles.d_safe,
        voxel_size: obstacles.voxel_size,
        duration: FETCH_CYCLES as f64 * P::DT,
        mu_strategy: settings.mu_strategy,
        cold_mu_strategy: settings.cold_mu_strategy,
        shift: settings.shift,
        warm_step: settings.warm_step,
        ..SimConfig::default()
    };
    let mut solver = Solver::<P>::new(settings).map_err(|e| e.to_string())?;
    let (mut cycles, mut newton, mut differ) = (0, 0, Vec::new());
    let mut observe = |k: usize, params: &Params<'_>, sim: &Report| {
        let warm = if k == 0 { WarmStart::Cold } else { WarmStart::Previous };
        let report = measured(|| solver.solve(params, warm));
        solver.shift();
        if report.iterations != sim.iterations {
            differ.push(k);
        }
        cycles += 1;
        newton += report.iterations;
    };
    mpc_sim::simulate_observed::<P, _>(&World::default_world(), &config, &mut observe)
        .map_err(|e| e.to_string())?;
    if !differ.is_empty() {
        return Err(format!(
            "the measured solver and the simulator's differ in Newton steps at cycles {differ:?}"
        ));
    }
    Ok((cycles, newton))
}

/// The whole-body run of the reach scenario (see the module docs): cycles and Newton steps.
fn reach_loop() -> Result<(usize, usize), String> {
    let world = World::from_yaml(REACH_WORLD_YAML).map_err(|e| e.to_string())?;
    let config = ReachConfig { steps: REACH_CYCLES, ..ReachConfig::tiago() };
    let run = run_reach::<TiagoWb>(&world, &TIAGO, &config, Mode::WholeBody, untimed::<TiagoWb>())?;
    Ok((run.steps.len(), run.steps.iter().map(|s| s.iterations).sum()))
}

fn compare_files(baseline: &str, now: &str) -> Result<bool, String> {
    let read = |p: &str| {
        let text = std::fs::read_to_string(p).map_err(|e| format!("{p}: {e}"))?;
        Record::parse(&text).map_err(|e| format!("{p}: {e}"))
    };
    let comparison = compare(&read(baseline)?, &read(now)?)?;
    print!("{}", comparison.table());
    if comparison.fell() {
        println!(
            "a gated figure fell more than {:.0}% below the baseline: if the change is meant, record it with tools/instructions.sh --update",
            MARGIN * 100.0
        );
    }
    if comparison.rose() {
        println!(
            "a gated figure rose more than {:.0}% above the baseline: find why (callgrind_annotate), or, if the change is meant, record it with tools/instructions.sh --update and say why in the commit",
            MARGIN * 100.0
        );
    }
    Ok(!comparison.rose())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let which = args.first().map_or("", String::as_str);
    let counted = match which {
        "fetch_seed" => demo_loop::<FetchSeed>("fetch_seed.yaml"),
        "fetch_safe" => demo_loop::<FetchSafe>("fetch_safe.yaml"),
        "tiago_wb" => reach_loop(),
        "compare" if args.len() == 3 => {
            return match compare_files(&args[1], &args[2]) {
                Ok(true) => ExitCode::SUCCESS,
                Ok(false) => ExitCode::FAILURE,
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(2)
                }
            };
        }
        _ => {
            eprintln!("usage: callgrind_loops fetch_seed|fetch_safe|tiago_wb | compare BASELINE NOW");
            return ExitCode::from(2);
        }
    };
    match counted {
        Ok((cycles, newton)) => {
            println!("{which}: {cycles} cycles, {newton} Newton steps");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {which}: {e}");
            ExitCode::from(2)
        }
    }
}
