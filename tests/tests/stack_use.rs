//! The stack one `solve` needs (issue 14: docs/firmware.md's memory table), measured without unsafe
//! code. A child process (this test binary again, told by `MPC_STACK_PROBE`) runs, on a thread
//! with a 1 MiB stack, a recursion `depth` frames deep of a function holding a 256-byte array,
//! and at its bottom either one cold solve or nothing; running off the stack aborts the child.
//! Bisecting `depth` for each gives the deepest recursion that still fits: the difference between
//! "nothing" and "solve", times the recursion's frame size (measured from the addresses of the
//! arrays of two consecutive frames), is the stack the solve used at its peak, to within one
//! frame. The thread's own overhead (glibc's TLS and thread descriptor, the start-up frames)
//! cancels out. The solver and the instance are boxed, so only pointers move onto the thread's
//! stack: as in a firmware, whose solver sits in a static.
//!
//! The figure depends on the build (release or debug), the compiler and the math library; the
//! test prints it and checks that a solve fits in 64 KiB in a release build (1 MiB in a debug one).

#[path = "solver_common.rs"]
mod common;

use std::hint::black_box;
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};

use common::{put_obstacle, straight};
use mpc_generated::{FetchSeed, Tiago};
use mpc_runtime::solver::{Solver, Status, WarmStart};
use mpc_runtime::Ocp;

const PROBE: &str = "MPC_STACK_PROBE";
const STACK: usize = if cfg!(debug_assertions) { 8 << 20 } else { 1 << 20 };

/// Addresses of the arrays of the frames at depths 1 and 2 (for the frame size).
static AT: [AtomicUsize; 3] = [AtomicUsize::new(0), AtomicUsize::new(0), AtomicUsize::new(0)];

/// `depth` nested frames of at least 256 bytes each, then `f`.
#[inline(never)]
fn pad(depth: usize, f: &mut dyn FnMut()) -> u8 {
    let buf = black_box([depth as u8; 256]);
    if depth < 3 {
        AT[depth].store(&buf as *const [u8; 256] as usize, Ordering::Relaxed);
    }
    if depth == 0 {
        f();
        return black_box(&buf)[0];
    }
    let r = pad(depth - 1, f);
    r.wrapping_add(black_box(&buf)[1])
}

/// One cold solve past three obstacles.
fn solve_once<P: Ocp>() -> impl FnMut() -> Status {
    let x0 = [0.0, 0.0, 0.0, 0.2, 0.0, 0.5, 0.0, 1.0, 0.0, 0.5, 0.0];
    let mut inst = Box::new(straight::<P>(&x0, 0.6, 0.3));
    put_obstacle::<P>(&mut inst, 0, 1.5, 0.35);
    put_obstacle::<P>(&mut inst, 1, 3.0, -0.4);
    put_obstacle::<P>(&mut inst, 2, 4.5, 0.3);
    let mut solver = Box::new(Solver::<P>::new(common::settings::<P>()).unwrap());
    move || solver.solve(&inst.params(), WarmStart::Cold).status
}

/// Whether a child process runs `what` below `depth` frames without overflowing.
fn runs_with(what: &str, depth: usize) -> bool {
    let out = Command::new(std::env::current_exe().unwrap())
        .args(["probe", "--exact", "--nocapture", "--test-threads=1"])
        .env(PROBE, format!("{what}:{depth}"))
        .output()
        .unwrap();
    out.status.success()
}

/// The deepest recursion below which `what` still runs.
fn deepest(what: &str, frame: usize) -> usize {
    let (mut lo, mut hi) = (0usize, STACK / frame); // lo runs, hi overflows
    assert!(runs_with(what, lo) && !runs_with(what, hi), "{what}: the bounds of the bisection");
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if runs_with(what, mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The child's side (only with `MPC_STACK_PROBE` set): the probe, then exit 0.
#[test]
fn probe() {
    let Ok(spec) = std::env::var(PROBE) else { return };
    let (what, depth) = spec.split_once(':').unwrap();
    let depth: usize = depth.parse().unwrap();
    let what = what.to_string();
    let status = std::thread::Builder::new()
        .stack_size(STACK)
        .spawn(move || {
            let mut status = None;
            match what.as_str() {
                "nothing" => pad(depth, &mut || status = Some(Status::Converged)),
                "fetch_seed" => {
                    let mut solve = solve_once::<FetchSeed>();
                    pad(depth, &mut || status = Some(solve()))
                }
                "tiago" => {
                    let mut solve = solve_once::<Tiago>();
                    pad(depth, &mut || status = Some(solve()))
                }
                other => panic!("unknown probe {other}"),
            };
            status
        })
        .unwrap()
        .join()
        .unwrap();
    assert_eq!(status, Some(Status::Converged));
}

#[test]
fn stack_peak_of_one_solve() {
    if std::env::var_os(PROBE).is_some() {
        return;
    }
    pad(2, &mut || {});
    let frame = AT[1].load(Ordering::Relaxed).abs_diff(AT[2].load(Ordering::Relaxed));
    assert!(frame >= 256, "frame {frame}");
    let nothing = deepest("nothing", frame);
    let limit = if cfg!(debug_assertions) { 1 << 20 } else { 64 << 10 };
    for what in ["fetch_seed", "tiago"] {
        let peak = (nothing - deepest(what, frame)) * frame;
        println!("{what}: one cold solve uses {peak} bytes of stack at its peak (to within {frame} bytes)");
        assert!(peak > 0 && peak <= limit, "{what}: {peak} bytes");
    }
}
