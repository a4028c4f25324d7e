//! Tiago (state bounds active), invalid inputs, warm starts.

mod common;

use mpc_generic::{GenericSolver, GenericStatus, Guess, WarmStart};

/// A simple tiago instance: drive 1 m forward while the reference pushes the torso past its
/// upper limit (so state bounds are active), one obstacle beside the path, the rest far away.
fn tiago_instance(
    solver: &GenericSolver,
    problem: &mpc_spec::Problem,
) -> (Vec<f64>, Vec<f64>, Vec<f64>, usize) {
    let sz = solver.sizes();
    let mut x0 = vec![0.0; sz.nx];
    let torso = problem.states.iter().position(|s| s.name == "torso_lift_joint").expect("torso");
    let upper = problem.states[torso].position_upper;
    assert!(problem.states[torso].bounded && upper.is_finite());
    x0[torso] = upper - 0.01;
    for (i, s) in problem.states.iter().enumerate() {
        if s.bounded && !(s.position_lower..=s.position_upper).contains(&x0[i]) {
            x0[i] = 0.5 * (s.position_lower + s.position_upper);
        }
    }
    let mut xref = Vec::new();
    for k in 0..=sz.n {
        let mut x = x0.clone();
        x[0] = 1.0 * k as f64 / sz.n as f64;
        x[torso] = upper + 0.2;
        xref.extend(x);
    }
    let mut obs = Vec::new();
    for j in 0..sz.nobs {
        for _ in 0..=sz.n {
            if j == 0 {
                obs.extend([0.6, 0.5]);
            } else {
                obs.extend([100.0 + j as f64, 100.0]);
            }
        }
    }
    (x0, xref, obs, torso)
}

#[test]
fn tiago_with_active_state_bounds_converges() {
    let problem = common::load("tiago.yaml");
    let mut solver = GenericSolver::new(&problem);
    let (x0, xref, obs, torso) = tiago_instance(&solver, &problem);
    let r = solver.solve(&x0, &xref, &obs, None);
    println!("tiago: {r:?}");
    assert_eq!(r.status, GenericStatus::Converged, "{r:?}");
    let sz = solver.sizes();
    let upper = problem.states[torso].position_upper;
    let xs = solver.x();
    let top = (0..=sz.n).map(|k| xs[k * sz.nx + torso]).fold(f64::MIN, f64::max);
    assert!(top <= upper + 1e-6, "torso {top} above {upper}");
    assert!(top >= upper - 1e-4, "the bound should be active: torso peaks at {top}, limit {upper}");
    // A warm start from the shifted solution converges too, in no more iterations than cold.
    let r2 = solver.solve(&x0, &xref, &obs, Some(WarmStart::Previous));
    assert_eq!(r2.status, GenericStatus::Converged, "{r2:?}");
    assert!(r2.iterations <= 1, "{r2:?}");
    let r3 = solver.solve(&x0, &xref, &obs, Some(WarmStart::Shifted));
    assert_eq!(r3.status, GenericStatus::Converged, "{r3:?}");
}

#[test]
fn invalid_input_is_rejected_and_the_next_solve_works() {
    let problem = common::load("fetch_seed.yaml");
    let mut solver = GenericSolver::new(&problem);
    let sz = solver.sizes();
    let fx = common::fixtures();
    let f = &fx[7];
    let x0 = common::flat(&f.instance["x0"]);
    let xref = common::flat(&f.instance["xref"]);
    let obs = common::flat(&f.instance["obstacles"]);
    let good = solver.solve(&x0, &xref, &obs, None);
    assert_eq!(good.status, GenericStatus::Converged);
    let u_good = solver.u().to_vec();

    let mut bad_inputs: Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> = Vec::new();
    for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut a = x0.clone();
        a[2] = v;
        bad_inputs.push((a, xref.clone(), obs.clone()));
        let mut b = xref.clone();
        b[sz.nx * 3 + 1] = v;
        bad_inputs.push((x0.clone(), b, obs.clone()));
        let mut c = obs.clone();
        c[5] = v;
        bad_inputs.push((x0.clone(), xref.clone(), c));
    }
    bad_inputs.push((x0[..sz.nx - 1].to_vec(), xref.clone(), obs.clone()));
    bad_inputs.push((x0.clone(), xref[..xref.len() - 1].to_vec(), obs.clone()));
    bad_inputs.push((x0.clone(), xref.clone(), [obs.clone(), vec![0.0]].concat()));
    bad_inputs.push((Vec::new(), Vec::new(), Vec::new()));
    for (a, b, c) in &bad_inputs {
        let r = solver.solve(a, b, c, Some(WarmStart::Shifted));
        assert_eq!(r.status, GenericStatus::InvalidInput);
        assert_eq!(solver.u(), &u_good[..], "an invalid call keeps the previous solution");
    }
    // Bad warm starts.
    let short = vec![0.0; 3];
    let nan_u = vec![f64::NAN; sz.n * sz.nu];
    for g in [
        Guess { x: &short, ..Default::default() },
        Guess { u: &nan_u, ..Default::default() },
        Guess { duals: &short, ..Default::default() },
    ] {
        let r = solver.solve(&x0, &xref, &obs, Some(WarmStart::Guess(g)));
        assert_eq!(r.status, GenericStatus::InvalidInput);
    }
    let again = solver.solve(&x0, &xref, &obs, None);
    assert_eq!(again.status, GenericStatus::Converged);
    assert!((again.objective - good.objective).abs() <= 1e-12 * good.objective.abs().max(1.0));
}

/// The solver keeps a Clarabel solver across solves (`GenericConfig::Tuned`) and stays `Send`,
/// so it can still be moved to a control thread.
#[test]
fn the_solver_is_send() {
    fn send<T: Send>() {}
    send::<mpc_generic::GenericSolver>();
}
