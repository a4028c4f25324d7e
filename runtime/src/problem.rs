//! The interface between a generated problem and the solver.
//!
//! # The NLP
//! A generated problem is the stage-wise nonlinear program
//!
//! ```text
//! minimize    sum_{k<N} l(w_k, p_k) + alpha2 * sum_{k<N} ||sigma_k||^2 + l_N(x_N, p_N)
//! subject to  x_0 = x0 (given)
//!             x_{k+1} = phi(w_k)                      k < N   (dynamics)
//!             W_LOWER <= w_k <= W_UPPER               k < N   (box bounds)
//!             XN_LOWER <= x_N <= XN_UPPER                     (terminal box bounds)
//!             g(w_k, p_k) + sigma_k >= 0              k < M   (soft CBF rows, sigma_k free)
//!             g_tail(w_k, p_k) + sigma_k >= 0         M <= k < N   (soft clearance rows)
//!             V^2 - w_k[vx]^2 - w_k[vy]^2 >= 0        k < N   (speed norm, if SPEED_NORM)
//! ```
//!
//! with the stage vector `w_k = [x_k (NX), u_k (NU), s_k (NS)]`: state, control and dynamics
//! slack (`NS` is `NX` when the spec relaxes the dynamics, else 0). For the seed's formulation,
//! `phi(w) = x + dt f(x, u) + s` and the soft rows are the discrete-time CBFs, written through the
//! dynamics (as acados does): with `p_{k+1}` the clearance point of `phi(w_k)`,
//! `g_j = h(p_{k+1}, o_{j,k+1}) - (1 - gamma) h(p_k, o_{j,k})`, `h(p, o) = ||p - o||^2 - d_safe^2`.
//! Wherever the dynamics hold this is exactly the seed's constraint on `(x_k, x_{k+1})`.
//! The stages past the CBF stages carry [`Ocp::NG_TAIL`] clearance rows (`sigma_k` then has
//! `NG_TAIL` entries): one per clearance body, a smooth minimum over the obstacle points of the
//! body's clearance at `phi(w_k)` in metres (`mpc_codegen::tail`), so that every state of the
//! plan, not only the first `M`, is kept clear.
//!
//! # Parameters
//! Each stage reads `p_k` of length [`Ocp::NP`]:
//! `[xref_k (NX), o_k (D NOBS), o_{k+1} (D NOBS), target_k (NT), tuning (NTUNE)]`, obstacle points as `(x, y)`
//! pairs (`D = OBS_DIM = 2`) or `(x, y, z)` triples (`D = 3`) in obstacle order, and the
//! end-effector target pose `[x, y, z, qw, qx, qy, qz]` in the map frame (`NT = 7`; `NT = 0`
//! without an end-effector task). [`Ocp::P_XREF`], [`Ocp::P_OBS`], [`Ocp::P_OBS_NEXT`] and
//! [`Ocp::P_TARGET`] are the offsets. The terminal stage uses `xref_N` and `target_N`. The last
//! [`Ocp::NTUNE`] values (at [`Ocp::P_TUNE`]) are the run-time problem data, the same at every
//! stage: the weights, d_safe, gamma and margins named by [`Ocp::TUNING_NAMES`], which the solver
//! keeps (`Solver::set_tuning`) and writes there, so that they change without a rebuild.
//!
//! # Clearance bodies
//! The soft rows are obstacle-major: row `j * NBODY + b` keeps body `b` clear of point `j`. The
//! bodies are the base clearance points (at `d_safe`, or at its own radius for a footprint
//! circle; distance in the plane), then the
//! collision spheres (at radius plus margin; distance in the plane for `OBS_DIM = 2`, in space
//! for 3), each with `h = |c - o|^2 - r^2`.
//!
//! # Kernel conventions
//! - Outputs are dense row-major blocks; a kernel writes only the structural nonzeros, listed in
//!   the `*_NZ` consts, so the caller zeroes a block once and may keep it.
//! - Hessians are symmetric: both triangles are written; the `*_HESS_NZ` lists give the lower
//!   triangle (`row >= col`).
//! - Every slice must have exactly the documented length. A kernel given a wrongly sized slice
//!   writes nothing (value kernels return NaN); none panics or allocates.

/// Solver settings carried by the spec, used by the solver as its defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverDefaults {
    /// Convergence tolerance on every scaled KKT residual.
    pub tolerance: f64,
    /// Tolerance of the "acceptable" status.
    pub acceptable_tolerance: f64,
    /// Iteration limit.
    pub max_iterations: usize,
    /// Wall-time limit of one solve (s).
    pub time_limit: f64,
}

/// The limit on the speed norm of an omnidirectional base, `sqrt(vx^2 + vy^2) <= max`, on top
/// of the box bounds of each axis ([`Ocp::SPEED_NORM`]). The solver keeps it as a hard
/// inequality of every stage `k < N`, with its own barrier term and multiplier.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedNorm {
    /// Index in `w` of the body-frame x speed `vx`.
    pub vx: usize,
    /// Index in `w` of the body-frame y speed `vy`.
    pub vy: usize,
    /// The limit `V` (m/s), finite and `> 0`.
    pub max: f64,
}

/// What a run-time problem value is (see [`Ocp::TUNING_NAMES`]), for its validation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TuningKind {
    /// A cost weight: finite, `>= 0`.
    Weight,
    /// A distance (`d_safe`): finite, `> 0`.
    Distance,
    /// The CBF decay `gamma`: in `(0, 1]`.
    Decay,
    /// A margin (the collision spheres'): finite, `>= 0`.
    Margin,
    /// The CBF slack weight `alpha2` (read by the solver, not the kernels): finite, `> 0`.
    SoftWeight,
}

impl TuningKind {
    /// Whether `v` is a valid value of this kind.
    pub fn accepts(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                TuningKind::Weight | TuningKind::Margin => v >= 0.0,
                TuningKind::Distance | TuningKind::SoftWeight => v > 0.0,
                TuningKind::Decay => v > 0.0 && v <= 1.0,
            }
    }

    /// The valid range, in words.
    pub fn range(self) -> &'static str {
        match self {
            TuningKind::Weight | TuningKind::Margin => "finite and >= 0",
            TuningKind::Distance | TuningKind::SoftWeight => "finite and > 0",
            TuningKind::Decay => "in (0, 1]",
        }
    }
}

/// A generated whole-body MPC problem: sizes, bounds, sparsity and kernels.
///
/// Implemented by the zero-sized type that `mpc-codegen` emits for a spec; see the module docs for
/// the NLP, the parameter layout and the kernel conventions.
pub trait Ocp {
    /// The robot's name from the spec.
    const NAME: &'static str;
    /// Horizon length (control intervals).
    const N: usize;
    /// States per stage.
    const NX: usize;
    /// Controls per stage.
    const NU: usize;
    /// Dynamics slacks per stage (0 or `NX`).
    const NS: usize;
    /// Stage vector length `NX + NU + NS`.
    const NW: usize;
    /// Obstacle points per stage.
    const NOBS: usize;
    /// Soft rows per stage (obstacles times clearance points), obstacle-major.
    const NG: usize;
    /// Number of stages `0..M` that carry the soft rows.
    const M: usize;
    /// Clearance rows per stage on the stages `M..N` (the tail): one per clearance body, or 0.
    /// Soft like the CBF rows, with the same weight.
    const NG_TAIL: usize = 0;
    /// Parameters per stage.
    const NP: usize;
    /// Offset of `xref_k` in the stage parameters.
    const P_XREF: usize;
    /// Offset of the obstacle points of stage k in the stage parameters.
    const P_OBS: usize;
    /// Offset of the obstacle points of stage k + 1 in the stage parameters.
    const P_OBS_NEXT: usize;
    /// Coordinates per obstacle point: 2 (`x, y`) or 3 (`x, y, z`).
    const OBS_DIM: usize;
    /// Clearance bodies (base points, then collision spheres): `NG = NOBS * NBODY`.
    const NBODY: usize;
    /// End-effector target parameters per stage: 7 (`[x, y, z, qw, qx, qy, qz]`) or 0.
    const NT: usize;
    /// Offset of the end-effector target in the stage parameters.
    const P_TARGET: usize;
    /// Run-time problem values per stage (0 when the spec bakes them in as constants).
    const NTUNE: usize;
    /// Offset of the run-time problem values in the stage parameters.
    const P_TUNE: usize;
    /// Names of the run-time problem values (the spec's key paths: `Q.x`, `R.omega`,
    /// `terminal.theta`, `dynamics_slack.weight`, `obstacles.d_safe`, `obstacles.gamma`,
    /// `obstacles.sphere_margin`, `obstacles.slack_weight`, `end_effector.position_weight`, ...).
    const TUNING_NAMES: &'static [&'static str];
    /// The spec's values of them, the defaults.
    const TUNING_DEFAULTS: &'static [f64];
    /// How each is validated.
    const TUNING_KINDS: &'static [TuningKind];
    /// Sampling time (s).
    const DT: f64;
    /// State names, in order.
    const STATE_NAMES: &'static [&'static str];
    /// Control names, in order.
    const CONTROL_NAMES: &'static [&'static str];
    /// Whether each state's tracking error wraps to (-pi, pi].
    const STATE_WRAPS: &'static [bool];
    /// Lower bounds of `w_k` (`-inf` where unbounded).
    const W_LOWER: &'static [f64];
    /// Upper bounds of `w_k` (`+inf` where unbounded).
    const W_UPPER: &'static [f64];
    /// Lower bounds of `x_N`.
    const XN_LOWER: &'static [f64];
    /// Upper bounds of `x_N`.
    const XN_UPPER: &'static [f64];
    /// Lower bounds of each state's rate of change `dx_i/dt` (its joint-velocity control's lower
    /// bound; `-inf` for a state without one). With [`Ocp::STATE_RATE_UPPER`], what the solver
    /// uses to relax the bounds of a state that `x0` has outside them (see `Report::x0_outside`).
    const STATE_RATE_LOWER: &'static [f64];
    /// Upper bounds of each state's rate of change (`+inf` for a state without one).
    const STATE_RATE_UPPER: &'static [f64];
    /// Weight alpha2 of the soft-row slacks: the cost adds `alpha2 * sigma^2` per row.
    const G_SOFT_WEIGHT: f64;
    /// The limit on the base's speed norm (`base.max_speed` of an omnidirectional base), if any.
    const SPEED_NORM: Option<SpeedNorm> = None;
    /// Solver settings from the spec.
    const DEFAULTS: SolverDefaults;
    /// Structural nonzeros `(row, col)` of the dynamics Jacobian `d phi / d w` (NX x NW).
    const PHI_JAC_NZ: &'static [(u16, u16)];
    /// Structural nonzeros of the soft-row Jacobian `d g / d w` (NG x NW).
    const G_JAC_NZ: &'static [(u16, u16)];
    /// Structural nonzeros of the stage cost gradient (indices into `w`).
    const COST_GRAD_NZ: &'static [u16];
    /// Structural nonzeros (lower triangle) of the stage Lagrangian Hessian (NW x NW).
    const HESS_NZ: &'static [(u16, u16)];
    /// Structural nonzeros of the clearance-row Jacobian `d g_tail / d w` (NG_TAIL x NW).
    const G_TAIL_JAC_NZ: &'static [(u16, u16)] = &[];
    /// Structural nonzeros (lower triangle) of [`Ocp::stage_hessian_tail`] (NW x NW).
    const HESS_TAIL_NZ: &'static [(u16, u16)];
    /// Structural nonzeros of the terminal cost gradient (indices into `x`).
    const TERMINAL_GRAD_NZ: &'static [u16];
    /// Structural nonzeros (lower triangle) of the terminal cost Hessian (NX x NX).
    const TERMINAL_HESS_NZ: &'static [(u16, u16)];

    /// Stage values at `w` (NW) with parameters `p` (NP): writes `phi(w)` (NX) and `g(w, p)` (NG),
    /// returns the stage cost `l(w, p)`.
    fn stage_values(w: &[f64], p: &[f64], phi: &mut [f64], g: &mut [f64]) -> f64;

    /// Stage first derivatives: the cost gradient (NW), `d phi / d w` (NX x NW) and
    /// `d g / d w` (NG x NW).
    fn stage_jacobians(w: &[f64], p: &[f64], grad: &mut [f64], phi_jac: &mut [f64], g_jac: &mut [f64]);

    /// Hessian (NW x NW) of the stage Lagrangian `l(w, p) + lam_phi' phi(w) + lam_g' g(w, p)`,
    /// with `lam_phi` (NX) and `lam_g` (NG) as given (the caller chooses the signs).
    fn stage_hessian(w: &[f64], p: &[f64], lam_phi: &[f64], lam_g: &[f64], hess: &mut [f64]);

    /// [`Ocp::stage_values`] of a stage past the CBF stages (`k >= M`): writes `phi(w)` and
    /// the clearance rows `g_tail(w, p)` (NG_TAIL), returns the stage cost.
    fn stage_values_tail(w: &[f64], p: &[f64], phi: &mut [f64], g: &mut [f64]) -> f64;

    /// [`Ocp::stage_jacobians`] of a stage past the CBF stages: the cost gradient,
    /// `d phi / d w` and `d g_tail / d w` (NG_TAIL x NW).
    fn stage_jacobians_tail(w: &[f64], p: &[f64], grad: &mut [f64], phi_jac: &mut [f64], g_jac: &mut [f64]);

    /// Hessian of `l(w, p) + lam_phi' phi(w) + lam_g' g_tail(w, p)` (`lam_g`: NG_TAIL) of a
    /// stage past the CBF stages. It writes the structural nonzeros of its own pattern,
    /// [`Ocp::HESS_TAIL_NZ`].
    fn stage_hessian_tail(w: &[f64], p: &[f64], lam_phi: &[f64], lam_g: &[f64], hess: &mut [f64]);

    /// Terminal cost `l_N(x, p)` (0 when the spec has none).
    fn terminal_value(x: &[f64], p: &[f64]) -> f64;

    /// Gradient (NX) of the terminal cost.
    fn terminal_gradient(x: &[f64], p: &[f64], grad: &mut [f64]);

    /// Hessian (NX x NX) of the terminal cost.
    fn terminal_hessian(x: &[f64], p: &[f64], hess: &mut [f64]);
}
