//! Spheres that cover a URDF collision primitive (`mpc spheres`): every point of the primitive
//! lies in some sphere, and the **overshoot**, the largest distance from a point of the spheres'
//! union to the primitive, is as small as the sphere budget allows.
//!
//! For a convex primitive `P` and a ball of centre `c` and radius `r`, the overshoot is exactly
//! `max(0, r + sd(c))`, `sd` the signed distance to `P` (negative inside): the distance to `P`
//! is `max(0, max_v (v·p - h(v)))` over unit directions `v`, `h` the support function of `P`,
//! whose maximum over the ball is `r + max_v (v·c - h(v)) = r + sd(c)`. The union's overshoot
//! is the largest of its balls'. So every figure here is computed, not sampled.
//!
//! The layouts: a sphere is itself; a capsule, spheres on its segment (the ends included); a
//! cylinder, spheres on its axis, each the smallest ball about a slice of it (uniform slices,
//! or end slices as thick as the radius and the rest shared by the inner ones); a box, the
//! circumscribed balls of an `n1 x n2 x n3` grid of equal cells. Centres are rounded to
//! [`STEP`] in the link frame and radii rounded up by the rounding and to [`STEP`], so the
//! printed spheres still cover the primitive; the overshoot is that of the printed spheres.

use mpc_spec::kinematics::{Shape, ShapeKind};

/// The rounding of printed centres and radii (m): 0.1 mm.
pub(crate) const STEP: f64 = 1.0 / STEPS_PER_METRE;
/// Grid steps in a metre: values are rounded as `n / STEPS_PER_METRE`, the double nearest the
/// 4-decimal number printed.
const STEPS_PER_METRE: f64 = 1e4;

/// A sphere: centre and radius (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Ball {
    /// Centre (m), in the frame of the context (the primitive's, or the link's).
    pub center: [f64; 3],
    /// Radius (m).
    pub radius: f64,
}

/// A primitive's covering: its spheres in the link frame (rounded) and their overshoots.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Cover {
    /// The spheres, in the link frame, centres on the [`STEP`] grid.
    pub balls: Vec<Ball>,
    /// Each sphere's own overshoot (m).
    pub each: Vec<f64>,
    /// The union's overshoot: the largest of `each` (m).
    pub overshoot: f64,
}

/// The signed distance from `p` (in the primitive's frame) to the primitive: negative inside.
pub(crate) fn signed_distance(kind: &ShapeKind, p: [f64; 3]) -> f64 {
    match *kind {
        ShapeKind::Sphere { radius } => norm(p) - radius.abs(),
        ShapeKind::Box { size } => {
            let q: [f64; 3] = std::array::from_fn(|i| p[i].abs() - 0.5 * size[i].abs());
            let outside = norm(q.map(|v| v.max(0.0)));
            outside + q[0].max(q[1]).max(q[2]).min(0.0)
        }
        ShapeKind::Cylinder { radius, length } => {
            let d = [(p[0] * p[0] + p[1] * p[1]).sqrt() - radius.abs(), p[2].abs() - 0.5 * length.abs()];
            (d[0].max(0.0).hypot(d[1].max(0.0))) + d[0].max(d[1]).min(0.0)
        }
        ShapeKind::Capsule { radius, length } => {
            let h = 0.5 * length.abs();
            norm([p[0], p[1], p[2] - p[2].clamp(-h, h)]) - radius.abs()
        }
    }
}

/// The overshoot of `ball` (in the primitive's frame) over the primitive: `max(0, r + sd(c))`.
pub(crate) fn overshoot(kind: &ShapeKind, ball: &Ball) -> f64 {
    (ball.radius + signed_distance(kind, ball.center)).max(0.0)
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// Balls on the z axis about the slices `[z - h, z + h]` of a cylinder of `radius`, given as
/// half-thicknesses from one end to the other.
fn slices(radius: f64, length: f64, halves: &[f64]) -> Vec<Ball> {
    let mut z = -0.5 * length;
    halves
        .iter()
        .map(|&h| {
            z += h;
            let b = Ball { center: [0.0, 0.0, z], radius: radius.hypot(h) };
            z += h;
            b
        })
        .collect()
}

/// The candidate layouts of at most `max` spheres, in the primitive's frame, in a fixed order.
fn layouts(kind: &ShapeKind, max: usize) -> Vec<Vec<Ball>> {
    let mut out = Vec::new();
    match *kind {
        ShapeKind::Sphere { radius } => out.push(vec![Ball { center: [0.0; 3], radius: radius.abs() }]),
        ShapeKind::Capsule { radius, length } => {
            let (r, l) = (radius.abs(), length.abs());
            out.push(vec![Ball { center: [0.0; 3], radius: r + 0.5 * l }]);
            for n in 2..=max {
                let gap = l / (n - 1) as f64;
                let radius = r.hypot(0.5 * gap);
                out.push(
                    (0..n).map(|i| Ball { center: [0.0, 0.0, -0.5 * l + i as f64 * gap], radius }).collect(),
                );
            }
        }
        ShapeKind::Cylinder { radius, length } => {
            let (r, l) = (radius.abs(), length.abs());
            for n in 1..=max {
                out.push(slices(r, l, &vec![0.5 * l / n as f64; n]));
                if n >= 3 && l > 4.0 * r {
                    let mut halves = vec![0.5 * (l - 4.0 * r) / (n - 2) as f64; n];
                    (halves[0], halves[n - 1]) = (r, r);
                    out.push(slices(r, l, &halves));
                }
            }
        }
        ShapeKind::Box { size } => {
            let half = size.map(|s| 0.5 * s.abs());
            for n0 in 1..=max {
                for n1 in 1..=max / n0 {
                    for n2 in 1..=max / (n0 * n1) {
                        let n = [n0, n1, n2];
                        let cell: [f64; 3] = std::array::from_fn(|i| half[i] / n[i] as f64);
                        let radius = norm(cell);
                        let mut balls = Vec::with_capacity(n0 * n1 * n2);
                        for i in 0..n0 {
                            for j in 0..n1 {
                                for k in 0..n2 {
                                    let at = |m: usize, a: usize| -half[a] + (2 * m + 1) as f64 * cell[a];
                                    balls.push(Ball { center: [at(i, 0), at(j, 1), at(k, 2)], radius });
                                }
                            }
                        }
                        out.push(balls);
                    }
                }
            }
        }
    }
    out
}

/// A rigid placement: rotation (row-major) and translation, as a URDF `<origin>`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Placement {
    r: [f64; 9],
    p: [f64; 3],
}

impl Placement {
    /// The `<origin>` of `shape`: `Rz(yaw) Ry(pitch) Rx(roll)` and `xyz`.
    pub(crate) fn of(shape: &Shape) -> Placement {
        Placement { r: mpc_sim::scenario_run::rpy_matrix(shape.rpy), p: shape.xyz }
    }

    /// A point of the primitive's frame in the link frame.
    pub(crate) fn to_link(self, v: [f64; 3]) -> [f64; 3] {
        let r = &self.r;
        std::array::from_fn(|i| r[3 * i] * v[0] + r[3 * i + 1] * v[1] + r[3 * i + 2] * v[2] + self.p[i])
    }

    /// A point of the link frame in the primitive's frame.
    pub(crate) fn to_shape(self, v: [f64; 3]) -> [f64; 3] {
        let d = [v[0] - self.p[0], v[1] - self.p[1], v[2] - self.p[2]];
        let r = &self.r;
        std::array::from_fn(|i| r[i] * d[0] + r[3 + i] * d[1] + r[6 + i] * d[2])
    }
}

/// `v` on the [`STEP`] grid, `-0` as `0`.
pub(crate) fn snap(v: f64) -> f64 {
    let s = (v * STEPS_PER_METRE).round() / STEPS_PER_METRE;
    if s == 0.0 {
        0.0
    } else {
        s
    }
}

/// The smallest value of the [`STEP`] grid at least `v`.
pub(crate) fn snap_up(v: f64) -> f64 {
    let s = (v * STEPS_PER_METRE).ceil() / STEPS_PER_METRE;
    if s < v {
        s + STEP
    } else {
        s
    }
}

/// `balls` (primitive frame) placed in the link frame and rounded: centres to [`STEP`], radii
/// up by the centre's move, then up to [`STEP`]; with their overshoots over the primitive.
fn placed(shape: &Shape, at: &Placement, balls: &[Ball]) -> Cover {
    let mut out = Vec::with_capacity(balls.len());
    let mut each = Vec::with_capacity(balls.len());
    for b in balls {
        let exact = at.to_link(b.center);
        let center = exact.map(snap);
        let moved = norm(std::array::from_fn(|i| center[i] - exact[i]));
        let radius = snap_up(b.radius + moved);
        let ball = Ball { center, radius };
        each.push(overshoot(&shape.kind, &Ball { center: at.to_shape(center), radius }));
        out.push(ball);
    }
    let overshoot = each.iter().copied().fold(0.0, f64::max);
    Cover { balls: out, each, overshoot }
}

/// The covering of `shape` by at most `max` spheres (at least 1): the fewest spheres whose
/// overshoot is at most `tolerance` (ties: the smaller overshoot), else the smallest overshoot
/// (ties: the fewer spheres). Overshoots are compared to the micrometre, so that a layout is
/// not preferred for a difference of rounding.
pub(crate) fn cover(shape: &Shape, tolerance: f64, max: usize) -> Cover {
    let at = Placement::of(shape);
    let um = |v: f64| (v * 1e6).round() as i64;
    let candidates: Vec<Cover> =
        layouts(&shape.kind, max.max(1)).iter().map(|b| placed(shape, &at, b)).collect();
    let within = candidates
        .iter()
        .filter(|c| c.overshoot <= tolerance)
        .min_by_key(|c| (c.balls.len(), um(c.overshoot)));
    let best = within.or_else(|| candidates.iter().min_by_key(|c| (um(c.overshoot), c.balls.len())));
    best.cloned().unwrap_or_else(|| Cover { balls: Vec::new(), each: Vec::new(), overshoot: 0.0 })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shape(kind: ShapeKind) -> Shape {
        Shape { kind, xyz: [0.0; 3], rpy: [0.0; 3] }
    }

    /// Points of the primitive (its frame): a grid through its bounding box, corners and faces
    /// included, kept when inside.
    fn points(kind: &ShapeKind) -> Vec<[f64; 3]> {
        let half = match *kind {
            ShapeKind::Box { size } => size.map(|s| 0.5 * s),
            ShapeKind::Sphere { radius } => [radius; 3],
            ShapeKind::Cylinder { radius, length } => [radius, radius, 0.5 * length],
            ShapeKind::Capsule { radius, length } => [radius, radius, 0.5 * length + radius],
        };
        let n = 12;
        let mut out = Vec::new();
        for i in 0..=n {
            for j in 0..=n {
                for k in 0..=n {
                    let f = |m: usize, a: usize| half[a] * (2.0 * m as f64 / n as f64 - 1.0);
                    let p = [f(i, 0), f(j, 1), f(k, 2)];
                    if signed_distance(kind, p) <= 1e-12 {
                        out.push(p);
                    }
                }
            }
        }
        out
    }

    fn covers(c: &Cover, s: &Shape) {
        let at = Placement::of(s);
        for p in points(&s.kind) {
            let q = at.to_link(p);
            let inside =
                c.balls.iter().any(|b| norm(std::array::from_fn(|i| q[i] - b.center[i])) <= b.radius);
            assert!(inside, "{p:?} of {:?} in no sphere of {:?}", s.kind, c.balls);
        }
    }

    #[test]
    fn signed_distances_of_the_primitives() {
        let b = ShapeKind::Box { size: [2.0, 4.0, 6.0] };
        assert_eq!(signed_distance(&b, [0.0; 3]), -1.0);
        assert_eq!(signed_distance(&b, [4.0, 0.0, 0.0]), 3.0);
        assert!((signed_distance(&b, [4.0, 6.0, 3.0]) - 5.0).abs() < 1e-12);
        let c = ShapeKind::Cylinder { radius: 1.0, length: 2.0 };
        assert_eq!(signed_distance(&c, [0.0, 0.0, 0.5]), -0.5);
        assert!((signed_distance(&c, [4.0, 0.0, 5.0]) - 5.0).abs() < 1e-12);
        let k = ShapeKind::Capsule { radius: 0.5, length: 2.0 };
        assert_eq!(signed_distance(&k, [0.0, 0.0, 3.0]), 1.5);
        assert_eq!(signed_distance(&k, [1.5, 0.0, 0.2]), 1.0);
        assert_eq!(signed_distance(&ShapeKind::Sphere { radius: 1.0 }, [0.0, 3.0, 0.0]), 2.0);
    }

    #[test]
    fn a_sphere_is_itself() {
        let s = shape(ShapeKind::Sphere { radius: 0.1 });
        let c = cover(&s, 0.01, 8);
        assert_eq!(c.balls, vec![Ball { center: [0.0; 3], radius: 0.1 }]);
        assert_eq!(c.overshoot, 0.0);
    }

    #[test]
    fn every_layout_covers_its_primitive() {
        let kinds = [
            ShapeKind::Box { size: [0.3, 0.2, 0.1] },
            ShapeKind::Box { size: [0.05, 0.05, 0.4] },
            ShapeKind::Cylinder { radius: 0.05, length: 0.4 },
            ShapeKind::Cylinder { radius: 0.2, length: 0.05 },
            ShapeKind::Capsule { radius: 0.04, length: 0.3 },
            ShapeKind::Sphere { radius: 0.07 },
        ];
        for kind in kinds {
            let s = Shape { kind, xyz: [0.1, -0.2, 0.3], rpy: [0.3, -0.7, 1.1] };
            let at = Placement::of(&s);
            for balls in layouts(&kind, 12) {
                let c = placed(&s, &at, &balls);
                covers(&c, &s);
                // The overshoot of the printed spheres is the rounded layout's, within the
                // rounding (2 steps: the centre's move and the radius's).
                let exact = balls.iter().map(|b| overshoot(&kind, b)).fold(0.0, f64::max);
                assert!(c.overshoot <= exact + 2.0 * STEP * 3f64.sqrt(), "{kind:?}: {} {exact}", c.overshoot);
            }
        }
    }

    #[test]
    fn the_overshoot_is_the_farthest_point_of_the_balls() {
        // Sampled directions from each ball's centre: no surface point is farther from the box
        // than the stated overshoot, and the farthest is close to it.
        let kind = ShapeKind::Box { size: [0.3, 0.2, 0.1] };
        for balls in layouts(&kind, 6) {
            let stated = balls.iter().map(|b| overshoot(&kind, b)).fold(0.0, f64::max);
            let mut seen: f64 = 0.0;
            let n = 4000;
            for b in &balls {
                for i in 0..n {
                    // A Fibonacci sphere of directions.
                    let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
                    let phi = i as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt());
                    let rho = (1.0 - z * z).sqrt();
                    let p: [f64; 3] = std::array::from_fn(|a| {
                        b.center[a] + b.radius * [rho * phi.cos(), rho * phi.sin(), z][a]
                    });
                    seen = seen.max(signed_distance(&kind, p).max(0.0));
                }
            }
            assert!(seen <= stated + 1e-12, "{seen} > {stated}");
            assert!(seen >= stated - 2e-3, "{seen} far below {stated}");
        }
    }

    #[test]
    fn more_spheres_reach_a_tighter_tolerance() {
        let s = shape(ShapeKind::Capsule { radius: 0.05, length: 0.4 });
        let loose = cover(&s, 0.02, 16);
        let tight = cover(&s, 0.005, 16);
        assert!(loose.overshoot <= 0.02 && tight.overshoot <= 0.005, "{loose:?} {tight:?}");
        assert!(tight.balls.len() > loose.balls.len());
        // The fewest that reach it: one sphere fewer does not.
        let fewer = cover(&s, 0.005, tight.balls.len() - 1);
        assert!(fewer.overshoot > 0.005);
    }

    #[test]
    fn a_cylinder_on_its_axis_overshoots_at_least_its_radius_times_root2_minus_1() {
        // An end slice of half-thickness h about a ball on the axis overshoots
        // sqrt(r^2 + h^2) - min(r, h) >= (sqrt 2 - 1) r; with enough spheres that is reached.
        let r = 0.05;
        let c = cover(&shape(ShapeKind::Cylinder { radius: r, length: 0.5 }), 0.001, 12);
        let floor = (2f64.sqrt() - 1.0) * r;
        assert!(c.overshoot >= floor - 1e-12 && c.overshoot <= floor + 3.0 * STEP, "{}", c.overshoot);
        assert!(c.balls.len() <= 6, "{}", c.balls.len());
    }

    #[test]
    fn an_unreachable_tolerance_gives_the_smallest_overshoot_within_the_budget() {
        let s = shape(ShapeKind::Box { size: [0.4, 0.2, 0.2] });
        let c = cover(&s, 1e-4, 2);
        assert_eq!(c.balls.len(), 2);
        let one = cover(&s, 1e-4, 1);
        assert!(c.overshoot < one.overshoot);
    }
}
