//! The reference robots, compiled from their specs by `build.rs` with `mpc_codegen::compile`:
//!
//! - [`fetch_seed`]: the seed's formulation exactly (Fetch: differential base, torso, 7-DOF arm);
//! - [`tiago`]: PAL TIAGo from its URDF, joint position limits as state bounds.
//!
//! Each module is what a firmware crate gets: consts for every size, index consts for the states
//! and controls, bounds, sparsity patterns, and a type implementing [`mpc_runtime::Ocp`].

include!(concat!(env!("OUT_DIR"), "/mpc/fetch_seed.rs"));
include!(concat!(env!("OUT_DIR"), "/mpc/tiago.rs"));

pub use fetch_seed::FetchSeed;
pub use tiago::Tiago;
