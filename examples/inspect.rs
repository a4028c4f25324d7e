//! Evaluates the generated fetch_seed kernels at one point and prints what user code sees:
//! named indices instead of hand-counted positions.
//!
//! `cargo run -p mpc-examples --example inspect`

use mpc_generated::fetch_seed::{self, control, kernels, state};

fn main() {
    let mut w = [0.0; fetch_seed::NW];
    w[fetch_seed::W_STATE + state::THETA] = 0.3;
    w[fetch_seed::W_CONTROL + control::V] = 0.5;
    w[fetch_seed::W_CONTROL + control::OMEGA] = 0.2;
    let mut p = [0.0; fetch_seed::NP];
    p[fetch_seed::P_XREF + state::X] = 1.0;
    for j in 0..fetch_seed::NOBS {
        // Obstacle j at (2 + j, 1) at this stage and the next.
        p[fetch_seed::P_OBS + 2 * j] = 2.0 + j as f64;
        p[fetch_seed::P_OBS + 2 * j + 1] = 1.0;
        p[fetch_seed::P_OBS_NEXT + 2 * j] = 2.0 + j as f64;
        p[fetch_seed::P_OBS_NEXT + 2 * j + 1] = 1.0;
    }
    let mut phi = [0.0; fetch_seed::NX];
    let mut g = [0.0; fetch_seed::NG];
    let cost = kernels::stage_values(&w, &p, &mut phi, &mut g);
    println!("stage cost = {cost:.6}");
    for (name, v) in fetch_seed::STATE_NAMES.iter().zip(phi) {
        println!("  next {name:<20} = {v:+.6}");
    }
    println!("CBF rows (>= 0 is safe): {g:.4?}");
}
