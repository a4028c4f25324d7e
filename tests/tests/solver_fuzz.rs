//! 10,000 random, mostly hostile parameter sets: NaN, +-inf, 1e300, obstacles on the robot, x0
//! far from the reference, garbage warm starts; one call in ten is a real-time iteration
//! (`rti_prepare` then `rti_feedback`) on the same input. No call panics, every call returns a
//! status, and a following valid call still converges to the solution of a fresh solver.

#[path = "solver_common.rs"]
mod common;

use common::{put_obstacle, straight, Instance};
use mpc_generated::FetchSeed;
use mpc_runtime::solver::{Guess, Solver, Status, WarmStart};
use mpc_runtime::Ocp;
use mpc_tests::rng::Rng;

const HOSTILE: [f64; 7] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e300, 1e30, 0.0];

fn valid_instance() -> Instance {
    let x0 = [0.0, 0.0, 0.0, 0.2, 0.0, 0.5, 0.0, 1.0, 0.0, 0.5, 0.0];
    let mut inst = straight::<FetchSeed>(&x0, 0.5, 0.3);
    put_obstacle::<FetchSeed>(&mut inst, 0, 1.2, 0.4);
    inst
}

fn pick(rng: &mut Rng, len: usize) -> usize {
    (rng.next_u64() % len.max(1) as u64) as usize
}

/// A random parameter set: the valid one with one or more kinds of damage.
fn damaged(rng: &mut Rng, base: &Instance) -> Instance {
    let mut inst = base.clone();
    let (n, nx) = (FetchSeed::N, FetchSeed::NX);
    match pick(rng, 8) {
        0 => {
            let i = pick(rng, nx);
            inst.x0[i] = HOSTILE[pick(rng, HOSTILE.len())];
        }
        1 => {
            let i = pick(rng, inst.xref.len());
            inst.xref[i] = HOSTILE[pick(rng, HOSTILE.len())];
        }
        2 => {
            let i = pick(rng, inst.obstacles.len());
            inst.obstacles[i] = HOSTILE[pick(rng, HOSTILE.len())];
        }
        3 => {
            // Obstacles exactly at the robot.
            let (x, y) = (inst.x0[0], inst.x0[1]);
            for j in 0..=pick(rng, FetchSeed::NOBS) {
                put_obstacle::<FetchSeed>(&mut inst, j.min(FetchSeed::NOBS - 1), x, y);
            }
        }
        4 => {
            // x0 far from the reference.
            for v in &mut inst.x0 {
                *v += rng.uniform(-50.0, 50.0);
            }
        }
        5 => {
            // Huge but finite references.
            let scale = 10f64.powi(pick(rng, 300) as i32);
            for k in 0..=n {
                inst.xref[k * nx] *= scale;
                inst.xref[k * nx + 2] = rng.uniform(-1e6, 1e6);
            }
        }
        6 => {
            // Wrong sizes.
            match pick(rng, 3) {
                0 => inst.x0.pop(),
                1 => inst.xref.pop(),
                _ => inst.obstacles.pop(),
            };
        }
        _ => {
            for v in inst.xref.iter_mut().chain(inst.obstacles.iter_mut()) {
                *v = rng.uniform(-100.0, 100.0);
            }
        }
    }
    inst
}

#[test]
fn hostile_inputs_never_break_the_solver() {
    let base = valid_instance();
    let mut fresh = Solver::<FetchSeed>::new(common::settings::<FetchSeed>()).unwrap();
    assert_eq!(fresh.solve(&base.params(), WarmStart::Cold).status, Status::Converged);
    let reference = fresh.solution().clone();

    let mut settings = common::settings::<FetchSeed>();
    settings.max_iterations = 15; // keeps 10,000 solves quick; statuses still cover every path
    let mut solver = Solver::<FetchSeed>::new(settings).unwrap();
    let mut rng = Rng::new(7);
    let mut counts = [0usize; 8];
    let garbage_x: Vec<f64> =
        (0..(FetchSeed::N + 1) * FetchSeed::NX).map(|i| (i as f64).sin() * 1e3).collect();
    let garbage_u: Vec<f64> = (0..FetchSeed::N * FetchSeed::NU).map(|i| (i as f64).cos() * 1e2).collect();
    let mut bad_u = garbage_u.clone();
    bad_u[3] = f64::NAN;
    for call in 0..10_000 {
        let inst = damaged(&mut rng, &base);
        let warm = match pick(&mut rng, 4) {
            0 => WarmStart::Cold,
            1 => WarmStart::Previous,
            2 => WarmStart::Guess(Guess { x: &garbage_x, u: &garbage_u, slack: &[], sigma: &[], lam: &[] }),
            _ => WarmStart::Guess(Guess { x: &garbage_x, u: &bad_u, slack: &[], sigma: &[], lam: &[] }),
        };
        // Every tenth call is a real-time iteration (preparation, then the feedback with the
        // same hostile measurement).
        let r = if call % 10 == 5 {
            let p = solver.rti_prepare(&inst.params(), warm);
            if p.status == Status::RealTimeIteration {
                solver.rti_feedback(&inst.x0)
            } else {
                p
            }
        } else {
            solver.solve(&inst.params(), warm)
        };
        let idx = match r.status {
            Status::Converged => 0,
            Status::Acceptable => 1,
            Status::IterationLimit => 2,
            Status::TimeLimit => 3,
            Status::LocallyInfeasible => 4,
            Status::InvalidInput => 5,
            Status::NumericalError => 6,
            Status::RealTimeIteration => 7,
        };
        counts[idx] += 1;
        if r.status != Status::InvalidInput && r.status != Status::NumericalError {
            assert!(solver.solution().u.iter().all(|u| u.is_finite()), "call {call}: non-finite command");
        }
        if call % 200 == 199 {
            // A valid call still converges to the fresh solver's solution.
            let mut s = settings;
            s.max_iterations = 100;
            solver.set_settings(s).unwrap();
            let r = solver.solve(&base.params(), WarmStart::Cold);
            solver.set_settings(settings).unwrap();
            assert_eq!(r.status, Status::Converged, "call {call}: {r:?}");
            let d =
                solver.solution().u.iter().zip(&reference.u).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            let dx =
                solver.solution().x.iter().zip(&reference.x).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(d <= 1e-6 && dx <= 1e-6, "call {call}: |dU| {d:e}, |dX| {dx:e}");
        }
    }
    eprintln!("statuses [conv, acc, iter, time, infeas, invalid, numerical, real-time]: {counts:?}");
    assert!(counts[5] > 1000, "many calls are invalid input");
    assert_eq!(counts.iter().sum::<usize>(), 10_000);
}
