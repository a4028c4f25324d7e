//! The solver on the coupled whole-body problems (TIAGo with its URDF's forward kinematics, an
//! end-effector target and arm spheres; a fixed-base Panda): the stage is one coupled component
//! (base and arm share the end-effector cost and the sphere CBFs), cross-checked against the
//! generic solver (Clarabel SQP over the interpreted graphs) and run as a closed loop with zero
//! allocations.

use mpc_generated::{Hsrb, Panda, Stretch, TiagoWb};
use mpc_generic::{GenericSolver, GenericStatus};
use mpc_runtime::alloc_count::CountingAllocator;
use mpc_runtime::solver::{Settings, Solver, Status, WarmStart};
use mpc_runtime::Ocp;

#[path = "solver_common.rs"]
mod common;

use common::{max_abs_diff, rel_diff, Instance};
use mpc_tests::wholebody::{reach_loop, SECOND_TARGET_STEP, TIAGO_ARM, TIAGO_WB};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// TIAGo driving along +x at `speed` while its grasp frame goes for a point `side` m to the left
/// of the path at table height, with a row of table-edge points under it and a box near the path.
fn tiago_instance(case: usize, speed: f64, side: f64, t0: f64) -> (String, Instance) {
    let (n, nx, d) = (TiagoWb::N, TiagoWb::NX, TiagoWb::OBS_DIM);
    let mut x0 = vec![0.0; nx];
    x0[3..].copy_from_slice(&TIAGO_ARM);
    x0[0] = speed * t0;
    let mut xref = vec![0.0; (n + 1) * nx];
    for k in 0..=n {
        let r = &mut xref[k * nx..(k + 1) * nx];
        r.copy_from_slice(&x0);
        r[0] = x0[0] + speed * TiagoWb::DT * k as f64;
    }
    // The target: ahead and to the side, gripper pointing down (180 deg about x).
    let goal = [x0[0] + 1.2, side, 0.85];
    let mut targets = Vec::with_capacity((n + 1) * 7);
    for _ in 0..=n {
        targets.extend_from_slice(&[goal[0], goal[1], goal[2], 0.0, 1.0, 0.0, 0.0]);
    }
    // Table edge below the target (z = 0.75), a box near the path, the rest far away.
    let mut obstacles = vec![0.0; TiagoWb::NOBS * (n + 1) * d];
    for j in 0..TiagoWb::NOBS {
        let p = match j {
            0..=5 => [goal[0] - 0.5 + 0.2 * j as f64, side - 0.25, 0.75],
            6 => [x0[0] + 1.0, -0.45, 0.3],
            _ => [100.0 + j as f64, 100.0, 0.0],
        };
        for k in 0..=n {
            obstacles[(j * (n + 1) + k) * d..][..d].copy_from_slice(&p);
        }
    }
    (format!("tiago_wb case {case}"), Instance { x0, xref, obstacles, targets })
}

/// Panda reaching for a point above a table edge.
fn panda_instance(case: usize, goal: [f64; 3]) -> (String, Instance) {
    let (n, nx, d) = (Panda::N, Panda::NX, Panda::OBS_DIM);
    let x0 = vec![0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8];
    let xref: Vec<f64> = x0.iter().copied().cycle().take((n + 1) * nx).collect();
    let mut targets = Vec::new();
    for _ in 0..=n {
        targets.extend_from_slice(&[goal[0], goal[1], goal[2], 0.0, 1.0, 0.0, 0.0]);
    }
    let mut obstacles = vec![0.0; Panda::NOBS * (n + 1) * d];
    for j in 0..Panda::NOBS {
        let p = if j < 4 {
            [goal[0] - 0.15 + 0.1 * j as f64, goal[1], goal[2] - 0.12]
        } else {
            [100.0, 100.0, 0.0]
        };
        for k in 0..=n {
            obstacles[(j * (n + 1) + k) * d..][..d].copy_from_slice(&p);
        }
    }
    (format!("panda case {case}"), Instance { x0, xref, obstacles, targets })
}

fn crosscheck<P: Ocp>(spec: &str, instances: &[(String, Instance)]) {
    let mut settings = Settings::for_problem::<P>();
    settings.tolerance = 1e-9;
    settings.acceptable_tolerance = 1e-7;
    settings.max_iterations = 300;
    settings.time_limit = 1e6;
    let mut generated = Solver::<P>::new(settings).expect("settings");
    let mut generic = GenericSolver::from_spec(spec).unwrap_or_else(|r| panic!("{r}"));
    generic.settings.tolerance = 1e-9;
    generic.settings.max_iterations = 300;
    for (name, inst) in instances {
        let r = generated.solve(&inst.params(), WarmStart::Cold);
        assert_eq!(
            r.status,
            Status::Converged,
            "{}: generated {:?} after {} iterations",
            name,
            r.status,
            r.iterations
        );
        assert!(generic.set_targets(&inst.targets), "{}: targets", name);
        // Whole-body problems have several local optima: the generic solver starts from the
        // generated solver's solution and must stay there (a KKT point of the same NLP for an
        // independent implementation of its derivatives and its optimality test).
        let sol = generated.solution().clone();
        let guess =
            mpc_generic::Guess { x: &sol.x, u: &sol.u, slacks: &sol.slack, sigma: &sol.sigma, duals: &[] };
        let g =
            generic.solve(&inst.x0, &inst.xref, &inst.obstacles, Some(mpc_generic::WarmStart::Guess(guess)));
        assert_eq!(g.status, GenericStatus::Converged, "{}: generic {:?}", name, g.status);
        let dj = rel_diff(r.objective, g.objective);
        let (du, dx) = (max_abs_diff(&sol.u, generic.u()), max_abs_diff(&sol.x, generic.x()));
        let active = generated.solution().sigma.iter().filter(|&&s| s > 1e-6).count();
        println!(
            "{}: J {:.10} vs {:.10} (rel {dj:.1e}), |dX| {dx:.1e}, |dU| {du:.1e}, {} / {} iterations, {active} CBF slacks > 1e-6",
            name, r.objective, g.objective, r.iterations, g.iterations
        );
        assert!(dj <= 1e-6, "{}: objectives differ by {dj:e}", name);
        assert!(du <= 1e-5 && dx <= 1e-5, "{}: U differs by {du:e}, X by {dx:e}", name);
        let cold = generic.solve(&inst.x0, &inst.xref, &inst.obstacles, None);
        println!(
            "{}: generic from a cold start: {:?}, J {:.6} ({} iterations)",
            name, cold.status, cold.objective, cold.iterations
        );
    }
}

#[test]
fn tiago_whole_body_matches_the_generic_solver() {
    let instances: Vec<(String, Instance)> =
        [(0.0, 0.6, 0.0), (0.3, 0.8, 0.0), (0.3, -0.7, 1.0), (0.0, 1.0, 2.0)]
            .iter()
            .enumerate()
            .map(|(i, &(speed, side, t0))| tiago_instance(i, speed, side, t0))
            .collect();
    crosscheck::<TiagoWb>("../generated/specs/tiago_wb.yaml", &instances);
}

#[test]
fn panda_matches_the_generic_solver() {
    let instances: Vec<(String, Instance)> = [[0.5, 0.2, 0.4], [0.4, -0.3, 0.3], [0.6, 0.0, 0.5]]
        .iter()
        .enumerate()
        .map(|(i, &g)| panda_instance(i, g))
        .collect();
    crosscheck::<Panda>("../generated/specs/panda.yaml", &instances);
}

/// A mobile manipulator `P` at `x0` (base at the origin) reaching for `goal` ahead, the base's
/// reference moving `advance` m along +x over the horizon, three obstacle points beside the path
/// at `wall_y` (base height), one under the goal and the rest far away.
fn mobile_instance<P: Ocp>(
    name: String,
    x0: &[f64],
    advance: f64,
    goal: [f64; 3],
    wall_y: f64,
) -> (String, Instance) {
    let (n, nx, d) = (P::N, P::NX, P::OBS_DIM);
    let mut xref = Vec::with_capacity((n + 1) * nx);
    for k in 0..=n {
        let mut r = x0.to_vec();
        r[0] += advance * k as f64 / n as f64;
        xref.extend_from_slice(&r);
    }
    let mut targets = Vec::new();
    for _ in 0..=n {
        targets.extend_from_slice(&[goal[0], goal[1], goal[2], 1.0, 0.0, 0.0, 0.0]);
    }
    let mut obstacles = vec![0.0; P::NOBS * (n + 1) * d];
    for j in 0..P::NOBS {
        let p = match j {
            0..=2 => [0.3 + 0.3 * j as f64, wall_y, 0.2],
            3 => [goal[0], goal[1], goal[2] - 0.2],
            _ => [100.0 + j as f64, 100.0, 0.0],
        };
        for k in 0..=n {
            obstacles[(j * (n + 1) + k) * d..][..d].copy_from_slice(&p[..d]);
        }
    }
    (name, Instance { x0: x0.to_vec(), xref, obstacles, targets })
}

/// Stretch: its arm is one DOF (`joint_arm_l3`, the four segments coupled), reaching sideways
/// (Stretch's arm points to the base's -y side) while the base drives.
#[test]
fn stretch_matches_the_generic_solver() {
    let x0 = [0.0, 0.0, 0.0, 0.6, 0.02, 0.0, 0.0, 0.0];
    let instances: Vec<(String, Instance)> =
        [([0.4, -0.5, 0.8], 0.3, 0.45), ([0.8, -0.6, 0.6], 0.6, 0.5), ([0.2, -0.4, 1.0], 0.0, -0.9)]
            .iter()
            .enumerate()
            .map(|(i, &(goal, advance, wall))| {
                mobile_instance::<Stretch>(format!("stretch case {i}"), &x0, advance, goal, wall)
            })
            .collect();
    crosscheck::<Stretch>("../generated/specs/stretch.yaml", &instances);
}

/// HSR-B: the omnidirectional base with its per-axis limits and its speed-norm limit, the hand
/// reaching ahead; in case 3 diagonally and far, so that the norm limit (in the generic solver a
/// row `(vx^2 + vy^2 - V^2) / (2 V) <= 0` of its SQP, with its curvature) is active on every stage (`speed_norm.rs` checks that it is).
#[test]
fn hsrb_matches_the_generic_solver() {
    let x0 = [0.0, 0.0, 0.0, 0.1, -0.5, 0.0, -1.0, 0.0];
    let instances: Vec<(String, Instance)> = [
        ([0.8, 0.3, 0.7], 0.5, 0.5),
        ([0.6, -0.4, 0.5], 0.3, -0.55),
        ([1.0, 0.0, 0.9], 0.8, 0.6),
        ([1.3, 0.8, 0.7], 0.0, -0.5),
    ]
    .iter()
    .enumerate()
    .map(|(i, &(goal, advance, wall))| {
        mobile_instance::<Hsrb>(format!("hsrb case {i}"), &x0, advance, goal, wall)
    })
    .collect();
    crosscheck::<Hsrb>("../generated/specs/hsrb.yaml", &instances);
}

/// The whole-body closed loop of the benchmark (`mpc_tests::wholebody`: 150 warm-started steps
/// past a box and a shelf board to a target above a table, then a second target): every solve
/// converges, `solve` + `shift` allocate nothing, no body touches a point, and the grasp frame
/// ends on the target.
#[test]
fn tiago_closed_loop_reaches_without_allocating() {
    let mut settings = Settings::for_problem::<TiagoWb>();
    settings.time_limit = 60.0;
    let rec = reach_loop::<TiagoWb>(&TIAGO_WB, 150, settings);
    let not_converged = rec.statuses.iter().filter(|s| **s != Status::Converged).count();
    let mut it = rec.iterations.clone();
    it.sort_unstable();
    let err = rec.ee_error[rec.ee_error.len() - 1];
    let before_switch = rec.ee_error[SECOND_TARGET_STEP - 1];
    let clearance = rec.clearance.iter().copied().fold(f64::INFINITY, f64::min);
    println!(
        "closed loop: end-effector error {before_switch:.4} m at step {} and {err:.4} m at the end, smallest clearance {clearance:.3} m, Newton steps median {} max {}, {not_converged} not converged, {} allocations",
        SECOND_TARGET_STEP - 1,
        it[it.len() / 2],
        it[it.len() - 1],
        rec.allocations
    );
    assert_eq!(rec.allocations, 0, "solve/shift allocated {} times", rec.allocations);
    assert_eq!(not_converged, 0, "every closed-loop solve converges");
    assert!(clearance > 0.0, "no sphere or base point touches an obstacle point: {clearance} m");
    assert!(
        before_switch < 0.03 && err < 0.03,
        "the gripper reaches both targets: {before_switch} m, {err} m"
    );
}
