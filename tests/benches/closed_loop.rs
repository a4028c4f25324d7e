//! Closed-loop benchmark of the generated solver (a bench binary, not a timed test): the demo's
//! closed loop (`mpc_sim`: LIDAR, voxel pipeline, RK4 plant) for 150 steps past two boxes with
//! warm starts (shift + previous solution), for N = 20, 40, 80.
//! Reports median, p90, p99 and max solve time, iterations, and time per iteration.
//!
//! `cargo bench -p mpc-tests --bench closed_loop` (release profile). The machine is shared and
//! noisy: read medians and spreads, and compare horizons as the ratios printed from the same run.

use mpc_generated::{FetchSeed, FetchSeedN40, FetchSeedN80};
use mpc_runtime::solver::Status;
use mpc_runtime::Ocp;
use mpc_sim::metrics::percentile;
use mpc_sim::{simulate, SimConfig, World};

const STEPS: usize = 150;

struct Run {
    name: &'static str,
    n: usize,
    times: Vec<f64>,
    iterations: Vec<f64>,
    statuses: Vec<Status>,
    min_clearance: f64,
}

fn run<P: Ocp>() -> Run {
    let config = SimConfig { duration: STEPS as f64 * P::DT, ..SimConfig::default() };
    run_with::<P>(&config)
}

/// The same closed loop in real-time-iteration mode (after a converged first step).
fn run_rti<P: Ocp>() -> (Run, Vec<f64>) {
    let config = SimConfig { duration: STEPS as f64 * P::DT, rti: true, ..SimConfig::default() };
    let run = simulate::<P>(&World::default_world(), &config).expect("the demo runs");
    let feedback = run.steps.iter().skip(1).map(|s| s.feedback_time).collect();
    let times = run.steps.iter().skip(1).map(|s| s.solve_time).collect();
    let statuses = run.steps.iter().skip(1).map(|s| s.status).collect();
    let r = Run {
        name: P::NAME,
        n: P::N,
        times,
        iterations: vec![1.0; STEPS - 1],
        statuses,
        min_clearance: run.steps.iter().map(|s| s.clearance).fold(f64::INFINITY, f64::min),
    };
    (r, feedback)
}

fn run_with<P: Ocp>(config: &SimConfig) -> Run {
    let run = simulate::<P>(&World::default_world(), config).expect("the demo runs");
    Run {
        name: P::NAME,
        n: P::N,
        times: run.steps.iter().map(|s| s.solve_time).collect(),
        iterations: run.steps.iter().map(|s| s.iterations as f64).collect(),
        statuses: run.steps.iter().map(|s| s.status).collect(),
        min_clearance: run.steps.iter().map(|s| s.clearance).fold(f64::INFINITY, f64::min),
    }
}

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` passes nothing and wants a quick run.
    let quick = !std::env::args().any(|a| a == "--bench");
    let runs = if quick {
        vec![run::<FetchSeed>()]
    } else {
        vec![run::<FetchSeed>(), run::<FetchSeedN40>(), run::<FetchSeedN80>()]
    };
    println!("closed loop (the demo's, with the seed's spec): {STEPS} steps, warm-started, 2 boxes closer than d_safe to the plan (2-core machine, noisy)");
    println!(
        "{:<16} {:>3} {:>10} {:>10} {:>10} {:>10} {:>9} {:>7} {:>12} {:>10}  statuses",
        "problem",
        "N",
        "median us",
        "p90 us",
        "p99 us",
        "max us",
        "iter med",
        "iter max",
        "us/iter med",
        "clear min"
    );
    let mut per_iter_20 = None;
    for r in &runs {
        let mut t = r.times.clone();
        t.sort_by(f64::total_cmp);
        let mut it = r.iterations.clone();
        it.sort_by(f64::total_cmp);
        let mut per_iter: Vec<f64> = r.times.iter().zip(&r.iterations).map(|(t, i)| t / i.max(1.0)).collect();
        per_iter.sort_by(f64::total_cmp);
        let pi = percentile(&per_iter, 50.0);
        per_iter_20.get_or_insert(pi);
        let mut counts: Vec<(String, usize)> = Vec::new();
        for s in &r.statuses {
            let name = format!("{s:?}");
            match counts.iter_mut().find(|(n, _)| *n == name) {
                Some(c) => c.1 += 1,
                None => counts.push((name, 1)),
            }
        }
        println!(
            "{:<16} {:>3} {:>10.1} {:>10.1} {:>10.1} {:>10.1} {:>9} {:>7} {:>12.2} {:>10.3}  {}",
            r.name,
            r.n,
            percentile(&t, 50.0) * 1e6,
            percentile(&t, 90.0) * 1e6,
            percentile(&t, 99.0) * 1e6,
            t.last().copied().unwrap_or(f64::NAN) * 1e6,
            percentile(&it, 50.0),
            it.last().copied().unwrap_or(f64::NAN),
            pi * 1e6,
            r.min_clearance,
            counts.iter().map(|(n, c)| format!("{n} {c}")).collect::<Vec<_>>().join(", ")
        );
    }
    if let Some(base) = per_iter_20 {
        if runs.len() > 1 {
            let mut ratios = Vec::new();
            for r in &runs {
                let mut per_iter: Vec<f64> =
                    r.times.iter().zip(&r.iterations).map(|(t, i)| t / i.max(1.0)).collect();
                per_iter.sort_by(f64::total_cmp);
                ratios.push(format!("N={}: {:.2}x", r.n, percentile(&per_iter, 50.0) / base));
            }
            println!(
                "time per iteration relative to N = 20 (linear in N would be 1, 2, 4): {}",
                ratios.join(", ")
            );
        }
    }
    // Real-time iterations: one Newton step per cycle, prepared before the state arrives.
    let rti = if quick {
        vec![run_rti::<FetchSeed>()]
    } else {
        vec![run_rti::<FetchSeed>(), run_rti::<FetchSeedN40>(), run_rti::<FetchSeedN80>()]
    };
    println!(
        "real-time iterations (rti_prepare + rti_feedback per cycle, steps 1..{STEPS}; step 0 is a converged solve)"
    );
    println!(
        "{:<16} {:>3} {:>10} {:>10} {:>10} {:>10} {:>13} {:>13} {:>10}  statuses",
        "problem",
        "N",
        "median us",
        "p90 us",
        "p99 us",
        "max us",
        "feedback med",
        "feedback max",
        "clear min"
    );
    for (r, fb) in &rti {
        let mut t = r.times.clone();
        t.sort_by(f64::total_cmp);
        let mut f = fb.clone();
        f.sort_by(f64::total_cmp);
        let ok = r.statuses.iter().filter(|s| **s == Status::RealTimeIteration).count();
        println!(
            "{:<16} {:>3} {:>10.1} {:>10.1} {:>10.1} {:>10.1} {:>13.1} {:>13.1} {:>10.3}  RealTimeIteration {ok}/{}",
            r.name,
            r.n,
            percentile(&t, 50.0) * 1e6,
            percentile(&t, 90.0) * 1e6,
            percentile(&t, 99.0) * 1e6,
            t.last().copied().unwrap_or(f64::NAN) * 1e6,
            percentile(&f, 50.0) * 1e6,
            f.last().copied().unwrap_or(f64::NAN) * 1e6,
            r.min_clearance,
            r.statuses.len()
        );
    }
}
