//! Shared by the scenario tests: the fenced blocks of docs/scenarios.md and the `SpecFacts` of
//! the reference specs.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use mpc_sim::scenario::SpecFacts;

/// docs/scenarios.md.
pub const DOC: &str = include_str!("../../../docs/scenarios.md");

pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

/// The fenced blocks of `lang` in the doc: (line of the opening fence, text).
pub fn blocks(doc: &str, lang: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut open: Option<(usize, String)> = None;
    for (i, line) in doc.lines().enumerate() {
        match &mut open {
            None if line.trim_start() == format!("```{lang}") => open = Some((i + 1, String::new())),
            None => {}
            Some(_) if line.trim_start() == "```" => out.push(open.take().unwrap()),
            Some((_, text)) => {
                text.push_str(line);
                text.push('\n');
            }
        }
    }
    assert!(open.is_none(), "an unclosed ```{lang} block");
    out
}

/// The links of a URDF: a small scan of its `<link name="...">` tags.
pub fn urdf_links(urdf: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(urdf).unwrap_or_else(|e| panic!("{}: {e}", urdf.display()));
    let mut links = Vec::new();
    let mut rest = text.as_str();
    while let Some(i) = rest.find("<link") {
        rest = &rest[i + 5..];
        if !rest.starts_with(|c: char| c.is_whitespace()) {
            continue;
        }
        let tag = &rest[..rest.find('>').unwrap_or(rest.len())];
        if let Some(n) = tag.find("name=\"") {
            let name = &tag[n + 6..];
            links.push(name[..name.find('"').unwrap()].to_string());
        }
    }
    links
}

/// The spec's `urdf:` line, resolved against the spec's directory.
pub fn urdf_of(spec: &Path) -> Option<PathBuf> {
    let text = std::fs::read_to_string(spec).unwrap();
    let line = text.lines().find(|l| l.starts_with("urdf:"))?;
    let value = line["urdf:".len()..].split('#').next().unwrap().trim();
    Some(spec.parent().unwrap().join(value))
}

/// What `check` needs of a reference spec: the state names, obstacle dimension and whether it
/// has an end effector from the module `build.rs` compiled from that spec file, the links from
/// the URDF it names.
pub fn facts(spec: &str) -> SpecFacts {
    use mpc_generated as g;
    let (names, obs_dim, nobs, nt): (&[&str], usize, usize, usize) = match spec {
        "tiago_wb" => (&g::tiago_wb::STATE_NAMES, g::tiago_wb::OBS_DIM, g::tiago_wb::NOBS, g::tiago_wb::NT),
        "fetch_safe" => {
            (&g::fetch_safe::STATE_NAMES, g::fetch_safe::OBS_DIM, g::fetch_safe::NOBS, g::fetch_safe::NT)
        }
        "stretch" => (&g::stretch::STATE_NAMES, g::stretch::OBS_DIM, g::stretch::NOBS, g::stretch::NT),
        "hsrb" => (&g::hsrb::STATE_NAMES, g::hsrb::OBS_DIM, g::hsrb::NOBS, g::hsrb::NT),
        "panda" => (&g::panda::STATE_NAMES, g::panda::OBS_DIM, g::panda::NOBS, g::panda::NT),
        other => panic!("no facts for the spec `{other}`"),
    };
    let path = root().join(format!("generated/specs/{spec}.yaml"));
    let links = urdf_of(&path).map(|u| urdf_links(&u)).unwrap_or_default();
    SpecFacts {
        spec: path,
        robot: spec.to_string(),
        state_names: names.iter().map(|s| s.to_string()).collect(),
        moving_base: names.starts_with(&["x", "y", "theta"]),
        end_effector: nt > 0,
        obstacle_dim: if nobs > 0 { obs_dim } else { 0 },
        links,
    }
}

/// The spec named on an example's first line (`# mpc simulate --spec generated/specs/X.yaml`).
pub fn spec_of(example: &str) -> Option<String> {
    let first = example.lines().next()?;
    let at = first.find("generated/specs/")? + "generated/specs/".len();
    let rest = &first[at..];
    Some(rest[..rest.find(".yaml")?].to_string())
}
