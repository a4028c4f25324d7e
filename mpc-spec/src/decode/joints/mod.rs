//! `joints`: the problem's joints, from a URDF chain ([`chain`]) or a list ([`list`]), with
//! their [`overrides`] and [`couplings`], and the checks of their names.

mod chain;
mod couplings;
mod list;
mod overrides;

pub(super) use chain::CHAIN_KEYS;
pub(super) use couplings::COUPLING_KEYS;
pub(super) use list::LIST_KEYS;
pub(super) use overrides::OVERRIDE_KEYS;

use super::base::BASE_NAMES;
use super::ctx::list;
use super::limits::MAX_JOINTS;
use super::Decoder;
use crate::diagnostics::ErrorKind as K;
use crate::model::{JointType, Mimic};
use crate::names;
use crate::suggest;
use crate::urdf::Urdf;
use crate::yaml::Node;

pub(super) const JOINTS_KEYS: &[&str] =
    &["chain", "list", "overrides", "position_bounds", "skip", "couplings"];

/// Where a joint came from, for diagnostics.
#[derive(Clone, Copy)]
pub(super) enum Origin<'n> {
    /// A `joints.list` entry (its `name` node).
    List(&'n Node),
    /// A URDF joint.
    Urdf,
}

/// A joint that becomes a state and a control.
pub(super) struct JointSpec<'n> {
    pub(super) name: String,
    pub(super) ty: JointType,
    pub(super) lower: f64,
    pub(super) upper: f64,
    /// Velocity limit as given (URDF or list); `None` or non-positive when unusable.
    pub(super) velocity: f64,
    /// The spec's `wrap` (the list entry's, or the override's over it); `None` when not given.
    pub(super) wrap: Option<bool>,
    pub(super) origin: Origin<'n>,
}

impl JointSpec<'_> {
    /// Whether the joint's tracking error wraps to (-pi, pi]: the spec's `wrap`, else whether
    /// the joint is continuous.
    pub(super) fn wraps(&self) -> bool {
        self.wrap.unwrap_or(self.ty == JointType::Continuous)
    }
}

/// A joint that follows another: name, leader, multiplier, offset, and the `follows` node of
/// its `joints.couplings` entry (`None` for a URDF `<mimic>`).
pub(super) type Follower<'n> = (String, String, f64, f64, Option<&'n Node>);

/// The joints section as decoded.
pub(super) struct Joints<'n> {
    pub(super) joints: Vec<JointSpec<'n>>,
    pub(super) mimics: Vec<Mimic>,
    /// Every joint name of the problem is known (no entry lost its name, the URDF chain was read).
    pub(super) complete: bool,
    pub(super) position_bounds: bool,
    /// The URDF the joints came from (chain form).
    pub(super) urdf: Option<Urdf>,
    /// The chain's root link (chain form).
    pub(super) root: Option<String>,
    /// Joints of the chain held fixed (`joints.skip`).
    pub(super) skip: Vec<String>,
}

impl<'a, 'n> Decoder<'a, 'n> {
    pub(super) fn joints(&mut self, node: &'n Node) -> Option<Joints<'n>> {
        let f = self.ctx.fields(node, Some(JOINTS_KEYS), "`joints`")?;
        let position_bounds = match f.get("position_bounds") {
            Some(n) => self.ctx.boolean(n),
            None => Some(false),
        };
        let mut out = match (f.get("chain"), f.get("list")) {
            (Some(chain), Some(list)) => {
                self.ctx.err_key(
                    list,
                    K::ConflictingKeys,
                    "`joints.chain` and `joints.list` exclude each other".into(),
                    "exactly one of `chain` (joints from the URDF) or `list` (joints given here)".into(),
                    Some("remove one of them".into()),
                );
                let mut j = self.chain(chain, &f);
                if let Some(j) = &mut j {
                    j.complete = false;
                }
                j
            }
            (Some(chain), None) => self.chain(chain, &f),
            (None, Some(list)) => {
                // A listed robot has no URDF to read: a `urdf:` there would be ignored in silence.
                let urdf = self.top.as_ref().and_then(|t| t.key("urdf"));
                if let (Some(urdf), None) = (urdf, &self.opts.urdf_override) {
                    self.ctx.err(
                        urdf,
                        K::ForbiddenKey,
                        "`urdf` is only read with `joints.chain`: `joints.list` gives every joint itself"
                            .into(),
                        "`urdf` together with `joints.chain`".into(),
                        Some(
                            "remove `urdf`, or read the joints from it with `joints.chain: { root, tip }`"
                                .into(),
                        ),
                    );
                }
                if let Some(c) = f.key("couplings") {
                    self.ctx.err(
                        c,
                        K::ForbiddenKey,
                        "`joints.couplings` is only allowed with `joints.chain`".into(),
                        "`couplings` together with `chain`".into(),
                        Some("a listed joint has no kinematics to couple: leave the follower out of `joints.list`".into()),
                    );
                }
                if let Some(skip) = f.key("skip") {
                    self.ctx.err(
                        skip,
                        K::ForbiddenKey,
                        "`joints.skip` is only allowed with `joints.chain`".into(),
                        "`skip` together with `chain`".into(),
                        Some("leave the joint out of `joints.list` instead".into()),
                    );
                }
                self.list(list, &f)
            }
            (None, None) => {
                self.ctx.missing(
                    node,
                    "chain",
                    "exactly one of `chain: { root, tip }` (joints from the URDF) or `list: [...]`".into(),
                    Some("add `chain` (or `list`) to `joints`".into()),
                );
                None
            }
        };
        if let Some(j) = &mut out {
            j.position_bounds = position_bounds.unwrap_or(false);
            self.check_names(j);
        }
        out
    }

    /// A joint's `wrap` value: a boolean; `true` on a prismatic joint is an `invalid-value` error
    /// (a length does not wrap). `None` when the value is not usable (reported).
    pub(super) fn wrap_value(&mut self, node: &'n Node, ty: JointType, name: &str) -> Option<bool> {
        let wrap = self.ctx.boolean(node)?;
        if wrap && ty == JointType::Prismatic {
            self.ctx.err(
                node,
                K::InvalidValue,
                format!("the prismatic joint `{name}` cannot wrap"),
                "`wrap: false` (or no `wrap`) on a prismatic joint: only an angle wraps".into(),
                Some("a linear joint's position is a length, not an angle: remove `wrap`".into()),
            );
            return None;
        }
        Some(wrap)
    }

    /// Reports more than [`MAX_JOINTS`] joints at the key of `node`.
    pub(super) fn too_many_joints(&mut self, node: &Node, count: usize, what: &str) {
        self.ctx.err_key(
            node,
            K::OutOfRange,
            format!("{what} {count} joints, more than {MAX_JOINTS}"),
            format!("at most {MAX_JOINTS} joints as decision variables"),
            Some("hold joints that need no control fixed (`joints.skip`), couple them (`joints.couplings`), or split the robot into several problems".into()),
        );
    }

    /// Joint names are Rust identifiers downstream: check them, and that they are unique and do
    /// not collide with the base's names.
    fn check_names(&mut self, joints: &Joints<'n>) {
        for (i, j) in joints.joints.iter().enumerate() {
            let name = j.name.as_str();
            let problem = if let Some(why) = suggest::identifier_problem(name, false) {
                Some((
                    K::InvalidName,
                    format!("joint name `{name}` cannot be used as an identifier: {why}"),
                    "ASCII letters, digits and `_`, not starting with a digit, not a Rust keyword"
                        .to_string(),
                ))
            } else if BASE_NAMES.contains(&name) {
                Some((
                    K::NameCollision,
                    format!("joint name `{name}` collides with a base state or control name"),
                    format!("a joint name other than {}", list(BASE_NAMES)),
                ))
            } else if let Some(base) =
                BASE_NAMES.iter().find(|b| names::const_name(b) == names::const_name(name))
            {
                let c = names::const_name(name);
                Some((
                    K::NameCollision,
                    format!(
                        "joint name `{name}` becomes the index constant `{c}`, as the base's `{base}` does"
                    ),
                    format!("a joint name that is not {} in any letter case", list(BASE_NAMES)),
                ))
            } else if let Some(other) = joints.joints[..i]
                .iter()
                .find(|o| o.name != name && names::const_name(&o.name) == names::const_name(name))
            {
                let c = names::const_name(name);
                Some((
                    K::NameCollision,
                    format!(
                        "joints `{}` and `{name}` both become the index constant `state::{c}`",
                        other.name
                    ),
                    "joint names that differ in more than letter case".into(),
                ))
            } else if joints.joints[..i].iter().any(|o| o.name == name) && matches!(j.origin, Origin::Urdf) {
                Some((
                    K::DuplicateName,
                    format!("joint `{name}` appears twice on the chain"),
                    "unique joint names".into(),
                ))
            } else {
                None
            };
            let Some((kind, message, expected)) = problem else { continue };
            match (j.origin, &joints.urdf) {
                (Origin::List(n), _) => {
                    let hint = format!("rename it, e.g. `{}`", suggest::sanitize(&format!("{name}_joint")));
                    self.ctx.err(n, kind, message, expected, Some(hint));
                }
                (Origin::Urdf, Some(urdf)) => {
                    let hint =
                        "list it under `joints.skip` if it need not be controlled, or give the joints \
                                under `joints.list` with other names"
                            .to_string();
                    self.ctx.err_urdf(
                        urdf,
                        "joint",
                        name,
                        "joints.chain",
                        kind,
                        message,
                        expected,
                        Some(hint),
                    );
                }
                (Origin::Urdf, None) => {}
            }
        }
    }
}
