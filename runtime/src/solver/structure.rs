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

use alloc::{vec, vec::Vec};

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
    /// Offset of its `r x r` Cholesky factor of the reduced input Hessian in a stage's packed
    /// `L` storage (kept so that a second right-hand side reuses the factorization).
    pub(crate) l_off: usize,
    /// Soft rows (indices `0..NG`) whose nonzeros lie in this component.
    pub(crate) rows: Vec<usize>,
    /// Offset of its `nl x nl` stage Hessian block in a stage's packed Hessian storage.
    pub(crate) h_off: usize,
    /// Offset of its `m x nl` dynamics Jacobian block (rows: its states of `x_{k+1}`) in a
    /// stage's packed Jacobian storage.
    pub(crate) j_off: usize,
    /// Offset of its `rows.len() x nl` soft-row Jacobian block in a stage's packed storage.
    pub(crate) g_off: usize,
    /// The structural nonzeros `(row, col)` of its dynamics Jacobian block in local indices
    /// (row-major order): the sparse path of a large component's Riccati step reads only these
    /// (a coupled 11-state TIAGo stage has 24 of 231).
    pub(crate) jac_nz: Vec<(usize, usize)>,
    /// Its soft rows grouped by their pattern of structural nonzeros (the rows of one body
    /// against every obstacle point share one), for the sparse path's condensation
    /// `Z += J' D J`, one small dense product per group.
    pub(crate) g_groups: Vec<RowGroup>,
    /// The groups' local column indices (ascending), concatenated.
    pub(crate) g_group_cols: Vec<usize>,
    /// The groups' rows as positions in `rows` (ascending), concatenated.
    pub(crate) g_group_rows: Vec<usize>,
    /// The local indices of `vx` and `vy` when this component holds the speed-norm row
    /// ([`Ocp::SPEED_NORM`]), whose barrier couples them.
    pub(crate) norm: Option<(usize, usize)>,
}

/// Soft rows with one pattern of nonzeros: `cols` and `rows` are ranges of
/// [`Component::g_group_cols`] and [`Component::g_group_rows`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct RowGroup {
    pub(crate) cols: core::ops::Range<usize>,
    pub(crate) rows: core::ops::Range<usize>,
}

impl Component {
    /// Heap bytes held.
    pub(crate) fn heap_bytes(&self) -> usize {
        use super::bytes;
        bytes(&self.vars)
            + bytes(&self.rows)
            + bytes(&self.jac_nz)
            + bytes(&self.g_groups)
            + bytes(&self.g_group_cols)
            + bytes(&self.g_group_rows)
    }

    /// `m + r`.
    pub(crate) fn len(&self) -> usize {
        self.m + self.r
    }
}

/// A run of consecutive components of one shape: their packed blocks follow each other with a
/// constant stride, so the Riccati recursion walks a run with its slices cut once (the 8 joints
/// of the seed's robot are one run of 8 components of 1 state and 2 inputs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Run {
    /// Index of the first component.
    pub(crate) first: usize,
    /// Number of components.
    pub(crate) count: usize,
    /// States of each.
    pub(crate) m: usize,
    /// States plus inputs of each.
    pub(crate) nl: usize,
    /// Offsets of the first component's blocks (as in [`Component`]) and of its variables in
    /// [`Structure::vars`].
    pub(crate) p_off: usize,
    pub(crate) k_off: usize,
    pub(crate) q_off: usize,
    pub(crate) l_off: usize,
    pub(crate) h_off: usize,
    pub(crate) j_off: usize,
    pub(crate) v_off: usize,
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
    /// Sum of `r^2`.
    pub(crate) l_len: usize,
    /// Largest `m + r`.
    pub(crate) max_len: usize,
    /// Sum of `nl^2`: one stage's packed Hessian blocks.
    pub(crate) h_len: usize,
    /// Sum of `m nl`: one stage's packed dynamics Jacobian blocks.
    pub(crate) j_len: usize,
    /// Sum of `rows nl`: one stage's packed soft-row Jacobian blocks.
    pub(crate) g_len: usize,
    /// Largest `cols x rows` of a soft-row group (the sparse path's scratch).
    pub(crate) max_group: usize,
    /// Most rows in a soft-row group.
    pub(crate) max_group_rows: usize,
    /// `(packed, dense)` index pairs of the structural nonzeros of the stage Hessian (both
    /// triangles): `packed` into the stage's packed blocks, `dense` into the `NW x NW` matrix.
    pub(crate) hess_gather: Vec<(usize, usize)>,
    /// The entries of `hess_gather` in the pattern of the stages without soft rows.
    pub(crate) hess_gather_no_soft: Vec<(usize, usize)>,
    /// Likewise for the terminal Hessian: into the packed `m x m` blocks (laid out as `P`'s) from
    /// the `NX x NX` matrix.
    pub(crate) term_gather: Vec<(usize, usize)>,
    /// Likewise for the dynamics Jacobian (`NX x NW`).
    pub(crate) jac_gather: Vec<(usize, usize)>,
    /// Likewise for the soft-row Jacobian (`NG x NW`).
    pub(crate) g_gather: Vec<(usize, usize)>,
    /// Every component's `vars`, concatenated in component order.
    pub(crate) vars: Vec<usize>,
    /// The components as runs of one shape, in order.
    pub(crate) runs: Vec<Run>,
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
    /// Heap bytes held (the components' own lists included).
    pub(crate) fn heap_bytes(&self) -> usize {
        use super::bytes;
        bytes(&self.components)
            + self.components.iter().map(Component::heap_bytes).sum::<usize>()
            + bytes(&self.hess_gather)
            + bytes(&self.hess_gather_no_soft)
            + bytes(&self.term_gather)
            + bytes(&self.jac_gather)
            + bytes(&self.g_gather)
            + bytes(&self.vars)
            + bytes(&self.runs)
    }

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
        // The speed-norm row couples `vx` and `vy`.
        if let Some(sn) = P::SPEED_NORM {
            if ok(sn.vx) && ok(sn.vy) {
                union(&mut parent, sn.vx, sn.vy);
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
        let mut l_len = 0;
        let (mut h_len, mut j_len, mut g_len) = (0, 0, 0);
        for root in 0..nw {
            if roots[root] != root {
                continue;
            }
            let states: Vec<usize> = (0..nx).filter(|&i| roots[i] == root).collect();
            let inputs: Vec<usize> = (nx..nw).filter(|&i| roots[i] == root).collect();
            let (m, r) = (states.len(), inputs.len());
            let local = |i: usize| states.iter().chain(&inputs).position(|&v| v == i);
            let norm = P::SPEED_NORM.and_then(|sn| Some((local(sn.vx)?, local(sn.vy)?)));
            let rows: Vec<usize> =
                (0..ng).filter(|&j| first_in_row[j].is_some_and(|c| roots[c] == root)).collect();
            let nrows = rows.len();
            components.push(Component {
                vars: states.into_iter().chain(inputs).collect(),
                m,
                r,
                p_off: p_len,
                k_off: k_len,
                q_off: q_len,
                l_off: l_len,
                rows,
                h_off: h_len,
                j_off: j_len,
                g_off: g_len,
                jac_nz: Vec::new(),
                g_groups: Vec::new(),
                g_group_cols: Vec::new(),
                g_group_rows: Vec::new(),
                norm,
            });
            p_len += m * m;
            k_len += r * m;
            q_len += r;
            l_len += r * r;
            max_len = max_len.max(m + r);
            h_len += (m + r) * (m + r);
            j_len += m * (m + r);
            g_len += nrows * (m + r);
        }
        let mut s = Structure {
            components,
            p_len,
            k_len,
            q_len,
            l_len,
            max_len,
            h_len,
            j_len,
            g_len,
            max_group: 0,
            max_group_rows: 0,
            hess_gather: Vec::new(),
            hess_gather_no_soft: Vec::new(),
            term_gather: Vec::new(),
            jac_gather: Vec::new(),
            g_gather: Vec::new(),
            vars: Vec::new(),
            runs: Vec::new(),
        };
        s.build_gathers::<P>();
        s.build_runs();
        s
    }

    /// Groups consecutive components of equal shape into runs.
    fn build_runs(&mut self) {
        let mut v_off = 0;
        for (ci, c) in self.components.iter().enumerate() {
            self.vars.extend_from_slice(&c.vars);
            let nl = c.len();
            match self.runs.last_mut() {
                Some(run) if run.m == c.m && run.nl == nl => run.count += 1,
                _ => self.runs.push(Run {
                    first: ci,
                    count: 1,
                    m: c.m,
                    nl,
                    p_off: c.p_off,
                    k_off: c.k_off,
                    q_off: c.q_off,
                    l_off: c.l_off,
                    h_off: c.h_off,
                    j_off: c.j_off,
                    v_off,
                }),
            }
            v_off += nl;
        }
    }

    /// Where variable `i` of `w` sits: its component and local index.
    fn locate(&self, i: usize) -> Option<(usize, usize)> {
        self.components
            .iter()
            .enumerate()
            .find_map(|(ci, c)| c.vars.iter().position(|&v| v == i).map(|a| (ci, a)))
    }

    /// The gather lists from the generated sparsity patterns (entries out of range or linking
    /// two components cannot occur by construction and are skipped).
    fn build_gathers<P: Ocp>(&mut self) {
        let (nx, nw, ng) = (P::NX, P::NW, P::NG);
        let mut hess = Vec::new();
        for &(r, c) in P::HESS_NZ {
            let (r, c) = (r as usize, c as usize);
            if let (Some((ca, a)), Some((cb, b))) = (self.locate(r), self.locate(c)) {
                if ca == cb && r < nw && c < nw {
                    let comp = &self.components[ca];
                    let nl = comp.len();
                    hess.push((comp.h_off + a * nl + b, r * nw + c));
                    if r != c {
                        hess.push((comp.h_off + b * nl + a, c * nw + r));
                    }
                }
            }
        }
        let mut term = Vec::new();
        for &(r, c) in P::TERMINAL_HESS_NZ {
            let (r, c) = (r as usize, c as usize);
            if let (Some((ca, a)), Some((cb, b))) = (self.locate(r), self.locate(c)) {
                let comp = &self.components[ca];
                if ca == cb && a < comp.m && b < comp.m && r < nx && c < nx {
                    let m = comp.m;
                    term.push((comp.p_off + a * m + b, r * nx + c));
                    if r != c {
                        term.push((comp.p_off + b * m + a, c * nx + r));
                    }
                }
            }
        }
        let mut jac = Vec::new();
        for &(r, c) in P::PHI_JAC_NZ {
            let (r, c) = (r as usize, c as usize);
            if let (Some((ca, a)), Some((cb, b))) = (self.locate(r), self.locate(c)) {
                let comp = &self.components[ca];
                if ca == cb && a < comp.m && r < nx && c < nw {
                    jac.push((comp.j_off + a * comp.len() + b, r * nw + c));
                }
            }
        }
        let mut g = Vec::new();
        for &(j, c) in P::G_JAC_NZ {
            let (j, c) = (j as usize, c as usize);
            if let Some((cb, b)) = self.locate(c) {
                let comp = &self.components[cb];
                if let Some(ri) = comp.rows.iter().position(|&row| row == j) {
                    if j < ng && c < nw {
                        g.push((comp.g_off + ri * comp.len() + b, j * nw + c));
                    }
                }
            }
        }
        for list in [&mut hess, &mut term, &mut jac, &mut g] {
            list.sort_unstable();
            list.dedup();
        }
        // The local nonzero lists of each component, from the packed indices just found.
        for comp in &mut self.components {
            let nl = comp.len();
            let jb = comp.j_off..comp.j_off + comp.m * nl;
            comp.jac_nz = jac
                .iter()
                .filter(|e| jb.contains(&e.0))
                .map(|e| ((e.0 - jb.start) / nl, (e.0 - jb.start) % nl))
                .collect();
            let gb = comp.g_off..comp.g_off + comp.rows.len() * nl;
            let mut per_row: Vec<Vec<usize>> = vec![Vec::new(); comp.rows.len()];
            for e in g.iter().filter(|e| gb.contains(&e.0)) {
                let local = e.0 - gb.start;
                per_row[local / nl].push(local % nl);
            }
            for row in &mut per_row {
                row.sort_unstable();
                row.dedup();
            }
            // Group by pattern, in the order of each pattern's first row.
            let mut patterns: Vec<(Vec<usize>, Vec<usize>)> = Vec::new();
            for (ri, row) in per_row.into_iter().enumerate() {
                match patterns.iter_mut().find(|(cols, _)| *cols == row) {
                    Some((_, rows)) => rows.push(ri),
                    None => patterns.push((row, vec![ri])),
                }
            }
            for (cols, rows) in patterns {
                let (c0, r0) = (comp.g_group_cols.len(), comp.g_group_rows.len());
                comp.g_group_cols.extend_from_slice(&cols);
                comp.g_group_rows.extend_from_slice(&rows);
                comp.g_groups
                    .push(RowGroup { cols: c0..comp.g_group_cols.len(), rows: r0..comp.g_group_rows.len() });
            }
        }
        self.max_group = self
            .components
            .iter()
            .flat_map(|c| c.g_groups.iter().map(|g| g.cols.len() * g.rows.len()))
            .max()
            .unwrap_or(0);
        self.max_group_rows =
            self.components.iter().flat_map(|c| c.g_groups.iter().map(|g| g.rows.len())).max().unwrap_or(0);
        let nw = P::NW;
        let in_no_soft = |src: usize| {
            let (r, c) = (src / nw.max(1), src % nw.max(1));
            let (r, c) = (r.max(c), r.min(c));
            P::HESS_NO_SOFT_NZ.iter().any(|&(a, b)| (a as usize, b as usize) == (r, c))
        };
        self.hess_gather_no_soft = hess.iter().copied().filter(|&(_, src)| in_no_soft(src)).collect();
        self.hess_gather = hess;
        self.term_gather = term;
        self.jac_gather = jac;
        self.g_gather = g;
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
