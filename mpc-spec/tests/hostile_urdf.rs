//! Hostile URDFs (issue 13): each reproducer of the campaign against the URDF reader as a named
//! regression test, and a deterministic URDF mutation test.
//!
//! The URDFs are built here by text edits of the repository's URDFs, written to a temporary
//! directory with a spec beside them, and loaded with `mpc_spec::load`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use mpc_spec::{Diagnostic, ErrorKind, Report};

#[path = "common/rng.rs"]
mod rng;
use rng::Rng;

const ARM: &str = include_str!("ui/arm.urdf");
const TIAGO: &str = include_str!("../../generated/robots/tiago/tiago.urdf");

/// A spec for `arm.urdf`: the chain base_link → tool (shoulder, elbow, wrist).
const ARM_SPEC: &str = r#"robot: demo
urdf: robot.urdf
base: { type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.0 }
joints:
  chain: { root: base_link, tip: tool }
horizon: { steps: 10, dt: 0.1 }
cost:
  Q: { "*": 1.0 }
  R: { "*": 0.1 }
"#;

/// A fresh directory under the target's temporary directory.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mpc-spec-hostile-urdf-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// Writes `urdf` (bytes) as `robot.urdf` beside `spec` (whose `urdf:` is `robot.urdf`), loads
/// the spec; returns the result and the URDF's path.
fn load_bytes(name: &str, spec: &str, urdf: &[u8]) -> (Result<mpc_spec::Problem, Report>, PathBuf) {
    let dir = temp_dir(name);
    std::fs::write(dir.join("spec.yaml"), spec).expect("write spec");
    let urdf_path = dir.join("robot.urdf");
    std::fs::write(&urdf_path, urdf).expect("write urdf");
    let r = mpc_spec::load(dir.join("spec.yaml"));
    let _ = std::fs::remove_dir_all(&dir);
    (r, urdf_path)
}

/// The report of a URDF that must fail.
fn fail(name: &str, spec: &str, urdf: &str) -> (Report, PathBuf) {
    match load_bytes(name, spec, urdf.as_bytes()) {
        (Ok(_), _) => panic!("{name}: the hostile URDF loaded"),
        (Err(r), p) => (r, p),
    }
}

/// The one diagnostic of `kind` in the report, asserted to be in the URDF file at a line and
/// column.
fn located(report: &Report, kind: ErrorKind, urdf: &Path) -> Diagnostic {
    let d = report
        .diagnostics
        .iter()
        .find(|d| d.kind == kind)
        .unwrap_or_else(|| panic!("no {kind} diagnostic in:\n{report}"))
        .clone();
    assert_eq!(d.file, urdf, "{report}");
    assert!(d.line.is_some() && d.column.is_some(), "no line and column:\n{report}");
    d
}

/// The 1-based line of the first line of `text` containing `needle` (after line `after`).
fn line_of(text: &str, needle: &str, after: usize) -> usize {
    text.lines()
        .enumerate()
        .skip(after)
        .find(|(_, l)| l.contains(needle))
        .map(|(i, _)| i + 1)
        .unwrap_or_else(|| panic!("`{needle}` not in the text"))
}

fn replace_once(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "`{from}` not in the text");
    text.replacen(from, to, 1)
}

#[test]
fn the_unmodified_arm_loads() {
    let (r, _) = load_bytes("baseline", ARM_SPEC, ARM.as_bytes());
    if let Err(r) = r {
        panic!("{r}");
    }
}

// Defect 2: "A URDF of 15,000 nested elements (105 KB) overflows the stack inside urdf-rs and
// aborts (exit 134). The catch_unwind around it cannot help: a stack overflow is not a panic."
#[test]
fn defect2_deeply_nested_urdf_is_a_located_error_not_an_abort() {
    let bomb = format!("{}{}\n", "<a>".repeat(15_000), "</a>".repeat(15_000));
    let urdf =
        replace_once(ARM, "<robot name=\"test_arm\">\n", &format!("<robot name=\"test_arm\">\n{bomb}"));
    let (report, path) = fail("deep", ARM_SPEC, &urdf);
    let d = located(&report, ErrorKind::UrdfParse, &path);
    assert!(d.message.contains("nested deeper than 64"), "{report}");
    // `<robot>` is level 1, the 64th `<a>` is level 65.
    assert_eq!((d.line, d.column), (Some(4), Some(1 + 3 * 63)), "{report}");
}

// Defect 2 (the cap's other side): nesting at the cap still reaches urdf-rs, which must cope.
#[test]
fn defect2_nesting_at_the_cap_is_parsed() {
    let inner = format!("{}{}", "<a>".repeat(62), "</a>".repeat(62));
    let urdf = replace_once(ARM, "<link name=\"x_link\"/>", &format!("<link name=\"x_link\">{inner}</link>"));
    let (r, _) = load_bytes("at-cap", ARM_SPEC, urdf.as_bytes());
    if let Err(r) = r {
        panic!("{r}");
    }
}

// Defect 2 / minor: "reading /dev/zero runs until memory is exhausted, a FIFO blocks forever".
// A URDF over the size cap is refused too.
#[test]
fn defect2_non_regular_and_oversized_urdfs_are_refused() {
    let spec = ARM_SPEC.replace("urdf: robot.urdf", "urdf: /dev/zero");
    let dir = temp_dir("devzero");
    std::fs::write(dir.join("spec.yaml"), &spec).expect("write");
    let report = mpc_spec::load(dir.join("spec.yaml")).expect_err("/dev/zero loaded");
    let d = &report.diagnostics[0];
    assert_eq!(d.kind, ErrorKind::UrdfUnreadable, "{report}");
    assert!(d.message.contains("not a regular file"), "{report}");
    assert!(d.line.is_some() && d.column.is_some(), "{report}");

    #[cfg(unix)]
    {
        let fifo = dir.join("fifo.urdf");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status().is_ok_and(|s| s.success());
        if made {
            std::fs::write(dir.join("spec.yaml"), ARM_SPEC.replace("robot.urdf", "fifo.urdf"))
                .expect("write");
            // Opening a FIFO for reading blocks until a writer comes: give it one that writes
            // nothing, so a regression fails instead of hanging.
            let writer = {
                let fifo = fifo.clone();
                std::thread::spawn(move || {
                    std::thread::sleep(Duration::from_millis(500));
                    // Read-write never blocks on Linux, and unblocks a blocked reader.
                    let _ = std::fs::OpenOptions::new().read(true).write(true).open(&fifo);
                })
            };
            let report = mpc_spec::load(dir.join("spec.yaml")).expect_err("a FIFO loaded");
            assert_eq!(report.diagnostics[0].kind, ErrorKind::UrdfUnreadable, "{report}");
            let _ = writer.join();
        }
    }

    let mut big = ARM.to_string();
    big.push_str(&format!("<!-- {} -->\n", "x".repeat(16 << 20)));
    std::fs::write(dir.join("robot.urdf"), &big).expect("write");
    std::fs::write(dir.join("spec.yaml"), ARM_SPEC).expect("write");
    let report = mpc_spec::load(dir.join("spec.yaml")).expect_err("a 16 MiB URDF loaded");
    assert_eq!(report.diagnostics[0].kind, ErrorKind::UrdfUnreadable, "{report}");
    assert!(report.diagnostics[0].message.contains("size limit of 16 MiB"), "{report}");
    let _ = std::fs::remove_dir_all(&dir);
}

// Defect 3: "`upper="inf"` in a URDF silently drops the joint's finite lower bound too, and the
// joint is listed as free. YAML rejects the same values."
#[test]
fn defect3_non_finite_urdf_limit_is_a_located_error() {
    let limit = "<limit lower=\"-1.5\" upper=\"1.5\" effort=\"10\" velocity=\"1.2\"/>";
    let line = line_of(ARM, limit, 0);
    for (attr, value) in
        [("upper", "inf"), ("upper", "1e999"), ("lower", "-inf"), ("upper", "nan"), ("velocity", "inf")]
    {
        let edited = match attr {
            "upper" => limit.replace("upper=\"1.5\"", &format!("upper=\"{value}\"")),
            "lower" => limit.replace("lower=\"-1.5\"", &format!("lower=\"{value}\"")),
            _ => limit.replace("velocity=\"1.2\"", &format!("velocity=\"{value}\"")),
        };
        let (report, path) = fail("nonfinite", ARM_SPEC, &replace_once(ARM, limit, &edited));
        let d = located(&report, ErrorKind::NonFinite, &path);
        let column = edited.find(&format!("\"{value}\"")).map(|c| c + 2);
        assert_eq!(d.line, Some(line), "{attr}={value}: {report}");
        assert_eq!(d.column, column.map(|c| c + 4), "{attr}={value}: {report}");
    }
}

// Defect 11: "URDF joint errors point at the first element with that name, the <ros2_control>
// entry at tiago.urdf:194, instead of the kinematic joint at line 1711."
#[test]
fn defect11_urdf_joint_errors_point_at_the_kinematic_joint() {
    let spec = include_str!("../../generated/specs/tiago.yaml")
        .replace("urdf: ../robots/tiago/tiago.urdf", "urdf: robot.urdf");
    // A zero range on arm_3_joint: a joint error the decoder locates by the joint's name.
    let limit =
        "<limit effort=\"26\" lower=\"-3.5342917352885173\" upper=\"1.5707963267948966\" velocity=\"2.35\"/>";
    let urdf =
        replace_once(TIAGO, limit, "<limit effort=\"26\" lower=\"0.5\" upper=\"0.5\" velocity=\"2.35\"/>");
    let kinematic = line_of(&urdf, "<joint name=\"arm_3_joint\" type=\"revolute\">", 0);
    assert!(line_of(&urdf, "<joint name=\"arm_3_joint\"", 0) < kinematic, "the fixture lost its decoy");
    let (report, path) = fail("tiago-locate", &spec, &urdf);
    let d = located(&report, ErrorKind::ZeroRangeJoint, &path);
    assert_eq!(d.line, Some(kinematic), "{report}");
    assert_eq!(d.column, Some(10), "{report}");
}

// Defect 11: "113 URDF errors ("invalid float literal", "missing field", "Elements not properly
// nested") carry no location, and 38 more carry it only inside the message text."
#[test]
fn defect11_every_urdf_parse_error_has_a_line_and_column() {
    let limit = "<limit lower=\"-1.5\" upper=\"1.5\" effort=\"10\" velocity=\"1.2\"/>";
    let limit_line = line_of(ARM, limit, 0);
    let cases: Vec<(&str, String, usize)> = vec![
        ("invalid float literal", ARM.replace("velocity=\"1.2\"", "velocity=\"1.2x\""), limit_line),
        ("missing field", ARM.replace(" velocity=\"1.2\"", ""), limit_line),
        (
            "vector with a word",
            ARM.replacen("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 zero 1\"/>", 1),
            limit_line - 1,
        ),
        (
            "no parent",
            ARM.replacen("<parent link=\"arm_base\"/>", "", 1),
            line_of(ARM, "<joint name=\"shoulder\"", 0),
        ),
        (
            "not properly nested",
            ARM.replacen("</joint>", "", 1),
            // The joints now nest; `</robot>` is where an open `<joint>` is left.
            line_of(ARM, "</robot>", 0),
        ),
        (
            "unknown joint type",
            ARM.replacen("type=\"revolute\"", "type=\"revolving\"", 1),
            line_of(ARM, "<joint name=\"shoulder\"", 0),
        ),
        ("unterminated", ARM[..ARM.len() / 2].to_string(), 0),
    ];
    for (what, urdf, line) in cases {
        let (report, path) = fail("located", ARM_SPEC, &urdf);
        let d = located(&report, ErrorKind::UrdfParse, &path);
        assert!(d.source_line.is_some(), "{what}: {report}");
        if line > 0 {
            assert_eq!(d.line, Some(line), "{what}: {report}");
        }
    }
}

// Defect 12: "URDF tree checks accept broken trees silently, the first occurrence winning:
// duplicate joint names with different limits; a link with two parents; a joint whose parent
// is its child; a second <robot> after </robot>". Also duplicate link names, several roots.
#[test]
fn defect12_duplicate_joint_names_are_an_error() {
    let second = "  <joint name=\"elbow\" type=\"revolute\">\n    <parent link=\"base_link\"/>\n    \
                  <child link=\"x_link\"/>\n    <axis xyz=\"0 0 1\"/>\n    \
                  <limit lower=\"-9\" upper=\"9\" effort=\"1\" velocity=\"9\"/>\n  </joint>\n</robot>";
    let urdf = ARM.replace("</robot>", second);
    let (report, path) = fail("dup-joint", ARM_SPEC, &urdf);
    let d = located(&report, ErrorKind::DuplicateName, &path);
    assert_eq!(
        d.line,
        Some(line_of(&urdf, "<joint name=\"elbow\"", line_of(ARM, "<joint name=\"elbow\"", 0)))
    );
}

#[test]
fn defect12_duplicate_link_names_are_an_error() {
    let urdf =
        replace_once(ARM, "<link name=\"x_link\"/>", "<link name=\"x_link\"/>\n  <link name=\"hand\"/>");
    let (report, path) = fail("dup-link", ARM_SPEC, &urdf);
    let d = located(&report, ErrorKind::DuplicateName, &path);
    assert_eq!(d.line, Some(line_of(ARM, "<link name=\"x_link\"/>", 0) + 1), "{report}");
}

#[test]
fn defect12_a_link_with_two_parents_is_an_error() {
    let extra = "  <joint name=\"second_parent\" type=\"fixed\">\n    <parent link=\"base_link\"/>\n    \
                 <child link=\"forearm\"/>\n  </joint>\n</robot>";
    let urdf = ARM.replace("</robot>", extra);
    let (report, path) = fail("two-parents", ARM_SPEC, &urdf);
    let d = located(&report, ErrorKind::UrdfParse, &path);
    assert!(d.message.contains("two parents"), "{report}");
    assert_eq!(d.line, Some(line_of(&urdf, "<child link=\"forearm\"/>", line_of(&urdf, "second_parent", 0))));
}

#[test]
fn defect12_a_joint_whose_parent_is_its_child_is_an_error() {
    // A self-loop, and a cycle through two joints (base_link's parent is below it).
    let self_loop = replace_once(ARM, "<child link=\"upper_arm\"/>", "<child link=\"arm_base\"/>");
    let (report, path) = fail("self-loop", ARM_SPEC, &self_loop);
    let d = located(&report, ErrorKind::UrdfParse, &path);
    assert!(d.message.contains("both its parent and its child"), "{report}");
    let cycle = ARM.replace(
        "</robot>",
        "  <joint name=\"loop\" type=\"fixed\">\n    <parent link=\"tool\"/>\n    <child link=\"base_link\"/>\n  </joint>\n</robot>",
    );
    let (report, path) = fail("cycle", ARM_SPEC, &cycle);
    let d = located(&report, ErrorKind::UrdfParse, &path);
    assert!(d.message.contains("cycle"), "{report}");
}

#[test]
fn defect12_a_second_robot_element_is_an_error() {
    let urdf = format!("{ARM}<robot name=\"other\">\n  <link name=\"base_link\"/>\n</robot>\n");
    let (report, path) = fail("two-robots", ARM_SPEC, &urdf);
    let d = located(&report, ErrorKind::UrdfParse, &path);
    assert!(d.message.contains("second root element"), "{report}");
    assert_eq!((d.line, d.column), (Some(ARM.lines().count() + 1), Some(1)), "{report}");
}

#[test]
fn defect12_more_than_one_root_is_an_error() {
    let urdf =
        replace_once(ARM, "<link name=\"x_link\"/>", "<link name=\"x_link\"/>\n  <link name=\"orphan\"/>");
    let (report, path) = fail("two-roots", ARM_SPEC, &urdf);
    let d = located(&report, ErrorKind::UrdfParse, &path);
    assert!(d.message.contains("root links"), "{report}");
    assert_eq!(d.line, Some(line_of(&urdf, "orphan", 0)), "{report}");
}

/// Defect 12, last case: `encoding="EBCDIC"` in the XML declaration was accepted, the bytes read
/// as UTF-8 whatever the declaration said. Any encoding but UTF-8 (or ASCII) is now an error at
/// the declaration; `UTF-8` in any case is still read.
#[test]
fn defect12_a_declared_encoding_other_than_utf8_is_an_error() {
    let body = ARM.trim_start_matches(|c| c != '<');
    let body = if body.starts_with("<?xml") { &body[body.find("?>").map_or(0, |e| e + 2)..] } else { body };
    let urdf = format!("<?xml version=\"1.0\" encoding=\"EBCDIC\"?>{body}");
    let (report, path) = fail("ebcdic", ARM_SPEC, &urdf);
    let d = located(&report, ErrorKind::UrdfParse, &path);
    assert!(d.message.contains("encoding `EBCDIC`"), "{report}");
    assert_eq!((d.line, d.column), (Some(1), Some(21)), "{report}");
    for ok in ["UTF-8", "utf-8"] {
        let urdf = format!("<?xml version='1.0' encoding='{ok}'?>{body}");
        let (loaded, _) = load_bytes(&format!("encoding-{ok}"), ARM_SPEC, urdf.as_bytes());
        assert!(loaded.is_ok(), "encoding {ok}: {:?}", loaded.err().map(|r| r.to_string()));
    }
}

const NUMBERS: &[&str] = &[
    "inf",
    "-inf",
    "nan",
    "NaN",
    "1e999",
    "-1e999",
    "1e308",
    "-1e308",
    "1e-320",
    "5e-324",
    "0",
    "-0",
    "1e300",
    "99999999999999999999999",
    "0x10",
    "",
    " ",
    "1 2",
    "1,5",
    "+",
    ".",
    "1e",
    "--1",
    "1.0.0",
];

/// One mutant of `text` (mutation `kind`), as bytes.
fn mutate(text: &str, rng: &mut Rng, kind: usize) -> Vec<u8> {
    let b = text.as_bytes();
    let n = b.len();
    let at = rng.below(n);
    match kind {
        // Byte flips: a random byte, or a syntax character, or a non-UTF-8 byte.
        0 => {
            let mut v = b.to_vec();
            for _ in 0..1 + rng.below(4) {
                let i = rng.below(n);
                v[i] = *rng
                    .pick(&[b'<', b'>', b'"', b'\'', b'/', b'=', b'&', b' ', b'x', b'0', b'\n', 0xff, 0x00]);
            }
            v
        }
        // Deletions.
        1 => {
            let len = 1 + rng.below(200);
            [&b[..at], &b[(at + len).min(n)..]].concat()
        }
        // Truncations.
        2 => b[..at].to_vec(),
        // A duplicated element: a `<joint>` or `<link>` copied after itself.
        3 => {
            let tag = *rng.pick(&["<joint ", "<link "]);
            let starts: Vec<usize> = text.match_indices(tag).map(|(i, _)| i).collect();
            if starts.is_empty() {
                return b.to_vec();
            }
            let s = *rng.pick(&starts);
            let close = if tag == "<joint " { "</joint>" } else { "</link>" };
            let self_close = text[s..].find("/>").map(|e| s + e + 2);
            let block = text[s..].find(close).map(|e| s + e + close.len());
            let open_end = text[s..].find('>').map(|e| s + e + 1);
            let end = match (self_close, open_end, block) {
                (Some(sc), Some(oe), _) if sc == oe => sc,
                (_, _, Some(bl)) => bl,
                _ => n,
            };
            [&b[..end], b"\n", &b[s..end], &b[end..]].concat()
        }
        // Deep nesting, around and far beyond the cap.
        4 => {
            let depth = *rng.pick(&[10, 62, 63, 64, 65, 200, 15_000]);
            let i = text[at..].find('<').map_or(n, |e| at + e);
            let bomb = format!("{}{}", "<a>".repeat(depth), "</a>".repeat(depth));
            [&b[..i], bomb.as_bytes(), &b[i..]].concat()
        }
        // Numbers: an attribute value that holds a digit replaced by a huge, tiny, non-finite
        // or malformed one.
        5 => {
            let values: Vec<(usize, usize)> = text
                .match_indices("=\"")
                .filter_map(|(i, _)| {
                    let s = i + 2;
                    let e = s + text[s..].find('"')?;
                    text[s..e].contains(|c: char| c.is_ascii_digit()).then_some((s, e))
                })
                .collect();
            if values.is_empty() {
                return b.to_vec();
            }
            let (s, e) = *rng.pick(&values);
            let value = *rng.pick(NUMBERS);
            // Sometimes only one number of a vector.
            let replaced = if rng.below(2) == 0 && text[s..e].contains(' ') {
                let mut parts: Vec<&str> = text[s..e].split(' ').collect();
                let k = rng.below(parts.len());
                parts[k] = value;
                parts.join(" ")
            } else {
                value.to_string()
            };
            [&b[..s], replaced.as_bytes(), &b[e..]].concat()
        }
        // A parent link swapped with a child link (cycles, two parents, several roots).
        _ => {
            let parents: Vec<usize> = text.match_indices("<parent link=\"").map(|(i, _)| i + 14).collect();
            let children: Vec<usize> = text.match_indices("<child link=\"").map(|(i, _)| i + 13).collect();
            if parents.is_empty() || children.is_empty() {
                return b.to_vec();
            }
            let value = |s: usize| &text[s..s + text[s..].find('"').unwrap_or(0)];
            let (p, c) = (*rng.pick(&parents), *rng.pick(&children));
            let (pv, cv) = (value(p).to_string(), value(c).to_string());
            let mut out = String::with_capacity(n);
            let (first, second, fv, sv) = if p < c { (p, c, &cv, &pv) } else { (c, p, &pv, &cv) };
            let first_len = if p < c { pv.len() } else { cv.len() };
            out.push_str(&text[..first]);
            out.push_str(fv);
            out.push_str(&text[first + first_len..second]);
            out.push_str(sv);
            out.push_str(&text[second + if p < c { cv.len() } else { pv.len() }..]);
            out.into_bytes()
        }
    }
}

/// The URDF mutation test of issue 13: ≥ 300 mutants of the repository's URDFs, each loaded
/// through its spec: no panic, a bounded time, and a clean success or an error whose
/// diagnostics all name a file, and a line and column.
#[test]
fn urdf_mutants_never_panic_and_every_error_is_located() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut sources: Vec<(String, String, String)> = Vec::new(); // (name, urdf text, spec text)
    for robot in ["tiago", "hsrb", "panda", "stretch"] {
        let urdf = std::fs::read_to_string(root.join(format!("generated/robots/{robot}/{robot}.urdf")))
            .expect("urdf");
        let spec = std::fs::read_to_string(root.join(format!("generated/specs/{robot}.yaml"))).expect("spec");
        let spec = spec.replace(&format!("urdf: ../robots/{robot}/{robot}.urdf"), "urdf: robot.urdf");
        assert!(spec.contains("urdf: robot.urdf"), "{robot}");
        sources.push((robot.to_string(), urdf, spec));
    }
    sources.push(("arm".into(), ARM.to_string(), ARM_SPEC.to_string()));

    let dir = temp_dir("mutants");
    let per_source = 64;
    let (mut count, mut accepted, mut rejected) = (0, 0, 0);
    let mut slowest = (Duration::ZERO, String::new());
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    for (name, urdf, spec) in &sources {
        std::fs::write(dir.join("spec.yaml"), spec).expect("write spec");
        for case in 0..per_source {
            let kind = case % 7;
            let mutant = mutate(urdf, &mut rng, kind);
            let label = format!("{name} #{case} (mutation {kind})");
            std::fs::write(dir.join("robot.urdf"), &mutant).expect("write urdf");
            let spec_path = dir.join("spec.yaml");
            let start = Instant::now();
            let result = std::panic::catch_unwind(|| mpc_spec::load(&spec_path));
            let took = start.elapsed();
            if took > slowest.0 {
                slowest = (took, label.clone());
            }
            count += 1;
            match result {
                Err(_) => panic!("{label}: load panicked"),
                Ok(Ok(_)) => accepted += 1,
                Ok(Err(report)) => {
                    rejected += 1;
                    assert!(!report.diagnostics.is_empty(), "{label}: an empty report");
                    for d in &report.diagnostics {
                        assert!(!d.file.as_os_str().is_empty(), "{label}: no file:\n{report}");
                        assert!(
                            d.line.is_some() && d.column.is_some(),
                            "{label}: no line and column:\n{report}"
                        );
                    }
                }
            }
            // Generous, and only in release: the issue's bound on a case.
            if !cfg!(debug_assertions) {
                assert!(took < Duration::from_secs(2), "{label} took {took:?}");
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    println!(
        "{count} URDF mutants: {accepted} accepted, {rejected} rejected; slowest {:?} ({})",
        slowest.0, slowest.1
    );
    assert!(count >= 300);
}

// Quadratic URDF checks: `mpc check` on a URDF chain of 100,000 links (11 MB, under the 16 MiB
// cap) took 37 s to over 120 s. The tree checks and the chain's lookups scanned lists per link
// (the children of each joint found by a pass over the whole document, a walk up the tree
// searched for each step, the mimic of each joint on an end-effector path looked up in every
// mimic). Every pass is now linear in the links and joints.

/// A URDF chain `l0 -> l1 -> ... -> l{n}`, the links written tip first (so that the first walk
/// of the cycle check climbs all of them). `j1` is continuous and the one joint variable; every
/// even joint is fixed, every other odd one a continuous joint that mimics `j1`.
fn long_chain(n: usize) -> String {
    use std::fmt::Write;
    let mut s = String::with_capacity(n * 130);
    s.push_str("<robot name=\"chain\">\n");
    for i in (0..=n).rev() {
        let _ = writeln!(s, "<link name=\"l{i}\"/>");
    }
    for i in 1..=n {
        let (p, kind, extra) = match i {
            1 => (0, "continuous", "<limit velocity=\"1\"/>"),
            _ if i % 2 == 0 => (i - 1, "fixed", ""),
            _ => (i - 1, "continuous", "<mimic joint=\"j1\"/>"),
        };
        let _ = writeln!(
            s,
            "<joint name=\"j{i}\" type=\"{kind}\"><parent link=\"l{p}\"/><child link=\"l{i}\"/>{extra}</joint>"
        );
    }
    s.push_str("</robot>\n");
    s
}

/// The spec of [`long_chain`]: the whole chain, and an end effector at its tip (whose path from
/// the root holds every joint).
fn long_chain_spec(n: usize) -> String {
    format!(
        "robot: chain\nurdf: robot.urdf\nbase: {{ type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.0 }}\n\
         joints:\n  chain: {{ root: l0, tip: l{n} }}\nhorizon: {{ steps: 10, dt: 0.1 }}\n\
         cost:\n  Q: {{ \"*\": 1.0 }}\n  R: {{ \"*\": 0.1 }}\nend_effector: {{ link: l{n}, position_weight: 1.0 }}\n"
    )
}

/// The least of three loads of the spec in `dir` (written beforehand), with the problem of the
/// last.
fn least_of_three(dir: &Path) -> (Duration, mpc_spec::Problem) {
    let mut best = Duration::MAX;
    let mut last = None;
    for _ in 0..3 {
        let t = Instant::now();
        let r = mpc_spec::load(dir.join("spec.yaml"));
        best = best.min(t.elapsed());
        last = Some(r.unwrap_or_else(|e| panic!("the long chain did not load:\n{e}")));
    }
    (best, last.expect("three loads"))
}

#[test]
fn a_urdf_of_100k_links_is_checked_in_linear_time() {
    let mut times = Vec::new();
    for n in [25_000, 100_000] {
        let dir = temp_dir(&format!("long-chain-{n}"));
        let urdf = long_chain(n);
        assert!(urdf.len() < (16 << 20), "{} bytes: over the URDF cap", urdf.len());
        std::fs::write(dir.join("robot.urdf"), &urdf).expect("write urdf");
        std::fs::write(dir.join("spec.yaml"), long_chain_spec(n)).expect("write spec");
        let (t, problem) = least_of_three(&dir);
        let _ = std::fs::remove_dir_all(&dir);
        // The whole tree was read and checked: the one variable, every mimic, and the
        // end effector's path through all `n` joints.
        assert_eq!(problem.nx(), 4);
        assert_eq!(problem.mimics.len(), n / 2 - 1);
        let k = problem.kinematics.as_ref().expect("kinematics");
        let ee = k.end_effector.as_ref().expect("end effector");
        assert_eq!(k.links[ee.link].joints.len(), n);
        println!("{n} links ({} bytes): {t:.2?} (least of 3 loads)", urdf.len());
        times.push(t);
    }
    let ratio = times[1].as_secs_f64() / times[0].as_secs_f64().max(1e-9);
    println!("100,000 / 25,000 links: {ratio:.1} (linear about 4, quadratic 16)");
    assert!(ratio < 10.0, "4x the links took {ratio:.1}x the time: {times:?}");
    // Generous for a loaded machine (about 2.5 s here, unloaded); debug builds are slower.
    if !cfg!(debug_assertions) {
        assert!(times[1] < Duration::from_secs(10), "100,000 links took {:?}", times[1]);
    }
}

/// A URDF text built line by line, each line's number known.
struct Lines(String, usize);

impl Lines {
    fn push(&mut self, line: &str) -> usize {
        self.0.push_str(line);
        self.0.push('\n');
        self.1 += 1;
        self.1
    }
}

/// 1-based column of the first `needle` in `line`.
fn col(line: &str, needle: &str) -> usize {
    line.find(needle).unwrap_or_else(|| panic!("`{needle}` not in `{line}`")) + 1
}

/// The diagnostic with this message (after the URDF's `... is not a valid URDF: ` prefix).
fn with_message<'r>(report: &'r Report, path: &Path, message: &str) -> &'r Diagnostic {
    let full = format!("`{}` is not a valid URDF: {message}", path.display());
    report.diagnostics.iter().find(|d| d.message == full).unwrap_or_else(|| {
        // Messages listing 100,000 links are cut for the panic.
        let cut = |m: &str| m.chars().take(300).collect::<String>();
        let found: Vec<String> = report.diagnostics.iter().map(|d| cut(&d.message)).collect();
        panic!("no `{}` in:\n{}", cut(&full), found.join("\n"))
    })
}

/// The tree checks, now by hash, report what they reported by scanning, where they did, on a
/// tree of 100,000 links: a repeated link and joint name, a joint from a link to itself, a link
/// with two parents, a cycle off the tree, a cycle through all the links, and a forest.
#[test]
fn tree_errors_on_a_100k_link_tree_keep_their_messages_and_locations() {
    let n = 100_000;
    let mut u = Lines(String::with_capacity(n * 100), 0);
    u.push("<robot name=\"big\">");
    let mut link_line = vec![0; n + 1];
    for i in (0..=n).rev() {
        link_line[i] = u.push(&format!("<link name=\"l{i}\"/>"));
    }
    for c in ["c1", "c2"] {
        u.push(&format!("<link name=\"{c}\"/>"));
    }
    let dup_link = u.push("<link name=\"l500\"/>");
    let mut joint_line = vec![0; n + 1];
    for i in 1..=n {
        let p = i - 1;
        joint_line[i] = u.push(&format!(
            "<joint name=\"j{i}\" type=\"fixed\"><parent link=\"l{p}\"/><child link=\"l{i}\"/></joint>"
        ));
    }
    let extra = "<joint name=\"extra\" type=\"fixed\"><parent link=\"l0\"/><child link=\"l99999\"/></joint>";
    let extra_line = u.push(extra);
    let cj1 = u.push("<joint name=\"cj1\" type=\"fixed\"><parent link=\"c1\"/><child link=\"c2\"/></joint>");
    u.push("<joint name=\"cj2\" type=\"fixed\"><parent link=\"c2\"/><child link=\"c1\"/></joint>");
    let self_loop = "<joint name=\"j77\" type=\"fixed\"><parent link=\"c1\"/><child link=\"c1\"/></joint>";
    let dup_joint = u.push(self_loop);
    u.push("</robot>");
    let spec = ARM_SPEC.replace("root: base_link, tip: tool", &format!("root: l0, tip: l{n}"));

    let t = Instant::now();
    let (report, path) = fail("big-tree-errors", &spec, &u.0);
    println!("100,000 links, 5 tree errors: {:.2?}", t.elapsed());
    assert_eq!(report.diagnostics.len(), 5, "{report}");
    let expect = |message: &str, kind: ErrorKind, at: (usize, usize), expected: &str| {
        let d = with_message(&report, &path, message);
        assert_eq!((d.kind, d.line, d.column), (kind, Some(at.0), Some(at.1)), "{message}");
        assert_eq!(d.expected, expected, "{message}");
        assert_eq!(d.file, path);
    };
    expect(
        &format!("a second link named `l500` (the first is at line {}, column 1)", link_line[500]),
        ErrorKind::DuplicateName,
        (dup_link, 7),
        "unique link names in a URDF",
    );
    expect(
        &format!("a second joint named `j77` (the first is at line {}, column 1)", joint_line[77]),
        ErrorKind::DuplicateName,
        (dup_joint, 8),
        "unique joint names in a URDF",
    );
    expect(
        "joint `j77` has the link `c1` as both its parent and its child",
        ErrorKind::UrdfParse,
        (dup_joint, col(self_loop, "link=\"c1\"/></joint>")),
        "a joint from a parent link to another, child link",
    );
    expect(
        &format!(
            "link `l99999` has two parents: joint `extra` makes it a child again (joint `j99999` at line {}, column 1 is the first)",
            joint_line[99_999]
        ),
        ErrorKind::UrdfParse,
        (extra_line, col(extra, "link=\"l99999\"")),
        "each link the child of at most one joint (a URDF is a tree)",
    );
    expect(
        "the joints form a cycle through the links c2 → c1",
        ErrorKind::UrdfParse,
        (cj1, 8),
        "a tree of links (no link below itself)",
    );

    // A cycle through every link: the first walk climbs all 100,001 of them.
    let mut u = Lines(String::with_capacity(n * 100), 0);
    u.push("<robot name=\"ring\">");
    for i in (0..=n).rev() {
        u.push(&format!("<link name=\"l{i}\"/>"));
    }
    let j1 = u.push("<joint name=\"j1\" type=\"fixed\"><parent link=\"l0\"/><child link=\"l1\"/></joint>");
    for i in 2..=n {
        let p = i - 1;
        u.push(&format!(
            "<joint name=\"j{i}\" type=\"fixed\"><parent link=\"l{p}\"/><child link=\"l{i}\"/></joint>"
        ));
    }
    u.push(&format!(
        "<joint name=\"back\" type=\"fixed\"><parent link=\"l{n}\"/><child link=\"l0\"/></joint>"
    ));
    u.push("</robot>");
    let t = Instant::now();
    let (report, path) = fail("big-ring", &spec, &u.0);
    println!("a cycle through 100,001 links: {:.2?}", t.elapsed());
    assert_eq!(report.diagnostics.len(), 1, "{report}");
    let ring: Vec<String> = (0..=n).map(|i| format!("l{i}")).collect();
    let message = format!("the joints form a cycle through the links {}", ring.join(" → "));
    let d = with_message(&report, &path, &message);
    assert_eq!((d.kind, d.line, d.column), (ErrorKind::UrdfParse, Some(j1), Some(8)));

    // A forest: 100,001 links and no joint.
    let mut u = Lines(String::with_capacity(n * 30), 0);
    u.push("<robot name=\"forest\">");
    let lines: Vec<usize> = (0..=n).map(|i| u.push(&format!("<link name=\"l{i}\"/>"))).collect();
    let second = lines[1];
    u.push("</robot>");
    let t = Instant::now();
    let (report, path) = fail("big-forest", &spec, &u.0);
    println!("a forest of 100,001 links: {:.2?}", t.elapsed());
    let message = format!("the URDF has {} root links ({}), not one", n + 1, ring.join(", "));
    let d = with_message(&report, &path, &message);
    assert_eq!((d.kind, d.line, d.column), (ErrorKind::UrdfParse, Some(second), Some(7)));
    assert_eq!(d.hint.as_deref(), Some("connect `l1` to the tree with a joint, or remove it"));
}
