//! The 3-D cloud pipeline (`mpc_runtime::cloud`) against a straightforward reference (a
//! `HashMap` of voxels, a `Vec` in first-appearance order, a stable sort by clearance) on seeded
//! random clouds: the same obstacles, bit for bit; zero allocations per cloud under a counting
//! global allocator.

use std::collections::HashMap;

use mpc_runtime::alloc_count::{allocations, live_bytes, CountingAllocator};
use mpc_runtime::cloud::{Body, CloudPipeline, PerceptionError, SlotOrder, PAD_DISTANCE};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

mod common;

use common::Rng;

/// `p` in the seed's obstacle order (the reference's), no longer the pipeline's default.
fn nearest_first(mut p: CloudPipeline) -> CloudPipeline {
    p.set_slot_order(SlotOrder::NearestFirst);
    p
}

/// The pipeline written plainly:
///
/// ```python
/// voxels = {}
/// for p in points:
///     if not all(isfinite(c) for c in p): continue
///     voxels.setdefault(tuple(floor(c / s) for c in p), []).append(p)
/// cs = [tuple(sum(q[i] for q in v) / len(v) for i in range(3)) for v in voxels.values()]
/// cs.sort(key=lambda c: min(b.clearance(c) for b in bodies))
/// obstacles = cs[:K] + [bodies[0].center + (1000, 0, 0)] * (K - len(cs[:K]))
/// ```
fn reference(points: &[[f64; 3]], bodies: &[Body], s: f64, k: usize) -> (Vec<[f64; 3]>, usize) {
    let mut index: HashMap<[i64; 3], usize> = HashMap::new();
    let mut voxels: Vec<Vec<[f64; 3]>> = Vec::new();
    for p in points {
        if !p.iter().all(|c| c.is_finite()) {
            continue;
        }
        let key = [(p[0] / s).floor() as i64, (p[1] / s).floor() as i64, (p[2] / s).floor() as i64];
        let v = *index.entry(key).or_insert_with(|| {
            voxels.push(Vec::new());
            voxels.len() - 1
        });
        voxels[v].push(*p);
    }
    let mut cs: Vec<(f64, [f64; 3])> = voxels
        .iter()
        .map(|v| {
            let mut sum = [0.0; 3];
            for q in v {
                for i in 0..3 {
                    sum[i] += q[i];
                }
            }
            let n = v.len() as f64;
            let c = [sum[0] / n, sum[1] / n, sum[2] / n];
            (bodies.iter().map(|b| b.clearance(c)).fold(f64::INFINITY, f64::min), c)
        })
        .collect();
    cs.sort_by(|a, b| a.0.total_cmp(&b.0)); // stable
    let found = cs.len().min(k);
    let o = bodies[0].center;
    let mut out: Vec<[f64; 3]> = cs.iter().take(k).map(|c| c.1).collect();
    out.resize(k, [o[0] + PAD_DISTANCE, o[1], o[2]]);
    (out, found)
}

/// A cloud like a head-mounted depth camera's on a table, a shelf and the floor: clusters of
/// points on a few boxes, some points duplicated (ties), some non-finite.
fn cloud(rng: &mut Rng, len: usize) -> Vec<[f64; 3]> {
    let boxes: Vec<([f64; 3], [f64; 3])> = (0..1 + (rng.next() % 6) as usize)
        .map(|_| {
            let c = [rng.range(-4.0, 4.0), rng.range(-4.0, 4.0), rng.range(0.0, 1.8)];
            let h = [rng.range(0.05, 0.8), rng.range(0.05, 0.8), rng.range(0.01, 0.5)];
            (c, h)
        })
        .collect();
    let mut pts = Vec::with_capacity(len);
    while pts.len() < len {
        let (c, h) = boxes[(rng.next() % boxes.len() as u64) as usize];
        let mut p =
            [c[0] + rng.range(-h[0], h[0]), c[1] + rng.range(-h[1], h[1]), c[2] + rng.range(-h[2], h[2])];
        match rng.next() % 50 {
            0 => p[(rng.next() % 3) as usize] = f64::NAN,
            1 => p[(rng.next() % 3) as usize] = f64::INFINITY,
            2 if !pts.is_empty() => p = pts[(rng.next() % pts.len() as u64) as usize],
            3 => p = [-p[0].abs() * 1e-3, p[1], -0.0], // around the voxel boundary at 0
            _ => {}
        }
        pts.push(p);
    }
    pts
}

/// The base point (planar, at d_safe) and four arm spheres, somewhere in the room.
fn bodies(rng: &mut Rng) -> Vec<Body> {
    let (x, y) = (rng.range(-3.0, 3.0), rng.range(-3.0, 3.0));
    let mut b = vec![Body { center: [x, y, 0.0], radius: 0.45, planar: true }];
    for i in 0..4 {
        let t = i as f64 * 0.15;
        b.push(Body {
            center: [x + 0.3 + t, y + rng.range(-0.2, 0.2), 0.7 + t],
            radius: 0.08,
            planar: false,
        });
    }
    b
}

#[test]
fn matches_the_reference_on_random_clouds() {
    let mut rng = Rng(41);
    let mut pipeline = nearest_first(CloudPipeline::new(0.2, 10, 4096).unwrap());
    let (mut total_voxels, mut padded) = (0usize, 0usize);
    for case in 0..400 {
        // Every tenth cloud is tiny (a few points: fewer voxels than K, padded).
        let len =
            if case % 10 == 0 { 1 + (rng.next() % 12) as usize } else { 1 + (rng.next() % 4000) as usize };
        let pts = cloud(&mut rng, len);
        let b = bodies(&mut rng);
        let found = pipeline.process(&pts, &b).unwrap();
        let (want, want_found) = reference(&pts, &b, 0.2, 10);
        assert_eq!(found, want_found, "case {case}");
        for (j, (got, w)) in pipeline.obstacles().iter().zip(&want).enumerate() {
            assert_eq!(
                got.map(f64::to_bits),
                w.map(f64::to_bits),
                "case {case}, obstacle {j}: {got:?} vs {w:?}"
            );
        }
        total_voxels += pipeline.voxel_count();
        padded += usize::from(found < 10);
    }
    // Both regimes occur: clouds with more voxels than K, and clouds padded to K.
    assert!(total_voxels > 400 * 10 && padded > 0, "voxels {total_voxels}, padded {padded}");
}

#[test]
fn processing_a_cloud_allocates_nothing() {
    let mut rng = Rng(5);
    let clouds: Vec<Vec<[f64; 3]>> = (0..50).map(|_| cloud(&mut rng, 3000)).collect();
    let b = bodies(&mut rng);
    let held = live_bytes();
    let mut pipeline = nearest_first(CloudPipeline::new(0.2, 10, 3000).unwrap());
    assert_eq!((live_bytes() - held) as usize, pipeline.workspace_bytes(), "workspace_bytes is exact");
    let mut out = vec![0.0; 10 * 21 * 3];
    let before = allocations();
    for c in &clouds {
        pipeline.process(c, &b).unwrap();
        pipeline.write_stages(20, &mut out).unwrap();
    }
    assert_eq!(allocations() - before, 0);
    // The layout: obstacle-major, the same point at every stage.
    let o = pipeline.obstacles();
    assert_eq!(&out[3 * 21 * 2 + 3 * 7..][..3], &o[2][..]);
}

#[test]
fn bad_input_changes_nothing() {
    let b = [Body { center: [0.0; 3], radius: 0.45, planar: true }];
    let mut pipeline = nearest_first(CloudPipeline::new(0.2, 3, 4).unwrap());
    let pts = [[1.0, 0.0, 0.5], [1.05, 0.05, 0.55], [0.0, 2.0, 1.0]];
    assert_eq!(pipeline.process(&pts, &b), Ok(2));
    let kept = pipeline.obstacles().to_vec();
    assert_eq!(pipeline.process(&[[0.0; 3]; 5], &b), Err(PerceptionError::TooManyPoints));
    assert_eq!(pipeline.process(&pts, &[]), Err(PerceptionError::InvalidBodies));
    let nan = [Body { center: [f64::NAN, 0.0, 0.0], radius: 0.1, planar: false }];
    assert_eq!(pipeline.process(&pts, &nan), Err(PerceptionError::InvalidBodies));
    let negative = [Body { center: [0.0; 3], radius: -1.0, planar: false }];
    assert_eq!(pipeline.process(&pts, &negative), Err(PerceptionError::InvalidBodies));
    assert_eq!(pipeline.obstacles(), &kept[..]);
    assert_eq!(pipeline.write_stages(20, &mut [0.0; 5]), Err(PerceptionError::WrongOutputLength));
    assert!(CloudPipeline::new(0.0, 3, 4).is_err() && CloudPipeline::new(0.2, 0, 4).is_err());
    // The two near points share a voxel: their centroid, then the far one, then padding 1 km
    // along +x from the first body.
    assert_eq!(kept[0], [1.025, 0.025, 0.525]);
    assert_eq!(kept[1], [0.0, 2.0, 1.0]);
    assert_eq!(kept[2], [PAD_DISTANCE, 0.0, 0.0]);
}

#[test]
fn the_nearest_body_decides() {
    // A point near an arm sphere high up beats a nearer-to-the-base point on the floor when the
    // sphere is closer: clearance is to any body.
    let b = [
        Body { center: [0.0, 0.0, 0.0], radius: 0.45, planar: true },
        Body { center: [0.6, 0.0, 1.0], radius: 0.08, planar: false },
    ];
    let mut pipeline = nearest_first(CloudPipeline::new(0.2, 1, 8).unwrap());
    let shelf = [0.75, 0.0, 1.05]; // 0.08 m from the sphere's surface, 0.3 m from the base's disc
    let floor = [0.0, 0.6, 0.1]; // 0.15 m from the base's disc
    pipeline.process(&[floor, shelf], &b).unwrap();
    let kept = pipeline.obstacles()[0];
    assert!((kept[2] - 1.05).abs() < 1e-12, "{kept:?}");
}

#[test]
fn stable_slots_keep_each_obstacle_where_it_was() {
    let (shelf, floor) = ([1.05, 0.05, 0.95], [0.05, 1.25, 0.15]);
    let body = |x: f64, y: f64| [Body { center: [x, y, 0.0], radius: 0.3, planar: true }];
    let mut nearest = nearest_first(CloudPipeline::new(0.2, 3, 8).unwrap());
    let mut stable = CloudPipeline::new(0.2, 3, 8).unwrap();
    assert_eq!(stable.slot_order(), SlotOrder::Stable);
    stable.set_slot_order(SlotOrder::Stable);
    for p in [&mut nearest, &mut stable] {
        p.process(&[shelf, floor], &body(0.0, 0.0)).unwrap();
        assert_eq!(p.obstacles()[..2], [shelf, floor]);
    }
    // The base near the floor point: nearest first swaps the rows, the stable order does not.
    nearest.process(&[shelf, floor], &body(-0.3, 0.9)).unwrap();
    stable.process(&[shelf, floor], &body(-0.3, 0.9)).unwrap();
    assert_eq!(nearest.obstacles()[..2], [floor, shelf]);
    assert_eq!(stable.obstacles()[..2], [shelf, floor]);
    assert_eq!(stable.obstacles()[2], [-0.3 + PAD_DISTANCE, 0.9, 0.0]);
    // The shelf gone, a new point takes its slot.
    let new = [-0.95, -1.35, 0.45];
    stable.process(&[floor, new], &body(-0.3, 0.9)).unwrap();
    assert_eq!(stable.obstacles()[..2], [new, floor]);
}
