//! The interior-point iteration: evaluation, residuals, Riccati step, line search.

use std::time::Instant;

use super::linalg::{cholesky, cholesky_solve_multi};
use super::{soft_row_weight, Errors, Iterate, Kkt, Report, Solver, Status};
use crate::problem::Ocp;

/// `x` limited to `[lo, hi]` without `f64::clamp`'s panic when `lo > hi` or a bound is NaN
/// (possible after rounding with hostile inputs): `max` then `min`, which never panic; a NaN
/// then surfaces in the next iteration's finiteness check as a `NumericalError` status.
#[inline]
fn clamp_no_panic(x: f64, lo: f64, hi: f64) -> f64 {
    x.max(lo).min(hi)
}

/// Largest step in (0, 1] keeping `s + a ds >= (1 - tau) s` over `(s, ds)` pairs.
#[inline]
fn ftb(alpha: f64, s: f64, ds: f64, tau: f64) -> f64 {
    if ds < 0.0 {
        let a = -tau * s / ds;
        if a < alpha {
            return a;
        }
    }
    alpha
}

/// Barrier weight `z_l / s_l + z_u / s_u` and barrier gradient `-mu / s_l + mu / s_u` of variable
/// `idx`.
#[inline(always)]
fn bound_terms(lo: &[f64], hi: &[f64], it: &Iterate, idx: usize, mu: f64) -> (f64, f64) {
    let (l, h, v) = (lo[idx], hi[idx], it.v[idx]);
    let mut sig = 0.0;
    let mut gb = 0.0;
    if l.is_finite() {
        let s = v - l;
        sig += it.zl[idx] / s;
        gb -= mu / s;
    }
    if h.is_finite() {
        let s = h - v;
        sig += it.zu[idx] / s;
        gb += mu / s;
    }
    (sig, gb)
}

/// The sizes of a component: compile-time for the common shapes ([`Fixed`]), run-time otherwise
/// ([`Dyn`]); the backward step is written once, over this trait.
trait Shape: Copy {
    /// States.
    fn m(self) -> usize;
    /// States plus inputs.
    fn nl(self) -> usize;
}

/// A component shape known at compile time: `M` states, `L - M` inputs.
#[derive(Clone, Copy)]
struct Fixed<const M: usize, const L: usize>;

impl<const M: usize, const L: usize> Shape for Fixed<M, L> {
    #[inline(always)]
    fn m(self) -> usize {
        M
    }
    #[inline(always)]
    fn nl(self) -> usize {
        L
    }
}

/// A component shape known at run time.
#[derive(Clone, Copy)]
struct Dyn {
    m: usize,
    nl: usize,
}

impl Shape for Dyn {
    #[inline(always)]
    fn m(self) -> usize {
        self.m
    }
    #[inline(always)]
    fn nl(self) -> usize {
        self.nl
    }
}

/// `sum ln(x_i)` and `sum |ln(x_i)|` over the barrier slacks with two logarithms in all instead
/// of one per slack: the slacks `>= 1` and those `< 1` are multiplied up separately, the running
/// products renormalized to `[0.5, 1)` by their exponent bits after every factor so they can
/// neither overflow nor underflow. Values outside `[1e-300, 1e300]` (and zero, negative or
/// non-finite ones) take the direct `ln`, so the result is what summing logarithms would give
/// (`-inf` for a zero slack, NaN for a negative one), up to rounding.
#[derive(Debug, Clone, Copy)]
struct LnSum {
    hi: f64,
    hi_exp: i64,
    lo: f64,
    lo_exp: i64,
    direct: f64,
    direct_abs: f64,
}

impl Default for LnSum {
    fn default() -> Self {
        LnSum { hi: 1.0, hi_exp: 0, lo: 1.0, lo_exp: 0, direct: 0.0, direct_abs: 0.0 }
    }
}

impl LnSum {
    /// `v = f 2^e` with `f` in `[0.5, 1)`, for a positive normal `v`.
    #[inline]
    fn split(v: f64) -> (f64, i64) {
        let bits = v.to_bits();
        let e = ((bits >> 52) & 0x7ff) as i64 - 1022;
        (f64::from_bits((bits & 0x800f_ffff_ffff_ffff) | (1022u64 << 52)), e)
    }

    #[inline]
    fn push(&mut self, x: f64) {
        if (1.0..=1e300).contains(&x) {
            let (f, e) = Self::split(self.hi * x);
            self.hi = f;
            self.hi_exp += e;
        } else if (1e-300..1.0).contains(&x) {
            let (f, e) = Self::split(self.lo * x);
            self.lo = f;
            self.lo_exp += e;
        } else {
            let l = x.ln();
            self.direct += l;
            self.direct_abs += l.abs();
        }
    }

    /// `(sum ln x, sum |ln x|)`.
    fn finish(&self) -> (f64, f64) {
        let ln2 = core::f64::consts::LN_2;
        let big = self.hi.ln() + self.hi_exp as f64 * ln2;
        let small = self.lo.ln() + self.lo_exp as f64 * ln2;
        (big + small + self.direct, big - small + self.direct_abs)
    }
}

impl<P: Ocp> Solver<P> {
    /// Objective `J` of an iterate (no barrier terms) and, into `self.phi`/`self.g`, its values.
    fn eval_values(&mut self, which_trial: bool) -> f64 {
        let (n, nw, nx, np, ng) = (P::N, P::NW, P::NX, P::NP, P::NG);
        let it = if which_trial { &self.trial } else { &self.it };
        let mut j = 0.0;
        for k in 0..n {
            let w = &it.v[k * nw..(k + 1) * nw];
            let pk = &self.p[k * np..(k + 1) * np];
            let g = if k < P::M { &mut self.g[k * ng..(k + 1) * ng] } else { &mut self.g_scratch[..] };
            let c = P::stage_values(w, pk, &mut self.phi[k * nx..(k + 1) * nx], g);
            self.cost[k] = c;
            j += c;
        }
        let cn = P::terminal_value(&it.v[n * nw..n * nw + nx], &self.p[n * np..(n + 1) * np]);
        self.cost[n] = cn;
        j += cn;
        for s in &it.sigma {
            j += P::G_SOFT_WEIGHT * s * s;
        }
        j
    }

    /// First derivatives at `self.it`.
    fn eval_jacobians(&mut self) {
        let (n, nw, nx, np, ng) = (P::N, P::NW, P::NX, P::NP, P::NG);
        for k in 0..n {
            let w = &self.it.v[k * nw..(k + 1) * nw];
            let pk = &self.p[k * np..(k + 1) * np];
            let jg = if k < P::M {
                &mut self.jg[k * ng * nw..(k + 1) * ng * nw]
            } else {
                &mut self.jg_scratch[..]
            };
            P::stage_jacobians(
                w,
                pk,
                &mut self.grad[k * nw..(k + 1) * nw],
                &mut self.jphi[k * nx * nw..(k + 1) * nx * nw],
                jg,
            );
        }
        P::terminal_gradient(
            &self.it.v[n * nw..n * nw + nx],
            &self.p[n * np..(n + 1) * np],
            &mut self.grad[n * nw..n * nw + nx],
        );
    }

    /// Hessians of the Lagrangian at `self.it` (`lam_phi = lam_k`, `lam_g = -y`).
    fn eval_hessians(&mut self) {
        let (n, nw, nx, np, ng) = (P::N, P::NW, P::NX, P::NP, P::NG);
        for k in 0..n {
            let w = &self.it.v[k * nw..(k + 1) * nw];
            let pk = &self.p[k * np..(k + 1) * np];
            let lg = &mut self.trial_g;
            for j in 0..ng {
                lg[j] = if k < P::M { -self.it.y[k * ng + j] } else { 0.0 };
            }
            P::stage_hessian(
                w,
                pk,
                &self.it.lam[k * nx..(k + 1) * nx],
                lg,
                &mut self.hess[k * nw * nw..(k + 1) * nw * nw],
            );
        }
        P::terminal_hessian(
            &self.it.v[n * nw..n * nw + nx],
            &self.p[n * np..(n + 1) * np],
            &mut self.hess[n * nw * nw..],
        );
    }

    /// `max |z s - mu|` over every complementarity pair at `self.it` (the part of the barrier
    /// error that depends on `mu`, recomputed alone when `mu` decreases).
    fn complementarity_mu(&self, mu: f64) -> f64 {
        let it = &self.it;
        let mut c = 0.0f64;
        for r in 0..Self::NSOFT {
            c = c.max((it.zt[r] * it.t[r] - mu).abs());
        }
        for &i in &self.lower_idx {
            c = c.max((it.zl[i] * (it.v[i] - self.lo[i]) - mu).abs());
        }
        for &i in &self.upper_idx {
            c = c.max((it.zu[i] * (self.hi[i] - it.v[i]) - mu).abs());
        }
        c
    }

    /// KKT residuals at `self.it` (values and Jacobians evaluated) for barrier parameter `mu`.
    fn errors(&mut self, mu: f64) -> Errors {
        let (n, nw, nx, ng) = (P::N, P::NW, P::NX, P::NG);
        let it = &self.it;
        let mut primal = 0.0f64;
        let mut dual = 0.0f64;
        let mut compl0 = 0.0f64;
        let mut complmu = 0.0f64;
        // Dynamics residuals.
        for k in 0..n {
            for i in 0..nx {
                let r = self.phi[k * nx + i] - it.v[(k + 1) * nw + i];
                primal = primal.max(r.abs());
            }
        }
        // Soft rows.
        for r in 0..Self::NSOFT {
            primal = primal.max((self.g[r] + it.sigma[r] - it.t[r]).abs());
            dual = dual.max((2.0 * P::G_SOFT_WEIGHT * it.sigma[r] - it.y[r]).abs());
            dual = dual.max((it.y[r] - it.zt[r]).abs());
            let c = it.zt[r] * it.t[r];
            compl0 = compl0.max(c.abs());
            complmu = complmu.max((c - mu).abs());
        }
        // Stationarity in w_k and x_N, over the structural nonzeros of the Jacobians only.
        for k in 0..=n {
            let len = if k < n { nw } else { nx };
            let res = &mut self.res[..len];
            for (i, r) in res.iter_mut().enumerate() {
                let idx = k * nw + i;
                *r = self.grad[idx] - it.zl[idx] + it.zu[idx];
                if i < nx && k > 0 {
                    *r -= it.lam[(k - 1) * nx + i];
                }
            }
            if k < n {
                let jp = &self.jphi[k * nx * nw..(k + 1) * nx * nw];
                for &(a, i) in P::PHI_JAC_NZ {
                    let (a, i) = (a as usize, i as usize);
                    if a < nx && i < nw {
                        res[i] += jp[a * nw + i] * it.lam[k * nx + a];
                    }
                }
                if k < P::M {
                    let jg = &self.jg[k * ng * nw..(k + 1) * ng * nw];
                    for &(j, i) in P::G_JAC_NZ {
                        let (j, i) = (j as usize, i as usize);
                        if j < ng && i < nw {
                            res[i] -= jg[j * nw + i] * it.y[k * ng + j];
                        }
                    }
                }
            }
            let skip = if k == 0 { nx } else { 0 };
            for r in &res[skip..] {
                dual = dual.max(r.abs());
            }
        }
        let mut z1 = 0.0;
        for &i in &self.lower_idx {
            let c = it.zl[i] * (it.v[i] - self.lo[i]);
            compl0 = compl0.max(c.abs());
            complmu = complmu.max((c - mu).abs());
            z1 += it.zl[i].abs();
        }
        for &i in &self.upper_idx {
            let c = it.zu[i] * (self.hi[i] - it.v[i]);
            compl0 = compl0.max(c.abs());
            complmu = complmu.max((c - mu).abs());
            z1 += it.zu[i].abs();
        }
        z1 += it.zt.iter().map(|v| v.abs()).sum::<f64>();
        let lam1: f64 =
            it.lam.iter().map(|v| v.abs()).sum::<f64>() + it.y.iter().map(|v| v.abs()).sum::<f64>();
        let nvar = (Self::NV - nx + 2 * Self::NSOFT) as f64;
        let ncon = (n * nx + Self::NSOFT) as f64;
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

    /// Backward Riccati pass with regularization `delta`, component by component (see
    /// [`super::structure`]); `false` when a stage's reduced Hessian is not positive definite.
    fn riccati_backward(&mut self, mu: f64, delta: f64) -> bool {
        let (n, nw, nx) = (P::N, P::NW, P::NX);
        let pl = self.structure.p_len;
        // Terminal: P_N = H_N + Sigma_N + delta, p_N = grad + barrier gradient.
        let hn = n * nw * nw;
        for c in &self.structure.components {
            let m = c.m;
            let pm = &mut self.pmat[n * pl + c.p_off..n * pl + c.p_off + m * m];
            for a in 0..m {
                for b in 0..m {
                    pm[a * m + b] = self.hess[hn + c.vars[a] * nx + c.vars[b]];
                }
            }
        }
        for i in 0..nx {
            let idx = n * nw + i;
            let (_, gb) = bound_terms(&self.lo, &self.hi, &self.it, idx, mu);
            self.pvec[n * nx + i] = self.grad[idx] + gb;
        }
        for c in &self.structure.components {
            let m = c.m;
            for a in 0..m {
                let (sig, _) = bound_terms(&self.lo, &self.hi, &self.it, n * nw + c.vars[a], mu);
                self.pmat[n * pl + c.p_off + a * m + a] += sig + delta;
            }
        }
        for k in (0..n).rev() {
            for ci in 0..self.structure.components.len() {
                let (m, nl) = (self.structure.components[ci].m, self.structure.components[ci].len());
                // Monomorphized for the common shapes (the loops unroll, the bounds checks go):
                // 1 state with a velocity control (and its slack), a planar base with 2 or 3
                // controls (and 3 slacks); any other shape takes the general path.
                let ok = match (m, nl) {
                    (1, 2) => self.component_backward(k, ci, mu, delta, Fixed::<1, 2>),
                    (1, 3) => self.component_backward(k, ci, mu, delta, Fixed::<1, 3>),
                    (3, 5) => self.component_backward(k, ci, mu, delta, Fixed::<3, 5>),
                    (3, 6) => self.component_backward(k, ci, mu, delta, Fixed::<3, 6>),
                    (3, 8) => self.component_backward(k, ci, mu, delta, Fixed::<3, 8>),
                    (3, 9) => self.component_backward(k, ci, mu, delta, Fixed::<3, 9>),
                    _ => self.component_backward(k, ci, mu, delta, Dyn { m, nl }),
                };
                if !ok {
                    return false;
                }
            }
        }
        true
    }

    /// One component's backward Riccati step at stage `k`; `false` on a failed pivot.
    #[inline(always)]
    fn component_backward<S: Shape>(&mut self, k: usize, ci: usize, mu: f64, delta: f64, shape: S) -> bool {
        let (nw, nx, ng) = (P::NW, P::NX, P::NG);
        let a2 = P::G_SOFT_WEIGHT;
        let (pl, kl, ql) = (self.structure.p_len, self.structure.k_len, self.structure.q_len);
        let (m, nl) = (shape.m(), shape.nl());
        let r = nl - m;
        let c = &self.structure.components[ci];
        let hk = k * nw * nw;
        let jg = &self.jg[(k.min(P::M.saturating_sub(1))) * ng * nw..];
        let jp = &self.jphi[k * nx * nw..(k + 1) * nx * nw];
        let vars = &c.vars[..nl];
        // Z = H + barrier diagonal + delta, gz = gradient + barrier gradient (local order).
        let z = &mut self.z[..nl * nl];
        for a in 0..nl {
            for b in 0..nl {
                z[a * nl + b] = self.hess[hk + vars[a] * nw + vars[b]];
            }
            let idx = k * nw + vars[a];
            let (sig, gb) = if k == 0 && vars[a] < nx {
                (0.0, 0.0)
            } else {
                bound_terms(&self.lo, &self.hi, &self.it, idx, mu)
            };
            z[a * nl + a] += sig + delta;
            self.gz[a] = self.grad[idx] + gb;
        }
        // Soft rows, condensed: Z += D J' J, gz += J' e.
        if k < P::M {
            for &j in &c.rows {
                let rr = k * ng + j;
                let (t, zt) = (self.it.t[rr], self.it.zt[rr]);
                let d = soft_row_weight(zt / t, a2);
                let e = -d * (t - self.g[rr] + mu / zt);
                let row = &jg[j * nw..(j + 1) * nw];
                let rl = &mut self.cv[..nl];
                for (a, v) in rl.iter_mut().enumerate() {
                    *v = row[vars[a]];
                }
                for a in 0..nl {
                    let ra = rl[a];
                    if ra == 0.0 {
                        continue;
                    }
                    self.gz[a] += ra * e;
                    let da = d * ra;
                    let za = &mut z[a * nl..(a + 1) * nl];
                    for (zb, rb) in za.iter_mut().zip(rl.iter()) {
                        *zb += da * rb;
                    }
                }
            }
        }
        // Dynamics: with J the component's rows of d phi / d w (m x nl) and P its value
        // Hessian at k + 1: Z += J' P J, gz += J' (P c + p).
        let jl = &mut self.jl[..m * nl];
        for a in 0..m {
            for b in 0..nl {
                jl[a * nl + b] = jp[vars[a] * nw + vars[b]];
            }
        }
        let pm = &self.pmat[(k + 1) * pl + c.p_off..(k + 1) * pl + c.p_off + m * m];
        let t = &mut self.tmp[..m * nl];
        for a in 0..m {
            for b in 0..nl {
                let mut s = 0.0;
                for e in 0..m {
                    s += pm[a * m + e] * jl[e * nl + b];
                }
                t[a * nl + b] = s;
            }
        }
        for a in 0..nl {
            for b in 0..nl {
                let mut s = 0.0;
                for e in 0..m {
                    s += jl[e * nl + a] * t[e * nl + b];
                }
                z[a * nl + b] += s;
            }
        }
        for a in 0..m {
            let i = vars[a];
            self.cv[a] = self.phi[k * nx + i] - self.it.v[(k + 1) * nw + i];
        }
        for a in 0..m {
            let mut s = self.pvec[(k + 1) * nx + vars[a]];
            for e in 0..m {
                s += pm[a * m + e] * self.cv[e];
            }
            self.tmpv[a] = s;
        }
        for b in 0..nl {
            let mut s = 0.0;
            for e in 0..m {
                s += jl[e * nl + b] * self.tmpv[e];
            }
            self.gz[b] += s;
        }
        // Factor Z_qq; K = -Z_qq^-1 Z_qx (r x m), kv = -Z_qq^-1 z_q.
        let lq = &mut self.qq[..r * r];
        for a in 0..r {
            for b in 0..r {
                lq[a * r + b] = z[(m + a) * nl + m + b];
            }
        }
        if !cholesky(lq, r) {
            return false;
        }
        // One sweep for all m + 1 right-hand sides [-Z_qx | -z_q] (r x (m + 1)).
        let rhs = &mut self.tmp[..r * (m + 1)];
        for a in 0..r {
            for e in 0..m {
                rhs[a * (m + 1) + e] = -z[(m + a) * nl + e];
            }
            rhs[a * (m + 1) + m] = -self.gz[m + a];
        }
        cholesky_solve_multi(lq, r, rhs, m + 1);
        let km = &mut self.kmat[k * kl + c.k_off..k * kl + c.k_off + r * m];
        for a in 0..r {
            km[a * m..(a + 1) * m].copy_from_slice(&rhs[a * (m + 1)..a * (m + 1) + m]);
            self.col[a] = rhs[a * (m + 1) + m];
        }
        self.kvec[k * ql + c.q_off..k * ql + c.q_off + r].copy_from_slice(&self.col[..r]);
        if k > 0 {
            // P_k = Z_xx + Z_qx' K, p_k = z_x + Z_qx' kv.
            let pk = &mut self.pmat[k * pl + c.p_off..k * pl + c.p_off + m * m];
            for a in 0..m {
                for b in 0..m {
                    let mut s = z[a * nl + b];
                    for e in 0..r {
                        s += z[(m + e) * nl + a] * km[e * m + b];
                    }
                    pk[a * m + b] = s;
                }
            }
            for a in 0..m {
                for b in 0..a {
                    let v = 0.5 * (pk[a * m + b] + pk[b * m + a]);
                    pk[a * m + b] = v;
                    pk[b * m + a] = v;
                }
            }
            for a in 0..m {
                let mut s = self.gz[a];
                for e in 0..r {
                    s += z[(m + e) * nl + a] * self.col[e];
                }
                self.pvec[k * nx + vars[a]] = s;
            }
        }
        true
    }

    /// Forward pass: the primal step, new dynamics multipliers, and the eliminated quantities.
    fn riccati_forward(&mut self, mu: f64) {
        let (n, nw, nx, ng) = (P::N, P::NW, P::NX, P::NG);
        let a2 = P::G_SOFT_WEIGHT;
        let (pl, kl, ql) = (self.structure.p_len, self.structure.k_len, self.structure.q_len);
        self.dx.fill(0.0);
        for k in 0..n {
            let dw = &mut self.dv[k * nw..(k + 1) * nw];
            dw[..nx].copy_from_slice(&self.dx);
            for c in &self.structure.components {
                let (m, r) = (c.m, c.r);
                let km = &self.kmat[k * kl + c.k_off..k * kl + c.k_off + r * m];
                let kv = &self.kvec[k * ql + c.q_off..k * ql + c.q_off + r];
                for a in 0..r {
                    let mut s = kv[a];
                    for e in 0..m {
                        s += km[a * m + e] * self.dx[c.vars[e]];
                    }
                    dw[c.vars[m + a]] = s;
                }
            }
            // x_{k+1} step from the linearized dynamics, over the structural nonzeros only.
            let jp = &self.jphi[k * nx * nw..(k + 1) * nx * nw];
            for a in 0..nx {
                self.tmpv[a] = self.phi[k * nx + a] - self.it.v[(k + 1) * nw + a];
            }
            for &(a, b) in P::PHI_JAC_NZ {
                let (a, b) = (a as usize, b as usize);
                if a < nx && b < nw {
                    self.tmpv[a] += jp[a * nw + b] * dw[b];
                }
            }
            self.dx.copy_from_slice(&self.tmpv[..nx]);
            for c in &self.structure.components {
                let m = c.m;
                let pm = &self.pmat[(k + 1) * pl + c.p_off..(k + 1) * pl + c.p_off + m * m];
                for a in 0..m {
                    let mut s = self.pvec[(k + 1) * nx + c.vars[a]];
                    for e in 0..m {
                        s += pm[a * m + e] * self.dx[c.vars[e]];
                    }
                    self.lam_new[k * nx + c.vars[a]] = s;
                }
            }
        }
        self.dv[n * nw..].copy_from_slice(&self.dx);
        // Soft rows.
        for k in 0..P::M.min(n) {
            let jg = &self.jg[k * ng * nw..(k + 1) * ng * nw];
            let dw = &self.dv[k * nw..(k + 1) * nw];
            for j in 0..ng {
                let r = k * ng + j;
                let (t, zt, y, sg) = (self.it.t[r], self.it.zt[r], self.it.y[r], self.it.sigma[r]);
                let st = zt / t;
                let d = soft_row_weight(st, a2);
                let mut jdw = 0.0;
                for b in 0..nw {
                    jdw += jg[j * nw + b] * dw[b];
                }
                let e = t - self.g[r] - y / (2.0 * a2) - y / st + mu / zt;
                let dy = d * (-jdw + e);
                self.dy[r] = dy;
                self.dsigma[r] = (y + dy) / (2.0 * a2) - sg;
                let dt = (mu / t - y - dy) / st;
                self.dt[r] = dt;
                self.dzt[r] = mu / t - zt - st * dt;
            }
        }
        // Bound multipliers.
        // dzl/dzu stay 0 where there is no bound (set once at construction).
        for &i in &self.lower_idx {
            let s = self.it.v[i] - self.lo[i];
            self.dzl[i] = mu / s - self.it.zl[i] - self.it.zl[i] / s * self.dv[i];
        }
        for &i in &self.upper_idx {
            let s = self.hi[i] - self.it.v[i];
            self.dzu[i] = mu / s - self.it.zu[i] + self.it.zu[i] / s * self.dv[i];
        }
    }

    /// The barrier objective `phi_mu` and the constraint violation `theta = ||c||_1` of
    /// `self.trial` (its values evaluated into phi/g), and the magnitudes of their terms (the
    /// scale of their rounding errors).
    fn measure_trial(&mut self, mu: f64) -> (f64, f64, f64, f64) {
        let m = self.eval_values(true);
        self.measure(mu, m, true)
    }

    /// The barrier objective, constraint violation and their magnitudes of `self.trial`
    /// (`trial`) or `self.it`, whose values are in `cost`/`phi`/`g` and whose objective is `m`.
    fn measure(&self, mu: f64, mut m: f64, trial: bool) -> (f64, f64, f64, f64) {
        let mut mag = self.cost.iter().map(|c| c.abs()).sum::<f64>();
        let tr = if trial { &self.trial } else { &self.it };
        let (n, nw, nx) = (P::N, P::NW, P::NX);
        let mut logs = LnSum::default();
        for &i in &self.lower_idx {
            logs.push(tr.v[i] - self.lo[i]);
        }
        for &i in &self.upper_idx {
            logs.push(self.hi[i] - tr.v[i]);
        }
        for r in 0..Self::NSOFT {
            logs.push(tr.t[r]);
            mag += P::G_SOFT_WEIGHT * tr.sigma[r] * tr.sigma[r];
        }
        let (sum, abs) = logs.finish();
        m -= mu * sum;
        mag += mu * abs;
        let mut c1 = 0.0;
        let mut cmag = 0.0;
        for r in 0..Self::NSOFT {
            c1 += (self.g[r] + tr.sigma[r] - tr.t[r]).abs();
            cmag += self.g[r].abs() + tr.sigma[r].abs() + tr.t[r].abs();
        }
        for k in 0..n {
            for i in 0..nx {
                c1 += (self.phi[k * nx + i] - tr.v[(k + 1) * nw + i]).abs();
                cmag += self.phi[k * nx + i].abs() + tr.v[(k + 1) * nw + i].abs();
            }
        }
        (m, c1, mag, cmag)
    }

    /// The main loop from `self.it`.
    pub(super) fn iterate(&mut self, start: Instant, warm_started: bool) -> Report {
        let s = self.settings;
        let mut mu = if warm_started { s.warm_mu_init } else { s.mu_init };
        let mu_min = s.tolerance / 10.0;
        let mut filter_mu = f64::NAN;
        let (mut theta_max, mut theta_min) = (f64::NAN, f64::NAN);
        self.filter.clear();
        let mut best_err = f64::INFINITY;
        let mut best_report = Report::invalid();
        best_report.status = Status::NumericalError;
        let mut stalls = 0usize;
        let mut iterations = 0usize;
        let status;
        let mut values_current = false;
        loop {
            // After an accepted trial, cost/phi/g already hold the values at the new `it`.
            let objective = if values_current {
                self.cost.iter().sum::<f64>()
                    + self.it.sigma.iter().map(|s| P::G_SOFT_WEIGHT * s * s).sum::<f64>()
            } else {
                self.eval_values(false)
            };
            self.eval_jacobians();
            let mut err = self.errors(mu);
            let finite = objective.is_finite()
                && err.kkt.max().is_finite()
                && self.phi.iter().all(|v| v.is_finite())
                && self.g.iter().all(|v| v.is_finite())
                && self.it.is_finite();
            if !finite {
                status = Status::NumericalError;
                break;
            }
            let e0 = err.kkt.max();
            let report = Report {
                status: Status::IterationLimit,
                iterations,
                kkt: err.kkt,
                objective,
                solve_time: 0.0,
                mu,
            };
            if e0 <= best_err {
                best_err = e0;
                self.best.copy_from(&self.it);
                best_report = report;
            }
            if err.kkt.primal <= s.tolerance
                && err.kkt.dual <= s.tolerance
                && err.kkt.complementarity <= s.tolerance
            {
                self.best.copy_from(&self.it);
                best_report = report;
                status = Status::Converged;
                break;
            }
            while mu > mu_min && err.barrier <= s.barrier_tol_factor * mu {
                mu = mu_min.max((s.mu_linear_decrease * mu).min(mu.powf(s.mu_superlinear_power)));
                err.barrier = err.kkt.primal.max(err.kkt.dual).max(self.complementarity_mu(mu) / err.kkt.s_c);
            }
            if iterations >= s.max_iterations {
                status = Status::IterationLimit;
                break;
            }
            if start.elapsed().as_secs_f64() >= s.time_limit {
                status = Status::TimeLimit;
                break;
            }
            // Newton step with inertia correction.
            self.eval_hessians();
            let mut ok = self.riccati_backward(mu, 0.0);
            if !ok {
                let mut delta =
                    if self.reg_last > 0.0 { s.reg_min.max(self.reg_last / 3.0) } else { s.reg_first };
                loop {
                    ok = self.riccati_backward(mu, delta);
                    if ok || delta > s.reg_max {
                        break;
                    }
                    delta *= if self.reg_last > 0.0 { s.reg_growth } else { 100.0 };
                }
                if ok {
                    self.reg_last = delta;
                }
            }
            if !ok {
                status = Status::NumericalError;
                break;
            }
            self.riccati_forward(mu);
            if !(self.dv.iter().all(|v| v.is_finite()) && self.lam_new.iter().all(|v| v.is_finite())) {
                status = Status::NumericalError;
                break;
            }
            iterations += 1;
            // Fraction to the boundary.
            let tau = s.tau_min.max(1.0 - mu);
            let (mut ap, mut ad) = (1.0f64, 1.0f64);
            for &i in &self.lower_idx {
                ap = ftb(ap, self.it.v[i] - self.lo[i], self.dv[i], tau);
                ad = ftb(ad, self.it.zl[i], self.dzl[i], tau);
            }
            for &i in &self.upper_idx {
                ap = ftb(ap, self.hi[i] - self.it.v[i], -self.dv[i], tau);
                ad = ftb(ad, self.it.zu[i], self.dzu[i], tau);
            }
            for r in 0..Self::NSOFT {
                ap = ftb(ap, self.it.t[r], self.dt[r], tau);
                ad = ftb(ad, self.it.zt[r], self.dzt[r], tau);
            }
            // Filter line search (IPOPT's, without the restoration phase).
            if mu != filter_mu {
                self.filter.clear();
                filter_mu = mu;
            }
            // phi/g/cost still hold the values at `it` (evaluated at the top of the iteration).
            let (phi0, theta0, mag0, cmag0) = self.measure(mu, objective, false);
            if theta_max.is_nan() {
                theta_max = 1e4 * theta0.max(1.0);
                theta_min = 1e-4 * theta0.max(1.0);
            }
            // Directional derivative of the barrier objective.
            let mut dphi = 0.0;
            for r in 0..Self::NSOFT {
                dphi += 2.0 * P::G_SOFT_WEIGHT * self.it.sigma[r] * self.dsigma[r]
                    - mu / self.it.t[r] * self.dt[r];
            }
            for i in P::NX..Self::NV {
                let (_, gb) = bound_terms(&self.lo, &self.hi, &self.it, i, mu);
                dphi += (self.grad[i] + gb) * self.dv[i];
            }
            let tol_phi = 10.0 * f64::EPSILON * mag0.max(1.0);
            let tol_theta = 10.0 * f64::EPSILON * cmag0.max(1.0);
            let (gamma_theta, gamma_phi) = (1e-5, 1e-8);
            let mut alpha = ap;
            let mut accepted = false;
            let mut ftype = false;
            for _ in 0..s.max_backtracks {
                self.set_trial(alpha);
                let (phi_t, th_t, _, _) = self.measure_trial(mu);
                if !(phi_t.is_finite() && th_t.is_finite()) || th_t > theta_max {
                    alpha *= s.backtrack;
                    continue;
                }
                let dominated =
                    self.filter.iter().any(|&(tf, pf)| th_t >= tf + tol_theta && phi_t >= pf + tol_phi);
                if dominated {
                    alpha *= s.backtrack;
                    continue;
                }
                let switching =
                    dphi < 0.0 && theta0 <= theta_min && alpha * (-dphi).powf(2.3) > theta0.powf(1.1);
                if switching {
                    if phi_t <= phi0 + s.armijo * alpha * dphi + tol_phi {
                        accepted = true;
                        ftype = true;
                        break;
                    }
                } else if th_t <= (1.0 - gamma_theta) * theta0 + tol_theta
                    || phi_t <= phi0 - gamma_phi * theta0 + tol_phi
                {
                    accepted = true;
                    break;
                }
                alpha *= s.backtrack;
            }
            if accepted && !ftype {
                if self.filter.len() == self.filter.capacity() {
                    self.filter.remove(0);
                }
                self.filter.push(((1.0 - gamma_theta) * theta0, phi0 - gamma_phi * theta0));
            }
            if !accepted {
                // No restoration phase: take the shortest trial step and restart the filter.
                self.filter.clear();
            }
            if !accepted {
                stalls += 1;
                // Take the last (small) trial step to keep moving.
            } else {
                stalls = 0;
            }
            // Accept. The values in cost/phi/g are the last trial's: current for the new `it`
            // only when that trial was the accepted one.
            values_current = accepted;
            let (nv, nsoft) = (Self::NV, Self::NSOFT);
            for i in 0..nv {
                self.it.v[i] = self.trial.v[i];
            }
            for r in 0..nsoft {
                self.it.sigma[r] = self.trial.sigma[r];
                self.it.t[r] = self.trial.t[r];
                self.it.y[r] += alpha * self.dy[r];
            }
            for (l, ln) in self.it.lam.iter_mut().zip(&self.lam_new) {
                *l += alpha * (ln - *l);
            }
            let kappa = 1e10;
            for &i in &self.lower_idx {
                let sl = self.it.v[i] - self.lo[i];
                let z = self.it.zl[i] + ad * self.dzl[i];
                self.it.zl[i] = clamp_no_panic(z, mu / (kappa * sl), kappa * mu / sl);
            }
            for &i in &self.upper_idx {
                let su = self.hi[i] - self.it.v[i];
                let z = self.it.zu[i] + ad * self.dzu[i];
                self.it.zu[i] = clamp_no_panic(z, mu / (kappa * su), kappa * mu / su);
            }
            for r in 0..nsoft {
                let t = self.it.t[r];
                let z = self.it.zt[r] + ad * self.dzt[r];
                self.it.zt[r] = clamp_no_panic(z, mu / (kappa * t), kappa * mu / t);
            }
            if stalls >= 5 && best_report.kkt.primal > s.acceptable_tolerance {
                status = Status::LocallyInfeasible;
                break;
            }
        }
        // Pick the returned iterate.
        let mut report = best_report;
        match status {
            Status::Converged => report.status = Status::Converged,
            Status::NumericalError => {
                report.status = Status::NumericalError;
            }
            other => {
                let k = &report.kkt;
                let acc = s.acceptable_tolerance;
                report.status = if k.primal <= acc && k.dual <= acc && k.complementarity <= acc {
                    Status::Acceptable
                } else {
                    other
                };
            }
        }
        report.iterations = iterations;
        let have_best = best_err.is_finite();
        if have_best {
            self.export_best();
        }
        if status == Status::NumericalError || !have_best {
            self.has_warm = false;
            self.reg_last = 0.0;
        } else {
            self.warm.copy_from(&self.best);
            self.has_warm = true;
        }
        report
    }

    fn set_trial(&mut self, alpha: f64) {
        for i in 0..Self::NV {
            self.trial.v[i] = self.it.v[i] + alpha * self.dv[i];
        }
        for r in 0..Self::NSOFT {
            self.trial.sigma[r] = self.it.sigma[r] + alpha * self.dsigma[r];
            self.trial.t[r] = self.it.t[r] + alpha * self.dt[r];
        }
    }

    fn export_best(&mut self) {
        let (n, nx, nu, ns, nw) = (P::N, P::NX, P::NU, P::NS, P::NW);
        let b: &Iterate = &self.best;
        let sol = &mut self.solution;
        for k in 0..n {
            let w = &b.v[k * nw..(k + 1) * nw];
            sol.x[k * nx..(k + 1) * nx].copy_from_slice(&w[..nx]);
            sol.u[k * nu..(k + 1) * nu].copy_from_slice(&w[nx..nx + nu]);
            sol.slack[k * ns..(k + 1) * ns].copy_from_slice(&w[nx + nu..]);
        }
        sol.x[n * nx..].copy_from_slice(&b.v[n * nw..]);
        sol.sigma.copy_from_slice(&b.sigma);
        sol.y.copy_from_slice(&b.y);
        sol.lam.copy_from_slice(&b.lam);
    }
}

#[cfg(test)]
mod tests {
    use super::LnSum;

    #[test]
    fn ln_sum_equals_the_sum_of_logarithms() {
        let xs: Vec<f64> =
            (0..500).map(|i| (1.0 + i as f64).powf(if i % 2 == 0 { 7.3 } else { -9.1 })).collect();
        let mut s = LnSum::default();
        for &x in &xs {
            s.push(x);
        }
        let (sum, abs) = s.finish();
        let want: f64 = xs.iter().map(|x| x.ln()).sum();
        let want_abs: f64 = xs.iter().map(|x| x.ln().abs()).sum();
        assert!((sum - want).abs() <= 1e-12 * want_abs, "{sum} vs {want}");
        assert!((abs - want_abs).abs() <= 1e-12 * want_abs, "{abs} vs {want_abs}");
        // Extremes and invalid slacks behave as the direct logarithm does.
        let mut s = LnSum::default();
        for x in [1e-310, 1e305, 0.5, 2.0] {
            s.push(x);
        }
        let (sum, _) = s.finish();
        let want = [1e-310f64, 1e305, 0.5, 2.0].iter().map(|x| x.ln()).sum::<f64>();
        assert!((sum - want).abs() < 1e-9);
        let mut s = LnSum::default();
        s.push(0.0);
        assert_eq!(s.finish().0, f64::NEG_INFINITY);
        let mut s = LnSum::default();
        s.push(-1.0);
        assert!(s.finish().0.is_nan());
    }
}
