//! The only module that touches `yaml-rust2`: it turns YAML text into a tree of [`Node`]s that
//! carry their location (line, column, underline width) and their YAML path
//! (`joints.list[3].max_velocity`). Everything else works on that tree, so the YAML parser can be
//! swapped by rewriting this module alone.
//!
//! The tree keeps every map entry in source order, duplicates included (the decoder reports
//! them), and does not interpret scalars beyond the YAML 1.2 core schema ([`Node::scalar`]).

use std::collections::HashMap;

use yaml_rust2::parser::{Event, MarkedEventReceiver, Parser};
use yaml_rust2::scanner::{Marker, TScalarStyle};

use crate::source::Lines;

/// Where a node sits in the source: 1-based line and column (in characters) and how many
/// characters of that line to underline.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Span {
    pub line: usize,
    pub column: usize,
    pub width: usize,
}

/// A YAML node with its location and path.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Node {
    pub kind: NodeKind,
    /// Location of the node itself.
    pub span: Span,
    /// Location of the map key that introduced this node, if it is a map value.
    pub key_span: Option<Span>,
    /// YAML path (`joints.list[3].max_velocity`; empty for the root).
    pub path: String,
}

/// The three shapes of YAML nodes.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum NodeKind {
    /// A mapping; entries in source order (key, value), duplicates kept.
    Map(Vec<(Node, Node)>),
    /// A sequence.
    Seq(Vec<Node>),
    /// A scalar: its text, and whether it was quoted / a block scalar / tagged `!!str`
    /// (then it is always a string).
    Scalar { value: String, quoted: bool },
}

/// A scalar interpreted with the YAML 1.2 core schema.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Scalar<'a> {
    Null,
    Bool(bool),
    Int(i64),
    Float(f64),
    Str(&'a str),
}

/// A syntax error: message and 1-based location.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct SyntaxError {
    pub message: String,
    pub line: usize,
    pub column: usize,
}

impl Node {
    /// The entries if this is a map.
    pub fn as_map(&self) -> Option<&[(Node, Node)]> {
        match &self.kind {
            NodeKind::Map(entries) => Some(entries),
            _ => None,
        }
    }

    /// The items if this is a sequence.
    pub fn as_seq(&self) -> Option<&[Node]> {
        match &self.kind {
            NodeKind::Seq(items) => Some(items),
            _ => None,
        }
    }

    /// The scalar interpreted with the core schema, if this is a scalar.
    pub fn scalar(&self) -> Option<Scalar<'_>> {
        match &self.kind {
            NodeKind::Scalar { value, quoted: true } => Some(Scalar::Str(value)),
            NodeKind::Scalar { value, quoted: false } => Some(classify(value)),
            _ => None,
        }
    }

    /// The raw text if this is a scalar (whatever its type).
    pub fn text(&self) -> Option<&str> {
        match &self.kind {
            NodeKind::Scalar { value, .. } => Some(value),
            _ => None,
        }
    }

    /// How this node reads in a message: "a map", "a list", "the string `abc`", "null", ...
    pub fn describe(&self) -> String {
        match &self.kind {
            NodeKind::Map(_) => "a map".into(),
            NodeKind::Seq(_) => "a list".into(),
            NodeKind::Scalar { value, .. } => match self.scalar() {
                Some(Scalar::Null) => "nothing (null)".into(),
                Some(Scalar::Bool(b)) => format!("the boolean `{b}`"),
                Some(Scalar::Int(_)) => format!("the integer `{value}`"),
                Some(Scalar::Float(_)) => format!("the number `{value}`"),
                _ => format!("the string `{}`", shorten(value)),
            },
        }
    }
}

fn shorten(s: &str) -> String {
    let one_line = s.lines().next().unwrap_or("");
    if one_line.chars().count() > 40 || one_line.len() != s.trim_end().len() {
        let cut: String = one_line.chars().take(40).collect();
        format!("{cut}...")
    } else {
        s.to_string()
    }
}

/// Core-schema interpretation of a plain scalar.
fn classify(v: &str) -> Scalar<'_> {
    match v {
        "" | "~" | "null" | "Null" | "NULL" => return Scalar::Null,
        "true" | "True" | "TRUE" => return Scalar::Bool(true),
        "false" | "False" | "FALSE" => return Scalar::Bool(false),
        _ => {}
    }
    let (sign, rest) = match v.as_bytes()[0] {
        b'-' => (-1.0, &v[1..]),
        b'+' => (1.0, &v[1..]),
        _ => (1.0, v),
    };
    if let Some(hex) = rest.strip_prefix("0x") {
        if let Ok(i) = i64::from_str_radix(hex, 16) {
            return Scalar::Int(if sign < 0.0 { -i } else { i });
        }
    }
    if let Some(oct) = rest.strip_prefix("0o") {
        if let Ok(i) = i64::from_str_radix(oct, 8) {
            return Scalar::Int(if sign < 0.0 { -i } else { i });
        }
    }
    if !rest.is_empty() && rest.bytes().all(|b| b.is_ascii_digit()) {
        if let Ok(i) = v.parse::<i64>() {
            return Scalar::Int(i);
        }
        if let Ok(f) = v.parse::<f64>() {
            return Scalar::Float(f);
        }
    }
    match rest {
        ".inf" | ".Inf" | ".INF" => return Scalar::Float(sign * f64::INFINITY),
        ".nan" | ".NaN" | ".NAN" if sign > 0.0 && !v.starts_with('+') => return Scalar::Float(f64::NAN),
        _ => {}
    }
    let numeric = rest.bytes().all(|b| b.is_ascii_digit() || matches!(b, b'.' | b'e' | b'E' | b'+' | b'-'))
        && rest.bytes().next().is_some_and(|b| b.is_ascii_digit() || b == b'.')
        && rest.bytes().any(|b| b.is_ascii_digit());
    if numeric {
        if let Ok(f) = v.parse::<f64>() {
            return Scalar::Float(f);
        }
    }
    Scalar::Str(v)
}

/// Parses YAML text into its documents (an empty stream gives none).
///
/// Nesting deeper than [`MAX_DEPTH`] and more than [`MAX_NODES`] nodes are syntax errors (at the
/// node that crosses the cap), so that no input builds an unbounded tree.
pub(crate) fn parse(source: &str) -> Result<Vec<Node>, SyntaxError> {
    let lines = Lines::new(source);
    let mut builder = Builder {
        lines: &lines,
        stack: Vec::new(),
        docs: Vec::new(),
        anchors: HashMap::new(),
        expanded: 0,
        nodes: 0,
        failed: None,
    };
    let mut parser = Parser::new_from_str(source);
    parser.load(&mut builder, true).map_err(|e| {
        let m = e.marker();
        SyntaxError { message: e.info().to_string(), line: m.line().max(1), column: m.col() + 1 }
    })?;
    if let Some(e) = builder.failed {
        return Err(e);
    }
    if builder.expanded > MAX_EXPANDED {
        return Err(SyntaxError {
            message: format!("aliases expand to more than {MAX_EXPANDED} nodes"),
            line: 1,
            column: 1,
        });
    }
    Ok(builder.docs)
}

struct Frame {
    /// Start of the collection (for a block map: its first key), width to the end of that line.
    span: Span,
    anchor: usize,
    path: String,
    key_span: Option<Span>,
    /// Whether this is a flow collection (`{...}` / `[...]`).
    flow: bool,
    kind: FrameKind,
}

enum FrameKind {
    Map { entries: Vec<(Node, Node)>, key: Option<Node> },
    Seq { items: Vec<Node> },
}

struct Builder<'s> {
    lines: &'s Lines<'s>,
    stack: Vec<Frame>,
    docs: Vec<Node>,
    anchors: HashMap<usize, (Node, usize)>,
    /// Nodes copied by alias expansion so far (bounded against "billion laughs" inputs).
    expanded: usize,
    /// Nodes of the source so far (scalars, maps, lists, aliases).
    nodes: usize,
    /// The first cap crossed: the tree is no longer built.
    failed: Option<SyntaxError>,
}

/// At most this many nodes are copied by aliases.
const MAX_EXPANDED: usize = 100_000;
/// At most this many nodes in a spec (the reference specs have fewer than 500).
pub(crate) const MAX_NODES: usize = 100_000;
/// At most this many nested maps and lists (the reference specs nest 4 deep). Deeper trees are
/// refused before they are built: dropping or walking a tree recurses once per level.
pub(crate) const MAX_DEPTH: usize = 64;

/// Number of nodes in a tree.
fn size(node: &Node) -> usize {
    1 + match &node.kind {
        NodeKind::Map(entries) => entries.iter().map(|(k, v)| size(k) + size(v)).sum(),
        NodeKind::Seq(items) => items.iter().map(size).sum(),
        NodeKind::Scalar { .. } => 0,
    }
}

fn join(path: &str, name: &str) -> String {
    if path.is_empty() {
        name.to_string()
    } else {
        format!("{path}.{name}")
    }
}

/// Where the next node goes in the top frame.
struct Slot {
    path: String,
    key_span: Option<Span>,
    /// The node will be a map key.
    is_key: bool,
}

impl Builder<'_> {
    fn slot(&self) -> Slot {
        match self.stack.last() {
            None => Slot { path: String::new(), key_span: None, is_key: false },
            Some(frame) => match &frame.kind {
                FrameKind::Seq { items } => {
                    Slot { path: format!("{}[{}]", frame.path, items.len()), key_span: None, is_key: false }
                }
                FrameKind::Map { key: None, .. } => {
                    Slot { path: frame.path.clone(), key_span: None, is_key: true }
                }
                FrameKind::Map { key: Some(key), .. } => {
                    let name = key.text().unwrap_or("?");
                    Slot { path: join(&frame.path, name), key_span: Some(key.span), is_key: false }
                }
            },
        }
    }

    /// The span of something starting at `m` and `chars` characters long (clipped to its line);
    /// `None` spans the rest of the line.
    /// Work per call: O(1) for the rest of a line, O(`chars`) otherwise (see [`Lines`]).
    fn span(&self, m: Marker, chars: Option<usize>) -> Span {
        let line = m.line().max(1);
        let column = m.col() + 1;
        let width = match chars {
            Some(w) => w.min(self.lines.chars(line).saturating_sub(m.col())),
            None => self.lines.rest_width(line, m.col()),
        };
        Span { line, column, width: width.max(1) }
    }

    fn rest_span(&self, line: usize, column: usize) -> Span {
        Span { line, column, width: self.lines.rest_width(line, column.saturating_sub(1)).max(1) }
    }

    /// The scalar's width on its line; reads no further than its closing quote.
    fn scalar_width(&self, m: Marker, value: &str, style: TScalarStyle) -> Option<usize> {
        match style {
            TScalarStyle::Plain if !value.contains('\n') => Some(value.chars().count()),
            TScalarStyle::SingleQuoted | TScalarStyle::DoubleQuoted => {
                let mut rest = self.lines.rest(m.line().max(1), m.col()).chars().peekable();
                let q = rest.next()?;
                let mut i = 1;
                while let Some(c) = rest.next() {
                    i += 1;
                    if q == '"' && c == '\\' {
                        rest.next();
                        i += 1;
                        continue;
                    }
                    if c == q {
                        if q == '\'' && rest.peek() == Some(&'\'') {
                            rest.next();
                            i += 1;
                            continue;
                        }
                        return Some(i);
                    }
                }
                None
            }
            _ => None,
        }
    }

    fn push_frame(&mut self, mark: Marker, anchor: usize, kind: FrameKind) {
        let slot = self.slot();
        let flow = self.lines.rest(mark.line().max(1), mark.col()).starts_with(['{', '[']);
        let span = self.span(mark, None);
        let path = if slot.is_key { join(&slot.path, "?") } else { slot.path };
        self.stack.push(Frame { span, anchor, path, key_span: slot.key_span, flow, kind });
    }

    fn pop_frame(&mut self, end: Marker) {
        let Some(frame) = self.stack.pop() else { return };
        let mut span = frame.span;
        if frame.flow && end.line() == span.line && end.col() + 1 >= span.column {
            span.width = end.col() + 2 - span.column;
        }
        let kind = match frame.kind {
            FrameKind::Map { entries, .. } => NodeKind::Map(entries),
            FrameKind::Seq { items } => NodeKind::Seq(items),
        };
        let node = Node { kind, span, key_span: frame.key_span, path: frame.path };
        self.insert(node, frame.anchor);
    }

    fn insert(&mut self, mut node: Node, anchor: usize) {
        if anchor > 0 {
            let n = size(&node);
            self.anchors.insert(anchor, (node.clone(), n));
        }
        let flow_parent = self.stack.last().is_some_and(|f| f.flow);
        let Some(frame) = self.stack.last_mut() else {
            self.docs.push(node);
            return;
        };
        match &mut frame.kind {
            FrameKind::Seq { items } => items.push(node),
            FrameKind::Map { entries, key } => match key.take() {
                None => {
                    if let Some(name) = node.text() {
                        node.path = join(&frame.path, name);
                    }
                    // Block maps are reported to start after their first key: start at the key.
                    if entries.is_empty()
                        && !flow_parent
                        && (node.span.line, node.span.column) < (frame.span.line, frame.span.column)
                    {
                        frame.span.line = node.span.line;
                        frame.span.column = node.span.column;
                        frame.span.width = 0; // fixed below
                    }
                    *key = Some(node);
                }
                Some(k) => {
                    // An empty value (`key:` then a line break) is located by the parser at the
                    // next token: point at its key instead.
                    if let NodeKind::Scalar { value, quoted: false } = &node.kind {
                        if value.is_empty() && (node.span.line != k.span.line || flow_parent) {
                            node.span = k.span;
                        }
                    }
                    entries.push((k, node));
                }
            },
        }
        if let Some(frame) = self.stack.last() {
            if frame.span.width == 0 {
                let s = self.rest_span(frame.span.line, frame.span.column);
                if let Some(frame) = self.stack.last_mut() {
                    frame.span = s;
                }
            }
        }
    }
}

impl Builder<'_> {
    /// Counts a node starting at `mark` and checks the caps; `false` once one is crossed.
    fn admit(&mut self, ev: &Event, mark: Marker) -> bool {
        if self.failed.is_some() {
            return false;
        }
        let opens = matches!(ev, Event::MappingStart(..) | Event::SequenceStart(..));
        let node = opens || matches!(ev, Event::Scalar(..) | Event::Alias(_));
        self.nodes += usize::from(node);
        let message = if opens && self.stack.len() >= MAX_DEPTH {
            format!("maps and lists nest more than {MAX_DEPTH} levels deep")
        } else if self.nodes > MAX_NODES {
            format!("the spec has more than {MAX_NODES} YAML nodes")
        } else {
            return true;
        };
        self.failed = Some(SyntaxError { message, line: mark.line().max(1), column: mark.col() + 1 });
        self.stack.clear();
        false
    }
}

impl MarkedEventReceiver for Builder<'_> {
    fn on_event(&mut self, ev: Event, mark: Marker) {
        if !self.admit(&ev, mark) {
            return;
        }
        match ev {
            Event::MappingStart(anchor, _) => {
                self.push_frame(mark, anchor, FrameKind::Map { entries: Vec::new(), key: None })
            }
            Event::SequenceStart(anchor, _) => {
                self.push_frame(mark, anchor, FrameKind::Seq { items: Vec::new() })
            }
            Event::MappingEnd | Event::SequenceEnd => self.pop_frame(mark),
            Event::Scalar(value, style, anchor, tag) => {
                let slot = self.slot();
                let width = self.scalar_width(mark, &value, style);
                let tagged_str = tag.as_ref().is_some_and(|t| t.suffix == "str");
                let quoted = style != TScalarStyle::Plain || tagged_str;
                let span = self.span(mark, width);
                let node = Node {
                    kind: NodeKind::Scalar { value, quoted },
                    span,
                    key_span: slot.key_span,
                    path: slot.path,
                };
                self.insert(node, anchor);
            }
            Event::Alias(id) => {
                let slot = self.slot();
                let span = self.span(mark, None);
                let copy = match self.anchors.get(&id) {
                    Some((n, size)) if self.expanded + size <= MAX_EXPANDED => {
                        self.expanded += size;
                        Some(n.clone())
                    }
                    Some(_) => {
                        self.expanded = MAX_EXPANDED + 1;
                        None
                    }
                    None => None,
                };
                let mut node = match copy {
                    Some(n) => n,
                    None => Node {
                        kind: NodeKind::Scalar { value: String::new(), quoted: false },
                        span,
                        key_span: None,
                        path: String::new(),
                    },
                };
                // An alias reads `*name`: underline just that.
                let len = self
                    .lines
                    .rest(span.line, span.column - 1)
                    .chars()
                    .take_while(|c| !c.is_whitespace() && !matches!(c, ',' | ']' | '}'))
                    .count();
                node.span = Span { width: len.max(1), ..span };
                node.key_span = slot.key_span;
                let path = if slot.is_key { join(&slot.path, "?") } else { slot.path };
                repath(&mut node, &path);
                self.insert(node, 0);
            }
            Event::Nothing
            | Event::StreamStart
            | Event::StreamEnd
            | Event::DocumentStart
            | Event::DocumentEnd => {}
        }
    }
}

/// Re-roots the paths of a node (an alias copy) at `path`.
fn repath(node: &mut Node, path: &str) {
    node.path = path.to_string();
    match &mut node.kind {
        NodeKind::Map(entries) => {
            for (k, v) in entries {
                let p = join(path, k.text().unwrap_or("?"));
                k.path = p.clone();
                repath(v, &p);
            }
        }
        NodeKind::Seq(items) => {
            for (i, item) in items.iter_mut().enumerate() {
                repath(item, &format!("{path}[{i}]"));
            }
        }
        NodeKind::Scalar { .. } => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc(src: &str) -> Node {
        match parse(src) {
            Ok(mut docs) if docs.len() == 1 => docs.remove(0),
            other => panic!("expected one document, got {other:?}"),
        }
    }

    fn get<'a>(node: &'a Node, key: &str) -> &'a Node {
        node.as_map()
            .and_then(|m| m.iter().find(|(k, _)| k.text() == Some(key)))
            .map(|(_, v)| v)
            .unwrap_or_else(|| panic!("no key {key} in {}", node.path))
    }

    const SRC: &str = "# comment\nrobot: \"ab\"\nbase:\n  type: x   # trailing\n  l: [1, 2.5]\n  m: { a: 1 }\nlist:\n  - a\n  - b: -1e4\n    c: .inf\nempty:\n";

    #[test]
    fn spans_and_paths() {
        let root = doc(SRC);
        assert_eq!(root.path, "");
        assert_eq!((root.span.line, root.span.column), (2, 1));
        let robot = get(&root, "robot");
        assert_eq!(robot.path, "robot");
        assert_eq!(robot.span, Span { line: 2, column: 8, width: 4 });
        assert_eq!(robot.key_span, Some(Span { line: 2, column: 1, width: 5 }));
        assert_eq!(robot.scalar(), Some(Scalar::Str("ab")));
        let base = get(&root, "base");
        assert_eq!(base.path, "base");
        // A block map starts at its first key; the underline stops before the comment.
        assert_eq!(base.span, Span { line: 4, column: 3, width: 7 });
        assert_eq!(base.key_span.map(|s| s.line), Some(3));
        let ty = get(base, "type");
        assert_eq!((ty.path.as_str(), ty.span), ("base.type", Span { line: 4, column: 9, width: 1 }));
        let l = get(base, "l");
        assert_eq!(l.span, Span { line: 5, column: 6, width: 8 });
        let items = l.as_seq().expect("seq");
        assert_eq!(items[1].path, "base.l[1]");
        assert_eq!(items[1].scalar(), Some(Scalar::Float(2.5)));
        assert_eq!(items[0].scalar(), Some(Scalar::Int(1)));
        let m = get(base, "m");
        assert_eq!(m.span, Span { line: 6, column: 6, width: 8 });
        assert_eq!(get(m, "a").path, "base.m.a");
        let list = get(&root, "list");
        let entry = &list.as_seq().expect("seq")[1];
        assert_eq!(entry.path, "list[1]");
        assert_eq!((entry.span.line, entry.span.column), (9, 5));
        let b = get(entry, "b");
        assert_eq!((b.path.as_str(), b.span.line, b.span.column), ("list[1].b", 9, 8));
        assert_eq!(b.scalar(), Some(Scalar::Float(-1e4)));
        let c = get(entry, "c");
        assert_eq!(c.scalar(), Some(Scalar::Float(f64::INFINITY)));
        // An empty value points at its key.
        let empty = get(&root, "empty");
        assert_eq!(empty.scalar(), Some(Scalar::Null));
        assert_eq!((empty.span.line, empty.span.column), (11, 1));
        // Map keys carry the path of their entry.
        let keys: Vec<&str> = root.as_map().expect("map").iter().map(|(k, _)| k.path.as_str()).collect();
        assert_eq!(keys, ["robot", "base", "list", "empty"]);
    }

    #[test]
    fn scalars() {
        let cases: &[(&str, Scalar)] = &[
            ("10", Scalar::Int(10)),
            ("-3", Scalar::Int(-3)),
            ("0x1f", Scalar::Int(31)),
            ("1.0e4", Scalar::Float(1e4)),
            ("1e4", Scalar::Float(1e4)),
            ("-1.5", Scalar::Float(-1.5)),
            (".5", Scalar::Float(0.5)),
            ("-.inf", Scalar::Float(f64::NEG_INFINITY)),
            ("true", Scalar::Bool(true)),
            ("~", Scalar::Null),
            ("inf", Scalar::Str("inf")),
            ("1.2.3", Scalar::Str("1.2.3")),
            ("e5", Scalar::Str("e5")),
            ("arm_1_joint", Scalar::Str("arm_1_joint")),
        ];
        for (text, expected) in cases {
            let root = doc(&format!("k: {text}\n"));
            assert_eq!(get(&root, "k").scalar(), Some(*expected), "{text}");
        }
        let root = doc("k: .nan\nq: '1.0'\ns: !!str 2\n");
        assert!(matches!(get(&root, "k").scalar(), Some(Scalar::Float(f)) if f.is_nan()));
        assert_eq!(get(&root, "q").scalar(), Some(Scalar::Str("1.0")));
        assert_eq!(get(&root, "q").span.width, 5);
        assert_eq!(get(&root, "s").scalar(), Some(Scalar::Str("2")));
    }

    #[test]
    fn duplicates_are_kept_and_aliases_resolved() {
        let root = doc("a: 1\na: 2\nb: &x { c: 3 }\nd: *x\n");
        let entries = root.as_map().expect("map");
        assert_eq!(entries.len(), 4);
        assert_eq!(entries[1].0.span.line, 2);
        let d = get(&root, "d");
        assert_eq!(get(d, "c").path, "d.c");
        assert_eq!(get(d, "c").scalar(), Some(Scalar::Int(3)));
        assert_eq!(d.span, Span { line: 4, column: 4, width: 2 });
        // Exponential alias expansion is cut off.
        let mut bomb = String::from("a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n");
        for i in 1..12 {
            let refs = vec![format!("*a{}", i - 1); 10].join(", ");
            bomb.push_str(&format!("a{i}: &a{i} [{refs}]\n"));
        }
        assert!(parse(&bomb).is_err_and(|e| e.message.contains("aliases")));
    }

    #[test]
    fn syntax_errors_and_documents() {
        let e = parse("a: 1\nb: [1, 2\nc: 3\n").expect_err("unclosed flow sequence");
        assert_eq!((e.line, e.column), (3, 2));
        assert!(!e.message.is_empty());
        assert_eq!(parse("").map(|d| d.len()), Ok(0));
        assert_eq!(parse("# only a comment\n").map(|d| d.len()), Ok(0));
        assert_eq!(parse("a: 1\n---\nb: 2\n").map(|d| d.len()), Ok(2));
    }

    #[test]
    fn describe() {
        let root = doc("m: {}\ns: []\nn:\ni: 3\nf: 2.5\nt: hello\nb: false\n");
        let d: Vec<String> = root.as_map().expect("map").iter().map(|(_, v)| v.describe()).collect();
        assert_eq!(
            d,
            [
                "a map",
                "a list",
                "nothing (null)",
                "the integer `3`",
                "the number `2.5`",
                "the string `hello`",
                "the boolean `false`"
            ]
        );
    }
}
