//! Spec variants beyond the two reference robots: every base type, with and without dynamics
//! slacks and obstacles, and an off-centre clearance point. Each must generate a module
//! that parses, and the graph interpreter must reproduce the kinematics by hand.

use std::path::Path;

use mpc_codegen::ocp;
use mpc_codegen::sym::{Arg, Input};
use mpc_spec::{load_str, LoadOptions, Problem};

fn spec(base: &str, extra: &str) -> String {
    format!(
        "robot: variant\n{base}\njoints:\n  list:\n    - {{ name: lift, type: prismatic, lower: 0.0, upper: 0.4, max_velocity: 0.1 }}\n    - {{ name: roll, type: continuous, max_velocity: 2.0 }}\n  position_bounds: true\nhorizon: {{ steps: 8, dt: 0.05 }}\ncost:\n  Q: {{ \"*\": 1.0 }}\n  R: {{ \"*\": 0.1 }}\n{extra}"
    )
}

fn problem(src: &str) -> Problem {
    match load_str(Path::new("variant.yaml"), src, &LoadOptions::default()) {
        Ok(p) => p,
        Err(r) => panic!("{r}"),
    }
}

fn generate(p: &Problem) -> String {
    let funcs = ocp::build(p);
    match mpc_codegen::emit::emit(p, &funcs, "variant.yaml") {
        Ok((src, _)) => src,
        Err(e) => panic!("{e}"),
    }
}

const DIFF: &str = "base: { type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.0 }";
const OMNI: &str = "base: { type: omnidirectional, max_linear_velocity: 0.8, max_angular_velocity: 1.0 }";
const FIXED: &str = "base: { type: fixed }";
const SLACK: &str = "dynamics_slack: { lower: -0.5, upper: 0.5, weight: 100.0 }\n";
const OBST: &str =
    "obstacles: { count: 3, d_safe: 0.5, gamma: 0.2, cbf_stages: 4, slack_weight: 10.0, points: [ { name: front, x: 0.3, y: 0.1 }, { name: centre, x: 0.0, y: 0.0 } ] }\n";

#[test]
fn every_variant_generates() {
    for base in [DIFF, OMNI, FIXED] {
        for slack in ["", SLACK] {
            for obst in ["", OBST] {
                if base == FIXED && !obst.is_empty() {
                    continue; // rejected by the spec: no base position to keep clear
                }
                let extra = format!("{slack}{obst}");
                let p = problem(&spec(base, &extra));
                let src = generate(&p);
                assert!(src.contains("impl ::mpc_runtime::Ocp for Variant"), "{base} {extra}");
                let sz = ocp::Sizes::of(&p);
                assert_eq!(sz.ng, if obst.is_empty() { 0 } else { 6 }, "3 obstacles x 2 points");
                assert_eq!(sz.ns, if slack.is_empty() { 0 } else { sz.nx });
            }
        }
    }
}

#[test]
fn omnidirectional_kinematics_rotate_body_velocities() {
    let p = problem(&spec(OMNI, ""));
    let f = ocp::build(&p);
    // w = [x, y, theta, lift, roll, vx, vy, omega, lift_dot, roll_dot]
    let w = [1.0, 2.0, 0.7, 0.1, 3.0, 0.5, -0.3, 0.2, 0.05, 1.0];
    let vals = f.graph.eval(&f.phi, &|i: Input| match i.arg {
        Arg::W => w[i.index as usize],
        _ => 0.0,
    });
    let (c, s) = (0.7f64.cos(), 0.7f64.sin());
    let dt = 0.05;
    let expect = [
        1.0 + dt * (0.5 * c + 0.3 * s),
        2.0 + dt * (0.5 * s - 0.3 * c),
        0.7 + dt * 0.2,
        0.1 + dt * 0.05,
        3.0 + dt * 1.0,
    ];
    for (a, b) in vals.iter().zip(expect) {
        assert!((a - b).abs() < 1e-15, "{a} vs {b}");
    }
}

#[test]
fn off_centre_clearance_point_moves_with_the_heading() {
    let p = problem(&spec(DIFF, OBST));
    let f = ocp::build(&p);
    let sz = ocp::Sizes::of(&p);
    // Robot at (1, 0) heading +90 deg, at rest; obstacle 0 at (0.9, 0.3) now and next.
    let mut w = vec![0.0; sz.nw];
    w[0] = 1.0;
    w[2] = std::f64::consts::FRAC_PI_2;
    let mut pv = vec![0.0; sz.np];
    for (i, e) in ocp::tuning_layout(&p).iter().enumerate() {
        pv[sz.p_tune + i] = e.default;
    }
    for j in 0..3 {
        pv[sz.p_obs + 2 * j] = 0.9;
        pv[sz.p_obs + 2 * j + 1] = 0.3;
        pv[sz.p_obs_next + 2 * j] = 0.9;
        pv[sz.p_obs_next + 2 * j + 1] = 0.3;
    }
    let g = f.graph.eval(&f.g, &|i: Input| match i.arg {
        Arg::W => w[i.index as usize],
        Arg::P => pv[i.index as usize],
        _ => 0.0,
    });
    // The front point (0.3, 0.1) in the base frame sits at (1 - 0.1, 0.3) = the obstacle: h = -d^2.
    let h_front = -0.25;
    assert!((g[0] - (h_front - 0.8 * h_front)).abs() < 1e-12, "{}", g[0]);
    // The centre point is at distance sqrt(0.01 + 0.09) from it.
    let h_centre = 0.1 - 0.25;
    assert!((g[1] - (h_centre - 0.8 * h_centre)).abs() < 1e-12, "{}", g[1]);
}

#[test]
fn fixed_base_has_only_joint_states_and_bounds_come_from_the_joints() {
    let p = problem(&spec(FIXED, ""));
    assert_eq!(p.nx(), 2);
    let src = generate(&p);
    assert!(src.contains("pub const W_LOWER: [f64; NW] = [0.0, f64::NEG_INFINITY, -0.1, -2.0];"), "{src}");
}
