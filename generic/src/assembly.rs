//! The QP's data, assembled from the stage functions' tapes: the CSC patterns of the constraint
//! Jacobian `A` and the convexified Hessian `P` (fixed for a problem, so that Clarabel is updated
//! in place), their triplets, and the evaluations that fill them and the constraint values.

use std::time::Instant;

use clarabel::algebra::CscMatrix;
use mpc_codegen::sym::{Graph, Id};

use crate::tape::Inputs;
use crate::GenericSolver;

/// One box row: variable, whether it is an upper bound, the bound.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BoxRow {
    pub(crate) var: usize,
    pub(crate) upper: bool,
    pub(crate) bound: f64,
}

/// A CSC pattern with the position of each triplet (in emission order).
#[derive(Debug, Clone)]
pub(crate) struct Csc {
    pub(crate) m: usize,
    pub(crate) n: usize,
    pub(crate) colptr: Vec<usize>,
    pub(crate) rowval: Vec<usize>,
    pub(crate) perm: Vec<usize>,
    pub(crate) nzval: Vec<f64>,
}

impl Csc {
    pub(crate) fn new(m: usize, n: usize, rows: &[usize], cols: &[usize]) -> Csc {
        let mut order: Vec<usize> = (0..rows.len()).collect();
        order.sort_by_key(|&t| (cols[t], rows[t]));
        let mut colptr = vec![0; n + 1];
        for &c in cols {
            colptr[c + 1] += 1;
        }
        for j in 0..n {
            colptr[j + 1] += colptr[j];
        }
        let mut perm = vec![0; rows.len()];
        let rowval = order.iter().map(|&t| rows[t]).collect();
        for (pos, &t) in order.iter().enumerate() {
            perm[t] = pos;
        }
        Csc { m, n, colptr, rowval, perm, nzval: vec![0.0; rows.len()] }
    }

    pub(crate) fn set(&mut self, vals: &[f64]) {
        for (t, &v) in vals.iter().enumerate() {
            self.nzval[self.perm[t]] = v;
        }
    }

    pub(crate) fn matrix(&self) -> CscMatrix<f64> {
        CscMatrix::new(self.m, self.n, self.colptr.clone(), self.rowval.clone(), self.nzval.clone())
    }

    /// `out = A x`.
    pub(crate) fn mul(&self, x: &[f64], out: &mut [f64]) {
        out.iter_mut().for_each(|o| *o = 0.0);
        for j in 0..self.n {
            for p in self.colptr[j]..self.colptr[j + 1] {
                out[self.rowval[p]] += self.nzval[p] * x[j];
            }
        }
    }

    /// `out += A' y`.
    pub(crate) fn mul_t_add(&self, y: &[f64], out: &mut [f64]) {
        for j in 0..self.n {
            let mut s = 0.0;
            for p in self.colptr[j]..self.colptr[j + 1] {
                s += self.nzval[p] * y[self.rowval[p]];
            }
            out[j] += s;
        }
    }
}

pub(crate) fn nonzero_lower(graph: &Graph, h: &[Id], n: usize) -> Vec<(usize, usize)> {
    let mut nz = Vec::new();
    for r in 0..n {
        for c in 0..=r {
            if !graph.is_zero(h[r * n + c]) {
                nz.push((r, c));
            }
        }
    }
    nz
}

pub(crate) fn nonzero_dense(graph: &Graph, j: &[Id], ncols: usize) -> Vec<(usize, usize)> {
    (0..j.len()).filter(|&e| !graph.is_zero(j[e])).map(|e| (e / ncols, e % ncols)).collect()
}

impl GenericSolver {
    /// Emits the constraint Jacobian's triplets `(row, col, value)` in a fixed order.
    pub(crate) fn a_triplets(&self, f: &mut dyn FnMut(usize, usize, f64)) {
        let sz = self.sz;
        for i in 0..sz.nx {
            f(i, i, 1.0);
        }
        for k in 0..sz.n {
            let r0 = sz.nx + k * sz.nx;
            let jp = &self.jphi[k * sz.nx * sz.nw..(k + 1) * sz.nx * sz.nw];
            for &(i, c) in &self.k.phi_nz {
                f(r0 + i, k * sz.nw + c, -jp[i * sz.nw + c]);
            }
            let next = self.stage_var(k + 1);
            for i in 0..sz.nx {
                f(r0 + i, next + i, 1.0);
            }
        }
        for (b, row) in self.boxes.iter().enumerate() {
            f(self.n_eq + b, row.var, if row.upper { 1.0 } else { -1.0 });
        }
        let r0 = self.n_eq + self.boxes.len();
        let so = self.sig_off();
        let ngm = self.ng_max();
        for k in 0..sz.n {
            let (s0, nr) = (sz.soft_at(k), sz.rows_at(k));
            let g_nz = if k < sz.m { &self.k.g_nz } else { &self.k.g_tail_nz };
            let jg = &self.jg[k * ngm * sz.nw..][..nr * sz.nw];
            for &(j, c) in g_nz {
                f(r0 + s0 + j, k * sz.nw + c, -jg[j * sz.nw + c]);
            }
            for j in 0..nr {
                f(r0 + s0 + j, so + s0 + j, -1.0);
            }
        }
        if let Some((ix, iy, v)) = self.norm {
            // d c / d (vx, vy) = (vx, vy) / V at `self.z`.
            let r0 = self.norm_off();
            for k in 0..sz.n {
                let w = k * sz.nw;
                f(r0 + k, w + ix, self.z[w + ix] / v);
                f(r0 + k, w + iy, self.z[w + iy] / v);
            }
        }
    }

    /// Emits the upper triangle of the convexified Hessian, reading the projected stage blocks
    /// from `blocks` (`N` blocks `nw x nw`, then the terminal `nx x nx`).
    fn p_triplets_from(&self, blocks: &[f64], f: &mut dyn FnMut(usize, usize, f64)) {
        let sz = self.sz;
        let nw = sz.nw;
        for k in 0..sz.n {
            let h = blocks.get(k * nw * nw..(k + 1) * nw * nw);
            for comp in self.stage_proj.components() {
                for (b, &c) in comp.iter().enumerate() {
                    for &r in &comp[..=b] {
                        let v = h.map_or(0.0, |h| h[r * nw + c]);
                        f(k * nw + r, k * nw + c, v);
                    }
                }
            }
        }
        let off = sz.n * nw * nw;
        let h = blocks.get(off..off + sz.nx * sz.nx);
        let x_n = self.stage_var(sz.n);
        for comp in self.term_proj.components() {
            for (b, &c) in comp.iter().enumerate() {
                for &r in &comp[..=b] {
                    let v = h.map_or(0.0, |h| h[r * sz.nx + c]);
                    f(x_n + r, x_n + c, v);
                }
            }
        }
        let so = self.sig_off();
        for j in 0..sz.nsoft() {
            f(so + j, so + j, 2.0 * self.alpha2);
        }
    }

    pub(crate) fn p_triplets(&self, f: &mut dyn FnMut(usize, usize, f64)) {
        self.p_triplets_from(&[], f)
    }

    /// Objective and constraint values `c` (all rows) at `z`, with `x0`.
    pub(crate) fn values(&mut self, z: &[f64], x0: &[f64], c: &mut [f64]) -> f64 {
        let sz = self.sz;
        let mut f = 0.0;
        for i in 0..sz.nx {
            c[i] = z[i] - x0[i];
        }
        let soft0 = self.n_eq + self.boxes.len();
        let so = self.sig_off();
        for k in 0..sz.n {
            let (s0, nr) = (sz.soft_at(k), sz.rows_at(k));
            let out = &mut self.tmp[..sz.nx + nr + 1];
            let w = &z[k * sz.nw..(k + 1) * sz.nw];
            let p = &self.params[k * sz.np..(k + 1) * sz.np];
            self.k.stage(k).values.eval(&Inputs { w, p, ..Default::default() }, out);
            f += out[sz.nx + nr];
            let next = (k + 1) * sz.nw;
            for i in 0..sz.nx {
                c[sz.nx + k * sz.nx + i] = z[next + i] - out[i];
            }
            for j in 0..nr {
                let s = z[so + s0 + j];
                c[soft0 + s0 + j] = -(out[sz.nx + j] + s);
                f += self.alpha2 * s * s;
            }
        }
        let xn = &z[sz.n * sz.nw..sz.n * sz.nw + sz.nx];
        let p = &self.params[sz.n * sz.np..(sz.n + 1) * sz.np];
        let out = &mut self.tmp[..1 + self.k.tgrad_nz.len()];
        self.k.terminal.eval(&Inputs { w: xn, p, ..Default::default() }, out);
        f += out[0];
        for (b, row) in self.boxes.iter().enumerate() {
            c[self.n_eq + b] = if row.upper { z[row.var] - row.bound } else { row.bound - z[row.var] };
        }
        if let Some((ix, iy, v)) = self.norm {
            let r0 = self.norm_off();
            for k in 0..sz.n {
                let (a, b) = (z[k * sz.nw + ix], z[k * sz.nw + iy]);
                c[r0 + k] = (a * a + b * b - v * v) / (2.0 * v);
            }
        }
        f
    }

    /// Gradient of `f` and the Jacobian blocks at `self.z`.
    pub(crate) fn derivatives(&mut self) {
        let start = Instant::now();
        let sz = self.sz;
        let ngm = self.ng_max();
        self.grad.iter_mut().for_each(|g| *g = 0.0);
        for k in 0..sz.n {
            let w = &self.z[k * sz.nw..(k + 1) * sz.nw];
            let p = &self.params[k * sz.np..(k + 1) * sz.np];
            let t = self.k.stage(k);
            let out = &mut self.tmp[..t.jacobians.len()];
            t.jacobians.eval(&Inputs { w, p, ..Default::default() }, out);
            let (ng_, np_) = (t.grad_nz.len(), t.phi_nz.len());
            for (e, &i) in t.grad_nz.iter().enumerate() {
                self.grad[k * sz.nw + i] = out[e];
            }
            let jp = &mut self.jphi[k * sz.nx * sz.nw..(k + 1) * sz.nx * sz.nw];
            for (e, &(r, c)) in t.phi_nz.iter().enumerate() {
                jp[r * sz.nw + c] = out[ng_ + e];
            }
            let jg = &mut self.jg[k * ngm * sz.nw..(k + 1) * ngm * sz.nw];
            for (e, &(r, c)) in t.g_nz.iter().enumerate() {
                jg[r * sz.nw + c] = out[ng_ + np_ + e];
            }
        }
        let x_n = sz.n * sz.nw;
        let p = &self.params[sz.n * sz.np..(sz.n + 1) * sz.np];
        let out = &mut self.tmp[..1 + self.k.tgrad_nz.len()];
        self.k.terminal.eval(&Inputs { w: &self.z[x_n..x_n + sz.nx], p, ..Default::default() }, out);
        for (t, &i) in self.k.tgrad_nz.iter().enumerate() {
            self.grad[x_n + i] = out[1 + t];
        }
        let so = self.sig_off();
        for j in 0..sz.nsoft() {
            self.grad[so + j] = 2.0 * self.alpha2 * self.z[so + j];
        }
        self.eval_time += start.elapsed().as_secs_f64();
        let mut vals = std::mem::take(&mut self.a_vals);
        vals.clear();
        self.a_triplets(&mut |_, _, v| vals.push(v));
        self.a.set(&vals);
        self.a_vals = vals;
    }

    /// The convexified Hessian at `self.z`, `self.y` into `self.p`. Returns the most negative
    /// eigenvalue clipped.
    pub(crate) fn hessian(&mut self) -> f64 {
        let sz = self.sz;
        let nw = sz.nw;
        let mut blocks = std::mem::take(&mut self.hbuf);
        blocks.iter_mut().for_each(|v| *v = 0.0);
        let mut worst = 0.0f64;
        let mut lam_phi = std::mem::take(&mut self.lam_phi);
        let mut lam_g = std::mem::take(&mut self.lam_g);
        let soft0 = self.n_eq + self.boxes.len();
        for k in 0..sz.n {
            for i in 0..sz.nx {
                lam_phi[i] = -self.y[sz.nx + k * sz.nx + i];
            }
            let (s0, nr) = (sz.soft_at(k), sz.rows_at(k));
            for (j, l) in lam_g.iter_mut().enumerate() {
                *l = if j < nr { -self.y[soft0 + s0 + j] } else { 0.0 };
            }
            let w = &self.z[k * nw..(k + 1) * nw];
            let p = &self.params[k * sz.np..(k + 1) * sz.np];
            let t = self.k.stage(k);
            let out = &mut self.tmp[..t.hessian.len()];
            let start = Instant::now();
            t.hessian.eval(&Inputs { w, p, lam_phi: &lam_phi, lam_g: &lam_g[..nr] }, out);
            self.eval_time += start.elapsed().as_secs_f64();
            let h = &mut blocks[k * nw * nw..(k + 1) * nw * nw];
            for (e, &(r, c)) in t.hess_nz.iter().enumerate() {
                h[r * nw + c] = out[e];
                h[c * nw + r] = out[e];
            }
            if let Some((ix, iy, v)) = self.norm {
                // The speed-norm row's curvature `y / V` in vx and vy.
                let y = self.y[self.norm_off() + k] / v;
                h[ix * nw + ix] += y;
                h[iy * nw + iy] += y;
            }
            worst = worst.min(self.stage_proj.project(h));
        }
        self.lam_phi = lam_phi;
        self.lam_g = lam_g;
        let start = Instant::now();
        let x_n = sz.n * nw;
        let p = &self.params[sz.n * sz.np..(sz.n + 1) * sz.np];
        let nt = self.k.terminal_hessian.len();
        let out = &mut self.tmp[..nt];
        self.k.terminal_hessian.eval(&Inputs { w: &self.z[x_n..x_n + sz.nx], p, ..Default::default() }, out);
        let h = &mut blocks[sz.n * nw * nw..];
        for (t, &(r, c)) in self.k.thess_nz.iter().enumerate() {
            h[r * sz.nx + c] = out[t];
            h[c * sz.nx + r] = out[t];
        }
        self.eval_time += start.elapsed().as_secs_f64();
        worst = worst.min(self.term_proj.project(h));
        let mut vals = std::mem::take(&mut self.p_vals);
        vals.clear();
        self.p_triplets_from(&blocks, &mut |_, _, v| vals.push(v));
        self.p.set(&vals);
        self.p_vals = vals;
        self.hbuf = blocks;
        worst
    }
}
