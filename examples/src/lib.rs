//! Runnable examples of the whole-body MPC compiler: `cargo run -p mpc-examples --example NAME`.
