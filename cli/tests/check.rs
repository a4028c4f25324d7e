//! `mpc check` shows the whole problem (issue 32): the soft rows as `points x bodies = NG`, the
//! end-effector task with its link, offset and stage and terminal weights, every sphere, and the
//! terminal cost as it is.

use std::process::Command;

mod common;

fn check(spec: &str) -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../generated/specs").join(spec);
    let o = Command::new(env!("CARGO_BIN_EXE_mpc")).arg("check").arg(&path).output().expect("run mpc");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

#[test]
fn check_shows_the_tasks_the_spheres_and_the_soft_rows() {
    let out = check("tiago_wb.yaml");
    for want in [
        "obstacles: 10 points x 6 bodies (1 base point + 5 spheres) = NG = 60 soft rows on stages 0..4 (cbf_stages = 5)",
        "end effector: `gripper_grasping_frame` + offset [0, 0, 0] (link frame), from the root `base_footprint`: \
         position weight 50, orientation weight 2 on stages 0..19; terminal position weight 200, orientation weight 8 at x_N",
        "collision spheres (5; the CBFs add sphere_margin",
        "terminal cost: Q_N on the states (the table's Q_N column); the end effector's pose at x_N (weights 200 and 8)",
    ] {
        assert!(out.contains(want), "`mpc check` lacks\n  {want}\nin\n{out}");
    }
    let spheres: Vec<&str> =
        out.lines().skip_while(|l| !l.starts_with("collision spheres")).skip(2).take(5).collect();
    assert!(
        spheres[0].contains("arm_3_link")
            && spheres[0].contains("[-0.01, -0.0135, -0.111]")
            && spheres[0].ends_with("0.075"),
        "{spheres:?}"
    );
    // The seed's Fetch: a base point only, no task, no terminal cost on the states.
    let seed = check("fetch_seed.yaml");
    assert!(
        seed.contains("= NG = ") && !seed.contains("end effector:") && !seed.contains("collision spheres"),
        "{seed}"
    );
}

/// The `wraps` column of the states follows the spec's `base.wrap_heading` and `wrap` (issue 32):
/// the test robot from a directory outside the workspace, with its defaults (the heading and the
/// continuous wrist wrap) and with the heading and the wrist unwrapped, a revolute joint wrapped.
#[test]
fn check_shows_the_angle_convention_of_each_state() {
    let dir = std::env::temp_dir().join(format!("mpc-check-wrap-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("testbot.urdf"), common::URDF).unwrap();
    let wrapping = |spec: &str| -> Vec<String> {
        std::fs::write(dir.join("robot.yaml"), spec).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_mpc"))
            .args(["check", "robot.yaml"])
            .current_dir(&dir)
            .output()
            .expect("run mpc");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let out = String::from_utf8(o.stdout).unwrap();
        let header = out.lines().find(|l| l.trim_start().starts_with("#  name")).expect("the states table");
        assert!(header.ends_with("wraps"), "{header}");
        // The rows up to the blank line; a state wraps when its row ends in `yes`.
        let rows = out.lines().skip_while(|l| *l != header).skip(1).take_while(|l| !l.trim().is_empty());
        rows.filter(|r| r.ends_with(" yes"))
            .map(|r| r.split_whitespace().nth(1).unwrap().to_string())
            .collect()
    };
    assert_eq!(wrapping(common::SPEC), ["theta", "wrist"]);
    let changed = common::SPEC
        .replace("max_angular_velocity: 1.2 }", "max_angular_velocity: 1.2, wrap_heading: false }")
        .replace(
            "  position_bounds: false\n",
            "  position_bounds: false\n  overrides:\n    wrist: { wrap: false }\n    shoulder: { wrap: true }\n",
        );
    assert_ne!(changed, common::SPEC);
    assert_eq!(wrapping(&changed), ["shoulder"]);
    let _ = std::fs::remove_dir_all(&dir);
}
