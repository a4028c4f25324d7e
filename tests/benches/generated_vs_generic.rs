//! Criterion bench: the generated solver (`FetchSeed`, interior point, sizes fixed at compile
//! time) against the generic one (`mpc-generic`, SQP with Clarabel QPs, sizes known only at run
//! time) on the same cross-check instances, with the spec's own settings.
//!
//! One criterion group per instance, holding `generated solve`, `generic solve` (today's
//! configuration, `GenericConfig::Baseline`: Clarabel set up at every solve) and `generic solve
//! (tuned)` (`GenericConfig::Tuned`: one Clarabel solver kept across solves, its data updated in
//! place), so the report shows them side by side. Every iteration solves the same instance from
//! the same start: cold for the `*_cold` instances, the instance's warm start as given otherwise.
//!
//! `cargo bench -p mpc-tests --bench generated_vs_generic` (about 45 s on 2 cores: 10 samples,
//! 0.5 s warm-up and 3 s measurement per benchmark; criterion's command line overrides them).
//! Under `cargo test --benches` criterion runs each benchmark once, as a test.

use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

#[path = "../tests/solver_common.rs"]
mod common;

use common::Fixture;
use criterion::Criterion;
use mpc_generated::FetchSeed;
use mpc_generic::{GenericConfig, GenericSolver, GenericStatus};
use mpc_runtime::solver::{Settings, Solver, Status};

/// Representative instances: no obstacle, one CBF obstacle ahead, a warm-started closed-loop step.
const FIXTURES: &[&str] = &["00_free_straight_cold", "07_box_ahead_cbf_cold", "22_loop_c5"];

/// The fixture's start for the generic solver (the generated one's is `Fixture::generated_start`).
fn generic_start(f: &Fixture) -> Option<mpc_generic::WarmStart<'_>> {
    (!f.x.is_empty()).then_some(mpc_generic::WarmStart::Guess(mpc_generic::Guess {
        x: &f.x,
        u: &f.u,
        slacks: &f.slack,
        sigma: &f.sigma,
        duals: &[],
    }))
}

fn benches(c: &mut Criterion) {
    let spec = Path::new(env!("CARGO_MANIFEST_DIR")).join("../generated/specs/fetch_seed.yaml");
    let mut generated = Solver::<FetchSeed>::new(Settings::for_problem::<FetchSeed>()).expect("settings");
    let mut generic = GenericSolver::from_spec(&spec).expect("the reference spec loads");
    let mut tuned = GenericSolver::from_spec(&spec).expect("the reference spec loads");
    tuned.settings.config = GenericConfig::Tuned;
    for name in FIXTURES {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("fixtures/crosscheck/{name}.instance.json"));
        let fixture = Fixture::load::<FetchSeed>(name, &path);
        let inst = &fixture.instance;
        // Both must converge on the benched instance (a status check, not a timing one), and
        // they must agree, so the two timings are of the same solution.
        let rg = generated.solve(&inst.params(), fixture.generated_start());
        let rc = generic.solve(&inst.x0, &inst.xref, &inst.obstacles, generic_start(&fixture));
        let rt = tuned.solve(&inst.x0, &inst.xref, &inst.obstacles, generic_start(&fixture));
        assert_eq!(rg.status, Status::Converged, "{name}: generated {rg:?}");
        assert_eq!(rc.status, GenericStatus::Converged, "{name}: generic {rc:?}");
        assert_eq!(rt.status, GenericStatus::Converged, "{name}: generic tuned {rt:?}");
        let rel = |j: f64| (rg.objective - j).abs() / j.abs().max(1e-12);
        let (rel_c, rel_t) = (rel(rc.objective), rel(rt.objective));
        assert!(rel_c <= 1e-4, "{name}: objectives {} vs {}", rg.objective, rc.objective);
        assert!(rel_t <= 1e-4, "{name}: objectives {} vs {} (tuned)", rg.objective, rt.objective);
        println!(
            "{name}: generated {} it; generic {} SQP it ({} QP it), objective rel diff {rel_c:.1e}; \
             tuned {} SQP it ({} QP it), {rel_t:.1e}",
            rg.iterations, rc.iterations, rc.qp_iterations, rt.iterations, rt.qp_iterations
        );

        let mut group = c.benchmark_group(*name);
        group.bench_function("generated solve", |b| {
            b.iter(|| black_box(generated.solve(black_box(&inst.params()), fixture.generated_start())))
        });
        for (label, solver) in [("generic solve", &mut generic), ("generic solve (tuned)", &mut tuned)] {
            group.bench_function(label, |b| {
                b.iter(|| {
                    black_box(solver.solve(
                        black_box(&inst.x0),
                        black_box(&inst.xref),
                        black_box(&inst.obstacles),
                        generic_start(&fixture),
                    ))
                })
            });
        }
        group.finish();
    }
}

fn main() {
    let mut c = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3))
        .configure_from_args();
    benches(&mut c);
    c.final_summary();
}
