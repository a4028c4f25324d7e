//! The typed API beside the flat slices (docs/firmware.md): the generated `Input` flattens into
//! exactly the slices one writes by hand, solving through it gives the flat API's solution bit
//! for bit, the solution's per-stage accessors cut the flat vectors where they should, the
//! `Duration` conversions saturate instead of panicking, and the typed cycle allocates nothing.

use std::time::Duration;

use mpc_generated::{fetch_seed, panda, tiago_wb, FetchSeed, TiagoWb};
use mpc_runtime::alloc_count::{allocations, CountingAllocator};
use mpc_runtime::perception::PAD_DISTANCE;
use mpc_runtime::solver::{duration_from_secs, Params, Report, Settings, Solution, Solver, WarmStart};
use mpc_runtime::Ocp;
use mpc_tests::variants::fixed_arm;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// A value per position that no other position has: `base + stage * 1e3 + index`.
fn tag(base: f64, stage: usize, index: usize) -> f64 {
    base + stage as f64 * 1e3 + index as f64
}

/// Fills an `Input` of module `$m` with distinct values and checks `params()` against slices
/// flattened by hand with the layout of `Params`' documentation.
macro_rules! check_flattening {
    ($m:ident) => {{
        use $m as m;
        let mut input = m::Input::at([0.0; m::NX]);
        input.x0 = std::array::from_fn(|i| tag(0.5, 0, i));
        for (k, r) in input.reference.iter_mut().enumerate() {
            *r = std::array::from_fn(|i| tag(1e6, k, i));
        }
        for (k, t) in input.targets.iter_mut().enumerate() {
            *t = std::array::from_fn(|c| tag(2e6, k, c));
        }
        for (j, slot) in input.obstacles.iter_mut().enumerate() {
            for (k, o) in slot.iter_mut().enumerate() {
                *o = std::array::from_fn(|d| tag(3e6 + j as f64 * 1e5, k, d));
            }
        }
        let (n, nx, nobs, dim) = (m::N, m::NX, m::NOBS, m::OBS_DIM);
        let x0: Vec<f64> = (0..nx).map(|i| tag(0.5, 0, i)).collect();
        let mut xref = vec![0.0; (n + 1) * nx];
        let mut targets = vec![0.0; (n + 1) * m::NT];
        let mut obstacles = vec![0.0; nobs * (n + 1) * dim];
        for k in 0..=n {
            for i in 0..nx {
                xref[k * nx + i] = tag(1e6, k, i);
            }
            for j in 0..nobs {
                for d in 0..dim {
                    obstacles[(j * (n + 1) + k) * dim + d] = tag(3e6 + j as f64 * 1e5, k, d);
                }
            }
        }
        let floats = nx * (n + 2) + 7 * m::NTARGET_ROWS + dim * nobs * (n + 1);
        assert_eq!(std::mem::size_of::<m::Input>(), 8 * floats, "{}: Input's size", stringify!($m));
        // Stage-major rows of 7 (none when NT = 0).
        for (f, t) in targets.iter_mut().enumerate() {
            *t = tag(2e6, f / 7, f % 7);
        }
        let p = input.params();
        assert_eq!(p.x0, &x0[..], "{}: x0", stringify!($m));
        assert_eq!(p.xref, &xref[..], "{}: xref", stringify!($m));
        assert_eq!(p.targets, &targets[..], "{}: targets", stringify!($m));
        assert_eq!(p.obstacles, &obstacles[..], "{}: obstacles", stringify!($m));
        (p.xref.len(), p.targets.len(), p.obstacles.len())
    }};
}

#[test]
fn input_params_are_the_hand_flattened_slices() {
    let sizes = [
        ("tiago_wb", check_flattening!(tiago_wb)),
        ("fetch_seed", check_flattening!(fetch_seed)),
        ("fixed_arm", check_flattening!(fixed_arm)),
    ];
    println!("(xref, targets, obstacles) lengths: {sizes:?}");
    assert_eq!(std::mem::size_of::<tiago_wb::Input>(), 8_152, "docs/firmware.md's figure");
    // The zero-sized dimensions: fetch_seed has no end-effector task, fixed_arm neither a task
    // nor obstacles.
    assert_eq!((sizes[0].1).1, (tiago_wb::N + 1) * 7, "tiago_wb has a target per stage");
    assert_eq!((sizes[1].1).1, 0);
    assert_eq!(((sizes[2].1).1, (sizes[2].1).2), (0, 0));
}

#[test]
fn input_at_holds_still_with_the_pipelines_padding() {
    let mut x0 = [0.0; tiago_wb::NX];
    x0[..4].copy_from_slice(&[1.5, -0.25, 0.7, 0.2]);
    let mut input = tiago_wb::Input::at(x0);
    let pad = [1.5 + PAD_DISTANCE, -0.25, 0.0];
    assert_eq!(tiago_wb::Input::padding(&x0), pad);
    assert!(input.reference.iter().all(|r| *r == x0));
    assert!(input.targets.iter().all(|t| *t == tiago_wb::fk::end_effector(&x0)));
    assert!(input.obstacles.iter().flatten().all(|o| *o == pad));

    // Points fill the slots in order, on every stage; the rest is padding at the current x0.
    input.x0[0] = 2.0;
    let points = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]];
    assert_eq!(input.set_obstacles(&points), 2);
    let pad = [2.0 + PAD_DISTANCE, -0.25, 0.0];
    for (j, slot) in input.obstacles.iter().enumerate() {
        let want = points.get(j).copied().unwrap_or(pad);
        assert!(slot.iter().all(|o| *o == want), "slot {j}: {slot:?}");
    }
    // More points than slots: the first NOBS are taken.
    let many: Vec<[f64; 3]> = (0..15).map(|j| [j as f64, 0.0, 1.0]).collect();
    assert_eq!(input.set_obstacles(&many), tiago_wb::NOBS);
    assert_eq!(input.obstacles[tiago_wb::NOBS - 1][tiago_wb::N], many[tiago_wb::NOBS - 1]);

    let pose = [1.0, 0.5, 0.8, 0.0, 1.0, 0.0, 0.0];
    input.set_target(pose);
    assert!(input.targets.iter().all(|t| *t == pose));
    input.set_reference(x0);
    assert!(input.reference.iter().all(|r| *r == x0));

    // A planar spec pads in the plane, a fixed base from the origin.
    let f = fetch_seed::Input::at([3.0; fetch_seed::NX]);
    assert!(f.obstacles.iter().flatten().all(|o| *o == [3.0 + PAD_DISTANCE, 3.0]));
    assert_eq!(panda::Input::padding(&[0.3; panda::NX]), [PAD_DISTANCE, 0.0, 0.0]);
}

/// The whole-body reach of `mpc_tests::wholebody` for a few cycles, once through hand-flattened
/// slices and once through the typed input, on two solvers without a clock (so the reports hold
/// no time): every report and every solution is the same, bit for bit.
#[test]
fn solving_through_the_typed_input_is_bit_identical_to_the_flat_api() {
    use mpc_tests::wholebody::{TARGET_QUATERNION, TIAGO_ARM, WORLD};
    let (n, nx) = (TiagoWb::N, TiagoWb::NX);
    let settings = Settings::for_problem::<TiagoWb>();
    let mut flat = Solver::<TiagoWb>::new(settings).unwrap().with_clock(None);
    let mut typed = Solver::<TiagoWb>::new(settings).unwrap().with_clock(None);
    let mut x = [0.0; tiago_wb::NX];
    x[3..].copy_from_slice(&TIAGO_ARM);
    let mut target = [0.0; 7];
    target[..3].copy_from_slice(&[2.3, 0.75, 0.9]);
    target[3..].copy_from_slice(&TARGET_QUATERNION);
    let points = &WORLD[..6];
    let mut input = tiago_wb::Input::at(x);
    let (mut xref, mut targets) = (vec![0.0; (n + 1) * nx], vec![0.0; (n + 1) * 7]);
    let mut obstacles = vec![0.0; TiagoWb::NOBS * (n + 1) * 3];
    let mut iterations = 0;
    for cycle in 0..12 {
        // Flat, by hand.
        for k in 0..=n {
            xref[k * nx..(k + 1) * nx].copy_from_slice(&x);
            xref[k * nx] = 0.03 * (cycle + k) as f64;
            targets[k * 7..(k + 1) * 7].copy_from_slice(&target);
            for j in 0..TiagoWb::NOBS {
                let o = points.get(j).copied().unwrap_or([x[0] + PAD_DISTANCE, x[1], 0.0]);
                obstacles[(j * (n + 1) + k) * 3..][..3].copy_from_slice(&o);
            }
        }
        let params = Params { x0: &x, xref: &xref, obstacles: &obstacles, targets: &targets };
        // Typed.
        input.x0 = x;
        for (k, r) in input.reference.iter_mut().enumerate() {
            *r = x;
            r[0] = 0.03 * (cycle + k) as f64;
        }
        input.set_target(target);
        input.set_obstacles(points);

        let warm = if cycle == 0 { WarmStart::Cold } else { WarmStart::Previous };
        let (a, b) = (flat.solve(&params, warm), input.solve(&mut typed, warm));
        assert_eq!(a.status, mpc_runtime::Status::Converged, "cycle {cycle}");
        assert_same_report(&a, &b, cycle);
        assert_same_solution(flat.solution(), typed.solution(), cycle);
        iterations += a.iterations;
        euler_step(&mut x, tiago_wb::u0(&typed));
        flat.shift();
        typed.shift();
    }
    println!("12 cycles, {iterations} Newton steps in all, identical");
}

/// TIAGo's model (a differential base, joints integrating their velocities): one Euler step.
fn euler_step(x: &mut [f64; tiago_wb::NX], u: &[f64; tiago_wb::NU]) {
    let dt = TiagoWb::DT;
    x[0] += dt * u[0] * x[2].cos();
    x[1] += dt * u[0] * x[2].sin();
    x[2] += dt * u[1];
    for i in 3..tiago_wb::NX {
        x[i] += dt * u[i - 1];
    }
}

fn assert_same_report(a: &Report, b: &Report, cycle: usize) {
    assert_eq!(
        (a.status, a.iterations, a.x0_outside, a.restorations),
        (b.status, b.iterations, b.x0_outside, b.restorations)
    );
    for (what, u, v) in [
        ("objective", a.objective, b.objective),
        ("mu", a.mu, b.mu),
        ("kkt", a.kkt.max(), b.kkt.max()),
        ("solve_time", a.solve_time, b.solve_time),
    ] {
        assert_eq!(u.to_bits(), v.to_bits(), "cycle {cycle}: {what} {u} vs {v}");
    }
}

fn assert_same_solution(a: &Solution, b: &Solution, cycle: usize) {
    for (what, u, v) in [
        ("x", &a.x, &b.x),
        ("u", &a.u, &b.u),
        ("slack", &a.slack, &b.slack),
        ("lam", &a.lam, &b.lam),
        ("y", &a.y, &b.y),
    ] {
        let bits = |w: &[f64]| w.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(u), bits(v), "cycle {cycle}: {what}");
    }
}

/// One converged solve of the seed's problem and of TIAGo's whole-body problem: the stage
/// accessors, runtime and typed, against the flat vectors.
#[test]
fn the_solution_accessors_cut_the_flat_vectors_into_stages() {
    let mut solver = Solver::<TiagoWb>::new(Settings::for_problem::<TiagoWb>()).unwrap();
    let mut x0 = [0.0; tiago_wb::NX];
    x0[3..].copy_from_slice(&mpc_tests::wholebody::TIAGO_ARM);
    let mut input = tiago_wb::Input::at(x0);
    input.set_target([0.9, 0.3, 0.8, 0.0, 1.0, 0.0, 0.0]);
    input.set_obstacles(&[[0.6, 0.5, 0.7]]);
    let r = input.solve(&mut solver, WarmStart::Cold);
    assert_eq!(r.status, mpc_runtime::Status::Converged);
    let (n, nx, nu) = (TiagoWb::N, TiagoWb::NX, TiagoWb::NU);
    let sol = solver.solution();
    assert_eq!(sol.states().len(), n + 1);
    assert_eq!(sol.controls().len(), n);
    for k in 0..=n {
        let want = &sol.x[k * nx..(k + 1) * nx];
        assert_eq!(sol.state(k), Some(want));
        assert_eq!(tiago_wb::state_at(sol, k).map(|s| &s[..]), Some(want));
        let spheres = tiago_wb::fk::sphere_points_at(sol, k).unwrap();
        let mut flat = [0.0; 3 * tiago_wb::fk::NSPHERE];
        tiago_wb::fk::sphere_centers(tiago_wb::state_at(sol, k).unwrap(), &mut flat);
        assert_eq!(spheres.as_flattened(), &flat[..], "stage {k}");
    }
    for k in 0..n {
        let want = &sol.u[k * nu..(k + 1) * nu];
        assert_eq!(sol.control(k), Some(want));
        assert_eq!(tiago_wb::control_at(sol, k).map(|u| &u[..]), Some(want));
    }
    assert_eq!(sol.state(0), Some(&x0[..]), "stage 0 is x0");
    assert_eq!(&tiago_wb::u0(&solver)[..], solver.u0());
    assert_eq!(sol.control(0), Some(solver.u0()));
    for past in [n + 1, n + 7, usize::MAX] {
        assert_eq!(sol.state(past), None);
        assert!(
            tiago_wb::state_at(sol, past).is_none() && tiago_wb::fk::sphere_points_at(sol, past).is_none()
        );
    }
    for past in [n, usize::MAX] {
        assert_eq!(sol.control(past), None);
        assert!(tiago_wb::control_at(sol, past).is_none());
    }

    // The planar seed: widths NX = 11 and NU = 10.
    let mut seed = Solver::<FetchSeed>::new(Settings::for_problem::<FetchSeed>()).unwrap();
    let input = fetch_seed::Input::at([0.0, 0.0, 0.0, 0.2, 0.0, 0.5, 0.0, 1.0, 0.0, 0.5, 0.0]);
    input.solve(&mut seed, WarmStart::Cold);
    let sol = seed.solution();
    assert!(
        sol.states().all(|s| s.len() == FetchSeed::NX) && sol.controls().all(|u| u.len() == FetchSeed::NU)
    );
    assert_eq!(sol.states().flatten().count(), sol.x.len());
    assert_eq!(sol.controls().last(), Some(&sol.u[(FetchSeed::N - 1) * FetchSeed::NU..]));
}

#[test]
fn times_as_durations_saturate_and_round_trip() {
    let s = Settings::for_problem::<TiagoWb>();
    assert_eq!(s.time_limit, 0.05, "tiago_wb.yaml's solver.time_limit");
    assert_eq!(s.time_limit_duration(), Duration::from_millis(50));
    for d in
        [Duration::from_millis(20), Duration::from_micros(1500), Duration::from_secs(3600), Duration::MAX]
    {
        let t = s.with_time_limit(d);
        assert_eq!(t.time_limit, d.as_secs_f64());
        assert_eq!(t.time_limit_duration(), d, "{d:?} round trip");
        assert!(t.validate().is_ok());
    }
    assert!(s.with_time_limit(Duration::ZERO).validate().is_err(), "a zero limit is invalid");
    let mut t = s;
    t.time_limit = f64::INFINITY; // no limit, as the simulator sets it
    assert_eq!(t.time_limit_duration(), Duration::MAX);
    t.time_limit = f64::NAN;
    assert_eq!(t.time_limit_duration(), Duration::ZERO);

    // A report's time, from a solve and from a clock that ran backwards.
    let mut solver = Solver::<FetchSeed>::new(Settings::for_problem::<FetchSeed>()).unwrap();
    let mut r = fetch_seed::Input::at([0.0; fetch_seed::NX]).solve(&mut solver, WarmStart::Cold);
    assert_eq!(r.solve_duration(), duration_from_secs(r.solve_time));
    assert!(
        r.solve_duration() > Duration::ZERO && r.solve_duration().as_secs_f64() <= r.solve_time * 1.000_001
    );
    for (secs, want) in [(-1.0, Duration::ZERO), (f64::NAN, Duration::ZERO), (1e30, Duration::MAX)] {
        r.solve_time = secs;
        assert_eq!(r.solve_duration(), want, "{secs}");
    }
}

/// A firmware cycle on the typed API (fill the input, solve, read the command and the plan,
/// shift) allocates nothing, as the flat one (`solver_no_alloc.rs`).
#[test]
fn the_typed_cycle_allocates_nothing() {
    use mpc_tests::wholebody::{TIAGO_ARM, WORLD};
    let mut solver = Solver::<TiagoWb>::new(Settings::for_problem::<TiagoWb>()).unwrap();
    let mut x = [0.0; tiago_wb::NX];
    x[3..].copy_from_slice(&TIAGO_ARM);
    let mut input = tiago_wb::Input::at(x);
    let mut nearest = [0.0f64; 2];
    let before = allocations();
    for cycle in 0..30 {
        input.x0 = x;
        for (k, r) in input.reference.iter_mut().enumerate() {
            r[0] = 0.03 * (cycle + k) as f64;
        }
        input.set_target([2.3, 0.75, 0.9, 0.0, 1.0, 0.0, 0.0]);
        input.set_obstacles(&WORLD[..4]);
        let warm = if cycle == 0 { WarmStart::Cold } else { WarmStart::Previous };
        let r = input.solve(&mut solver, warm);
        assert!(r.solve_duration() >= Duration::ZERO);
        let u = *tiago_wb::u0(&solver);
        let plan = solver.solution();
        nearest[0] = tiago_wb::state_at(plan, tiago_wb::N).map_or(0.0, |s| s[0]);
        nearest[1] = tiago_wb::fk::sphere_points_at(plan, 1).map_or(0.0, |c| c[0][2]);
        euler_step(&mut x, &u);
        solver.shift();
    }
    let after = allocations();
    assert_eq!(after - before, 0, "the typed cycle allocated {} times", after - before);
    assert!(nearest[0] > 0.5, "the plan moves: its end at x = {}", nearest[0]);
    // The counter itself works.
    let v = std::hint::black_box(vec![1u8; 16]);
    assert!(allocations() > after && v.len() == 16);
}
