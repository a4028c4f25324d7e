//! `joints.list`: joints given in the spec itself, each with its type, limits and velocity.

use super::{JointSpec, Joints, Origin};
use crate::decode::ctx::{list, Fields};
use crate::decode::limits::{MAX_JOINTS, POSITION, VELOCITY};
use crate::decode::Decoder;
use crate::diagnostics::ErrorKind as K;
use crate::model::JointType;
use crate::suggest;
use crate::yaml::Node;

pub(in crate::decode) const LIST_KEYS: &[&str] = &["name", "type", "lower", "upper", "max_velocity", "wrap"];
const JOINT_TYPES: &[&str] = &["prismatic", "revolute", "continuous"];

impl<'a, 'n> Decoder<'a, 'n> {
    pub(super) fn list(&mut self, node: &'n Node, f: &Fields<'n>) -> Option<Joints<'n>> {
        let items = self.ctx.seq(node, "`joints.list`")?;
        if items.len() > MAX_JOINTS {
            self.too_many_joints(node, items.len(), "`joints.list` has");
            return None;
        }
        let mut joints: Vec<JointSpec<'n>> = Vec::new();
        let mut complete = true;
        for item in items {
            let Some(e) = self.ctx.fields(item, Some(LIST_KEYS), "a joint entry") else {
                complete = false;
                continue;
            };
            let name_node = e.get("name");
            let name = self.ctx.req_str(&e, "name", "a joint name");
            let ty = match e.get("type") {
                None => {
                    self.ctx.missing(item, "type", format!("one of: {}", list(JOINT_TYPES)), None);
                    None
                }
                Some(t) => match self.ctx.string(t, "a joint type") {
                    Some("prismatic") => Some(JointType::Prismatic),
                    Some("revolute") => Some(JointType::Revolute),
                    Some("continuous") => Some(JointType::Continuous),
                    Some(other) => {
                        let hint = if other == "fixed" {
                            Some("fixed joints are not decision variables: leave this entry out".to_string())
                        } else {
                            suggest::hint(other, JOINT_TYPES.iter().copied())
                        };
                        self.ctx.err(
                            t,
                            K::InvalidValue,
                            format!("unknown joint type `{other}`"),
                            format!("one of: {}", list(JOINT_TYPES)),
                            hint,
                        );
                        None
                    }
                    None => None,
                },
            };
            let velocity = self.ctx.req_num(&e, "max_velocity", VELOCITY);
            // Without a type (reported) the value is still checked, as for a revolute joint.
            let wrap = match e.get("wrap") {
                Some(n) => {
                    self.wrap_value(n, ty.unwrap_or(JointType::Revolute), name.unwrap_or("?")).map(Some)
                }
                None => Some(None),
            };
            let limits = match ty {
                Some(JointType::Continuous) => {
                    for key in ["lower", "upper"] {
                        if let Some(k) = e.key(key) {
                            self.ctx.err(
                                k,
                                K::ForbiddenKey,
                                format!(
                                    "`{key}` is not allowed for the continuous joint `{}`",
                                    name.unwrap_or("?")
                                ),
                                "no position limits for a continuous joint".into(),
                                Some("remove it, or make the joint `revolute`".into()),
                            );
                        }
                    }
                    (e.key("lower").is_none() && e.key("upper").is_none())
                        .then_some((f64::NEG_INFINITY, f64::INFINITY))
                }
                Some(_) => {
                    let lower = self.ctx.req_num(&e, "lower", POSITION);
                    let upper = self.ctx.req_num(&e, "upper", POSITION);
                    match (lower, upper) {
                        (Some(lo), Some(hi)) if lo < hi => Some((lo, hi)),
                        (Some(lo), Some(hi)) => {
                            if let Some(n) = e.get("upper") {
                                self.ctx.err(
                                    n,
                                    K::InvalidBounds,
                                    format!(
                                        "joint `{}`: lower limit {lo} is not below upper limit {hi}",
                                        name.unwrap_or("?")
                                    ),
                                    "lower < upper".into(),
                                    None,
                                );
                            }
                            None
                        }
                        _ => None,
                    }
                }
                None => {
                    let _ = self.ctx.opt_num(&e, "lower", POSITION);
                    let _ = self.ctx.opt_num(&e, "upper", POSITION);
                    None
                }
            };
            let (Some(name), Some(name_node)) = (name, name_node) else {
                complete = false;
                continue;
            };
            if let Some(first) = joints.iter().find(|j| j.name == name) {
                let line = match first.origin {
                    Origin::List(n) => n.span.line,
                    Origin::Urdf => 0,
                };
                self.ctx.err(
                    name_node,
                    K::DuplicateName,
                    format!("joint `{name}` is listed twice"),
                    "each joint name once".into(),
                    Some(format!("the first `{name}` is on line {line}")),
                );
                continue;
            }
            let ok = ty.is_some() && velocity.is_some() && limits.is_some() && wrap.is_some();
            if !ok {
                complete = false;
            }
            let (lower, upper) = limits.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
            joints.push(JointSpec {
                name: name.to_string(),
                ty: ty.unwrap_or(JointType::Revolute),
                lower,
                upper,
                velocity: velocity.unwrap_or(0.0),
                wrap: wrap.flatten(),
                origin: Origin::List(name_node),
            });
        }
        let overrides = self.overrides(f, &joints, "`joints.list`", &|_| None);
        self.apply_overrides(&mut joints, &overrides, None);
        Some(Joints {
            joints,
            mimics: Vec::new(),
            complete,
            position_bounds: false,
            urdf: None,
            root: None,
            skip: Vec::new(),
        })
    }
}
