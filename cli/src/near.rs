//! "Did you mean ...?" for the command line and the URDF's names: the nearest candidate by edit
//! distance.

/// The candidate nearest to `word` by [`edits`], if it is close enough to suggest: within
/// `2 + len / 4` edits (ties: the first in order of distance, then name).
pub(crate) fn nearest<'a>(word: &str, candidates: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    let mut near: Vec<(usize, &str)> = candidates.map(|c| (edits(word, c), c)).collect();
    near.sort();
    near.first().filter(|(d, _)| *d <= 2 + word.len() / 4).map(|&(_, c)| c)
}

/// The edit distance of `a` and `b`: insertions, deletions, substitutions and transpositions
/// of neighbours (optimal string alignment).
pub(crate) fn edits(a: &str, b: &str) -> usize {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    let mut d = vec![vec![0; b.len() + 1]; a.len() + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for j in 0..=b.len() {
        d[0][j] = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            d[i][j] = (d[i - 1][j] + 1).min(d[i][j - 1] + 1).min(d[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                d[i][j] = d[i][j].min(d[i - 2][j - 2] + 1);
            }
        }
    }
    d[a.len()][b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distances() {
        for (a, b, d) in
            [("tl", "tol", 1), ("tol", "tol", 0), ("otl", "tol", 1), ("", "ab", 2), ("jsn", "json", 1)]
        {
            assert_eq!(edits(a, b), d, "{a} {b}");
        }
        assert_eq!(edits("time-limti", "time-limit"), 1);
    }
}
