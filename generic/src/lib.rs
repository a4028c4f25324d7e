//! The generic solver path: the whole-body MPC NLP of a validated spec, solved at run time with no
//! code generation, by sequential quadratic programming with [Clarabel](clarabel) as the QP engine.
//!
//! # The NLP
//! Exactly the one `mpc_runtime::problem` documents: stage vectors `w_k = [x_k, u_k, s_k]` for
//! `k < N`, the final state `x_N` and the soft-row slacks `sigma_k` (`k < M`);
//! `min sum_k l(w_k, p_k) + alpha2 sum_k ||sigma_k||^2 + l_N(x_N)` subject to `x_0 = x0`,
//! `x_{k+1} = phi(w_k)`, box bounds on `w_k` and `x_N`, and `g(w_k, p_k) + sigma_k >= 0`.
//! Sizes are known only at run time: the stage functions come from
//! [`mpc_codegen::ocp::build`], compiled into flat [`tape::Tape`]s.
//!
//! # Algorithm
//! Each SQP iteration solves one sparse convex QP on the whole horizon for the step `d`:
//! `min 1/2 d' H d + grad f' d` subject to the linearized constraints `A d + c(z) {= 0, <= 0}`,
//! written for Clarabel as `A d + s = -c(z)` with a zero cone (the `x_0` and dynamics rows) and a
//! nonnegative cone (box rows, then soft rows). Every constraint is written `c(z) = 0` or
//! `c(z) <= 0` with `A = dc/dz`, so Clarabel's duals `y` are the NLP multipliers of
//! `L = f + y' c` directly.
//!
//! - **Convexification.** The Lagrangian is separable by stage, so its Hessian is block diagonal:
//!   one `nw x nw` block per stage (the exact Hessian of `l + lam_phi' phi + lam_g' g` with
//!   `lam_phi = -y_dyn`, `lam_g = -y_soft`), the terminal block, and `2 alpha2 I` for `sigma`.
//!   Each block is projected onto the PSD cone by clipping its negative eigenvalues to zero. The
//!   projection is done per connected component of the block's structural sparsity (for the seed:
//!   the base states and controls form one component, each arm joint its own), so the pattern of
//!   `P` is fixed and the Clarabel solver is updated in place: created once per solve
//!   ([`GenericConfig::Baseline`]) or once for all solves ([`GenericConfig::Tuned`]). Where
//!   the exact blocks are PSD (a Cholesky test), the step is the exact-Hessian SQP step.
//! - **Globalization.** An l1 merit `f + nu (sum |c_eq| + sum max(c_ineq, 0))` with Armijo
//!   backtracking. `nu` only grows, to at least `1.1 max |y_qp|`. A rejected full step first tries
//!   a second-order correction (one more QP with the same matrices and `b = A d - c(z + d)`), which
//!   avoids the Maratos effect of the curved CBF rows. Box rows are linear and every iterate
//!   satisfies them.
//! - **Termination.** At each iterate `z` with multipliers `y` (those of the last QP, blended by
//!   the step length), as IPOPT with `s_max = 100`:
//!   primal `max(|c_eq|, max(c_ineq, 0)) <= tol`,
//!   stationarity `||grad f + A' y||_inf / s_d <= tol`,
//!   complementarity `max |y_i c_i| (inequalities) / s_c <= tol`, with
//!   `s_d = max(s_max, ||y||_1 / (n_rows + n_vars)) / s_max` and
//!   `s_c = max(s_max, ||y_ineq||_1 / n_ineq) / s_max`.
//!
//! # Layouts
//! `x0` `[NX]`; `xref` `[(N+1) x NX]` stage-major; `obstacles` `[NOBS][N+1][D]` obstacle-major (D = 2 or 3); end-effector targets through
//! [`GenericSolver::set_targets`].
//! The solution: `X` `[(N+1) x NX]`, `U` `[N x NU]`, dynamics slacks `[N x NS]`, soft-row slacks
//! `sigma` `[M x NG]`, all stage-major.

pub mod psd;
pub mod tape;

use std::path::Path;
use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use mpc_codegen::ocp::{self, Sizes, StageFunctions};
use mpc_codegen::sym::{Graph, Id};
use mpc_spec::Problem;

use crate::psd::PsdProjector;
use crate::tape::{Inputs, Tape};

/// The IPOPT scaling constant of the dual and complementarity residuals.
pub const S_MAX: f64 = 100.0;

/// How the generic solver drives Clarabel (see [`GenericSettings::config`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GenericConfig {
    /// The original configuration: a new Clarabel solver (with its symbolic KKT factorization
    /// and its equilibration) at the start of every solve, updated in place across that solve's
    /// SQP iterations; QPs solved to [`GenericSettings::qp_tolerance`] (1e-10 by default).
    #[default]
    Baseline,
    /// The generic solver at its best: one Clarabel solver kept across SQP iterations *and*
    /// solves, its data replaced through `update_P`, `update_A`, `update_q`, `update_b` (the
    /// pattern is fixed: structural zeros stay explicit, presolve is off, zeros are not dropped,
    /// as Clarabel's documentation requires for updates), so the symbolic factorization and the
    /// allocations happen once; QPs solved to [`TUNED_QP_RATIO`] times the outer tolerance
    /// (`qp_tolerance` is not used). Equilibration is off: Clarabel reapplies the scaling of
    /// the first QP to every update, and that stale scaling stalled the SQP (stationarity stuck
    /// at 5e-8 on the `27_random_1` fixture at tolerance 1e-8, after 26 solves on one solver).
    /// A reused solver whose QP fails is replaced by a fresh one, once per QP.
    Tuned,
}

/// The QP tolerance of [`GenericConfig::Tuned`] as a fraction of the outer tolerance (a tenth
/// took 162 SQP iterations instead of 55 on the `29_random_3` fixture at tolerance 1e-8).
pub const TUNED_QP_RATIO: f64 = 0.01;

/// Settings of the generic solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GenericSettings {
    /// Tolerance on every scaled KKT residual.
    pub tolerance: f64,
    /// SQP iteration limit (QP solves, not counting second-order corrections).
    pub max_iterations: usize,
    /// How Clarabel is set up and reused.
    pub config: GenericConfig,
    /// Absolute and relative gap and feasibility tolerance of the Clarabel QPs
    /// ([`GenericConfig::Baseline`] only).
    pub qp_tolerance: f64,
    /// Clarabel's iteration limit per QP.
    pub qp_max_iterations: u32,
    /// Whether a rejected full step tries a second-order correction.
    pub second_order_correction: bool,
}

impl GenericSettings {
    /// The defaults for a problem: the spec's tolerance and iteration limit,
    /// [`GenericConfig::Baseline`].
    pub fn of(problem: &Problem) -> GenericSettings {
        GenericSettings {
            tolerance: problem.solver.tolerance,
            max_iterations: problem.solver.max_iterations.max(1),
            config: GenericConfig::Baseline,
            qp_tolerance: 1e-10,
            qp_max_iterations: 200,
            second_order_correction: true,
        }
    }

    /// The QP tolerance a solve uses: [`GenericSettings::qp_tolerance`] for
    /// [`GenericConfig::Baseline`], [`TUNED_QP_RATIO`] times the tolerance for
    /// [`GenericConfig::Tuned`].
    pub fn effective_qp_tolerance(&self) -> f64 {
        match self.config {
            GenericConfig::Baseline => self.qp_tolerance,
            GenericConfig::Tuned => TUNED_QP_RATIO * self.tolerance,
        }
    }
}

/// Outcome of a solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GenericStatus {
    /// Every scaled KKT residual is within the tolerance.
    Converged,
    /// The iteration limit was reached; the last iterate is returned.
    IterationLimit,
    /// A QP was reported infeasible (e.g. `x0` outside the state bounds); the last iterate is
    /// returned.
    Infeasible,
    /// A QP failed, an evaluation was not finite or the line search broke down.
    NumericalError,
    /// An input was non-finite or wrongly sized; nothing was solved and the previous solution is
    /// kept.
    InvalidInput,
}

/// Scaled KKT residuals of an iterate (see the crate docs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Kkt {
    /// Largest constraint violation (unscaled).
    pub primal: f64,
    /// `||grad f + A' y||_inf / s_d`.
    pub stationarity: f64,
    /// `max |y_i c_i| / s_c` over the inequalities.
    pub complementarity: f64,
}

impl Kkt {
    /// The largest of the three residuals.
    pub fn max(&self) -> f64 {
        self.primal.max(self.stationarity).max(self.complementarity)
    }
}

/// What a solve reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GenericReport {
    /// Outcome.
    pub status: GenericStatus,
    /// SQP iterations (QPs solved, not counting second-order corrections).
    pub iterations: usize,
    /// Clarabel iterations over all QPs of the solve.
    pub qp_iterations: usize,
    /// QPs solved (SQP steps, second-order corrections tried, retries on a fresh solver).
    pub qp_solves: usize,
    /// Second-order corrections accepted.
    pub second_order_corrections: usize,
    /// Final KKT residuals.
    pub kkt: Kkt,
    /// Objective `J` at the returned point.
    pub objective: f64,
    /// Wall time of the solve (s).
    pub solve_time: f64,
    /// Part of `solve_time` spent evaluating the stage functions through the tapes (values,
    /// Jacobians, Hessians, with their scatter into the QP data), s.
    pub eval_time: f64,
    /// Clarabel solvers created in this solve (with their symbolic factorization): 1 for
    /// [`GenericConfig::Baseline`]; 0 for [`GenericConfig::Tuned`] after its first solve.
    pub qp_setups: usize,
}

/// A primal (and optionally dual) initial guess. Empty slices mean the cold-start default for
/// that part: `X = x0` repeated, `U = 0`, slacks `0`, `sigma = 0`, multipliers `0`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Guess<'a> {
    /// States `[(N+1) x NX]`.
    pub x: &'a [f64],
    /// Controls `[N x NU]`.
    pub u: &'a [f64],
    /// Dynamics slacks `[N x NS]`.
    pub slacks: &'a [f64],
    /// Soft-row slacks `[M x NG]`.
    pub sigma: &'a [f64],
    /// Multipliers in the solver's row layout, as [`GenericSolver::duals`] returns them.
    pub duals: &'a [f64],
}

/// How a solve starts.
#[derive(Debug, Clone, Copy)]
pub enum WarmStart<'a> {
    /// From a given guess.
    Guess(Guess<'a>),
    /// From the previous solution, primal and dual (cold if there is none).
    Previous,
    /// From the previous solution shifted by one stage, primal and dual (cold if there is none).
    Shifted,
}

/// One box row: variable, whether it is an upper bound, the bound.
#[derive(Debug, Clone, Copy)]
struct BoxRow {
    var: usize,
    upper: bool,
    bound: f64,
}

/// A CSC pattern with the position of each triplet (in emission order).
#[derive(Debug, Clone)]
struct Csc {
    m: usize,
    n: usize,
    colptr: Vec<usize>,
    rowval: Vec<usize>,
    perm: Vec<usize>,
    nzval: Vec<f64>,
}

impl Csc {
    fn new(m: usize, n: usize, rows: &[usize], cols: &[usize]) -> Csc {
        let mut order: Vec<usize> = (0..rows.len()).collect();
        order.sort_by_key(|&t| (cols[t], rows[t]));
        let mut colptr = vec![0; n + 1];
        for &c in cols {
            colptr[c + 1] += 1;
        }
        for j in 0..n {
            colptr[j + 1] += colptr[j];
        }
        let mut perm = vec![0; rows.len()];
        let rowval = order.iter().map(|&t| rows[t]).collect();
        for (pos, &t) in order.iter().enumerate() {
            perm[t] = pos;
        }
        Csc { m, n, colptr, rowval, perm, nzval: vec![0.0; rows.len()] }
    }

    fn set(&mut self, vals: &[f64]) {
        for (t, &v) in vals.iter().enumerate() {
            self.nzval[self.perm[t]] = v;
        }
    }

    fn matrix(&self) -> CscMatrix<f64> {
        CscMatrix::new(self.m, self.n, self.colptr.clone(), self.rowval.clone(), self.nzval.clone())
    }

    /// `out = A x`.
    fn mul(&self, x: &[f64], out: &mut [f64]) {
        out.iter_mut().for_each(|o| *o = 0.0);
        for j in 0..self.n {
            for p in self.colptr[j]..self.colptr[j + 1] {
                out[self.rowval[p]] += self.nzval[p] * x[j];
            }
        }
    }

    /// `out += A' y`.
    fn mul_t_add(&self, y: &[f64], out: &mut [f64]) {
        for j in 0..self.n {
            let mut s = 0.0;
            for p in self.colptr[j]..self.colptr[j + 1] {
                s += self.nzval[p] * y[self.rowval[p]];
            }
            out[j] += s;
        }
    }
}

fn nonzero_lower(graph: &Graph, h: &[Id], n: usize) -> Vec<(usize, usize)> {
    let mut nz = Vec::new();
    for r in 0..n {
        for c in 0..=r {
            if !graph.is_zero(h[r * n + c]) {
                nz.push((r, c));
            }
        }
    }
    nz
}

fn nonzero_dense(graph: &Graph, j: &[Id], ncols: usize) -> Vec<(usize, usize)> {
    (0..j.len()).filter(|&e| !graph.is_zero(j[e])).map(|e| (e / ncols, e % ncols)).collect()
}

/// The stage functions of a problem compiled into [`Tape`]s, with their sparsity: what the
/// generic path evaluates where the generated one calls its kernels (`mpc_runtime::Ocp`). The
/// same outputs as the generated `stage_values`, `stage_jacobians` and `stage_hessian`, written
/// compressed (one entry per structural nonzero, in the order of the `*_nz` lists) instead of
/// into dense blocks; `tests/tests/kernels.rs` checks that both agree.
#[derive(Debug, Clone)]
pub struct StageKernels {
    /// `[phi (nx), g (ng), l]`.
    values: Tape,
    /// `[grad l at grad_nz, phi_jac at phi_nz, g_jac at g_nz]`.
    jacobians: Tape,
    /// Stage Lagrangian Hessian at `hess_nz` (lower triangle).
    hessian: Tape,
    /// `[l_N, grad l_N at tgrad_nz]`.
    terminal: Tape,
    /// Terminal Hessian at `thess_nz` (lower triangle).
    terminal_hessian: Tape,
    grad_nz: Vec<usize>,
    phi_nz: Vec<(usize, usize)>,
    g_nz: Vec<(usize, usize)>,
    hess_nz: Vec<(usize, usize)>,
    tgrad_nz: Vec<usize>,
    thess_nz: Vec<(usize, usize)>,
    sizes: Sizes,
}

impl StageKernels {
    /// The tapes of a validated problem's stage functions ([`mpc_codegen::ocp::build`]).
    pub fn new(problem: &Problem) -> StageKernels {
        StageKernels::of(&ocp::build(problem))
    }

    fn of(f: &StageFunctions) -> StageKernels {
        let sz = f.sizes;
        let g = &f.graph;
        let grad_nz: Vec<usize> = (0..sz.nw).filter(|&i| !g.is_zero(f.cost_grad[i])).collect();
        let phi_nz = nonzero_dense(g, &f.phi_jac, sz.nw);
        let g_nz = nonzero_dense(g, &f.g_jac, sz.nw);
        let hess_nz = nonzero_lower(g, &f.hess, sz.nw);
        let tgrad_nz: Vec<usize> = (0..sz.nx).filter(|&i| !g.is_zero(f.terminal_grad[i])).collect();
        let thess_nz = nonzero_lower(g, &f.terminal_hess, sz.nx);
        let mut vals: Vec<Id> = f.phi.clone();
        vals.extend(&f.g);
        vals.push(f.cost);
        let mut jac: Vec<Id> = grad_nz.iter().map(|&i| f.cost_grad[i]).collect();
        jac.extend(phi_nz.iter().map(|&(r, c)| f.phi_jac[r * sz.nw + c]));
        jac.extend(g_nz.iter().map(|&(r, c)| f.g_jac[r * sz.nw + c]));
        let hess: Vec<Id> = hess_nz.iter().map(|&(r, c)| f.hess[r * sz.nw + c]).collect();
        let mut term = vec![f.terminal];
        term.extend(tgrad_nz.iter().map(|&i| f.terminal_grad[i]));
        let thess: Vec<Id> = thess_nz.iter().map(|&(r, c)| f.terminal_hess[r * sz.nx + c]).collect();
        StageKernels {
            values: Tape::new(g, &vals),
            jacobians: Tape::new(g, &jac),
            hessian: Tape::new(g, &hess),
            terminal: Tape::new(g, &term),
            terminal_hessian: Tape::new(g, &thess),
            grad_nz,
            phi_nz,
            g_nz,
            hess_nz,
            tgrad_nz,
            thess_nz,
            sizes: sz,
        }
    }

    /// The problem sizes.
    pub fn sizes(&self) -> Sizes {
        self.sizes
    }

    /// Stage values at `w` (NW) with parameters `p` (NP) into `out` (`NX + NG + 1`):
    /// `[phi(w), g(w, p), l(w, p)]`.
    pub fn values(&mut self, w: &[f64], p: &[f64], out: &mut [f64]) {
        self.values.eval(&Inputs { w, p, ..Default::default() }, out);
    }

    /// Number of outputs of [`StageKernels::values`].
    pub fn values_len(&self) -> usize {
        self.values.len()
    }

    /// Stage first derivatives into `out` ([`StageKernels::jacobians_len`]): the cost gradient
    /// at [`StageKernels::grad_nz`], then `d phi / d w` at [`StageKernels::phi_jac_nz`], then
    /// `d g / d w` at [`StageKernels::g_jac_nz`].
    pub fn jacobians(&mut self, w: &[f64], p: &[f64], out: &mut [f64]) {
        self.jacobians.eval(&Inputs { w, p, ..Default::default() }, out);
    }

    /// Number of outputs of [`StageKernels::jacobians`].
    pub fn jacobians_len(&self) -> usize {
        self.jacobians.len()
    }

    /// Hessian of the stage Lagrangian `l + lam_phi' phi + lam_g' g` at
    /// [`StageKernels::hess_nz`] (lower triangle) into `out` ([`StageKernels::hessian_len`]).
    pub fn hessian(&mut self, w: &[f64], p: &[f64], lam_phi: &[f64], lam_g: &[f64], out: &mut [f64]) {
        self.hessian.eval(&Inputs { w, p, lam_phi, lam_g }, out);
    }

    /// Number of outputs of [`StageKernels::hessian`].
    pub fn hessian_len(&self) -> usize {
        self.hessian.len()
    }

    /// Operations evaluated by one call of the values, Jacobian and Hessian tapes.
    pub fn ops(&self) -> [usize; 3] {
        [self.values.ops(), self.jacobians.ops(), self.hessian.ops()]
    }

    /// Structural nonzeros of the stage cost gradient.
    pub fn grad_nz(&self) -> &[usize] {
        &self.grad_nz
    }

    /// Structural nonzeros `(row, col)` of `d phi / d w`.
    pub fn phi_jac_nz(&self) -> &[(usize, usize)] {
        &self.phi_nz
    }

    /// Structural nonzeros `(row, col)` of `d g / d w`.
    pub fn g_jac_nz(&self) -> &[(usize, usize)] {
        &self.g_nz
    }

    /// Structural nonzeros `(row, col)` (lower triangle) of the stage Lagrangian Hessian.
    pub fn hess_nz(&self) -> &[(usize, usize)] {
        &self.hess_nz
    }
}

/// The SQP loop's work vectors.
#[derive(Debug, Clone, Default)]
struct SqpBuffers {
    b: Vec<f64>,
    ad: Vec<f64>,
    ztrial: Vec<f64>,
    ctrial: Vec<f64>,
    yqp: Vec<f64>,
    d: Vec<f64>,
}

/// The generic SQP + Clarabel solver of one problem.
pub struct GenericSolver {
    sz: Sizes,
    alpha2: f64,
    /// Solver settings; may be changed between solves.
    pub settings: GenericSettings,
    k: StageKernels,
    stage_proj: PsdProjector,
    term_proj: PsdProjector,
    boxes: Vec<BoxRow>,
    /// Box rows per stage `w_k` (the first `N * box_per_stage` box rows, stage-major).
    box_per_stage: usize,
    nvar: usize,
    n_eq: usize,
    n_rows: usize,
    /// The speed-norm limit `(index of vx in w, of vy, V)` of an omnidirectional base: one row
    /// `c = (vx^2 + vy^2 - V^2) / (2 V) <= 0` per stage, the last `N` rows.
    norm: Option<(usize, usize, f64)>,
    a: Csc,
    p: Csc,
    /// End-effector targets `(N + 1) x NT` ([`GenericSolver::set_targets`]).
    targets: Vec<f64>,
    // Per-solve buffers.
    params: Vec<f64>,
    z: Vec<f64>,
    y: Vec<f64>,
    c: Vec<f64>,
    grad: Vec<f64>,
    jphi: Vec<f64>,
    jg: Vec<f64>,
    hbuf: Vec<f64>,
    tmp: Vec<f64>,
    a_vals: Vec<f64>,
    p_vals: Vec<f64>,
    /// The SQP loop's vectors, kept across solves.
    bufs: SqpBuffers,
    /// The stationarity residual and one stage's multipliers.
    resid: Vec<f64>,
    lam_phi: Vec<f64>,
    lam_g: Vec<f64>,
    /// Time spent in the tapes during the current solve (s).
    eval_time: f64,
    /// [`GenericConfig::Tuned`]: the Clarabel solver kept across solves, with the QP tolerance
    /// and iteration limit it was set up with.
    qp: Option<(DefaultSolver<f64>, f64, u32)>,
    has_solution: bool,
    sol_x: Vec<f64>,
    sol_u: Vec<f64>,
    sol_s: Vec<f64>,
    sol_sigma: Vec<f64>,
}

impl std::fmt::Debug for GenericSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GenericSolver").field("sizes", &self.sz).field("settings", &self.settings).finish()
    }
}

impl GenericSolver {
    /// Loads the spec at `path` through [`mpc_spec::load`] and builds its solver (as
    /// [`GenericSolver::new`]).
    ///
    /// The spec is validated once, in `mpc-spec`, exactly as the generator (`mpc_codegen::Builder`)
    /// validates it: the generic path accepts the specs the generator accepts and rejects the
    /// others with the same [`mpc_spec::Report`] (every problem found, rendered identically).
    /// Relative paths are kept as given, as in the generator's diagnostics.
    ///
    /// # Errors
    /// The loader's report when the spec (or its URDF) is unreadable or invalid.
    pub fn from_spec(path: impl AsRef<Path>) -> Result<GenericSolver, mpc_spec::Report> {
        mpc_spec::load(path).map(|problem| GenericSolver::new(&problem))
    }

    /// Builds the solver of a validated problem with [`GenericSettings::of`] the problem.
    pub fn new(problem: &Problem) -> GenericSolver {
        let k = StageKernels::new(problem);
        let sz = k.sizes;
        let stage_proj = PsdProjector::new(sz.nw, &k.hess_nz);
        let term_proj = PsdProjector::new(sz.nx, &k.thess_nz);

        // Bounds.
        let mut lw = vec![f64::NEG_INFINITY; sz.nw];
        let mut uw = vec![f64::INFINITY; sz.nw];
        for (i, st) in problem.states.iter().enumerate() {
            if st.bounded {
                lw[i] = st.position_lower;
                uw[i] = st.position_upper;
            }
        }
        for (j, c) in problem.controls.iter().enumerate() {
            lw[sz.nx + j] = c.lower;
            uw[sz.nx + j] = c.upper;
        }
        if let Some(s) = &problem.dynamics_slack {
            for i in 0..sz.ns {
                lw[sz.nx + sz.nu + i] = s.lower;
                uw[sz.nx + sz.nu + i] = s.upper;
            }
        }
        let mut boxes = Vec::new();
        let push = |boxes: &mut Vec<BoxRow>, var: usize, lo: f64, hi: f64| {
            if lo.is_finite() {
                boxes.push(BoxRow { var, upper: false, bound: lo });
            }
            if hi.is_finite() {
                boxes.push(BoxRow { var, upper: true, bound: hi });
            }
        };
        for st in 0..sz.n {
            for i in 0..sz.nw {
                push(&mut boxes, st * sz.nw + i, lw[i], uw[i]);
            }
        }
        let box_per_stage = boxes.len().checked_div(sz.n).unwrap_or(0);
        for i in 0..sz.nx {
            push(&mut boxes, sz.n * sz.nw + i, lw[i], uw[i]);
        }

        let nvar = sz.n * sz.nw + sz.nx + sz.m * sz.ng;
        let n_eq = (sz.n + 1) * sz.nx;
        let norm = match (
            problem.max_speed,
            problem.control_index(mpc_spec::ControlKind::BaseVx),
            problem.control_index(mpc_spec::ControlKind::BaseVy),
        ) {
            (Some(v), Some(ix), Some(iy)) => Some((sz.nx + ix, sz.nx + iy, v)),
            _ => None,
        };
        let n_norm = if norm.is_some() { sz.n } else { 0 };
        let n_rows = n_eq + boxes.len() + sz.m * sz.ng + n_norm;
        let alpha2 = problem.obstacles.as_ref().map_or(0.0, |o| o.slack_weight);

        let tmp_len = [&k.values, &k.jacobians, &k.hessian, &k.terminal, &k.terminal_hessian]
            .iter()
            .map(|t| t.len())
            .max()
            .unwrap_or(0);
        let mut solver = GenericSolver {
            sz,
            alpha2,
            settings: GenericSettings::of(problem),
            k,
            stage_proj,
            term_proj,
            boxes,
            box_per_stage,
            nvar,
            n_eq,
            n_rows,
            norm,
            a: Csc::new(0, 0, &[], &[]),
            p: Csc::new(0, 0, &[], &[]),
            targets: (0..(sz.n + 1) * sz.nt).map(|i| if i % 7 == 3 { 1.0 } else { 0.0 }).collect(),
            // Every stage's parameters end with the run-time problem data: the spec's values.
            params: {
                let defaults: Vec<f64> = ocp::tuning_layout(problem).iter().map(|e| e.default).collect();
                let mut p = vec![0.0; (sz.n + 1) * sz.np];
                if sz.ntune == defaults.len() {
                    for pk in p.chunks_exact_mut(sz.np) {
                        pk[sz.p_tune..sz.p_tune + sz.ntune].copy_from_slice(&defaults);
                    }
                }
                p
            },
            z: vec![0.0; nvar],
            y: vec![0.0; n_rows],
            c: vec![0.0; n_rows],
            grad: vec![0.0; nvar],
            jphi: vec![0.0; sz.n * sz.nx * sz.nw],
            jg: vec![0.0; sz.m * sz.ng * sz.nw],
            hbuf: vec![0.0; sz.n * sz.nw * sz.nw + sz.nx * sz.nx],
            tmp: vec![0.0; tmp_len],
            a_vals: Vec::new(),
            p_vals: Vec::new(),
            bufs: SqpBuffers {
                b: vec![0.0; n_rows],
                ad: vec![0.0; n_rows],
                ztrial: vec![0.0; nvar],
                ctrial: vec![0.0; n_rows],
                yqp: vec![0.0; n_rows],
                d: vec![0.0; nvar],
            },
            resid: vec![0.0; nvar],
            lam_phi: vec![0.0; sz.nx],
            lam_g: vec![0.0; sz.ng],
            eval_time: 0.0,
            qp: None,
            has_solution: false,
            sol_x: vec![0.0; (sz.n + 1) * sz.nx],
            sol_u: vec![0.0; sz.n * sz.nu],
            sol_s: vec![0.0; sz.n * sz.ns],
            sol_sigma: vec![0.0; sz.m * sz.ng],
        };
        let (mut rows, mut cols) = (Vec::new(), Vec::new());
        solver.a_triplets(&mut |r, c, _| {
            rows.push(r);
            cols.push(c);
        });
        solver.a = Csc::new(n_rows, nvar, &rows, &cols);
        let (mut rows, mut cols) = (Vec::new(), Vec::new());
        solver.p_triplets(&mut |r, c, _| {
            rows.push(r);
            cols.push(c);
        });
        solver.p = Csc::new(nvar, nvar, &rows, &cols);
        solver
    }

    /// The problem sizes.
    pub fn sizes(&self) -> Sizes {
        self.sz
    }

    /// Number of decision variables of the QP: `N NW + NX + M NG`.
    pub fn num_variables(&self) -> usize {
        self.nvar
    }

    /// Number of constraint rows: `(N+1) NX` equalities, the finite box bounds, `M NG` soft rows,
    /// and `N` speed-norm rows when the base has `max_speed`.
    pub fn num_rows(&self) -> usize {
        self.n_rows
    }

    /// States of the last solution `[(N+1) x NX]`.
    pub fn x(&self) -> &[f64] {
        &self.sol_x
    }

    /// Controls of the last solution `[N x NU]`.
    pub fn u(&self) -> &[f64] {
        &self.sol_u
    }

    /// Dynamics slacks of the last solution `[N x NS]`.
    pub fn slacks(&self) -> &[f64] {
        &self.sol_s
    }

    /// Soft-row slacks of the last solution `[M x NG]`.
    pub fn sigma(&self) -> &[f64] {
        &self.sol_sigma
    }

    /// Multipliers of the last solution, in row order: `x_0` rows (NX), dynamics rows (N x NX),
    /// box rows (finite bounds of each `w_k`, lower before upper, then of `x_N`), soft rows
    /// (M x NG), speed-norm rows (N, when the base has `max_speed`). Box, soft and speed-norm
    /// multipliers are `>= 0`; the Lagrangian is `f + y' c` with every constraint written
    /// `c = 0` or `c <= 0`.
    pub fn duals(&self) -> &[f64] {
        &self.y
    }

    /// Whether a previous solve left a solution to warm start from.
    pub fn has_solution(&self) -> bool {
        self.has_solution
    }

    /// The first speed-norm row.
    fn norm_off(&self) -> usize {
        self.n_eq + self.boxes.len() + self.sz.m * self.sz.ng
    }

    fn sig_off(&self) -> usize {
        self.sz.n * self.sz.nw + self.sz.nx
    }

    /// The stage-`k` variables (`w_k` for `k < N`, `x_N` for `k = N`).
    fn stage_var(&self, k: usize) -> usize {
        k * self.sz.nw
    }

    /// Emits the constraint Jacobian's triplets `(row, col, value)` in a fixed order.
    fn a_triplets(&self, f: &mut dyn FnMut(usize, usize, f64)) {
        let sz = self.sz;
        for i in 0..sz.nx {
            f(i, i, 1.0);
        }
        for k in 0..sz.n {
            let r0 = sz.nx + k * sz.nx;
            let jp = &self.jphi[k * sz.nx * sz.nw..(k + 1) * sz.nx * sz.nw];
            for &(i, c) in &self.k.phi_nz {
                f(r0 + i, k * sz.nw + c, -jp[i * sz.nw + c]);
            }
            let next = self.stage_var(k + 1);
            for i in 0..sz.nx {
                f(r0 + i, next + i, 1.0);
            }
        }
        for (b, row) in self.boxes.iter().enumerate() {
            f(self.n_eq + b, row.var, if row.upper { 1.0 } else { -1.0 });
        }
        let r0 = self.n_eq + self.boxes.len();
        let so = self.sig_off();
        for k in 0..sz.m {
            let jg = &self.jg[k * sz.ng * sz.nw..(k + 1) * sz.ng * sz.nw];
            for &(j, c) in &self.k.g_nz {
                f(r0 + k * sz.ng + j, k * sz.nw + c, -jg[j * sz.nw + c]);
            }
            for j in 0..sz.ng {
                f(r0 + k * sz.ng + j, so + k * sz.ng + j, -1.0);
            }
        }
        if let Some((ix, iy, v)) = self.norm {
            // d c / d (vx, vy) = (vx, vy) / V at `self.z`.
            let r0 = self.norm_off();
            for k in 0..sz.n {
                let w = k * sz.nw;
                f(r0 + k, w + ix, self.z[w + ix] / v);
                f(r0 + k, w + iy, self.z[w + iy] / v);
            }
        }
    }

    /// Emits the upper triangle of the convexified Hessian, reading the projected stage blocks
    /// from `blocks` (`N` blocks `nw x nw`, then the terminal `nx x nx`).
    fn p_triplets_from(&self, blocks: &[f64], f: &mut dyn FnMut(usize, usize, f64)) {
        let sz = self.sz;
        let nw = sz.nw;
        for k in 0..sz.n {
            let h = blocks.get(k * nw * nw..(k + 1) * nw * nw);
            for comp in self.stage_proj.components() {
                for (b, &c) in comp.iter().enumerate() {
                    for &r in &comp[..=b] {
                        let v = h.map_or(0.0, |h| h[r * nw + c]);
                        f(k * nw + r, k * nw + c, v);
                    }
                }
            }
        }
        let off = sz.n * nw * nw;
        let h = blocks.get(off..off + sz.nx * sz.nx);
        let x_n = self.stage_var(sz.n);
        for comp in self.term_proj.components() {
            for (b, &c) in comp.iter().enumerate() {
                for &r in &comp[..=b] {
                    let v = h.map_or(0.0, |h| h[r * sz.nx + c]);
                    f(x_n + r, x_n + c, v);
                }
            }
        }
        let so = self.sig_off();
        for j in 0..sz.m * sz.ng {
            f(so + j, so + j, 2.0 * self.alpha2);
        }
    }

    fn p_triplets(&self, f: &mut dyn FnMut(usize, usize, f64)) {
        self.p_triplets_from(&[], f)
    }

    /// Fills the stage parameters from the instance data.
    fn fill_params(&mut self, xref: &[f64], obstacles: &[f64]) {
        let sz = self.sz;
        for k in 0..=sz.n {
            let p = &mut self.params[k * sz.np..(k + 1) * sz.np];
            p[sz.p_xref..sz.p_xref + sz.nx].copy_from_slice(&xref[k * sz.nx..(k + 1) * sz.nx]);
            let kn = (k + 1).min(sz.n);
            let d = sz.obs_dim;
            for j in 0..sz.nobs {
                let o = j * (sz.n + 1) * d;
                for c in 0..d {
                    p[sz.p_obs + d * j + c] = obstacles[o + d * k + c];
                    p[sz.p_obs_next + d * j + c] = obstacles[o + d * kn + c];
                }
            }
            if sz.nt > 0 {
                let t = &self.targets[k * sz.nt..(k + 1) * sz.nt];
                p[sz.p_target..sz.p_target + sz.nt].copy_from_slice(t);
            }
        }
    }

    /// Sets the end-effector target poses `(N + 1) x 7` (`[x, y, z, qw, qx, qy, qz]`, unit
    /// quaternions) used by the following solves; `false` (and nothing changed) when the size
    /// is wrong, a value is not finite or a quaternion is not unit to 1e-6. Until set, every
    /// target is the origin with the identity orientation.
    pub fn set_targets(&mut self, targets: &[f64]) -> bool {
        let sz = self.sz;
        let ok = targets.len() == (sz.n + 1) * sz.nt
            && targets.iter().all(|v| v.is_finite())
            && mpc_runtime::math::unit_quaternions(targets);
        if ok {
            self.targets.copy_from_slice(targets);
        }
        ok
    }

    /// Objective and constraint values `c` (all rows) at `z`, with `x0`.
    fn values(&mut self, z: &[f64], x0: &[f64], c: &mut [f64]) -> f64 {
        let sz = self.sz;
        let mut f = 0.0;
        for i in 0..sz.nx {
            c[i] = z[i] - x0[i];
        }
        let soft0 = self.n_eq + self.boxes.len();
        let so = self.sig_off();
        let out = &mut self.tmp[..sz.nx + sz.ng + 1];
        for k in 0..sz.n {
            let w = &z[k * sz.nw..(k + 1) * sz.nw];
            let p = &self.params[k * sz.np..(k + 1) * sz.np];
            self.k.values.eval(&Inputs { w, p, ..Default::default() }, out);
            f += out[sz.nx + sz.ng];
            let next = (k + 1) * sz.nw;
            for i in 0..sz.nx {
                c[sz.nx + k * sz.nx + i] = z[next + i] - out[i];
            }
            if k < sz.m {
                for j in 0..sz.ng {
                    let s = z[so + k * sz.ng + j];
                    c[soft0 + k * sz.ng + j] = -(out[sz.nx + j] + s);
                    f += self.alpha2 * s * s;
                }
            }
        }
        let xn = &z[sz.n * sz.nw..sz.n * sz.nw + sz.nx];
        let p = &self.params[sz.n * sz.np..(sz.n + 1) * sz.np];
        let out = &mut self.tmp[..1 + self.k.tgrad_nz.len()];
        self.k.terminal.eval(&Inputs { w: xn, p, ..Default::default() }, out);
        f += out[0];
        for (b, row) in self.boxes.iter().enumerate() {
            c[self.n_eq + b] = if row.upper { z[row.var] - row.bound } else { row.bound - z[row.var] };
        }
        if let Some((ix, iy, v)) = self.norm {
            let r0 = self.norm_off();
            for k in 0..sz.n {
                let (a, b) = (z[k * sz.nw + ix], z[k * sz.nw + iy]);
                c[r0 + k] = (a * a + b * b - v * v) / (2.0 * v);
            }
        }
        f
    }

    /// Gradient of `f` and the Jacobian blocks at `self.z`.
    fn derivatives(&mut self) {
        let start = Instant::now();
        let sz = self.sz;
        let nj = self.k.jacobians.len();
        let ng_ = self.k.grad_nz.len();
        let np_ = self.k.phi_nz.len();
        self.grad.iter_mut().for_each(|g| *g = 0.0);
        for k in 0..sz.n {
            let w = &self.z[k * sz.nw..(k + 1) * sz.nw];
            let p = &self.params[k * sz.np..(k + 1) * sz.np];
            let out = &mut self.tmp[..nj];
            self.k.jacobians.eval(&Inputs { w, p, ..Default::default() }, out);
            for (t, &i) in self.k.grad_nz.iter().enumerate() {
                self.grad[k * sz.nw + i] = out[t];
            }
            let jp = &mut self.jphi[k * sz.nx * sz.nw..(k + 1) * sz.nx * sz.nw];
            for (t, &(r, c)) in self.k.phi_nz.iter().enumerate() {
                jp[r * sz.nw + c] = out[ng_ + t];
            }
            if k < sz.m {
                let jg = &mut self.jg[k * sz.ng * sz.nw..(k + 1) * sz.ng * sz.nw];
                for (t, &(r, c)) in self.k.g_nz.iter().enumerate() {
                    jg[r * sz.nw + c] = out[ng_ + np_ + t];
                }
            }
        }
        let x_n = sz.n * sz.nw;
        let p = &self.params[sz.n * sz.np..(sz.n + 1) * sz.np];
        let out = &mut self.tmp[..1 + self.k.tgrad_nz.len()];
        self.k.terminal.eval(&Inputs { w: &self.z[x_n..x_n + sz.nx], p, ..Default::default() }, out);
        for (t, &i) in self.k.tgrad_nz.iter().enumerate() {
            self.grad[x_n + i] = out[1 + t];
        }
        let so = self.sig_off();
        for j in 0..sz.m * sz.ng {
            self.grad[so + j] = 2.0 * self.alpha2 * self.z[so + j];
        }
        self.eval_time += start.elapsed().as_secs_f64();
        let mut vals = std::mem::take(&mut self.a_vals);
        vals.clear();
        self.a_triplets(&mut |_, _, v| vals.push(v));
        self.a.set(&vals);
        self.a_vals = vals;
    }

    /// The convexified Hessian at `self.z`, `self.y` into `self.p`. Returns the most negative
    /// eigenvalue clipped.
    fn hessian(&mut self) -> f64 {
        let sz = self.sz;
        let nw = sz.nw;
        let mut blocks = std::mem::take(&mut self.hbuf);
        blocks.iter_mut().for_each(|v| *v = 0.0);
        let mut worst = 0.0f64;
        let mut lam_phi = std::mem::take(&mut self.lam_phi);
        let mut lam_g = std::mem::take(&mut self.lam_g);
        let soft0 = self.n_eq + self.boxes.len();
        let nh = self.k.hessian.len();
        for k in 0..sz.n {
            for i in 0..sz.nx {
                lam_phi[i] = -self.y[sz.nx + k * sz.nx + i];
            }
            for j in 0..sz.ng {
                lam_g[j] = if k < sz.m { -self.y[soft0 + k * sz.ng + j] } else { 0.0 };
            }
            let w = &self.z[k * nw..(k + 1) * nw];
            let p = &self.params[k * sz.np..(k + 1) * sz.np];
            let out = &mut self.tmp[..nh];
            let start = Instant::now();
            self.k.hessian.eval(&Inputs { w, p, lam_phi: &lam_phi, lam_g: &lam_g }, out);
            self.eval_time += start.elapsed().as_secs_f64();
            let h = &mut blocks[k * nw * nw..(k + 1) * nw * nw];
            for (t, &(r, c)) in self.k.hess_nz.iter().enumerate() {
                h[r * nw + c] = out[t];
                h[c * nw + r] = out[t];
            }
            if let Some((ix, iy, v)) = self.norm {
                // The speed-norm row's curvature `y / V` in vx and vy.
                let y = self.y[self.norm_off() + k] / v;
                h[ix * nw + ix] += y;
                h[iy * nw + iy] += y;
            }
            worst = worst.min(self.stage_proj.project(h));
        }
        self.lam_phi = lam_phi;
        self.lam_g = lam_g;
        let start = Instant::now();
        let x_n = sz.n * nw;
        let p = &self.params[sz.n * sz.np..(sz.n + 1) * sz.np];
        let nt = self.k.terminal_hessian.len();
        let out = &mut self.tmp[..nt];
        self.k.terminal_hessian.eval(&Inputs { w: &self.z[x_n..x_n + sz.nx], p, ..Default::default() }, out);
        let h = &mut blocks[sz.n * nw * nw..];
        for (t, &(r, c)) in self.k.thess_nz.iter().enumerate() {
            h[r * sz.nx + c] = out[t];
            h[c * sz.nx + r] = out[t];
        }
        self.eval_time += start.elapsed().as_secs_f64();
        worst = worst.min(self.term_proj.project(h));
        let mut vals = std::mem::take(&mut self.p_vals);
        vals.clear();
        self.p_triplets_from(&blocks, &mut |_, _, v| vals.push(v));
        self.p.set(&vals);
        self.p_vals = vals;
        self.hbuf = blocks;
        worst
    }

    fn kkt(&mut self) -> Kkt {
        let mut r = std::mem::take(&mut self.resid);
        r.copy_from_slice(&self.grad);
        self.a.mul_t_add(&self.y, &mut r);
        let stat = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        self.resid = r;
        let mut primal = 0.0f64;
        for (i, &c) in self.c.iter().enumerate() {
            primal = primal.max(if i < self.n_eq { c.abs() } else { c.max(0.0) });
        }
        let n_in = self.n_rows - self.n_eq;
        let y1: f64 = self.y.iter().map(|v| v.abs()).sum();
        let yi1: f64 = self.y[self.n_eq..].iter().map(|v| v.abs()).sum();
        let s_d = (y1 / (self.n_rows + self.nvar) as f64).max(S_MAX) / S_MAX;
        let s_c = if n_in > 0 { (yi1 / n_in as f64).max(S_MAX) / S_MAX } else { 1.0 };
        let compl = (self.n_eq..self.n_rows).fold(0.0f64, |m, i| m.max((self.y[i] * self.c[i]).abs()));
        Kkt { primal, stationarity: stat / s_d, complementarity: compl / s_c }
    }

    fn viol(&self, c: &[f64]) -> f64 {
        c.iter().enumerate().map(|(i, &v)| if i < self.n_eq { v.abs() } else { v.max(0.0) }).sum()
    }

    fn check_inputs(
        &self,
        x0: &[f64],
        xref: &[f64],
        obstacles: &[f64],
        warm: &Option<WarmStart<'_>>,
    ) -> bool {
        let sz = self.sz;
        let ok = |v: &[f64], n: usize| v.len() == n && v.iter().all(|x| x.is_finite());
        let opt = |v: &[f64], n: usize| v.is_empty() || ok(v, n);
        if !ok(x0, sz.nx)
            || !ok(xref, (sz.n + 1) * sz.nx)
            || !ok(obstacles, sz.nobs * (sz.n + 1) * sz.obs_dim)
        {
            return false;
        }
        if let Some(WarmStart::Guess(g)) = warm {
            if !opt(g.x, (sz.n + 1) * sz.nx)
                || !opt(g.u, sz.n * sz.nu)
                || !opt(g.slacks, sz.n * sz.ns)
                || !opt(g.sigma, sz.m * sz.ng)
                || !opt(g.duals, self.n_rows)
            {
                return false;
            }
        }
        true
    }

    /// Sets `self.z`, `self.y` from the warm start (or cold), then clamps `z` to the boxes.
    fn initial_point(&mut self, x0: &[f64], warm: Option<WarmStart<'_>>) {
        let sz = self.sz;
        let cold = |s: &mut Self| {
            s.z.iter_mut().for_each(|v| *v = 0.0);
            s.y.iter_mut().for_each(|v| *v = 0.0);
            for k in 0..=sz.n {
                let o = s.stage_var(k);
                s.z[o..o + sz.nx].copy_from_slice(x0);
            }
        };
        match warm {
            None => cold(self),
            Some(WarmStart::Previous) if self.has_solution => {}
            Some(WarmStart::Shifted) if self.has_solution => self.shift(),
            Some(WarmStart::Previous | WarmStart::Shifted) => cold(self),
            Some(WarmStart::Guess(g)) => {
                cold(self);
                let so = self.sig_off();
                for k in 0..=sz.n {
                    let o = self.stage_var(k);
                    if !g.x.is_empty() {
                        self.z[o..o + sz.nx].copy_from_slice(&g.x[k * sz.nx..(k + 1) * sz.nx]);
                    }
                    if k == sz.n {
                        break;
                    }
                    if !g.u.is_empty() {
                        self.z[o + sz.nx..o + sz.nx + sz.nu]
                            .copy_from_slice(&g.u[k * sz.nu..(k + 1) * sz.nu]);
                    }
                    if !g.slacks.is_empty() {
                        self.z[o + sz.nx + sz.nu..o + sz.nw]
                            .copy_from_slice(&g.slacks[k * sz.ns..(k + 1) * sz.ns]);
                    }
                }
                if !g.sigma.is_empty() {
                    self.z[so..].copy_from_slice(g.sigma);
                }
                if !g.duals.is_empty() {
                    self.y.copy_from_slice(g.duals);
                }
            }
        }
        for b in &self.boxes {
            let v = &mut self.z[b.var];
            *v = if b.upper { v.min(b.bound) } else { v.max(b.bound) };
        }
    }

    /// Shifts the stored iterate by one stage: `w_k <- w_{k+1}`, `w_{N-1} <- [x_N, u_{N-1}, s_{N-1}]`,
    /// `x_N` kept, `sigma_k <- sigma_{k+1}`; multipliers likewise.
    fn shift(&mut self) {
        let sz = self.sz;
        if sz.n == 0 {
            return;
        }
        let nw = sz.nw;
        self.z.copy_within(nw..sz.n * nw, 0);
        let last = (sz.n - 1) * nw;
        let x_n = sz.n * nw;
        self.z.copy_within(x_n..x_n + sz.nx, last);
        let so = self.sig_off();
        if sz.m > 1 {
            self.z.copy_within(so + sz.ng..so + sz.m * sz.ng, so);
        }
        // Multipliers: dynamics rows, box rows of the stages, soft rows.
        self.y.copy_within(2 * sz.nx..self.n_eq, sz.nx);
        let b0 = self.n_eq;
        let bps = self.box_per_stage;
        if sz.n > 1 {
            self.y.copy_within(b0 + bps..b0 + sz.n * bps, b0);
        }
        let s0 = self.n_eq + self.boxes.len();
        if sz.m > 1 {
            self.y.copy_within(s0 + sz.ng..s0 + sz.m * sz.ng, s0);
        }
        if self.norm.is_some() && sz.n > 1 {
            let r0 = self.norm_off();
            self.y.copy_within(r0 + 1..r0 + sz.n, r0);
        }
    }

    fn store_solution(&mut self) {
        let sz = self.sz;
        for k in 0..=sz.n {
            let o = k * sz.nw;
            self.sol_x[k * sz.nx..(k + 1) * sz.nx].copy_from_slice(&self.z[o..o + sz.nx]);
            if k < sz.n {
                self.sol_u[k * sz.nu..(k + 1) * sz.nu].copy_from_slice(&self.z[o + sz.nx..o + sz.nx + sz.nu]);
                self.sol_s[k * sz.ns..(k + 1) * sz.ns].copy_from_slice(&self.z[o + sz.nx + sz.nu..o + sz.nw]);
            }
        }
        let so = self.sig_off();
        self.sol_sigma.copy_from_slice(&self.z[so..]);
        self.has_solution = true;
    }

    fn qp_settings(&self) -> DefaultSettings<f64> {
        let t = self.settings.effective_qp_tolerance();
        // Data updates need the problem's structure untouched: no presolve, no dropped zeros.
        DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .equilibrate_enable(self.settings.config == GenericConfig::Baseline)
            .tol_gap_abs(t)
            .tol_gap_rel(t)
            .tol_feas(t)
            .tol_ktratio(t.min(1e-6))
            .max_iter(self.settings.qp_max_iterations)
            .build()
            .unwrap_or_default()
    }

    /// Solves the NLP for one instance. Never panics on bad input: non-finite or wrongly sized
    /// data gives [`GenericStatus::InvalidInput`] and leaves the previous solution in place.
    pub fn solve(
        &mut self,
        x0: &[f64],
        xref: &[f64],
        obstacles: &[f64],
        warm: Option<WarmStart<'_>>,
    ) -> GenericReport {
        let start = Instant::now();
        let mut report = GenericReport {
            status: GenericStatus::InvalidInput,
            iterations: 0,
            qp_iterations: 0,
            qp_solves: 0,
            second_order_corrections: 0,
            kkt: Kkt::default(),
            objective: f64::NAN,
            solve_time: 0.0,
            eval_time: 0.0,
            qp_setups: 0,
        };
        if !self.check_inputs(x0, xref, obstacles, &warm) {
            report.solve_time = start.elapsed().as_secs_f64();
            return report;
        }
        self.fill_params(xref, obstacles);
        self.initial_point(x0, warm);
        self.eval_time = 0.0;
        let mut bufs = std::mem::take(&mut self.bufs);
        // Tuned: the solver of the previous solves, if it was set up with today's QP settings.
        let key = (self.settings.effective_qp_tolerance(), self.settings.qp_max_iterations);
        let mut qp = match self.qp.take() {
            Some((s, t, m)) if self.settings.config == GenericConfig::Tuned && (t, m) == key => Some(s),
            _ => None,
        };
        report.status = self.sqp(x0, &mut report, &mut bufs, &mut qp);
        if self.settings.config == GenericConfig::Tuned {
            self.qp = qp.map(|s| (s, key.0, key.1));
        }
        self.bufs = bufs;
        self.store_solution();
        report.eval_time = self.eval_time;
        report.solve_time = start.elapsed().as_secs_f64();
        report
    }

    /// [`GenericSolver::values`], its time added to the solve's evaluation time.
    fn timed_values(&mut self, z: &[f64], x0: &[f64], c: &mut [f64]) -> f64 {
        let start = Instant::now();
        let f = self.values(z, x0, c);
        self.eval_time += start.elapsed().as_secs_f64();
        f
    }

    fn sqp(
        &mut self,
        x0: &[f64],
        report: &mut GenericReport,
        bufs: &mut SqpBuffers,
        qp: &mut Option<DefaultSolver<f64>>,
    ) -> GenericStatus {
        let nvar = self.nvar;
        let n_rows = self.n_rows;
        let cones =
            [SupportedConeT::ZeroConeT(self.n_eq), SupportedConeT::NonnegativeConeT(n_rows - self.n_eq)];
        let mut nu = 1.0f64;
        let z = std::mem::take(&mut self.z);
        let mut c = std::mem::take(&mut self.c);
        let mut f = self.timed_values(&z, x0, &mut c);
        self.z = z;
        self.c = c;
        let SqpBuffers { b, ad, ztrial, ctrial, yqp, d, .. } = bufs;
        let tol = self.settings.tolerance;
        loop {
            if !f.is_finite() {
                report.objective = f;
                return GenericStatus::NumericalError;
            }
            self.derivatives();
            report.kkt = self.kkt();
            report.objective = f;
            if report.kkt.max() <= tol {
                return GenericStatus::Converged;
            }
            if !report.kkt.max().is_finite() {
                return GenericStatus::NumericalError;
            }
            if report.iterations >= self.settings.max_iterations {
                return GenericStatus::IterationLimit;
            }
            report.iterations += 1;
            self.hessian();
            for i in 0..n_rows {
                b[i] = -self.c[i];
            }
            // Update the QP in place (its pattern is fixed), or set it up; a reused solver whose
            // QP fails is replaced by a fresh one once (its equilibration may be stale).
            let mut fresh = false;
            loop {
                let updated = match qp.as_mut() {
                    Some(s) => {
                        s.update_P(&self.p.nzval).is_ok()
                            && s.update_A(&self.a.nzval).is_ok()
                            && s.update_q(&self.grad).is_ok()
                            && s.update_b(&*b).is_ok()
                    }
                    None => false,
                };
                if !updated {
                    let p = self.p.matrix();
                    let a = self.a.matrix();
                    match DefaultSolver::new(&p, &self.grad, &a, b, &cones, self.qp_settings()) {
                        Ok(s) => *qp = Some(s),
                        Err(_) => return GenericStatus::NumericalError,
                    }
                    report.qp_setups += 1;
                    fresh = true;
                }
                let Some(s) = qp.as_mut() else { return GenericStatus::NumericalError };
                s.solve();
                report.qp_solves += 1;
                report.qp_iterations += s.solution.iterations as usize;
                let solved = matches!(s.solution.status, SolverStatus::Solved | SolverStatus::AlmostSolved);
                if solved || fresh {
                    break;
                }
                *qp = None;
            }
            let Some(s) = qp.as_mut() else { return GenericStatus::NumericalError };
            match s.solution.status {
                SolverStatus::Solved | SolverStatus::AlmostSolved => {}
                SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                    return GenericStatus::Infeasible
                }
                _ => return GenericStatus::NumericalError,
            }
            d.copy_from_slice(&s.solution.x);
            yqp.copy_from_slice(&s.solution.z);
            if d.iter().chain(yqp.iter()).any(|v| !v.is_finite()) {
                return GenericStatus::NumericalError;
            }
            let ymax = yqp.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if nu < 1.1 * ymax {
                nu = 1.5 * ymax;
            }
            let viol0 = self.viol(&self.c);
            let phi0 = f + nu * viol0;
            let gd: f64 = self.grad.iter().zip(d.iter()).map(|(g, d)| g * d).sum();
            let deriv = (gd - nu * viol0).min(0.0);
            let armijo = 1e-4;
            let mut alpha = 1.0;
            let mut accepted = false;
            let mut soc_taken = false;
            for trial in 0..40 {
                for i in 0..nvar {
                    ztrial[i] = self.z[i] + alpha * d[i];
                }
                let ft = self.timed_values(ztrial, x0, ctrial);
                let phit = ft + nu * self.viol(ctrial);
                let tiny = 1e-12 * (1.0 + phi0.abs());
                if ft.is_finite() && phit <= phi0 + armijo * alpha * deriv + tiny {
                    accepted = true;
                    f = ft;
                    break;
                }
                if trial == 0 && self.settings.second_order_correction && ft.is_finite() {
                    // b_soc = A d - c(z + d).
                    self.a.mul(d, ad);
                    for i in 0..n_rows {
                        ad[i] -= ctrial[i];
                    }
                    if s.update_b(&*ad).is_ok() {
                        s.solve();
                        report.qp_solves += 1;
                        report.qp_iterations += s.solution.iterations as usize;
                        if matches!(s.solution.status, SolverStatus::Solved | SolverStatus::AlmostSolved)
                            && s.solution.x.iter().all(|v| v.is_finite())
                        {
                            for i in 0..nvar {
                                ztrial[i] = self.z[i] + s.solution.x[i];
                            }
                            let ft = self.timed_values(ztrial, x0, ctrial);
                            let phit = ft + nu * self.viol(ctrial);
                            if ft.is_finite() && phit <= phi0 + armijo * deriv + tiny {
                                accepted = true;
                                soc_taken = true;
                                f = ft;
                                yqp.copy_from_slice(&s.solution.z);
                                break;
                            }
                        }
                    }
                }
                alpha *= 0.5;
            }
            if !accepted {
                return GenericStatus::NumericalError;
            }
            if soc_taken {
                report.second_order_corrections += 1;
            }
            self.z.copy_from_slice(ztrial);
            self.c.copy_from_slice(ctrial);
            for i in 0..n_rows {
                self.y[i] += alpha * (yqp[i] - self.y[i]);
            }
        }
    }

    /// The objective `J` of a primal point given in the solution layouts, for checks.
    pub fn objective_of(
        &mut self,
        x: &[f64],
        u: &[f64],
        slacks: &[f64],
        sigma: &[f64],
        xref: &[f64],
        obstacles: &[f64],
    ) -> Option<f64> {
        let g = Guess { x, u, slacks, sigma, duals: &[] };
        let x0 = x.get(..self.sz.nx)?.to_vec();
        if !self.check_inputs(&x0, xref, obstacles, &Some(WarmStart::Guess(g))) {
            return None;
        }
        self.fill_params(xref, obstacles);
        let (z0, y0) = (self.z.clone(), self.y.clone());
        self.initial_point(&x0, Some(WarmStart::Guess(g)));
        let z = self.z.clone();
        let mut c = vec![0.0; self.n_rows];
        let f = self.values(&z, &x0, &mut c);
        self.z = z0;
        self.y = y0;
        Some(f)
    }
}
