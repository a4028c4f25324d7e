//! Shared helpers for the cross-crate tests.

pub mod rng;

/// Test-only problems compiled by this crate's `build.rs` from `specs/`: an omnidirectional base
/// with dynamics slacks and obstacles, the seed's robot with exact dynamics, and a fixed arm with
/// no soft rows. They cover solver component shapes the reference robots do not.
pub mod variants {
    include!(concat!(env!("OUT_DIR"), "/mpc/omni_arm.rs"));
    include!(concat!(env!("OUT_DIR"), "/mpc/fetch_no_slack.rs"));
    include!(concat!(env!("OUT_DIR"), "/mpc/fixed_arm.rs"));
}
