//! The heap allocations of one generic solve, counted by `mpc_runtime::alloc_count` (per thread),
//! for both configurations, on the first eight cross-check fixtures, each solved cold and then
//! warm-started from its own solution (`WarmStart::Previous`, already converged: no SQP
//! iteration), one after the other on one solver per configuration.
//!
//! Measured (clarabel 0.11.1, the version of `Cargo.lock`): every QP solve allocates once, inside
//! Clarabel's `solve` (counted around the call), and a Clarabel set-up allocates 113 times (133
//! on the first set-up of the process).
//! - [`GenericConfig::Baseline`] sets a Clarabel solver up at every solve that iterates: 114 to
//!   129 allocations for 1 to 16 SQP iterations (140 on the very first solve), 0 for a warm start
//!   that is already converged.
//! - [`GenericConfig::Tuned`] keeps one Clarabel solver for all solves: after the first solve,
//!   one allocation per QP (1 to 16), none of its own.
//!
//! The bounds: a set-up costs 113 to 123 allocations (113 to 143 for the first: a margin of 10
//! for another allocator or libstd), each QP at most one more; a tuned solve after the first
//! allocates at most once per QP and never sets Clarabel up again.

mod common;

use mpc_generic::{GenericConfig, GenericSolver, GenericStatus, WarmStart};
use mpc_runtime::alloc_count::allocations;

#[global_allocator]
static ALLOCATOR: mpc_runtime::alloc_count::CountingAllocator = mpc_runtime::alloc_count::CountingAllocator;

/// Allocations per solve: `(fixture, warm, QP solves, Clarabel set-ups, allocations)`.
fn measure(config: GenericConfig) -> Vec<(String, bool, usize, usize, u64)> {
    let problem = common::load("fetch_seed.yaml");
    let mut solver = GenericSolver::new(&problem);
    solver.settings.config = config;
    let mut rows = Vec::new();
    for f in common::fixtures().iter().take(8) {
        let x0 = common::flat(&f.instance["x0"]);
        let xref = common::flat(&f.instance["xref"]);
        let obs = common::flat(&f.instance["obstacles"]);
        for warm in [None, Some(WarmStart::Previous)] {
            let before = allocations();
            let r = solver.solve(&x0, &xref, &obs, warm);
            let count = allocations() - before;
            assert_eq!(r.status, GenericStatus::Converged, "{config:?} {}", f.name);
            println!(
                "{config:?} {:32} warm {:5} it {:2} QPs {:2} set-ups {}: {count} allocations",
                f.name,
                warm.is_some(),
                r.iterations,
                r.qp_solves,
                r.qp_setups
            );
            rows.push((f.name.clone(), warm.is_some(), r.qp_solves, r.qp_setups, count));
        }
    }
    rows
}

#[test]
fn baseline_allocates_a_clarabel_solver_per_solve() {
    let rows = measure(GenericConfig::Baseline);
    for (i, (name, warm, qps, setups, count)) in rows.into_iter().enumerate() {
        if qps == 0 {
            assert_eq!(setups, 0, "{name}");
            assert_eq!(count, 0, "{name} (warm {warm}): a converged start allocates nothing");
            continue;
        }
        assert_eq!(setups, 1, "{name}: one Clarabel set-up per solve");
        let setup = if i == 0 { 113..=143 } else { 113..=123 };
        let rest = count.checked_sub(qps as u64).unwrap_or_else(|| panic!("{name}: {count} < {qps}"));
        assert!(setup.contains(&rest), "{name}: {count} allocations for a set-up and {qps} QPs");
    }
}

#[test]
fn tuned_allocates_only_inside_clarabel_after_its_first_solve() {
    let rows = measure(GenericConfig::Tuned);
    let iterated = rows.iter().filter(|r| r.2 > 0).count();
    assert!(iterated >= 8, "the cold solves iterate ({iterated})");
    for (i, (name, warm, qps, setups, count)) in rows.into_iter().enumerate() {
        if i == 0 {
            assert_eq!(setups, 1, "{name}: the first solve sets Clarabel up");
            assert!(
                (113..=143).contains(&(count - qps as u64)),
                "{name}: {count} allocations on the first solve"
            );
        } else {
            assert_eq!(setups, 0, "{name} (warm {warm}): the solver is reused");
            assert!(count <= qps as u64, "{name} (warm {warm}): {count} allocations for {qps} QPs");
        }
    }
}
