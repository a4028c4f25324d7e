//! `joints.overrides`: per-joint limits, velocity, `type: continuous` and `wrap` over those of
//! the URDF or the list, and the checks of the limits that result.

use std::collections::{HashMap, HashSet};

use super::JointSpec;
use crate::decode::ctx::{list, Fields};
use crate::decode::limits::{Check, MAX_POSITION, MAX_VELOCITY, POSITION, RANGE_HINT, VELOCITY};
use crate::decode::Decoder;
use crate::diagnostics::ErrorKind as K;
use crate::model::JointType;
use crate::suggest;
use crate::urdf::Urdf;
use crate::yaml::Node;

pub(in crate::decode) const OVERRIDE_KEYS: &[&str] = &["lower", "upper", "max_velocity", "type", "wrap"];

/// An override of one joint.
pub(super) struct Override<'n> {
    key: &'n Node,
    lower: Option<(f64, &'n Node)>,
    upper: Option<(f64, &'n Node)>,
    max_velocity: Option<f64>,
    /// `type: continuous`: the joint wraps and has no position limits (its node).
    continuous: Option<&'n Node>,
    /// `wrap: true|false` (its node): whether the tracking error wraps, over the type's default.
    wrap: Option<&'n Node>,
    /// The override had errors (already reported): skip the checks it could have fixed.
    failed: bool,
}

impl<'a, 'n> Decoder<'a, 'n> {
    /// Parses `joints.overrides` against the joints known so far; `describe` says what the
    /// joints are, `hint_for` explains a name that is not one of them (e.g. a URDF joint off the
    /// chain).
    pub(super) fn overrides(
        &mut self,
        f: &Fields<'n>,
        joints: &[JointSpec<'n>],
        describe: &str,
        hint_for: &dyn Fn(&str) -> Option<String>,
    ) -> Vec<(String, Override<'n>)> {
        let mut out = Vec::new();
        let Some(node) = f.get("overrides") else { return out };
        let Some(entries) = self.ctx.fields(node, None, "`joints.overrides`") else { return out };
        let names: Vec<&str> = joints.iter().map(|j| j.name.as_str()).collect();
        let known: HashSet<&str> = names.iter().copied().collect();
        for (name, key, value) in &entries.entries {
            if !known.contains(name) {
                let hint = hint_for(name).or_else(|| suggest::hint(name, names.iter().copied()));
                self.ctx.err(
                    key,
                    K::UnknownJoint,
                    format!("`{name}` is not a joint of {describe}"),
                    format!("a movable joint of {describe}: {}", list(&names)),
                    hint,
                );
                continue;
            }
            let failed = Override {
                key,
                lower: None,
                upper: None,
                max_velocity: None,
                continuous: None,
                wrap: None,
                failed: true,
            };
            let Some(of) = self.ctx.fields(value, Some(OVERRIDE_KEYS), &format!("`joints.overrides.{name}`"))
            else {
                out.push((name.to_string(), failed));
                continue;
            };
            let mut num = |key: &str, check: Check| -> Option<Option<(f64, &'n Node)>> {
                match of.get(key) {
                    Some(n) => self.ctx.number(n, check).map(|v| Some((v, n))),
                    None => Some(None),
                }
            };
            let (lower, upper, max_velocity) =
                (num("lower", POSITION), num("upper", POSITION), num("max_velocity", VELOCITY));
            let continuous = match of.get("type") {
                None => Some(None),
                Some(t) => match self.ctx.string(t, "a joint type") {
                    Some("continuous") => Some(Some(t)),
                    Some(other) => {
                        self.ctx.err(
                            t,
                            K::InvalidValue,
                            format!("`type: {other}` cannot be overridden for joint `{name}`"),
                            "`continuous` (the joint wraps and has no position limits)".into(),
                            Some(if other == "revolute" || other == "prismatic" {
                                "a joint keeps its URDF type; only a revolute joint can be declared `continuous`, and limits are overridden with `lower` and `upper`".into()
                            } else {
                                suggest::hint(other, ["continuous"])
                                    .unwrap_or_else(|| "write `type: continuous`".into())
                            }),
                        );
                        None
                    }
                    None => None,
                },
            };
            let (Some(lower), Some(upper), Some(max_velocity), Some(continuous)) =
                (lower, upper, max_velocity, continuous)
            else {
                out.push((name.to_string(), failed));
                continue;
            };
            let max_velocity = max_velocity.map(|v| v.0);
            // Checked as a boolean (and against a prismatic joint) where the joint's type is known.
            let wrap = of.get("wrap");
            out.push((
                name.to_string(),
                Override { key, lower, upper, max_velocity, continuous, wrap, failed: false },
            ));
        }
        out
    }

    /// Applies overrides and checks limits. `urdf` is set for the chain form.
    pub(super) fn apply_overrides(
        &mut self,
        joints: &mut [JointSpec<'n>],
        overrides: &[(String, Override<'n>)],
        urdf: Option<&Urdf>,
    ) {
        let mut by_name: HashMap<&str, &Override<'n>> = HashMap::new();
        for (n, o) in overrides {
            by_name.entry(n.as_str()).or_insert(o);
        }
        for j in joints.iter_mut() {
            let ov = by_name.get(j.name.as_str()).copied();
            if ov.is_some_and(|o| o.failed) {
                continue;
            }
            let yaml_path = format!("joints.overrides.{}", j.name);
            if let Some(o) = ov {
                self.apply_override(j, o);
            }
            if j.ty == JointType::Continuous {
                j.lower = f64::NEG_INFINITY;
                j.upper = f64::INFINITY;
            } else {
                self.check_limits(j, ov, urdf, &yaml_path);
            }
            if let (Some(urdf), None) = (urdf, ov.and_then(|o| o.max_velocity)) {
                self.check_urdf_velocity(j, urdf);
            }
        }
    }

    /// An override's `type: continuous`, `max_velocity` and `wrap` (its limits are applied by
    /// [`Decoder::check_limits`]); `lower` and `upper` of a continuous joint are errors.
    fn apply_override(&mut self, j: &mut JointSpec<'n>, o: &Override<'n>) {
        if let Some(t) = o.continuous {
            match j.ty {
                JointType::Revolute | JointType::Continuous => j.ty = JointType::Continuous,
                JointType::Prismatic => {
                    let name = j.name.clone();
                    self.ctx.err(
                        t,
                        K::InvalidValue,
                        format!("the prismatic joint `{name}` cannot be continuous"),
                        "`type: continuous` on a revolute joint".into(),
                        Some("a linear joint does not wrap: remove `type`, and override `lower`/`upper` to change its limits".into()),
                    );
                }
            }
        }
        if j.ty == JointType::Continuous {
            for (key, given) in [("lower", o.lower), ("upper", o.upper)] {
                if let Some((_, n)) = given {
                    self.ctx.err_key(
                        n,
                        K::ForbiddenKey,
                        format!("`{key}` is not allowed for the continuous joint `{}`", j.name),
                        "only `max_velocity` for a continuous joint (it has no position limits)".into(),
                        None,
                    );
                }
            }
        }
        if let Some(v) = o.max_velocity {
            j.velocity = v;
        }
        if let Some(n) = o.wrap {
            let name = j.name.clone();
            if let Some(w) = self.wrap_value(n, j.ty, &name) {
                j.wrap = Some(w);
            }
        }
    }

    /// The position limits of a joint that is not continuous: the override's `lower` and `upper`
    /// over the URDF's (or the list's), then the checks of the result (in range, a nonzero range
    /// in the URDF, lower below upper).
    fn check_limits(
        &mut self,
        j: &mut JointSpec<'n>,
        ov: Option<&Override<'n>>,
        urdf: Option<&Urdf>,
        yaml_path: &str,
    ) {
        let lower = ov.and_then(|o| o.lower);
        let upper = ov.and_then(|o| o.upper);
        let overridden = lower.is_some() || upper.is_some();
        if let Some((v, _)) = lower {
            j.lower = v;
        }
        if let Some((v, _)) = upper {
            j.upper = v;
        }
        let (name, lo, hi) = (j.name.clone(), j.lower, j.upper);
        let huge = |v: f64| v.is_finite() && v.abs() > MAX_POSITION;
        // Overrides are range-checked where they are read: a huge limit is the URDF's.
        if let (Some(urdf), true) = (urdf, huge(lo) || huge(hi)) {
            self.ctx.err_urdf(
                urdf,
                "joint",
                &name,
                "joints.chain",
                K::OutOfRange,
                format!("joint `{name}`: the URDF limits [{lo:?}, {hi:?}] are beyond ±{MAX_POSITION:e}"),
                format!("joint position limits in [-{MAX_POSITION:e}, {MAX_POSITION:e}] (m or rad)"),
                Some(format!("override the limits in `{yaml_path}`; {RANGE_HINT}")),
            );
        } else if let (Some(urdf), false, true) = (urdf, overridden, lo == hi) {
            self.ctx.err_urdf(
                urdf,
                "joint",
                &name,
                "joints.chain",
                K::ZeroRangeJoint,
                format!("joint `{name}` has a zero range in the URDF (lower = upper = {lo:?})"),
                "a revolute or prismatic joint with lower < upper".into(),
                Some(format!("list it under `joints.skip: [{name}]` to treat it as fixed")),
            );
        } else if lo >= hi || lo.is_nan() || hi.is_nan() {
            let message = format!("joint `{name}`: lower limit {lo:?} is not below upper limit {hi:?}");
            let expected = "lower < upper".to_string();
            match (ov, urdf) {
                (Some(o), _) if overridden => {
                    let at = upper.or(lower).map_or(o.key, |x| x.1);
                    self.ctx.err(at, K::InvalidBounds, message, expected, None);
                }
                (_, Some(urdf)) => {
                    self.ctx.err_urdf(
                        urdf,
                        "joint",
                        &name,
                        "joints.chain",
                        K::InvalidBounds,
                        message,
                        expected,
                        Some(format!("override the limits in `{yaml_path}`")),
                    );
                }
                _ => {} // list entries are checked where they are read
            }
        }
    }

    /// The velocity limit of a URDF joint that no override replaces: positive, finite and in
    /// range.
    fn check_urdf_velocity(&mut self, j: &JointSpec<'n>, urdf: &Urdf) {
        if !(j.velocity > 0.0 && j.velocity.is_finite()) {
            let name = j.name.clone();
            self.ctx.err_urdf(
                urdf,
                "joint",
                &name,
                "joints.chain",
                K::MissingVelocityLimit,
                format!(
                    "joint `{name}` has no usable velocity limit in the URDF (velocity = {:?})",
                    j.velocity
                ),
                "a positive `velocity` in the joint's `<limit>`, or a `max_velocity` override".into(),
                Some(format!("add `{name}: {{ max_velocity: ... }}` under `joints.overrides` in the spec")),
            );
        } else if j.velocity > MAX_VELOCITY {
            let name = j.name.clone();
            self.ctx.err_urdf(
                urdf,
                "joint",
                &name,
                "joints.chain",
                K::OutOfRange,
                format!("joint `{name}`: the URDF velocity limit {:?} is above {MAX_VELOCITY:e}", j.velocity),
                format!("a velocity limit in (0, {MAX_VELOCITY:e}] (m/s or rad/s)"),
                Some(format!("add `{name}: {{ max_velocity: ... }}` under `joints.overrides`; {RANGE_HINT}")),
            );
        }
    }
}
