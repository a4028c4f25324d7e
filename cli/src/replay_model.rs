//! The robot as `replay.html` draws it (`mpc_sim::replay`, `docs/replay.md`): every link of the
//! spec's URDF tree with the joint that carries it, each joint driven as the problem drives it
//! (the spec's own joint motions, couplings and mimics; a joint no state drives stays at 0, as in
//! `mpc fk`), each link's shapes (its visual primitives, else its collision primitives, else,
//! for a link drawn only by meshes the repository does not ship, capsules from its origin to its
//! children's joint origins: [`skeleton`]), the base's clearance circles and the collision
//! spheres' radii.

use std::collections::HashMap;

use mpc_spec::kinematics::{LinkGeometry, Shape, ShapeKind};
use mpc_spec::{BaseKind, JointMotion, LinkPath, PointLocation, Problem};
use serde_json::{json, Value};

/// The radius (m) of the capsules drawn for links that only meshes draw.
const SEGMENT_RADIUS: f64 = 0.035;
/// A link frame's origin.
const ORIGIN: [f64; 3] = [0.0; 3];

fn shape_json(s: &Shape) -> Value {
    let mut v = match s.kind {
        ShapeKind::Box { size } => json!({ "kind": "box", "size": size }),
        ShapeKind::Cylinder { radius, length } => {
            json!({ "kind": "cylinder", "radius": radius, "length": length })
        }
        ShapeKind::Capsule { radius, length } => {
            json!({ "kind": "capsule", "radius": radius, "length": length })
        }
        ShapeKind::Sphere { radius } => json!({ "kind": "sphere", "radius": radius }),
    };
    v["xyz"] = json!(s.xyz);
    v["rpy"] = json!(s.rpy);
    v
}

/// A link's shapes: visual primitives, else collision primitives, else segments to the joint
/// origins of `children` (a sphere for a mesh-only link without any).
fn shapes_of(g: Option<&LinkGeometry>, children: &[[f64; 3]]) -> (Vec<Value>, &'static str) {
    if let Some(g) = g {
        if !g.visual.is_empty() {
            return (g.visual.iter().map(shape_json).collect(), "visual");
        }
        if !g.collision.is_empty() {
            return (g.collision.iter().map(shape_json).collect(), "collision");
        }
    }
    if g.is_none_or(|g| g.meshes == 0) && children.is_empty() {
        return (Vec::new(), "none");
    }
    let segments: Vec<Value> = if children.is_empty() {
        vec![json!({ "kind": "segment", "from": ORIGIN, "to": ORIGIN, "radius": SEGMENT_RADIUS })]
    } else {
        children
            .iter()
            .map(|c| json!({ "kind": "segment", "from": ORIGIN, "to": c, "radius": SEGMENT_RADIUS }))
            .collect()
    };
    (segments, "joints")
}

/// The skeleton: for each link drawn by capsules, the joint origins of the children it joins.
/// A mesh-only link joins the children whose subtree has geometry (not a sensor's or a
/// microphone's bare frame); a link without any geometry joins none (it is a frame), unless the
/// whole URDF has none (a bare kinematic model), where every link joins all its children.
fn skeleton(
    paths: &[LinkPath],
    geometry: &HashMap<&str, &LinkGeometry>,
    parents: &[Option<usize>],
) -> Vec<Vec<[f64; 3]>> {
    let n = paths.len();
    let has = |i: usize| {
        geometry
            .get(paths[i].link.as_str())
            .is_some_and(|g| !g.visual.is_empty() || !g.collision.is_empty() || g.meshes > 0)
    };
    let mut substantial: Vec<bool> = (0..n).map(has).collect();
    let bare = !substantial.iter().any(|&b| b);
    // Deepest first, so that each link's flag reaches its parent after its children's.
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(paths[i].joints.len()));
    for &i in &order {
        if let (true, Some(p)) = (substantial[i], parents[i]) {
            substantial[p] = true;
        }
    }
    let mut children = vec![Vec::new(); n];
    for i in 0..n {
        if let (Some(p), Some(j)) = (parents[i], paths[i].joints.last()) {
            if bare || (has(p) && substantial[i]) {
                children[p].push(j.xyz);
            }
        }
    }
    children
}

/// Each link's parent, as its index in `paths`.
fn parents_of(paths: &[LinkPath], by_name: &HashMap<&str, &LinkGeometry>) -> Vec<Option<usize>> {
    let index: HashMap<&str, usize> = paths.iter().enumerate().map(|(i, l)| (l.link.as_str(), i)).collect();
    paths
        .iter()
        .map(|l| {
            let g = by_name.get(l.link.as_str())?;
            g.parent.as_ref().and_then(|(_, p)| index.get(p.as_str()).copied())
        })
        .collect()
}

/// Joint origins by link name, each in its link's frame.
pub(crate) type Joined = HashMap<String, Vec<[f64; 3]>>;

/// The joint origins (in the link's frame) that the replay page's skeleton joins each link of
/// the spec's URDF to ([`skeleton`]), by link name; `None` for a spec without a URDF.
///
/// # Errors
/// A URDF that cannot be read as a tree.
pub(crate) fn joined(problem: &Problem) -> Result<Option<Joined>, String> {
    let Some(urdf) = crate::geometry::urdf_of(problem) else { return Ok(None) };
    let kin = crate::geometry::Links::new(problem)?;
    let geometry = mpc_spec::kinematics::geometry(urdf)?;
    let by_name: HashMap<&str, &LinkGeometry> = geometry.iter().map(|g| (g.link.as_str(), g)).collect();
    let parents = parents_of(kin.paths(), &by_name);
    let children = skeleton(kin.paths(), &by_name, &parents);
    Ok(Some(kin.paths().iter().map(|l| l.link.clone()).zip(children).collect()))
}

/// `(type, state index, multiplier, offset)` of a joint motion.
fn motion_json(m: &JointMotion) -> (&'static str, Value, f64, f64) {
    match *m {
        JointMotion::Fixed => ("fixed", Value::Null, 1.0, 0.0),
        JointMotion::Revolute { var, multiplier, offset } => ("revolute", json!(var), multiplier, offset),
        JointMotion::Prismatic { var, multiplier, offset } => ("prismatic", json!(var), multiplier, offset),
    }
}

/// The base's clearance circles, `[{name, offset, radius}]`.
fn base_points(problem: &Problem) -> Vec<Value> {
    let Some(o) = problem.obstacles.as_ref() else { return Vec::new() };
    o.points
        .iter()
        .map(|p| {
            let PointLocation::BaseFrame { x, y } = p.location;
            json!({ "name": p.name, "offset": [x, y], "radius": p.clearance(o.d_safe) })
        })
        .collect()
}

/// The robot of `problem` as the replay page reads it.
///
/// # Errors
/// A URDF that cannot be read as a tree.
pub(crate) fn robot(problem: &Problem) -> Result<Value, String> {
    let k = problem.kinematics.as_ref();
    let points = base_points(problem);
    let base_radius = points.iter().filter_map(|p| p["radius"].as_f64()).fold(0.0, f64::max);
    let mut model = json!({
        "base": format!("{:?}", problem.base).to_lowercase(),
        "moving_base": problem.base != BaseKind::Fixed,
        "root_offset": problem.root_offset,
        "state_names": problem.states.iter().map(|s| s.name.as_str()).collect::<Vec<_>>(),
        "chain_root": Value::Null,
        "links": [],
        "base_points": points,
        "base_radius": base_radius,
        "sphere_radii": k.map(|k| k.spheres.iter().map(|s| s.radius).collect::<Vec<_>>()).unwrap_or_default(),
        "sphere_margin": problem.obstacles.as_ref().map_or(0.0, |o| o.sphere_margin),
    });
    let Some(urdf) = crate::geometry::urdf_of(problem) else { return Ok(model) };
    // The joints as `mpc fk` drives them (the spec's motions on its chain, else by name, else 0).
    let kin = crate::geometry::Links::new(problem)?;
    let paths = kin.paths();
    let geometry = mpc_spec::kinematics::geometry(urdf)?;
    let by_name: HashMap<&str, &LinkGeometry> = geometry.iter().map(|g| (g.link.as_str(), g)).collect();
    let parents = parents_of(paths, &by_name);
    let children = skeleton(paths, &by_name, &parents);
    let mut sources: HashMap<&str, usize> = HashMap::new();
    let links: Vec<Value> = paths
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let (shapes, source) = shapes_of(by_name.get(l.link.as_str()).copied(), &children[i]);
            *sources.entry(source).or_default() += 1;
            let joint = match (parents[i], l.joints.last()) {
                (Some(_), Some(j)) => {
                    let (kind, var, multiplier, offset) = motion_json(&j.motion);
                    json!({
                        "name": j.name, "type": kind, "xyz": j.xyz, "rpy": j.rpy, "axis": j.axis,
                        "var": var, "multiplier": multiplier, "offset": offset,
                    })
                }
                _ => Value::Null,
            };
            json!({ "name": l.link, "parent": parents[i], "joint": joint, "shapes": shapes, "drawn_from": source })
        })
        .collect();
    model["chain_root"] = json!(kin.root());
    model["links"] = Value::Array(links);
    model["shape_sources"] = json!(sources);
    Ok(model)
}
