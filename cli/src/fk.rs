//! `mpc fk`: the map-frame poses of the links a spec uses (end-effector and sphere links) at one
//! state, evaluated from the problem's own expression graph, as `tf2_echo` would print them or
//! as JSON.

use std::process::ExitCode;

use mpc_codegen::ocp::Geometry;
use mpc_codegen::sym::{Arg, Graph, Id};
use mpc_runtime::math::pose_from_matrix;
use mpc_spec::{BaseKind, Kinematics, LoadOptions, Problem};
use serde_json::{json, Map, Value};

use crate::out::{outln, Failure};
use crate::Args;

/// A sphere at one state: link, centre in the link frame, map-frame centre, radius, name.
type SpherePose = (String, [f64; 3], [f64; 3], f64, Option<String>);

/// The poses at one state.
struct Poses {
    /// Each link the spec uses: name and `[x, y, z, qw, qx, qy, qz]`.
    links: Vec<(String, [f64; 7])>,
    /// The rotation (row-major) of each link, for the roll-pitch-yaw column.
    rotations: Vec<[f64; 9]>,
    /// The end-effector link, its offset, point and `[x, y, z, qw, qx, qy, qz]` (the point and
    /// the link's orientation).
    end_effector: Option<(String, [f64; 3], [f64; 7])>,
    /// Each sphere: link, centre in the link frame, map-frame centre, radius, name.
    spheres: Vec<SpherePose>,
}

/// Runs `mpc fk`, printing its output or its error; returns the exit code.
pub fn main(args: &Args) -> ExitCode {
    crate::out::exit_code(run(args))
}

fn run(args: &Args) -> Result<(), Failure> {
    let spec = args.spec.as_ref().ok_or_else(|| Failure::Usage("error: `fk` needs `--spec SPEC`".into()))?;
    let opts = LoadOptions { urdf_override: args.urdf.clone() };
    let problem = mpc_spec::load_with(spec, &opts).map_err(|r| Failure::Error(r.to_string()))?;
    let kinematics =
        problem.kinematics.as_ref().filter(|k| k.end_effector.is_some() || !k.spheres.is_empty());
    let any_link = args.all_links || !args.links.is_empty();
    if kinematics.is_none() && !any_link {
        return Err(Failure::Error(format!(
            "error: the spec has no kinematics: add end_effector or collision_spheres, or ask for \
             links with `--link NAME` or `--all`\n  --> {}",
            crate::shown(spec)
        )));
    }
    let raw = args.state.as_deref().ok_or_else(|| {
        Failure::Usage(format!("error: `fk` needs `--state v1,v2,...`{}", expected(&problem)))
    })?;
    let state = parse_state("--state", raw, &problem).map_err(Failure::Usage)?;
    let mut poses = match kinematics {
        Some(k) => evaluate(&problem, k, &state),
        None => Poses { links: Vec::new(), rotations: Vec::new(), end_effector: None, spheres: Vec::new() },
    };
    if any_link {
        add_links(args, &problem, &state, &mut poses)?;
    }
    if args.json {
        let text = serde_json::to_string_pretty(&to_json(&problem, &state, &poses))
            .map_err(|e| Failure::Error(format!("error: cannot encode the poses: {e}")))?;
        outln!("{text}");
    } else {
        print_table(&problem, spec, &state, &poses);
    }
    Ok(())
}

/// Adds the links `--link` names (or every link, `--all`) that `poses` lacks, placed by
/// [`crate::geometry::Links`].
fn add_links(args: &Args, problem: &Problem, state: &[f64], poses: &mut Poses) -> Result<(), Failure> {
    let links = crate::geometry::Links::new(problem).map_err(|e| Failure::Error(format!("error: {e}")))?;
    let wanted: Vec<usize> = if args.all_links {
        (0..links.names().count()).collect()
    } else {
        let mut found = Vec::new();
        for name in &args.links {
            let i = links.find(name).ok_or_else(|| no_such_link(name, &links.names().collect::<Vec<_>>()))?;
            found.push(i);
        }
        found
    };
    let names: Vec<String> = links.names().map(str::to_string).collect();
    for i in wanted {
        if poses.links.iter().any(|(n, _)| *n == names[i]) {
            continue;
        }
        let p = links.pose(i, state);
        let mut m = [0.0; 12];
        m[..9].copy_from_slice(&p.r);
        m[9..].copy_from_slice(&p.p);
        poses.links.push((names[i].clone(), pose_from_matrix(&m)));
        poses.rotations.push(p.r);
    }
    Ok(())
}

/// The usage error of `--link NAME` for a link the URDF lacks (`links`): the nearest name, and
/// every name.
pub(crate) fn no_such_link(name: &str, links: &[&str]) -> Failure {
    let hint = crate::near::nearest(name, links.iter().copied())
        .map_or(String::new(), |l| format!("\n  = did you mean `{l}`?"));
    Failure::Usage(format!(
        "error: `--link {name}`: the URDF has no such link{hint}\n  = its links: {}\n  = hint: a link is named by its URDF `<link name=\"...\">`, case and all",
        links.join(", ")
    ))
}

/// "`: NX = n values, for the states a, b, c`": what `--state` must hold.
pub(crate) fn expected(problem: &Problem) -> String {
    let names: Vec<&str> = problem.states.iter().map(|s| s.name.as_str()).collect();
    format!(
        "\n  = expected {} comma-separated numbers (NX = {}), for the states {}",
        names.len(),
        names.len(),
        names.join(", ")
    )
}

/// The state list of `flag` (`--state`): exactly NX finite numbers.
pub(crate) fn parse_state(flag: &str, raw: &str, problem: &Problem) -> Result<Vec<f64>, String> {
    let items: Vec<&str> = raw.split(',').map(str::trim).collect();
    let mut state = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        let v: f64 = item.parse().map_err(|_| {
            format!("error: `{flag}` entry {} is `{item}`, not a number{}", i + 1, expected(problem))
        })?;
        if !v.is_finite() {
            return Err(format!(
                "error: `{flag}` entry {} is `{item}`, not a finite number{}",
                i + 1,
                expected(problem)
            ));
        }
        state.push(v);
    }
    if state.len() != problem.nx() {
        return Err(format!(
            "error: `{flag}` has {} value{}, the spec has {} states{}",
            state.len(),
            if state.len() == 1 { "" } else { "s" },
            problem.nx(),
            expected(problem)
        ));
    }
    Ok(state)
}

/// Evaluates the problem's link poses, end-effector point and sphere centres at `state`.
fn evaluate(problem: &Problem, k: &Kinematics, state: &[f64]) -> Poses {
    // Only the kinematics: the link poses as graph nodes of the state (inputs `W` 0..nx), without
    // the rest of the NLP and its derivatives.
    let mut g = Graph::new();
    let x: Vec<Id> = (0..problem.nx()).map(|i| g.input(Arg::W, i)).collect();
    let geo = Geometry::new(&mut g, problem, k, &x);
    let end_effector_nodes = geo.end_effector(&mut g, k);
    let sphere_nodes: Vec<[Id; 3]> = (0..k.spheres.len()).map(|i| geo.sphere_center(&mut g, k, i)).collect();
    let mut outputs: Vec<Id> = Vec::new();
    for pose in &geo.links {
        outputs.extend(pose.r.iter().flatten());
        outputs.extend(pose.p);
    }
    if let Some((p, r)) = &end_effector_nodes {
        outputs.extend(r.iter().flatten());
        outputs.extend(p);
    }
    for c in &sphere_nodes {
        outputs.extend(c);
    }
    let input = |i: mpc_codegen::sym::Input| match (i.arg, state.get(i.index as usize)) {
        (Arg::W, Some(&v)) => v,
        _ => 0.0,
    };
    let values = g.eval(&outputs, &input);
    let mut at = 0;
    let mut next12 = || {
        let m: [f64; 12] = values[at..at + 12].try_into().expect("12 values");
        at += 12;
        m
    };
    let mut links = Vec::new();
    let mut rotations = Vec::new();
    for path in &k.links {
        let m = next12();
        links.push((path.link.clone(), pose_from_matrix(&m)));
        rotations.push(m[..9].try_into().expect("9 values"));
    }
    let end_effector = match (&end_effector_nodes, &k.end_effector) {
        (Some(_), Some(e)) => Some((k.links[e.link].link.clone(), e.offset, pose_from_matrix(&next12()))),
        _ => None,
    };
    let spheres = k
        .spheres
        .iter()
        .map(|s| {
            let c = [values[at], values[at + 1], values[at + 2]];
            at += 3;
            (k.links[s.link].link.clone(), s.center, c, s.radius, s.name.clone())
        })
        .collect();
    Poses { links, rotations, end_effector, spheres }
}

fn to_json(problem: &Problem, state: &[f64], poses: &Poses) -> Value {
    let mut links = Map::new();
    for (name, p) in &poses.links {
        links.insert(
            name.clone(),
            json!({ "position": [p[0], p[1], p[2]], "quaternion": [p[3], p[4], p[5], p[6]] }),
        );
    }
    let end_effector = match &poses.end_effector {
        Some((link, offset, p)) => json!({
            "link": link,
            "offset": offset,
            "position": [p[0], p[1], p[2]],
            "quaternion": [p[3], p[4], p[5], p[6]],
        }),
        None => Value::Null,
    };
    let spheres: Vec<Value> = poses
        .spheres
        .iter()
        .map(|(link, local, c, r, name)| {
            json!({ "name": name, "link": link, "center_in_link": local, "center": c, "radius": r })
        })
        .collect();
    json!({
        "state_names": problem.states.iter().map(|s| s.name.as_str()).collect::<Vec<_>>(),
        "state": state,
        "frame": "map",
        "root": problem.kinematics.as_ref().map(|k| k.root.as_str()),
        "links": links,
        "end_effector": end_effector,
        "spheres": spheres,
    })
}

/// Roll, pitch, yaw (deg) of a rotation `Rz(yaw) Ry(pitch) Rx(roll)` (row-major), as URDF and tf2
/// write them.
fn rpy_degrees(r: &[f64; 9]) -> [f64; 3] {
    let roll = r[7].atan2(r[8]);
    let pitch = (-r[6]).atan2((r[0] * r[0] + r[3] * r[3]).sqrt());
    let yaw = r[3].atan2(r[0]);
    [roll.to_degrees(), pitch.to_degrees(), yaw.to_degrees()]
}

/// `v`, with what would print as `-0` at `digits` decimals shown as `0`.
fn tidy(v: f64, digits: i32) -> f64 {
    if v.abs() < 0.5 * 10f64.powi(-digits) {
        0.0
    } else {
        v
    }
}

fn vec3(v: &[f64]) -> String {
    format!("[{:>9.6}, {:>9.6}, {:>9.6}]", tidy(v[0], 6), tidy(v[1], 6), tidy(v[2], 6))
}

fn print_table(problem: &Problem, spec: &std::path::Path, state: &[f64], poses: &Poses) {
    let root = problem.kinematics.as_ref().map_or("the URDF's root", |k| k.root.as_str());
    let base = format!("{:?}", problem.base).to_lowercase();
    outln!("spec `{}`: robot `{}`, {base} base", crate::shown(spec), problem.name);
    let named: Vec<String> =
        problem.states.iter().zip(state).map(|(s, v)| format!("{} = {v}", s.name)).collect();
    outln!("state: {}", named.join(", "));
    if problem.base == BaseKind::Fixed {
        outln!("poses in the map frame, which is the root link `{root}`");
    } else {
        let offset = match problem.root_offset {
            [0.0, 0.0, 0.0] => String::new(),
            o => format!(", offset by root_offset [{}, {}, {}] in the base frame", o[0], o[1], o[2]),
        };
        outln!("poses in the map frame: the root link `{root}` at (x, y, 0) with yaw theta{offset}");
    }
    outln!();
    let width = poses.links.iter().map(|(n, _)| n.len()).chain(["link".len()]).max().unwrap_or(4);
    outln!(
        "  {:<width$}  {:<33}  {:<44}  RPY (deg)",
        "link",
        "translation (m) [x, y, z]",
        "rotation (quaternion) [w, x, y, z]"
    );
    for ((name, p), r) in poses.links.iter().zip(&poses.rotations) {
        let [roll, pitch, yaw] = rpy_degrees(r).map(|a| tidy(a, 3));
        let q = p.map(|v| tidy(v, 6));
        outln!(
            "  {:<width$}  {}  [{:>9.6}, {:>9.6}, {:>9.6}, {:>9.6}]  [{:>8.3}, {:>8.3}, {:>8.3}]",
            name,
            vec3(&p[..3]),
            q[3],
            q[4],
            q[5],
            q[6],
            roll,
            pitch,
            yaw
        );
    }
    if let Some((link, offset, p)) = &poses.end_effector {
        outln!();
        outln!("end effector: `{link}` + offset {offset:?} (link frame) at {} m", vec3(&p[..3]));
    }
    if !poses.spheres.is_empty() {
        outln!();
        let margin = problem.obstacles.as_ref().map_or(0.0, |o| o.sphere_margin);
        outln!(
            "collision spheres{}:",
            if margin > 0.0 {
                format!(" (the CBFs add sphere_margin {margin} m to each radius)")
            } else {
                String::new()
            }
        );
        let w = poses.spheres.iter().map(|s| s.0.len()).chain(["link".len()]).max().unwrap_or(4);
        outln!("  {:>2}  {:<w$}  {:<33}  radius (m)", "#", "link", "centre (m) [x, y, z]");
        for (i, (link, _, c, r, name)) in poses.spheres.iter().enumerate() {
            let name = name.as_deref().map_or(String::new(), |n| format!("  ({n})"));
            outln!("  {:>2}  {:<w$}  {}  {r}{name}", i, link, vec3(c));
        }
    }
}

/// The end-effector pose `[x, y, z, qw, qx, qy, qz]` of a spec's states, from the problem's own
/// expression graph, built once (for `bench`'s whole-body instances).
pub(crate) struct EndEffector {
    graph: Graph,
    outputs: Vec<Id>,
}

impl EndEffector {
    /// `None` when the spec has no end-effector task.
    pub(crate) fn new(problem: &Problem) -> Option<EndEffector> {
        let k = problem.kinematics.as_ref().filter(|k| k.end_effector.is_some())?;
        let mut g = Graph::new();
        let x: Vec<Id> = (0..problem.nx()).map(|i| g.input(Arg::W, i)).collect();
        let geo = Geometry::new(&mut g, problem, k, &x);
        let (p, r) = geo.end_effector(&mut g, k)?;
        let mut outputs: Vec<Id> = r.iter().flatten().copied().collect();
        outputs.extend(p);
        Some(EndEffector { graph: g, outputs })
    }

    /// The pose at `state`.
    pub(crate) fn pose(&self, state: &[f64]) -> [f64; 7] {
        let input = |i: mpc_codegen::sym::Input| match (i.arg, state.get(i.index as usize)) {
            (Arg::W, Some(&v)) => v,
            _ => 0.0,
        };
        let v = self.graph.eval(&self.outputs, &input);
        let mut m = [0.0; 12];
        m.copy_from_slice(&v[..12]);
        pose_from_matrix(&m)
    }
}
