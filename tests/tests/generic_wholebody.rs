//! Issue 10, item 5 (in part): the generic backend (`mpc-generic`: SQP with Clarabel QPs over the
//! interpreted graphs, sizes known only at run time) on the 18 whole-body IPOPT fixtures
//! (`tests/fixtures/wholebody/`, the TIAGo whole-body spec), from each fixture's own start, as
//! the generated solver is checked in `solver_crosscheck_wholebody.rs`. Every solve converges;
//! the objective matches IPOPT's within 1e-6 relative, or the solve ends at another KKT point of
//! this nonconvex problem, which is reported with both objectives (whole-body problems have
//! several local optima). The test fails only on a solve that does not converge, or when fewer
//! than two thirds of the fixtures match IPOPT.

#[path = "solver_common.rs"]
mod common;

use std::path::Path;

use common::{fixture_paths_in, rel_diff, Fixture};
use mpc_generated::TiagoWb;
use mpc_generic::{GenericSolver, GenericStatus, Guess, WarmStart};

#[test]
fn generic_converges_on_every_whole_body_fixture() {
    let list = fixture_paths_in("wholebody");
    assert!(list.len() >= 10, "expected at least 10 fixtures, found {}", list.len());
    let spec = Path::new(env!("CARGO_MANIFEST_DIR")).join("../generated/specs/tiago_wb.yaml");
    let mut generic = GenericSolver::from_spec(&spec).expect("the reference spec loads");
    generic.settings.tolerance = 1e-8;
    generic.settings.max_iterations = 500;
    let (mut matched, mut other) = (0usize, Vec::new());
    for (name, path) in &list {
        let f = Fixture::load::<TiagoWb>(name, path);
        let inst = &f.instance;
        assert!(generic.set_targets(&inst.targets), "{name}: targets");
        let warm = (!f.x.is_empty()).then(|| {
            WarmStart::Guess(Guess { x: &f.x, u: &f.u, slacks: &f.slack, sigma: &f.sigma, duals: &[] })
        });
        let r = generic.solve(&inst.x0, &inst.xref, &inst.obstacles, warm);
        let jr = f.reference()["objective"].as_f64().expect("IPOPT's objective");
        let dj = rel_diff(r.objective, jr);
        println!(
            "{name}: {:?} in {} SQP iterations, J {:.8} (IPOPT {jr:.8}, rel {dj:.1e})",
            r.status, r.iterations, r.objective
        );
        assert_eq!(r.status, GenericStatus::Converged, "{name}: {r:?}");
        if dj <= 1e-6 {
            matched += 1;
        } else {
            other.push(format!("{name}: J {:.4} against IPOPT's {jr:.4}", r.objective));
        }
    }
    println!("{matched} of {} match IPOPT; other local optima: {other:?}", list.len());
    assert!(3 * matched >= 2 * list.len(), "{matched} of {} match IPOPT: {other:?}", list.len());
}

/// One instance of each 2-D reference spec that the other tests do not cover (`tiago.yaml`
/// with position bounds and `fetch_safe.yaml`; `fetch_seed` is `generic_vs_generated.rs`,
/// `tiago_wb` and `panda` are `solver_wholebody.rs`): both backends from a cold start, at tight
/// tolerances, agree on the objective to 1e-6 relative.
#[test]
fn generic_and_generated_agree_on_the_other_reference_specs() {
    use mpc_generated::{FetchSafe, Tiago};
    use mpc_runtime::solver::{Solver, Status, WarmStart};
    use mpc_runtime::Ocp;
    fn agree<P: Ocp>(spec: &str) {
        let x0 = [0.0, 0.0, 0.0, 0.2, 0.3, 0.2, -0.5, 0.8, 0.2, 0.5, 0.3];
        let mut inst = common::straight::<P>(&x0, 0.5, 0.4);
        common::put_obstacle::<P>(&mut inst, 0, 1.0, 0.45);
        common::put_obstacle::<P>(&mut inst, 1, 1.6, -0.5);
        let mut settings = common::settings::<P>();
        settings.tolerance = 1e-9;
        settings.acceptable_tolerance = 1e-8;
        settings.max_iterations = 300;
        let mut generated = Solver::<P>::new(settings).expect("settings");
        let r = generated.solve(&inst.params(), WarmStart::Cold);
        assert_eq!(r.status, Status::Converged, "{spec}: generated {r:?}");
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../generated/specs").join(spec);
        let mut generic = GenericSolver::from_spec(&path).expect("the reference spec loads");
        generic.settings.tolerance = 1e-8;
        generic.settings.max_iterations = 300;
        let g = generic.solve(&inst.x0, &inst.xref, &inst.obstacles, None);
        assert_eq!(g.status, GenericStatus::Converged, "{spec}: generic {g:?}");
        let dj = rel_diff(r.objective, g.objective);
        let du = common::max_abs_diff(generated.u0(), &generic.u()[..P::NU]);
        println!(
            "{spec}: J {:.10} (generated, {} it) vs {:.10} (generic, {} it), rel {dj:.1e}, |du0| {du:.1e}",
            r.objective, r.iterations, g.objective, g.iterations
        );
        assert!(dj <= 1e-6, "{spec}: objectives differ by {dj:e}");
    }
    agree::<Tiago>("tiago.yaml");
    agree::<FetchSafe>("fetch_safe.yaml");
}
