//! Closed-loop benchmark of the generated solver (a bench binary, not a timed test):
//! 150 steps past two boxes with warm starts (shift + previous solution), for N = 20, 40, 80.
//! Reports median, p90, p99 and max solve time, iterations, and time per iteration.
//!
//! `cargo bench -p mpc-tests --bench closed_loop` (release profile). The machine is shared and
//! noisy: read medians and spreads, and compare horizons as the ratios printed from the same run.

use mpc_generated::{FetchSeed, FetchSeedN40, FetchSeedN80};
use mpc_runtime::solver::{Params, Settings, Solver, Status, WarmStart};
use mpc_runtime::Ocp;
use mpc_tests::scenario::{percentile, Scenario};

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
    let scenario = Scenario::new();
    let mut solver = Solver::<P>::new(Settings::for_problem::<P>()).expect("settings");
    let mut x = vec![0.0; P::NX];
    scenario.plan(0.0, &mut x);
    let mut xref = vec![0.0; (P::N + 1) * P::NX];
    let mut obstacles = vec![0.0; P::NOBS * (P::N + 1) * 2];
    let (mut times, mut iterations, mut statuses) = (Vec::new(), Vec::new(), Vec::new());
    let mut min_clearance = f64::INFINITY;
    for k in 0..STEPS {
        let t = k as f64 * P::DT;
        scenario.reference::<P>(t, &mut xref);
        scenario.obstacles::<P>(x[0], x[1], &mut obstacles);
        let params = Params { x0: &x, xref: &xref, obstacles: &obstacles };
        let warm = if k == 0 { WarmStart::Cold } else { WarmStart::Previous };
        let report = solver.solve(&params, warm);
        times.push(report.solve_time);
        iterations.push(report.iterations as f64);
        statuses.push(report.status);
        let u0 = solver.u0().to_vec();
        Scenario::step::<P>(&mut x, &u0, P::DT, 10);
        min_clearance = min_clearance.min(scenario.clearance(x[0], x[1]));
        solver.shift();
    }
    Run { name: P::NAME, n: P::N, times, iterations, statuses, min_clearance }
}

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` passes nothing and wants a quick run.
    let quick = !std::env::args().any(|a| a == "--bench");
    let runs = if quick {
        vec![run::<FetchSeed>()]
    } else {
        vec![run::<FetchSeed>(), run::<FetchSeedN40>(), run::<FetchSeedN80>()]
    };
    println!("closed loop: {STEPS} steps, warm-started, 2 boxes closer than d_safe to the plan (2-core machine, noisy)");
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
}
