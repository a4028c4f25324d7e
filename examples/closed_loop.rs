//! The runtime API in a dozen lines: construct once, then every cycle fill the parameters, solve,
//! apply `U[0]` and shift. The README shows the loop body of this file.
//!
//! `cargo run --release -p mpc-examples --example closed_loop`

use mpc_generated::fetch_seed::{self, state, FetchSeed};
use mpc_runtime::solver::{Params, Settings, Solver, WarmStart};

fn main() {
    let (n, nx, nobs) = (fetch_seed::N, fetch_seed::NX, fetch_seed::NOBS);
    let mut x = [0.0; fetch_seed::NX]; // measured state
    let mut xref = vec![0.0; (n + 1) * nx]; // the planner's plan, stage-major
    let obstacles = vec![[3.0, 0.4]; nobs * (n + 1)].concat(); // [NOBS][N+1][2], map frame
    let mut solver = Solver::<FetchSeed>::new(Settings::for_problem::<FetchSeed>()).expect("valid settings");

    for cycle in 0..60 {
        for (i, r) in xref.chunks_mut(nx).enumerate() {
            r[state::X] = 0.05 * (cycle + i) as f64; // drive along x at 0.5 m/s
        }
        let params = Params { x0: &x, xref: &xref, obstacles: &obstacles, targets: &[] };
        let warm = if cycle == 0 { WarmStart::Cold } else { WarmStart::Previous };
        let report = solver.solve(&params, warm);
        let u0 = solver.u0(); // the command: [v, omega, joint velocities]
                              // Apply it (here: the model itself, with zero dynamics slack).
        x[state::X] += fetch_seed::DT * u0[0] * x[state::THETA].cos();
        x[state::Y] += fetch_seed::DT * u0[0] * x[state::THETA].sin();
        x[state::THETA] += fetch_seed::DT * u0[1];
        solver.shift(); // warm start for the next cycle
        if cycle % 10 == 0 {
            println!(
                "cycle {cycle:2}: {:?} in {} iterations, {:.0} us, x = ({:.3}, {:.3}), v = {:.3}",
                report.status,
                report.iterations,
                report.solve_time * 1e6,
                x[state::X],
                x[state::Y],
                solver.u0()[0]
            );
        }
    }
}
