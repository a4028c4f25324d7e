//! The shared plumbing of the decoder: diagnostics located in the spec (or the URDF), the
//! checks of a map's keys, and the checks of numbers, integers, strings, booleans and lists.

use std::collections::HashMap;
use std::path::Path;

use super::limits::{Check, COORDINATE, RANGE_HINT};
use crate::diagnostics::{Diagnostic, ErrorKind as K};
use crate::source::Lines;
use crate::suggest;
use crate::urdf::Urdf;
use crate::yaml::{Node, Scalar, Span};

/// A map's entries after checking (first occurrence of each key, known keys only).
pub(super) struct Fields<'n> {
    pub(super) node: &'n Node,
    pub(super) entries: Vec<(&'n str, &'n Node, &'n Node)>,
}

impl<'n> Fields<'n> {
    pub(super) fn get(&self, key: &str) -> Option<&'n Node> {
        self.entries.iter().find(|e| e.0 == key).map(|e| e.2)
    }
    pub(super) fn key(&self, key: &str) -> Option<&'n Node> {
        self.entries.iter().find(|e| e.0 == key).map(|e| e.1)
    }
}

/// Collects diagnostics while decoding one spec.
pub(super) struct Ctx<'a> {
    pub(super) file: &'a Path,
    pub(super) lines: Lines<'a>,
    pub(super) diags: Vec<Diagnostic>,
}

pub(super) fn list(names: &[impl AsRef<str>]) -> String {
    names.iter().map(|n| n.as_ref()).collect::<Vec<_>>().join(", ")
}

pub(super) fn quoted_list(names: &[impl AsRef<str>]) -> String {
    names.iter().map(|n| format!("`{}`", n.as_ref())).collect::<Vec<_>>().join(", ")
}

impl<'a> Ctx<'a> {
    pub(super) fn at_span(
        &self,
        kind: K,
        span: Span,
        path: &str,
        message: String,
        expected: String,
    ) -> Diagnostic {
        let line = self.lines.text(span.line);
        let byte = self.lines.byte(span.line, span.column.saturating_sub(1));
        Diagnostic::new(kind, self.file, message, expected)
            .at_byte(span.line, span.column, span.width, line, byte)
            .path(path)
    }

    /// Reports at `node` itself.
    pub(super) fn err(
        &mut self,
        node: &Node,
        kind: K,
        message: String,
        expected: String,
        hint: Option<String>,
    ) {
        let d = self.at_span(kind, node.span, &node.path, message, expected).maybe_hint(hint);
        self.diags.push(d);
    }

    /// Reports at the key that introduced `node` (or the node when it has none).
    pub(super) fn err_key(
        &mut self,
        node: &Node,
        kind: K,
        message: String,
        expected: String,
        hint: Option<String>,
    ) {
        let span = node.key_span.unwrap_or(node.span);
        let d = self.at_span(kind, span, &node.path, message, expected).maybe_hint(hint);
        self.diags.push(d);
    }

    /// Reports a missing required key of `map`.
    pub(super) fn missing(&mut self, map: &Node, key: &str, expected: String, hint: Option<String>) {
        let place = if map.path.is_empty() { "the spec".to_string() } else { format!("`{}`", map.path) };
        self.err_key(map, K::MissingKey, format!("missing required key `{key}` in {place}"), expected, hint);
    }

    /// Reports at an element of a URDF file, located by its name attribute when possible.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn err_urdf(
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

    pub(super) fn fields<'n>(
        &mut self,
        node: &'n Node,
        allowed: Option<&[&str]>,
        what: &str,
    ) -> Option<Fields<'n>> {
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

    pub(super) fn number(&mut self, node: &Node, check: Check) -> Option<f64> {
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

    pub(super) fn integer(&mut self, node: &Node, lo: i64, hi: i64, hint: Option<String>) -> Option<i64> {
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

    pub(super) fn string<'n>(&mut self, node: &'n Node, what: &str) -> Option<&'n str> {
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

    pub(super) fn boolean(&mut self, node: &Node) -> Option<bool> {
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
    pub(super) fn req_num(&mut self, f: &Fields, key: &str, check: Check) -> Option<f64> {
        match f.get(key) {
            Some(n) => self.number(n, check),
            None => {
                self.missing(f.node, key, check.expected(), None);
                None
            }
        }
    }

    /// An optional number; `Some(None)` when absent, `None` on error.
    pub(super) fn opt_num(&mut self, f: &Fields, key: &str, check: Check) -> Option<Option<f64>> {
        match f.get(key) {
            Some(n) => self.number(n, check).map(Some),
            None => Some(None),
        }
    }

    /// A required string.
    pub(super) fn req_str<'n>(&mut self, f: &Fields<'n>, key: &str, what: &str) -> Option<&'n str> {
        match f.get(key) {
            Some(n) => self.string(n, what),
            None => {
                self.missing(f.node, key, what.to_string(), None);
                None
            }
        }
    }

    /// A sequence.
    pub(super) fn seq<'n>(&mut self, node: &'n Node, what: &str) -> Option<&'n [Node]> {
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

    /// Three finite numbers `[x, y, z]` (m).
    pub(super) fn vec3(&mut self, node: &Node, what: &str) -> Option<[f64; 3]> {
        let items = self.seq(node, what)?;
        if items.len() != 3 {
            self.err(
                node,
                K::InvalidValue,
                format!("{what} has {} numbers", items.len()),
                "three numbers `[x, y, z]` (m)".into(),
                None,
            );
            return None;
        }
        let v: Vec<Option<f64>> = items.iter().map(|i| self.number(i, COORDINATE)).collect();
        Some([v[0]?, v[1]?, v[2]?])
    }
}
