//! Footprint circles against corner points. A 0.8 x 0.5 m base drives along +x at an obstacle
//! point on its centreline. Declared as its four corner points (each kept at d_safe = 0.1 m), the
//! base drives over the point: midway between two corners it is 0.25 m from both, so no CBF row
//! sees it. Declared as two circles that cover the rectangle (`obstacles.points[].radius`), the
//! point is kept at each circle's radius, and so outside the footprint, at every step.

#[path = "solver_common.rs"]
mod common;

use common::{put_obstacle, straight};
use mpc_runtime::solver::{Solver, Status, WarmStart};
use mpc_runtime::Ocp;
use mpc_tests::footprint::{FootprintCircles, FootprintCorners};

/// The obstacle point on the base's path (map frame, m).
const OBSTACLE: [f64; 2] = [2.0, 0.0];
/// Half the footprint's length and width (m).
const HALF: [f64; 2] = [0.4, 0.25];
/// The circles of footprint_circles.yaml: forward offsets (m) and radius.
const CIRCLES: [f64; 2] = [-0.2, 0.2];
const RADIUS: f64 = 0.33;

/// What one closed loop saw of the obstacle point.
struct Seen {
    /// Base poses `(x, y, theta)`, one per step.
    poses: Vec<[f64; 3]>,
    /// Steps whose solve did not converge.
    not_converged: usize,
}

/// 60 steps of the closed loop: the reference runs along +x at 0.5 m/s from where the base is
/// (at most 1 m ahead over the horizon), the plant applies `u_0` through the exact kinematics.
fn drive<P: Ocp>() -> Seen {
    let x0 = [0.0, 0.0, 0.0, 0.2];
    let mut inst = straight::<P>(&x0, 0.5, 0.2);
    put_obstacle::<P>(&mut inst, 0, OBSTACLE[0], OBSTACLE[1]);
    let mut settings = common::settings::<P>();
    settings.max_iterations = 200;
    let mut solver = Solver::<P>::new(settings).expect("settings");
    let mut x = x0.to_vec();
    let mut seen = Seen { poses: Vec::new(), not_converged: 0 };
    for step in 0..60 {
        inst.x0.copy_from_slice(&x);
        for k in 0..=P::N {
            inst.xref[k * P::NX] = x[0] + 0.5 * P::DT * k as f64;
        }
        let warm = if step == 0 { WarmStart::Cold } else { WarmStart::Previous };
        let r = solver.solve(&inst.params(), warm);
        if r.status != Status::Converged {
            seen.not_converged += 1;
        }
        let u = solver.u0();
        let (v, omega) = (u[0], u[1]);
        x[0] += P::DT * v * x[2].cos();
        x[1] += P::DT * v * x[2].sin();
        x[2] += P::DT * omega;
        x[3] += P::DT * u[2];
        seen.poses.push([x[0], x[1], x[2]]);
        solver.shift();
    }
    seen
}

/// The obstacle point in the base frame of `pose`.
fn in_base(pose: &[f64; 3]) -> [f64; 2] {
    let (dx, dy) = (OBSTACLE[0] - pose[0], OBSTACLE[1] - pose[1]);
    let (c, s) = (pose[2].cos(), pose[2].sin());
    [c * dx + s * dy, -s * dx + c * dy]
}

fn inside_footprint(pose: &[f64; 3]) -> bool {
    let o = in_base(pose);
    o[0].abs() < HALF[0] && o[1].abs() < HALF[1]
}

/// How far the point is outside the nearer circle (negative: inside it).
fn circle_clearance(pose: &[f64; 3]) -> f64 {
    let o = in_base(pose);
    CIRCLES
        .iter()
        .map(|cx| ((o[0] - cx).powi(2) + o[1].powi(2)).sqrt() - RADIUS)
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn the_circles_cover_the_footprint() {
    // Every corner of the rectangle lies inside a circle: a point outside both circles is
    // outside the footprint.
    for (sx, sy) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
        let corner = [sx * HALF[0], sy * HALF[1]];
        let d = CIRCLES
            .iter()
            .map(|cx| ((corner[0] - cx).powi(2) + corner[1].powi(2)).sqrt())
            .fold(f64::INFINITY, f64::min);
        assert!(d < RADIUS, "corner {corner:?} is {d} m from the nearer centre");
    }
}

#[test]
fn corner_points_let_a_point_between_two_corners_into_the_footprint() {
    let seen = drive::<FootprintCorners>();
    let inside = seen.poses.iter().filter(|p| inside_footprint(p)).count();
    let last = seen.poses[seen.poses.len() - 1];
    println!(
        "corner points: the obstacle is inside the footprint on {inside} of {} steps; the base ends at x = {:.3} m; {} solves not converged",
        seen.poses.len(),
        last[0],
        seen.not_converged
    );
    assert_eq!(seen.not_converged, 0);
    assert!(inside > 0, "the base drives over the point between its front corners");
    assert!(last[0] > OBSTACLE[0] + HALF[0], "and past it: x = {}", last[0]);
}

#[test]
fn footprint_circles_keep_a_point_between_two_corners_at_their_radius() {
    let seen = drive::<FootprintCircles>();
    let inside = seen.poses.iter().filter(|p| inside_footprint(p)).count();
    let clearance = seen.poses.iter().map(circle_clearance).fold(f64::INFINITY, f64::min);
    let last = seen.poses[seen.poses.len() - 1];
    println!(
        "footprint circles: the obstacle is inside the footprint on {inside} of {} steps; smallest clearance to a circle {clearance:.4} m; the base ends at x = {:.3} m; {} solves not converged",
        seen.poses.len(),
        last[0],
        seen.not_converged
    );
    assert_eq!(seen.not_converged, 0);
    assert_eq!(inside, 0, "the point never enters the footprint");
    // The CBF is soft (alpha2 = 1e5): its slack may let the point a hair inside a circle.
    assert!(clearance > -1e-3, "the point is kept at the circles' radius: {clearance} m");
    // The base came up to the point: the circles, not a distant stop, kept it out.
    assert!(clearance < 0.05, "the base stops close to the point: {clearance} m");
}
