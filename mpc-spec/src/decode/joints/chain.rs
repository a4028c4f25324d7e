//! `joints.chain`: the movable joints of a URDF chain `root -> tip`, less `joints.skip`, its
//! mimics as followers.

use std::collections::HashSet;
use std::path::Path;

use super::{Follower, JointSpec, Joints, Origin};
use crate::decode::ctx::{list, Fields};
use crate::decode::limits::MAX_JOINTS;
use crate::decode::Decoder;
use crate::diagnostics::{Diagnostic, ErrorKind as K};
use crate::model::{JointType, Mimic};
use crate::suggest;
use crate::urdf::{self, Urdf};
use crate::yaml::Node;

pub(in crate::decode) const CHAIN_KEYS: &[&str] = &["root", "tip"];

impl<'a, 'n> Decoder<'a, 'n> {
    fn read_urdf(&mut self, chain: &'n Node) -> Option<Urdf> {
        let top = self.top.as_ref()?;
        let urdf_node = top.get("urdf");
        let path = match (&self.opts.urdf_override, urdf_node) {
            (Some(p), _) => p.clone(),
            (None, Some(n)) => {
                let s = self.ctx.string(n, "a URDF path")?;
                let dir = self.ctx.file.parent().unwrap_or(Path::new(""));
                dir.join(s)
            }
            (None, None) => {
                self.ctx.err_key(
                    chain,
                    K::MissingUrdf,
                    "`joints.chain` needs a URDF, but the spec names none".into(),
                    "a top-level `urdf: path/to/robot.urdf` (relative to the spec file)".into(),
                    Some("add `urdf: ...` to the spec, or give the joints under `joints.list`".into()),
                );
                return None;
            }
        };
        self.inputs.push(path.clone());
        let at_spec = urdf_node.filter(|_| self.opts.urdf_override.is_none()).cloned();
        match urdf::read(&path) {
            Ok(u) => Some(u),
            Err(urdf::ReadError::Io(e)) => {
                let message = format!("cannot read the URDF `{}`: {e}", path.display());
                let expected = "a readable URDF file (the path is relative to the spec file)".to_string();
                match at_spec {
                    Some(n) => self.ctx.err(&n, K::UrdfUnreadable, message, expected, None),
                    None => self.ctx.diags.push(Diagnostic::new(K::UrdfUnreadable, &path, message, expected)),
                }
                None
            }
            Err(urdf::ReadError::Invalid(diags)) => {
                self.ctx.diags.extend(diags.into_iter().map(|d| d.path("urdf")));
                None
            }
        }
    }

    pub(super) fn chain(&mut self, chain: &'n Node, f: &Fields<'n>) -> Option<Joints<'n>> {
        let cf = self.ctx.fields(chain, Some(CHAIN_KEYS), "`joints.chain`");
        let (root, tip) = match &cf {
            Some(cf) => {
                (self.ctx.req_str(cf, "root", "a link name"), self.ctx.req_str(cf, "tip", "a link name"))
            }
            None => (None, None),
        };
        let urdf = self.read_urdf(chain);
        // Check the skip list's shape even when the chain is unknown.
        let skip_nodes: Option<Vec<(&'n Node, &'n str)>> = match f.get("skip") {
            None => Some(Vec::new()),
            Some(n) => self.ctx.seq(n, "joint names to treat as fixed").map(|items| {
                items.iter().filter_map(|i| self.ctx.string(i, "a joint name").map(|s| (i, s))).collect()
            }),
        };
        let (Some(root), Some(tip), Some(urdf), Some(cf)) = (root, tip, urdf, cf) else {
            return None;
        };
        let describe = format!("the chain {root} -> {tip}");
        let chain_joints = match urdf.chain(root, tip) {
            Ok(c) => c,
            Err(errors) => {
                self.chain_errors(&urdf, &cf, root, tip, errors);
                return None;
            }
        };
        // A chain may hold 100,000 joints, and the spec 100,000 names: every lookup below is
        // by hash, never a scan of the chain (or of the spec's names) per name.
        let chain_names: Vec<&str> = chain_joints.iter().map(|j| j.name.as_str()).collect();
        let on_chain: HashSet<&str> = chain_names.iter().copied().collect();
        let skip = self.skip_list(skip_nodes.as_deref(), &urdf, &on_chain, &chain_names, &describe);
        let skipped: HashSet<&str> = skip.iter().copied().collect();
        let (mut joints, mut mimic_joints) = self.movable_joints(&urdf, &chain_joints, &skipped, &describe);
        self.couplings(f, &mut joints, &mut mimic_joints, &describe, &skipped, &on_chain, &urdf);
        let mimic_names: HashSet<String> = mimic_joints.iter().map(|m| m.0.clone()).collect();
        let hint_for = |name: &str| -> Option<String> {
            if skipped.contains(name) {
                Some(format!("`{name}` is listed in `joints.skip`"))
            } else if mimic_names.contains(name) {
                Some(format!(
                    "`{name}` follows another joint (a URDF `<mimic>` or `joints.couplings`): it is not a decision variable"
                ))
            } else if on_chain.contains(name) {
                Some(format!("`{name}` is a fixed joint"))
            } else if urdf.joint(name).is_some() {
                Some(format!("`{name}` is a joint of the URDF, but not on the chain {root} -> {tip}"))
            } else {
                None
            }
        };
        let overrides = self.overrides(f, &joints, &describe, &hint_for);
        self.apply_overrides(&mut joints, &overrides, Some(&urdf));
        let mimics = self.leaders(&urdf, &joints, mimic_joints, &mimic_names, &skipped, &on_chain, &describe);
        if joints.len() > MAX_JOINTS {
            self.too_many_joints(chain, joints.len(), &format!("{describe} has"));
            return None;
        }
        let skip = skip.iter().map(|s| s.to_string()).collect();
        Some(Joints {
            joints,
            mimics,
            complete: true,
            position_bounds: false,
            urdf: Some(urdf),
            root: Some(root.to_string()),
            skip,
        })
    }

    /// Reports why the URDF has no chain `root -> tip`, at `root` or `tip` of `joints.chain`.
    fn chain_errors(
        &mut self,
        urdf: &Urdf,
        cf: &Fields<'n>,
        root: &str,
        tip: &str,
        errors: Vec<urdf::ChainError>,
    ) {
        for e in errors {
            match e {
                urdf::ChainError::UnknownLink { link, is_root } => {
                    let key = if is_root { "root" } else { "tip" };
                    let Some(n) = cf.get(key) else { continue };
                    let links = urdf.link_names();
                    self.ctx.err(
                        n,
                        K::UnknownLink,
                        format!("link `{link}` is not in the URDF `{}`", urdf.path.display()),
                        format!(
                            "a link of the URDF ({} links, e.g. {})",
                            links.len(),
                            list(&links[..links.len().min(5)])
                        ),
                        suggest::hint(&link, links.iter().copied()),
                    );
                }
                urdf::ChainError::NotBelow { top } => {
                    let Some(n) = cf.get("tip") else { continue };
                    let hint = if urdf.chain(tip, root).is_ok() {
                        format!("`{root}` is below `{tip}`: swap `root` and `tip`")
                    } else {
                        format!("walking up from `{tip}` ends at `{top}` without meeting `{root}`")
                    };
                    self.ctx.err(
                        n,
                        K::NoChain,
                        format!("link `{tip}` is not below `{root}` in the URDF"),
                        format!("a tip link in the subtree of the root link `{root}`"),
                        Some(hint),
                    );
                }
            }
        }
    }

    /// `joints.skip`: the names on the chain (in the spec's order); each other name is an
    /// `unknown-joint` error.
    fn skip_list(
        &mut self,
        nodes: Option<&[(&'n Node, &'n str)]>,
        urdf: &Urdf,
        on_chain: &HashSet<&str>,
        chain_names: &[&str],
        describe: &str,
    ) -> Vec<&'n str> {
        let mut skip: Vec<&'n str> = Vec::new();
        if let Some(nodes) = nodes {
            for &(n, s) in nodes {
                if on_chain.contains(s) {
                    skip.push(s);
                } else {
                    let hint = if urdf.joint(s).is_some() {
                        Some(format!("`{s}` is a joint of the URDF, but not on {describe}"))
                    } else {
                        suggest::hint(s, chain_names.iter().copied())
                    };
                    self.ctx.err(
                        n,
                        K::UnknownJoint,
                        format!("`{s}` is not a joint of {describe}"),
                        format!("a joint of {describe}: {}", list(chain_names)),
                        hint,
                    );
                }
            }
        }
        skip
    }

    /// The chain's movable joints that are not skipped: the joints, and the URDF mimics as
    /// followers. A joint of another type (floating, planar) is an `unsupported-joint` error.
    fn movable_joints(
        &mut self,
        urdf: &Urdf,
        chain_joints: &[&urdf::Joint],
        skipped: &HashSet<&str>,
        describe: &str,
    ) -> (Vec<JointSpec<'n>>, Vec<Follower<'n>>) {
        let mut joints = Vec::new();
        let mut mimic_joints: Vec<Follower<'n>> = Vec::new();
        for j in chain_joints {
            if skipped.contains(j.name.as_str()) {
                continue;
            }
            let ty = match j.joint_type {
                urdf::JointType::Fixed => continue,
                urdf::JointType::Prismatic => JointType::Prismatic,
                urdf::JointType::Revolute => JointType::Revolute,
                urdf::JointType::Continuous => JointType::Continuous,
                ref other => {
                    let t = format!("{other:?}").to_lowercase();
                    self.ctx.err_urdf(
                        urdf,
                        "joint",
                        &j.name,
                        "joints.chain",
                        K::UnsupportedJoint,
                        format!("joint `{}` on {describe} is {t}", j.name),
                        "prismatic, revolute, continuous or fixed joints on the chain".into(),
                        Some(format!("list it under `joints.skip: [{}]` to treat it as fixed", j.name)),
                    );
                    continue;
                }
            };
            if let Some(m) = &j.mimic {
                let (mult, off) = (m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0));
                mimic_joints.push((j.name.clone(), m.joint.clone(), mult, off, None));
                continue;
            }
            joints.push(JointSpec {
                name: j.name.clone(),
                ty,
                lower: j.limit.lower,
                upper: j.limit.upper,
                velocity: j.limit.velocity,
                wrap: None,
                origin: Origin::Urdf,
            });
        }
        (joints, mimic_joints)
    }

    /// The followers (URDF mimics and couplings) whose leader is a state of the problem; each
    /// other one is a `bad-mimic` error, at its coupling or its URDF joint.
    #[allow(clippy::too_many_arguments)]
    fn leaders(
        &mut self,
        urdf: &Urdf,
        joints: &[JointSpec<'n>],
        mimic_joints: Vec<Follower<'n>>,
        followers: &HashSet<String>,
        skipped: &HashSet<&str>,
        on_chain: &HashSet<&str>,
        describe: &str,
    ) -> Vec<Mimic> {
        let state_names: HashSet<&str> = joints.iter().map(|j| j.name.as_str()).collect();
        let mut mimics = Vec::new();
        for (name, leader, multiplier, offset, coupling) in mimic_joints {
            if state_names.contains(leader.as_str()) {
                mimics.push(Mimic { name, leader, multiplier, offset });
                continue;
            }
            let hint = if skipped.contains(leader.as_str()) {
                format!("`{leader}` is listed in `joints.skip`")
            } else if followers.contains(&leader) {
                format!("`{leader}` follows another joint itself: follow that joint, with the multipliers multiplied")
            } else if on_chain.contains(leader.as_str()) {
                format!("`{leader}` is not a movable joint of the chain")
            } else {
                format!("`{leader}` is not on {describe}; extend the chain or skip `{name}`")
            };
            if let Some(at) = coupling {
                self.ctx.err(
                    at,
                    K::BadMimic,
                    format!("joint `{name}` follows `{leader}`, which is not a state of the problem"),
                    format!("a movable joint of {describe} that follows no other joint"),
                    Some(hint),
                );
            } else {
                self.ctx.err_urdf(
                    urdf,
                    "joint",
                    &name,
                    "joints.chain",
                    K::BadMimic,
                    format!("joint `{name}` mimics `{leader}`, which is not a state of the problem"),
                    "a mimic leader that is a movable joint of the chain".into(),
                    Some(hint),
                );
            }
        }
        mimics
    }
}
