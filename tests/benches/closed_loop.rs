//! Closed-loop benchmark of the generated solver (a bench binary, not a timed test): the demo's
//! closed loop (`mpc_sim`: LIDAR, voxel pipeline, RK4 plant) for 150 steps past two boxes with
//! warm starts (shift + previous solution), for N = 20, 40, 80.
//! Reports median, p90, p99 and max solve time, iterations, and time per iteration.
//!
//! Then the whole-body loop (`mpc_tests::wholebody`: TIAGo with forward kinematics, an
//! end-effector target, five arm spheres and 3-D points, one coupled component per stage), for
//! N = 20, 40, 80, repeated so that each figure comes with its range over the runs, and its time
//! per Newton step as a ratio to fetch_seed's from the same run.
//!
//! `cargo bench -p mpc-tests --bench closed_loop` (release profile). The machine is shared and
//! noisy: read medians and spreads, and compare horizons as the ratios printed from the same run.

use mpc_generated::{FetchSafe, FetchSeed, FetchSeedN40, FetchSeedN80, TiagoWb};
use mpc_runtime::perception::SlotOrder;
use mpc_runtime::solver::Status;
use mpc_runtime::solver::{MuStrategy, Settings, ShiftPolicy, WarmStep};
use mpc_runtime::Ocp;
use mpc_sim::metrics::percentile;
use mpc_sim::{simulate, SimConfig, World};
use mpc_tests::horizons::{TiagoWbN40, TiagoWbN80};
use mpc_tests::wholebody::{reach_loop, TiagoFk, TIAGO_WB};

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
    // A section filter (`cargo bench -p mpc-tests --bench closed_loop -- strategies`): only the
    // sections whose names contain it (loops, whole_body, strategies, outside_bounds, reach,
    // tuning).
    let filter = std::env::args().skip(1).find(|a| !a.starts_with('-'));
    let want = |name: &str| filter.as_deref().is_none_or(|f| name.contains(f));
    if want("loops") || want("whole_body") {
        loops(quick, want("whole_body"));
    }
    if want("strategies") {
        strategies(quick);
    }
    if want("outside_bounds") {
        outside_bounds(quick);
    }
    if want("reach") {
        reach_scenario(quick);
    }
    if want("tuning") {
        tuning_cost(quick);
    }
}

/// The demo's loops at N = 20, 40, 80, converged and in real-time iterations, then (with
/// `whole_body`) the whole-body loop with its time per Newton step as a ratio to fetch_seed's.
fn loops(quick: bool, whole: bool) {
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
    let mut fetch_per_iter = f64::NAN;
    for r in &runs {
        let mut t = r.times.clone();
        t.sort_by(f64::total_cmp);
        let mut it = r.iterations.clone();
        it.sort_by(f64::total_cmp);
        let mut per_iter: Vec<f64> = r.times.iter().zip(&r.iterations).map(|(t, i)| t / i.max(1.0)).collect();
        per_iter.sort_by(f64::total_cmp);
        let pi = percentile(&per_iter, 50.0);
        per_iter_20.get_or_insert(pi);
        if r.n == 20 {
            fetch_per_iter = pi;
        }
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
            "{:<16} {:>3} {:>10.1} {:>10.1} {:>10.1} {:>10.1} {:>13.1} {:>13.1} {:>10.3}  RealTimeIteration {ok}/{} (the rest: converged fallbacks)",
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
    if whole {
        whole_body(quick, fetch_per_iter);
    }
}

/// What the run-time problem data cost: the same closed loops with the weights, d_safe and gamma
/// read from the parameters (the default) and baked in as constants
/// (`Builder::runtime_tuning(false)`, `mpc_tests::baked`), runs interleaved; the median solve
/// time and the median time per Newton step, each the median over the runs with its range, and
/// the ratio baked / run-time of the medians.
fn tuning_cost(quick: bool) {
    use mpc_tests::baked::{FetchSeedBaked, TiagoWbBaked};
    let runs = if quick { 1 } else { 5 };
    fn fetch(baked: bool) -> Loop {
        if baked {
            demo_loop::<FetchSeedBaked>(DEFAULTS)
        } else {
            demo_loop::<FetchSeed>(DEFAULTS)
        }
    }
    fn reach(baked: bool) -> Loop {
        let rec = if baked {
            reach_loop::<TiagoWbBaked>(&TIAGO_WB, WB_STEPS, Settings::for_problem::<TiagoWbBaked>())
        } else {
            reach_loop::<TiagoWb>(&TIAGO_WB, WB_STEPS, Settings::for_problem::<TiagoWb>())
        };
        (rec.times, rec.iterations.iter().map(|&i| i as f64).collect())
    }
    /// A loop run with the values at run time (`false`) or baked in (`true`).
    type Pair = fn(bool) -> Loop;
    let loops: [(&str, Pair); 2] = [("fetch_seed demo", fetch), ("tiago_wb reach", reach)];
    println!(
        "run-time problem data against values baked in as constants, same loops, runs interleaved; median [min, max] over {runs} run(s)"
    );
    println!("{:<18} {:<9} {:>26} {:>26}", "loop", "values", "median solve us", "median us per Newton step");
    for (name, f) in &loops {
        let (mut med, mut per) = ([Vec::new(), Vec::new()], [Vec::new(), Vec::new()]);
        for _ in 0..runs {
            for (i, baked) in [false, true].into_iter().enumerate() {
                let (t, it) = f(baked);
                let mut ts = t.clone();
                ts.sort_by(f64::total_cmp);
                med[i].push(percentile(&ts, 50.0) * 1e6);
                let mut p: Vec<f64> = t.iter().zip(&it).map(|(t, i)| t / i.max(1.0) * 1e6).collect();
                p.sort_by(f64::total_cmp);
                per[i].push(percentile(&p, 50.0));
            }
        }
        let fmt = |v: &[f64]| {
            let mut v = v.to_vec();
            v.sort_by(f64::total_cmp);
            format!("{:.1} [{:.1}, {:.1}]", percentile(&v, 50.0), v[0], v[v.len() - 1])
        };
        let m = |v: &[f64]| {
            let mut v = v.to_vec();
            v.sort_by(f64::total_cmp);
            percentile(&v, 50.0)
        };
        for (i, label) in ["run-time", "baked"].iter().enumerate() {
            println!("{:<18} {:<9} {:>26} {:>26}", name, label, fmt(&med[i]), fmt(&per[i]));
        }
        println!(
            "{:<18} baked / run-time: median solve {:.3}x, per Newton step {:.3}x",
            name,
            m(&med[1]) / m(&med[0]),
            m(&per[1]) / m(&per[0])
        );
    }
}

/// The reach scenario (`mpc_sim::reach`, as `mpc simulate --scenario reach` runs it: depth
/// camera, 3-D voxels, RK4 plant), both modes, repeated; the seed's demo loop interleaved with
/// it so that the two are measured in the same run.
fn reach_scenario(quick: bool) {
    use mpc_sim::reach::{compare, ReachConfig, REACH_WORLD_YAML};
    let kin = mpc_sim::kinematics!(mpc_generated::tiago_wb, d_safe: 0.35, base_radius: 0.27);
    let world = World::from_yaml(REACH_WORLD_YAML).expect("the reach world");
    let config = ReachConfig { steps: if quick { 20 } else { 150 }, ..ReachConfig::tiago() };
    let settings = Settings::for_problem::<TiagoWb>();
    let runs = if quick { 1 } else { 5 };
    let mut rows: Vec<(&str, Vec<[f64; 5]>)> = vec![
        ("tiago_wb reach, whole-body", vec![]),
        ("tiago_wb reach, drive-then-reach", vec![]),
        ("fetch_seed demo", vec![]),
    ];
    let figures = |times: &[f64], its: &[f64]| {
        let (mut t, mut i) = (times.to_vec(), its.to_vec());
        t.sort_by(f64::total_cmp);
        i.sort_by(f64::total_cmp);
        [
            percentile(&t, 50.0) * 1e6,
            percentile(&t, 99.0) * 1e6,
            t[t.len() - 1] * 1e6,
            percentile(&i, 50.0),
            i[i.len() - 1],
        ]
    };
    let mut reach_times = (f64::NAN, f64::NAN);
    for _ in 0..runs {
        let (wb, seq, summary) =
            compare::<TiagoWb>(&world, &kin, &config, settings).expect("the reach scenario runs");
        reach_times = (
            summary.whole_body.reach_time_s.unwrap_or(f64::NAN),
            summary.sequential.reach_time_s.unwrap_or(f64::NAN),
        );
        for (row, run) in rows.iter_mut().zip([&wb, &seq]) {
            let t: Vec<f64> = run.steps.iter().map(|s| s.solve_time).collect();
            let i: Vec<f64> = run.steps.iter().map(|s| s.iterations as f64).collect();
            row.1.push(figures(&t, &i));
        }
        let (t, i) = demo_loop::<FetchSeed>(DEFAULTS);
        rows[2].1.push(figures(&t, &i));
    }
    println!(
        "reach scenario (TIAGo, depth camera + 3-D voxels, {} steps per mode) beside the seed's demo loop, same run; median [min, max] over {runs} run(s); reached at {:.1} s whole-body, {:.1} s drive-then-reach",
        config.steps, reach_times.0, reach_times.1
    );
    println!(
        "{:<34} {:>26} {:>26} {:>26} {:>10} {:>10}",
        "loop", "median us", "p99 us", "max us", "Newton med", "Newton max"
    );
    for (name, r) in &rows {
        let cell = |k: usize| {
            let mut v: Vec<f64> = r.iter().map(|f| f[k]).collect();
            v.sort_by(f64::total_cmp);
            format!("{:.1} [{:.1}, {:.1}]", v[v.len() / 2], v[0], v[v.len() - 1])
        };
        let newton = |k: usize| r.iter().map(|f| f[k]).fold(0.0, f64::max);
        println!(
            "{name:<34} {:>26} {:>26} {:>26} {:>10} {:>10}",
            cell(0),
            cell(1),
            cell(2),
            newton(3),
            newton(4)
        );
    }
}

/// The first (cold) solve with one TIAGo joint 0.05 past a position limit (`tiago.yaml`; every
/// bounded joint, both sides; see `tests/tests/solver_outside_bounds.rs`), repeated.
fn outside_bounds(quick: bool) {
    use mpc_generated::Tiago;
    use mpc_runtime::solver::{Params, Solver, WarmStart};
    let (n, nx) = (Tiago::N, Tiago::NX);
    let obstacles = vec![100.0; Tiago::NOBS * (n + 1) * 2];
    let mut solver = Solver::<Tiago>::new(Settings::for_problem::<Tiago>()).expect("settings");
    let (mut times, mut its, mut converged) = (Vec::new(), Vec::new(), 0);
    for _ in 0..if quick { 1 } else { 20 } {
        for j in 3..nx {
            for past in [-0.05, 0.05] {
                let mut x0 = vec![0.0; nx];
                for i in 3..nx {
                    x0[i] = 0.5 * (Tiago::W_LOWER[i] + Tiago::W_UPPER[i]);
                }
                let mid = x0[j];
                x0[j] = if past < 0.0 { Tiago::W_LOWER[j] + past } else { Tiago::W_UPPER[j] + past };
                let mut xref = Vec::with_capacity((n + 1) * nx);
                for _ in 0..=n {
                    let mut r = x0.clone();
                    r[j] = mid;
                    xref.extend_from_slice(&r);
                }
                let params = Params { x0: &x0, xref: &xref, obstacles: &obstacles, targets: &[] };
                let r = solver.solve(&params, WarmStart::Cold);
                converged += usize::from(r.status == Status::Converged);
                times.push(r.solve_time);
                its.push(r.iterations as f64);
            }
        }
    }
    times.sort_by(f64::total_cmp);
    its.sort_by(f64::total_cmp);
    println!(
        "x0 outside its bounds (TIAGo, one joint 0.05 past a limit, 16 cases x {} repeats, cold): median {:.1} us, p90 {:.1} us, max {:.1} us, Newton steps median {} max {}, converged {converged}/{}",
        times.len() / 16,
        percentile(&times, 50.0) * 1e6,
        percentile(&times, 90.0) * 1e6,
        times[times.len() - 1] * 1e6,
        percentile(&its, 50.0),
        its[its.len() - 1],
        times.len()
    );
}

/// A loop's run-time choices: the barrier strategy, the cold first solve's (`None`: the same),
/// the shift policy, the obstacle pipeline's slot order and the warm line search's first step.
#[derive(Clone, Copy)]
struct Variant {
    mu: MuStrategy,
    cold: Option<MuStrategy>,
    shift: ShiftPolicy,
    slots: SlotOrder,
    step: WarmStep,
}

/// The seed's choices (`Preset::Seed`): Monotone, `ShiftPolicy::Classic`,
/// `SlotOrder::NearestFirst`, `WarmStep::Uniform`.
const SEED: Variant = Variant {
    mu: MuStrategy::Monotone,
    cold: None,
    shift: ShiftPolicy::Classic,
    slots: SlotOrder::NearestFirst,
    step: WarmStep::Uniform,
};
/// The held tail, stable slots and the per-component step together: the defaults
/// (`Preset::Default`).
const DEFAULTS: Variant =
    Variant { shift: ShiftPolicy::HoldTail, slots: SlotOrder::Stable, step: WarmStep::PerComponent, ..SEED };

/// The variants of `strategies` with their labels, in their interleaving order: the seed's
/// first, the others' ratios are to it.
const VARIANTS: [(&str, Variant); 7] = [
    ("seed", SEED),
    ("hold", Variant { shift: ShiftPolicy::HoldTail, ..SEED }),
    ("hold+slot", Variant { shift: ShiftPolicy::HoldTail, slots: SlotOrder::Stable, ..SEED }),
    ("percomp", Variant { step: WarmStep::PerComponent, ..SEED }),
    ("defaults", DEFAULTS),
    ("defaults+cold", Variant { cold: Some(MuStrategy::Adaptive), ..DEFAULTS }),
    ("Adaptive", Variant { mu: MuStrategy::Adaptive, ..SEED }),
];
/// Times (s) and Newton steps of one closed loop.
type Loop = (Vec<f64>, Vec<f64>);
/// A closed loop run with a variant.
type LoopFn = fn(Variant) -> Loop;

fn demo_loop<P: Ocp>(v: Variant) -> Loop {
    let config = SimConfig {
        duration: STEPS as f64 * P::DT,
        mu_strategy: v.mu,
        cold_mu_strategy: v.cold,
        shift: v.shift,
        slot_order: v.slots,
        warm_step: v.step,
        ..SimConfig::default()
    };
    let run = simulate::<P>(&World::default_world(), &config).expect("the demo runs");
    (
        run.steps.iter().map(|s| s.solve_time).collect(),
        run.steps.iter().map(|s| s.iterations as f64).collect(),
    )
}

/// The whole-body loop (static obstacle points: the slot order does not apply).
fn reach(v: Variant) -> Loop {
    let mut settings = Settings::for_problem::<TiagoWb>();
    settings.mu_strategy = v.mu;
    settings.cold_mu_strategy = v.cold;
    settings.shift = v.shift;
    settings.warm_step = v.step;
    let rec = reach_loop::<TiagoWb>(&TIAGO_WB, WB_STEPS, settings);
    (rec.times, rec.iterations.iter().map(|&i| i as f64).collect())
}

/// The barrier strategies, shift policies and slot orders side by side on the same loops, runs
/// interleaved (default, hold, hold+slot, adaptive, default, ...): median, p99 and max solve
/// time and the Newton steps, each the median over the runs with its range, and the ratios of
/// the medians to the default's.
fn strategies(quick: bool) {
    let runs = if quick { 1 } else { 5 };
    println!(
        "barrier strategies, shift policies and obstacle slots, same run ({runs} interleaved runs each; median [min, max] over runs): seed = the seed's choices, Monotone + Classic shift + nearest-first obstacle slots + uniform warm steps; hold = ShiftPolicy::HoldTail; hold+slot = HoldTail + SlotOrder::Stable; percomp = WarmStep::PerComponent; defaults = HoldTail + Stable + PerComponent; +cold = Settings::cold_mu_strategy Adaptive (the cold first solve); Adaptive = Mehrotra, classic shift; warm max = the most Newton steps of a warm-started cycle (all but the first)"
    );
    println!(
        "{:<16} {:<14} {:>22} {:>24} {:>24} {:>10} {:>10} {:>10} {:>8}",
        "loop",
        "variant",
        "median us",
        "p99 us",
        "max us",
        "Newton med",
        "Newton max",
        "Newton sum",
        "warm max"
    );
    let loops: [(&str, LoopFn); 3] = [
        ("fetch_seed demo", demo_loop::<FetchSeed>),
        ("fetch_safe demo", demo_loop::<FetchSafe>),
        ("tiago_wb reach", reach),
    ];
    for (name, f) in loops {
        let mut per: [Vec<[f64; 7]>; VARIANTS.len()] = std::array::from_fn(|_| Vec::new());
        for _ in 0..runs {
            for (si, (_, variant)) in VARIANTS.into_iter().enumerate() {
                let (mut t, mut it) = f(variant);
                let sum: f64 = it.iter().sum();
                let warm_max = it.iter().skip(1).copied().fold(0.0, f64::max);
                t.sort_by(f64::total_cmp);
                it.sort_by(f64::total_cmp);
                per[si].push([
                    percentile(&t, 50.0),
                    percentile(&t, 99.0),
                    t[t.len() - 1],
                    percentile(&it, 50.0),
                    it[it.len() - 1],
                    sum,
                    warm_max,
                ]);
            }
        }
        let fig = |v: &[[f64; 7]], c: usize, scale: f64, d: usize| {
            let mut x: Vec<f64> = v.iter().map(|r| r[c] * scale).collect();
            x.sort_by(f64::total_cmp);
            format!("{:.d$} [{:.d$}, {:.d$}]", percentile(&x, 50.0), x[0], x[x.len() - 1], d = d)
        };
        for (si, (label, _)) in VARIANTS.iter().enumerate() {
            println!(
                "{:<16} {:<14} {:>22} {:>24} {:>24} {:>10} {:>10} {:>10} {:>8}",
                name,
                label,
                fig(&per[si], 0, 1e6, 1),
                fig(&per[si], 1, 1e6, 1),
                fig(&per[si], 2, 1e6, 1),
                fig(&per[si], 3, 1.0, 0),
                fig(&per[si], 4, 1.0, 0),
                fig(&per[si], 5, 1.0, 0),
                fig(&per[si], 6, 1.0, 0)
            );
        }
        let med = |si: usize, c: usize| {
            let mut x: Vec<f64> = per[si].iter().map(|r| r[c]).collect();
            x.sort_by(f64::total_cmp);
            percentile(&x, 50.0)
        };
        let ratios: Vec<String> = VARIANTS
            .iter()
            .enumerate()
            .skip(1)
            .map(|(si, (label, _))| format!("{label} / seed {:.2}x", med(si, 0) / med(0, 0)))
            .collect();
        let tails: Vec<String> = VARIANTS
            .iter()
            .enumerate()
            .map(|(si, (label, _))| format!("{label} {:.2}x", med(si, 1) / med(si, 0)))
            .collect();
        println!("{:<16} median solve time: {}", name, ratios.join(", "));
        println!("{:<16} p99 / median: {}", name, tails.join(", "));
    }
}

/// Runs of the whole-body loop per horizon: each figure is printed as the median over the runs
/// with the range `[min, max]`.
const WB_RUNS: usize = 5;
/// Steps of the whole-body loop (as many as the demo's).
const WB_STEPS: usize = 150;

/// The figures of one run of the whole-body loop.
struct WbFigures {
    median: f64,
    p90: f64,
    p99: f64,
    max: f64,
    newton_median: f64,
    newton_max: f64,
    per_newton: f64,
    ee_final: f64,
    clearance_min: f64,
    converged: usize,
}

fn wb_run<P: Ocp>(fk: &TiagoFk) -> WbFigures {
    let rec = reach_loop::<P>(fk, WB_STEPS, Settings::for_problem::<P>());
    let mut t = rec.times.clone();
    t.sort_by(f64::total_cmp);
    let mut it: Vec<f64> = rec.iterations.iter().map(|&i| i as f64).collect();
    it.sort_by(f64::total_cmp);
    let mut per: Vec<f64> =
        rec.times.iter().zip(&rec.iterations).map(|(t, &i)| t / (i.max(1) as f64)).collect();
    per.sort_by(f64::total_cmp);
    WbFigures {
        median: percentile(&t, 50.0),
        p90: percentile(&t, 90.0),
        p99: percentile(&t, 99.0),
        max: t[t.len() - 1],
        newton_median: percentile(&it, 50.0),
        newton_max: it[it.len() - 1],
        per_newton: percentile(&per, 50.0),
        ee_final: rec.ee_error[rec.ee_error.len() - 1],
        clearance_min: rec.clearance.iter().copied().fold(f64::INFINITY, f64::min),
        converged: rec.statuses.iter().filter(|s| **s == Status::Converged).count(),
    }
}

/// `median [min, max]` over runs of one figure, scaled.
fn spread(runs: &[WbFigures], f: impl Fn(&WbFigures) -> f64, scale: f64, digits: usize) -> String {
    let mut v: Vec<f64> = runs.iter().map(|r| f(r) * scale).collect();
    v.sort_by(f64::total_cmp);
    format!("{:.d$} [{:.d$}, {:.d$}]", percentile(&v, 50.0), v[0], v[v.len() - 1], d = digits)
}

fn whole_body(quick: bool, fetch_per_iter: f64) {
    macro_rules! fk {
        ($m:path) => {{
            use $m as m;
            TiagoFk {
                end_effector: m::fk::end_effector,
                sphere_centers: m::fk::sphere_centers,
                radii: m::fk::SPHERE_RADII,
                margin: m::fk::SPHERE_MARGIN,
            }
        }};
    }
    let runs = if quick { 1 } else { WB_RUNS };
    let mut rows: Vec<(&str, usize, Vec<WbFigures>)> = Vec::new();
    rows.push((
        "tiago_wb",
        TiagoWb::N,
        (0..runs).map(|_| wb_run::<TiagoWb>(&fk!(mpc_generated::tiago_wb))).collect(),
    ));
    if !quick {
        rows.push((
            "tiago_wb",
            TiagoWbN40::N,
            (0..runs).map(|_| wb_run::<TiagoWbN40>(&fk!(mpc_tests::horizons::tiago_wb_n40))).collect(),
        ));
        rows.push((
            "tiago_wb",
            TiagoWbN80::N,
            (0..runs).map(|_| wb_run::<TiagoWbN80>(&fk!(mpc_tests::horizons::tiago_wb_n80))).collect(),
        ));
    }
    println!(
        "whole-body closed loop (TIAGo, FK + end-effector task + 5 spheres, 3-D points; mpc_tests::wholebody): {WB_STEPS} steps, warm-started; median [min, max] over {runs} run(s)"
    );
    println!(
        "{:<9} {:>3} {:>24} {:>24} {:>24} {:>26} {:>9} {:>13} {:>20} {:>9} {:>9} {:>9}",
        "problem",
        "N",
        "median us",
        "p90 us",
        "p99 us",
        "max us",
        "Newton med",
        "Newton max",
        "us/Newton med",
        "EE err m",
        "clear m",
        "converged"
    );
    let mut base = None;
    for (name, n, r) in &rows {
        let per = {
            let mut v: Vec<f64> = r.iter().map(|f| f.per_newton).collect();
            v.sort_by(f64::total_cmp);
            percentile(&v, 50.0)
        };
        base.get_or_insert(per);
        println!(
            "{:<9} {:>3} {:>24} {:>24} {:>24} {:>26} {:>9} {:>13} {:>20} {:>9} {:>9} {:>9}",
            name,
            n,
            spread(r, |f| f.median, 1e6, 1),
            spread(r, |f| f.p90, 1e6, 1),
            spread(r, |f| f.p99, 1e6, 1),
            spread(r, |f| f.max, 1e6, 1),
            spread(r, |f| f.newton_median, 1.0, 0),
            spread(r, |f| f.newton_max, 1.0, 0),
            spread(r, |f| f.per_newton, 1e6, 2),
            format!("{:.4}", r.iter().map(|f| f.ee_final).fold(0.0, f64::max)),
            format!("{:.3}", r.iter().map(|f| f.clearance_min).fold(f64::INFINITY, f64::min)),
            format!("{}/{}", r.iter().map(|f| f.converged).min().unwrap_or(0), WB_STEPS),
        );
    }
    if let Some(b) = base {
        let mut ratios = Vec::new();
        for (_, n, r) in &rows {
            let mut v: Vec<f64> = r.iter().map(|f| f.per_newton).collect();
            v.sort_by(f64::total_cmp);
            ratios.push(format!("N={n}: {:.2}x", percentile(&v, 50.0) / b));
        }
        println!(
            "whole-body time per Newton step relative to N = 20 (linear in N: 1, 2, 4): {}",
            ratios.join(", ")
        );
        println!(
            "whole-body (coupled) time per Newton step / fetch_seed's (decoupled) at N = 20, same run: {:.2}x ({:.2} us vs {:.2} us)",
            b / fetch_per_iter,
            b * 1e6,
            fetch_per_iter * 1e6
        );
    }
}
