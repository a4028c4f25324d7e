//! The default demo with the seed's problem: `cargo run --release -p mpc-sim --example demo [OUT_DIR]`
//! prints the figures and writes `summary.json` and the SVG plots into OUT_DIR (default
//! `target/sim-demo`).

use mpc_sim::{plot, simulate, SimConfig, Summary, World};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args().nth(1).unwrap_or_else(|| "target/sim-demo".into());
    let run = simulate::<mpc_generated::FetchSeed>(&World::default_world(), &SimConfig::default())?;
    let summary = Summary::of(&run);
    println!("{summary}");
    println!("wrote {}", summary.write_json(&out)?.display());
    for p in plot::write_plots(&run, &out)? {
        println!("wrote {}", p.display());
    }
    Ok(())
}
