//! The interior-point solver against IPOPT's reference solutions in `tests/fixtures/crosscheck/`
//! (`tests/ipopt/README.md`): objective within 1e-6 relative, X and U within 1e-5, from the
//! fixture's own start (cold, or its warm start), on every fixture. Should the solver ever reach
//! another KKT point of the nonconvex problem, the test still reports whether that point is
//! first-order optimal and whether the solver finds IPOPT's point when started from it, and then
//! fails.

#[path = "solver_common.rs"]
mod common;

use common::{cbf_to_stage_major, check_first_order, fixture_paths, flatten, Fixture};
use mpc_generated::FetchSeed;
use mpc_runtime::solver::{Guess, Solver, Status, WarmStart};

#[test]
fn matches_ipopt_on_every_fixture() {
    let list = fixture_paths();
    assert!(list.len() >= 20, "expected at least 20 fixtures, found {}", list.len());
    // The dynamics slacks sit at their bound 0 with a zero multiplier (no strict complementarity):
    // there an interior point is O(sqrt(mu)) from the solution, so matching a reference solved at
    // tol 1e-10 to 1e-6 takes a tighter tolerance than the default 1e-6.
    let mut settings = common::settings::<FetchSeed>();
    settings.tolerance = 1e-10;
    settings.acceptable_tolerance = 1e-8;
    settings.max_iterations = 200;
    let mut solver = Solver::<FetchSeed>::new(settings).unwrap();
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    let mut matched = 0usize;
    let mut other_local: Vec<String> = Vec::new();
    for (name, path) in &list {
        let fixture = Fixture::load::<FetchSeed>(name, path);
        let reference = fixture.reference();
        let instance = &fixture.instance;
        let warm = fixture.generated_start();
        let r = solver.solve(&instance.params(), warm);
        let sol = solver.solution();
        let xr = flatten(&reference["X"]);
        let ur = flatten(&reference["U"]);
        let jr = reference["objective"].as_f64().unwrap();
        let dx = sol.x.iter().zip(&xr).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let du = sol.u.iter().zip(&ur).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let dj = (r.objective - jr).abs() / jr.abs().max(1e-12);
        eprintln!(
            "{name}: {:?} {} it, {:.2} ms, J {:.10} (ipopt {:.10}, rel {dj:.1e}), |dX| {dx:.1e}, |dU| {du:.1e}",
            r.status,
            r.iterations,
            r.solve_time * 1e3,
            r.objective,
            jr
        );
        assert_eq!(r.status, Status::Converged, "{name}");
        assert!(check_first_order::<FetchSeed>(instance, sol) <= 1e-5, "{name}");
        if dj <= 1e-6 && dx <= 1e-5 && du <= 1e-5 {
            worst = (worst.0.max(dj), worst.1.max(dx), worst.2.max(du));
            matched += 1;
            continue;
        }
        // A different KKT point of this nonconvex problem (obstacle at the robot): it must not be
        // better than IPOPT's, and started from IPOPT's primal solution the solver must find it.
        assert!(r.objective >= jr * (1.0 - 1e-6), "{name}: lower objective than IPOPT");
        let su = flatten(&reference["slack_dyn"]);
        let ss = cbf_to_stage_major::<FetchSeed>(&flatten(&reference["cbf_slack"]));
        let guess = Guess { x: &xr, u: &ur, slack: &su, sigma: &ss, lam: &[] };
        let r2 = solver.solve(&instance.params(), WarmStart::Guess(guess));
        let sol = solver.solution();
        let dx = sol.x.iter().zip(&xr).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let du = sol.u.iter().zip(&ur).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let dj = (r2.objective - jr).abs() / jr.abs().max(1e-12);
        eprintln!(
            "  {name} from IPOPT's solution: {:?} {} it, rel J {dj:.1e}, |dX| {dx:.1e}, |dU| {du:.1e}",
            r2.status, r2.iterations
        );
        assert_eq!(r2.status, Status::Converged, "{name}");
        assert!(dj <= 1e-6 && dx <= 1e-5 && du <= 1e-5, "{name} from IPOPT's solution");
        other_local.push(name.clone());
    }
    eprintln!("{matched} of {} fixtures match IPOPT from the fixture's start; other local solutions: {other_local:?}", list.len());
    assert!(other_local.is_empty(), "fixtures that reach another local solution: {other_local:?}");
    eprintln!("worst: rel J {:.1e}, X {:.1e}, U {:.1e}", worst.0, worst.1, worst.2);
}
