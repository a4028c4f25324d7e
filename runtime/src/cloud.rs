//! The 3-D obstacle pipeline: a point cloud (a tilting or multi-beam LIDAR, a depth camera) to
//! the `K` voxel centroids nearest to the robot's bodies, in the whole-body solver's obstacle
//! layout, allocation-free after construction. The 2-D LIDAR pipeline of the seed is
//! [`crate::perception`]; this is its counterpart for specs with 3-D obstacle points
//! (`Ocp::OBS_DIM == 3`).
//!
//! # What it computes
//! 1. **Points.** Map-frame points `(x, y, z)`; a point with a non-finite coordinate is ignored.
//! 2. **Voxels.** A point goes to the voxel `(floor(x / s), floor(y / s), floor(z / s))` of edge
//!    `s` (every voxel has the same size: unlike the 2-D pipeline, which keeps the seed's
//!    truncation toward zero bit for bit, nothing here has a reference to match but geometry).
//!    Coordinates beyond `i64` saturate (such points share the outermost voxels).
//! 3. **Centroids.** One per voxel: the mean of its points, summed in input order, then divided
//!    by their count.
//! 4. **Nearest K to the bodies.** The clearance of a centroid is its smallest distance to any
//!    of the robot's [`Body`]s minus that body's radius (a planar body, the base point, measures
//!    in the plane). Centroids are ordered by clearance, stably: for equal clearances the voxel
//!    that appeared first comes first. The `K` nearest are kept. These are the points the
//!    whole-body spec's CBF rows hold every body away from (every body is checked against the
//!    same `K` points), so the ones that matter are the ones nearest to *some* body, not to the
//!    base alone: a shelf board at arm height two metres ahead is nearer the forearm than the
//!    floor box beside the wheels is to the base.
//! 5. **Padding.** When fewer than `K` centroids exist, the remaining obstacles are
//!    [`PAD_DISTANCE`] from the first body along the map's +x axis (see there: they never
//!    activate a CBF row).
//!
//! # Memory
//! [`CloudPipeline::new`] allocates every buffer for a capacity of points and `K` obstacles;
//! [`CloudPipeline::process`] and the writer allocate nothing and do not panic.

pub use crate::perception::{PerceptionError, PAD_DISTANCE};

/// A body of the robot the obstacle points are kept clear of, in the map frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Body {
    /// Centre (m). A planar body's `z` is ignored.
    pub center: [f64; 3],
    /// Radius (m): the body's sphere radius, or the base's `d_safe`.
    pub radius: f64,
    /// Whether the distance is measured in the plane (the base point of a whole-body spec, which
    /// its CBF rows keep clear in the plane).
    pub planar: bool,
}

impl Body {
    /// The clearance of point `p`: its distance to the body minus the radius.
    #[inline]
    pub fn clearance(&self, p: [f64; 3]) -> f64 {
        let (dx, dy) = (p[0] - self.center[0], p[1] - self.center[1]);
        let dz = if self.planar { 0.0 } else { p[2] - self.center[2] };
        (dx * dx + dy * dy + dz * dz).sqrt() - self.radius
    }
}

const EMPTY: u32 = u32::MAX;

/// The cloud-to-obstacles pipeline with all buffers allocated once.
#[derive(Debug, Clone)]
pub struct CloudPipeline {
    voxel_size: f64,
    k: usize,
    capacity: usize,
    // Open-addressing table: voxel key -> voxel index (EMPTY when free). Power-of-two size.
    table: Vec<u32>,
    // Per voxel, in first-appearance order.
    keys: Vec<[i64; 3]>,
    sums: Vec<[f64; 3]>,
    counts: Vec<u32>,
    voxels: usize,
    // The nearest centroids `(clearance, point)`, sorted, `found` of them valid.
    nearest: Vec<(f64, [f64; 3])>,
    found: usize,
    // The obstacles, padded to K.
    obstacles: Vec<[f64; 3]>,
    valid_points: usize,
}

fn hash(key: [i64; 3]) -> u64 {
    // splitmix64 finalizer over the three coordinates.
    let mut z = (key[0] as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (key[1] as u64).rotate_left(21)
        ^ (key[2] as u64).rotate_left(42);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl CloudPipeline {
    /// A pipeline for clouds of up to `max_points` points, voxels of `voxel_size` (m) and `k`
    /// obstacles.
    pub fn new(voxel_size: f64, k: usize, max_points: usize) -> Result<Self, PerceptionError> {
        if !(voxel_size.is_finite() && voxel_size > 0.0) {
            return Err(PerceptionError::InvalidVoxelSize);
        }
        if k == 0 || max_points == 0 || max_points >= u32::MAX as usize / 4 {
            return Err(PerceptionError::InvalidCapacity);
        }
        let table_len = (2 * max_points).next_power_of_two();
        Ok(Self {
            voxel_size,
            k,
            capacity: max_points,
            table: vec![EMPTY; table_len],
            keys: vec![[0; 3]; max_points],
            sums: vec![[0.0; 3]; max_points],
            counts: vec![0; max_points],
            voxels: 0,
            nearest: vec![(0.0, [0.0; 3]); k],
            found: 0,
            obstacles: vec![[PAD_DISTANCE, 0.0, 0.0]; k],
            valid_points: 0,
        })
    }

    /// The voxel edge (m).
    pub fn voxel_size(&self) -> f64 {
        self.voxel_size
    }

    /// The obstacle count `K`.
    pub fn k(&self) -> usize {
        self.k
    }

    /// The point capacity.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Heap bytes held by the pipeline (every buffer's capacity).
    pub fn workspace_bytes(&self) -> usize {
        use core::mem::size_of_val;
        size_of_val(&self.table[..])
            + size_of_val(&self.keys[..])
            + size_of_val(&self.sums[..])
            + size_of_val(&self.counts[..])
            + size_of_val(&self.nearest[..])
            + size_of_val(&self.obstacles[..])
    }

    /// Processes one cloud of map-frame points against the robot's `bodies` (at least one, each
    /// finite with a finite non-negative radius); returns the number of real centroids kept
    /// (`min(K, voxels)`). On error nothing is changed.
    pub fn process(&mut self, points: &[[f64; 3]], bodies: &[Body]) -> Result<usize, PerceptionError> {
        if points.len() > self.capacity {
            return Err(PerceptionError::TooManyPoints);
        }
        let body_ok =
            |b: &Body| b.center.iter().all(|c| c.is_finite()) && b.radius.is_finite() && b.radius >= 0.0;
        if bodies.is_empty() || !bodies.iter().all(body_ok) {
            return Err(PerceptionError::InvalidBodies);
        }
        self.table.fill(EMPTY);
        self.voxels = 0;
        self.valid_points = 0;
        let mask = self.table.len() - 1;
        let s = self.voxel_size;
        for p in points {
            if !(p[0].is_finite() && p[1].is_finite() && p[2].is_finite()) {
                continue;
            }
            self.valid_points += 1;
            let key = [(p[0] / s).floor() as i64, (p[1] / s).floor() as i64, (p[2] / s).floor() as i64];
            let mut slot = hash(key) as usize & mask;
            let v = loop {
                let v = self.table[slot];
                if v == EMPTY {
                    let v = self.voxels;
                    self.table[slot] = v as u32;
                    self.keys[v] = key;
                    self.sums[v] = [0.0; 3];
                    self.counts[v] = 0;
                    self.voxels += 1;
                    break v;
                }
                if self.keys[v as usize] == key {
                    break v as usize;
                }
                slot = (slot + 1) & mask;
            };
            for (sum, c) in self.sums[v].iter_mut().zip(p) {
                *sum += c;
            }
            self.counts[v] += 1;
        }
        // Stable selection of the K nearest: a new centroid goes after every kept one at an
        // equal or smaller clearance, so ties keep first-appearance order.
        self.found = 0;
        for v in 0..self.voxels {
            let n = f64::from(self.counts[v]);
            let c = [self.sums[v][0] / n, self.sums[v][1] / n, self.sums[v][2] / n];
            let d = bodies.iter().map(|b| b.clearance(c)).fold(f64::INFINITY, f64::min);
            if self.found == self.k && d >= self.nearest[self.k - 1].0 {
                continue;
            }
            let mut i = if self.found < self.k {
                self.found += 1;
                self.found - 1
            } else {
                self.k - 1
            };
            while i > 0 && self.nearest[i - 1].0 > d {
                self.nearest[i] = self.nearest[i - 1];
                i -= 1;
            }
            self.nearest[i] = (d, c);
        }
        let o = bodies[0].center;
        for j in 0..self.k {
            self.obstacles[j] =
                if j < self.found { self.nearest[j].1 } else { [o[0] + PAD_DISTANCE, o[1], o[2]] };
        }
        Ok(self.found)
    }

    /// The number of real centroids of the last cloud (the rest of [`Self::obstacles`] is
    /// padding).
    pub fn found(&self) -> usize {
        self.found
    }

    /// The number of voxels (centroids) of the last cloud, before keeping the nearest `K`.
    pub fn voxel_count(&self) -> usize {
        self.voxels
    }

    /// The number of points of the last cloud that were used (finite).
    pub fn valid_points(&self) -> usize {
        self.valid_points
    }

    /// The `K` obstacles of the last cloud, nearest first, padded (see [`PAD_DISTANCE`]).
    pub fn obstacles(&self) -> &[[f64; 3]] {
        &self.obstacles
    }

    /// Writes the obstacles in the solver's layout `[K][N + 1][3]` (obstacle-major), the same
    /// (static) point at every stage `0..=n`.
    pub fn write_stages(&self, n: usize, out: &mut [f64]) -> Result<(), PerceptionError> {
        if out.len() != self.obstacles.len() * (n + 1) * 3 {
            return Err(PerceptionError::WrongOutputLength);
        }
        for (block, p) in out.chunks_exact_mut((n + 1) * 3).zip(&self.obstacles) {
            for xyz in block.chunks_exact_mut(3) {
                xyz.copy_from_slice(p);
            }
        }
        Ok(())
    }
}
