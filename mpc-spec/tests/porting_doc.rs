//! `docs/porting.md` and its specs in `docs/porting/` against the decoder:
//!
//! - every `docs/porting/*.yaml` loads with [`mpc_spec::load`] (its URDF paths point into
//!   `generated/robots/`, relative to the spec);
//! - every ` ```yaml ` block of the guide that is a whole spec (a top-level `robot:`) is either
//!   byte-identical to one of the files of `docs/porting/` or loads when written beside them (so
//!   that its relative URDF path resolves as the files' do); ` ```yaml fragment ` blocks and
//!   blocks without `robot:` are parts of a spec and skipped;
//! - every `docs/porting/*.yaml` is named in the guide.
//!
//! That each of these specs also *generates* is checked by `tests/tests/porting_specs.rs` (this
//! crate cannot depend on the code generator).

use std::path::{Path, PathBuf};

#[path = "common/fences.rs"]
mod fences;
use fences::Block;

const GUIDE: &str = include_str!("../../docs/porting.md");
const GUIDE_PATH: &str = "docs/porting.md";

fn porting_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/porting")
}

/// The `docs/porting/*.yaml` files, sorted.
fn porting_specs() -> Vec<PathBuf> {
    let mut specs: Vec<PathBuf> = std::fs::read_dir(porting_dir())
        .expect("docs/porting is readable")
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
        .collect();
    specs.sort();
    specs
}

/// Every fenced YAML block of the document.
fn yaml_blocks() -> Vec<Block> {
    fences::yaml_blocks(GUIDE, GUIDE_PATH)
}

/// A fresh temporary directory with the repository's layout around `docs/porting/`: an empty
/// `docs/porting/` and copies of the URDFs of `generated/robots/<robot>/`.
fn workdir() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("porting_doc-{}", std::process::id()));
    if dir.exists() {
        std::fs::remove_dir_all(&dir).expect("old temporary directory removed");
    }
    std::fs::create_dir_all(dir.join("docs/porting")).expect("temporary directory created");
    let robots = Path::new(env!("CARGO_MANIFEST_DIR")).join("../generated/robots");
    for entry in std::fs::read_dir(&robots).expect("generated/robots is readable") {
        let robot = entry.expect("a directory entry").path();
        if !robot.is_dir() {
            continue;
        }
        let to = dir.join("generated/robots").join(robot.file_name().expect("a robot directory name"));
        std::fs::create_dir_all(&to).expect("a temporary robot directory");
        for file in std::fs::read_dir(&robot).expect("a readable robot directory") {
            let file = file.expect("a directory entry").path();
            if file.extension().is_some_and(|e| e == "urdf") {
                std::fs::copy(&file, to.join(file.file_name().expect("a file name"))).expect("URDF copied");
            }
        }
    }
    dir
}

#[test]
fn every_porting_spec_loads() {
    let specs = porting_specs();
    assert!(specs.len() >= 4, "docs/porting/ holds {} specs", specs.len());
    let mut failures = Vec::new();
    for path in &specs {
        match mpc_spec::load(path) {
            Ok(p) => {
                assert!(p.inputs.len() > 1, "{}: a porting spec reads its URDF", path.display());
                eprintln!("{}: {} states, {} controls", path.display(), p.states.len(), p.controls.len());
            }
            Err(report) => failures.push(format!("{} does not load:\n{report}", path.display())),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn every_whole_spec_of_the_guide_loads_or_is_a_porting_spec() {
    let files: Vec<(PathBuf, String)> = porting_specs()
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).expect("a readable spec");
            (p, text)
        })
        .collect();
    let dir = workdir();
    let mut failures = Vec::new();
    let (mut identical, mut loaded) = (0, 0);
    for b in yaml_blocks() {
        if b.fragment || !b.text.lines().any(|l| l.starts_with("robot:")) {
            continue;
        }
        if files.iter().any(|(_, text)| *text == b.text) {
            identical += 1;
            continue;
        }
        // Beside the porting specs, in a copy of the layout: `../../generated/robots/...` resolves.
        let path = dir.join("docs/porting").join(format!("guide_line_{}.yaml", b.line));
        std::fs::write(&path, &b.text).expect("the block written");
        match mpc_spec::load(&path) {
            Ok(_) => loaded += 1,
            Err(report) => failures.push(format!(
                "{GUIDE_PATH}:{} (under {:?}): a whole spec that is neither a file of docs/porting/ nor loads:\n{report}",
                b.line, b.section
            )),
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    assert!(identical + loaded >= 1, "the guide shows no whole spec");
    eprintln!("{GUIDE_PATH}: {identical} whole specs identical to docs/porting/ files, {loaded} more load");
}

#[test]
fn every_porting_spec_is_named_in_the_guide() {
    for path in porting_specs() {
        let name = path.file_name().expect("a file name").to_string_lossy().into_owned();
        assert!(
            GUIDE.contains(&format!("docs/porting/{name}")) || GUIDE.contains(&format!("porting/{name}")),
            "{GUIDE_PATH} does not mention docs/porting/{name}"
        );
    }
}

/// The guide's HSR-B, Stretch and Panda specs are the reference specs of `generated/specs/`
/// (compiled into `mpc-generated` and cross-checked against the generic solver there): the same
/// file but for the URDF path, which each gives relative to itself.
#[test]
fn the_guides_robots_are_the_reference_specs() {
    let generated = Path::new(env!("CARGO_MANIFEST_DIR")).join("../generated/specs");
    for robot in ["hsrb", "stretch", "panda"] {
        let guide = std::fs::read_to_string(porting_dir().join(format!("{robot}.yaml"))).expect("guide spec");
        let reference =
            std::fs::read_to_string(generated.join(format!("{robot}.yaml"))).expect("reference spec");
        let seen_from_generated = guide.replace("urdf: ../../generated/robots/", "urdf: ../robots/");
        assert_eq!(
            seen_from_generated, reference,
            "docs/porting/{robot}.yaml and generated/specs/{robot}.yaml differ beyond the URDF path: copy one over the other"
        );
    }
}
