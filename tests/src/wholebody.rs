//! The whole-body closed loop shared by the tests and the closed-loop benchmark: TIAGo (the
//! `tiago_wb.yaml` spec, at any horizon) drives down a corridor past a box on the floor and a shelf
//! board at arm height, and brings its grasp frame to a point above a table; at step
//! [`SECOND_TARGET_STEP`] the target moves (a lift), so the active set changes twice.
//!
//! The plant is the model's own Euler step (`stage_values_tail`): this loop measures the
//! solver, not model mismatch. The ten obstacle points are fixed in the world and the same on
//! every stage (`[x, y, z]`, the spec's 3-D obstacles).

use std::time::Instant;

use mpc_runtime::alloc_count::allocations;
use mpc_runtime::solver::{Params, Settings, Solver, Status, WarmStart};
use mpc_runtime::Ocp;

/// TIAGo's states: base `x, y, theta`, torso, arm_1..arm_7.
pub const NX: usize = 11;
/// Collision spheres of `tiago_wb.yaml`.
pub const NSPHERE: usize = 5;

/// Planar clearance radius of the base point in `tiago_wb.yaml` (`obstacles.d_safe`).
pub const D_SAFE: f64 = 0.35;

/// TIAGo's start pose of the torso and the arm (inside the URDF's limits): torso, arm_1..arm_7.
pub const TIAGO_ARM: [f64; 8] = [0.15, 0.2, -1.0, -0.2, 1.9, -1.57, 1.2, 0.0];

/// The base path: along `y = 0` at this speed (m/s) ...
pub const BASE_SPEED: f64 = 0.3;
/// ... up to this `x` (m), where the reference stops.
pub const BASE_STOP: f64 = 2.0;

/// The first end-effector target: above the table, beside the base path's end, gripper down.
pub const FIRST_TARGET: [f64; 3] = [2.3, 0.75, 0.9];
/// The second target (a lift and a move along the table), from [`SECOND_TARGET_STEP`] on.
pub const SECOND_TARGET: [f64; 3] = [2.1, 0.7, 1.1];
/// The step at which the target moves.
pub const SECOND_TARGET_STEP: usize = 90;
/// Target orientation `[qw, qx, qy, qz]`: 180 degrees about the map's x axis (gripper down).
pub const TARGET_QUATERNION: [f64; 4] = [0.0, 1.0, 0.0, 0.0];

/// The world's obstacle points `[x, y, z]`: the table's near edge at `y = 0.6`, `z = 0.75`
/// (five points), a table leg, a box on the floor beside the path, and a shelf board at arm
/// height on the other side.
pub const WORLD: [[f64; 3]; 10] = [
    [1.9, 0.6, 0.75],
    [2.1, 0.6, 0.75],
    [2.3, 0.6, 0.75],
    [2.5, 0.6, 0.75],
    [2.7, 0.6, 0.75],
    [1.9, 0.6, 0.35],
    [1.2, -0.55, 0.3],
    [1.4, -0.55, 0.3],
    [0.8, 0.65, 1.0],
    [1.0, 0.65, 1.0],
];

/// The generated module's geometry helpers (`fk::end_effector`, `fk::sphere_centers` and the
/// radii), passed in so that the loop runs on any horizon's module of the same spec.
#[derive(Clone, Copy)]
pub struct TiagoFk {
    /// `fk::end_effector`: the grasp frame's `[x, y, z, qw, qx, qy, qz]` in the map frame.
    pub end_effector: fn(&[f64; NX]) -> [f64; 7],
    /// `fk::sphere_centers`: the sphere centres in the map frame.
    pub sphere_centers: fn(&[f64; NX], &mut [f64; 3 * NSPHERE]),
    /// `fk::SPHERE_RADII`.
    pub radii: [f64; NSPHERE],
    /// `fk::SPHERE_MARGIN`.
    pub margin: f64,
}

/// The geometry of `mpc_generated::TiagoWb` (the spec at N = 20).
pub const TIAGO_WB: TiagoFk = TiagoFk {
    end_effector: mpc_generated::tiago_wb::fk::end_effector,
    sphere_centers: mpc_generated::tiago_wb::fk::sphere_centers,
    radii: mpc_generated::tiago_wb::fk::SPHERE_RADII,
    margin: mpc_generated::tiago_wb::fk::SPHERE_MARGIN,
};

/// One closed loop's record, step by step.
pub struct LoopRecord {
    /// Wall-clock time of each `solve` (s).
    pub times: Vec<f64>,
    /// Newton steps of each solve.
    pub iterations: Vec<usize>,
    /// Status of each solve.
    pub statuses: Vec<Status>,
    /// Distance of the grasp frame to the current target after each step (m).
    pub ee_error: Vec<f64>,
    /// Smallest clearance after each step (m): of every sphere to every point (Euclidean, minus
    /// the radius), and of the base point to every point in the plane (minus `D_SAFE`). The
    /// margin is not subtracted: a negative value is a collision, a value below the margin a CBF
    /// that let the body closer than the spec asks.
    pub clearance: Vec<f64>,
    /// Allocations counted by `mpc_runtime::alloc_count` during the solves and shifts (zero
    /// unless the binary installs the counting allocator).
    pub allocations: u64,
}

/// The smallest clearance at state `x` (see [`LoopRecord::clearance`]).
pub fn clearance(fk: &TiagoFk, x: &[f64; NX]) -> f64 {
    let mut c = [0.0; 3 * NSPHERE];
    (fk.sphere_centers)(x, &mut c);
    let mut min = f64::INFINITY;
    for o in &WORLD {
        let base = ((x[0] - o[0]).powi(2) + (x[1] - o[1]).powi(2)).sqrt() - D_SAFE;
        min = min.min(base);
        for (s, r) in c.chunks_exact(3).zip(&fk.radii) {
            let d = ((s[0] - o[0]).powi(2) + (s[1] - o[1]).powi(2) + (s[2] - o[2]).powi(2)).sqrt();
            min = min.min(d - r);
        }
    }
    min
}

/// Runs `steps` warm-started steps (cold on the first) of the reach task with `settings`.
///
/// # Panics
/// If `P` is not a TIAGo whole-body problem (`NX = 11`, 3-D obstacles, an end-effector task,
/// ten points) or the settings are invalid: this is a test and bench harness.
pub fn reach_loop<P: Ocp>(fk: &TiagoFk, steps: usize, settings: Settings) -> LoopRecord {
    assert!(P::NX == NX && P::OBS_DIM == 3 && P::NT == 7 && P::NOBS == WORLD.len());
    let (n, nu) = (P::N, P::NU);
    let mut solver = Solver::<P>::new(settings).expect("valid settings");
    let mut x = [0.0; NX];
    x[3..].copy_from_slice(&TIAGO_ARM);
    let mut x0 = x.to_vec();
    let mut xref = vec![0.0; (n + 1) * NX];
    let mut targets = vec![0.0; (n + 1) * 7];
    let mut obstacles = vec![0.0; P::NOBS * (n + 1) * 3];
    for (j, o) in WORLD.iter().enumerate() {
        for k in 0..=n {
            obstacles[(j * (n + 1) + k) * 3..][..3].copy_from_slice(o);
        }
    }
    let (mut w, mut phi, mut g) = (vec![0.0; P::NW], vec![0.0; NX], vec![0.0; P::NG_TAIL]);
    let p0 = vec![0.0; P::NP];
    let mut rec = LoopRecord {
        times: Vec::with_capacity(steps),
        iterations: Vec::with_capacity(steps),
        statuses: Vec::with_capacity(steps),
        ee_error: Vec::with_capacity(steps),
        clearance: Vec::with_capacity(steps),
        allocations: 0,
    };
    for step in 0..steps {
        let goal = if step < SECOND_TARGET_STEP { FIRST_TARGET } else { SECOND_TARGET };
        for k in 0..=n {
            let r = &mut xref[k * NX..(k + 1) * NX];
            r[0] = (BASE_SPEED * P::DT * (step + k) as f64).min(BASE_STOP);
            r[1] = 0.0;
            r[2] = 0.0;
            r[3..].copy_from_slice(&TIAGO_ARM);
            let t = &mut targets[k * 7..(k + 1) * 7];
            t[..3].copy_from_slice(&goal);
            t[3..].copy_from_slice(&TARGET_QUATERNION);
        }
        x0.copy_from_slice(&x);
        let params = Params { x0: &x0, xref: &xref, obstacles: &obstacles, targets: &targets };
        let warm = if step == 0 { WarmStart::Cold } else { WarmStart::Previous };
        let before = allocations();
        let start = Instant::now();
        let r = solver.solve(&params, warm);
        let time = start.elapsed().as_secs_f64();
        w[..NX].copy_from_slice(&x);
        w[NX..NX + nu].copy_from_slice(solver.u0());
        solver.shift();
        rec.allocations += allocations() - before;
        P::stage_values_tail(&w, &p0, &mut phi, &mut g);
        x.copy_from_slice(&phi);
        let ee = (fk.end_effector)(&x);
        let err = ((ee[0] - goal[0]).powi(2) + (ee[1] - goal[1]).powi(2) + (ee[2] - goal[2]).powi(2)).sqrt();
        rec.times.push(time);
        rec.iterations.push(r.iterations);
        rec.statuses.push(r.status);
        rec.ee_error.push(err);
        rec.clearance.push(clearance(fk, &x));
    }
    rec
}
