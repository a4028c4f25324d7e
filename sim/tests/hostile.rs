//! Hostile world files and settings (issue 13): no panic, no hang, no unbounded allocation; every
//! error is located. Each defect's reproducer is a named test; `world_mutations_never_panic` is
//! the world-file mutation campaign.

use std::path::PathBuf;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use mpc_generated::FetchSeed;
use mpc_sim::lidar::{Lidar, LidarConfig};
use mpc_sim::reach::REACH_WORLD_YAML;
use mpc_sim::run::{simulate, SimConfig, MAX_STEPS};
use mpc_sim::world::{World, DEFAULT_WORLD_YAML, MAX_BOXES, MAX_WALLS, MAX_WORLD_BYTES};

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mpc-sim-hostile-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `f` on a thread and fails if it takes longer than `limit` (the thread is left behind).
fn within<T: Send + 'static>(limit: Duration, what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(limit).unwrap_or_else(|_| panic!("{what}: did not finish within {limit:?}"))
}

/// `line:column: ` at the start of a `from_yaml` error.
fn located(e: &str) -> bool {
    let mut parts = e.splitn(3, ':');
    let (l, c) = (parts.next().unwrap_or(""), parts.next().unwrap_or(""));
    !l.is_empty()
        && l.bytes().all(|b| b.is_ascii_digit())
        && !c.is_empty()
        && c.bytes().all(|b| b.is_ascii_digit())
}

/// Defect 5: "The world file has no alias or node cap. A 463-byte world exhausted 6 GB."
/// Nine levels of ten aliases each: 10^9 nodes once expanded.
#[test]
fn world_alias_bomb_stops_at_the_node_cap() {
    let mut text = String::from("a: &a [x, x, x, x, x, x, x, x, x, x]\n");
    let names = ["a", "b", "c", "d", "e", "f", "g", "h", "i"];
    for w in names.windows(2) {
        let refs = vec![format!("*{}", w[0]); 10].join(", ");
        text.push_str(&format!("{}: &{} [{refs}]\n", w[1], w[1]));
    }
    text.push_str("walls: [*i]\n");
    assert!(text.len() < 500, "{} bytes", text.len());
    let start = Instant::now();
    let e = within(Duration::from_secs(10), "the alias bomb", move || World::from_yaml(&text)).unwrap_err();
    assert!(start.elapsed() < Duration::from_secs(2), "{:?}", start.elapsed());
    assert!(e.0.contains("more than 100000 YAML nodes") && located(&e.0), "{e}");
    // The same through a file: the path and the location.
    let dir = tmp("bomb");
    let mut text = String::from("a: &a [x, x, x, x, x, x, x, x, x, x]\n");
    for w in names.windows(2) {
        text.push_str(&format!("{}: &{} [{}]\n", w[1], w[1], vec![format!("*{}", w[0]); 10].join(", ")));
    }
    std::fs::write(dir.join("bomb.yaml"), text).unwrap();
    let e = World::load(dir.join("bomb.yaml")).unwrap_err().to_string();
    assert!(e.contains("bomb.yaml`:") && e.contains("YAML nodes"), "{e}");
    // Nesting is capped too (dropping a deep tree recurses).
    let deep = format!("walls: {}{}\n", "[".repeat(100_000), "]".repeat(100_000));
    let e = within(Duration::from_secs(10), "deep nesting", move || World::from_yaml(&deep)).unwrap_err();
    assert!(located(&e.0), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

/// Defect 5 and the minor ones: "reading /dev/zero runs until memory is exhausted, a FIFO
/// blocks forever"; a world larger than its cap, too many walls or boxes.
#[test]
fn world_files_are_capped_in_size_kind_and_count() {
    let e = within(Duration::from_secs(10), "/dev/zero", || World::load("/dev/zero")).unwrap_err();
    assert!(e.0.contains("not a regular file"), "{e}");
    let dir = tmp("caps");
    assert!(World::load(&dir).unwrap_err().0.contains("not a regular file"));
    let fifo = dir.join("fifo.yaml");
    if std::process::Command::new("mkfifo").arg(&fifo).status().is_ok_and(|s| s.success()) {
        let f = fifo.clone();
        let e = within(Duration::from_secs(10), "a FIFO", move || World::load(f)).unwrap_err();
        assert!(e.0.contains("not a regular file"), "{e}");
    }
    let big = dir.join("big.yaml");
    std::fs::write(&big, format!("# {}\n", "x".repeat(MAX_WORLD_BYTES as usize))).unwrap();
    assert!(World::load(&big).unwrap_err().0.contains("larger than"), "a world over the cap");
    let walls = format!("walls:\n{}", "  - [0, 0, 1, 0]\n".repeat(MAX_WALLS + 1));
    let e = World::from_yaml(&walls).unwrap_err();
    assert!(e.0.contains("more than 1000") && located(&e.0), "{e}");
    assert_eq!(
        World::from_yaml(&walls.replacen("  - [0, 0, 1, 0]\n", "", 1)).unwrap().walls.len(),
        MAX_WALLS
    );
    let boxes = format!("boxes:\n{}", "  - { x: [0, 1], y: [0, 1] }\n".repeat(MAX_BOXES + 1));
    assert!(World::from_yaml(&boxes).unwrap_err().0.contains("more than 1000"));
    let e = World::from_yaml("walls: []\nwalls: []\n").unwrap_err();
    assert!(e.0.starts_with("2:1: duplicate key `walls`"), "{e}");
    let bad = dir.join("latin1.yaml");
    std::fs::write(&bad, b"walls:\n  - [0, 0, 1, 0] # \xe9\n").unwrap();
    assert!(World::load(&bad).unwrap_err().0.contains(":2:20: not UTF-8"));
    let _ = std::fs::remove_dir_all(dir);
}

/// Defect 7: "A wall from -1e308 to 1e308 ... the LIDAR cannot see that wall."
#[test]
fn a_wall_of_any_length_is_seen_by_the_lidar() {
    let w = World::from_yaml("walls:\n  - [-1e308, 2.0, 1e308, 2.0]\n").unwrap();
    let up = w.ray_cast(0.0, 0.0, std::f64::consts::FRAC_PI_2).unwrap();
    assert!((up - 2.0).abs() < 1e-12, "{up}");
    assert!((w.ray_cast(5.0, 1.0, std::f64::consts::FRAC_PI_2).unwrap() - 1.0).abs() < 1e-12);
    assert!((w.clearance(3.0, 0.5) - 1.5).abs() < 1e-9, "{}", w.clearance(3.0, 0.5));
    // The diagonal through the origin, x + y = 0: 1 / sqrt(2) from (0.5, 0.5).
    let diag = World::from_yaml("walls:\n  - [1e308, -1e308, -1e308, 1e308]\n").unwrap();
    assert!((diag.clearance(0.5, 0.5) - 0.5f64.sqrt()).abs() < 1e-9, "{}", diag.clearance(0.5, 0.5));
    let hit = diag.ray_cast(0.5, 0.5, -3.0 * std::f64::consts::FRAC_PI_4).unwrap();
    assert!((hit - 0.5f64.sqrt()).abs() < 1e-9, "{hit}");
    let mut lidar = Lidar::new(LidarConfig { noise_std: 0.0, ..LidarConfig::default() }, 0);
    let scan = lidar.scan(&w, 0.0, 0.0, 0.0);
    let nearest = scan.ranges.iter().copied().fold(f64::INFINITY, f64::min);
    assert!((nearest - 2.0).abs() < 1e-3, "{nearest}");
    // Ordinary walls are seen as before.
    let d = World::default_world();
    assert!((d.ray_cast(0.0, 0.0, 0.0).unwrap() - 9.0).abs() < 1e-12);
}

/// Defect 7: "An infinite loop in plotting. A wall from -1e308 to 1e308 sends plotters'
/// key-point computation spinning forever."
#[test]
fn plotting_a_world_with_huge_coordinates_finishes() {
    let world = World::from_yaml(
        "walls:\n  - [-1e308, 2.0, 1e308, 2.0]\nboxes:\n  - { x: [-1e308, 1e308], y: [-1e308, -3.0] }\n",
    )
    .unwrap();
    let config = SimConfig { duration: 1.0, ..SimConfig::default() };
    let run = simulate::<FetchSeed>(&world, &config).unwrap();
    // The true clearances see the wall (2 m from the path) and the box (3 m): before, a wall of
    // infinite length in f64 gave a NaN distance, which `min` dropped.
    assert!(run.steps.iter().all(|s| s.clearance < 3.0), "the wall and the box are near");
    let dir = tmp("plots");
    let d = dir.clone();
    let start = Instant::now();
    let written =
        within(Duration::from_secs(60), "plotting", move || mpc_sim::plot::write_plots(&run, &d)).unwrap();
    assert_eq!(written.len(), 5);
    println!("plotted in {:?}", start.elapsed());
    let map = std::fs::read_to_string(dir.join("map.svg")).unwrap();
    assert!(!map.contains("inf") && !map.contains("NaN"), "a finite map");
    let _ = std::fs::remove_dir_all(dir);
}

/// Defect 6 (the library's side): "`1e9` aborts on a 1.6 TB allocation, `1e20` panics with a
/// capacity overflow, and `0.04` runs 0 steps".
#[test]
fn a_run_has_one_to_max_steps() {
    let world = World::default_world();
    for d in [0.04, 0.0, -1.0, 1e9, 1e20, f64::INFINITY, f64::NAN, (MAX_STEPS as f64 + 1.0) * 0.1] {
        let config = SimConfig { duration: d, ..SimConfig::default() };
        let e = simulate::<FetchSeed>(&world, &config).unwrap_err();
        assert!(e.0.contains("duration") || e.0.contains("steps"), "{d}: {e}");
    }
    let one = simulate::<FetchSeed>(&world, &SimConfig { duration: 0.1, ..SimConfig::default() }).unwrap();
    assert_eq!(one.steps.len(), 1);
}

/// A cheap deterministic generator (splitmix64).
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
}

const NUMBERS: [&str; 16] = [
    "nan",
    ".nan",
    "inf",
    "-.inf",
    "1e308",
    "-1e308",
    "1e400",
    "5e-324",
    "0",
    "-0",
    "x",
    "\"1\"",
    "",
    "~",
    "0x7fffffffffffffff",
    "[1, 2]",
];

fn mutate(seed: &str, g: &mut Gen) -> String {
    let bytes = seed.as_bytes();
    let pos = g.below(bytes.len());
    match g.below(10) {
        // A byte flipped.
        0 => {
            let mut b = bytes.to_vec();
            b[pos] ^= 1 << g.below(8);
            String::from_utf8_lossy(&b).into_owned()
        }
        // A span deleted.
        1 => {
            let end = (pos + 1 + g.below(20)).min(bytes.len());
            String::from_utf8_lossy(&[&bytes[..pos], &bytes[end..]].concat()).into_owned()
        }
        // Truncated.
        2 => String::from_utf8_lossy(&bytes[..pos]).into_owned(),
        // A line duplicated (duplicate keys, more walls).
        3 => {
            let lines: Vec<&str> = seed.lines().collect();
            let i = g.below(lines.len());
            let mut out: Vec<&str> = lines[..=i].to_vec();
            out.extend_from_slice(&lines[i..]);
            out.join("\n")
        }
        // A number replaced by something hostile.
        4 | 5 => {
            let starts: Vec<usize> = seed
                .char_indices()
                .filter(|&(i, c)| {
                    (c.is_ascii_digit() || c == '-')
                        && !seed[..i].ends_with(|p: char| p.is_ascii_digit() || p == '.' || p == '-')
                })
                .map(|(i, _)| i)
                .collect();
            if starts.is_empty() {
                return seed.to_string();
            }
            let s = starts[g.below(starts.len())];
            let e = seed[s..]
                .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == 'e'))
                .map_or(seed.len(), |e| s + e);
            format!("{}{}{}", &seed[..s], NUMBERS[g.below(NUMBERS.len())], &seed[e..])
        }
        // Deep nesting spliced in.
        6 => {
            let n = 1 + g.below(200);
            format!(
                "{}{}{}{}",
                &seed[..floor(seed, pos)],
                "[".repeat(n),
                "]".repeat(n),
                &seed[floor(seed, pos)..]
            )
        }
        // An anchor and aliases.
        7 => format!("a: &a [{}]\n{seed}\nwalls: [*a, *a, *b]\n", "[0, 0, 1, 1], ".repeat(g.below(50))),
        // Another document, a tag, a complex key.
        8 => {
            let extra = [
                "---\nwalls: []\n",
                "!!binary x: 1\n",
                "? [a]\n: 1\n",
                "boxes: {}\n",
                "walls: 3\n",
                "wall_height: 0\n",
            ];
            format!("{seed}\n{}", extra[g.below(extra.len())])
        }
        // Random bytes spliced in.
        _ => {
            let junk: String = (0..1 + g.below(8))
                .map(|_| {
                    [
                        '{', '}', '[', ']', ':', ',', '&', '*', '!', '|', '>', '\t', '"', '\'', '%', '@',
                        '\u{feff}',
                    ][g.below(17)]
                })
                .collect();
            let at = floor(seed, pos);
            format!("{}{junk}{}", &seed[..at], &seed[at..])
        }
    }
}

fn floor(s: &str, mut i: usize) -> usize {
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// The world-file campaign: 600 mutants of the repository's world files through the loader,
/// none may panic or take over 2 s; an error says where (line:column), and an accepted world
/// survives ray casts and clearances.
#[test]
fn world_mutations_never_panic() {
    let corridor =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/worlds/corridor.yaml")).unwrap();
    let seeds = [DEFAULT_WORLD_YAML.to_string(), REACH_WORLD_YAML.to_string(), corridor];
    let mut g = Gen(13);
    let (mut ok, mut errors, mut slowest) = (0, 0, Duration::ZERO);
    for i in 0..600 {
        let seed = &seeds[i % seeds.len()];
        let mut text = mutate(seed, &mut g);
        if g.below(3) == 0 {
            text = mutate(&text, &mut g);
        }
        let t = text.clone();
        let start = Instant::now();
        let result = std::panic::catch_unwind(move || {
            World::from_yaml(&t).inspect(|w| {
                let probes = [(0.0, 0.0), (2.3, 0.1), (1e6, -1e6)];
                for (x, y) in probes {
                    let _ = (w.ray_cast(x, y, 0.7), w.clearance(x, y), w.clearance3([x, y, 0.5]), w.bounds());
                    let _ = w.ray_cast3([x, y, 1.0], [0.6, 0.0, -0.8]);
                }
            })
        });
        let took = start.elapsed();
        slowest = slowest.max(took);
        assert!(took < Duration::from_secs(2), "mutant {i} took {took:?}:\n{text}");
        match result {
            Err(_) => panic!("mutant {i} panicked:\n{text}"),
            Ok(Ok(_)) => ok += 1,
            Ok(Err(e)) => {
                assert!(located(&e.0), "mutant {i}: an error without line:column: {e}\n{text}");
                errors += 1;
            }
        }
    }
    println!("600 world mutants: {ok} accepted, {errors} errors, slowest {slowest:?}");
    assert!(ok > 50 && errors > 50, "{ok} accepted, {errors} errors: the mutants test both sides");
}
