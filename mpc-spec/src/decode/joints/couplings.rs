//! `joints.couplings`: movable joints of the chain that follow another, as a URDF `<mimic>` does.

use std::collections::HashSet;

use super::{Follower, JointSpec};
use crate::decode::ctx::{list, Fields};
use crate::decode::limits::{MULTIPLIER, POSITION};
use crate::decode::Decoder;
use crate::diagnostics::ErrorKind as K;
use crate::suggest;
use crate::urdf::Urdf;

pub(in crate::decode) const COUPLING_KEYS: &[&str] = &["follows", "multiplier", "offset"];

impl<'a, 'n> Decoder<'a, 'n> {
    /// `joints.couplings`: each entry makes a movable joint of the chain follow another, as a
    /// URDF `<mimic>` does (`q = multiplier * q_leader + offset`); the follower leaves `joints`
    /// for `followers`. Leaders are checked with the URDF's mimics, once all are known.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn couplings(
        &mut self,
        f: &Fields<'n>,
        joints: &mut Vec<JointSpec<'n>>,
        followers: &mut Vec<Follower<'n>>,
        describe: &str,
        skip: &HashSet<&str>,
        on_chain: &HashSet<&str>,
        urdf: &Urdf,
    ) {
        let Some(node) = f.get("couplings") else { return };
        let Some(entries) = self.ctx.fields(node, None, "`joints.couplings`") else { return };
        let names: Vec<String> = joints.iter().map(|j| j.name.clone()).collect();
        let movable: HashSet<&str> = names.iter().map(String::as_str).collect();
        // The URDF's mimics: a joint coupled below is a movable one, never an unknown name here.
        let mimicking: HashSet<String> = followers.iter().map(|m| m.0.clone()).collect();
        let mut coupled: HashSet<String> = HashSet::new();
        for (name, key, value) in &entries.entries {
            if !movable.contains(name) {
                let hint = if skip.contains(name) {
                    Some(format!("`{name}` is listed in `joints.skip`: it is held fixed"))
                } else if mimicking.contains(*name) {
                    Some(format!("`{name}` already mimics another joint in the URDF"))
                } else if on_chain.contains(name) {
                    Some(format!("`{name}` is a fixed joint"))
                } else if urdf.joint(name).is_some() {
                    Some(format!("`{name}` is a joint of the URDF, but not on {describe}"))
                } else {
                    suggest::hint(name, names.iter().map(String::as_str))
                };
                self.ctx.err(
                    key,
                    K::UnknownJoint,
                    format!("`{name}` is not a movable joint of {describe}"),
                    format!("a movable joint of {describe}: {}", list(&names)),
                    hint,
                );
                continue;
            }
            let what = format!("`joints.couplings.{name}`");
            let Some(cf) = self.ctx.fields(value, Some(COUPLING_KEYS), &what) else { continue };
            let leader = self.ctx.req_str(&cf, "follows", "the name of the joint it follows");
            let multiplier = self.ctx.opt_num(&cf, "multiplier", MULTIPLIER);
            let offset = self.ctx.opt_num(&cf, "offset", POSITION);
            let (Some(leader), Some(multiplier), Some(offset), Some(at)) =
                (leader, multiplier, offset, cf.get("follows"))
            else {
                continue;
            };
            if leader == *name {
                self.ctx.err(
                    at,
                    K::BadMimic,
                    format!("joint `{name}` cannot follow itself"),
                    format!("another movable joint of {describe}"),
                    None,
                );
                continue;
            }
            coupled.insert(name.to_string());
            followers.push((
                name.to_string(),
                leader.to_string(),
                multiplier.unwrap_or(1.0),
                offset.unwrap_or(0.0),
                Some(at),
            ));
        }
        joints.retain(|j| !coupled.contains(&j.name));
    }
}
