//! Whole-body MPC specs: a YAML file (optionally naming a URDF) parsed and validated into a
//! [`Problem`].
//!
//! This crate parses and checks; it never emits code. A spec that fails gives a [`Report`] with
//! every mistake found (not just the first), each located in the spec or the URDF and rendered
//! rustc-style:
//!
//! ```text
//! error[unknown-joint]: `arm_8_joint` is not a joint of the chain base_footprint -> arm_tool_link
//!   --> generated/specs/tiago.yaml:15:5 (joints.overrides.arm_8_joint)
//!    |
//! 15 |     arm_8_joint: { max_velocity: 1.0 }
//!    |     ^^^^^^^^^^^
//!    = expected: a movable joint of the chain base_footprint -> arm_tool_link: torso_lift_joint, ...
//!    = hint: did you mean `arm_7_joint`?
//! ```
//!
//! Every key a spec may hold is documented in `docs/spec.md`; [`SPEC_KEYS`] lists them by section.
//!
//! # Whole-body keys
//! With `urdf:` and `joints.chain`, a spec may add (see [`Kinematics`]):
//!
//! - `end_effector: { link, offset: [x, y, z], position_weight, orientation_weight,
//!   terminal_position_weight, terminal_orientation_weight }`: a point of a link (below the
//!   chain root) that tracks a per-stage target pose in the map frame ([`EndEffector`]);
//!   `position_weight` is required, the rest default to 0 (`offset` to the link origin);
//! - `collision_spheres: [{ name, link, center: [x, y, z], radius }, ...]`: spheres (1 to 32)
//!   that get the base's soft CBF against every obstacle point ([`CollisionSphere`]); they need
//!   `obstacles` (unless the spec has `self_collision`); `name` (optional) pairs them in
//! - `self_collision: { margin, pairs: [[name_a, name_b], ...], auto, skip }`: pairs of spheres
//!   that keep clear of each other ([`Kinematics::self_pairs`], [`Kinematics::self_margin`]);
//!   `auto: true` takes every pair on links two or more movable joints apart
//!   ([`Kinematics::joints_between`]), minus `skip`; spheres with `self_collision` need no
//!   `obstacles`;
//! - `obstacles.dimension` (2 or 3, default 2: see [`Obstacles::dimension`]) and
//!   `obstacles.sphere_margin` (>= 0, default 0, added to every sphere radius).
//!
//! A link's path from the chain root may hold fixed joints, the problem's joints, their mimics
//! and joints in `joints.skip` (held at 0); anything else is a `link-off-chain` error.
//! [`kinematics::tree`] gives every link of a URDF with every movable joint as a variable.
//!
//! ```no_run
//! let problem = mpc_spec::load("generated/specs/tiago.yaml")?;
//! assert_eq!(problem.nx(), 11);
//! # Ok::<(), mpc_spec::Report>(())
//! ```

#![warn(missing_docs)]

use std::path::{Path, PathBuf};

pub mod diagnostics;
pub mod kinematics;
pub mod model;
pub mod names;

mod decode;
mod source;
mod suggest;
mod urdf;
mod xml_scan;
mod yaml;

pub use decode::{
    MAX_HORIZON, MAX_ITERATIONS, MAX_JOINTS, MAX_SPHERES, MAX_TIME_LIMIT, MAX_TOLERANCE, MIN_TOLERANCE,
    SPEC_KEYS,
};
pub use diagnostics::{Diagnostic, ErrorKind, Report};
pub use model::*;

/// Options of [`load_with`] / [`load_str`].
#[derive(Debug, Clone, Default)]
pub struct LoadOptions {
    /// Use this URDF instead of the spec's `urdf:` (taken as given, not relative to the spec).
    pub urdf_override: Option<PathBuf>,
}

/// Loads and validates the spec at `spec` with default options.
pub fn load(spec: impl AsRef<Path>) -> Result<Problem, Report> {
    load_with(spec, &LoadOptions::default())
}

/// The largest spec file read, in bytes (1 MiB; the reference specs are under 10 KB).
pub const MAX_SPEC_BYTES: usize = 1 << 20;
/// The longest line of a spec, in bytes (64 KiB).
pub const MAX_LINE_BYTES: usize = 1 << 16;

/// Loads and validates the spec at `spec`.
///
/// Paths are kept as given: a relative spec path gives relative paths in [`Problem::inputs`],
/// in diagnostics and in [`Problem::spec_path`].
///
/// Only a regular file (or a link to one) is read, and at most [`MAX_SPEC_BYTES`] of it: a
/// device (`/dev/zero`), a FIFO or a directory is a `spec-unreadable` error without being read,
/// as is a larger file or one that is not UTF-8 (located at its first invalid byte).
pub fn load_with(spec: impl AsRef<Path>, opts: &LoadOptions) -> Result<Problem, Report> {
    let spec = spec.as_ref();
    match read_spec(spec) {
        Ok(source) => load_str(spec, &source, opts),
        Err(d) => Err(Report::new(spec, vec![*d], vec![spec.to_path_buf()])),
    }
}

/// Reads the spec file within the caps of [`load_with`].
fn read_spec(spec: &Path) -> Result<String, Box<Diagnostic>> {
    use std::io::Read;
    let unreadable = |message: String| {
        Box::new(Diagnostic::new(
            ErrorKind::SpecUnreadable,
            spec,
            message,
            format!("a readable YAML spec file (UTF-8, at most {MAX_SPEC_BYTES} bytes)"),
        ))
    };
    let shown = spec.display();
    // Opening a FIFO blocks until a writer comes, and a device may never end: look first.
    let meta =
        std::fs::metadata(spec).map_err(|e| unreadable(format!("cannot read the spec `{shown}`: {e}")))?;
    if !meta.is_file() {
        let what =
            if meta.is_dir() { "a directory" } else { "not a regular file (a device, FIFO or socket)" };
        return Err(unreadable(format!("cannot read the spec `{shown}`: it is {what}")));
    }
    let file =
        std::fs::File::open(spec).map_err(|e| unreadable(format!("cannot read the spec `{shown}`: {e}")))?;
    let mut bytes = Vec::new();
    file.take(MAX_SPEC_BYTES as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| unreadable(format!("cannot read the spec `{shown}`: {e}")))?;
    if bytes.len() > MAX_SPEC_BYTES {
        return Err(Box::new(too_large(spec)));
    }
    String::from_utf8(bytes).map_err(|e| {
        let bytes = e.as_bytes();
        let offset = e.utf8_error().valid_up_to();
        let line_start = bytes[..offset].iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        let line = 1 + bytes[..offset].iter().filter(|&&b| b == b'\n').count();
        // The line up to the bad byte is valid UTF-8; the rest of it is shown lossily.
        let before = std::str::from_utf8(&bytes[line_start..offset]).unwrap_or("");
        let column = before.chars().count() + 1;
        let line_end = bytes[offset..].iter().position(|&b| b == b'\n').map_or(bytes.len(), |i| offset + i);
        let text = String::from_utf8_lossy(&bytes[line_start..line_end]);
        let mut d = unreadable(format!(
            "the spec `{shown}` is not valid UTF-8: byte 0x{:02x} at byte offset {offset} (line {line}, column {column})",
            bytes[offset]
        ));
        d.expected = "a UTF-8 text file".to_string();
        let d = d.at(line, column, 1, Some(&text)).hint("save the spec as UTF-8");
        Box::new(d)
    })
}

fn too_large(spec: &Path) -> Diagnostic {
    Diagnostic::new(
        ErrorKind::SpecUnreadable,
        spec,
        format!("the spec `{}` is larger than {MAX_SPEC_BYTES} bytes", spec.display()),
        format!("a spec of at most {MAX_SPEC_BYTES} bytes (1 MiB)"),
    )
    .hint("a spec describes one robot in a few kilobytes: is this the right file?")
}

/// Validates spec text. `spec_name` names it in diagnostics and [`Problem::spec_path`], and a
/// relative `urdf:` path is resolved against its parent directory.
///
/// Text over [`MAX_SPEC_BYTES`] is a `spec-unreadable` error, a line over [`MAX_LINE_BYTES`] a
/// `yaml-syntax` error at that line; the work is linear in the text's length.
pub fn load_str(spec_name: &Path, source: &str, opts: &LoadOptions) -> Result<Problem, Report> {
    let mut inputs = vec![spec_name.to_path_buf()];
    if source.len() > MAX_SPEC_BYTES {
        return Err(Report::new(spec_name, vec![too_large(spec_name)], inputs));
    }
    let lines = source::Lines::new(source);
    let line_text = |line: usize| lines.text(line);
    if let Some((i, long)) = source.split('\n').enumerate().find(|(_, l)| l.len() > MAX_LINE_BYTES) {
        let d = Diagnostic::new(
            ErrorKind::YamlSyntax,
            spec_name,
            format!("line {} is {} bytes long, more than {MAX_LINE_BYTES}", i + 1, long.len()),
            format!("lines of at most {MAX_LINE_BYTES} bytes"),
        )
        .at(i + 1, 1, 1, Some(long))
        .hint("break long flow lists and maps over several lines");
        return Err(Report::new(spec_name, vec![d], inputs));
    }
    let docs = match yaml::parse(source) {
        Ok(docs) => docs,
        Err(e) => {
            // An error at a blank line or at the end of the file (an unclosed bracket or quote):
            // point just past the last text before it.
            let (mut line, mut column) = (e.line, e.column);
            if line_text(line).is_none_or(|t| t.trim().is_empty()) {
                if let Some((i, text)) = source
                    .lines()
                    .enumerate()
                    .take(line.saturating_sub(1))
                    .filter(|(_, t)| !t.trim().is_empty())
                    .last()
                {
                    let text = text.split(" #").next().unwrap_or(text).trim_end();
                    (line, column) = (i + 1, text.chars().count() + 1);
                }
            }
            let mut d = Diagnostic::new(
                ErrorKind::YamlSyntax,
                spec_name,
                format!("invalid YAML: {}", e.message),
                "well-formed YAML",
            )
            .at(line, column, 1, line_text(line));
            // A bare `*` (the weights' "every other name") starts a YAML alias.
            if e.message.contains("unknown anchor") && line_text(line).is_some_and(|t| t.contains('*')) {
                d = d.hint("a bare `*` starts a YAML alias: quote it, as in `{ \"*\": 1.0 }`");
            }
            return Err(Report::new(spec_name, vec![d], inputs));
        }
    };
    let root = match docs.as_slice() {
        [root] => root,
        [] => {
            let d = Diagnostic::new(
                ErrorKind::WrongType,
                spec_name,
                "the spec is empty",
                "a map with `robot`, `base`, `joints`, `horizon` and `cost`",
            )
            // The document would start at the top of the file (which holds at most comments).
            .at(1, 1, 1, line_text(1));
            return Err(Report::new(spec_name, vec![d], inputs));
        }
        [_, second, ..] => {
            let s = second.span;
            let d = Diagnostic::new(
                ErrorKind::YamlSyntax,
                spec_name,
                format!("the spec holds {} YAML documents", docs.len()),
                "a single YAML document",
            )
            .at(s.line, s.column, s.width, line_text(s.line))
            .hint("remove the `---` separator and merge or delete the extra document");
            return Err(Report::new(spec_name, vec![d], inputs));
        }
    };
    let (result, read) = decode::decode(spec_name, source, root, opts);
    inputs.extend(read);
    result.map_err(|diagnostics| Report::new(spec_name, diagnostics, inputs))
}

/// The README's examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
