//! The module's constants: sizes and offsets, the run-time problem values, the `state` and
//! `control` index modules, names, bounds, and the sparsity tables; and the solver defaults of
//! its `Ocp` implementation.

use std::collections::BTreeMap;

use proc_macro2::{Literal, TokenStream};
use quote::quote;

use mpc_spec::{ControlKind, Problem};

use super::{bound, const_ident, float, EmitError, EmitStats};
use crate::ocp::{Sizes, StageFunctions};
use crate::sym::Id;

/// The constants of one module.
pub(super) struct Constants {
    /// Everything the module lists before its type: sizes, index modules, names, bounds, tables.
    pub(super) items: TokenStream,
    /// The `SolverDefaults` of the spec's `solver` section.
    pub(super) defaults: TokenStream,
}

/// Emits the constants of `problem`; the blocks' nonzeros go to `stats`.
pub(super) fn constants(
    problem: &Problem,
    funcs: &StageFunctions,
    stats: &mut EmitStats,
) -> Result<Constants, EmitError> {
    let sz = funcs.sizes;
    let dt = float(problem.dt, "horizon.dt")?;
    let (state_consts, control_consts) = index_consts(problem)?;
    let bounds = Bounds::of(problem, sz);
    let g_soft = float(problem.obstacles.as_ref().map_or(0.0, |o| o.slack_weight), "obstacles.slack_weight")?;
    let speed_norm = speed_norm(problem, sz)?;
    let tuning = Tuning::of(problem, sz)?;
    let defaults = solver_defaults(problem)?;
    let sparsity = Sparsity::of(funcs, stats);
    let sizes = size_items(sz, &dt, &tuning);
    let indices = index_items(problem, &state_consts, &control_consts, &bounds, &g_soft, &speed_norm);
    let tables = sparsity.items();
    Ok(Constants { items: quote!(#sizes #indices #tables), defaults })
}

fn lit(v: usize) -> Literal {
    Literal::usize_unsuffixed(v)
}

/// The `state` and `control` index constants.
fn index_consts(problem: &Problem) -> Result<(Vec<TokenStream>, Vec<TokenStream>), EmitError> {
    let mut state_consts = Vec::new();
    let mut seen = BTreeMap::new();
    for (i, s) in problem.states.iter().enumerate() {
        let id = const_ident(&s.name, &mut seen, "state")?;
        let doc = format!("Index of state `{}` in `x` (and of its slack in `s`).", s.name);
        let lit = lit(i);
        state_consts.push(quote!(#[doc = #doc] pub const #id: usize = #lit;));
    }
    let mut control_consts = Vec::new();
    let mut seen = BTreeMap::new();
    for (i, c) in problem.controls.iter().enumerate() {
        let id = const_ident(&c.name, &mut seen, "control")?;
        let doc = format!("Index of control `{}` in `u`.", c.name);
        let lit = lit(i);
        control_consts.push(quote!(#[doc = #doc] pub const #id: usize = #lit;));
    }
    Ok((state_consts, control_consts))
}

/// The bounds of `w = [x, u, s]`, of `x_N` and of each state's rate of change, as tokens.
struct Bounds {
    w_lower: Vec<TokenStream>,
    w_upper: Vec<TokenStream>,
    xn_lower: Vec<TokenStream>,
    xn_upper: Vec<TokenStream>,
    rate_lower: Vec<TokenStream>,
    rate_upper: Vec<TokenStream>,
}

impl Bounds {
    fn of(problem: &Problem, sz: Sizes) -> Bounds {
        // Bounds of w = [x, u, s] and x_N.
        let mut lower = Vec::with_capacity(sz.nw);
        let mut upper = Vec::with_capacity(sz.nw);
        for s in &problem.states {
            let (l, u) = if s.bounded {
                (s.position_lower, s.position_upper)
            } else {
                (f64::NEG_INFINITY, f64::INFINITY)
            };
            lower.push(l);
            upper.push(u);
        }
        let xn_lower = lower.clone();
        let xn_upper = upper.clone();
        for c in &problem.controls {
            lower.push(c.lower);
            upper.push(c.upper);
        }
        if let Some(slack) = &problem.dynamics_slack {
            for _ in 0..sz.ns {
                lower.push(slack.lower);
                upper.push(slack.upper);
            }
        }
        // The bounds of each state's rate of change: its joint-velocity control's bounds, or none.
        let (mut rate_lower, mut rate_upper) = (vec![f64::NEG_INFINITY; sz.nx], vec![f64::INFINITY; sz.nx]);
        for c in &problem.controls {
            if let ControlKind::JointVelocity { state } = c.kind {
                if state < sz.nx {
                    rate_lower[state] = c.lower;
                    rate_upper[state] = c.upper;
                }
            }
        }
        let bound_tokens = |v: &[f64]| -> Vec<TokenStream> { v.iter().map(|&b| bound(b)).collect() };
        Bounds {
            w_lower: bound_tokens(&lower),
            w_upper: bound_tokens(&upper),
            xn_lower: bound_tokens(&xn_lower),
            xn_upper: bound_tokens(&xn_upper),
            rate_lower: bound_tokens(&rate_lower),
            rate_upper: bound_tokens(&rate_upper),
        }
    }
}

/// The omnidirectional base's speed-norm limit, on `w`'s indices of `vx` and `vy`.
fn speed_norm(problem: &Problem, sz: Sizes) -> Result<TokenStream, EmitError> {
    Ok(
        match (
            problem.max_speed,
            problem.control_index(ControlKind::BaseVx),
            problem.control_index(ControlKind::BaseVy),
        ) {
            (Some(max), Some(ix), Some(iy)) => {
                let (vx, vy, max) = (lit(sz.nx + ix), lit(sz.nx + iy), float(max, "base.max_speed")?);
                quote!(Some(::mpc_runtime::SpeedNorm { vx: #vx, vy: #vy, max: #max }))
            }
            _ => quote!(None),
        },
    )
}

/// Run-time problem data (none when baked in): names, defaults and kinds.
struct Tuning {
    ntune: Literal,
    p_tune: Literal,
    names: Vec<String>,
    defaults: Vec<TokenStream>,
    kinds: Vec<TokenStream>,
}

impl Tuning {
    fn of(problem: &Problem, sz: Sizes) -> Result<Tuning, EmitError> {
        let tuning = if sz.ntune > 0 { crate::ocp::tuning_layout(problem) } else { Vec::new() };
        let (ntune, p_tune) = (lit(tuning.len()), lit(sz.p_tune));
        let names: Vec<String> = tuning.iter().map(|e| e.name.clone()).collect();
        let defaults = tuning.iter().map(|e| float(e.default, &e.name)).collect::<Result<Vec<_>, _>>()?;
        let kinds: Vec<TokenStream> = tuning
            .iter()
            .map(|e| match e.kind {
                crate::ocp::TuningKind::Weight => quote!(::mpc_runtime::TuningKind::Weight),
                crate::ocp::TuningKind::Distance => quote!(::mpc_runtime::TuningKind::Distance),
                crate::ocp::TuningKind::Decay => quote!(::mpc_runtime::TuningKind::Decay),
                crate::ocp::TuningKind::Margin => quote!(::mpc_runtime::TuningKind::Margin),
                crate::ocp::TuningKind::SoftWeight => quote!(::mpc_runtime::TuningKind::SoftWeight),
            })
            .collect();
        Ok(Tuning { ntune, p_tune, names, defaults, kinds })
    }
}

/// The `SolverDefaults` of the spec's `solver` section.
fn solver_defaults(problem: &Problem) -> Result<TokenStream, EmitError> {
    let d = problem.solver;
    let tol = float(d.tolerance, "solver.tolerance")?;
    let acc = float(d.acceptable_tolerance, "solver.acceptable_tolerance")?;
    let maxit = lit(d.max_iterations);
    let tlim = float(d.time_limit, "solver.time_limit")?;
    Ok(quote!(::mpc_runtime::SolverDefaults {
        tolerance: #tol,
        acceptable_tolerance: #acc,
        max_iterations: #maxit,
        time_limit: #tlim,
    }))
}

/// Sizes, offsets and the run-time problem values, with the compile-time checks of their
/// relations.
fn size_items(sz: Sizes, dt: &TokenStream, tuning: &Tuning) -> TokenStream {
    let (n, nx, nu, ns, nw) = (lit(sz.n), lit(sz.nx), lit(sz.nu), lit(sz.ns), lit(sz.nw));
    let (nobs, ng, m, np) = (lit(sz.nobs), lit(sz.ng), lit(sz.m), lit(sz.np));
    let ng_tail = lit(sz.ng_tail);
    let (p_xref, p_obs, p_obs_next) = (lit(sz.p_xref), lit(sz.p_obs), lit(sz.p_obs_next));
    let (obs_dim, nbody, nt, p_target) = (lit(sz.obs_dim), lit(sz.nbody), lit(sz.nt), lit(sz.p_target));
    let Tuning { ntune, p_tune, names: tuning_names, defaults: tuning_defaults, kinds: tuning_kinds } =
        tuning;
    // `M <= N` only when there are CBF stages (with M = 0 the comparison is trivially true and
    // clippy rejects it in the user's crate).
    let horizon_guard = if sz.m > 0 { quote!(assert!(M <= N);) } else { quote!() };
    quote! {
            /// Horizon length (control intervals).
            pub const N: usize = #n;
            /// States per stage.
            pub const NX: usize = #nx;
            /// Controls per stage.
            pub const NU: usize = #nu;
            /// Dynamics slacks per stage (0 or NX).
            pub const NS: usize = #ns;
            /// Stage vector length: `w = [x (NX), u (NU), s (NS)]`.
            pub const NW: usize = #nw;
            /// Obstacle points per stage.
            pub const NOBS: usize = #nobs;
            /// Soft CBF rows per stage.
            pub const NG: usize = #ng;
            /// Stages `0..M` that carry the CBF rows.
            pub const M: usize = #m;
            /// Clearance rows per stage on the stages `M..N` (one per clearance body, or none).
            pub const NG_TAIL: usize = #ng_tail;
            /// Parameters per stage: `[xref (NX), o_k (OBS_DIM NOBS), o_{k+1} (OBS_DIM NOBS), target (NT), tuning (NTUNE)]`.
            pub const NP: usize = #np;
            /// Offset of `xref` in the stage parameters.
            pub const P_XREF: usize = #p_xref;
            /// Offset of the stage's obstacle points `(x, y)` in the stage parameters.
            pub const P_OBS: usize = #p_obs;
            /// Offset of the next stage's obstacle points in the stage parameters.
            pub const P_OBS_NEXT: usize = #p_obs_next;
            /// Coordinates per obstacle point: 2 (`x, y`) or 3 (`x, y, z`).
            pub const OBS_DIM: usize = #obs_dim;
            /// Clearance bodies per obstacle point (base points, then collision spheres).
            pub const NBODY: usize = #nbody;
            /// End-effector target parameters per stage (`[x, y, z, qw, qx, qy, qz]`, or none).
            pub const NT: usize = #nt;
            /// Offset of the end-effector target in the stage parameters.
            pub const P_TARGET: usize = #p_target;
            /// Run-time problem values (weights, d_safe, gamma, ...) in the stage parameters,
            /// set through the solver's `set_tuning` (0 when the spec bakes them in).
            pub const NTUNE: usize = #ntune;
            /// Offset of the run-time problem values in the stage parameters.
            pub const P_TUNE: usize = #p_tune;
            /// Names of the run-time problem values, in order: the spec's key paths.
            pub const TUNING_NAMES: [&str; NTUNE] = [#(#tuning_names),*];
            /// The spec's values: the run-time problem values' defaults.
            pub const TUNING_DEFAULTS: [f64; NTUNE] = [#(#tuning_defaults),*];
            /// How each run-time problem value is validated.
            pub const TUNING_KINDS: [::mpc_runtime::TuningKind; NTUNE] = [#(#tuning_kinds),*];
            /// Offset of the state in `w`.
            pub const W_STATE: usize = 0;
            /// Offset of the control in `w`.
            pub const W_CONTROL: usize = NX;
            /// Offset of the dynamics slack in `w`.
            pub const W_SLACK: usize = NX + NU;
            /// Sampling time (s).
            pub const DT: f64 = #dt;

            const _: () = {
                assert!(NW == NX + NU + NS);
                assert!(NP == NX + 2 * OBS_DIM * NOBS + NT + NTUNE);
                assert!(P_TUNE == NX + 2 * OBS_DIM * NOBS + NT);
                assert!(NG == NOBS * NBODY);
                #horizon_guard
                assert!(STATE_NAMES.len() == NX && CONTROL_NAMES.len() == NU);
            };
    }
}

/// The `state` and `control` index modules, the names, and the bounds.
fn index_items(
    problem: &Problem,
    state_consts: &[TokenStream],
    control_consts: &[TokenStream],
    bounds: &Bounds,
    g_soft: &TokenStream,
    speed_norm: &TokenStream,
) -> TokenStream {
    let state_names: Vec<&str> = problem.states.iter().map(|s| s.name.as_str()).collect();
    let control_names: Vec<&str> = problem.controls.iter().map(|c| c.name.as_str()).collect();
    let wraps: Vec<bool> = problem.states.iter().map(|s| s.wraps).collect();
    let Bounds { w_lower, w_upper, xn_lower, xn_upper, rate_lower, rate_upper } = bounds;
    quote! {
            /// Indices of the states in `x`.
            pub mod state {
                #(#state_consts)*
            }
            /// Indices of the controls in `u`.
            pub mod control {
                #(#control_consts)*
            }

            /// State names, in order.
            pub const STATE_NAMES: [&str; NX] = [#(#state_names),*];
            /// Control names, in order.
            pub const CONTROL_NAMES: [&str; NU] = [#(#control_names),*];
            /// Whether each state's tracking error wraps to (-pi, pi].
            pub const STATE_WRAPS: [bool; NX] = [#(#wraps),*];
            /// Lower bounds of `w = [x, u, s]`.
            pub const W_LOWER: [f64; NW] = [#(#w_lower),*];
            /// Upper bounds of `w = [x, u, s]`.
            pub const W_UPPER: [f64; NW] = [#(#w_upper),*];
            /// Lower bounds of the terminal state.
            pub const XN_LOWER: [f64; NX] = [#(#xn_lower),*];
            /// Upper bounds of the terminal state.
            pub const XN_UPPER: [f64; NX] = [#(#xn_upper),*];
            /// Lower bounds of each state's rate of change (its joint-velocity control's).
            pub const STATE_RATE_LOWER: [f64; NX] = [#(#rate_lower),*];
            /// Upper bounds of each state's rate of change.
            pub const STATE_RATE_UPPER: [f64; NX] = [#(#rate_upper),*];
            /// Weight alpha2 of the CBF slacks (`alpha2 * sigma^2` per row).
            pub const G_SOFT_WEIGHT: f64 = #g_soft;
            /// The limit on the base's speed norm `sqrt(vx^2 + vy^2)` (`base.max_speed`), if any.
            pub const SPEED_NORM: Option<::mpc_runtime::SpeedNorm> = #speed_norm;
    }
}

/// The structural nonzeros of each block, as table entries.
struct Sparsity {
    phi_jac: Vec<TokenStream>,
    g_jac: Vec<TokenStream>,
    cost_grad: Vec<Literal>,
    hess: Vec<TokenStream>,
    g_tail_jac: Vec<TokenStream>,
    hess_tail: Vec<TokenStream>,
    terminal_grad: Vec<Literal>,
    terminal_hess: Vec<TokenStream>,
}

impl Sparsity {
    /// The nonzeros of the stage functions' blocks; their counts go to `stats.blocks`.
    fn of(funcs: &StageFunctions, stats: &mut EmitStats) -> Sparsity {
        let sz = funcs.sizes;
        let g = &funcs.graph;
        let pattern = |ids: &[Id], cols: usize, lower_only: bool| -> Vec<(usize, usize)> {
            let mut out = Vec::new();
            for (k, &id) in ids.iter().enumerate() {
                let (r, c) = (k / cols, k % cols);
                if !g.is_zero(id) && (!lower_only || r >= c) {
                    out.push((r, c));
                }
            }
            out
        };
        let pairs = |p: &[(usize, usize)]| -> Vec<TokenStream> {
            p.iter()
                .map(|&(r, c)| {
                    let (r, c) = (Literal::u16_unsuffixed(r as u16), Literal::u16_unsuffixed(c as u16));
                    quote!((#r, #c))
                })
                .collect()
        };
        let singles = |ids: &[Id]| -> Vec<Literal> {
            ids.iter()
                .enumerate()
                .filter(|(_, &id)| !g.is_zero(id))
                .map(|(k, _)| Literal::u16_unsuffixed(k as u16))
                .collect()
        };
        let phi_jac_nz = pattern(&funcs.phi_jac, sz.nw, false);
        let g_jac_nz = pattern(&funcs.g_jac, sz.nw.max(1), false);
        let hess_nz = pattern(&funcs.hess, sz.nw, true);
        let g_tail_jac_nz = pattern(&funcs.g_tail_jac, sz.nw.max(1), false);
        let hess_tail_nz = pattern(&funcs.hess_tail, sz.nw, true);
        let thess_nz = pattern(&funcs.terminal_hess, sz.nx, true);
        let count_nz = |ids: &[Id]| ids.iter().filter(|&&id| !g.is_zero(id)).count();
        stats.blocks = vec![
            ("cost gradient".into(), count_nz(&funcs.cost_grad), sz.nw),
            ("dynamics Jacobian".into(), count_nz(&funcs.phi_jac), sz.nx * sz.nw),
            ("CBF Jacobian".into(), count_nz(&funcs.g_jac), sz.ng * sz.nw),
            ("clearance-row Jacobian".into(), count_nz(&funcs.g_tail_jac), sz.ng_tail * sz.nw),
            ("Lagrangian Hessian".into(), count_nz(&funcs.hess), sz.nw * sz.nw),
            ("terminal gradient".into(), count_nz(&funcs.terminal_grad), sz.nx),
            ("terminal Hessian".into(), count_nz(&funcs.terminal_hess), sz.nx * sz.nx),
        ];
        Sparsity {
            phi_jac: pairs(&phi_jac_nz),
            g_jac: pairs(&g_jac_nz),
            cost_grad: singles(&funcs.cost_grad),
            hess: pairs(&hess_nz),
            g_tail_jac: pairs(&g_tail_jac_nz),
            hess_tail: pairs(&hess_tail_nz),
            terminal_grad: singles(&funcs.terminal_grad),
            terminal_hess: pairs(&thess_nz),
        }
    }

    /// The sparsity tables.
    fn items(&self) -> TokenStream {
        let Sparsity { phi_jac, g_jac, cost_grad, hess, g_tail_jac, hess_tail, terminal_grad, terminal_hess } =
            self;
        let (n_phi_jac, n_g_jac, n_cost_grad) = (lit(phi_jac.len()), lit(g_jac.len()), lit(cost_grad.len()));
        let (n_hess, n_g_tail_jac, n_hess_tail) =
            (lit(hess.len()), lit(g_tail_jac.len()), lit(hess_tail.len()));
        let (n_tgrad, n_thess) = (lit(terminal_grad.len()), lit(terminal_hess.len()));
        quote! {
            /// Structural nonzeros `(row, col)` of `d phi / d w`.
            pub const PHI_JAC_NZ: [(u16, u16); #n_phi_jac] = [#(#phi_jac),*];
            /// Structural nonzeros `(row, col)` of `d g / d w`.
            pub const G_JAC_NZ: [(u16, u16); #n_g_jac] = [#(#g_jac),*];
            /// Structural nonzeros of the stage cost gradient.
            pub const COST_GRAD_NZ: [u16; #n_cost_grad] = [#(#cost_grad),*];
            /// Structural nonzeros `(row, col)`, lower triangle, of the stage Lagrangian Hessian.
            pub const HESS_NZ: [(u16, u16); #n_hess] = [#(#hess),*];
            /// Structural nonzeros `(row, col)` of `d g_tail / d w` (the stages past the CBF stages).
            pub const G_TAIL_JAC_NZ: [(u16, u16); #n_g_tail_jac] = [#(#g_tail_jac),*];
            /// Structural nonzeros `(row, col)`, lower triangle, of the Hessian of the stages
            /// past the CBF stages (`stage_hessian_tail`).
            pub const HESS_TAIL_NZ: [(u16, u16); #n_hess_tail] = [#(#hess_tail),*];
            /// Structural nonzeros of the terminal cost gradient.
            pub const TERMINAL_GRAD_NZ: [u16; #n_tgrad] = [#(#terminal_grad),*];
            /// Structural nonzeros `(row, col)`, lower triangle, of the terminal cost Hessian.
            pub const TERMINAL_HESS_NZ: [(u16, u16); #n_thess] = [#(#terminal_hess),*];
        }
    }
}
