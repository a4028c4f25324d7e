//! Compiles the test-only specs in `specs/` (an omnidirectional base, exact dynamics, a fixed
//! arm, bounds that contradict, the safe demo's formulation on an omnidirectional base, a base
//! footprint as circles and as corner points, an omnidirectional base with a speed-norm limit) into
//! `$OUT_DIR/mpc/`, as a firmware crate would: the solver tests run on them. Also the
//! TIAGo whole-body spec at N = 40 and 80, for the closed-loop benchmark's sweep over N; and
//! modules with their weights, d_safe and gamma baked in as constants (`runtime_tuning(false)`).

use mpc_codegen::Builder;

fn main() {
    for spec in [
        "specs/omni_arm.yaml",
        "specs/fetch_no_slack.yaml",
        "specs/fixed_arm.yaml",
        "specs/contradicting_bounds.yaml",
        "specs/footprint_circles.yaml",
        "specs/footprint_corners.yaml",
        "specs/omni_detour.yaml",
        "specs/omni_speed_norm.yaml",
    ] {
        mpc_codegen::compile(spec);
    }
    // Baked-in values (no run-time tuning): the seed's spec and TIAGo's whole-body spec as they
    // are, and the seed's retuned, for tests/tests/runtime_tuning.rs.
    for (spec, name) in [
        ("../generated/specs/fetch_seed.yaml", "fetch_seed_baked"),
        ("specs/fetch_seed_retuned.yaml", "fetch_seed_retuned"),
        ("../generated/specs/tiago_wb.yaml", "tiago_wb_baked"),
    ] {
        let built = Builder::new().spec(spec).name(name).runtime_tuning(false).compile();
        if let Err(e) = built {
            eprintln!("{e}");
            std::process::exit(1);
        }
    }
    for n in [40, 80] {
        let built = Builder::new()
            .spec("../generated/specs/tiago_wb.yaml")
            .name(format!("tiago_wb_n{n}"))
            .horizon(n)
            .compile();
        if let Err(e) = built {
            eprintln!("{e}");
            std::process::exit(1);
        }
    }
}
