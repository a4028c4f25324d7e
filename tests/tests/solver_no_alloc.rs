//! Zero allocations in `solve` and `shift` after construction, over a 100-step closed loop past
//! static obstacles (retuned between solves) and through the restoration phase, under a counting global allocator; and
//! `Solver::workspace_bytes` is exactly the heap that construction leaves allocated.

#[path = "solver_common.rs"]
mod common;

use common::{put_obstacle, stage_params, straight};
use mpc_generated::{FetchSeed, Panda, Tiago, TiagoWb};
use mpc_runtime::alloc_count::{allocations, live_bytes, CountingAllocator};
use mpc_runtime::solver::{Settings, Solver, Status, WarmStart};
use mpc_runtime::Ocp;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn solve_and_shift_do_not_allocate() {
    let (n, nx) = (FetchSeed::N, FetchSeed::NX);
    let x0 = [0.0, 0.0, 0.0, 0.2, 0.0, 0.5, 0.0, 1.0, 0.0, 0.5, 0.0];
    let mut inst = straight::<FetchSeed>(&x0, 0.6, 0.3);
    put_obstacle::<FetchSeed>(&mut inst, 0, 1.5, 0.35);
    put_obstacle::<FetchSeed>(&mut inst, 1, 3.0, -0.4);
    put_obstacle::<FetchSeed>(&mut inst, 2, 4.5, 0.3);
    let p = stage_params::<FetchSeed>(&inst, 0);
    let mut solver = Solver::<FetchSeed>::new(common::settings::<FetchSeed>()).unwrap();
    let (mut w, mut phi, mut g) = (vec![0.0; FetchSeed::NW], vec![0.0; nx], vec![0.0; FetchSeed::NG]);
    let mut x = x0.to_vec();
    let mut u0 = vec![0.0; FetchSeed::NU];
    let mut statuses = [0usize; 2];
    let before = allocations();
    for step in 0..100 {
        inst.x0.copy_from_slice(&x);
        for k in 0..=n {
            inst.xref[k * nx] = 0.6 * FetchSeed::DT * (step + k) as f64;
        }
        // Retuning between solves allocates nothing either.
        if step % 25 == 10 {
            solver.set_tuning("Q.x", if step % 50 == 10 { 20.0 } else { 10.0 }).unwrap();
            solver.set_tuning("obstacles.d_safe", if step % 50 == 10 { 0.5 } else { 0.45 }).unwrap();
        }
        let warm = if step == 0 { WarmStart::Cold } else { WarmStart::Previous };
        let r = solver.solve(&inst.params(), warm);
        statuses[(r.status == Status::Converged) as usize] += 1;
        u0.copy_from_slice(solver.u0());
        solver.shift();
        w.fill(0.0);
        w[..nx].copy_from_slice(&x);
        w[nx..nx + FetchSeed::NU].copy_from_slice(&u0);
        FetchSeed::stage_values(&w, &p, &mut phi, &mut g);
        x.copy_from_slice(&phi);
    }
    let after = allocations();
    assert_eq!(after - before, 0, "solve/shift allocated {} times", after - before);
    assert_eq!(statuses[0], 0, "every closed-loop solve converges");
    assert!(x[0] > 4.0, "the robot moved past the obstacles: x = {}", x[0]);
    // The counter itself works.
    let v = std::hint::black_box(vec![1u8; 16]);
    assert!(allocations() > after && v.len() == 16);
}

/// The restoration phase, the objective scaling and the multiplier estimate allocate nothing
/// either: hostile solves that go through them (x0 kilometres away from a garbage guess, and the
/// previous solution of a nominal instance), each restored at least once.
#[test]
fn restoration_does_not_allocate() {
    let x0 = [0.0, 0.0, 0.0, 0.2, 0.0, 0.5, 0.0, 1.0, 0.0, 0.5, 0.0];
    let nominal = straight::<FetchSeed>(&x0, 0.5, 0.3);
    let mut far = nominal.clone();
    far.x0[0] = 3.0e4;
    far.x0[1] = -2.0e4;
    let garbage_x: Vec<f64> =
        (0..(FetchSeed::N + 1) * FetchSeed::NX).map(|i| (i as f64).sin() * 1e3).collect();
    let garbage_u: Vec<f64> = (0..FetchSeed::N * FetchSeed::NU).map(|i| (i as f64).cos() * 1e2).collect();
    let mut solver = Solver::<FetchSeed>::new(common::settings::<FetchSeed>()).unwrap();
    let mut reports = Vec::with_capacity(4);
    let before = allocations();
    let guess = mpc_runtime::solver::Guess { x: &garbage_x, u: &garbage_u, slack: &[], sigma: &[], lam: &[] };
    reports.push(solver.solve(&far.params(), WarmStart::Guess(guess)));
    reports.push(solver.solve(&nominal.params(), WarmStart::Cold));
    reports.push(solver.solve(&far.params(), WarmStart::Previous));
    let after = allocations();
    assert_eq!(after - before, 0, "hostile solves allocated {} times", after - before);
    for (i, r) in reports.iter().enumerate() {
        assert_eq!(r.status, Status::Converged, "solve {i}: {r:?}");
    }
    assert!(reports[0].restorations > 0 && reports[2].restorations > 0, "{reports:?}");
    assert!(reports[0].objective_scale < 1.0, "the far start scales the objective: {reports:?}");
}

/// The heap bytes `Solver::new` leaves allocated (counted by the allocator), against what
/// `workspace_bytes` reports.
fn held_by_new<P: Ocp>() -> (i64, usize) {
    let before = live_bytes();
    let solver = Solver::<P>::new(Settings::for_problem::<P>()).expect("the spec's settings");
    let held = live_bytes() - before;
    let reported = solver.workspace_bytes();
    drop(solver);
    assert_eq!(live_bytes(), before, "{}: dropping the solver frees everything it held", P::NAME);
    (held, reported)
}

#[test]
fn workspace_bytes_is_exactly_the_heap_the_solver_holds() {
    for (name, (held, reported)) in [
        ("fetch_seed", held_by_new::<FetchSeed>()),
        ("tiago", held_by_new::<Tiago>()),
        ("tiago_wb", held_by_new::<TiagoWb>()),
        ("panda", held_by_new::<Panda>()),
    ] {
        println!("{name}: workspace {reported} bytes, construction left {held} bytes allocated");
        assert_eq!(held, reported as i64, "{name}");
    }
    // The figures the runtime's docs state (runtime/src/solver/mod.rs, "Memory"): update them
    // together.
    assert_eq!(held_by_new::<FetchSeed>().1, 264_782);
    assert_eq!(held_by_new::<TiagoWb>().1, 473_110);
    // docs/firmware.md's memory table (issue 14): the heap above, and the `Solver` value itself (what
    // a firmware's static holds besides it; the same with and without `std`).
    assert_eq!(held_by_new::<Tiago>().1, 266_974);
    let sizes = [core::mem::size_of::<Solver<FetchSeed>>(), core::mem::size_of::<Solver<Tiago>>()];
    println!("size_of::<Solver<_>>(): fetch_seed {} bytes, tiago {} bytes", sizes[0], sizes[1]);
    assert_eq!(sizes, [3640, 3640]);
}
