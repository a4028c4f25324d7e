//! Emission: stage functions to a formatted, deterministic Rust module.
//!
//! Kernels are straight-line code. Every graph node a kernel needs is emitted once: a node used
//! more than once is bound to a `let`, a node used once is inlined into its user, so the code reads
//! as formulas. `sin` and `cos` of the same argument become one `sin_cos`; all three are
//! `mpc_runtime::math`'s (the standard library's or `libm`'s), and nothing else the module uses
//! needs `std`, so it compiles in a `#![no_std]` crate. Only structural
//! nonzeros are written. Items are built as tokens with `quote`, parsed into a `syn::File` (a
//! malformed emit fails here, not in the user's crate) and printed with `prettyplease`.
//!
//! One module per kind of output: [`constants`] (sizes, offsets, the index modules `state` and
//! `control`, names, bounds, sparsity tables), [`kernels`] (the stage and terminal kernels, one
//! [`kernel`] each), [`fk`] (the forward-kinematics functions), [`typed`] (the typed `Input`
//! and accessors beside the flat slices) and [`header`] (the module's wrapper and the
//! `// @generated` lines). [`emit`] is the outline; the problem's type and its
//! `Ocp` implementation are here.

use std::collections::BTreeMap;

use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::quote;

use mpc_spec::Problem;

use crate::ocp::StageFunctions;

mod constants;
mod fk;
mod header;
mod kernel;
mod kernels;
mod typed;

/// Why emission failed.
#[derive(Debug, Clone, PartialEq)]
pub enum EmitError {
    /// Two names map to the same Rust identifier.
    NameCollision(String),
    /// A number that must be finite is not.
    NonFinite(String),
    /// The emitted tokens did not parse (a generator bug).
    Syntax(String),
    /// The spec asks for something this generator does not emit yet.
    Unsupported(String),
}

impl std::fmt::Display for EmitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EmitError::NameCollision(s) => write!(f, "name collision in generated code: {s}"),
            EmitError::NonFinite(s) => write!(f, "non-finite number in generated code: {s}"),
            EmitError::Syntax(s) => write!(f, "generated code does not parse (generator bug): {s}"),
            EmitError::Unsupported(s) => write!(f, "not generated yet: {s}"),
        }
    }
}

impl std::error::Error for EmitError {}

/// What `problem` asks for that the generated solver does not do yet, if anything: a solver
/// built from it would ignore it, so the builders ([`crate::Builder::compile`], the CLI's
/// drivers) refuse it with this message, while `mpc check` still decodes and lists it.
pub fn unsupported(problem: &Problem) -> Option<EmitError> {
    let k = problem.kinematics.as_ref().filter(|k| !k.self_pairs.is_empty())?;
    Some(EmitError::Unsupported(format!(
        "`self_collision` declares {} sphere pairs, but this version does not generate their soft rows \
         yet (issue 34); remove `self_collision` to build the controller without self-collision avoidance",
        k.self_pairs.len()
    )))
}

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
    /// Divisions.
    pub div: usize,
    /// `exp` and `ln` calls.
    pub elementary: usize,
}

impl std::fmt::Display for OpCount {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} add/sub, {} mul, {} neg, {} trig, {} wrap",
            self.add, self.mul, self.neg, self.trig, self.wrap
        )?;
        // Only problems with smooth clearance rows have these; the others' headers read as before.
        if self.div + self.elementary > 0 {
            write!(f, ", {} div, {} exp/ln", self.div, self.elementary)?;
        }
        Ok(())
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

    let constants = constants::constants(problem, funcs, &mut stats)?;
    let names = kernel::InputNames::new(problem, sz);
    let kernels = kernels::kernels(funcs, &names, &mut stats)?;
    let fk_module = fk::fk_module(problem, funcs, &names, &mut stats)?;
    let ocp = ocp_type(problem, &ty_ident, &constants.defaults, &kernels.trait_fns);
    let typed = typed::items(problem, sz, &ty_ident);
    let (items, kernels_module) = (&constants.items, &kernels.module);
    let inner = quote! {
        #items
        #ocp
        #typed
        #kernels_module
        #fk_module
    };
    let out = header::module_source(problem, sz, spec_label, &module_ident, inner, &mut stats)?;
    Ok((out, stats))
}

/// The problem's type and its `Ocp` implementation: the module's constants, the solver
/// defaults, and the kernels behind slices.
fn ocp_type(
    problem: &Problem,
    ty_ident: &Ident,
    defaults: &TokenStream,
    trait_fns: &[TokenStream],
) -> TokenStream {
    let ty_doc = format!("The generated problem of `{}`; implements [`mpc_runtime::Ocp`].", problem.name);
    let name_lit = problem.name.as_str();
    quote! {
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
                const NG_TAIL: usize = NG_TAIL;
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
                const DEFAULTS: ::mpc_runtime::SolverDefaults = #defaults;
                const PHI_JAC_NZ: &'static [(u16, u16)] = &PHI_JAC_NZ;
                const G_JAC_NZ: &'static [(u16, u16)] = &G_JAC_NZ;
                const COST_GRAD_NZ: &'static [u16] = &COST_GRAD_NZ;
                const HESS_NZ: &'static [(u16, u16)] = &HESS_NZ;
                const G_TAIL_JAC_NZ: &'static [(u16, u16)] = &G_TAIL_JAC_NZ;
                const HESS_TAIL_NZ: &'static [(u16, u16)] = &HESS_TAIL_NZ;
                const TERMINAL_GRAD_NZ: &'static [u16] = &TERMINAL_GRAD_NZ;
                const TERMINAL_HESS_NZ: &'static [(u16, u16)] = &TERMINAL_HESS_NZ;
                #(#trait_fns)*
            }
    }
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
