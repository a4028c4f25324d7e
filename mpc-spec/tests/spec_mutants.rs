//! Issue 13's spec campaign, kept as a test: 1,200 mutants of the repository's specs (byte flips,
//! deletions, truncations, duplicated and swapped lines, wrong types, huge, tiny and non-finite
//! numbers, deep nesting, alias bombs, keys moved to the wrong section), each loaded from a file
//! as `mpc check` loads it. For every mutant: no panic, and either a problem or a report whose
//! every diagnostic names the file, the line and the column. In release builds each case must
//! take under 2 s (the bound; the slowest is printed).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

#[path = "common/rng.rs"]
mod rng;
use rng::Rng;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The seed specs, with their `urdf:` made absolute so that a mutant loads from anywhere.
fn seeds() -> Vec<(String, String)> {
    let mut out = Vec::new();
    for dir in ["generated/specs", "tests/specs", "docs/porting"] {
        let dir = root().join(dir);
        let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.unwrap_or_else(|e| panic!("{e}")).path())
            .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
            .collect();
        files.sort();
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            let text = text
                .lines()
                .map(|l| match l.strip_prefix("urdf: ") {
                    Some(rest) => {
                        let rel = rest.split_whitespace().next().unwrap_or("");
                        format!("urdf: {}", dir.join(rel).display())
                    }
                    None => l.to_string(),
                })
                .collect::<Vec<_>>()
                .join("\n")
                + "\n";
            out.push((f.file_name().unwrap_or_default().to_string_lossy().into_owned(), text));
        }
    }
    assert!(out.len() >= 10, "the seed specs: {}", out.len());
    out
}

const ODD_VALUES: &[&str] = &[
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "0",
    "-0",
    "-0.0",
    ".nan",
    ".inf",
    "-.inf",
    "1e999",
    "0x10",
    "1_000",
    "true",
    "yes",
    "~",
    "''",
    "\"1.0\"",
    "[1, 2]",
    "{ a: 1 }",
    "!!str 3",
    "-1",
    "99999999999999999999999",
    "0.000000000000000000000000000001",
    "&x 1",
    "*x",
    "|\n  text",
    "1.0.0",
    "NaN",
    "∞",
];

/// One mutant of `text`.
fn mutate(rng: &mut Rng, text: &str, keys: &[&str]) -> Vec<u8> {
    let lines: Vec<&str> = text.lines().collect();
    let bytes = text.as_bytes();
    match rng.below(11) {
        // Flip a byte (to anything, invalid UTF-8 included).
        0 => {
            let mut b = bytes.to_vec();
            let i = rng.below(b.len());
            b[i] = *rng.pick(&[
                0x00, 0xFF, 0xC3, b'{', b'[', b':', b'"', b'\'', b'&', b'*', b'!', b'\t', b' ', b'-',
            ]);
            b
        }
        // Delete a run of bytes.
        1 => {
            let i = rng.below(bytes.len());
            let n = 1 + rng.below(40);
            let mut b = bytes[..i].to_vec();
            b.extend_from_slice(&bytes[(i + n).min(bytes.len())..]);
            b
        }
        // Truncate.
        2 => bytes[..rng.below(bytes.len())].to_vec(),
        // Duplicate a line (duplicate keys, repeated list entries).
        3 => {
            let i = rng.below(lines.len());
            let mut l = lines.clone();
            l.insert(i, lines[i]);
            (l.join("\n") + "\n").into_bytes()
        }
        // Swap two lines.
        4 => {
            let mut l = lines.clone();
            let (i, j) = (rng.below(l.len()), rng.below(l.len()));
            l.swap(i, j);
            (l.join("\n") + "\n").into_bytes()
        }
        // Replace a number (or a scalar after `: `) with an odd value.
        5 | 6 => {
            let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
            let candidates: Vec<usize> = (0..l.len()).filter(|&i| l[i].contains(": ")).collect();
            if let Some(&i) = candidates.get(rng.below(candidates.len())) {
                let line = &l[i];
                let at = line.rfind(": ").map_or(0, |a| a + 2);
                let end = line[at..].find([',', '}', ' ', '#']).map_or(line.len(), |e| at + e);
                l[i] = format!("{}{}{}", &line[..at], rng.pick(ODD_VALUES), &line[end..]);
            }
            (l.join("\n") + "\n").into_bytes()
        }
        // A value nested deeply.
        7 => {
            let depth = *rng.pick(&[10, 70, 200, 2_000, 20_000]);
            let i = rng.below(lines.len());
            let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
            let nest = format!("{}1{}", "[".repeat(depth), "]".repeat(depth));
            l[i] = match l[i].find(": ") {
                Some(a) => format!("{}{}", &l[i][..a + 2], nest),
                None => format!("deep: {nest}"),
            };
            (l.join("\n") + "\n").into_bytes()
        }
        // An alias bomb in a new key.
        8 => {
            let mut s = text.to_string();
            s.push_str("bomb0: &b0 [x, x, x, x, x, x, x, x, x, x]\n");
            for k in 1..8 {
                let prev = format!("*b{}", k - 1);
                s.push_str(&format!("bomb{k}: &b{k} [{}]\n", [prev.as_str(); 10].join(", ")));
            }
            s.into_bytes()
        }
        // A key of another section, at a random line's indentation.
        9 => {
            let i = rng.below(lines.len());
            let indent = lines[i].len() - lines[i].trim_start().len();
            let key = rng.pick(keys);
            let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
            l.insert(i, format!("{}{key}: {}", " ".repeat(indent), rng.pick(ODD_VALUES)));
            (l.join("\n") + "\n").into_bytes()
        }
        // A very long line.
        _ => {
            let mut s = text.to_string();
            let n = *rng.pick(&[1_000, 70_000, 300_000]);
            s.push_str(&format!("long: [{}]\n", vec!["1"; n / 3].join(", ")));
            s.into_bytes()
        }
    }
}

#[test]
fn spec_mutants_never_panic_and_every_error_is_located() {
    let seeds = seeds();
    let keys: Vec<&str> = mpc_spec::SPEC_KEYS
        .iter()
        .flat_map(|(_, ks)| ks.iter().copied())
        .filter(|k| !k.starts_with('<') && *k != "*")
        .collect();
    let dir = std::env::temp_dir().join(format!("mpc-spec-mutants-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    let mut rng = Rng(0x5EED_1234_ABCD_0001);
    let (mut accepted, mut rejected) = (0usize, 0usize);
    let mut slowest = (Duration::ZERO, String::new());
    const MUTANTS: usize = 1_200;
    for case in 0..MUTANTS {
        let (name, text) = &seeds[case % seeds.len()];
        let bytes = mutate(&mut rng, text, &keys);
        let path = dir.join(format!("m{case}.yaml"));
        std::fs::write(&path, &bytes).unwrap_or_else(|e| panic!("{e}"));
        let start = Instant::now();
        let result = std::panic::catch_unwind(|| mpc_spec::load(&path));
        let took = start.elapsed();
        if took > slowest.0 {
            slowest = (took, format!("case {case} (from {name})"));
        }
        let Ok(result) = result else {
            panic!("case {case} (from {name}) panicked; the mutant is {}", path.display());
        };
        match result {
            Ok(_) => accepted += 1,
            Err(report) => {
                rejected += 1;
                assert!(!report.diagnostics.is_empty(), "case {case}: an empty report");
                for d in &report.diagnostics {
                    assert!(
                        !d.file.as_os_str().is_empty() && d.line.is_some() && d.column.is_some(),
                        "case {case} (from {name}, {}): a diagnostic without a location:\n{report}",
                        path.display()
                    );
                }
            }
        }
        let _ = std::fs::remove_file(&path);
        if !cfg!(debug_assertions) {
            assert!(took < Duration::from_secs(2), "case {case} (from {name}) took {took:?}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    println!(
        "{MUTANTS} spec mutants of {} specs: {accepted} accepted, {rejected} rejected with located errors, 0 panics; slowest {:.1} ms ({})",
        seeds.len(),
        slowest.0.as_secs_f64() * 1e3,
        slowest.1
    );
    assert_eq!(accepted + rejected, MUTANTS);
    assert!(rejected > MUTANTS / 2, "most mutants are errors: {rejected}");
}
