//! The KKT residuals of an iterate and their scaled errors (IPOPT's `s_d`, `s_c`), the
//! complementarity, and the finiteness check of an evaluation.

use super::ipm::{fmax, speed_slack};
use super::shape::{with_shape, Dyn, Fixed, Shape};
use super::structure::Run;
use super::{all_finite, Kkt, Solver};
use crate::problem::Ocp;

/// Residuals of an iterate.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Errors {
    pub(super) kkt: Kkt,
    /// Scaled barrier error `E_mu`.
    pub(super) barrier: f64,
}

impl<P: Ocp> Solver<P> {
    /// The complementarity of `self.it` over the soft-row slacks and the bounds:
    /// `(max |z s|, max |z s - mu|, sum |z|)`.
    pub(super) fn complementarity(&self, mu: f64) -> (f64, f64, f64) {
        let it = &self.it;
        let (mut c0, mut cmu, mut z1) = (0.0f64, 0.0f64, 0.0);
        for (t, zt) in it.t.iter().zip(&it.zt) {
            let c = zt * t;
            c0 = fmax(c0, c.abs());
            cmu = fmax(cmu, (c - mu).abs());
            z1 += zt.abs();
        }
        for &(a, b) in &self.spans {
            let (v, lo, hi, zl, zu) =
                (&it.v[a..b], &self.lo[a..b], &self.hi[a..b], &it.zl[a..b], &it.zu[a..b]);
            let (hl, hh) = (&self.has_lo[a..b], &self.has_hi[a..b]);
            for i in 0..b - a {
                // Selects, not branches: an unbounded side (zero multiplier) contributes nothing.
                let cl = if hl[i] { zl[i] * (v[i] - lo[i]) } else { 0.0 };
                let cu = if hh[i] { zu[i] * (hi[i] - v[i]) } else { 0.0 };
                c0 = fmax(c0, fmax(cl.abs(), cu.abs()));
                let ml = if hl[i] { (cl - mu).abs() } else { 0.0 };
                let mh = if hh[i] { (cu - mu).abs() } else { 0.0 };
                cmu = fmax(cmu, fmax(ml, mh));
                z1 += zl[i].abs() + zu[i].abs();
            }
        }
        for (t, z) in it.tn.iter().zip(&it.zn) {
            let c = t * z;
            c0 = fmax(c0, c.abs());
            cmu = fmax(cmu, (c - mu).abs());
            z1 += z.abs();
        }
        (c0, cmu, z1)
    }

    /// Whether `self.it`, its values and its residuals are all finite.
    pub(super) fn evaluation_finite(&self, objective: f64, err: &Errors) -> bool {
        objective.is_finite()
            && err.kkt.primal.is_finite()
            && err.kkt.dual.is_finite()
            && err.kkt.complementarity.is_finite()
            && all_finite(&self.phi)
            && all_finite(&self.g)
            && self.it.is_finite()
    }

    /// KKT residuals at `self.it` (values and Jacobians evaluated) for barrier parameter `mu`.
    pub(super) fn errors(&mut self, mu: f64) -> Errors {
        let (n, nw, nx) = (P::N, P::NW, P::NX);
        let mut primal = 0.0f64;
        let mut dual = 0.0f64;
        // `0 r` summed over the residuals: zero unless one is NaN or infinite (the maxima below
        // take one comparison each and would skip a NaN).
        let mut guard = 0.0f64;
        let it = &self.it;
        // Dynamics residuals.
        for k in 0..n {
            let phi = &self.phi[k * nx..(k + 1) * nx];
            let next = &it.v[(k + 1) * nw..(k + 1) * nw + nx];
            for (p, x) in phi.iter().zip(next) {
                let r = (p - x).abs();
                primal = fmax(primal, r);
                guard += 0.0 * r;
            }
        }
        // Soft rows.
        let a2 = self.a2();
        let soft = self.g.iter().zip(&it.sigma).zip(&it.t).zip(it.y.iter().zip(&it.zt));
        for (((g, sg), t), (y, zt)) in soft {
            let rp = (g + sg - t).abs();
            let rd = fmax((2.0 * a2 * sg - y).abs(), (y - zt).abs());
            primal = fmax(primal, rp);
            dual = fmax(dual, rd);
            guard += 0.0 * (rp + rd);
        }
        // Speed-norm rows `c - tn = 0` and their slacks' stationarity `yn - zn = 0`.
        if let Some(sn) = Self::SPEED {
            for k in 0..n {
                let c = speed_slack(sn, &it.v[k * nw..(k + 1) * nw]).0;
                let (rp, rd) = ((c - it.tn[k]).abs(), (it.yn[k] - it.zn[k]).abs());
                primal = fmax(primal, rp);
                dual = fmax(dual, rd);
                guard += 0.0 * (rp + rd);
            }
        }
        // Stationarity in w_k and x_N, over the packed Jacobian blocks.
        for k in 0..=n {
            let it = &self.it;
            let len = if k < n { nw } else { nx };
            let res = &mut self.res[..len];
            let base = k * nw;
            let (grad, zl, zu) =
                (&self.grad[base..base + len], &it.zl[base..base + len], &it.zu[base..base + len]);
            for i in 0..len {
                res[i] = grad[i] - zl[i] + zu[i];
            }
            if k > 0 {
                for (r, l) in res[..nx].iter_mut().zip(&it.lam[(k - 1) * nx..k * nx]) {
                    *r -= l;
                }
            }
            if let (Some(sn), true) = (Self::SPEED, k < n) {
                // `-yn grad c = (yn / V) (vx, vy)`.
                let (_, a, b) = speed_slack(sn, &it.v[base..base + nw]);
                let zv = it.yn[k] / sn.max;
                res[sn.vx] += zv * a;
                res[sn.vy] += zv * b;
            }
            if k < n {
                for ri in 0..self.structure.runs.len() {
                    let run = self.structure.runs[ri];
                    with_shape!(run.m, run.nl, |shape| self.run_stationarity(k, run, shape));
                }
            }
            let res = &self.res[..len];
            let skip = if k == 0 { nx } else { 0 };
            for r in &res[skip..] {
                let a = r.abs();
                dual = fmax(dual, a);
                guard += 0.0 * a;
            }
        }
        if guard != 0.0 {
            primal = f64::NAN;
        }
        let (compl0, complmu, z1) = self.complementarity(mu);
        let it = &self.it;
        let lam1: f64 = it.lam.iter().map(|v| v.abs()).sum::<f64>()
            + it.y.iter().map(|v| v.abs()).sum::<f64>()
            + it.yn.iter().map(|v| v.abs()).sum::<f64>();
        let nvar = (Self::NV - nx + 2 * Self::NSOFT + 2 * Self::NNORM) as f64;
        let ncon = (n * nx + Self::NSOFT + Self::NNORM) as f64;
        let smax = self.settings.s_max;
        let s_d = smax.max((lam1 + z1) / (ncon + nvar)) / smax;
        let s_c = smax.max(z1 / nvar) / smax;
        let kkt = Kkt {
            primal,
            dual: dual / s_d,
            complementarity: compl0 / s_c,
            dual_unscaled: dual,
            complementarity_unscaled: compl0,
            s_d,
            s_c,
        };
        let barrier = primal.max(dual / s_d).max(complmu / s_c);
        Errors { kkt, barrier }
    }

    /// Adds `J_phi' lam_k - J_g' y_k` of the components of `run` at stage `k` to `self.res`.
    /// A compile-time shape sums each entry in place (no scratch block: a closure over one was
    /// not inlined here, and its zeroed blocks cost more than the sums); a run-time one, whose
    /// blocks are large, accumulates row by row in the workspace's scratch vector, reading each
    /// block in its storage order. Either way each entry sums its terms in the same order, so
    /// the result is the same to the bit.
    #[inline(always)]
    pub(super) fn run_stationarity<S: Shape>(&mut self, k: usize, run: Run, shape: S) {
        let nx = P::NX;
        let (f, g0) = (Self::family(k), self.gc_at(k));
        let st = &self.structure;
        let (m, nl) = (shape.m(), shape.nl());
        let cnt = run.count;
        let jc = &self.jc[k * st.j_len + run.j_off..][..cnt * m * nl];
        let vars_all = &st.vars[run.v_off..][..cnt * nl];
        let lam = &self.it.lam[k * nx..(k + 1) * nx];
        let res = &mut self.res[..P::NW];
        let y = &self.it.y[Self::soft_at(k).min(self.it.y.len())..];
        for s in 0..cnt {
            let vars = &vars_all[s * nl..(s + 1) * nl];
            let blk = &jc[s * m * nl..(s + 1) * m * nl];
            let soft = &st.components[run.first + s].soft[f];
            let rows = &soft.rows[..];
            let gb = &self.gc[g0 + soft.g_off..][..rows.len() * nl];
            if shape.sparse() {
                let acc = self.scratch.vector(nl);
                acc.fill(0.0);
                for e in 0..m {
                    let l = lam[vars[e]];
                    for (a, b) in acc.iter_mut().zip(&blk[e * nl..(e + 1) * nl]) {
                        *a += b * l;
                    }
                }
                for (row, &j) in gb.chunks_exact(nl).zip(rows) {
                    for (a, r) in acc.iter_mut().zip(row) {
                        *a -= r * y[j];
                    }
                }
                for (b, a) in acc.iter().enumerate() {
                    res[vars[b]] += a;
                }
            } else {
                for b in 0..nl {
                    let mut acc = 0.0;
                    for e in 0..m {
                        acc += blk[e * nl + b] * lam[vars[e]];
                    }
                    for (row, &j) in gb.chunks_exact(nl).zip(rows) {
                        acc -= row[b] * y[j];
                    }
                    res[vars[b]] += acc;
                }
            }
        }
    }
}
