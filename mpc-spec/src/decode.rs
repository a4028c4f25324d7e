//! From the YAML node tree (and the URDF it names) to a validated [`Problem`].
//!
//! Decoding never stops at the first mistake: every section is checked, every diagnostic is
//! collected, and a [`Problem`] is only assembled when there are none.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use crate::diagnostics::{Diagnostic, ErrorKind as K};
use crate::model::*;
use crate::names;
use crate::source::Lines;
use crate::suggest;
use crate::urdf::{self, Urdf};
use crate::yaml::{Node, Scalar, Span};
use crate::LoadOptions;

const TOP_KEYS: &[&str] = &[
    "robot",
    "urdf",
    "base",
    "joints",
    "horizon",
    "cost",
    "dynamics_slack",
    "obstacles",
    "end_effector",
    "collision_spheres",
    "solver",
];
const EE_KEYS: &[&str] = &[
    "link",
    "offset",
    "position_weight",
    "orientation_weight",
    "terminal_position_weight",
    "terminal_orientation_weight",
];
const SPHERE_KEYS: &[&str] = &["link", "center", "radius"];
/// At most this many collision spheres (each adds `count` soft rows per CBF stage).
const MAX_SPHERES: usize = 32;
const BASE_KEYS: &[&str] =
    &["type", "max_linear_velocity", "max_angular_velocity", "max_vx", "max_vy", "max_speed"];
/// Base keys that only an omnidirectional base reads.
const OMNI_KEYS: &[&str] = &["max_vx", "max_vy", "max_speed"];
const BASE_TYPES: &[&str] = &["differential", "omnidirectional", "fixed"];
const JOINTS_KEYS: &[&str] = &["chain", "list", "overrides", "position_bounds", "skip", "couplings"];
const COUPLING_KEYS: &[&str] = &["follows", "multiplier", "offset"];
const CHAIN_KEYS: &[&str] = &["root", "tip"];
const LIST_KEYS: &[&str] = &["name", "type", "lower", "upper", "max_velocity"];
const JOINT_TYPES: &[&str] = &["prismatic", "revolute", "continuous"];
const OVERRIDE_KEYS: &[&str] = &["lower", "upper", "max_velocity", "type"];
const HORIZON_KEYS: &[&str] = &["steps", "dt"];
const COST_KEYS: &[&str] = &["Q", "R", "terminal"];
const SLACK_KEYS: &[&str] = &["lower", "upper", "weight"];
const OBSTACLE_KEYS: &[&str] = &[
    "count",
    "d_safe",
    "gamma",
    "cbf_stages",
    "slack_weight",
    "voxel_size",
    "points",
    "dimension",
    "sphere_margin",
];
const POINT_KEYS: &[&str] = &["name", "x", "y", "radius"];
const SOLVER_KEYS: &[&str] = &["tolerance", "acceptable_tolerance", "max_iterations", "time_limit"];
/// The key of a weight map (`cost.Q`, `cost.R`, `cost.terminal`) that sets the default weight.
const DEFAULT_WEIGHT: &str = "*";

/// Every key the decoder accepts, by section: `(section path, keys)`, for documentation and
/// tests (`docs/spec.md` documents each key as `section.key`).
///
/// A section path is the YAML path of a map: `""` for the top level, `base`, `joints.chain`;
/// `[]` stands for any entry of a list (`joints.list[]`, `obstacles.points[]`,
/// `collision_spheres[]`). Most sections list the literal keys the decoder checks the map
/// against (any other key is an `unknown-key` error). The maps keyed by names list a placeholder
/// in angle brackets instead: `<joint>` (a joint of the problem) in `joints.overrides` and
/// `joints.couplings`,
/// `<state>` in `cost.Q` and `cost.terminal`, `<control>` in `cost.R`, next to the literal
/// `"*"` (the default weight); the map under a joint name is `joints.overrides.<joint>` (or
/// `joints.couplings.<joint>`).
pub const SPEC_KEYS: &[(&str, &[&str])] = &[
    ("", TOP_KEYS),
    ("base", BASE_KEYS),
    ("joints", JOINTS_KEYS),
    ("joints.chain", CHAIN_KEYS),
    ("joints.list[]", LIST_KEYS),
    ("joints.overrides", &["<joint>"]),
    ("joints.overrides.<joint>", OVERRIDE_KEYS),
    ("joints.couplings", &["<joint>"]),
    ("joints.couplings.<joint>", COUPLING_KEYS),
    ("horizon", HORIZON_KEYS),
    ("cost", COST_KEYS),
    ("cost.Q", &["<state>", DEFAULT_WEIGHT]),
    ("cost.R", &["<control>", DEFAULT_WEIGHT]),
    ("cost.terminal", &["<state>", DEFAULT_WEIGHT]),
    ("dynamics_slack", SLACK_KEYS),
    ("obstacles", OBSTACLE_KEYS),
    ("obstacles.points[]", POINT_KEYS),
    ("end_effector", EE_KEYS),
    ("collision_spheres[]", SPHERE_KEYS),
    ("solver", SOLVER_KEYS),
];
/// Names of base states and controls: joints may not use them.
const BASE_NAMES: &[&str] = &["x", "y", "theta", "v", "omega", "vx", "vy"];
/// The largest horizon (`horizon.steps`), and `mpc --horizon`'s.
pub const MAX_HORIZON: usize = 1000;
const MAX_STEPS: i64 = MAX_HORIZON as i64;
/// At most this many joints are decision variables (`joints.list` entries, or movable chain
/// joints that follow no other). The generator's work grows with the square of the stage vector
/// (its Hessian is dense in the joints): at 2,000 joints `check` took 104 s and 7 GB (issue 13);
/// at this cap it takes well under a second. The reference robots have 4 to 12 joints.
pub const MAX_JOINTS: usize = 64;
/// At most this many base clearance points (`obstacles.points`).
const MAX_POINTS: usize = 32;
const MAX_OBSTACLES: i64 = 64;
/// The largest `solver.max_iterations` (the smallest is 1): also the range of `mpc`'s
/// `--max-iter`.
pub const MAX_ITERATIONS: usize = 1_000_000;
/// The smallest `solver.tolerance` and `solver.acceptable_tolerance` (and `mpc`'s `--tol`).
/// Below it a tolerance is out of f64's reach (machine epsilon is 2.2e-16) and its tenth, the
/// warm start's barrier parameter, loses precision, down to 0 at 5e-324, which passed a check
/// of (0, 1] and failed later.
pub const MIN_TOLERANCE: f64 = 1e-15;
/// The largest `solver.tolerance` and `solver.acceptable_tolerance` (and `mpc`'s `--tol`).
pub const MAX_TOLERANCE: f64 = 1.0;

/// A condition on a number, with how it reads in messages.
#[derive(Clone, Copy)]
struct Check {
    ok: fn(f64) -> bool,
    text: &'static str,
    /// The largest magnitude allowed: a number beyond it gets the hint on why numbers are bounded.
    max: f64,
}

// The ranges of the spec's numbers (docs/spec.md, "Limits"). Finite is not enough: the generator
// multiplies them (d_safe², weights times squared errors, dt times velocities), and `dt: 1e154`
// or `d_safe: 1e155` overflowed to infinity there (issue 13). Within these ranges every product
// the generated code forms stays below 1e40, far from f64's 1.8e308.

/// Largest weight (`cost.*`, slack weights, end-effector weights).
pub(crate) const MAX_WEIGHT: f64 = 1e12;
/// Largest velocity limit (m/s or rad/s): base and joints.
pub(crate) const MAX_VELOCITY: f64 = 1e3;
/// Largest magnitude of a joint position limit, a slack bound or a coupling offset (m or rad).
pub(crate) const MAX_POSITION: f64 = 1e4;
/// Largest distance (m): d_safe, radii, margins, voxel size, and offsets of points, spheres and
/// the end effector from their link.
pub(crate) const MAX_DISTANCE: f64 = 1e3;
/// Largest time step (s).
pub(crate) const MAX_DT: f64 = 10.0;
/// Largest magnitude of a coupling multiplier.
pub(crate) const MAX_MULTIPLIER: f64 = 1e3;
/// The largest `solver.time_limit` (s; the range is (0, 3600]): also the range of `mpc`'s
/// `--time-limit`.
pub const MAX_TIME_LIMIT: f64 = 3600.0;

const VELOCITY: Check =
    Check { ok: |v| v > 0.0 && v <= MAX_VELOCITY, text: "in (0, 1e3]", max: MAX_VELOCITY };
const DT: Check = Check { ok: |v| v > 0.0 && v <= MAX_DT, text: "in (0, 10]", max: MAX_DT };
const WEIGHT: Check =
    Check { ok: |v| (0.0..=MAX_WEIGHT).contains(&v), text: "in [0, 1e12]", max: MAX_WEIGHT };
const POSITIVE_WEIGHT: Check =
    Check { ok: |v| v > 0.0 && v <= MAX_WEIGHT, text: "in (0, 1e12]", max: MAX_WEIGHT };
/// `cost.R`: zero and negative weights have an error of their own (`zero-control-weight`).
const CONTROL_WEIGHT: Check = Check { ok: |v| v <= MAX_WEIGHT, text: "in (0, 1e12]", max: MAX_WEIGHT };
const POSITION: Check = Check { ok: |v| v.abs() <= MAX_POSITION, text: "in [-1e4, 1e4]", max: MAX_POSITION };
const DISTANCE: Check =
    Check { ok: |v| v > 0.0 && v <= MAX_DISTANCE, text: "in (0, 1e3]", max: MAX_DISTANCE };
const MARGIN: Check =
    Check { ok: |v| (0.0..=MAX_DISTANCE).contains(&v), text: "in [0, 1e3]", max: MAX_DISTANCE };
const COORDINATE: Check =
    Check { ok: |v| v.abs() <= MAX_DISTANCE, text: "in [-1e3, 1e3]", max: MAX_DISTANCE };
const MULTIPLIER: Check = Check {
    ok: |v| v != 0.0 && v.abs() <= MAX_MULTIPLIER,
    text: "in [-1e3, 1e3] and != 0",
    max: MAX_MULTIPLIER,
};
const GAMMA: Check = Check { ok: |v| v > 0.0 && v <= 1.0, text: "in (0, 1]", max: f64::MAX };
const TOLERANCE: Check =
    Check { ok: |v| (MIN_TOLERANCE..=MAX_TOLERANCE).contains(&v), text: "in [1e-15, 1]", max: f64::MAX };
const TIME_LIMIT: Check =
    Check { ok: |v| v > 0.0 && v <= MAX_TIME_LIMIT, text: "in (0, 3600]", max: MAX_TIME_LIMIT };

/// The hint of an `out-of-range` number.
const RANGE_HINT: &str =
    "the ranges keep every number of the generated code finite; see \"Limits\" in docs/spec.md";

impl Check {
    fn expected(self) -> String {
        format!("a number {}", self.text)
    }
}

/// A map's entries after checking (first occurrence of each key, known keys only).
struct Fields<'n> {
    node: &'n Node,
    entries: Vec<(&'n str, &'n Node, &'n Node)>,
}

impl<'n> Fields<'n> {
    fn get(&self, key: &str) -> Option<&'n Node> {
        self.entries.iter().find(|e| e.0 == key).map(|e| e.2)
    }
    fn key(&self, key: &str) -> Option<&'n Node> {
        self.entries.iter().find(|e| e.0 == key).map(|e| e.1)
    }
}

/// Collects diagnostics while decoding one spec.
struct Ctx<'a> {
    file: &'a Path,
    lines: Lines<'a>,
    diags: Vec<Diagnostic>,
}

fn list(names: &[impl AsRef<str>]) -> String {
    names.iter().map(|n| n.as_ref()).collect::<Vec<_>>().join(", ")
}

fn quoted_list(names: &[impl AsRef<str>]) -> String {
    names.iter().map(|n| format!("`{}`", n.as_ref())).collect::<Vec<_>>().join(", ")
}

impl<'a> Ctx<'a> {
    fn at_span(&self, kind: K, span: Span, path: &str, message: String, expected: String) -> Diagnostic {
        let line = self.lines.text(span.line);
        let byte = self.lines.byte(span.line, span.column.saturating_sub(1));
        Diagnostic::new(kind, self.file, message, expected)
            .at_byte(span.line, span.column, span.width, line, byte)
            .path(path)
    }

    /// Reports at `node` itself.
    fn err(&mut self, node: &Node, kind: K, message: String, expected: String, hint: Option<String>) {
        let d = self.at_span(kind, node.span, &node.path, message, expected).maybe_hint(hint);
        self.diags.push(d);
    }

    /// Reports at the key that introduced `node` (or the node when it has none).
    fn err_key(&mut self, node: &Node, kind: K, message: String, expected: String, hint: Option<String>) {
        let span = node.key_span.unwrap_or(node.span);
        let d = self.at_span(kind, span, &node.path, message, expected).maybe_hint(hint);
        self.diags.push(d);
    }

    /// Reports a missing required key of `map`.
    fn missing(&mut self, map: &Node, key: &str, expected: String, hint: Option<String>) {
        let place = if map.path.is_empty() { "the spec".to_string() } else { format!("`{}`", map.path) };
        self.err_key(map, K::MissingKey, format!("missing required key `{key}` in {place}"), expected, hint);
    }

    /// Reports at an element of a URDF file, located by its name attribute when possible.
    #[allow(clippy::too_many_arguments)]
    fn err_urdf(
        &mut self,
        urdf: &Urdf,
        element: &str,
        name: &str,
        yaml_path: &str,
        kind: K,
        message: String,
        expected: String,
        hint: Option<String>,
    ) {
        let mut d = Diagnostic::new(kind, &urdf.path, message, expected).path(yaml_path).maybe_hint(hint);
        if let Some((line, column, width, byte)) = urdf.place(element, name) {
            d = d.at_byte(line, column, width, urdf.line(line), byte);
        }
        self.diags.push(d);
    }

    fn fields<'n>(&mut self, node: &'n Node, allowed: Option<&[&str]>, what: &str) -> Option<Fields<'n>> {
        let Some(entries) = node.as_map() else {
            self.err(
                node,
                K::WrongType,
                format!("expected a map for {what}, found {}", node.describe()),
                match allowed {
                    Some(keys) => format!("a map with keys among: {}", list(keys)),
                    None => "a map".to_string(),
                },
                None,
            );
            return None;
        };
        let mut out: Vec<(&'n str, &'n Node, &'n Node)> = Vec::new();
        // A map of a 1 MiB spec may hold 100k keys: look duplicates up by hash, not by scan.
        let mut seen: HashMap<&'n str, &'n Node> = HashMap::new();
        for (k, v) in entries {
            let Some(name) = k.text().filter(|_| k.as_map().is_none() && k.as_seq().is_none()) else {
                self.err(
                    k,
                    K::WrongType,
                    format!("expected a plain key in {what}, found {}", k.describe()),
                    "a string key".to_string(),
                    None,
                );
                continue;
            };
            if let Some(first) = seen.get(name) {
                let first_line = first.span.line;
                self.err(
                    k,
                    K::DuplicateKey,
                    format!("key `{name}` appears twice in {what}"),
                    "each key at most once per map".to_string(),
                    Some(format!("the first `{name}` is on line {first_line}; remove one of them")),
                );
                continue;
            }
            seen.insert(name, k);
            if let Some(keys) = allowed {
                if !keys.contains(&name) {
                    self.err(
                        k,
                        K::UnknownKey,
                        format!("unknown key `{name}` in {what}"),
                        format!("one of: {}", list(keys)),
                        suggest::hint(name, keys.iter().copied()),
                    );
                    continue;
                }
            }
            out.push((name, k, v));
        }
        Some(Fields { node, entries: out })
    }

    fn number(&mut self, node: &Node, check: Check) -> Option<f64> {
        let value = match node.scalar() {
            Some(Scalar::Int(i)) => i as f64,
            Some(Scalar::Float(f)) => f,
            Some(Scalar::Str(s)) if s.trim().parse::<f64>().is_ok_and(f64::is_finite) => {
                self.err(
                    node,
                    K::WrongType,
                    format!("expected a number, found the string \"{s}\""),
                    check.expected(),
                    Some("remove the quotes".to_string()),
                );
                return None;
            }
            _ => {
                self.err(
                    node,
                    K::WrongType,
                    format!("expected a number, found {}", node.describe()),
                    check.expected(),
                    None,
                );
                return None;
            }
        };
        if !value.is_finite() {
            self.err(
                node,
                K::NonFinite,
                format!("`{}` is not a finite number", node.text().unwrap_or("")),
                check.expected(),
                Some("infinite and NaN values are not allowed; give a finite bound or weight".to_string()),
            );
            return None;
        }
        if !(check.ok)(value) {
            self.err(
                node,
                K::OutOfRange,
                format!("`{}` must be {}, found {}", node.path, check.text, node.text().unwrap_or("")),
                check.expected(),
                (value.abs() > check.max).then(|| RANGE_HINT.to_string()),
            );
            return None;
        }
        Some(value)
    }

    fn integer(&mut self, node: &Node, lo: i64, hi: i64, hint: Option<String>) -> Option<i64> {
        let expected = format!("an integer in {lo}..={hi}");
        let value = match node.scalar() {
            Some(Scalar::Int(i)) => i,
            _ => {
                self.err(
                    node,
                    K::WrongType,
                    format!("expected an integer, found {}", node.describe()),
                    expected,
                    None,
                );
                return None;
            }
        };
        if value < lo || value > hi {
            self.err(
                node,
                K::OutOfRange,
                format!("`{}` must be in {lo}..={hi}, found {value}", node.path),
                expected,
                hint,
            );
            return None;
        }
        Some(value)
    }

    fn string<'n>(&mut self, node: &'n Node, what: &str) -> Option<&'n str> {
        match node.scalar() {
            Some(Scalar::Str(s)) if !s.is_empty() => Some(s),
            Some(Scalar::Str(_)) => {
                self.err(
                    node,
                    K::InvalidValue,
                    format!("{what} is empty"),
                    format!("a non-empty {what}"),
                    None,
                );
                None
            }
            _ => {
                self.err(
                    node,
                    K::WrongType,
                    format!("expected {what}, found {}", node.describe()),
                    format!("{what} (a string)"),
                    None,
                );
                None
            }
        }
    }

    fn boolean(&mut self, node: &Node) -> Option<bool> {
        match node.scalar() {
            Some(Scalar::Bool(b)) => Some(b),
            _ => {
                self.err(
                    node,
                    K::WrongType,
                    format!("expected a boolean, found {}", node.describe()),
                    "`true` or `false`".to_string(),
                    match node.text().map(str::to_ascii_lowercase).as_deref() {
                        Some("yes" | "on" | "y") => {
                            Some("YAML 1.2 booleans are `true` and `false`: write `true`".into())
                        }
                        Some("no" | "off" | "n") => {
                            Some("YAML 1.2 booleans are `true` and `false`: write `false`".into())
                        }
                        _ => None,
                    },
                );
                None
            }
        }
    }

    /// A required number.
    fn req_num(&mut self, f: &Fields, key: &str, check: Check) -> Option<f64> {
        match f.get(key) {
            Some(n) => self.number(n, check),
            None => {
                self.missing(f.node, key, check.expected(), None);
                None
            }
        }
    }

    /// An optional number; `Some(None)` when absent, `None` on error.
    fn opt_num(&mut self, f: &Fields, key: &str, check: Check) -> Option<Option<f64>> {
        match f.get(key) {
            Some(n) => self.number(n, check).map(Some),
            None => Some(None),
        }
    }

    /// A required string.
    fn req_str<'n>(&mut self, f: &Fields<'n>, key: &str, what: &str) -> Option<&'n str> {
        match f.get(key) {
            Some(n) => self.string(n, what),
            None => {
                self.missing(f.node, key, what.to_string(), None);
                None
            }
        }
    }

    /// A sequence.
    fn seq<'n>(&mut self, node: &'n Node, what: &str) -> Option<&'n [Node]> {
        match node.as_seq() {
            Some(items) => Some(items),
            None => {
                self.err(
                    node,
                    K::WrongType,
                    format!("expected a list for {what}, found {}", node.describe()),
                    format!("a list ({what})"),
                    None,
                );
                None
            }
        }
    }
}

/// The base as decoded (velocity limits for a moving base).
#[derive(Clone, Copy)]
struct BaseSpec {
    kind: BaseKind,
    /// Limit of `v` (differential); of `vx` and `vy` (omnidirectional) unless given per axis.
    max_linear: f64,
    max_angular: f64,
    /// Omnidirectional per-axis limits (`max_vx`, `max_vy`), `max_linear` where not given.
    max_vx: f64,
    max_vy: f64,
    /// Omnidirectional speed-norm limit (`max_speed`), if given.
    max_speed: Option<f64>,
}

/// Where a joint came from, for diagnostics.
#[derive(Clone, Copy)]
enum Origin<'n> {
    /// A `joints.list` entry (its `name` node).
    List(&'n Node),
    /// A URDF joint.
    Urdf,
}

/// A joint that becomes a state and a control.
struct JointSpec<'n> {
    name: String,
    ty: JointType,
    lower: f64,
    upper: f64,
    /// Velocity limit as given (URDF or list); `None` or non-positive when unusable.
    velocity: f64,
    origin: Origin<'n>,
}

/// A joint that follows another: name, leader, multiplier, offset, and the `follows` node of
/// its `joints.couplings` entry (`None` for a URDF `<mimic>`).
type Follower<'n> = (String, String, f64, f64, Option<&'n Node>);

/// The joints section as decoded.
struct Joints<'n> {
    joints: Vec<JointSpec<'n>>,
    mimics: Vec<Mimic>,
    /// Every joint name of the problem is known (no entry lost its name, the URDF chain was read).
    complete: bool,
    position_bounds: bool,
    /// The URDF the joints came from (chain form).
    urdf: Option<Urdf>,
    /// The chain's root link (chain form).
    root: Option<String>,
    /// Joints of the chain held fixed (`joints.skip`).
    skip: Vec<String>,
}

/// An override of one joint.
struct Override<'n> {
    key: &'n Node,
    lower: Option<(f64, &'n Node)>,
    upper: Option<(f64, &'n Node)>,
    max_velocity: Option<f64>,
    /// `type: continuous`: the joint wraps and has no position limits (its node).
    continuous: Option<&'n Node>,
    /// The override had errors (already reported): skip the checks it could have fixed.
    failed: bool,
}

struct Decoder<'a, 'n> {
    ctx: Ctx<'a>,
    opts: &'a LoadOptions,
    inputs: Vec<PathBuf>,
    top: Option<Fields<'n>>,
}

/// Decodes a parsed spec document. Returns the problem when there are no diagnostics, the
/// diagnostics (unsorted) otherwise, and in both cases the files read or attempted after the spec.
pub(crate) fn decode(
    file: &Path,
    source: &str,
    root: &Node,
    opts: &LoadOptions,
) -> (Result<Problem, Vec<Diagnostic>>, Vec<PathBuf>) {
    let ctx = Ctx { file, lines: Lines::new(source), diags: Vec::new() };
    let mut d = Decoder { ctx, opts, inputs: Vec::new(), top: None };
    let problem = d.run(file, root);
    let inputs = d.inputs;
    match problem {
        Some(p) if d.ctx.diags.is_empty() => (Ok(p), inputs),
        _ => (Err(d.ctx.diags), inputs),
    }
}

impl<'a, 'n> Decoder<'a, 'n> {
    fn run(&mut self, file: &Path, root: &'n Node) -> Option<Problem> {
        let top = self.ctx.fields(root, Some(TOP_KEYS), "the spec")?;
        self.top = Some(Fields { node: top.node, entries: top.entries.clone() });

        let name = self.robot(&top);
        let base = match top.get("base") {
            Some(n) => self.base(n),
            None => {
                self.ctx.missing(root, "base", "a `base` map with a `type`".into(), None);
                None
            }
        };
        let joints = match top.get("joints") {
            Some(n) => self.joints(n),
            None => {
                self.ctx.missing(root, "joints", "a `joints` map with a `chain` or a `list`".into(), None);
                None
            }
        };
        let horizon = match top.get("horizon") {
            Some(n) => self.horizon(n),
            None => {
                self.ctx.missing(root, "horizon", "a `horizon` map with `steps` and `dt`".into(), None);
                (None, None)
            }
        };

        // States and controls, in problem order. Names are "certain" when they are known to be
        // part of the problem; the lists are "complete" when no part failed to decode.
        let mut states: Vec<(String, StateKind, bool)> = Vec::new();
        let mut controls: Vec<(String, ControlKind, f64, f64)> = Vec::new();
        let mut complete = true;
        match base {
            Some(b) if b.kind != BaseKind::Fixed => {
                states.push(("x".into(), StateKind::BaseX, false));
                states.push(("y".into(), StateKind::BaseY, false));
                states.push(("theta".into(), StateKind::BaseHeading, true));
                if b.kind == BaseKind::Differential {
                    controls.push(("v".into(), ControlKind::BaseForward, -b.max_linear, b.max_linear));
                } else {
                    controls.push(("vx".into(), ControlKind::BaseVx, -b.max_vx, b.max_vx));
                    controls.push(("vy".into(), ControlKind::BaseVy, -b.max_vy, b.max_vy));
                }
                controls.push(("omega".into(), ControlKind::BaseYawRate, -b.max_angular, b.max_angular));
            }
            Some(_) => {}
            None => complete = false,
        }
        let base_states = states.len();
        match &joints {
            Some(j) => {
                complete &= j.complete;
                for (i, joint) in j.joints.iter().enumerate() {
                    states.push((
                        joint.name.clone(),
                        StateKind::Joint(joint.ty),
                        joint.ty == JointType::Continuous,
                    ));
                    let v = joint.velocity;
                    controls.push((
                        joint.name.clone(),
                        ControlKind::JointVelocity { state: base_states + i },
                        -v,
                        v,
                    ));
                }
            }
            None => complete = false,
        }
        let state_names: Vec<&str> = states.iter().map(|s| s.0.as_str()).collect();
        let control_names: Vec<&str> = controls.iter().map(|c| c.0.as_str()).collect();

        let cost = match top.get("cost") {
            Some(n) => self.cost(n, &state_names, &control_names, complete),
            None => {
                self.ctx.missing(root, "cost", "a `cost` map with `Q` and `R`".into(), None);
                None
            }
        };
        let slack = match top.get("dynamics_slack") {
            Some(n) => self.slack(n).map(Some),
            None => Some(None),
        };
        // Without the joints there is no chain to resolve links on (their errors are reported).
        let kinematics = match &joints {
            Some(j) => self.kinematics(&top, j, base_states),
            None => Some(None),
        };
        let spheres = kinematics.as_ref().and_then(|k| k.as_ref()).map_or(0, |k| k.spheres.len());
        let obstacles = match top.get("obstacles") {
            Some(n) => self.obstacles(n, base, horizon.0, spheres).map(Some),
            None => {
                if let Some(key) = top.key("collision_spheres").filter(|_| spheres > 0) {
                    self.ctx.err(
                        key,
                        K::MissingKey,
                        "`collision_spheres` keep clear of obstacle points, but the spec has no `obstacles`"
                            .into(),
                        "an `obstacles` section (count, d_safe, gamma, cbf_stages, slack_weight)".into(),
                        Some("add `obstacles`, or remove `collision_spheres`".into()),
                    );
                    None
                } else {
                    Some(None)
                }
            }
        };
        let solver = match top.get("solver") {
            Some(n) => self.solver(n),
            None => Some(SolverSettings::default()),
        };

        let (
            name,
            base,
            joints,
            (Some(steps), Some(dt)),
            Some((q, r, terminal)),
            Some(slack),
            Some(obstacles),
            Some(kinematics),
            Some(solver),
        ) = (name?, base?, joints?, horizon, cost, slack, obstacles, kinematics, solver)
        else {
            return None;
        };
        let joint_specs = &joints.joints;
        let states = states
            .into_iter()
            .enumerate()
            .map(|(i, (name, kind, wraps))| {
                let (lower, upper, bounded) =
                    match i.checked_sub(base_states).and_then(|j| joint_specs.get(j)) {
                        Some(j) if j.ty != JointType::Continuous => (
                            j.lower,
                            j.upper,
                            joints.position_bounds && j.lower.is_finite() && j.upper.is_finite(),
                        ),
                        _ => (f64::NEG_INFINITY, f64::INFINITY, false),
                    };
                State {
                    name,
                    kind,
                    weight: q.get(i).copied().unwrap_or(0.0),
                    terminal_weight: terminal.as_ref().and_then(|t| t.get(i).copied()).unwrap_or(0.0),
                    position_lower: lower,
                    position_upper: upper,
                    bounded,
                    wraps,
                }
            })
            .collect();
        let controls = controls
            .into_iter()
            .enumerate()
            .map(|(i, (name, kind, lower, upper))| Control {
                name,
                kind,
                weight: r.get(i).copied().unwrap_or(0.0),
                lower,
                upper,
            })
            .collect();
        let mut inputs = vec![file.to_path_buf()];
        inputs.extend(self.inputs.iter().cloned());
        Some(Problem {
            name,
            spec_path: file.to_path_buf(),
            base: base.kind,
            max_speed: base.max_speed,
            states,
            controls,
            mimics: joints.mimics,
            horizon: steps,
            dt,
            has_terminal_cost: terminal.is_some(),
            dynamics_slack: slack,
            obstacles,
            kinematics,
            solver,
            inputs,
        })
    }

    fn robot(&mut self, top: &Fields<'n>) -> Option<String> {
        let name = self.ctx.req_str(top, "robot", "a robot name")?;
        let node = top.get("robot")?;
        let derived = match names::robot_problem(name) {
            Some(names::NameProblem::Invalid(why)) => Some((K::InvalidName, why)),
            Some(names::NameProblem::Collision(why)) => Some((K::NameCollision, why)),
            None => None,
        };
        if let (None, Some((kind, why))) = (suggest::identifier_problem(name, true), derived) {
            let hint = format!("try `{}`", suggest::sanitize(&format!("{name}_robot")));
            self.ctx.err(
                node,
                kind,
                format!("robot name `{name}` cannot name the generated code: {why}"),
                "a name whose module (lower case) and type (CamelCase) are Rust identifiers that no generated item, keyword, primitive type or crate the generated code names takes".into(),
                Some(hint),
            );
            return None;
        }
        match suggest::identifier_problem(name, true) {
            None => Some(name.to_string()),
            Some(why) => {
                self.ctx.err(
                    node,
                    K::InvalidName,
                    format!("robot name `{name}` is not a valid identifier stem: {why}"),
                    "ASCII letters, digits and `_`, not starting with a digit".into(),
                    Some(format!("try `{}`", suggest::sanitize(name))),
                );
                None
            }
        }
    }

    fn base(&mut self, node: &'n Node) -> Option<BaseSpec> {
        let f = self.ctx.fields(node, Some(BASE_KEYS), "`base`")?;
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
                        self.ctx.opt_num(&f, "max_vx", VELOCITY),
                        self.ctx.opt_num(&f, "max_vy", VELOCITY),
                        self.ctx.opt_num(&f, "max_speed", VELOCITY),
                    )
                } else {
                    (Some(None), Some(None), Some(None))
                };
                // An omnidirectional base given both axes needs no `max_linear_velocity`.
                let both_axes = matches!((vx, vy), (Some(Some(_)), Some(Some(_))));
                let lin = if both_axes {
                    self.ctx.opt_num(&f, "max_linear_velocity", VELOCITY).map(|v| v.unwrap_or(0.0))
                } else if omni && f.get("max_linear_velocity").is_none() {
                    self.ctx.missing(
                        node,
                        "max_linear_velocity",
                        "a number in (0, 1e3] (m/s): the limit of `vx` and `vy`".into(),
                        Some("give `max_linear_velocity`, or both `max_vx` and `max_vy`".into()),
                    );
                    None
                } else {
                    self.ctx.req_num(&f, "max_linear_velocity", VELOCITY)
                };
                let ang = self.ctx.req_num(&f, "max_angular_velocity", VELOCITY);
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
                })
            }
            None => {
                // Still check what is there.
                for key in ["max_linear_velocity", "max_angular_velocity", "max_vx", "max_vy", "max_speed"] {
                    let _ = self.ctx.opt_num(&f, key, VELOCITY);
                }
                None
            }
        }
    }

    fn horizon(&mut self, node: &'n Node) -> (Option<usize>, Option<f64>) {
        let Some(f) = self.ctx.fields(node, Some(HORIZON_KEYS), "`horizon`") else { return (None, None) };
        let steps = match f.get("steps") {
            Some(n) => self.ctx.integer(n, 1, MAX_STEPS, None).map(|s| s as usize),
            None => {
                self.ctx.missing(node, "steps", format!("an integer in 1..={MAX_STEPS}"), None);
                None
            }
        };
        let dt = self.ctx.req_num(&f, "dt", DT);
        (steps, dt)
    }

    fn joints(&mut self, node: &'n Node) -> Option<Joints<'n>> {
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

    /// Parses `joints.overrides` against the joints known so far; `describe` says what the
    /// joints are, `hint_for` explains a name that is not one of them (e.g. a URDF joint off the
    /// chain).
    fn overrides(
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
            out.push((
                name.to_string(),
                Override { key, lower, upper, max_velocity, continuous, failed: false },
            ));
        }
        out
    }

    /// Applies overrides and checks limits. `urdf` is set for the chain form.
    fn apply_overrides(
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
                                "only `max_velocity` for a continuous joint (it has no position limits)"
                                    .into(),
                                None,
                            );
                        }
                    }
                }
                if let Some(v) = o.max_velocity {
                    j.velocity = v;
                }
            }
            if j.ty == JointType::Continuous {
                j.lower = f64::NEG_INFINITY;
                j.upper = f64::INFINITY;
            } else {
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
                        format!(
                            "joint `{name}`: the URDF limits [{lo:?}, {hi:?}] are beyond ±{MAX_POSITION:e}"
                        ),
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
                    let message =
                        format!("joint `{name}`: lower limit {lo:?} is not below upper limit {hi:?}");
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
            if let (Some(urdf), None) = (urdf, ov.and_then(|o| o.max_velocity)) {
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
                        Some(format!(
                            "add `{name}: {{ max_velocity: ... }}` under `joints.overrides` in the spec"
                        )),
                    );
                } else if j.velocity > MAX_VELOCITY {
                    let name = j.name.clone();
                    self.ctx.err_urdf(
                        urdf,
                        "joint",
                        &name,
                        "joints.chain",
                        K::OutOfRange,
                        format!(
                            "joint `{name}`: the URDF velocity limit {:?} is above {MAX_VELOCITY:e}",
                            j.velocity
                        ),
                        format!("a velocity limit in (0, {MAX_VELOCITY:e}] (m/s or rad/s)"),
                        Some(format!(
                            "add `{name}: {{ max_velocity: ... }}` under `joints.overrides`; {RANGE_HINT}"
                        )),
                    );
                }
            }
        }
    }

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

    fn chain(&mut self, chain: &'n Node, f: &Fields<'n>) -> Option<Joints<'n>> {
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
                return None;
            }
        };
        // A chain may hold 100,000 joints, and the spec 100,000 names: every lookup below is
        // by hash, never a scan of the chain (or of the spec's names) per name.
        let chain_names: Vec<&str> = chain_joints.iter().map(|j| j.name.as_str()).collect();
        let on_chain: HashSet<&str> = chain_names.iter().copied().collect();
        let mut skip: Vec<&str> = Vec::new();
        if let Some(nodes) = &skip_nodes {
            for (n, s) in nodes {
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
                        format!("a joint of {describe}: {}", list(&chain_names)),
                        hint,
                    );
                }
            }
        }
        let skipped: HashSet<&str> = skip.iter().copied().collect();
        let mut joints = Vec::new();
        let mut mimic_joints: Vec<Follower<'n>> = Vec::new();
        for j in &chain_joints {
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
                        &urdf,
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
                origin: Origin::Urdf,
            });
        }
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
        let state_names: HashSet<&str> = joints.iter().map(|j| j.name.as_str()).collect();
        let mut mimics = Vec::new();
        let followers = mimic_names;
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
                    &urdf,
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

    /// `joints.couplings`: each entry makes a movable joint of the chain follow another, as a
    /// URDF `<mimic>` does (`q = multiplier * q_leader + offset`); the follower leaves `joints`
    /// for `followers`. Leaders are checked with the URDF's mimics, once all are known.
    #[allow(clippy::too_many_arguments)]
    fn couplings(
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

    fn list(&mut self, node: &'n Node, f: &Fields<'n>) -> Option<Joints<'n>> {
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
            let ok = ty.is_some() && velocity.is_some() && limits.is_some();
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

    /// Reports more than [`MAX_JOINTS`] joints at the key of `node`.
    fn too_many_joints(&mut self, node: &Node, count: usize, what: &str) {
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

    /// One weight map of `cost`: a weight per name, in `names` order.
    #[allow(clippy::too_many_arguments)]
    fn weights(
        &mut self,
        node: &'n Node,
        which: &str,
        names: &[&str],
        others: &[&str],
        complete: bool,
        control: bool,
    ) -> Option<Vec<f64>> {
        let what = format!("`cost.{which}`");
        let f = self.ctx.fields(node, None, &what)?;
        let (noun, other_noun, other_map) =
            if control { ("control", "state", "cost.Q") } else { ("state", "control", "cost.R") };
        let check = if control { CONTROL_WEIGHT } else { WEIGHT };
        let mut ok = true;
        let mut values: Vec<(&str, f64)> = Vec::new();
        for (key, key_node, value) in &f.entries {
            let known = *key == DEFAULT_WEIGHT || names.contains(key);
            if !known && complete {
                let hint = if others.contains(key) {
                    Some(format!("`{key}` is a {other_noun}: its weight goes in `{other_map}`"))
                } else {
                    suggest::hint(key, names.iter().copied())
                };
                self.ctx.err(
                    key_node,
                    K::UnknownVariable,
                    format!("`{key}` in {what} is not a {noun} of the problem"),
                    format!("a {noun} name ({}) or `\"*\"`", list(names)),
                    hint,
                );
                ok = false;
                continue;
            }
            let Some(v) = self.ctx.number(value, check) else {
                ok = false;
                continue;
            };
            if control && v <= 0.0 {
                let (kind, message) = if v == 0.0 {
                    (K::ZeroControlWeight, format!("control weight `{}` is 0", value.path))
                } else {
                    (
                        K::OutOfRange,
                        format!("`{}` must be > 0, found {}", value.path, value.text().unwrap_or("")),
                    )
                };
                self.ctx.err(
                    value,
                    kind,
                    message,
                    "a weight > 0 for every control".into(),
                    Some(
                        "R must be positive definite for the Newton system: use a small weight such as 1e-3"
                            .into(),
                    ),
                );
                ok = false;
                continue;
            }
            if known {
                values.push((key, v));
            }
        }
        let default = values.iter().find(|(k, _)| *k == DEFAULT_WEIGHT).map(|(_, v)| *v);
        let default_given = f.get(DEFAULT_WEIGHT).is_some();
        let mut out = Vec::with_capacity(names.len());
        let mut missing = Vec::new();
        for name in names {
            match values.iter().find(|(k, _)| k == name).map(|(_, v)| *v).or(default) {
                Some(v) => out.push(v),
                None => {
                    let given = f.get(name).is_some();
                    if !given && !default_given {
                        missing.push(*name);
                    }
                    out.push(0.0);
                }
            }
        }
        if !missing.is_empty() {
            let plural = if missing.len() == 1 { "" } else { "s" };
            let example = if control { "0.1" } else { "1.0" };
            self.ctx.err_key(
                node,
                K::MissingWeight,
                format!("{what} has no weight for the {noun}{plural} {}", quoted_list(&missing)),
                format!("a weight for every {noun}: {}", list(names)),
                Some(format!("add `\"*\": {example}` as a default, or a weight for each missing name")),
            );
            ok = false;
        }
        ok.then_some(out)
    }

    #[allow(clippy::type_complexity)]
    fn cost(
        &mut self,
        node: &'n Node,
        states: &[&str],
        controls: &[&str],
        complete: bool,
    ) -> Option<(Vec<f64>, Vec<f64>, Option<Vec<f64>>)> {
        let f = self.ctx.fields(node, Some(COST_KEYS), "`cost`")?;
        let q = match f.get("Q") {
            Some(n) => self.weights(n, "Q", states, controls, complete, false),
            None => {
                self.ctx.missing(node, "Q", "a map of state weights (>= 0)".into(), None);
                None
            }
        };
        let r = match f.get("R") {
            Some(n) => self.weights(n, "R", controls, states, complete, true),
            None => {
                self.ctx.missing(node, "R", "a map of control weights (> 0)".into(), None);
                None
            }
        };
        let terminal = match f.get("terminal") {
            Some(n) => self.weights(n, "terminal", states, controls, complete, false).map(Some),
            None => Some(None),
        };
        Some((q?, r?, terminal?))
    }

    fn slack(&mut self, node: &'n Node) -> Option<DynamicsSlack> {
        let f = self.ctx.fields(node, Some(SLACK_KEYS), "`dynamics_slack`")?;
        let lower = self.ctx.req_num(&f, "lower", POSITION);
        let upper = self.ctx.req_num(&f, "upper", POSITION);
        let weight = self.ctx.req_num(&f, "weight", POSITIVE_WEIGHT);
        let (lower, upper) = (lower?, upper?);
        if lower >= upper {
            let at = f.get("upper")?;
            self.ctx.err(
                at,
                K::InvalidBounds,
                format!("slack lower bound {lower:?} is not below the upper bound {upper:?}"),
                "lower < upper".into(),
                None,
            );
            return None;
        }
        Some(DynamicsSlack { lower, upper, weight: weight? })
    }

    fn obstacles(
        &mut self,
        node: &'n Node,
        base: Option<BaseSpec>,
        steps: Option<usize>,
        spheres: usize,
    ) -> Option<Obstacles> {
        let fixed = base.is_some_and(|b| b.kind == BaseKind::Fixed);
        if fixed && spheres == 0 {
            self.ctx.err_key(
                node,
                K::FixedBaseObstacles,
                "obstacle constraints need a moving base or collision spheres, but `base.type` is `fixed` and the spec has no `collision_spheres`".into(),
                "no `obstacles` section with a fixed base, unless `collision_spheres` keep the arm clear".into(),
                Some("remove `obstacles`, add `collision_spheres`, or make the base `differential` or `omnidirectional`".into()),
            );
        }
        let f = self.ctx.fields(node, Some(OBSTACLE_KEYS), "`obstacles`")?;
        let count = match f.get("count") {
            Some(n) => self.ctx.integer(n, 1, MAX_OBSTACLES, None),
            None => {
                self.ctx.missing(node, "count", format!("an integer in 1..={MAX_OBSTACLES}"), None);
                None
            }
        };
        let d_safe = self.ctx.req_num(&f, "d_safe", DISTANCE);
        let gamma = self.ctx.req_num(&f, "gamma", GAMMA);
        let max_stages = steps.map_or(MAX_STEPS, |s| s as i64);
        let stages = match f.get("cbf_stages") {
            Some(n) => {
                let hint =
                    steps.map(|s| format!("the CBF stages must fit in the horizon (`horizon.steps` = {s})"));
                self.ctx.integer(n, 1, max_stages, hint)
            }
            None => {
                self.ctx.missing(
                    node,
                    "cbf_stages",
                    "an integer M with 1 <= M <= horizon.steps".into(),
                    None,
                );
                None
            }
        };
        let slack_weight = self.ctx.req_num(&f, "slack_weight", POSITIVE_WEIGHT);
        let voxel_size = self.ctx.opt_num(&f, "voxel_size", DISTANCE).map(|v| v.unwrap_or(0.2));
        let points = match f.get("points") {
            None if fixed => Some(Vec::new()),
            None => Some(vec![ClearancePoint {
                name: "base_center".into(),
                location: PointLocation::BaseFrame { x: 0.0, y: 0.0 },
                radius: None,
            }]),
            Some(n) if fixed => {
                self.ctx.err_key(
                    n,
                    K::FixedBaseObstacles,
                    "base clearance points need a moving base, but `base.type` is `fixed`".into(),
                    "no `obstacles.points` with a fixed base".into(),
                    Some("remove `points`: the collision spheres keep a fixed arm clear".into()),
                );
                None
            }
            Some(n) => self.points(n),
        };
        let dimension = match f.get("dimension") {
            Some(n) => self.ctx.integer(
                n,
                2,
                3,
                Some("2: (x, y) points of a 2-D LIDAR; 3: (x, y, z) points of a 3-D sensor".into()),
            ),
            None => Some(2),
        };
        let sphere_margin = self.ctx.opt_num(&f, "sphere_margin", MARGIN).map(|v| v.unwrap_or(0.0));
        Some(Obstacles {
            count: count? as usize,
            d_safe: d_safe?,
            gamma: gamma?,
            stages: stages? as usize,
            slack_weight: slack_weight?,
            voxel_size: voxel_size?,
            points: points?,
            dimension: dimension? as usize,
            sphere_margin: sphere_margin?,
        })
    }

    fn points(&mut self, node: &'n Node) -> Option<Vec<ClearancePoint>> {
        let items = self.ctx.seq(node, "`obstacles.points`")?;
        if items.len() > MAX_POINTS {
            self.ctx.err(
                node,
                K::InvalidValue,
                format!("`obstacles.points` has {} entries", items.len()),
                format!("1 to {MAX_POINTS} `{{ name, x, y }}` points"),
                Some(
                    "cover the footprint with a few points; each adds `count` soft rows per CBF stage".into(),
                ),
            );
            return None;
        }
        if items.is_empty() {
            self.ctx.err(
                node,
                K::InvalidValue,
                "`obstacles.points` is empty".into(),
                "at least one `{ name, x, y }` point".into(),
                Some("remove `points` to use the base centre".into()),
            );
            return None;
        }
        let mut ok = true;
        let mut out: Vec<(ClearancePoint, &'n Node)> = Vec::new();
        for item in items {
            let Some(p) = self.ctx.fields(item, Some(POINT_KEYS), "a clearance point") else {
                ok = false;
                continue;
            };
            let name = self.ctx.req_str(&p, "name", "a point name");
            let x = self.ctx.req_num(&p, "x", COORDINATE);
            let y = self.ctx.req_num(&p, "y", COORDINATE);
            let radius = self.ctx.opt_num(&p, "radius", DISTANCE);
            let (Some(name), Some(x), Some(y), Some(radius), Some(name_node)) =
                (name, x, y, radius, p.get("name"))
            else {
                ok = false;
                continue;
            };
            if let Some((_, first)) = out.iter().find(|(c, _)| c.name == name) {
                let line = first.span.line;
                self.ctx.err(
                    name_node,
                    K::DuplicateName,
                    format!("clearance point `{name}` is given twice"),
                    "unique point names".into(),
                    Some(format!("the first `{name}` is on line {line}")),
                );
                ok = false;
                continue;
            }
            out.push((
                ClearancePoint {
                    name: name.to_string(),
                    location: PointLocation::BaseFrame { x, y },
                    radius,
                },
                name_node,
            ));
        }
        ok.then(|| out.into_iter().map(|(p, _)| p).collect())
    }

    /// Three finite numbers `[x, y, z]` (m).
    fn vec3(&mut self, node: &'n Node, what: &str) -> Option<[f64; 3]> {
        let items = self.ctx.seq(node, what)?;
        if items.len() != 3 {
            self.ctx.err(
                node,
                K::InvalidValue,
                format!("{what} has {} numbers", items.len()),
                "three numbers `[x, y, z]` (m)".into(),
                None,
            );
            return None;
        }
        let v: Vec<Option<f64>> = items.iter().map(|i| self.ctx.number(i, COORDINATE)).collect();
        Some([v[0]?, v[1]?, v[2]?])
    }

    /// `end_effector` and `collision_spheres`: the links' paths from the chain's root, driven by
    /// the problem's states. `Some(None)` when the spec has neither, `None` on errors.
    fn kinematics(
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
        ok.then(|| Some(Kinematics { root: root.clone(), links, end_effector, spheres: out }))
    }

    /// The `end_effector` map: `(link node, link name, task)`, the link index set later.
    fn end_effector_fields(&mut self, node: &'n Node) -> Option<(&'n Node, String, EndEffector)> {
        let f = self.ctx.fields(node, Some(EE_KEYS), "`end_effector`")?;
        let link = self.ctx.req_str(&f, "link", "a link name");
        let offset = match f.get("offset") {
            Some(n) => self.vec3(n, "`end_effector.offset`"),
            None => Some([0.0; 3]),
        };
        let wp = self.ctx.req_num(&f, "position_weight", WEIGHT);
        let wo = self.ctx.opt_num(&f, "orientation_weight", WEIGHT);
        let tp = self.ctx.opt_num(&f, "terminal_position_weight", WEIGHT);
        let to = self.ctx.opt_num(&f, "terminal_orientation_weight", WEIGHT);
        let (link, offset, wp, wo, tp, to) = (link?, offset?, wp?, wo?, tp?, to?);
        let e = EndEffector {
            link: 0,
            offset,
            position_weight: wp,
            orientation_weight: wo.unwrap_or(0.0),
            terminal_position_weight: tp.unwrap_or(0.0),
            terminal_orientation_weight: to.unwrap_or(0.0),
        };
        if e.position_weight == 0.0
            && e.orientation_weight == 0.0
            && e.terminal_position_weight == 0.0
            && e.terminal_orientation_weight == 0.0
        {
            let at = f.get("position_weight")?;
            self.ctx.err(
                at,
                K::OutOfRange,
                "every weight of `end_effector` is 0: the task would track nothing".into(),
                "a position or orientation weight > 0".into(),
                Some("give `position_weight` a positive value, or remove `end_effector`".into()),
            );
            return None;
        }
        Some((f.get("link")?, link.to_string(), e))
    }

    /// The `collision_spheres` list: `(link node, link name, sphere)` per entry.
    #[allow(clippy::type_complexity)]
    fn sphere_fields(&mut self, node: &'n Node) -> Option<Vec<(&'n Node, String, CollisionSphere)>> {
        let items = self.ctx.seq(node, "`collision_spheres`")?;
        if items.is_empty() || items.len() > MAX_SPHERES {
            self.ctx.err(
                node,
                K::InvalidValue,
                format!("`collision_spheres` has {} entries", items.len()),
                format!("1 to {MAX_SPHERES} `{{ link, center, radius }}` entries"),
                Some("remove `collision_spheres` to keep only the base clear, or cover each link with a few spheres".into()),
            );
            return None;
        }
        let mut ok = true;
        let mut out = Vec::new();
        for item in items {
            let Some(f) = self.ctx.fields(item, Some(SPHERE_KEYS), "a collision sphere") else {
                ok = false;
                continue;
            };
            let link = self.ctx.req_str(&f, "link", "a link name");
            let center = match f.get("center") {
                Some(n) => self.vec3(n, "a sphere's `center`"),
                None => Some([0.0; 3]),
            };
            let radius = self.ctx.req_num(&f, "radius", DISTANCE);
            match (link, center, radius, f.get("link")) {
                (Some(link), Some(center), Some(radius), Some(n)) => {
                    out.push((n, link.to_string(), CollisionSphere { link: 0, center, radius }))
                }
                _ => ok = false,
            }
        }
        ok.then_some(out)
    }

    fn solver(&mut self, node: &'n Node) -> Option<SolverSettings> {
        let f = self.ctx.fields(node, Some(SOLVER_KEYS), "`solver`")?;
        let d = SolverSettings::default();
        let tolerance = self.ctx.opt_num(&f, "tolerance", TOLERANCE).map(|v| v.unwrap_or(d.tolerance));
        let acceptable = self.ctx.opt_num(&f, "acceptable_tolerance", TOLERANCE);
        let max_iterations = match f.get("max_iterations") {
            Some(n) => self.ctx.integer(n, 1, MAX_ITERATIONS as i64, None).map(|v| v as usize),
            None => Some(d.max_iterations),
        };
        let time_limit = self.ctx.opt_num(&f, "time_limit", TIME_LIMIT).map(|v| v.unwrap_or(d.time_limit));
        let tolerance = tolerance?;
        let acceptable = acceptable?;
        let acceptable_tolerance = acceptable.unwrap_or(d.acceptable_tolerance.max(tolerance));
        if acceptable_tolerance < tolerance {
            let at = f.get("acceptable_tolerance").or(f.get("tolerance"))?;
            self.ctx.err(
                at,
                K::InvalidBounds,
                format!("`acceptable_tolerance` {acceptable_tolerance} is below `tolerance` {tolerance}"),
                "acceptable_tolerance >= tolerance".into(),
                Some("the acceptable status is a looser tolerance than convergence".into()),
            );
            return None;
        }
        Some(SolverSettings {
            tolerance,
            acceptable_tolerance,
            max_iterations: max_iterations?,
            time_limit: time_limit?,
        })
    }
}
