//! The depth camera and the 3-D voxel pipeline together: a frame allocates nothing after
//! construction, and the K points kept are the ones nearest to the robot's bodies.

use mpc_runtime::alloc_count::{allocations, CountingAllocator};
use mpc_runtime::cloud::{Body, CloudPipeline};
use mpc_sim::camera::{CameraConfig, DepthCamera};
use mpc_sim::World;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn world() -> World {
    World::from_yaml(
        "boxes:\n  - { x: [3.0, 4.0], y: [-0.5, 0.5], z: [0.72, 0.75] }\n  \
         - { x: [2.2, 2.5], y: [-1.2, -0.9] }\n",
    )
    .unwrap()
}

#[test]
fn a_frame_through_the_pipeline_allocates_nothing() {
    let w = world();
    let mut cam = DepthCamera::new(CameraConfig::default(), 1);
    let mut pipeline = CloudPipeline::new(0.2, 10, cam.rays()).unwrap();
    let mut out = vec![0.0; 10 * 21 * 3];
    let bodies = [
        Body { center: [2.0, 0.0, 0.0], radius: 0.3, planar: true },
        Body { center: [2.6, 0.0, 0.9], radius: 0.06, planar: false },
    ];
    let before = allocations();
    let mut seen = 0;
    for i in 0..20 {
        let x = 1.5 + 0.05 * i as f64;
        let pts = cam.capture(&w, x, 0.0, 0.0);
        seen += pts.len();
        pipeline.process(pts, &bodies).unwrap();
        pipeline.write_stages(20, &mut out).unwrap();
    }
    assert_eq!(allocations() - before, 0);
    assert!(seen > 1000, "{seen} points in 20 frames");
    // The nearest kept point is on the table's edge facing the gripper sphere (x = 3.0 side,
    // near its top), not on the floor box beside the base.
    let first = pipeline.obstacles()[0];
    assert!(first[0] > 2.9 && first[2] > 0.6, "{first:?}");
}
