//! A structure-exploiting primal-dual interior-point solver for the NLP of [`Ocp`].
//!
//! # Formulation
//! The fixed initial state `x_0 = x0` is eliminated (bounds on `x_0` are ignored). Each soft row
//! `g_j(w_k) + sigma_j >= 0` gets a slack `t_j >= 0` and becomes the equality
//! `g_j(w_k) + sigma_j - t_j = 0` with multiplier `y_j`; with the Lagrangian
//! `L = J + sum lam_k' (phi(w_k) - x_{k+1}) - y' (g + sigma - t) - z' (bounds)`, stationarity in
//! `sigma` and `t` gives `y = 2 alpha2 sigma = z_t >= 0`. In the Newton system `sigma`, `t` and
//! `y` are eliminated per row: with `Sigma_t = z_t / t` the row adds `D J_g' J_g` to the stage
//! Hessian with `D = 1 / (1 / Sigma_t + 1 / (2 alpha2))` (the series connection of the barrier
//! and the quadratic penalty; see [`soft_row_weight`]).
//!
//! # Algorithm
//! - Primal-dual barrier method on the box bounds and the soft-row slacks `t`, Fiacco-McCormick
//!   monotone barrier update (IPOPT's: `mu+ = max(tol / 10, min(kappa_mu mu, mu^theta_mu))` once
//!   the barrier problem's scaled error is `<= kappa_eps mu`). A warm start from the previous
//!   solution starts at `mu = tol / 10` with a tiny bound push (IPOPT's warm-start advice), so a
//!   closed-loop cycle typically takes 2 or 3 Newton steps.
//! - Exact Hessian of the Lagrangian (`P::stage_hessian` with `lam_phi = lam_k`, `lam_g = -y`).
//! - Newton step by a Riccati recursion over the stages (cost linear in `N`), the stage
//!   "controls" being `[u_k, s_k]`, run separately on each decoupled component of the stage
//!   (found once from the generated sparsity patterns, see `structure.rs`: for the seed's robot
//!   the base with 3 states and 5 inputs, and 8 joints with 1 state and 2 inputs each, instead of
//!   one recursion with 11 states and 21 inputs), on the components' Jacobian and Hessian blocks
//!   packed once per iteration from the kernels' outputs, consecutive components of one shape
//!   (the joints) walked as a run with their slices cut once. Inertia correction: when a stage's
//!   reduced Hessian is not positive definite (a Cholesky pivot fails), `delta I` is added to
//!   every stage Hessian and the recursion is redone, IPOPT style (first `reg_first` or a third of the last
//!   within the solve, then growing; every solve starts afresh).
//! - Fraction-to-the-boundary rule with `tau = max(tau_min, 1 - mu)`, separate primal and dual
//!   step sizes, and IPOPT's filter line search on `(theta, phi_mu)` (constraint violation `||c||_1`
//!   and barrier objective, switching condition and Armijo on f-type steps) with backtracking.
//!   When no trial is acceptable after `max_backtracks`, or the steps crawl, the restoration
//!   phase: the forward simulation of the inputs from `x0`, a new start with its objective
//!   rescaled and its multipliers estimated (after three that fail to reduce the violation,
//!   `LocallyInfeasible`).
//! - The barrier parameter: [`MuStrategy::Monotone`] as above, or [`MuStrategy::Adaptive`]
//!   (Mehrotra's predictor-corrector while the KKT error falls, IPOPT's globalization).
//! - Convergence: every scaled KKT residual of [`Kkt`] `<= tolerance` (never a step-size test).
//! - Real-time iterations ([`Solver::rti_prepare`], [`Solver::rti_feedback`]), the second mode:
//!   one Newton step per cycle at a fixed barrier parameter, split as acados' SQP-RTI: the
//!   preparation linearizes at the predicted initial state and runs the backward Riccati pass,
//!   the feedback runs the forward pass from the measured state's offset to the prediction.
//!
//! # Layout
//! One file per part of the algorithm, `Solver::iterate` (`ipm.rs`) reading as their outline:
//! `eval.rs` (kernels at an iterate, the objective's scale), `residuals.rs` (KKT residuals and
//! errors), `barrier.rs` (the barrier's terms and the `mu` strategies behind one interface),
//! `riccati.rs` (factorization with inertia correction, the Riccati passes; the components'
//! shapes in `shape.rs`), `line_search.rs` (merit, trial points, the filter, the step),
//! `restoration.rs`, `warm.rs` (start points, the shift, the export of the solution) and
//! `state.rs` (the iterate and the main loop's state). `docs/solver.md` has the table.
//!
//! # Memory
//! [`Solver::new`] allocates every buffer: about 30 floats per variable (four iterates, the step,
//! the barrier terms), the stages' Jacobians and Hessians packed per component (only the
//! components' blocks, not dense `NW x NW` matrices: 136 instead of 1,024 Hessian entries per
//! stage for the seed's robot), and one stage's dense kernel outputs; [`Solver::workspace_bytes`]
//! gives the exact heap figure: 264,782 bytes for the seed's problem at N = 20, 473,110 for the
//! TIAGo whole-body problem (`tests/tests/solver_no_alloc.rs` checks it against the allocator).
//! [`Solver::solve`] and [`Solver::shift`] allocate nothing and do not panic.

mod barrier;
mod eval;
mod ipm;
mod linalg;
mod line_search;
mod residuals;
mod restoration;
mod riccati;
mod shape;
mod state;
mod structure;
mod typed;
mod types;
mod warm;

use alloc::vec;
use alloc::vec::Vec;
use core::marker::PhantomData;

use crate::problem::Ocp;
use state::Iterate;
use structure::Structure;
pub use typed::duration_from_secs;
pub use types::{
    Guess, Kkt, MuStrategy, Params, Preset, Report, Settings, SettingsError, ShiftPolicy, Solution, Status,
    TuningError, WarmStart, WarmStep,
};

/// Condensed Newton weight of one soft row after eliminating `sigma` and `t`:
/// `1 / (1 / sigma_t + 1 / (2 alpha2))`, with `sigma_t = z_t / t` the barrier weight of the row
/// and `2 alpha2` the curvature of `alpha2 sigma^2`.
pub fn soft_row_weight(sigma_t: f64, alpha2: f64) -> f64 {
    1.0 / (1.0 / sigma_t + 1.0 / (2.0 * alpha2))
}

/// A monotonic clock: seconds since a fixed origin of its choice, never decreasing. The solver
/// reads it at the start of a solve and once per iteration for [`Settings::time_limit`], and
/// reports the difference as [`Report::solve_time`]. A plain function pointer, so that a
/// firmware crate can read its timer (a cycle counter, an RTOS tick) with no allocation and no
/// trait object; see [`Solver::set_clock`].
pub type Clock = fn() -> f64;

/// The default clock with `std`: seconds since the first call in this process, from
/// [`std::time::Instant`] (monotonic).
#[cfg(feature = "std")]
pub fn std_clock() -> f64 {
    static ORIGIN: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
    ORIGIN.get_or_init(std::time::Instant::now).elapsed().as_secs_f64()
}

/// The clock a new solver has: [`std_clock`] with `std`, none without.
const DEFAULT_CLOCK: Option<Clock> = {
    #[cfg(feature = "std")]
    let c: Option<Clock> = Some(std_clock);
    #[cfg(not(feature = "std"))]
    let c: Option<Clock> = None;
    c
};

/// Capacity of the line-search filter; the oldest entry is dropped when it is full.
const FILTER_CAPACITY: usize = 256;

/// Whether every entry of `a` is finite, without a branch per entry: `0 x` is `0` for a finite
/// `x` and NaN otherwise, and a sum of zeros stays zero while any NaN makes it NaN.
#[inline]
pub(crate) fn all_finite(a: &[f64]) -> bool {
    let mut acc = [0.0f64; 4];
    let mut chunks = a.chunks_exact(4);
    for c in &mut chunks {
        for (s, x) in acc.iter_mut().zip(c) {
            *s += 0.0 * x;
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for x in chunks.remainder() {
        s += 0.0 * x;
    }
    s == 0.0
}

/// The fraction of a state's rate limit at which the relaxed bounds of a state outside its
/// bounds move back (`Solver::relax_state_bounds`): below 1, so that the relaxed problem has an
/// interior.
const RECOVERY_RATE: f64 = 0.9;

/// Heap bytes of a vector's buffer (its capacity, not its length).
pub(crate) fn bytes<T>(v: &Vec<T>) -> usize {
    v.capacity() * core::mem::size_of::<T>()
}

/// Primal-dual interior-point solver for problem `P`, with every buffer allocated at construction.
#[derive(Debug, Clone)]
pub struct Solver<P: Ocp> {
    settings: Settings,
    /// The clock of the time limit; `None`: no time limit.
    clock: Option<Clock>,
    // Problem data.
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Whether `lo[i]` is finite (variable `i` has a lower bound), and likewise `hi[i]`.
    has_lo: Vec<bool>,
    has_hi: Vec<bool>,
    /// The maximal ranges `a..b` of consecutive variables with a bound: the bound passes run
    /// over these only (for the seed's robot, the 21 inputs of each stage but not its states).
    spans: Vec<(usize, usize)>,
    p: Vec<f64>,
    x0: Vec<f64>,
    /// The run-time problem values ([`Ocp::TUNING_NAMES`]), also written into every stage's
    /// parameters at [`Ocp::P_TUNE`].
    tuning: Vec<f64>,
    /// The soft rows' weight alpha2: the `obstacles.slack_weight` tuning value, or the spec's.
    soft_weight: f64,
    // Iterates.
    it: Iterate,
    trial: Iterate,
    best: Iterate,
    warm: Iterate,
    has_warm: bool,
    // Evaluations at `it`.
    cost: Vec<f64>,
    phi: Vec<f64>,
    g: Vec<f64>,
    grad: Vec<f64>,
    /// One stage's dense kernel outputs (only their structural nonzeros are read, through the
    /// gather lists of `structure`): dynamics Jacobian, soft-row Jacobian, stage and terminal
    /// Hessian.
    jphi_dense: Vec<f64>,
    jg_dense: Vec<f64>,
    hess_dense: Vec<f64>,
    /// The stage Hessian kernel's output for the stages past the CBF stages.
    hess_dense_tail: Vec<f64>,
    hterm_dense: Vec<f64>,
    /// Packed per-component blocks of every stage: dynamics Jacobians (`N j_len`), soft-row
    /// Jacobians (`M g_len[0] + (N - M) g_len[1]`, see [`Solver::gc_at`]), stage Hessians
    /// (`N h_len`) and the terminal Hessian (`p_len`).
    jc: Vec<f64>,
    gc: Vec<f64>,
    hc: Vec<f64>,
    hterm: Vec<f64>,
    /// Barrier weight `z_l / s_l + z_u / s_u` and gradient `-mu / s_l + mu / s_u` per variable.
    bsig: Vec<f64>,
    bgrad: Vec<f64>,
    /// `1 / (v - lo)` and `1 / (hi - v)` per variable (zero where there is no bound).
    inv_sl: Vec<f64>,
    inv_su: Vec<f64>,
    /// Whether `inv_sl`/`inv_su` belong to the current `it.v`.
    inv_current: bool,
    // Riccati, per decoupled component (packed blocks, see `structure`).
    structure: Structure,
    /// Scratch blocks of one component step (used by the shapes known only at run time).
    scratch: shape::Scratch,
    /// Stationarity residual of one stage.
    res: Vec<f64>,
    pmat: Vec<f64>,
    pvec: Vec<f64>,
    kmat: Vec<f64>,
    kvec: Vec<f64>,
    /// The Cholesky factors of every stage's reduced input Hessians (packed per component).
    lmat: Vec<f64>,
    /// Complementarity targets of the Newton step, per pair: `z_l s_l -> tgt_lo`,
    /// `z_u s_u -> tgt_hi` (per variable) and `z_t t -> tgt_t` (per soft row). All `mu` for a
    /// plain step; `mu - ds_aff dz_aff` for Mehrotra's corrector; 0 for the affine predictor.
    tgt_lo: Vec<f64>,
    tgt_hi: Vec<f64>,
    tgt_t: Vec<f64>,
    /// The speed-norm rows' targets (`zn tn -> tgt_n`), their step (`dtn`, `dzn`, `dyn_`), and
    /// the lower triangle `(h_xx, h_yx, h_yy)` in `(vx, vy)` of each row's condensed Hessian.
    tgt_n: Vec<f64>,
    dtn: Vec<f64>,
    dzn: Vec<f64>,
    dyn_: Vec<f64>,
    nhess: Vec<f64>,
    dx: Vec<f64>,
    dxn: Vec<f64>,
    /// A real-time iteration's `x0 - x_0` (the measured minus the predicted initial state).
    dx0: Vec<f64>,
    /// Whether `rti_prepare` left a factorization for `rti_feedback`, and its report.
    rti_ready: bool,
    rti_report: Report,
    /// `J_g dw` of one stage's soft rows.
    jdw: Vec<f64>,
    // Step.
    dv: Vec<f64>,
    dsigma: Vec<f64>,
    dt: Vec<f64>,
    dy: Vec<f64>,
    dzt: Vec<f64>,
    dzl: Vec<f64>,
    dzu: Vec<f64>,
    lam_new: Vec<f64>,
    trial_phi: Vec<f64>,
    trial_g: Vec<f64>,
    reg_last: f64,
    /// States of the current `x0` outside their bounds (`Report::x0_outside`).
    x0_outside: usize,
    /// The objective scale `s_f` of the current solve (IPOPT's gradient-based scaling, set at
    /// its start point), and that of the stored warm start's multipliers.
    scale: f64,
    warm_scale: f64,
    /// The scale of the best iterate's multipliers (a restoration may change the scale).
    best_scale: f64,
    /// The units of the multipliers the start point brought: the scale they belong to, and
    /// whether the bound and soft-row multipliers came too (a previous solution) or only the
    /// dynamics multipliers (a guess). A cold start's are centred on the barrier parameter.
    start_scale: f64,
    start_duals: bool,
    /// One stage's dynamics multipliers divided by the scale, for the Hessian kernels.
    lam_unscaled: Vec<f64>,
    /// Filter entries `(theta, phi)`, fixed capacity.
    filter: Vec<(f64, f64)>,
    solution: Solution,
    _p: PhantomData<P>,
}
impl<P: Ocp> Default for Solver<P> {
    fn default() -> Self {
        match Self::new(Settings::for_problem::<P>()) {
            Ok(s) => s,
            // The spec's defaults are validated by the generator; fall back to safe values.
            Err(_) => {
                let mut s = Settings::for_problem::<P>();
                s.tolerance = 1e-6;
                s.acceptable_tolerance = 1e-4;
                s.max_iterations = 100;
                s.time_limit = 1.0;
                Self::build(s)
            }
        }
    }
}

impl<P: Ocp> Solver<P> {
    const NV: usize = P::N * P::NW + P::NX;
    /// Stages that carry the CBF rows (`M`, within the horizon).
    const MH: usize = if P::M < P::N { P::M } else { P::N };
    /// Soft rows of the whole horizon: the CBF rows of the stages `0..M`, then the clearance
    /// rows of the stages `M..N`, stage-major.
    const NSOFT: usize = Self::MH * P::NG + (P::N - Self::MH) * P::NG_TAIL;
    /// The most soft rows of one stage.
    const NG_MAX: usize = if P::NG > P::NG_TAIL { P::NG } else { P::NG_TAIL };
    /// The soft-row family of stage `k`: 0 for the CBF rows (`k < M`), 1 for the clearance rows.
    #[inline(always)]
    pub(crate) const fn family(k: usize) -> usize {
        if k < P::M {
            0
        } else {
            1
        }
    }

    /// Soft rows of stage `k`.
    #[inline(always)]
    pub(crate) const fn rows_at(k: usize) -> usize {
        if k < P::M {
            P::NG
        } else {
            P::NG_TAIL
        }
    }

    /// Index of stage `k`'s first soft row in the soft-row vectors (`t`, `y`, `sigma`, `g`, ...).
    #[inline(always)]
    pub(crate) const fn soft_at(k: usize) -> usize {
        if k < Self::MH {
            k * P::NG
        } else {
            Self::MH * P::NG + (k - Self::MH) * P::NG_TAIL
        }
    }

    /// The stage values of stage `k` with its family's kernel: `phi(w)` and the stage's soft
    /// rows (`g`: [`Solver::rows_at`] entries), the stage cost returned.
    #[inline(always)]
    pub(crate) fn values_at(k: usize, w: &[f64], p: &[f64], phi: &mut [f64], g: &mut [f64]) -> f64 {
        if k < P::M {
            P::stage_values(w, p, phi, g)
        } else {
            P::stage_values_tail(w, p, phi, g)
        }
    }

    /// Offset of stage `k`'s packed soft-row Jacobian blocks in `gc`.
    #[inline(always)]
    pub(crate) fn gc_at(&self, k: usize) -> usize {
        let st = &self.structure;
        if k < Self::MH {
            k * st.g_len[0]
        } else {
            Self::MH * st.g_len[0] + (k - Self::MH) * st.g_len[1]
        }
    }

    /// Speed-norm rows: one per stage with [`Ocp::SPEED_NORM`], else none.
    const NNORM: usize = if Self::SPEED.is_some() { P::N } else { 0 };
    /// [`Ocp::SPEED_NORM`] when it names two distinct controls of `w` and a finite positive limit
    /// (as generated code always does); a malformed one is ignored rather than trusted.
    const SPEED: Option<crate::problem::SpeedNorm> = match P::SPEED_NORM {
        Some(sn)
            if sn.vx >= P::NX
                && sn.vy >= P::NX
                && sn.vx < P::NX + P::NU
                && sn.vy < P::NX + P::NU
                && sn.vx != sn.vy
                && sn.max > 0.0
                && sn.max < f64::INFINITY =>
        {
            Some(sn)
        }
        _ => None,
    };

    /// Allocates the solver for `P` with `settings` (checked by [`Settings::validate`]).
    pub fn new(settings: Settings) -> Result<Self, SettingsError> {
        settings.validate()?;
        let mut solver = Self::build(settings);
        solver.write_tuning();
        Ok(solver)
    }

    /// The run-time problem values, in the order of [`Ocp::TUNING_NAMES`] (the weights, d_safe,
    /// gamma, margins; empty when the spec bakes them in).
    pub fn tuning(&self) -> &[f64] {
        &self.tuning
    }

    /// The run-time problem value `name` (one of [`Ocp::TUNING_NAMES`]), if the problem has it.
    pub fn tuning_value(&self, name: &str) -> Option<f64> {
        P::TUNING_NAMES.iter().position(|n| *n == name).map(|i| self.tuning[i])
    }

    /// Sets the run-time problem value `name` (e.g. `"Q.x"`, `"obstacles.d_safe"`) for the
    /// following solves: the change takes effect without a rebuild, and the warm start is kept.
    /// Allocation-free.
    ///
    /// # Errors
    /// [`TuningError::UnknownName`] when the problem has no such value (a weight the spec sets
    /// to 0 has no term, hence no value), [`TuningError::OutOfRange`] when `value` is not valid
    /// for its [`TuningKind`](crate::TuningKind); nothing is changed.
    pub fn set_tuning(&mut self, name: &str, value: f64) -> Result<(), TuningError> {
        let i = P::TUNING_NAMES.iter().position(|n| *n == name).ok_or(TuningError::UnknownName)?;
        if !P::TUNING_KINDS[i].accepts(value) {
            return Err(Self::out_of_range(i, value));
        }
        self.tuning[i] = value;
        self.write_tuning();
        Ok(())
    }

    /// Sets every run-time problem value at once (`values` in the order of
    /// [`Ocp::TUNING_NAMES`]). Allocation-free.
    ///
    /// # Errors
    /// [`TuningError::WrongLength`], or [`TuningError::OutOfRange`] naming the first invalid
    /// value; nothing is changed.
    pub fn set_tuning_values(&mut self, values: &[f64]) -> Result<(), TuningError> {
        if values.len() != P::NTUNE {
            return Err(TuningError::WrongLength);
        }
        if let Some(index) = values.iter().zip(P::TUNING_KINDS).position(|(v, k)| !k.accepts(*v)) {
            return Err(Self::out_of_range(index, values[index]));
        }
        self.tuning.copy_from_slice(values);
        self.write_tuning();
        Ok(())
    }

    fn out_of_range(index: usize, value: f64) -> TuningError {
        let name = P::TUNING_NAMES[index];
        TuningError::OutOfRange { index, name, range: P::TUNING_KINDS[index].range(), value }
    }

    /// Restores the spec's values ([`Ocp::TUNING_DEFAULTS`]).
    pub fn reset_tuning(&mut self) {
        self.tuning.copy_from_slice(P::TUNING_DEFAULTS);
        self.write_tuning();
    }

    /// Writes the tuning values into every stage's parameters and takes alpha2 from them.
    fn write_tuning(&mut self) {
        let (np, nt) = (P::NP, P::NTUNE);
        if nt > 0 && self.tuning.len() == nt {
            for pk in self.p.chunks_exact_mut(np) {
                pk[P::P_TUNE..P::P_TUNE + nt].copy_from_slice(&self.tuning);
            }
        }
        self.soft_weight = P::TUNING_NAMES
            .iter()
            .position(|n| *n == "obstacles.slack_weight")
            .map_or(P::G_SOFT_WEIGHT, |i| self.tuning[i]);
    }

    fn build(settings: Settings) -> Self {
        let (n, nx, nw) = (P::N, P::NX, P::NW);
        let nq = nw - nx;
        let nv = Self::NV;
        let mut lo = vec![f64::NEG_INFINITY; nv];
        let mut hi = vec![f64::INFINITY; nv];
        for k in 0..n {
            for i in 0..nw {
                if k == 0 && i < nx {
                    continue; // x_0 is fixed
                }
                lo[k * nw + i] = P::W_LOWER.get(i).copied().unwrap_or(f64::NEG_INFINITY);
                hi[k * nw + i] = P::W_UPPER.get(i).copied().unwrap_or(f64::INFINITY);
            }
        }
        for i in 0..nx {
            lo[n * nw + i] = P::XN_LOWER.get(i).copied().unwrap_or(f64::NEG_INFINITY);
            hi[n * nw + i] = P::XN_UPPER.get(i).copied().unwrap_or(f64::INFINITY);
        }
        let has_lo: Vec<bool> = lo.iter().map(|l| l.is_finite()).collect();
        let has_hi: Vec<bool> = hi.iter().map(|h| h.is_finite()).collect();
        let mut spans: Vec<(usize, usize)> = Vec::new();
        for i in (0..nv).filter(|&i| has_lo[i] || has_hi[i]) {
            match spans.last_mut() {
                Some((_, b)) if *b == i => *b = i + 1,
                _ => spans.push((i, i + 1)),
            }
        }
        let it = Iterate::new(nv, Self::NSOFT, n * nx, Self::NNORM);
        let structure = Structure::of::<P>();
        debug_assert_eq!(structure.q_len, nq);
        let ml = structure.max_len.max(1);
        Self {
            settings,
            clock: DEFAULT_CLOCK,
            lo,
            hi,
            has_lo,
            has_hi,
            spans,
            p: vec![0.0; (n + 1) * P::NP],
            x0: vec![0.0; nx],
            tuning: P::TUNING_DEFAULTS.to_vec(),
            soft_weight: P::G_SOFT_WEIGHT,
            trial: it.clone(),
            best: it.clone(),
            warm: it.clone(),
            it,
            has_warm: false,
            cost: vec![0.0; n + 1],
            phi: vec![0.0; n * nx],
            g: vec![0.0; Self::NSOFT],
            grad: vec![0.0; nv],
            jphi_dense: vec![0.0; nx * nw],
            jg_dense: vec![0.0; Self::NG_MAX * nw],
            hess_dense: vec![0.0; nw * nw],
            hess_dense_tail: vec![0.0; nw * nw],
            hterm_dense: vec![0.0; nx * nx],
            jc: vec![0.0; n * structure.j_len],
            gc: vec![0.0; Self::MH * structure.g_len[0] + (n - Self::MH) * structure.g_len[1]],
            hc: vec![0.0; n * structure.h_len],
            hterm: vec![0.0; structure.p_len],
            bsig: vec![0.0; nv],
            bgrad: vec![0.0; nv],
            inv_sl: vec![0.0; nv],
            inv_su: vec![0.0; nv],
            inv_current: false,
            res: vec![0.0; nw],
            pmat: vec![0.0; (n + 1) * structure.p_len],
            pvec: vec![0.0; (n + 1) * nx],
            kmat: vec![0.0; n * structure.k_len],
            kvec: vec![0.0; n * nq],
            lmat: vec![0.0; n * structure.l_len],
            tgt_lo: vec![0.0; nv],
            tgt_hi: vec![0.0; nv],
            tgt_t: vec![0.0; Self::NSOFT],
            tgt_n: vec![0.0; Self::NNORM],
            dtn: vec![0.0; Self::NNORM],
            dzn: vec![0.0; Self::NNORM],
            dyn_: vec![0.0; Self::NNORM],
            nhess: vec![0.0; 3 * Self::NNORM],
            scratch: shape::Scratch::new(ml, structure.max_group, structure.max_group_rows),
            structure,
            dx: vec![0.0; nx],
            dxn: vec![0.0; nx],
            dx0: vec![0.0; nx],
            rti_ready: false,
            rti_report: Report::invalid(),
            jdw: vec![0.0; Self::NG_MAX],
            dv: vec![0.0; nv],
            dsigma: vec![0.0; Self::NSOFT],
            dt: vec![0.0; Self::NSOFT],
            dy: vec![0.0; Self::NSOFT],
            dzt: vec![0.0; Self::NSOFT],
            dzl: vec![0.0; nv],
            dzu: vec![0.0; nv],
            lam_new: vec![0.0; n * nx],
            trial_phi: vec![0.0; nx],
            trial_g: vec![0.0; Self::NG_MAX],
            reg_last: 0.0,
            x0_outside: 0,
            scale: 1.0,
            warm_scale: 1.0,
            best_scale: 1.0,
            start_scale: 1.0,
            start_duals: false,
            lam_unscaled: vec![0.0; nx],
            filter: Vec::with_capacity(FILTER_CAPACITY),
            solution: Solution {
                nx,
                nu: P::NU,
                x: vec![0.0; (n + 1) * nx],
                u: vec![0.0; n * P::NU],
                slack: vec![0.0; n * P::NS],
                sigma: vec![0.0; Self::NSOFT],
                lam: vec![0.0; n * nx],
                y: vec![0.0; Self::NSOFT],
                report: Report::invalid(),
            },
            _p: PhantomData,
        }
    }

    /// Sets the clock of the time limit ([`Settings::time_limit`]) and of
    /// [`Report::solve_time`]. With `None` there is no time limit: a solve stops on convergence or
    /// [`Settings::max_iterations`] only, and `solve_time` is 0. A new solver has [`std_clock`]
    /// with the `std` feature and no clock without it. The clock does not change the iterates: a
    /// solve that ends before its time limit gives the same solution with any clock.
    pub fn set_clock(&mut self, clock: Option<Clock>) {
        self.clock = clock;
    }

    /// The solver with `clock` ([`Solver::set_clock`]), for building in one expression.
    #[must_use]
    pub fn with_clock(mut self, clock: Option<Clock>) -> Self {
        self.clock = clock;
        self
    }

    /// The clock in use, if any.
    pub fn clock(&self) -> Option<Clock> {
        self.clock
    }

    /// The clock's reading (0 without a clock).
    fn now(&self) -> f64 {
        self.clock.map_or(0.0, |c| c())
    }

    /// Seconds since `start` (a reading of [`Solver::now`]); 0 without a clock, which is below
    /// every valid time limit.
    pub(crate) fn elapsed(&self, start: f64) -> f64 {
        self.clock.map_or(0.0, |c| c() - start)
    }

    /// The settings in use.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Replaces the settings (checked by [`Settings::validate`]; unchanged on error).
    pub fn set_settings(&mut self, settings: Settings) -> Result<(), SettingsError> {
        settings.validate()?;
        self.settings = settings;
        // A prepared real-time iteration was factorized with the old settings.
        self.rti_ready = false;
        Ok(())
    }

    /// Heap bytes held by the solver: the capacity of every buffer it owns (iterates, step,
    /// packed blocks, the component structure, the solution), exactly what its construction left
    /// allocated (a test compares the two through a byte-counting allocator). The `Solver` value
    /// itself (`size_of::<Solver<P>>()`: 3,640 bytes of lengths, pointers and settings for the
    /// reference problems) is not included: it lives wherever the caller puts it.
    pub fn workspace_bytes(&self) -> usize {
        let s = &self.solution;
        let it = |i: &Iterate| {
            bytes(&i.v)
                + bytes(&i.sigma)
                + bytes(&i.t)
                + bytes(&i.y)
                + bytes(&i.zt)
                + bytes(&i.zl)
                + bytes(&i.zu)
                + bytes(&i.lam)
                + bytes(&i.tn)
                + bytes(&i.zn)
                + bytes(&i.yn)
        };
        let f64s = [
            &self.lo,
            &self.hi,
            &self.p,
            &self.x0,
            &self.tuning,
            &self.cost,
            &self.phi,
            &self.g,
            &self.grad,
            &self.jphi_dense,
            &self.jg_dense,
            &self.hess_dense,
            &self.hess_dense_tail,
            &self.hterm_dense,
            &self.jc,
            &self.gc,
            &self.hc,
            &self.hterm,
            &self.bsig,
            &self.bgrad,
            &self.inv_sl,
            &self.inv_su,
            &self.res,
            &self.pmat,
            &self.pvec,
            &self.kmat,
            &self.kvec,
            &self.lmat,
            &self.tgt_lo,
            &self.tgt_hi,
            &self.tgt_t,
            &self.tgt_n,
            &self.dtn,
            &self.dzn,
            &self.dyn_,
            &self.nhess,
            &self.dx,
            &self.dxn,
            &self.dx0,
            &self.jdw,
            &self.dv,
            &self.dsigma,
            &self.dt,
            &self.dy,
            &self.dzt,
            &self.dzl,
            &self.dzu,
            &self.lam_new,
            &self.trial_phi,
            &self.trial_g,
            &self.lam_unscaled,
            &s.x,
            &s.u,
            &s.slack,
            &s.sigma,
            &s.lam,
            &s.y,
        ];
        f64s.iter().map(|v| bytes(v)).sum::<usize>()
            + bytes(&self.has_lo)
            + bytes(&self.has_hi)
            + bytes(&self.spans)
            + bytes(&self.filter)
            + it(&self.it)
            + it(&self.trial)
            + it(&self.best)
            + it(&self.warm)
            + self.scratch.heap_bytes()
            + self.structure.heap_bytes()
    }

    /// The last solution (trajectories, multipliers and its report).
    pub fn solution(&self) -> &Solution {
        &self.solution
    }

    /// The command to apply: `U[0]` of the last solution.
    pub fn u0(&self) -> &[f64] {
        &self.solution.u[..P::NU]
    }

    fn check_inputs(params: &Params<'_>, warm: &WarmStart<'_>) -> bool {
        let (n, nx) = (P::N, P::NX);
        let fin = |a: &[f64]| a.iter().all(|v| v.is_finite());
        let ok = params.x0.len() == nx
            && params.xref.len() == (n + 1) * nx
            && params.obstacles.len() == P::NOBS * (n + 1) * P::OBS_DIM
            && params.targets.len() == (n + 1) * P::NT
            && fin(params.x0)
            && fin(params.xref)
            && fin(params.obstacles)
            && fin(params.targets)
            && crate::math::unit_quaternions(params.targets);
        if !ok {
            return false;
        }
        if let WarmStart::Guess(g) = warm {
            let sized =
                |a: &[f64], len: usize, opt: bool| (a.len() == len || (opt && a.is_empty())) && fin(a);
            return sized(g.x, (n + 1) * nx, false)
                && sized(g.u, n * P::NU, false)
                && sized(g.slack, n * P::NS, true)
                && sized(g.sigma, Self::NSOFT, true)
                && sized(g.lam, n * nx, true);
        }
        true
    }

    /// Solves the NLP for `params` from `warm`. Never allocates and never panics; the outcome is
    /// the report's status. On `InvalidInput` nothing inside changes; otherwise
    /// [`Solver::solution`] holds the returned iterate (the best one on a limit).
    pub fn solve(&mut self, params: &Params<'_>, warm: WarmStart<'_>) -> Report {
        let start = self.now();
        let Some(warm_started) = self.begin(params, &warm) else {
            let mut r = Report::invalid();
            r.solve_time = self.elapsed(start);
            return r;
        };
        let mut report = self.iterate(start, warm_started);
        report.solve_time = self.elapsed(start);
        self.solution.report = report;
        report
    }

    /// Real-time iteration, preparation phase (acados' SQP-RTI, with one interior-point Newton
    /// step per cycle): everything of the step that does not need the measured state, done
    /// before it arrives. Linearizes at the warm start (normally [`WarmStart::Previous`] after
    /// [`Solver::shift`]) with `params.x0` as the *predicted* initial state, evaluates the
    /// derivatives and factorizes (the backward Riccati pass) at the fixed barrier parameter
    /// [`Settings::rti_mu`]. Status `RealTimeIteration` (ready for [`Solver::rti_feedback`]),
    /// `InvalidInput` or `NumericalError`; the KKT residuals are those of the linearization
    /// point. A real-time iteration is one Newton step, not a solve: start from a converged
    /// [`Solver::solve`]. Allocates nothing, never panics.
    pub fn rti_prepare(&mut self, params: &Params<'_>, warm: WarmStart<'_>) -> Report {
        let start = self.now();
        // Even an invalid preparation leaves none: the caller asked to replace the last one.
        self.rti_ready = false;
        if self.begin(params, &warm).is_none() {
            let mut r = Report::invalid();
            r.solve_time = self.elapsed(start);
            return r;
        }
        let mut report = self.rti_prepare_here();
        if report.status == Status::RealTimeIteration {
            self.rti_ready = true;
        } else {
            self.has_warm = false;
        }
        report.solve_time = self.elapsed(start);
        self.rti_report = report;
        report
    }

    /// Real-time iteration, feedback phase: the step for the measured initial state `x0` (the
    /// forward Riccati pass from `x0` minus the prediction, the fraction to the boundary, no
    /// line search), stored as the solution ([`Solver::u0`] is the command) and as the warm
    /// start of the next cycle. Its `solve_time` is the feedback latency alone. `InvalidInput`
    /// without a successful [`Solver::rti_prepare`] first, or for a wrongly sized or
    /// non-finite `x0`; `NumericalError` if the step is not finite (the warm start is reset).
    pub fn rti_feedback(&mut self, x0: &[f64]) -> Report {
        let start = self.now();
        if !self.rti_ready || x0.len() != P::NX || !x0.iter().all(|v| v.is_finite()) {
            let mut r = Report::invalid();
            r.solve_time = self.elapsed(start);
            return r;
        }
        self.rti_ready = false;
        let mut report = self.rti_report;
        report.iterations = 1;
        if let Some(step) = self.rti_feedback_here(x0) {
            if step < self.settings.rti_min_step {
                report.status = Status::RealTimeIterationPoor;
            }
            core::mem::swap(&mut self.best, &mut self.it);
            self.best_scale = self.scale;
            self.export_best();
            core::mem::swap(&mut self.warm, &mut self.best);
            self.has_warm = true;
            self.warm_scale = self.scale;
        } else {
            report.status = Status::NumericalError;
            self.has_warm = false;
        }
        report.solve_time = self.elapsed(start);
        self.solution.report = report;
        report
    }

    /// The start of a solve or a real-time preparation: `None` (nothing changed) for invalid
    /// inputs; otherwise the parameters are in place, `self.it` starts from `warm`, and the
    /// result says whether that start was warm. Any preparation left for `rti_feedback` is
    /// dropped: its factorization belongs to an iterate about to be replaced.
    fn begin(&mut self, params: &Params<'_>, warm: &WarmStart<'_>) -> Option<bool> {
        if !Self::check_inputs(params, warm) {
            return None;
        }
        self.rti_ready = false;
        self.assemble_params(params);
        self.x0_outside = self.relax_state_bounds();
        let warm_started = self.initialize(warm);
        // Every solve starts its inertia correction afresh, so a solve does not depend on the
        // regularization history of earlier ones (a cold start is a cold start).
        self.reg_last = 0.0;
        Some(warm_started)
    }

    /// The bounds of the states on stages `1..=N` for `self.x0`: the spec's, except for a state
    /// that `x0` has outside them, whose violated bound at stage `k` becomes what its rate limit
    /// reaches from `x0` in `k` steps at [`RECOVERY_RATE`] of the limit (the bound itself once
    /// that is past it). Returns the number of such states.
    fn relax_state_bounds(&mut self) -> usize {
        let (n, nx, nw) = (P::N, P::NX, P::NW);
        let mut outside = 0;
        for i in 0..nx {
            let x0 = self.x0[i];
            let (below, above) = (x0 < P::W_LOWER[i], x0 > P::W_UPPER[i]);
            outside += (below || above) as usize;
            let (up, down) = (P::STATE_RATE_UPPER[i].max(0.0), P::STATE_RATE_LOWER[i].min(0.0));
            for k in 1..=n {
                let (l, u) =
                    if k < n { (P::W_LOWER[i], P::W_UPPER[i]) } else { (P::XN_LOWER[i], P::XN_UPPER[i]) };
                let t = k as f64 * P::DT * RECOVERY_RATE;
                self.lo[k * nw + i] = if x0 < l { l.min(x0 + t * up) } else { l };
                self.hi[k * nw + i] = if x0 > u { u.max(x0 + t * down) } else { u };
            }
        }
        outside
    }

    fn assemble_params(&mut self, params: &Params<'_>) {
        let (n, nx, np) = (P::N, P::NX, P::NP);
        self.x0.copy_from_slice(params.x0);
        for k in 0..=n {
            let pk = &mut self.p[k * np..(k + 1) * np];
            pk[P::P_XREF..P::P_XREF + nx].copy_from_slice(&params.xref[k * nx..(k + 1) * nx]);
            let d = P::OBS_DIM;
            for j in 0..P::NOBS {
                let cur = (j * (n + 1) + k) * d;
                let next = (j * (n + 1) + (k + 1).min(n)) * d;
                pk[P::P_OBS + d * j..P::P_OBS + d * (j + 1)].copy_from_slice(&params.obstacles[cur..cur + d]);
                pk[P::P_OBS_NEXT + d * j..P::P_OBS_NEXT + d * (j + 1)]
                    .copy_from_slice(&params.obstacles[next..next + d]);
            }
            let nt = P::NT;
            pk[P::P_TARGET..P::P_TARGET + nt].copy_from_slice(&params.targets[k * nt..(k + 1) * nt]);
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::soft_row_weight;
    use super::types::Settings;
    use crate::problem::{Ocp, SolverDefaults};

    /// Eliminating `(dsigma, dt, dy)` of one soft row from the full Newton system
    /// `[2 a2, 0, -1; 0, St, 1; 1, -1, 0]` (rows: sigma- and t-stationarity, linearized
    /// `g + sigma - t = 0` with `J dw` moved right) gives `dy = D (e - J dw)`, i.e. the row adds
    /// `D J' J` to the Hessian with `D = 1 / (1 / St + 1 / (2 a2))`.
    #[test]
    fn condensed_soft_row_weight_matches_the_full_system() {
        for &(st, a2, jdw) in &[(3.0, 1000.0, 0.7), (1e-6, 10.0, -2.0), (1e8, 0.5, 0.1)] {
            // Unknowns (ds, dt, dy) with zero residuals except the constraint row `jdw`:
            // 2 a2 ds - dy = 0; st dt + dy = 0; ds - dt = -jdw.
            // => ds = dy / (2 a2), dt = -dy / st, dy (1 / (2 a2) + 1 / st) = -jdw.
            let m = [[2.0 * a2, 0.0, -1.0], [0.0, st, 1.0], [1.0, -1.0, 0.0]];
            let rhs = [0.0, 0.0, -jdw];
            let sol = solve3(m, rhs);
            let d = soft_row_weight(st, a2);
            assert!((sol[2] - (-d * jdw)).abs() <= 1e-9 * (1.0 + (d * jdw).abs()), "{st} {a2}");
        }
        // Limits: a huge barrier weight leaves the quadratic penalty, a tiny one switches it off.
        assert!((soft_row_weight(1e300, 7.0) - 14.0).abs() < 1e-9);
        assert!(soft_row_weight(1e-12, 7.0) < 1.1e-12);
    }

    fn solve3(mut m: [[f64; 3]; 3], mut b: [f64; 3]) -> [f64; 3] {
        for c in 0..3 {
            let p = (c..3).max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs())).unwrap();
            m.swap(c, p);
            b.swap(c, p);
            for r in c + 1..3 {
                let f = m[r][c] / m[c][c];
                for k in c..3 {
                    m[r][k] -= f * m[c][k];
                }
                b[r] -= f * b[c];
            }
        }
        let mut x = [0.0; 3];
        for r in (0..3).rev() {
            let s: f64 = (r + 1..3).map(|k| m[r][k] * x[k]).sum();
            x[r] = (b[r] - s) / m[r][r];
        }
        x
    }

    /// `min sum (x_k - r_k)^2 + u_k^2 + (x_N - r_N)^2` s.t. `x_{k+1} = x_k + u_k`, `|u_k| <= 1`,
    /// over `N` stages: the solver's smallest problem.
    pub(crate) struct Chain<const H: usize>;
    pub(crate) type Dummy = Chain<1>;
    impl<const H: usize> Ocp for Chain<H> {
        const NAME: &'static str = "dummy";
        const N: usize = H;
        const NX: usize = 1;
        const NU: usize = 1;
        const NS: usize = 0;
        const NW: usize = 2;
        const NOBS: usize = 0;
        const NG: usize = 0;
        const M: usize = 0;
        const NP: usize = 1;
        const P_XREF: usize = 0;
        const P_OBS: usize = 1;
        const P_OBS_NEXT: usize = 1;
        const OBS_DIM: usize = 2;
        const NBODY: usize = 0;
        const NT: usize = 0;
        const P_TARGET: usize = 1;
        const NTUNE: usize = 0;
        const P_TUNE: usize = 1;
        const TUNING_NAMES: &'static [&'static str] = &[];
        const TUNING_DEFAULTS: &'static [f64] = &[];
        const TUNING_KINDS: &'static [crate::TuningKind] = &[];
        const DT: f64 = 0.1;
        const STATE_NAMES: &'static [&'static str] = &["x"];
        const CONTROL_NAMES: &'static [&'static str] = &["u"];
        const STATE_WRAPS: &'static [bool] = &[false];
        const W_LOWER: &'static [f64] = &[f64::NEG_INFINITY, -1.0];
        const W_UPPER: &'static [f64] = &[f64::INFINITY, 1.0];
        const XN_LOWER: &'static [f64] = &[f64::NEG_INFINITY];
        const XN_UPPER: &'static [f64] = &[f64::INFINITY];
        const STATE_RATE_LOWER: &'static [f64] = &[-1.0];
        const STATE_RATE_UPPER: &'static [f64] = &[1.0];
        const G_SOFT_WEIGHT: f64 = 1.0;
        const DEFAULTS: SolverDefaults = SolverDefaults {
            tolerance: 1e-8,
            acceptable_tolerance: 1e-6,
            max_iterations: 50,
            time_limit: 1.0,
        };
        const PHI_JAC_NZ: &'static [(u16, u16)] = &[(0, 0), (0, 1)];
        const G_JAC_NZ: &'static [(u16, u16)] = &[];
        const COST_GRAD_NZ: &'static [u16] = &[0, 1];
        const HESS_NZ: &'static [(u16, u16)] = &[(0, 0), (1, 1)];
        const HESS_TAIL_NZ: &'static [(u16, u16)] = &[(0, 0), (1, 1)];
        const TERMINAL_GRAD_NZ: &'static [u16] = &[0];
        const TERMINAL_HESS_NZ: &'static [(u16, u16)] = &[(0, 0)];
        fn stage_values(w: &[f64], p: &[f64], phi: &mut [f64], _g: &mut [f64]) -> f64 {
            phi[0] = w[0] + w[1];
            (w[0] - p[0]).powi(2) + w[1] * w[1]
        }
        fn stage_jacobians(w: &[f64], p: &[f64], grad: &mut [f64], jac: &mut [f64], _g: &mut [f64]) {
            grad[0] = 2.0 * (w[0] - p[0]);
            grad[1] = 2.0 * w[1];
            jac[0] = 1.0;
            jac[1] = 1.0;
        }
        fn stage_hessian(_w: &[f64], _p: &[f64], _l: &[f64], _lg: &[f64], h: &mut [f64]) {
            h[0] = 2.0;
            h[3] = 2.0;
        }
        fn stage_values_tail(w: &[f64], p: &[f64], phi: &mut [f64], g: &mut [f64]) -> f64 {
            Self::stage_values(w, p, phi, g)
        }
        fn stage_jacobians_tail(w: &[f64], p: &[f64], grad: &mut [f64], jac: &mut [f64], g: &mut [f64]) {
            Self::stage_jacobians(w, p, grad, jac, g)
        }
        fn stage_hessian_tail(w: &[f64], p: &[f64], l: &[f64], lg: &[f64], h: &mut [f64]) {
            Self::stage_hessian(w, p, l, lg, h)
        }
        fn terminal_value(x: &[f64], p: &[f64]) -> f64 {
            (x[0] - p[0]).powi(2)
        }
        fn terminal_gradient(x: &[f64], p: &[f64], g: &mut [f64]) {
            g[0] = 2.0 * (x[0] - p[0]);
        }
        fn terminal_hessian(_x: &[f64], _p: &[f64], h: &mut [f64]) {
            h[0] = 2.0;
        }
    }

    /// min (x1 - 5)^2 + u^2 s.t. x1 = x0 + u, |u| <= 1, x0 = 0: the unconstrained optimum u = 2.5
    /// is cut to the bound u = 1.
    #[test]
    fn solves_a_scalar_problem_with_an_active_bound() {
        let mut s = super::Solver::<Dummy>::new(Settings::for_problem::<Dummy>()).unwrap();
        let params = super::Params { x0: &[0.0], xref: &[0.0, 5.0], obstacles: &[], targets: &[] };
        let r = s.solve(&params, super::WarmStart::Cold);
        assert_eq!(r.status, super::Status::Converged, "{r:?}");
        assert!((s.u0()[0] - 1.0).abs() < 1e-6);
        assert!((r.objective - 17.0).abs() < 1e-6, "J = (1 - 5)^2 + 1 = 17: {}", r.objective);
        let bad = super::Params { x0: &[f64::NAN], xref: &[0.0, 5.0], obstacles: &[], targets: &[] };
        assert_eq!(s.solve(&bad, super::WarmStart::Previous).status, super::Status::InvalidInput);
        assert!((s.u0()[0] - 1.0).abs() < 1e-6, "an invalid call changes nothing");
    }

    /// The time limit reads the solver's clock: a clock that advances one second per reading
    /// stops a solve with a 0.5 s limit before its first step; without a clock the same solve
    /// converges, reports a solve time of 0, and gives the same solution as with the default
    /// clock (the clock never changes an iterate).
    #[test]
    fn the_clock_sets_the_time_limit() {
        use core::sync::atomic::{AtomicU64, Ordering};
        static TICKS: AtomicU64 = AtomicU64::new(0);
        fn ticking() -> f64 {
            TICKS.fetch_add(1, Ordering::Relaxed) as f64
        }
        let params = super::Params { x0: &[0.0], xref: &[0.0, 5.0], obstacles: &[], targets: &[] };
        let mut settings = Settings::for_problem::<Dummy>();
        settings.time_limit = 0.5;
        let mut s = super::Solver::<Dummy>::new(settings).unwrap().with_clock(Some(ticking));
        let r = s.solve(&params, super::WarmStart::Cold);
        assert_eq!((r.status, r.iterations), (super::Status::TimeLimit, 0), "{r:?}");
        assert!(r.solve_time >= 1.0, "{r:?}");
        s.set_clock(None);
        assert!(s.clock().is_none());
        let r = s.solve(&params, super::WarmStart::Cold);
        assert_eq!(r.status, super::Status::Converged, "{r:?}");
        assert_eq!(r.solve_time, 0.0);
        let without = s.solution().u.clone();
        s.set_clock(super::DEFAULT_CLOCK);
        let r = s.solve(&params, super::WarmStart::Cold);
        assert_eq!(r.status, super::Status::Converged, "{r:?}");
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<alloc::vec::Vec<_>>();
        assert_eq!(bits(&s.solution().u), bits(&without));
    }

    #[test]
    fn settings_are_validated() {
        let mut s = Settings::for_problem::<Dummy>();
        assert!(s.validate().is_ok());
        s.tolerance = f64::NAN;
        assert!(s.validate().is_err());
        assert!(super::Solver::<Dummy>::new(s).is_err());
        for floor in [0.0, 1.0, f64::NAN] {
            let mut s = Settings::for_problem::<Dummy>();
            s.component_floor = floor;
            assert_eq!(s.validate().unwrap_err().0, "component_floor must be in (0, 1)");
        }
    }

    /// `WarmStep::PerComponent` from a warm start whose step the fraction to the boundary cuts
    /// (a box where the old solution had the bound inactive): the same solution as `Uniform`.
    #[test]
    fn per_component_warm_steps_reach_the_uniform_solution() {
        let mut sols = alloc::vec::Vec::new();
        for ws in [super::WarmStep::Uniform, super::WarmStep::PerComponent] {
            let mut settings = Settings::for_problem::<Chain<3>>();
            settings.warm_step = ws;
            let mut s = super::Solver::<Chain<3>>::new(settings).unwrap();
            let (x0, mut xref) = ([0.0], [0.0; 4]);
            let p = super::Params { x0: &x0, xref: &xref, obstacles: &[], targets: &[] };
            assert_eq!(s.solve(&p, super::WarmStart::Cold).status, super::Status::Converged);
            // A reference far beyond the input bound: the controls go to their bound at once.
            xref = [0.0, 5.0, 10.0, 15.0];
            let p = super::Params { x0: &x0, xref: &xref, obstacles: &[], targets: &[] };
            let r = s.solve(&p, super::WarmStart::Previous);
            assert_eq!(r.status, super::Status::Converged, "{ws:?}: {r:?}");
            sols.push((s.solution().u.clone(), r.iterations));
        }
        for (a, b) in sols[0].0.iter().zip(&sols[1].0) {
            assert!((a - b).abs() <= 1e-5, "{a} vs {b}");
        }
        // The bounds become active together instead of one per step (measured: 7 and 4 Newton
        // steps).
        assert!(sols[1].1 < sols[0].1, "Newton steps: uniform {}, per component {}", sols[0].1, sols[1].1);
    }

    /// `cold_mu_strategy` takes the solves that start cold, and only them: a cold solve runs as
    /// with `mu_strategy = Adaptive` (the same bits), a solve warm-started from a guess with
    /// multipliers as with `Monotone`.
    #[test]
    fn the_cold_strategy_takes_the_cold_solves_only() {
        use super::MuStrategy::{Adaptive, Monotone};
        let solver = |mu: super::MuStrategy, cold: Option<super::MuStrategy>| {
            let mut settings = Settings::for_problem::<Chain<3>>();
            (settings.mu_strategy, settings.cold_mu_strategy) = (mu, cold);
            super::Solver::<Chain<3>>::new(settings).unwrap()
        };
        let (mut monotone, mut adaptive, mut mixed) =
            (solver(Monotone, None), solver(Adaptive, None), solver(Monotone, Some(Adaptive)));
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<alloc::vec::Vec<_>>();
        let (x0, xref) = ([0.0], [0.0, 5.0, 10.0, 15.0]);
        let p = super::Params { x0: &x0, xref: &xref, obstacles: &[], targets: &[] };
        let run = |s: &mut super::Solver<Chain<3>>, w: super::WarmStart<'_>| {
            let r = s.solve(&p, w);
            assert_eq!(r.status, super::Status::Converged, "{r:?}");
            (r.iterations, bits(&s.solution().u), bits(&s.solution().lam))
        };
        let cold = run(&mut mixed, super::WarmStart::Cold);
        assert_eq!(cold, run(&mut adaptive, super::WarmStart::Cold), "cold: as Adaptive");
        assert_ne!(cold, run(&mut monotone, super::WarmStart::Cold), "the strategies differ here");
        // A warm start from a perturbed copy of that solution, with its multipliers.
        let sol = mixed.solution().clone();
        let x: alloc::vec::Vec<f64> = sol.x.iter().map(|v| 0.9 * v).collect();
        let u: alloc::vec::Vec<f64> = sol.u.iter().map(|v| 0.9 * v).collect();
        let guess = super::Guess { x: &x, u: &u, slack: &[], sigma: &[], lam: &sol.lam };
        let warm = run(&mut mixed, super::WarmStart::Guess(guess));
        assert_eq!(warm, run(&mut monotone, super::WarmStart::Guess(guess)), "warm: as Monotone");
        assert_ne!(warm, run(&mut adaptive, super::WarmStart::Guess(guess)), "the strategies differ here");
    }
}
