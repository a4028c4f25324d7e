//! 10,000 random, mostly hostile parameter sets: NaN, +-inf, 1e300, obstacles on the robot, x0
//! far from the reference, garbage warm starts; one call in ten is a real-time iteration
//! (`rti_prepare` then `rti_feedback`) on the same input. No call panics, every call returns a
//! status, and a following valid call still converges to the solution of a fresh solver.
//!
//! Run on the seed's problem (`fetch_seed`: eight decoupled joints and the base, 2-D points) and on
//! the TIAGo whole-body problem (`tiago_wb`: one coupled component per stage through the forward
//! kinematics, 3-D points, end-effector targets, which get their own damage: NaN, infinite, huge,
//! a quaternion that is not unit).

#[path = "solver_common.rs"]
mod common;

use common::{put_obstacle, straight, Instance};
use mpc_generated::{FetchSeed, TiagoWb};
use mpc_runtime::solver::{Guess, Solver, Status, WarmStart};
use mpc_runtime::Ocp;
use mpc_tests::rng::Rng;
use mpc_tests::wholebody::{FIRST_TARGET, TARGET_QUATERNION, TIAGO_ARM, WORLD};

const HOSTILE: [f64; 7] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e300, 1e30, 0.0];

fn fetch_instance() -> Instance {
    let x0 = [0.0, 0.0, 0.0, 0.2, 0.0, 0.5, 0.0, 1.0, 0.0, 0.5, 0.0];
    let mut inst = straight::<FetchSeed>(&x0, 0.5, 0.3);
    put_obstacle::<FetchSeed>(&mut inst, 0, 1.2, 0.4);
    inst
}

/// TIAGo at the start of the whole-body reach loop (`mpc_tests::wholebody`): the table, box and
/// shelf points, the first target, the base reference along +x.
fn tiago_instance() -> Instance {
    let (n, nx) = (TiagoWb::N, TiagoWb::NX);
    let mut x0 = vec![0.0; nx];
    x0[3..].copy_from_slice(&TIAGO_ARM);
    let mut xref = Vec::with_capacity((n + 1) * nx);
    let mut targets = Vec::with_capacity((n + 1) * 7);
    for k in 0..=n {
        let mut r = x0.clone();
        r[0] = 0.3 * TiagoWb::DT * k as f64;
        xref.extend_from_slice(&r);
        targets.extend_from_slice(&FIRST_TARGET);
        targets.extend_from_slice(&TARGET_QUATERNION);
    }
    let mut obstacles = Vec::with_capacity(TiagoWb::NOBS * (n + 1) * 3);
    for o in &WORLD {
        for _ in 0..=n {
            obstacles.extend_from_slice(o);
        }
    }
    Instance { x0, xref, obstacles, targets }
}

fn pick(rng: &mut Rng, len: usize) -> usize {
    (rng.next_u64() % len.max(1) as u64) as usize
}

/// Puts obstacle point `j` at `(x, y)` (and `z = 0.5` for 3-D points) on every stage.
fn put_point<P: Ocp>(inst: &mut Instance, j: usize, x: f64, y: f64) {
    if P::OBS_DIM == 2 {
        put_obstacle::<P>(inst, j, x, y);
        return;
    }
    for k in 0..=P::N {
        let at = (j * (P::N + 1) + k) * 3;
        inst.obstacles[at..at + 3].copy_from_slice(&[x, y, 0.5]);
    }
}

/// Whether `inst` is what `Solver::solve` must accept: every size right, every number finite,
/// every target quaternion of unit norm (to 1e-6).
fn well_formed<P: Ocp>(inst: &Instance) -> bool {
    let (n, nx) = (P::N, P::NX);
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    let unit = inst.targets.chunks_exact(7).all(|t| {
        let q2: f64 = t[3..].iter().map(|q| q * q).sum();
        (q2 - 1.0).abs() <= 1e-6
    });
    inst.x0.len() == nx
        && inst.xref.len() == (n + 1) * nx
        && inst.obstacles.len() == P::NOBS * (n + 1) * P::OBS_DIM
        && inst.targets.len() == (n + 1) * P::NT
        && finite(&inst.x0)
        && finite(&inst.xref)
        && finite(&inst.obstacles)
        && finite(&inst.targets)
        && unit
}

/// A random parameter set: the valid one with one or more kinds of damage.
fn damaged<P: Ocp>(rng: &mut Rng, base: &Instance) -> Instance {
    let mut inst = base.clone();
    let (n, nx) = (P::N, P::NX);
    let kinds = if P::NT > 0 { 9 } else { 8 };
    match pick(rng, kinds) {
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
            for j in 0..=pick(rng, P::NOBS) {
                put_point::<P>(&mut inst, j.min(P::NOBS - 1), x, y);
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
            match pick(rng, if P::NT > 0 { 4 } else { 3 }) {
                0 => inst.x0.pop(),
                1 => inst.xref.pop(),
                2 => inst.obstacles.pop(),
                _ => inst.targets.pop(),
            };
        }
        8 => {
            // End-effector targets: a hostile number, a target far away, or a quaternion off
            // the unit sphere.
            let k = pick(rng, n + 1);
            let t = &mut inst.targets[k * 7..(k + 1) * 7];
            match pick(rng, 3) {
                0 => t[pick(rng, 7)] = HOSTILE[pick(rng, HOSTILE.len())],
                1 => t[..3].iter_mut().for_each(|v| *v += rng.uniform(-1e3, 1e3)),
                _ => t[3..].iter_mut().for_each(|v| *v *= 1.5),
            }
        }
        _ => {
            for v in inst.xref.iter_mut().chain(inst.obstacles.iter_mut()) {
                *v = rng.uniform(-100.0, 100.0);
            }
        }
    }
    inst
}

/// 10,000 calls on `P` from damaged copies of `base` (see the module docs).
fn fuzz<P: Ocp>(base: &Instance) {
    let mut fresh = Solver::<P>::new(common::settings::<P>()).unwrap();
    assert_eq!(fresh.solve(&base.params(), WarmStart::Cold).status, Status::Converged);
    let reference = fresh.solution().clone();

    let mut settings = common::settings::<P>();
    settings.max_iterations = 15; // keeps 10,000 solves quick; statuses still cover every path
    let mut solver = Solver::<P>::new(settings).unwrap();
    let mut rng = Rng::new(7);
    let mut counts = [0usize; 8];
    let garbage_x: Vec<f64> = (0..(P::N + 1) * P::NX).map(|i| (i as f64).sin() * 1e3).collect();
    let garbage_u: Vec<f64> = (0..P::N * P::NU).map(|i| (i as f64).cos() * 1e2).collect();
    let mut bad_u = garbage_u.clone();
    bad_u[3] = f64::NAN;
    for call in 0..10_000 {
        let inst = damaged::<P>(&mut rng, base);
        let kind = pick(&mut rng, 4);
        // What the solver must call invalid input, decided here independently of it: a wrong
        // size, a non-finite number, a target quaternion off the unit sphere, a warm start
        // with a NaN.
        let expect_invalid = !well_formed::<P>(&inst) || kind == 3;
        let warm = match kind {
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
            Status::RealTimeIteration | Status::RealTimeIterationPoor => 7,
        };
        counts[idx] += 1;
        assert_eq!(
            r.status == Status::InvalidInput,
            expect_invalid,
            "call {call}: status {:?}, invalid input expected: {expect_invalid}",
            r.status
        );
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
    eprintln!(
        "{}: statuses [conv, acc, iter, time, infeas, invalid, numerical, real-time]: {counts:?}",
        P::NAME
    );
    assert!(counts[5] > 1000 && counts[5] < 9000, "both valid and invalid inputs are exercised");
    // Without state bounds the restoration's simulation satisfies every constraint: never a
    // verdict of infeasibility (fetch_seed: 0 of 10,000; before the restoration phase, 17 of
    // 600 hostile instances were called infeasible).
    let state_bounds = (0..P::NX).any(|i| P::W_LOWER[i].is_finite() || P::W_UPPER[i].is_finite());
    if !state_bounds {
        assert_eq!(counts[4], 0, "{}: locally infeasible without state bounds", P::NAME);
    }
}

#[test]
fn hostile_inputs_never_break_the_solver() {
    fuzz::<FetchSeed>(&fetch_instance());
}

#[test]
fn hostile_inputs_never_break_the_whole_body_solver() {
    fuzz::<TiagoWb>(&tiago_instance());
}
