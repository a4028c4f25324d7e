//! A time-parameterized whole-body reference, of the kind a motion planner outputs.
//!
//! The base drives `travel` metres along the map's x axis (y = 0, heading 0) with a minimum-jerk
//! profile over `motion_time` seconds, then holds. The path is collision-free but passes the
//! default world's boxes at 0.35 m and 0.38 m, closer than the seed's d_safe = 0.45 m, as a
//! planner that knows only the robot's footprint would. Over the same time the torso rises by
//! `torso_rise` and the arm moves from Fetch's tucked pose [`TUCKED`] to [`REACH`].

/// Fetch's tucked arm pose.
pub const TUCKED: [f64; 7] = [1.32, 1.40, -0.20, 1.72, 0.0, 1.66, 0.0];
/// The reaching pose the arm moves to.
pub const REACH: [f64; 7] = [0.3, -0.4, -0.5, 1.2, 0.3, 0.5, 0.6];

/// The plan's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    /// Base travel along x (m).
    pub travel: f64,
    /// Duration of the motion (s); the plan holds its final pose afterwards.
    pub motion_time: f64,
    /// Torso lift at the end (m), from 0.
    pub torso_rise: f64,
    /// Arm pose at the start.
    pub arm_start: [f64; 7],
    /// Arm pose at the end.
    pub arm_end: [f64; 7],
}

impl Default for Plan {
    fn default() -> Self {
        Plan { travel: 6.0, motion_time: 12.0, torso_rise: 0.3, arm_start: TUCKED, arm_end: REACH }
    }
}

fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

impl Plan {
    /// The planned state at time `t` into `x` (`[x, y, theta, torso, arm x7, 0...]`; states
    /// beyond those stay 0).
    pub fn state(&self, t: f64, x: &mut [f64]) {
        let s = min_jerk(t / self.motion_time);
        x.fill(0.0);
        x[0] = self.travel * s;
        if x.len() > 3 {
            x[3] = self.torso_rise * s;
        }
        for (k, v) in x.iter_mut().skip(4).take(7).enumerate() {
            *v = self.arm_start[k] + s * (self.arm_end[k] - self.arm_start[k]);
        }
    }

    /// Writes the reference for stages `0..=n`, `dt` apart from time `t`, into `xref`
    /// (`(n + 1) x nx`, stage-major).
    pub fn reference(&self, t: f64, dt: f64, nx: usize, xref: &mut [f64]) {
        for (i, row) in xref.chunks_mut(nx).enumerate() {
            self.state(t + i as f64 * dt, row);
        }
    }
}
