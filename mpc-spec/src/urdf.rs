//! URDF reading (with `urdf-rs`) and kinematic chain extraction.

use std::collections::{HashMap, HashSet};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crate::diagnostics::{Diagnostic, ErrorKind};
use crate::xml_scan::{self, Scan};

pub(crate) use urdf_rs::{Joint, JointType, Robot};

/// The largest URDF read, in bytes (16 MiB; the reference URDFs are below 100 KB).
pub(crate) const MAX_BYTES: u64 = 16 << 20;

/// A parsed URDF with its text (kept to locate elements for diagnostics).
#[derive(Debug)]
pub(crate) struct Urdf {
    /// The path as resolved from the spec (never made absolute).
    pub path: PathBuf,
    /// The file's text.
    pub text: String,
    /// The parsed robot.
    pub robot: Robot,
    /// The elements of the text, to locate them.
    scan: Scan,
    /// Joints and links by name, built on first use.
    index: OnceLock<Index>,
    /// Elements by tag and name, built on first use (by the first diagnostic that locates one).
    named: OnceLock<Named>,
}

/// Joints and links by name: every lookup of [`Urdf::chain`] and [`Urdf::joint`] in constant
/// time, so that a URDF of 100,000 links loads in time linear in its size.
#[derive(Debug)]
struct Index {
    /// The first joint of each name (an index into `robot.joints`).
    joints: HashMap<String, usize>,
    /// The first joint of which each link is the child.
    parent_joint: HashMap<String, usize>,
    /// Every link name ([`Urdf::link_names`]).
    links: HashSet<String>,
}

/// Elements with a `name` attribute, by tag and name (raw and with entities expanded), each the
/// first in document order: see [`Urdf::place`].
#[derive(Debug, Default)]
struct Named {
    /// Direct children of `<robot>`.
    top: HashMap<String, HashMap<String, usize>>,
    /// Every element.
    any: HashMap<String, HashMap<String, usize>>,
}

/// Why a URDF could not be loaded.
#[derive(Debug)]
pub(crate) enum ReadError {
    /// The file could not be read: missing, not a regular file, over [`MAX_BYTES`].
    Io(std::io::Error),
    /// The text is not a valid URDF: located diagnostics (file set to the URDF's path).
    Invalid(Vec<Diagnostic>),
}

impl ReadError {
    /// One line per problem, for callers that report a string.
    pub fn describe(&self, path: &Path) -> String {
        match self {
            ReadError::Io(e) => format!("cannot read `{}`: {e}", path.display()),
            ReadError::Invalid(diags) => diags
                .iter()
                .map(|d| match (d.line, d.column) {
                    (Some(l), Some(c)) => format!("{}:{l}:{c}: {}", path.display(), d.message),
                    _ => format!("{}: {}", path.display(), d.message),
                })
                .collect::<Vec<_>>()
                .join("\n"),
        }
    }
}

/// Reads and parses a URDF file: a regular file of at most [`MAX_BYTES`], in UTF-8.
pub(crate) fn read(path: &Path) -> Result<Urdf, ReadError> {
    use std::io::Read;
    let io = |kind, msg: String| ReadError::Io(std::io::Error::new(kind, msg));
    // Checked before opening too: opening a FIFO blocks until a writer comes.
    let regular = |meta: std::fs::Metadata| meta.is_file();
    if !std::fs::metadata(path).map(regular).map_err(ReadError::Io)? {
        return Err(io(
            std::io::ErrorKind::InvalidInput,
            "not a regular file (a directory, FIFO or device is never read as a URDF)".into(),
        ));
    }
    let file = std::fs::File::open(path).map_err(ReadError::Io)?;
    if !file.metadata().map(regular).map_err(ReadError::Io)? {
        return Err(io(
            std::io::ErrorKind::InvalidInput,
            "not a regular file (a directory, FIFO or device is never read as a URDF)".into(),
        ));
    }
    let mut bytes = Vec::new();
    file.take(MAX_BYTES + 1).read_to_end(&mut bytes).map_err(ReadError::Io)?;
    if bytes.len() as u64 > MAX_BYTES {
        return Err(io(
            std::io::ErrorKind::InvalidData,
            format!("larger than the URDF size limit of {} MiB", MAX_BYTES >> 20),
        ));
    }
    let text = match String::from_utf8(bytes) {
        Ok(t) => t,
        Err(e) => {
            let at = e.utf8_error().valid_up_to();
            let valid = String::from_utf8_lossy(&e.as_bytes()[..at]).into_owned();
            let starts = xml_scan::line_starts(&valid);
            let (line, column) = xml_scan::line_col(&valid, &starts, at);
            let source = valid[starts[line - 1]..].to_string();
            let d = Diagnostic::new(
                ErrorKind::UrdfUnreadable,
                path,
                format!("`{}` is not UTF-8 (invalid byte at offset {at})", path.display()),
                "a URDF in UTF-8",
            )
            .at(line, column, 1, Some(&source));
            return Err(ReadError::Invalid(vec![d]));
        }
    };
    parse(path, text)
}

/// Parses URDF text named `path`: a non-recursive scan first (nesting, well-formedness,
/// numbers, required attributes), then urdf-rs, then the tree checks.
pub(crate) fn parse(path: &Path, text: String) -> Result<Urdf, ReadError> {
    let mut problems = Problems { path, text: &text, lines: xml_scan::Lines::new(&text), diags: Vec::new() };
    let scan = match xml_scan::scan(&text) {
        Ok(s) => s,
        Err(e) => {
            problems.push(ErrorKind::UrdfParse, e.message, WELL_FORMED, e.span);
            return Err(ReadError::Invalid(problems.diags));
        }
    };
    check_values(&scan, &mut problems);
    if !problems.diags.is_empty() {
        return Err(ReadError::Invalid(problems.diags));
    }
    // urdf-rs's XML layer is not ours to trust with arbitrary input: never let it take us down.
    // (The scan above has bounded the nesting, so its recursion cannot overflow the stack.)
    let parsed = std::panic::catch_unwind(|| urdf_rs::read_from_string(&text));
    let robot = match parsed {
        Ok(Ok(robot)) => robot,
        Ok(Err(e)) => {
            let (message, span) = locate_urdf_rs_error(&e.to_string(), &text, &problems.lines, &scan);
            problems.push(ErrorKind::UrdfParse, message, WELL_FORMED, span);
            return Err(ReadError::Invalid(problems.diags));
        }
        Err(_) => {
            let span = scan.elements[0].start..scan.elements[0].name.end;
            problems.push(
                ErrorKind::UrdfParse,
                "the URDF parser failed on this file".into(),
                WELL_FORMED,
                span,
            );
            return Err(ReadError::Invalid(problems.diags));
        }
    };
    check_tree(&scan, &mut problems);
    if !problems.diags.is_empty() {
        return Err(ReadError::Invalid(problems.diags));
    }
    Ok(Urdf { path: path.to_path_buf(), text, robot, scan, index: OnceLock::new(), named: OnceLock::new() })
}

const WELL_FORMED: &str = "a well-formed URDF `<robot>` document";

/// Diagnostics being collected for one URDF text.
struct Problems<'a> {
    path: &'a Path,
    text: &'a str,
    lines: xml_scan::Lines,
    diags: Vec<Diagnostic>,
}

impl Problems<'_> {
    fn push(&mut self, kind: ErrorKind, message: String, expected: &str, span: Range<usize>) {
        self.push_hint(kind, message, expected, span, None);
    }

    fn push_hint(
        &mut self,
        kind: ErrorKind,
        message: String,
        expected: &str,
        span: Range<usize>,
        hint: Option<String>,
    ) {
        let (line, column) = self.lines.line_col(self.text, span.start);
        let end = span.end.clamp(span.start, self.text.len());
        let width =
            self.text.get(span.start..end).map_or(1, |s| s.chars().take_while(|c| *c != '\n').count());
        let source = self.lines.line(self.text, line).unwrap_or("");
        // The column's byte in the line, so that quoting a long line costs O(1), not O(line).
        let line_start = self.lines.start(line).unwrap_or(0);
        let byte = xml_scan::floor_char_boundary(self.text, span.start.min(self.text.len()))
            .saturating_sub(line_start);
        let message = format!("`{}` is not a valid URDF: {message}", self.path.display());
        let d = Diagnostic::new(kind, self.path, message, expected).at_byte(
            line,
            column,
            width,
            Some(source),
            byte,
        );
        self.diags.push(d.maybe_hint(hint));
    }
}

/// Numeric attributes read by urdf-rs: element path (innermost first, without `robot`),
/// attribute, how many numbers (1, or a vector of 3 or 4).
const NUMBERS: &[(&[&str], &str, usize)] = &[
    (&["origin", "joint"], "xyz", 3),
    (&["origin", "joint"], "rpy", 3),
    (&["axis", "joint"], "xyz", 3),
    (&["limit", "joint"], "lower", 1),
    (&["limit", "joint"], "upper", 1),
    (&["limit", "joint"], "effort", 1),
    (&["limit", "joint"], "velocity", 1),
    (&["limit", "joint"], "acceleration", 1),
    (&["limit", "joint"], "deceleration", 1),
    (&["limit", "joint"], "jerk", 1),
    (&["mimic", "joint"], "multiplier", 1),
    (&["mimic", "joint"], "offset", 1),
    (&["dynamics", "joint"], "damping", 1),
    (&["dynamics", "joint"], "friction", 1),
    (&["safety_controller", "joint"], "soft_lower_limit", 1),
    (&["safety_controller", "joint"], "soft_upper_limit", 1),
    (&["safety_controller", "joint"], "k_position", 1),
    (&["safety_controller", "joint"], "k_velocity", 1),
    (&["calibration", "joint"], "rising", 1),
    (&["calibration", "joint"], "falling", 1),
    (&["origin", "inertial", "link"], "xyz", 3),
    (&["origin", "inertial", "link"], "rpy", 3),
    (&["mass", "inertial", "link"], "value", 1),
    (&["inertia", "inertial", "link"], "ixx", 1),
    (&["inertia", "inertial", "link"], "ixy", 1),
    (&["inertia", "inertial", "link"], "ixz", 1),
    (&["inertia", "inertial", "link"], "iyy", 1),
    (&["inertia", "inertial", "link"], "iyz", 1),
    (&["inertia", "inertial", "link"], "izz", 1),
];

/// Required attributes: element path (innermost first, without `robot`) and attribute.
const REQUIRED: &[(&[&str], &str)] = &[
    (&["link"], "name"),
    (&["joint"], "name"),
    (&["joint"], "type"),
    (&["parent", "joint"], "link"),
    (&["child", "joint"], "link"),
    (&["limit", "joint"], "velocity"),
    (&["mimic", "joint"], "joint"),
    (&["mass", "inertial", "link"], "value"),
];

const JOINT_TYPES: &[&str] =
    &["revolute", "continuous", "prismatic", "fixed", "floating", "planar", "spherical"];

/// Checks what urdf-rs would reject without a location, or accept in silence: the root is
/// `<robot>`, required attributes are there, numbers parse (all of a vector's, where urdf-rs
/// drops the ones that do not) and are finite, joints have a known type and one
/// `<parent>` and `<child>`.
fn check_values(scan: &Scan, p: &mut Problems) {
    let text = p.text;
    let root = &scan.elements[0];
    if scan.str(text, &root.name) != "robot" {
        let message = format!("the root element is `<{}>`, not `<robot>`", scan.str(text, &root.name));
        p.push(ErrorKind::UrdfParse, message, WELL_FORMED, root.start..root.name.end);
        return;
    }
    for (i, e) in scan.elements.iter().enumerate().skip(1) {
        let path = scan.path(text, i);
        // Only the elements urdf-rs reads: `robot/link/...` and `robot/joint/...`.
        let Some((&"robot", inner)) = path.split_last() else { continue };
        if !matches!(inner.last(), Some(&"link") | Some(&"joint")) {
            continue;
        }
        let tag = e.start..e.name.end;
        for (at, attr) in REQUIRED {
            if *at == inner && scan.attr(text, i, attr).is_none() {
                p.push(
                    ErrorKind::UrdfParse,
                    format!("`<{}>` has no `{attr}` attribute", inner[0]),
                    &format!("a `{attr}=\"...\"` attribute on `<{}>`", inner[0]),
                    tag.clone(),
                );
            }
        }
        if inner == ["joint"] {
            if let Some((ty, span)) = scan.attr(text, i, "type") {
                if !JOINT_TYPES.contains(&ty) {
                    p.push(
                        ErrorKind::UrdfParse,
                        format!("unknown joint type `{ty}`"),
                        &format!("one of: {}", JOINT_TYPES.join(", ")),
                        span,
                    );
                }
            }
            for child in ["parent", "child"] {
                let n = scan.children(text, i, child).count();
                if n != 1 {
                    let name = scan.attr(text, i, "name").map_or("?", |a| a.0);
                    p.push(
                        ErrorKind::UrdfParse,
                        format!("joint `{name}` has {n} `<{child}>` elements"),
                        &format!("exactly one `<{child} link=\"...\"/>` in each `<joint>`"),
                        tag.clone(),
                    );
                }
            }
        }
        for (at, attr, count) in NUMBERS {
            if *at != inner {
                continue;
            }
            let Some((value, span)) = scan.attr(text, i, attr) else { continue };
            let parts: Vec<&str> = value.split_whitespace().collect();
            let expected =
                if *count == 1 { "a finite number".to_string() } else { format!("{count} finite numbers") };
            if parts.len() != *count {
                let message = format!(
                    "`{attr}=\"{value}\"` of `<{}>` holds {} numbers, not {count}",
                    inner[0],
                    parts.len()
                );
                p.push(ErrorKind::UrdfParse, message, &expected, span);
                continue;
            }
            for part in parts {
                match part.parse::<f64>() {
                    Ok(v) if v.is_finite() => {}
                    Ok(_) => {
                        let message = format!("`{attr}=\"{value}\"` of `<{}>` is not finite", inner[0]);
                        let hint = (inner[0] == "limit").then(|| {
                            "a joint without position limits is `type=\"continuous\"`; omit no bound in silence: give both finite".to_string()
                        });
                        p.push_hint(ErrorKind::NonFinite, message, &expected, span.clone(), hint);
                        break;
                    }
                    Err(e) => {
                        let message =
                            format!("`{attr}=\"{value}\"` of `<{}>` is not a number ({e})", inner[0]);
                        p.push(ErrorKind::UrdfParse, message, &expected, span.clone());
                        break;
                    }
                }
            }
        }
    }
}

/// A location for an error of urdf-rs: RustyXML's `Line: L, Column: C`, else the element or
/// attribute a serde message names, else the `<robot>` tag.
fn locate_urdf_rs_error(
    message: &str,
    text: &str,
    lines: &xml_scan::Lines,
    scan: &Scan,
) -> (String, Range<usize>) {
    let root = &scan.elements[0];
    let fallback = root.start..root.name.end;
    let number_after = |key: &str| -> Option<usize> {
        let at = message.find(key)? + key.len();
        message[at..].trim_start().split(|c: char| !c.is_ascii_digit()).next()?.parse().ok()
    };
    if let (Some(line), Some(col)) = (number_after("Line:"), number_after("Column:")) {
        let reason = message.split("Reason:").nth(1).map_or(message, str::trim);
        if let (Some(ls), Some(line_text)) = (lines.start(line), lines.line(text, line)) {
            let off = line_text.char_indices().nth(col.saturating_sub(1)).map_or(line_text.len(), |(o, _)| o);
            return (reason.to_string(), ls + off..ls + off + 1);
        }
        return (reason.to_string(), fallback);
    }
    // `joint [name]: ...` (urdf-rs's own checks of limits, versions).
    if let Some(rest) = message.strip_prefix("joint [") {
        if let Some(name) = rest.split(']').next() {
            if let Some(e) = kinematic(scan, text, "joint", name) {
                return (message.to_string(), scan.attr_span(e, text, "name").unwrap_or(fallback));
            }
        }
    }
    // ``missing field `x` `` and the like: the first element with a `x` attribute missing is
    // unknown to us, so point at the first element that mentions the field's name, if any.
    if let Some(field) = message.split('`').nth(1) {
        if let Some(e) = scan.elements.iter().find(|e| scan.str(text, &e.name) == field) {
            return (message.to_string(), e.start..e.name.end);
        }
    }
    (message.to_string(), fallback)
}

/// The element `<element name="...">` that is a direct child of `<robot>`.
fn kinematic(scan: &Scan, text: &str, element: &str, name: &str) -> Option<usize> {
    (1..scan.elements.len()).find(|&i| {
        let e = &scan.elements[i];
        e.parent == Some(0)
            && scan.str(text, &e.name) == element
            && scan.attr(text, i, "name").is_some_and(|a| a.0 == name)
    })
}

/// The tree checks: unique link and joint names, one parent per link, no cycle, one root.
fn check_tree(scan: &Scan, p: &mut Problems) {
    let text = p.text;
    let tops = |element: &'static str| {
        (1..scan.elements.len()).filter(move |&i| {
            scan.elements[i].parent == Some(0) && scan.str(text, &scan.elements[i].name) == element
        })
    };
    let name_of = |i: usize| scan.attr(text, i, "name").map_or("", |a| a.0);
    let name_span = |i: usize| {
        scan.attr_span(i, text, "name").unwrap_or(scan.elements[i].start..scan.elements[i].name.end)
    };
    let where_ = |i: usize| {
        let (l, c) = scan.line_col(text, scan.elements[i].start);
        format!("line {l}, column {c}")
    };
    for element in ["link", "joint"] {
        let mut first: HashMap<&str, usize> = HashMap::new();
        for i in tops(element) {
            let name = name_of(i);
            if let Some(&f) = first.get(name) {
                p.push(
                    ErrorKind::DuplicateName,
                    format!("a second {element} named `{name}` (the first is at {})", where_(f)),
                    &format!("unique {element} names in a URDF"),
                    name_span(i),
                );
            } else {
                first.insert(name, i);
            }
        }
    }
    // Joints as (element index, parent link, child link).
    let link_of = |j: usize, which: &'static str| -> Option<(&str, Range<usize>)> {
        let c = scan.children(text, j, which).next()?;
        let (v, _) = scan.attr(text, c, "link")?;
        Some((
            v,
            scan.attr_span(c, text, "link").unwrap_or(scan.elements[c].start..scan.elements[c].name.end),
        ))
    };
    let joints: Vec<(usize, &str, &str, Range<usize>)> = tops("joint")
        .filter_map(|j| {
            let (parent, _) = link_of(j, "parent")?;
            let (child, span) = link_of(j, "child")?;
            Some((j, parent, child, span))
        })
        .collect();
    let mut parent_of: HashMap<&str, (usize, &str)> = HashMap::new();
    for (j, parent, child, span) in &joints {
        if parent == child {
            p.push(
                ErrorKind::UrdfParse,
                format!("joint `{}` has the link `{child}` as both its parent and its child", name_of(*j)),
                "a joint from a parent link to another, child link",
                span.clone(),
            );
            continue;
        }
        match parent_of.get(child) {
            Some(&(other, _)) => p.push(
                ErrorKind::UrdfParse,
                format!(
                    "link `{child}` has two parents: joint `{}` makes it a child again (joint `{}` at {} is the first)",
                    name_of(*j),
                    name_of(other),
                    where_(other)
                ),
                "each link the child of at most one joint (a URDF is a tree)",
                span.clone(),
            ),
            None => {
                parent_of.insert(child, (*j, parent));
            }
        }
    }
    // Every `<link>` element (a repeated name was reported above), then the links that only
    // joints name, once each.
    let mut links: Vec<&str> = tops("link").map(name_of).collect();
    let mut known: HashSet<&str> = links.iter().copied().collect();
    for (_, parent, child, _) in &joints {
        for l in [*parent, *child] {
            if known.insert(l) {
                links.push(l);
            }
        }
    }
    // Cycles: walk up from every link; a walk that comes back to a link of its own is a cycle,
    // reported once at its first joint in file order. Each link is entered by one walk only
    // (the walk that meets a link of an earlier walk stops there), so all walks together take
    // one step per link. `entered`: the walk that entered each link, and its position on it.
    let mut entered: HashMap<&str, (usize, usize)> = HashMap::new();
    let mut on_walk: Vec<&str> = Vec::new();
    for (walk, &start) in links.iter().enumerate() {
        on_walk.clear();
        let mut at = start;
        loop {
            match entered.get(at) {
                Some(&(w, k)) if w == walk => {
                    let cycle = &on_walk[k..];
                    let j = cycle.iter().filter_map(|l| parent_of.get(l).map(|x| x.0)).min().unwrap_or(0);
                    let names: Vec<&str> = cycle.iter().rev().copied().collect();
                    p.push(
                        ErrorKind::UrdfParse,
                        format!("the joints form a cycle through the links {}", names.join(" → ")),
                        "a tree of links (no link below itself)",
                        name_span(j),
                    );
                    break;
                }
                Some(_) => break, // done by an earlier walk
                None => {}
            }
            entered.insert(at, (walk, on_walk.len()));
            on_walk.push(at);
            match parent_of.get(at) {
                Some(&(_, parent)) => at = parent,
                None => break,
            }
        }
    }
    let roots: Vec<&str> = links.iter().copied().filter(|l| !parent_of.contains_key(l)).collect();
    if roots.len() > 1 && p.diags.is_empty() {
        let second = roots[1];
        let span = kinematic(scan, text, "link", second).map(name_span).or_else(|| {
            joints.iter().find(|j| j.1 == second).and_then(|j| link_of(j.0, "parent")).map(|x| x.1)
        });
        p.push_hint(
            ErrorKind::UrdfParse,
            format!("the URDF has {} root links ({}), not one", roots.len(), roots.join(", ")),
            "one root link: every other link the child of a joint",
            span.unwrap_or(0..1),
            Some(format!("connect `{second}` to the tree with a joint, or remove it")),
        );
    }
}

/// Why a chain could not be extracted.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum ChainError {
    /// The root (`is_root`) or tip link is not in the URDF.
    UnknownLink { link: String, is_root: bool },
    /// Walking up from the tip never reaches the root; `top` is where the walk ended.
    NotBelow { top: String },
}

impl Urdf {
    /// Every link name: `<link>` elements and links named by joints, in file order.
    pub fn link_names(&self) -> Vec<&str> {
        let mut seen = HashSet::new();
        let mut out = Vec::new();
        let from_joints =
            self.robot.joints.iter().flat_map(|j| [j.parent.link.as_str(), j.child.link.as_str()]);
        for name in self.robot.links.iter().map(|l| l.name.as_str()).chain(from_joints) {
            if seen.insert(name) {
                out.push(name);
            }
        }
        out
    }

    /// The joint with this name.
    pub fn joint(&self, name: &str) -> Option<&Joint> {
        self.index().joints.get(name).map(|&i| &self.robot.joints[i])
    }

    fn index(&self) -> &Index {
        self.index.get_or_init(|| {
            let mut joints = HashMap::new();
            let mut parent_joint = HashMap::new();
            for (i, j) in self.robot.joints.iter().enumerate() {
                joints.entry(j.name.clone()).or_insert(i);
                parent_joint.entry(j.child.link.clone()).or_insert(i);
            }
            let links = self.link_names().into_iter().map(str::to_string).collect();
            Index { joints, parent_joint, links }
        })
    }

    /// The joints from `root` down to `tip`, in root-to-tip order (fixed joints included).
    pub fn chain(&self, root: &str, tip: &str) -> Result<Vec<&Joint>, Vec<ChainError>> {
        let index = self.index();
        let mut errors = Vec::new();
        for (link, is_root) in [(root, true), (tip, false)] {
            if !index.links.contains(link) {
                errors.push(ChainError::UnknownLink { link: link.to_string(), is_root });
            }
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        let mut chain = Vec::new();
        let mut link = tip;
        while link != root {
            let Some(&j) = index.parent_joint.get(link) else {
                return Err(vec![ChainError::NotBelow { top: link.to_string() }]);
            };
            if chain.len() > self.robot.joints.len() {
                // A cycle in the joint graph.
                return Err(vec![ChainError::NotBelow { top: link.to_string() }]);
            }
            let j = &self.robot.joints[j];
            chain.push(j);
            link = j.parent.link.as_str();
        }
        chain.reverse();
        Ok(chain)
    }

    /// [`Urdf::place`] without the byte offset.
    #[cfg(test)]
    pub fn locate(&self, element: &str, name: &str) -> Option<(usize, usize, usize)> {
        self.place(element, name).map(|(line, column, width, _)| (line, column, width))
    }

    /// Location (1-based line, column, width, and the byte offset of the column in its line, for
    /// [`Diagnostic::at_byte`]) of the `name="..."` attribute of the `<element>` with this name:
    /// the kinematic one, a direct child of `<robot>` (not a `<ros2_control>` or
    /// `<transmission>` entry of the same name), else the first one. When no element matches
    /// (a name the text spells differently), the `<robot>` tag. Constant time per call once the
    /// first has indexed the elements.
    pub fn place(&self, element: &str, name: &str) -> Option<(usize, usize, usize, usize)> {
        let named = self.named.get_or_init(|| Named::new(&self.scan, &self.text));
        let (scan, text) = (&self.scan, self.text.as_str());
        let byte_in_line = |at: usize, line: usize| at - scan.lines.start(line).unwrap_or(0);
        match locate_by(scan, text, named, element, name) {
            Some((line, column, width, at)) => Some((line, column, width, byte_in_line(at, line))),
            None => {
                let root = scan.elements.first()?;
                let (line, column) = scan.line_col(text, root.start);
                Some((line, column, root.name.end - root.start, byte_in_line(root.start, line)))
            }
        }
    }

    /// The text of a 1-based line (without its line break, as [`str::lines`] gives it).
    pub fn line(&self, line: usize) -> Option<&str> {
        let start = self.scan.lines.start(line)?;
        if start == self.text.len() {
            return None; // the empty "line" after a final line break
        }
        let text = self.scan.lines.line(&self.text, line)?;
        // A `\r` before the line's `\n` is dropped; one that ends the file is kept.
        let broken = self.scan.lines.start(line + 1).is_some();
        Some(if broken { text.strip_suffix('\r').unwrap_or(text) } else { text })
    }
}

impl Named {
    fn new(scan: &Scan, text: &str) -> Named {
        let mut named = Named::default();
        for (i, e) in scan.elements.iter().enumerate() {
            let Some((raw, _)) = scan.attr(text, i, "name") else { continue };
            let tag = scan.str(text, &e.name);
            let expanded = unescape(raw);
            let forms = std::iter::once(raw).chain(Some(expanded.as_str()).filter(|x| *x != raw));
            for form in forms {
                if e.parent == Some(0) {
                    named.top.entry(tag.to_string()).or_default().entry(form.to_string()).or_insert(i);
                }
                named.any.entry(tag.to_string()).or_default().entry(form.to_string()).or_insert(i);
            }
        }
        named
    }

    /// The first direct child of `<robot>` that is an `<element>` of this name, else the first
    /// element of that tag and name anywhere.
    fn find(&self, element: &str, name: &str) -> Option<usize> {
        let get = |m: &HashMap<String, HashMap<String, usize>>| m.get(element)?.get(name).copied();
        get(&self.top).or_else(|| get(&self.any))
    }
}

/// See [`Urdf::place`]: line, column, width and the byte offset of the `name` attribute.
/// Names are compared with the five predefined entities and character references expanded, as
/// the parser does.
fn locate_by(
    scan: &Scan,
    text: &str,
    named: &Named,
    element: &str,
    name: &str,
) -> Option<(usize, usize, usize, usize)> {
    let i = named.find(element, name)?;
    let span = scan.attr_span(i, text, "name")?;
    let (line, column) = scan.line_col(text, span.start);
    Some((line, column, text[span.clone()].chars().count(), span.start))
}

/// `&amp;`, `&lt;`, `&gt;`, `&quot;`, `&apos;`, `&#N;` and `&#xN;` expanded.
fn unescape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut rest = s;
    while let Some(at) = rest.find('&') {
        out.push_str(&rest[..at]);
        rest = &rest[at..];
        let Some(end) = rest.find(';') else { break };
        let entity = &rest[1..end];
        let c = match entity {
            "amp" => Some('&'),
            "lt" => Some('<'),
            "gt" => Some('>'),
            "quot" => Some('"'),
            "apos" => Some('\''),
            _ => entity
                .strip_prefix("#x")
                .map(|h| u32::from_str_radix(h, 16))
                .or_else(|| entity.strip_prefix('#').map(str::parse::<u32>))
                .and_then(Result::ok)
                .and_then(char::from_u32),
        };
        match c {
            Some(c) => {
                out.push(c);
                rest = &rest[end + 1..];
            }
            None => {
                out.push('&');
                rest = &rest[1..];
            }
        }
    }
    out.push_str(rest);
    out
}

/// Locates in a text (see [`Urdf::place`]); `None` when the text does not scan.
#[cfg(test)]
pub(crate) fn locate(text: &str, element: &str, name: &str) -> Option<(usize, usize, usize)> {
    let scan = xml_scan::scan(text).ok()?;
    let named = Named::new(&scan, text);
    locate_by(&scan, text, &named, element, name).map(|(line, column, width, _)| (line, column, width))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiago() -> Urdf {
        match read(Path::new("../generated/robots/tiago/tiago.urdf")) {
            Ok(u) => u,
            Err(e) => panic!("cannot read the TIAGo URDF: {e:?}"),
        }
    }

    #[test]
    fn tiago_arm_chain() {
        let urdf = tiago();
        let chain = urdf.chain("base_footprint", "arm_tool_link").expect("chain");
        let movable: Vec<&str> =
            chain.iter().filter(|j| j.joint_type != JointType::Fixed).map(|j| j.name.as_str()).collect();
        assert_eq!(
            movable,
            [
                "torso_lift_joint",
                "arm_1_joint",
                "arm_2_joint",
                "arm_3_joint",
                "arm_4_joint",
                "arm_5_joint",
                "arm_6_joint",
                "arm_7_joint"
            ]
        );
        assert!(chain.iter().all(|j| !j.name.contains("caster") && !j.name.contains("wheel")));
        assert_eq!(chain.first().map(|j| j.parent.link.as_str()), Some("base_footprint"));
        assert_eq!(chain.last().map(|j| j.child.link.as_str()), Some("arm_tool_link"));
        let torso = urdf.joint("torso_lift_joint").expect("torso");
        assert_eq!(torso.joint_type, JointType::Prismatic);
        assert_eq!((torso.limit.lower, torso.limit.upper, torso.limit.velocity), (0.0, 0.35, 0.07));
    }

    #[test]
    fn chain_errors() {
        let urdf = tiago();
        match urdf.chain("base_footprint", "arm_tool_lnk") {
            Err(e) => {
                assert_eq!(e, vec![ChainError::UnknownLink { link: "arm_tool_lnk".into(), is_root: false }])
            }
            Ok(_) => panic!("expected an error"),
        }
        match urdf.chain("arm_tool_link", "base_footprint") {
            Err(e) => assert_eq!(e, vec![ChainError::NotBelow { top: "base_footprint".into() }]),
            Ok(_) => panic!("expected an error"),
        }
        // Head and arm are siblings below the torso.
        assert!(urdf.chain("head_1_link", "arm_tool_link").is_err());
        assert_eq!(urdf.chain("arm_7_link", "arm_7_link").map(|c| c.len()).ok(), Some(0));
    }

    /// `Urdf::line` gives what `str::lines` gives.
    #[test]
    fn lines_as_str_lines_gives_them() {
        for text in [
            "<robot name=\"r\"/>",
            "<robot name=\"r\"/>\n",
            "\r\n<robot\r\nname=\"r\"/>\r\n\n\r",
            "\n\n<robot/>\r",
        ] {
            let urdf = parse(Path::new("t.urdf"), text.to_string()).expect("parses");
            for line in 0..6 {
                assert_eq!(
                    urdf.line(line),
                    line.checked_sub(1).and_then(|i| text.lines().nth(i)),
                    "{text:?} {line}"
                );
            }
        }
    }

    #[test]
    fn locate_elements() {
        let text = "<robot name=\"r\">\n  <link name=\"a\"/>\n  <joint type=\"fixed\" name='j1'>\n  </joint>\n  <jointx name=\"j2\"/>\n</robot>\n";
        assert_eq!(locate(text, "link", "a"), Some((2, 9, 8)));
        assert_eq!(locate(text, "joint", "j1"), Some((3, 23, 9)));
        assert_eq!(locate(text, "joint", "j2"), None);
        assert_eq!(locate(text, "joint", "a"), None);
        let urdf = tiago();
        let (line, _, _) = urdf.locate("joint", "arm_1_joint").expect("arm_1_joint");
        assert!(urdf.line(line).is_some_and(|l| l.contains("name=\"arm_1_joint\"")));
    }
}
