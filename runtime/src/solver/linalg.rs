//! Small dense kernels of the Riccati recursion: row-major, no allocation, no panics on data.

#[cfg(not(feature = "std"))]
use crate::math::Float as _;

/// In-place Cholesky factorization `A = L L'` of the leading `n x n` block of `a` (row-major,
/// stride `n`); the lower triangle receives `L`. Returns `false` (leaving `a` partly overwritten)
/// when a pivot is not positive and finite, i.e. when `A` is not numerically positive definite.
#[inline(always)]
pub(crate) fn cholesky(a: &mut [f64], n: usize) -> bool {
    if a.len() < n * n {
        return false;
    }
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        let inv = 1.0 / d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s * inv;
        }
    }
    true
}

/// Solves `L L' x = b` in place (`b` of length `n`) with the factor from [`cholesky`] (the
/// one-right-hand-side reference the tests check [`cholesky_solve_multi`] against).
#[cfg(test)]
pub(crate) fn cholesky_solve(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * n + k] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

/// Solves `L L' X = B` in place for the `n x c` row-major block `b` (all `c` right-hand sides in
/// one sweep) with the factor from [`cholesky`].
#[inline(always)]
pub(crate) fn cholesky_solve_multi(l: &[f64], n: usize, b: &mut [f64], c: usize) {
    forward_multi(l, n, b, c);
    backward_multi(l, n, b, c);
}

/// `B <- L^-1 B` for the `n x c` row-major block `b`: the first half of [`cholesky_solve_multi`].
#[inline(always)]
pub(crate) fn forward_multi(l: &[f64], n: usize, b: &mut [f64], c: usize) {
    if l.len() < n * n || b.len() < n * c {
        return;
    }
    let b = &mut b[..n * c];
    for i in 0..n {
        let (done, rest) = b.split_at_mut(i * c);
        let row = &mut rest[..c];
        for k in 0..i {
            let lik = l[i * n + k];
            for (x, y) in row.iter_mut().zip(&done[k * c..(k + 1) * c]) {
                *x -= lik * y;
            }
        }
        let inv = 1.0 / l[i * n + i];
        row.iter_mut().for_each(|x| *x *= inv);
    }
}

/// `B <- L'^-1 B` for the `n x c` row-major block `b`: the second half of
/// [`cholesky_solve_multi`].
#[inline(always)]
pub(crate) fn backward_multi(l: &[f64], n: usize, b: &mut [f64], c: usize) {
    if l.len() < n * n || b.len() < n * c {
        return;
    }
    let b = &mut b[..n * c];
    for i in (0..n).rev() {
        let (head, tail) = b.split_at_mut((i + 1) * c);
        let row = &mut head[i * c..];
        for k in i + 1..n {
            let lki = l[k * n + i];
            for (x, y) in row.iter_mut().zip(&tail[(k - i - 1) * c..(k - i) * c]) {
                *x -= lki * y;
            }
        }
        let inv = 1.0 / l[i * n + i];
        row.iter_mut().for_each(|x| *x *= inv);
    }
}

/// `a . b` over the shorter of the two, with four partial sums (the compiler may not reorder a
/// floating-point sum, so a single accumulator would be one long dependency chain); the order
/// of the additions is fixed, so the result is deterministic.
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let (ac, bc) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ar, br) = (ac.remainder(), bc.remainder());
    for (x, y) in ac.zip(bc) {
        for i in 0..4 {
            acc[i] += x[i] * y[i];
        }
    }
    for (i, (x, y)) in ar.iter().zip(br).enumerate() {
        acc[i] += x * y;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factors_and_solves_a_positive_definite_matrix() {
        let a0 = [4.0, 2.0, 0.4, 2.0, 5.0, 1.0, 0.4, 1.0, 3.0];
        let mut a = a0;
        assert!(cholesky(&mut a, 3));
        let mut b = [1.0, -2.0, 0.5];
        let b0 = b;
        cholesky_solve(&a, 3, &mut b);
        for i in 0..3 {
            let r: f64 = (0..3).map(|j| a0[i * 3 + j] * b[j]).sum();
            assert!((r - b0[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn multi_rhs_solve_matches_column_by_column() {
        let a = [4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0];
        let mut l = a;
        assert!(cholesky(&mut l, 3));
        let b = [1.0, -2.0, 0.5, 3.0, 0.0, 1.0];
        let mut x = b;
        cholesky_solve_multi(&l, 3, &mut x, 2);
        for c in 0..2 {
            let mut col = [b[c], b[2 + c], b[4 + c]];
            cholesky_solve(&l, 3, &mut col);
            for i in 0..3 {
                assert!((x[i * 2 + c] - col[i]).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn dot_matches_the_plain_sum() {
        for n in 0..11 {
            let a: Vec<f64> = (0..n).map(|i| 0.5 + i as f64).collect();
            let b: Vec<f64> = (0..n).map(|i| 1.0 - 0.25 * i as f64).collect();
            let plain: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            assert!((dot(&a, &b) - plain).abs() <= 1e-12 * (1.0 + plain.abs()), "n = {n}");
        }
        assert_eq!(dot(&[1.0, 2.0, 3.0], &[1.0]), 1.0, "the shorter length");
    }

    #[test]
    fn rejects_indefinite_and_non_finite_matrices() {
        let mut a = [1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky(&mut a, 2));
        let mut a = [f64::NAN, 0.0, 0.0, 1.0];
        assert!(!cholesky(&mut a, 2));
        let mut a = [1.0];
        assert!(!cholesky(&mut a, 2), "too short a buffer is a failure, not a panic");
    }
}
