//! The default demo with the seed's spec and the candidate safe specs side by side:
//! `cargo run --release -p mpc-sim --example compare [OUT_DIR]` prints one table row per spec and
//! writes each run's `summary.json` and plots into `OUT_DIR/<spec>/` (default `target/sim-compare`).

use mpc_runtime::Ocp;
use mpc_sim::candidates::*;
use mpc_sim::{plot, simulate, SimConfig, Summary, World};

fn row<P: Ocp>(out: &str, config: &SimConfig) -> Result<(), Box<dyn std::error::Error>> {
    let run = simulate::<P>(&World::default_world(), config)?;
    let s = Summary::of(&run);
    let dir = format!("{out}/{}", P::NAME);
    s.write_json(&dir)?;
    plot::write_plots(&run, &dir)?;
    let goal = s.goal_time_s.map_or("never".to_string(), |t| format!("{t:.1} s"));
    println!(
        "{:<22} M={:<2} a2={:<7.0e} clearance {:.3} m  inside {:>3}  goal {:>7}  base away {:.3} m  rms base {:.3} m  median {:.2} ms  p99 {:.2} ms  {:?}",
        P::NAME,
        P::M,
        P::G_SOFT_WEIGHT,
        s.clearance_min_m,
        s.steps_inside_d_safe,
        goal,
        s.mean_base_error_away_m,
        s.rms_base_position_m,
        1e3 * s.solve_time_median_s,
        1e3 * s.solve_time_p99_s,
        s.statuses
    );
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // Options: `--realtime` keeps the spec's 50 ms wall-clock limit per solve (not deterministic),
    // `--noise SIGMA` sets the LIDAR range noise (m), `--seed N` its seed.
    let mut config = SimConfig::default();
    let mut out = "target/sim-compare".to_string();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--realtime" => config.time_limit = Some(0.05),
            "--noise" => config.lidar.noise_std = args.next().ok_or("--noise SIGMA")?.parse()?,
            "--seed" => config.seed = args.next().ok_or("--seed N")?.parse()?,
            _ => out = a,
        }
    }
    row::<mpc_generated::FetchSeed>(&out, &config)?;
    row::<FetchSafeM5W1e5>(&out, &config)?;
    row::<FetchSafeM10>(&out, &config)?;
    row::<mpc_generated::FetchSafe>(&out, &config)?;
    row::<FetchSafeM20>(&out, &config)?;
    row::<FetchSafeM20W1e5>(&out, &config)?;
    Ok(())
}
