//! Generates the controller from its spec into `$OUT_DIR/mpc/robot.rs` (module `robot`, type
//! `Robot`), as any firmware crate would: mpc-codegen is a build-dependency, so it and its
//! dependencies run on the host with std and never reach the firmware.

fn main() {
    let spec = if std::env::var_os("CARGO_FEATURE_TIAGO").is_some() {
        "../../generated/specs/tiago.yaml"
    } else {
        "../../generated/specs/fetch_seed.yaml"
    };
    if let Err(e) = mpc_codegen::Builder::new().spec(spec).name("robot").compile() {
        eprintln!("{e}");
        std::process::exit(1);
    }
}
