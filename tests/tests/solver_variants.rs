//! The generated solver on spec variants the reference robots do not cover, each cross-checked
//! against the independent generic solver (Clarabel SQP) on the same instances:
//! - `omni_arm`: omnidirectional base (3 states, 3 controls and 3 slacks in one component),
//!   position bounds, terminal cost, CBFs;
//! - `fetch_no_slack`: exact dynamics (3 states and 2 controls; joints 1 state and 1 control);
//! - `fixed_arm`: no base and no obstacles, so no soft rows at all.
//!
//! Both solve at tight tolerances; objectives must agree within 1e-6 relative and U within 1e-5.

use mpc_generic::GenericSolver;
use mpc_runtime::solver::{Params, Settings, Solver, Status, WarmStart};
use mpc_runtime::Ocp;
use mpc_tests::variants::{fetch_no_slack::FetchNoSlack, fixed_arm::FixedArm, omni_arm::OmniArm};

struct Instance {
    name: String,
    x0: Vec<f64>,
    xref: Vec<f64>,
    obstacles: Vec<f64>,
}

/// Midpoint of a bounded state, 0 for a free one.
fn mid<P: Ocp>(i: usize) -> f64 {
    let (l, h) = (P::W_LOWER[i], P::W_UPPER[i]);
    if l.is_finite() && h.is_finite() {
        0.5 * (l + h)
    } else {
        0.0
    }
}

/// A few instances: the base drives ahead (when there is one) past an obstacle point near the
/// path, joints move toward a target inside their bounds, from a cold start.
fn instances<P: Ocp>() -> Vec<Instance> {
    let mobile = P::STATE_NAMES.first() == Some(&"x");
    let mut out = Vec::new();
    for (case, (speed, obstacle_y, reach)) in
        [(0.3, 0.35, 0.2), (0.6, 0.1, 0.4), (0.0, 5.0, -0.3)].into_iter().enumerate()
    {
        let mut x0 = vec![0.0; P::NX];
        let mut xref = vec![0.0; (P::N + 1) * P::NX];
        for i in 0..P::NX {
            x0[i] = mid::<P>(i);
        }
        for k in 0..=P::N {
            let t = k as f64 * P::DT;
            for i in 0..P::NX {
                let (l, h) = (P::W_LOWER[i], P::W_UPPER[i]);
                let span = if l.is_finite() && h.is_finite() { h - l } else { 1.0 };
                xref[k * P::NX + i] = x0[i] + reach * span * (t / (P::N as f64 * P::DT));
            }
            if mobile {
                xref[k * P::NX] = speed * t;
                xref[k * P::NX + 1] = 0.0;
                xref[k * P::NX + 2] = 0.3 * speed * t;
            }
        }
        let mut obstacles = vec![0.0; P::NOBS * (P::N + 1) * 2];
        for j in 0..P::NOBS {
            for k in 0..=P::N {
                let at = (j * (P::N + 1) + k) * 2;
                // Obstacle 0 near the path; the others 100 m away (padding).
                obstacles[at] = if j == 0 { 1.0 } else { 100.0 + j as f64 };
                obstacles[at + 1] = if j == 0 { obstacle_y } else { 100.0 };
            }
        }
        out.push(Instance { name: format!("{} case {case}", P::NAME), x0, xref, obstacles });
    }
    out
}

fn crosscheck<P: Ocp>(spec: &str) {
    let mut settings = Settings::for_problem::<P>();
    settings.tolerance = 1e-9;
    settings.acceptable_tolerance = 1e-7;
    settings.max_iterations = 300;
    settings.time_limit = 1e6;
    let mut generated = Solver::<P>::new(settings).expect("settings");
    let mut generic = GenericSolver::from_spec(spec).unwrap_or_else(|r| panic!("{r}"));
    generic.settings.tolerance = 1e-9;
    generic.settings.max_iterations = 300;
    for inst in instances::<P>() {
        let r = generated.solve(
            &Params { x0: &inst.x0, xref: &inst.xref, obstacles: &inst.obstacles, targets: &[] },
            WarmStart::Cold,
        );
        assert_eq!(
            r.status,
            Status::Converged,
            "{}: generated {:?} after {} iterations",
            inst.name,
            r.status,
            r.iterations
        );
        let g = generic.solve(&inst.x0, &inst.xref, &inst.obstacles, None);
        assert_eq!(g.status, mpc_generic::GenericStatus::Converged, "{}: generic {:?}", inst.name, g.status);
        let dj = (r.objective - g.objective).abs() / g.objective.abs().max(1e-9);
        let du =
            generated.solution().u.iter().zip(generic.u()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        println!(
            "{}: J {:.10} vs {:.10} (rel {dj:.1e}), |dU| {du:.1e}, {} / {} iterations",
            inst.name, r.objective, g.objective, r.iterations, g.iterations
        );
        assert!(dj <= 1e-6, "{}: objectives differ by {dj:e}", inst.name);
        assert!(du <= 1e-5, "{}: U differs by {du:e}", inst.name);
    }
}

#[test]
fn omnidirectional_base_matches_the_generic_solver() {
    crosscheck::<OmniArm>("specs/omni_arm.yaml");
}

#[test]
fn exact_dynamics_match_the_generic_solver() {
    crosscheck::<FetchNoSlack>("specs/fetch_no_slack.yaml");
}

#[test]
fn fixed_arm_without_soft_rows_matches_the_generic_solver() {
    crosscheck::<FixedArm>("specs/fixed_arm.yaml");
}
