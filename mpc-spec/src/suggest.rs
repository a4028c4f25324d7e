//! "Did you mean ...?": close matches by edit distance, and identifier checks.

use std::collections::HashSet;

/// Optimal-string-alignment distance (Levenshtein plus adjacent transpositions), on characters.
pub(crate) fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let (n, m) = (a.len(), b.len());
    let mut d = vec![vec![0usize; m + 1]; n + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for j in 0..=m {
        d[0][j] = j;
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

/// Tie-breaker between equally distant candidates of the same length: how far apart the differing
/// characters are (`arm_8_joint` is closer to `arm_7_joint` than to `arm_1_joint`).
fn char_gap(a: &str, b: &str) -> u32 {
    if a.chars().count() != b.chars().count() {
        return u32::MAX;
    }
    a.chars().zip(b.chars()).map(|(x, y)| (x as u32).abs_diff(y as u32)).sum()
}

/// Words longer than this (in characters) get no suggestion.
const MAX_SUGGESTED: usize = 200;

/// Candidates close enough to `word` to suggest, best first (at most `limit`).
pub(crate) fn close_matches<'a, I>(word: &str, candidates: I, limit: usize) -> Vec<&'a str>
where
    I: IntoIterator<Item = &'a str>,
{
    let len = word.chars().count();
    // Edit distance is quadratic in the lengths: a 500 KB key must not be compared. No name a
    // spec suggests is this long.
    if len > MAX_SUGGESTED {
        return Vec::new();
    }
    let threshold = (len / 3).max(1);
    let lower = word.to_lowercase();
    let mut scored: Vec<(usize, u32, usize, &'a str)> = Vec::new();
    // The candidates scored so far: 100,000 link names may be close to a word, and comparing each
    // with all before it was quadratic.
    let mut seen: HashSet<&'a str> = HashSet::new();
    for (i, c) in candidates.into_iter().enumerate() {
        // The distance is at least the difference in length.
        if c == word || c.chars().count().abs_diff(len) > threshold || seen.contains(c) {
            continue;
        }
        let d = if c.to_lowercase() == lower { 0 } else { edit_distance(word, c) };
        // A match must keep something of the word (`c` does not suggest `a`).
        if d <= threshold && d < len {
            seen.insert(c);
            scored.push((d, char_gap(word, c), i, c));
        }
    }
    scored.sort();
    scored.into_iter().take(limit).map(|s| s.3).collect()
}

/// The best candidate close enough to `word`, if any.
pub(crate) fn did_you_mean<'a, I>(word: &str, candidates: I) -> Option<&'a str>
where
    I: IntoIterator<Item = &'a str>,
{
    close_matches(word, candidates, 1).into_iter().next()
}

/// `did you mean `x`?` for the best candidate, if any.
pub(crate) fn hint<'a, I>(word: &str, candidates: I) -> Option<String>
where
    I: IntoIterator<Item = &'a str>,
{
    did_you_mean(word, candidates).map(|c| format!("did you mean `{c}`?"))
}

/// Rust keywords (strict and reserved) that cannot be used as field or variable names.
const KEYWORDS: &[&str] = &[
    "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum", "extern", "false",
    "fn", "for", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return",
    "self", "Self", "static", "struct", "super", "trait", "true", "type", "unsafe", "use", "where", "while",
    "abstract", "become", "box", "do", "final", "gen", "macro", "override", "priv", "try", "typeof",
    "unsized", "virtual", "yield",
];

/// Why `name` cannot be used as a Rust identifier (or, with `allow_keywords`, as the stem of
/// one), if it cannot.
pub(crate) fn identifier_problem(name: &str, allow_keywords: bool) -> Option<&'static str> {
    if name.is_empty() {
        Some("it is empty")
    } else if !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        Some("it has characters other than ASCII letters, digits and `_`")
    } else if name.starts_with(|c: char| c.is_ascii_digit()) {
        Some("it starts with a digit")
    } else if name == "_" {
        Some("`_` alone is not an identifier")
    } else if !allow_keywords && KEYWORDS.contains(&name) {
        Some("it is a Rust keyword")
    } else {
        None
    }
}

/// A usable identifier close to `name`: other characters replaced by `_`, a leading digit or a
/// keyword prefixed.
pub(crate) fn sanitize(name: &str) -> String {
    let mut s: String = name.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect();
    if s.is_empty() || s == "_" {
        return "robot".to_string();
    }
    if s.starts_with(|c: char| c.is_ascii_digit()) || KEYWORDS.contains(&s.as_str()) {
        s.insert_str(0, "r_");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances() {
        assert_eq!(edit_distance("", ""), 0);
        assert_eq!(edit_distance("abc", ""), 3);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("horizon", "horizno"), 1);
        assert_eq!(edit_distance("wrist_rol_joint", "wrist_roll_joint"), 1);
    }

    #[test]
    fn suggestions() {
        let keys = ["robot", "urdf", "base", "joints", "horizon", "cost"];
        assert_eq!(did_you_mean("horizn", keys), Some("horizon"));
        assert_eq!(did_you_mean("Base", keys), Some("base"));
        assert_eq!(did_you_mean("obstacles", keys), None);
        assert_eq!(did_you_mean("c", ["a", "b"]), None);
        assert_eq!(did_you_mean("X", ["x"]), Some("x"));
        assert_eq!(hint("jionts", keys).as_deref(), Some("did you mean `joints`?"));
        let joints = ["torso_lift_joint", "arm_1_joint", "arm_2_joint", "arm_7_joint"];
        assert_eq!(did_you_mean("arm_8_joint", joints), Some("arm_7_joint"));
        assert_eq!(close_matches("arm_3_joint", joints, 2), vec!["arm_2_joint", "arm_1_joint"]);
    }

    #[test]
    fn identifiers() {
        assert_eq!(identifier_problem("arm_1_joint", false), None);
        assert_eq!(identifier_problem("_private", false), None);
        assert!(identifier_problem("1arm", false).is_some());
        assert!(identifier_problem("arm-1", false).is_some());
        assert!(identifier_problem("type", false).is_some());
        assert_eq!(identifier_problem("type", true), None);
        assert!(identifier_problem("", true).is_some());
        assert_eq!(sanitize("tiago-pro"), "tiago_pro");
        assert_eq!(sanitize("3dbot"), "r_3dbot");
        assert_eq!(sanitize("élan"), "_lan");
    }
}
