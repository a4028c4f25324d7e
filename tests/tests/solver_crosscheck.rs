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
