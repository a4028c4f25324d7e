//! The clearance a solution's plan predicts, over every stage of the horizon (issue 34): for each
//! stage `0..=N`, each clearance body (the base's points, then the arm's spheres) and each
//! obstacle point of that stage, the distance from the body to the point minus the body's radius
//! (`d_safe` or the point's own radius for a base point, measured in the plane; the sphere's
//! radius plus `sphere_margin` for a sphere, in space for 3-D points). The CBF rows constrain
//! only the first `cbf_stages` transitions; this looks at all of them, from the spec's own
//! kinematics (the expression graph `mpc fk` evaluates), independent of the backend that solved.

use mpc_codegen::ocp::Geometry;
use mpc_codegen::sym::{Arg, Graph, Id};
use mpc_spec::{PointLocation, Problem};

use crate::instance::Dims;

/// The smallest predicted clearance of a plan, and where it is.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PlanClearance {
    /// The smallest clearance over all stages `0..=N`, bodies and obstacle points (m).
    pub min_m: f64,
    /// Its stage.
    pub stage: usize,
    /// Its body: a base point's name, or `sphere <i> (<link>)`.
    pub body: String,
    /// The smallest clearance over the stages the CBF rows reach, `0..=M` (m).
    pub cbf_min_m: f64,
}

/// One clearance body: where it is at a state, its radius and whether it is planar.
struct Body {
    name: String,
    radius: f64,
    planar: bool,
}

/// The plan clearance of the states `x` (`(N + 1) x NX`, stage-major) against the obstacle points
/// `obstacles` (`[d.nobs][N + 1][D]`: the points an instance gives, without its padding), with the run-time values `tuning` applied over the spec's
/// (`obstacles.d_safe`, `obstacles.sphere_margin`, `obstacles.points.<name>.radius`). `None` when
/// the problem has no obstacles or no clearance body, or no point is given.
pub(crate) fn of(
    problem: &Problem,
    d: Dims,
    x: &[f64],
    obstacles: &[f64],
    tuning: &[(String, f64)],
) -> Option<PlanClearance> {
    let obs = problem.obstacles.as_ref().filter(|o| o.count > 0 && d.nobs > 0)?;
    let value =
        |name: &str, spec: f64| tuning.iter().rev().find(|(n, _)| n == name).map_or(spec, |(_, v)| *v);
    let d_safe = value("obstacles.d_safe", obs.d_safe);
    let margin = value("obstacles.sphere_margin", obs.sphere_margin);
    let mut bodies: Vec<Body> = obs
        .points
        .iter()
        .map(|p| Body {
            name: p.name.clone(),
            radius: p.radius.map_or(d_safe, |r| value(&format!("obstacles.points.{}.radius", p.name), r)),
            planar: true,
        })
        .collect();
    if let Some(k) = &problem.kinematics {
        for (i, s) in k.spheres.iter().enumerate() {
            let name = format!("sphere {i} ({})", k.links[s.link].link);
            bodies.push(Body { name, radius: s.radius + margin, planar: d.obs_dim == 2 });
        }
    }
    if bodies.is_empty() || x.len() != (d.n + 1) * d.nx || obstacles.len() != d.nobs * (d.n + 1) * d.obs_dim {
        return None;
    }
    let positions = Positions::new(problem);
    let mut best =
        PlanClearance { min_m: f64::INFINITY, stage: 0, body: String::new(), cbf_min_m: f64::INFINITY };
    for stage in 0..=d.n {
        let at = positions.at(&x[stage * d.nx..(stage + 1) * d.nx]);
        for (b, body) in bodies.iter().enumerate() {
            let p = at[b];
            let dims = if body.planar { 2 } else { d.obs_dim.min(3) };
            for j in 0..d.nobs {
                let o = &obstacles[(j * (d.n + 1) + stage) * d.obs_dim..][..d.obs_dim];
                let dist = (0..dims).map(|c| (p[c] - o[c]).powi(2)).sum::<f64>().sqrt();
                let clearance = dist - body.radius;
                if stage <= d.m {
                    best.cbf_min_m = best.cbf_min_m.min(clearance);
                }
                if clearance < best.min_m {
                    (best.min_m, best.stage, best.body) = (clearance, stage, body.name.clone());
                }
            }
        }
    }
    Some(best)
}

/// The map-frame positions of the clearance bodies at a state: the base points from the base pose,
/// the spheres' centres from the spec's kinematics graph.
struct Positions {
    /// Base-frame offsets of the base points, and the indices of `x`, `y`, `theta` (a moving base).
    base: Vec<[f64; 2]>,
    pose: Option<[usize; 3]>,
    graph: Graph,
    spheres: Vec<Id>,
}

impl Positions {
    fn new(problem: &Problem) -> Positions {
        let base = problem.obstacles.as_ref().map_or(Vec::new(), |o| {
            o.points
                .iter()
                .map(|p| {
                    let PointLocation::BaseFrame { x, y } = p.location;
                    [x, y]
                })
                .collect()
        });
        let pose = match (
            problem.state_index(mpc_spec::StateKind::BaseX),
            problem.state_index(mpc_spec::StateKind::BaseY),
            problem.state_index(mpc_spec::StateKind::BaseHeading),
        ) {
            (Some(x), Some(y), Some(t)) => Some([x, y, t]),
            _ => None,
        };
        let mut graph = Graph::new();
        let mut spheres = Vec::new();
        if let Some(k) = &problem.kinematics {
            let x: Vec<Id> = (0..problem.nx()).map(|i| graph.input(Arg::W, i)).collect();
            let geo = Geometry::new(&mut graph, problem, k, &x);
            for i in 0..k.spheres.len() {
                spheres.extend(geo.sphere_center(&mut graph, k, i));
            }
        }
        Positions { base, pose, graph, spheres }
    }

    /// Every body's position at the state `x`, base points first (z = 0).
    fn at(&self, x: &[f64]) -> Vec<[f64; 3]> {
        let (px, py, th) = self.pose.map_or((0.0, 0.0, 0.0), |[i, j, t]| (x[i], x[j], x[t]));
        let (s, c) = th.sin_cos();
        let mut out: Vec<[f64; 3]> =
            self.base.iter().map(|[ox, oy]| [px + c * ox - s * oy, py + s * ox + c * oy, 0.0]).collect();
        if !self.spheres.is_empty() {
            let input = |i: mpc_codegen::sym::Input| match (i.arg, x.get(i.index as usize)) {
                (Arg::W, Some(&v)) => v,
                _ => 0.0,
            };
            let v = self.graph.eval(&self.spheres, &input);
            out.extend(v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
        }
        out
    }
}
