//! The obstacle pipeline: a 2-D LIDAR scan to the `K` nearest voxel centroids, in the solver's
//! obstacle layout, allocation-free after construction.
//!
//! # What it computes (the seed's dictionary version, exactly)
//! 1. **Beams.** Beam `i` of a [`Scan`] has the angle `angle_min + i * angle_increment` in the
//!    sensor frame. A beam is ignored when its range is not finite or lies outside
//!    `[range_min, range_max]` (both ends valid, the ROS `LaserScan` convention).
//! 2. **Map frame.** With the robot pose `(x, y, theta)` (the sensor at the base centre, facing
//!    forward), the beam end `(lx, ly) = (r cos a, r sin a)` goes to
//!    `(x + (cos theta lx - sin theta ly), y + (sin theta lx + cos theta ly))`.
//! 3. **Voxels.** A point goes to the voxel `(int(px / voxel_size), int(py / voxel_size))` with
//!    Python's `int()`, which **truncates toward zero**: the voxel of index 0 spans
//!    `(-voxel_size, voxel_size)`, twice as wide as the others. This is kept on purpose, to match
//!    the seed bit for bit (Rust's `as i64` truncates the same way).
//! 4. **Centroids.** One per voxel: the mean of its points, summed in the order the points were
//!    inserted (beam order), then divided by their count.
//! 5. **Nearest K.** Centroids are ordered by squared distance to the robot `(x, y)`, stably: for
//!    equal distances the voxel that appeared first comes first (Python's sort is stable and its
//!    dicts keep insertion order). The `K` nearest are kept.
//! 6. **Padding.** When fewer than `K` centroids exist, the remaining obstacles are
//!    [`PAD_DISTANCE`] (1 km) from the robot along the map's +x axis; see [`PAD_DISTANCE`] for
//!    why they can never activate a CBF row.
//! 7. **Slots** (optional, [`ObstaclePipeline::set_slot_order`]). By default the `K` obstacles
//!    are written nearest first, as above. With [`SlotOrder::Stable`] the same `K` points are
//!    written so that each stays in the row it held in the previous scan while it moves less
//!    than a voxel edge (see [`SlotOrder`]): the problem is the same, the warm start better.
//!
//! # Memory
//! [`ObstaclePipeline::new`] allocates every buffer for a capacity of beams (default
//! [`MAX_BEAMS`]) and `K` obstacles; [`ObstaclePipeline::process`] and the writers allocate
//! nothing and do not panic.

use crate::voxel::Slots;
use alloc::{vec, vec::Vec};

#[cfg(not(feature = "std"))]
use crate::math::Float as _;
use crate::voxel::{Nearest, VoxelGrid};

/// The order of the obstacles a pipeline writes: defined with the code both pipelines share
/// (`voxel`, below this module and [`crate::cloud`]), and public here.
pub use crate::voxel::SlotOrder;

/// Default beam capacity of a scan: 2,048, enough for the common 270° scanners
/// (1,081 beams at 0.25°, 811 at 0.33°) and 360° ones up to 0.18°.
pub const MAX_BEAMS: usize = 2048;

/// Distance (m) from the robot of the padding obstacles used when fewer than `K` centroids are
/// seen.
///
/// A padding point `o` sits 1 km from the robot position at the scan. The CBF row of a stage is
/// `h(p_{k+1}, o) - (1 - gamma) h(p_k, o) >= 0` with `h = ||p - o||^2 - d_safe^2`. Over one
/// horizon the robot moves at most a few metres (`N dt v_max`, 2 m for the seed), and between
/// scans less than 1 m, so `||p - o||` stays within `1000 +- 5` m: `h` is about `1e6`, each step
/// changes it by at most `2 * 1005 * v_max dt` (about 200 for the seed), while the row's margin
/// is `gamma h` (3e5 for gamma = 0.3). The row therefore holds with a margin of more than three
/// orders of magnitude for any `gamma > 1e-3` and any speed a mobile base reaches, so its slack
/// stays 0 and its multiplier vanishes: the padding never changes the solution. (1 km keeps `h`
/// far from the range where `f64` loses the metre-scale terms.)
pub const PAD_DISTANCE: f64 = 1000.0;

/// A 2-D LIDAR scan (the fields of a ROS `sensor_msgs/LaserScan` that the pipeline reads).
#[derive(Debug, Clone, Copy)]
pub struct Scan<'a> {
    /// Ranges (m), beam `i` at `angle_min + i * angle_increment`.
    pub ranges: &'a [f64],
    /// Angle of the first beam (rad), in the sensor frame (x forward, y left).
    pub angle_min: f64,
    /// Angle between consecutive beams (rad).
    pub angle_increment: f64,
    /// Smallest valid range (m).
    pub range_min: f64,
    /// Largest valid range (m).
    pub range_max: f64,
}

/// The robot pose in the map frame when the scan was taken.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    /// Position x (m).
    pub x: f64,
    /// Position y (m).
    pub y: f64,
    /// Heading (rad).
    pub theta: f64,
}

/// Why a pipeline could not be built or a scan not processed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PerceptionError {
    /// The voxel size is not a positive finite number.
    InvalidVoxelSize,
    /// `K` is 0 or the beam capacity is 0.
    InvalidCapacity,
    /// The scan has more beams than the pipeline's capacity (nothing was changed).
    TooManyBeams,
    /// The pose is not finite (nothing was changed).
    InvalidPose,
    /// The output slice does not have the length `K (N + 1) d` (`d` = 2, or 3 for a cloud).
    WrongOutputLength,
    /// The cloud has more points than the pipeline's capacity (nothing was changed).
    TooManyPoints,
    /// No robot body was given, or one is not finite or has a negative radius (nothing was
    /// changed).
    InvalidBodies,
}

impl core::fmt::Display for PerceptionError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::InvalidVoxelSize => "the voxel size must be positive and finite",
            Self::InvalidCapacity => "the obstacle count K and the beam capacity must be positive",
            Self::TooManyBeams => "the scan has more beams than the pipeline's capacity",
            Self::InvalidPose => "the robot pose is not finite",
            Self::WrongOutputLength => {
                "the obstacle buffer must have K (N + 1) d values (d = 2, or 3 for a cloud)"
            }
            Self::TooManyPoints => "the cloud has more points than the pipeline's capacity",
            Self::InvalidBodies => "at least one robot body is needed, finite, with a non-negative radius",
        })
    }
}

impl core::error::Error for PerceptionError {}

/// The scan-to-obstacles pipeline with all buffers allocated once.
#[derive(Debug, Clone)]
pub struct ObstaclePipeline {
    voxel_size: f64,
    k: usize,
    capacity: usize,
    grid: VoxelGrid<2>,
    // The nearest centroids by squared distance.
    nearest: Nearest<2>,
    // The obstacles, padded to K.
    obstacles: Vec<[f64; 2]>,
    // Where the kept centroids go in `obstacles`.
    slots: Slots,
    valid_beams: usize,
}

impl ObstaclePipeline {
    /// A pipeline for scans of up to [`MAX_BEAMS`] beams, voxels of `voxel_size` (m) and `k`
    /// obstacles.
    pub fn new(voxel_size: f64, k: usize) -> Result<Self, PerceptionError> {
        Self::with_capacity(voxel_size, k, MAX_BEAMS)
    }

    /// A pipeline for scans of up to `max_beams` beams.
    pub fn with_capacity(voxel_size: f64, k: usize, max_beams: usize) -> Result<Self, PerceptionError> {
        if !(voxel_size.is_finite() && voxel_size > 0.0) {
            return Err(PerceptionError::InvalidVoxelSize);
        }
        if k == 0 || max_beams == 0 || max_beams >= u32::MAX as usize / 4 {
            return Err(PerceptionError::InvalidCapacity);
        }
        Ok(Self {
            voxel_size,
            k,
            capacity: max_beams,
            grid: VoxelGrid::new(max_beams),
            nearest: Nearest::new(k),
            obstacles: vec![[PAD_DISTANCE, 0.0]; k],
            slots: Slots::new(k),
            valid_beams: 0,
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

    /// The beam capacity.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// The order of the obstacles (default [`SlotOrder::Stable`]).
    pub fn slot_order(&self) -> SlotOrder {
        self.slots.order()
    }

    /// Sets the order of the obstacles from the next scan on ([`SlotOrder::Stable`] for a
    /// warm-started closed loop).
    pub fn set_slot_order(&mut self, order: SlotOrder) {
        self.slots.set_order(order);
    }

    /// Processes one scan taken at `pose`; returns the number of real centroids kept
    /// (`min(K, voxels)`). On error nothing is changed.
    pub fn process(&mut self, scan: &Scan<'_>, pose: Pose) -> Result<usize, PerceptionError> {
        if scan.ranges.len() > self.capacity {
            return Err(PerceptionError::TooManyBeams);
        }
        if !(pose.x.is_finite() && pose.y.is_finite() && pose.theta.is_finite()) {
            return Err(PerceptionError::InvalidPose);
        }
        self.grid.clear();
        self.valid_beams = 0;
        let (st, ct) = pose.theta.sin_cos();
        for (i, &r) in scan.ranges.iter().enumerate() {
            if !r.is_finite() || r < scan.range_min || r > scan.range_max {
                continue;
            }
            let a = scan.angle_min + i as f64 * scan.angle_increment;
            let (sa, ca) = a.sin_cos();
            let (lx, ly) = (r * ca, r * sa);
            let px = pose.x + (ct * lx - st * ly);
            let py = pose.y + (st * lx + ct * ly);
            if !(px.is_finite() && py.is_finite()) {
                continue;
            }
            self.valid_beams += 1;
            let key = [(px / self.voxel_size) as i64, (py / self.voxel_size) as i64];
            self.grid.add(key, &[px, py]);
        }
        // The K nearest to the robot, stably: ties keep first-appearance order.
        self.nearest.clear();
        for v in 0..self.grid.len() {
            let c = self.grid.centroid(v);
            let (dx, dy) = (c[0] - pose.x, c[1] - pose.y);
            self.nearest.offer(dx * dx + dy * dy, c);
        }
        let pad = [pose.x + PAD_DISTANCE, pose.y];
        self.slots.place(&self.nearest, &mut self.obstacles, pad, self.voxel_size);
        Ok(self.nearest.found())
    }

    /// The number of real centroids of the last scan (the rest of [`Self::obstacles`] is padding).
    pub fn found(&self) -> usize {
        self.nearest.found()
    }

    /// The number of voxels (centroids) of the last scan, before keeping the nearest `K`.
    pub fn voxel_count(&self) -> usize {
        self.grid.len()
    }

    /// The number of beams of the last scan that were used.
    pub fn valid_beams(&self) -> usize {
        self.valid_beams
    }

    /// The `K` obstacles of the last scan, padded (see [`PAD_DISTANCE`]), in the
    /// [`SlotOrder`] set (nearest first by default).
    pub fn obstacles(&self) -> &[[f64; 2]] {
        &self.obstacles
    }

    /// Writes the obstacles in the solver's layout `[K][N + 1][2]` (obstacle-major), the same
    /// (static) point at every stage `0..=n`.
    pub fn write_stages(&self, n: usize, out: &mut [f64]) -> Result<(), PerceptionError> {
        write_static_obstacles(&self.obstacles, n, out)
    }
}

/// Writes static obstacle points into the solver's layout `[K][N + 1][2]`, each point repeated
/// over the stages `0..=n`. `out` must have `points.len() * (n + 1) * 2` values.
pub fn write_static_obstacles(points: &[[f64; 2]], n: usize, out: &mut [f64]) -> Result<(), PerceptionError> {
    if out.len() != points.len() * (n + 1) * 2 {
        return Err(PerceptionError::WrongOutputLength);
    }
    for (block, p) in out.chunks_exact_mut((n + 1) * 2).zip(points) {
        for xy in block.chunks_exact_mut(2) {
            xy.copy_from_slice(p);
        }
    }
    Ok(())
}
