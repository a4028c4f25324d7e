//! Closed-loop simulator of generated whole-body MPC problems, the library behind
//! `mpc simulate` and the examples.
//!
//! - [`world`]: a world of walls and boxes (with heights and elevations) from a small YAML file,
//!   with a built-in default;
//! - [`lidar`]: a ray-cast 2-D LIDAR (270°, 0.33°, 25 m, a scan plane 0.25 m up, optional seeded
//!   Gaussian noise);
//! - [`camera`]: a ray-cast depth camera on the robot (64 x 48 rays, pitched down, seeded noise),
//!   whose points go through the runtime's 3-D voxel pipeline;
//! - [`plant`]: the true robot, integrated with RK4 substeps finer than the MPC's dt;
//! - [`plan`]: a time-parameterized whole-body reference, as a motion planner outputs;
//! - [`run`]: the closed loop, perception at 5 Hz beside control at 10 Hz through the runtime's
//!   obstacle pipeline and exchange, generic over the problem;
//! - [`detour`]: the CBF deadlock of a straight reference through an obstacle, and its
//!   remedies (a via point, an omnidirectional base), with exact perception;
//! - [`files`]: inputs read within a size cap (regular files only), outputs written atomically;
//! - [`metrics`]: solve times, statuses, tracking RMS, clearance, goal time, `summary.json`;
//! - [`plot`]: SVG plots;
//! - [`scenario`]: scenario files, a closed-loop run of any spec as data, and
//!   [`scenario_run`], its loop for any base, sensor and task;
//! - [`reach`]: the whole-body reach scenario (depth camera, 3-D voxels, whole-body against
//!   drive-then-reach) and [`reach_plot`], its plots;
//! - [`replay`]: `replay.html`, a run drawn in 3-D in the browser (three.js), offline.
//!
//! ```no_run
//! use mpc_sim::{metrics::Summary, plot, run::{simulate, SimConfig}, world::World};
//! let run = simulate::<mpc_generated::FetchSeed>(&World::default_world(), &SimConfig::default())?;
//! let summary = Summary::of(&run);
//! println!("{summary}");
//! summary.write_json("out")?;
//! plot::write_plots(&run, "out")?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod camera;
pub mod candidates;
pub mod detour;
pub mod files;
pub mod lidar;
pub mod metrics;
pub mod plan;
pub mod plant;
pub mod plot;
pub mod reach;
pub mod reach_plot;
pub mod replay;
pub mod run;
pub mod scenario;
mod scenario_decode;
pub mod scenario_run;
pub mod scenario_summary;
pub mod world;
mod yaml;

pub use metrics::Summary;
pub use run::{simulate, simulate_observed, Run, SimConfig, SimError, StepLog};
pub use world::World;
