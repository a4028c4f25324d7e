//! Issue 4, acceptance 3: the generic path rejects exactly the specs the generator rejects, with
//! the same errors, because both validate through `mpc_spec::load` (the spec is validated once,
//! in `mpc-spec`).
//!
//! For every bad spec of `mpc-spec/tests/ui/*.yaml`, a spec that does not exist, and the three
//! reference specs, `mpc_codegen::Builder::generate` and `mpc_generic::GenericSolver::from_spec`
//! must both succeed or both fail, with the identical report: equal as values and rendered
//! (`Display`) to the same text. Paths are given relative to this crate (the working directory
//! of its tests), as a user would type them, so the rendered paths are compared as well.

use std::path::{Path, PathBuf};

use mpc_codegen::{Builder, Error};
use mpc_generic::GenericSolver;

/// The reference specs, which both paths must accept.
const GOOD: &[&str] = &[
    "../generated/specs/fetch_seed.yaml",
    "../generated/specs/tiago.yaml",
    "../generated/specs/fetch_safe.yaml",
];

/// The bad specs of mpc-spec's UI tests, sorted, plus one that cannot be read.
fn bad_specs() -> Vec<PathBuf> {
    let dir = Path::new("../mpc-spec/tests/ui");
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("mpc-spec/tests/ui")
        .filter_map(|e| {
            let name = e.ok()?.file_name().into_string().ok()?;
            name.ends_with(".yaml").then(|| dir.join(name))
        })
        .collect();
    out.sort();
    out.push(dir.join("does-not-exist.yaml"));
    out
}

/// Whether the spec was accepted; panics when the two paths disagree.
fn compare(spec: &Path) -> bool {
    let generated = Builder::new().spec(spec).cargo_directives(false).generate();
    let generic = GenericSolver::from_spec(spec);
    match (generated, generic) {
        (Ok(_), Ok(_)) => true,
        (Err(Error::Spec(expected)), Err(got)) => {
            assert_eq!(
                expected.to_string(),
                got.to_string(),
                "{}: the two paths render different reports",
                spec.display()
            );
            assert_eq!(expected, got, "{}: the two paths report different diagnostics", spec.display());
            assert!(!got.diagnostics.is_empty(), "{}: an empty report", spec.display());
            false
        }
        (Err(e), Ok(_)) => {
            panic!("{}: the generator rejects, the generic path accepts:\n{e}", spec.display())
        }
        (Ok(_), Err(r)) => {
            panic!("{}: the generic path rejects, the generator accepts:\n{r}", spec.display())
        }
        (Err(e), Err(r)) => {
            panic!(
                "{}: the generator fails with a non-spec error:\n{e}\nthe generic path:\n{r}",
                spec.display()
            )
        }
    }
}

#[test]
fn reference_specs_are_accepted_by_both() {
    for spec in GOOD {
        assert!(compare(Path::new(spec)), "{spec}: rejected by both paths");
    }
}

#[test]
fn bad_specs_are_rejected_by_both_with_the_same_report() {
    let bad = bad_specs();
    assert!(bad.len() >= 20, "expected the UI specs of mpc-spec, found {}", bad.len());
    for spec in &bad {
        assert!(!compare(spec), "{}: a bad spec accepted by both paths", spec.display());
        let report = GenericSolver::from_spec(spec).expect_err("rejected");
        println!("{:45} {} diagnostic(s)", spec.display(), report.diagnostics.len());
    }
}
