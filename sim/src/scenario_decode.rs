//! The scenario decoder (`Scenario::{load, from_yaml}`) and its checks against a spec
//! (`Scenario::check`); docs/scenarios.md has every key, its default and its range.
//!
//! The YAML is parsed into a located node tree (`crate::yaml`, with the world file's caps on
//! nodes and nesting); every key is then decoded by hand so that an error points at the
//! offending key or value, says what was expected and, for a misspelled name, suggests one.

use std::collections::HashMap;
use std::path::Path;

use yaml_rust2::Yaml;

use crate::camera::CameraConfig;
use crate::lidar::LidarConfig;
use crate::scenario::{
    At, BaseGoal, Compare, Loc, Reference, Scenario, ScenarioError, Sensor, SensorKind, SpecFacts, Target,
    MAX_DURATION, MAX_SCENARIO_BYTES, MAX_TARGETS,
};
use crate::world::{World, MAX_WORLD_DEPTH, MAX_WORLD_NODES};
use crate::yaml::{self, Caps, Kind, Node, NodeError};

/// A scenario's YAML has a world file's caps; its mappings are located at their first key, and
/// every document is read (a second one is an error).
const CAPS: Caps = Caps {
    nodes: MAX_WORLD_NODES,
    depth: MAX_WORLD_DEPTH,
    block_maps_at_first_key: true,
    all_documents: true,
};

/// The top-level keys.
const KEYS: [&str; 9] =
    ["world", "start", "targets", "base_goal", "reference", "sensor", "duration", "seed", "compare"];
const TARGET_KEYS: [&str; 4] = ["position", "orientation", "tolerance", "hold"];
const BASE_GOAL_KEYS: [&str; 3] = ["x", "y", "theta"];
const REFERENCE_KEYS: [&str; 3] = ["base_speed", "motion_time", "joints"];
const SENSOR_KEYS: [&str; 9] =
    ["type", "link", "offset", "rpy", "rate_hz", "range", "noise", "fov_deg", "resolution"];
const SENSOR_TYPES: [&str; 2] = ["lidar_2d", "depth_camera"];
const COMPARES: [&str; 1] = ["drive_then_reach"];

/// `targets[i].tolerance` (m) unless given, and its largest value.
const DEFAULT_TOLERANCE: f64 = 0.02;
const MAX_TOLERANCE: f64 = 1.0;
/// `targets[i].hold` (s) unless given, and its largest value.
const DEFAULT_HOLD: f64 = 0.5;
const MAX_HOLD: f64 = 60.0;
/// The largest `reference.base_speed` (m/s) and `reference.motion_time` (s).
const MAX_BASE_SPEED: f64 = 10.0;
const MAX_MOTION_TIME: f64 = 3600.0;
/// Today's perception rate (Hz): a scan every 2 control steps of 0.1 s
/// (`SimConfig::perception_every`, `ReachConfig::perception_every`).
const DEFAULT_RATE_HZ: f64 = 5.0;
/// The largest `sensor.rate_hz` (Hz), `sensor.range` (m) and `sensor.noise` (m).
const MAX_RATE_HZ: f64 = 100.0;
const MAX_RANGE: f64 = 100.0;
const MAX_NOISE: f64 = 1.0;
/// The camera's `resolution`: each side at most this, and at most [`MAX_RAYS`] rays.
const MAX_SIDE: u64 = 1024;
const MAX_RAYS: u64 = 65_536;
/// A quaternion's norm may be this far off 1 (it is then normalized).
const QUATERNION_SLACK: f64 = 1e-6;
/// Names listed in an `expected` at most (then "... (N in all)").
const LISTED: usize = 12;

/// An interval of allowed values, with its unit, for checks and `expected` texts.
#[derive(Debug, Clone, Copy)]
struct Range {
    lo: f64,
    lo_open: bool,
    hi: f64,
    hi_open: bool,
    unit: &'static str,
}

impl Range {
    /// Any finite number.
    const fn any(unit: &'static str) -> Self {
        Range { lo: f64::NEG_INFINITY, lo_open: true, hi: f64::INFINITY, hi_open: true, unit }
    }

    /// `(lo, hi]`.
    const fn open_closed(lo: f64, hi: f64, unit: &'static str) -> Self {
        Range { lo, lo_open: true, hi, hi_open: false, unit }
    }

    /// `[lo, hi]`.
    const fn closed(lo: f64, hi: f64, unit: &'static str) -> Self {
        Range { lo, lo_open: false, hi, hi_open: false, unit }
    }

    /// `(lo, hi)`.
    const fn open(lo: f64, hi: f64, unit: &'static str) -> Self {
        Range { lo, lo_open: true, hi, hi_open: true, unit }
    }

    fn contains(&self, v: f64) -> bool {
        let above = if self.lo_open { v > self.lo } else { v >= self.lo };
        let below = if self.hi_open { v < self.hi } else { v <= self.hi };
        above && below
    }

    /// "a number in (0, 1] (m)", "a finite number (rad)".
    fn describe(&self) -> String {
        let unit = if self.unit.is_empty() { String::new() } else { format!(" ({})", self.unit) };
        if self.lo == f64::NEG_INFINITY && self.hi == f64::INFINITY {
            return format!("a finite number{unit}");
        }
        let (l, r) = (if self.lo_open { '(' } else { '[' }, if self.hi_open { ')' } else { ']' });
        format!("a number in {l}{}, {}{r}{unit}", self.lo, self.hi)
    }
}

/// A number for a message: short, exact enough.
fn show(x: f64) -> String {
    if x != 0.0 && (x.abs() >= 1e6 || x.abs() < 1e-4) {
        format!("{x:e}")
    } else {
        format!("{}", (x * 1e6).round() / 1e6)
    }
}

/// Names for an `expected`: the first [`LISTED`], then how many in all.
fn listed<S: AsRef<str>>(names: &[S]) -> String {
    let mut s = names.iter().take(LISTED).map(AsRef::as_ref).collect::<Vec<_>>().join(", ");
    if names.len() > LISTED {
        s.push_str(&format!(", ... ({} in all)", names.len()));
    }
    s
}

fn loc(n: &Node) -> Loc {
    Loc { line: n.line.max(1), col: n.col.max(1) }
}

/// The file's start: where a section that is not written is, and what is not located.
const START: Loc = Loc { line: 1, col: 1 };

fn located(path: &Path, e: NodeError) -> ScenarioError {
    ScenarioError {
        path: path.to_path_buf(),
        at: Loc { line: e.line.max(1), col: e.col.max(1) },
        message: e.message,
        expected: e.expected,
        hint: e.hint,
    }
}

/// The entries of a mapping: each key a name, given once, one of `keys`. `name` is the
/// section in messages (`None` for the top level).
fn section<'a>(
    n: &'a Node,
    name: Option<&str>,
    keys: &[&str],
) -> Result<Vec<(&'a str, &'a Node, &'a Node)>, NodeError> {
    let known = keys.join(", ");
    let Kind::Map(entries) = &n.kind else {
        let message = match name {
            Some(name) => format!("`{name}` must be a mapping, not {}", n.describe()),
            None => format!("a scenario is a mapping of keys, not {}", n.describe()),
        };
        return Err(n.error(message).expected(format!("a mapping of {known}")));
    };
    let inside = name.map(|n| format!(" in `{n}`")).unwrap_or_default();
    let mut out: Vec<(&str, &Node, &Node)> = Vec::new();
    for (k, v) in entries {
        let Some(key) = k.text() else {
            return Err(k
                .error(format!("a key{inside} must be a name, not {}", k.describe()))
                .expected(known));
        };
        if !keys.contains(&key) {
            return Err(k
                .error(format!("unknown key {}{inside}", k.describe()))
                .expected(format!("one of {known}"))
                .hint(yaml::hint(key, keys.iter().copied())));
        }
        if let Some((_, first, _)) = out.iter().find(|e| e.0 == key) {
            return Err(k
                .error(format!("duplicate key `{key}`{inside}"))
                .expected("each key once")
                .hint(Some(format!("the first `{key}` is at line {}", first.line))));
        }
        out.push((key, k, v));
    }
    Ok(out)
}

/// Whether a plain scalar reads as a number that is not finite (`.nan`, `inf`, `1e999`).
fn non_finite(value: &str) -> bool {
    match Yaml::from_str(value) {
        r @ Yaml::Real(_) => r.as_f64().is_some_and(|x| !x.is_finite()),
        Yaml::Integer(_) => false,
        _ => value.parse::<f64>().is_ok_and(|x| !x.is_finite()),
    }
}

/// A hint for a quoted scalar that would be a number.
fn unquote_hint(v: &Node) -> Option<String> {
    match &v.kind {
        Kind::Scalar { value, plain: false } if value.trim().parse::<f64>().is_ok() => {
            Some(format!("write it without quotes: {}", value.trim()))
        }
        _ => None,
    }
}

/// A finite number within `r`.
fn number(v: &Node, name: &str, r: Range) -> Result<f64, NodeError> {
    let x = match &v.kind {
        Kind::Scalar { value, plain: true } => {
            if non_finite(value) {
                return Err(v
                    .error(format!("`{name}` is not finite: {}", v.describe()))
                    .expected(r.describe()));
            }
            match Yaml::from_str(value) {
                Yaml::Integer(i) => Some(i as f64),
                real @ Yaml::Real(_) => real.as_f64(),
                _ => None,
            }
        }
        _ => None,
    };
    let Some(x) = x else {
        return Err(v
            .error(format!("`{name}` must be a number, not {}", v.describe()))
            .expected(r.describe())
            .hint(unquote_hint(v)));
    };
    if !r.contains(x) {
        return Err(v.error(format!("`{name}` is {}, out of range", v.describe())).expected(r.describe()));
    }
    Ok(x)
}

/// A list of exactly `N` numbers within `r`.
fn numbers<const N: usize>(v: &Node, name: &str, r: Range, shape: &str) -> Result<[f64; N], NodeError> {
    let expected = format!("{shape}: {N} numbers, each {}", r.describe());
    let Kind::Seq(items) = &v.kind else {
        return Err(v
            .error(format!("`{name}` must be a list {shape}, not {}", v.describe()))
            .expected(expected));
    };
    if items.len() != N {
        return Err(v.error(format!("`{name}` has {} numbers, not {N}", items.len())).expected(expected));
    }
    let mut out = [0.0; N];
    for (i, (o, item)) in out.iter_mut().zip(items).enumerate() {
        *o = number(item, &format!("{name}[{i}]"), r)?;
    }
    Ok(out)
}

/// An integer in `lo..=hi`.
fn integer(v: &Node, name: &str, lo: u64, hi: u64) -> Result<u64, NodeError> {
    let expected =
        if hi == u64::MAX { format!("an integer >= {lo}") } else { format!("an integer in {lo}..={hi}") };
    let wrong = || {
        v.error(format!("`{name}` must be an integer, not {}", v.describe()))
            .expected(expected.clone())
            .hint(unquote_hint(v))
    };
    let Kind::Scalar { value, plain: true } = &v.kind else { return Err(wrong()) };
    let out_of_range =
        || v.error(format!("`{name}` is {}, out of range", v.describe())).expected(expected.clone());
    let text = value.trim();
    let digits = text.strip_prefix(['+', '-']).unwrap_or(text);
    let n = if !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit()) {
        match digits.parse::<u64>() {
            Ok(0) => 0,
            Ok(_) if text.starts_with('-') => return Err(out_of_range()),
            Ok(n) => n,
            Err(_) => return Err(out_of_range()),
        }
    } else if let Yaml::Integer(i) = Yaml::from_str(text) {
        u64::try_from(i).map_err(|_| out_of_range())?
    } else if non_finite(text) {
        return Err(v.error(format!("`{name}` is not finite: {}", v.describe())).expected(expected.clone()));
    } else {
        return Err(wrong());
    };
    if n < lo || n > hi {
        return Err(out_of_range());
    }
    Ok(n)
}

/// A name out of `options`.
fn choice<'a>(v: &Node, name: &str, options: &[&'a str]) -> Result<&'a str, NodeError> {
    let text = v.text().filter(|_| !v.is_null());
    if let Some(&o) = text.and_then(|t| options.iter().find(|&&o| o == t)) {
        return Ok(o);
    }
    Err(v
        .error(format!("`{name}` is {}, not one of {}", v.describe(), options.join(", ")))
        .expected(options.join(" or "))
        .hint(text.and_then(|t| yaml::hint(t, options.iter().copied()))))
}

/// A map from names to numbers (`start`, `reference.joints`); null is empty.
fn named_values(v: &Node, name: &str, what: &str) -> Result<Vec<At<(String, f64)>>, NodeError> {
    if v.is_null() {
        return Ok(Vec::new());
    }
    let Kind::Map(entries) = &v.kind else {
        return Err(v
            .error(format!("`{name}` must be a mapping of {what} to values, not {}", v.describe()))
            .expected(format!("a mapping {{ name: value }} of {what}")));
    };
    let mut out: Vec<At<(String, f64)>> = Vec::with_capacity(entries.len());
    // The line of each name seen: a mapping of 50,000 names must not be quadratic.
    let mut seen: HashMap<&str, usize> = HashMap::with_capacity(entries.len());
    for (k, val) in entries {
        let Some(key) = k.text().filter(|t| !t.is_empty() && !k.is_null()) else {
            return Err(k
                .error(format!("a key of `{name}` must be a name, not {}", k.describe()))
                .expected(what));
        };
        if let Some(first) = seen.insert(key, k.line) {
            return Err(k
                .error(format!("duplicate key {} in `{name}`", k.describe()))
                .expected("each name once")
                .hint(Some(format!("the first is at line {first}"))));
        }
        let x = number(val, &format!("{name}.{key}"), Range::any("m or rad"))?;
        out.push(At { value: (key.to_string(), x), at: loc(k) });
    }
    Ok(out)
}

fn targets(v: &Node) -> Result<Vec<Target>, NodeError> {
    if v.is_null() {
        return Ok(Vec::new());
    }
    let shape = "a list of { position: [x, y, z], orientation: [w, x, y, z], tolerance, hold }";
    let Kind::Seq(items) = &v.kind else {
        return Err(v.error(format!("`targets` must be a list, not {}", v.describe())).expected(shape));
    };
    if items.len() > MAX_TARGETS {
        return Err(v
            .error(format!("`targets` has {} targets, more than {MAX_TARGETS}", items.len()))
            .expected(format!("at most {MAX_TARGETS} targets")));
    }
    let mut out = Vec::with_capacity(items.len());
    for (i, t) in items.iter().enumerate() {
        let name = format!("targets[{i}]");
        let entries = section(t, Some(&name), &TARGET_KEYS)?;
        let mut target = Target {
            position: [0.0; 3],
            orientation: None,
            tolerance: DEFAULT_TOLERANCE,
            hold: DEFAULT_HOLD,
            at: loc(t),
        };
        let mut position = false;
        for (key, _, val) in entries {
            let what = format!("{name}.{key}");
            match key {
                "position" => {
                    target.position = numbers(val, &what, Range::any("m"), "[x, y, z]")?;
                    position = true;
                }
                "orientation" => target.orientation = Some(quaternion(val, &what)?),
                "tolerance" => {
                    target.tolerance = number(val, &what, Range::open_closed(0.0, MAX_TOLERANCE, "m"))?
                }
                _ => target.hold = number(val, &what, Range::closed(0.0, MAX_HOLD, "s"))?,
            }
        }
        if !position {
            return Err(t
                .error(format!("`{name}` has no `position`"))
                .expected("position: [x, y, z] (m, in the map frame)")
                .hint(Some(
                    "every target needs a `position`; `orientation`, `tolerance` and `hold` are optional"
                        .into(),
                )));
        }
        out.push(target);
    }
    Ok(out)
}

/// A unit quaternion `[w, x, y, z]`, normalized.
fn quaternion(v: &Node, name: &str) -> Result<[f64; 4], NodeError> {
    let q: [f64; 4] = numbers(v, name, Range::any(""), "[w, x, y, z]")?;
    let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    if (norm - 1.0).abs() > QUATERNION_SLACK || !norm.is_finite() {
        let hint = if norm > 0.0 && norm.is_finite() {
            let n: Vec<String> = q.iter().map(|x| show(x / norm)).collect();
            format!("normalized, it is [{}]", n.join(", "))
        } else {
            "[1, 0, 0, 0] is the identity; [0, 1, 0, 0] turns the grasp frame upside down about x".into()
        };
        return Err(v
            .error(format!("`{name}` has norm {}, not 1", show(norm)))
            .expected(format!("a unit quaternion [w, x, y, z] (norm within {QUATERNION_SLACK:e} of 1)"))
            .hint(Some(hint)));
    }
    Ok(q.map(|x| x / norm))
}

fn base_goal(v: &Node) -> Result<BaseGoal, NodeError> {
    let entries = section(v, Some("base_goal"), &BASE_GOAL_KEYS)?;
    let (mut x, mut y, mut theta) = (None, None, 0.0);
    for (key, _, val) in entries {
        let what = format!("base_goal.{key}");
        match key {
            "x" => x = Some(number(val, &what, Range::any("m"))?),
            "y" => y = Some(number(val, &what, Range::any("m"))?),
            _ => theta = number(val, &what, Range::any("rad"))?,
        }
    }
    let missing = |k: &str| {
        v.error(format!("`base_goal` has no `{k}`"))
            .expected("base_goal: { x, y, theta } (m, m, rad; theta defaults to 0)")
    };
    let x = x.ok_or_else(|| missing("x"))?;
    let y = y.ok_or_else(|| missing("y"))?;
    Ok(BaseGoal { x, y, theta, at: loc(v) })
}

fn reference(v: &Node) -> Result<Reference, NodeError> {
    let entries = section(v, Some("reference"), &REFERENCE_KEYS)?;
    let mut r = Reference { base_speed: None, motion_time: None, joints: Vec::new(), at: loc(v) };
    for (key, k, val) in entries {
        let what = format!("reference.{key}");
        match key {
            "base_speed" => {
                r.base_speed = Some(number(val, &what, Range::open_closed(0.0, MAX_BASE_SPEED, "m/s"))?)
            }
            "motion_time" => {
                r.motion_time = Some(number(val, &what, Range::open_closed(0.0, MAX_MOTION_TIME, "s"))?)
            }
            _ => r.joints = named_values(val, &what, "joint state names")?,
        }
        if key != "joints" && r.base_speed.is_some() && r.motion_time.is_some() {
            return Err(k
                .error("`reference` has both `base_speed` and `motion_time`")
                .expected("one of base_speed (m/s) or motion_time (s)")
                .hint(Some(
                    "keep one: `base_speed` moves the base reference at that speed along the straight line, \
                     `motion_time` moves it and the joints with a minimum-jerk profile over that time"
                        .into(),
                )));
        }
    }
    Ok(r)
}

/// Degrees of an angle in radians, rounded to 1e-9 (58° is 58, not 58.00000000000001).
fn degrees(rad: f64) -> f64 {
    (rad.to_degrees() * 1e9).round() / 1e9
}

/// The beams of a LIDAR of `fov_deg` at today's increment.
fn lidar_beams(fov_deg: f64) -> usize {
    let inc = LidarConfig::default().increment;
    (fov_deg.to_radians() / inc).floor() as usize + 1
}

/// Today's sensor of a kind, written at `at`.
fn default_sensor(kind: SensorKind, at: Loc) -> Sensor {
    match kind {
        SensorKind::Lidar2d => {
            let l = LidarConfig::default();
            let fov = degrees(l.fov);
            Sensor {
                kind,
                link: None,
                offset: [0.0, 0.0, l.height],
                rpy: [0.0; 3],
                rate_hz: DEFAULT_RATE_HZ,
                range: l.range_max,
                noise: l.noise_std,
                fov_deg: [fov, 0.0],
                resolution: [lidar_beams(fov), 1],
                at,
            }
        }
        SensorKind::DepthCamera => {
            let c = CameraConfig::default();
            Sensor {
                kind,
                link: None,
                offset: c.mount,
                rpy: [0.0, c.pitch, 0.0],
                rate_hz: DEFAULT_RATE_HZ,
                range: c.range_max,
                noise: c.noise_std,
                fov_deg: [degrees(c.hfov), degrees(c.vfov)],
                resolution: [c.cols, c.rows],
                at,
            }
        }
    }
}

fn sensor(v: &Node) -> Result<Sensor, NodeError> {
    let entries = section(v, Some("sensor"), &SENSOR_KEYS)?;
    let Some(&(_, _, t)) = entries.iter().find(|e| e.0 == "type") else {
        return Err(v
            .error("`sensor` has no `type`")
            .expected("type: lidar_2d or depth_camera")
            .hint(Some("every other sensor key has a default; `type` has none".into())));
    };
    let kind = match choice(t, "sensor.type", &SENSOR_TYPES)? {
        "lidar_2d" => SensorKind::Lidar2d,
        _ => SensorKind::DepthCamera,
    };
    let lidar = kind == SensorKind::Lidar2d;
    let mut s = default_sensor(kind, loc(v));
    for (key, k, val) in entries {
        let what = format!("sensor.{key}");
        match key {
            "link" => s.link = Some(At { value: link(val)?, at: loc(val) }),
            "offset" => s.offset = numbers(val, &what, Range::any("m"), "[x, y, z]")?,
            "rpy" => s.rpy = numbers(val, &what, Range::any("rad"), "[roll, pitch, yaw]")?,
            "rate_hz" => s.rate_hz = number(val, &what, Range::open_closed(0.0, MAX_RATE_HZ, "Hz"))?,
            "range" => s.range = number(val, &what, Range::open_closed(0.0, MAX_RANGE, "m"))?,
            "noise" => s.noise = number(val, &what, Range::closed(0.0, MAX_NOISE, "m"))?,
            "fov_deg" if lidar => s.fov_deg = [lidar_fov(val)?, 0.0],
            "fov_deg" => s.fov_deg = numbers(val, &what, Range::open(0.0, 180.0, "degrees"), "[h, v]")?,
            "resolution" if lidar => {
                return Err(k
                    .error("`sensor.resolution` is a depth_camera key, not a lidar_2d one")
                    .expected(format!("for a lidar_2d: {}", listed(&SENSOR_KEYS[..8])))
                    .hint(Some(format!(
                        "a lidar_2d's beams are {}° apart: `fov_deg` sets how many",
                        degrees(LidarConfig::default().increment)
                    ))))
            }
            "resolution" => s.resolution = resolution(val)?,
            _ => {}
        }
    }
    if lidar {
        s.resolution = [lidar_beams(s.fov_deg[0]), 1];
    }
    Ok(s)
}

/// `sensor.link`: a name.
fn link(v: &Node) -> Result<String, NodeError> {
    match &v.kind {
        Kind::Scalar { value, .. } if !v.is_null() && !value.is_empty() => Ok(value.clone()),
        _ => Err(v
            .error(format!("`sensor.link` must be a link name, not {}", v.describe()))
            .expected("a link of the spec's URDF")
            .hint(Some("leave out `link` to mount the sensor on the base frame".into()))),
    }
}

/// A LIDAR's `fov_deg`: `[h]` or `[h, 0]`, h in (0, 360].
fn lidar_fov(v: &Node) -> Result<f64, NodeError> {
    let r = Range::open_closed(0.0, 360.0, "degrees");
    let expected = format!("[h] or [h, 0], h {}", r.describe());
    let Kind::Seq(items) = &v.kind else {
        return Err(v
            .error(format!("`sensor.fov_deg` must be a list, not {}", v.describe()))
            .expected(expected));
    };
    if !(1..=2).contains(&items.len()) {
        return Err(v
            .error(format!("`sensor.fov_deg` has {} numbers, not 1 or 2", items.len()))
            .expected(expected));
    }
    let h = number(&items[0], "sensor.fov_deg[0]", r)?;
    if let Some(vert) = items.get(1) {
        let x = number(vert, "sensor.fov_deg[1]", Range::any("degrees"))?;
        if x != 0.0 {
            return Err(vert
                .error("a lidar_2d scans a plane: `sensor.fov_deg[1]` must be 0")
                .expected(expected)
                .hint(Some("a vertical field of view needs `type: depth_camera`".into())));
        }
    }
    Ok(h)
}

/// A camera's `resolution: [w, h]`.
fn resolution(v: &Node) -> Result<[usize; 2], NodeError> {
    let expected = format!("[w, h], each in 1..={MAX_SIDE}, w h <= {MAX_RAYS}");
    let Kind::Seq(items) = &v.kind else {
        return Err(v
            .error(format!("`sensor.resolution` must be a list [w, h], not {}", v.describe()))
            .expected(expected));
    };
    if items.len() != 2 {
        return Err(v
            .error(format!("`sensor.resolution` has {} numbers, not 2", items.len()))
            .expected(expected));
    }
    let w = integer(&items[0], "sensor.resolution[0]", 1, MAX_SIDE)?;
    let h = integer(&items[1], "sensor.resolution[1]", 1, MAX_SIDE)?;
    if w * h > MAX_RAYS {
        return Err(v
            .error(format!("`sensor.resolution` is {w} x {h} = {} rays, more than {MAX_RAYS}", w * h))
            .expected(expected));
    }
    Ok([w as usize, h as usize])
}

fn decode_node(text: &str, path: &Path) -> Result<Scenario, NodeError> {
    let docs = yaml::parse(text, CAPS)?;
    if let Some(second) = docs.get(1) {
        return Err(second
            .error("a second YAML document (a scenario file has one)")
            .expected("one YAML document")
            .hint(Some(
                "remove the `---` and what follows, or put it in a scenario file of its own".into(),
            )));
    }
    let top = docs.first().filter(|d| !d.is_null());
    let entries = match top {
        Some(d) => section(d, None, &KEYS)?,
        None => Vec::new(),
    };
    let mut s = Scenario {
        path: path.to_path_buf(),
        world: World::default(),
        start: Vec::new(),
        targets: Vec::new(),
        base_goal: None,
        reference: Reference { base_speed: None, motion_time: None, joints: Vec::new(), at: START },
        sensor: default_sensor(SensorKind::Lidar2d, START),
        duration: 0.0,
        seed: 0,
        compare: None,
    };
    let (mut duration, mut compare_at) = (None, None);
    for (key, _, v) in entries {
        match key {
            "world" => s.world = World::from_node(v, "world")?,
            "start" => s.start = named_values(v, "start", "state names")?,
            "targets" => s.targets = targets(v)?,
            "base_goal" => s.base_goal = Some(base_goal(v)?),
            "reference" => s.reference = reference(v)?,
            "sensor" => s.sensor = sensor(v)?,
            "duration" => duration = Some(number(v, "duration", Range::open_closed(0.0, MAX_DURATION, "s"))?),
            "seed" => s.seed = integer(v, "seed", 0, u64::MAX)?,
            _ => {
                choice(v, "compare", &COMPARES)?;
                s.compare = Some(Compare::DriveThenReach);
                compare_at = Some(v);
            }
        }
    }
    let Some(duration) = duration else {
        let at = top.map_or(START, loc);
        return Err(NodeError::new(at.line, at.col, "missing `duration`")
            .expected(format!(
                "duration: the run's length (s), {}",
                Range::open_closed(0.0, MAX_DURATION, "s").describe()
            ))
            .hint(Some("add a line `duration: 15`".into())));
    };
    s.duration = duration;
    if let (Some(c), true) = (compare_at, s.targets.is_empty()) {
        return Err(c
            .error("`compare: drive_then_reach` needs `targets`")
            .expected("targets for the two runs to reach")
            .hint(Some(
                "drive-then-reach compares reaching the targets: add `targets` or remove `compare`".into(),
            )));
    }
    Ok(s)
}

pub(crate) fn decode(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
    decode_node(text, path).map_err(|e| located(path, e))
}

pub(crate) fn load(path: &Path) -> Result<Scenario, ScenarioError> {
    let fail = |at: Loc, message: String, expected: String| ScenarioError {
        path: path.to_path_buf(),
        at,
        message,
        expected: Some(expected),
        hint: None,
    };
    let bytes = crate::files::read_capped(path, MAX_SCENARIO_BYTES).map_err(|e| {
        fail(
            START,
            format!("cannot read the scenario: {e}"),
            format!("a regular file of at most {MAX_SCENARIO_BYTES} bytes"),
        )
    })?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let (line, col, at) = yaml::utf8_error_at(&e);
        fail(Loc { line, col }, format!("not UTF-8 (byte {at})"), "UTF-8 text".into())
    })?;
    decode(&text, path)
}

/// Whether the scenario has a `sensor` section: an absent one is at the file's start, where a
/// written section (a value after its key) never is.
fn sensor_written(s: &Scenario) -> bool {
    s.sensor.at != START
}

pub(crate) fn check(s: &Scenario, spec: &SpecFacts) -> Result<(), ScenarioError> {
    let fail = |at: Loc, message: String, expected: String, hint: Option<String>| ScenarioError {
        path: s.path.clone(),
        at,
        message,
        expected: Some(expected),
        hint,
    };
    let robot = &spec.robot;
    let states: Vec<&str> = spec.state_names.iter().map(String::as_str).collect();
    for a in &s.start {
        let name = a.value.0.as_str();
        if !states.contains(&name) {
            return Err(fail(
                a.at,
                format!("`{name}` is not a state of the spec `{robot}`"),
                format!("a state name: {}", listed(&states)),
                yaml::hint(name, states.iter().copied()),
            ));
        }
    }
    let base: &[&str] = if spec.moving_base { &["x", "y", "theta"] } else { &[] };
    let joints: Vec<&str> = states.iter().copied().filter(|n| !base.contains(n)).collect();
    for a in &s.reference.joints {
        let name = a.value.0.as_str();
        if base.contains(&name) {
            return Err(fail(
                a.at,
                format!("`{name}` is a base state, not a joint: `reference.joints` moves joints"),
                format!("a joint state name: {}", listed(&joints)),
                Some("the base's goal is `base_goal`".into()),
            ));
        }
        if !joints.contains(&name) {
            return Err(fail(
                a.at,
                format!("`{name}` is not a joint state of the spec `{robot}`"),
                format!("a joint state name: {}", listed(&joints)),
                yaml::hint(name, joints.iter().copied()),
            ));
        }
    }
    if let (Some(t), false) = (s.targets.first(), spec.end_effector) {
        return Err(fail(
            t.at,
            format!("the spec `{robot}` has no end_effector: `targets` need an end-effector task"),
            "no `targets` for a spec without `end_effector`".into(),
            Some(format!(
                "add an `end_effector` section to {} (docs/spec.md), or drive the base with `base_goal` instead",
                spec.spec.display()
            )),
        ));
    }
    if let (Some(g), false) = (&s.base_goal, spec.moving_base) {
        return Err(fail(
            g.at,
            format!("the spec `{robot}` has a fixed base: `base_goal` needs a moving base"),
            "no `base_goal` for a fixed base".into(),
            Some("remove `base_goal`: the targets alone move the arm".into()),
        ));
    }
    if spec.moving_base && s.base_goal.is_none() && s.targets.is_empty() {
        return Err(fail(
            START,
            format!("the spec `{robot}` has a moving base and the scenario gives it nowhere to go"),
            "a `base_goal` or `targets`".into(),
            Some("add `base_goal: { x: 2.0, y: 0.0 }` (m, in the map frame)".into()),
        ));
    }
    if spec.obstacle_dim == 0 && sensor_written(s) {
        return Err(fail(
            s.sensor.at,
            format!("the spec `{robot}` has no obstacles: a sensor has nothing to feed"),
            "no `sensor` for a spec without `obstacles`".into(),
            Some(
                "leave out `sensor` (the run then has no perception), or add `obstacles` to the spec".into(),
            ),
        ));
    }
    if let Some(link) = &s.sensor.link {
        let name = link.value.as_str();
        if spec.links.is_empty() {
            return Err(fail(
                link.at,
                format!("the spec `{robot}` names no URDF: `sensor.link` `{name}` is not a link of it"),
                "no `link` for a spec without `urdf`".into(),
                Some("leave out `link`: the sensor then sits on the base frame".into()),
            ));
        }
        if !spec.links.iter().any(|l| l == name) {
            return Err(fail(
                link.at,
                format!("`{name}` is not a link of the URDF of the spec `{robot}`"),
                format!("a link of the URDF: {}", listed(&spec.links)),
                yaml::hint(name, spec.links.iter().map(String::as_str)),
            ));
        }
    }
    if s.sensor.kind == SensorKind::DepthCamera && spec.obstacle_dim != 3 {
        return Err(fail(
            s.sensor.at,
            format!(
                "a depth_camera needs 3-D obstacle points; the spec `{robot}` has obstacles.dimension {}",
                spec.obstacle_dim
            ),
            "`type: lidar_2d` for a spec with 2-D obstacles".into(),
            Some("use `type: lidar_2d`, or set `obstacles: { dimension: 3 }` in the spec".into()),
        ));
    }
    if s.compare.is_some() {
        let Some(t) = s.targets.first() else {
            return Err(fail(
                START,
                "`compare: drive_then_reach` needs `targets`".into(),
                "targets for the two runs to reach".into(),
                Some("add `targets` or remove `compare`".into()),
            ));
        };
        if !spec.moving_base {
            return Err(fail(
                t.at,
                format!(
                    "`compare: drive_then_reach` needs a moving base; the spec `{robot}` has a fixed base"
                ),
                "`compare` only for a moving base".into(),
                Some("remove `compare`: with a fixed base there is nothing to drive first".into()),
            ));
        }
    }
    Ok(())
}
