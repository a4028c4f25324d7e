//! The obstacle pipeline against a straightforward reference of the seed's dictionary version
//! (HashMap + Vec, as the seed's Python), on seeded random scans; zero allocations per scan under
//! a counting global allocator.

use std::collections::HashMap;
use std::f64::consts::PI;

use mpc_runtime::alloc_count::{allocations, CountingAllocator};
use mpc_runtime::perception::{
    write_static_obstacles, ObstaclePipeline, PerceptionError, Pose, Scan, SlotOrder, PAD_DISTANCE,
};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

mod common;

use common::Rng;

/// `p` in the seed's obstacle order (the reference's), no longer the pipeline's default.
fn nearest_first(mut p: ObstaclePipeline) -> ObstaclePipeline {
    p.set_slot_order(SlotOrder::NearestFirst);
    p
}

/// The seed's dictionary version, written plainly:
///
/// ```python
/// voxels = {}
/// for i, r in enumerate(ranges):
///     if not isfinite(r) or r < range_min or r > range_max: continue
///     a = angle_min + i * angle_increment
///     lx, ly = r * cos(a), r * sin(a)
///     px = x + (cos(th) * lx - sin(th) * ly); py = y + (sin(th) * lx + cos(th) * ly)
///     voxels.setdefault((int(px / vs), int(py / vs)), []).append((px, py))
/// cs = [(sum(p[0] for p in v) / len(v), sum(p[1] for p in v) / len(v)) for v in voxels.values()]
/// cs.sort(key=lambda c: (c[0] - x) ** 2 + (c[1] - y) ** 2)
/// obstacles = cs[:K] + [(x + 1000, y)] * (K - len(cs[:K]))
/// ```
fn reference(scan: &Scan<'_>, pose: Pose, voxel_size: f64, k: usize) -> (Vec<[f64; 2]>, usize) {
    let mut index: HashMap<(i64, i64), usize> = HashMap::new();
    let mut voxels: Vec<Vec<[f64; 2]>> = Vec::new();
    for (i, &r) in scan.ranges.iter().enumerate() {
        if !r.is_finite() || r < scan.range_min || r > scan.range_max {
            continue;
        }
        let a = scan.angle_min + i as f64 * scan.angle_increment;
        let (lx, ly) = (r * a.cos(), r * a.sin());
        let px = pose.x + (pose.theta.cos() * lx - pose.theta.sin() * ly);
        let py = pose.y + (pose.theta.sin() * lx + pose.theta.cos() * ly);
        let key = ((px / voxel_size).trunc() as i64, (py / voxel_size).trunc() as i64);
        let v = *index.entry(key).or_insert_with(|| {
            voxels.push(Vec::new());
            voxels.len() - 1
        });
        voxels[v].push([px, py]);
    }
    let mut centroids: Vec<[f64; 2]> = voxels
        .iter()
        .map(|v| {
            let (mut sx, mut sy) = (0.0, 0.0);
            for p in v {
                sx += p[0];
                sy += p[1];
            }
            [sx / v.len() as f64, sy / v.len() as f64]
        })
        .collect();
    let d2 = |c: &[f64; 2]| (c[0] - pose.x) * (c[0] - pose.x) + (c[1] - pose.y) * (c[1] - pose.y);
    centroids.sort_by(|a, b| d2(a).partial_cmp(&d2(b)).unwrap()); // stable, as Python's
    centroids.truncate(k);
    let found = centroids.len();
    centroids.resize(k, [pose.x + 1000.0, pose.y]);
    (centroids, found)
}

/// A random scan: 1,081 beams over 270°, ranges either continuous or on a 5 cm grid (many points
/// share voxels and many centroids tie in distance), with NaN, infinities, negative, too short
/// and too long ranges mixed in.
fn random_scan(rng: &mut Rng, ranges: &mut [f64], quantized: bool, valid_fraction: f64) {
    for r in ranges.iter_mut() {
        let u = rng.uniform();
        *r = if u > valid_fraction {
            match rng.next() % 6 {
                0 => f64::NAN,
                1 => f64::INFINITY,
                2 => f64::NEG_INFINITY,
                3 => -1.0,
                4 => 0.01,
                _ => 40.0,
            }
        } else if quantized {
            (rng.range(0.1, 6.0) / 0.05).round() * 0.05
        } else {
            rng.range(0.05, 25.0)
        };
    }
}

/// A scan of 1,081 beams over 270 degrees, 0.05 to 25 m.
fn wide_scan(ranges: &[f64]) -> Scan<'_> {
    Scan {
        ranges,
        angle_min: -0.75 * PI,
        angle_increment: 1.5 * PI / 1080.0,
        range_min: 0.05,
        range_max: 25.0,
    }
}

#[test]
fn random_scans_match_the_dictionary_reference_exactly() {
    let mut rng = Rng(0x5EED_0005);
    let mut ranges = vec![0.0; 1081];
    let mut pipelines: Vec<ObstaclePipeline> = [(0.2, 10), (0.2, 1), (0.35, 40), (0.05, 200)]
        .iter()
        .map(|&(v, k)| nearest_first(ObstaclePipeline::new(v, k).unwrap()))
        .collect();
    let mut padded_cases = 0;
    for case in 0..400 {
        let quantized = case % 2 == 1;
        let valid = if case % 5 == 0 { 0.01 } else { 0.9 };
        random_scan(&mut rng, &mut ranges, quantized, valid);
        // Some poses at the origin (with a quantized scan and theta = 0 the voxel around 0 and
        // exact distance ties are exercised), others anywhere.
        let pose = if case % 4 < 2 {
            Pose::default()
        } else {
            Pose { x: rng.range(-20.0, 20.0), y: rng.range(-20.0, 20.0), theta: rng.range(-PI, PI) }
        };
        let scan = wide_scan(&ranges);
        for p in pipelines.iter_mut() {
            let found = p.process(&scan, pose).unwrap();
            let (want, want_found) = reference(&scan, pose, p.voxel_size(), p.k());
            assert_eq!(found, want_found, "case {case}");
            assert_eq!(p.found(), want_found);
            if found < p.k() {
                padded_cases += 1;
            }
            for (j, (got, want)) in p.obstacles().iter().zip(&want).enumerate() {
                assert_eq!(got[0].to_bits(), want[0].to_bits(), "case {case}, obstacle {j}");
                assert_eq!(got[1].to_bits(), want[1].to_bits(), "case {case}, obstacle {j}");
            }
        }
    }
    assert!(padded_cases > 50, "padding exercised only {padded_cases} times");
}

#[test]
fn ties_keep_first_appearance_order_and_the_voxel_at_zero_is_twice_as_wide() {
    // Four beams at 0, 90, 180, 270 degrees with one range: four centroids at the same distance
    // (the tiny sin/cos residues vanish in the squares); they must come out in beam order.
    let ranges = [1.5; 4];
    let scan =
        Scan { ranges: &ranges, angle_min: 0.0, angle_increment: PI / 2.0, range_min: 0.0, range_max: 10.0 };
    let mut p = nearest_first(ObstaclePipeline::new(0.2, 4).unwrap());
    assert_eq!(p.process(&scan, Pose::default()).unwrap(), 4);
    let o = p.obstacles();
    assert!((o[0][0] - 1.5).abs() < 1e-12 && o[0][1].abs() < 1e-12, "{o:?}");
    assert!(o[1][0].abs() < 1e-12 && (o[1][1] - 1.5).abs() < 1e-12, "{o:?}");
    assert!((o[2][0] + 1.5).abs() < 1e-12 && o[2][1].abs() < 1e-12, "{o:?}");
    assert!(o[3][0].abs() < 1e-12 && (o[3][1] + 1.5).abs() < 1e-12, "{o:?}");

    // Points at x = -0.15 and x = +0.15 (robot at (0, -1) looking up the y axis at range 1):
    // int() truncates toward zero, so both are in voxel (0, 0) and give one centroid at x = 0.
    let a = (0.15f64).atan2(1.0);
    let ranges = [1.0 / a.cos(), 1.0 / a.cos()];
    let scan =
        Scan { ranges: &ranges, angle_min: -a, angle_increment: 2.0 * a, range_min: 0.0, range_max: 10.0 };
    let pose = Pose { x: 0.0, y: -1.0, theta: PI / 2.0 };
    let mut p = nearest_first(ObstaclePipeline::new(0.2, 3).unwrap());
    assert_eq!(p.process(&scan, pose).unwrap(), 1);
    assert_eq!(p.voxel_count(), 1);
    assert!(p.obstacles()[0][0].abs() < 1e-12 && p.obstacles()[0][1].abs() < 1e-12);
    // Padding: 1 km from the robot along +x.
    assert_eq!(p.obstacles()[1], [PAD_DISTANCE, -1.0]);
    assert_eq!(p.obstacles()[2], [PAD_DISTANCE, -1.0]);
    // Shifted by +0.3 m in x, the points are at x = 0.15 and 0.45: voxels 0 and 2, two centroids.
    let pose = Pose { x: 0.3, y: -1.0, theta: PI / 2.0 };
    assert_eq!(p.process(&scan, pose).unwrap(), 2);
}

#[test]
fn bad_beams_are_ignored_and_bad_inputs_refused() {
    let ranges = [f64::NAN, f64::INFINITY, -f64::INFINITY, 0.04, 25.01, -1.0, 2.0];
    let scan =
        Scan { ranges: &ranges, angle_min: 0.0, angle_increment: 0.01, range_min: 0.05, range_max: 25.0 };
    let mut p = nearest_first(ObstaclePipeline::new(0.2, 2).unwrap());
    assert_eq!(p.process(&scan, Pose::default()).unwrap(), 1);
    assert_eq!(p.valid_beams(), 1);
    let a = 6.0 * 0.01f64;
    assert_eq!(p.obstacles()[0], [2.0 * a.cos(), 2.0 * a.sin()]);

    assert_eq!(ObstaclePipeline::new(0.0, 10).unwrap_err(), PerceptionError::InvalidVoxelSize);
    assert_eq!(ObstaclePipeline::new(f64::NAN, 10).unwrap_err(), PerceptionError::InvalidVoxelSize);
    assert_eq!(ObstaclePipeline::new(0.2, 0).unwrap_err(), PerceptionError::InvalidCapacity);
    let mut small = ObstaclePipeline::with_capacity(0.2, 2, 4).unwrap();
    assert_eq!(small.process(&scan, Pose::default()), Err(PerceptionError::TooManyBeams));
    let bad = Pose { x: f64::NAN, y: 0.0, theta: 0.0 };
    assert_eq!(p.process(&scan, bad), Err(PerceptionError::InvalidPose));
    // Nothing changed by the refused calls.
    assert_eq!(p.found(), 1);
}

#[test]
fn stage_layout_is_obstacle_major() {
    let pts = [[1.0, 2.0], [3.0, 4.0]];
    let n = 3;
    let mut out = vec![0.0; 2 * (n + 1) * 2];
    write_static_obstacles(&pts, n, &mut out).unwrap();
    for j in 0..2 {
        for i in 0..=n {
            let at = (j * (n + 1) + i) * 2;
            assert_eq!([out[at], out[at + 1]], pts[j]);
        }
    }
    assert_eq!(write_static_obstacles(&pts, n + 1, &mut out), Err(PerceptionError::WrongOutputLength));
}

#[test]
fn processing_a_scan_allocates_nothing() {
    let mut rng = Rng(7);
    let mut ranges = vec![0.0; 2048];
    let mut p = nearest_first(ObstaclePipeline::new(0.2, 10).unwrap());
    let n = 20;
    let mut out = vec![0.0; 10 * (n + 1) * 2];
    let before = allocations();
    let mut found = 0;
    for case in 0..50 {
        random_scan(&mut rng, &mut ranges, case % 2 == 0, 0.95);
        let len = if case % 3 == 0 { 2048 } else { 1081 };
        let scan = Scan {
            ranges: &ranges[..len],
            angle_min: -0.75 * PI,
            angle_increment: 1.5 * PI / (len - 1) as f64,
            range_min: 0.05,
            range_max: 25.0,
        };
        let pose = Pose { x: rng.range(-3.0, 3.0), y: rng.range(-3.0, 3.0), theta: rng.range(-PI, PI) };
        found += p.process(&scan, pose).unwrap();
        p.write_stages(n, &mut out).unwrap();
    }
    let after = allocations();
    assert_eq!(after - before, 0, "allocations while processing scans");
    assert_eq!(found, 500);
    // The counter does count (the test could fail).
    let v = std::hint::black_box(vec![1u8; 16]);
    assert!(allocations() > after && v.len() == 16);
}

/// A two-beam scan from `pose` (theta = 0) that hits the two map points: each alone in its
/// voxel, so its centroid is the point (to rounding).
fn process_points(p: &mut ObstaclePipeline, points: &[[f64; 2]; 2], pose: Pose) -> usize {
    let mut beams: Vec<(f64, f64)> = points
        .iter()
        .map(|q| {
            let (dx, dy) = (q[0] - pose.x, q[1] - pose.y);
            (dy.atan2(dx), dx.hypot(dy))
        })
        .collect();
    beams.sort_by(|a, b| a.0.total_cmp(&b.0));
    let ranges = [beams[0].1, beams[1].1];
    let scan = Scan {
        ranges: &ranges,
        angle_min: beams[0].0,
        angle_increment: beams[1].0 - beams[0].0,
        range_min: 0.05,
        range_max: 25.0,
    };
    p.process(&scan, pose).unwrap()
}

fn near(a: [f64; 2], b: [f64; 2]) -> bool {
    (a[0] - b[0]).abs() < 1e-3 && (a[1] - b[1]).abs() < 1e-3
}

#[test]
fn stable_slots_keep_each_obstacle_where_it_was() {
    let (p1, p2, p3) = ([1.05, 0.05], [0.05, 1.25], [-0.95, -1.35]);
    let mut nearest = nearest_first(ObstaclePipeline::new(0.2, 3).unwrap());
    let mut stable = ObstaclePipeline::new(0.2, 3).unwrap();
    assert_eq!(stable.slot_order(), SlotOrder::Stable, "the stable order is the default");
    stable.set_slot_order(SlotOrder::Stable);
    // From the origin p1 is nearer: both orders agree on the first scan.
    let a = Pose::default();
    assert_eq!(process_points(&mut nearest, &[p1, p2], a), 2);
    assert_eq!(process_points(&mut stable, &[p1, p2], a), 2);
    for p in [&nearest, &stable] {
        let o = p.obstacles();
        assert!(near(o[0], p1) && near(o[1], p2), "{o:?}");
        assert_eq!(o[2], [PAD_DISTANCE, 0.0]);
    }
    // Driven towards p2 (the centroids within a voxel of where they were), p2 is nearer: nearest
    // first swaps the rows, the stable order keeps them.
    let b = Pose { x: -0.3, y: 0.9, theta: 0.0 };
    process_points(&mut nearest, &[p1, p2], b);
    process_points(&mut stable, &[p1, p2], b);
    let (o, s) = (nearest.obstacles(), stable.obstacles());
    assert!(near(o[0], p2) && near(o[1], p1), "{o:?}");
    assert!(near(s[0], p1) && near(s[1], p2), "{s:?}");
    assert_eq!(s[2], [b.x + PAD_DISTANCE, b.y]);
    // p1 out of the scan, p3 new: p3 takes p1's freed slot, p2 stays.
    process_points(&mut stable, &[p2, p3], b);
    let s = stable.obstacles();
    assert!(near(s[0], p3) && near(s[1], p2), "{s:?}");
    // The same set as nearest first, in every case: the problem does not change.
    process_points(&mut nearest, &[p2, p3], b);
    let mut x: Vec<[f64; 2]> = nearest.obstacles().to_vec();
    let mut y: Vec<[f64; 2]> = stable.obstacles().to_vec();
    x.sort_by(|a, b| a[0].total_cmp(&b[0]));
    y.sort_by(|a, b| a[0].total_cmp(&b[0]));
    assert_eq!(x, y);
}

#[test]
fn stable_slots_hold_the_nearest_set_on_random_scans_without_allocating() {
    let mut rng = Rng(0x5EED_0006);
    let mut ranges = vec![0.0; 1081];
    let (mut nearest, mut stable) =
        (nearest_first(ObstaclePipeline::new(0.2, 10).unwrap()), ObstaclePipeline::new(0.2, 10).unwrap());
    stable.set_slot_order(SlotOrder::Stable);
    let (mut x, mut y) = (vec![[0.0; 2]; 10], vec![[0.0; 2]; 10]);
    let mut pose = Pose::default();
    let (mut kept_slot, mut kept_nearest) = (0, 0);
    let (mut prev, mut prev_nearest) = (vec![[0.0; 2]; 10], vec![[0.0; 2]; 10]);
    let before = allocations();
    for case in 0..300 {
        // A scan of a static random world would need ray casting; a fresh random scan every
        // tenth case, small moves of the pose in between (the same beams, so most centroids
        // move by less than a voxel).
        if case % 10 == 0 {
            random_scan(&mut rng, &mut ranges, case % 20 == 0, 0.9);
        }
        pose.x += rng.range(-0.05, 0.05);
        pose.y += rng.range(-0.05, 0.05);
        let scan = wide_scan(&ranges);
        assert_eq!(nearest.process(&scan, pose).unwrap(), stable.process(&scan, pose).unwrap());
        x.copy_from_slice(nearest.obstacles());
        y.copy_from_slice(stable.obstacles());
        for (a, b) in prev.iter().zip(&y) {
            kept_slot += usize::from((a[0] - b[0]).hypot(a[1] - b[1]) < 0.2);
        }
        prev.copy_from_slice(&y);
        for (a, b) in prev_nearest.iter().zip(&x) {
            kept_nearest += usize::from((a[0] - b[0]).hypot(a[1] - b[1]) < 0.2);
        }
        prev_nearest.copy_from_slice(&x);
        x.sort_unstable_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        y.sort_unstable_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        assert_eq!(x, y, "case {case}: not the same obstacle set");
    }
    assert_eq!(allocations() - before, 0, "allocations while processing scans");
    // The slots do stay: more obstacles are where they were the scan before than nearest first
    // (measured: 2,662 and 1,413 of 3,000).
    println!("slots that kept their obstacle: stable {kept_slot}, nearest first {kept_nearest} of 3000");
    assert!(
        kept_slot >= 2500 && kept_slot > kept_nearest + 1000,
        "stable {kept_slot}, nearest first {kept_nearest} of 3000"
    );
}
