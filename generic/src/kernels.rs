//! The stage functions of a problem as tapes, with their sparsity.

use mpc_codegen::ocp::{self, Sizes, StageFunctions};
use mpc_codegen::sym::Id;
use mpc_spec::Problem;

use crate::assembly::{nonzero_dense, nonzero_lower};
use crate::tape::{Inputs, Tape};

/// One stage's tapes and patterns ([`StageKernels::stage`]).
pub(crate) struct StageTapes<'a> {
    pub(crate) values: &'a mut Tape,
    pub(crate) jacobians: &'a mut Tape,
    pub(crate) hessian: &'a mut Tape,
    pub(crate) g_nz: &'a [(usize, usize)],
    pub(crate) hess_nz: &'a [(usize, usize)],
    pub(crate) grad_nz: &'a [usize],
    pub(crate) phi_nz: &'a [(usize, usize)],
}

/// The stage functions of a problem compiled into [`Tape`]s, with their sparsity: what the
/// generic path evaluates where the generated one calls its kernels (`mpc_runtime::Ocp`). The
/// same outputs as the generated `stage_values`, `stage_jacobians` and `stage_hessian`, written
/// compressed (one entry per structural nonzero, in the order of the `*_nz` lists) instead of
/// into dense blocks; `tests/tests/kernels.rs` checks that both agree.
#[derive(Debug, Clone)]
pub struct StageKernels {
    /// `[phi (nx), g (ng), l]`.
    pub(crate) values: Tape,
    /// `[grad l at grad_nz, phi_jac at phi_nz, g_jac at g_nz]`.
    pub(crate) jacobians: Tape,
    /// Stage Lagrangian Hessian at `hess_nz` (lower triangle).
    pub(crate) hessian: Tape,
    /// `[l_N, grad l_N at tgrad_nz]`.
    pub(crate) terminal: Tape,
    /// Terminal Hessian at `thess_nz` (lower triangle).
    pub(crate) terminal_hessian: Tape,
    /// The stages past the CBF stages: `[phi (nx), g_tail (ng_tail), l]`, `[grad l at grad_nz,
    /// phi_jac at phi_nz, g_tail_jac at g_tail_nz]`, and their Hessian at `hess_tail_nz`.
    pub(crate) values_tail: Tape,
    pub(crate) jacobians_tail: Tape,
    pub(crate) hessian_tail: Tape,
    pub(crate) grad_nz: Vec<usize>,
    pub(crate) phi_nz: Vec<(usize, usize)>,
    pub(crate) g_nz: Vec<(usize, usize)>,
    pub(crate) hess_nz: Vec<(usize, usize)>,
    pub(crate) g_tail_nz: Vec<(usize, usize)>,
    pub(crate) hess_tail_nz: Vec<(usize, usize)>,
    pub(crate) tgrad_nz: Vec<usize>,
    pub(crate) thess_nz: Vec<(usize, usize)>,
    pub(crate) sizes: Sizes,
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
        let g_tail_nz = nonzero_dense(g, &f.g_tail_jac, sz.nw);
        let hess_tail_nz = nonzero_lower(g, &f.hess_tail, sz.nw);
        let mut vals_tail: Vec<Id> = f.phi.clone();
        vals_tail.extend(&f.g_tail);
        vals_tail.push(f.cost);
        let mut jac_tail: Vec<Id> = grad_nz.iter().map(|&i| f.cost_grad[i]).collect();
        jac_tail.extend(phi_nz.iter().map(|&(r, c)| f.phi_jac[r * sz.nw + c]));
        jac_tail.extend(g_tail_nz.iter().map(|&(r, c)| f.g_tail_jac[r * sz.nw + c]));
        let hess_tail: Vec<Id> = hess_tail_nz.iter().map(|&(r, c)| f.hess_tail[r * sz.nw + c]).collect();
        StageKernels {
            values_tail: Tape::new(g, &vals_tail),
            jacobians_tail: Tape::new(g, &jac_tail),
            hessian_tail: Tape::new(g, &hess_tail),
            g_tail_nz,
            hess_tail_nz,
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

    /// Stage `k`'s tapes and soft-row patterns: the CBF stages' or those of the stages past
    /// them: `(values, jacobians, hessian, g_nz, hess_nz)`.
    pub(crate) fn stage(&mut self, k: usize) -> StageTapes<'_> {
        if k < self.sizes.m {
            StageTapes {
                values: &mut self.values,
                jacobians: &mut self.jacobians,
                hessian: &mut self.hessian,
                g_nz: &self.g_nz,
                hess_nz: &self.hess_nz,
                grad_nz: &self.grad_nz,
                phi_nz: &self.phi_nz,
            }
        } else {
            StageTapes {
                values: &mut self.values_tail,
                jacobians: &mut self.jacobians_tail,
                hessian: &mut self.hessian_tail,
                g_nz: &self.g_tail_nz,
                hess_nz: &self.hess_tail_nz,
                grad_nz: &self.grad_nz,
                phi_nz: &self.phi_nz,
            }
        }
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
