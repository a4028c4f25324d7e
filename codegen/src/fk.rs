//! Forward kinematics as expression graphs: the map-frame pose of a link as a function of the
//! stage's state.
//!
//! A link's path from the kinematic root alternates constant transforms (joint origins, fixed
//! joints) and joint motions. The constant transforms between two movable joints are composed
//! here, at generation time, with nalgebra (`Isometry3`, `UnitQuaternion`); only what depends on
//! the state becomes graph nodes: one rotation (`cos`, `sin` of the joint angle) or translation
//! per movable joint, and the products with the running pose. Paths are built root first with
//! the same operations in the same order, so two links that share a prefix (every arm sphere and
//! the end effector up to the wrist) share its nodes: the graph's hash-consing makes the common
//! prefix one computation.

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

use mpc_spec::{JointMotion, KinJoint, LinkPath};

use crate::sym::{Graph, Id};

/// Entries this close to zero in a composed constant transform are taken as structural zeros
/// (rotations about coordinate axes give `cos(pi/2) = 6e-17`); far below the 1e-10 the forward
/// kinematics is checked to.
const SNAP: f64 = 1e-15;

/// `v`, or 0 when it is within [`SNAP`] of it.
fn snap(v: f64) -> f64 {
    if v.abs() < SNAP {
        0.0
    } else {
        v
    }
}

/// A rigid transform whose entries are graph nodes: `x_parent = r x_child + p`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Pose {
    /// Rotation, row-major.
    pub r: [[Id; 3]; 3],
    /// Translation.
    pub p: [Id; 3],
}

impl Pose {
    /// The identity.
    pub fn identity(g: &mut Graph) -> Pose {
        let (z, o) = (g.constant(0.0), g.constant(1.0));
        Pose { r: [[o, z, z], [z, o, z], [z, z, o]], p: [z, z, z] }
    }

    /// A planar base pose: translation `(x, y, 0)` and yaw `theta`.
    pub fn planar(g: &mut Graph, x: Id, y: Id, theta: Id) -> Pose {
        let (z, o) = (g.constant(0.0), g.constant(1.0));
        let (c, s) = (g.cos(theta), g.sin(theta));
        let ns = g.neg(s);
        Pose { r: [[c, ns, z], [s, c, z], [z, z, o]], p: [x, y, z] }
    }

    /// A constant transform.
    pub fn constant(g: &mut Graph, iso: &Isometry3<f64>) -> Pose {
        let m = iso.rotation.to_rotation_matrix().into_inner();
        let t = iso.translation.vector;
        let r = [0, 1, 2].map(|i| [0, 1, 2].map(|j| g.constant(snap(m[(i, j)]))));
        let p = [t.x, t.y, t.z].map(|v| g.constant(snap(v)));
        Pose { r, p }
    }

    /// `self * other`.
    pub fn compose(&self, g: &mut Graph, other: &Pose) -> Pose {
        let zero = g.constant(0.0);
        let mut r = [[zero; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                let terms: Vec<Id> = (0..3).map(|k| g.mul(self.r[i][k], other.r[k][j])).collect();
                r[i][j] = g.sum(terms);
            }
        }
        let p = self.apply(g, other.p);
        Pose { r, p }
    }

    /// The point `v` (child frame) in the parent frame: `r v + p`.
    pub fn apply(&self, g: &mut Graph, v: [Id; 3]) -> [Id; 3] {
        [0, 1, 2].map(|i| {
            let products: Vec<Id> = (0..3).map(|k| g.mul(self.r[i][k], v[k])).collect();
            let rotated = g.sum(products);
            g.add(rotated, self.p[i])
        })
    }

    /// A constant point `v` in the parent frame.
    pub fn apply_const(&self, g: &mut Graph, v: [f64; 3]) -> [Id; 3] {
        let v = v.map(|c| g.constant(c));
        self.apply(g, v)
    }
}

/// The joint origin `Trans(xyz) Rz(yaw) Ry(pitch) Rx(roll)`, as URDF defines it.
pub fn origin(j: &KinJoint) -> Isometry3<f64> {
    let [x, y, z] = j.xyz;
    let [roll, pitch, yaw] = j.rpy;
    Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::from_euler_angles(roll, pitch, yaw))
}

/// The joint axis, normalized (`x` for a zero axis, which URDF does not allow).
fn axis(j: &KinJoint) -> Unit<Vector3<f64>> {
    let [x, y, z] = j.axis;
    Unit::try_new(Vector3::new(x, y, z), 1e-12).unwrap_or_else(Vector3::x_axis)
}

/// The motion of a movable joint at position `q` (a node), premultiplied by the constant
/// transform `pre` accumulated since the last movable joint: `pre * Motion(q)`, built so that a
/// rotation about a coordinate axis costs only its nonzero entries.
fn moving(g: &mut Graph, pre: &Isometry3<f64>, j: &KinJoint, q: Id) -> Pose {
    let a = axis(j);
    let m = pre.rotation.to_rotation_matrix().into_inner();
    let t = pre.translation.vector;
    let p = [t.x, t.y, t.z].map(|v| g.constant(snap(v)));
    match j.motion {
        JointMotion::Fixed => Pose::constant(g, pre),
        JointMotion::Revolute { .. } => {
            // R(q) = cos q I + sin q [a]x + (1 - cos q) a a'  =  a a' + cos q (I - a a') + sin q [a]x
            let aa: Matrix3<f64> = a.into_inner() * a.transpose();
            let k = Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0);
            // pre.R * R(q) = (pre.R a a') + cos q (pre.R (I - a a')) + sin q (pre.R [a]x)
            let (m0, mc, ms) = (m * aa, m * (Matrix3::identity() - aa), m * k);
            let (cq, sq) = (g.cos(q), g.sin(q));
            let mut entry = |i: usize, jj: usize| {
                let k0 = g.constant(snap(m0[(i, jj)]));
                let kc = g.constant(snap(mc[(i, jj)]));
                let ks = g.constant(snap(ms[(i, jj)]));
                let tc = g.mul(kc, cq);
                let ts = g.mul(ks, sq);
                let t = g.add(tc, ts);
                g.add(t, k0)
            };
            let r = [0, 1, 2].map(|i| [0, 1, 2].map(|jj| entry(i, jj)));
            Pose { r, p }
        }
        JointMotion::Prismatic { .. } => {
            // pre * Trans(q a): rotation pre.R, translation pre.p + q (pre.R a).
            let d = m * a.into_inner();
            let r = [0, 1, 2].map(|i| [0, 1, 2].map(|jj| g.constant(snap(m[(i, jj)]))));
            let mut p = p;
            for (i, pi) in p.iter_mut().enumerate() {
                let k = g.constant(snap(d[i]));
                let t = g.mul(k, q);
                *pi = g.add(t, *pi);
            }
            Pose { r, p }
        }
    }
}

/// The pose of `path`'s link: `base * (root to link)`, where `vars[i]` is the node of variable
/// `i` (a state of the problem, or a tree variable).
pub fn link_pose(g: &mut Graph, base: &Pose, path: &LinkPath, vars: &[Id]) -> Pose {
    let mut pose = *base;
    let mut pre = Isometry3::identity();
    for j in &path.joints {
        pre *= origin(j);
        let (var, mult, off) = match j.motion {
            JointMotion::Fixed => continue,
            JointMotion::Revolute { var, multiplier, offset }
            | JointMotion::Prismatic { var, multiplier, offset } => (var, multiplier, offset),
        };
        let Some(&v) = vars.get(var) else { continue };
        let q = if mult == 1.0 && off == 0.0 {
            v
        } else {
            let m = g.constant(mult);
            let scaled = g.mul(m, v);
            let o = g.constant(off);
            g.add(scaled, o)
        };
        let step = moving(g, &pre, j, q);
        pose = pose.compose(g, &step);
        pre = Isometry3::identity();
    }
    if pre != Isometry3::identity() {
        let tail = Pose::constant(g, &pre);
        pose = pose.compose(g, &tail);
    }
    pose
}
