//! The scenario decoder's mutation campaign (issue 28, as the spec's and the world file's): the
//! examples of docs/scenarios.md, mutated by a seeded splitmix64 (byte flips, line deletions,
//! duplications and swaps, truncations, hostile scalars, deep nesting, alias bombs, very long
//! lines, invalid UTF-8 through `load`, junk), decoded and, when they decode, checked against
//! their spec. No mutant may panic or take a second (release); every error is located on a
//! line of the text (or the one after its end), at a column within the line (or one past it).

mod scenario_facts;

use std::time::{Duration, Instant};

use mpc_sim::scenario::{Scenario, ScenarioError, SpecFacts};
use scenario_facts::{blocks, facts, spec_of, DOC};

/// Mutants run (the issue asks for at least [`AT_LEAST`]).
const MUTANTS: usize = 1500;
const AT_LEAST: usize = 500;

/// The slowest a mutant may be.
const LIMIT: Duration = if cfg!(debug_assertions) { Duration::from_secs(10) } else { Duration::from_secs(1) };

/// splitmix64.
struct Gen(u64);

impl Gen {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }

    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Scalars that replace one of the text's.
const HOSTILE: [&str; 34] = [
    "1e308",
    "-1e308",
    "1e400",
    "5e-324",
    "1e-320",
    "-1",
    "-0",
    "0",
    "-0.0",
    ".nan",
    ".inf",
    "-.inf",
    "nan",
    "inf",
    "\"1\"",
    "'x'",
    "x",
    "lidar_2d",
    "depth_camera",
    "drive_then_reach",
    "[1, 2]",
    "[1, 2, 3, 4, 5]",
    "[]",
    "{a: 1}",
    "{}",
    "~",
    "",
    "99999999999999999999",
    "18446744073709551616",
    "0x7fffffffffffffff",
    "true",
    "*nowhere",
    "!!str 3",
    "&anchor 2",
];

/// Text appended or spliced in: keys, documents, YAML oddities.
const EXTRA: [&str; 16] = [
    "---\nduration: 1\n",
    "--- 3\n",
    "...\n",
    "? [a]\n: 1\n",
    "!!binary x: 1\n",
    "<<: {duration: 1}\n",
    "duration: 2\n",
    "sensor: { type: depth_camera }\n",
    "targets: [{ position: [0, 0, 0] }]\n",
    "compare: drive_then_reach\n",
    "base_goal: { x: 1, y: 1, theta: 1 }\n",
    "\tduration: 1\n",
    "%YAML 1.2\n",
    "start: { x: 1, x: 2 }\n",
    "reference: { base_speed: 1, motion_time: 1 }\n",
    "world: { walls: [[0, 0, 1, 1]], boxes: [{ x: [0, 1], y: [0, 1], z: [0, 1] }] }\n",
];

fn floor(s: &str, mut i: usize) -> usize {
    i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// The byte ranges of the text's scalar tokens (runs outside YAML's indicators).
fn tokens(s: &str) -> Vec<(usize, usize)> {
    let stop = |c: char| " \n,[]{}:#\"'".contains(c);
    let mut out = Vec::new();
    let mut start = None;
    for (i, c) in s.char_indices() {
        match (start, stop(c)) {
            (None, false) => start = Some(i),
            (Some(a), true) => {
                out.push((a, i));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(a) = start {
        out.push((a, s.len()));
    }
    out
}

/// An alias bomb: `levels` lists of ten aliases of the one before, under `key`.
fn alias_bomb(key: &str, levels: usize) -> String {
    let mut s = format!("{key}:\n  - &l0 [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\n");
    for i in 1..=levels {
        s.push_str(&format!("  - &l{i} [{}]\n", vec![format!("*l{}", i - 1); 10].join(", ")));
    }
    s
}

/// What a mutation did (for the report).
const KINDS: [&str; 14] = [
    "byte flip",
    "line deleted",
    "line duplicated",
    "lines swapped",
    "truncated",
    "scalar replaced",
    "scalar replaced",
    "deep nesting",
    "alias bomb",
    "long line",
    "invalid UTF-8",
    "junk",
    "extra",
    "aliases",
];

/// One mutation of `seed`: the text, the kind, and raw bytes to go through `load` (invalid
/// UTF-8) if any.
fn mutate(seed: &str, g: &mut Gen) -> (String, usize, Option<Vec<u8>>) {
    let bytes = seed.as_bytes();
    let pos = g.below(bytes.len() + 1);
    let lines: Vec<&str> = seed.lines().collect();
    let kind = g.below(KINDS.len());
    let text = match kind {
        0 => {
            let mut b = bytes.to_vec();
            if !b.is_empty() {
                let i = pos.min(b.len() - 1);
                b[i] ^= 1 << g.below(8);
            }
            String::from_utf8_lossy(&b).into_owned()
        }
        1..=3 if lines.is_empty() => seed.to_string(),
        1 => {
            let i = g.below(lines.len());
            let mut l = lines.clone();
            l.remove(i);
            l.join("\n")
        }
        2 => {
            let i = g.below(lines.len());
            let mut l = lines.clone();
            l.insert(i, lines[i]);
            l.join("\n")
        }
        3 => {
            let (i, j) = (g.below(lines.len()), g.below(lines.len()));
            let mut l = lines.clone();
            l.swap(i, j);
            l.join("\n")
        }
        4 => seed[..floor(seed, pos)].to_string(),
        5 | 6 => {
            let t = tokens(seed);
            if t.is_empty() {
                return (seed.to_string(), kind, None);
            }
            let (a, b) = *g.pick(&t);
            format!("{}{}{}", &seed[..a], g.pick(&HOSTILE), &seed[b..])
        }
        7 => {
            let n = 1 + g.below(400);
            let (open, close) = if g.below(2) == 0 { ("[", "]") } else { ("{a: ", "}") };
            let at = floor(seed, pos);
            format!("{}{}{}{}", &seed[..at], open.repeat(n), close.repeat(n), &seed[at..])
        }
        8 => {
            let key = *g.pick(&["targets", "start", "world", "bomb", "sensor"]);
            let bomb = alias_bomb(key, 1 + g.below(8));
            if g.below(2) == 0 {
                format!("{bomb}{seed}")
            } else {
                format!("{seed}\n{bomb}")
            }
        }
        9 => {
            let n = 1_000 + g.below(300_000);
            let long = "k".repeat(n);
            let at = floor(seed, pos);
            match g.below(3) {
                0 => format!("{long}: 1\n{seed}"),
                1 => format!("{}{long}{}", &seed[..at], &seed[at..]),
                _ => format!("{seed}\nstart: {{ {long}: 1 }}\n"),
            }
        }
        10 => {
            let bad: &[&[u8]] =
                &[b"\xff", b"\xc3", b"\xe2\x82", b"\xed\xa0\x80", b"\xc0\xaf", b"\xf4\x90\x80\x80"];
            let at = pos.min(bytes.len());
            let raw = [&bytes[..at], *g.pick(bad), &bytes[at..]].concat();
            return (String::from_utf8_lossy(&raw).into_owned(), kind, Some(raw));
        }
        11 => {
            let junk: String = (0..1 + g.below(8))
                .map(|_| {
                    *g.pick(&[
                        '{', '}', '[', ']', ':', ',', '&', '*', '!', '|', '>', '\t', '"', '\'', '%', '@',
                        '-', '?', '\u{feff}', '\n',
                    ])
                })
                .collect();
            let at = floor(seed, pos);
            format!("{}{junk}{}", &seed[..at], &seed[at..])
        }
        12 => {
            let extra = g.pick(&EXTRA);
            match g.below(3) {
                0 => format!("{extra}{seed}"),
                1 => format!("{seed}\n{extra}"),
                _ => {
                    // At the start of a line.
                    let at = seed[..floor(seed, pos)].rfind('\n').map_or(0, |i| i + 1);
                    format!("{}{extra}{}", &seed[..at], &seed[at..])
                }
            }
        }
        _ => {
            // A legitimate anchor and alias, or an anchor on a section.
            format!("start: &s {{ x: 1 }}\nreference: {{ joints: *s }}\n{seed}")
        }
    };
    (text, kind, None)
}

/// An error must be on a line of the text (or the line after its end), at a column from 1 to
/// one past the line's end, and render.
fn assert_located(e: &ScenarioError, lines: usize, i: usize, text: &str, raw: bool) {
    assert!(
        e.at.line >= 1 && e.at.col >= 1 && e.at.line <= lines + 1,
        "mutant {i}: an error at {}:{} of a text of {lines} lines: {e}\n{}",
        e.at.line,
        e.at.col,
        text.chars().take(2000).collect::<String>()
    );
    assert!(!e.message.is_empty(), "mutant {i}: an empty message");
    // Within the line too (the UTF-8 errors of raw bytes count bytes, not characters).
    if let (Some(line), false) = (text.lines().nth(e.at.line - 1), raw) {
        let width = line.chars().count();
        assert!(
            e.at.col <= width + 1,
            "mutant {i}: column {} past the line's {width} characters: {e}",
            e.at.col
        );
    }
    let shown = e.to_string();
    assert!(shown.starts_with("error: ") && shown.contains(" --> "), "mutant {i}: {shown}");
}

#[test]
fn scenario_mutations_never_panic_and_every_error_is_located() {
    let examples: Vec<(String, SpecFacts)> = blocks(DOC, "yaml")
        .into_iter()
        .map(|(_, t)| {
            let spec = spec_of(&t).expect("every example names its spec");
            (t, facts(&spec))
        })
        .collect();
    assert!(examples.len() >= 4);
    let dir = std::env::temp_dir().join(format!("mpc-sim-scenario-mutations-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("mutant.yaml");

    let mut g = Gen(28);
    let (mut decoded, mut refused, mut checked, mut check_refused) = (0usize, 0usize, 0usize, 0usize);
    let mut per_kind = [0usize; KINDS.len()];
    let (mut slowest, mut slowest_at) = (Duration::ZERO, (0, ""));
    let mut run = 0;
    for i in 0..MUTANTS {
        let (seed, facts) = &examples[i % examples.len()];
        let (mut text, mut kind, mut raw) = mutate(seed, &mut g);
        if raw.is_none() && g.below(3) == 0 {
            (text, kind, raw) = mutate(&text, &mut g);
        }
        per_kind[kind] += 1;
        let lines = match &raw {
            Some(b) => 1 + b.iter().filter(|&&c| c == b'\n').count(),
            None => text.lines().count().max(1),
        };
        let start = Instant::now();
        let result = match &raw {
            Some(bytes) => {
                std::fs::write(&file, bytes).unwrap();
                Scenario::load(&file)
            }
            // Every fifth through a file too.
            None if i % 5 == 0 => {
                std::fs::write(&file, &text).unwrap();
                Scenario::load(&file)
            }
            None => Scenario::from_yaml(&text, "mutant.yaml"),
        };
        let checked_result = result.as_ref().ok().map(|s| s.check(facts));
        let took = start.elapsed();
        if took > slowest {
            (slowest, slowest_at) = (took, (i, KINDS[kind]));
        }
        assert!(took < LIMIT, "mutant {i} ({}) took {took:?}", KINDS[kind]);
        match (&result, checked_result) {
            (Ok(_), Some(Ok(()))) => {
                decoded += 1;
                checked += 1;
            }
            (Ok(_), Some(Err(e))) => {
                assert_located(&e, lines, i, &text, raw.is_some());
                decoded += 1;
                check_refused += 1;
            }
            (Err(e), _) => {
                assert_located(e, lines, i, &text, raw.is_some());
                refused += 1;
            }
            (Ok(_), None) => unreachable!(),
        }
        if raw.is_some() {
            assert!(result.is_err(), "mutant {i}: invalid UTF-8 was read");
        }
        run += 1;
    }
    let _ = std::fs::remove_dir_all(dir);
    println!(
        "{run} scenario mutants: {decoded} decoded ({checked} passed check, {check_refused} refused by check), \
         {refused} refused; slowest {slowest:?} (mutant {}, {})",
        slowest_at.0, slowest_at.1
    );
    let kinds: Vec<String> = KINDS.iter().zip(per_kind).map(|(k, n)| format!("{k} {n}")).collect();
    println!("by kind (last mutation): {}", kinds.join(", "));
    assert_eq!(run, MUTANTS);
    assert!(run >= AT_LEAST, "{run} mutants, fewer than {AT_LEAST}");
    assert!(
        decoded >= 100 && refused >= 100,
        "{decoded} decoded, {refused} refused: the mutants test both sides"
    );
    assert!(check_refused >= 10, "{check_refused} refused by check");
}

/// The hostile inputs the campaign draws from, one by one at full size: the largest alias bomb
/// under each section, 300,000-character keys and names, 1,000-deep nesting, every hostile
/// scalar in every value of the TIAGo example.
#[test]
fn the_worst_mutants_finish_quickly() {
    let tiago = blocks(DOC, "yaml").into_iter().map(|b| b.1).find(|t| t.contains("tiago_wb")).unwrap();
    let mut worst = Vec::new();
    for key in ["targets", "start", "world", "sensor", "reference"] {
        worst.push(format!("{}{tiago}", alias_bomb(key, 8)));
    }
    let long = "k".repeat(300_000);
    worst.push(format!("{long}: 1\n{tiago}"));
    worst.push(format!("{tiago}\nsensor: {{ type: lidar_2d, {long}: 1 }}\n"));
    worst.push(tiago.replace("arm_1_joint", &long));
    worst.push(tiago.replace("depth_camera", &long));
    worst.push(tiago.replace("{ type: depth_camera }", "{ type: depth_camera, link: link_9999x }"));
    worst.push(format!(
        "duration: 1\nstart: {{ {} }}\n",
        (0..40_000).map(|i| format!("j{i}: 1")).collect::<Vec<_>>().join(", ")
    ));
    worst.push(format!("{tiago}\nbomb: {}{}\n", "[".repeat(100_000), "]".repeat(100_000)));
    worst.push(format!("{tiago}\nbomb: {}{}\n", "{a: ".repeat(100_000), "}".repeat(100_000)));
    for (a, b) in tokens(&tiago) {
        for h in HOSTILE {
            worst.push(format!("{}{h}{}", &tiago[..a], &tiago[b..]));
        }
    }
    let facts = facts("tiago_wb");
    let mut slowest = Duration::ZERO;
    let mut many_names = facts.clone();
    many_names.links = (0..100_000).map(|i| format!("link_{i}")).collect();
    for (i, text) in worst.iter().enumerate() {
        let start = Instant::now();
        match Scenario::from_yaml(text, "worst.yaml") {
            Ok(s) => {
                let _ = s.check(&facts);
                let _ = s.check(&many_names);
            }
            Err(e) => assert_located(&e, text.lines().count().max(1), i, text, false),
        }
        let took = start.elapsed();
        slowest = slowest.max(took);
        assert!(took < LIMIT, "worst mutant {i} took {took:?}");
    }
    println!("{} worst-case inputs, slowest {slowest:?}", worst.len());
}
