//! Representative solves for instruction counts (callgrind), docs/benchmarks.md's table:
//!
//! - `fixtures`: every IPOPT cross-check fixture of fetch_seed from its own start (cold or its
//!   warm start), the spec's tolerance, Monotone then Adaptive;
//! - `loop`: `tests/tests/solver_closed_loop.rs`'s 30 warm-started cycles past two obstacles;
//! - `wholebody`: the whole-body TIAGo loop of `mpc_tests::wholebody` (150 cycles);
//! - `rti`: fetch_seed's loop of `loop` in real-time iterations (`rti_prepare` + `rti_feedback`).
//!
//! Only [`measured`] is counted (the fixtures are loaded before it):
//!
//! ```sh
//! cargo build --release -p mpc-tests --example callgrind_solves
//! valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*measured*' \
//!     --callgrind-out-file=/dev/null target/release/examples/callgrind_solves fixtures
//! ```

#[path = "../tests/solver_common.rs"]
mod common;

use common::{fixture_paths_in, put_obstacle, straight, Fixture};
use mpc_generated::{FetchSeed, TiagoWb};
use mpc_runtime::solver::{MuStrategy, Settings, Solver, WarmStart};
use mpc_runtime::Ocp;
use mpc_tests::wholebody::{reach_loop, TIAGO_WB};

/// The part callgrind counts (`--toggle-collect='*measured*'`).
#[inline(never)]
fn measured<R>(f: impl FnOnce() -> R) -> R {
    std::hint::black_box(f())
}

fn untimed<P: Ocp>() -> Settings {
    let mut s = Settings::for_problem::<P>();
    s.time_limit = f64::INFINITY;
    s
}

fn fixtures() -> usize {
    let list: Vec<Fixture> =
        fixture_paths_in("crosscheck").iter().map(|(n, p)| Fixture::load::<FetchSeed>(n, p)).collect();
    let mut solvers: Vec<Solver<FetchSeed>> = [MuStrategy::Monotone, MuStrategy::Adaptive]
        .into_iter()
        .map(|m| Solver::new(Settings { mu_strategy: m, ..untimed::<FetchSeed>() }).unwrap())
        .collect();
    measured(|| {
        let mut it = 0;
        for solver in &mut solvers {
            for f in &list {
                it += solver.solve(&f.instance.params(), f.generated_start()).iterations;
            }
        }
        it
    })
}

fn closed_loop(rti: bool) -> usize {
    type P = FetchSeed;
    let x0 = [0.0, 0.0, 0.0, 0.2, 0.0, 0.5, 0.0, 1.0, 0.0, 0.5, 0.0];
    let mut inst = straight::<P>(&x0, 0.6, 0.3);
    put_obstacle::<P>(&mut inst, 0, 1.5, 0.35);
    put_obstacle::<P>(&mut inst, 1, 2.5, -0.4);
    let mut solver = Solver::<P>::new(untimed::<P>()).unwrap();
    let p = common::stage_params::<P>(&inst, 0);
    measured(|| {
        let mut it = solver.solve(&inst.params(), WarmStart::Cold).iterations;
        let mut x = x0.to_vec();
        let (mut w, mut phi, mut g) = (vec![0.0; P::NW], vec![0.0; P::NX], vec![0.0; P::NG]);
        for step in 1..=30 {
            let u0 = solver.u0().to_vec();
            w.fill(0.0);
            w[..P::NX].copy_from_slice(&x);
            w[P::NX..P::NX + P::NU].copy_from_slice(&u0);
            P::stage_values(&w, &p, &mut phi, &mut g);
            x.copy_from_slice(&phi);
            for k in 0..=P::N {
                inst.xref[k * P::NX] = 0.6 * P::DT * (step + k) as f64;
            }
            solver.shift();
            if rti {
                solver.rti_prepare(&inst.params(), WarmStart::Previous);
                it += solver.rti_feedback(&x).iterations;
            } else {
                inst.x0.copy_from_slice(&x);
                it += solver.solve(&inst.params(), WarmStart::Previous).iterations;
            }
        }
        it
    })
}

fn main() {
    let which = std::env::args().nth(1).unwrap_or_default();
    let newton = match which.as_str() {
        "fixtures" => fixtures(),
        "loop" => closed_loop(false),
        "rti" => closed_loop(true),
        "wholebody" => {
            measured(|| reach_loop::<TiagoWb>(&TIAGO_WB, 150, untimed::<TiagoWb>()).iterations.iter().sum())
        }
        _ => {
            eprintln!("usage: callgrind_solves fixtures|loop|rti|wholebody");
            std::process::exit(2);
        }
    };
    println!("{which}: {newton} Newton steps");
}
