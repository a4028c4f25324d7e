//! The interior-point solver against IPOPT's reference solutions in `tests/fixtures/crosscheck/`
//! (`tests/ipopt/README.md`): objective within 1e-6 relative, X and U within 1e-5, from the
//! fixture's own start (cold, or its warm start), on every fixture. Should the solver ever reach
//! another KKT point of the nonconvex problem, the test still reports whether that point is
//! first-order optimal and whether the solver finds IPOPT's point when started from it, and then
//! fails.

#[path = "solver_common.rs"]
mod common;

use mpc_generated::FetchSeed;

#[test]
fn matches_ipopt_on_every_fixture() {
    // The dynamics slacks sit at their bound 0 with a zero multiplier (no strict complementarity):
    // there an interior point is O(sqrt(mu)) from the solution, so matching a reference solved at
    // tol 1e-10 to 1e-6 takes a tighter tolerance than the default 1e-6.
    common::match_ipopt_fixtures::<FetchSeed>("crosscheck", 20, 200);
}

/// The same with Mehrotra's predictor-corrector (`MuStrategy::Adaptive`): the same solutions;
/// the Newton steps of both strategies are printed side by side.
#[test]
fn adaptive_barrier_matches_ipopt_on_every_fixture() {
    use mpc_runtime::solver::MuStrategy;
    let mono =
        common::match_ipopt_fixtures_with::<FetchSeed>("crosscheck", 20, 200, MuStrategy::Monotone, false);
    let adaptive =
        common::match_ipopt_fixtures_with::<FetchSeed>("crosscheck", 20, 200, MuStrategy::Adaptive, false);
    let med = |v: &[usize]| {
        let mut v = v.to_vec();
        v.sort_unstable();
        v[v.len() / 2]
    };
    println!(
        "Newton steps at tol 1e-10 from each fixture's start: monotone median {} max {}, adaptive median {} max {}",
        med(&mono),
        mono.iter().max().unwrap_or(&0),
        med(&adaptive),
        adaptive.iter().max().unwrap_or(&0)
    );
}

/// Newton steps at the spec's own tolerance (1e-6) from each fixture's own start, both barrier
/// strategies, split into cold fixtures and those with a primal warm start (cut from closed
/// loops, as the seed warm starts IPOPT). Every solve converges, and its objective is IPOPT's
/// to 1e-4 (relative, absolute below 1: an interior point at tol 1e-6 stops a duality gap of
/// about `n mu` short).
#[test]
fn newton_steps_at_the_spec_tolerance() {
    use common::{fixture_paths, Fixture};
    use mpc_runtime::solver::{MuStrategy, Solver, Status};
    let med = |v: &mut Vec<usize>| {
        v.sort_unstable();
        v[v.len() / 2]
    };
    for strategy in [MuStrategy::Monotone, MuStrategy::Adaptive] {
        let mut settings = common::settings::<FetchSeed>();
        settings.mu_strategy = strategy;
        let mut solver = Solver::<FetchSeed>::new(settings).unwrap();
        let (mut cold, mut warm) = (Vec::new(), Vec::new());
        for (name, path) in fixture_paths() {
            let f = Fixture::load::<FetchSeed>(&name, &path);
            let r = solver.solve(&f.instance.params(), f.generated_start());
            assert_eq!(r.status, Status::Converged, "{name} ({strategy:?}): {r:?}");
            let jr = f.reference()["objective"].as_f64().unwrap();
            let dj = (r.objective - jr).abs() / jr.abs().max(1.0);
            assert!(dj <= 1e-4, "{name} ({strategy:?}): J {} vs {jr}", r.objective);
            if f.x.is_empty() {
                cold.push(r.iterations)
            } else {
                warm.push(r.iterations)
            }
        }
        let (nc, nw) = (cold.len(), warm.len());
        let (mc, mw) = (med(&mut cold), med(&mut warm));
        if strategy == MuStrategy::Adaptive {
            // docs/benchmarks.md's figures (measured 8 and 9) against issue 10's target of 10.
            assert!(mc <= 10 && mw <= 10, "adaptive medians: cold {mc}, primal warm {mw}");
        }
        println!(
            "{strategy:?} at tol 1e-6: cold fixtures ({nc}) median {} max {}, primal warm starts ({nw}) median {} max {}",
            mc,
            cold[nc - 1],
            mw,
            warm[nw - 1]
        );
    }
}
