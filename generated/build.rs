//! Compiles the reference robots' specs into `$OUT_DIR/mpc/`, exactly as a firmware crate would.

fn main() {
    mpc_codegen::compile("specs/fetch_seed.yaml");
    mpc_codegen::compile("specs/tiago.yaml");
}
