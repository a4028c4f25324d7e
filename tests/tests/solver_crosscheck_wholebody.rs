//! The generated solver against IPOPT on the whole-body TIAGo problem (`tiago_wb`: forward
//! kinematics, end-effector target, arm spheres and the base against 3-D obstacle points), from
//! each fixture's own start (`tests/fixtures/wholebody/`, made by `tests/ipopt/reference.py
//! make-fixtures --spec generated/specs/tiago_wb.yaml`). Whole-body problems have several local
//! optima, so both solvers start from the same point and the comparison is with the optimum
//! IPOPT reaches from there.

#[path = "solver_common.rs"]
mod common;

use common::{cbf_to_stage_major, fixture_paths_in, flatten, Fixture};
use mpc_generated::TiagoWb;
use mpc_runtime::solver::{Guess, Solver, Status, WarmStart};

#[test]
fn tiago_wb_matches_ipopt_on_every_fixture() {
    let list = fixture_paths_in("wholebody");
    assert!(list.len() >= 10, "expected at least 10 fixtures, found {}", list.len());
    let mut settings = common::settings::<TiagoWb>();
    settings.tolerance = 1e-10;
    settings.acceptable_tolerance = 1e-8;
    settings.max_iterations = 300;
    let mut solver = Solver::<TiagoWb>::new(settings).unwrap();
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    let mut other_local: Vec<String> = Vec::new();
    for (name, path) in &list {
        let fixture = Fixture::load::<TiagoWb>(name, path);
        let reference = fixture.reference();
        let instance = &fixture.instance;
        let r = solver.solve(&instance.params(), fixture.generated_start());
        let sol = solver.solution();
        let (xr, ur) = (flatten(&reference["X"]), flatten(&reference["U"]));
        let jr = reference["objective"].as_f64().unwrap();
        let dx = sol.x.iter().zip(&xr).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let du = sol.u.iter().zip(&ur).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let dj = (r.objective - jr).abs() / jr.abs().max(1e-12);
        eprintln!(
            "{name}: {:?} {} it, J {:.10} (ipopt {:.10}, rel {dj:.1e}), |dX| {dx:.1e}, |dU| {du:.1e}",
            r.status, r.iterations, r.objective, jr
        );
        assert_eq!(r.status, Status::Converged, "{name}");
        if dj <= 1e-6 && dx <= 1e-5 && du <= 1e-5 {
            worst = (worst.0.max(dj), worst.1.max(dx), worst.2.max(du));
            continue;
        }
        // Another local optimum: started from IPOPT's solution the solver must stay there.
        let ss = cbf_to_stage_major::<TiagoWb>(&flatten(&reference["cbf_slack"]));
        let guess = Guess { x: &xr, u: &ur, slack: &[], sigma: &ss, lam: &[] };
        let r2 = solver.solve(&instance.params(), WarmStart::Guess(guess));
        let sol = solver.solution();
        let dx = sol.x.iter().zip(&xr).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let du = sol.u.iter().zip(&ur).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let dj = (r2.objective - jr).abs() / jr.abs().max(1e-12);
        eprintln!(
            "  {name} from IPOPT's solution: {:?}, rel J {dj:.1e}, |dX| {dx:.1e}, |dU| {du:.1e}",
            r2.status
        );
        assert_eq!(r2.status, Status::Converged, "{name}");
        assert!(dj <= 1e-6 && dx <= 1e-5 && du <= 1e-5, "{name} from IPOPT's solution");
        other_local.push(format!("{name} (J {:.4} vs IPOPT {jr:.4})", r.objective));
    }
    eprintln!(
        "worst: rel J {:.1e}, X {:.1e}, U {:.1e}; other local optima: {other_local:?}",
        worst.0, worst.1, worst.2
    );
    assert!(other_local.is_empty(), "fixtures that reach another local optimum: {other_local:?}");
}
