//! The kinematics of `end_effector` and `collision_spheres`: each link's path from the chain's
//! root, driven by the problem's states.

use std::collections::{HashMap, HashSet};

use super::ctx::{Ctx, Fields};
use super::joints::Joints;
use super::Decoder;
use crate::diagnostics::ErrorKind as K;
use crate::model::*;
use crate::names;
use crate::suggest;
use crate::urdf;
use crate::yaml::Node;

impl<'a, 'n> Decoder<'a, 'n> {
    /// `end_effector` and `collision_spheres`: the links' paths from the chain's root, driven by
    /// the problem's states. `Some(None)` when the spec has neither, `None` on errors.
    pub(super) fn kinematics(
        &mut self,
        top: &Fields<'n>,
        joints: &Joints<'n>,
        base_states: usize,
    ) -> Option<Option<Kinematics>> {
        let (ee_node, spheres_node) = (top.get("end_effector"), top.get("collision_spheres"));
        if ee_node.is_none() && spheres_node.is_none() {
            return Some(None);
        }
        // Shapes first, so every mistake is reported even when the URDF is missing.
        let ee = match ee_node {
            None => Some(None),
            Some(n) => self.end_effector_fields(n).map(Some),
        };
        let spheres = match spheres_node {
            None => Some(Vec::new()),
            Some(n) => self.sphere_fields(n),
        };
        let (Some(urdf), Some(root)) = (&joints.urdf, &joints.root) else {
            if joints.complete {
                let n = ee_node.or(spheres_node)?;
                self.ctx.err_key(
                    n,
                    K::NoKinematics,
                    "end-effector tasks and collision spheres need the robot's kinematics, but the joints are given as `joints.list`".into(),
                    "`urdf:` and `joints.chain: { root, tip }`, whose joint origins and axes give the forward kinematics".into(),
                    Some("name the robot's URDF and take the joints from a chain".into()),
                );
            }
            return None;
        };
        let mut ok = ee.is_some() && spheres.is_some();
        let (ee, spheres) = (ee.flatten(), spheres.unwrap_or_default());
        let state_of: HashMap<&str, usize> =
            joints.joints.iter().enumerate().map(|(i, j)| (j.name.as_str(), base_states + i)).collect();
        let skipped: HashSet<&str> = joints.skip.iter().map(String::as_str).collect();
        let mut mimic_of: HashMap<&str, &Mimic> = HashMap::new();
        for m in &joints.mimics {
            mimic_of.entry(m.name.as_str()).or_insert(m);
        }
        let motion = |j: &urdf::Joint| -> Option<JointMotion> {
            if skipped.contains(j.name.as_str()) {
                return Some(JointMotion::Fixed);
            }
            if let Some(&v) = state_of.get(j.name.as_str()) {
                return Some(crate::kinematics::motion_of(j, v, 1.0, 0.0));
            }
            let m = *mimic_of.get(j.name.as_str())?;
            let &v = state_of.get(m.leader.as_str())?;
            Some(crate::kinematics::motion_of(j, v, m.multiplier, m.offset))
        };
        let link_names = urdf.link_names();
        let is_link: HashSet<&str> = link_names.iter().copied().collect();
        let mut links: Vec<LinkPath> = Vec::new();
        // The `fk` functions of the links so far: (function, link).
        let mut taken: Vec<(String, String)> = Vec::new();
        let mut resolve = |ctx: &mut Ctx<'_>, node: &'n Node, name: &str| -> Option<usize> {
            if let Some(i) = links.iter().position(|l| l.link == name) {
                return Some(i);
            }
            if !is_link.contains(name) {
                ctx.err(
                    node,
                    K::UnknownLink,
                    format!("link `{name}` is not in the URDF `{}`", urdf.path.display()),
                    format!("a link below the chain root `{root}`"),
                    suggest::hint(name, link_names.iter().copied()),
                );
                return None;
            }
            match crate::kinematics::link_path(urdf, root, name, &motion) {
                Ok(p) => {
                    let f = names::link_fn(name);
                    let fns = [f.clone(), format!("{f}_matrix")];
                    if let Some((fun, other)) = taken.iter().find(|(t, _)| fns.contains(t)) {
                        ctx.err(
                            node,
                            K::NameCollision,
                            format!("links `{other}` and `{name}` both need the function `fk::{fun}`"),
                            "links whose snake-case names (and `<name>_matrix`) differ".into(),
                            Some(format!(
                                "use a link near `{name}` with another name, or rename the link in the URDF"
                            )),
                        );
                        return None;
                    }
                    taken.extend(fns.into_iter().map(|t| (t, name.to_string())));
                    links.push(p);
                    Some(links.len() - 1)
                }
                Err(crate::kinematics::PathError::NotBelow { top }) => {
                    ctx.err(
                        node,
                        K::LinkOffChain,
                        format!("link `{name}` is not below the chain root `{root}`"),
                        format!("a link in the subtree of `{root}` (the link the base pose places)"),
                        Some(format!("walking up from `{name}` ends at `{top}`; pick a link of the robot's body below `{root}`")),
                    );
                    None
                }
                Err(crate::kinematics::PathError::Unmodelled { joint, kind }) => {
                    ctx.err(
                        node,
                        K::LinkOffChain,
                        format!("link `{name}` moves with joint `{joint}` ({kind}), which is not a state of the problem"),
                        format!("a link whose path from `{root}` has only fixed joints, states of the problem (the chain's joints) or their mimics"),
                        Some(format!("attach it to a link above `{joint}`, extend `joints.chain` to a tip below it, or list `{joint}` in `joints.skip` if it is on the chain")),
                    );
                    None
                }
            }
        };
        let end_effector = match ee {
            Some((node, link, mut e)) => match resolve(&mut self.ctx, node, &link) {
                Some(i) => {
                    e.link = i;
                    Some(e)
                }
                None => {
                    ok = false;
                    None
                }
            },
            None => None,
        };
        let mut out = Vec::new();
        for (node, link, mut sphere) in spheres {
            match resolve(&mut self.ctx, node, &link) {
                Some(i) => {
                    sphere.link = i;
                    out.push(sphere);
                }
                None => ok = false,
            }
        }
        ok.then(|| {
            Some(Kinematics {
                root: root.clone(),
                links,
                end_effector,
                spheres: out,
                self_pairs: Vec::new(),
                self_margin: DEFAULT_SELF_MARGIN,
            })
        })
    }
}
