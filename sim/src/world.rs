//! The world: walls (vertical, standing on line segments) and axis-aligned boxes, read from a
//! small YAML file. The 2-D LIDAR sees what crosses its scan plane; the 3-D sensors and the
//! whole-body clearances see the boxes' heights and elevations.
//!
//! ```yaml
//! # walls: line segments [x0, y0, x1, y1] (m), from the floor to `wall_height`
//! walls:
//!   - [-2.0, -2.5, 9.0, -2.5]
//! wall_height: 2.5            # optional (m), default 2.5
//! # boxes: axis-aligned, x in [x_min, x_max], y in [y_min, y_max], z in [z_min, z_max] (m)
//! boxes:
//!   - { x: [2.0, 2.6], y: [0.35, 0.95] }                  # no z: on the floor, 2 m tall
//!   - { x: [3.0, 3.8], y: [0.6, 1.0], z: [0.95, 1.0] }    # a shelf board at arm height
//! ```
//!
//! Every key is optional (an empty list, the defaults); any other key is an error. A 2-D world
//! file (no `z`, no `wall_height`) means what it always meant: boxes and walls taller than the
//! robot.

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

/// Height (m) of a box given without `z`: it stands on the floor, taller than the robot.
pub const DEFAULT_BOX_HEIGHT: f64 = 2.0;

/// Height (m) of the walls unless the world file says `wall_height`.
pub const DEFAULT_WALL_HEIGHT: f64 = 2.5;

/// An axis-aligned box `[x0, x1] x [y0, y1] x [z0, z1]`.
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
    /// Lower z (elevation of its underside; 0 on the floor).
    pub z0: f64,
    /// Upper z (its top).
    pub z1: f64,
}

impl Aabb {
    /// A box on the floor, [`DEFAULT_BOX_HEIGHT`] tall (a 2-D world's box).
    pub fn floor(x0: f64, x1: f64, y0: f64, y1: f64) -> Self {
        Aabb { x0, x1, y0, y1, z0: 0.0, z1: DEFAULT_BOX_HEIGHT }
    }

    /// Distance from a 3-D point to the box (0 inside).
    pub fn distance3(&self, p: [f64; 3]) -> f64 {
        let dx = (self.x0 - p[0]).max(0.0).max(p[0] - self.x1);
        let dy = (self.y0 - p[1]).max(0.0).max(p[1] - self.y1);
        let dz = (self.z0 - p[2]).max(0.0).max(p[2] - self.z1);
        (dx * dx + dy * dy + dz * dz).sqrt()
    }

    /// Whether the box crosses the horizontal plane at height `z`.
    pub fn spans(&self, z: f64) -> bool {
        self.z0 <= z && z <= self.z1
    }

    /// Distance along the ray `o + t d` (`d` a unit vector) to the box, if it is hit at `t >= 0`
    /// (the slab method; 0 from inside).
    pub fn ray3(&self, o: [f64; 3], d: [f64; 3]) -> Option<f64> {
        let (lo, hi) = ([self.x0, self.y0, self.z0], [self.x1, self.y1, self.z1]);
        let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
        for i in 0..3 {
            if d[i].abs() < 1e-300 {
                if o[i] < lo[i] || o[i] > hi[i] {
                    return None;
                }
                continue;
            }
            let (a, b) = ((lo[i] - o[i]) / d[i], (hi[i] - o[i]) / d[i]);
            let (a, b) = if a < b { (a, b) } else { (b, a) };
            t0 = t0.max(a);
            t1 = t1.min(b);
            if t0 > t1 {
                return None;
            }
        }
        Some(t0)
    }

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
#[derive(Debug, Clone, PartialEq)]
pub struct World {
    /// Wall segments.
    pub walls: Vec<Segment>,
    /// Height of every wall (m).
    pub wall_height: f64,
    /// Boxes.
    pub boxes: Vec<Aabb>,
}

impl Default for World {
    fn default() -> Self {
        World { walls: Vec::new(), wall_height: DEFAULT_WALL_HEIGHT, boxes: Vec::new() }
    }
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
            if key == "wall_height" {
                let h = num(v, "wall_height")?;
                if h <= 0.0 {
                    return Err(WorldError("wall_height: must be positive".into()));
                }
                world.wall_height = h;
                continue;
            }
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
                            WorldError(format!(
                                "{what}: expected {{ x: [min, max], y: [min, max], z: [min, max] }}"
                            ))
                        })?;
                        for k in h.keys() {
                            if !matches!(k.as_str(), Some("x" | "y" | "z")) {
                                return Err(WorldError(format!(
                                    "{what}: unknown key {k:?} (expected x, y, z)"
                                )));
                            }
                        }
                        let x = nums(&b["x"], 2, &format!("{what}.x"))?;
                        let y = nums(&b["y"], 2, &format!("{what}.y"))?;
                        let z = if b["z"].is_badvalue() {
                            vec![0.0, DEFAULT_BOX_HEIGHT]
                        } else {
                            nums(&b["z"], 2, &format!("{what}.z"))?
                        };
                        if x[0] >= x[1] || y[0] >= y[1] || z[0] >= z[1] {
                            return Err(WorldError(format!(
                                "{what}: each range must be [min, max] with min < max"
                            )));
                        }
                        if z[0] < 0.0 {
                            return Err(WorldError(format!("{what}.z: below the floor (z < 0)")));
                        }
                        world.boxes.push(Aabb { x0: x[0], x1: x[1], y0: y[0], y1: y[1], z0: z[0], z1: z[1] });
                    }
                }
                _ => {
                    return Err(WorldError(format!(
                        "unknown key `{key}` (expected walls, wall_height, boxes)"
                    )))
                }
            }
        }
        Ok(world)
    }

    /// Distance of the first hit along the ray from `(ox, oy)` at `angle`, if any, against every
    /// wall and box whatever its height.
    pub fn ray_cast(&self, ox: f64, oy: f64, angle: f64) -> Option<f64> {
        self.ray_cast_at(ox, oy, angle, None)
    }

    /// [`World::ray_cast`] in the horizontal plane at height `z` (a 2-D LIDAR's scan plane):
    /// only the boxes that cross it, and the walls if it is below their top; `None` for every
    /// box and wall.
    pub fn ray_cast_at(&self, ox: f64, oy: f64, angle: f64, z: Option<f64>) -> Option<f64> {
        let (s, c) = angle.sin_cos();
        let seen = |b: &&Aabb| z.is_none_or(|z| b.spans(z));
        let edges = self.boxes.iter().filter(seen).flat_map(|b| b.edges());
        let walls_seen = z.is_none_or(|z| (0.0..=self.wall_height).contains(&z));
        let walls = self.walls.iter().copied().filter(|_| walls_seen);
        walls.chain(edges).filter_map(|w| w.ray(ox, oy, c, s)).reduce(f64::min)
    }

    /// Distance along the 3-D ray `o + t d` (`d` a unit vector) to the first wall or box, if
    /// any. The floor is not geometry here: a ray that reaches only the floor returns `None`, as
    /// a sensor's ground-removal filter would drop that return.
    pub fn ray_cast3(&self, o: [f64; 3], d: [f64; 3]) -> Option<f64> {
        let mut best = self.boxes.iter().filter_map(|b| b.ray3(o, d)).reduce(f64::min);
        let q = d[0].hypot(d[1]);
        if q > 1e-12 {
            for w in &self.walls {
                if let Some(r) = w.ray(o[0], o[1], d[0] / q, d[1] / q) {
                    let t = r / q;
                    let z = o[2] + t * d[2];
                    if (0.0..=self.wall_height).contains(&z) && best.is_none_or(|b| t < b) {
                        best = Some(t);
                    }
                }
            }
        }
        best
    }

    /// True clearance from a 3-D point to all geometry: the boxes, and the walls up to their
    /// height (infinite in an empty world).
    pub fn clearance3(&self, p: [f64; 3]) -> f64 {
        let dz_wall = (p[2] - self.wall_height).max(0.0).max(-p[2]);
        let walls = self.walls.iter().map(|w| w.distance(p[0], p[1]).hypot(dz_wall));
        self.boxes.iter().map(|b| b.distance3(p)).chain(walls).fold(f64::INFINITY, f64::min)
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
