//! `mpc simulate --scenario reach`: the whole-body reach scenario (`mpc_sim::reach`) on TIAGo's
//! whole-body spec (`generated/specs/tiago_wb.yaml`), whole-body and drive-then-reach in one
//! run, `summary.json` and the plots (`mpc_sim::reach_plot`) into `--out` (default
//! `docs/reach`).

use std::path::PathBuf;

use mpc_generated::TiagoWb;
use mpc_runtime::solver::Settings;
use mpc_runtime::Ocp;
use mpc_sim::reach::{compare, Kinematics, ReachConfig, REACH_WORLD_YAML};
use mpc_sim::World;

use crate::out::{outln, Progress};
use crate::publish::StagedDir;
use crate::Args;

/// TIAGo's geometry: the spec's spheres and margin, its d_safe (0.35 m), the base's radius
/// (0.27 m, TIAGo's footprint).
const TIAGO: Kinematics = mpc_sim::kinematics!(mpc_generated::tiago_wb, d_safe: 0.35, base_radius: 0.27);

/// Runs the scenario as `args` asks (`--world`, `--seed`, `--noise` for the camera,
/// `--duration`, `--shift`, `--slot-order`, `--warm-step`, `--out`) and writes `summary.json`.
pub(crate) fn simulate(args: &Args) -> Result<(), String> {
    let world = match &args.world {
        Some(p) => World::load(p).map_err(|e| format!("error: {e}"))?,
        None => World::from_yaml(REACH_WORLD_YAML).map_err(|e| format!("error: {e}"))?,
    };
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("docs/reach"));
    let outputs: Vec<PathBuf> = ["summary.json", mpc_sim::replay::FILE]
        .into_iter()
        .chain(mpc_sim::reach_plot::FILES)
        .map(|f| out.join(f))
        .collect();
    crate::not_an_input(&outputs, &crate::given_inputs(args))?;
    // Refused now (a directory of the user's own files) rather than after the run.
    drop(StagedDir::new(&out, &crate::simulate_output)?);
    // The page draws TIAGo from the spec the module was generated from.
    let spec = std::path::Path::new(crate::SPECS).join("tiago_wb.yaml");
    let problem = mpc_spec::load(&spec).map_err(|r| r.to_string())?;
    let robot = crate::replay_model::robot(&problem).map_err(|e| format!("error: {e}"))?;
    crate::check_tuning("simulate", &args.set, &problem)?;
    let mut config = ReachConfig { tuning: args.set.clone(), ..ReachConfig::tiago() };
    if let Some(s) = args.seed {
        config.seed = s;
    }
    if let Some(n) = args.noise {
        if !(n.is_finite() && n >= 0.0) {
            return Err(format!("error: `--noise` must be a finite number >= 0, not {n}"));
        }
        config.camera.noise_std = n;
    }
    if let Some(d) = args.duration {
        let steps = d / TiagoWb::DT;
        if d < TiagoWb::DT || !(steps.is_finite() && (1.0..=mpc_sim::run::MAX_STEPS as f64).contains(&steps))
        {
            return Err(crate::usage(
                "simulate",
                &format!(
                    "`--duration` must give 1 to {} steps of {} s, not `{d}`",
                    mpc_sim::run::MAX_STEPS,
                    TiagoWb::DT
                ),
            ));
        }
        config.steps = steps.round() as usize;
    }
    if let Some(o) = args.slot_order {
        config.slot_order = o;
    }
    let mut settings = Settings::for_problem::<TiagoWb>();
    if let Some(p) = args.shift {
        settings.shift = p;
    }
    if let Some(w) = args.warm_step {
        settings.warm_step = w;
    }
    settings.cold_mu_strategy = args.cold_mu_strategy;
    let progress = Progress::note(format!(
        "simulate --scenario reach: {} steps whole-body, then {} drive-then-reach",
        config.steps, config.steps
    ));
    let (wb, seq, summary) =
        compare::<TiagoWb>(&world, &TIAGO, &config, settings).map_err(|e| format!("error: {e}"))?;
    drop(progress);
    // Every file goes into a stage that replaces `out` whole, once all are written.
    let stage = StagedDir::new(&out, &crate::simulate_output)?;
    summary.write_json(stage.path()).map_err(|e| format!("error: cannot write summary.json: {e}"))?;
    let plots =
        mpc_sim::reach_plot::write_plots(stage.path(), &world, &config, &wb, &seq, TIAGO.radii, TIAGO.margin)
            .map_err(|e| format!("error: {e}"))?;
    let mut x0 = vec![0.0; 3];
    x0.extend(&config.home);
    let replay = mpc_sim::replay::Replay {
        title: format!("{}: reach, whole-body and drive-then-reach", TiagoWb::NAME),
        robot,
        world: world.clone(),
        targets: vec![config.target],
        tracks: vec![
            mpc_sim::replay::from_runs::reach(&wb, &TIAGO, &x0),
            mpc_sim::replay::from_runs::reach(&seq, &TIAGO, &x0),
        ],
    };
    replay.write(stage.path()).map_err(|e| format!("error: cannot write {}: {e}", mpc_sim::replay::FILE))?;
    stage.commit()?;
    crate::out::delivered();
    outln!("{summary}");
    outln!("wrote {} and {} plots in {}", out.join("summary.json").display(), plots.len(), out.display());
    outln!("replay: open {} in a browser", out.join(mpc_sim::replay::FILE).display());
    Ok(())
}
