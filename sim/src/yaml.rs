//! The YAML plumbing of the world and scenario files: a located node tree built from the
//! parser's events within caps on the node count (alias copies included) and the nesting depth,
//! and "did you mean ...?" suggestions.

use std::collections::HashMap;

/// A YAML node with its 1-based line and column.
#[derive(Debug, Clone)]
pub(crate) struct Node {
    pub(crate) kind: Kind,
    pub(crate) line: usize,
    pub(crate) col: usize,
}

#[derive(Debug, Clone)]
pub(crate) enum Kind {
    /// A scalar; `plain` unless quoted, tagged or a block scalar.
    Scalar {
        value: String,
        plain: bool,
    },
    Seq(Vec<Node>),
    Map(Vec<(Node, Node)>),
}

/// An error at a node: where, what, and optionally what was expected and a hint.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct NodeError {
    pub(crate) line: usize,
    pub(crate) col: usize,
    pub(crate) message: String,
    pub(crate) expected: Option<String>,
    pub(crate) hint: Option<String>,
}

impl NodeError {
    pub(crate) fn new(line: usize, col: usize, message: impl Into<String>) -> Self {
        NodeError { line, col, message: message.into(), expected: None, hint: None }
    }

    pub(crate) fn expected(mut self, e: impl Into<String>) -> Self {
        self.expected = Some(e.into());
        self
    }

    pub(crate) fn hint(mut self, h: Option<String>) -> Self {
        self.hint = h;
        self
    }
}

impl Node {
    /// An error located at this node.
    pub(crate) fn error(&self, message: impl Into<String>) -> NodeError {
        NodeError::new(self.line, self.col, message)
    }

    pub(crate) fn size(&self) -> usize {
        1 + match &self.kind {
            Kind::Scalar { .. } => 0,
            Kind::Seq(items) => items.iter().map(Node::size).sum(),
            Kind::Map(entries) => entries.iter().map(|(k, v)| k.size() + v.size()).sum(),
        }
    }

    /// The node for a message: a scalar quoted (at most 40 characters), or "a list", "a mapping".
    pub(crate) fn describe(&self) -> String {
        match &self.kind {
            Kind::Scalar { value, .. } => {
                let short: String = value.chars().take(40).collect();
                if short.len() < value.len() {
                    format!("`{short}...`")
                } else {
                    format!("`{short}`")
                }
            }
            Kind::Seq(_) => "a list".into(),
            Kind::Map(_) => "a mapping".into(),
        }
    }

    pub(crate) fn is_null(&self) -> bool {
        matches!(&self.kind, Kind::Scalar { value, plain: true } if matches!(value.as_str(), "" | "~" | "null" | "Null" | "NULL"))
    }

    /// The text of a plain or quoted scalar (a key's name).
    pub(crate) fn text(&self) -> Option<&str> {
        match &self.kind {
            Kind::Scalar { value, .. } => Some(value),
            _ => None,
        }
    }
}

/// The caps of a parse, and where block mappings are located.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Caps {
    /// At most this many nodes, counting every node that an alias copies.
    pub(crate) nodes: usize,
    /// At most this deep a nesting of lists and mappings.
    pub(crate) depth: usize,
    /// Locate a block mapping at its first key (the parser marks it at the first `:`).
    pub(crate) block_maps_at_first_key: bool,
    /// Parse every document (`false`: the parser stops after the first, and the text after it
    /// is not read).
    pub(crate) all_documents: bool,
}

/// Builds the [`Node`] tree from the parser's events, with the caps on nodes and depth.
struct Builder {
    caps: Caps,
    stack: Vec<(Node, usize, Option<Node>)>,
    docs: Vec<Node>,
    anchors: HashMap<usize, Node>,
    nodes: usize,
    /// The first cap exceeded, where.
    over: Option<NodeError>,
}

impl Builder {
    fn count(&mut self, n: usize, line: usize, col: usize) -> bool {
        if self.over.is_some() {
            return false;
        }
        self.nodes = self.nodes.saturating_add(n);
        if self.nodes > self.caps.nodes {
            self.over = Some(NodeError::new(
                line,
                col,
                format!("more than {} YAML nodes (with what aliases copy)", self.caps.nodes),
            ));
            self.stack.clear();
            return false;
        }
        true
    }

    fn insert(&mut self, node: Node, anchor: usize) {
        if anchor > 0 {
            self.anchors.insert(anchor, node.clone());
        }
        let at_first_key = self.caps.block_maps_at_first_key;
        match self.stack.last_mut() {
            None => self.docs.push(node),
            Some((parent, _, key)) => match &mut parent.kind {
                Kind::Seq(items) => items.push(node),
                Kind::Map(entries) => match key.take() {
                    None => {
                        // A block mapping is marked at its first `:`; its first key comes before.
                        if at_first_key
                            && entries.is_empty()
                            && (node.line, node.col) < (parent.line, parent.col)
                        {
                            (parent.line, parent.col) = (node.line, node.col);
                        }
                        *key = Some(node);
                    }
                    Some(k) => entries.push((k, node)),
                },
                Kind::Scalar { .. } => {}
            },
        }
    }
}

impl yaml_rust2::parser::MarkedEventReceiver for Builder {
    fn on_event(&mut self, ev: yaml_rust2::parser::Event, mark: yaml_rust2::scanner::Marker) {
        use yaml_rust2::parser::Event;
        let (line, col) = (mark.line().max(1), mark.col() + 1);
        match ev {
            Event::MappingStart(anchor, _) | Event::SequenceStart(anchor, _) => {
                if !self.count(1, line, col) {
                    return;
                }
                if self.stack.len() >= self.caps.depth {
                    self.over = Some(NodeError::new(
                        line,
                        col,
                        format!("lists and mappings nested deeper than {}", self.caps.depth),
                    ));
                    self.stack.clear();
                    return;
                }
                let kind = if matches!(ev, Event::MappingStart(..)) {
                    Kind::Map(Vec::new())
                } else {
                    Kind::Seq(Vec::new())
                };
                self.stack.push((Node { kind, line, col }, anchor, None));
            }
            Event::MappingEnd | Event::SequenceEnd => {
                if self.over.is_some() {
                    return;
                }
                if let Some((node, anchor, _)) = self.stack.pop() {
                    self.insert(node, anchor);
                }
            }
            Event::Scalar(value, style, anchor, tag) => {
                if !self.count(1, line, col) {
                    return;
                }
                let plain = style == yaml_rust2::scanner::TScalarStyle::Plain && tag.is_none();
                self.insert(Node { kind: Kind::Scalar { value, plain }, line, col }, anchor);
            }
            Event::Alias(id) => {
                if self.over.is_some() {
                    return;
                }
                let size = self.anchors.get(&id).map(Node::size);
                let copy = match size {
                    Some(size) => {
                        if !self.count(size, line, col) {
                            return;
                        }
                        let Some(mut n) = self.anchors.get(&id).cloned() else { return };
                        (n.line, n.col) = (line, col);
                        n
                    }
                    None => Node { kind: Kind::Scalar { value: String::new(), plain: true }, line, col },
                };
                self.insert(copy, 0);
            }
            Event::Nothing
            | Event::StreamStart
            | Event::StreamEnd
            | Event::DocumentStart
            | Event::DocumentEnd => {}
        }
    }
}

/// Parses YAML text into its documents' trees, within `caps`.
pub(crate) fn parse(text: &str, caps: Caps) -> Result<Vec<Node>, NodeError> {
    let mut b =
        Builder { caps, stack: Vec::new(), docs: Vec::new(), anchors: HashMap::new(), nodes: 0, over: None };
    let mut parser = yaml_rust2::parser::Parser::new_from_str(text);
    parser.load(&mut b, caps.all_documents).map_err(|e| {
        let m = e.marker();
        NodeError::new(m.line().max(1), m.col() + 1, e.info())
    })?;
    match b.over {
        Some(e) => Err(e),
        None => Ok(b.docs),
    }
}

/// Where the first byte that is not UTF-8 is: `(line, column, byte offset)`, 1-based line and
/// column.
pub(crate) fn utf8_error_at(e: &std::string::FromUtf8Error) -> (usize, usize, usize) {
    let at = e.utf8_error().valid_up_to();
    let good = &e.as_bytes()[..at];
    let line = 1 + good.iter().filter(|&&b| b == b'\n').count();
    let col = 1 + good.iter().rev().take_while(|&&b| b != b'\n').count();
    (line, col, at)
}

/// Optimal-string-alignment distance (Levenshtein plus adjacent transpositions), on characters.
fn edit_distance(a: &[char], b: &[char]) -> usize {
    let (n, m) = (a.len(), b.len());
    let mut d = vec![vec![0usize; m + 1]; n + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, v) in d[0].iter_mut().enumerate() {
        *v = j;
    }
    for i in 1..=n {
        for j in 1..=m {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut v = (d[i - 1][j] + 1).min(d[i][j - 1] + 1).min(d[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                v = v.min(d[i - 2][j - 2] + 1);
            }
            d[i][j] = v;
        }
    }
    d[n][m]
}

/// Tie-breaker between equally distant candidates of the same length: how far apart the
/// differing characters are (`arm_8_joint` is closer to `arm_7_joint` than to `arm_1_joint`).
fn char_gap(a: &str, b: &str) -> u32 {
    if a.chars().count() != b.chars().count() {
        return u32::MAX;
    }
    a.chars().zip(b.chars()).map(|(x, y)| (x as u32).abs_diff(y as u32)).sum()
}

/// Words (and candidates) longer than this get no suggestion: edit distance is quadratic.
const MAX_SUGGESTED: usize = 200;

/// The candidate closest to `word` within a third of its length (at least 1), if any: the
/// same measure as the spec's suggestions (case-insensitive equality first, then the
/// optimal-string-alignment distance; ties to the closer characters, then the earlier one).
pub(crate) fn did_you_mean<'a, I>(word: &str, candidates: I) -> Option<&'a str>
where
    I: IntoIterator<Item = &'a str>,
{
    let w: Vec<char> = word.chars().collect();
    if w.len() > MAX_SUGGESTED {
        return None;
    }
    let threshold = (w.len() / 3).max(1);
    let lower = word.to_lowercase();
    let mut best: Option<(usize, u32, &'a str)> = None;
    for c in candidates {
        let len = c.chars().count();
        if c == word || len.abs_diff(w.len()) > threshold {
            continue;
        }
        let d = if c.to_lowercase() == lower { 0 } else { edit_distance(&w, &c.chars().collect::<Vec<_>>()) };
        // A match must keep something of the word (`c` does not suggest `a`).
        if d <= threshold && d < w.len() {
            let gap = char_gap(word, c);
            if best.is_none_or(|(bd, bg, _)| (d, gap) < (bd, bg)) {
                best = Some((d, gap, c));
            }
        }
    }
    best.map(|b| b.2)
}

/// `did you mean `x`?` for the closest candidate, if any.
pub(crate) fn hint<'a, I>(word: &str, candidates: I) -> Option<String>
where
    I: IntoIterator<Item = &'a str>,
{
    did_you_mean(word, candidates).map(|c| format!("did you mean `{c}`?"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggestions() {
        let keys = ["tolerance", "hold", "position", "orientation"];
        assert_eq!(did_you_mean("tolerence", keys), Some("tolerance"));
        assert_eq!(did_you_mean("Hold", keys), Some("hold"));
        assert_eq!(did_you_mean("speed", keys), None);
        assert_eq!(did_you_mean("x", ["y"]), None);
        assert_eq!(hint("postion", keys).as_deref(), Some("did you mean `position`?"));
        assert_eq!(did_you_mean(&"a".repeat(300), ["a"]), None);
        assert_eq!(did_you_mean("arm_8_joint", ["arm_1_joint", "arm_7_joint"]), Some("arm_7_joint"));
    }

    #[test]
    fn block_maps_at_their_first_key() {
        let caps = Caps { nodes: 100, depth: 8, block_maps_at_first_key: true, all_documents: true };
        let docs = parse("a: 1\nb:\n  c: 2\n", caps).unwrap();
        assert_eq!((docs[0].line, docs[0].col), (1, 1));
        let Kind::Map(e) = &docs[0].kind else { panic!() };
        assert_eq!((e[1].1.line, e[1].1.col), (3, 3));
        let docs = parse("a: 1\n", Caps { block_maps_at_first_key: false, ..caps }).unwrap();
        assert_eq!((docs[0].line, docs[0].col), (1, 2));
        assert_eq!(parse("a: 1\n---\nb: 2\n", caps).unwrap().len(), 2);
        assert_eq!(parse("a: 1\n---\nb: 2\n", Caps { all_documents: false, ..caps }).unwrap().len(), 1);
    }
}
