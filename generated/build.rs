//! Compiles the reference robots' specs into `$OUT_DIR/mpc/`, exactly as a firmware crate would.

use mpc_codegen::Builder;

fn main() {
    mpc_codegen::compile("specs/fetch_seed.yaml");
    mpc_codegen::compile("specs/tiago.yaml");
    mpc_codegen::compile("specs/fetch_safe.yaml");
    // Whole-body references: forward kinematics, an end-effector task and arm collision spheres.
    mpc_codegen::compile("specs/tiago_wb.yaml");
    mpc_codegen::compile("specs/panda.yaml");
    // Ported robots: Stretch (a telescoping arm coupled into one DOF), HSR-B (an omnidirectional
    // base with per-axis limits, a zero-range dummy joint skipped).
    mpc_codegen::compile("specs/stretch.yaml");
    mpc_codegen::compile("specs/hsrb.yaml");
    // The seed's problem at longer horizons, for the benchmarks' sweep over N.
    for n in [40, 80] {
        let built = Builder::new()
            .spec("specs/fetch_seed.yaml")
            .name(format!("fetch_seed_n{n}"))
            .horizon(n)
            .compile();
        if let Err(e) = built {
            eprintln!("{e}");
            std::process::exit(1);
        }
    }
}
