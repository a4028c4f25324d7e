//! Compiles the candidate "safe demo" specs in `specs/` (variants of the seed's
//! `generated/specs/fetch_seed.yaml` with more CBF stages and/or a stiffer slack penalty) into
//! `$OUT_DIR/mpc/`, for `mpc_sim::candidates`.

fn main() {
    for name in ["fetch_safe_m10", "fetch_safe_m20", "fetch_safe_m5_w1e5", "fetch_safe_m20_w1e5"] {
        let built = mpc_codegen::Builder::new().spec(format!("specs/{name}.yaml")).compile();
        if let Err(e) = built {
            eprintln!("{e}");
            std::process::exit(1);
        }
    }
}
