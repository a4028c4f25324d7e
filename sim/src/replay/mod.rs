//! `replay.html`: a closed-loop run as one self-contained page that draws it in 3-D with
//! three.js (vendored in `sim/assets/replay/`, see `tools/three/README.md`), offline from
//! `file://`, with the run's data embedded.
//!
//! The page shows, at every control step, the robot (each link of the URDF's tree at its pose,
//! from the frame's state), the collision spheres, the base circles, the world's boxes and
//! walls, the sensed and the used obstacle points, the targets, the executed base and
//! end-effector paths and the solve's predicted plan; both modes when the run compared them.
//! [`Replay::html`] builds it; the data's format is in `docs/replay.md`.
//!
//! [`from_runs`] turns each kind of run (the Fetch demo's [`crate::Run`], the reach demo's
//! [`crate::reach::ReachRun`], a scenario's [`crate::scenario_run::ScenarioRun`]) into a
//! [`Track`].

pub mod from_runs;
mod pack;

use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use crate::world::World;

/// The page's file name in a run's output folder.
pub const FILE: &str = "replay.html";

/// The page around the data: its layout, styles and controls.
const TEMPLATE: &str = include_str!("../../assets/replay/template.html");
/// The viewer: reads the data, builds the scene, runs the controls.
const APP: &str = include_str!("../../assets/replay/app.js");
/// three.js (and its orbit controls), bundled into one classic script by `tools/three`.
const THREE: &str = include_str!("../../assets/replay/three.min.js");

/// One control step as the page shows it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Frame {
    /// Time at the step's start (s).
    pub t: f64,
    /// The state the step's solve started from (the robot is drawn at it).
    pub x: Vec<f64>,
    /// Solve time (s).
    pub solve_time: f64,
    /// Newton steps.
    pub iterations: usize,
    /// The solver's status, as `Debug` prints it.
    pub status: String,
    /// The smallest true clearance of any body at the step's end (m).
    pub clearance: f64,
    /// The end effector's position at `x` (none without a task).
    pub ee: Option<[f64; 3]>,
    /// The collision spheres' centres at `x` (map frame).
    pub spheres: Vec<[f64; 3]>,
    /// The plan's base poses `[x, y, theta]`, stages 0..=N (empty for a fixed base).
    pub plan_base: Vec<[f64; 3]>,
    /// The plan's end-effector positions, stages 0..=N (empty without a task).
    pub plan_ee: Vec<[f64; 3]>,
    /// The points the sensor returned at this step (map frame; empty between its frames).
    pub sensed: Vec<[f64; 3]>,
    /// The obstacle points the solve used (map frame; 2-D points at `z = 0`).
    pub used: Vec<[f64; 3]>,
}

/// One mode's run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Track {
    /// Its name, e.g. `whole-body` or `drive-then-reach`.
    pub name: String,
    /// Control period (s).
    pub dt: f64,
    /// Every step.
    pub frames: Vec<Frame>,
}

/// A run as its page draws it.
#[derive(Debug, Clone, PartialEq)]
pub struct Replay {
    /// The page's title.
    pub title: String,
    /// The robot: its links, joints and shapes, the state's layout, the base circles and the
    /// sphere radii (the format of `docs/replay.md`, made by `mpc_cli`'s `replay_model`).
    pub robot: Value,
    /// The world.
    pub world: World,
    /// The end-effector targets (map frame).
    pub targets: Vec<[f64; 3]>,
    /// The modes' runs (one, or whole-body and drive-then-reach).
    pub tracks: Vec<Track>,
}

impl Replay {
    /// The page's data, as the viewer reads it.
    pub fn to_json(&self) -> Value {
        let w = &self.world;
        let walls: Vec<[f64; 4]> = w.walls.iter().map(|s| [s.x0, s.y0, s.x1, s.y1]).collect();
        let boxes: Vec<[f64; 6]> = w.boxes.iter().map(|b| [b.x0, b.x1, b.y0, b.y1, b.z0, b.z1]).collect();
        json!({
            "format": "mpc-replay/1",
            "title": self.title,
            "robot": self.robot,
            "world": { "walls": walls, "wall_height": w.wall_height, "boxes": boxes },
            "targets": self.targets,
            "tracks": self.tracks.iter().map(pack::track).collect::<Vec<_>>(),
        })
    }

    /// The whole page: the template with three.js, the viewer and the data inlined. The data
    /// sits in a `<script type="application/json">`, every `<` written `\u003c`, so that no
    /// name in it (a link's, a file's) can close the element.
    pub fn html(&self) -> String {
        let data = self.to_json().to_string().replace('<', "\\u003c");
        // Each piece replaces one placeholder, in this order, so that text inside a piece
        // that looks like a later placeholder is never replaced.
        let (head, rest) = TEMPLATE.split_once("/*@THREE@*/").unwrap_or((TEMPLATE, ""));
        let (mid, rest) = rest.split_once("/*@APP@*/").unwrap_or((rest, ""));
        let (data_head, tail) = rest.split_once("@DATA@").unwrap_or((rest, ""));
        let title = escape_html(&self.title);
        let mut out = String::with_capacity(THREE.len() + APP.len() + data.len() + TEMPLATE.len());
        out.push_str(&head.replace("@TITLE@", &title));
        out.push_str(&THREE.replace("</script", "<\\/script"));
        out.push_str(mid);
        out.push_str(&APP.replace("</script", "<\\/script"));
        out.push_str(data_head);
        out.push_str(&data);
        out.push_str(tail);
        out
    }

    /// Writes [`FILE`] into `dir` atomically; returns its path.
    ///
    /// # Errors
    /// When the file cannot be written.
    pub fn write(&self, dir: impl AsRef<Path>) -> std::io::Result<PathBuf> {
        let path = dir.as_ref().join(FILE);
        crate::files::write_atomic(&path, self.html().as_bytes())?;
        Ok(path)
    }
}

/// `s` with `&`, `<`, `>` and `"` as entities.
fn escape_html(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn replay(title: &str, link: &str) -> Replay {
        let frame = Frame {
            t: 0.1,
            x: vec![0.1 + 0.2, -1.0 / 3.0, 2.5],
            solve_time: 1e-3,
            iterations: 4,
            status: "Converged".into(),
            clearance: 0.25,
            ee: Some([1.0, 2.0, 3.0]),
            spheres: vec![[0.5, 0.25, 1.125]],
            plan_base: vec![[0.0, 0.0, 0.0], [0.1, 0.0, 0.01]],
            plan_ee: vec![[1.0, 2.0, 3.0], [1.5, 2.0, 3.0]],
            sensed: vec![[1.004, 2.0, 0.25], [1.006, 2.0, 0.25], [400.0, 0.0, 0.0]],
            used: vec![[1.0, 2.0, 0.0]],
        };
        Replay {
            title: title.into(),
            robot: json!({ "links": [{ "name": link, "parent": null, "joint": null, "shapes": [] }] }),
            world: World::default(),
            targets: vec![[1.0, 2.0, 3.0]],
            tracks: vec![Track { name: "whole-body".into(), dt: 0.1, frames: vec![frame.clone(), frame] }],
        }
    }

    /// A hostile name cannot close the data's `<script>` or the title: the page has exactly its
    /// three `</script>` closers, and the name comes back whole from the JSON.
    #[test]
    fn no_name_can_close_the_data_script() {
        let evil = "</script><script>alert(1)</script><!--";
        let html = replay(evil, evil).html();
        assert_eq!(html.matches("</script").count(), 3, "three scripts, no more");
        assert!(!html.contains("<script>alert"));
        assert!(html.contains("<title>&lt;/script&gt;&lt;script&gt;alert(1)&lt;/script&gt;&lt;!--</title>"));
        let start = html.find("id=\"replay-data\">").unwrap() + "id=\"replay-data\">".len();
        let end = start + html[start..].find("</script>").unwrap();
        let data: Value = serde_json::from_str(&html[start..end]).unwrap();
        assert_eq!(data["robot"]["links"][0]["name"], evil);
        assert_eq!(data["title"], evil);
    }

    /// Nothing is fetched: a content security policy of `default-src 'none'`, no element that
    /// loads a file, and the three pieces inlined.
    #[test]
    fn the_page_is_one_file() {
        let html = replay("t", "l").html();
        assert!(html.contains("content=\"default-src 'none'; script-src 'unsafe-inline'"));
        for tag in ["<link", "<img", "<iframe", " src=", "<script src", "import("] {
            assert!(!html.contains(tag), "{tag}");
        }
        assert!(html.contains("var MPC_THREE=") && html.contains("window.replay = api"));
        assert!(!html.contains("/*@THREE@*/") && !html.contains("/*@APP@*/") && !html.contains("@DATA@"));
    }

    /// States are exact JSON numbers; the packed series decode to their values (f32); sensed
    /// points are centimetres, one per 2 cm cell, farther than ±327 m left out.
    #[test]
    fn the_data_round_trips() {
        use base64::Engine;
        let v = replay("t", "l").to_json();
        let t = &v["tracks"][0];
        assert_eq!(t["x"][0][0].as_f64(), Some(0.1 + 0.2));
        assert_eq!(t["x"][0][1].as_f64(), Some(-1.0 / 3.0));
        let b = |s: &Value| base64::engine::general_purpose::STANDARD.decode(s.as_str().unwrap()).unwrap();
        let f: Vec<f32> =
            b(&t["plan_ee"]["data"]).chunks(4).map(|c| f32::from_le_bytes(c.try_into().unwrap())).collect();
        assert_eq!(f, [1.0, 2.0, 3.0, 1.5, 2.0, 3.0, 1.0, 2.0, 3.0, 1.5, 2.0, 3.0]);
        assert_eq!(t["plan_ee"]["count"], json!([2, 2]));
        let s: Vec<i16> =
            b(&t["sensed"]["data"]).chunks(2).map(|c| i16::from_le_bytes(c.try_into().unwrap())).collect();
        assert_eq!(t["sensed"]["count"], json!([1, 1]), "1.004 and 1.006 share a cell; 400 m is out");
        assert_eq!(&s[..3], [100, 200, 25]);
        assert_eq!(t["status"][1], "Converged");
    }

    /// Every three.js name the viewer uses is one the vendored bundle exports
    /// (`tools/three/entry.js`), so a new name fails here, not in a browser.
    #[test]
    fn the_viewer_uses_only_what_the_bundle_exports() {
        let entry =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../tools/three/entry.js")).unwrap();
        let exported: std::collections::BTreeSet<&str> = entry
            .split(|c: char| !c.is_ascii_alphanumeric())
            .filter(|w| w.chars().next().is_some_and(|c| c.is_ascii_uppercase()))
            .collect();
        let mut used = std::collections::BTreeSet::new();
        for (i, _) in APP.match_indices("T.") {
            let name: String = APP[i + 2..].chars().take_while(|c| c.is_ascii_alphanumeric()).collect();
            if name.starts_with(|c: char| c.is_ascii_uppercase()) {
                used.insert(name);
            }
        }
        let missing: Vec<&String> = used.iter().filter(|n| !exported.contains(n.as_str())).collect();
        assert!(used.len() > 20 && missing.is_empty(), "not exported by tools/three/entry.js: {missing:?}");
        for name in &used {
            assert!(
                THREE.contains(&format!("{name}:()=>")),
                "{name} is not in three.min.js: rebuild it (tools/three)"
            );
        }
    }
}
