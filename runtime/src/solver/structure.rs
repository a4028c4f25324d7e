//! The decoupled components of a problem's stage, found once from the generated sparsity.
//!
//! Two entries of the stage vector `w = [x, u, s]` are coupled when a structural nonzero links
//! them: the dynamics Jacobian (`x_{k+1,i}` depends on `w_j`, and `x_{k+1,i}` is entry `i` of
//! `w_{k+1}`), the stage or terminal Lagrangian Hessian, or a soft row that reads both. The
//! connected components of that graph are independent optimal-control problems sharing only the
//! line search: the Newton system is block diagonal across them, so the Riccati recursion runs
//! on each with its own small dense blocks. For the seed's robot the base (`x, y, theta, v,
//! omega` and their slacks) is one component of 3 states and 5 inputs, and each of the 8 joints
//! is one of 1 state and 2 inputs, instead of one recursion with 11 states and 21 inputs.

use crate::problem::Ocp;

/// One component: its states and inputs as indices into `w`, and where its blocks live.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Component {
    /// Indices into `w` of the component's variables: its `m` states first (ascending), then its
    /// `r` inputs (controls and slacks, ascending).
    pub(crate) vars: Vec<usize>,
    /// Number of states.
    pub(crate) m: usize,
    /// Number of inputs.
    pub(crate) r: usize,
    /// Offset of the component's `m x m` value-function Hessian in a stage's packed `P` storage.
    pub(crate) p_off: usize,
    /// Offset of its `r x m` feedback gain in a stage's packed `K` storage.
    pub(crate) k_off: usize,
    /// Offset of its `r` feedforward terms in a stage's packed `k` storage.
    pub(crate) q_off: usize,
    /// Soft rows (indices `0..NG`) whose nonzeros lie in this component.
    pub(crate) rows: Vec<usize>,
}

impl Component {
    /// `m + r`.
    pub(crate) fn len(&self) -> usize {
        self.m + self.r
    }
}

/// All components, with the packed sizes of one stage's blocks.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Structure {
    pub(crate) components: Vec<Component>,
    /// Sum of `m^2`.
    pub(crate) p_len: usize,
    /// Sum of `r m`.
    pub(crate) k_len: usize,
    /// Sum of `r` (= NW - NX).
    pub(crate) q_len: usize,
    /// Largest `m + r`.
    pub(crate) max_len: usize,
}

fn find(parent: &mut [usize], mut a: usize) -> usize {
    while parent[a] != a {
        parent[a] = parent[parent[a]];
        a = parent[a];
    }
    a
}

fn union(parent: &mut [usize], a: usize, b: usize) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        // The smaller root wins, so the result does not depend on the order of unions.
        let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
        parent[hi] = lo;
    }
}

impl Structure {
    /// The components of `P`'s stage (allocates; called once, at construction).
    pub(crate) fn of<P: Ocp>() -> Structure {
        let (nx, nw, ng) = (P::NX, P::NW, P::NG);
        let mut parent: Vec<usize> = (0..nw).collect();
        let ok = |i: usize| i < nw;
        for &(r, c) in P::PHI_JAC_NZ.iter().chain(P::HESS_NZ) {
            let (r, c) = (r as usize, c as usize);
            if ok(r) && ok(c) {
                union(&mut parent, r, c);
            }
        }
        for &(r, c) in P::TERMINAL_HESS_NZ {
            let (r, c) = (r as usize, c as usize);
            if r < nx && c < nx {
                union(&mut parent, r, c);
            }
        }
        let mut first_in_row: Vec<Option<usize>> = vec![None; ng];
        for &(r, c) in P::G_JAC_NZ {
            let (r, c) = (r as usize, c as usize);
            if r >= ng || !ok(c) {
                continue;
            }
            match first_in_row[r] {
                Some(f) => union(&mut parent, f, c),
                None => first_in_row[r] = Some(c),
            }
        }
        let roots: Vec<usize> = (0..nw).map(|i| find(&mut parent, i)).collect();
        let mut components = Vec::new();
        let (mut p_len, mut k_len, mut q_len, mut max_len) = (0, 0, 0, 0);
        for root in 0..nw {
            if roots[root] != root {
                continue;
            }
            let states: Vec<usize> = (0..nx).filter(|&i| roots[i] == root).collect();
            let inputs: Vec<usize> = (nx..nw).filter(|&i| roots[i] == root).collect();
            let (m, r) = (states.len(), inputs.len());
            let rows = (0..ng).filter(|&j| first_in_row[j].is_some_and(|c| roots[c] == root)).collect();
            components.push(Component {
                vars: states.into_iter().chain(inputs).collect(),
                m,
                r,
                p_off: p_len,
                k_off: k_len,
                q_off: q_len,
                rows,
            });
            p_len += m * m;
            k_len += r * m;
            q_len += r;
            max_len = max_len.max(m + r);
        }
        Structure { components, p_len, k_len, q_len, max_len }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn union_find_is_order_independent() {
        let mut a: Vec<usize> = (0..6).collect();
        union(&mut a, 5, 1);
        union(&mut a, 3, 5);
        let roots: Vec<usize> = (0..6).map(|i| find(&mut a, i)).collect();
        assert_eq!(roots, [0, 1, 2, 1, 4, 1]);
    }
}
