//! Compiles the test-only specs in `specs/` (an omnidirectional base, exact dynamics, a fixed
//! arm, bounds that contradict) into `$OUT_DIR/mpc/`, as a firmware crate would: the solver tests run on them. Also the
//! TIAGo whole-body spec at N = 40 and 80, for the closed-loop benchmark's sweep over N.

use mpc_codegen::Builder;

fn main() {
    for spec in [
        "specs/omni_arm.yaml",
        "specs/fetch_no_slack.yaml",
        "specs/fixed_arm.yaml",
        "specs/contradicting_bounds.yaml",
    ] {
        mpc_codegen::compile(spec);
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
