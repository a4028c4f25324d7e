//! Criterion bench: the generated solver (`FetchSeed`, interior point, sizes fixed at compile
//! time) against the generic one (`mpc-generic`, SQP with Clarabel QPs, sizes known only at run
//! time) on the same cross-check instances, with the spec's own settings.
//!
//! One criterion group per instance, holding `generated solve` and `generic solve`, so the report
//! shows them side by side. Every iteration solves the same instance from the same start: cold for
//! the `*_cold` instances, the instance's warm start as given otherwise.
//!
//! `cargo bench -p mpc-tests --bench generated_vs_generic` (about 30 s on 2 cores: 10 samples,
//! 0.5 s warm-up and 3 s measurement per benchmark; criterion's command line overrides them).
//! Under `cargo test --benches` criterion runs each benchmark once, as a test.

use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use criterion::Criterion;
use mpc_generated::FetchSeed;
use mpc_generic::{GenericSolver, GenericStatus};
use mpc_runtime::solver::{Guess, Params, Settings, Solver, Status, WarmStart};
use mpc_runtime::Ocp;
use serde_json::Value;

/// Representative instances: no obstacle, one CBF obstacle ahead, a warm-started closed-loop step.
const FIXTURES: &[&str] = &["00_free_straight_cold", "07_box_ahead_cbf_cold", "22_loop_c5"];

/// Nested arrays of numbers, flattened row-major.
fn flatten(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(flatten).collect(),
        Value::Number(n) => vec![n.as_f64().unwrap()],
        other => panic!("not a number: {other}"),
    }
}

/// One instance with its start: `X`, `U`, dynamics slacks and sigma (`[M][NG]` stage-major), all
/// empty for a cold start.
struct Instance {
    x0: Vec<f64>,
    xref: Vec<f64>,
    obstacles: Vec<f64>,
    x: Vec<f64>,
    u: Vec<f64>,
    slack: Vec<f64>,
    sigma: Vec<f64>,
}

impl Instance {
    fn load(name: &str) -> Instance {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("fixtures/crosscheck/{name}.instance.json"));
        let inst: Value =
            serde_json::from_str(&std::fs::read_to_string(&path).expect("fixture")).expect("JSON");
        assert_eq!(inst["N"].as_u64(), Some(FetchSeed::N as u64), "{name}: horizon");
        let ws = &inst["warm_start"];
        let get =
            |k: &str| if ws.is_object() { ws.get(k).map(flatten).unwrap_or_default() } else { Vec::new() };
        // Files hold the CBF slacks obstacle-major `[n_obs][M]`; the solvers take `[M][NG]`.
        let file_sigma = get("cbf_slack");
        let (m, ng) = (FetchSeed::M, FetchSeed::NG);
        let mut sigma = Vec::new();
        if !file_sigma.is_empty() {
            sigma = vec![0.0; m * ng];
            for j in 0..ng {
                for k in 0..m {
                    sigma[k * ng + j] = file_sigma[j * m + k];
                }
            }
        }
        Instance {
            x0: flatten(&inst["x0"]),
            xref: flatten(&inst["xref"]),
            obstacles: flatten(&inst["obstacles"]),
            x: get("X"),
            u: get("U"),
            slack: get("slack_dyn"),
            sigma,
        }
    }

    fn params(&self) -> Params<'_> {
        Params { x0: &self.x0, xref: &self.xref, obstacles: &self.obstacles }
    }

    fn generated_start(&self) -> WarmStart<'_> {
        if self.x.is_empty() {
            WarmStart::Cold
        } else {
            WarmStart::Guess(Guess {
                x: &self.x,
                u: &self.u,
                slack: &self.slack,
                sigma: &self.sigma,
                lam: &[],
            })
        }
    }

    fn generic_start(&self) -> Option<mpc_generic::WarmStart<'_>> {
        (!self.x.is_empty()).then_some(mpc_generic::WarmStart::Guess(mpc_generic::Guess {
            x: &self.x,
            u: &self.u,
            slacks: &self.slack,
            sigma: &self.sigma,
            duals: &[],
        }))
    }
}

fn benches(c: &mut Criterion) {
    let spec = Path::new(env!("CARGO_MANIFEST_DIR")).join("../generated/specs/fetch_seed.yaml");
    let mut generated = Solver::<FetchSeed>::new(Settings::for_problem::<FetchSeed>()).expect("settings");
    let mut generic = GenericSolver::from_spec(&spec).expect("the reference spec loads");
    for name in FIXTURES {
        let inst = Instance::load(name);
        // Both must converge on the benched instance (a status check, not a timing one), and
        // they must agree, so the two timings are of the same solution.
        let rg = generated.solve(&inst.params(), inst.generated_start());
        let rc = generic.solve(&inst.x0, &inst.xref, &inst.obstacles, inst.generic_start());
        assert_eq!(rg.status, Status::Converged, "{name}: generated {rg:?}");
        assert_eq!(rc.status, GenericStatus::Converged, "{name}: generic {rc:?}");
        let rel = (rg.objective - rc.objective).abs() / rc.objective.abs().max(1e-12);
        assert!(rel <= 1e-4, "{name}: objectives {} vs {}", rg.objective, rc.objective);
        println!(
            "{name}: generated {} it, generic {} SQP it ({} QP it), objective rel diff {rel:.1e}",
            rg.iterations, rc.iterations, rc.qp_iterations
        );

        let mut group = c.benchmark_group(*name);
        group.bench_function("generated solve", |b| {
            b.iter(|| black_box(generated.solve(black_box(&inst.params()), inst.generated_start())))
        });
        group.bench_function("generic solve", |b| {
            b.iter(|| {
                black_box(generic.solve(
                    black_box(&inst.x0),
                    black_box(&inst.xref),
                    black_box(&inst.obstacles),
                    inst.generic_start(),
                ))
            })
        });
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
