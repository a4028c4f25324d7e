//! The no_std runtime's solver on instances read from stdin, for the main workspace's test
//! `tests/tests/nostd_crosscheck.rs`, which sends the IPOPT cross-check fixtures and compares the
//! solutions with the std solver's. This binary uses std (to read and print), but the runtime and
//! the generated module in it are the firmware's: built without mpc-runtime's `std` feature, so
//! the math is libm's and there is no default clock (the first output line says so, and the test
//! checks it). The solver gets a test clock: a counter advancing 1 microsecond per reading.
//!
//! Input, one line each, numbers as the hexadecimal bit patterns of `f64`s:
//! `settings TOLERANCE_BITS ACCEPTABLE_TOLERANCE_BITS MAX_ITERATIONS`, then per instance
//! `NAME|x0|xref|obstacles|guess_x|guess_u|guess_slack|guess_sigma` (empty guess: cold start).
//! Output: `build default_clock=none|some construction_bytes=B workspace_bytes=W solver_size=S`,
//! then per instance `NAME STATUS ITERATIONS OBJECTIVE_BITS SOLVE_TIME|x bits|u bits`.
//!
//! The global allocator is a bump arena, so `construction_bytes` is every byte `Solver::new`
//! allocated (temporaries included): the arena a firmware binary needs.

use std::io::{BufRead, Write};
use std::sync::atomic::{AtomicU64, Ordering};

use mpc_firmware_example::mpc_runtime::solver::{Guess, Params, Settings, Solver, WarmStart};
use mpc_firmware_example::Robot;
use static_alloc::Bump;

#[global_allocator]
static ARENA: Bump<[u8; 64 << 20]> = Bump::uninit();

static TICKS: AtomicU64 = AtomicU64::new(0);

fn test_clock() -> f64 {
    TICKS.fetch_add(1, Ordering::Relaxed) as f64 * 1e-6
}

fn floats(field: &str) -> Vec<f64> {
    field.split_whitespace().map(|h| f64::from_bits(u64::from_str_radix(h, 16).expect("hex bits"))).collect()
}

fn bits(v: &[f64]) -> String {
    v.iter().map(|x| format!("{:x}", x.to_bits())).collect::<Vec<_>>().join(" ")
}

fn main() {
    let stdin = std::io::stdin();
    let mut lines = stdin.lock().lines();
    let header = lines.next().expect("a settings line").expect("readable stdin");
    let h: Vec<&str> = header.split_whitespace().collect();
    assert_eq!(h.first(), Some(&"settings"), "first line: settings");
    let mut settings = Settings::for_problem::<Robot>();
    settings.tolerance = f64::from_bits(u64::from_str_radix(h[1], 16).expect("hex bits"));
    settings.acceptable_tolerance = f64::from_bits(u64::from_str_radix(h[2], 16).expect("hex bits"));
    settings.max_iterations = h[3].parse().expect("an iteration count");
    settings.time_limit = 1e6;
    let default_clock = Solver::<Robot>::new(settings).expect("valid settings").clock();
    let before = ARENA.level().byte_offset();
    let solver = Solver::<Robot>::new(settings).expect("valid settings");
    let construction = ARENA.level().byte_offset() - before;
    let mut solver = solver.with_clock(Some(test_clock));
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "build default_clock={} construction_bytes={construction} workspace_bytes={} solver_size={}",
        if default_clock.is_some() { "some" } else { "none" },
        solver.workspace_bytes(),
        core::mem::size_of::<Solver<Robot>>()
    )
    .expect("stdout");
    for line in lines {
        let line = line.expect("readable stdin");
        let f: Vec<&str> = line.split('|').collect();
        assert_eq!(f.len(), 8, "an instance line has 8 fields");
        let (x0, xref, obstacles) = (floats(f[1]), floats(f[2]), floats(f[3]));
        let (gx, gu, gslack, gsigma) = (floats(f[4]), floats(f[5]), floats(f[6]), floats(f[7]));
        let params = Params { x0: &x0, xref: &xref, obstacles: &obstacles, targets: &[] };
        let warm = if gx.is_empty() {
            WarmStart::Cold
        } else {
            WarmStart::Guess(Guess { x: &gx, u: &gu, slack: &gslack, sigma: &gsigma, lam: &[] })
        };
        let r = solver.solve(&params, warm);
        let s = solver.solution();
        writeln!(
            out,
            "{} {:?} {} {:x} {}|{}|{}",
            f[0],
            r.status,
            r.iterations,
            r.objective.to_bits(),
            r.solve_time,
            bits(&s.x),
            bits(&s.u)
        )
        .expect("stdout");
    }
}
