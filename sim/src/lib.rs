//! Closed-loop simulator of generated whole-body MPC problems, the library behind
//! `mpc simulate` and the examples.
//!
//! - [`world`]: a 2-D world of walls and boxes from a small YAML file, with a built-in default;
//! - [`lidar`]: a ray-cast LIDAR (270°, 0.33°, 25 m, optional seeded Gaussian noise);
//! - [`plant`]: the true robot, integrated with RK4 substeps finer than the MPC's dt;
//! - [`plan`]: a time-parameterized whole-body reference, as a motion planner outputs;
//! - [`run`]: the closed loop, perception at 5 Hz beside control at 10 Hz through the runtime's
//!   obstacle pipeline and exchange, generic over the problem;
//! - [`metrics`]: solve times, statuses, tracking RMS, clearance, goal time, `summary.json`;
//! - [`plot`]: SVG plots.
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

pub mod candidates;
pub mod lidar;
pub mod metrics;
pub mod plan;
pub mod plant;
pub mod plot;
pub mod run;
pub mod world;

pub use metrics::Summary;
pub use run::{simulate, simulate_observed, Run, SimConfig, SimError, StepLog};
pub use world::World;
