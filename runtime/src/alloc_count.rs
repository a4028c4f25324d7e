//! A counting global allocator, for proving in a test (yours or ours) that the solve path
//! allocates nothing after construction.
//!
//! ```ignore
//! #[global_allocator]
//! static ALLOCATOR: mpc_runtime::alloc_count::CountingAllocator = mpc_runtime::alloc_count::CountingAllocator;
//!
//! let before = mpc_runtime::alloc_count::allocations();
//! solver.solve(&params, WarmStart::Previous);
//! assert_eq!(mpc_runtime::alloc_count::allocations() - before, 0);
//! ```
//!
//! It forwards every call to the system allocator and counts allocations and reallocations, and
//! the bytes they leave allocated ([`live_bytes`]), **on the calling thread**, so tests running in parallel (and the test harness's own threads) do not
//! disturb each other. The count is a `const`-initialized thread-local `Cell`, which itself never
//! allocates; after a thread's locals are torn down, its allocations are no longer counted.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
    static LIVE_BYTES: Cell<i64> = const { Cell::new(0) };
}

#[inline]
fn count() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

#[inline]
fn add_bytes(delta: i64) {
    let _ = LIVE_BYTES.try_with(|c| c.set(c.get().wrapping_add(delta)));
}

/// Bytes allocated minus bytes freed so far on the calling thread (0 unless a
/// [`CountingAllocator`] is the global allocator): the difference across a constructor is the
/// heap it left allocated, which is how a test checks `Solver::workspace_bytes`. Memory freed on
/// another thread than the one that allocated it skews both threads' figures.
pub fn live_bytes() -> i64 {
    LIVE_BYTES.try_with(Cell::get).unwrap_or(0)
}

/// Allocations and reallocations made so far on the calling thread (0 unless a
/// [`CountingAllocator`] is the global allocator).
pub fn allocations() -> u64 {
    ALLOCATIONS.try_with(Cell::get).unwrap_or(0)
}

/// The system allocator, counting allocations per thread; install it with `#[global_allocator]`.
#[derive(Debug, Clone, Copy, Default)]
pub struct CountingAllocator;

// SAFETY: every method forwards to the system allocator with the caller's arguments unchanged;
// the only addition is a thread-local counter update, which neither allocates nor unwinds.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        add_bytes(layout.size() as i64);
        // SAFETY: the caller upholds `GlobalAlloc::alloc`'s contract.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        add_bytes(layout.size() as i64);
        // SAFETY: the caller upholds `GlobalAlloc::alloc_zeroed`'s contract.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        add_bytes(-(layout.size() as i64));
        // SAFETY: the caller upholds `GlobalAlloc::dealloc`'s contract.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        add_bytes(new_size as i64 - layout.size() as i64);
        // SAFETY: the caller upholds `GlobalAlloc::realloc`'s contract.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}
