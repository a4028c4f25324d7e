//! A firmware-style control loop for a whole-body spec (TIAGo, `generated/specs/tiago_wb.yaml`)
//! on the typed API: everything is constructed once, then each cycle fills the typed `Input`
//! (measured state, the base plan, the gripper's target pose, a few 3-D obstacle points), solves
//! warm, applies `U[0]` to a kinematic model of the robot and shifts. The loop allocates nothing
//! (the counting allocator checks it), and the example fails (exit 1) unless the gripper ends on
//! its target. docs/firmware.md walks through it; CI runs it (`.ci/run`).
//!
//! `cargo run --release -p mpc-examples --example wholebody_firmware`

use std::process::ExitCode;
use std::time::Duration;

use mpc_generated::tiago_wb::{self, control, fk, state, Input, TiagoWb};
use mpc_runtime::alloc_count::{allocations, CountingAllocator};
use mpc_runtime::solver::{Settings, Solver, Status, WarmStart};

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

/// The gripper's target: above a table, gripper pointing down (180 degrees about the map's x).
const TARGET: [f64; 7] = [2.3, 0.75, 0.9, 0.0, 1.0, 0.0, 0.0];
/// What the depth camera sees, map frame: the table's near edge and a box on the floor.
const POINTS: [[f64; 3]; 5] =
    [[2.1, 0.6, 0.75], [2.3, 0.6, 0.75], [2.5, 0.6, 0.75], [1.2, -0.55, 0.3], [1.4, -0.55, 0.3]];
/// Torso and arm posture at the start and in the reference (torso, arm_1..arm_7).
const POSTURE: [f64; 8] = [0.15, 0.2, -1.0, -0.2, 1.9, -1.57, 1.2, 0.0];
const CYCLES: usize = 100;
/// How close the gripper must end to its target (m).
const TOLERANCE: f64 = 0.03;

/// One Euler step of the model the spec compiles (a differential base, joints integrating their
/// velocity commands): the stand-in for the robot's drivers and encoders.
fn apply(x: &mut [f64; tiago_wb::NX], u: &[f64; tiago_wb::NU]) {
    let dt = tiago_wb::DT;
    let (v, omega, theta) = (u[control::V], u[control::OMEGA], x[state::THETA]);
    x[state::X] += dt * v * theta.cos();
    x[state::Y] += dt * v * theta.sin();
    x[state::THETA] += dt * omega;
    for (q, qdot) in x[state::TORSO_LIFT_JOINT..].iter_mut().zip(&u[control::TORSO_LIFT_JOINT..]) {
        *q += dt * qdot;
    }
}

fn main() -> ExitCode {
    // Once, at start-up: the solver's memory and the input's arrays.
    let settings = Settings::for_problem::<TiagoWb>().with_time_limit(Duration::from_millis(50));
    let mut solver = Solver::<TiagoWb>::new(settings).expect("valid settings");
    let mut x = [0.0; tiago_wb::NX]; // the measured state
    x[state::TORSO_LIFT_JOINT..].copy_from_slice(&POSTURE);
    let mut input = Input::at(x);

    let (mut allocated, mut converged) = (0, 0);
    for cycle in 0..CYCLES {
        let before = allocations();
        input.x0 = x;
        for (k, r) in input.reference.iter_mut().enumerate() {
            r[state::X] = (0.03 * (cycle + k) as f64).min(2.0); // the base plan: 0.3 m/s to x = 2 m
            r[state::TORSO_LIFT_JOINT..].copy_from_slice(&POSTURE);
        }
        input.set_target(TARGET);
        input.set_obstacles(&POINTS); // the other slots are padding, at the new x0
        let warm = if cycle == 0 { WarmStart::Cold } else { WarmStart::Previous };
        let report = input.solve(&mut solver, warm);
        apply(&mut x, tiago_wb::u0(&solver));
        solver.shift();
        allocated += allocations() - before;
        converged += usize::from(report.status == Status::Converged);
        if cycle % 10 == 0 || cycle == CYCLES - 1 {
            let ee = fk::end_effector(&x);
            println!(
                "cycle {cycle:3}: {:?} in {:2} iterations, {:>10?}, base ({:.3}, {:.3}), gripper {:.3} m from the target",
                report.status,
                report.iterations,
                report.solve_duration(),
                x[state::X],
                x[state::Y],
                distance(&ee, &TARGET)
            );
        }
    }

    let error = distance(&fk::end_effector(&x), &TARGET);
    println!(
        "gripper {error:.4} m from the target after {CYCLES} cycles ({converged} converged), {allocated} allocations in the loop"
    );
    if error > TOLERANCE || allocated != 0 {
        eprintln!("error: the gripper must end within {TOLERANCE} m of the target with no allocation");
        return ExitCode::FAILURE;
    }
    ExitCode::SUCCESS
}

/// The distance between the positions of two poses (m).
fn distance(a: &[f64; 7], b: &[f64; 7]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}
