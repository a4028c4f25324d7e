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
//! - `collision_spheres: [{ link, center: [x, y, z], radius }, ...]`: spheres (1 to 32) that get
//!   the base's soft CBF against every obstacle point ([`CollisionSphere`]); they need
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

mod decode;
mod suggest;
mod urdf;
mod xml_scan;
mod yaml;

pub use decode::SPEC_KEYS;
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

/// Loads and validates the spec at `spec`.
///
/// Paths are kept as given: a relative spec path gives relative paths in [`Problem::inputs`],
/// in diagnostics and in [`Problem::spec_path`].
pub fn load_with(spec: impl AsRef<Path>, opts: &LoadOptions) -> Result<Problem, Report> {
    let spec = spec.as_ref();
    match std::fs::read_to_string(spec) {
        Ok(source) => load_str(spec, &source, opts),
        Err(e) => {
            let d = Diagnostic::new(
                ErrorKind::SpecUnreadable,
                spec,
                format!("cannot read the spec `{}`: {e}", spec.display()),
                "a readable YAML spec file (UTF-8)",
            );
            Err(Report::new(spec, vec![d], vec![spec.to_path_buf()]))
        }
    }
}

/// Validates spec text. `spec_name` names it in diagnostics and [`Problem::spec_path`], and a
/// relative `urdf:` path is resolved against its parent directory.
pub fn load_str(spec_name: &Path, source: &str, opts: &LoadOptions) -> Result<Problem, Report> {
    let mut inputs = vec![spec_name.to_path_buf()];
    let line_text = |line: usize| line.checked_sub(1).and_then(|i| source.lines().nth(i));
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
            let d = Diagnostic::new(
                ErrorKind::YamlSyntax,
                spec_name,
                format!("invalid YAML: {}", e.message),
                "well-formed YAML",
            )
            .at(line, column, 1, line_text(line));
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
            );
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
