//! From the YAML node tree (and the URDF it names) to a validated [`Problem`].
//!
//! Decoding never stops at the first mistake: every section is checked, every diagnostic is
//! collected, and a [`Problem`] is only assembled when there are none.
//!
//! One module per section of the spec, in the order `docs/spec.md` reads: [`base`], [`joints`]
//! (a URDF chain or a list, overrides, couplings), [`cost`], [`dynamics_slack`],
//! [`obstacles`], [`end_effector`], [`collision_spheres`], [`self_collision`], [`solver`], and the
//! [`kinematics`] of the links the end effector and the spheres name. The top level (`robot`,
//! `urdf`, `horizon`) and the assembly of the [`Problem`] are here; the shared plumbing (located
//! diagnostics, the checks of a map's keys and of values) is [`ctx`], and the ranges of every
//! number are [`limits`].

use std::path::{Path, PathBuf};

mod base;
mod collision_spheres;
mod cost;
mod ctx;
mod dynamics_slack;
mod end_effector;
mod joints;
mod kinematics;
mod limits;
mod obstacles;
mod self_collision;
mod solver;

pub use limits::{
    MAX_HORIZON, MAX_ITERATIONS, MAX_JOINTS, MAX_SPHERES, MAX_TIME_LIMIT, MAX_TOLERANCE, MIN_TOLERANCE,
};

use base::{BaseSpec, BASE_KEYS};
use collision_spheres::SPHERE_KEYS;
use cost::{COST_KEYS, DEFAULT_WEIGHT};
use ctx::{Ctx, Fields};
use dynamics_slack::SLACK_KEYS;
use end_effector::EE_KEYS;
use joints::{Joints, CHAIN_KEYS, COUPLING_KEYS, JOINTS_KEYS, LIST_KEYS, OVERRIDE_KEYS};
use limits::{DT, MAX_STEPS};
use obstacles::{OBSTACLE_KEYS, POINT_KEYS};
use self_collision::SELF_KEYS;
use solver::SOLVER_KEYS;

use crate::diagnostics::{Diagnostic, ErrorKind as K};
use crate::model::*;
use crate::names;
use crate::source::Lines;
use crate::suggest;
use crate::yaml::Node;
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
    "self_collision",
    "solver",
];
const HORIZON_KEYS: &[&str] = &["steps", "dt"];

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
    ("self_collision", SELF_KEYS),
    ("solver", SOLVER_KEYS),
];

struct Decoder<'a, 'n> {
    ctx: Ctx<'a>,
    opts: &'a LoadOptions,
    inputs: Vec<PathBuf>,
    top: Option<Fields<'n>>,
}

/// States and controls, in problem order. Names are "certain" when they are known to be part of
/// the problem; the lists are "complete" when no part failed to decode.
struct Variables {
    /// `(name, kind, wraps)`.
    states: Vec<(String, StateKind, bool)>,
    /// `(name, kind, lower, upper)`.
    controls: Vec<(String, ControlKind, f64, f64)>,
    /// The base's states, which come first.
    base_states: usize,
    complete: bool,
}

impl Variables {
    /// The base's states and controls, then the joints'.
    fn of(base: Option<BaseSpec>, joints: Option<&Joints<'_>>) -> Self {
        let mut states: Vec<(String, StateKind, bool)> = Vec::new();
        let mut controls: Vec<(String, ControlKind, f64, f64)> = Vec::new();
        let mut complete = true;
        match base {
            Some(b) if b.kind != BaseKind::Fixed => {
                states.push(("x".into(), StateKind::BaseX, false));
                states.push(("y".into(), StateKind::BaseY, false));
                states.push(("theta".into(), StateKind::BaseHeading, b.wrap_heading));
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
        match joints {
            Some(j) => {
                complete &= j.complete;
                for (i, joint) in j.joints.iter().enumerate() {
                    states.push((joint.name.clone(), StateKind::Joint(joint.ty), joint.wraps()));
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
        Variables { states, controls, base_states, complete }
    }
}

/// Every section decoded without errors.
struct Sections<'n> {
    name: String,
    base: BaseSpec,
    joints: Joints<'n>,
    steps: usize,
    dt: f64,
    q: Vec<f64>,
    r: Vec<f64>,
    terminal: Option<Vec<f64>>,
    slack: Option<DynamicsSlack>,
    obstacles: Option<Obstacles>,
    kinematics: Option<Kinematics>,
    solver: SolverSettings,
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
    /// The outline: the top-level map, each section in turn (the later ones checked against the
    /// states and controls the earlier ones give), then the problem if every section decoded.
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

        let vars = Variables::of(base, joints.as_ref());
        let state_names: Vec<&str> = vars.states.iter().map(|s| s.0.as_str()).collect();
        let control_names: Vec<&str> = vars.controls.iter().map(|c| c.0.as_str()).collect();

        let cost = match top.get("cost") {
            Some(n) => self.cost(n, &state_names, &control_names, vars.complete),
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
        let mut kinematics = match &joints {
            Some(j) => self.kinematics(&top, j, vars.base_states),
            None => Some(None),
        };
        let spheres = kinematics.as_ref().and_then(|k| k.as_ref()).map_or(0, |k| k.spheres.len());
        let self_ok = self.self_collision(&top, kinematics.as_mut());
        let kinematics = kinematics.filter(|_| self_ok);
        let obstacles = self.obstacles_section(&top, base, horizon.0, spheres);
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
        let sections =
            Sections { name, base, joints, steps, dt, q, r, terminal, slack, obstacles, kinematics, solver };
        Some(self.problem(file, vars, sections))
    }

    /// The problem of the decoded sections: the states with their weights and position bounds,
    /// the controls with their weights, and the files read.
    fn problem(&self, file: &Path, vars: Variables, sections: Sections<'n>) -> Problem {
        let Variables { states, controls, base_states, .. } = vars;
        let Sections { name, base, joints, steps, dt, q, r, terminal, slack, obstacles, kinematics, solver } =
            sections;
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
        Problem {
            name,
            spec_path: file.to_path_buf(),
            base: base.kind,
            max_speed: base.max_speed,
            root_offset: base.root_offset,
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
        }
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
}
