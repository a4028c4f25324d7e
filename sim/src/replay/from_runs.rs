//! Each kind of closed-loop run as a [`Track`]: the robot at the state each step's solve
//! started from, with that solve's plan.

use crate::reach::{Kinematics, ReachRun};
use crate::run::Run;
use crate::scenario_run::{Geometry, Mode, ScenarioRun};

use super::{Frame, Track};

/// The end-effector pose `[x, y, z, qw, qx, qy, qz]` of a state.
type PoseFn<'a> = &'a dyn Fn(&[f64]) -> [f64; 7];

/// The name of a mode's track: `whole-body` or `drive-then-reach`.
pub fn mode_name(sequential: bool) -> &'static str {
    if sequential {
        "drive-then-reach"
    } else {
        "whole-body"
    }
}

/// The plan's stages, each `nx` states: the base poses (the first three states, when
/// `moving_base`) and the end effector's positions (when `ee` gives them).
fn plan_of(
    plan: &[f64],
    nx: usize,
    moving_base: bool,
    ee: Option<PoseFn<'_>>,
) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let stages = plan.chunks_exact(nx.max(1));
    let base = if moving_base && nx >= 3 {
        stages.clone().map(|s| [s[0], s[1], s[2]]).collect()
    } else {
        Vec::new()
    };
    let ee = ee.map_or(Vec::new(), |f| {
        stages
            .map(|s| {
                let e = f(s);
                [e[0], e[1], e[2]]
            })
            .collect()
    });
    (base, ee)
}

/// The smallest of a step's clearances (infinite for none).
fn smallest(c: &[f64]) -> f64 {
    c.iter().copied().fold(f64::INFINITY, f64::min)
}

/// The Fetch demo's run ([`crate::simulate`]): a differential base, the LIDAR's points and the
/// obstacle centroids.
pub fn demo(run: &Run) -> Track {
    let nx = run.state_names.len();
    let frames = run
        .steps
        .iter()
        .map(|s| {
            let (plan_base, _) = plan_of(&s.plan, nx, true, None);
            Frame {
                t: s.t,
                x: s.x.clone(),
                solve_time: s.solve_time,
                iterations: s.iterations,
                status: format!("{:?}", s.status),
                clearance: s.clearance,
                ee: None,
                spheres: Vec::new(),
                plan_base,
                plan_ee: Vec::new(),
                sensed: s.sensed.clone(),
                used: s.centroids.iter().map(|c| [c[0], c[1], 0.0]).collect(),
            }
        })
        .collect();
    Track { name: mode_name(false).into(), dt: run.dt, frames }
}

/// A reach run ([`crate::reach::run_reach`]) from its start state `x0`.
pub fn reach(run: &ReachRun, kin: &Kinematics, x0: &[f64]) -> Track {
    let nx = x0.len();
    let mut centers = vec![0.0; 3 * kin.radii.len()];
    let ee = |x: &[f64]| (kin.end_effector)(x);
    let frames = run
        .steps
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let x = if k == 0 { x0 } else { &run.steps[k - 1].x };
            (kin.sphere_centers)(x, &mut centers);
            let e = ee(x);
            let (plan_base, plan_ee) = plan_of(&s.plan, nx, true, Some(&ee));
            Frame {
                t: k as f64 * run.dt,
                x: x.to_vec(),
                solve_time: s.solve_time,
                iterations: s.iterations,
                status: format!("{:?}", s.status),
                clearance: smallest(&s.clearance),
                ee: Some([e[0], e[1], e[2]]),
                spheres: centers.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
                plan_base,
                plan_ee,
                sensed: s.sensed.clone(),
                used: s.used.clone(),
            }
        })
        .collect();
    let sequential = run.mode == crate::reach::Mode::Sequential;
    Track { name: mode_name(sequential).into(), dt: run.dt, frames }
}

/// A scenario's run ([`crate::scenario_run::run_scenario`]); `moving_base`: whether the first
/// three states are the base's pose.
pub fn scenario(run: &ScenarioRun, geo: &Geometry, moving_base: bool) -> Track {
    let nx = run.x0.len();
    let ee = geo.end_effector.as_ref().map(|f| move |x: &[f64]| f(x));
    let ee_dyn: Option<PoseFn<'_>> = ee.as_ref().map(|f| f as PoseFn<'_>);
    let frames = run
        .steps
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let x = if k == 0 { &run.x0 } else { &run.steps[k - 1].x };
            let (plan_base, plan_ee) = plan_of(&s.plan, nx, moving_base, ee_dyn);
            let spheres = geo
                .spheres
                .as_ref()
                .map_or(Vec::new(), |f| f(x).chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect());
            Frame {
                t: s.t,
                x: x.clone(),
                solve_time: s.solve_time,
                iterations: s.iterations,
                status: format!("{:?}", s.status),
                clearance: smallest(&s.clearance),
                ee: ee_dyn.map(|f| {
                    let e = f(x);
                    [e[0], e[1], e[2]]
                }),
                spheres,
                plan_base,
                plan_ee,
                sensed: s.sensed.clone(),
                used: s.used.clone(),
            }
        })
        .collect();
    Track { name: mode_name(run.mode == Mode::Sequential).into(), dt: run.dt, frames }
}
