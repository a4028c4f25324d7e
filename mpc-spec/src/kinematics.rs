//! Kinematic paths from a URDF: for a link, the joints from a root link down to it, with their
//! origins, axes and how each one moves.
//!
//! The spec decoder uses `link_path` for the end-effector and collision-sphere links (the
//! problem's states drive the joints), and [`tree`] gives every link of a URDF with every
//! movable joint as a variable, for tools and tests that check the forward kinematics of a whole
//! robot.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use crate::model::{JointMotion, KinJoint, LinkPath};
use crate::urdf::{self, ChainError, Joint, JointType, Urdf};

/// Why a path to a link could not be built.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum PathError {
    /// Walking up from the link never reaches the root; `top` is where the walk ended.
    NotBelow { top: String },
    /// A joint on the path moves but drives no variable (`joint`, its type).
    Unmodelled { joint: String, kind: String },
}

/// The path from `root` down to `link` (both links of the URDF). `motion` says how each
/// non-fixed joint on it moves (`None`: it drives no variable of the problem).
pub(crate) fn link_path(
    urdf: &Urdf,
    root: &str,
    link: &str,
    motion: &dyn Fn(&Joint) -> Option<JointMotion>,
) -> Result<LinkPath, PathError> {
    let chain = urdf.chain(root, link).map_err(|errors| {
        let top = match errors.into_iter().next() {
            Some(ChainError::NotBelow { top }) => top,
            Some(ChainError::UnknownLink { link, .. }) => link,
            None => link.to_string(),
        };
        PathError::NotBelow { top }
    })?;
    // Tip first, so a joint that drives nothing is the one nearest the link, as walking up finds it.
    let mut joints = Vec::with_capacity(chain.len());
    for j in chain.into_iter().rev() {
        let m = match j.joint_type {
            JointType::Fixed => JointMotion::Fixed,
            JointType::Revolute | JointType::Continuous | JointType::Prismatic => {
                motion(j).ok_or_else(|| PathError::Unmodelled {
                    joint: j.name.clone(),
                    kind: format!("{:?}", j.joint_type).to_lowercase(),
                })?
            }
            ref other => {
                return Err(PathError::Unmodelled {
                    joint: j.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                })
            }
        };
        joints.push(kin_joint(j, m));
    }
    joints.reverse();
    Ok(LinkPath { link: link.to_string(), joints })
}

fn kin_joint(j: &Joint, motion: JointMotion) -> KinJoint {
    KinJoint { name: j.name.clone(), xyz: *j.origin.xyz, rpy: *j.origin.rpy, axis: *j.axis.xyz, motion }
}

/// Whether a joint type moves along or about its axis.
fn prismatic(j: &Joint) -> bool {
    j.joint_type == JointType::Prismatic
}

/// The motion of joint `j` when `var` drives its leader: itself, or through a `<mimic>`.
pub(crate) fn motion_of(j: &Joint, var: usize, multiplier: f64, offset: f64) -> JointMotion {
    if prismatic(j) {
        JointMotion::Prismatic { var, multiplier, offset }
    } else {
        JointMotion::Revolute { var, multiplier, offset }
    }
}

/// Every link of a URDF below its root, with every movable joint that mimics no other one as a
/// variable ([`Tree::variables`], in file order) and mimic joints following their leaders
/// (chains of mimics composed).
#[derive(Debug, Clone, PartialEq)]
pub struct Tree {
    /// The root link (the one link that is no joint's child).
    pub root: String,
    /// The variables: names of the movable, non-mimic joints, in file order.
    pub variables: Vec<String>,
    /// Whether each variable is prismatic (m) rather than rotary (rad).
    pub prismatic: Vec<bool>,
    /// Every link reachable from the root (the root first, with an empty path), in file order.
    pub links: Vec<LinkPath>,
}

/// Reads a URDF and builds its [`Tree`]. Floating and planar joints are errors.
pub fn tree(path: impl AsRef<Path>) -> Result<Tree, String> {
    let path = path.as_ref();
    let urdf = urdf::read(path).map_err(|e| e.describe(path))?;
    let children: HashSet<&str> = urdf.robot.joints.iter().map(|j| j.child.link.as_str()).collect();
    let names = urdf.link_names();
    let roots: Vec<&str> = names.iter().copied().filter(|l| !children.contains(l)).collect();
    let [root] = roots.as_slice() else {
        return Err(format!("`{}` has {} root links ({:?}), not one", path.display(), roots.len(), roots));
    };
    let mut variables = Vec::new();
    let mut is_prismatic = Vec::new();
    let mut index: HashMap<&str, usize> = HashMap::new();
    for j in &urdf.robot.joints {
        let movable =
            matches!(j.joint_type, JointType::Revolute | JointType::Continuous | JointType::Prismatic);
        if movable && j.mimic.is_none() {
            index.insert(j.name.as_str(), variables.len());
            variables.push(j.name.clone());
            is_prismatic.push(prismatic(j));
        }
    }
    let by_name: HashMap<&str, &Joint> = urdf.robot.joints.iter().map(|j| (j.name.as_str(), j)).collect();
    let motion = |j: &Joint| -> Option<JointMotion> {
        // Follow mimic links up to a variable: q = m q_leader + o, composed.
        let (mut mult, mut off, mut at) = (1.0, 0.0, j);
        for _ in 0..=urdf.robot.joints.len() {
            match &at.mimic {
                None => return index.get(at.name.as_str()).map(|&v| motion_of(j, v, mult, off)),
                Some(m) => {
                    let (mm, mo) = (m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0));
                    (mult, off) = (mult * mm, mult * mo + off);
                    at = by_name.get(m.joint.as_str())?;
                }
            }
        }
        None
    };
    let mut links = Vec::new();
    for &l in &names {
        match link_path(&urdf, root, l, &motion) {
            Ok(p) => links.push(p),
            Err(PathError::NotBelow { top }) => {
                return Err(format!("link `{l}` is not below the root `{root}` (its path ends at `{top}`)"))
            }
            Err(PathError::Unmodelled { joint, kind }) => {
                return Err(format!("joint `{joint}` above link `{l}` is {kind}: no variable drives it"))
            }
        }
    }
    Ok(Tree { root: root.to_string(), variables, prismatic: is_prismatic, links })
}

/// A primitive of a link's `<visual>` or `<collision>`, placed by its `<origin>` in the link
/// frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Shape {
    /// What it is, with its sizes (m).
    pub kind: ShapeKind,
    /// The `<origin>`'s `xyz` (m).
    pub xyz: [f64; 3],
    /// The `<origin>`'s `rpy` (rad).
    pub rpy: [f64; 3],
}

/// The primitives of URDF geometry (meshes are counted, not read: [`LinkGeometry::meshes`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ShapeKind {
    /// A box of edges `size` along the frame's axes.
    Box {
        /// Edges (m).
        size: [f64; 3],
    },
    /// A cylinder along the frame's z axis, centred on the origin.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Length (m).
        length: f64,
    },
    /// A capsule along the frame's z axis: a cylinder of `length` with hemispheres at its ends.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Length of the cylinder between the hemispheres' centres (m).
        length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
}

/// A link's geometry as the URDF gives it, and where the link hangs in the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkGeometry {
    /// The link's name.
    pub link: String,
    /// The joint of which it is the child, and that joint's parent link (`None` for the root).
    pub parent: Option<(String, String)>,
    /// The primitives of its `<visual>` elements.
    pub visual: Vec<Shape>,
    /// The primitives of its `<collision>` elements.
    pub collision: Vec<Shape>,
    /// How many of its `<visual>` and `<collision>` elements are meshes.
    pub meshes: usize,
    /// How many of its `<collision>` elements are meshes (counted in [`LinkGeometry::meshes`]).
    pub collision_meshes: usize,
}

/// Every link of a URDF (in file order: `<link>` elements, then links that only joints name),
/// with its primitives and its parent, for drawing the robot.
///
/// # Errors
/// A URDF that cannot be read (the message names the file and the place).
pub fn geometry(path: impl AsRef<Path>) -> Result<Vec<LinkGeometry>, String> {
    let path = path.as_ref();
    let urdf = urdf::read(path).map_err(|e| e.describe(path))?;
    let mut parent: HashMap<&str, (&str, &str)> = HashMap::new();
    for j in &urdf.robot.joints {
        parent.entry(j.child.link.as_str()).or_insert((j.name.as_str(), j.parent.link.as_str()));
    }
    let shape = |g: &urdf_rs::Geometry, o: &urdf_rs::Pose| -> Option<Shape> {
        let kind = match *g {
            urdf_rs::Geometry::Box { ref size } => ShapeKind::Box { size: **size },
            urdf_rs::Geometry::Cylinder { radius, length } => ShapeKind::Cylinder { radius, length },
            urdf_rs::Geometry::Capsule { radius, length } => ShapeKind::Capsule { radius, length },
            urdf_rs::Geometry::Sphere { radius } => ShapeKind::Sphere { radius },
            urdf_rs::Geometry::Mesh { .. } => return None,
        };
        Some(Shape { kind, xyz: *o.xyz, rpy: *o.rpy })
    };
    let by_name: HashMap<&str, &urdf_rs::Link> =
        urdf.robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let links = urdf.link_names();
    Ok(links
        .into_iter()
        .map(|name| {
            let link = by_name.get(name);
            let visual: Vec<Shape> = link
                .map(|l| l.visual.iter().filter_map(|v| shape(&v.geometry, &v.origin)).collect())
                .unwrap_or_default();
            let collision: Vec<Shape> = link
                .map(|l| l.collision.iter().filter_map(|c| shape(&c.geometry, &c.origin)).collect())
                .unwrap_or_default();
            let is_mesh = |g: &urdf_rs::Geometry| matches!(g, urdf_rs::Geometry::Mesh { .. });
            let collision_meshes =
                link.map_or(0, |l| l.collision.iter().filter(|c| is_mesh(&c.geometry)).count());
            let meshes = collision_meshes
                + link.map_or(0, |l| l.visual.iter().filter(|v| is_mesh(&v.geometry)).count());
            LinkGeometry {
                link: name.to_string(),
                parent: parent.get(name).map(|&(j, p)| (j.to_string(), p.to_string())),
                visual,
                collision,
                meshes,
                collision_meshes,
            }
        })
        .collect())
}
