//! The world file, the ray-cast LIDAR, the plan and the plant.

use mpc_generated::FetchSeed;
use mpc_sim::lidar::{Lidar, LidarConfig};
use mpc_sim::plan::{Plan, REACH, TUCKED};
use mpc_sim::world::{Aabb, Segment, World};

#[test]
fn the_default_world_parses_and_errors_are_located() {
    let w = World::default_world();
    assert_eq!((w.walls.len(), w.boxes.len()), (4, 2));
    assert_eq!(w.boxes[0], Aabb::floor(2.0, 2.6, 0.35, 0.95));
    let w = World::from_yaml("walls:\n  - [0, 0, 1, 0]\n").unwrap();
    assert_eq!(w.walls, vec![Segment { x0: 0.0, y0: 0.0, x1: 1.0, y1: 0.0 }]);
    assert!(w.boxes.is_empty());
    assert_eq!(World::from_yaml("").unwrap(), World::default());
    for (text, expect) in [
        ("walls:\n  - [0, 0, 1]\n", "walls[0]: expected 4 numbers"),
        ("boxes:\n  - { x: [1, 0], y: [0, 1] }\n", "min < max"),
        ("boxes:\n  - { x: [0, 1], h: [0, 1] }\n", "unknown key"),
        ("boxs: []\n", "unknown key `boxs`"),
        ("walls:\n  - [0, a, 1, 2]\n", "walls[0][1]"),
        ("walls: [\n", ""),
    ] {
        let e = World::from_yaml(text).unwrap_err();
        assert!(e.to_string().contains(expect), "{text:?}: {e}");
    }
    assert!(World::load("/nonexistent/world.yaml").unwrap_err().to_string().contains("cannot read"));
}

#[test]
fn rays_and_clearances_hit_the_geometry() {
    let w = World::default_world();
    // From the origin: +x hits the wall at x = 9, +y the wall at y = 2.5.
    assert!((w.ray_cast(0.0, 0.0, 0.0).unwrap() - 9.0).abs() < 1e-12);
    assert!((w.ray_cast(0.0, 0.0, std::f64::consts::FRAC_PI_2).unwrap() - 2.5).abs() < 1e-12);
    // From (2.3, 0) straight up: the first box's lower face at y = 0.35.
    assert!((w.ray_cast(2.3, 0.0, std::f64::consts::FRAC_PI_2).unwrap() - 0.35).abs() < 1e-12);
    assert!((w.box_clearance(2.3, 0.0) - 0.35).abs() < 1e-12);
    assert!((w.clearance(0.0, 2.0) - 0.5).abs() < 1e-12);
    assert!((w.box_clearance(3.0, 0.0) - 0.4f64.hypot(0.35)).abs() < 1e-12);
    assert_eq!(World::default().ray_cast(0.0, 0.0, 0.0), None);

    // The LIDAR: 270° at 0.33° is 819 beams; noise-free ranges are the ray casts.
    let mut lidar = Lidar::new(LidarConfig { noise_std: 0.0, ..LidarConfig::default() }, 1);
    assert_eq!(lidar.beams(), 819);
    let scan = lidar.scan(&w, 2.3, 0.0, 0.0);
    let mid = 409; // angle_min + 409 * 0.33° = 0.0225°: ahead
    let a = scan.angle_min + mid as f64 * scan.angle_increment;
    assert!((scan.ranges[mid] - w.ray_cast(2.3, 0.0, a).unwrap()).abs() < 1e-12);
    let noisy: Vec<f64> = Lidar::new(LidarConfig::default(), 1).scan(&w, 2.3, 0.0, 0.0).ranges.to_vec();
    let dev = noisy.iter().zip(scan.ranges).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(dev > 0.0 && dev < 0.1, "{dev}");
}

#[test]
fn the_plan_passes_closer_than_d_safe_but_collision_free() {
    let w = World::default_world();
    let p = Plan::default();
    let mut x = [0.0; 11];
    let mut closest = f64::INFINITY;
    for k in 0..=160 {
        p.state(0.1 * k as f64, &mut x);
        closest = closest.min(w.clearance(x[0], x[1]));
    }
    assert!(closest > 0.3 && closest < 0.45, "{closest}");
    p.state(0.0, &mut x);
    assert_eq!(&x[4..], &TUCKED);
    p.state(100.0, &mut x);
    assert!((x[0] - 6.0).abs() < 1e-12 && (x[3] - 0.3).abs() < 1e-12);
    assert!(x[4..].iter().zip(&REACH).all(|(a, b)| (a - b).abs() < 1e-12));
}

#[test]
fn the_plant_integrates_finer_than_euler_and_clamps() {
    use mpc_runtime::Ocp;
    let mut x = vec![0.0; FetchSeed::NX];
    let mut u = vec![0.0; FetchSeed::NU];
    u[0] = 1.0;
    u[1] = 1.0;
    u[2] = 5.0; // torso, above its 0.1 m/s limit
    mpc_sim::plant::step::<FetchSeed>(&mut x, &u, 0.1, 10);
    // Exact arc: x = sin(0.1), y = 1 - cos(0.1).
    assert!((x[0] - 0.1f64.sin()).abs() < 1e-9 && (x[1] - (1.0 - 0.1f64.cos())).abs() < 1e-9);
    assert!((x[2] - 0.1).abs() < 1e-15);
    assert!((x[3] - 0.01).abs() < 1e-15, "clamped torso velocity");
}

/// A 3-D world: a table (top at 0.75 m), a shelf board at arm height, a box on the floor.
fn world3() -> World {
    World::from_yaml(
        "walls:\n  - [-1.0, -3.0, 8.0, -3.0]\nwall_height: 2.0\nboxes:\n  \
         - { x: [3.0, 4.0], y: [-0.5, 0.5], z: [0.72, 0.75] }\n  \
         - { x: [1.5, 2.5], y: [0.6, 1.0], z: [0.95, 1.0] }\n  \
         - { x: [1.0, 1.4], y: [-1.0, -0.6] }\n",
    )
    .unwrap()
}

#[test]
fn boxes_have_heights_and_elevations() {
    let w = world3();
    assert_eq!(w.wall_height, 2.0);
    assert_eq!(w.boxes[0], Aabb { x0: 3.0, x1: 4.0, y0: -0.5, y1: 0.5, z0: 0.72, z1: 0.75 });
    assert_eq!(w.boxes[2], Aabb::floor(1.0, 1.4, -1.0, -0.6));
    // A 2-D world file keeps its meaning: boxes on the floor, taller than the robot.
    assert_eq!(World::default_world().boxes[0].z0, 0.0);
    assert_eq!(World::default_world().wall_height, 2.5);
    for (bad, why) in [
        ("boxes:\n  - { x: [0, 1], y: [0, 1], z: [1, 0.5] }\n", "min < max"),
        ("boxes:\n  - { x: [0, 1], y: [0, 1], z: [-0.1, 0.5] }\n", "below the floor"),
        ("boxes:\n  - { x: [0, 1], y: [0, 1], h: 1 }\n", "unknown key"),
        ("wall_height: -1\n", "positive"),
    ] {
        let e = World::from_yaml(bad).unwrap_err();
        assert!(e.0.contains(why), "{bad}: {e}");
    }
}

#[test]
fn clearance_and_rays_in_3d() {
    let w = world3();
    // Above the table top, beside the shelf board, next to the floor box.
    assert!((w.clearance3([3.5, 0.0, 0.95]) - 0.2).abs() < 1e-12);
    assert!((w.clearance3([2.0, 0.3, 0.97]) - 0.3).abs() < 1e-12);
    assert!((w.clearance3([1.2, -0.3, 0.2]) - 0.3).abs() < 1e-12);
    // Under the table: its top is 0.72 - 0.3 above; the floor is not geometry.
    assert!((w.clearance3([3.5, 0.0, 0.3]) - 0.42).abs() < 1e-12);
    // Rays: down onto the table top, along x under the shelf (misses it), up into the shelf.
    assert!((w.ray_cast3([3.5, 0.0, 1.5], [0.0, 0.0, -1.0]).unwrap() - 0.75).abs() < 1e-12);
    assert_eq!(w.ray_cast3([0.0, 0.8, 0.5], [1.0, 0.0, 0.0]), None);
    assert!((w.ray_cast3([2.0, 0.8, 0.5], [0.0, 0.0, 1.0]).unwrap() - 0.45).abs() < 1e-12);
    // The wall, up to its height only.
    assert!((w.ray_cast3([0.0, 0.0, 1.0], [0.0, -1.0, 0.0]).unwrap() - 3.0).abs() < 1e-12);
    let up = [0.0, -(0.5f64.sqrt()), 0.5f64.sqrt()];
    assert_eq!(w.ray_cast3([0.0, 0.0, 1.5], up), None, "over the 2 m wall");
    // The 2-D LIDAR's plane at 0.25 m sees the floor box and the wall, not the table or shelf.
    assert_eq!(w.ray_cast_at(3.5, -2.0, std::f64::consts::FRAC_PI_2, Some(0.25)), None, "under the table");
    assert!((w.ray_cast_at(3.5, -2.0, std::f64::consts::FRAC_PI_2, Some(0.73)).unwrap() - 1.5).abs() < 1e-12);
    assert_eq!(w.ray_cast_at(0.0, 0.8, 0.0, Some(0.25)), None);
    assert!((w.ray_cast_at(1.2, 0.0, -std::f64::consts::FRAC_PI_2, Some(0.25)).unwrap() - 0.6).abs() < 1e-12);
}

#[test]
fn the_depth_camera_sees_what_the_lidar_cannot() {
    use mpc_sim::camera::{CameraConfig, DepthCamera};
    let w = world3();
    let mut cam = DepthCamera::new(CameraConfig { noise_std: 0.0, ..CameraConfig::default() }, 3);
    // From x = 1.8 facing +x, the camera looks down at the table ahead.
    let pts = cam.capture(&w, 1.8, 0.0, 0.0).to_vec();
    assert!(pts.len() > 100, "{} points", pts.len());
    // Without noise every point lies on the geometry.
    for p in &pts {
        assert!(w.clearance3(*p) < 1e-9, "{p:?} is {} from the geometry", w.clearance3(*p));
    }
    assert!(pts.iter().any(|p| (p[2] - 0.75).abs() < 1e-9 && p[0] > 3.0), "the table top is seen");
    // The same frame again is identical (deterministic), and noise is seeded.
    assert_eq!(cam.capture(&w, 1.8, 0.0, 0.0), &pts[..]);
    let mut a = DepthCamera::new(CameraConfig::default(), 9);
    let mut b = DepthCamera::new(CameraConfig::default(), 9);
    assert_eq!(a.capture(&w, 1.8, 0.0, 0.0), b.capture(&w, 1.8, 0.0, 0.0));
    // Turned towards the shelf board (at arm height, to the left) and looking nearly level, it
    // sees the board's top.
    let level = CameraConfig { pitch: 10f64.to_radians(), noise_std: 0.0, ..CameraConfig::default() };
    let left = DepthCamera::new(level, 3).capture(&w, 2.0, 0.0, std::f64::consts::FRAC_PI_2).to_vec();
    assert!(left.iter().any(|p| (p[2] - 1.0).abs() < 1e-9 && p[1] > 0.6), "the shelf board is seen");
}
