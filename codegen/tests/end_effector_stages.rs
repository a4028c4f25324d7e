//! Where the end-effector terms are (docs/spec.md, `end_effector`): the stage cost (of every stage
//! k < N, against that stage's target) carries `position_weight` and `orientation_weight`, the
//! terminal cost (at x_N, against `target_N`) `terminal_position_weight` and
//! `terminal_orientation_weight`, and nothing else: with the terminal weights at 0 the terminal
//! cost does not see the target. Measured by moving the target of TIAGo's whole-body spec.

use std::path::Path;

use mpc_codegen::ocp;
use mpc_codegen::sym::{Arg, Input};
use mpc_spec::Problem;

fn tiago_wb() -> Problem {
    let spec = Path::new(env!("CARGO_MANIFEST_DIR")).join("../generated/specs/tiago_wb.yaml");
    mpc_spec::load(&spec).unwrap_or_else(|r| panic!("{r}"))
}

/// A fixed state of a problem, where [`At::eval`] measures the costs.
struct At {
    p: Problem,
    w: Vec<f64>,
}

impl At {
    fn new(p: Problem) -> At {
        let sz = ocp::Sizes::of(&p);
        // A pose off every axis: the base turned, the torso up, the arm bent.
        let w: Vec<f64> = (0..sz.nw).map(|i| if i < sz.nx { 0.1 + 0.05 * i as f64 } else { 0.0 }).collect();
        At { p, w }
    }

    /// The stage and terminal costs for the target `target` (position, quaternion `w, x, y, z`),
    /// and the end effector's position and rotation at the state.
    fn eval(&self, target: [f64; 7]) -> (f64, f64, [f64; 3], [[f64; 3]; 3]) {
        let f = ocp::build(&self.p);
        let sz = f.sizes;
        let mut pv = vec![0.0; sz.np];
        pv[sz.p_xref..sz.p_xref + sz.nx].copy_from_slice(&self.w[..sz.nx]);
        pv[sz.p_target..sz.p_target + 7].copy_from_slice(&target);
        for (i, e) in ocp::tuning_layout(&self.p).iter().enumerate() {
            pv[sz.p_tune + i] = e.default;
        }
        let (pos, rot) = f.end_effector.expect("an end-effector task");
        let mut outs = vec![f.cost, f.terminal];
        outs.extend(pos);
        outs.extend(rot.iter().flatten());
        let v = f.graph.eval(&outs, &|i: Input| match i.arg {
            Arg::W => self.w[i.index as usize],
            Arg::P => pv[i.index as usize],
            _ => 0.0,
        });
        let r = |i: usize| [v[5 + 3 * i], v[6 + 3 * i], v[7 + 3 * i]];
        (v[0], v[1], [v[2], v[3], v[4]], [r(0), r(1), r(2)])
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * b.abs().max(1.0)
}

#[test]
fn stage_weights_in_the_stage_cost_terminal_weights_in_the_terminal_cost() {
    let at = At::new(tiago_wb());
    let e = at.p.kinematics.as_ref().and_then(|k| k.end_effector.clone()).expect("tiago_wb has a task");
    assert!(e.position_weight > 0.0 && e.terminal_position_weight > 0.0);
    assert!(e.orientation_weight > 0.0 && e.terminal_orientation_weight > 0.0);
    let identity = [1.0, 0.0, 0.0, 0.0];
    let (_, _, pos, rot) = at.eval([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    let on = |q: [f64; 4], dx: f64| [pos[0] + dx, pos[1], pos[2], q[0], q[1], q[2], q[3]];
    let (l0, t0, _, _) = at.eval(on(identity, 0.0));
    // The target 0.1 m off in x: 0.01 m^2 times each position weight.
    let (l1, t1, _, _) = at.eval(on(identity, 0.1));
    assert!(close(l1 - l0, 0.01 * e.position_weight), "stage {}", l1 - l0);
    assert!(close(t1 - t0, 0.01 * e.terminal_position_weight), "terminal {}", t1 - t0);
    // The target turned half a turn about z: R(q) = diag(-1, -1, 1), and
    // 2 w_o (3 - sum R(q)_ij R_ij) grows by 2 w_o * 2 (R_00 + R_11).
    let (l2, t2, _, _) = at.eval(on([0.0, 0.0, 0.0, 1.0], 0.0));
    let grow = 4.0 * (rot[0][0] + rot[1][1]);
    assert!(close(l2 - l0, grow * e.orientation_weight), "stage {}", l2 - l0);
    assert!(close(t2 - t0, grow * e.terminal_orientation_weight), "terminal {}", t2 - t0);

    // Terminal weights at 0 (the defaults): the terminal cost does not see the target.
    let mut p = at.p.clone();
    if let Some(e) = p.kinematics.as_mut().and_then(|k| k.end_effector.as_mut()) {
        (e.terminal_position_weight, e.terminal_orientation_weight) = (0.0, 0.0);
    }
    let at = At::new(p);
    let (l0, t0, _, _) = at.eval(on(identity, 0.0));
    let (l1, t1, _, _) = at.eval(on([0.0, 0.0, 0.0, 1.0], 0.1));
    assert_eq!(t1, t0);
    assert!(close(l1 - l0, 0.01 * e.position_weight + grow * e.orientation_weight), "stage {}", l1 - l0);
}
