//! The reference robots, compiled from their specs by `build.rs` with `mpc_codegen::compile`:
//!
//! - [`fetch_seed`]: the seed's formulation exactly (Fetch: differential base, torso, 7-DOF arm);
//! - [`tiago`]: PAL TIAGo from its URDF, joint position limits as state bounds;
//! - [`fetch_safe`]: the safe demo: the seed's problem with the CBF on 10 stages and a stiffer
//!   CBF slack penalty (alpha2 = 1e5);
//! - [`tiago_wb`]: TIAGo whole body: the URDF's forward kinematics, the grasp frame tracking a
//!   map-frame target, five arm and gripper spheres and the base centre against 3-D obstacle
//!   points;
//! - [`panda`]: a fixed-base Franka Panda with the same machinery (end-effector task, spheres);
//! - [`stretch`]: Hello Robot Stretch 3, its four telescoping arm segments coupled into one DOF
//!   by `joints.couplings` (no URDF edit);
//! - [`hsrb`]: Toyota HSR-B, an omnidirectional base with per-axis limits (`max_vx`, `max_vy`),
//!   the zero-range dummy joint of its arm chain skipped;
//! - [`fetch_seed_n40`], [`fetch_seed_n80`]: the seed's problem with N = 40 and N = 80, built with
//!   `Builder::horizon` for the benchmarks' sweep over the horizon.
//!
//! Each module is what a firmware crate gets: consts for every size, index consts for the states
//! and controls, bounds, sparsity patterns, and a type implementing [`mpc_runtime::Ocp`]. The
//! crate is `#![no_std]`: the generated modules need nothing but `core` and `mpc_runtime` (whose
//! `std` feature the `std` feature here forwards).

#![no_std]

include!(concat!(env!("OUT_DIR"), "/mpc/fetch_seed.rs"));
include!(concat!(env!("OUT_DIR"), "/mpc/tiago.rs"));
include!(concat!(env!("OUT_DIR"), "/mpc/fetch_safe.rs"));
include!(concat!(env!("OUT_DIR"), "/mpc/tiago_wb.rs"));
include!(concat!(env!("OUT_DIR"), "/mpc/panda.rs"));
include!(concat!(env!("OUT_DIR"), "/mpc/stretch.rs"));
include!(concat!(env!("OUT_DIR"), "/mpc/hsrb.rs"));
include!(concat!(env!("OUT_DIR"), "/mpc/fetch_seed_n40.rs"));
include!(concat!(env!("OUT_DIR"), "/mpc/fetch_seed_n80.rs"));

pub use fetch_safe::FetchSafe;
pub use fetch_seed::FetchSeed;
pub use fetch_seed_n40::FetchSeedN40;
pub use fetch_seed_n80::FetchSeedN80;
pub use hsrb::Hsrb;
pub use panda::Panda;
pub use stretch::Stretch;
pub use tiago::Tiago;
pub use tiago_wb::TiagoWb;
