//! `docs/spec.md` against the decoder, so that the reference and the code cannot drift apart:
//!
//! - every key of [`mpc_spec::SPEC_KEYS`] has a row in a key table of the document (first cell the
//!   full path in backticks, e.g. `` `base.max_linear_velocity` ``), under the section of its
//!   top-level key, with every column filled; every row documents a key the decoder accepts;
//! - every `fields(..)` call of the decoder checks a map against a key list of `SPEC_KEYS` (or is
//!   one of its name-keyed maps), so a new section cannot bypass the list;
//! - every ` ```yaml ` block is a complete spec and loads without errors (next to copies of the
//!   URDFs of `generated/robots/`, in the layout of `generated/`); partial examples are marked
//!   ` ```yaml fragment ` and skipped;
//! - the documented defaults are the decoder's, every error code is documented, and the rendered
//!   report shown in the document is the decoder's output.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use mpc_spec::{ErrorKind, PointLocation, Problem, SPEC_KEYS};

#[path = "common/fences.rs"]
mod fences;
use fences::Block;

const DOC: &str = include_str!("../../docs/spec.md");
const DOC_PATH: &str = "docs/spec.md";

/// The documented path of `key` in the section `section`: `base.type`, `joints.list[].name`,
/// `cost.Q."*"` (a key that is not a name is quoted, as YAML needs it), `robot` at the top level.
fn full_path(section: &str, key: &str) -> String {
    let key = if key.starts_with(|c: char| c.is_ascii_alphanumeric() || c == '_' || c == '<') {
        key.to_string()
    } else {
        format!("\"{key}\"")
    };
    if section.is_empty() {
        key
    } else {
        format!("{section}.{key}")
    }
}

/// Every key of the decoder, as documented paths.
fn decoder_paths() -> Vec<String> {
    SPEC_KEYS.iter().flat_map(|(section, keys)| keys.iter().map(|k| full_path(section, k))).collect()
}

/// The cells of a Markdown table row (`\|` does not split).
fn cells(row: &str) -> Vec<String> {
    let inner = row.trim().trim_start_matches('|').trim_end_matches('|');
    let mut out = vec![String::new()];
    let mut chars = inner.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\\' if chars.peek() == Some(&'|') => {
                chars.next();
                out.last_mut().unwrap().push('|');
            }
            '|' => out.push(String::new()),
            c => out.last_mut().unwrap().push(c),
        }
    }
    out.into_iter().map(|c| c.trim().to_string()).collect()
}

/// One row of a table of the document.
struct Row {
    /// 1-based line in the document.
    line: usize,
    /// The `## ` heading the table is under.
    section: String,
    cells: Vec<String>,
}

/// The rows of every table whose header's first cell is `first` (`key`, `code`), outside code
/// blocks.
fn tables(first: &str) -> Vec<Row> {
    let mut rows = Vec::new();
    let mut section = String::new();
    let mut in_code = false;
    let mut columns: Option<usize> = None;
    let lines: Vec<&str> = DOC.lines().collect();
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i];
        if line.starts_with("```") {
            in_code = !in_code;
        } else if !in_code && line.starts_with("## ") {
            section = line.to_string();
        } else if !in_code && line.starts_with('|') {
            match columns {
                Some(n) => {
                    let c = cells(line);
                    assert_eq!(
                        c.len(),
                        n,
                        "{DOC_PATH}:{}: the row has {} cells, the header {n}",
                        i + 1,
                        c.len()
                    );
                    rows.push(Row { line: i + 1, section: section.clone(), cells: c });
                }
                None => {
                    let header = cells(line);
                    if header[0] == first {
                        assert!(
                            lines.get(i + 1).is_some_and(|l| l.starts_with("|---")),
                            "{DOC_PATH}:{}: a table header without its separator line",
                            i + 1
                        );
                        columns = Some(header.len());
                        i += 1; // the separator
                    } else {
                        // Another table: skip it.
                        while lines.get(i + 1).is_some_and(|l| l.starts_with('|')) {
                            i += 1;
                        }
                    }
                }
            }
        } else {
            columns = None;
        }
        i += 1;
    }
    rows
}

/// The documented path of a key-table row: its first cell without the backticks.
fn row_path(row: &Row) -> &str {
    let c = &row.cells[0];
    match c.strip_prefix('`').and_then(|c| c.strip_suffix('`')) {
        Some(p) if !p.contains('`') => p,
        _ => panic!(
            "{DOC_PATH}:{}: the first cell of a key row must be one path in backticks, found {c}",
            row.line
        ),
    }
}

/// The top-level key of a documented path (`joints.list[].name` -> `joints`).
fn top_key(path: &str) -> &str {
    path.split(['.', '[']).next().unwrap_or(path)
}

#[test]
fn every_key_of_the_decoder_is_documented_and_only_those() {
    let rows = tables("key");
    let expected = decoder_paths();
    let known: BTreeSet<&str> = expected.iter().map(String::as_str).collect();
    assert_eq!(known.len(), expected.len(), "SPEC_KEYS holds a path twice");
    let mut problems = Vec::new();
    let mut documented: Vec<&str> = Vec::new();
    for row in &rows {
        let path = row_path(row);
        if !known.contains(path) {
            problems.push(format!(
                "{DOC_PATH}:{}: `{path}` is documented but the decoder has no such key (SPEC_KEYS)",
                row.line
            ));
        }
        if documented.contains(&path) {
            problems.push(format!("{DOC_PATH}:{}: `{path}` is documented twice", row.line));
        }
        documented.push(path);
        // A nested key is documented in the section of its top-level key.
        if path != top_key(path) && !row.section.contains(&format!("`{}`", top_key(path))) {
            problems.push(format!(
                "{DOC_PATH}:{}: `{path}` is documented under `{}`, not in the section of `{}`",
                row.line,
                row.section,
                top_key(path)
            ));
        }
        if let Some(i) = row.cells.iter().position(|c| c.is_empty()) {
            problems.push(format!("{DOC_PATH}:{}: `{path}` has an empty cell (column {})", row.line, i + 1));
        }
    }
    for path in &expected {
        if !documented.contains(&path.as_str()) {
            problems.push(format!(
                "`{path}` is accepted by the decoder but not documented in {DOC_PATH} (add a `| `{path}` | type | default | units | meaning | robot feature |` row)"
            ));
        }
    }
    // One section per top-level key, each with at least one YAML example.
    let (_, top) = SPEC_KEYS.iter().find(|(s, _)| s.is_empty()).expect("SPEC_KEYS has the top level");
    let blocks = yaml_blocks();
    for key in *top {
        let heading = format!("## `{key}`");
        if !DOC.lines().any(|l| l == heading) {
            problems.push(format!("{DOC_PATH} has no section `{heading}`"));
        } else if !blocks.iter().any(|b| b.section == heading) {
            problems.push(format!("the section `{heading}` of {DOC_PATH} has no ```yaml example"));
        }
    }
    assert!(problems.is_empty(), "{} problem(s):\n{}", problems.len(), problems.join("\n"));
    // The check looks at real tables: all of them, nothing trivially passing.
    assert_eq!(rows.len(), expected.len());
    eprintln!("{} keys of the decoder documented in {DOC_PATH}", expected.len());
}

/// The decoder's source: every file of `src/decode/` (one module per spec section), in path
/// order, one after the other.
fn decoder_source() -> String {
    fn walk(dir: &Path, files: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
            let path = entry.unwrap_or_else(|e| panic!("{e}")).path();
            if path.is_dir() {
                walk(&path, files);
            } else if path.extension().is_some_and(|e| e == "rs") {
                files.push(path);
            }
        }
    }
    let mut files = Vec::new();
    walk(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src/decode"), &mut files);
    files.sort();
    assert!(files.len() > 1, "src/decode/ holds the decoder's modules");
    files
        .iter()
        .map(|f| std::fs::read_to_string(f).unwrap_or_else(|e| panic!("{}: {e}", f.display())) + "\n")
        .collect()
}

/// Every map the decoder reads is checked against a key list of `SPEC_KEYS`, or is one of the
/// name-keyed maps (`joints.overrides`, `cost.Q`, `cost.R`, `cost.terminal`) that `SPEC_KEYS`
/// lists with placeholders.
#[test]
fn every_map_of_the_decoder_is_in_spec_keys() {
    let source = decoder_source();
    let start = source.find("pub const SPEC_KEYS").expect("SPEC_KEYS is defined in src/decode/");
    let table = &source[start..start + source[start..].find("];").expect("SPEC_KEYS ends")];
    let mut named_calls = 0;
    let mut used: BTreeSet<&str> = BTreeSet::new();
    for (at, _) in source.match_indices(".fields(") {
        let end = source[at..].char_indices().nth(200).map_or(source.len(), |(i, _)| at + i);
        let call = &source[at..end];
        let args = call.split_once(',').map_or("", |(_, rest)| rest.trim_start());
        if let Some(rest) = args.strip_prefix("Some(") {
            let end = rest.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(rest.len());
            let name = &rest[..end];
            assert!(
                table.contains(&format!(" {name})")),
                "src/decode/ checks a map against `{name}`, which SPEC_KEYS does not list:\n{call}"
            );
            used.insert(name);
        } else if args.starts_with("None") {
            // The map's description, in the call or in the function before it.
            let function = &source[source[..at].rfind("fn ").unwrap_or(0)..end];
            let named = ["`joints.overrides`", "`joints.couplings`", "`cost.{which}`"];
            named_calls += 1;
            assert!(
                named.iter().any(|n| function.contains(n)),
                "src/decode/ reads a map without a key list that SPEC_KEYS does not describe:\n{call}"
            );
        } else {
            panic!("cannot read this call of src/decode/:\n{call}");
        }
    }
    for section in ["joints.overrides", "joints.couplings", "cost.Q", "cost.R", "cost.terminal"] {
        assert!(
            SPEC_KEYS.iter().any(|(s, _)| *s == section),
            "SPEC_KEYS lists the name-keyed map `{section}`"
        );
    }
    // And every key list of SPEC_KEYS is one the decoder checks a map against.
    let listed: BTreeSet<&str> = table
        .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .filter(|w| w.ends_with("_KEYS") && *w != "SPEC_KEYS")
        .collect();
    assert_eq!(listed, used, "the key lists of SPEC_KEYS and those of the `fields` calls of src/decode/");
    assert_eq!(
        named_calls, 3,
        "maps of src/decode/ keyed by names: `joints.overrides`, `joints.couplings` and `cost.{{Q, R, terminal}}`"
    );
}

/// Every fenced YAML block of the document.
fn yaml_blocks() -> Vec<Block> {
    fences::yaml_blocks(DOC, DOC_PATH)
}

/// Copies the URDFs of `generated/robots/<robot>/` into `dir/robots/<robot>/`.
fn copy_robots(dir: &Path) {
    let robots = Path::new(env!("CARGO_MANIFEST_DIR")).join("../generated/robots");
    for entry in std::fs::read_dir(&robots).expect("generated/robots is readable") {
        let robot = entry.expect("a directory entry").path();
        if !robot.is_dir() {
            continue;
        }
        let to = dir.join("robots").join(robot.file_name().expect("a robot directory name"));
        std::fs::create_dir_all(&to).expect("a temporary robot directory");
        for file in std::fs::read_dir(&robot).expect("a readable robot directory") {
            let file = file.expect("a directory entry").path();
            if file.extension().is_some_and(|e| e == "urdf") {
                std::fs::copy(&file, to.join(file.file_name().expect("a file name"))).expect("URDF copied");
            }
        }
    }
}

/// A fresh temporary directory laid out as `generated/`: `specs/` and `robots/<robot>/*.urdf`
/// (one per process, so that concurrent test runs do not share it).
fn workdir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}-{}", std::process::id()));
    if dir.exists() {
        std::fs::remove_dir_all(&dir).expect("old temporary directory removed");
    }
    std::fs::create_dir_all(dir.join("specs")).expect("temporary directory created");
    copy_robots(&dir);
    dir
}

#[test]
fn every_complete_example_loads() {
    let blocks = yaml_blocks();
    let dir = workdir("spec_doc_examples");
    let mut failures = Vec::new();
    let (mut loaded, mut with_urdf) = (0, 0);
    for b in &blocks {
        let complete = b.text.lines().any(|l| l.starts_with("robot:"));
        if b.fragment {
            continue;
        }
        if !complete {
            failures.push(format!(
                "{DOC_PATH}:{}: this ```yaml block has no top-level `robot:`: make it a complete spec or mark it ```yaml fragment",
                b.line
            ));
            continue;
        }
        let path = dir.join("specs").join(format!("example_line_{}.yaml", b.line));
        std::fs::write(&path, &b.text).expect("example written");
        match mpc_spec::load(&path) {
            Ok(p) => {
                loaded += 1;
                with_urdf += usize::from(p.inputs.len() > 1);
            }
            Err(report) => {
                failures.push(format!("{DOC_PATH}:{}: the example does not load:\n{report}", b.line))
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    assert!(loaded >= 2 && with_urdf >= 1, "{loaded} complete examples, {with_urdf} with a URDF");
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!("{loaded} complete examples of {DOC_PATH} loaded ({with_urdf} with a URDF)");
}

/// The default cell of a key row.
fn default_cell(path: &str) -> String {
    let rows = tables("key");
    let row = rows.iter().find(|r| row_path(r) == path).unwrap_or_else(|| panic!("no row for `{path}`"));
    row.cells[2].clone()
}

/// The first backticked value of a key row's default cell, as a number.
fn documented_default(path: &str) -> f64 {
    let cell = default_cell(path);
    let value =
        cell.split('`').nth(1).unwrap_or_else(|| panic!("`{path}`: no `value` in the default {cell:?}"));
    value.parse().unwrap_or_else(|_| panic!("`{path}`: the default {value:?} is not a number"))
}

#[test]
fn documented_defaults_are_the_decoders() {
    let dir = workdir("spec_doc_defaults");
    // Every optional key left out.
    let spec = "robot: defaults
urdf: ../robots/tiago/tiago.urdf
base: { type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.0 }
joints:
  chain: { root: base_footprint, tip: arm_tool_link }
horizon: { steps: 10, dt: 0.1 }
cost:
  Q: { \"*\": 1.0 }
  R: { \"*\": 0.1 }
end_effector: { link: arm_tool_link, position_weight: 1.0 }
collision_spheres:
  - { link: arm_4_link, radius: 0.05 }
obstacles: { count: 2, d_safe: 0.4, gamma: 0.5, cbf_stages: 3, slack_weight: 100.0 }
";
    let path = dir.join("specs/defaults.yaml");
    std::fs::write(&path, spec).expect("spec written");
    let p: Problem = mpc_spec::load(&path).unwrap_or_else(|r| panic!("{r}"));
    let o = p.obstacles.as_ref().expect("obstacles");
    let k = p.kinematics.as_ref().expect("kinematics");
    let e = k.end_effector.as_ref().expect("end effector");
    let checks: [(&str, f64); 10] = [
        ("solver.tolerance", p.solver.tolerance),
        ("solver.acceptable_tolerance", p.solver.acceptable_tolerance),
        ("solver.max_iterations", p.solver.max_iterations as f64),
        ("solver.time_limit", p.solver.time_limit),
        ("obstacles.voxel_size", o.voxel_size),
        ("obstacles.dimension", o.dimension as f64),
        ("obstacles.sphere_margin", o.sphere_margin),
        ("end_effector.orientation_weight", e.orientation_weight),
        ("end_effector.terminal_position_weight", e.terminal_position_weight),
        ("end_effector.terminal_orientation_weight", e.terminal_orientation_weight),
    ];
    for (key, actual) in checks {
        assert_eq!(documented_default(key), actual, "the default of `{key}` in {DOC_PATH}");
    }
    // acceptable_tolerance follows a larger tolerance.
    let loose = spec.to_string() + "solver: { tolerance: 1.0e-3 }\n";
    std::fs::write(&path, loose).expect("spec written");
    let q = mpc_spec::load(&path).unwrap_or_else(|r| panic!("{r}"));
    assert_eq!(q.solver.acceptable_tolerance, 1.0e-3);
    assert!(default_cell("solver.acceptable_tolerance").contains("or `tolerance` when that is larger"));
    // Vectors, points and booleans.
    assert_eq!(e.offset, [0.0; 3]);
    assert_eq!(default_cell("end_effector.offset"), "`[0, 0, 0]`");
    assert_eq!(k.spheres[0].center, [0.0; 3]);
    assert_eq!(default_cell("collision_spheres[].center"), "`[0, 0, 0]`");
    let [point] = o.points.as_slice() else { panic!("one default point: {:?}", o.points) };
    assert_eq!(
        (point.name.as_str(), point.location),
        ("base_center", PointLocation::BaseFrame { x: 0.0, y: 0.0 })
    );
    assert!(default_cell("obstacles.points").contains("`base_center` at (0, 0)"));
    assert!(p.states.iter().all(|s| !s.bounded), "joints.position_bounds defaults to false");
    assert_eq!(default_cell("joints.position_bounds"), "`false`");
    // The angle convention: the heading wraps, TIAGo's revolute joints do not (a continuous
    // joint wraps: tests/wrap.rs).
    let theta = p.states.iter().find(|s| s.name == "theta").expect("a heading");
    assert!(theta.wraps);
    assert!(default_cell("base.wrap_heading").starts_with("`true`"));
    let revolute = mpc_spec::StateKind::Joint(mpc_spec::JointType::Revolute);
    assert!(p.states.iter().filter(|s| s.kind == revolute).count() >= 7);
    assert!(p.states.iter().filter(|s| s.kind == revolute).all(|s| !s.wraps));
    for key in ["joints.list[].wrap", "joints.overrides.<joint>.wrap"] {
        let cell = default_cell(key);
        assert!(
            cell.contains("`false` for a revolute") || cell.contains("`false` for `revolute`"),
            "{key}: {cell}"
        );
    }
    assert!(!p.has_terminal_cost && p.dynamics_slack.is_none());
    // `self_collision` without `margin` (the base against the forearm, five joints apart).
    let paired = spec.replace(
        "  - { link: arm_4_link, radius: 0.05 }\n",
        "  - { link: arm_4_link, radius: 0.05 }\n  - { link: base_link, radius: 0.2 }\n",
    ) + "self_collision: { auto: true }\n";
    std::fs::write(&path, paired).expect("spec written");
    let k = mpc_spec::load(&path).unwrap_or_else(|r| panic!("{r}")).kinematics.expect("kinematics");
    assert_eq!(k.self_pairs, [(0, 1)]);
    assert_eq!(documented_default("self_collision.margin"), k.self_margin);
    assert!(k.spheres.iter().all(|s| s.name.is_none()));
    assert_eq!(default_cell("collision_spheres[].name"), "none (unnamed)");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_error_code_is_documented() {
    let rows = tables("code");
    let documented: Vec<&str> = rows.iter().map(|r| r.cells[0].trim_matches('`')).collect();
    let codes: Vec<&str> = ErrorKind::ALL.iter().map(|k| k.code()).collect();
    assert_eq!(documented, codes, "the error-code table of {DOC_PATH} (in ErrorKind order)");
}

#[test]
fn the_documented_report_is_the_decoders() {
    // cargo runs tests in mpc-spec/: the path as the document shows it.
    let report = match mpc_spec::load("tests/ui/three-mistakes.yaml") {
        Ok(_) => panic!("tests/ui/three-mistakes.yaml loads"),
        Err(r) => r.to_string(),
    };
    assert!(
        DOC.contains(&format!("```text\n{report}\n```")),
        "{DOC_PATH} should show this report:\n{report}"
    );
}
