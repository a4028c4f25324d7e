//! From a validated [`Problem`] to the stage functions of the NLP, as expression graphs, with their
//! exact first and second derivatives and their sparsity.
//!
//! The NLP is the one `mpc_runtime::problem` documents: stage vector `w = [x, u, s]`, dynamics
//! `phi(w) = x + dt f(x, u) + s`, stage cost, soft CBF rows written through the dynamics, terminal
//! cost. Nothing here knows about Rust syntax; [`crate::emit`] turns the graphs into code.

use std::collections::HashMap;

use mpc_spec::{BaseKind, ControlKind, PointLocation, Problem, StateKind};

use crate::sym::{Arg, Graph, Id, Input};

/// Sizes of the generated problem (the consts of the emitted module).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sizes {
    /// Horizon length.
    pub n: usize,
    /// States.
    pub nx: usize,
    /// Controls.
    pub nu: usize,
    /// Dynamics slacks per stage (0 or nx).
    pub ns: usize,
    /// Stage vector length nx + nu + ns.
    pub nw: usize,
    /// Obstacle points per stage.
    pub nobs: usize,
    /// Soft rows per stage (nobs times clearance points).
    pub ng: usize,
    /// Stages that carry the soft rows.
    pub m: usize,
    /// Parameters per stage.
    pub np: usize,
    /// Offset of xref in the parameters.
    pub p_xref: usize,
    /// Offset of the stage's obstacle points.
    pub p_obs: usize,
    /// Offset of the next stage's obstacle points.
    pub p_obs_next: usize,
}

impl Sizes {
    /// The sizes of a problem.
    pub fn of(problem: &Problem) -> Sizes {
        let nx = problem.nx();
        let nu = problem.nu();
        let ns = if problem.dynamics_slack.is_some() { nx } else { 0 };
        let (nobs, npts, m) = match &problem.obstacles {
            Some(o) => (o.count, o.points.len(), o.stages),
            None => (0, 0, 0),
        };
        Sizes {
            n: problem.horizon,
            nx,
            nu,
            ns,
            nw: nx + nu + ns,
            nobs,
            ng: nobs * npts,
            m,
            np: nx + 4 * nobs,
            p_xref: 0,
            p_obs: nx,
            p_obs_next: nx + 2 * nobs,
        }
    }
}

/// The stage and terminal functions of one problem, with derivatives, in one graph.
#[derive(Debug, Clone)]
pub struct StageFunctions {
    /// The expression graph holding every output below.
    pub graph: Graph,
    /// Sizes.
    pub sizes: Sizes,
    /// `phi(w)`, nx entries.
    pub phi: Vec<Id>,
    /// Soft rows `g(w, p)`, ng entries (obstacle-major, then clearance point).
    pub g: Vec<Id>,
    /// Stage cost `l(w, p)`.
    pub cost: Id,
    /// Gradient of the stage cost, nw entries.
    pub cost_grad: Vec<Id>,
    /// `d phi / d w`, nx * nw entries, row-major.
    pub phi_jac: Vec<Id>,
    /// `d g / d w`, ng * nw entries, row-major.
    pub g_jac: Vec<Id>,
    /// Hessian of `l + lam_phi' phi + lam_g' g`, nw * nw entries, row-major, symmetric.
    pub hess: Vec<Id>,
    /// Hessian of `l + lam_phi' phi` (the stages without soft rows), nw * nw entries.
    pub hess_no_soft: Vec<Id>,
    /// Terminal cost `l_N(x, p)` (inputs `W` 0..nx are the state).
    pub terminal: Id,
    /// Gradient of the terminal cost, nx entries.
    pub terminal_grad: Vec<Id>,
    /// Hessian of the terminal cost, nx * nx entries, row-major, symmetric.
    pub terminal_hess: Vec<Id>,
}

/// Builds the stage functions of a problem and differentiates them.
pub fn build(problem: &Problem) -> StageFunctions {
    let sz = Sizes::of(problem);
    let mut g = Graph::new();
    let w: Vec<Id> = (0..sz.nw).map(|i| g.input(Arg::W, i)).collect();
    let p: Vec<Id> = (0..sz.np).map(|i| g.input(Arg::P, i)).collect();
    let x = &w[..sz.nx];
    let u = &w[sz.nx..sz.nx + sz.nu];
    let s = &w[sz.nx + sz.nu..];
    let xref = &p[sz.p_xref..sz.p_xref + sz.nx];

    // Continuous-time kinematics f(x, u).
    let mut f = vec![g.constant(0.0); sz.nx];
    let heading = problem.state_index(StateKind::BaseHeading);
    let cu = |kind| problem.control_index(kind);
    if problem.base != BaseKind::Fixed {
        let (ix, iy, ith) =
            (problem.state_index(StateKind::BaseX), problem.state_index(StateKind::BaseY), heading);
        if let (Some(ix), Some(iy), Some(ith)) = (ix, iy, ith) {
            let c = g.cos(x[ith]);
            let sn = g.sin(x[ith]);
            let (vx, vy) = match problem.base {
                BaseKind::Differential => (cu(ControlKind::BaseForward).map(|k| u[k]), None),
                _ => (cu(ControlKind::BaseVx).map(|k| u[k]), cu(ControlKind::BaseVy).map(|k| u[k])),
            };
            let zero = g.constant(0.0);
            let vx = vx.unwrap_or(zero);
            let vy = vy.unwrap_or(zero);
            // [xdot, ydot] = R(theta) [vx, vy]
            let a = g.mul(vx, c);
            let b = g.mul(vy, sn);
            f[ix] = g.sub(a, b);
            let a = g.mul(vx, sn);
            let b = g.mul(vy, c);
            f[iy] = g.add(a, b);
            if let Some(k) = cu(ControlKind::BaseYawRate) {
                f[ith] = u[k];
            }
        }
    }
    for (k, control) in problem.controls.iter().enumerate() {
        if let ControlKind::JointVelocity { state } = control.kind {
            f[state] = u[k];
        }
    }
    let dt = g.constant(problem.dt);
    let phi: Vec<Id> = (0..sz.nx)
        .map(|i| {
            let step = g.mul(dt, f[i]);
            let next = g.add(x[i], step);
            match s.get(i) {
                Some(&si) => g.add(next, si),
                None => next,
            }
        })
        .collect();

    // Stage cost (x - xref)' Q (x - xref) + u' R u + alpha1 ||s||^2, errors of wrapping states wrapped.
    let mut terms = Vec::new();
    for (i, st) in problem.states.iter().enumerate() {
        let e = tracking_error(&mut g, x[i], xref[i], st.wraps);
        let e2 = g.square(e);
        let q = g.constant(st.weight);
        terms.push(g.mul(q, e2));
    }
    for (k, c) in problem.controls.iter().enumerate() {
        let u2 = g.square(u[k]);
        let r = g.constant(c.weight);
        terms.push(g.mul(r, u2));
    }
    if let Some(slack) = &problem.dynamics_slack {
        let a1 = g.constant(slack.weight);
        for &si in s {
            let s2 = g.square(si);
            terms.push(g.mul(a1, s2));
        }
    }
    let cost = g.sum(terms);

    // Soft CBF rows through the dynamics: h(P(phi(w)), o_next) - (1 - gamma) h(P(x), o).
    let mut rows = Vec::new();
    if let (Some(obs), Some(ix), Some(iy), Some(ith)) = (
        &problem.obstacles,
        problem.state_index(StateKind::BaseX),
        problem.state_index(StateKind::BaseY),
        heading,
    ) {
        let d2 = g.constant(obs.d_safe * obs.d_safe);
        let decay = g.constant(1.0 - obs.gamma);
        for j in 0..obs.count {
            let o = (p[sz.p_obs + 2 * j], p[sz.p_obs + 2 * j + 1]);
            let on = (p[sz.p_obs_next + 2 * j], p[sz.p_obs_next + 2 * j + 1]);
            for pt in &obs.points {
                let PointLocation::BaseFrame { x: ox, y: oy } = pt.location;
                let now = point(&mut g, (x[ix], x[iy], x[ith]), (ox, oy));
                let next = point(&mut g, (phi[ix], phi[iy], phi[ith]), (ox, oy));
                let h_now = barrier(&mut g, now, o, d2);
                let h_next = barrier(&mut g, next, on, d2);
                let scaled = g.mul(decay, h_now);
                rows.push(g.sub(h_next, scaled));
            }
        }
    }

    // Terminal cost over x = W[0..nx].
    let mut terms = Vec::new();
    if problem.has_terminal_cost {
        for (i, st) in problem.states.iter().enumerate() {
            let e = tracking_error(&mut g, x[i], xref[i], st.wraps);
            let e2 = g.square(e);
            let q = g.constant(st.terminal_weight);
            terms.push(g.mul(q, e2));
        }
    }
    let terminal = g.sum(terms);

    // Derivatives: one memo per variable, shared by every expression.
    let vars: Vec<Input> = (0..sz.nw).map(|i| Input { arg: Arg::W, index: i as u16 }).collect();
    let mut memos: Vec<HashMap<Id, Id>> = vec![HashMap::new(); sz.nw];
    let mut jac = |g: &mut Graph, exprs: &[Id], ncols: usize| -> Vec<Id> {
        let mut out = Vec::with_capacity(exprs.len() * ncols);
        for &e in exprs {
            for (j, memo) in memos.iter_mut().enumerate().take(ncols) {
                out.push(g.diff(e, vars[j], memo));
            }
        }
        out
    };
    let cost_grad = jac(&mut g, &[cost], sz.nw);
    let phi_jac = jac(&mut g, &phi, sz.nw);
    let g_jac = jac(&mut g, &rows, sz.nw);
    let terminal_grad = jac(&mut g, &[terminal], sz.nx);

    // Lagrangian gradient, then its lower-triangular Jacobian.
    let lam_phi: Vec<Id> = (0..sz.nx).map(|i| g.input(Arg::LamPhi, i)).collect();
    let lam_g: Vec<Id> = (0..sz.ng).map(|i| g.input(Arg::LamG, i)).collect();
    let mut grad_l = Vec::with_capacity(sz.nw);
    let mut grad_l_no_soft = Vec::with_capacity(sz.nw);
    for j in 0..sz.nw {
        let mut t = vec![cost_grad[j]];
        for i in 0..sz.nx {
            t.push(g.mul(lam_phi[i], phi_jac[i * sz.nw + j]));
        }
        grad_l_no_soft.push(g.sum(t.clone()));
        for r in 0..sz.ng {
            t.push(g.mul(lam_g[r], g_jac[r * sz.nw + j]));
        }
        grad_l.push(g.sum(t));
    }
    let hess = symmetric_hessian(&mut g, &grad_l, &vars, &mut memos, sz.nw);
    let hess_no_soft = symmetric_hessian(&mut g, &grad_l_no_soft, &vars, &mut memos, sz.nw);
    let terminal_hess = symmetric_hessian(&mut g, &terminal_grad, &vars, &mut memos, sz.nx);

    StageFunctions {
        graph: g,
        sizes: sz,
        phi,
        g: rows,
        cost,
        cost_grad,
        phi_jac,
        g_jac,
        hess,
        hess_no_soft,
        terminal,
        terminal_grad,
        terminal_hess,
    }
}

fn symmetric_hessian(
    g: &mut Graph,
    grad: &[Id],
    vars: &[Input],
    memos: &mut [HashMap<Id, Id>],
    n: usize,
) -> Vec<Id> {
    let zero = g.constant(0.0);
    let mut h = vec![zero; n * n];
    for r in 0..n {
        for c in 0..=r {
            let d = g.diff(grad[r], vars[c], &mut memos[c]);
            h[r * n + c] = d;
            h[c * n + r] = d;
        }
    }
    h
}

fn tracking_error(g: &mut Graph, x: Id, xref: Id, wraps: bool) -> Id {
    let e = g.sub(x, xref);
    if wraps {
        g.wrap(e)
    } else {
        e
    }
}

/// A base-frame point `(ox, oy)` in the map frame for the base pose `(x, y, theta)`.
fn point(g: &mut Graph, pose: (Id, Id, Id), offset: (f64, f64)) -> (Id, Id) {
    let (x, y, th) = pose;
    if offset == (0.0, 0.0) {
        return (x, y);
    }
    let c = g.cos(th);
    let s = g.sin(th);
    let ox = g.constant(offset.0);
    let oy = g.constant(offset.1);
    let oxc = g.mul(ox, c);
    let oys = g.mul(oy, s);
    let oxs = g.mul(ox, s);
    let oyc = g.mul(oy, c);
    let dx = g.sub(oxc, oys);
    let dy = g.add(oxs, oyc);
    (g.add(x, dx), g.add(y, dy))
}

/// `h(p, o) = ||p - o||^2 - d_safe^2`.
fn barrier(g: &mut Graph, p: (Id, Id), o: (Id, Id), d2: Id) -> Id {
    let dx = g.sub(p.0, o.0);
    let dy = g.sub(p.1, o.1);
    let dx2 = g.square(dx);
    let dy2 = g.square(dy);
    let r2 = g.add(dx2, dy2);
    g.sub(r2, d2)
}
