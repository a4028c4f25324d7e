//! The robot geometry a scenario's closed loop needs ([`mpc_sim::scenario_run::Geometry`]),
//! from the spec at run time: the end effector and the spheres evaluated from the problem's own
//! expression graph (as `mpc fk` does), the base's clearance points, and the pose of the
//! sensor's link, any link of the URDF (joints off the spec's chain held at 0), composed from
//! the URDF's joints.

use std::sync::Arc;

use mpc_codegen::ocp::Geometry as GraphGeometry;
use mpc_codegen::sym::{Arg, Graph, Id};
use mpc_runtime::math::pose_from_matrix;
use mpc_sim::scenario::Scenario;
use mpc_sim::scenario_run::{BasePoint, Geometry, LinkPose, StateFn};
use mpc_spec::{BaseKind, JointMotion, KinJoint, LinkPath, PointLocation, Problem};

/// The URDF a spec reads, if any.
pub(crate) fn urdf_of(problem: &Problem) -> Option<&std::path::Path> {
    problem
        .inputs
        .iter()
        .map(|p| p.as_path())
        .find(|p| p.extension().is_some_and(|e| e == "urdf"))
        .or_else(|| problem.inputs.get(1).map(|p| p.as_path()))
}

/// A graph of the kinematics' outputs at the state (inputs `W` 0..nx): the end effector's 12
/// numbers (rotation row-major, then position), then 3 per sphere.
struct Evaluator {
    graph: Graph,
    outputs: Vec<Id>,
    end_effector: bool,
    spheres: usize,
}

impl Evaluator {
    fn new(problem: &Problem) -> Option<Self> {
        let k = problem.kinematics.as_ref()?;
        let mut g = Graph::new();
        let x: Vec<Id> = (0..problem.nx()).map(|i| g.input(Arg::W, i)).collect();
        let geo = GraphGeometry::new(&mut g, problem, k, &x);
        let mut outputs = Vec::new();
        let ee = geo.end_effector(&mut g, k);
        if let Some((p, r)) = &ee {
            outputs.extend(r.iter().flatten());
            outputs.extend(p);
        }
        for i in 0..k.spheres.len() {
            let c = geo.sphere_center(&mut g, k, i);
            outputs.extend(c);
        }
        Some(Evaluator { graph: g, outputs, end_effector: ee.is_some(), spheres: k.spheres.len() })
    }

    fn eval(&self, x: &[f64]) -> Vec<f64> {
        let input = |i: mpc_codegen::sym::Input| match (i.arg, x.get(i.index as usize)) {
            (Arg::W, Some(&v)) => v,
            _ => 0.0,
        };
        self.graph.eval(&self.outputs, &input)
    }
}

/// A rigid transform: rotation (row-major) and translation.
#[derive(Debug, Clone, Copy)]
struct Tf {
    r: [f64; 9],
    p: [f64; 3],
}

impl Tf {
    const I: Tf = Tf { r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], p: [0.0; 3] };

    fn then(&self, o: &Tf) -> Tf {
        let mut r = [0.0; 9];
        for i in 0..3 {
            for j in 0..3 {
                r[3 * i + j] = (0..3).map(|k| self.r[3 * i + k] * o.r[3 * k + j]).sum();
            }
        }
        let q = self.apply(o.p);
        Tf { r, p: [q[0] + self.p[0], q[1] + self.p[1], q[2] + self.p[2]] }
    }

    fn apply(&self, v: [f64; 3]) -> [f64; 3] {
        let r = &self.r;
        [
            r[0] * v[0] + r[1] * v[1] + r[2] * v[2],
            r[3] * v[0] + r[4] * v[1] + r[5] * v[2],
            r[6] * v[0] + r[7] * v[1] + r[8] * v[2],
        ]
    }

    fn inverse(&self) -> Tf {
        let r = &self.r;
        let rt = [r[0], r[3], r[6], r[1], r[4], r[7], r[2], r[5], r[8]];
        let t = Tf { r: rt, p: [0.0; 3] }.apply(self.p);
        Tf { r: rt, p: [-t[0], -t[1], -t[2]] }
    }

    /// `Rz(yaw) Ry(pitch) Rx(roll)` and `xyz`, as a URDF `<origin>`.
    fn origin(xyz: [f64; 3], rpy: [f64; 3]) -> Tf {
        Tf { r: mpc_sim::scenario_run::rpy_matrix(rpy), p: xyz }
    }

    /// A rotation by `angle` about the unit `axis` (Rodrigues).
    fn about(axis: [f64; 3], angle: f64) -> Tf {
        let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
        let [x, y, z] = if n > 0.0 { [axis[0] / n, axis[1] / n, axis[2] / n] } else { [1.0, 0.0, 0.0] };
        let (s, c) = angle.sin_cos();
        let t = 1.0 - c;
        Tf {
            r: [
                t * x * x + c,
                t * x * y - s * z,
                t * x * z + s * y,
                t * x * y + s * z,
                t * y * y + c,
                t * y * z - s * x,
                t * x * z - s * y,
                t * y * z + s * x,
                t * z * z + c,
            ],
            p: [0.0; 3],
        }
    }
}

/// The pose of a path's link relative to the path's root, with joint variable `v` at `q(v)`.
fn path_pose(joints: &[KinJoint], q: &dyn Fn(usize) -> Option<f64>) -> Tf {
    let mut t = Tf::I;
    for j in joints {
        t = t.then(&Tf::origin(j.xyz, j.rpy));
        let n = (j.axis[0].powi(2) + j.axis[1].powi(2) + j.axis[2].powi(2)).sqrt().max(1e-300);
        let axis = [j.axis[0] / n, j.axis[1] / n, j.axis[2] / n];
        match j.motion {
            JointMotion::Fixed => {}
            JointMotion::Revolute { var, multiplier, offset } => {
                t = t.then(&Tf::about(axis, q(var).map_or(0.0, |v| multiplier * v + offset)));
            }
            JointMotion::Prismatic { var, multiplier, offset } => {
                let d = q(var).map_or(0.0, |v| multiplier * v + offset);
                t = t.then(&Tf { r: Tf::I.r, p: [axis[0] * d, axis[1] * d, axis[2] * d] });
            }
        }
    }
    t
}

/// Every link of the spec's URDF, placed in the map frame at any state: the base pose, the
/// root's offset in the base frame (`base.root_offset`), the inverse of the chain root's pose
/// in the URDF, the link's pose. A joint on the spec's chain
/// moves as the spec drives it (its couplings and mimics); another follows the state of its
/// name, else stays at 0 (the same rule as `mpc fk`'s links and the replay page).
pub(crate) struct Links {
    /// Each link's joints from the URDF's root, their variables the problem's states.
    paths: Vec<LinkPath>,
    /// The index of the chain's root in `paths`.
    root: usize,
    /// Whether the first three states are the base pose.
    moving: bool,
    /// Where the chain's root sits in the base frame (`base.root_offset`).
    offset: [f64; 3],
}

impl Links {
    /// The links of `problem`'s URDF.
    ///
    /// # Errors
    /// A spec without a URDF, or a URDF that cannot be read as a tree.
    pub(crate) fn new(problem: &Problem) -> Result<Links, String> {
        let urdf = urdf_of(problem).ok_or_else(|| format!("`{}` has no URDF", problem.name))?;
        let tree = mpc_spec::kinematics::tree(urdf)?;
        let k = problem.kinematics.as_ref();
        let spec: std::collections::HashMap<&str, &KinJoint> =
            k.iter().flat_map(|k| &k.links).flat_map(|l| &l.joints).map(|j| (j.name.as_str(), j)).collect();
        let state =
            |v: usize| tree.variables.get(v).and_then(|n| problem.states.iter().position(|s| s.name == *n));
        let to_states = |j: &KinJoint| -> KinJoint {
            if let Some(s) = spec.get(j.name.as_str()) {
                return (*s).clone();
            }
            let motion = match j.motion {
                JointMotion::Revolute { var, multiplier, offset } => state(var)
                    .map_or(JointMotion::Fixed, |var| JointMotion::Revolute { var, multiplier, offset }),
                JointMotion::Prismatic { var, multiplier, offset } => state(var)
                    .map_or(JointMotion::Fixed, |var| JointMotion::Prismatic { var, multiplier, offset }),
                JointMotion::Fixed => JointMotion::Fixed,
            };
            KinJoint { motion, ..j.clone() }
        };
        let paths: Vec<LinkPath> = tree
            .links
            .iter()
            .map(|l| LinkPath { link: l.link.clone(), joints: l.joints.iter().map(to_states).collect() })
            .collect();
        let root_name = k.map_or(tree.root.as_str(), |k| k.root.as_str());
        let root = paths
            .iter()
            .position(|l| l.link == root_name)
            .ok_or_else(|| format!("the URDF `{}` has no link `{root_name}`", urdf.display()))?;
        Ok(Links { paths, root, moving: problem.base != BaseKind::Fixed, offset: problem.root_offset })
    }

    /// Each link's joints from the URDF's root, their variables the problem's states (a joint
    /// no state drives is fixed at 0), in the URDF's order.
    pub(crate) fn paths(&self) -> &[LinkPath] {
        &self.paths
    }

    /// The index of the chain's root in [`Links::paths`].
    pub(crate) fn root(&self) -> usize {
        self.root
    }

    /// The links' names, in the URDF's order.
    pub(crate) fn names(&self) -> impl Iterator<Item = &str> {
        self.paths.iter().map(|l| l.link.as_str())
    }

    /// The index of link `name`.
    pub(crate) fn find(&self, name: &str) -> Option<usize> {
        self.paths.iter().position(|l| l.link == name)
    }

    /// The map-frame pose of link `i` at state `x`.
    pub(crate) fn pose(&self, i: usize, x: &[f64]) -> LinkPose {
        let q = |v: usize| x.get(v).copied();
        let rel = path_pose(&self.paths[self.root].joints, &q)
            .inverse()
            .then(&path_pose(&self.paths[i].joints, &q));
        let base = match (self.moving, x.get(..3)) {
            (true, Some(&[bx, by, th])) => {
                let (s, c) = th.sin_cos();
                Tf { r: [c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0], p: [bx, by, 0.0] }
            }
            _ => Tf::I,
        };
        let t = base.then(&Tf { r: Tf::I.r, p: self.offset }).then(&rel);
        LinkPose { p: t.p, r: t.r }
    }
}

/// The pose function of link `link` of the spec's URDF, in the map frame ([`Links::pose`]).
///
/// # Errors
/// A URDF that cannot be read as a tree, or a link it lacks.
fn link_pose_fn(problem: &Problem, link: &str) -> Result<StateFn<LinkPose>, String> {
    let links = Links::new(problem)?;
    let i = links.find(link).ok_or_else(|| {
        let urdf = urdf_of(problem).map(|u| u.display().to_string()).unwrap_or_default();
        format!("the URDF `{urdf}` has no link `{link}`")
    })?;
    Ok(Arc::new(move |x: &[f64]| links.pose(i, x)))
}

/// The loop's geometry of `problem` for `scenario`.
///
/// # Errors
/// When the sensor's link cannot be placed.
pub(crate) fn of(problem: &Problem, scenario: &Scenario) -> Result<Geometry, String> {
    let eval = Evaluator::new(problem).map(Arc::new);
    let end_effector = eval.clone().filter(|e| e.end_effector).map(|e| {
        Arc::new(move |x: &[f64]| {
            let v = e.eval(x);
            let m: [f64; 12] = v[..12].try_into().expect("12 values");
            pose_from_matrix(&m)
        }) as StateFn<[f64; 7]>
    });
    let spheres = eval.clone().filter(|e| e.spheres > 0).map(|e| {
        Arc::new(move |x: &[f64]| {
            let v = e.eval(x);
            let at = if e.end_effector { 12 } else { 0 };
            v[at..at + 3 * e.spheres].to_vec()
        }) as StateFn<Vec<f64>>
    });
    let k = problem.kinematics.as_ref();
    let obstacles = problem.obstacles.as_ref();
    let base_points = obstacles
        .map(|o| {
            o.points
                .iter()
                .map(|p| {
                    let PointLocation::BaseFrame { x, y } = p.location;
                    BasePoint { name: p.name.clone(), offset: [x, y], radius: p.clearance(o.d_safe) }
                })
                .collect()
        })
        .unwrap_or_default();
    let sensor_link = match &scenario.sensor.link {
        Some(l) => Some(link_pose_fn(problem, &l.value)?),
        None => None,
    };
    Ok(Geometry {
        end_effector,
        spheres,
        sphere_radii: k.map(|k| k.spheres.iter().map(|s| s.radius).collect()).unwrap_or_default(),
        sphere_margin: obstacles.map_or(0.0, |o| o.sphere_margin),
        base_points,
        sensor_link,
        voxel_size: obstacles.map_or(0.2, |o| o.voxel_size),
    })
}

/// What [`Scenario::check`] needs of `problem`.
pub(crate) fn facts(problem: &Problem) -> mpc_sim::scenario::SpecFacts {
    let links = urdf_of(problem)
        .and_then(|u| mpc_spec::kinematics::tree(u).ok())
        .map(|t| t.links.into_iter().map(|l| l.link).collect())
        .unwrap_or_default();
    mpc_sim::scenario::SpecFacts {
        spec: problem.spec_path.clone(),
        robot: problem.name.clone(),
        state_names: problem.states.iter().map(|s| s.name.clone()).collect(),
        moving_base: problem.base != BaseKind::Fixed,
        end_effector: problem.kinematics.as_ref().is_some_and(|k| k.end_effector.is_some()),
        obstacle_dim: problem.obstacles.as_ref().map_or(0, |o| o.dimension),
        links,
    }
}
