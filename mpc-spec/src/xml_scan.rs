//! A small, non-recursive XML scanner run over a URDF before `urdf-rs` sees it.
//!
//! `urdf-rs` parses with recursive code (its XML tree is printed and deserialized again), so a
//! deeply nested file overflows the stack and aborts the process, which `catch_unwind` cannot
//! stop. This scanner walks the text once with an explicit stack: it rejects nesting deeper than
//! [`MAX_DEPTH`], unbalanced tags, unterminated constructs and a second root element, each at
//! its line and column, and it records every element with its attributes and parent so that
//! diagnostics can point at the element they are about (the kinematic `<joint>`, a direct child
//! of `<robot>`, not a `<ros2_control>` entry of the same name).

use std::collections::HashSet;
use std::ops::Range;

/// The deepest element nesting accepted (`<robot>` is depth 1). URDFs nest about 6 levels
/// (`robot/link/visual/geometry/mesh`), Gazebo plugins a few more.
pub(crate) const MAX_DEPTH: usize = 64;

/// From this many attributes on, a start tag's attribute names are checked for repeats with a
/// set rather than by comparing each with all before it.
const MANY_ATTRS: usize = 16;

/// One attribute of an element: byte ranges into the text.
#[derive(Debug, Clone)]
pub(crate) struct Attr {
    /// The attribute's name.
    pub name: Range<usize>,
    /// The raw value, without the quotes (entities are not expanded).
    pub value: Range<usize>,
}

/// One element (start tag) of the document.
#[derive(Debug, Clone)]
pub(crate) struct Element {
    /// The tag name.
    pub name: Range<usize>,
    /// Byte offset of the `<`.
    pub start: usize,
    /// The parent element's index, `None` for the root.
    pub parent: Option<usize>,
    /// The attributes, in order.
    pub attrs: Vec<Attr>,
}

/// A scanned document: its elements in document order (the root first).
#[derive(Debug, Clone, Default)]
pub(crate) struct Scan {
    /// Every element, in document order.
    pub elements: Vec<Element>,
    /// The lines of the text, to locate offsets.
    pub lines: Lines,
}

/// Bytes between two character counts kept for a text that is not ASCII.
const MARK: usize = 4096;

/// The line starts and character counts of a text, so that the line and column of a byte offset
/// cost O(log lines + [`MARK`]), whatever the length of the line: a URDF on a single 11 MB line
/// with an error per link would otherwise count the line's characters once per error.
#[derive(Debug, Clone, Default)]
pub(crate) struct Lines {
    /// Byte offset of the start of each line.
    starts: Vec<usize>,
    /// For a text that is not ASCII, the number of characters before the char boundary at or
    /// below byte `k * MARK`, for every `k`; empty for an ASCII text (characters are bytes).
    marks: Vec<usize>,
}

impl Lines {
    /// The lines of `text` (the queries must be given the same text).
    pub fn new(text: &str) -> Lines {
        let starts = line_starts(text);
        let mut marks = Vec::new();
        if !text.is_ascii() {
            let (mut from, mut count) = (0, 0);
            for k in 0..=text.len() / MARK {
                let to = floor_char_boundary(text, k * MARK);
                count += text[from..to].chars().count();
                marks.push(count);
                from = to;
            }
        }
        Lines { starts, marks }
    }

    /// Characters of `text` before byte `at`, a char boundary.
    fn chars_before(&self, text: &str, at: usize) -> usize {
        if self.marks.is_empty() {
            return at;
        }
        let k = at / MARK;
        self.marks[k] + text[floor_char_boundary(text, k * MARK)..at].chars().count()
    }

    /// 1-based line and column (in characters) of byte offset `at`: [`line_col`]'s.
    pub fn line_col(&self, text: &str, at: usize) -> (usize, usize) {
        let at = floor_char_boundary(text, at.min(text.len()));
        let line = self.starts.partition_point(|&s| s <= at).max(1);
        let column = self.chars_before(text, at) - self.chars_before(text, self.starts[line - 1]) + 1;
        (line, column)
    }

    /// Byte offset of the start of 1-based `line`.
    pub fn start(&self, line: usize) -> Option<usize> {
        self.starts.get(line.checked_sub(1)?).copied()
    }

    /// The text of 1-based `line`, without its `\n` (a `\r` before it is kept).
    pub fn line<'t>(&self, text: &'t str, line: usize) -> Option<&'t str> {
        let start = self.start(line)?;
        let end = self.starts.get(line).map_or(text.len(), |&s| s - 1);
        text.get(start..end)
    }
}

/// Why the text is not a document the URDF parser may be given: a message, and the byte range
/// it is about.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct ScanError {
    /// What is wrong.
    pub message: String,
    /// The offending bytes.
    pub span: Range<usize>,
}

/// Byte offsets of the starts of the lines of `text`.
pub(crate) fn line_starts(text: &str) -> Vec<usize> {
    std::iter::once(0).chain(text.match_indices('\n').map(|(i, _)| i + 1)).collect()
}

/// 1-based line and column (in characters) of byte offset `at`, given the line starts.
pub(crate) fn line_col(text: &str, starts: &[usize], at: usize) -> (usize, usize) {
    let at = floor_char_boundary(text, at.min(text.len()));
    let line = starts.partition_point(|&s| s <= at).max(1);
    let column = text[starts[line - 1]..at].chars().count() + 1;
    (line, column)
}

pub(crate) fn floor_char_boundary(text: &str, mut at: usize) -> usize {
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    at
}

impl Scan {
    /// The text of a range.
    pub fn str<'t>(&self, text: &'t str, r: &Range<usize>) -> &'t str {
        &text[r.clone()]
    }

    /// 1-based line and column of a byte offset.
    pub fn line_col(&self, text: &str, at: usize) -> (usize, usize) {
        self.lines.line_col(text, at)
    }

    /// The value of attribute `name` of element `e`, with its range.
    pub fn attr<'t>(&self, text: &'t str, e: usize, name: &str) -> Option<(&'t str, Range<usize>)> {
        self.elements[e]
            .attrs
            .iter()
            .find(|a| &text[a.name.clone()] == name)
            .map(|a| (&text[a.value.clone()], a.value.clone()))
    }

    /// The range of the whole `name="value"` attribute of element `e`.
    pub fn attr_span(&self, e: usize, text: &str, name: &str) -> Option<Range<usize>> {
        self.elements[e]
            .attrs
            .iter()
            .find(|a| &text[a.name.clone()] == name)
            .map(|a| a.name.start..(a.value.end + 1).min(text.len()))
    }

    /// The children of element `e` named `name`.
    pub fn children<'s>(
        &'s self,
        text: &'s str,
        e: usize,
        name: &'s str,
    ) -> impl Iterator<Item = usize> + 's {
        // Children come after their parent in document order, and the descendants of `e` are the
        // elements right after it whose parent is `e` or after it: the walk stops at the first
        // element past them, so finding the children of every element costs one pass in all, not
        // one pass of the whole document per element.
        self.elements[e + 1..]
            .iter()
            .enumerate()
            .take_while(move |(_, c)| c.parent.is_some_and(|p| p >= e))
            .filter(move |(_, c)| c.parent == Some(e) && &text[c.name.clone()] == name)
            .map(move |(k, _)| e + 1 + k)
    }

    /// The names of `e` and its ancestors, the root last.
    pub fn path<'t>(&self, text: &'t str, e: usize) -> Vec<&'t str> {
        let mut out = Vec::new();
        let mut at = Some(e);
        while let Some(i) = at {
            out.push(&text[self.elements[i].name.clone()]);
            at = self.elements[i].parent;
        }
        out
    }
}

fn is_space(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\n' | b'\r')
}

fn err<T>(message: impl Into<String>, span: Range<usize>) -> Result<T, ScanError> {
    Err(ScanError { message: message.into(), span })
}

/// Scans `text`. Linear in the text's length, and never recursive.
pub(crate) fn scan(text: &str) -> Result<Scan, ScanError> {
    let mut s =
        Scanner { text, b: text.as_bytes(), elements: Vec::new(), stack: Vec::new(), had_root: false };
    let n = text.len();
    let mut i = if text.starts_with('\u{feff}') { 3 } else { 0 };
    while i < n {
        if s.b[i] != b'<' {
            i = s.text_run(i)?;
            continue;
        }
        let rest = &text[i..];
        i = if rest.starts_with("<!--") {
            s.comment(i)?
        } else if rest.starts_with("<![CDATA[") {
            s.cdata(i)?
        } else if rest.starts_with("<?") {
            s.instruction(i)?
        } else if rest.starts_with("<!") {
            s.declaration(i)?
        } else if rest.starts_with("</") {
            s.end_tag(i)?
        } else {
            s.start_tag(i)?
        };
    }
    s.finish()
}

/// The state of a [`scan`]: the elements so far, and the stack of those still open.
struct Scanner<'t> {
    text: &'t str,
    b: &'t [u8],
    elements: Vec<Element>,
    stack: Vec<usize>,
    /// A root element has been opened (a second one is an error).
    had_root: bool,
}

impl Scanner<'_> {
    /// The byte offset of the first `pat` at or after `from`.
    fn find(&self, from: usize, pat: &str) -> Option<usize> {
        self.text.get(from..).and_then(|t| t.find(pat)).map(|i| from + i)
    }

    /// Text from `i` to the next `<`: only white space outside the root element.
    fn text_run(&self, i: usize) -> Result<usize, ScanError> {
        let (text, b, n) = (self.text, self.b, self.b.len());
        if self.stack.is_empty() && !is_space(b[i]) {
            let end = text[i..].find(['<', '\n']).map_or(n, |e| i + e);
            return err("text outside the root element", i..end.max(i + 1));
        }
        Ok(i + text[i..].find('<').unwrap_or(n - i))
    }

    /// A comment `<!-- ... -->` at `i`.
    fn comment(&self, i: usize) -> Result<usize, ScanError> {
        let Some(end) = self.find(i + 4, "-->") else { return err("unterminated comment `<!--`", i..i + 4) };
        Ok(end + 3)
    }

    /// A `<![CDATA[ ... ]]>` section at `i`, inside the root element.
    fn cdata(&self, i: usize) -> Result<usize, ScanError> {
        let Some(end) = self.find(i + 9, "]]>") else {
            return err("unterminated `<![CDATA[` section", i..i + 9);
        };
        if self.stack.is_empty() {
            return err("character data outside the root element", i..i + 9);
        }
        Ok(end + 3)
    }

    /// A processing instruction `<? ... ?>` at `i`; the XML declaration's encoding is checked.
    fn instruction(&self, i: usize) -> Result<usize, ScanError> {
        let (text, rest) = (self.text, &self.text[i..]);
        let Some(end) = self.find(i + 2, "?>") else {
            return err("unterminated processing instruction `<?`", i..i + 2);
        };
        // The XML declaration may name an encoding: the text was read as UTF-8, so any other
        // (`encoding="EBCDIC"`) would be decoded wrongly in silence.
        if rest.starts_with("<?xml") && rest.as_bytes().get(5).is_some_and(|&c| is_space(c)) {
            check_encoding(text, i, end)?;
        }
        Ok(end + 2)
    }

    /// A declaration (`<!DOCTYPE ...>`) at `i`, possibly with an internal subset in brackets.
    fn declaration(&self, i: usize) -> Result<usize, ScanError> {
        let (b, n) = (self.b, self.b.len());
        let (mut j, mut brackets, mut quote) = (i + 2, 0usize, None::<u8>);
        loop {
            if j >= n {
                return err("unterminated declaration `<!`", i..i + 2);
            }
            match (quote, b[j]) {
                (Some(q), c) if c == q => quote = None,
                (Some(_), _) => {}
                (None, c @ (b'"' | b'\'')) => quote = Some(c),
                (None, b'[') => brackets += 1,
                (None, b']') => brackets = brackets.saturating_sub(1),
                (None, b'>') if brackets == 0 => break,
                _ => {}
            }
            j += 1;
        }
        Ok(j + 1)
    }

    /// A closing tag `</name>` at `i`: it must close the innermost open element.
    fn end_tag(&mut self, i: usize) -> Result<usize, ScanError> {
        let (text, b, n) = (self.text, self.b, self.b.len());
        let name_start = i + 2;
        let mut j = name_start;
        while j < n && !is_space(b[j]) && b[j] != b'>' {
            j += 1;
        }
        let name = &text[name_start..j];
        while j < n && is_space(b[j]) {
            j += 1;
        }
        if j >= n || b[j] != b'>' {
            return err(format!("unterminated closing tag `</{name}`"), i..j.min(n).max(i + 2));
        }
        let Some(open) = self.stack.pop() else {
            return err(format!("closing tag `</{name}>` without an opening tag"), i..j + 1);
        };
        let elements = &self.elements;
        let open_name = &text[elements[open].name.clone()];
        if open_name != name {
            let (l, c) = line_col(text, &line_starts(&text[..elements[open].start]), elements[open].start);
            return err(
                format!(
                    "elements not properly nested: closing tag `</{name}>` where `<{open_name}>` \
                     (opened at line {l}, column {c}) must be closed"
                ),
                i..j + 1,
            );
        }
        Ok(j + 1)
    }

    /// A start tag at `i`: its name and attributes; the element is recorded, and opened unless
    /// the tag closes itself.
    fn start_tag(&mut self, i: usize) -> Result<usize, ScanError> {
        let (text, b, n) = (self.text, self.b, self.b.len());
        let name_start = i + 1;
        let mut j = name_start;
        while j < n && !is_space(b[j]) && !matches!(b[j], b'>' | b'/' | b'<' | b'=' | b'"' | b'\'') {
            j += 1;
        }
        if j == name_start {
            return err("`<` that starts no element (write `&lt;` in text)", i..i + 1);
        }
        let name = name_start..j;
        let (attrs, self_closing, j) = self.attributes(i, &name, j)?;
        if self.stack.is_empty() && self.had_root {
            return err(
                format!(
                    "a second root element `<{}>`: a URDF holds exactly one `<robot>` element",
                    &text[name.clone()]
                ),
                i..name.end,
            );
        }
        if self.stack.len() >= MAX_DEPTH {
            return err(
                format!("elements nested deeper than {MAX_DEPTH} levels (the URDF nesting limit)"),
                i..name.end,
            );
        }
        self.had_root = true;
        let index = self.elements.len();
        self.elements.push(Element { name, start: i, parent: self.stack.last().copied(), attrs });
        if !self_closing {
            self.stack.push(index);
        }
        Ok(j)
    }

    /// The attributes of the start tag at `i` named `name`, from `j` (just past the name) to the
    /// tag's end: the attributes, whether the tag closes itself, and the offset past it.
    fn attributes(
        &self,
        i: usize,
        name: &Range<usize>,
        mut j: usize,
    ) -> Result<(Vec<Attr>, bool, usize), ScanError> {
        let (text, b, n) = (self.text, self.b, self.b.len());
        let mut attrs = Vec::new();
        let mut names: HashSet<&str> = HashSet::new();
        let self_closing;
        loop {
            while j < n && is_space(b[j]) {
                j += 1;
            }
            if j >= n {
                return err(format!("unterminated start tag `<{}`", &text[name.clone()]), i..name.end);
            }
            if b[j] == b'>' {
                self_closing = false;
                j += 1;
                break;
            }
            if text[j..].starts_with("/>") {
                self_closing = true;
                j += 2;
                break;
            }
            let an_start = j;
            while j < n && !is_space(b[j]) && !matches!(b[j], b'=' | b'>' | b'/' | b'<' | b'"' | b'\'') {
                j += 1;
            }
            if j == an_start {
                return err(
                    format!("unexpected `{}` in the start tag `<{}`", char_at(text, j), &text[name.clone()]),
                    j..j + 1,
                );
            }
            let an = an_start..j;
            while j < n && is_space(b[j]) {
                j += 1;
            }
            if j >= n || b[j] != b'=' {
                return err(format!("attribute `{}` without a value", &text[an.clone()]), an);
            }
            j += 1;
            while j < n && is_space(b[j]) {
                j += 1;
            }
            let q = b.get(j).copied().filter(|c| *c == b'"' || *c == b'\'');
            let Some(q) = q else {
                return err(format!("the value of attribute `{}` is not quoted", &text[an.clone()]), an);
            };
            let v_start = j + 1;
            let Some(v_end) = text[v_start..].find(q as char).map(|e| v_start + e) else {
                return err(format!("unterminated value of attribute `{}`", &text[an.clone()]), an);
            };
            if text[v_start..v_end].contains('<') {
                return err(format!("`<` in the value of attribute `{}`", &text[an.clone()]), an);
            }
            // A set once the tag has many attributes: comparing each with all before it is
            // quadratic in a hostile tag of a million attributes.
            let twice = if attrs.len() < MANY_ATTRS {
                attrs.iter().any(|a: &Attr| text[a.name.clone()] == text[an.clone()])
            } else {
                if names.is_empty() {
                    names.extend(attrs.iter().map(|a: &Attr| &text[a.name.clone()]));
                }
                !names.insert(&text[an.clone()])
            };
            if twice {
                return err(format!("attribute `{}` given twice", &text[an.clone()]), an);
            }
            attrs.push(Attr { name: an, value: v_start..v_end });
            j = v_end + 1;
        }
        Ok((attrs, self_closing, j))
    }

    /// The end of the text: every element closed, and one root.
    fn finish(self) -> Result<Scan, ScanError> {
        let text = self.text;
        if let Some(&open) = self.stack.last() {
            let e = &self.elements[open];
            return err(
                format!("element `<{}>` is never closed", &text[e.name.clone()]),
                e.start..e.name.end,
            );
        }
        if self.elements.is_empty() {
            return err("no root element: a URDF holds one `<robot>` element", 0..text.len().min(1));
        }
        Ok(Scan { elements: self.elements, lines: Lines::new(text) })
    }
}

/// The `encoding` pseudo-attribute of the XML declaration `text[start..end]`, if any, must name
/// UTF-8 (or its subset US-ASCII).
fn check_encoding(text: &str, start: usize, end: usize) -> Result<(), ScanError> {
    let decl = &text[start..end];
    let Some(at) = decl.find("encoding") else { return Ok(()) };
    let after = decl[at + 8..].trim_start();
    let Some(after) = after.strip_prefix('=') else { return Ok(()) };
    let after = after.trim_start();
    let Some(q) = after.chars().next().filter(|c| *c == '"' || *c == '\'') else { return Ok(()) };
    let value = after[1..].split(q).next().unwrap_or("");
    let ok = ["utf-8", "utf8", "us-ascii", "ascii"].contains(&value.to_ascii_lowercase().as_str());
    if ok {
        return Ok(());
    }
    let span = start + at..start + at + 8;
    err(format!("the XML declaration names encoding `{value}`: only UTF-8 URDFs are read (convert the file with iconv, and write encoding=\"UTF-8\")"), span)
}

fn char_at(text: &str, at: usize) -> char {
    text[at..].chars().next().unwrap_or(' ')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scans_elements() {
        let text = "<?xml version=\"1.0\"?>\n<!-- c -->\n<robot name=\"r\">\n  <link name='a'/>\n  <joint name=\"j\" type=\"fixed\"><parent link=\"a\"/></joint>\n</robot>\n";
        let s = scan(text).expect("scan");
        assert_eq!(s.elements.len(), 4);
        assert_eq!(s.path(text, 3), ["parent", "joint", "robot"]);
        assert_eq!(s.attr(text, 1, "name").map(|a| a.0), Some("a"));
        assert_eq!(s.line_col(text, s.elements[2].start), (5, 3));
    }

    #[test]
    fn rejects() {
        let cases = [
            ("<robot><link></robot>", "not properly nested", 14),
            ("<robot></robot> <robot></robot>", "second root", 17),
            ("<robot><link name=\"a></robot>", "unterminated value", 14),
            ("<robot>", "never closed", 1),
            ("", "no root", 1),
            ("x<robot/>", "outside the root", 1),
        ];
        for (text, what, col) in cases {
            let e = scan(text).expect_err(text);
            assert!(e.message.contains(what), "{text}: {e:?}");
            let (_, c) = line_col(text, &line_starts(text), e.span.start);
            assert_eq!(c, col, "{text}: {e:?}");
        }
        let deep = "<a>".repeat(MAX_DEPTH + 1) + &"</a>".repeat(MAX_DEPTH + 1);
        assert!(scan(&deep).expect_err("deep").message.contains("nested deeper"));
        let ok = "<a>".repeat(MAX_DEPTH) + &"</a>".repeat(MAX_DEPTH);
        assert!(scan(&ok).is_ok());
    }

    /// `Lines` gives what counting from the line start gives, on ASCII and non-ASCII text, with
    /// lines shorter and longer than the distance between its marks.
    #[test]
    fn lines_agree_with_counting() {
        let long = format!("<a b=\"{}\"/>\n<c é='ü'/>\r\n\n{}", "xé€".repeat(3000), "ab".repeat(5000));
        for text in ["", "a", "a\n", "a\nbc\n\nd", "é\nü€x\n", long.as_str()] {
            let lines = Lines::new(text);
            let starts = line_starts(text);
            for at in 0..=text.len() + 2 {
                assert_eq!(lines.line_col(text, at), line_col(text, &starts, at), "{at}");
            }
            for (i, l) in text.split('\n').enumerate() {
                assert_eq!(lines.line(text, i + 1), Some(l));
            }
            assert_eq!(lines.line(text, starts.len() + 1), None);
        }
    }

    /// The children of an element are found among its descendants only.
    #[test]
    fn children_of_nested_elements() {
        let text = "<r><j><p/><x><p/></x><p/></j><p/><j><p/></j></r>";
        let s = scan(text).expect("scan");
        let kids = |e: usize| s.children(text, e, "p").collect::<Vec<_>>();
        // r0 { j1 { p2, x3 { p4 }, p5 }, p6, j7 { p8 } }
        assert_eq!(kids(0), [6]);
        assert_eq!(kids(1), [2, 5]);
        assert_eq!(kids(3), [4]);
        assert_eq!(kids(7), [8]);
        assert_eq!(kids(8), Vec::<usize>::new());
    }

    /// A repeated attribute is found past the count where the set takes over.
    #[test]
    fn repeated_attributes_in_a_long_tag() {
        for n in [3, MANY_ATTRS - 1, MANY_ATTRS, MANY_ATTRS + 5] {
            let attrs: String = (0..n).map(|i| format!(" a{i}=\"\"")).collect();
            assert!(scan(&format!("<r{attrs}/>")).is_ok());
            for dup in [0, n - 1] {
                let text = format!("<r{attrs} a{dup}='x'/>");
                let e = scan(&text).expect_err("twice");
                assert_eq!(e.message, format!("attribute `a{dup}` given twice"));
                assert_eq!(&text[e.span], format!("a{dup}"));
            }
        }
    }
}
