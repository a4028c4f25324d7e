//! From a validated [`Problem`] to the stage functions of the NLP, as expression graphs, with their
//! exact first and second derivatives and their sparsity.
//!
//! The NLP is the one `mpc_runtime::problem` documents: stage vector `w = [x, u, s]`, dynamics
//! `phi(w) = x + dt f(x, u) + s`, stage cost, soft CBF rows written through the dynamics, terminal
//! cost. Nothing here knows about Rust syntax; [`crate::emit`] turns the graphs into code.

use std::collections::HashMap;

use mpc_spec::{BaseKind, ControlKind, Kinematics, Obstacles, PointLocation, Problem, StateKind};

use crate::fk::{self, Pose};
use crate::sym::{Arg, Graph, Id, Input};
use crate::tail::{self, TailBody, TailRows};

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
    /// Clearance rows per stage on the stages `m..n` ([`crate::tail`]): one per clearance body,
    /// or none (`obstacles.clearance_rows: false`, or no stage past the CBF stages).
    pub ng_tail: usize,
    /// Parameters per stage.
    pub np: usize,
    /// Offset of xref in the parameters.
    pub p_xref: usize,
    /// Offset of the stage's obstacle points.
    pub p_obs: usize,
    /// Offset of the next stage's obstacle points.
    pub p_obs_next: usize,
    /// Coordinates per obstacle point (2 or 3).
    pub obs_dim: usize,
    /// Clearance bodies: base points, then collision spheres (`ng = nobs * nbody`).
    pub nbody: usize,
    /// Collision spheres.
    pub nsphere: usize,
    /// End-effector target parameters per stage (7: position, unit quaternion `w, x, y, z`; or 0).
    pub nt: usize,
    /// Offset of the end-effector target in the parameters.
    pub p_target: usize,
    /// Run-time problem data per stage ([`tuning_layout`]; 0 when the values are baked in).
    pub ntune: usize,
    /// Offset of the run-time problem data in the parameters.
    pub p_tune: usize,
}

impl Sizes {
    /// The sizes of a problem, with its weights, d_safe and gamma as run-time data.
    pub fn of(problem: &Problem) -> Sizes {
        Sizes::of_with(problem, true)
    }

    /// The sizes of a problem; `runtime_tuning: false` bakes the values in (no [`tuning_layout`]
    /// parameters).
    pub fn of_with(problem: &Problem, runtime_tuning: bool) -> Sizes {
        let nx = problem.nx();
        let nu = problem.nu();
        let ns = if problem.dynamics_slack.is_some() { nx } else { 0 };
        let (nobs, npts, m, dim) = match &problem.obstacles {
            Some(o) => (o.count, o.points.len(), o.stages, o.dimension),
            None => (0, 0, 0, 2),
        };
        let nsphere = if nobs > 0 { problem.kinematics.as_ref().map_or(0, |k| k.spheres.len()) } else { 0 };
        let nt = if problem.kinematics.as_ref().is_some_and(|k| k.end_effector.is_some()) { 7 } else { 0 };
        let nbody = npts + nsphere;
        let tail = problem.obstacles.as_ref().is_some_and(|o| o.clearance_rows && o.stages < problem.horizon);
        let ng_tail = if tail && nobs > 0 { nbody } else { 0 };
        let ntune = if runtime_tuning { tuning_layout(problem).len() } else { 0 };
        let p_tune = nx + 2 * dim * nobs + nt;
        Sizes {
            n: problem.horizon,
            nx,
            nu,
            ns,
            nw: nx + nu + ns,
            nobs,
            ng: nobs * nbody,
            m,
            ng_tail,
            np: p_tune + ntune,
            p_xref: 0,
            p_obs: nx,
            p_obs_next: nx + dim * nobs,
            obs_dim: dim,
            nbody,
            nsphere,
            nt,
            p_target: nx + 2 * dim * nobs,
            ntune,
            p_tune,
        }
    }
}

impl Sizes {
    /// Stages that carry the CBF rows, within the horizon.
    fn cbf_stages(&self) -> usize {
        self.m.min(self.n)
    }

    /// Soft rows of stage `k`: `ng` on the CBF stages, `ng_tail` past them.
    pub fn rows_at(&self, k: usize) -> usize {
        if k < self.m {
            self.ng
        } else {
            self.ng_tail
        }
    }

    /// Index of stage `k`'s first soft row in the horizon's soft rows (stage-major: the CBF
    /// rows of the stages `0..m`, then the clearance rows of the stages `m..n`).
    pub fn soft_at(&self, k: usize) -> usize {
        let m = self.cbf_stages();
        if k < m {
            k * self.ng
        } else {
            m * self.ng + (k - m) * self.ng_tail
        }
    }

    /// Soft rows of the whole horizon.
    pub fn nsoft(&self) -> usize {
        self.soft_at(self.n)
    }
}

/// What a run-time problem value is (the runtime's enum: the generated module names it).
pub use mpc_runtime::TuningKind;

/// One value of the problem that the solver may change between solves, without a rebuild.
#[derive(Debug, Clone, PartialEq)]
pub struct TuningEntry {
    /// Its name: the spec's key path, with the state or control name for a weight (`Q.x`,
    /// `R.omega`, `terminal.theta`, `dynamics_slack.weight`, `obstacles.d_safe`, ...).
    pub name: String,
    /// The spec's value, the default.
    pub default: f64,
    /// How it is validated.
    pub kind: TuningKind,
}

/// The run-time problem data of a problem, in the order of its parameters: the tracking weights
/// (`Q.<state>`, `R.<control>`, `terminal.<state>`), `dynamics_slack.weight` (alpha1), the CBF's
/// `obstacles.d_safe` (when a base point keeps clear at it), each footprint circle's
/// `obstacles.points.<name>.radius`, `obstacles.gamma`, `obstacles.sphere_margin` and
/// `obstacles.slack_weight` (alpha2), and the end-effector weights. A weight of 0 in the spec
/// removes its term from the generated code (the structure is compile-time), so it has no entry.
pub fn tuning_layout(problem: &Problem) -> Vec<TuningEntry> {
    let mut t = Vec::new();
    let mut push = |name: String, default: f64, kind| t.push(TuningEntry { name, default, kind });
    for st in &problem.states {
        if st.weight != 0.0 {
            push(format!("Q.{}", st.name), st.weight, TuningKind::Weight);
        }
    }
    for c in &problem.controls {
        if c.weight != 0.0 {
            push(format!("R.{}", c.name), c.weight, TuningKind::Weight);
        }
    }
    if problem.has_terminal_cost {
        for st in &problem.states {
            if st.terminal_weight != 0.0 {
                push(format!("terminal.{}", st.name), st.terminal_weight, TuningKind::Weight);
            }
        }
    }
    if let Some(slack) = &problem.dynamics_slack {
        push("dynamics_slack.weight".into(), slack.weight, TuningKind::Weight);
    }
    if let Some(o) = problem.obstacles.as_ref().filter(|o| o.count > 0) {
        if o.points.iter().any(|pt| pt.radius.is_none()) {
            push("obstacles.d_safe".into(), o.d_safe, TuningKind::Distance);
        }
        for pt in &o.points {
            if let Some(r) = pt.radius {
                push(format!("obstacles.points.{}.radius", pt.name), r, TuningKind::Distance);
            }
        }
        push("obstacles.gamma".into(), o.gamma, TuningKind::Decay);
        if problem.kinematics.as_ref().is_some_and(|k| !k.spheres.is_empty()) {
            push("obstacles.sphere_margin".into(), o.sphere_margin, TuningKind::Margin);
        }
        push("obstacles.slack_weight".into(), o.slack_weight, TuningKind::SoftWeight);
    }
    if let Some(e) = problem.kinematics.as_ref().and_then(|k| k.end_effector.as_ref()) {
        for (name, w) in [
            ("end_effector.position_weight", e.position_weight),
            ("end_effector.orientation_weight", e.orientation_weight),
            ("end_effector.terminal_position_weight", e.terminal_position_weight),
            ("end_effector.terminal_orientation_weight", e.terminal_orientation_weight),
        ] {
            if w > 0.0 {
                push(name.into(), w, TuningKind::Weight);
            }
        }
    }
    t
}

/// The problem's values as graph nodes: a parameter where the value is run-time data, else a
/// constant.
struct Tune {
    index: HashMap<String, Id>,
}

impl Tune {
    fn new(problem: &Problem, sz: &Sizes, p: &[Id]) -> Tune {
        let mut index = HashMap::new();
        if sz.ntune > 0 {
            for (i, e) in tuning_layout(problem).into_iter().enumerate() {
                index.insert(e.name, p[sz.p_tune + i]);
            }
        }
        Tune { index }
    }

    /// The node of `name`, or the constant `value` when it is baked in.
    fn value(&self, g: &mut Graph, name: &str, value: f64) -> Id {
        match self.index.get(name) {
            Some(&id) => id,
            None => g.constant(value),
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
    /// The clearance rows of the stages past the CBF stages ([`crate::tail`]), ng_tail entries.
    pub g_tail: Vec<Id>,
    /// `d g_tail / d w`, ng_tail * nw entries, row-major.
    pub g_tail_jac: Vec<Id>,
    /// Hessian of `l + lam_phi' phi + lam_t' g_tail` (the stages past the CBF stages), nw * nw
    /// entries; with no clearance rows, that of `l + lam_phi' phi`.
    pub hess_tail: Vec<Id>,
    /// Terminal cost `l_N(x, p)` (inputs `W` 0..nx are the state).
    pub terminal: Id,
    /// Gradient of the terminal cost, nx entries.
    pub terminal_grad: Vec<Id>,
    /// Hessian of the terminal cost, nx * nx entries, row-major, symmetric.
    pub terminal_hess: Vec<Id>,
    /// Map-frame pose of every link of the problem's kinematics at the state `x` (inputs `W`
    /// 0..nx), by link name.
    pub link_poses: Vec<(String, Pose)>,
    /// Map-frame centre of every collision sphere at `x`.
    pub sphere_centers: Vec<[Id; 3]>,
    /// Map-frame end-effector point and rotation at `x`, if the problem has a task.
    pub end_effector: Option<([Id; 3], [[Id; 3]; 3])>,
}

/// Builds the stage functions of a problem and differentiates them, with its weights, d_safe
/// and gamma as run-time parameters ([`tuning_layout`]).
pub fn build(problem: &Problem) -> StageFunctions {
    build_with(problem, true)
}

/// [`build`], or with every value baked in as a constant (`runtime_tuning: false`).
pub fn build_with(problem: &Problem, runtime_tuning: bool) -> StageFunctions {
    let sz = Sizes::of_with(problem, runtime_tuning);
    let mut g = Graph::new();
    let w: Vec<Id> = (0..sz.nw).map(|i| g.input(Arg::W, i)).collect();
    let p: Vec<Id> = (0..sz.np).map(|i| g.input(Arg::P, i)).collect();
    let tune = Tune::new(problem, &sz, &p);
    let x = &w[..sz.nx];
    let u = &w[sz.nx..sz.nx + sz.nu];
    let s = &w[sz.nx + sz.nu..];
    let xref = &p[sz.p_xref..sz.p_xref + sz.nx];
    let target = &p[sz.p_target..sz.p_target + sz.nt];

    let phi = dynamics(&mut g, problem, &sz, x, u, s);
    let mut terms = tracking_terms(&mut g, problem, x, u, s, xref, &tune);
    // Whole-body geometry: link poses at x (stage cost, CBF now) and at phi(w) (CBF next).
    let geometry = problem.kinematics.as_ref().map(|k| Geometry::new(&mut g, problem, k, x));
    if let Some(geo) = &geometry {
        terms.extend(geo.end_effector_cost(&mut g, problem, target, false, &tune));
    }
    let cost = g.sum(terms);
    let cbf = cbf_rows(&mut g, problem, &sz, x, &phi, &p, &tune, geometry.as_ref());
    let tail = tail_rows(&mut g, problem, &sz, &cbf, &p);
    let terminal = terminal_cost(&mut g, problem, x, xref, target, &tune, geometry.as_ref());
    let d = derivatives(&mut g, problem, &sz, &p, cost, &phi, &cbf, &tail, terminal);

    let (mut link_poses, mut sphere_centers, mut end_effector) = (Vec::new(), Vec::new(), None);
    if let (Some(geo), Some(k)) = (&geometry, &problem.kinematics) {
        link_poses = k.links.iter().zip(&geo.links).map(|(l, p)| (l.link.clone(), *p)).collect();
        sphere_centers = (0..k.spheres.len()).map(|i| geo.sphere_center(&mut g, k, i)).collect();
        end_effector = geo.end_effector(&mut g, k);
    }

    StageFunctions {
        link_poses,
        sphere_centers,
        end_effector,
        graph: g,
        sizes: sz,
        phi,
        g: cbf.rows,
        g_tail: tail.rows,
        g_tail_jac: d.g_tail_jac,
        cost,
        cost_grad: d.cost_grad,
        phi_jac: d.phi_jac,
        g_jac: d.g_jac,
        hess: d.hess,
        hess_tail: d.hess_tail,
        terminal,
        terminal_grad: d.terminal_grad,
        terminal_hess: d.terminal_hess,
    }
}

/// The dynamics `phi(w) = x + dt f(x, u) + s`, with the continuous-time kinematics `f(x, u)`:
/// the base's velocity turned by its heading, each joint's velocity control.
fn dynamics(g: &mut Graph, problem: &Problem, sz: &Sizes, x: &[Id], u: &[Id], s: &[Id]) -> Vec<Id> {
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
    (0..sz.nx)
        .map(|i| {
            let step = g.mul(dt, f[i]);
            let next = g.add(x[i], step);
            match s.get(i) {
                Some(&si) => g.add(next, si),
                None => next,
            }
        })
        .collect()
}

/// The stage cost's terms but the end effector's: (x - xref)' Q (x - xref) + u' R u +
/// alpha1 ||s||^2, errors of wrapping states wrapped.
fn tracking_terms(
    g: &mut Graph,
    problem: &Problem,
    x: &[Id],
    u: &[Id],
    s: &[Id],
    xref: &[Id],
    tune: &Tune,
) -> Vec<Id> {
    let mut terms = Vec::new();
    for (i, st) in problem.states.iter().enumerate() {
        let e = tracking_error(g, x[i], xref[i], st.wraps);
        let e2 = g.square(e);
        let q = tune.value(g, &format!("Q.{}", st.name), st.weight);
        terms.push(g.mul(q, e2));
    }
    for (k, c) in problem.controls.iter().enumerate() {
        let u2 = g.square(u[k]);
        let r = tune.value(g, &format!("R.{}", c.name), c.weight);
        terms.push(g.mul(r, u2));
    }
    if let Some(slack) = &problem.dynamics_slack {
        let a1 = tune.value(g, "dynamics_slack.weight", slack.weight);
        for &si in s {
            let s2 = g.square(si);
            terms.push(g.mul(a1, s2));
        }
    }
    terms
}

/// One clearance body: its position now and next, its radius and radius squared, and whether
/// its distance is taken in the plane.
#[derive(Debug, Clone, Copy)]
struct Body {
    now: [Id; 3],
    next: [Id; 3],
    r: Id,
    r2: Id,
    planar: bool,
}

/// The soft CBF rows, with the bodies they keep clear and the decay `1 - gamma`.
struct Cbf {
    rows: Vec<Id>,
    bodies: Vec<Body>,
    decay: Id,
}

/// Soft CBF rows through the dynamics: h(P(phi(w)), o_next) - (1 - gamma) h(P(x), o), for each
/// obstacle point (outer) and clearance body (inner: base points, then spheres).
#[allow(clippy::too_many_arguments)]
fn cbf_rows(
    g: &mut Graph,
    problem: &Problem,
    sz: &Sizes,
    x: &[Id],
    phi: &[Id],
    p: &[Id],
    tune: &Tune,
    geometry: Option<&Geometry>,
) -> Cbf {
    let mut rows = Vec::new();
    // Each body: position now and next, radius, and whether its distance is taken in the plane.
    let mut bodies: Vec<Body> = Vec::new();
    let mut decay = g.constant(1.0);
    if let Some(obs) = &problem.obstacles {
        let base_now = base_pose(problem, x);
        let base_next = base_pose(problem, phi);
        decay = if sz.ntune > 0 {
            let one = g.constant(1.0);
            let gamma = tune.value(g, "obstacles.gamma", obs.gamma);
            g.sub(one, gamma)
        } else {
            g.constant(1.0 - obs.gamma)
        };
        let dim = sz.obs_dim;
        if let (Some(now), Some(next)) = (base_now, base_next) {
            base_bodies(g, sz, obs, tune, now, next, &mut bodies);
        }
        if let (Some(geo), Some(k), true) = (geometry, &problem.kinematics, sz.nsphere > 0) {
            let next = Geometry::new(g, problem, k, phi);
            for (si, sphere) in k.spheres.iter().enumerate().take(sz.nsphere) {
                let a = geo.sphere_center(g, k, si);
                let b = next.sphere_center(g, k, si);
                // r^2 = (radius + margin)^2, the margin run-time data when tuned.
                let (r, r2) = if sz.ntune > 0 {
                    let radius = g.constant(sphere.radius);
                    let margin = tune.value(g, "obstacles.sphere_margin", obs.sphere_margin);
                    let r = g.add(radius, margin);
                    (r, g.square(r))
                } else {
                    let r = sphere.radius + obs.sphere_margin;
                    (g.constant(r), g.constant(r * r))
                };
                bodies.push(Body { now: a, next: b, r, r2, planar: dim == 2 });
            }
        }
        for j in 0..obs.count {
            let o: Vec<Id> = (0..dim).map(|c| p[sz.p_obs + dim * j + c]).collect();
            let on: Vec<Id> = (0..dim).map(|c| p[sz.p_obs_next + dim * j + c]).collect();
            for b in &bodies {
                let h_now = barrier(g, &b.now, &o, b.r2, b.planar);
                let h_next = barrier(g, &b.next, &on, b.r2, b.planar);
                let scaled = g.mul(decay, h_now);
                rows.push(g.sub(h_next, scaled));
            }
        }
    }
    Cbf { rows, bodies, decay }
}

/// The base's clearance points at the base pose now and next, into `bodies`.
fn base_bodies(
    g: &mut Graph,
    sz: &Sizes,
    obs: &Obstacles,
    tune: &Tune,
    now: (Id, Id, Id),
    next: (Id, Id, Id),
    bodies: &mut Vec<Body>,
) {
    let zero = g.constant(0.0);
    // (r, r^2): d_safe, or the point's own radius (a footprint circle): constants, or the
    // run-time value and its square.
    let radius = |g: &mut Graph, name: String, r: f64| {
        if sz.ntune > 0 {
            let d = tune.value(g, &name, r);
            (d, g.square(d))
        } else {
            (g.constant(r), g.constant(r * r))
        }
    };
    let d_safe = radius(g, "obstacles.d_safe".into(), obs.d_safe);
    for pt in &obs.points {
        let (r, r2) = match pt.radius {
            Some(r) => radius(g, format!("obstacles.points.{}.radius", pt.name), r),
            None => d_safe,
        };
        let PointLocation::BaseFrame { x: ox, y: oy } = pt.location;
        let a = point(g, now, (ox, oy));
        let b = point(g, next, (ox, oy));
        bodies.push(Body { now: [a.0, a.1, zero], next: [b.0, b.1, zero], r, r2, planar: true });
    }
}

/// The clearance rows of the stages past the CBF stages (none when `sz.ng_tail` is 0), of the
/// CBF rows' bodies at the next state against the next stage's obstacle points.
fn tail_rows(g: &mut Graph, problem: &Problem, sz: &Sizes, cbf: &Cbf, p: &[Id]) -> TailRows {
    let smoothing = problem.obstacles.as_ref().map_or(tail::SOFTMIN_LENGTH, |o| o.clearance_smoothing);
    if sz.ng_tail == 0 {
        return TailRows { rows: Vec::new(), center_grads: Vec::new() };
    }
    let bodies: Vec<TailBody> =
        cbf.bodies.iter().map(|b| TailBody { next: b.next, r: b.r, r2: b.r2, planar: b.planar }).collect();
    let o_next = &p[sz.p_obs_next..sz.p_obs_next + sz.obs_dim * sz.nobs];
    tail::clearance_rows(g, &bodies, o_next, (sz.nobs, sz.obs_dim), smoothing)
}

/// The terminal cost over x = W[0..nx]: the terminal weights' tracking, and the end effector's.
fn terminal_cost(
    g: &mut Graph,
    problem: &Problem,
    x: &[Id],
    xref: &[Id],
    target: &[Id],
    tune: &Tune,
    geometry: Option<&Geometry>,
) -> Id {
    let mut terms = Vec::new();
    if problem.has_terminal_cost {
        for (i, st) in problem.states.iter().enumerate() {
            let e = tracking_error(g, x[i], xref[i], st.wraps);
            let e2 = g.square(e);
            let q = tune.value(g, &format!("terminal.{}", st.name), st.terminal_weight);
            terms.push(g.mul(q, e2));
        }
    }
    if let Some(geo) = geometry {
        terms.extend(geo.end_effector_cost(g, problem, target, true, tune));
    }
    g.sum(terms)
}

/// The first and second derivatives of the stage and terminal functions.
struct Derivatives {
    cost_grad: Vec<Id>,
    phi_jac: Vec<Id>,
    g_jac: Vec<Id>,
    g_tail_jac: Vec<Id>,
    terminal_grad: Vec<Id>,
    hess: Vec<Id>,
    hess_tail: Vec<Id>,
    terminal_hess: Vec<Id>,
}

/// Differentiates the stage cost, the dynamics, the CBF rows, the clearance rows and the
/// terminal cost: the Jacobians, then the Hessians of the Lagrangians of the CBF stages and of
/// the stages past them.
#[allow(clippy::too_many_arguments)]
fn derivatives(
    g: &mut Graph,
    problem: &Problem,
    sz: &Sizes,
    p: &[Id],
    cost: Id,
    phi: &[Id],
    cbf: &Cbf,
    tail: &TailRows,
    terminal: Id,
) -> Derivatives {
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
    let cost_grad = jac(g, &[cost], sz.nw);
    let phi_jac = jac(g, phi, sz.nw);
    let g_jac = jac(g, &cbf.rows, sz.nw);
    let terminal_grad = jac(g, &[terminal], sz.nx);

    // Lagrangian gradient, then its lower-triangular Jacobian.
    let lam_phi: Vec<Id> = (0..sz.nx).map(|i| g.input(Arg::LamPhi, i)).collect();
    let lam_g: Vec<Id> = (0..sz.ng).map(|i| g.input(Arg::LamG, i)).collect();
    let mut grad_l = Vec::with_capacity(sz.nw);
    let mut grad_l_tail = Vec::with_capacity(sz.nw);
    let npts = sz.nbody - sz.nsphere;
    let soft = soft_gradient(g, problem, sz, &cbf.bodies, cbf.decay, npts, p, &lam_g, &vars, &mut memos);
    let (g_tail_jac, tail_grad) = tail_derivatives(g, sz, cbf, tail, &vars, &mut memos);
    for j in 0..sz.nw {
        let mut t = vec![cost_grad[j]];
        for i in 0..sz.nx {
            t.push(g.mul(lam_phi[i], phi_jac[i * sz.nw + j]));
        }
        let with_tail: Vec<Id> = t.iter().copied().chain([tail_grad[j]]).collect();
        grad_l_tail.push(g.sum(with_tail));
        // Base points row by row (the seed's form, unchanged); spheres factored by body.
        for r in 0..sz.ng {
            if r % sz.nbody < npts {
                t.push(g.mul(lam_g[r], g_jac[r * sz.nw + j]));
            }
        }
        t.push(soft[j]);
        grad_l.push(g.sum(t));
    }
    let hess = symmetric_hessian(g, &grad_l, &vars, &mut memos, sz.nw);
    let hess_tail = symmetric_hessian(g, &grad_l_tail, &vars, &mut memos, sz.nw);
    let terminal_hess = symmetric_hessian(g, &terminal_grad, &vars, &mut memos, sz.nx);
    Derivatives { cost_grad, phi_jac, g_jac, g_tail_jac, terminal_grad, hess, hess_tail, terminal_hess }
}

/// The clearance rows' Jacobian (`ng_tail x nw`) and their part of the Lagrangian gradient,
/// `sum_b lam_b grad c_b`, both through the chain rule at the body centres: `grad c_b = J_b'
/// (d c_b / d p)`, with `J_b` the centre's Jacobian. Differentiating that sum again gives the
/// centres' second derivatives once per body, not once per obstacle point.
fn tail_derivatives(
    g: &mut Graph,
    sz: &Sizes,
    cbf: &Cbf,
    tail: &TailRows,
    vars: &[Input],
    memos: &mut [HashMap<Id, Id>],
) -> (Vec<Id>, Vec<Id>) {
    let zero = g.constant(0.0);
    let mut jac = vec![zero; tail.rows.len() * sz.nw];
    let mut grad = vec![zero; sz.nw];
    for (b, (body, dc)) in cbf.bodies.iter().zip(&tail.center_grads).enumerate().take(tail.rows.len()) {
        let lam = g.input(Arg::LamG, b);
        for (k, memo) in memos.iter_mut().enumerate().take(sz.nw) {
            let mut terms = Vec::new();
            for i in 0..3 {
                if g.is_zero(dc[i]) {
                    continue;
                }
                let d = g.diff(body.next[i], vars[k], memo);
                if !g.is_zero(d) {
                    terms.push(g.mul(dc[i], d));
                }
            }
            let e = g.sum(terms);
            jac[b * sz.nw + k] = e;
            let t = g.mul(lam, e);
            grad[k] = g.add(grad[k], t);
        }
    }
    (jac, grad)
}

/// The soft rows' part of the Lagrangian gradient, `sum_r lam_r grad g_r`, factored by body.
///
/// With `h = |c - o|^2 - r^2`, `grad g_{jb} = 2 J_next' (c_next - o'_j) - 2 (1 - gamma) J_now'
/// (c_now - o_j)`, so summed over the obstacle points with their multipliers it is
/// `2 J_next' B_next - 2 (1 - gamma) J_now' B_now` with `B = A c - sum_j lam_j o_j` and `A =
/// sum_j lam_j`. Written this way, its derivative (the soft rows' Hessian) is
/// `2 sum_i (A J_i' J_i + B_i Hess c_i)` per body: the second derivatives of each body's
/// position once, however many obstacle points there are, instead of once per row. Used for the
/// collision spheres (whose second derivatives are those of the forward kinematics); the first
/// `skip` bodies (the base points, whose rows are cheap) keep the row-by-row form.
#[allow(clippy::too_many_arguments)]
fn soft_gradient(
    g: &mut Graph,
    problem: &Problem,
    sz: &Sizes,
    bodies: &[Body],
    decay: Id,
    skip: usize,
    p: &[Id],
    lam_g: &[Id],
    vars: &[Input],
    memos: &mut [HashMap<Id, Id>],
) -> Vec<Id> {
    let zero = g.constant(0.0);
    let mut out = vec![zero; sz.nw];
    let Some(obs) = &problem.obstacles else { return out };
    let (dim, nb) = (sz.obs_dim, bodies.len());
    let two = g.constant(2.0);
    let minus_two_decay = if sz.ntune > 0 {
        let m2 = g.constant(-2.0);
        g.mul(m2, decay)
    } else {
        g.constant(-2.0 * (1.0 - obs.gamma))
    };
    for (b, body) in bodies.iter().enumerate().skip(skip) {
        let (now, next) = (&body.now, &body.next);
        let dims = if body.planar { 2 } else { dim.min(3) };
        let lams: Vec<Id> = (0..obs.count).map(|j| lam_g[j * nb + b]).collect();
        let a = g.sum(lams.iter().copied());
        for (pos, off, scale) in [(next, sz.p_obs_next, two), (now, sz.p_obs, minus_two_decay)] {
            for i in 0..dims {
                // B_i = A c_i - sum_j lam_j o_ji
                let ac = g.mul(a, pos[i]);
                let lo: Vec<Id> = (0..obs.count).map(|j| g.mul(lams[j], p[off + dim * j + i])).collect();
                let lo = g.sum(lo);
                let bi = g.sub(ac, lo);
                let coeff = g.mul(scale, bi);
                for (k, memo) in memos.iter_mut().enumerate().take(sz.nw) {
                    let d = g.diff(pos[i], vars[k], memo);
                    if g.is_zero(d) {
                        continue;
                    }
                    let t = g.mul(coeff, d);
                    out[k] = g.add(out[k], t);
                }
            }
        }
    }
    out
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

/// `h(p, o) = ||p - o||^2 - r^2` (`r2 = r^2`), in the plane or in space.
pub(crate) fn barrier(g: &mut Graph, p: &[Id; 3], o: &[Id], r2: Id, planar: bool) -> Id {
    let dims = if planar { 2 } else { o.len().min(3) };
    let squares: Vec<Id> = (0..dims)
        .map(|c| {
            let d = g.sub(p[c], o[c]);
            g.square(d)
        })
        .collect();
    let d2 = g.sum(squares);
    g.sub(d2, r2)
}

/// The base pose `(x, y, theta)` read from `x` (a state vector's nodes), if the base moves.
fn base_pose(problem: &Problem, x: &[Id]) -> Option<(Id, Id, Id)> {
    match (
        problem.state_index(StateKind::BaseX),
        problem.state_index(StateKind::BaseY),
        problem.state_index(StateKind::BaseHeading),
    ) {
        (Some(ix), Some(iy), Some(ith)) if problem.base != BaseKind::Fixed => Some((x[ix], x[iy], x[ith])),
        _ => None,
    }
}

/// The link poses of a problem's kinematics in the map frame, for one state vector's nodes.
pub struct Geometry {
    /// Pose of each link of [`mpc_spec::Kinematics::links`].
    pub links: Vec<Pose>,
}

impl Geometry {
    /// The map-frame poses of every link the problem uses, at the state `x` (nodes).
    pub fn new(g: &mut Graph, problem: &Problem, k: &Kinematics, x: &[Id]) -> Geometry {
        let base = match base_pose(problem, x) {
            Some((bx, by, th)) => Pose::planar(g, bx, by, th),
            None => Pose::identity(g),
        };
        // The chain's root sits at `base.root_offset` in the base frame (no node for none).
        let base = if problem.root_offset == [0.0; 3] {
            base
        } else {
            let p = base.apply_const(g, problem.root_offset);
            Pose { r: base.r, p }
        };
        let links = k.links.iter().map(|path| fk::link_pose(g, &base, path, x)).collect();
        Geometry { links }
    }

    /// Map-frame centre of sphere `i`.
    pub fn sphere_center(&self, g: &mut Graph, k: &Kinematics, i: usize) -> [Id; 3] {
        let s = &k.spheres[i];
        self.links[s.link].apply_const(g, s.center)
    }

    /// Map-frame position of the end-effector point and the link's rotation, if there is a task.
    pub fn end_effector(&self, g: &mut Graph, k: &Kinematics) -> Option<([Id; 3], [[Id; 3]; 3])> {
        let e = k.end_effector.as_ref()?;
        let pose = &self.links[e.link];
        Some((pose.apply_const(g, e.offset), pose.r))
    }

    /// The end-effector cost terms against the target `t = [p (3), q (4: w, x, y, z)]`:
    /// `w_p |p - p_t|^2 + w_o |R - R(q_t)|_F^2`, the Frobenius distance written as
    /// `2 (3 - sum_ij R(q_t)_ij R_ij)` (equal for rotations; `R(q_t)` assumes a unit quaternion).
    fn end_effector_cost(
        &self,
        g: &mut Graph,
        problem: &Problem,
        t: &[Id],
        terminal: bool,
        tune: &Tune,
    ) -> Vec<Id> {
        let Some(k) = &problem.kinematics else { return Vec::new() };
        let (Some(e), Some((pos, rot))) = (&k.end_effector, self.end_effector(g, k)) else {
            return Vec::new();
        };
        if t.len() < 7 {
            return Vec::new();
        }
        let (wp, wo, np, no) = if terminal {
            (
                e.terminal_position_weight,
                e.terminal_orientation_weight,
                "end_effector.terminal_position_weight",
                "end_effector.terminal_orientation_weight",
            )
        } else {
            (
                e.position_weight,
                e.orientation_weight,
                "end_effector.position_weight",
                "end_effector.orientation_weight",
            )
        };
        let mut terms = Vec::new();
        if wp > 0.0 {
            let w = tune.value(g, np, wp);
            for c in 0..3 {
                let d = g.sub(pos[c], t[c]);
                let d2 = g.square(d);
                terms.push(g.mul(w, d2));
            }
        }
        if wo > 0.0 {
            let target = quaternion_matrix(g, [t[3], t[4], t[5], t[6]]);
            let mut dots = Vec::new();
            for i in 0..3 {
                for j in 0..3 {
                    dots.push(g.mul(target[i][j], rot[i][j]));
                }
            }
            let dot = g.sum(dots);
            let three = g.constant(3.0);
            let gap = g.sub(three, dot);
            let w = if tune.index.contains_key(no) {
                let two = g.constant(2.0);
                let w = tune.value(g, no, wo);
                g.mul(two, w)
            } else {
                g.constant(2.0 * wo)
            };
            terms.push(g.mul(w, gap));
        }
        terms
    }
}

/// The rotation matrix of a unit quaternion `(w, x, y, z)`, as nodes.
fn quaternion_matrix(g: &mut Graph, q: [Id; 4]) -> [[Id; 3]; 3] {
    let [w, x, y, z] = q;
    let two = g.constant(2.0);
    let one = g.constant(1.0);
    let mut pr = |a: Id, b: Id| {
        let m = g.mul(a, b);
        g.mul(two, m)
    };
    let (xx, yy, zz) = (pr(x, x), pr(y, y), pr(z, z));
    let (xy, xz, yz) = (pr(x, y), pr(x, z), pr(y, z));
    let (wx, wy, wz) = (pr(w, x), pr(w, y), pr(w, z));
    let diag = |g: &mut Graph, a: Id, b: Id| {
        let s = g.add(a, b);
        g.sub(one, s)
    };
    let d0 = diag(g, yy, zz);
    let d1 = diag(g, xx, zz);
    let d2 = diag(g, xx, yy);
    [
        [d0, g.sub(xy, wz), g.add(xz, wy)],
        [g.add(xy, wz), d1, g.sub(yz, wx)],
        [g.sub(xz, wy), g.add(yz, wx), d2],
    ]
}
