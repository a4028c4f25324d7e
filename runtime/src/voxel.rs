//! What the 2-D scan pipeline ([`crate::perception`]) and the 3-D cloud pipeline
//! ([`crate::cloud`]) share: a voxel grid that sums points per voxel in first-appearance order,
//! the stable selection of the `K` nearest centroids, and the order of the obstacles they write
//! ([`SlotOrder`], public as `perception::SlotOrder` and `cloud::SlotOrder`). Both allocate once
//! and never again. Each pipeline computes its own voxel keys (the 2-D one truncates toward
//! zero, as the seed does; the 3-D one floors) and its own distance. This module imports neither
//! pipeline.

use alloc::{vec, vec::Vec};

const EMPTY: u32 = u32::MAX;

/// Voxels of `D`-dimensional points: an open-addressing table from key to voxel index, and per
/// voxel (in the order the voxels first appeared) its key, the sum of its points (in insertion
/// order) and their count.
#[derive(Debug, Clone)]
pub(crate) struct VoxelGrid<const D: usize> {
    // Power-of-two size, EMPTY when free.
    table: Vec<u32>,
    keys: Vec<[i64; D]>,
    sums: Vec<[f64; D]>,
    counts: Vec<u32>,
    len: usize,
}

fn hash<const D: usize>(key: &[i64; D]) -> u64 {
    // splitmix64 finalizer over the coordinates.
    let mut z = 0u64;
    for (i, &k) in key.iter().enumerate() {
        z ^= (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(21 * i as u32);
    }
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl<const D: usize> VoxelGrid<D> {
    /// A grid for up to `capacity` points (and so voxels); `capacity < u32::MAX / 4`.
    pub(crate) fn new(capacity: usize) -> Self {
        VoxelGrid {
            table: vec![EMPTY; (2 * capacity).next_power_of_two()],
            keys: vec![[0; D]; capacity],
            sums: vec![[0.0; D]; capacity],
            counts: vec![0; capacity],
            len: 0,
        }
    }

    /// Empties the grid.
    pub(crate) fn clear(&mut self) {
        self.table.fill(EMPTY);
        self.len = 0;
    }

    /// Adds point `p` to the voxel `key` (at most `capacity` points between clears).
    pub(crate) fn add(&mut self, key: [i64; D], p: &[f64; D]) {
        let mask = self.table.len() - 1;
        let mut slot = hash(&key) as usize & mask;
        let v = loop {
            let v = self.table[slot];
            if v == EMPTY {
                let v = self.len;
                self.table[slot] = v as u32;
                self.keys[v] = key;
                self.sums[v] = [0.0; D];
                self.counts[v] = 0;
                self.len += 1;
                break v;
            }
            if self.keys[v as usize] == key {
                break v as usize;
            }
            slot = (slot + 1) & mask;
        };
        for (s, c) in self.sums[v].iter_mut().zip(p) {
            *s += c;
        }
        self.counts[v] += 1;
    }

    /// The number of voxels.
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// The centroid of voxel `v` (`v < len`): its sum divided by its count.
    pub(crate) fn centroid(&self, v: usize) -> [f64; D] {
        let n = f64::from(self.counts[v]);
        self.sums[v].map(|s| s / n)
    }

    /// Heap bytes held.
    pub(crate) fn bytes(&self) -> usize {
        use core::mem::size_of_val;
        size_of_val(&self.table[..])
            + size_of_val(&self.keys[..])
            + size_of_val(&self.sums[..])
            + size_of_val(&self.counts[..])
    }
}

/// The `K` points of smallest distance offered since the last clear, sorted, stably: a point
/// goes after every kept one at an equal or smaller distance, so ties keep the order of offer.
#[derive(Debug, Clone)]
pub(crate) struct Nearest<const D: usize> {
    items: Vec<(f64, [f64; D])>,
    found: usize,
}

impl<const D: usize> Nearest<D> {
    /// A selection of `k >= 1` points.
    pub(crate) fn new(k: usize) -> Self {
        Nearest { items: vec![(0.0, [0.0; D]); k], found: 0 }
    }

    /// Forgets every point.
    pub(crate) fn clear(&mut self) {
        self.found = 0;
    }

    /// Offers point `c` at distance `d`.
    pub(crate) fn offer(&mut self, d: f64, c: [f64; D]) {
        let k = self.items.len();
        if self.found == k && d >= self.items[k - 1].0 {
            return;
        }
        let mut i = if self.found < k {
            self.found += 1;
            self.found - 1
        } else {
            k - 1
        };
        while i > 0 && self.items[i - 1].0 > d {
            self.items[i] = self.items[i - 1];
            i -= 1;
        }
        self.items[i] = (d, c);
    }

    /// How many points are kept (`min(K, offered)`).
    pub(crate) fn found(&self) -> usize {
        self.found
    }

    /// The `j`-th nearest kept point (`j < found`).
    pub(crate) fn point(&self, j: usize) -> [f64; D] {
        self.items[j].1
    }

    /// Heap bytes held.
    pub(crate) fn bytes(&self) -> usize {
        core::mem::size_of_val(&self.items[..])
    }
}

/// The order of the `K` obstacles a pipeline writes (the solver's soft rows, one per obstacle).
///
/// The problem does not depend on it: every obstacle row has the same form and weight, so a
/// permutation of the obstacles permutes the rows' slacks and multipliers and leaves the
/// solution as it was. A warm start does depend on it: the previous solution's slack and
/// multiplier of row `j` are a good start for row `j` only if row `j` still holds the same
/// obstacle. Nearest first, the rows are re-sorted by distance at every scan as the robot
/// drives past a box, and the warm multipliers land on the wrong obstacles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SlotOrder {
    /// Nearest first, ties in first-appearance order: the seed's order, bit for bit (preset
    /// `seed`).
    NearestFirst,
    /// The same `K` points, each centroid in the slot it held in the previous scan when it lies
    /// within one voxel edge of the centroid that slot held (the nearest such free slot; the
    /// points taken nearest first); new centroids take the freed slots in index order, then the
    /// padding. For a closed loop that warm starts the solver: on the demo loops it cuts the
    /// Newton steps (see docs/benchmarks.md, "Shift policy and obstacle slots"). The default.
    /// The rows' order is not the problem's: the same points either way, in other slots.
    #[default]
    Stable,
}

/// Where the `K` kept points go in the obstacle buffer: nearest first, or each in the slot it
/// held in the previous scan (see [`SlotOrder`]). Its two flag buffers are
/// allocated once.
#[derive(Debug, Clone)]
pub(crate) struct Slots {
    order: SlotOrder,
    // Per slot: already given a point of this scan.
    taken: Vec<bool>,
    // Per kept point: already placed in a slot.
    placed: Vec<bool>,
}

impl Slots {
    /// Slots for `k >= 1` obstacles, nearest first.
    pub(crate) fn new(k: usize) -> Self {
        Slots { order: SlotOrder::default(), taken: vec![false; k], placed: vec![false; k] }
    }

    pub(crate) fn order(&self) -> SlotOrder {
        self.order
    }

    pub(crate) fn set_order(&mut self, order: SlotOrder) {
        self.order = order;
    }

    /// Writes the kept points of `nearest` into `slots` (`K` long, holding the previous scan's
    /// obstacles), the free slots padded with `pad`. With [`SlotOrder::Stable`], a point within
    /// `radius` of the point a slot held before takes that slot (the nearest such free slot,
    /// points taken nearest first); the other points take the remaining slots in index order.
    pub(crate) fn place<const D: usize>(
        &mut self,
        nearest: &Nearest<D>,
        slots: &mut [[f64; D]],
        pad: [f64; D],
        radius: f64,
    ) {
        let (k, found) = (slots.len(), nearest.found());
        if self.order == SlotOrder::NearestFirst {
            for (j, s) in slots.iter_mut().enumerate() {
                *s = if j < found { nearest.point(j) } else { pad };
            }
            return;
        }
        self.taken.fill(false);
        self.placed.fill(false);
        let r2 = radius * radius;
        for j in 0..found {
            let c = nearest.point(j);
            let mut best = (k, r2);
            for (i, s) in slots.iter().enumerate() {
                // A taken slot already holds this scan's point; the free ones the previous scan's.
                if self.taken[i] {
                    continue;
                }
                let d2: f64 = s.iter().zip(&c).map(|(a, b)| (a - b) * (a - b)).sum();
                if d2 < best.1 {
                    best = (i, d2);
                }
            }
            if best.0 < k {
                self.taken[best.0] = true;
                self.placed[j] = true;
                slots[best.0] = c;
            }
        }
        let mut free = 0;
        for j in 0..k {
            if j < found && self.placed[j] {
                continue;
            }
            while free < k && self.taken[free] {
                free += 1;
            }
            if free == k {
                break;
            }
            self.taken[free] = true;
            slots[free] = if j < found { nearest.point(j) } else { pad };
        }
    }

    /// Heap bytes held.
    pub(crate) fn bytes(&self) -> usize {
        core::mem::size_of_val(&self.taken[..]) + core::mem::size_of_val(&self.placed[..])
    }
}
