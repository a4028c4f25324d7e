//! `mpc spheres`: collision spheres for links of a spec's URDF, printed as the entries of the
//! spec's `collision_spheres` list. A link's box, cylinder, capsule and sphere collision
//! primitives are covered ([`crate::cover`]); a link with only meshes (or no collision at all)
//! gets a rough start from the joint origins the replay page's skeleton joins it to. Which links
//! may carry spheres is the spec loader's word: the spec is loaded with the spheres in place.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use mpc_spec::kinematics::{LinkGeometry, Shape, ShapeKind};
use mpc_spec::{ErrorKind, LoadOptions, Report, MAX_SPHERES};

use crate::cover::{cover, snap, snap_up, Ball, Cover};
use crate::out::{errln, outln, Failure};
use crate::replay_model::Joined;
use crate::Args;

/// The default `--tolerance` (m).
pub(crate) const TOLERANCE: f64 = 0.02;
/// The default `--max`: spheres per primitive.
pub(crate) const MAX: usize = 8;
/// The largest `--tolerance` (m).
const MAX_TOLERANCE: f64 = 1.0;
/// A rough sphere's radius (m) on a link that joins no other: no length to take it from.
const ROUGH_RADIUS: f64 = 0.05;
/// The smallest radius of a rough sphere (m).
const ROUGH_MIN: f64 = 0.03;
/// The radius of the probe spheres that ask the loader whether a link takes spheres (m).
const PROBE_RADIUS: f64 = 0.05;
/// The `obstacles` section a probe adds to a spec without one (collision spheres need it).
const PROBE_OBSTACLES: &str =
    "obstacles: { dimension: 3, count: 1, d_safe: 0.1, gamma: 0.5, cbf_stages: 1, slack_weight: 1.0 }";

/// Print collision spheres that cover the collision primitives of each --link, as spec YAML
///
/// For each box, cylinder, capsule and sphere of the link's <collision> elements (placed by
/// their origin, in the link frame): spheres whose union holds every point of the primitive,
/// the fewest whose overshoot, the largest distance from a point of the spheres to the
/// primitive, is at most --tolerance, else the smallest overshoot --max spheres reach. Each
/// line says its primitive and overshoot. A link with only meshes (or no collision) gets a
/// rough start from its joint origins, to check with `mpc fk --link` and the replay view. The
/// lines go under the spec's `collision_spheres:`; the spec is loaded with them to check that
/// it takes them (a link off the chain is refused, with the reason).
#[derive(Debug, clap::Args)]
pub(crate) struct SpheresCmd {
    /// The spec (YAML), with `urdf:` and `joints.chain`
    #[arg(long, value_name = "SPEC", value_parser = crate::args::path())]
    spec: PathBuf,
    /// A link of the URDF to cover (repeatable, at least one)
    #[arg(long = "link", value_name = "NAME", required = true)]
    links: Vec<String>,
    /// The overshoot to reach, in metres, positive and at most 1 [default: 0.02]
    #[arg(long, value_name = "METRES", value_parser = tolerance)]
    tolerance: Option<f64>,
    /// Spheres per primitive at most, 1 to 32 (a spec takes 32 in all) [default: 8]
    #[arg(long, value_name = "N", value_parser = max)]
    max: Option<usize>,
    #[command(flatten)]
    urdf: crate::args::Urdf,
}

impl SpheresCmd {
    /// The command line as [`Args`].
    pub(crate) fn into_args(self) -> Args {
        Args {
            command: "spheres".into(),
            spec: Some(self.spec),
            links: self.links,
            sphere_tolerance: self.tolerance,
            sphere_max: self.max,
            urdf: self.urdf.urdf,
            ..Args::default()
        }
    }
}

fn tolerance(v: &str) -> Result<f64, String> {
    match v.parse::<f64>() {
        Ok(t) if t > 0.0 && t <= MAX_TOLERANCE => Ok(t),
        _ => Err(format!(
            "`--tolerance` is a distance in metres, above 0 and at most {MAX_TOLERANCE}, not `{v}`"
        )),
    }
}

fn max(v: &str) -> Result<usize, String> {
    match v.parse::<usize>() {
        Ok(n) if (1..=MAX_SPHERES).contains(&n) => Ok(n),
        _ => Err(format!(
            "`--max` is a whole number of spheres from 1 to {MAX_SPHERES} (a spec takes {MAX_SPHERES}), not `{v}`"
        )),
    }
}

/// Runs `mpc spheres`, printing its output or its error; returns the exit code.
pub fn main(args: &Args) -> ExitCode {
    crate::out::exit_code(run(args))
}

/// The spheres of one link, and the comment lines above them.
struct LinkSpheres {
    /// Comment lines (without `# `).
    notes: Vec<String>,
    /// Each sphere and its line comment.
    balls: Vec<(Ball, String)>,
}

fn run(args: &Args) -> Result<(), Failure> {
    let spec =
        args.spec.as_deref().ok_or_else(|| Failure::Usage("error: `spheres` needs `--spec SPEC`".into()))?;
    let opts = LoadOptions { urdf_override: args.urdf.clone() };
    let problem = mpc_spec::load_with(spec, &opts).map_err(|r| Failure::Error(r.to_string()))?;
    let shown = crate::shown(spec);
    let Some(urdf) = crate::geometry::urdf_of(&problem).map(Path::to_path_buf) else {
        return Err(Failure::Error(format!(
            "error: the spec `{shown}` has no URDF: collision spheres sit on links of `urdf:`, below `joints.chain`'s root\n  = hint: docs/spec.md#collision_spheres"
        )));
    };
    // Loaded: a regular UTF-8 file within the loader's caps.
    let source = std::fs::read_to_string(spec)
        .map_err(|e| Failure::Error(format!("error: cannot read `{}`: {e}", spec.display())))?;
    let geometry =
        mpc_spec::kinematics::geometry(&urdf).map_err(|e| Failure::Error(format!("error: {e}")))?;
    let names: Vec<&str> = geometry.iter().map(|g| g.link.as_str()).collect();
    let mut wanted: Vec<&LinkGeometry> = Vec::new();
    for name in &args.links {
        let g =
            geometry.iter().find(|g| g.link == *name).ok_or_else(|| crate::fk::no_such_link(name, &names))?;
        if !wanted.iter().any(|w| w.link == g.link) {
            wanted.push(g);
        }
    }
    let has_obstacles = problem.obstacles.is_some();
    // The loader's word on each link: one probe sphere on it.
    let probes: Vec<Ball> = vec![Ball { center: [0.0; 3], radius: PROBE_RADIUS }; wanted.len()];
    let links: Vec<&str> = wanted.iter().map(|g| g.link.as_str()).collect();
    let verdicts = match probe(spec, &source, &opts, &links, &probes) {
        Probe::Loads => vec![None; links.len()],
        Probe::Refused(each) => each,
        Probe::Fails(report) => {
            return Err(Failure::Error(format!(
                "error: the spec `{shown}` cannot take collision spheres:\n{report}"
            )))
        }
    };
    let tolerance = args.sphere_tolerance.unwrap_or(TOLERANCE);
    let max = args.sphere_max.unwrap_or(MAX);
    let joined = crate::replay_model::joined(&problem).map_err(|e| Failure::Error(format!("error: {e}")))?;
    let along = chain_children(&problem, &geometry).map_err(|e| Failure::Error(format!("error: {e}")))?;
    outln!(
        "# mpc spheres --spec {shown}: the entries of `collision_spheres:` (link frame, m); tolerance {} m, at most {max} spheres a primitive",
        num(tolerance)
    );
    outln!("# overshoot: the largest distance from a point of a primitive's spheres to the primitive");
    let mut refused = Vec::new();
    let mut printed: Vec<(String, Ball)> = Vec::new();
    for (g, verdict) in wanted.iter().zip(verdicts) {
        if let Some(why) = verdict {
            errln!("error: link `{}` cannot carry collision spheres in `{shown}`: {why}", g.link);
            outln!("  # link `{}`: refused by the spec (see the error)", g.link);
            refused.push(g.link.clone());
            continue;
        }
        let out = if g.collision.is_empty() {
            // The joints along the chain, else those the replay page's skeleton joins.
            let segments = along
                .get(&g.link)
                .or_else(|| joined.as_ref().and_then(|j| j.get(&g.link)))
                .map_or(&[][..], |v| v.as_slice());
            errln!(
                "note: link `{}` has {}: its spheres are a rough start from its joint origins; check them with `mpc fk --spec {shown} --link {}` and the replay view (docs/replay.md)",
                g.link,
                what_it_has(g),
                g.link
            );
            rough(g, segments, &shown)
        } else {
            covered(g, tolerance, max)
        };
        for n in &out.notes {
            outln!("  # {n}");
        }
        for (b, comment) in &out.balls {
            outln!("  {}   # {comment}", entry(&g.link, b));
            printed.push((g.link.clone(), *b));
        }
    }
    finish(spec, &source, &opts, &printed, has_obstacles);
    if refused.is_empty() {
        Ok(())
    } else {
        Err(Failure::Error(format!(
            "error: {} of the links cannot carry spheres: {}",
            refused.len(),
            refused.join(", ")
        )))
    }
}

/// The closing comment: whether the spec loads with the printed spheres as its
/// `collision_spheres` (a warning on stderr when it does not).
fn finish(spec: &Path, source: &str, opts: &LoadOptions, printed: &[(String, Ball)], has_obstacles: bool) {
    if printed.is_empty() {
        return;
    }
    let n = printed.len();
    if n > MAX_SPHERES {
        let m = format!("{n} spheres: a spec takes at most {MAX_SPHERES}; raise --tolerance, lower --max or cover fewer links");
        outln!("  # {m}");
        errln!("warning: {m}");
        return;
    }
    let links: Vec<&str> = printed.iter().map(|(l, _)| l.as_str()).collect();
    let balls: Vec<Ball> = printed.iter().map(|(_, b)| *b).collect();
    let added = if has_obstacles { "" } else { " (and an `obstacles` section, which it lacks)" };
    match probe(spec, source, opts, &links, &balls) {
        Probe::Loads => {
            outln!("  # checked: the spec loads with these {n} spheres as its collision_spheres{added}")
        }
        Probe::Refused(each) => {
            outln!("  # the spec does not load with these {n} spheres as its collision_spheres (see the warning)");
            for why in each.into_iter().flatten() {
                errln!("warning: the spec does not load with these spheres: {why}");
            }
        }
        Probe::Fails(r) => {
            outln!("  # the spec does not load with these {n} spheres as its collision_spheres (see the warning)");
            errln!("warning: the spec does not load with these spheres:\n{r}");
        }
    }
    if !has_obstacles {
        errln!(
            "note: the spec has no `obstacles` section: collision spheres need one (docs/spec.md#obstacles)"
        );
    }
}

/// For each link, the origins (in its frame) of its child joints along the chain: the joints
/// on the way from the URDF's root to a joint the problem moves.
fn chain_children(problem: &mpc_spec::Problem, geometry: &[LinkGeometry]) -> Result<Joined, String> {
    let links = crate::geometry::Links::new(problem)?;
    let mut chain = std::collections::HashSet::new();
    for p in links.paths() {
        if let Some(k) = p.joints.iter().rposition(|j| j.motion != mpc_spec::JointMotion::Fixed) {
            chain.extend(p.joints[..=k].iter().map(|j| j.name.as_str()));
        }
    }
    let mut out = Joined::new();
    for p in links.paths() {
        let parent = geometry.iter().find(|g| g.link == p.link).and_then(|g| g.parent.as_ref());
        if let (Some((_, parent)), Some(j)) = (parent, p.joints.last()) {
            if chain.contains(j.name.as_str()) {
                out.entry(parent.clone()).or_default().push(j.xyz);
            }
        }
    }
    Ok(out)
}

/// "only meshes (2 collision meshes)", "no collision elements": what a link without collision
/// primitives has.
fn what_it_has(g: &LinkGeometry) -> String {
    match g.collision_meshes {
        0 => "no collision elements".into(),
        1 => "only meshes (1 collision mesh)".into(),
        n => format!("only meshes ({n} collision meshes)"),
    }
}

/// The covering of each collision primitive of `g`.
fn covered(g: &LinkGeometry, tolerance: f64, max: usize) -> LinkSpheres {
    let mut notes = vec![format!(
        "link `{}`: {} collision primitive{}",
        g.link,
        g.collision.len(),
        if g.collision.len() == 1 { "" } else { "s" }
    )];
    if g.collision_meshes > 0 {
        notes.push(format!(
            "  and {} collision mesh{} these spheres do not cover: check it with `mpc fk --link` and the replay view",
            g.collision_meshes,
            if g.collision_meshes == 1 { "" } else { "es" }
        ));
    }
    let mut balls = Vec::new();
    for (k, s) in g.collision.iter().enumerate() {
        let c: Cover = cover(s, tolerance, max);
        let reached = if c.overshoot <= tolerance {
            String::new()
        } else if max < MAX_SPHERES {
            let more = cover(s, tolerance, MAX_SPHERES);
            if more.overshoot <= tolerance {
                format!(" (over the tolerance: --max {} reaches it)", more.balls.len())
            } else {
                format!(" (over the tolerance: --max {MAX_SPHERES} gives {} m)", num(more.overshoot))
            }
        } else {
            " (over the tolerance)".into()
        };
        notes.push(format!(
            "collision {}: {}: {} sphere{}, overshoot {} m{reached}",
            k + 1,
            describe(s),
            c.balls.len(),
            if c.balls.len() == 1 { "" } else { "s" },
            num(c.overshoot)
        ));
        for (b, o) in c.balls.iter().zip(&c.each) {
            balls.push((*b, format!("collision {} {}, overshoot {} m", k + 1, kind_name(&s.kind), num(*o))));
        }
    }
    LinkSpheres { notes, balls }
}

/// A rough start for a link without collision primitives: spheres at its origin, at each
/// joint origin of `joined` (its child joints along the chain, else those the replay page's
/// skeleton joins) and half-way, each a quarter of its
/// segment's length (neighbours touch), at least [`ROUGH_MIN`]; one sphere of [`ROUGH_RADIUS`]
/// at the origin when it joins nothing.
fn rough(g: &LinkGeometry, joined: &[[f64; 3]], shown: &str) -> LinkSpheres {
    let notes = vec![
        format!(
            "link `{}`: {}: a rough start from its joint origins, not a covering",
            g.link,
            what_it_has(g)
        ),
        format!("  check it with `mpc fk --spec {shown} --link {}` and the replay view", g.link),
    ];
    let mut balls: Vec<(Ball, String)> = Vec::new();
    let mut origin = 0.0f64;
    for c in joined {
        let d = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
        if d < crate::cover::STEP {
            continue;
        }
        let radius = snap_up((0.25 * d).max(ROUGH_MIN));
        origin = origin.max(radius);
        let mid = c.map(|v| 0.5 * v);
        balls.push((Ball { center: mid.map(snap), radius }, "rough: half-way to a joint origin".into()));
        balls.push((Ball { center: c.map(snap), radius }, "rough: a child joint's origin".into()));
    }
    let radius = if origin > 0.0 { origin } else { ROUGH_RADIUS };
    balls.insert(0, (Ball { center: [0.0; 3], radius }, "rough: the link origin".into()));
    LinkSpheres { notes, balls }
}

fn kind_name(k: &ShapeKind) -> &'static str {
    match k {
        ShapeKind::Box { .. } => "box",
        ShapeKind::Cylinder { .. } => "cylinder",
        ShapeKind::Capsule { .. } => "capsule",
        ShapeKind::Sphere { .. } => "sphere",
    }
}

/// "box 0.3 x 0.2 x 0.1 at xyz [..] rpy [..]".
fn describe(s: &Shape) -> String {
    let what = match s.kind {
        ShapeKind::Box { size } => format!("box {} x {} x {}", num(size[0]), num(size[1]), num(size[2])),
        ShapeKind::Cylinder { radius, length } => {
            format!("cylinder radius {} length {}", num(radius), num(length))
        }
        ShapeKind::Capsule { radius, length } => {
            format!("capsule radius {} length {}", num(radius), num(length))
        }
        ShapeKind::Sphere { radius } => format!("sphere radius {}", num(radius)),
    };
    let vec = |v: [f64; 3]| format!("[{}, {}, {}]", num(v[0]), num(v[1]), num(v[2]));
    let mut at = String::new();
    if s.xyz != [0.0; 3] {
        at += &format!(" at xyz {}", vec(s.xyz));
    }
    if s.rpy != [0.0; 3] {
        at += &format!(" rpy {}", vec(s.rpy));
    }
    what + &at
}

/// `v` with at most 4 decimals (the [`crate::cover::STEP`] grid), no trailing zeros, `-0` as `0`.
fn num(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.') } else { &s };
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// A link name as YAML: plain when it is a plain identifier-like word, else double-quoted.
fn yaml_name(name: &str) -> String {
    let plain = name.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && name.chars().all(|c| c.is_ascii_alphanumeric() || "_-./".contains(c))
        && !["true", "false", "null", "yes", "no", "on", "off", "y", "n"]
            .contains(&name.to_lowercase().as_str());
    if plain {
        name.to_string()
    } else {
        serde_json::to_string(name).unwrap_or_else(|_| format!("\"{name}\""))
    }
}

/// One entry of `collision_spheres`: `- { link: L, center: [x, y, z], radius: r }`.
fn entry(link: &str, b: &Ball) -> String {
    let c = b.center;
    format!(
        "- {{ link: {}, center: [{}, {}, {}], radius: {} }}",
        yaml_name(link),
        num(c[0]),
        num(c[1]),
        num(c[2]),
        num(b.radius)
    )
}

/// What the loader says of the spec with given spheres as its `collision_spheres`.
enum Probe {
    /// It loads.
    Loads,
    /// Errors at sphere entries only: for each entry, `None` or why its link was refused.
    Refused(Vec<Option<String>>),
    /// Other errors: the report.
    Fails(Report),
}

/// The spec's text with its top-level `collision_spheres` replaced by `entries` (one a line,
/// at the end) and [`PROBE_OBSTACLES`] added when it has no `obstacles`; and the 1-based line
/// of the first entry.
fn with_spheres(source: &str, entries: &[String]) -> (String, usize) {
    let top_key = |line: &str| -> Option<String> {
        let first = line.chars().next()?;
        if first.is_whitespace() || first == '#' || first == '-' || line.starts_with("...") {
            return None;
        }
        let key = line.split(':').next()?.trim();
        Some(key.trim_matches(|c| c == '"' || c == '\'').to_string())
    };
    let mut kept: Vec<&str> = Vec::new();
    let mut skipping = false;
    let mut obstacles = false;
    for line in source.lines() {
        match top_key(line) {
            Some(k) => {
                skipping = k == "collision_spheres";
                obstacles |= k == "obstacles";
            }
            None if line.starts_with("---") => skipping = false,
            None => {}
        }
        if !skipping {
            kept.push(line);
        }
    }
    let mut text: String = kept.iter().map(|l| format!("{l}\n")).collect();
    if !obstacles {
        text += PROBE_OBSTACLES;
        text.push('\n');
    }
    text += "collision_spheres:\n";
    let first = text.lines().count() + 1;
    for e in entries {
        text += &format!("  {e}\n");
    }
    (text, first)
}

/// Loads the spec with `balls` on `links` (one entry each, in order) as its `collision_spheres`.
fn probe(spec: &Path, source: &str, opts: &LoadOptions, links: &[&str], balls: &[Ball]) -> Probe {
    let entries: Vec<String> = links.iter().zip(balls).map(|(l, b)| entry(l, b)).collect();
    let (text, first) = with_spheres(source, &entries);
    let report = match mpc_spec::load_str(spec, &text, opts) {
        Ok(_) => return Probe::Loads,
        Err(r) => r,
    };
    let at_entry =
        |line: Option<usize>| line.and_then(|l| l.checked_sub(first)).filter(|&i| i < entries.len());
    let mut each: Vec<Option<String>> = vec![None; entries.len()];
    let link_kinds = [ErrorKind::LinkOffChain, ErrorKind::UnknownLink, ErrorKind::NameCollision];
    for d in &report.diagnostics {
        match at_entry(d.line) {
            Some(i) if link_kinds.contains(&d.kind) && d.file == spec => {
                let hint = d.hint.as_ref().map_or(String::new(), |h| format!("\n  = hint: {h}"));
                each[i] = Some(format!("{}\n  = expected: {}{hint}", d.message, d.expected));
            }
            _ => return Probe::Fails(report),
        }
    }
    Probe::Refused(each)
}

/// The probe's verdicts by link name, for the unit tests.
#[cfg(test)]
fn verdicts(spec: &Path, source: &str, links: &[&str]) -> std::collections::HashMap<String, bool> {
    let balls = vec![Ball { center: [0.0; 3], radius: PROBE_RADIUS }; links.len()];
    match probe(spec, source, &LoadOptions::default(), links, &balls) {
        Probe::Loads => links.iter().map(|l| (l.to_string(), true)).collect(),
        Probe::Refused(each) => links.iter().zip(each).map(|(l, e)| (l.to_string(), e.is_none())).collect(),
        Probe::Fails(r) => panic!("{r}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spheres_replace_the_specs_own() {
        let source = "robot: r\ncollision_spheres:\n- { link: a, radius: 0.1 }\n  # more\n  - { link: b, radius: 0.1 }\nobstacles: { count: 1 }\n";
        let (text, first) = with_spheres(source, &["- { link: c, radius: 0.2 }".into()]);
        assert_eq!(
            text,
            "robot: r\nobstacles: { count: 1 }\ncollision_spheres:\n  - { link: c, radius: 0.2 }\n"
        );
        assert_eq!(text.lines().nth(first - 1), Some("  - { link: c, radius: 0.2 }"));
        let (text, _) = with_spheres("robot: r\n", &[]);
        assert!(text.contains(PROBE_OBSTACLES), "{text}");
    }

    #[test]
    fn the_loader_says_which_links_take_spheres() {
        // TIAGo's whole-body spec: the arm's links are on the chain; the head's joints are no
        // states of the problem.
        let spec = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../generated/specs/tiago_wb.yaml"));
        let source = std::fs::read_to_string(spec).unwrap();
        let v = verdicts(spec, &source, &["arm_4_link", "head_2_link", "base_footprint"]);
        assert!(v["arm_4_link"]);
        assert!(!v["head_2_link"]);
        assert!(v["base_footprint"]);
    }

    #[test]
    fn numbers_and_names_print_as_yaml() {
        assert_eq!(num(0.05), "0.05");
        assert_eq!(num(-0.00001), "0");
        assert_eq!(num(2.0), "2");
        assert_eq!(yaml_name("arm_4_link"), "arm_4_link");
        assert_eq!(yaml_name("a: b"), "\"a: b\"");
        assert_eq!(yaml_name("true"), "\"true\"");
        assert_eq!(yaml_name("1link"), "\"1link\"");
    }
}
