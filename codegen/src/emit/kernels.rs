//! The kernels of the stage functions (values, first and second derivatives, of the CBF stages
//! and of the stages past them, and the terminal cost's), their `kernels` module and the `Ocp` methods that
//! forward to them.

use proc_macro2::TokenStream;
use quote::quote;

use super::kernel::{kernel, trait_forward, Index, InputNames, KernelDef, Param, Write};
use super::{EmitError, EmitStats};
use crate::ocp::StageFunctions;
use crate::sym::{Arg, Graph, Id};

/// The emitted kernels.
pub(super) struct Kernels {
    /// The `kernels` module.
    pub(super) module: TokenStream,
    /// The methods of the `Ocp` implementation, one per kernel.
    pub(super) trait_fns: Vec<TokenStream>,
}

/// Emits the stage kernels; their operation counts go to `stats`.
pub(super) fn kernels(
    funcs: &StageFunctions,
    names: &InputNames,
    stats: &mut EmitStats,
) -> Result<Kernels, EmitError> {
    let g = &funcs.graph;
    let kernels = stage_kernels(funcs);
    let mut kernel_fns = Vec::new();
    let mut trait_fns = Vec::new();
    for k in &kernels {
        let (tokens, ops) = kernel(g, k, names)?;
        stats.kernel_ops.push((k.name.to_string(), ops));
        kernel_fns.push(tokens);
        trait_fns.push(trait_forward(k));
    }
    let helpers = helpers(&kernels, g);
    let module = quote! {
        /// The kernels on fixed-size arrays: straight-line code, no allocation, no panic.
        pub mod kernels {
            use super::{NG, NG_TAIL, NP, NW, NX};

            #(#helpers)*

            #(#kernel_fns)*
        }
    };
    Ok(Kernels { module, trait_fns })
}

/// The kernels' definitions, in the module's order: what each computes and writes where.
fn stage_kernels(funcs: &StageFunctions) -> [KernelDef; 9] {
    let sz = funcs.sizes;
    let flat = |target: &'static str, ids: &[Id]| -> Vec<Write> {
        ids.iter().enumerate().map(|(k, &id)| Write { target, index: Index::Flat(k), id }).collect()
    };
    let block = |target: &'static str, ids: &[Id], cols: usize, helper: &'static str| -> Vec<Write> {
        ids.iter()
            .enumerate()
            .map(|(k, &id)| Write { target, index: Index::At(helper, k / cols, k % cols), id })
            .collect()
    };
    [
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
            name: "stage_values_tail".into(),
            doc: "`stage_values` of a stage past the CBF stages (`k >= M`): writes `phi(w)` and the clearance rows `g_tail(w, p)`, returns the stage cost.".into(),
            params: vec![
                Param::input("w", Arg::W, "NW"),
                Param::input("p", Arg::P, "NP"),
                Param::output("phi", "NX"),
                Param::output("g", "NG_TAIL"),
            ],
            ret: Some(funcs.cost),
            writes: [flat("phi", &funcs.phi), flat("g", &funcs.g_tail)].concat(),
        },
        KernelDef {
            name: "stage_jacobians_tail".into(),
            doc: "`stage_jacobians` of a stage past the CBF stages: cost gradient, `d phi / d w` and `d g_tail / d w` (row-major).".into(),
            params: vec![
                Param::input("w", Arg::W, "NW"),
                Param::input("p", Arg::P, "NP"),
                Param::output("grad", "NW"),
                Param::output("phi_jac", "NX * NW"),
                Param::output("g_jac", "NG_TAIL * NW"),
            ],
            ret: None,
            writes: [
                flat("grad", &funcs.cost_grad),
                block("phi_jac", &funcs.phi_jac, sz.nw, "w_at"),
                block("g_jac", &funcs.g_tail_jac, sz.nw, "w_at"),
            ]
            .concat(),
        },
        KernelDef {
            name: "stage_hessian_tail".into(),
            doc: "Hessian of `l + lam_phi' phi + lam_g' g_tail` (a stage past the CBF stages; row-major, both triangles).".into(),
            params: vec![
                Param::input("w", Arg::W, "NW"),
                Param::input("p", Arg::P, "NP"),
                Param::input("lam_phi", Arg::LamPhi, "NX"),
                Param::input("lam_g", Arg::LamG, "NG_TAIL"),
                Param::output("hess", "NW * NW"),
            ],
            ret: None,
            writes: block("hess", &funcs.hess_tail, sz.nw, "w_at"),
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
    ]
}

/// The index helpers (`w_at`, `x_at`) that some kernel writes through.
fn helpers(kernels: &[KernelDef], g: &Graph) -> Vec<TokenStream> {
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
    helpers
}
