//! Every run-time value `mpc check` lists (`mpc_codegen::ocp::tuning_layout` of the spec) is one
//! `Solver::set_tuning` takes, for every reference spec (issue 32): the same names in the same
//! order as the generated module's `TUNING_NAMES`, with its defaults; setting each to its
//! default changes nothing, to another valid value changes that value alone, and a value out of
//! its range is refused and changes nothing.

use mpc_runtime::solver::{Settings, Solver, TuningError};
use mpc_runtime::Ocp;

fn check<P: Ocp>(spec: &str) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../generated/specs").join(spec);
    let problem = mpc_spec::load(&path).unwrap_or_else(|r| panic!("{spec}: {r}"));
    let layout = mpc_codegen::ocp::tuning_layout(&problem);
    let names: Vec<&str> = layout.iter().map(|e| e.name.as_str()).collect();
    assert_eq!(names, P::TUNING_NAMES, "{spec}: mpc check's names are the module's");
    assert!(!names.is_empty(), "{spec} has run-time values");
    let mut solver = Solver::<P>::new(Settings::for_problem::<P>()).unwrap();
    let defaults = solver.tuning().to_vec();
    for (i, e) in layout.iter().enumerate() {
        assert_eq!(defaults[i], e.default, "{spec}: {}", e.name);
        solver.set_tuning(&e.name, e.default).unwrap_or_else(|err| panic!("{spec}: {}: {err}", e.name));
        assert_eq!(solver.tuning(), &defaults[..], "{spec}: {}", e.name);
        // Halving keeps every kind in range (a decay in (0, 1], a weight >= 0, a distance > 0).
        let other = if e.default > 0.0 { 0.5 * e.default } else { 1.0 };
        solver.set_tuning(&e.name, other).unwrap_or_else(|err| panic!("{spec}: {} = {other}: {err}", e.name));
        assert_eq!(solver.tuning_value(&e.name), Some(other), "{spec}: {}", e.name);
        let changed = solver.tuning().iter().zip(&defaults).filter(|(a, b)| a != b).count();
        assert_eq!(changed, 1, "{spec}: {} changed only itself", e.name);
        assert!(
            matches!(solver.set_tuning(&e.name, f64::NAN), Err(TuningError::OutOfRange { .. })),
            "{spec}: {} refuses NaN",
            e.name
        );
        assert_eq!(solver.tuning_value(&e.name), Some(other), "{spec}: a refused value changes nothing");
        solver.set_tuning(&e.name, e.default).unwrap();
    }
    assert!(matches!(solver.set_tuning("no.such.value", 1.0), Err(TuningError::UnknownName)));
}

#[test]
fn every_name_mpc_check_lists_is_settable_on_every_reference_spec() {
    check::<mpc_generated::FetchSeed>("fetch_seed.yaml");
    check::<mpc_generated::FetchSafe>("fetch_safe.yaml");
    check::<mpc_generated::TiagoWb>("tiago_wb.yaml");
    check::<mpc_generated::Tiago>("tiago.yaml");
    check::<mpc_generated::Hsrb>("hsrb.yaml");
    check::<mpc_generated::Stretch>("stretch.yaml");
    check::<mpc_generated::Panda>("panda.yaml");
}
