//! The solver's behaviour, recorded bit for bit (issue 30: "no behaviour change, proven"): every
//! reference closed loop's Newton steps per cycle, statuses and final state, and every IPOPT
//! cross-check fixture's solution and iteration count, against `tests/records/behaviour.txt`.
//!
//! The record was made on the code before issue 30's first move (848641e, this file copied in)
//! and is identical on the code after the moves: a refactoring of the solver, the simulator or
//! the generated code that changes any of it (one Newton step, one bit of one state) fails here.
//! Floating-point values are written as their bits (`{:016x}` of `f64::to_bits`); whole vectors
//! (the solutions, each step's state and control) as a 64-bit FNV-1a digest of their bits, with
//! their first entries and the final state in full.
//!
//! Every run has the seed's warm-start choices (`Preset::Seed`: the defaults when the record
//! was made) unless it names its own: issue 31 made the best measured the defaults, a change of
//! behaviour on purpose, and the record keeps what it proved.
//!
//! The solver's wall-clock limit is off in every run (a loaded machine must not turn a solve into
//! `TimeLimit`): nothing recorded depends on time.
//!
//! `MPC_RECORD=1 cargo test --release -p mpc-tests --test behaviour_record` rewrites the record:
//! only for an intended change of behaviour, said in the commit.

#[path = "solver_common.rs"]
mod common;

use std::fmt::Write as _;

use common::{fixture_paths_in, put_obstacle, straight, Fixture};
use mpc_generated::{FetchSafe, FetchSeed, FetchSeedN40, FetchSeedN80, TiagoWb};
use mpc_runtime::perception::SlotOrder;
use mpc_runtime::solver::{MuStrategy, Settings, ShiftPolicy, Solver, Status, WarmStart, WarmStep};
use mpc_runtime::Ocp;
use mpc_sim::{simulate, SimConfig, World};
use mpc_tests::wholebody::{reach_loop, TIAGO_WB};

/// The record, relative to this package.
const RECORD: &str = "records/behaviour.txt";

/// An `f64` as its bits.
fn hex(v: f64) -> String {
    format!("{:016x}", v.to_bits())
}

/// A vector of `f64` as its bits, space-separated.
fn hexes(v: &[f64]) -> String {
    v.iter().map(|&x| hex(x)).collect::<Vec<_>>().join(" ")
}

/// 64-bit FNV-1a over the bits of every value, in order, with the length first.
fn digest<'a>(parts: impl IntoIterator<Item = &'a [f64]>) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |b: u64| {
        for byte in b.to_le_bytes() {
            h ^= u64::from(byte);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for p in parts {
        eat(p.len() as u64);
        for &x in p {
            eat(x.to_bits());
        }
    }
    format!("{h:016x}")
}

/// Statuses run-length encoded: `Converged*12 Acceptable Converged*3`.
fn statuses(s: &[Status]) -> String {
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < s.len() {
        let mut j = i;
        while j < s.len() && s[j] == s[i] {
            j += 1;
        }
        out.push(if j - i == 1 { format!("{:?}", s[i]) } else { format!("{:?}*{}", s[i], j - i) });
        i = j;
    }
    out.join(" ")
}

/// Newton steps per cycle.
fn steps(it: &[usize]) -> String {
    it.iter().map(usize::to_string).collect::<Vec<_>>().join(" ")
}

/// The solver settings of a record: the spec's and the seed's choices, no wall-clock limit.
fn untimed<P: Ocp>() -> Settings {
    let mut s = Settings::seed_compatible::<P>();
    s.time_limit = f64::INFINITY;
    s
}

/// One solve's line: status, iterations, restorations, objective, mu, the KKT errors, and the
/// digest of the whole solution with `u_0` in full.
fn solve_line(out: &mut String, key: &str, solver: &Solver<impl Ocp>, r: &mpc_runtime::solver::Report) {
    let s = solver.solution();
    writeln!(
        out,
        "{key}: {:?} it {} rest {} J {} mu {} kkt {:?} sol {} u0 {}",
        r.status,
        r.iterations,
        r.restorations,
        hex(r.objective),
        hex(r.mu),
        r.kkt,
        digest([&s.x[..], &s.u, &s.slack, &s.sigma, &s.lam, &s.y]),
        hexes(solver.u0())
    )
    .unwrap();
}

/// Every fixture of `folder`, from its own start, at tolerance `tol` with `strategy`, one solver
/// reused across the fixtures (as `common::match_ipopt_fixtures_with` does).
fn fixtures<P: Ocp>(out: &mut String, folder: &str, strategy: MuStrategy, tight: bool) {
    let mut settings = untimed::<P>();
    if tight {
        settings.tolerance = 1e-10;
        settings.acceptable_tolerance = 1e-8;
        settings.max_iterations = 300;
    }
    settings.mu_strategy = strategy;
    let mut solver = Solver::<P>::new(settings).unwrap();
    let tol = if tight { "tight" } else { "spec" };
    for (name, path) in fixture_paths_in(folder) {
        let f = Fixture::load::<P>(&name, &path);
        let r = solver.solve(&f.instance.params(), f.generated_start());
        solve_line(out, &format!("fixture {folder}/{name} {strategy:?} {tol}"), &solver, &r);
    }
}

/// The demo's closed loop (`mpc_sim::simulate`, the default world) with `config`: Newton steps,
/// statuses, the digest of every step's state and control, the final state.
fn demo<P: Ocp>(out: &mut String, label: &str, config: SimConfig) {
    let run = simulate::<P>(&World::default_world(), &config).expect("the demo runs");
    let it: Vec<usize> = run.steps.iter().map(|s| s.iterations).collect();
    let st: Vec<Status> = run.steps.iter().map(|s| s.status).collect();
    let key = format!("demo {} {label}", P::NAME);
    writeln!(out, "{key} steps: {}", steps(&it)).unwrap();
    writeln!(out, "{key} statuses: {}", statuses(&st)).unwrap();
    let traj: Vec<&[f64]> = run.steps.iter().flat_map(|s| [&s.x[..], &s.u[..]]).collect();
    writeln!(out, "{key} trajectory: {}", digest(traj)).unwrap();
    let last = run.steps.last().unwrap();
    writeln!(out, "{key} final x: {}", hexes(&last.x)).unwrap();
    writeln!(out, "{key} final u: {}", hexes(&last.u)).unwrap();
}

/// `tests/tests/solver_closed_loop.rs`'s loop: 30 warm-started cycles past two obstacles.
fn solver_closed_loop(out: &mut String) {
    type P = FetchSeed;
    let x0 = [0.0, 0.0, 0.0, 0.2, 0.0, 0.5, 0.0, 1.0, 0.0, 0.5, 0.0];
    let mut inst = straight::<P>(&x0, 0.6, 0.3);
    put_obstacle::<P>(&mut inst, 0, 1.5, 0.35);
    put_obstacle::<P>(&mut inst, 1, 2.5, -0.4);
    let mut solver = Solver::<P>::new(untimed::<P>()).unwrap();
    let r = solver.solve(&inst.params(), WarmStart::Cold);
    solve_line(out, "closed_loop cold", &solver, &r);
    let mut x = x0.to_vec();
    let (mut w, mut phi, mut g) = (vec![0.0; P::NW], vec![0.0; P::NX], vec![0.0; P::NG]);
    let p = common::stage_params::<P>(&inst, 0);
    let (mut it, mut st) = (Vec::new(), Vec::new());
    for step in 1..=30 {
        let u0 = solver.u0().to_vec();
        w.fill(0.0);
        w[..P::NX].copy_from_slice(&x);
        w[P::NX..P::NX + P::NU].copy_from_slice(&u0);
        P::stage_values(&w, &p, &mut phi, &mut g);
        x.copy_from_slice(&phi);
        inst.x0.copy_from_slice(&x);
        for k in 0..=P::N {
            inst.xref[k * P::NX] = 0.6 * P::DT * (step + k) as f64;
        }
        solver.shift();
        let r = solver.solve(&inst.params(), WarmStart::Previous);
        it.push(r.iterations);
        st.push(r.status);
        if step % 10 == 0 {
            solve_line(out, &format!("closed_loop step {step}"), &solver, &r);
        }
    }
    writeln!(out, "closed_loop steps: {}", steps(&it)).unwrap();
    writeln!(out, "closed_loop statuses: {}", statuses(&st)).unwrap();
    writeln!(out, "closed_loop final x: {}", hexes(&x)).unwrap();
}

/// The whole-body loop of `mpc_tests::wholebody` (the bench's): Newton steps, statuses, the
/// end-effector error and clearance of every step (functions of the state), the last in full.
fn wholebody(out: &mut String, label: &str, settings: Settings) {
    let rec = reach_loop::<TiagoWb>(&TIAGO_WB, 150, settings);
    writeln!(out, "wholebody {label} steps: {}", steps(&rec.iterations)).unwrap();
    writeln!(out, "wholebody {label} statuses: {}", statuses(&rec.statuses)).unwrap();
    writeln!(out, "wholebody {label} ee_error+clearance: {}", digest([&rec.ee_error[..], &rec.clearance]))
        .unwrap();
    writeln!(
        out,
        "wholebody {label} final ee_error clearance: {} {}",
        hex(*rec.ee_error.last().unwrap()),
        hex(*rec.clearance.last().unwrap())
    )
    .unwrap();
}

/// `mpc simulate --scenario reach`'s runs (`mpc_sim::reach::compare`, TIAGo in the reach world,
/// depth camera, whole-body then drive-then-reach).
fn reach_demo(out: &mut String) {
    use mpc_sim::reach::{compare, Kinematics, ReachConfig, REACH_WORLD_YAML};
    const TIAGO: Kinematics = mpc_sim::kinematics!(mpc_generated::tiago_wb, d_safe: 0.35, base_radius: 0.27);
    let world = World::from_yaml(REACH_WORLD_YAML).unwrap();
    let config = ReachConfig { slot_order: SlotOrder::NearestFirst, ..ReachConfig::tiago() };
    let (wb, seq, _) = compare::<TiagoWb>(&world, &TIAGO, &config, untimed::<TiagoWb>()).unwrap();
    for (label, run) in [("whole_body", &wb), ("sequential", &seq)] {
        let it: Vec<usize> = run.steps.iter().map(|s| s.iterations).collect();
        let st: Vec<Status> = run.steps.iter().map(|s| s.status).collect();
        writeln!(out, "reach {label} steps: {}", steps(&it)).unwrap();
        writeln!(out, "reach {label} statuses: {}", statuses(&st)).unwrap();
        let traj: Vec<&[f64]> = run.steps.iter().map(|s| &s.x[..]).collect();
        writeln!(out, "reach {label} trajectory: {}", digest(traj)).unwrap();
        writeln!(out, "reach {label} final x: {}", hexes(&run.steps.last().unwrap().x)).unwrap();
    }
}

/// A loop's run-time choices (the closed-loop bench's variants): barrier strategy, the cold
/// first solve's, shift policy, obstacle slot order, the warm line search's first step.
#[derive(Clone, Copy)]
struct Variant {
    mu: MuStrategy,
    cold: Option<MuStrategy>,
    shift: ShiftPolicy,
    slots: SlotOrder,
    step: WarmStep,
}

const DEFAULT: Variant = Variant {
    mu: MuStrategy::Monotone,
    cold: None,
    shift: ShiftPolicy::Classic,
    slots: SlotOrder::NearestFirst,
    step: WarmStep::Uniform,
};
const ALL_THREE: Variant = Variant {
    shift: ShiftPolicy::HoldTail,
    slots: SlotOrder::Stable,
    step: WarmStep::PerComponent,
    ..DEFAULT
};

/// The bench's `strategies` variants (`tests/benches/closed_loop.rs`).
const VARIANTS: [(&str, Variant); 7] = [
    ("default", DEFAULT),
    ("hold", Variant { shift: ShiftPolicy::HoldTail, ..DEFAULT }),
    ("hold+slot", Variant { shift: ShiftPolicy::HoldTail, slots: SlotOrder::Stable, ..DEFAULT }),
    ("percomp", Variant { step: WarmStep::PerComponent, ..DEFAULT }),
    ("all_three", ALL_THREE),
    ("all_three+cold", Variant { cold: Some(MuStrategy::Adaptive), ..ALL_THREE }),
    ("adaptive", Variant { mu: MuStrategy::Adaptive, ..DEFAULT }),
];

/// Everything, in a fixed order.
fn record() -> String {
    let mut out = String::new();
    for tight in [true, false] {
        for strategy in [MuStrategy::Monotone, MuStrategy::Adaptive] {
            fixtures::<FetchSeed>(&mut out, "crosscheck", strategy, tight);
        }
    }
    for strategy in [MuStrategy::Monotone, MuStrategy::Adaptive] {
        fixtures::<TiagoWb>(&mut out, "wholebody", strategy, true);
    }
    solver_closed_loop(&mut out);
    let base = SimConfig {
        duration: 150.0 * FetchSeed::DT,
        shift: ShiftPolicy::Classic,
        slot_order: SlotOrder::NearestFirst,
        warm_step: WarmStep::Uniform,
        ..SimConfig::default()
    };
    demo::<FetchSeed>(&mut out, "rti", SimConfig { rti: true, ..base.clone() });
    for (label, v) in VARIANTS {
        let config = SimConfig {
            mu_strategy: v.mu,
            cold_mu_strategy: v.cold,
            shift: v.shift,
            slot_order: v.slots,
            warm_step: v.step,
            ..base.clone()
        };
        demo::<FetchSeed>(&mut out, label, config.clone());
        demo::<FetchSafe>(&mut out, label, config);
        let mut settings = untimed::<TiagoWb>();
        settings.mu_strategy = v.mu;
        settings.cold_mu_strategy = v.cold;
        settings.shift = v.shift;
        settings.warm_step = v.step;
        wholebody(&mut out, label, settings);
    }
    demo::<FetchSeedN40>(
        &mut out,
        "default",
        SimConfig { duration: 150.0 * FetchSeedN40::DT, ..base.clone() },
    );
    demo::<FetchSeedN80>(&mut out, "default", SimConfig { duration: 150.0 * FetchSeedN80::DT, ..base });
    reach_demo(&mut out);
    out
}

#[test]
fn behaviour_is_the_recorded_one() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(RECORD);
    let now = record();
    if std::env::var_os("MPC_RECORD").is_some_and(|v| v == "1") {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, &now).unwrap();
        eprintln!("wrote {} ({} lines)", path.display(), now.lines().count());
        return;
    }
    let recorded = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (MPC_RECORD=1 writes it)", path.display()));
    let (a, b): (Vec<&str>, Vec<&str>) = (recorded.lines().collect(), now.lines().collect());
    let differ: Vec<String> = a
        .iter()
        .zip(&b)
        .filter(|(x, y)| x != y)
        .take(10)
        .map(|(x, y)| format!("recorded: {x}\n     now: {y}"))
        .collect();
    assert!(
        differ.is_empty() && a.len() == b.len(),
        "the behaviour differs from {} ({} lines recorded, {} now); first differences:\n{}",
        path.display(),
        a.len(),
        b.len(),
        differ.join("\n")
    );
}
