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
//! 6. **Slots** (optional, [`CloudPipeline::set_slot_order`]): nearest first by default; with
//!    [`SlotOrder::Stable`] each point stays in its row from one cloud to the next while it
//!    moves less than a voxel edge (see [`SlotOrder`]).
//!
//! # Memory
//! [`CloudPipeline::new`] allocates every buffer for a capacity of points and `K` obstacles;
//! [`CloudPipeline::process`] and the writer allocate nothing and do not panic.

pub use crate::perception::{PerceptionError, SlotOrder, PAD_DISTANCE};
use alloc::{vec, vec::Vec};

#[cfg(not(feature = "std"))]
use crate::math::Float as _;
use crate::voxel::{Nearest, Slots, VoxelGrid};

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

/// The cloud-to-obstacles pipeline with all buffers allocated once.
#[derive(Debug, Clone)]
pub struct CloudPipeline {
    voxel_size: f64,
    k: usize,
    capacity: usize,
    grid: VoxelGrid<3>,
    // The nearest centroids by clearance.
    nearest: Nearest<3>,
    // The obstacles, padded to K.
    obstacles: Vec<[f64; 3]>,
    // Where the kept centroids go in `obstacles`.
    slots: Slots,
    valid_points: usize,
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
        Ok(Self {
            voxel_size,
            k,
            capacity: max_points,
            grid: VoxelGrid::new(max_points),
            nearest: Nearest::new(k),
            obstacles: vec![[PAD_DISTANCE, 0.0, 0.0]; k],
            slots: Slots::new(k),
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

    /// The order of the obstacles (default [`SlotOrder::Stable`]; [`SlotOrder::NearestFirst`]: by clearance).
    pub fn slot_order(&self) -> SlotOrder {
        self.slots.order()
    }

    /// Sets the order of the obstacles from the next cloud on ([`SlotOrder::Stable`] for a
    /// warm-started closed loop).
    pub fn set_slot_order(&mut self, order: SlotOrder) {
        self.slots.set_order(order);
    }

    /// Heap bytes held by the pipeline (every buffer's capacity).
    pub fn workspace_bytes(&self) -> usize {
        self.grid.bytes()
            + self.nearest.bytes()
            + self.slots.bytes()
            + core::mem::size_of_val(&self.obstacles[..])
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
        self.grid.clear();
        self.valid_points = 0;
        let s = self.voxel_size;
        for p in points {
            if !(p[0].is_finite() && p[1].is_finite() && p[2].is_finite()) {
                continue;
            }
            self.valid_points += 1;
            self.grid.add(p.map(|c| (c / s).floor() as i64), p);
        }
        // The K nearest to any body, stably: ties keep first-appearance order.
        self.nearest.clear();
        for v in 0..self.grid.len() {
            let c = self.grid.centroid(v);
            self.nearest.offer(bodies.iter().map(|b| b.clearance(c)).fold(f64::INFINITY, f64::min), c);
        }
        let o = bodies[0].center;
        self.slots.place(&self.nearest, &mut self.obstacles, [o[0] + PAD_DISTANCE, o[1], o[2]], s);
        Ok(self.nearest.found())
    }

    /// The number of real centroids of the last cloud (the rest of [`Self::obstacles`] is
    /// padding).
    pub fn found(&self) -> usize {
        self.nearest.found()
    }

    /// The number of voxels (centroids) of the last cloud, before keeping the nearest `K`.
    pub fn voxel_count(&self) -> usize {
        self.grid.len()
    }

    /// The number of points of the last cloud that were used (finite).
    pub fn valid_points(&self) -> usize {
        self.valid_points
    }

    /// The `K` obstacles of the last cloud, padded (see [`PAD_DISTANCE`]), in the [`SlotOrder`]
    /// set (nearest first by default).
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
