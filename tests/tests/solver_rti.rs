//! The real-time-iteration mode: `rti_prepare` (linearize at the predicted state, factorize)
//! then `rti_feedback` (the step for the measured state).
//!
//! - The feedback is the first-order (Newton) correction: from a converged solution, a measured
//!   state off the prediction by `delta` gives a command within `O(delta^2)` of the converged
//!   solve at the measured state, while the uncorrected command is `O(delta)` off.
//! - A converged solution is (close to) a fixed point: an exact prediction changes the command
//!   only by the difference between the tolerance's barrier parameter and `rti_mu`.
//! - Misuse and hostile inputs give statuses, not panics, and the next valid call works.
//! - Preparation and feedback allocate nothing over a 100-cycle closed loop.

#[path = "solver_common.rs"]
mod common;

use common::{put_obstacle, stage_params, straight, Instance};
use mpc_generated::FetchSeed;
use mpc_runtime::alloc_count::{allocations, CountingAllocator};
use mpc_runtime::solver::{Params, Solver, Status, WarmStart};
use mpc_runtime::Ocp;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

const NX: usize = FetchSeed::NX;

fn instance() -> Instance {
    let x0 = [0.0, 0.0, 0.0, 0.2, 0.0, 0.5, 0.0, 1.0, 0.0, 0.5, 0.0];
    let mut inst = straight::<FetchSeed>(&x0, 0.6, 0.3);
    put_obstacle::<FetchSeed>(&mut inst, 0, 1.5, 0.35);
    put_obstacle::<FetchSeed>(&mut inst, 1, 3.0, -0.4);
    inst
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// From the same warm start (the solution at the default `rti_mu`): predicting `x0 + delta` and feeding back
/// `x0` gives the same command as predicting `x0` exactly, to `O(delta^2)` (only stage 0's
/// linearization point differs), while not feeding back (`x0 + delta` as the measurement too)
/// is `O(delta)` off: the feedback phase carries the whole first-order correction.
#[test]
fn feedback_is_the_first_order_correction_for_the_measured_state() {
    let inst = instance();
    let mut solver = Solver::<FetchSeed>::new(common::settings::<FetchSeed>()).unwrap();
    assert_eq!(solver.solve(&inst.params(), WarmStart::Cold).status, Status::Converged);
    // Start at the solution of the barrier problem at `rti_mu` (repeated iterations, see the
    // next test): the Newton steps from the two linearization points then differ by
    // O(delta^2), not by delta times the distance to the solution.
    for _ in 0..12 {
        solver.rti_prepare(&inst.params(), WarmStart::Previous);
        solver.rti_feedback(&inst.x0);
    }
    let rti = |predicted: &[f64], measured: &[f64]| {
        let mut s = solver.clone();
        let p = Instance { x0: predicted.to_vec(), ..inst.clone() };
        assert_eq!(s.rti_prepare(&p.params(), WarmStart::Previous).status, Status::RealTimeIteration);
        let fb = s.rti_feedback(measured);
        assert_eq!(fb.status, Status::RealTimeIteration, "{fb:?}");
        assert_eq!(fb.iterations, 1);
        assert_eq!(&s.solution().x[..NX], measured, "x_0 is the measured state exactly");
        s.u0().to_vec()
    };
    let exact = rti(&inst.x0, &inst.x0);
    let mut errors = Vec::new();
    for &delta in &[1e-2, 3e-3, 1e-3] {
        // The prediction is off the measurement in x, y, heading and a joint.
        let mut predicted = inst.x0.clone();
        for (i, d) in [(0, 1.0), (1, -0.7), (2, 0.5), (5, 0.8)] {
            predicted[i] += d * delta;
        }
        let corrected = max_diff(&rti(&predicted, &inst.x0), &exact);
        let uncorrected = max_diff(&rti(&predicted, &predicted), &exact);
        eprintln!("delta {delta:e}: corrected {corrected:.2e}, without feedback {uncorrected:.2e}");
        assert!(uncorrected > 0.1 * delta, "the state moves the command: {uncorrected:e}");
        assert!(corrected < 0.05 * uncorrected, "the feedback removes the first-order error");
        errors.push(corrected);
    }
    // Second order: a tenth of the offset leaves about a hundredth of the error.
    assert!(errors[2] < 0.03 * errors[0], "{errors:?}");
}

/// On a fixed problem (same parameters and state every cycle, no shift), repeated real-time
/// iterations are Newton iterations on the barrier problem at `rti_mu`: the linearization
/// point's residuals go to zero.
#[test]
fn repeated_iterations_on_a_fixed_problem_converge() {
    let inst = instance();
    let mut solver = Solver::<FetchSeed>::new(common::settings::<FetchSeed>()).unwrap();
    assert_eq!(solver.solve(&inst.params(), WarmStart::Cold).status, Status::Converged);
    let mut last = None;
    for cycle in 0..12 {
        let prep = solver.rti_prepare(&inst.params(), WarmStart::Previous);
        assert_eq!(prep.status, Status::RealTimeIteration);
        let fb = solver.rti_feedback(&inst.x0).status;
        // The first step, from mu = tol / 10 towards rti_mu, is cut (poor, measured); the
        // Newton steps after it are full.
        assert!(
            matches!(fb, Status::RealTimeIteration) || (cycle == 0 && fb == Status::RealTimeIterationPoor),
            "cycle {cycle}: {fb:?}"
        );
        eprintln!("cycle {cycle}: {fb:?} {:?}", prep.kkt);
        last = Some(prep.kkt);
    }
    let k = last.unwrap();
    assert!(k.primal < 1e-9 && k.dual < 1e-7, "{k:?}");
}

#[test]
fn misuse_and_hostile_inputs_get_statuses() {
    let inst = instance();
    let mut solver = Solver::<FetchSeed>::new(common::settings::<FetchSeed>()).unwrap();
    // Feedback without a preparation.
    assert_eq!(solver.rti_feedback(&inst.x0).status, Status::InvalidInput);
    assert_eq!(solver.solve(&inst.params(), WarmStart::Cold).status, Status::Converged);
    let u = solver.u0().to_vec();
    // A non-finite prediction or parameter.
    let mut bad = inst.clone();
    bad.x0[2] = f64::NAN;
    assert_eq!(solver.rti_prepare(&bad.params(), WarmStart::Previous).status, Status::InvalidInput);
    assert_eq!(solver.rti_feedback(&inst.x0).status, Status::InvalidInput, "no preparation left");
    let mut bad = inst.clone();
    bad.obstacles[3] = f64::INFINITY;
    assert_eq!(solver.rti_prepare(&bad.params(), WarmStart::Previous).status, Status::InvalidInput);
    assert_eq!(solver.u0(), &u[..], "invalid calls change nothing");
    // A wrongly sized or non-finite measurement: the preparation stays usable.
    assert_eq!(solver.rti_prepare(&inst.params(), WarmStart::Previous).status, Status::RealTimeIteration);
    assert_eq!(solver.rti_feedback(&inst.x0[..NX - 1]).status, Status::InvalidInput);
    let mut nan = inst.x0.clone();
    nan[0] = f64::NAN;
    assert_eq!(solver.rti_feedback(&nan).status, Status::InvalidInput);
    // (From a converged point at mu = tol / 10 the step towards rti_mu may be cut: poor.)
    let fb = solver.rti_feedback(&inst.x0).status;
    assert!(matches!(fb, Status::RealTimeIteration | Status::RealTimeIterationPoor), "{fb:?}");
    // A solve or new settings between the phases drop the preparation (it was factorized for
    // another iterate or barrier parameter).
    assert_eq!(solver.rti_prepare(&inst.params(), WarmStart::Previous).status, Status::RealTimeIteration);
    assert_eq!(solver.solve(&inst.params(), WarmStart::Previous).status, Status::Converged);
    assert_eq!(solver.rti_feedback(&inst.x0).status, Status::InvalidInput);
    assert_eq!(solver.rti_prepare(&inst.params(), WarmStart::Previous).status, Status::RealTimeIteration);
    solver.set_settings(*solver.settings()).unwrap();
    assert_eq!(solver.rti_feedback(&inst.x0).status, Status::InvalidInput);
    // A measurement far from the prediction: a status, never a panic; the solver stays usable.
    assert_eq!(solver.rti_prepare(&inst.params(), WarmStart::Previous).status, Status::RealTimeIteration);
    let far: Vec<f64> = inst.x0.iter().map(|v| v + 1e6).collect();
    let r = solver.rti_feedback(&far);
    assert!(
        matches!(
            r.status,
            Status::RealTimeIteration | Status::RealTimeIterationPoor | Status::NumericalError
        ),
        "{r:?}"
    );
    assert_eq!(solver.solve(&inst.params(), WarmStart::Cold).status, Status::Converged);
    assert!(max_diff(solver.u0(), &u) < 1e-6);
}

#[test]
fn preparation_and_feedback_do_not_allocate() {
    let n = FetchSeed::N;
    let mut inst = instance();
    let p = stage_params::<FetchSeed>(&inst, 0);
    let mut solver = Solver::<FetchSeed>::new(common::settings::<FetchSeed>()).unwrap();
    assert_eq!(solver.solve(&inst.params(), WarmStart::Cold).status, Status::Converged);
    let (mut w, mut phi, mut g) = (vec![0.0; FetchSeed::NW], vec![0.0; NX], vec![0.0; FetchSeed::NG]);
    let mut x = inst.x0.clone();
    let mut predicted = vec![0.0; NX];
    let mut u0 = vec![0.0; FetchSeed::NU];
    let (mut real_time, mut poor) = (0, 0);
    let before = allocations();
    for step in 1..=100 {
        u0.copy_from_slice(solver.u0());
        // The plant: the model with zero slack, plus a small disturbance.
        w.fill(0.0);
        w[..NX].copy_from_slice(&x);
        w[NX..NX + FetchSeed::NU].copy_from_slice(&u0);
        FetchSeed::stage_values(&w, &p, &mut phi, &mut g);
        x.copy_from_slice(&phi);
        x[1] += 1e-3 * ((step % 7) as f64 - 3.0);
        for k in 0..=n {
            inst.xref[k * NX] = 0.6 * FetchSeed::DT * (step + k) as f64;
        }
        solver.shift();
        predicted.copy_from_slice(&solver.warm_start_stage(0).unwrap()[..NX]);
        let params =
            Params { x0: &predicted, xref: &inst.xref, obstacles: &inst.obstacles, targets: &inst.targets };
        let prep = solver.rti_prepare(&params, WarmStart::Previous);
        let fb = solver.rti_feedback(&x);
        let took = matches!(fb.status, Status::RealTimeIteration | Status::RealTimeIterationPoor);
        real_time += (prep.status == Status::RealTimeIteration && took) as usize;
        poor += (fb.status == Status::RealTimeIterationPoor) as usize;
    }
    let after = allocations();
    assert_eq!(after - before, 0, "rti_prepare/rti_feedback/shift allocated {} times", after - before);
    assert_eq!(real_time, 100, "every cycle took its real-time iteration");
    // Measured: 10 of the 100 steps cut below half the Newton step (bound twice that).
    assert!(poor <= 20, "{poor} poor real-time iterations");
    assert!(x[0] > 4.0, "the robot moved past the obstacles: x = {}", x[0]);
}
