//! The 2-D world: walls (line segments) and axis-aligned boxes, read from a small YAML file.
//!
//! ```yaml
//! # walls: line segments [x0, y0, x1, y1] (m)
//! walls:
//!   - [-2.0, -2.5, 9.0, -2.5]
//! # boxes: axis-aligned, x in [x_min, x_max], y in [y_min, y_max] (m)
//! boxes:
//!   - { x: [2.0, 2.6], y: [0.35, 0.95] }
//! ```
//!
//! Both keys are optional (an empty list by default); any other key is an error.

use std::path::Path;

use yaml_rust2::{Yaml, YamlLoader};

/// The built-in world: a 11 m x 5 m room and the two boxes that the default plan passes 0.35 m
/// and 0.38 m from (closer than the seed's d_safe = 0.45 m).
pub const DEFAULT_WORLD_YAML: &str = "\
# The default world of `mpc simulate`: a room with two boxes beside the straight path y = 0.
walls:
  - [-2.0, -2.5, 9.0, -2.5]
  - [9.0, -2.5, 9.0, 2.5]
  - [9.0, 2.5, -2.0, 2.5]
  - [-2.0, 2.5, -2.0, -2.5]
boxes:
  - { x: [2.0, 2.6], y: [0.35, 0.95] }
  - { x: [4.0, 4.6], y: [-0.95, -0.38] }
";

/// A wall segment from `(x0, y0)` to `(x1, y1)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Start x.
    pub x0: f64,
    /// Start y.
    pub y0: f64,
    /// End x.
    pub x1: f64,
    /// End y.
    pub y1: f64,
}

impl Segment {
    /// Distance from a point to the segment.
    pub fn distance(&self, x: f64, y: f64) -> f64 {
        let (dx, dy) = (self.x1 - self.x0, self.y1 - self.y0);
        let len2 = dx * dx + dy * dy;
        let s =
            if len2 > 0.0 { (((x - self.x0) * dx + (y - self.y0) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
        (self.x0 + s * dx - x).hypot(self.y0 + s * dy - y)
    }

    /// Distance along the ray `(ox, oy) + r (c, s)` (unit direction) to the segment, if hit.
    pub fn ray(&self, ox: f64, oy: f64, c: f64, s: f64) -> Option<f64> {
        let (ex, ey) = (self.x1 - self.x0, self.y1 - self.y0);
        let den = c * ey - s * ex;
        if den.abs() < 1e-15 {
            return None;
        }
        let (wx, wy) = (self.x0 - ox, self.y0 - oy);
        let r = (wx * ey - wy * ex) / den;
        let u = (wx * s - wy * c) / den;
        (r >= 0.0 && (0.0..=1.0).contains(&u)).then_some(r)
    }
}

/// An axis-aligned box `[x0, x1] x [y0, y1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Lower x.
    pub x0: f64,
    /// Upper x.
    pub x1: f64,
    /// Lower y.
    pub y0: f64,
    /// Upper y.
    pub y1: f64,
}

impl Aabb {
    /// Distance from a point to the box (0 inside).
    pub fn distance(&self, x: f64, y: f64) -> f64 {
        let dx = (self.x0 - x).max(0.0).max(x - self.x1);
        let dy = (self.y0 - y).max(0.0).max(y - self.y1);
        dx.hypot(dy)
    }

    /// The four edges.
    pub fn edges(&self) -> [Segment; 4] {
        let (a, b, c, d) = ((self.x0, self.y0), (self.x1, self.y0), (self.x1, self.y1), (self.x0, self.y1));
        [(a, b), (b, c), (c, d), (d, a)].map(|(p, q)| Segment { x0: p.0, y0: p.1, x1: q.0, y1: q.1 })
    }
}

/// A world of walls and boxes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct World {
    /// Wall segments.
    pub walls: Vec<Segment>,
    /// Boxes.
    pub boxes: Vec<Aabb>,
}

/// A world file that could not be read or understood.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldError(pub String);

impl std::fmt::Display for WorldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "world: {}", self.0)
    }
}

impl std::error::Error for WorldError {}

fn num(y: &Yaml, what: &str) -> Result<f64, WorldError> {
    match y {
        Yaml::Real(_) => y.as_f64().ok_or_else(|| WorldError(format!("{what}: not a number"))),
        Yaml::Integer(i) => Ok(*i as f64),
        _ => Err(WorldError(format!("{what}: expected a number, got {y:?}"))),
    }
    .and_then(|v| if v.is_finite() { Ok(v) } else { Err(WorldError(format!("{what}: not finite"))) })
}

fn nums(y: &Yaml, n: usize, what: &str) -> Result<Vec<f64>, WorldError> {
    let list = y.as_vec().ok_or_else(|| WorldError(format!("{what}: expected a list of {n} numbers")))?;
    if list.len() != n {
        return Err(WorldError(format!("{what}: expected {n} numbers, got {}", list.len())));
    }
    list.iter().enumerate().map(|(i, v)| num(v, &format!("{what}[{i}]"))).collect()
}

impl World {
    /// The built-in world ([`DEFAULT_WORLD_YAML`]).
    pub fn default_world() -> Self {
        Self::from_yaml(DEFAULT_WORLD_YAML).expect("the built-in world parses")
    }

    /// Reads a world file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, WorldError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| WorldError(format!("cannot read `{}`: {e}", path.display())))?;
        Self::from_yaml(&text).map_err(|e| WorldError(format!("`{}`: {}", path.display(), e.0)))
    }

    /// Parses world YAML (see the module docs).
    pub fn from_yaml(text: &str) -> Result<Self, WorldError> {
        let docs = YamlLoader::load_from_str(text).map_err(|e| WorldError(e.to_string()))?;
        let mut world = World::default();
        let Some(doc) = docs.first() else { return Ok(world) };
        let map = match doc {
            Yaml::Hash(h) => h,
            Yaml::Null => return Ok(world),
            _ => return Err(WorldError("expected a mapping with `walls` and `boxes`".into())),
        };
        for (k, v) in map {
            let key = k.as_str().unwrap_or("");
            let items = match v {
                Yaml::Array(a) => a.as_slice(),
                Yaml::Null => &[],
                _ => return Err(WorldError(format!("`{key}` must be a list"))),
            };
            match key {
                "walls" => {
                    for (i, w) in items.iter().enumerate() {
                        let c = nums(w, 4, &format!("walls[{i}]"))?;
                        world.walls.push(Segment { x0: c[0], y0: c[1], x1: c[2], y1: c[3] });
                    }
                }
                "boxes" => {
                    for (i, b) in items.iter().enumerate() {
                        let what = format!("boxes[{i}]");
                        let h = b.as_hash().ok_or_else(|| {
                            WorldError(format!("{what}: expected {{ x: [min, max], y: [min, max] }}"))
                        })?;
                        for k in h.keys() {
                            if !matches!(k.as_str(), Some("x" | "y")) {
                                return Err(WorldError(format!("{what}: unknown key {k:?} (expected x, y)")));
                            }
                        }
                        let x = nums(&b["x"], 2, &format!("{what}.x"))?;
                        let y = nums(&b["y"], 2, &format!("{what}.y"))?;
                        if x[0] >= x[1] || y[0] >= y[1] {
                            return Err(WorldError(format!(
                                "{what}: each range must be [min, max] with min < max"
                            )));
                        }
                        world.boxes.push(Aabb { x0: x[0], x1: x[1], y0: y[0], y1: y[1] });
                    }
                }
                _ => return Err(WorldError(format!("unknown key `{key}` (expected walls, boxes)"))),
            }
        }
        Ok(world)
    }

    /// Distance of the first hit along the ray from `(ox, oy)` at `angle`, if any.
    pub fn ray_cast(&self, ox: f64, oy: f64, angle: f64) -> Option<f64> {
        let (s, c) = angle.sin_cos();
        let edges = self.boxes.iter().flat_map(|b| b.edges());
        self.walls.iter().copied().chain(edges).filter_map(|w| w.ray(ox, oy, c, s)).reduce(f64::min)
    }

    /// True clearance from a point to the boxes (infinite without boxes).
    pub fn box_clearance(&self, x: f64, y: f64) -> f64 {
        self.boxes.iter().map(|b| b.distance(x, y)).fold(f64::INFINITY, f64::min)
    }

    /// True clearance from a point to all geometry (walls and boxes).
    pub fn clearance(&self, x: f64, y: f64) -> f64 {
        self.walls.iter().map(|w| w.distance(x, y)).fold(self.box_clearance(x, y), f64::min)
    }

    /// Bounding box `(x_min, x_max, y_min, y_max)` of the geometry.
    pub fn bounds(&self) -> (f64, f64, f64, f64) {
        let mut b = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        let mut add = |x: f64, y: f64| {
            b = (b.0.min(x), b.1.max(x), b.2.min(y), b.3.max(y));
        };
        for w in &self.walls {
            add(w.x0, w.y0);
            add(w.x1, w.y1);
        }
        for bx in &self.boxes {
            add(bx.x0, bx.y0);
            add(bx.x1, bx.y1);
        }
        b
    }
}
