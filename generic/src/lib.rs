//! The generic solver path: the whole-body MPC NLP of a validated spec, solved at run time with no
//! code generation, by sequential quadratic programming with [Clarabel](clarabel) as the QP engine.
//!
//! # The NLP
//! Exactly the one `mpc_runtime::problem` documents: stage vectors `w_k = [x_k, u_k, s_k]` for
//! `k < N`, the final state `x_N` and the soft-row slacks `sigma_k` (`k < N`);
//! `min sum_k l(w_k, p_k) + alpha2 sum_k ||sigma_k||^2 + l_N(x_N)` subject to `x_0 = x0`,
//! `x_{k+1} = phi(w_k)`, box bounds on `w_k` and `x_N`, and `g(w_k, p_k) + sigma_k >= 0`
//! (the CBF rows for `k < M`, the clearance rows `g_tail` past them).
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
//! `sigma` `[M x NG]` then `[(N - M) x NG_TAIL]`, all stage-major.

pub mod psd;
pub mod tape;

mod assembly;
mod kernels;
mod qp;
mod report;
mod settings;
mod solver;
mod sqp;

use clarabel::solver::DefaultSolver;
use mpc_codegen::ocp::Sizes;

pub use kernels::StageKernels;
pub use report::{GenericReport, GenericStatus, Kkt};
pub use settings::{GenericConfig, GenericSettings, S_MAX, TUNED_QP_RATIO};
pub use solver::GenericTuningError;
pub use sqp::{Guess, WarmStart};

use crate::assembly::{BoxRow, Csc};
use crate::psd::PsdProjector;
use crate::sqp::SqpBuffers;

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
    /// The run-time problem values: names, kinds and the spec's values
    /// (`mpc_codegen::ocp::tuning_layout`), and the values in use ([`GenericSolver::set_tuning`]).
    layout: Vec<mpc_codegen::ocp::TuningEntry>,
    tuning: Vec<f64>,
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
