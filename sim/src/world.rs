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

use yaml_rust2::Yaml;

use crate::yaml::{parse, Caps, Kind, Node, NodeError};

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
    /// The segment as its midpoint, unit direction and half-length, computed without overflow
    /// for any finite end points (a wall from -1e308 to 1e308 has a length of inf in `f64`, its
    /// midpoint and direction are exact). `None` for a point.
    fn frame(&self) -> Option<([f64; 2], [f64; 2], f64)> {
        let mid = [0.5 * self.x0 + 0.5 * self.x1, 0.5 * self.y0 + 0.5 * self.y1];
        let half = [0.5 * self.x1 - 0.5 * self.x0, 0.5 * self.y1 - 0.5 * self.y0];
        let m = half[0].abs().max(half[1].abs());
        if !(m > 0.0 && m.is_finite()) {
            return None;
        }
        let (ux, uy) = (half[0] / m, half[1] / m);
        let n = ux.hypot(uy);
        // The half-length m n, inf if it overflows: then every point of the line is on it.
        Some((mid, [ux / n, uy / n], m * n))
    }

    /// Distance from a point to the segment.
    pub fn distance(&self, x: f64, y: f64) -> f64 {
        let Some((mid, e, half)) = self.frame() else {
            return (self.x0 - x).hypot(self.y0 - y);
        };
        let (wx, wy) = (x - mid[0], y - mid[1]);
        let t = (wx * e[0] + wy * e[1]).clamp(-half, half);
        (mid[0] + t * e[0] - x).hypot(mid[1] + t * e[1] - y)
    }

    /// Distance along the ray `(ox, oy) + r (c, s)` (unit direction) to the segment, if hit.
    ///
    /// Solved about the segment's midpoint with its unit direction ([`Segment::frame`]), so that
    /// walls of any finite length are seen, however far their end points.
    pub fn ray(&self, ox: f64, oy: f64, c: f64, s: f64) -> Option<f64> {
        let (mid, e, half) = self.frame()?;
        // o + r d = mid + t e: with q = mid - o, r = (q x e) / (d x e), t = (q x d) / (d x e).
        let den = c * e[1] - s * e[0];
        if den.abs() < 1e-15 {
            return None;
        }
        let (qx, qy) = (mid[0] - ox, mid[1] - oy);
        let r = (qx * e[1] - qy * e[0]) / den;
        let t = (qx * s - qy * c) / den;
        (r >= 0.0 && r.is_finite() && t.abs() <= half).then_some(r)
    }

    /// The part of the segment inside the rectangle `[x0, x1] x [y0, y1]` (for drawing a wall of
    /// any length), if any.
    pub fn clip(&self, x0: f64, x1: f64, y0: f64, y1: f64) -> Option<Segment> {
        let inside = |x: f64, y: f64| (x0..=x1).contains(&x) && (y0..=y1).contains(&y);
        let Some((mid, e, half)) = self.frame() else {
            return inside(self.x0, self.y0).then_some(*self);
        };
        let (mut lo, mut hi) = (-half, half);
        for (m, e, a, b) in [(mid[0], e[0], x0, x1), (mid[1], e[1], y0, y1)] {
            if e == 0.0 {
                if !(a..=b).contains(&m) {
                    return None;
                }
                continue;
            }
            let (p, q) = ((a - m) / e, (b - m) / e);
            lo = lo.max(p.min(q));
            hi = hi.min(p.max(q));
        }
        (lo <= hi && lo.is_finite() && hi.is_finite()).then(|| Segment {
            x0: mid[0] + lo * e[0],
            y0: mid[1] + lo * e[1],
            x1: mid[0] + hi * e[0],
            y1: mid[1] + hi * e[1],
        })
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

/// At most this many bytes are read from a world file.
pub const MAX_WORLD_BYTES: u64 = 1 << 20;

/// At most this many YAML nodes in a world, counting every node that an alias copies (a
/// "billion laughs" file stops here, as the spec's YAML does at 100,000).
pub const MAX_WORLD_NODES: usize = 100_000;

/// At most this deep a nesting of YAML lists and maps (a world needs 3).
pub const MAX_WORLD_DEPTH: usize = 32;

/// At most this many walls, and at most this many boxes (every LIDAR beam tests them all).
pub const MAX_WALLS: usize = 1_000;

/// See [`MAX_WALLS`].
pub const MAX_BOXES: usize = 1_000;

/// The caps of a world file's YAML (a scenario's `world` section is parsed with the scenario).
/// Only the first document is parsed, as before the scenario files shared this parser: the text
/// after a `---` is not read.
const CAPS: Caps = Caps {
    nodes: MAX_WORLD_NODES,
    depth: MAX_WORLD_DEPTH,
    block_maps_at_first_key: false,
    all_documents: false,
};

impl From<NodeError> for WorldError {
    /// `line:column: message`.
    fn from(e: NodeError) -> Self {
        WorldError(format!("{}:{}: {}", e.line, e.col, e.message))
    }
}

fn num(y: &Node, what: &str) -> Result<f64, NodeError> {
    let wrong = || y.error(format!("{what}: expected a number, got {}", y.describe())).expected("a number");
    let v = match &y.kind {
        Kind::Scalar { value, plain: true } => match Yaml::from_str(value) {
            Yaml::Integer(i) => Ok(i as f64),
            r @ Yaml::Real(_) => r.as_f64().ok_or_else(|| y.error(format!("{what}: not a number"))),
            _ => Err(wrong()),
        },
        _ => Err(wrong()),
    }?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(y.error(format!("{what}: not finite")).expected("a finite number"))
    }
}

fn nums(y: &Node, n: usize, what: &str) -> Result<Vec<f64>, NodeError> {
    let Kind::Seq(list) = &y.kind else {
        return Err(y
            .error(format!("{what}: expected a list of {n} numbers, got {}", y.describe()))
            .expected(format!("a list of {n} numbers")));
    };
    if list.len() != n {
        return Err(y
            .error(format!("{what}: expected {n} numbers, got {}", list.len()))
            .expected(format!("a list of {n} numbers")));
    }
    list.iter().enumerate().map(|(i, v)| num(v, &format!("{what}[{i}]"))).collect()
}

/// The keys of a world.
const WORLD_KEYS: [&str; 3] = ["walls", "wall_height", "boxes"];

impl World {
    /// The built-in world ([`DEFAULT_WORLD_YAML`]).
    pub fn default_world() -> Self {
        Self::from_yaml(DEFAULT_WORLD_YAML).expect("the built-in world parses")
    }

    /// Reads a world file: a regular file of at most [`MAX_WORLD_BYTES`], UTF-8, within the
    /// caps of [`World::from_yaml`]. Errors read `` `path`:line:column: what ``.
    ///
    /// # Errors
    /// When the file cannot be read or is not a world.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, WorldError> {
        let path = path.as_ref();
        let bytes = crate::files::read_capped(path, MAX_WORLD_BYTES)
            .map_err(|e| WorldError(format!("cannot read `{}`: {e}", path.display())))?;
        let text = String::from_utf8(bytes).map_err(|e| {
            let (line, col, at) = crate::yaml::utf8_error_at(&e);
            WorldError(format!("`{}`:{line}:{col}: not UTF-8 (byte {at})", path.display()))
        })?;
        Self::from_yaml(&text).map_err(|e| WorldError(format!("`{}`:{}", path.display(), e.0)))
    }

    /// Parses world YAML (see the module docs): at most [`MAX_WORLD_NODES`] nodes (alias copies
    /// included), [`MAX_WORLD_DEPTH`] levels, [`MAX_WALLS`] walls and [`MAX_BOXES`] boxes, every
    /// number finite. Errors start with `line:column: `.
    ///
    /// # Errors
    /// When the text is not a world.
    pub fn from_yaml(text: &str) -> Result<Self, WorldError> {
        let docs = parse(text, CAPS)?;
        let Some(doc) = docs.first() else { return Ok(World::default()) };
        if let Some(second) = docs.get(1) {
            return Err(second.error("a second YAML document (a world file has one)").into());
        }
        Ok(Self::from_node(doc, "")?)
    }

    /// Decodes a world from a parsed YAML node (a world file's document, or a scenario's
    /// `world` section): `prefix` names the section in messages (`""` in a world file, whose
    /// messages read as they always have; `"world"` in a scenario: `world.walls[0]: ...`).
    pub(crate) fn from_node(doc: &Node, prefix: &str) -> Result<Self, NodeError> {
        let (pre, lead) = if prefix.is_empty() {
            (String::new(), String::new())
        } else {
            (format!("{prefix}."), format!("{prefix}: "))
        };
        let mut world = World::default();
        let map = match &doc.kind {
            Kind::Map(h) => h,
            _ if doc.is_null() => return Ok(world),
            _ => {
                return Err(doc
                    .error(format!("{lead}expected a mapping with `walls` and `boxes`"))
                    .expected("a mapping of walls, wall_height, boxes"))
            }
        };
        let mut seen: Vec<&str> = Vec::new();
        for (k, v) in map {
            let key = k.text().unwrap_or("");
            if seen.contains(&key) {
                return Err(k.error(format!("{lead}duplicate key `{key}`")).expected("each key once"));
            }
            seen.push(key);
            if key == "wall_height" {
                let h = num(v, &format!("{pre}wall_height"))?;
                if h <= 0.0 {
                    return Err(v
                        .error(format!("{pre}wall_height: must be positive"))
                        .expected("a height > 0 (m)"));
                }
                world.wall_height = h;
                continue;
            }
            let items: &[Node] = match &v.kind {
                Kind::Seq(a) => a,
                _ if v.is_null() => &[],
                _ if matches!(key, "walls" | "boxes") => {
                    return Err(v
                        .error(format!("`{pre}{key}` must be a list, not {}", v.describe()))
                        .expected(if key == "walls" {
                            "a list of walls [x0, y0, x1, y1]"
                        } else {
                            "a list of boxes { x: [min, max], y: [min, max], z: [min, max] }"
                        }))
                }
                _ => &[],
            };
            match key {
                "walls" => {
                    if items.len() > MAX_WALLS {
                        return Err(v
                            .error(format!("{pre}walls: {} walls, more than {MAX_WALLS}", items.len()))
                            .expected(format!("at most {MAX_WALLS} walls")));
                    }
                    for (i, w) in items.iter().enumerate() {
                        let c = nums(w, 4, &format!("{pre}walls[{i}]"))?;
                        world.walls.push(Segment { x0: c[0], y0: c[1], x1: c[2], y1: c[3] });
                    }
                }
                "boxes" => {
                    if items.len() > MAX_BOXES {
                        return Err(v
                            .error(format!("{pre}boxes: {} boxes, more than {MAX_BOXES}", items.len()))
                            .expected(format!("at most {MAX_BOXES} boxes")));
                    }
                    for (i, b) in items.iter().enumerate() {
                        world.boxes.push(Self::box_node(b, &format!("{pre}boxes[{i}]"))?);
                    }
                }
                _ => {
                    return Err(k
                        .error(format!(
                            "{lead}unknown key {} (expected walls, wall_height, boxes)",
                            k.describe()
                        ))
                        .expected("walls, wall_height, boxes")
                        .hint(k.text().and_then(|t| crate::yaml::hint(t, WORLD_KEYS))))
                }
            }
        }
        Ok(world)
    }

    /// A box `{ x: [min, max], y: [min, max], z: [min, max] }` (`what` names it in messages).
    fn box_node(b: &Node, what: &str) -> Result<Aabb, NodeError> {
        let shape = "{ x: [min, max], y: [min, max], z: [min, max] }";
        let Kind::Map(h) = &b.kind else {
            return Err(b.error(format!("{what}: expected {shape}")).expected(shape));
        };
        let (mut x, mut y, mut z) = (None, None, None);
        for (k, v) in h {
            let slot = match k.text() {
                Some("x") => &mut x,
                Some("y") => &mut y,
                Some("z") => &mut z,
                _ => {
                    return Err(k
                        .error(format!("{what}: unknown key {} (expected x, y, z)", k.describe()))
                        .expected("x, y, z")
                        .hint(k.text().and_then(|t| crate::yaml::hint(t, ["x", "y", "z"]))))
                }
            };
            if slot.is_some() {
                return Err(k
                    .error(format!("{what}: duplicate key {}", k.describe()))
                    .expected("each key once"));
            }
            *slot = Some(v);
        }
        let range = |r: Option<&Node>, axis: &str| match r {
            Some(r) => nums(r, 2, &format!("{what}.{axis}")),
            None => Err(b.error(format!("{what}.{axis}: missing (expected [min, max])")).expected(shape)),
        };
        let (xs, ys) = (range(x, "x")?, range(y, "y")?);
        let zs = match z {
            None => vec![0.0, DEFAULT_BOX_HEIGHT],
            Some(_) => range(z, "z")?,
        };
        if xs[0] >= xs[1] || ys[0] >= ys[1] || zs[0] >= zs[1] {
            return Err(b
                .error(format!("{what}: each range must be [min, max] with min < max"))
                .expected("[min, max] with min < max"));
        }
        if zs[0] < 0.0 {
            return Err(b.error(format!("{what}.z: below the floor (z < 0)")).expected("z min >= 0"));
        }
        Ok(Aabb { x0: xs[0], x1: xs[1], y0: ys[0], y1: ys[1], z0: zs[0], z1: zs[1] })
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
