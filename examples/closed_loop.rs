//! The runtime API in a dozen lines: construct once, then every cycle fill the typed input,
//! solve, apply `U[0]` and shift. The README shows the loop body of this file.
//!
//! `cargo run --release -p mpc-examples --example closed_loop`

use mpc_generated::fetch_seed::{self, state, FetchSeed, Input};
use mpc_runtime::solver::{Settings, Solver, WarmStart};

fn main() {
    let mut x = [0.0; fetch_seed::NX]; // measured state
    let mut input = Input::at(x); // x0, reference (the plan), obstacles: named, fixed-size arrays
    input.set_obstacles(&[[3.0, 0.4]; fetch_seed::NOBS]); // map-frame points, on every stage
    let mut solver = Solver::<FetchSeed>::new(Settings::for_problem::<FetchSeed>()).expect("valid settings");

    for cycle in 0..60 {
        input.x0 = x;
        for (i, r) in input.reference.iter_mut().enumerate() {
            r[state::X] = 0.05 * (cycle + i) as f64; // drive along x at 0.5 m/s
        }
        let warm = if cycle == 0 { WarmStart::Cold } else { WarmStart::Previous };
        let report = input.solve(&mut solver, warm);
        // The command [v, omega, joint velocities], applied to the model itself (no slack).
        let u0 = fetch_seed::u0(&solver);
        x[state::X] += fetch_seed::DT * u0[0] * x[state::THETA].cos();
        x[state::Y] += fetch_seed::DT * u0[0] * x[state::THETA].sin();
        x[state::THETA] += fetch_seed::DT * u0[1];
        solver.shift(); // warm start for the next cycle
        if cycle % 10 == 0 {
            println!(
                "cycle {cycle:2}: {:?} in {} iterations, {:?}, x = ({:.3}, {:.3}), v = {:.3}",
                report.status,
                report.iterations,
                report.solve_duration(),
                x[state::X],
                x[state::Y],
                solver.u0()[0]
            );
        }
    }
}
