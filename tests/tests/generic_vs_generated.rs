//! Issue 4, acceptance 1: the generic solver (`mpc-generic`, SQP with Clarabel QPs, sizes known
//! only at run time) and the generated one (`FetchSeed`, interior point) agree on every
//! cross-check instance (`tests/fixtures/crosscheck/NN_*.instance.json`), from the instance's own
//! start (cold, or its warm start as given): objective within 1e-6 relative, U within 2e-6
//! (largest absolute difference). Measured: worst 2.17e-7 and 7.44e-7 over the 30 fixtures (the
//! figures docs/benchmarks.md quotes); the bounds leave 2.7x and more for another machine's rounding.
//!
//! Both solve at a tolerance tighter than the spec's: 1e-10 for the generated solver (its dynamics
//! slacks sit at a bound with a zero multiplier, where an interior point is `O(sqrt(mu))` from the
//! solution: at 1e-9 the worst figures were 1.09e-6 and 8.72e-6), 1e-8 for the generic one (at
//! 1e-9 its stationarity stalls near 5e-9 on `27_random_1`), with a large time limit so a loaded
//! machine cannot turn a converging solve into a time-out.
//!
//! The NLP is nonconvex (the CBF rows), so two correct solvers may stop at different KKT points.
//! Only the instances of [`OTHER_LOCAL`] may do so, and for each the test asserts why it is
//! excluded from the agreement check: see there.
//!
//! `cargo test -p mpc-tests --release --test generic_vs_generated -- --nocapture` prints the
//! per-instance table.

#[path = "solver_common.rs"]
mod common;

use std::path::Path;

use common::{check_first_order, fixture_paths, max_abs_diff, rel_diff, Fixture};
use mpc_generated::FetchSeed;
use mpc_generic::{GenericSolver, GenericStatus};
use mpc_runtime::solver::{Guess, Solver, Status, WarmStart};

/// Objective agreement, relative (measured worst 2.17e-7, on `25_near_rest_cold`, whose J is
/// 0.025; issue 10 asks for 1e-6).
const OBJECTIVE_REL: f64 = 1e-6;
/// U agreement, largest absolute difference (measured worst 7.44e-7).
const U_ABS: f64 = 2e-6;

/// Instances on which the generated solver, from the instance's own start, may converge to another
/// KKT point than the generic solver (and IPOPT), with their justification. Empty: since every
/// solve starts its inertia correction afresh, `26_random_0` (once listed here: objective 19.54
/// against 12.97) reaches IPOPT's point too. The machinery stays for the record: an entry is
/// excused only if its point is first-order optimal and worse, the generic point is IPOPT's, and
/// the generated solver started from the generic solution reaches the generic solver's point.
const OTHER_LOCAL: &[&str] = &[];

/// The two solvers of these tests, at their tight tolerances: the generated one at 1e-10
/// (acceptable 1e-8), the generic one at 1e-8 in `config`, both with 300 iterations.
fn solvers(config: mpc_generic::GenericConfig) -> (Solver<FetchSeed>, GenericSolver) {
    let mut settings = common::settings::<FetchSeed>();
    settings.tolerance = 1e-10;
    settings.acceptable_tolerance = 1e-8;
    settings.max_iterations = 300;
    settings.time_limit = 1e6;
    let generated = Solver::<FetchSeed>::new(settings).expect("settings");
    let spec = Path::new(env!("CARGO_MANIFEST_DIR")).join("../generated/specs/fetch_seed.yaml");
    let mut generic = GenericSolver::from_spec(&spec).expect("the reference spec loads");
    generic.settings.tolerance = 1e-8;
    generic.settings.max_iterations = 300;
    generic.settings.config = config;
    (generated, generic)
}

#[test]
fn generic_and_generated_agree_on_every_crosscheck_instance() {
    let list = fixture_paths();
    assert!(list.len() >= 20, "expected at least 20 fixtures, found {}", list.len());

    let (mut generated, mut generic) = solvers(mpc_generic::GenericConfig::Baseline);

    println!(
        "{:34} {:>6} {:>5} {:>5} {:>18} {:>10} {:>9}",
        "instance", "start", "it_gn", "it_gc", "J generated", "rel dJ", "max|dU|"
    );
    let (mut worst_j, mut worst_u) = ((0.0f64, String::new()), (0.0f64, String::new()));
    let mut other_local = Vec::new();
    for (name, path) in &list {
        let fixture = Fixture::load::<FetchSeed>(name, path);
        let instance = &fixture.instance;
        let (wx, wu, wslack, wsigma) = (&fixture.x, &fixture.u, &fixture.slack, &fixture.sigma);
        let cold = wx.is_empty();

        let gen_warm = fixture.generated_start();
        let rg = generated.solve(&instance.params(), gen_warm);
        assert_eq!(rg.status, Status::Converged, "{name}: generated {rg:?}");
        let gen_u = generated.solution().u.to_vec();

        let gc_warm = (!cold).then_some(mpc_generic::WarmStart::Guess(mpc_generic::Guess {
            x: wx,
            u: wu,
            slacks: wslack,
            sigma: wsigma,
            duals: &[],
        }));
        let rc = generic.solve(&instance.x0, &instance.xref, &instance.obstacles, gc_warm);
        assert_eq!(rc.status, GenericStatus::Converged, "{name}: generic {rc:?}");

        let dj = rel_diff(rg.objective, rc.objective);
        let du = max_abs_diff(&gen_u, generic.u());
        println!(
            "{name:34} {:>6} {:>5} {:>5} {:>18.12} {dj:>10.2e} {du:>9.2e}",
            if cold { "cold" } else { "warm" },
            rg.iterations,
            rc.iterations,
            rg.objective
        );

        if OTHER_LOCAL.contains(&name.as_str()) && (dj > OBJECTIVE_REL || du > U_ABS) {
            // Another KKT point (see OTHER_LOCAL): first-order optimal, worse, and the same point
            // as the generic one when the generated solver starts from the generic solution.
            assert!(
                check_first_order::<FetchSeed>(instance, generated.solution()) <= 1e-5,
                "{name}: the generated point is not first-order optimal"
            );
            assert!(
                rg.objective > rc.objective * (1.0 + OBJECTIVE_REL),
                "{name}: the generated local optimum ({}) is not worse than the generic one ({})",
                rg.objective,
                rc.objective
            );
            let ipopt = fixture.reference();
            let j_ipopt = ipopt["objective"].as_f64().expect("IPOPT objective");
            assert!(
                rel_diff(rc.objective, j_ipopt) <= OBJECTIVE_REL,
                "{name}: the generic point ({}) is not IPOPT's ({j_ipopt})",
                rc.objective
            );
            let (gx, gu, gs, gsig) = (
                generic.x().to_vec(),
                generic.u().to_vec(),
                generic.slacks().to_vec(),
                generic.sigma().to_vec(),
            );
            let guess = Guess { x: &gx, u: &gu, slack: &gs, sigma: &gsig, lam: &[] };
            let r2 = generated.solve(&instance.params(), WarmStart::Guess(guess));
            let dj2 = rel_diff(r2.objective, rc.objective);
            let du2 = max_abs_diff(&generated.solution().u, generic.u());
            println!("  {name}: generic J {:.12}, IPOPT J {j_ipopt:.12}", rc.objective);
            println!(
                "  {name} generated from the generic solution: {:?}, {} it, J {:.12}, rel dJ {dj2:.2e}, max|dU| {du2:.2e}",
                r2.status, r2.iterations, r2.objective
            );
            assert_eq!(r2.status, Status::Converged, "{name}: generated from the generic solution");
            assert!(
                dj2 <= OBJECTIVE_REL && du2 <= U_ABS,
                "{name}: from the generic solution, the generated solver does not stay at it"
            );
            other_local.push(name.clone());
            continue;
        }

        assert!(
            dj <= OBJECTIVE_REL,
            "{name}: objective generated {} vs generic {}",
            rg.objective,
            rc.objective
        );
        assert!(du <= U_ABS, "{name}: U differs by {du:.3e}");
        if dj >= worst_j.0 {
            worst_j = (dj, name.clone());
        }
        if du >= worst_u.0 {
            worst_u = (du, name.clone());
        }
    }
    println!(
        "{} of {} instances agree; worst rel dJ {:.2e} ({}), worst max|dU| {:.2e} ({}); other local optima: {other_local:?}",
        list.len() - other_local.len(),
        list.len(),
        worst_j.0,
        worst_j.1,
        worst_u.0,
        worst_u.1
    );
}

/// Issue 15, acceptance 2: the tuned generic configuration (`GenericConfig::Tuned`: one Clarabel
/// solver kept across SQP iterations and solves through its data-update API, QPs at a tenth of
/// the outer tolerance) agrees with the generated solver on every cross-check instance, at the
/// tolerances of the test above, solving the fixtures one after the other on one solver, so that
/// every solve after the first reuses the Clarabel solver of the previous ones (asserted: no
/// Clarabel setup after the first solve, unless a reused QP failed and was set up afresh, which
/// the test counts and prints).
#[test]
fn tuned_generic_and_generated_agree_on_every_crosscheck_instance() {
    use mpc_generic::GenericConfig;
    let list = fixture_paths();
    assert!(list.len() >= 20, "expected at least 20 fixtures, found {}", list.len());

    let (mut generated, mut generic) = solvers(GenericConfig::Tuned);

    let (mut worst_j, mut worst_u, mut setups_after_first) = (0.0f64, 0.0f64, 0usize);
    for (i, (name, path)) in list.iter().enumerate() {
        let fixture = Fixture::load::<FetchSeed>(name, path);
        let instance = &fixture.instance;
        let (wx, wu, wslack, wsigma) = (&fixture.x, &fixture.u, &fixture.slack, &fixture.sigma);
        let rg = generated.solve(&instance.params(), fixture.generated_start());
        assert_eq!(rg.status, Status::Converged, "{name}: generated {rg:?}");
        let warm = (!wx.is_empty()).then_some(mpc_generic::WarmStart::Guess(mpc_generic::Guess {
            x: wx,
            u: wu,
            slacks: wslack,
            sigma: wsigma,
            duals: &[],
        }));
        let rc = generic.solve(&instance.x0, &instance.xref, &instance.obstacles, warm);
        assert_eq!(rc.status, GenericStatus::Converged, "{name}: tuned generic {rc:?}");
        if i == 0 {
            assert_eq!(rc.qp_setups, 1, "{name}: the first solve sets Clarabel up once");
        } else {
            setups_after_first += rc.qp_setups;
        }
        let dj = rel_diff(rg.objective, rc.objective);
        let du = max_abs_diff(&generated.solution().u, generic.u());
        println!(
            "{name:34} it_gn {:>3} it_gc {:>3} qp it {:>4} setups {} rel dJ {dj:.2e} max|dU| {du:.2e}",
            rg.iterations, rc.iterations, rc.qp_iterations, rc.qp_setups
        );
        assert!(
            dj <= OBJECTIVE_REL,
            "{name}: objective generated {} vs tuned generic {}",
            rg.objective,
            rc.objective
        );
        assert!(du <= U_ABS, "{name}: U differs by {du:.3e}");
        worst_j = worst_j.max(dj);
        worst_u = worst_u.max(du);
    }
    println!(
        "tuned: worst rel dJ {worst_j:.2e}, worst max|dU| {worst_u:.2e}; Clarabel set up afresh {setups_after_first} times after the first solve"
    );
    // A fresh setup replaces a reused solver only when its QP failed: rare, not the rule.
    assert!(
        setups_after_first * 5 <= list.len(),
        "{setups_after_first} fresh setups in {} solves",
        list.len()
    );
}
