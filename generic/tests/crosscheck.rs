//! The generic solver against IPOPT's reference solutions (tol 1e-10) on every cross-check fixture.

mod common;

use common::*;
use mpc_generic::{GenericSolver, GenericStatus, Guess, WarmStart};

#[test]
fn matches_ipopt_on_every_fixture() {
    let problem = load("fetch_seed.yaml");
    let mut solver = GenericSolver::new(&problem);
    solver.settings.tolerance = 1e-7;
    solver.settings.max_iterations = 200;
    let fx = fixtures();
    assert!(fx.len() >= 20, "{} fixtures", fx.len());
    let (mut worst_obj, mut worst_u, mut worst_x) = (0.0f64, 0.0f64, 0.0f64);
    for f in &fx {
        let x0 = flat(&f.instance["x0"]);
        let xref = flat(&f.instance["xref"]);
        let obs = flat(&f.instance["obstacles"]);
        let ws = f.instance.get("warm_start");
        let wx = ws.and_then(|w| w.get("X")).map(flat).unwrap_or_default();
        let wu = ws.and_then(|w| w.get("U")).map(flat).unwrap_or_default();
        let wsl = ws.and_then(|w| w.get("slack_dyn")).map(flat).unwrap_or_default();
        let wsig = ws.and_then(|w| w.get("cbf_slack")).map(transpose).unwrap_or_default();
        let guess = Guess { x: &wx, u: &wu, slacks: &wsl, sigma: &wsig, duals: &[] };
        let r = solver.solve(&x0, &xref, &obs, Some(WarmStart::Guess(guess)));
        let obj_ref = f.ipopt["objective"].as_f64().unwrap();
        let u_ref = flat(&f.ipopt["U"]);
        let x_ref = flat(&f.ipopt["X"]);
        let du = solver.u().iter().zip(&u_ref).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        let dx = solver.x().iter().zip(&x_ref).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        let dobj = (r.objective - obj_ref).abs() / obj_ref.abs().max(1e-12);
        println!(
            "{:32} {:?} it {:3} qp_it {:4} soc {:2} kkt {:.1e} obj_rel {:.1e} dU {:.1e} dX {:.1e} t {:.1} ms",
            f.name,
            r.status,
            r.iterations,
            r.qp_iterations,
            r.second_order_corrections,
            r.kkt.max(),
            dobj,
            du,
            dx,
            r.solve_time * 1e3
        );
        assert_eq!(r.status, GenericStatus::Converged, "{}: {r:?}", f.name);
        assert!(dobj <= 1e-5, "{}: objective {} vs IPOPT {obj_ref}", f.name, r.objective);
        assert!(du <= 1e-4, "{}: U differs by {du}", f.name);
        worst_obj = worst_obj.max(dobj);
        worst_u = worst_u.max(du);
        worst_x = worst_x.max(dx);
    }
    println!("worst: objective rel {worst_obj:.2e}, U {worst_u:.2e}, X {worst_x:.2e}");
}
