//! URDF reading (with `urdf-rs`) and kinematic chain extraction.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

pub(crate) use urdf_rs::{Joint, JointType, Robot};

/// A parsed URDF with its text (kept to locate elements for diagnostics).
#[derive(Debug)]
pub(crate) struct Urdf {
    /// The path as resolved from the spec (never made absolute).
    pub path: PathBuf,
    /// The file's text.
    pub text: String,
    /// The parsed robot.
    pub robot: Robot,
}

/// Why a URDF could not be loaded.
#[derive(Debug)]
pub(crate) enum ReadError {
    /// The file could not be read.
    Io(std::io::Error),
    /// urdf-rs rejected the text (its message).
    Parse(String),
}

/// Reads and parses a URDF file.
pub(crate) fn read(path: &Path) -> Result<Urdf, ReadError> {
    let text = std::fs::read_to_string(path).map_err(ReadError::Io)?;
    parse(path, text)
}

/// Parses URDF text named `path`.
pub(crate) fn parse(path: &Path, text: String) -> Result<Urdf, ReadError> {
    // urdf-rs's XML layer is not ours to trust with arbitrary input: never let it take us down.
    let parsed = std::panic::catch_unwind(|| urdf_rs::read_from_string(&text));
    match parsed {
        Ok(Ok(robot)) => Ok(Urdf { path: path.to_path_buf(), text, robot }),
        Ok(Err(e)) => Err(ReadError::Parse(e.to_string())),
        Err(_) => Err(ReadError::Parse("the URDF parser failed on this file".to_string())),
    }
}

/// Why a chain could not be extracted.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum ChainError {
    /// The root (`is_root`) or tip link is not in the URDF.
    UnknownLink { link: String, is_root: bool },
    /// Walking up from the tip never reaches the root; `top` is where the walk ended.
    NotBelow { top: String },
}

impl Urdf {
    /// Every link name: `<link>` elements and links named by joints, in file order.
    pub fn link_names(&self) -> Vec<&str> {
        let mut seen = HashSet::new();
        let mut out = Vec::new();
        let from_joints =
            self.robot.joints.iter().flat_map(|j| [j.parent.link.as_str(), j.child.link.as_str()]);
        for name in self.robot.links.iter().map(|l| l.name.as_str()).chain(from_joints) {
            if seen.insert(name) {
                out.push(name);
            }
        }
        out
    }

    /// The joint with this name.
    pub fn joint(&self, name: &str) -> Option<&Joint> {
        self.robot.joints.iter().find(|j| j.name == name)
    }

    /// The joints from `root` down to `tip`, in root-to-tip order (fixed joints included).
    pub fn chain(&self, root: &str, tip: &str) -> Result<Vec<&Joint>, Vec<ChainError>> {
        let links: HashSet<&str> = self.link_names().into_iter().collect();
        let mut errors = Vec::new();
        for (link, is_root) in [(root, true), (tip, false)] {
            if !links.contains(link) {
                errors.push(ChainError::UnknownLink { link: link.to_string(), is_root });
            }
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        let mut parent_joint: HashMap<&str, &Joint> = HashMap::new();
        for j in &self.robot.joints {
            parent_joint.entry(j.child.link.as_str()).or_insert(j);
        }
        let mut chain = Vec::new();
        let mut link = tip;
        while link != root {
            let Some(j) = parent_joint.get(link) else {
                return Err(vec![ChainError::NotBelow { top: link.to_string() }]);
            };
            if chain.len() > self.robot.joints.len() {
                // A cycle in the joint graph.
                return Err(vec![ChainError::NotBelow { top: link.to_string() }]);
            }
            chain.push(*j);
            link = j.parent.link.as_str();
        }
        chain.reverse();
        Ok(chain)
    }

    /// Location (1-based line, column, width) of the `name="..."` attribute of the `<element>`
    /// with this name, if it can be found in the text.
    pub fn locate(&self, element: &str, name: &str) -> Option<(usize, usize, usize)> {
        locate(&self.text, element, name)
    }

    /// The text of a 1-based line.
    pub fn line(&self, line: usize) -> Option<&str> {
        line.checked_sub(1).and_then(|i| self.text.lines().nth(i))
    }
}

/// See [`Urdf::locate`].
pub(crate) fn locate(text: &str, element: &str, name: &str) -> Option<(usize, usize, usize)> {
    let open = format!("<{element}");
    let mut from = 0;
    while let Some(rel) = text.get(from..).and_then(|t| t.find(&open)) {
        let start = from + rel;
        from = start + open.len();
        // The tag name must end here (`<joint ` not `<jointx`).
        if !text[from..].starts_with(|c: char| c.is_whitespace()) {
            continue;
        }
        let end = text[from..].find('>').map_or(text.len(), |e| from + e);
        let tag = &text[from..end];
        let mut search = 0;
        while let Some(p) = tag[search..].find("name") {
            let at = search + p;
            search = at + 4;
            let before_ok = tag[..at].ends_with(|c: char| c.is_whitespace());
            let rest = tag[at + 4..].trim_start();
            let Some(rest) = rest.strip_prefix('=') else { continue };
            let rest = rest.trim_start();
            let Some(q) = rest.chars().next().filter(|c| *c == '"' || *c == '\'') else { continue };
            let value_and_more = &rest[1..];
            let Some(close) = value_and_more.find(q) else { continue };
            if before_ok && &value_and_more[..close] == name {
                let abs = from + at;
                let line_start = text[..abs].rfind('\n').map_or(0, |i| i + 1);
                let line = text[..abs].matches('\n').count() + 1;
                let column = text[line_start..abs].chars().count() + 1;
                let attr_end = from + (tag.len() - value_and_more.len()) + close + 1;
                let width = text[abs..attr_end].chars().count();
                return Some((line, column, width));
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiago() -> Urdf {
        match read(Path::new("../generated/robots/tiago/tiago.urdf")) {
            Ok(u) => u,
            Err(e) => panic!("cannot read the TIAGo URDF: {e:?}"),
        }
    }

    #[test]
    fn tiago_arm_chain() {
        let urdf = tiago();
        let chain = urdf.chain("base_footprint", "arm_tool_link").expect("chain");
        let movable: Vec<&str> =
            chain.iter().filter(|j| j.joint_type != JointType::Fixed).map(|j| j.name.as_str()).collect();
        assert_eq!(
            movable,
            [
                "torso_lift_joint",
                "arm_1_joint",
                "arm_2_joint",
                "arm_3_joint",
                "arm_4_joint",
                "arm_5_joint",
                "arm_6_joint",
                "arm_7_joint"
            ]
        );
        assert!(chain.iter().all(|j| !j.name.contains("caster") && !j.name.contains("wheel")));
        assert_eq!(chain.first().map(|j| j.parent.link.as_str()), Some("base_footprint"));
        assert_eq!(chain.last().map(|j| j.child.link.as_str()), Some("arm_tool_link"));
        let torso = urdf.joint("torso_lift_joint").expect("torso");
        assert_eq!(torso.joint_type, JointType::Prismatic);
        assert_eq!((torso.limit.lower, torso.limit.upper, torso.limit.velocity), (0.0, 0.35, 0.07));
    }

    #[test]
    fn chain_errors() {
        let urdf = tiago();
        match urdf.chain("base_footprint", "arm_tool_lnk") {
            Err(e) => {
                assert_eq!(e, vec![ChainError::UnknownLink { link: "arm_tool_lnk".into(), is_root: false }])
            }
            Ok(_) => panic!("expected an error"),
        }
        match urdf.chain("arm_tool_link", "base_footprint") {
            Err(e) => assert_eq!(e, vec![ChainError::NotBelow { top: "base_footprint".into() }]),
            Ok(_) => panic!("expected an error"),
        }
        // Head and arm are siblings below the torso.
        assert!(urdf.chain("head_1_link", "arm_tool_link").is_err());
        assert_eq!(urdf.chain("arm_7_link", "arm_7_link").map(|c| c.len()).ok(), Some(0));
    }

    #[test]
    fn locate_elements() {
        let text = "<robot name=\"r\">\n  <link name=\"a\"/>\n  <joint type=\"fixed\" name='j1'>\n  </joint>\n  <jointx name=\"j2\"/>\n</robot>\n";
        assert_eq!(locate(text, "link", "a"), Some((2, 9, 8)));
        assert_eq!(locate(text, "joint", "j1"), Some((3, 23, 9)));
        assert_eq!(locate(text, "joint", "j2"), None);
        assert_eq!(locate(text, "joint", "a"), None);
        let urdf = tiago();
        let (line, _, _) = urdf.locate("joint", "arm_1_joint").expect("arm_1_joint");
        assert!(urdf.line(line).is_some_and(|l| l.contains("name=\"arm_1_joint\"")));
    }
}
