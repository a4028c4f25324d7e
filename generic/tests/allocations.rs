//! Measures (does not assert) the heap allocations of one solve, with a counting allocator.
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
fn reports_allocations_per_solve() {
    let problem = common::load("fetch_seed.yaml");
    let mut solver = GenericSolver::new(&problem);
    for f in common::fixtures().iter().take(8) {
        let x0 = common::flat(&f.instance["x0"]);
        let xref = common::flat(&f.instance["xref"]);
        let obs = common::flat(&f.instance["obstacles"]);
        for warm in [None, Some(WarmStart::Previous)] {
            let (c0, b0) = (COUNT.load(Ordering::Relaxed), BYTES.load(Ordering::Relaxed));
            let r = solver.solve(&x0, &xref, &obs, warm);
            let (c1, b1) = (COUNT.load(Ordering::Relaxed), BYTES.load(Ordering::Relaxed));
            assert_eq!(r.status, GenericStatus::Converged, "{}", f.name);
            println!(
                "{:32} warm {:5} it {:2}: {:6} allocations ({:.1} per SQP iteration), {:.2} MB",
                f.name,
                warm.is_some(),
                r.iterations,
                c1 - c0,
                (c1 - c0) as f64 / r.iterations.max(1) as f64,
                (b1 - b0) as f64 / 1e6
            );
        }
    }
}
