//! Line lookups into spec text in constant time per query, so that locating N nodes of a file
//! costs O(file + N), whatever the length of its lines.
//!
//! Every YAML event asks for "the text of line L from character column C" (to measure a scalar or
//! underline to the end of the line). Copying the rest of the line per event made a 200 KB flow
//! list cost 16 s (issue 13); here each line is split once, and a long line gets its
//! character-to-byte offsets and its rest-of-line widths computed once, on first use.

use std::cell::OnceCell;

/// Lines at most this many characters long are measured directly (bounded work per query);
/// longer ones get per-character tables.
const SHORT_LINE: usize = 128;

/// The lines of a text, split once.
pub(crate) struct Lines<'s> {
    lines: Vec<Line<'s>>,
}

struct Line<'s> {
    /// The line without its line break (`\n`, and a `\r` before it).
    text: &'s str,
    /// Characters in `text`.
    chars: usize,
    /// Tables of a long non-trivial line, built on first use.
    long: OnceCell<Long>,
}

struct Long {
    /// Byte offset of each character, and `text.len()` at index `chars`.
    byte_of: Vec<u32>,
    /// [`rest_width`] from each character column (index `chars` included).
    rest_width: Vec<u32>,
}

impl<'s> Lines<'s> {
    /// Splits `source` at `\n` (a `\r` before it is dropped).
    pub fn new(source: &'s str) -> Lines<'s> {
        let lines = source
            .split('\n')
            .map(|l| {
                let text = l.strip_suffix('\r').unwrap_or(l);
                let chars = if text.is_ascii() { text.len() } else { text.chars().count() };
                Line { text, chars, long: OnceCell::new() }
            })
            .collect();
        Lines { lines }
    }

    fn get(&self, line: usize) -> Option<&Line<'s>> {
        line.checked_sub(1).and_then(|i| self.lines.get(i))
    }

    /// The text of 1-based `line` (empty past the end).
    pub fn line(&self, line: usize) -> &'s str {
        self.get(line).map_or("", |l| l.text)
    }

    /// The text of 1-based `line`, `None` past the end.
    pub fn text(&self, line: usize) -> Option<&'s str> {
        self.get(line).map(|l| l.text)
    }

    /// Characters of 1-based `line`.
    pub fn chars(&self, line: usize) -> usize {
        self.get(line).map_or(0, |l| l.chars)
    }

    /// Byte offset in `line` of its character column `col` (0-based; clamped to the line's end).
    pub fn byte(&self, line: usize, col: usize) -> usize {
        let Some(l) = self.get(line) else { return 0 };
        let col = col.min(l.chars);
        if l.chars == l.text.len() {
            col // ASCII
        } else if l.chars <= SHORT_LINE {
            l.text.char_indices().nth(col).map_or(l.text.len(), |(b, _)| b)
        } else {
            l.long().byte_of[col] as usize
        }
    }

    /// The text of `line` from character column `col` (0-based) on.
    pub fn rest(&self, line: usize, col: usize) -> &'s str {
        let b = self.byte(line, col);
        &self.line(line)[b..]
    }

    /// Underline width for the rest of `line` from character column `col` (0-based): up to a
    /// trailing comment, trailing blanks trimmed (see [`rest_width`]).
    pub fn rest_width(&self, line: usize, col: usize) -> usize {
        let Some(l) = self.get(line) else { return 0 };
        let col = col.min(l.chars);
        if l.chars <= SHORT_LINE {
            rest_width(self.rest(line, col))
        } else {
            l.long().rest_width[col] as usize
        }
    }
}

impl Line<'_> {
    fn long(&self) -> &Long {
        self.long.get_or_init(|| {
            let chars: Vec<char> = self.text.chars().collect();
            let n = chars.len();
            let mut byte_of: Vec<u32> = self.text.char_indices().map(|(b, _)| b as u32).collect();
            byte_of.push(self.text.len() as u32);
            // cut[c]: the first ` #` at or after c (or n); end[k]: the end of the last
            // non-blank character of chars[..k].
            let mut cut = vec![n; n + 1];
            for c in (0..n).rev() {
                cut[c] = if chars[c] == ' ' && chars.get(c + 1) == Some(&'#') { c } else { cut[c + 1] };
            }
            let mut end = vec![0usize; n + 1];
            for k in 1..=n {
                end[k] = if chars[k - 1].is_whitespace() { end[k - 1] } else { k };
            }
            let rest_width = (0..=n).map(|c| end[cut[c]].saturating_sub(c) as u32).collect();
            Long { byte_of, rest_width }
        })
    }
}

/// Underline width for the rest of a line: up to a trailing comment, trailing blanks trimmed.
pub(crate) fn rest_width(rest: &str) -> usize {
    let without_comment = match rest.find(" #") {
        Some(i) => &rest[..i],
        None => rest,
    };
    without_comment.trim_end().chars().count()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tables of a long line give what direct measurement gives, at every column.
    #[test]
    fn long_lines_agree_with_direct_measurement() {
        let line = format!("  k: [1, \"é\", {{ a: b }}]   # c # d  {}  é #x", "xé ".repeat(60));
        let lines = Lines::new(&line);
        assert!(lines.chars(1) > SHORT_LINE);
        for col in 0..=lines.chars(1) + 2 {
            let direct: String = line.chars().skip(col).collect();
            assert_eq!(lines.rest(1, col), direct, "rest at {col}");
            assert_eq!(lines.rest_width(1, col), rest_width(&direct), "width at {col}");
        }
        let crlf = Lines::new("a: 1\r\nb: 2 # c\r\n");
        assert_eq!((crlf.line(1), crlf.line(2), crlf.line(3), crlf.line(4)), ("a: 1", "b: 2 # c", "", ""));
        assert_eq!(crlf.rest_width(2, 3), 1);
        assert_eq!(crlf.text(4), None);
    }
}
