//! The interior-point iteration: evaluation, residuals, Riccati step, line search.

#[cfg(not(feature = "std"))]
use crate::math::Float as _;
use alloc::{vec, vec::Vec};

use super::linalg::{backward_multi, cholesky, cholesky_solve_multi, dot, forward_multi};
use super::structure::Run;
use super::{all_finite, soft_row_weight, Errors, Kkt, MuStrategy, Report, Solver, Status, WarmStep};
use crate::problem::{Ocp, SpeedNorm};

/// The speed-norm row of a stage vector `w`: `(c, vx, vy)` with
/// `c = (V^2 - vx^2 - vy^2) / (2 V)`, which is `>= 0` on the disk `|v| <= V`: close to `V - |v|`
/// near its edge (in m/s, like the box bounds' slacks) and smooth everywhere, unlike `V - |v|`
/// at 0. Its gradient in `(vx, vy)` is `-(vx, vy) / V`, its Hessian `-I / V`.
///
/// The solver keeps the row as IPOPT keeps a nonlinear inequality: `c(w) - tn = 0` with a slack
/// `tn >= 0` under the barrier, so that the fraction to the boundary acts on `tn`, linearly, and
/// the curved row is met to first order by each step (the filter sees `|c - tn|`). Requiring
/// `c > 0` of every trial point instead traps the iterates on the disk's edge: a step along the
/// edge leaves the disk at second order, and the fraction to the boundary cuts it to nothing.
#[inline(always)]
pub(super) fn speed_slack(sn: SpeedNorm, w: &[f64]) -> (f64, f64, f64) {
    let (a, b) = (w[sn.vx], w[sn.vy]);
    ((sn.max * sn.max - a * a - b * b) / (2.0 * sn.max), a, b)
}

/// Scales `(vx, vy)` of `w` towards 0 onto the radius `V (1 - push)` where it lies beyond it, so
/// that the point is strictly inside the disk (and stays inside its box bounds, which contain 0).
pub(super) fn push_into_disk(sn: SpeedNorm, w: &mut [f64], push: f64) {
    // (`push` is a validated setting in (0, 0.5); the comparisons also absorb a NaN.)
    let push = if push > 1e-8 { push } else { 1e-8 };
    let push = if push < 0.5 { push } else { 0.5 };
    let rmax = sn.max * (1.0 - push);
    let (a, b) = (w[sn.vx], w[sn.vy]);
    let r = (a * a + b * b).sqrt();
    if r > rmax {
        let f = rmax / r;
        w[sn.vx] = a * f;
        w[sn.vy] = b * f;
    }
}

/// `x` limited to `[lo, hi]` without `f64::clamp`'s panic when `lo > hi` or a bound is NaN
/// (possible after rounding with hostile inputs): two comparisons (one `maxsd`, one `minsd`),
/// which never panic; a NaN bound then surfaces in the next iteration's finiteness check as a
/// `NumericalError` status.
#[inline(always)]
fn clamp_no_panic(x: f64, lo: f64, hi: f64) -> f64 {
    let y = if x > lo { x } else { lo };
    if y < hi {
        y
    } else {
        hi
    }
}

/// `max(m, x)` as one comparison, for the residual maxima (a NaN `x` is not taken: the callers
/// detect NaN separately).
#[inline(always)]
fn fmax(m: f64, x: f64) -> f64 {
    if x > m {
        x
    } else {
        m
    }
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

/// Evaluates `$body` with `$shape` bound to the shape `($m, $nl)` of a run: a [`Fixed`] shape for
/// the common ones (the loops unroll, the bounds checks go): 1 state with a velocity control
/// (and its slack), a planar base with 2 or 3 controls (and 3 slacks); [`Dyn`] otherwise.
macro_rules! with_shape {
    ($m:expr, $nl:expr, |$shape:ident| $body:expr) => {
        match ($m, $nl) {
            (1, 2) => {
                let $shape = Fixed::<1, 2>;
                $body
            }
            (1, 3) => {
                let $shape = Fixed::<1, 3>;
                $body
            }
            (3, 5) => {
                let $shape = Fixed::<3, 5>;
                $body
            }
            (3, 6) => {
                let $shape = Fixed::<3, 6>;
                $body
            }
            (3, 8) => {
                let $shape = Fixed::<3, 8>;
                $body
            }
            (3, 9) => {
                let $shape = Fixed::<3, 9>;
                $body
            }
            (m, nl) => {
                let $shape = Dyn { m, nl };
                $body
            }
        }
    };
}

/// The sizes of a component: compile-time for the common shapes ([`Fixed`]), run-time otherwise
/// ([`Dyn`]); the backward step is written once, over this trait.
trait Shape: Copy {
    /// States.
    fn m(self) -> usize;
    /// States plus inputs.
    fn nl(self) -> usize;
    /// Whether the step walks the structural nonzero lists of the dynamics and soft-row
    /// Jacobians (a large run-time shape, whose blocks are mostly zero) instead of the dense
    /// blocks (a small compile-time shape, whose unrolled dense loops are faster).
    fn sparse(self) -> bool;
    /// Runs `f` with the scratch blocks of one component step: local arrays for a shape known
    /// at compile time (small enough to live in registers, so a step's intermediate blocks
    /// never go through memory), the workspace's for a run-time shape.
    fn with_blocks<R>(self, ws: &mut Scratch, f: impl FnOnce(Blocks<'_>) -> R) -> R;
}

/// The scratch blocks of one component step, in the component's local order: `z` (`nl x nl`),
/// `gz` (`nl`), `t` (`m x nl`), `cv` and `tv` (`m`), `lq` and `rhs` (at least `r x r` and
/// `r x (m + 1)`), `w` (`nl`); for the sparse path (run-time shapes only) `gu`, `gv` (a soft-row
/// group's `cols x rows`) and `ge` (its rows).
pub(super) struct Blocks<'a> {
    z: &'a mut [f64],
    gz: &'a mut [f64],
    t: &'a mut [f64],
    cv: &'a mut [f64],
    tv: &'a mut [f64],
    lq: &'a mut [f64],
    rhs: &'a mut [f64],
    w: &'a mut [f64],
    gu: &'a mut [f64],
    gv: &'a mut [f64],
    ge: &'a mut [f64],
}

/// The workspace's scratch blocks, sized for the largest component (used by run-time shapes).
#[derive(Debug, Clone)]
pub(super) struct Scratch {
    z: Vec<f64>,
    gz: Vec<f64>,
    t: Vec<f64>,
    cv: Vec<f64>,
    tv: Vec<f64>,
    lq: Vec<f64>,
    rhs: Vec<f64>,
    w: Vec<f64>,
    gu: Vec<f64>,
    gv: Vec<f64>,
    ge: Vec<f64>,
}

impl Scratch {
    /// Blocks for components of up to `ml` variables and soft-row groups of up to `group`
    /// entries (`cols x rows`) and `group_rows` rows.
    pub(super) fn new(ml: usize, group: usize, group_rows: usize) -> Self {
        let ml = ml.max(1);
        Scratch {
            z: vec![0.0; ml * ml],
            gz: vec![0.0; ml],
            t: vec![0.0; ml * ml],
            cv: vec![0.0; ml],
            tv: vec![0.0; ml],
            lq: vec![0.0; ml * ml],
            rhs: vec![0.0; ml * (ml + 1)],
            w: vec![0.0; ml],
            gu: vec![0.0; group],
            gv: vec![0.0; group],
            ge: vec![0.0; group_rows],
        }
    }

    /// Heap bytes held.
    pub(super) fn heap_bytes(&self) -> usize {
        [
            &self.z, &self.gz, &self.t, &self.cv, &self.tv, &self.lq, &self.rhs, &self.w, &self.gu, &self.gv,
            &self.ge,
        ]
        .iter()
        .map(|v| super::bytes(v))
        .sum()
    }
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
    #[inline(always)]
    fn sparse(self) -> bool {
        false
    }
    #[inline(always)]
    fn with_blocks<R>(self, _ws: &mut Scratch, f: impl FnOnce(Blocks<'_>) -> R) -> R {
        // (r x r and r x (m + 1) fit in L x L: r <= L and (L - M)(M + 1) <= L L.)
        let mut z = [[0.0f64; L]; L];
        let mut gz = [0.0f64; L];
        let mut t = [[0.0f64; L]; M];
        let (mut cv, mut tv) = ([0.0f64; M], [0.0f64; M]);
        let mut lq = [[0.0f64; L]; L];
        let mut rhs = [[0.0f64; L]; L];
        let mut w = [0.0f64; L];
        f(Blocks {
            z: z.as_flattened_mut(),
            gz: &mut gz,
            t: t.as_flattened_mut(),
            cv: &mut cv,
            tv: &mut tv,
            lq: lq.as_flattened_mut(),
            rhs: rhs.as_flattened_mut(),
            w: &mut w,
            gu: &mut [],
            gv: &mut [],
            ge: &mut [],
        })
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
    #[inline(always)]
    fn sparse(self) -> bool {
        true
    }
    #[inline(always)]
    fn with_blocks<R>(self, ws: &mut Scratch, f: impl FnOnce(Blocks<'_>) -> R) -> R {
        f(Blocks {
            z: &mut ws.z,
            gz: &mut ws.gz,
            t: &mut ws.t,
            cv: &mut ws.cv,
            tv: &mut ws.tv,
            lq: &mut ws.lq,
            rhs: &mut ws.rhs,
            w: &mut ws.w,
            gu: &mut ws.gu,
            gv: &mut ws.gv,
            ge: &mut ws.ge,
        })
    }
}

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

/// `sum ln(x_i)` over the barrier slacks with one logarithm in all instead of one per slack: the
/// slacks are multiplied four at a time (each in `[1e-75, 1e75]`, so a product of four is a
/// normal number), each product split into its binary exponent, summed exactly, and its mantissa
/// in `[0.5, 1)`, multiplied up and renormalized every 64 products so it cannot underflow. Each
/// multiplication adds at most one rounding to the product, i.e. `eps` to the logarithm, so
/// `count + |sum|` (in units of `eps`) bounds the rounding error: the magnitude the line search's
/// comparisons allow for. A slack outside the range (or zero, negative, non-finite) makes
/// [`LnSum::finish`] return `None`, and the caller sums the logarithms one by one.
#[derive(Debug, Clone, Copy)]
struct LnSum {
    mant: f64,
    expo: i64,
    count: u32,
    ok: bool,
}

impl Default for LnSum {
    fn default() -> Self {
        LnSum { mant: 1.0, expo: 0, count: 0, ok: true }
    }
}

impl LnSum {
    /// `v = f 2^e` with `f` in `[0.5, 1)`, for a positive normal `v`.
    #[inline(always)]
    fn split(v: f64) -> (f64, i64) {
        let bits = v.to_bits();
        let e = ((bits >> 52) & 0x7ff) as i64 - 1022;
        (f64::from_bits((bits & 0x800f_ffff_ffff_ffff) | (1022u64 << 52)), e)
    }

    #[inline(always)]
    fn in_range(x: f64) -> bool {
        (1e-75..=1e75).contains(&x)
    }

    /// Adds `ln a + ln b + ln c + ln d`.
    #[inline(always)]
    fn push4(&mut self, a: f64, b: f64, c: f64, d: f64) {
        let ok = Self::in_range(a) & Self::in_range(b) & Self::in_range(c) & Self::in_range(d);
        self.ok &= ok;
        let p = if ok { (a * b) * (c * d) } else { 1.0 };
        let (f, e) = Self::split(p);
        self.mant *= f;
        self.expo += e;
        self.count += 1;
        if self.count % 64 == 0 {
            let (f, e) = Self::split(self.mant);
            self.mant = f;
            self.expo += e;
        }
    }

    /// `(sum ln x, magnitude)`, or `None` when a slack was out of range.
    fn finish(&self) -> Option<(f64, f64)> {
        if !self.ok {
            return None;
        }
        let sum = self.mant.ln() + self.expo as f64 * core::f64::consts::LN_2;
        Some((sum, 4.0 * self.count as f64 + sum.abs()))
    }
}

/// The parts of the line search's merit values of one iterate that do not depend on `mu`, so
/// that an accepted trial's parts serve the next iteration at any `mu`.
#[derive(Debug, Clone, Copy, Default)]
struct Merit {
    /// The objective `J`.
    objective: f64,
    /// `sum ln(slack)` over every barrier term, and the magnitude that bounds its rounding error
    /// in units of `eps` (see [`LnSum`]).
    ln_sum: f64,
    ln_abs: f64,
    /// `sum |cost terms|`, the scale of the objective's rounding errors.
    magnitude: f64,
    /// `theta = ||c||_1` and `sum` of the magnitudes of its terms.
    theta: f64,
    theta_magnitude: f64,
}

impl Merit {
    /// `(phi_mu, theta, magnitude of phi_mu, magnitude of theta)`.
    fn at(&self, mu: f64) -> (f64, f64, f64, f64) {
        (
            self.objective - mu * self.ln_sum,
            self.theta,
            self.magnitude + mu * self.ln_abs,
            self.theta_magnitude,
        )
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
            let phi = &mut self.phi[k * nx..(k + 1) * nx];
            let c = if k < P::M {
                P::stage_values(w, pk, phi, &mut self.g[k * ng..(k + 1) * ng])
            } else {
                P::stage_values_no_soft(w, pk, phi)
            };
            let c = c * self.scale;
            self.cost[k] = c;
            j += c;
        }
        let cn = self.scale * P::terminal_value(&it.v[n * nw..n * nw + nx], &self.p[n * np..(n + 1) * np]);
        self.cost[n] = cn;
        j += cn;
        let a2 = self.a2();
        for s in &it.sigma {
            j += a2 * s * s;
        }
        j
    }

    /// The soft rows' penalty weight `alpha2` of the scaled objective.
    #[inline(always)]
    pub(super) fn a2(&self) -> f64 {
        self.soft_weight * self.scale
    }

    /// IPOPT's gradient-based objective scaling, at the start point of a solve (its values and
    /// first derivatives evaluated with the scale 1, `objective` its objective): the scale
    /// `s_f = min(1, scaling_max_gradient / ||grad f||_inf)` over every free variable (the soft
    /// rows' penalty included). The objective, the gradient and the multipliers brought by the
    /// warm start (those of the previous solution, in the units of its own scale, or a guess's
    /// dynamics multipliers, unscaled) are put in the scaled problem's units. Returns the
    /// scaled objective.
    pub(super) fn set_scale(&mut self, objective: f64) -> f64 {
        let nx = P::NX;
        let a2 = self.a2();
        let mut gmax = self.grad[nx..].iter().fold(0.0f64, |m, g| fmax(m, g.abs()));
        for sg in &self.it.sigma {
            gmax = fmax(gmax, (2.0 * a2 * sg).abs());
        }
        let sf = if gmax > self.settings.scaling_max_gradient {
            self.settings.scaling_max_gradient / gmax
        } else {
            1.0
        };
        self.scale = sf;
        // The multipliers' conversion factor: from the units they came in to the new scale's.
        let f = sf / self.start_scale;
        if f != 1.0 && f.is_finite() {
            let it = &mut self.it;
            for v in it.lam.iter_mut() {
                *v *= f;
            }
            if self.start_duals {
                for v in
                    it.y.iter_mut()
                        .chain(it.zt.iter_mut())
                        .chain(it.zl.iter_mut())
                        .chain(it.zu.iter_mut())
                        .chain(it.zn.iter_mut())
                        .chain(it.yn.iter_mut())
                {
                    *v *= f;
                }
            }
        }
        if sf == 1.0 {
            return objective;
        }
        for c in &mut self.cost {
            *c *= sf;
        }
        for g in &mut self.grad {
            *g *= sf;
        }
        objective * sf
    }

    /// First derivatives at `self.it`: the gradient, and the Jacobians packed per component.
    fn eval_jacobians(&mut self) {
        let (n, nw, nx, np) = (P::N, P::NW, P::NX, P::NP);
        let (jl, gl) = (self.structure.j_len, self.structure.g_len);
        for k in 0..n {
            let w = &self.it.v[k * nw..(k + 1) * nw];
            let pk = &self.p[k * np..(k + 1) * np];
            let grad = &mut self.grad[k * nw..(k + 1) * nw];
            if k < P::M {
                P::stage_jacobians(w, pk, grad, &mut self.jphi_dense, &mut self.jg_dense);
            } else {
                P::stage_jacobians_no_soft(w, pk, grad, &mut self.jphi_dense);
            }
            let jc = &mut self.jc[k * jl..(k + 1) * jl];
            for &(dst, src) in &self.structure.jac_gather {
                jc[dst] = self.jphi_dense[src];
            }
            if k < P::M {
                let gc = &mut self.gc[k * gl..(k + 1) * gl];
                for &(dst, src) in &self.structure.g_gather {
                    gc[dst] = self.jg_dense[src];
                }
            }
        }
        P::terminal_gradient(
            &self.it.v[n * nw..n * nw + nx],
            &self.p[n * np..(n + 1) * np],
            &mut self.grad[n * nw..n * nw + nx],
        );
        if self.scale != 1.0 {
            let sf = self.scale;
            for g in &mut self.grad {
                *g *= sf;
            }
        }
    }

    /// Hessians of the Lagrangian at `self.it` (`lam_phi = lam_k`, `lam_g = -y`), packed per
    /// component.
    fn eval_hessians(&mut self) {
        let (n, nw, nx, np, ng) = (P::N, P::NW, P::NX, P::NP, P::NG);
        let hl = self.structure.h_len;
        for k in 0..n {
            let w = &self.it.v[k * nw..(k + 1) * nw];
            let pk = &self.p[k * np..(k + 1) * np];
            // The scaled Lagrangian `s_f f + lam' phi - y' g` is `s_f` times the unscaled
            // kernels' Lagrangian at the multipliers divided by `s_f`.
            let sf = self.scale;
            let lam = if sf == 1.0 {
                &self.it.lam[k * nx..(k + 1) * nx]
            } else {
                for (d, l) in self.lam_unscaled.iter_mut().zip(&self.it.lam[k * nx..(k + 1) * nx]) {
                    *d = l / sf;
                }
                &self.lam_unscaled[..]
            };
            // Stages without soft rows use their own kernel and dense buffer: it writes fewer
            // entries, and the entries outside its smaller pattern are never written (zero).
            let (dense, gather) = if k < P::M {
                let lg = &mut self.trial_g;
                for j in 0..ng {
                    lg[j] = -self.it.y[k * ng + j] / sf;
                }
                P::stage_hessian(w, pk, lam, lg, &mut self.hess_dense);
                (&self.hess_dense, &self.structure.hess_gather)
            } else {
                P::stage_hessian_no_soft(w, pk, lam, &mut self.hess_dense_no_soft);
                (&self.hess_dense_no_soft, &self.structure.hess_gather_no_soft)
            };
            let hc = &mut self.hc[k * hl..(k + 1) * hl];
            if sf == 1.0 {
                for &(dst, src) in gather {
                    hc[dst] = dense[src];
                }
            } else {
                for &(dst, src) in gather {
                    hc[dst] = sf * dense[src];
                }
            }
        }
        P::terminal_hessian(
            &self.it.v[n * nw..n * nw + nx],
            &self.p[n * np..(n + 1) * np],
            &mut self.hterm_dense,
        );
        let sf = self.scale;
        for &(dst, src) in &self.structure.term_gather {
            self.hterm[dst] = sf * self.hterm_dense[src];
        }
    }

    /// Barrier weight of every variable at `self.it` into `bsig`, and the inverse slacks to the
    /// bounds into `inv_sl`/`inv_su`. One pass without a branch over the bounded variables: where
    /// one side's bound is infinite its slack is infinite, its inverse zero and its multiplier
    /// zero, so it adds nothing. The weight does not depend on the barrier parameter: one
    /// factorization serves every right-hand side of the iteration.
    fn barrier_terms(&mut self) {
        for &(a, b) in &self.spans {
            let (v, lo, hi) = (&self.it.v[a..b], &self.lo[a..b], &self.hi[a..b]);
            let (zl, zu) = (&self.it.zl[a..b], &self.it.zu[a..b]);
            let (il, iu) = (&mut self.inv_sl[a..b], &mut self.inv_su[a..b]);
            let bs = &mut self.bsig[a..b];
            let len = b - a;
            if !self.inv_current {
                // (The step's update leaves them current for the next iteration.)
                for i in 0..len {
                    il[i] = 1.0 / (v[i] - lo[i]);
                    iu[i] = 1.0 / (hi[i] - v[i]);
                }
            }
            for i in 0..len {
                bs[i] = zl[i] * il[i] + zu[i] * iu[i];
            }
        }
        self.inv_current = true;
        // The speed-norm rows, condensed: `yn (-Hess c) + (zn / tn) grad c grad c'`, i.e.
        // `(yn / V) I + zn / (tn V^2) v v'` in `(vx, vy)`.
        if let Some(sn) = Self::SPEED {
            let (nw, vinv) = (P::NW, 1.0 / sn.max);
            for k in 0..P::N {
                let (_, a, b) = speed_slack(sn, &self.it.v[k * nw..(k + 1) * nw]);
                let (y, d) = (self.it.yn[k] * vinv, self.it.zn[k] / self.it.tn[k] * vinv * vinv);
                let h = &mut self.nhess[3 * k..3 * k + 3];
                h[0] = y + d * a * a;
                h[1] = d * a * b;
                h[2] = y + d * b * b;
            }
        }
    }

    /// The barrier gradient `tgt_hi / s_u - tgt_lo / s_l` of every bounded variable into
    /// `bgrad` (with every target `mu`: the gradient of `-mu sum ln s`), after `barrier_terms`.
    fn barrier_gradient(&mut self) {
        for &(a, b) in &self.spans {
            let (il, iu) = (&self.inv_sl[a..b], &self.inv_su[a..b]);
            let (tl, tu) = (&self.tgt_lo[a..b], &self.tgt_hi[a..b]);
            let bg = &mut self.bgrad[a..b];
            for i in 0..b - a {
                bg[i] = tu[i] * iu[i] - tl[i] * il[i];
            }
        }
        // The speed-norm rows: `-grad c (tgt / tn - (zn / tn) (c - tn))`, with `-grad c = v / V`,
        // on top of the box bounds' part (zero for an unbounded side: its inverse slack is zero).
        if let Some(sn) = Self::SPEED {
            let nw = P::NW;
            for k in 0..P::N {
                let (c, a, b) = speed_slack(sn, &self.it.v[k * nw..(k + 1) * nw]);
                let (t, z) = (self.it.tn[k], self.it.zn[k]);
                let g = (self.tgt_n[k] / t - z / t * (c - t)) / sn.max;
                for (i, v) in [(k * nw + sn.vx, a), (k * nw + sn.vy, b)] {
                    self.bgrad[i] = self.tgt_hi[i] * self.inv_su[i] - self.tgt_lo[i] * self.inv_sl[i] + g * v;
                }
            }
        }
    }

    /// The average complementarity `s z` over every bound pair and soft-row pair of `self.it`.
    fn avg_complementarity(&self) -> f64 {
        let (mut sum, mut count) = (0.0, 0usize);
        for &(a, b) in &self.spans {
            for i in a..b {
                if self.has_lo[i] {
                    sum += self.it.zl[i] * (self.it.v[i] - self.lo[i]);
                    count += 1;
                }
                if self.has_hi[i] {
                    sum += self.it.zu[i] * (self.hi[i] - self.it.v[i]);
                    count += 1;
                }
            }
        }
        for (t, z) in self.it.t.iter().zip(&self.it.zt) {
            sum += t * z;
            count += 1;
        }
        for (t, z) in self.it.tn.iter().zip(&self.it.zn) {
            sum += t * z;
            count += 1;
        }
        sum / count.max(1) as f64
    }

    /// `(average complementarity of self.it, the same after the step in dv/dz.. with primal
    /// and dual step sizes ap, ad)`: Mehrotra's probe of how far the affine step gets.
    fn affine_complementarity(&self, ap: f64, ad: f64) -> (f64, f64) {
        let (mut now, mut then, mut count) = (0.0, 0.0, 0usize);
        let it = &self.it;
        for &(a, b) in &self.spans {
            for i in a..b {
                if self.has_lo[i] {
                    let (sl, zl) = (it.v[i] - self.lo[i], it.zl[i]);
                    now += sl * zl;
                    then += (sl + ap * self.dv[i]) * (zl + ad * self.dzl[i]);
                    count += 1;
                }
                if self.has_hi[i] {
                    let (su, zu) = (self.hi[i] - it.v[i], it.zu[i]);
                    now += su * zu;
                    then += (su - ap * self.dv[i]) * (zu + ad * self.dzu[i]);
                    count += 1;
                }
            }
        }
        for r in 0..Self::NSOFT {
            let (t, z) = (it.t[r], it.zt[r]);
            now += t * z;
            then += (t + ap * self.dt[r]) * (z + ad * self.dzt[r]);
            count += 1;
        }
        for k in 0..Self::NNORM {
            let (t, z) = (it.tn[k], it.zn[k]);
            now += t * z;
            then += (t + ap * self.dtn[k]) * (z + ad * self.dzn[k]);
            count += 1;
        }
        let c = count.max(1) as f64;
        (now / c, then / c)
    }

    /// Mehrotra's corrector targets `mu - ds_aff dz_aff` from the affine step in `dv`/`dz..`
    /// (`ds = dv` for a lower bound, `-dv` for an upper one, `dt` for a soft row).
    fn corrector_targets(&mut self, mu: f64) {
        for &(a, b) in &self.spans {
            for i in a..b {
                self.tgt_lo[i] = mu - self.dv[i] * self.dzl[i];
                self.tgt_hi[i] = mu + self.dv[i] * self.dzu[i];
            }
        }
        for r in 0..Self::NSOFT {
            self.tgt_t[r] = mu - self.dt[r] * self.dzt[r];
        }
        for k in 0..Self::NNORM {
            self.tgt_n[k] = mu - self.dtn[k] * self.dzn[k];
        }
    }

    /// Every complementarity target `mu` (a plain barrier step).
    fn fill_targets(&mut self, mu: f64) {
        self.tgt_lo.fill(mu);
        self.tgt_hi.fill(mu);
        self.tgt_t.fill(mu);
        self.tgt_n.fill(mu);
    }

    /// The complementarity of `self.it` over the soft-row slacks and the bounds:
    /// `(max |z s|, max |z s - mu|, sum |z|)`.
    fn complementarity(&self, mu: f64) -> (f64, f64, f64) {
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
    fn evaluation_finite(&self, objective: f64, err: &Errors) -> bool {
        objective.is_finite()
            && err.kkt.primal.is_finite()
            && err.kkt.dual.is_finite()
            && err.kkt.complementarity.is_finite()
            && all_finite(&self.phi)
            && all_finite(&self.g)
            && self.it.is_finite()
    }

    /// KKT residuals at `self.it` (values and Jacobians evaluated) for barrier parameter `mu`.
    fn errors(&mut self, mu: f64) -> Errors {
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
    #[inline(always)]
    fn run_stationarity<S: Shape>(&mut self, k: usize, run: Run, shape: S) {
        let (nx, ng) = (P::NX, P::NG);
        let st = &self.structure;
        let (m, nl) = (shape.m(), shape.nl());
        let cnt = run.count;
        let jc = &self.jc[k * st.j_len + run.j_off..][..cnt * m * nl];
        let vars_all = &st.vars[run.v_off..][..cnt * nl];
        let lam = &self.it.lam[k * nx..(k + 1) * nx];
        let res = &mut self.res[..P::NW];
        let (gc, y_all) = (&self.gc, &self.it.y);
        shape.with_blocks(&mut self.scratch, |b| {
            let acc = &mut b.w[..nl];
            for s in 0..cnt {
                let vars = &vars_all[s * nl..(s + 1) * nl];
                let blk = &jc[s * m * nl..(s + 1) * m * nl];
                acc.fill(0.0);
                for e in 0..m {
                    let l = lam[vars[e]];
                    for b in 0..nl {
                        acc[b] += blk[e * nl + b] * l;
                    }
                }
                if k < P::M {
                    let c = &st.components[run.first + s];
                    let g0 = k * st.g_len + c.g_off;
                    let gb = &gc[g0..g0 + c.rows.len() * nl];
                    for (row, &j) in gb.chunks_exact(nl).zip(&c.rows) {
                        let y = y_all[k * ng + j];
                        for (a, r) in acc.iter_mut().zip(row) {
                            *a -= r * y;
                        }
                    }
                }
                for b in 0..nl {
                    res[vars[b]] += acc[b];
                }
            }
        });
    }

    /// Multipliers for a restoration's point, whose values and Jacobians are evaluated (at the
    /// scale chosen there) and whose bound multipliers are centred on `mu`: the dynamics
    /// multipliers from stationarity in the states, backward from `x_N` (the costate
    /// recursion, exact in the states), and the bound multipliers of every other variable from
    /// its stationarity row `r = dL/dw_i` without them, `z_l = mu / s_l + max(r, 0)` and
    /// `z_u = mu / s_u + max(-r, 0)`. A centred point's multipliers know nothing of the
    /// objective: where its gradient pushes a variable into a bound (a target kilometres away,
    /// the dynamics slack that would close the distance), the barrier's curvature `z / s` of
    /// the centred multiplier is far too small, and each Newton step overshoots that bound by
    /// orders of magnitude, so that the fraction to the boundary cuts it to nothing.
    fn estimate_multipliers(&mut self, mu: f64) {
        let (n, nw, nx) = (P::N, P::NW, P::NX);
        let base = n * nw;
        for i in 0..nx {
            let j = base + i;
            self.it.lam[(n - 1) * nx + i] = self.grad[j] - self.it.zl[j] + self.it.zu[j];
        }
        for k in (0..n).rev() {
            let base = k * nw;
            for i in 0..nw {
                let j = base + i;
                self.res[i] =
                    if i < nx { self.grad[j] - self.it.zl[j] + self.it.zu[j] } else { self.grad[j] };
            }
            for ri in 0..self.structure.runs.len() {
                let run = self.structure.runs[ri];
                with_shape!(run.m, run.nl, |shape| self.run_stationarity(k, run, shape));
            }
            if k > 0 {
                self.it.lam[(k - 1) * nx..k * nx].copy_from_slice(&self.res[..nx]);
            }
            if let Some(sn) = Self::SPEED {
                // The speed-norm multipliers as the bounds' below: centred on the slack, plus what
                // the stationarity rows of vx and vy push outwards along v (`-r . v / |v|`, taken
                // by the row's gradient `v / V`); its term then leaves the rows for the box bounds.
                let (_, a, b) = speed_slack(sn, &self.it.v[base..base + nw]);
                let r = (a * a + b * b).sqrt();
                let out = if r > 0.0 { -(self.res[sn.vx] * a + self.res[sn.vy] * b) / r } else { 0.0 };
                let z = mu / self.it.tn[k] + if out > 0.0 && r > 0.0 { out * sn.max / r } else { 0.0 };
                self.it.zn[k] = z;
                self.it.yn[k] = z;
                self.res[sn.vx] += z / sn.max * a;
                self.res[sn.vy] += z / sn.max * b;
            }
            for i in nx..nw {
                let j = base + i;
                let r = self.res[i];
                let v = self.it.v[j];
                if self.has_lo[j] {
                    self.it.zl[j] = mu / (v - self.lo[j]) + r.max(0.0);
                }
                if self.has_hi[j] {
                    self.it.zu[j] = mu / (self.hi[j] - v) + (-r).max(0.0);
                }
            }
        }
        self.inv_current = false;
    }

    /// Backward Riccati pass with regularization `delta`, component by component (see
    /// [`super::structure`]); `false` when a stage's reduced Hessian is not positive definite.
    /// Needs the packed Jacobians and Hessians and the barrier terms of `self.it`.
    fn riccati_backward(&mut self, delta: f64) -> bool {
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
    fn run_backward<S: Shape>(&mut self, k: usize, run: Run, delta: f64, shape: S) -> bool {
        let (nw, nx, ng) = (P::NW, P::NX, P::NG);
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
                if k < P::M && shape.sparse() {
                    // Z += J' D J, gz += J' e, one group of rows with one pattern at a time:
                    // gather the group's columns (u = D J, v = J, transposed), then each entry
                    // of Z is one dot product over the group's rows.
                    let g0 = k * st.g_len + c.g_off;
                    let blk = &gc[g0..g0 + c.rows.len() * nl];
                    for grp in &c.g_groups {
                        let cols = &c.g_group_cols[grp.cols.clone()];
                        let rows = &c.g_group_rows[grp.rows.clone()];
                        let nr = rows.len();
                        let (u, v) = (&mut b.gu[..cols.len() * nr], &mut b.gv[..cols.len() * nr]);
                        let ev = &mut b.ge[..nr];
                        for (ir, &ri) in rows.iter().enumerate() {
                            let row = &blk[ri * nl..(ri + 1) * nl];
                            let rr = k * ng + c.rows[ri];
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
                } else if k < P::M {
                    let g0 = k * st.g_len + c.g_off;
                    let blk = &gc[g0..g0 + c.rows.len() * nl];
                    for (row, &j) in blk.chunks_exact(nl).zip(&c.rows) {
                        let row = &row[..nl];
                        let rr = k * ng + j;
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
                costate_rhs(vars, phi, xnext, pm, pv_next, cv, tv);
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
                // Factor Z_qq; K = -Z_qq^-1 Z_qx (r x m), kv = -Z_qq^-1 z_q.
                for a in 0..r {
                    for b in 0..=a {
                        lq[a * r + b] = z[(m + a) * nl + m + b];
                    }
                }
                if !cholesky(lq, r) {
                    return false;
                }
                lm_all[s * r * r..(s + 1) * r * r].copy_from_slice(lq);
                // One sweep for all m + 1 right-hand sides [-Z_qx | -z_q] (r x (m + 1)).
                for a in 0..r {
                    for e in 0..m {
                        rhs[a * (m + 1) + e] = -z[(m + a) * nl + e];
                    }
                    rhs[a * (m + 1) + m] = -gz[m + a];
                }
                if shape.sparse() {
                    // In halves: Y = L^-1 [-Z_qx | -z_q] first, then P_k = Z_xx - Y_x' Y_x and
                    // p_k = z_x - Y_x' y_q (the same as below, by Z_qq = L L'), as contiguous
                    // rank-one updates of P's lower triangle, then K and kv from L' X = Y.
                    forward_multi(lq, r, rhs, m + 1);
                    if k > 0 {
                        let pk = &mut pcur[s * m * m..(s + 1) * m * m];
                        for a in 0..m {
                            pk[a * m..a * m + a + 1].copy_from_slice(&z[a * nl..a * nl + a + 1]);
                        }
                        cv.copy_from_slice(&gz[..m]);
                        for ye in rhs.chunks_exact(m + 1) {
                            let yq = ye[m];
                            for a in 0..m {
                                let ya = ye[a];
                                cv[a] -= ya * yq;
                                for (p, yb) in pk[a * m..a * m + a + 1].iter_mut().zip(&ye[..a + 1]) {
                                    *p -= ya * yb;
                                }
                            }
                        }
                        for a in 0..m {
                            for b in 0..a {
                                pk[b * m + a] = pk[a * m + b];
                            }
                            pv_cur[vars[a]] = cv[a];
                        }
                    }
                    backward_multi(lq, r, rhs, m + 1);
                } else {
                    cholesky_solve_multi(lq, r, rhs, m + 1);
                }
                let km = &mut km_all[s * r * m..(s + 1) * r * m];
                let kv = &mut kv_all[s * r..(s + 1) * r];
                for a in 0..r {
                    km[a * m..(a + 1) * m].copy_from_slice(&rhs[a * (m + 1)..a * (m + 1) + m]);
                    kv[a] = rhs[a * (m + 1) + m];
                }
                if k > 0 && !shape.sparse() {
                    // P_k = Z_xx + Z_qx' K, p_k = z_x + Z_qx' kv.
                    let pk = &mut pcur[s * m * m..(s + 1) * m * m];
                    for a in 0..m {
                        for b in 0..m {
                            let mut acc = z[a.max(b) * nl + a.min(b)];
                            for e in 0..r {
                                acc += z[(m + e) * nl + a] * km[e * m + b];
                            }
                            pk[a * m + b] = acc;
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
                        let mut acc = gz[a];
                        for e in 0..r {
                            acc += z[(m + e) * nl + a] * kv[e];
                        }
                        pv_cur[vars[a]] = acc;
                    }
                }
            }
            true
        })
    }

    /// The backward pass's vectors alone, for new complementarity targets (`bgrad` and
    /// `tgt_t` set), with the factorization of the last [`Solver::riccati_backward`]: the
    /// stored Cholesky factors and gains, `kv = -Z_qq^-1 z_q` and `p_k = z_x + K' z_q`. This is
    /// the second solve of Mehrotra's predictor-corrector step: no Hessian is assembled or
    /// factored again.
    fn riccati_backward_vectors(&mut self) {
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
    fn run_backward_vec<S: Shape>(&mut self, k: usize, run: Run, shape: S) {
        let (nw, nx, ng) = (P::NW, P::NX, P::NG);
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
                if k < P::M {
                    let c = &st.components[run.first + s];
                    let g0 = k * st.g_len + c.g_off;
                    let blk = &gc[g0..g0 + c.rows.len() * nl];
                    for (row, &j) in blk.chunks_exact(nl).zip(&c.rows) {
                        let rr = k * ng + j;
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
    fn riccati_forward(&mut self, tau: f64, x0_step: bool) -> (f64, f64) {
        let (n, nw, nx, ng) = (P::N, P::NW, P::NX, P::NG);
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
            self.jdw[..ng].fill(0.0);
            for ri in 0..self.structure.runs.len() {
                let run = self.structure.runs[ri];
                with_shape!(run.m, run.nl, |shape| self.run_forward(k, run, shape));
            }
            core::mem::swap(&mut self.dx, &mut self.dxn);
            // Soft rows of stage k.
            if k < P::M {
                for j in 0..ng {
                    let r = k * ng + j;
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
    fn run_forward<S: Shape>(&mut self, k: usize, run: Run, shape: S) {
        let (nw, nx) = (P::NW, P::NX);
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
                if k < P::M && shape.sparse() {
                    let g0 = k * st.g_len + c.g_off;
                    let blk = &gc[g0..g0 + c.rows.len() * nl];
                    for grp in &c.g_groups {
                        let cols = &c.g_group_cols[grp.cols.clone()];
                        for &ri in &c.g_group_rows[grp.rows.clone()] {
                            let row = &blk[ri * nl..(ri + 1) * nl];
                            let mut acc = 0.0;
                            for &a in cols {
                                acc += row[a] * dwl[a];
                            }
                            jdw[c.rows[ri]] = acc;
                        }
                    }
                } else if k < P::M {
                    let g0 = k * st.g_len + c.g_off;
                    let blk = &gc[g0..g0 + c.rows.len() * nl];
                    for (row, &j) in blk.chunks_exact(nl).zip(&c.rows) {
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

    /// The merit parts of `self.trial` (its values evaluated into cost/phi/g).
    fn merit_trial(&mut self) -> Merit {
        let j = self.eval_values(true);
        self.merit(j, true)
    }

    /// The merit parts of `self.trial` (`trial`) or `self.it`, whose values are in
    /// `cost`/`phi`/`g` and whose objective is `objective`.
    fn merit(&self, objective: f64, trial: bool) -> Merit {
        let mut magnitude = self.cost.iter().map(|c| c.abs()).sum::<f64>();
        let tr = if trial { &self.trial } else { &self.it };
        let (n, nw, nx) = (P::N, P::NW, P::NX);
        let nv = Self::NV;
        let (v, lo, hi) = (&tr.v[..nv], &self.lo[..nv], &self.hi[..nv]);
        let (hl, hh) = (&self.has_lo[..nv], &self.has_hi[..nv]);
        // The slacks of variable i (1 for an absent bound: ln 1 = 0, exactly, in the product).
        let sl = |i: usize| if hl[i] { v[i] - lo[i] } else { 1.0 };
        let su = |i: usize| if hh[i] { hi[i] - v[i] } else { 1.0 };
        let mut logs = LnSum::default();
        for &(a, b) in &self.spans {
            let mut i = a;
            while i + 1 < b {
                logs.push4(sl(i), su(i), sl(i + 1), su(i + 1));
                i += 2;
            }
            if i < b {
                logs.push4(sl(i), su(i), 1.0, 1.0);
            }
        }
        let ts = &tr.t[..Self::NSOFT];
        for c in ts.chunks(4) {
            let t = |k: usize| c.get(k).copied().unwrap_or(1.0);
            logs.push4(t(0), t(1), t(2), t(3));
        }
        // The speed-norm slacks (1 past the last one).
        let tn = &tr.tn[..Self::NNORM];
        for c in tn.chunks(4) {
            let t = |k: usize| c.get(k).copied().unwrap_or(1.0);
            logs.push4(t(0), t(1), t(2), t(3));
        }
        let a2 = self.a2();
        for sg in &tr.sigma {
            magnitude += a2 * sg * sg;
        }
        let (ln_sum, ln_abs) = logs.finish().unwrap_or_else(|| {
            // Out of range somewhere: one logarithm per slack (-inf for a zero slack, NaN for a
            // negative one, as the barrier should say).
            let (mut sum, mut abs) = (0.0, 0.0);
            let bounded = self.spans.iter().flat_map(|&(a, b)| a..b);
            for x in bounded.flat_map(|i| [sl(i), su(i)]).chain(ts.iter().copied()).chain(tn.iter().copied())
            {
                let l = x.ln();
                sum += l;
                abs += l.abs();
            }
            (sum, abs)
        });
        let mut theta = 0.0;
        let mut theta_magnitude = 0.0;
        for r in 0..Self::NSOFT {
            theta += (self.g[r] + tr.sigma[r] - tr.t[r]).abs();
            theta_magnitude += self.g[r].abs() + tr.sigma[r].abs() + tr.t[r].abs();
        }
        if let Some(sn) = Self::SPEED {
            for k in 0..n {
                let c = speed_slack(sn, &v[k * nw..(k + 1) * nw]).0;
                theta += (c - tn[k]).abs();
                theta_magnitude += c.abs() + tn[k].abs();
            }
        }
        for k in 0..n {
            let phi = &self.phi[k * nx..(k + 1) * nx];
            let next = &tr.v[(k + 1) * nw..(k + 1) * nw + nx];
            for (p, x) in phi.iter().zip(next) {
                theta += (p - x).abs();
                theta_magnitude += p.abs() + x.abs();
            }
        }
        Merit { objective, ln_sum, ln_abs, magnitude, theta, theta_magnitude }
    }

    /// The main loop from `self.it`.
    pub(super) fn iterate(&mut self, start: f64, warm_started: bool) -> Report {
        let s = self.settings;
        let mut mu = if warm_started { s.warm_mu_init } else { s.mu_init };
        let mut warm_mode = warm_started;
        let mu_min = s.tolerance / 10.0;
        let mut filter_mu = f64::NAN;
        let (mut theta_max, mut theta_min) = (f64::NAN, f64::NAN);
        self.filter.clear();
        let mut best_err = f64::INFINITY;
        // The best iterate is `self.it` itself (no copy) or, once a step moved away from it,
        // `self.best`: the buffers are swapped, never copied.
        let mut best_is_it = false;
        let mut best_report = Report::invalid();
        best_report.status = Status::NumericalError;
        let mut failed_restorations = 0usize;
        // The least violation of a restoration's point so far.
        let mut theta_restored = f64::INFINITY;
        let mut restorations = 0usize;
        let mut crawl = 0usize;
        // The objective scale is chosen at the start point, and again at a restoration's point.
        let mut rescale = true;
        let mut estimate = false;
        let mut iterations = 0usize;
        // Mehrotra's predictor-corrector ("free" mode) while the KKT error falls, the monotone
        // Fiacco-McCormick update when it stops, back to the free mode once that barrier problem
        // is solved (IPOPT's adaptive mu with its KKT-error globalization). `recent` holds the
        // last four KKT errors of the free mode.
        let strategy = if warm_started { s.mu_strategy } else { s.cold_mu_strategy.unwrap_or(s.mu_strategy) };
        let adaptive = strategy == MuStrategy::Adaptive;
        let mut free = adaptive;
        let mut recent = [f64::INFINITY; 4];
        let mut free_iters = 0usize;
        let status;
        let mut values_current = false;
        // The merit parts of `self.it` when `values_current` (those of the accepted trial).
        let mut current_merit: Option<Merit> = None;
        loop {
            // After an accepted trial, cost/phi/g already hold the values at the new `it`.
            let objective = if values_current {
                self.cost.iter().sum::<f64>() + self.it.sigma.iter().map(|s| self.a2() * s * s).sum::<f64>()
            } else {
                self.eval_values(false)
            };
            self.eval_jacobians();
            let objective = if rescale {
                rescale = false;
                self.set_scale(objective)
            } else {
                objective
            };
            if estimate {
                estimate = false;
                self.estimate_multipliers(mu);
            }
            let mut err = self.errors(mu);
            if !self.evaluation_finite(objective, &err) {
                status = Status::NumericalError;
                break;
            }
            let e0 = err.kkt.max();
            let report = Report {
                status: Status::IterationLimit,
                iterations,
                kkt: err.kkt,
                objective: objective / self.scale,
                solve_time: 0.0,
                mu,
                x0_outside: self.x0_outside,
                objective_scale: self.scale,
                restorations,
            };
            if e0 <= best_err {
                best_err = e0;
                best_is_it = true;
                best_report = report;
                self.best_scale = self.scale;
            }
            if err.kkt.primal <= s.tolerance
                && err.kkt.dual <= s.tolerance
                && err.kkt.complementarity <= s.tolerance
            {
                best_is_it = true;
                best_report = report;
                self.best_scale = self.scale;
                status = Status::Converged;
                break;
            }
            if free {
                let e = e0;
                let worst = recent.iter().copied().fold(0.0f64, f64::max);
                // (A NaN error is no progress either.)
                let progress = e <= 0.9999 * worst;
                if free_iters >= recent.len() && !progress {
                    free = false;
                    mu = mu_min.max(0.8 * self.avg_complementarity()).min(s.mu_init);
                }
                recent.rotate_left(1);
                recent[recent.len() - 1] = e;
                free_iters += 1;
            } else if adaptive && err.barrier <= s.barrier_tol_factor * mu {
                // The monotone phase solved its barrier problem: back to the free mode.
                free = true;
                free_iters = 0;
                recent = [f64::INFINITY; 4];
            }
            while !free && mu > mu_min && err.barrier <= s.barrier_tol_factor * mu {
                mu = mu_min.max((s.mu_linear_decrease * mu).min(mu.powf(s.mu_superlinear_power)));
                err.barrier = err.kkt.primal.max(err.kkt.dual).max(self.complementarity(mu).1 / err.kkt.s_c);
            }
            if iterations >= s.max_iterations {
                status = Status::IterationLimit;
                break;
            }
            if self.elapsed(start) >= s.time_limit {
                status = Status::TimeLimit;
                break;
            }
            // Newton step with inertia correction.
            self.eval_hessians();
            self.barrier_terms();
            self.fill_targets(if free { 0.0 } else { mu });
            self.barrier_gradient();
            if !self.factorize() {
                status = Status::NumericalError;
                break;
            }
            if free {
                // Predictor: the affine step (every target 0), its longest steps to the
                // boundary, the complementarity it would reach; sigma = (mu_aff / mu_avg)^3.
                // Corrector: targets mu - ds_aff dz_aff, solved with the same factorization.
                let tau_aff = s.tau_min.max(1.0 - mu_min);
                let (apa, ada) = self.riccati_forward(tau_aff, false);
                let (avg, aff) = self.affine_complementarity(apa, ada);
                let sigma = (aff / avg).powi(3);
                mu = if sigma.is_finite() && avg.is_finite() {
                    (sigma.min(1.0) * avg).clamp(mu_min, s.mu_init)
                } else {
                    mu_min
                };
                self.corrector_targets(mu);
                self.barrier_gradient();
                self.riccati_backward_vectors();
            }
            // Fraction to the boundary, on the bounds within the forward pass.
            let tau = s.tau_min.max(1.0 - mu);
            let (ap, ad) = self.riccati_forward(tau, false);
            if !(all_finite(&self.dv) && all_finite(&self.lam_new)) {
                status = Status::NumericalError;
                break;
            }
            iterations += 1;
            // Filter line search (IPOPT's, without the restoration phase).
            if mu != filter_mu {
                self.filter.clear();
                filter_mu = mu;
            }
            // phi/g/cost still hold the values at `it` (evaluated at the top of the iteration).
            let merit0 = match current_merit {
                Some(m) if values_current => m,
                _ => self.merit(objective, false),
            };
            let (phi0, theta0, mag0, cmag0) = merit0.at(mu);
            if theta_max.is_nan() {
                theta_max = 1e4 * theta0.max(1.0);
                theta_min = 1e-4 * theta0.max(1.0);
            }
            // Directional derivative of the barrier objective.
            let mut dphi = 0.0;
            let a2 = self.a2();
            for r in 0..Self::NSOFT {
                dphi += 2.0 * a2 * self.it.sigma[r] * self.dsigma[r] - mu / self.it.t[r] * self.dt[r];
            }
            // (The barrier gradient at mu, whatever targets the step was computed for.)
            let bounds = self.inv_sl.iter().zip(&self.inv_su);
            for ((g, (il, iu)), dv) in self.grad.iter().zip(bounds).zip(&self.dv).skip(P::NX) {
                dphi += (g + mu * (iu - il)) * dv;
            }
            // `-mu dtn / tn` of the speed-norm slacks.
            for k in 0..Self::NNORM {
                dphi -= mu / self.it.tn[k] * self.dtn[k];
            }
            let tol_phi = 10.0 * f64::EPSILON * mag0.max(1.0);
            let tol_theta = 10.0 * f64::EPSILON * cmag0.max(1.0);
            let (gamma_theta, gamma_phi) = (1e-5, 1e-8);
            // WarmStep::PerComponent: from a warm start, a step that the fraction to the
            // boundary would cut starts from the whole step, each component floored instead.
            let per_component = s.warm_step == WarmStep::PerComponent && warm_mode && (ap < 1.0 || ad < 1.0);
            let floor = if per_component { s.component_floor } else { 0.0 };
            let (mut alpha, ad) = if per_component { (1.0, 1.0) } else { (ap, ad) };
            // The step of the last trial point: the one taken when no trial is accepted (the
            // primal trial and the multipliers must move by the same fraction).
            let mut alpha_trial = alpha;
            let mut accepted = false;
            let mut ftype = false;
            let mut last_merit = merit0;
            for _ in 0..s.max_backtracks {
                self.set_trial(alpha, floor);
                alpha_trial = alpha;
                let merit_t = self.merit_trial();
                last_merit = merit_t;
                let (phi_t, th_t, _, _) = merit_t.at(mu);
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
            // Crawling: accepted steps below a tenth of the Newton step that leave the
            // violation where it was, the Newton step pointing far out of the bounds (a target
            // kilometres away, an unrelated start). A primal-dual warm start is trusted longer:
            // its short steps are most often a few bounds becoming active, which a restoration
            // (the barrier parameter back at `restoration_mu`) would only slow down.
            if accepted && theta0 > s.tolerance && alpha_trial < 0.1 && last_merit.theta > 0.9 * theta0 {
                crawl += 1;
            } else {
                crawl = 0;
            }
            let crawl_limit =
                if warm_mode { s.restoration_short_steps_warm } else { s.restoration_short_steps };
            let crawled = accepted && crawl >= crawl_limit;
            if crawled || (!accepted && theta0 > s.tolerance) {
                crawl = 0;
                self.filter.clear();
                restorations += 1;
                let mu_r = mu.max(s.restoration_mu);
                let (theta_r, theta_r_magnitude) = self.restore(mu_r);
                // Progress: less violation than here, and (unless feasible) than every earlier
                // restoration's point, so that restorations cannot cycle.
                if !theta_r.is_finite() {
                    // The simulation overflows (inputs of 1e300): no verdict on feasibility.
                    status = Status::NumericalError;
                    break;
                }
                // (A violation at the rounding level of its terms is none: soft rows of
                // obstacles 1e30 m away have `g` of 1e60.)
                let feasible = theta_r <= s.tolerance.max(10.0 * f64::EPSILON * theta_r_magnitude);
                let progress = feasible
                    || (theta_r <= (1.0 - gamma_theta) * theta0
                        && theta_r <= (1.0 - gamma_theta) * theta_restored);
                if progress {
                    theta_restored = theta_restored.min(theta_r);
                    core::mem::swap(&mut self.it, &mut self.trial);
                    if best_is_it {
                        core::mem::swap(&mut self.best, &mut self.trial);
                        best_is_it = false;
                    }
                    // A new start: its own objective scale, its multipliers estimated.
                    rescale = true;
                    estimate = true;
                    self.scale = 1.0;
                    self.start_scale = f64::NAN;
                    mu = mu_r;
                    warm_mode = false;
                    values_current = false;
                    current_merit = None;
                    if adaptive {
                        free = true;
                        free_iters = 0;
                        recent = [f64::INFINITY; 4];
                    }
                    continue;
                }
                // The restoration cannot reduce the violation (a simulated state outside its
                // bounds keeps its gap): three times, and the constraints look infeasible here,
                // unless the violation is within the acceptable tolerance (at magnitudes where
                // rounding decides the comparisons).
                failed_restorations += 1;
                if failed_restorations >= 3 && theta0 > s.acceptable_tolerance {
                    status = Status::LocallyInfeasible;
                    break;
                }
            }
            if !accepted {
                // No acceptable step (and no restoration that helps): take the shortest trial
                // step and restart the filter.
                self.filter.clear();
            }
            // Accept. The values in cost/phi/g are the last trial's: current for the new `it`
            // only when that trial was the accepted one.
            values_current = accepted;
            current_merit = Some(last_merit);
            self.take_step(alpha_trial, ad, mu, floor);
            if best_is_it {
                core::mem::swap(&mut self.best, &mut self.trial);
                best_is_it = false;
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
        report.restorations = restorations;
        let have_best = best_err.is_finite();
        if best_is_it {
            core::mem::swap(&mut self.best, &mut self.it);
        }
        if have_best {
            self.export_best();
        }
        if status == Status::NumericalError || !have_best {
            self.has_warm = false;
            self.reg_last = 0.0;
        } else {
            core::mem::swap(&mut self.warm, &mut self.best);
            self.has_warm = true;
            self.warm_scale = self.best_scale;
        }
        report
    }

    /// Backward Riccati pass with IPOPT's inertia correction: `delta I` grows from `reg_first`
    /// (or a third of the last one within the solve) until every pivot is positive; `false`
    /// when even `reg_max` fails.
    fn factorize(&mut self) -> bool {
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

    /// A real-time iteration's preparation at `self.it` (initialized, its `x_0` the predicted
    /// state): the values and derivatives, the KKT residuals of this linearization point, and
    /// the factorization at the barrier parameter `rti_mu`. Status `RealTimeIteration`, or
    /// `NumericalError`.
    pub(super) fn rti_prepare_here(&mut self) -> Report {
        let mu = self.settings.rti_mu;
        let objective = self.eval_values(false);
        self.eval_jacobians();
        let objective = self.set_scale(objective);
        let err = self.errors(mu);
        let mut report = Report {
            status: Status::RealTimeIteration,
            iterations: 0,
            kkt: err.kkt,
            objective: objective / self.scale,
            solve_time: 0.0,
            mu,
            x0_outside: self.x0_outside,
            objective_scale: self.scale,
            restorations: 0,
        };
        if !self.evaluation_finite(objective, &err) {
            report.status = Status::NumericalError;
            return report;
        }
        self.eval_hessians();
        self.barrier_terms();
        self.fill_targets(mu);
        self.barrier_gradient();
        if !self.factorize() {
            report.status = Status::NumericalError;
        }
        report
    }

    /// A real-time iteration's feedback: the Newton step for the measured `x0` (the forward
    /// pass from `dx_0 = x0 - x_0`), cut by the fraction to the boundary, no line search; `x_0`
    /// is then `x0` exactly. `None` when the step is not finite, else the primal step's
    /// fraction of the Newton step.
    pub(super) fn rti_feedback_here(&mut self, x0: &[f64]) -> Option<f64> {
        let nx = P::NX;
        let mu = self.settings.rti_mu;
        for i in 0..nx {
            self.dx0[i] = x0[i] - self.it.v[i];
        }
        let tau = self.settings.tau_min.max(1.0 - mu);
        let (ap, ad) = self.riccati_forward(tau, true);
        if !(all_finite(&self.dv) && all_finite(&self.lam_new)) {
            return None;
        }
        // (Cut by the fraction to the boundary, never floored.)
        self.set_trial(ap, 0.0);
        self.take_step(ap, ad, mu, 0.0);
        self.it.v[..nx].copy_from_slice(x0);
        self.it.is_finite().then_some(ap)
    }

    /// Moves to the trial point (`self.trial`'s `v`, `sigma` and `t`, from `set_trial(alpha)`):
    /// the multipliers of the equality rows take step `alpha`, the bound multipliers step `ad`
    /// with IPOPT's safeguard, each kept at no less than `floor` times its value
    /// ([`WarmStep::PerComponent`]; 0 for none). The trial's buffer becomes the new iterate, the
    /// old iterate's buffer the trial's (buffers are swapped, not copied).
    fn take_step(&mut self, alpha: f64, ad: f64, mu: f64, floor: f64) {
        let nsoft = Self::NSOFT;
        core::mem::swap(&mut self.it, &mut self.trial);
        let old = &self.trial;
        for r in 0..nsoft {
            self.it.y[r] = old.y[r] + alpha * self.dy[r];
        }
        for ((l, lo), ln) in self.it.lam.iter_mut().zip(&old.lam).zip(&self.lam_new) {
            *l = lo + alpha * (ln - lo);
        }
        let kappa = 1e10;
        // (With no floor, a multiplier cut by the fraction to the boundary stays positive.)
        let f = floor;
        {
            // IPOPT's safeguard z in [mu / (kappa s), kappa mu / s]; an unbounded side has
            // s = inf and stays at zero. The inverse slacks of the new iterate are kept
            // for its barrier terms.
            for &(a, b) in &self.spans {
                let (v, lo, hi) = (&self.it.v[a..b], &self.lo[a..b], &self.hi[a..b]);
                let (zl, zu) = (&mut self.it.zl[a..b], &mut self.it.zu[a..b]);
                let (zl0, zu0) = (&old.zl[a..b], &old.zu[a..b]);
                let (dzl, dzu) = (&self.dzl[a..b], &self.dzu[a..b]);
                let (il, iu) = (&mut self.inv_sl[a..b], &mut self.inv_su[a..b]);
                for i in 0..b - a {
                    let (ia, ib) = (1.0 / (v[i] - lo[i]), 1.0 / (hi[i] - v[i]));
                    il[i] = ia;
                    iu[i] = ib;
                    let (x, y) = (mu * ia, mu * ib);
                    let (l, u) =
                        (fmax(f * zl0[i], zl0[i] + ad * dzl[i]), fmax(f * zu0[i], zu0[i] + ad * dzu[i]));
                    zl[i] = clamp_no_panic(l, x / kappa, kappa * x);
                    zu[i] = clamp_no_panic(u, y / kappa, kappa * y);
                }
            }
            self.inv_current = true;
        }
        for r in 0..nsoft {
            let t = self.it.t[r];
            let z = fmax(f * old.zt[r], old.zt[r] + ad * self.dzt[r]);
            self.it.zt[r] = clamp_no_panic(z, mu / (kappa * t), kappa * mu / t);
        }
        for k in 0..Self::NNORM {
            self.it.yn[k] = old.yn[k] + alpha * self.dyn_[k];
            let t = self.it.tn[k];
            let z = fmax(f * old.zn[k], old.zn[k] + ad * self.dzn[k]);
            self.it.zn[k] = clamp_no_panic(z, mu / (kappa * t), kappa * mu / t);
        }
    }

    /// The point `v` pushed into the interior of its bounds `[l, h]` by the relative push
    /// `push`, as the cold start pushes (IPOPT's `bound_push` and `bound_frac`).
    #[inline]
    fn pushed(v: f64, l: f64, h: f64, push: f64) -> f64 {
        let mx = |a: f64, b: f64| if a > b { a } else { b };
        let mn = |a: f64, b: f64| if a < b { a } else { b };
        match (l.is_finite(), h.is_finite()) {
            (true, true) => {
                let pl = mn(push * mx(l.abs(), 1.0), push * (h - l));
                let pu = mn(push * mx(h.abs(), 1.0), push * (h - l));
                mn(mx(v, l + pl), h - pu)
            }
            (true, false) => mx(v, l + push * mx(l.abs(), 1.0)),
            (false, true) => mn(v, h - push * mx(h.abs(), 1.0)),
            (false, false) => v,
        }
    }

    /// Feasibility restoration into `self.trial`, from `self.it`; returns the trial's
    /// constraint violation `theta` (`||c||_1`, as the filter measures it) and the sum of the
    /// magnitudes of its terms (the scale of its rounding errors).
    ///
    /// The optimal control problem's own restoration phase: where IPOPT minimizes the
    /// constraint violation near the current point, a multiple-shooting problem has a point
    /// that satisfies every dynamics row exactly next to any iterate, the forward simulation of
    /// its inputs from `x0` (the way Crocoddyl's feasibility-driven DDP closes its gaps). The
    /// inputs and dynamics slacks are kept, pushed into the interior of their bounds by the
    /// cold start's `bound_push`; each state is `phi(w_{k-1})`, kept where it is inside its
    /// bounds and pushed into them otherwise (the only place a gap can stay open: a simulated
    /// state outside its bounds); the soft rows start feasible, `t = max(g + sigma, push)` and
    /// `sigma = t - g`. The bound multipliers are centred at `mu_r` and the dynamics
    /// multipliers dropped: the point is a new start, at a barrier parameter that keeps the
    /// next steps off the boundary. The main loop then rescales the objective there and
    /// estimates the multipliers (`estimate_multipliers`).
    fn restore(&mut self, mu_r: f64) -> (f64, f64) {
        let (n, nx, nw, np, ng) = (P::N, P::NX, P::NW, P::NP, P::NG);
        let push = self.settings.bound_push;
        self.trial.v.copy_from_slice(&self.it.v);
        self.trial.sigma.copy_from_slice(&self.it.sigma);
        self.trial.lam.fill(0.0);
        let (mut theta, mut magnitude) = (0.0, 0.0);
        for k in 0..n {
            let a = k * nw;
            let first = if k == 0 { nx } else { 0 };
            for i in a + first..a + nw {
                self.trial.v[i] = Self::pushed(self.trial.v[i], self.lo[i], self.hi[i], push);
            }
            if let Some(sn) = Self::SPEED {
                // Inside the disk, the slack on the row: feasible.
                push_into_disk(sn, &mut self.trial.v[a..a + nw], push);
                let c = speed_slack(sn, &self.trial.v[a..a + nw]).0;
                let t = if c > 0.0 { c } else { push };
                self.trial.tn[k] = t;
                self.trial.zn[k] = mu_r / t;
                self.trial.yn[k] = mu_r / t;
                theta += (c - t).abs();
                magnitude += c.abs() + t;
            }
            let w = &self.trial.v[a..a + nw];
            let pk = &self.p[k * np..(k + 1) * np];
            if k < P::M {
                P::stage_values(w, pk, &mut self.trial_phi, &mut self.trial_g);
                for j in 0..ng {
                    let r = k * ng + j;
                    let g = self.trial_g[j];
                    let t = (g + self.trial.sigma[r]).max(push);
                    self.trial.t[r] = t;
                    self.trial.sigma[r] = t - g;
                    let z = mu_r / t;
                    self.trial.zt[r] = z;
                    self.trial.y[r] = z;
                    theta += (g + self.trial.sigma[r] - t).abs();
                    magnitude += g.abs() + self.trial.sigma[r].abs() + t;
                }
            } else {
                P::stage_values_no_soft(w, pk, &mut self.trial_phi);
            }
            // A simulated state inside its bounds stays where it is (strictly inside, the
            // barrier is defined there); one outside, or on a bound, is pushed inside and
            // leaves its gap.
            let b = (k + 1) * nw;
            for i in 0..nx {
                let (phi, l, h) = (self.trial_phi[i], self.lo[b + i], self.hi[b + i]);
                let x = if phi > l && phi < h { phi } else { Self::pushed(phi, l, h, push) };
                theta += (phi - x).abs();
                magnitude += phi.abs() + x.abs();
                self.trial.v[b + i] = x;
            }
        }
        for &(a, b) in &self.spans {
            for i in a..b {
                let v = self.trial.v[i];
                self.trial.zl[i] = if self.has_lo[i] { mu_r / (v - self.lo[i]) } else { 0.0 };
                self.trial.zu[i] = if self.has_hi[i] { mu_r / (self.hi[i] - v) } else { 0.0 };
            }
        }
        self.inv_current = false;
        (theta, magnitude)
    }

    /// The trial point `self.it + alpha d` into `self.trial`, each bounded variable and slack
    /// kept at no less than `floor` of its distance to its bound ([`WarmStep::PerComponent`]; 0
    /// for none).
    fn set_trial(&mut self, alpha: f64, floor: f64) {
        for i in 0..Self::NV {
            self.trial.v[i] = self.it.v[i] + alpha * self.dv[i];
        }
        for r in 0..Self::NSOFT {
            self.trial.sigma[r] = self.it.sigma[r] + alpha * self.dsigma[r];
            self.trial.t[r] = self.it.t[r] + alpha * self.dt[r];
        }
        // An infinite bound never binds: its floored bound is NaN (`inf - f inf`), and both
        // comparisons with NaN are false.
        let f = floor;
        if f > 0.0 {
            for &(a, b) in &self.spans {
                let (v0, lo, hi) = (&self.it.v[a..b], &self.lo[a..b], &self.hi[a..b]);
                let v = &mut self.trial.v[a..b];
                for i in 0..b - a {
                    let (l, h) = (lo[i] + f * (v0[i] - lo[i]), hi[i] - f * (hi[i] - v0[i]));
                    v[i] = if v[i] < l {
                        l
                    } else if v[i] > h {
                        h
                    } else {
                        v[i]
                    };
                }
            }
            for (t, t0) in self.trial.t.iter_mut().zip(&self.it.t) {
                *t = fmax(f * t0, *t);
            }
        }
        // The speed-norm slacks with the row's exact curvature: `c` is quadratic in v, so
        // `c(v + a d) = c + a grad c' d - a^2 |d|^2 / (2 V)`, and the slack `tn + a dtn` of the
        // linearized row less the last term keeps `c - tn` at `(1 - a)` times its value (a
        // second-order correction in closed form: a step along the disk's edge, a chord, then
        // neither violates the row nor gets cut). The correction stops where it would take the
        // slack below a hundredth of its linear update: the rest stays a violation of the row,
        // which the filter weighs.
        if let Some(sn) = Self::SPEED {
            let nw = P::NW;
            for k in 0..P::N {
                let (da, db) = (self.dv[k * nw + sn.vx], self.dv[k * nw + sn.vy]);
                let lin = self.it.tn[k] + alpha * self.dtn[k];
                let curved = lin - alpha * alpha * (da * da + db * db) / (2.0 * sn.max);
                let least = 0.01 * lin;
                let tn = if curved > least { curved } else { least };
                self.trial.tn[k] = if f > 0.0 { fmax(f * self.it.tn[k], tn) } else { tn };
            }
        }
    }

    pub(super) fn export_best(&mut self) {
        let (n, nx, nu, ns, nw) = (P::N, P::NX, P::NU, P::NS, P::NW);
        let b = &self.best;
        let sol = &mut self.solution;
        for k in 0..n {
            let w = &b.v[k * nw..(k + 1) * nw];
            sol.x[k * nx..(k + 1) * nx].copy_from_slice(&w[..nx]);
            sol.u[k * nu..(k + 1) * nu].copy_from_slice(&w[nx..nx + nu]);
            sol.slack[k * ns..(k + 1) * ns].copy_from_slice(&w[nx + nu..]);
        }
        sol.x[n * nx..].copy_from_slice(&b.v[n * nw..]);
        sol.sigma.copy_from_slice(&b.sigma);
        // The multipliers of the unscaled problem.
        let sf = self.best_scale;
        for (d, y) in sol.y.iter_mut().zip(&b.y) {
            *d = y / sf;
        }
        for (d, l) in sol.lam.iter_mut().zip(&b.lam) {
            *d = l / sf;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::LnSum;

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

    #[test]
    fn ln_sum_equals_the_sum_of_logarithms() {
        let xs: Vec<f64> =
            (0..998).map(|i| (1.0 + i as f64).powf(if i % 2 == 0 { 7.3 } else { -9.1 })).collect();
        let mut s = LnSum::default();
        for c in xs.chunks(4) {
            let x = |k: usize| c.get(k).copied().unwrap_or(1.0);
            s.push4(x(0), x(1), x(2), x(3));
        }
        let (sum, magnitude) = s.finish().expect("all in range");
        let want: f64 = xs.iter().map(|x| x.ln()).sum();
        let want_abs: f64 = xs.iter().map(|x| x.ln().abs()).sum();
        assert!((sum - want).abs() <= 1e-13 * want_abs, "{sum} vs {want}");
        // The magnitude bounds the rounding error (in units of eps).
        assert!((sum - want).abs() <= 4.0 * f64::EPSILON * magnitude + 1e-15 * want_abs);
        // Slacks out of [1e-75, 1e75], zero, negative or NaN: no result, the caller goes direct.
        for bad in [1e-80, 1e80, 0.0, -1.0, f64::NAN, f64::INFINITY] {
            let mut s = LnSum::default();
            s.push4(0.5, 2.0, bad, 1.0);
            s.push4(3.0, 1.0, 1.0, 1.0);
            assert!(s.finish().is_none(), "{bad}");
        }
        // Many products: the mantissa is renormalized and never underflows.
        let mut s = LnSum::default();
        for _ in 0..10_000 {
            s.push4(0.51, 0.5, 0.52, 0.53);
        }
        let (sum, _) = s.finish().unwrap();
        let want = 10_000.0 * (0.51f64.ln() + 0.5f64.ln() + 0.52f64.ln() + 0.53f64.ln());
        assert!((sum - want).abs() <= 1e-11 * want.abs(), "{sum} vs {want}");
    }
}
