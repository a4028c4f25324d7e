//! The Newton step: the factorization with IPOPT's inertia correction, and the Riccati passes
//! over the stages, component by component (backward with the factorization, backward on the
//! vectors alone for new targets, forward for the step).

use super::ipm::{ftb, speed_slack};
use super::linalg::{backward_multi, cholesky, cholesky_solve_multi, dot, forward_multi};
use super::shape::{with_shape, Dyn, Fixed, Shape};
use super::structure::{Component, Run};
use super::{soft_row_weight, Solver};
use crate::problem::Ocp;

/// The dynamics' part of a component's gradient at stage `k`: `cv = phi(w_k) - x_{k+1}` (the
/// defect, over the component's `m` states) and `tv = P_{k+1} cv + p_{k+1}`.
#[inline(always)]
fn costate_rhs(
    vars: &[usize],
    phi: &[f64],
    xnext: &[f64],
    pm: &[f64],
    pv_next: &[f64],
    cv: &mut [f64],
    tv: &mut [f64],
) {
    let m = cv.len();
    for a in 0..m {
        let i = vars[a];
        cv[a] = phi[i] - xnext[i];
    }
    for a in 0..m {
        let mut acc = pv_next[vars[a]];
        for e in 0..m {
            acc += pm[a * m + e] * cv[e];
        }
        tv[a] = acc;
    }
}

/// The factorization of component `$s` at stage `$k` in [`Solver::run_backward`], after its
/// `Z` and `gz` are assembled: `Z_qq = L L'` (the closure returns `false` on a failed pivot),
/// `K = -Z_qq^-1 Z_qx` and `kv = -Z_qq^-1 z_q`, and for `k > 0` the value function's
/// `P_k = Z_xx + Z_qx' K` and `p_k = z_x + Z_qx' kv`. A macro, not a function: as a function,
/// inlined or not, the backward pass of the whole-body problem took 0.1 % more instructions
/// (callgrind, docs/benchmarks.md); expanded in place it compiles to the same code as before
/// the solver was split.
macro_rules! factor_stage {
    (
        $shape:ident, ($m:ident, $nl:ident, $r:ident), $k:ident, $s:ident, ($z:ident, $gz:ident, $lq:ident, $rhs:ident, $cv:ident),
        ($lm_all:ident, $km_all:ident, $kv_all:ident, $pcur:ident, $pv_cur:ident), $vars:ident
    ) => {{
        // Factor Z_qq; K = -Z_qq^-1 Z_qx (r x m), kv = -Z_qq^-1 z_q.
        for a in 0..$r {
            for b in 0..=a {
                $lq[a * $r + b] = $z[($m + a) * $nl + $m + b];
            }
        }
        if !cholesky($lq, $r) {
            return false;
        }
        $lm_all[$s * $r * $r..($s + 1) * $r * $r].copy_from_slice($lq);
        // One sweep for all $m + 1 right-hand sides [-Z_qx | -z_q] ($r x ($m + 1)).
        for a in 0..$r {
            for e in 0..$m {
                $rhs[a * ($m + 1) + e] = -$z[($m + a) * $nl + e];
            }
            $rhs[a * ($m + 1) + $m] = -$gz[$m + a];
        }
        if $shape.sparse() {
            // In halves: Y = L^-1 [-Z_qx | -z_q] first, then P_k = Z_xx - Y_x' Y_x and
            // p_k = z_x - Y_x' y_q (the same as below, by Z_qq = L L'), as contiguous
            // rank-one updates of P's lower triangle, then K and kv from L' X = Y.
            forward_multi($lq, $r, $rhs, $m + 1);
            if $k > 0 {
                let pk = &mut $pcur[$s * $m * $m..($s + 1) * $m * $m];
                for a in 0..$m {
                    pk[a * $m..a * $m + a + 1].copy_from_slice(&$z[a * $nl..a * $nl + a + 1]);
                }
                $cv.copy_from_slice(&$gz[..$m]);
                for ye in $rhs.chunks_exact($m + 1) {
                    let yq = ye[$m];
                    for a in 0..$m {
                        let ya = ye[a];
                        $cv[a] -= ya * yq;
                        for (p, yb) in pk[a * $m..a * $m + a + 1].iter_mut().zip(&ye[..a + 1]) {
                            *p -= ya * yb;
                        }
                    }
                }
                for a in 0..$m {
                    for b in 0..a {
                        pk[b * $m + a] = pk[a * $m + b];
                    }
                    $pv_cur[$vars[a]] = $cv[a];
                }
            }
            backward_multi($lq, $r, $rhs, $m + 1);
        } else {
            cholesky_solve_multi($lq, $r, $rhs, $m + 1);
        }
        let km = &mut $km_all[$s * $r * $m..($s + 1) * $r * $m];
        let kv = &mut $kv_all[$s * $r..($s + 1) * $r];
        for a in 0..$r {
            km[a * $m..(a + 1) * $m].copy_from_slice(&$rhs[a * ($m + 1)..a * ($m + 1) + $m]);
            kv[a] = $rhs[a * ($m + 1) + $m];
        }
        if $k > 0 && !$shape.sparse() {
            // P_k = Z_xx + Z_qx' K, p_k = z_x + Z_qx' kv.
            let pk = &mut $pcur[$s * $m * $m..($s + 1) * $m * $m];
            for a in 0..$m {
                for b in 0..$m {
                    let mut acc = $z[a.max(b) * $nl + a.min(b)];
                    for e in 0..$r {
                        acc += $z[($m + e) * $nl + a] * km[e * $m + b];
                    }
                    pk[a * $m + b] = acc;
                }
            }
            for a in 0..$m {
                for b in 0..a {
                    let v = 0.5 * (pk[a * $m + b] + pk[b * $m + a]);
                    pk[a * $m + b] = v;
                    pk[b * $m + a] = v;
                }
            }
            for a in 0..$m {
                let mut acc = $gz[a];
                for e in 0..$r {
                    acc += $z[($m + e) * $nl + a] * kv[e];
                }
                $pv_cur[$vars[a]] = acc;
            }
        }
    }};
}

/// `Z += J' P J` on Z's lower triangle, with `J` (`jl`, `m x nl`) the component's dynamics
/// Jacobian and `P` (`pm`) its value Hessian at the next stage; `t` is scratch (`m x nl`).
#[inline(always)]
fn dynamics_hessian<S: Shape>(shape: S, c: &Component, jl: &[f64], pm: &[f64], t: &mut [f64], z: &mut [f64]) {
    let (m, nl) = (shape.m(), shape.nl());
    if shape.sparse() {
        // The same products over J's structural nonzeros: T = P J column by column
        // (P is symmetric: row e of P is its column e), then Z += J' T row by row.
        t.fill(0.0);
        for &(e, b) in &c.jac_nz {
            let jeb = jl[e * nl + b];
            for (a, pe) in pm[e * m..(e + 1) * m].iter().enumerate() {
                t[a * nl + b] += pe * jeb;
            }
        }
        for &(e, a) in &c.jac_nz {
            let jea = jl[e * nl + a];
            let (za, te) = (&mut z[a * nl..a * nl + a + 1], &t[e * nl..e * nl + a + 1]);
            for (zb, tb) in za.iter_mut().zip(te) {
                *zb += jea * tb;
            }
        }
    } else {
        for a in 0..m {
            for b in 0..nl {
                let mut acc = 0.0;
                for e in 0..m {
                    acc += pm[a * m + e] * jl[e * nl + b];
                }
                t[a * nl + b] = acc;
            }
        }
        // Lower triangle only: the factorization, the gains and P read nothing else.
        for a in 0..nl {
            for b in 0..=a {
                let mut acc = 0.0;
                for e in 0..m {
                    acc += jl[e * nl + a] * t[e * nl + b];
                }
                z[a * nl + b] += acc;
            }
        }
    }
}

/// `gz += J' tv`, with `tv = P c + p` from [`costate_rhs`].
#[inline(always)]
fn dynamics_gradient<S: Shape>(shape: S, c: &Component, jl: &[f64], tv: &[f64], gz: &mut [f64]) {
    let (m, nl) = (shape.m(), shape.nl());
    if shape.sparse() {
        for &(e, b) in &c.jac_nz {
            gz[b] += jl[e * nl + b] * tv[e];
        }
    } else {
        for b in 0..nl {
            let mut acc = 0.0;
            for e in 0..m {
                acc += jl[e * nl + b] * tv[e];
            }
            gz[b] += acc;
        }
    }
}

impl<P: Ocp> Solver<P> {
    /// Backward Riccati pass with IPOPT's inertia correction: `delta I` grows from `reg_first`
    /// (or a third of the last one within the solve) until every pivot is positive; `false`
    /// when even `reg_max` fails.
    pub(super) fn factorize(&mut self) -> bool {
        let s = self.settings;
        let mut ok = self.riccati_backward(0.0);
        if !ok {
            let mut delta =
                if self.reg_last > 0.0 { s.reg_min.max(self.reg_last / 3.0) } else { s.reg_first };
            loop {
                ok = self.riccati_backward(delta);
                if ok || delta > s.reg_max {
                    break;
                }
                delta *= if self.reg_last > 0.0 { s.reg_growth } else { 100.0 };
            }
            if ok {
                self.reg_last = delta;
            }
        }
        ok
    }

    /// Backward Riccati pass with regularization `delta`, component by component (see
    /// [`super::structure`]); `false` when a stage's reduced Hessian is not positive definite.
    /// Needs the packed Jacobians and Hessians and the barrier terms of `self.it`.
    pub(super) fn riccati_backward(&mut self, delta: f64) -> bool {
        let (n, nw, nx) = (P::N, P::NW, P::NX);
        let pl = self.structure.p_len;
        // Terminal: P_N = H_N + Sigma_N + delta I, p_N = grad + barrier gradient.
        let pn = &mut self.pmat[n * pl..(n + 1) * pl];
        pn.copy_from_slice(&self.hterm);
        for c in &self.structure.components {
            let m = c.m;
            for (a, &i) in c.vars[..m].iter().enumerate() {
                pn[c.p_off + a * m + a] += self.bsig[n * nw + i] + delta;
            }
        }
        for i in 0..nx {
            let idx = n * nw + i;
            self.pvec[n * nx + i] = self.grad[idx] + self.bgrad[idx];
        }
        for k in (0..n).rev() {
            for ri in 0..self.structure.runs.len() {
                let run = self.structure.runs[ri];
                let ok = with_shape!(run.m, run.nl, |shape| self.run_backward(k, run, delta, shape));
                if !ok {
                    return false;
                }
            }
        }
        true
    }

    /// The backward Riccati step at stage `k` of every component of `run`; `false` on a failed
    /// pivot. The run's slices are cut once; each component then works on its own small dense
    /// blocks in the local order of its variables (states first).
    #[inline(always)]
    pub(super) fn run_backward<S: Shape>(&mut self, k: usize, run: Run, delta: f64, shape: S) -> bool {
        let (nw, nx) = (P::NW, P::NX);
        let (f, g0k, r0) = (Self::family(k), self.gc_at(k), Self::soft_at(k));
        let a2 = self.a2();
        let st = &self.structure;
        let (m, nl) = (shape.m(), shape.nl());
        let r = nl - m;
        let cnt = run.count;
        let pl = st.p_len;
        let hz = &self.hc[k * st.h_len + run.h_off..][..cnt * nl * nl];
        let jc = &self.jc[k * st.j_len + run.j_off..][..cnt * m * nl];
        let (pcur, pnext) = self.pmat.split_at_mut((k + 1) * pl);
        let pcur = &mut pcur[k * pl + run.p_off..][..cnt * m * m];
        let pnext = &pnext[run.p_off..][..cnt * m * m];
        let (pv_cur, pv_next) = self.pvec.split_at_mut((k + 1) * nx);
        let pv_cur = &mut pv_cur[k * nx..];
        let pv_next = &pv_next[..nx];
        let km_all = &mut self.kmat[k * st.k_len + run.k_off..][..cnt * r * m];
        let kv_all = &mut self.kvec[k * st.q_len + run.q_off..][..cnt * r];
        let vars_all = &st.vars[run.v_off..][..cnt * nl];
        let grad = &self.grad[k * nw..(k + 1) * nw];
        let bsig = &self.bsig[k * nw..(k + 1) * nw];
        let bgrad = &self.bgrad[k * nw..(k + 1) * nw];
        let phi = &self.phi[k * nx..(k + 1) * nx];
        let xnext = &self.it.v[(k + 1) * nw..(k + 1) * nw + nx];
        let (gc, tvec, ztvec, gvals) = (&self.gc, &self.it.t, &self.it.zt, &self.g);
        let tgt = &self.tgt_t;
        let nhess = &self.nhess;
        let lm_all = &mut self.lmat[k * st.l_len + run.l_off..][..cnt * r * r];
        shape.with_blocks(&mut self.scratch, |b| {
            let z = &mut b.z[..nl * nl];
            let gz = &mut b.gz[..nl];
            let t = &mut b.t[..m * nl];
            let cv = &mut b.cv[..m];
            let tv = &mut b.tv[..m];
            let lq = &mut b.lq[..r * r];
            let rhs = &mut b.rhs[..r * (m + 1)];
            for s in 0..cnt {
                let vars = &vars_all[s * nl..(s + 1) * nl];
                // Z = H + barrier diagonal + delta, gz = gradient + barrier gradient.
                z.copy_from_slice(&hz[s * nl * nl..(s + 1) * nl * nl]);
                for a in 0..nl {
                    let i = vars[a];
                    z[a * nl + a] += bsig[i] + delta;
                    gz[a] = grad[i] + bgrad[i];
                }
                let c = &st.components[run.first + s];
                // The speed-norm row's barrier Hessian (its gradient is in `bgrad`).
                if let Some((ax, ay)) = c.norm {
                    let h = &nhess[3 * k..3 * k + 3];
                    z[ax * nl + ax] += h[0];
                    z[ay * nl + ay] += h[2];
                    z[ax * nl + ay] += h[1];
                    z[ay * nl + ax] += h[1];
                }
                // Soft rows, condensed: Z += D J' J, gz += J' e.
                let soft = &c.soft[f];
                let blk = &gc[g0k + soft.g_off..][..soft.rows.len() * nl];
                if shape.sparse() {
                    // Z += J' D J, gz += J' e, one group of rows with one pattern at a time:
                    // gather the group's columns (u = D J, v = J, transposed), then each entry
                    // of Z is one dot product over the group's rows.
                    for grp in &soft.groups {
                        let cols = &soft.group_cols[grp.cols.clone()];
                        let rows = &soft.group_rows[grp.rows.clone()];
                        let nr = rows.len();
                        let (u, v) = (&mut b.gu[..cols.len() * nr], &mut b.gv[..cols.len() * nr]);
                        let ev = &mut b.ge[..nr];
                        for (ir, &ri) in rows.iter().enumerate() {
                            let row = &blk[ri * nl..(ri + 1) * nl];
                            let rr = r0 + soft.rows[ri];
                            let (tt, zt) = (tvec[rr], ztvec[rr]);
                            let d = soft_row_weight(zt / tt, a2);
                            ev[ir] = -d * (tt - gvals[rr] + tgt[rr] / zt);
                            for (ia, &a) in cols.iter().enumerate() {
                                v[ia * nr + ir] = row[a];
                                u[ia * nr + ir] = d * row[a];
                            }
                        }
                        for (ia, &a) in cols.iter().enumerate() {
                            let ua = &u[ia * nr..(ia + 1) * nr];
                            gz[a] += dot(&v[ia * nr..(ia + 1) * nr], ev);
                            let za = &mut z[a * nl..(a + 1) * nl];
                            for (ib, &bc) in cols[..=ia].iter().enumerate() {
                                za[bc] += dot(ua, &v[ib * nr..(ib + 1) * nr]);
                            }
                        }
                    }
                } else {
                    for (row, &j) in blk.chunks_exact(nl).zip(&soft.rows) {
                        let row = &row[..nl];
                        let rr = r0 + j;
                        let (tt, zt) = (tvec[rr], ztvec[rr]);
                        let d = soft_row_weight(zt / tt, a2);
                        let e = -d * (tt - gvals[rr] + tgt[rr] / zt);
                        // Lower triangle only (the upper one is never read).
                        for a in 0..nl {
                            let ra = row[a];
                            if ra == 0.0 {
                                continue;
                            }
                            gz[a] += ra * e;
                            let da = d * ra;
                            let za = &mut z[a * nl..a * nl + a + 1];
                            for (zb, rb) in za.iter_mut().zip(row) {
                                *zb += da * rb;
                            }
                        }
                    }
                }
                // Dynamics: with J the component's rows of d phi / d w (m x nl) and P its value
                // Hessian at k + 1: Z += J' P J, gz += J' (P c + p).
                let jl = &jc[s * m * nl..(s + 1) * m * nl];
                let pm = &pnext[s * m * m..(s + 1) * m * m];
                dynamics_hessian(shape, c, jl, pm, t, z);
                costate_rhs(vars, phi, xnext, pm, pv_next, cv, tv);
                dynamics_gradient(shape, c, jl, tv, gz);
                factor_stage!(
                    shape,
                    (m, nl, r),
                    k,
                    s,
                    (z, gz, lq, rhs, cv),
                    (lm_all, km_all, kv_all, pcur, pv_cur),
                    vars
                );
            }
            true
        })
    }

    /// The backward pass's vectors alone, for new complementarity targets (`bgrad` and
    /// `tgt_t` set), with the factorization of the last [`Solver::riccati_backward`]: the
    /// stored Cholesky factors and gains, `kv = -Z_qq^-1 z_q` and `p_k = z_x + K' z_q`. This is
    /// the second solve of Mehrotra's predictor-corrector step: no Hessian is assembled or
    /// factored again.
    pub(super) fn riccati_backward_vectors(&mut self) {
        let (n, nw, nx) = (P::N, P::NW, P::NX);
        for i in 0..nx {
            let idx = n * nw + i;
            self.pvec[n * nx + i] = self.grad[idx] + self.bgrad[idx];
        }
        for k in (0..n).rev() {
            for ri in 0..self.structure.runs.len() {
                let run = self.structure.runs[ri];
                with_shape!(run.m, run.nl, |shape| self.run_backward_vec(k, run, shape));
            }
        }
    }

    /// [`Solver::riccati_backward_vectors`] at stage `k` for the components of `run`.
    #[inline(always)]
    pub(super) fn run_backward_vec<S: Shape>(&mut self, k: usize, run: Run, shape: S) {
        let (nw, nx) = (P::NW, P::NX);
        let (f, g0k, r0) = (Self::family(k), self.gc_at(k), Self::soft_at(k));
        let a2 = self.a2();
        let st = &self.structure;
        let (m, nl) = (shape.m(), shape.nl());
        let r = nl - m;
        let cnt = run.count;
        let pl = st.p_len;
        let jc = &self.jc[k * st.j_len + run.j_off..][..cnt * m * nl];
        let pnext = &self.pmat[(k + 1) * pl + run.p_off..][..cnt * m * m];
        let (pv_cur, pv_next) = self.pvec.split_at_mut((k + 1) * nx);
        let pv_cur = &mut pv_cur[k * nx..];
        let pv_next = &pv_next[..nx];
        let km_all = &self.kmat[k * st.k_len + run.k_off..][..cnt * r * m];
        let kv_all = &mut self.kvec[k * st.q_len + run.q_off..][..cnt * r];
        let lm_all = &self.lmat[k * st.l_len + run.l_off..][..cnt * r * r];
        let vars_all = &st.vars[run.v_off..][..cnt * nl];
        let grad = &self.grad[k * nw..(k + 1) * nw];
        let bgrad = &self.bgrad[k * nw..(k + 1) * nw];
        let phi = &self.phi[k * nx..(k + 1) * nx];
        let xnext = &self.it.v[(k + 1) * nw..(k + 1) * nw + nx];
        let (gc, tvec, ztvec, gvals, tgt) = (&self.gc, &self.it.t, &self.it.zt, &self.g, &self.tgt_t);
        shape.with_blocks(&mut self.scratch, |b| {
            let gz = &mut b.gz[..nl];
            let cv = &mut b.cv[..m];
            let tv = &mut b.tv[..m];
            let q = &mut b.w[..nl];
            for s in 0..cnt {
                let vars = &vars_all[s * nl..(s + 1) * nl];
                for a in 0..nl {
                    let i = vars[a];
                    gz[a] = grad[i] + bgrad[i];
                }
                {
                    let soft = &st.components[run.first + s].soft[f];
                    let blk = &gc[g0k + soft.g_off..][..soft.rows.len() * nl];
                    for (row, &j) in blk.chunks_exact(nl).zip(&soft.rows) {
                        let rr = r0 + j;
                        let (tt, zt) = (tvec[rr], ztvec[rr]);
                        let d = soft_row_weight(zt / tt, a2);
                        let e = -d * (tt - gvals[rr] + tgt[rr] / zt);
                        for (g, ra) in gz.iter_mut().zip(&row[..nl]) {
                            *g += ra * e;
                        }
                    }
                }
                let jl = &jc[s * m * nl..(s + 1) * m * nl];
                let pm = &pnext[s * m * m..(s + 1) * m * m];
                costate_rhs(vars, phi, xnext, pm, pv_next, cv, tv);
                for b in 0..nl {
                    let mut acc = 0.0;
                    for e in 0..m {
                        acc += jl[e * nl + b] * tv[e];
                    }
                    gz[b] += acc;
                }
                // kv = -(L L')^-1 z_q.
                let lq = &lm_all[s * r * r..(s + 1) * r * r];
                let qv = &mut q[..r];
                for a in 0..r {
                    qv[a] = -gz[m + a];
                }
                cholesky_solve_multi(lq, r, qv, 1);
                kv_all[s * r..(s + 1) * r].copy_from_slice(qv);
                if k > 0 {
                    // p_k = z_x + K' z_q.
                    let km = &km_all[s * r * m..(s + 1) * r * m];
                    for a in 0..m {
                        let mut acc = gz[a];
                        for e in 0..r {
                            acc += km[e * m + a] * gz[m + e];
                        }
                        pv_cur[vars[a]] = acc;
                    }
                }
            }
        });
    }

    /// Forward pass: the primal step, new dynamics multipliers, and the eliminated quantities;
    /// returns the fraction-to-the-boundary step sizes `(primal, dual)` (`tau`) over the bounds
    /// and the soft-row slacks.
    pub(super) fn riccati_forward(&mut self, tau: f64, x0_step: bool) -> (f64, f64) {
        let (n, nw, nx) = (P::N, P::NW, P::NX);
        let a2 = self.a2();
        // The step of x_0: zero (x_0 is fixed at x0), or `x0 - x_0` in a real-time iteration's
        // feedback, where the linearization point's x_0 was the prediction.
        if x0_step {
            self.dx[..nx].copy_from_slice(&self.dx0[..nx]);
        } else {
            self.dx[..nx].fill(0.0);
        }
        for k in 0..n {
            // Constant lengths: inlined moves, not library calls.
            self.dv[k * nw..k * nw + nx].copy_from_slice(&self.dx[..nx]);
            let (r0, nr) = (Self::soft_at(k), Self::rows_at(k));
            self.jdw[..nr].fill(0.0);
            for ri in 0..self.structure.runs.len() {
                let run = self.structure.runs[ri];
                with_shape!(run.m, run.nl, |shape| self.run_forward(k, run, shape));
            }
            core::mem::swap(&mut self.dx, &mut self.dxn);
            // Soft rows of stage k.
            {
                for j in 0..nr {
                    let r = r0 + j;
                    let (t, zt, y, sg) = (self.it.t[r], self.it.zt[r], self.it.y[r], self.it.sigma[r]);
                    let mu = self.tgt_t[r];
                    let st = zt / t;
                    let d = soft_row_weight(st, a2);
                    let e = t - self.g[r] - y / (2.0 * a2) - y / st + mu / zt;
                    let dy = d * (-self.jdw[j] + e);
                    self.dy[r] = dy;
                    self.dsigma[r] = (y + dy) / (2.0 * a2) - sg;
                    let dt = (mu / t - y - dy) / st;
                    self.dt[r] = dt;
                    self.dzt[r] = mu / t - zt - st * dt;
                }
            }
        }
        self.dv[n * nw..].copy_from_slice(&self.dx);
        // Bound multipliers: dz = (mu - z dv) / s - z (zero where there is no bound: zero
        // multiplier and inverse slack), and the fraction to the boundary (where a bound is
        // infinite, so is the slack: never limiting).
        let (mut ap, mut ad) = (1.0f64, 1.0f64);
        for &(a, b) in &self.spans {
            let (v, lo, hi) = (&self.it.v[a..b], &self.lo[a..b], &self.hi[a..b]);
            let (zl, zu, dv) = (&self.it.zl[a..b], &self.it.zu[a..b], &self.dv[a..b]);
            let (il, iu) = (&self.inv_sl[a..b], &self.inv_su[a..b]);
            let (tl, tu) = (&self.tgt_lo[a..b], &self.tgt_hi[a..b]);
            let (dzl, dzu) = (&mut self.dzl[a..b], &mut self.dzu[a..b]);
            for i in 0..b - a {
                let (l, u) =
                    (il[i] * (tl[i] - zl[i] * dv[i]) - zl[i], iu[i] * (tu[i] + zu[i] * dv[i]) - zu[i]);
                dzl[i] = l;
                dzu[i] = u;
                ap = ftb(ap, v[i] - lo[i], dv[i], tau);
                ap = ftb(ap, hi[i] - v[i], -dv[i], tau);
                ad = ftb(ad, zl[i], l, tau);
                ad = ftb(ad, zu[i], u, tau);
            }
        }
        for r in 0..Self::NSOFT {
            ap = ftb(ap, self.it.t[r], self.dt[r], tau);
            ad = ftb(ad, self.it.zt[r], self.dzt[r], tau);
        }
        // Speed-norm rows: the slack's step from the linearized row, `dtn = grad c' dv + c - tn`,
        // then `dzn = (tgt - zn tn - zn dtn) / tn` and `dyn = tgt / tn - yn - (zn / tn) dtn`; the
        // fraction to the boundary on the slack and its multiplier.
        if let Some(sn) = Self::SPEED {
            for k in 0..n {
                let (c, a, b) = speed_slack(sn, &self.it.v[k * nw..(k + 1) * nw]);
                let (da, db) = (self.dv[k * nw + sn.vx], self.dv[k * nw + sn.vy]);
                let (t, z, y, tgt) = (self.it.tn[k], self.it.zn[k], self.it.yn[k], self.tgt_n[k]);
                let dt = -(a * da + b * db) / sn.max + c - t;
                let dz = (tgt - z * t - z * dt) / t;
                self.dtn[k] = dt;
                self.dzn[k] = dz;
                self.dyn_[k] = tgt / t - y - z / t * dt;
                ap = ftb(ap, t, dt, tau);
                ad = ftb(ad, z, dz, tau);
            }
        }
        (ap, ad)
    }

    /// The forward step at stage `k` of every component of `run`: the inputs' step from the
    /// gains, the states' step at `k + 1` into `dxn` from the linearized dynamics, their new
    /// multipliers, and `J_g dw` of the soft rows into `jdw`.
    #[inline(always)]
    pub(super) fn run_forward<S: Shape>(&mut self, k: usize, run: Run, shape: S) {
        let (nw, nx) = (P::NW, P::NX);
        let (f, g0k) = (Self::family(k), self.gc_at(k));
        let st = &self.structure;
        let (m, nl) = (shape.m(), shape.nl());
        let r = nl - m;
        let cnt = run.count;
        let pl = st.p_len;
        let km_all = &self.kmat[k * st.k_len + run.k_off..][..cnt * r * m];
        let kv_all = &self.kvec[k * st.q_len + run.q_off..][..cnt * r];
        let jc = &self.jc[k * st.j_len + run.j_off..][..cnt * m * nl];
        let pnext = &self.pmat[(k + 1) * pl + run.p_off..][..cnt * m * m];
        let pv_next = &self.pvec[(k + 1) * nx..(k + 2) * nx];
        let vars_all = &st.vars[run.v_off..][..cnt * nl];
        let phi = &self.phi[k * nx..(k + 1) * nx];
        let xnext = &self.it.v[(k + 1) * nw..(k + 1) * nw + nx];
        let dx = &self.dx[..nx];
        let dxn = &mut self.dxn[..nx];
        let dw = &mut self.dv[k * nw..(k + 1) * nw];
        let lam = &mut self.lam_new[k * nx..(k + 1) * nx];
        let (gc, jdw) = (&self.gc, &mut self.jdw);
        shape.with_blocks(&mut self.scratch, |b| {
            let dwl = &mut b.w[..nl];
            let dxl = &mut b.cv[..m];
            for s in 0..cnt {
                let vars = &vars_all[s * nl..(s + 1) * nl];
                for a in 0..m {
                    dwl[a] = dx[vars[a]];
                }
                let km = &km_all[s * r * m..(s + 1) * r * m];
                let kv = &kv_all[s * r..(s + 1) * r];
                for a in 0..r {
                    let mut acc = kv[a];
                    for e in 0..m {
                        acc += km[a * m + e] * dwl[e];
                    }
                    dwl[m + a] = acc;
                    dw[vars[m + a]] = acc;
                }
                let jl = &jc[s * m * nl..(s + 1) * m * nl];
                let c = &st.components[run.first + s];
                if shape.sparse() {
                    for a in 0..m {
                        let i = vars[a];
                        dxl[a] = phi[i] - xnext[i];
                    }
                    for &(a, b) in &c.jac_nz {
                        dxl[a] += jl[a * nl + b] * dwl[b];
                    }
                    for a in 0..m {
                        dxn[vars[a]] = dxl[a];
                    }
                } else {
                    for a in 0..m {
                        let i = vars[a];
                        let mut acc = phi[i] - xnext[i];
                        for b in 0..nl {
                            acc += jl[a * nl + b] * dwl[b];
                        }
                        dxl[a] = acc;
                        dxn[i] = acc;
                    }
                }
                let pm = &pnext[s * m * m..(s + 1) * m * m];
                for a in 0..m {
                    let i = vars[a];
                    let mut acc = pv_next[i];
                    for e in 0..m {
                        acc += pm[a * m + e] * dxl[e];
                    }
                    lam[i] = acc;
                }
                let soft = &c.soft[f];
                let blk = &gc[g0k + soft.g_off..][..soft.rows.len() * nl];
                if shape.sparse() {
                    for grp in &soft.groups {
                        let cols = &soft.group_cols[grp.cols.clone()];
                        for &ri in &soft.group_rows[grp.rows.clone()] {
                            let row = &blk[ri * nl..(ri + 1) * nl];
                            let mut acc = 0.0;
                            for &a in cols {
                                acc += row[a] * dwl[a];
                            }
                            jdw[soft.rows[ri]] = acc;
                        }
                    }
                } else {
                    for (row, &j) in blk.chunks_exact(nl).zip(&soft.rows) {
                        let mut acc = 0.0;
                        for (a, b) in row.iter().zip(dwl.iter()) {
                            acc += a * b;
                        }
                        jdw[j] = acc;
                    }
                }
            }
        });
    }
}

#[cfg(test)]
mod tests {

    /// The vector-only backward pass (Mehrotra's second solve) gives what a full factorization
    /// pass gives for the same complementarity targets, whatever targets it solved for before.
    #[test]
    fn vector_pass_matches_the_factorization_pass() {
        use crate::solver::tests::Chain;
        use crate::solver::{Guess, Params, Settings, Solver, WarmStart};
        type P = Chain<4>;
        let mut s = Solver::<P>::new(Settings::for_problem::<P>()).unwrap();
        let xref = [0.0, 1.0, 3.0, 2.5, 4.0];
        let params = Params { x0: &[0.2], xref: &xref, obstacles: &[], targets: &[] };
        // Controls off the middle of their bounds, so that the barrier gradient depends on mu.
        let (x, u) = ([0.2, 0.7, 0.4, 1.2, 1.3], [0.5, -0.3, 0.8, 0.1]);
        let guess = Guess { x: &x, u: &u, slack: &[], sigma: &[], lam: &[] };
        assert!(s.begin(&params, &WarmStart::Guess(guess)).is_some());
        s.eval_values(false);
        s.eval_jacobians();
        s.eval_hessians();
        s.barrier_terms();
        let full = |s: &mut Solver<P>, mu: f64| {
            s.fill_targets(mu);
            s.barrier_gradient();
            assert!(s.factorize());
            (s.kvec.clone(), s.pvec.clone())
        };
        let (k1, p1) = full(&mut s, 1e-3);
        let (k2, p2) = full(&mut s, 0.37);
        assert!(k1.iter().zip(&k2).any(|(a, b)| (a - b).abs() > 1e-6), "the targets matter");
        for (mu, (k, p)) in [(1e-3, (&k1, &p1)), (0.37, (&k2, &p2)), (1e-3, (&k1, &p1))] {
            s.fill_targets(mu);
            s.barrier_gradient();
            s.riccati_backward_vectors();
            for (a, b) in s.kvec.iter().zip(k.iter()).chain(s.pvec.iter().zip(p.iter())) {
                assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "mu {mu}: {a} vs {b}");
            }
        }
    }
}
