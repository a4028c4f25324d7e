//! A closed-loop scenario for the seed's robot structure, shared by tests and benchmarks: the base
//! drives 6 m past two boxes that the plan passes closer than d_safe, while the torso rises and the
//! arm moves from Fetch's tucked pose to a reaching pose.
//!
//! Layout assumed (the seed's, checked by [`Scenario::new`]): states `[x, y, theta, joints...]`,
//! controls `[v, omega, joint velocities...]` with joint `k` driven by control `2 + k`.
//!
//! The true robot is integrated with RK4 substeps (the MPC's Euler model is slightly wrong, as on a
//! real robot). Obstacles are points sampled on the boxes' edges; each cycle the `NOBS` nearest to
//! the robot are handed to the solver for every stage (static obstacles), padded with points
//! 1 km away when fewer are in range.

use mpc_runtime::Ocp;

/// Fetch's tucked arm pose.
pub const TUCKED: [f64; 7] = [1.32, 1.40, -0.20, 1.72, 0.0, 1.66, 0.0];
/// The reaching pose the arm moves to.
pub const REACH: [f64; 7] = [0.3, -0.4, -0.5, 1.2, 0.3, 0.5, 0.6];

/// An axis-aligned box obstacle `[x0, x1] x [y0, y1]`.
#[derive(Debug, Clone, Copy)]
pub struct Aabb {
    /// Lower x.
    pub x0: f64,
    /// Upper x.
    pub x1: f64,
    /// Lower y.
    pub y0: f64,
    /// Upper y.
    pub y1: f64,
}

impl Aabb {
    /// Distance from a point to the box (0 inside).
    pub fn distance(&self, x: f64, y: f64) -> f64 {
        let dx = (self.x0 - x).max(0.0).max(x - self.x1);
        let dy = (self.y0 - y).max(0.0).max(y - self.y1);
        dx.hypot(dy)
    }
}

/// The scenario: plan, world, plant.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Boxes near the path.
    pub boxes: Vec<Aabb>,
    /// Points on the boxes' edges (the "LIDAR" points).
    pub points: Vec<[f64; 2]>,
    /// Duration of the plan's motion (s); the plan holds its final pose afterwards.
    pub motion_time: f64,
    /// Base travel along x (m).
    pub travel: f64,
}

fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

impl Default for Scenario {
    fn default() -> Self {
        Self::new()
    }
}

impl Scenario {
    /// The default scenario: boxes at 0.35 m and 0.38 m from the straight path (d_safe = 0.45 m).
    pub fn new() -> Self {
        let boxes = vec![
            Aabb { x0: 2.0, x1: 2.6, y0: 0.35, y1: 0.95 },
            Aabb { x0: 4.0, x1: 4.6, y0: -0.95, y1: -0.38 },
        ];
        let mut points = Vec::new();
        for b in &boxes {
            let n = 12;
            for i in 0..=n {
                let t = i as f64 / n as f64;
                let x = b.x0 + t * (b.x1 - b.x0);
                let y = b.y0 + t * (b.y1 - b.y0);
                points.extend([[x, b.y0], [x, b.y1], [b.x0, y], [b.x1, y]]);
            }
        }
        Scenario { boxes, points, motion_time: 12.0, travel: 6.0 }
    }

    /// The planned state at time `t` (`nx` = 3 + joints; joints beyond the torso and 7 arm joints
    /// stay at 0).
    pub fn plan(&self, t: f64, x: &mut [f64]) {
        let s = min_jerk(t / self.motion_time);
        x.fill(0.0);
        x[0] = self.travel * s;
        if x.len() > 3 {
            x[3] = 0.3 * s;
        }
        for (k, v) in x.iter_mut().skip(4).take(7).enumerate() {
            *v = TUCKED[k] + s * (REACH[k] - TUCKED[k]);
        }
    }

    /// Writes the reference for stages `0..=N` starting at time `t` into `xref` (`(N + 1) x NX`).
    pub fn reference<P: Ocp>(&self, t: f64, xref: &mut [f64]) {
        for (i, row) in xref.chunks_mut(P::NX).enumerate() {
            self.plan(t + i as f64 * P::DT, row);
        }
    }

    /// The `NOBS` points nearest to `(x, y)`, repeated for stages `0..=N`, obstacle-major
    /// `[NOBS][N + 1][2]`; padded with points 1 km away.
    pub fn obstacles<P: Ocp>(&self, x: f64, y: f64, out: &mut [f64]) {
        let mut best = [(f64::INFINITY, [x + 1000.0, y + 1000.0]); 64];
        let k = P::NOBS.min(best.len());
        for p in &self.points {
            let d = (p[0] - x).hypot(p[1] - y);
            if d < best[k - 1].0 {
                let mut i = k - 1;
                while i > 0 && best[i - 1].0 > d {
                    best[i] = best[i - 1];
                    i -= 1;
                }
                best[i] = (d, *p);
            }
        }
        for j in 0..P::NOBS {
            let pt = if j < k { best[j].1 } else { [x + 1000.0, y + 1000.0] };
            for i in 0..=P::N {
                let at = (j * (P::N + 1) + i) * 2;
                out[at] = pt[0];
                out[at + 1] = pt[1];
            }
        }
    }

    /// True clearance of the base centre from the boxes' geometry.
    pub fn clearance(&self, x: f64, y: f64) -> f64 {
        self.boxes.iter().map(|b| b.distance(x, y)).fold(f64::INFINITY, f64::min)
    }

    /// Integrates the true robot over `dt` with `substeps` RK4 steps of the unicycle; joints
    /// integrate exactly. Controls are clamped to the problem's bounds as actuators would.
    pub fn step<P: Ocp>(x: &mut [f64], u: &[f64], dt: f64, substeps: usize) {
        let clamp = |k: usize| u[k].clamp(P::W_LOWER[P::NX + k], P::W_UPPER[P::NX + k]);
        let (v, w) = (clamp(0), clamp(1));
        let h = dt / substeps as f64;
        let f = |th: f64| [v * th.cos(), v * th.sin(), w];
        for _ in 0..substeps {
            let k1 = f(x[2]);
            let k2 = f(x[2] + 0.5 * h * k1[2]);
            let k3 = f(x[2] + 0.5 * h * k2[2]);
            let k4 = f(x[2] + h * k3[2]);
            for i in 0..3 {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        for j in 3..P::NX {
            x[j] += dt * clamp(j - 1);
        }
    }
}

/// Percentile (nearest rank) of sorted data.
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = ((q / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plan_passes_closer_than_d_safe_but_collision_free() {
        let s = Scenario::new();
        let mut x = [0.0; 11];
        let mut closest = f64::INFINITY;
        for k in 0..=150 {
            s.plan(0.1 * k as f64, &mut x);
            closest = closest.min(s.clearance(x[0], x[1]));
        }
        assert!(closest > 0.3 && closest < 0.45, "{closest}");
        s.plan(0.0, &mut x);
        assert_eq!(&x[4..], &TUCKED);
        s.plan(100.0, &mut x);
        assert!((x[0] - 6.0).abs() < 1e-12 && (x[3] - 0.3).abs() < 1e-12);
    }

    #[test]
    fn percentile_is_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentile(&v, 50.0), 50.0);
        assert_eq!(percentile(&v, 99.0), 99.0);
        assert_eq!(percentile(&v, 100.0), 100.0);
    }
}
