//! A measured state outside its position bounds (sensor noise, a joint pushed by hand): TIAGo
//! (`tiago.yaml`, position bounds on the torso and the arm) with one joint 0.05 past a limit, on
//! either side, for every bounded joint. The solver relaxes that state's bounds on the first
//! stages to what its velocity limit recovers (`Report::x0_outside` says so), the first solve
//! converges with a command that drives the joint back at nearly its limit, and a 20-step
//! closed loop brings it inside, converging at every step. (The time of the first solve is in
//! the closed-loop bench: timing lives in benchmarks.)

use mpc_generated::Tiago;
use mpc_runtime::solver::{Params, Settings, Solver, Status, WarmStart};
use mpc_runtime::Ocp;

/// Joints away from their limits (mid-range), the reference at mid-range, no obstacles near.
fn x0_with(j: usize, past: f64) -> Vec<f64> {
    let nx = Tiago::NX;
    let mut x0 = vec![0.0; nx];
    for i in 3..nx {
        x0[i] = 0.5 * (Tiago::W_LOWER[i] + Tiago::W_UPPER[i]);
    }
    x0[j] = if past < 0.0 { Tiago::W_LOWER[j] + past } else { Tiago::W_UPPER[j] + past };
    x0
}

#[test]
fn a_joint_past_its_limit_is_driven_back() {
    let (n, nx, dt) = (Tiago::N, Tiago::NX, Tiago::DT);
    let obstacles = vec![100.0; Tiago::NOBS * (n + 1) * 2];
    let mut settings = Settings::for_problem::<Tiago>();
    settings.time_limit = 60.0; // a loaded machine must not turn this into a time-out
    let mut cases = 0;
    for j in 3..nx {
        for past in [-0.05, 0.05] {
            let mut x = x0_with(j, past);
            let mid = 0.5 * (Tiago::W_LOWER[j] + Tiago::W_UPPER[j]);
            let mut xref = Vec::with_capacity((n + 1) * nx);
            for _ in 0..=n {
                let mut r = x.clone();
                r[j] = mid;
                xref.extend_from_slice(&r);
            }
            let (lo, hi) = (Tiago::W_LOWER[j], Tiago::W_UPPER[j]);
            // The joint's velocity control is u[j - 1] (after v and omega).
            let (vlo, vhi) = (Tiago::STATE_RATE_LOWER[j], Tiago::STATE_RATE_UPPER[j]);
            let speed = if past < 0.0 { vhi } else { -vlo };
            // Steps the recovery takes at 90% of the velocity limit, and one more.
            let steps = (past.abs() / (0.9 * speed * dt)).ceil() as usize + 1;
            let mut solver = Solver::<Tiago>::new(settings).unwrap();
            let mut inside_at = None;
            for step in 0..20 {
                let params = Params { x0: &x, xref: &xref, obstacles: &obstacles, targets: &[] };
                let warm = if step == 0 { WarmStart::Cold } else { WarmStart::Previous };
                let r = solver.solve(&params, warm);
                assert_eq!(r.status, Status::Converged, "joint {j} {past:+}: step {step}: {r:?}");
                let inside = x[j] >= lo && x[j] <= hi;
                assert_eq!(r.x0_outside, usize::from(!inside), "joint {j} {past:+}: step {step}");
                let u = solver.u0()[j - 1];
                if step == 0 {
                    // Back towards the bounds at 90% of the limit or more.
                    let toward = if past < 0.0 { u } else { -u };
                    assert!(toward >= 0.9 * speed - 1e-6, "joint {j} {past:+}: u0 {u} (limit {speed})");
                    let plan = &solver.solution().x;
                    let back =
                        (1..=n).find(|&k| plan[k * nx + j] >= lo - 1e-9 && plan[k * nx + j] <= hi + 1e-9);
                    assert!(back.is_some_and(|k| k <= steps), "joint {j} {past:+}: plan inside at {back:?}");
                }
                // The plant: the model's own joint integrator.
                x[j] += dt * u;
                solver.shift();
                if x[j] >= lo - 1e-9 && x[j] <= hi + 1e-9 && inside_at.is_none() {
                    inside_at = Some(step + 1);
                }
            }
            let at = inside_at.unwrap_or(usize::MAX);
            assert!(at <= steps, "joint {j} {past:+}: inside after {at} steps (expected <= {steps})");
            assert!(x[j] >= lo - 1e-9 && x[j] <= hi + 1e-9, "joint {j} {past:+}: stays inside: {}", x[j]);
            cases += 1;
        }
    }
    assert_eq!(cases, 16);
}
