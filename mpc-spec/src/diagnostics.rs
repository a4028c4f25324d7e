//! Diagnostics: what went wrong in a spec (or the URDF it names), where, what was expected, and
//! how to fix it. A failed [`crate::load`] returns a [`Report`] holding every diagnostic of the
//! spec at once, rendered rustc-style by its `Display` implementation.

use std::fmt;
use std::path::{Path, PathBuf};

macro_rules! error_kinds {
    ($( $(#[$doc:meta])* $variant:ident => $code:literal ),* $(,)?) => {
        /// The kind of a diagnostic: one variant per kind of mistake.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum ErrorKind {
            $( $(#[$doc])* $variant, )*
        }

        impl ErrorKind {
            /// Every kind, in declaration order.
            pub const ALL: &'static [ErrorKind] = &[$(ErrorKind::$variant),*];

            /// The stable, kebab-case code of this kind (shown as `error[code]`).
            pub fn code(self) -> &'static str {
                match self {
                    $( ErrorKind::$variant => $code, )*
                }
            }
        }
    };
}

error_kinds! {
    /// The spec file could not be read (missing, unreadable, not UTF-8).
    SpecUnreadable => "spec-unreadable",
    /// The spec is not well-formed YAML (or holds more than one document).
    YamlSyntax => "yaml-syntax",
    /// A key appears twice in the same map.
    DuplicateKey => "duplicate-key",
    /// A key that the schema does not know.
    UnknownKey => "unknown-key",
    /// A required key is absent.
    MissingKey => "missing-key",
    /// A value of the wrong type (e.g. a map where a number is expected).
    WrongType => "wrong-type",
    /// A number that is infinite or NaN.
    NonFinite => "non-finite",
    /// A number outside its allowed range (e.g. a negative time step).
    OutOfRange => "out-of-range",
    /// A value that is not one of the allowed choices (e.g. an unknown base type).
    InvalidValue => "invalid-value",
    /// A name that cannot be used as a Rust identifier downstream.
    InvalidName => "invalid-name",
    /// A name that collides with a base state or control name, or whose generated identifier
    /// collides with another item of the generated code.
    NameCollision => "name-collision",
    /// The same joint, clearance point or collision sphere name (or self-collision pair) given
    /// twice.
    DuplicateName => "duplicate-name",
    /// A key that is not allowed in this context (e.g. limits on a continuous joint).
    ForbiddenKey => "forbidden-key",
    /// Keys that exclude each other (e.g. both `joints.chain` and `joints.list`).
    ConflictingKeys => "conflicting-keys",
    /// A lower bound that is not below its upper bound.
    InvalidBounds => "invalid-bounds",
    /// `joints.chain` is used but the spec names no URDF.
    MissingUrdf => "missing-urdf",
    /// The URDF file could not be read.
    UrdfUnreadable => "urdf-unreadable",
    /// The URDF file is not a valid URDF document.
    UrdfParse => "urdf-parse",
    /// A link named by `joints.chain` is not in the URDF.
    UnknownLink => "unknown-link",
    /// The chain's tip is not below its root in the URDF tree.
    NoChain => "no-chain",
    /// A joint of the chain has a type the MPC cannot handle (floating, planar, spherical).
    UnsupportedJoint => "unsupported-joint",
    /// A revolute or prismatic joint of the chain whose lower limit equals its upper limit.
    ZeroRangeJoint => "zero-range-joint",
    /// A joint of the chain without a usable velocity limit.
    MissingVelocityLimit => "missing-velocity-limit",
    /// A mimic joint whose leader is not a state of the problem.
    BadMimic => "bad-mimic",
    /// A joint name (in `joints.overrides` or `joints.skip`) that is not a joint of the problem.
    UnknownJoint => "unknown-joint",
    /// A name in a cost weight map that is not a state (Q, terminal) or control (R).
    UnknownVariable => "unknown-variable",
    /// A state or control without a weight (and no `"*"` default).
    MissingWeight => "missing-weight",
    /// A zero control weight in `cost.R` (the Newton system needs R positive definite).
    ZeroControlWeight => "zero-control-weight",
    /// Obstacles on a fixed base without collision spheres (nothing to keep clear), or base
    /// clearance points on a fixed base.
    FixedBaseObstacles => "fixed-base-obstacles",
    /// An end-effector task or collision spheres in a spec without URDF kinematics
    /// (`joints.list`).
    NoKinematics => "no-kinematics",
    /// An end-effector or sphere link that is not below the chain root, or that moves with a
    /// joint that is not a state of the problem.
    LinkOffChain => "link-off-chain",
    /// A name in `self_collision.pairs` or `self_collision.skip` that is not the name of a
    /// collision sphere.
    UnknownSphere => "unknown-sphere",
}

impl fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.code())
    }
}

/// One problem found in a spec or its URDF.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    /// What kind of mistake this is.
    pub kind: ErrorKind,
    /// The file the location refers to (the spec, or the URDF), as the user named it.
    pub file: PathBuf,
    /// 1-based line of the offending node, if known.
    pub line: Option<usize>,
    /// 1-based column (in characters) of the offending node, if known.
    pub column: Option<usize>,
    /// YAML path of the offending node (e.g. `cost.Q.wrist_rol_joint`); empty for the document
    /// root. For a missing key this is the path of the map that lacks it.
    pub yaml_path: String,
    /// What is wrong.
    pub message: String,
    /// What was expected instead.
    pub expected: String,
    /// How to fix it, when there is something useful to say.
    pub hint: Option<String>,
    /// The source line at `line` (without its line break), used to render the snippet. A line
    /// longer than [`Diagnostic::SHOWN_LINE`] bytes is cut to about [`Diagnostic::CONTEXT`]
    /// characters either side of `column`, each cut end marked `…`.
    pub source_line: Option<String>,
    /// Where `source_line` starts in the full line: the caret under `column` goes under
    /// character `column - 1 - source_offset` of `source_line` (0 when the line is whole).
    pub source_offset: usize,
    /// How many characters the caret underline spans (at least 1).
    pub width: usize,
}

impl Diagnostic {
    /// A diagnostic without a location inside the file.
    pub fn new(
        kind: ErrorKind,
        file: impl Into<PathBuf>,
        message: impl Into<String>,
        expected: impl Into<String>,
    ) -> Diagnostic {
        Diagnostic {
            kind,
            file: file.into(),
            line: None,
            column: None,
            yaml_path: String::new(),
            message: message.into(),
            expected: expected.into(),
            hint: None,
            source_line: None,
            source_offset: 0,
            width: 1,
        }
    }

    /// Lines longer than this many bytes are shown cut around the column.
    pub const SHOWN_LINE: usize = 200;
    /// Characters shown either side of the column (and of the underline) in a cut line.
    pub const CONTEXT: usize = 60;

    /// Sets the location (1-based line and column, underline width) and the source line shown
    /// (cut around the column when it is long).
    pub fn at(self, line: usize, column: usize, width: usize, source_line: Option<&str>) -> Self {
        let text = source_line.map(|s| s.trim_end_matches(['\r', '\n']));
        let byte = text.map_or(0, |t| {
            if t.len() <= Self::SHOWN_LINE {
                0 // not cut: the byte offset is not needed
            } else {
                t.char_indices().nth(column.saturating_sub(1)).map_or(t.len(), |(b, _)| b)
            }
        });
        self.at_byte(line, column, width, text, byte)
    }

    /// [`Diagnostic::at`] given the byte offset of `column` in `source_line`, so that cutting a
    /// long line costs O([`Diagnostic::CONTEXT`]) rather than O(line).
    pub(crate) fn at_byte(
        mut self,
        line: usize,
        column: usize,
        width: usize,
        source_line: Option<&str>,
        column_byte: usize,
    ) -> Self {
        self.line = Some(line);
        self.column = Some(column);
        self.width = width.max(1);
        let Some(text) = source_line.map(|s| s.trim_end_matches(['\r', '\n'])) else {
            self.source_line = None;
            return self;
        };
        if text.len() <= Self::SHOWN_LINE {
            self.source_line = Some(text.to_string());
            self.source_offset = 0;
            return self;
        }
        let mut at = column_byte.min(text.len());
        while !text.is_char_boundary(at) {
            at -= 1;
        }
        // Up to CONTEXT characters before the column, the underline (at most CONTEXT of it) and
        // CONTEXT characters after it.
        let (mut start, mut before) = (at, 0);
        for (b, _) in text[..at].char_indices().rev().take(Self::CONTEXT) {
            (start, before) = (b, before + 1);
        }
        let after = self.width.min(Self::CONTEXT) + Self::CONTEXT;
        let end = text[at..].char_indices().nth(after).map_or(text.len(), |(b, _)| at + b);
        let mut shown = String::new();
        let left_cut = start > 0;
        if left_cut {
            shown.push('…');
        }
        shown.push_str(&text[start..end]);
        if end < text.len() {
            shown.push('…');
        }
        // Character `column - 1` of the line is character `before (+ 1 for the mark)` here.
        self.source_offset = (column.saturating_sub(1)).saturating_sub(before + usize::from(left_cut));
        self.source_line = Some(shown);
        self
    }

    /// Sets the YAML path.
    pub fn path(mut self, yaml_path: impl Into<String>) -> Self {
        self.yaml_path = yaml_path.into();
        self
    }

    /// Sets the hint.
    pub fn hint(mut self, hint: impl Into<String>) -> Self {
        self.hint = Some(hint.into());
        self
    }

    /// Sets the hint if there is one.
    pub fn maybe_hint(mut self, hint: Option<String>) -> Self {
        self.hint = hint;
        self
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "error[{}]: {}", self.kind.code(), self.message)?;
        let gutter = self.line.map_or(1, |l| l.to_string().len());
        let pad = " ".repeat(gutter);
        write!(f, "{pad}--> {}", self.file.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
            if let Some(col) = self.column {
                write!(f, ":{col}")?;
            }
        }
        if !self.yaml_path.is_empty() {
            write!(f, " ({})", self.yaml_path)?;
        }
        writeln!(f)?;
        if let (Some(line), Some(source)) = (self.line, &self.source_line) {
            writeln!(f, "{pad} |")?;
            writeln!(f, "{line} | {source}")?;
            let col = self.column.unwrap_or(1).max(1) - 1;
            let col = col.saturating_sub(self.source_offset);
            let prefix: String =
                source.chars().take(col).map(|c| if c == '\t' { '\t' } else { ' ' }).collect();
            let available = source.chars().count().saturating_sub(col).max(1);
            let carets = "^".repeat(self.width.clamp(1, available));
            writeln!(f, "{pad} | {prefix}{carets}")?;
        }
        if !self.expected.is_empty() {
            writeln!(f, "{pad} = expected: {}", self.expected)?;
        }
        if let Some(hint) = &self.hint {
            writeln!(f, "{pad} = hint: {hint}")?;
        }
        Ok(())
    }
}

/// Every diagnostic of a spec that failed to load.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Report {
    /// The spec file as the user named it.
    pub spec_path: PathBuf,
    /// The diagnostics, sorted by file (the spec first, then the other inputs in the order they
    /// were read), line and column.
    pub diagnostics: Vec<Diagnostic>,
    /// Every file read or attempted (spec, URDF), for `cargo:rerun-if-changed` even on failure.
    pub inputs: Vec<PathBuf>,
}

impl Report {
    /// A report over these diagnostics, sorted as documented on [`Report::diagnostics`].
    pub fn new(spec_path: &Path, mut diagnostics: Vec<Diagnostic>, inputs: Vec<PathBuf>) -> Report {
        let rank = |file: &Path| {
            if file == spec_path {
                0
            } else {
                inputs.iter().position(|p| p == file).map_or(usize::MAX, |i| i + 1)
            }
        };
        diagnostics.sort_by(|a, b| {
            (rank(&a.file), &a.file, a.line, a.column).cmp(&(rank(&b.file), &b.file, b.line, b.column))
        });
        Report { spec_path: spec_path.to_path_buf(), diagnostics, inputs }
    }

    /// The kinds of the diagnostics, in report order.
    pub fn kinds(&self) -> Vec<ErrorKind> {
        self.diagnostics.iter().map(|d| d.kind).collect()
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for d in &self.diagnostics {
            writeln!(f, "{d}")?;
        }
        let n = self.diagnostics.len();
        write!(f, "error: {n} error{} in {}", if n == 1 { "" } else { "s" }, self.spec_path.display())
    }
}

impl std::error::Error for Report {}
