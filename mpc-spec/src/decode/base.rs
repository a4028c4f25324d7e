//! `base`: a differential, omnidirectional or fixed base and its velocity limits.

use super::ctx::list;
use super::limits::VELOCITY;
use super::Decoder;
use crate::diagnostics::ErrorKind as K;
use crate::model::BaseKind;
use crate::suggest;
use crate::yaml::Node;

pub(super) const BASE_KEYS: &[&str] = &[
    "type",
    "max_linear_velocity",
    "max_angular_velocity",
    "max_vx",
    "max_vy",
    "max_speed",
    "root_offset",
    "wrap_heading",
];
/// Base keys that only an omnidirectional base reads.
pub(super) const OMNI_KEYS: &[&str] = &["max_vx", "max_vy", "max_speed"];
pub(super) const BASE_TYPES: &[&str] = &["differential", "omnidirectional", "fixed"];
/// Names of base states and controls: joints may not use them.
pub(super) const BASE_NAMES: &[&str] = &["x", "y", "theta", "v", "omega", "vx", "vy"];

/// The base as decoded (velocity limits for a moving base).
#[derive(Clone, Copy)]
pub(super) struct BaseSpec {
    pub(super) kind: BaseKind,
    /// Limit of `v` (differential); of `vx` and `vy` (omnidirectional) unless given per axis.
    pub(super) max_linear: f64,
    pub(super) max_angular: f64,
    /// Omnidirectional per-axis limits (`max_vx`, `max_vy`), `max_linear` where not given.
    pub(super) max_vx: f64,
    pub(super) max_vy: f64,
    /// Omnidirectional speed-norm limit (`max_speed`), if given.
    pub(super) max_speed: Option<f64>,
    /// Where the chain's root link sits in the base frame (`root_offset`, m).
    pub(super) root_offset: [f64; 3],
    /// Whether the heading's tracking error wraps to (-pi, pi] (`wrap_heading`, default true).
    pub(super) wrap_heading: bool,
}

impl<'a, 'n> Decoder<'a, 'n> {
    pub(super) fn base(&mut self, node: &'n Node) -> Option<BaseSpec> {
        let f = self.ctx.fields(node, Some(BASE_KEYS), "`base`")?;
        let root_offset = match f.get("root_offset") {
            // On a bad offset (reported) the base still decodes: its kind names states and controls.
            Some(n) => self.ctx.vec3(n, "`base.root_offset`").unwrap_or([0.0; 3]),
            None => [0.0; 3],
        };
        let kind = self.base_kind(node, &f);
        let wrap_heading = self.wrap_heading(&f, kind.map(|b| b.kind));
        kind.map(|b| BaseSpec { root_offset, wrap_heading, ..b })
    }

    /// `wrap_heading`: a boolean, `true` when not given; a `forbidden-key` error for a fixed base
    /// (it has no heading). A bad value (reported) leaves the default.
    fn wrap_heading(&mut self, f: &super::ctx::Fields<'n>, kind: Option<BaseKind>) -> bool {
        let Some(n) = f.get("wrap_heading") else { return true };
        if kind == Some(BaseKind::Fixed) {
            if let Some(k) = f.key("wrap_heading") {
                self.ctx.err(
                    k,
                    K::ForbiddenKey,
                    "`wrap_heading` is not allowed for a fixed base".into(),
                    "no heading setting for a fixed base (it has no `theta` state)".into(),
                    Some("a fixed base has no heading to wrap: remove this key (a joint's angle wraps with its own `wrap`)".into()),
                );
            }
            return true;
        }
        self.ctx.boolean(n).unwrap_or(true)
    }

    /// The base's type and velocity limits.
    fn base_kind(&mut self, node: &'n Node, f: &super::ctx::Fields<'n>) -> Option<BaseSpec> {
        let expected_type = format!("one of: {}", list(BASE_TYPES));
        let kind = match f.get("type") {
            None => {
                self.ctx.missing(node, "type", expected_type, None);
                None
            }
            Some(t) => match self.ctx.string(t, "a base type")? {
                "differential" => Some(BaseKind::Differential),
                "omnidirectional" => Some(BaseKind::Omnidirectional),
                "fixed" => Some(BaseKind::Fixed),
                other => {
                    self.ctx.err(
                        t,
                        K::InvalidValue,
                        format!("unknown base type `{other}`"),
                        expected_type,
                        suggest::hint(other, BASE_TYPES.iter().copied()),
                    );
                    None
                }
            },
        };
        match kind {
            Some(BaseKind::Fixed) => {
                for key in ["max_linear_velocity", "max_angular_velocity", "max_vx", "max_vy", "max_speed"] {
                    if let Some(k) = f.key(key) {
                        self.ctx.err(
                            k,
                            K::ForbiddenKey,
                            format!("`{key}` is not allowed for a fixed base"),
                            "no velocity limits for a fixed base".into(),
                            Some("a fixed base does not move: remove this key".into()),
                        );
                    }
                }
                Some(BaseSpec {
                    kind: BaseKind::Fixed,
                    max_linear: 0.0,
                    max_angular: 0.0,
                    max_vx: 0.0,
                    max_vy: 0.0,
                    max_speed: None,
                    root_offset: [0.0; 3],
                    wrap_heading: true,
                })
            }
            Some(kind) => {
                let omni = kind == BaseKind::Omnidirectional;
                if !omni {
                    for key in OMNI_KEYS {
                        if let Some(k) = f.key(key) {
                            self.ctx.err(
                                k,
                                K::ForbiddenKey,
                                format!("`{key}` is only read for an omnidirectional base"),
                                "`max_linear_velocity` (the forward speed `v`) for a differential base".into(),
                                Some("a differential base has no sideways speed: remove this key, or make the base `omnidirectional`".into()),
                            );
                        }
                    }
                }
                let (vx, vy, speed) = if omni {
                    (
                        self.ctx.opt_num(f, "max_vx", VELOCITY),
                        self.ctx.opt_num(f, "max_vy", VELOCITY),
                        self.ctx.opt_num(f, "max_speed", VELOCITY),
                    )
                } else {
                    (Some(None), Some(None), Some(None))
                };
                // An omnidirectional base given both axes needs no `max_linear_velocity`.
                let both_axes = matches!((vx, vy), (Some(Some(_)), Some(Some(_))));
                let lin = if both_axes {
                    self.ctx.opt_num(f, "max_linear_velocity", VELOCITY).map(|v| v.unwrap_or(0.0))
                } else if omni && f.get("max_linear_velocity").is_none() {
                    self.ctx.missing(
                        node,
                        "max_linear_velocity",
                        "a number in (0, 1e3] (m/s): the limit of `vx` and `vy`".into(),
                        Some("give `max_linear_velocity`, or both `max_vx` and `max_vy`".into()),
                    );
                    None
                } else {
                    self.ctx.req_num(f, "max_linear_velocity", VELOCITY)
                };
                let ang = self.ctx.req_num(f, "max_angular_velocity", VELOCITY);
                // On an invalid limit (already reported) keep the kind: it names the base's
                // states and controls for the checks of the other sections.
                let lin = lin.unwrap_or(0.0);
                let axis = |v: Option<Option<f64>>| v.flatten().unwrap_or(lin);
                Some(BaseSpec {
                    kind,
                    max_linear: lin,
                    max_angular: ang.unwrap_or(0.0),
                    max_vx: axis(vx),
                    max_vy: axis(vy),
                    max_speed: speed.flatten(),
                    root_offset: [0.0; 3],
                    wrap_heading: true,
                })
            }
            None => {
                // Still check what is there.
                for key in ["max_linear_velocity", "max_angular_velocity", "max_vx", "max_vy", "max_speed"] {
                    let _ = self.ctx.opt_num(f, key, VELOCITY);
                }
                None
            }
        }
    }
}
