//! A `#![no_std]` firmware crate around one generated controller: `build.rs` compiles the spec
//! (the seed's Fetch by default, TIAGo with the `tiago` feature) into the module [`robot`], the
//! solver lives in a `static`, and [`step`] is the control cycle: the measured state, the
//! reference and the obstacles in, the command out.
//!
//! # Memory
//! The solver's buffers are allocated once, by the first [`step`] (or by [`init`]), from the
//! global allocator of the firmware binary, and never again: a bump allocator over a static array
//! (as `link-check` uses, `static_alloc::Bump`) is enough, since nothing is ever freed. After that
//! a step allocates nothing (`tests/tests/solver_no_alloc.rs` proves it for the solver). The
//! static [`Solver`] value itself is 3,640 bytes; docs/firmware.md gives the measured heap, stack
//! and code figures.
//!
//! # Time
//! The runtime has no clock without `std`: pass one to [`init`] (a cycle counter or an RTOS tick,
//! in seconds) for the spec's time limit; without one a solve stops on convergence or the
//! iteration limit only.

#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

include!(concat!(env!("OUT_DIR"), "/mpc/robot.rs"));

pub use mpc_runtime;
use mpc_runtime::solver::{Clock, Params, Settings, SettingsError, Solver, Status, WarmStart};
pub use robot::Robot;

/// States.
pub const NX: usize = robot::NX;
/// Controls (the command's length).
pub const NU: usize = robot::NU;
/// Length of the reference: `N + 1` stages of `NX`.
pub const XREF_LEN: usize = (robot::N + 1) * robot::NX;
/// Length of the obstacles: `NOBS` obstacles, each at `N + 1` stages, `OBS_DIM` coordinates.
pub const OBSTACLES_LEN: usize = robot::NOBS * (robot::N + 1) * robot::OBS_DIM;

// `step` has no targets argument: the spec must have no end-effector task.
const _: () = assert!(robot::NT == 0, "step() takes no end-effector targets");

/// The controller: built on first use, then only ever `try_lock`ed.
static CONTROLLER: spin::Mutex<Option<Solver<Robot>>> = spin::Mutex::new(None);

/// Why a step gave no command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepError {
    /// Another context is in [`step`] or [`init`] (the controller is never waited for).
    Busy,
    /// The solve ended without a converged or acceptable solution; the warm start is dropped,
    /// so the next step starts cold.
    Solver(Status),
}

/// Builds the controller with the spec's settings and `clock` (seconds, monotonic; `None`: no
/// time limit). Replaces any earlier controller. The one allocation of the firmware.
pub fn init(clock: Option<Clock>) -> Result<(), InitError> {
    let mut slot = CONTROLLER.try_lock().ok_or(InitError::Busy)?;
    let solver = Solver::<Robot>::new(Settings::for_problem::<Robot>()).map_err(InitError::Settings)?;
    *slot = Some(solver.with_clock(clock));
    Ok(())
}

/// Why [`init`] failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InitError {
    /// Another context holds the controller.
    Busy,
    /// The spec's settings are invalid (the generator validates them, so this does not happen).
    Settings(SettingsError),
}

/// One control cycle: solves from the measured state `x` toward the reference `xref`
/// (`N + 1` stages of `NX`, stage-major) past `obstacles` (`[NOBS][N + 1][OBS_DIM]`), warm
/// started from the previous cycle's solution shifted by one stage, and returns the command
/// `u_0`. Builds the controller on first use (without a clock: see [`init`]).
pub fn step(
    x: &[f64; NX],
    xref: &[f64; XREF_LEN],
    obstacles: &[f64; OBSTACLES_LEN],
) -> Result<[f64; NU], StepError> {
    let mut slot = CONTROLLER.try_lock().ok_or(StepError::Busy)?;
    if slot.is_none() {
        // The spec's settings are validated by the generator.
        *slot = Solver::<Robot>::new(Settings::for_problem::<Robot>()).ok();
    }
    let solver = slot.as_mut().ok_or(StepError::Solver(Status::InvalidInput))?;
    let warm = if solver.has_warm_start() { WarmStart::Previous } else { WarmStart::Cold };
    let report = solver.solve(&Params { x0: x, xref, obstacles, targets: &[] }, warm);
    match report.status {
        Status::Converged | Status::Acceptable => {
            let mut u0 = [0.0; NU];
            u0.copy_from_slice(solver.u0());
            solver.shift();
            Ok(u0)
        }
        status => {
            solver.reset_warm_start();
            Err(StepError::Solver(status))
        }
    }
}
