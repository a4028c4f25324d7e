//! The generic backend follows the spec's angle convention (issue 32): its tapes are built from
//! the same graph as the generated kernels, so the heading (and a continuous joint) is tracked the
//! short way by default and the long way with `base.wrap_heading: false` (`wrap: false`). A closed
//! loop with shifted warm starts from heading and roll 3.0 to the reference -3.0: wrapped, both turn
//! up through pi to -3.0 + 2 pi; unwrapped, both turn 6 rad back down to -3.0, the state never
//! wrapped on the way. A reference that counts turns is only seen unwrapped; a wrapping revolute
//! joint whose range is under 2 pi is driven into its limit, one whose range is at most pi does
//! as an unwrapped one.

use std::f64::consts::TAU;
use std::path::Path;

use mpc_generic::{GenericSolver, GenericStatus, StageKernels, WarmStart};
use mpc_spec::{load_str, LoadOptions, Problem};

/// A differential base (|omega| <= 1 rad/s) and a continuous `roll` joint (2 rad/s).
fn problem(base_extra: &str, roll_extra: &str) -> Problem {
    with_joint(base_extra, &format!("type: continuous, max_velocity: 2.0{roll_extra}"))
}

/// A differential base and one joint `roll` given by the rest of its list entry, with position
/// bounds.
fn with_joint(base_extra: &str, joint: &str) -> Problem {
    let src = format!(
        "robot: angles\nbase: {{ type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.0{base_extra} }}\njoints:\n  list:\n    - {{ name: roll, {joint} }}\n  position_bounds: true\nhorizon: {{ steps: 10, dt: 0.1 }}\ncost:\n  Q: {{ x: 1.0, y: 1.0, theta: 1.0, roll: 1.0 }}\n  R: {{ \"*\": 0.1 }}\n"
    );
    load_str(Path::new("angles.yaml"), &src, &LoadOptions::default()).unwrap_or_else(|r| panic!("{r}"))
}

#[test]
fn the_generic_stage_cost_follows_the_setting() {
    let (raw, wrapped) = (6.0, 6.0 - TAU);
    for (p, e) in [(problem("", ""), wrapped), (problem(", wrap_heading: false", ", wrap: false"), raw)] {
        let mut k = StageKernels::new(&p);
        let sz = k.sizes();
        let mut w = vec![0.0; sz.nw];
        (w[2], w[3]) = (3.0, 3.0);
        let mut pv = vec![0.0; sz.np];
        (pv[sz.p_xref + 2], pv[sz.p_xref + 3]) = (-3.0, -3.0);
        for (i, t) in mpc_codegen::ocp::tuning_layout(&p).iter().enumerate() {
            pv[sz.p_tune + i] = t.default;
        }
        let mut out = vec![0.0; k.values_len()];
        k.values(&w, &pv, &mut out);
        let cost = out[sz.nx + sz.ng];
        assert!((cost - 2.0 * e * e).abs() < 1e-12, "cost {cost}, error {e}");
    }
}

/// Heading and roll over a closed loop of `steps` solves from heading and roll 3.0 to the
/// reference -3.0 for both.
fn closed_loop(p: &Problem, steps: usize) -> Vec<[f64; 2]> {
    closed_loop_from(p, steps, [3.0, 3.0], [-3.0, -3.0])
}

/// Heading and roll over a closed loop of `steps` solves, each warm-started from the previous
/// solution shifted, the state advanced by the plan's first step (exact: no dynamics slacks).
fn closed_loop_from(p: &Problem, steps: usize, start: [f64; 2], reference: [f64; 2]) -> Vec<[f64; 2]> {
    let mut solver = GenericSolver::new(p);
    let sz = solver.sizes();
    let mut x = vec![0.0; sz.nx];
    (x[2], x[3]) = (start[0], start[1]);
    let mut xref = vec![0.0; (sz.n + 1) * sz.nx];
    for k in 0..=sz.n {
        (xref[k * sz.nx + 2], xref[k * sz.nx + 3]) = (reference[0], reference[1]);
    }
    let mut path = vec![[x[2], x[3]]];
    for step in 0..steps {
        let warm = (step > 0).then_some(WarmStart::Shifted);
        let r = solver.solve(&x, &xref, &[], warm);
        assert_eq!(r.status, GenericStatus::Converged, "step {step}: {r:?}");
        x.copy_from_slice(&solver.x()[sz.nx..2 * sz.nx]);
        path.push([x[2], x[3]]);
    }
    path
}

#[test]
fn a_closed_loop_turns_the_short_way_or_back_as_the_spec_says() {
    // 6 rad at 1 rad/s takes 60 steps of 0.1 s; 100 leave time to settle.
    let steps = 100;
    let wrapped = closed_loop(&problem("", ""), steps);
    let unwrapped = closed_loop(&problem(", wrap_heading: false", ", wrap: false"), steps);
    for (i, name) in ["theta", "roll"].iter().enumerate() {
        let (w, u): (Vec<f64>, Vec<f64>) =
            (wrapped.iter().map(|s| s[i]).collect(), unwrapped.iter().map(|s| s[i]).collect());
        // Wrapped: up, 0.28 rad, through pi; never down.
        assert!(w.windows(2).all(|p| p[1] >= p[0] - 1e-9), "{name} wrapped goes down: {w:?}");
        let end = *w.last().unwrap();
        assert!((end - (TAU - 3.0)).abs() < 1e-3, "{name} wrapped ends at {end}");
        // Unwrapped: down, 6 rad, the state passing -pi without a jump; never up.
        assert!(u.windows(2).all(|p| p[1] <= p[0] + 1e-9), "{name} unwrapped goes up: {u:?}");
        assert!(u.windows(2).all(|p| (p[1] - p[0]).abs() <= 0.2 + 1e-9), "{name} jumps: {u:?}");
        let end = *u.last().unwrap();
        assert!((end + 3.0).abs() < 1e-3, "{name} unwrapped ends at {end}");
        let turned =
            |s: &[f64]| s.iter().map(|v| v - s[0]).fold(0.0f64, |a, d| if d.abs() > a.abs() { d } else { a });
        eprintln!(
            "{name}: wrapped turns {:+.4} rad to {:.4}, unwrapped {:+.4} rad to {:.4}",
            turned(&w),
            w[steps],
            turned(&u),
            u[steps]
        );
    }
}

#[test]
fn a_reference_that_counts_turns_is_seen_only_unwrapped() {
    // "Spin twice in place": the reference 4 pi from the start. At 1 rad/s that is 126 steps.
    let (start, turns) = ([0.5, 0.5], [0.5 + 2.0 * TAU, 0.5 + 2.0 * TAU]);
    let steps = 180;
    let wrapped = closed_loop_from(&problem("", ""), steps, start, turns);
    let unwrapped = closed_loop_from(&problem(", wrap_heading: false", ", wrap: false"), steps, start, turns);
    for i in 0..2 {
        // Wrapped, the error is 4 pi - 4 pi wrapped: 0, and nothing moves.
        assert!(wrapped.iter().all(|s| (s[i] - 0.5).abs() < 1e-9), "{:?}", wrapped.last());
        let end = unwrapped[steps][i];
        assert!((end - turns[i]).abs() < 1e-3, "unwrapped ends at {end}, not {}", turns[i]);
    }
    eprintln!(
        "spin twice: wrapped stays at {:.4}, unwrapped ends at {:.4}",
        wrapped[steps][0], unwrapped[steps][0]
    );
}

#[test]
fn a_wrapping_revolute_joint_with_a_range_under_two_pi_runs_into_its_limit() {
    // Limits [-3, 3] (a range of 6 rad, more than pi): from 2.5 to the reference -2.5, 5 rad down
    // within the range or 1.28 rad up through pi, outside it.
    let joint = "type: revolute, lower: -3.0, upper: 3.0, max_velocity: 2.0";
    let steps = 60;
    let wrapped =
        closed_loop_from(&with_joint("", &format!("{joint}, wrap: true")), steps, [0.0, 2.5], [0.0, -2.5]);
    let plain = closed_loop_from(&with_joint("", joint), steps, [0.0, 2.5], [0.0, -2.5]);
    let (w, u) = (wrapped[steps][1], plain[steps][1]);
    // Wrapped: pressed against the upper limit (the bound holds it), 5.5 rad from the reference.
    assert!((w - 3.0).abs() < 1e-3, "wrapped ends at {w}");
    assert!(wrapped.iter().all(|s| s[1] <= 3.0 + 1e-6));
    // Without the bound (`position_bounds: false`) it leaves the range: to -2.5 + 2 pi.
    let mut free = with_joint("", &format!("{joint}, wrap: true"));
    free.states[3].bounded = false;
    let out = closed_loop_from(&free, steps, [0.0, 2.5], [0.0, -2.5])[steps][1];
    assert!((out - (TAU - 2.5)).abs() < 1e-3, "unbounded, wrapped ends at {out}");
    // Unwrapped (the revolute default): at the reference.
    assert!((u + 2.5).abs() < 1e-3, "unwrapped ends at {u}");
    eprintln!("revolute [-3, 3] from 2.5 to -2.5: wrap: true ends at {w:.4} ({out:.4} unbounded), wrap: false at {u:.4}");

    // Limits [-1.5, 1.5] (a range of 3 rad, at most pi): a state and a reference within them are
    // never more than pi apart, and `wrap: true` changes nothing.
    let joint = "type: revolute, lower: -1.5, upper: 1.5, max_velocity: 2.0";
    let a =
        closed_loop_from(&with_joint("", &format!("{joint}, wrap: true")), steps, [0.0, 1.4], [0.0, -1.4]);
    let b = closed_loop_from(&with_joint("", joint), steps, [0.0, 1.4], [0.0, -1.4]);
    assert_eq!(a, b);
    assert!((a[steps][1] + 1.4).abs() < 1e-3, "ends at {}", a[steps][1]);
}
