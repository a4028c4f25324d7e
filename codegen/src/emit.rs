//! Emission: stage functions to a formatted, deterministic Rust module.
//!
//! Kernels are straight-line code. Every graph node a kernel needs is emitted once: a node used
//! more than once is bound to a `let`, a node used once is inlined into its user, so the code reads
//! as formulas. `sin` and `cos` of the same argument become one `sin_cos`; all three are
//! `mpc_runtime::math`'s (the standard library's or `libm`'s), and nothing else the module uses
//! needs `std`, so it compiles in a `#![no_std]` crate. Only structural
//! nonzeros are written. Items are built as tokens with `quote`, parsed into a `syn::File` (a
//! malformed emit fails here, not in the user's crate) and printed with `prettyplease`.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fmt::Write as _;

use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{format_ident, quote};

use mpc_spec::{ControlKind, Problem};

use crate::ocp::{Sizes, StageFunctions};
use crate::sym::{Arg, Graph, Id, Node};

/// Why emission failed.
#[derive(Debug, Clone, PartialEq)]
pub enum EmitError {
    /// Two names map to the same Rust identifier.
    NameCollision(String),
    /// A number that must be finite is not.
    NonFinite(String),
    /// The emitted tokens did not parse (a generator bug).
    Syntax(String),
}

impl std::fmt::Display for EmitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EmitError::NameCollision(s) => write!(f, "name collision in generated code: {s}"),
            EmitError::NonFinite(s) => write!(f, "non-finite number in generated code: {s}"),
            EmitError::Syntax(s) => write!(f, "generated code does not parse (generator bug): {s}"),
        }
    }
}

impl std::error::Error for EmitError {}

/// Statistics of one emitted module, for `check` and the closing report.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct EmitStats {
    /// Structural nonzeros and dense size of each block, by block name.
    pub blocks: Vec<(String, usize, usize)>,
    /// Operation counts per kernel.
    pub kernel_ops: Vec<(String, OpCount)>,
    /// Lines of the formatted module.
    pub lines: usize,
    /// The module's `FINGERPRINT`: FNV-1a of its emitted tokens.
    pub fingerprint: u64,
}

/// Operations in one kernel.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct OpCount {
    /// Additions and subtractions.
    pub add: usize,
    /// Multiplications.
    pub mul: usize,
    /// Negations.
    pub neg: usize,
    /// `sin`, `cos` or `sin_cos` calls.
    pub trig: usize,
    /// `wrap_angle` calls.
    pub wrap: usize,
}

impl std::fmt::Display for OpCount {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} add/sub, {} mul, {} neg, {} trig, {} wrap",
            self.add, self.mul, self.neg, self.trig, self.wrap
        )
    }
}

/// The module's Rust names: module (snake case) and type (camel case).
///
/// Both come from [`mpc_spec::names`], which the spec's checks use too.
pub fn names(problem: &Problem) -> (String, String) {
    (mpc_spec::names::module_name(&problem.name), mpc_spec::names::type_name(&problem.name))
}

/// Emits the module for `problem` and returns its formatted source with statistics.
///
/// `spec_label` is how the header names the spec (a file name, never an absolute path).
pub fn emit(
    problem: &Problem,
    funcs: &StageFunctions,
    spec_label: &str,
) -> Result<(String, EmitStats), EmitError> {
    if let Some(v) = funcs.graph.non_finite() {
        return Err(EmitError::NonFinite(format!("a constant of the stage functions folds to {v}")));
    }
    let sz = funcs.sizes;
    let (module, ty) = names(problem);
    let module_ident = ident(&module)?;
    let ty_ident = ident(&ty)?;
    let mut stats = EmitStats::default();

    // Sizes.
    let usize_lit = |v: usize| Literal::usize_unsuffixed(v);
    let (n, nx, nu, ns, nw) =
        (usize_lit(sz.n), usize_lit(sz.nx), usize_lit(sz.nu), usize_lit(sz.ns), usize_lit(sz.nw));
    let (nobs, ng, m, np) = (usize_lit(sz.nobs), usize_lit(sz.ng), usize_lit(sz.m), usize_lit(sz.np));
    let (p_xref, p_obs, p_obs_next) = (usize_lit(sz.p_xref), usize_lit(sz.p_obs), usize_lit(sz.p_obs_next));
    let (obs_dim, nbody, nt, p_target) =
        (usize_lit(sz.obs_dim), usize_lit(sz.nbody), usize_lit(sz.nt), usize_lit(sz.p_target));
    let dt = float(problem.dt, "horizon.dt")?;

    // Names.
    let mut state_consts = Vec::new();
    let mut seen = BTreeMap::new();
    for (i, s) in problem.states.iter().enumerate() {
        let id = const_ident(&s.name, &mut seen, "state")?;
        let doc = format!("Index of state `{}` in `x` (and of its slack in `s`).", s.name);
        let lit = usize_lit(i);
        state_consts.push(quote!(#[doc = #doc] pub const #id: usize = #lit;));
    }
    let mut control_consts = Vec::new();
    let mut seen = BTreeMap::new();
    for (i, c) in problem.controls.iter().enumerate() {
        let id = const_ident(&c.name, &mut seen, "control")?;
        let doc = format!("Index of control `{}` in `u`.", c.name);
        let lit = usize_lit(i);
        control_consts.push(quote!(#[doc = #doc] pub const #id: usize = #lit;));
    }
    let state_names: Vec<&str> = problem.states.iter().map(|s| s.name.as_str()).collect();
    let control_names: Vec<&str> = problem.controls.iter().map(|c| c.name.as_str()).collect();
    let wraps: Vec<bool> = problem.states.iter().map(|s| s.wraps).collect();

    // Bounds of w = [x, u, s] and x_N.
    let mut lower = Vec::with_capacity(sz.nw);
    let mut upper = Vec::with_capacity(sz.nw);
    for s in &problem.states {
        let (l, u) =
            if s.bounded { (s.position_lower, s.position_upper) } else { (f64::NEG_INFINITY, f64::INFINITY) };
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
    let (rate_lower, rate_upper) = (bound_tokens(&rate_lower), bound_tokens(&rate_upper));
    let (w_lower, w_upper) = (bound_tokens(&lower), bound_tokens(&upper));
    let (xn_lower, xn_upper) = (bound_tokens(&xn_lower), bound_tokens(&xn_upper));
    let g_soft = float(problem.obstacles.as_ref().map_or(0.0, |o| o.slack_weight), "obstacles.slack_weight")?;
    // The omnidirectional base's speed-norm limit, on `w`'s indices of `vx` and `vy`.
    let speed_norm = match (
        problem.max_speed,
        problem.control_index(ControlKind::BaseVx),
        problem.control_index(ControlKind::BaseVy),
    ) {
        (Some(max), Some(ix), Some(iy)) => {
            let (vx, vy, max) = (usize_lit(sz.nx + ix), usize_lit(sz.nx + iy), float(max, "base.max_speed")?);
            quote!(Some(::mpc_runtime::SpeedNorm { vx: #vx, vy: #vy, max: #max }))
        }
        _ => quote!(None),
    };
    // Run-time problem data (none when baked in).
    let tuning = if sz.ntune > 0 { crate::ocp::tuning_layout(problem) } else { Vec::new() };
    let (ntune, p_tune) = (usize_lit(tuning.len()), usize_lit(sz.p_tune));
    let tuning_names: Vec<&str> = tuning.iter().map(|e| e.name.as_str()).collect();
    let tuning_defaults = tuning.iter().map(|e| float(e.default, &e.name)).collect::<Result<Vec<_>, _>>()?;
    let tuning_kinds: Vec<TokenStream> = tuning
        .iter()
        .map(|e| match e.kind {
            crate::ocp::TuningKind::Weight => quote!(::mpc_runtime::TuningKind::Weight),
            crate::ocp::TuningKind::Distance => quote!(::mpc_runtime::TuningKind::Distance),
            crate::ocp::TuningKind::Decay => quote!(::mpc_runtime::TuningKind::Decay),
            crate::ocp::TuningKind::Margin => quote!(::mpc_runtime::TuningKind::Margin),
            crate::ocp::TuningKind::SoftWeight => quote!(::mpc_runtime::TuningKind::SoftWeight),
        })
        .collect();
    let d = problem.solver;
    let tol = float(d.tolerance, "solver.tolerance")?;
    let acc = float(d.acceptable_tolerance, "solver.acceptable_tolerance")?;
    let maxit = usize_lit(d.max_iterations);
    let tlim = float(d.time_limit, "solver.time_limit")?;

    // Sparsity.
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
    let hess_ns_nz = pattern(&funcs.hess_no_soft, sz.nw, true);
    let thess_nz = pattern(&funcs.terminal_hess, sz.nx, true);
    let cost_grad_nz = singles(&funcs.cost_grad);
    let tgrad_nz = singles(&funcs.terminal_grad);
    let count_nz = |ids: &[Id]| ids.iter().filter(|&&id| !g.is_zero(id)).count();
    stats.blocks = vec![
        ("cost gradient".into(), count_nz(&funcs.cost_grad), sz.nw),
        ("dynamics Jacobian".into(), count_nz(&funcs.phi_jac), sz.nx * sz.nw),
        ("CBF Jacobian".into(), count_nz(&funcs.g_jac), sz.ng * sz.nw),
        ("Lagrangian Hessian".into(), count_nz(&funcs.hess), sz.nw * sz.nw),
        ("terminal gradient".into(), count_nz(&funcs.terminal_grad), sz.nx),
        ("terminal Hessian".into(), count_nz(&funcs.terminal_hess), sz.nx * sz.nx),
    ];
    let (phi_jac_tokens, g_jac_tokens, hess_tokens, thess_tokens) =
        (pairs(&phi_jac_nz), pairs(&g_jac_nz), pairs(&hess_nz), pairs(&thess_nz));
    let (hess_ns_tokens, n_hess_ns) = (pairs(&hess_ns_nz), usize_lit(hess_ns_nz.len()));
    let (n_phi_jac, n_g_jac, n_hess, n_thess) = (
        usize_lit(phi_jac_nz.len()),
        usize_lit(g_jac_nz.len()),
        usize_lit(hess_nz.len()),
        usize_lit(thess_nz.len()),
    );
    let (n_cost_grad, n_tgrad) = (usize_lit(cost_grad_nz.len()), usize_lit(tgrad_nz.len()));

    // Kernels.
    let names = InputNames::new(problem, sz);
    let flat = |target: &'static str, ids: &[Id]| -> Vec<Write> {
        ids.iter().enumerate().map(|(k, &id)| Write { target, index: Index::Flat(k), id }).collect()
    };
    let block = |target: &'static str, ids: &[Id], cols: usize, helper: &'static str| -> Vec<Write> {
        ids.iter()
            .enumerate()
            .map(|(k, &id)| Write { target, index: Index::At(helper, k / cols, k % cols), id })
            .collect()
    };
    let kernels = [
        KernelDef {
            name: "stage_values".into(),
            doc: "Stage values: writes `phi(w)` and the soft rows `g(w, p)`, returns the stage cost.".into(),
            params: vec![
                Param::input("w", Arg::W, "NW"),
                Param::input("p", Arg::P, "NP"),
                Param::output("phi", "NX"),
                Param::output("g", "NG"),
            ],
            ret: Some(funcs.cost),
            writes: [flat("phi", &funcs.phi), flat("g", &funcs.g)].concat(),
        },
        KernelDef {
            name: "stage_jacobians".into(),
            doc: "Stage first derivatives: cost gradient, `d phi / d w` and `d g / d w` (row-major).".into(),
            params: vec![
                Param::input("w", Arg::W, "NW"),
                Param::input("p", Arg::P, "NP"),
                Param::output("grad", "NW"),
                Param::output("phi_jac", "NX * NW"),
                Param::output("g_jac", "NG * NW"),
            ],
            ret: None,
            writes: [
                flat("grad", &funcs.cost_grad),
                block("phi_jac", &funcs.phi_jac, sz.nw, "w_at"),
                block("g_jac", &funcs.g_jac, sz.nw, "w_at"),
            ]
            .concat(),
        },
        KernelDef {
            name: "stage_hessian".into(),
            doc: "Hessian of `l + lam_phi' phi + lam_g' g` with respect to `w` (row-major, both triangles).".into(),
            params: vec![
                Param::input("w", Arg::W, "NW"),
                Param::input("p", Arg::P, "NP"),
                Param::input("lam_phi", Arg::LamPhi, "NX"),
                Param::input("lam_g", Arg::LamG, "NG"),
                Param::output("hess", "NW * NW"),
            ],
            ret: None,
            writes: block("hess", &funcs.hess, sz.nw, "w_at"),
        },
        KernelDef {
            name: "stage_values_no_soft".into(),
            doc: "`stage_values` of a stage without soft rows (`k >= M`): writes `phi(w)`, returns the stage cost.".into(),
            params: vec![Param::input("w", Arg::W, "NW"), Param::input("p", Arg::P, "NP"), Param::output("phi", "NX")],
            ret: Some(funcs.cost),
            writes: flat("phi", &funcs.phi),
        },
        KernelDef {
            name: "stage_jacobians_no_soft".into(),
            doc: "`stage_jacobians` of a stage without soft rows: cost gradient and `d phi / d w`.".into(),
            params: vec![
                Param::input("w", Arg::W, "NW"),
                Param::input("p", Arg::P, "NP"),
                Param::output("grad", "NW"),
                Param::output("phi_jac", "NX * NW"),
            ],
            ret: None,
            writes: [flat("grad", &funcs.cost_grad), block("phi_jac", &funcs.phi_jac, sz.nw, "w_at")].concat(),
        },
        KernelDef {
            name: "stage_hessian_no_soft".into(),
            doc: "Hessian of `l + lam_phi' phi` (a stage without soft rows; row-major, both triangles).".into(),
            params: vec![
                Param::input("w", Arg::W, "NW"),
                Param::input("p", Arg::P, "NP"),
                Param::input("lam_phi", Arg::LamPhi, "NX"),
                Param::output("hess", "NW * NW"),
            ],
            ret: None,
            writes: block("hess", &funcs.hess_no_soft, sz.nw, "w_at"),
        },
        KernelDef {
            name: "terminal_value".into(),
            doc: "Terminal cost `l_N(x, p)`.".into(),
            params: vec![Param::input("x", Arg::W, "NX"), Param::input("p", Arg::P, "NP")],
            ret: Some(funcs.terminal),
            writes: vec![],
        },
        KernelDef {
            name: "terminal_gradient".into(),
            doc: "Gradient of the terminal cost.".into(),
            params: vec![
                Param::input("x", Arg::W, "NX"),
                Param::input("p", Arg::P, "NP"),
                Param::output("grad", "NX"),
            ],
            ret: None,
            writes: flat("grad", &funcs.terminal_grad),
        },
        KernelDef {
            name: "terminal_hessian".into(),
            doc: "Hessian of the terminal cost (row-major, both triangles).".into(),
            params: vec![
                Param::input("x", Arg::W, "NX"),
                Param::input("p", Arg::P, "NP"),
                Param::output("hess", "NX * NX"),
            ],
            ret: None,
            writes: block("hess", &funcs.terminal_hess, sz.nx, "x_at"),
        },
    ];
    let mut kernel_fns = Vec::new();
    let mut trait_fns = Vec::new();
    for k in &kernels {
        let (tokens, ops) = kernel(g, k, &names)?;
        stats.kernel_ops.push((k.name.to_string(), ops));
        kernel_fns.push(tokens);
        trait_fns.push(trait_forward(k));
    }
    let fk_module = fk_module(problem, funcs, &names, &mut stats)?;

    let uses_helper = |h: &str| {
        kernels.iter().any(|k| {
            k.writes.iter().any(|w| matches!(w.index, Index::At(n, ..) if n == h) && !g.is_zero(w.id))
        })
    };
    let mut helpers = Vec::new();
    if uses_helper("w_at") {
        helpers.push(quote! {
            /// Row-major index into a block with `NW` columns.
            #[inline(always)]
            const fn w_at(row: usize, col: usize) -> usize {
                row * NW + col
            }
        });
    }
    if uses_helper("x_at") {
        helpers.push(quote! {
            /// Row-major index into a block with `NX` columns.
            #[inline(always)]
            const fn x_at(row: usize, col: usize) -> usize {
                row * NX + col
            }
        });
    }

    let module_doc = format!(
        "Whole-body MPC of `{}`, generated from `{}`: N = {}, NX = {}, NU = {}, NS = {}, {} obstacle points, CBF on {} stages.",
        problem.name, spec_label.escape_debug(), sz.n, sz.nx, sz.nu, sz.ns, sz.nobs, sz.m
    );
    let ty_doc = format!("The generated problem of `{}`; implements [`mpc_runtime::Ocp`].", problem.name);
    let name_lit = problem.name.as_str();

    // `M <= N` only when there are CBF stages (with M = 0 the comparison is trivially true and
    // clippy rejects it in the user's crate).
    let horizon_guard = if sz.m > 0 { quote!(assert!(M <= N);) } else { quote!() };
    let inner = quote! {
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

            /// Structural nonzeros `(row, col)` of `d phi / d w`.
            pub const PHI_JAC_NZ: [(u16, u16); #n_phi_jac] = [#(#phi_jac_tokens),*];
            /// Structural nonzeros `(row, col)` of `d g / d w`.
            pub const G_JAC_NZ: [(u16, u16); #n_g_jac] = [#(#g_jac_tokens),*];
            /// Structural nonzeros of the stage cost gradient.
            pub const COST_GRAD_NZ: [u16; #n_cost_grad] = [#(#cost_grad_nz),*];
            /// Structural nonzeros `(row, col)`, lower triangle, of the stage Lagrangian Hessian.
            pub const HESS_NZ: [(u16, u16); #n_hess] = [#(#hess_tokens),*];
            /// Structural nonzeros `(row, col)`, lower triangle, of the Hessian of the stages
            /// without soft rows (`stage_hessian_no_soft`; a subset of `HESS_NZ`).
            pub const HESS_NO_SOFT_NZ: [(u16, u16); #n_hess_ns] = [#(#hess_ns_tokens),*];
            /// Structural nonzeros of the terminal cost gradient.
            pub const TERMINAL_GRAD_NZ: [u16; #n_tgrad] = [#(#tgrad_nz),*];
            /// Structural nonzeros `(row, col)`, lower triangle, of the terminal cost Hessian.
            pub const TERMINAL_HESS_NZ: [(u16, u16); #n_thess] = [#(#thess_tokens),*];

            #[doc = #ty_doc]
            #[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
            pub struct #ty_ident;

            impl ::mpc_runtime::Ocp for #ty_ident {
                const NAME: &'static str = #name_lit;
                const N: usize = N;
                const NX: usize = NX;
                const NU: usize = NU;
                const NS: usize = NS;
                const NW: usize = NW;
                const NOBS: usize = NOBS;
                const NG: usize = NG;
                const M: usize = M;
                const NP: usize = NP;
                const P_XREF: usize = P_XREF;
                const P_OBS: usize = P_OBS;
                const P_OBS_NEXT: usize = P_OBS_NEXT;
                const OBS_DIM: usize = OBS_DIM;
                const NBODY: usize = NBODY;
                const NT: usize = NT;
                const P_TARGET: usize = P_TARGET;
                const NTUNE: usize = NTUNE;
                const P_TUNE: usize = P_TUNE;
                const TUNING_NAMES: &'static [&'static str] = &TUNING_NAMES;
                const TUNING_DEFAULTS: &'static [f64] = &TUNING_DEFAULTS;
                const TUNING_KINDS: &'static [::mpc_runtime::TuningKind] = &TUNING_KINDS;
                const DT: f64 = DT;
                const STATE_NAMES: &'static [&'static str] = &STATE_NAMES;
                const CONTROL_NAMES: &'static [&'static str] = &CONTROL_NAMES;
                const STATE_WRAPS: &'static [bool] = &STATE_WRAPS;
                const W_LOWER: &'static [f64] = &W_LOWER;
                const W_UPPER: &'static [f64] = &W_UPPER;
                const XN_LOWER: &'static [f64] = &XN_LOWER;
                const STATE_RATE_LOWER: &'static [f64] = &STATE_RATE_LOWER;
                const STATE_RATE_UPPER: &'static [f64] = &STATE_RATE_UPPER;
                const XN_UPPER: &'static [f64] = &XN_UPPER;
                const G_SOFT_WEIGHT: f64 = G_SOFT_WEIGHT;
                const SPEED_NORM: Option<::mpc_runtime::SpeedNorm> = SPEED_NORM;
                const DEFAULTS: ::mpc_runtime::SolverDefaults = ::mpc_runtime::SolverDefaults {
                    tolerance: #tol,
                    acceptable_tolerance: #acc,
                    max_iterations: #maxit,
                    time_limit: #tlim,
                };
                const PHI_JAC_NZ: &'static [(u16, u16)] = &PHI_JAC_NZ;
                const G_JAC_NZ: &'static [(u16, u16)] = &G_JAC_NZ;
                const COST_GRAD_NZ: &'static [u16] = &COST_GRAD_NZ;
                const HESS_NZ: &'static [(u16, u16)] = &HESS_NZ;
                const HESS_NO_SOFT_NZ: &'static [(u16, u16)] = &HESS_NO_SOFT_NZ;
                const TERMINAL_GRAD_NZ: &'static [u16] = &TERMINAL_GRAD_NZ;
                const TERMINAL_HESS_NZ: &'static [(u16, u16)] = &TERMINAL_HESS_NZ;
                #(#trait_fns)*
            }

            /// The kernels on fixed-size arrays: straight-line code, no allocation, no panic.
            pub mod kernels {
                use super::{NG, NP, NW, NX};

                #(#helpers)*

                #(#kernel_fns)*
            }

            #fk_module
    };
    let fingerprint = fingerprint(&inner.to_string());
    stats.fingerprint = fingerprint;
    let fp = Literal::u64_unsuffixed(fingerprint);
    let file = quote! {
        #[doc = #module_doc]
        #[allow(clippy::approx_constant, clippy::excessive_precision, clippy::too_many_lines, clippy::unreadable_literal, non_snake_case)]
        pub mod #module_ident {
            /// FNV-1a hash of everything else this module emits: equal fingerprints mean equal
            /// generated code, so a tool can tell whether a spec matches a compiled problem.
            pub const FINGERPRINT: u64 = #fp;
            #inner
        }
    };
    let parsed: syn::File = syn::parse2(file).map_err(|e| EmitError::Syntax(e.to_string()))?;
    let body = prettyplease::unparse(&parsed);
    let mut out = String::new();
    let _ = writeln!(
        out,
        "// @generated by mpc-codegen {} from the spec `{}` (robot `{}`). Do not edit: edit the spec.",
        env!("CARGO_PKG_VERSION"),
        // A file name is any string: a newline in it would end the comment and put the rest of
        // the name into the module as code. Escaped, it stays on the comment's line.
        spec_label.escape_debug(),
        problem.name
    );
    let _ = writeln!(
        out,
        "// N = {}, NX = {}, NU = {}, NS = {}, NOBS = {}, NG = {}, M = {}; structural nonzeros: {}.",
        sz.n,
        sz.nx,
        sz.nu,
        sz.ns,
        sz.nobs,
        sz.ng,
        sz.m,
        stats
            .blocks
            .iter()
            .map(|(name, nz, dense)| format!("{name} {nz}/{dense}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    out.push_str(&body);
    stats.lines = out.lines().count();
    Ok((out, stats))
}

/// The `fk` module: map-frame poses of the links the problem uses, the end-effector point and
/// the sphere centres, as straight-line functions of the state (empty without kinematics).
fn fk_module(
    problem: &Problem,
    funcs: &StageFunctions,
    names: &InputNames,
    stats: &mut EmitStats,
) -> Result<TokenStream, EmitError> {
    let Some(kin) = &problem.kinematics else { return Ok(quote!()) };
    let g = &funcs.graph;
    // A pose function `name(x) -> [f64; 7]` over its kernel `name_matrix(x, m)`, which writes the
    // rotation (row-major, 9) and the translation (3).
    let mut pose_fn =
        |name: &str, what: &str, r: &[[Id; 3]; 3], p: &[Id; 3]| -> Result<TokenStream, EmitError> {
            let matrix = format!("{name}_matrix");
            let ids: Vec<Id> = r.iter().flatten().chain(p).copied().collect();
            let def = KernelDef {
                name: matrix.clone().into(),
                doc: format!("{what} in the map frame as a rotation (row-major, 9) and a translation (3).")
                    .into(),
                params: vec![Param::input("x", Arg::W, "NX"), Param::output("m", "12")],
                ret: None,
                writes: ids
                    .into_iter()
                    .enumerate()
                    .map(|(k, id)| Write { target: "m", index: Index::Flat(k), id })
                    .collect(),
            };
            let (tokens, ops) = kernel(g, &def, names)?;
            stats.kernel_ops.push((format!("fk::{matrix}"), ops));
            let doc = format!("{what} in the map frame: `[x, y, z, qw, qx, qy, qz]`.");
            let (f, fm) = (format_ident!("{}", name), format_ident!("{}", matrix));
            Ok(quote! {
                #tokens
                #[doc = #doc]
                #[inline]
                pub fn #f(x: &[f64; NX]) -> [f64; 7] {
                    let mut m = [0.0; 12];
                    #fm(x, &mut m);
                    ::mpc_runtime::math::pose_from_matrix(&m)
                }
            })
        };
    let mut items = Vec::new();
    let mut seen = BTreeMap::new();
    let mut link_names = Vec::new();
    for (link, pose) in &funcs.link_poses {
        let fname = fn_ident(link, &mut seen)?;
        items.push(pose_fn(&fname, &format!("Pose of link `{link}`"), &pose.r, &pose.p)?);
        link_names.push(link.as_str());
    }
    let nlinks = Literal::usize_unsuffixed(link_names.len());
    let mut consts = vec![quote! {
        /// The links the problem uses (end effector, spheres), each with a pose function here.
        pub const LINKS: [&str; #nlinks] = [#(#link_names),*];
    }];
    if let (Some(e), Some((pos, rot))) = (&kin.end_effector, &funcs.end_effector) {
        let link = kin.links[e.link].link.as_str();
        let what = format!(
            "The end-effector pose (the point `EE_OFFSET` of link `{link}` with the link's orientation; the target the stage cost tracks has the same layout)"
        );
        items.push(pose_fn("end_effector", &what, rot, pos)?);
        let off: Vec<TokenStream> =
            e.offset.iter().map(|&v| float(v, "end_effector.offset")).collect::<Result<_, _>>()?;
        consts.push(quote! {
            /// The end-effector link.
            pub const EE_LINK: &str = #link;
            /// The tracked point in the end-effector link's frame (m).
            pub const EE_OFFSET: [f64; 3] = [#(#off),*];
        });
    }
    if !funcs.sphere_centers.is_empty() {
        let ns = funcs.sphere_centers.len();
        let writes: Vec<Write> = funcs
            .sphere_centers
            .iter()
            .flatten()
            .enumerate()
            .map(|(k, &id)| Write { target: "c", index: Index::Flat(k), id })
            .collect();
        let def = KernelDef {
            name: "sphere_centers".into(),
            doc: "Map-frame centres of the collision spheres, `(x, y, z)` each, in spec order.".into(),
            params: vec![Param::input("x", Arg::W, "NX"), Param::output("c", "3 * NSPHERE")],
            ret: None,
            writes,
        };
        let (tokens, ops) = kernel(g, &def, names)?;
        stats.kernel_ops.push(("fk::sphere_centers".into(), ops));
        items.push(tokens);
        let nsl = Literal::usize_unsuffixed(ns);
        let margin = problem.obstacles.as_ref().map_or(0.0, |o| o.sphere_margin);
        let radii: Vec<TokenStream> = kin
            .spheres
            .iter()
            .map(|s| float(s.radius, "collision sphere radius"))
            .collect::<Result<_, _>>()?;
        let links: Vec<&str> = kin.spheres.iter().map(|s| kin.links[s.link].link.as_str()).collect();
        let margin = float(margin, "obstacles.sphere_margin")?;
        consts.push(quote! {
            /// Collision spheres.
            pub const NSPHERE: usize = #nsl;
            /// Radius of each sphere (m); its barrier uses `radius + SPHERE_MARGIN`.
            pub const SPHERE_RADII: [f64; NSPHERE] = [#(#radii),*];
            /// The link carrying each sphere.
            pub const SPHERE_LINKS: [&str; NSPHERE] = [#(#links),*];
            /// Margin added to every sphere's radius in its CBF (m).
            pub const SPHERE_MARGIN: f64 = #margin;
        });
    }
    let doc = format!(
        "Forward kinematics of `{}` from its URDF: map-frame poses as functions of the state `x` (the root link `{}` at the base pose).",
        problem.name, kin.root
    );
    Ok(quote! {
        #[doc = #doc]
        pub mod fk {
            #[allow(unused_imports)]
            use super::NX;
            #(#consts)*
            #(#items)*
        }
    })
}

/// A snake-case function name for a link (`arm_tool_link`), unique within the module.
fn fn_ident(name: &str, seen: &mut BTreeMap<String, String>) -> Result<String, EmitError> {
    let s = mpc_spec::names::link_fn(name);
    // Each link takes two names: its pose function and the `_matrix` kernel under it.
    for taken in [s.clone(), format!("{s}_matrix")] {
        if let Some(prev) = seen.insert(taken.clone(), name.to_string()) {
            return Err(EmitError::NameCollision(format!(
                "links `{prev}` and `{name}` both need `fk::{taken}`"
            )));
        }
    }
    Ok(s)
}

/// 64-bit FNV-1a: small, stable across platforms and versions (unlike `DefaultHasher`).
pub fn fingerprint(text: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// One parameter of a kernel.
struct Param {
    name: &'static str,
    arg: Option<Arg>,
    len: &'static str,
}

impl Param {
    fn input(name: &'static str, arg: Arg, len: &'static str) -> Param {
        Param { name, arg: Some(arg), len }
    }
    fn output(name: &'static str, len: &'static str) -> Param {
        Param { name, arg: None, len }
    }
}

#[derive(Clone, Copy)]
enum Index {
    Flat(usize),
    At(&'static str, usize, usize),
}

#[derive(Clone, Copy)]
struct Write {
    target: &'static str,
    index: Index,
    id: Id,
}

struct KernelDef {
    name: Cow<'static, str>,
    doc: Cow<'static, str>,
    params: Vec<Param>,
    ret: Option<Id>,
    writes: Vec<Write>,
}

/// Readable local names for kernel inputs.
struct InputNames {
    w: Vec<String>,
    p: Vec<String>,
}

impl InputNames {
    fn new(problem: &Problem, sz: Sizes) -> InputNames {
        let lower = |s: &str| s.to_lowercase();
        let mut w: Vec<String> = problem.states.iter().map(|s| format!("x_{}", lower(&s.name))).collect();
        w.extend(problem.controls.iter().map(|c| format!("u_{}", lower(&c.name))));
        w.extend(problem.states.iter().take(sz.ns).map(|s| format!("s_{}", lower(&s.name))));
        let mut p: Vec<String> = problem.states.iter().map(|s| format!("xref_{}", lower(&s.name))).collect();
        let axes = ["x", "y", "z"];
        for j in 0..sz.nobs {
            for a in &axes[..sz.obs_dim] {
                p.push(format!("o{j}_{a}"));
            }
        }
        for j in 0..sz.nobs {
            for a in &axes[..sz.obs_dim] {
                p.push(format!("o{j}_next_{a}"));
            }
        }
        if sz.nt == 7 {
            for a in ["x", "y", "z", "qw", "qx", "qy", "qz"] {
                p.push(format!("target_{a}"));
            }
        }
        InputNames { w, p }
    }
}

/// Shared temporaries per kernel above which they go into one local array instead of `let`s.
const MAX_LETS: usize = 400;

/// Precedence levels used to parenthesise only where evaluation order requires it.
const PREC_SUM: u8 = 1;
const PREC_PRODUCT: u8 = 2;
const PREC_UNARY: u8 = 3;
const PREC_ATOM: u8 = 4;

struct Body<'a> {
    g: &'a Graph,
    bound: BTreeMap<Id, TokenStream>,
    input_param: BTreeMap<Arg, &'static str>,
    names: &'a InputNames,
}

impl Body<'_> {
    /// Tokens of node `id` with their precedence.
    fn expr(&self, id: Id) -> (TokenStream, u8) {
        if let Some(name) = self.bound.get(&id) {
            return (name.clone(), PREC_ATOM);
        }
        match self.g.node(id) {
            Node::Const(bits) => {
                let v = f64::from_bits(bits);
                let lit = Literal::f64_unsuffixed(v.abs());
                if v < 0.0 {
                    (quote!(-#lit), PREC_UNARY)
                } else {
                    (quote!(#lit), PREC_ATOM)
                }
            }
            Node::Input(i) => {
                let param = self.input_param.get(&i.arg).copied().unwrap_or("missing");
                let k = i.index as usize;
                let local = match i.arg {
                    Arg::W => self.names.w.get(k),
                    Arg::P => self.names.p.get(k),
                    Arg::LamPhi | Arg::LamG => None,
                };
                match local {
                    Some(n) => {
                        let n = format_ident!("{}", n);
                        (quote!(#n), PREC_ATOM)
                    }
                    None => {
                        let p = format_ident!("{}", param);
                        let k = Literal::usize_unsuffixed(k);
                        (quote!(#p[#k]), PREC_ATOM)
                    }
                }
            }
            Node::Add(a, b) => {
                let (a, b) = (self.operand(a, PREC_SUM), self.operand(b, PREC_PRODUCT));
                (quote!(#a + #b), PREC_SUM)
            }
            Node::Sub(a, b) => {
                let (a, b) = (self.operand(a, PREC_SUM), self.operand(b, PREC_PRODUCT));
                (quote!(#a - #b), PREC_SUM)
            }
            Node::Mul(a, b) => {
                let (a, b) = (self.operand(a, PREC_PRODUCT), self.operand(b, PREC_UNARY));
                (quote!(#a * #b), PREC_PRODUCT)
            }
            Node::Neg(a) => {
                let a = self.operand(a, PREC_ATOM);
                (quote!(-#a), PREC_UNARY)
            }
            Node::Sin(a) => {
                let (a, _) = self.expr(a);
                (quote!(::mpc_runtime::math::sin(#a)), PREC_ATOM)
            }
            Node::Cos(a) => {
                let (a, _) = self.expr(a);
                (quote!(::mpc_runtime::math::cos(#a)), PREC_ATOM)
            }
            Node::Wrap(a) => {
                let (a, _) = self.expr(a);
                (quote!(::mpc_runtime::math::wrap_angle(#a)), PREC_ATOM)
            }
        }
    }

    fn operand(&self, id: Id, min: u8) -> TokenStream {
        let (t, p) = self.expr(id);
        if p < min {
            quote!((#t))
        } else {
            t
        }
    }
}

/// Emits one kernel function.
fn kernel(g: &Graph, k: &KernelDef, names: &InputNames) -> Result<(TokenStream, OpCount), EmitError> {
    // Outputs that are structural nonzeros.
    let writes: Vec<&Write> = k.writes.iter().filter(|w| !g.is_zero(w.id)).collect();
    let roots: Vec<Id> = writes.iter().map(|w| w.id).chain(k.ret).collect();

    // Nodes needed, and how often each is used (by needed nodes and by outputs).
    let mut needed = std::collections::BTreeSet::new();
    let mut stack = roots.clone();
    while let Some(id) = stack.pop() {
        if needed.insert(id) {
            stack.extend(g.children(id));
        }
    }
    let mut uses: BTreeMap<Id, usize> = BTreeMap::new();
    for &id in &needed {
        for c in g.children(id) {
            *uses.entry(c).or_default() += 1;
        }
    }
    for &r in &roots {
        *uses.entry(r).or_default() += 1;
    }

    // Which inputs are read, for local bindings and unused-parameter names.
    let mut used_args = std::collections::BTreeSet::new();
    let mut input_bindings = Vec::new();
    for &id in &needed {
        if let Node::Input(i) = g.node(id) {
            used_args.insert(i.arg);
            let param = k.params.iter().find(|p| p.arg == Some(i.arg)).map(|p| p.name).unwrap_or("missing");
            let local = match i.arg {
                Arg::W => names.w.get(i.index as usize),
                Arg::P => names.p.get(i.index as usize),
                _ => None,
            };
            if let Some(local) = local {
                let local = format_ident!("{}", local);
                let p = format_ident!("{}", param);
                let idx = Literal::usize_unsuffixed(i.index as usize);
                input_bindings.push(quote!(let #local = #p[#idx];));
            }
        }
    }

    let mut body = Body {
        g,
        bound: BTreeMap::new(),
        input_param: k.params.iter().filter_map(|p| p.arg.map(|a| (a, p.name))).collect(),
        names,
    };
    let mut ops = OpCount::default();
    let mut stmts = Vec::new();
    let mut temp = 0usize;
    let is_op = |id: Id| !matches!(g.node(id), Node::Const(_) | Node::Input(_));
    // sin and cos of one argument, both needed: one sin_cos.
    let mut trig_pairs: BTreeMap<Id, (Option<Id>, Option<Id>)> = BTreeMap::new();
    for &id in &needed {
        match g.node(id) {
            Node::Sin(a) => trig_pairs.entry(a).or_default().0 = Some(id),
            Node::Cos(a) => trig_pairs.entry(a).or_default().1 = Some(id),
            _ => {}
        }
    }
    // Shared temporaries are `let`s, unless there are so many that rustc's debug info, which
    // nests one lexical scope per `let`, would recurse too deep (it overflows its stack at some
    // thousands): then they are the entries of one local array, `t[i]`.
    let shared = needed
        .iter()
        .filter(|&&id| {
            is_op(id)
                && uses.get(&id).copied().unwrap_or(0) > 1
                && !matches!(g.node(id), Node::Sin(a) | Node::Cos(a)
                    if matches!(trig_pairs.get(&a), Some((Some(_), Some(_)))))
        })
        .count();
    let as_array = shared > MAX_LETS;
    if as_array {
        let len = Literal::usize_unsuffixed(shared);
        stmts.push(quote!(let mut t = [0.0f64; #len];));
    }
    let mut slot = 0usize;
    for &id in &needed {
        if !is_op(id) {
            continue;
        }
        match g.node(id) {
            Node::Add(..) | Node::Sub(..) => ops.add += 1,
            Node::Mul(..) => ops.mul += 1,
            Node::Neg(_) => ops.neg += 1,
            Node::Wrap(_) => ops.wrap += 1,
            Node::Sin(a) | Node::Cos(a) => {
                if let Some(&(Some(s), Some(c))) = trig_pairs.get(&a) {
                    if body.bound.contains_key(&id) {
                        continue;
                    }
                    let sn = format_ident!("sin_{}", temp);
                    let cs = format_ident!("cos_{}", temp);
                    temp += 1;
                    let (arg, _) = body.expr(a);
                    stmts.push(quote!(let (#sn, #cs) = ::mpc_runtime::math::sin_cos(#arg);));
                    body.bound.insert(s, quote!(#sn));
                    body.bound.insert(c, quote!(#cs));
                    ops.trig += 1;
                    continue;
                }
                ops.trig += 1;
            }
            Node::Const(_) | Node::Input(_) => {}
        }
        if uses.get(&id).copied().unwrap_or(0) > 1 {
            let (e, _) = body.expr(id);
            if as_array {
                let i = Literal::usize_unsuffixed(slot);
                slot += 1;
                stmts.push(quote!(t[#i] = #e;));
                body.bound.insert(id, quote!(t[#i]));
            } else {
                let t = format_ident!("t{}", temp);
                temp += 1;
                stmts.push(quote!(let #t = #e;));
                body.bound.insert(id, quote!(#t));
            }
        }
    }
    for w in &writes {
        let target = format_ident!("{}", w.target);
        let (e, _) = body.expr(w.id);
        let index = match w.index {
            Index::Flat(i) => {
                let i = Literal::usize_unsuffixed(i);
                quote!(#i)
            }
            Index::At(helper, r, c) => {
                let helper = format_ident!("{}", helper);
                let (r, c) = (Literal::usize_unsuffixed(r), Literal::usize_unsuffixed(c));
                quote!(#helper(#r, #c))
            }
        };
        stmts.push(quote!(#target[#index] = #e;));
    }
    let written: std::collections::BTreeSet<&str> = writes.iter().map(|w| w.target).collect();
    let params: Vec<TokenStream> = k
        .params
        .iter()
        .map(|p| {
            let used = match p.arg {
                Some(a) => used_args.contains(&a),
                None => written.contains(p.name),
            };
            let name = if used { format_ident!("{}", p.name) } else { format_ident!("_{}", p.name) };
            let len: TokenStream = p.len.parse().unwrap_or_default();
            if p.arg.is_some() {
                quote!(#name: &[f64; #len])
            } else {
                quote!(#name: &mut [f64; #len])
            }
        })
        .collect();
    let (ret_ty, ret_expr) = match k.ret {
        Some(r) => {
            let (e, _) = body.expr(r);
            (quote!(-> f64), quote!(#e))
        }
        None => (quote!(), quote!()),
    };
    let name = format_ident!("{}", k.name);
    let doc = k.doc.as_ref();
    let ops_doc = format!("Operations: {ops}.");
    Ok((
        quote! {
            #[doc = #doc]
            #[doc = ""]
            #[doc = #ops_doc]
            #[inline]
            pub fn #name(#(#params),*) #ret_ty {
                #(#input_bindings)*
                #(#stmts)*
                #ret_expr
            }
        },
        ops,
    ))
}

/// The trait method forwarding slices to the array kernel.
fn trait_forward(k: &KernelDef) -> TokenStream {
    let name = format_ident!("{}", k.name);
    let args: Vec<TokenStream> = k
        .params
        .iter()
        .map(|p| {
            let n = format_ident!("{}", p.name);
            if p.arg.is_some() {
                quote!(#n: &[f64])
            } else {
                quote!(#n: &mut [f64])
            }
        })
        .collect();
    let names: Vec<Ident> = k.params.iter().map(|p| format_ident!("{}", p.name)).collect();
    let conversions: Vec<TokenStream> = names.iter().map(|n| quote!(#n.try_into())).collect();
    let oks: Vec<TokenStream> = names.iter().map(|n| quote!(Ok(#n))).collect();
    if k.ret.is_some() {
        quote! {
            #[inline]
            fn #name(#(#args),*) -> f64 {
                match (#(#conversions),*) {
                    (#(#oks),*) => kernels::#name(#(#names),*),
                    _ => f64::NAN,
                }
            }
        }
    } else {
        quote! {
            #[inline]
            fn #name(#(#args),*) {
                if let (#(#oks),*) = (#(#conversions),*) {
                    kernels::#name(#(#names),*);
                }
            }
        }
    }
}

fn ident(s: &str) -> Result<Ident, EmitError> {
    syn::parse_str::<Ident>(s)
        .map_err(|_| EmitError::NameCollision(format!("`{s}` is not a Rust identifier")))?;
    Ok(Ident::new(s, Span::call_site()))
}

fn const_ident(name: &str, seen: &mut BTreeMap<String, String>, what: &str) -> Result<Ident, EmitError> {
    let upper = mpc_spec::names::const_name(name);
    if let Some(prev) = seen.insert(upper.clone(), name.to_string()) {
        return Err(EmitError::NameCollision(format!("{what}s `{prev}` and `{name}` both become `{upper}`")));
    }
    ident(&upper)
}

fn float(v: f64, what: &str) -> Result<TokenStream, EmitError> {
    if !v.is_finite() {
        return Err(EmitError::NonFinite(format!("{what} = {v}")));
    }
    let lit = Literal::f64_unsuffixed(v.abs());
    Ok(if v < 0.0 { quote!(-#lit) } else { quote!(#lit) })
}

fn bound(v: f64) -> TokenStream {
    if v == f64::INFINITY {
        quote!(f64::INFINITY)
    } else if v == f64::NEG_INFINITY {
        quote!(f64::NEG_INFINITY)
    } else {
        let lit = Literal::f64_unsuffixed(v.abs());
        if v < 0.0 {
            quote!(-#lit)
        } else {
            quote!(#lit)
        }
    }
}
