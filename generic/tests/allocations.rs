//! The heap allocations of one generic solve, counted by a counting allocator, against the model
//! the README's "allocations per solve" column reflects: the generic path allocates on every
//! solve (a Clarabel solver and its KKT factorization per SQP iteration, the QP data), unlike the
//! generated one (zero, `tests/tests/solver_no_alloc.rs`). Measured on the first eight fixtures:
//! 120 + 4 per SQP iteration (plus 20 on the solver's first solve), 7 for a warm start that is
//! already converged; the bounds below add a margin of 10 and 2 per iteration.
#![allow(unsafe_code)]

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use mpc_generic::{GenericSolver, GenericStatus, WarmStart};

struct Counting;
static COUNT: AtomicUsize = AtomicUsize::new(0);
static BYTES: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        COUNT.fetch_add(1, Ordering::Relaxed);
        BYTES.fetch_add(l.size(), Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        COUNT.fetch_add(1, Ordering::Relaxed);
        BYTES.fetch_add(n, Ordering::Relaxed);
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static A: Counting = Counting;

#[test]
fn allocations_per_solve_follow_the_sqp_iterations() {
    let problem = common::load("fetch_seed.yaml");
    let mut solver = GenericSolver::new(&problem);
    let mut first = true;
    for f in common::fixtures().iter().take(8) {
        let x0 = common::flat(&f.instance["x0"]);
        let xref = common::flat(&f.instance["xref"]);
        let obs = common::flat(&f.instance["obstacles"]);
        for warm in [None, Some(WarmStart::Previous)] {
            let (c0, b0) = (COUNT.load(Ordering::Relaxed), BYTES.load(Ordering::Relaxed));
            let r = solver.solve(&x0, &xref, &obs, warm);
            let (c1, b1) = (COUNT.load(Ordering::Relaxed), BYTES.load(Ordering::Relaxed));
            assert_eq!(r.status, GenericStatus::Converged, "{}", f.name);
            let count = c1 - c0;
            println!(
                "{:32} warm {:5} it {:2}: {:6} allocations ({:.1} per SQP iteration), {:.2} MB",
                f.name,
                warm.is_some(),
                r.iterations,
                count,
                count as f64 / r.iterations.max(1) as f64,
                (b1 - b0) as f64 / 1e6
            );
            let it = r.iterations;
            let bound = if it == 0 { 10 } else { 130 + 6 * it + if first { 20 } else { 0 } };
            assert!(count >= 1, "{}: the generic path allocates on every solve", f.name);
            assert!(count <= bound, "{}: {count} allocations in {it} iterations (bound {bound})", f.name);
            if it > 0 {
                assert!(count >= 120, "{}: {count} allocations in {it} iterations", f.name);
            }
            first = false;
        }
    }
}
