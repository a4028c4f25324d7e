//! The angle convention follows the spec (issue 32): with `base.wrap_heading: false` and a
//! continuous joint's `wrap: false` the stage and terminal costs take the errors as they are, by
//! default they wrap them to (-pi, pi]; the emitted module's `STATE_WRAPS` and its `wrap_angle`
//! calls follow.

use std::f64::consts::TAU;
use std::path::Path;

use mpc_codegen::ocp;
use mpc_codegen::sym::{Arg, Input};
use mpc_spec::{load_str, LoadOptions, Problem};

/// A differential base and a continuous `roll` joint; the heading and the roll weighted 1 in the
/// stage cost and 2 in the terminal cost, the base position not at all.
fn problem(base_extra: &str, roll_extra: &str) -> Problem {
    let src = format!(
        "robot: angles\nbase: {{ type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.0{base_extra} }}\njoints:\n  list:\n    - {{ name: roll, type: continuous, max_velocity: 2.0{roll_extra} }}\nhorizon: {{ steps: 8, dt: 0.1 }}\ncost:\n  Q: {{ theta: 1.0, roll: 1.0, \"*\": 0.0 }}\n  R: {{ \"*\": 0.1 }}\n  terminal: {{ theta: 2.0, roll: 2.0, \"*\": 0.0 }}\n"
    );
    load_str(Path::new("angles.yaml"), &src, &LoadOptions::default()).unwrap_or_else(|r| panic!("{r}"))
}

/// Stage cost, its gradient in `theta` and `roll`, and the terminal cost, at rest with heading
/// and roll 3.0 and their references -3.0 (the spec's weights as the run-time data).
fn costs(p: &Problem) -> (f64, [f64; 2], f64) {
    let f = ocp::build(p);
    let sz = f.sizes;
    let mut w = vec![0.0; sz.nw];
    w[2] = 3.0;
    w[3] = 3.0;
    let mut pv = vec![0.0; sz.np];
    pv[sz.p_xref + 2] = -3.0;
    pv[sz.p_xref + 3] = -3.0;
    for (i, e) in ocp::tuning_layout(p).iter().enumerate() {
        pv[sz.p_tune + i] = e.default;
    }
    let outs = [f.cost, f.cost_grad[2], f.cost_grad[3], f.terminal];
    let v = f.graph.eval(&outs, &|i: Input| match i.arg {
        Arg::W => w[i.index as usize],
        Arg::P => pv[i.index as usize],
        _ => 0.0,
    });
    (v[0], [v[1], v[2]], v[3])
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

#[test]
fn the_costs_wrap_the_errors_only_of_the_states_that_wrap() {
    // x - xref = 6.0; wrapped, 6.0 - 2 pi = -0.283.
    let (raw, wrapped) = (6.0, 6.0 - TAU);
    assert!(close(mpc_runtime::math::wrap_angle(raw), wrapped));

    let default = problem("", "");
    assert_eq!(default.states.iter().map(|s| s.wraps).collect::<Vec<_>>(), [false, false, true, true]);
    let (l, grad, ln) = costs(&default);
    assert!(close(l, 2.0 * wrapped * wrapped), "{l}");
    // d l / d theta = 2 e < 0: the cost falls as theta grows, the short way through pi.
    assert!(close(grad[0], 2.0 * wrapped) && close(grad[1], 2.0 * wrapped), "{grad:?}");
    assert!(grad[0] < 0.0);
    assert!(close(ln, 2.0 * 2.0 * wrapped * wrapped), "{ln}");

    // Written out, the defaults give the same costs.
    assert_eq!(costs(&problem(", wrap_heading: true", ", wrap: true")), (l, grad, ln));

    let unwrapped = problem(", wrap_heading: false", ", wrap: false");
    let (l, grad, ln) = costs(&unwrapped);
    assert!(close(l, 2.0 * raw * raw), "{l}");
    // d l / d theta = 12 > 0: the cost falls as theta goes back down to -3.0, almost a full turn.
    assert!(close(grad[0], 2.0 * raw) && close(grad[1], 2.0 * raw), "{grad:?}");
    assert!(close(ln, 2.0 * 2.0 * raw * raw), "{ln}");

    // Each state by its own setting.
    let (l, grad, _) = costs(&problem(", wrap_heading: false", ""));
    assert!(close(l, raw * raw + wrapped * wrapped), "{l}");
    assert!(close(grad[0], 2.0 * raw) && close(grad[1], 2.0 * wrapped), "{grad:?}");
    let (l, grad, _) = costs(&problem("", ", wrap: false"));
    assert!(close(l, wrapped * wrapped + raw * raw), "{l}");
    assert!(close(grad[0], 2.0 * wrapped) && close(grad[1], 2.0 * raw), "{grad:?}");
}

#[test]
fn the_emitted_module_follows_the_setting() {
    let emit = |p: &Problem| {
        let funcs = ocp::build(p);
        mpc_codegen::emit::emit(p, &funcs, "angles.yaml").unwrap_or_else(|e| panic!("{e}")).0
    };
    let wraps = |src: &str| {
        let at = src.find("STATE_WRAPS: [bool; NX] = [").expect("STATE_WRAPS is emitted");
        let rest = &src[at + "STATE_WRAPS: [bool; NX] = [".len()..];
        rest[..rest.find(']').expect("the array ends")]
            .split(',')
            .map(|s| s.trim().to_string())
            .collect::<Vec<_>>()
    };
    let default = emit(&problem("", ""));
    assert_eq!(wraps(&default), ["false", "false", "true", "true"]);
    assert!(default.contains("wrap_angle("));
    let unwrapped = emit(&problem(", wrap_heading: false", ", wrap: false"));
    assert_eq!(wraps(&unwrapped), ["false", "false", "false", "false"]);
    // No state wraps: the kernels call no `wrap_angle`.
    assert!(!unwrapped.contains("wrap_angle("), "a kernel still wraps");
}
