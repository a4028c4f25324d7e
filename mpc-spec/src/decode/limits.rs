//! The ranges of the spec's numbers and the caps on its sizes (docs/spec.md, "Limits").

/// At most this many collision spheres (each adds `count` soft rows per CBF stage), and
/// `mpc spheres --max`'s.
pub const MAX_SPHERES: usize = 32;
/// The largest horizon (`horizon.steps`), and `mpc --horizon`'s.
pub const MAX_HORIZON: usize = 1000;
pub(super) const MAX_STEPS: i64 = MAX_HORIZON as i64;
/// At most this many joints are decision variables (`joints.list` entries, or movable chain
/// joints that follow no other). The generator's work grows with the square of the stage vector
/// (its Hessian is dense in the joints): at 2,000 joints `check` took 104 s and 7 GB (issue 13);
/// at this cap it takes well under a second. The reference robots have 4 to 12 joints.
pub const MAX_JOINTS: usize = 64;
/// At most this many base clearance points (`obstacles.points`).
pub(super) const MAX_POINTS: usize = 32;
pub(super) const MAX_OBSTACLES: i64 = 64;
/// The largest `solver.max_iterations` (the smallest is 1): also the range of `mpc`'s
/// `--max-iter`.
pub const MAX_ITERATIONS: usize = 1_000_000;
/// The smallest `solver.tolerance` and `solver.acceptable_tolerance` (and `mpc`'s `--tol`).
/// Below it a tolerance is out of f64's reach (machine epsilon is 2.2e-16) and its tenth, the
/// warm start's barrier parameter, loses precision, down to 0 at 5e-324, which passed a check
/// of (0, 1] and failed later.
pub const MIN_TOLERANCE: f64 = 1e-15;
/// The largest `solver.tolerance` and `solver.acceptable_tolerance` (and `mpc`'s `--tol`).
pub const MAX_TOLERANCE: f64 = 1.0;

/// A condition on a number, with how it reads in messages.
#[derive(Clone, Copy)]
pub(super) struct Check {
    pub(super) ok: fn(f64) -> bool,
    pub(super) text: &'static str,
    /// The largest magnitude allowed: a number beyond it gets the hint on why numbers are bounded.
    pub(super) max: f64,
}

// The ranges of the spec's numbers (docs/spec.md, "Limits"). Finite is not enough: the generator
// multiplies them (d_safe², weights times squared errors, dt times velocities), and `dt: 1e154`
// or `d_safe: 1e155` overflowed to infinity there (issue 13). Within these ranges every product
// the generated code forms stays below 1e40, far from f64's 1.8e308.

/// Largest weight (`cost.*`, slack weights, end-effector weights).
pub(crate) const MAX_WEIGHT: f64 = 1e12;
/// Largest velocity limit (m/s or rad/s): base and joints.
pub(crate) const MAX_VELOCITY: f64 = 1e3;
/// Largest magnitude of a joint position limit, a slack bound or a coupling offset (m or rad).
pub(crate) const MAX_POSITION: f64 = 1e4;
/// Largest distance (m): d_safe, radii, margins, voxel size, and offsets of points, spheres and
/// the end effector from their link.
pub(crate) const MAX_DISTANCE: f64 = 1e3;
/// Largest time step (s).
pub(crate) const MAX_DT: f64 = 10.0;
/// Largest magnitude of a coupling multiplier.
pub(crate) const MAX_MULTIPLIER: f64 = 1e3;
/// The largest `solver.time_limit` (s; the range is (0, 3600]): also the range of `mpc`'s
/// `--time-limit`.
pub const MAX_TIME_LIMIT: f64 = 3600.0;

pub(super) const VELOCITY: Check =
    Check { ok: |v| v > 0.0 && v <= MAX_VELOCITY, text: "in (0, 1e3]", max: MAX_VELOCITY };
pub(super) const DT: Check = Check { ok: |v| v > 0.0 && v <= MAX_DT, text: "in (0, 10]", max: MAX_DT };
pub(super) const WEIGHT: Check =
    Check { ok: |v| (0.0..=MAX_WEIGHT).contains(&v), text: "in [0, 1e12]", max: MAX_WEIGHT };
pub(super) const POSITIVE_WEIGHT: Check =
    Check { ok: |v| v > 0.0 && v <= MAX_WEIGHT, text: "in (0, 1e12]", max: MAX_WEIGHT };
/// `cost.R`: zero and negative weights have an error of their own (`zero-control-weight`).
pub(super) const CONTROL_WEIGHT: Check =
    Check { ok: |v| v <= MAX_WEIGHT, text: "in (0, 1e12]", max: MAX_WEIGHT };
pub(super) const POSITION: Check =
    Check { ok: |v| v.abs() <= MAX_POSITION, text: "in [-1e4, 1e4]", max: MAX_POSITION };
pub(super) const DISTANCE: Check =
    Check { ok: |v| v > 0.0 && v <= MAX_DISTANCE, text: "in (0, 1e3]", max: MAX_DISTANCE };
pub(super) const MARGIN: Check =
    Check { ok: |v| (0.0..=MAX_DISTANCE).contains(&v), text: "in [0, 1e3]", max: MAX_DISTANCE };
pub(super) const COORDINATE: Check =
    Check { ok: |v| v.abs() <= MAX_DISTANCE, text: "in [-1e3, 1e3]", max: MAX_DISTANCE };
pub(super) const MULTIPLIER: Check = Check {
    ok: |v| v != 0.0 && v.abs() <= MAX_MULTIPLIER,
    text: "in [-1e3, 1e3] and != 0",
    max: MAX_MULTIPLIER,
};
pub(super) const GAMMA: Check = Check { ok: |v| v > 0.0 && v <= 1.0, text: "in (0, 1]", max: f64::MAX };
pub(super) const TOLERANCE: Check =
    Check { ok: |v| (MIN_TOLERANCE..=MAX_TOLERANCE).contains(&v), text: "in [1e-15, 1]", max: f64::MAX };
pub(super) const TIME_LIMIT: Check =
    Check { ok: |v| v > 0.0 && v <= MAX_TIME_LIMIT, text: "in (0, 3600]", max: MAX_TIME_LIMIT };

/// The hint of an `out-of-range` number.
pub(super) const RANGE_HINT: &str =
    "the ranges keep every number of the generated code finite; see \"Limits\" in docs/spec.md";

impl Check {
    pub(super) fn expected(self) -> String {
        format!("a number {}", self.text)
    }
}
