//! Run-time problem data (issue 12, item 3): the weights, d_safe, gamma and margins are data of
//! the solver, set between solves without a rebuild (`Solver::set_tuning`).
//!
//! - With the spec's values, the run-time module solves exactly as a module with the values
//!   baked in as constants (`Builder::runtime_tuning(false)`): fetch_seed and TIAGo's whole-body
//!   spec, objective, X and U within 1e-12.
//! - Changing Q.x, R.omega and d_safe between two solves changes the solution, and the result
//!   equals that of a module generated with those values baked in
//!   (`tests/specs/fetch_seed_retuned.yaml`), within 1e-12.
//! - Invalid names and values are refused, nothing changed; `reset_tuning` restores the spec.

#[path = "solver_common.rs"]
mod common;

use common::{max_abs_diff, rel_diff, Fixture};
use mpc_generated::{FetchSeed, TiagoWb};
use mpc_runtime::solver::{Solver, Status, TuningError};
use mpc_runtime::Ocp;
use mpc_tests::baked::{FetchSeedBaked, FetchSeedRetuned, TiagoWbBaked};

fn fixture<P: Ocp>(folder: &str, name: &str) -> Fixture {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(folder)
        .join(format!("{name}.instance.json"));
    Fixture::load::<P>(name, &path)
}

/// Solves `f` from its own start at tol 1e-10; returns (objective, X, U).
fn solve<P: Ocp>(solver: &mut Solver<P>, f: &Fixture) -> (f64, Vec<f64>, Vec<f64>) {
    let r = solver.solve(&f.instance.params(), f.generated_start());
    assert_eq!(r.status, Status::Converged, "{} on {}: {r:?}", P::NAME, f.name);
    let s = solver.solution();
    (r.objective, s.x.clone(), s.u.clone())
}

fn tight<P: Ocp>() -> Solver<P> {
    Solver::<P>::new(common::settings::<P>().with_tolerance(1e-10)).unwrap()
}

fn assert_same(a: &(f64, Vec<f64>, Vec<f64>), b: &(f64, Vec<f64>, Vec<f64>), what: &str) -> f64 {
    let d = rel_diff(a.0, b.0).max(max_abs_diff(&a.1, &b.1)).max(max_abs_diff(&a.2, &b.2));
    assert!(d <= 1e-12, "{what}: differ by {d:.2e}");
    d
}

#[test]
fn the_spec_values_at_run_time_solve_as_baked_constants() {
    assert_eq!(FetchSeedBaked::NTUNE, 0);
    assert_eq!(TiagoWbBaked::NTUNE, 0);
    assert!(
        FetchSeed::TUNING_NAMES.contains(&"Q.x") && FetchSeed::TUNING_NAMES.contains(&"obstacles.d_safe")
    );
    assert!(TiagoWb::TUNING_NAMES.contains(&"end_effector.position_weight"));
    let mut worst = 0.0f64;
    for name in ["07_box_ahead_cbf_cold", "09_narrow_passage_cbf_cold", "22_loop_c5"] {
        let f = fixture::<FetchSeed>("crosscheck", name);
        let a = solve(&mut tight::<FetchSeed>(), &f);
        let b = solve(&mut tight::<FetchSeedBaked>(), &f);
        worst = worst.max(assert_same(&a, &b, name));
    }
    for name in ["00_free_reach_cold", "01_table_side_reach_cold"] {
        let f = fixture::<TiagoWb>("wholebody", name);
        let a = solve(&mut tight::<TiagoWb>(), &f);
        let b = solve(&mut tight::<TiagoWbBaked>(), &f);
        worst = worst.max(assert_same(&a, &b, name));
    }
    println!("run-time against baked values, the spec's: largest difference {worst:.2e}");
}

#[test]
fn a_weight_and_d_safe_changed_between_solves_match_a_module_that_bakes_them_in() {
    let mut worst = 0.0f64;
    for name in ["07_box_ahead_cbf_cold", "09_narrow_passage_cbf_cold", "17_loop_c0"] {
        let f = fixture::<FetchSeed>("crosscheck", name);
        let mut solver = tight::<FetchSeed>();
        let before = solve(&mut solver, &f);
        solver.set_tuning("Q.x", 40.0).unwrap();
        solver.set_tuning("R.omega", 0.5).unwrap();
        solver.set_tuning("obstacles.d_safe", 0.6).unwrap();
        assert_eq!(solver.tuning_value("obstacles.d_safe"), Some(0.6));
        let after = solve(&mut solver, &f);
        let baked = solve(&mut tight::<FetchSeedRetuned>(), &f);
        worst = worst.max(assert_same(&after, &baked, name));
        // The change is real: the objective and the plan move.
        let moved = max_abs_diff(&before.1, &after.1);
        assert!(moved > 1e-3 && rel_diff(before.0, after.0) > 1e-3, "{name}: X moved {moved:.2e}");
        // And back.
        solver.reset_tuning();
        assert_same(&solve(&mut solver, &f), &before, "reset");
    }
    println!("run-time against baked values, retuned: largest difference {worst:.2e}");
}

#[test]
fn invalid_tuning_is_refused_and_changes_nothing() {
    let mut solver = tight::<FetchSeed>();
    let defaults = solver.tuning().to_vec();
    assert_eq!(defaults, FetchSeed::TUNING_DEFAULTS);
    assert_eq!(solver.set_tuning("Q.nope", 1.0), Err(TuningError::UnknownName));
    for (name, bad) in [
        ("Q.x", -1.0),
        ("Q.x", f64::NAN),
        ("obstacles.d_safe", 0.0),
        ("obstacles.d_safe", f64::INFINITY),
        ("obstacles.gamma", 0.0),
        ("obstacles.gamma", 1.5),
        ("obstacles.slack_weight", 0.0),
    ] {
        assert!(matches!(solver.set_tuning(name, bad), Err(TuningError::OutOfRange { .. })), "{name} {bad}");
    }
    assert_eq!(solver.set_tuning_values(&defaults[1..]), Err(TuningError::WrongLength));
    let mut bad = defaults.clone();
    bad[3] = -2.0;
    let err = solver.set_tuning_values(&bad).unwrap_err();
    let name = FetchSeed::TUNING_NAMES[3];
    let range = FetchSeed::TUNING_KINDS[3].range();
    assert_eq!(err, TuningError::OutOfRange { index: 3, name, range, value: -2.0 });
    // The message names the value and its range.
    assert_eq!(err.to_string(), format!("run-time value `{name}` must be {range}, not -2"));
    let err = solver.set_tuning("obstacles.gamma", 1.5).unwrap_err();
    assert_eq!(err.to_string(), "run-time value `obstacles.gamma` must be in (0, 1], not 1.5");
    assert_eq!(solver.tuning(), &defaults[..]);
    // A valid full set is taken.
    let mut twice = defaults.clone();
    twice[0] *= 2.0;
    solver.set_tuning_values(&twice).unwrap();
    assert_eq!(solver.tuning_value(FetchSeed::TUNING_NAMES[0]), Some(twice[0]));
}
