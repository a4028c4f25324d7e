//! Compiles the test-only specs in `specs/` (an omnidirectional base, exact dynamics, a fixed
//! arm) into `$OUT_DIR/mpc/`, as a firmware crate would: the solver tests run on them.

fn main() {
    for spec in ["specs/omni_arm.yaml", "specs/fetch_no_slack.yaml", "specs/fixed_arm.yaml"] {
        mpc_codegen::compile(spec);
    }
}
