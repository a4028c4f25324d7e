//! Issue 10, item 5 (in part): the generic backend (`mpc-generic`: SQP with Clarabel QPs over the
//! interpreted graphs, sizes known only at run time) on the 18 whole-body IPOPT fixtures
//! (`tests/fixtures/wholebody/`, the TIAGo whole-body spec), from each fixture's own start, as
//! the generated solver is checked in `solver_crosscheck_wholebody.rs`. Every solve converges;
//! the objective matches IPOPT's within 1e-6 relative, or the solve ends at another KKT point of
//! this nonconvex problem, which is reported with both objectives (whole-body problems have
//! several local optima); started from IPOPT's solution, which the generated solver reaches from
//! every fixture's start, it must stay there (the objective within 1e-6). The test fails on a
//! solve that does not converge, on a common-start disagreement, or when fewer than two thirds
//! of the fixtures match IPOPT from their own start. Both configurations (`GenericConfig::Baseline`
//! and `Tuned`) are checked; measured alike: 14 of 18 from the fixture's start, the other four
//! from IPOPT's solution.

#[path = "solver_common.rs"]
mod common;

use std::path::Path;

use common::{fixture_paths_in, rel_diff, Fixture};
use mpc_generated::TiagoWb;
use mpc_generic::{GenericSolver, GenericStatus, Guess, WarmStart};

#[test]
fn generic_converges_on_every_whole_body_fixture() {
    whole_body_fixtures(mpc_generic::GenericConfig::Baseline);
}

/// The same with the tuned configuration (issue 15): one Clarabel solver for all 18 fixtures
/// and their second solves.
#[test]
fn tuned_generic_converges_on_every_whole_body_fixture() {
    whole_body_fixtures(mpc_generic::GenericConfig::Tuned);
}

fn whole_body_fixtures(config: mpc_generic::GenericConfig) {
    let list = fixture_paths_in("wholebody");
    assert!(list.len() >= 10, "expected at least 10 fixtures, found {}", list.len());
    let spec = Path::new(env!("CARGO_MANIFEST_DIR")).join("../generated/specs/tiago_wb.yaml");
    let mut generic = GenericSolver::from_spec(&spec).expect("the reference spec loads");
    generic.settings.tolerance = 1e-8;
    generic.settings.max_iterations = 500;
    generic.settings.config = config;
    let (mut matched, mut common_start, mut other) = (0usize, 0usize, Vec::new());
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
            continue;
        }
        other.push(format!("{name}: J {:.4} against IPOPT's {jr:.4}", r.objective));
        // Another local optimum from the fixture's start. Started from IPOPT's solution (which
        // the generated solver reaches from the fixture's start, `solver_crosscheck_wholebody.rs`)
        // the generic backend must stay at it: both backends solve the same problem, and the
        // difference is which optimum the path from the start leads to.
        let reference = f.reference();
        let (xr, ur) = (common::flatten(&reference["X"]), common::flatten(&reference["U"]));
        let su = common::flatten(&reference["slack_dyn"]);
        let ss = common::cbf_to_stage_major::<TiagoWb>(&common::flatten(&reference["cbf_slack"]));
        let guess = Guess { x: &xr, u: &ur, slacks: &su, sigma: &ss, duals: &[] };
        let r2 = generic.solve(&inst.x0, &inst.xref, &inst.obstacles, Some(WarmStart::Guess(guess)));
        let dj2 = rel_diff(r2.objective, jr);
        println!(
            "  {name} from IPOPT's solution: {:?} in {} SQP iterations, J {:.8}, rel {dj2:.1e}",
            r2.status, r2.iterations, r2.objective
        );
        assert_eq!(r2.status, GenericStatus::Converged, "{name} from IPOPT's solution: {r2:?}");
        assert!(dj2 <= 1e-6, "{name}: from IPOPT's solution the generic backend ends at J {}", r2.objective);
        common_start += 1;
    }
    println!(
        "{matched} of {} match IPOPT from the fixture's start; the other {common_start} match it from IPOPT's solution: {other:?}",
        list.len()
    );
    assert_eq!(matched + common_start, list.len());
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
