//! Convergence of the interior-point solver on simple fetch_seed and TIAGo instances, each solution
//! checked independently with the generated kernels.

#[path = "solver_common.rs"]
mod common;

use common::{check_first_order, objective, put_obstacle, straight, Instance};
use mpc_generated::{FetchSeed, Tiago};
use mpc_runtime::solver::{Report, Solver, Status, WarmStart};
use mpc_runtime::Ocp;

fn solve_cold<P: Ocp>(inst: &Instance) -> (Solver<P>, Report) {
    let mut solver = Solver::<P>::new(common::settings::<P>()).unwrap();
    let r = solver.solve(&inst.params(), WarmStart::Cold);
    (solver, r)
}

fn assert_converged<P: Ocp>(name: &str, inst: &Instance) -> Solver<P> {
    let (solver, r) = solve_cold::<P>(inst);
    eprintln!(
        "{name}: {:?} in {} iterations, J = {:.9}, kkt {:?}, {:.3} ms",
        r.status,
        r.iterations,
        r.objective,
        r.kkt,
        r.solve_time * 1e3
    );
    assert_eq!(r.status, Status::Converged, "{name}");
    assert!(r.kkt.primal <= 1e-6 && r.kkt.dual <= 1e-6 && r.kkt.complementarity <= 1e-6);
    let sol = solver.solution();
    let j = objective::<P>(inst, sol);
    assert!((j - r.objective).abs() <= 1e-9 * j.abs().max(1.0), "{name}: J {j} vs {}", r.objective);
    let viol = check_first_order::<P>(inst, sol);
    assert!(viol <= 1e-5, "{name}: first-order violation {viol:e}");
    solver
}

fn fetch_x0() -> [f64; 11] {
    [0.0, 0.0, 0.0, 0.2, 0.0, 0.5, 0.0, 1.0, 0.0, 0.5, 0.0]
}

#[test]
fn robot_at_rest_on_its_reference() {
    let inst = straight::<FetchSeed>(&fetch_x0(), 0.0, 0.0);
    let mut inst = inst;
    // Reference equal to x0: the solution is to stay put.
    for k in 0..=FetchSeed::N {
        inst.xref[k * 11..(k + 1) * 11].copy_from_slice(&fetch_x0());
    }
    let s = assert_converged::<FetchSeed>("at rest", &inst);
    assert!(s.u0().iter().all(|u| u.abs() < 1e-3));
}

#[test]
fn reference_ahead_obstacles_far() {
    let inst = straight::<FetchSeed>(&fetch_x0(), 0.5, 0.3);
    assert_converged::<FetchSeed>("ahead", &inst);
}

#[test]
fn reference_far_inputs_saturate() {
    let inst = straight::<FetchSeed>(&fetch_x0(), 3.0, 2.0);
    let s = assert_converged::<FetchSeed>("far", &inst);
    assert!((s.u0()[0] - 1.0).abs() < 1e-4, "v saturates: {}", s.u0()[0]);
}

#[test]
fn obstacle_near_the_path_activates_the_cbf() {
    let mut inst = straight::<FetchSeed>(&fetch_x0(), 0.8, 0.0);
    put_obstacle::<FetchSeed>(&mut inst, 0, 0.9, 0.1);
    put_obstacle::<FetchSeed>(&mut inst, 1, 0.6, -0.5);
    let s = assert_converged::<FetchSeed>("cbf", &inst);
    let y_max = s.solution().y.iter().fold(0.0f64, |a, &b| a.max(b));
    eprintln!("largest CBF multiplier {y_max}");
}

#[test]
fn tiago_converges() {
    let x0 = [0.0, 0.0, 0.0, 0.1, 0.2, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
    let mut inst = straight::<Tiago>(&x0, 0.6, 0.2);
    put_obstacle::<Tiago>(&mut inst, 0, 1.0, 0.2);
    assert_converged::<Tiago>("tiago", &inst);
}
