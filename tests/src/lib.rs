//! Shared helpers for the cross-crate tests.

pub mod instructions;
pub mod rng;
pub mod wholebody;

/// Test-only problems compiled by this crate's `build.rs` from `specs/`: an omnidirectional base
/// with dynamics slacks and obstacles, the seed's robot with exact dynamics, and a fixed arm with
/// no soft rows, which cover solver component shapes the reference robots do not; and a spec
/// whose hard bounds contradict (an infeasible problem); and the safe demo's formulation on an
/// omnidirectional base (`specs/omni_detour.yaml`, for `tests/deadlock.rs`), and with a limit on
/// its speed norm (`specs/omni_speed_norm.yaml`, for `tests/speed_norm.rs`).
pub mod variants {
    include!(concat!(env!("OUT_DIR"), "/mpc/omni_arm.rs"));
    include!(concat!(env!("OUT_DIR"), "/mpc/fetch_no_slack.rs"));
    include!(concat!(env!("OUT_DIR"), "/mpc/fixed_arm.rs"));
    include!(concat!(env!("OUT_DIR"), "/mpc/contradicting_bounds.rs"));
    include!(concat!(env!("OUT_DIR"), "/mpc/omni_detour.rs"));
    include!(concat!(env!("OUT_DIR"), "/mpc/omni_speed_norm.rs"));
}

/// A 0.8 x 0.5 m base footprint declared two ways: as two circles that cover it
/// (`obstacles.points[].radius`), and as its four corner points at d_safe.
pub mod footprint {
    include!(concat!(env!("OUT_DIR"), "/mpc/footprint_circles.rs"));
    include!(concat!(env!("OUT_DIR"), "/mpc/footprint_corners.rs"));

    pub use footprint_circles::FootprintCircles;
    pub use footprint_corners::FootprintCorners;
}

/// The TIAGo whole-body spec (`generated/specs/tiago_wb.yaml`) at longer horizons, for the
/// closed-loop benchmark's sweep over N (N = 20 is `mpc_generated::TiagoWb`).
pub mod horizons {
    include!(concat!(env!("OUT_DIR"), "/mpc/tiago_wb_n40.rs"));
    include!(concat!(env!("OUT_DIR"), "/mpc/tiago_wb_n80.rs"));

    pub use tiago_wb_n40::TiagoWbN40;
    pub use tiago_wb_n80::TiagoWbN80;
}

/// Modules with every weight, d_safe and gamma baked in as constants
/// (`Builder::runtime_tuning(false)`): the seed's spec and TIAGo's whole-body spec as they are,
/// and the seed's with Q.x 40, R.omega 0.5 and d_safe 0.6 (`specs/fetch_seed_retuned.yaml`), what
/// the run-time tuning must reproduce.
pub mod baked {
    include!(concat!(env!("OUT_DIR"), "/mpc/fetch_seed_baked.rs"));
    include!(concat!(env!("OUT_DIR"), "/mpc/fetch_seed_retuned.rs"));
    include!(concat!(env!("OUT_DIR"), "/mpc/tiago_wb_baked.rs"));

    pub use fetch_seed_baked::FetchSeedBaked;
    pub use fetch_seed_retuned::FetchSeedRetuned;
    pub use tiago_wb_baked::TiagoWbBaked;
}
