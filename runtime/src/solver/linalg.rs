//! Small dense kernels of the Riccati recursion: row-major, no allocation, no panics on data.

/// In-place Cholesky factorization `A = L L'` of the leading `n x n` block of `a` (row-major,
/// stride `n`); the lower triangle receives `L`. Returns `false` (leaving `a` partly overwritten)
/// when a pivot is not positive and finite, i.e. when `A` is not numerically positive definite.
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

/// Solves `L L' x = b` in place (`b` of length `n`) with the factor from [`cholesky`].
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
    fn rejects_indefinite_and_non_finite_matrices() {
        let mut a = [1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky(&mut a, 2));
        let mut a = [f64::NAN, 0.0, 0.0, 1.0];
        assert!(!cholesky(&mut a, 2));
        let mut a = [1.0];
        assert!(!cholesky(&mut a, 2), "too short a buffer is a failure, not a panic");
    }
}
