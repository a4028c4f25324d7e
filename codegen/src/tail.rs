//! The clearance rows of the stages past the CBF stages (`k = M..N-1`): one soft row per
//! clearance body, at the stage's next state `x_{k+1} = phi(w_k)`, so that with the CBF rows of
//! the first `M` stages every state of the plan is kept clear.
//!
//! A body's row is a smooth minimum of its clearance over the obstacle points,
//! `c_b = -(1/kappa) ln sum_j exp(-kappa s_j)`, with `s_j` the point's clearance in metres,
//! saturated far away. A row per body instead of a row per body and point (as the CBF rows have)
//! keeps these stages cheap: for TIAGo 6 rows per stage instead of 60. The smooth minimum lies
//! below the smallest `s_j` by at most `ln(count) / kappa` (1.2 cm for 10 points, less where one
//! point is nearest).
//!
//! - `hh_j = (|c - o_j|^2 - r^2) / (2 r)`: the barrier of the CBF rows scaled to metres: equal
//!   to the distance to the surface `d - r` on it, below it inside, above it outside by
//!   `(d - r)^2 / (2 r)` (0.5 mm at 1 cm from a 0.1 m sphere);
//! - `s_j = hh_j / (1 + hh_j / CAP)`: saturates at `CAP` far away (points kilometres off, such
//!   as an instance's padding, stay finite and drop out), equals `hh_j` to first order near it.

use crate::sym::{Graph, Id};

/// The default smoothing length `1 / kappa` of the soft minimum (m):
/// `obstacles.clearance_smoothing`.
pub const SOFTMIN_LENGTH: f64 = 0.005;
/// Where the scaled clearance saturates (m).
pub const CLEARANCE_CAP: f64 = 1.0;

/// One clearance body as the rows see it: its centre at the next state, its radius (node) and
/// its radius squared, and whether its distance is taken in the plane.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TailBody {
    pub(crate) next: [Id; 3],
    pub(crate) r: Id,
    pub(crate) r2: Id,
    pub(crate) planar: bool,
}

/// The rows, with each row's derivative with respect to its body's centre (`d c_b / d p`,
/// three entries, zero where the distance does not read the coordinate).
pub(crate) struct TailRows {
    pub(crate) rows: Vec<Id>,
    pub(crate) center_grads: Vec<[Id; 3]>,
}

/// The clearance rows of `bodies` against the next stage's obstacle points `o_next` (`count`
/// points of `dim` coordinates each, point-major).
pub(crate) fn clearance_rows(
    g: &mut Graph,
    bodies: &[TailBody],
    o_next: &[Id],
    (count, dim): (usize, usize),
    smoothing: f64,
) -> TailRows {
    let kappa = 1.0 / smoothing;
    let one = g.constant(1.0);
    let two = g.constant(2.0);
    let inv_cap = g.constant(1.0 / CLEARANCE_CAP);
    let minus_kappa = g.constant(-kappa);
    let minus_len = g.constant(-smoothing);
    let zero = g.constant(0.0);
    let mut out = TailRows { rows: Vec::new(), center_grads: Vec::new() };
    for body in bodies {
        let dims = if body.planar { 2 } else { dim.min(3) };
        let two_r = g.mul(two, body.r);
        let inv2r = g.recip(two_r);
        // Per point: the weight exp(-kappa s_j) and d s_j / d c (without the 1/S of the soft-min).
        let mut weights = Vec::with_capacity(count);
        let mut slopes: Vec<[Id; 3]> = Vec::with_capacity(count);
        for j in 0..count {
            let o = &o_next[dim * j..dim * j + dim];
            let diffs: Vec<Id> = (0..dims).map(|c| g.sub(body.next[c], o[c])).collect();
            let squares: Vec<Id> = diffs.iter().map(|&d| g.square(d)).collect();
            let d2 = g.sum(squares);
            let h = g.sub(d2, body.r2);
            let hh = g.mul(h, inv2r);
            let scaled = g.mul(hh, inv_cap);
            let den = g.add(one, scaled);
            let inv_den = g.recip(den);
            let s = g.mul(hh, inv_den);
            let ks = g.mul(minus_kappa, s);
            let e = g.exp(ks);
            // d s / d c_i = (1 / den^2) (2 (c_i - o_i)) / (2 r) = (c_i - o_i) / (r den^2)
            let inv_den2 = g.square(inv_den);
            let coef = g.mul(inv_den2, inv2r);
            let coef = g.mul(two, coef);
            let coef = g.mul(e, coef);
            let mut slope = [zero; 3];
            for (c, &d) in diffs.iter().enumerate() {
                slope[c] = g.mul(coef, d);
            }
            weights.push(e);
            slopes.push(slope);
        }
        let total = g.sum(weights);
        let log = g.ln(total);
        out.rows.push(g.mul(minus_len, log));
        // d row / d c_i = sum_j (e_j / S) d s_j / d c_i.
        let inv_total = g.recip(total);
        let mut grad = [zero; 3];
        for (c, gc) in grad.iter_mut().enumerate().take(dims) {
            let terms: Vec<Id> = slopes.iter().map(|s| s[c]).collect();
            let sum = g.sum(terms);
            *gc = g.mul(sum, inv_total);
        }
        out.center_grads.push(grad);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sym::{Arg, Input};

    /// The rows and their centre gradients against plain f64 arithmetic and finite differences.
    #[test]
    fn rows_and_gradients_match_a_direct_computation() {
        let mut g = Graph::new();
        let c: [Id; 3] = [g.input(Arg::W, 0), g.input(Arg::W, 1), g.input(Arg::W, 2)];
        let r = g.constant(0.1);
        let r2 = g.constant(0.01);
        let pts = [[0.3, 0.1, 0.5], [0.25, -0.05, 0.45], [2000.0, 0.0, 0.0]];
        let o: Vec<Id> = pts.iter().flatten().map(|&v| g.constant(v)).collect();
        let body = TailBody { next: c, r, r2, planar: false };
        let rows = clearance_rows(&mut g, &[body], &o, (3, 3), SOFTMIN_LENGTH);
        let f = |p: [f64; 3]| {
            let s: Vec<f64> = pts
                .iter()
                .map(|o| {
                    let d2: f64 = (0..3).map(|i| (p[i] - o[i]).powi(2)).sum();
                    let hh = (d2 - 0.01) / 0.2;
                    hh / (1.0 + hh / CLEARANCE_CAP)
                })
                .collect();
            -SOFTMIN_LENGTH * s.iter().map(|s| (-s / SOFTMIN_LENGTH).exp()).sum::<f64>().ln()
        };
        let p = [0.2, 0.05, 0.5];
        let read = |i: Input| p[i.index as usize];
        let mut outs = vec![rows.rows[0]];
        outs.extend(rows.center_grads[0]);
        let v = g.eval(&outs, &read);
        assert!((v[0] - f(p)).abs() < 1e-12, "{} vs {}", v[0], f(p));
        // Below the nearest point's scaled clearance (hh = (0.0125 - 0.01) / 0.2, saturated), by
        // less than ln(3)/kappa; above the true clearance |c - o| - r = 0.0118 m by less than
        // hh's excess (d - r)^2 / (2 r) = 0.7 mm.
        let nearest = 0.0125 / (1.0 + 0.0125 / CLEARANCE_CAP);
        assert!(v[0] < nearest && v[0] > nearest - 3f64.ln() * SOFTMIN_LENGTH, "{} vs {nearest}", v[0]);
        for i in 0..3 {
            let mut a = p;
            let mut b = p;
            a[i] += 1e-6;
            b[i] -= 1e-6;
            let fd = (f(a) - f(b)) / 2e-6;
            assert!((v[1 + i] - fd).abs() < 1e-6, "d/dc{i}: {} vs {fd}", v[1 + i]);
        }
    }
}
