//! Projection of small symmetric blocks onto the positive semidefinite cone, by eigenvalue
//! clipping (cyclic Jacobi), applied per connected component of a fixed sparsity pattern so the
//! pattern of the projected matrix never grows.

/// A symmetric `n x n` block whose structural nonzeros split into connected components.
#[derive(Debug, Clone)]
pub struct PsdProjector {
    n: usize,
    /// Indices of each component with more than one index or a structural diagonal.
    components: Vec<Vec<usize>>,
    a: Vec<f64>,
    v: Vec<f64>,
}

impl PsdProjector {
    /// The components of the pattern `nz` (lower or upper entries, `(row, col)`, `< n`).
    pub fn new(n: usize, nz: &[(usize, usize)]) -> PsdProjector {
        let mut parent: Vec<usize> = (0..n).collect();
        fn find(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                p[i] = p[p[i]];
                i = p[i];
            }
            i
        }
        let mut touched = vec![false; n];
        for &(r, c) in nz {
            touched[r] = true;
            touched[c] = true;
            let (a, b) = (find(&mut parent, r), find(&mut parent, c));
            if a != b {
                parent[a.max(b)] = a.min(b);
            }
        }
        let mut components: Vec<Vec<usize>> = Vec::new();
        let mut root_of = vec![usize::MAX; n];
        for i in 0..n {
            if !touched[i] {
                continue;
            }
            let r = find(&mut parent, i);
            if root_of[r] == usize::MAX {
                root_of[r] = components.len();
                components.push(Vec::new());
            }
            components[root_of[r]].push(i);
        }
        let big = components.iter().map(Vec::len).max().unwrap_or(0);
        PsdProjector { n, components, a: vec![0.0; big * big], v: vec![0.0; big * big] }
    }

    /// The components (each sorted), as the projection's fixed dense sub-blocks.
    pub fn components(&self) -> &[Vec<usize>] {
        &self.components
    }

    /// Replaces the dense row-major symmetric `h` (`n x n`) by its projection onto the PSD cone
    /// (negative eigenvalues set to zero, per component). Returns the most negative eigenvalue
    /// removed (0 when the block was PSD already).
    pub fn project(&mut self, h: &mut [f64]) -> f64 {
        let n = self.n;
        let mut worst = 0.0f64;
        for comp in &self.components {
            let m = comp.len();
            if m == 1 {
                let d = &mut h[comp[0] * n + comp[0]];
                if *d < 0.0 {
                    worst = worst.min(*d);
                    *d = 0.0;
                }
                continue;
            }
            let a = &mut self.a[..m * m];
            for (i, &r) in comp.iter().enumerate() {
                for (j, &c) in comp.iter().enumerate() {
                    a[i * m + j] = 0.5 * (h[r * n + c] + h[c * n + r]);
                }
            }
            if is_positive_definite(a, m, &mut self.v[..m * m]) {
                continue;
            }
            let v = &mut self.v[..m * m];
            jacobi_eigen(a, v, m);
            let lmin = (0..m).map(|i| a[i * m + i]).fold(f64::INFINITY, f64::min);
            worst = worst.min(lmin);
            // h_sub = V diag(max(lambda, 0)) V'
            for (i, &r) in comp.iter().enumerate() {
                for (j, &c) in comp.iter().enumerate() {
                    let mut s = 0.0;
                    for k in 0..m {
                        let l = a[k * m + k];
                        if l > 0.0 {
                            s += v[i * m + k] * l * v[j * m + k];
                        }
                    }
                    h[r * n + c] = s;
                }
            }
        }
        worst
    }
}

/// Cholesky test on the row-major `m x m` `a` (scratch `l`).
fn is_positive_definite(a: &[f64], m: usize, l: &mut [f64]) -> bool {
    let scale = (0..m).map(|i| a[i * m + i].abs()).fold(0.0, f64::max).max(1e-300);
    for j in 0..m {
        let mut d = a[j * m + j];
        for k in 0..j {
            d -= l[j * m + k] * l[j * m + k];
        }
        if d <= 1e-12 * scale || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        l[j * m + j] = d;
        for i in j + 1..m {
            let mut s = a[i * m + j];
            for k in 0..j {
                s -= l[i * m + k] * l[j * m + k];
            }
            l[i * m + j] = s / d;
        }
    }
    true
}

/// Cyclic Jacobi: on return `a` is diagonal (the eigenvalues) and the columns of `v` are the
/// eigenvectors of the input `a` (`a_in = V diag V'`).
pub fn jacobi_eigen(a: &mut [f64], v: &mut [f64], m: usize) {
    for i in 0..m {
        for j in 0..m {
            v[i * m + j] = if i == j { 1.0 } else { 0.0 };
        }
    }
    for _sweep in 0..100 {
        let mut off = 0.0;
        let mut diag = 0.0;
        for i in 0..m {
            diag += a[i * m + i] * a[i * m + i];
            for j in i + 1..m {
                off += a[i * m + j] * a[i * m + j];
            }
        }
        if off <= 1e-30 * diag || off == 0.0 {
            return;
        }
        for p in 0..m {
            for q in p + 1..m {
                let apq = a[p * m + q];
                if apq == 0.0 {
                    continue;
                }
                let theta = (a[q * m + q] - a[p * m + p]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..m {
                    let akp = a[k * m + p];
                    let akq = a[k * m + q];
                    a[k * m + p] = c * akp - s * akq;
                    a[k * m + q] = s * akp + c * akq;
                }
                for k in 0..m {
                    let apk = a[p * m + k];
                    let aqk = a[q * m + k];
                    a[p * m + k] = c * apk - s * aqk;
                    a[q * m + k] = s * apk + c * aqk;
                }
                for k in 0..m {
                    let vkp = v[k * m + p];
                    let vkq = v[k * m + q];
                    v[k * m + p] = c * vkp - s * vkq;
                    v[k * m + q] = s * vkp + c * vkq;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clips_negative_eigenvalue() {
        // [[1, 2], [2, 1]] has eigenvalues 3 and -1: projection is 1.5 [[1, 1], [1, 1]].
        let mut h = vec![1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, -3.0];
        let mut p = PsdProjector::new(3, &[(0, 0), (1, 0), (1, 1), (2, 2)]);
        let worst = p.project(&mut h);
        assert!((worst + 3.0).abs() < 1e-12);
        for (a, b) in h.iter().zip([1.5, 1.5, 0.0, 1.5, 1.5, 0.0, 0.0, 0.0, 0.0]) {
            assert!((a - b).abs() < 1e-12, "{h:?}");
        }
        // A PD block is left alone.
        let mut h = vec![2.0, 1.0, 0.0, 1.0, 2.0, 0.0, 0.0, 0.0, 1.0];
        let before = h.clone();
        assert_eq!(p.project(&mut h), 0.0);
        assert_eq!(h, before);
    }
}
