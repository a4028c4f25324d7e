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
    /// Its soft rows: `[0]` the CBF rows of the stages `0..M`, `[1]` the clearance rows of the
    /// stages past them.
    pub(crate) soft: [SoftRows; 2],
    /// Offset of its `nl x nl` stage Hessian block in a stage's packed Hessian storage.
    pub(crate) h_off: usize,
    /// Offset of its `m x nl` dynamics Jacobian block (rows: its states of `x_{k+1}`) in a
    /// stage's packed Jacobian storage.
    pub(crate) j_off: usize,
    /// The structural nonzeros `(row, col)` of its dynamics Jacobian block in local indices
    /// (row-major order): the sparse path of a large component's Riccati step reads only these
    /// (a coupled 11-state TIAGo stage has 24 of 231).
    pub(crate) jac_nz: Vec<(usize, usize)>,
    /// The local indices of `vx` and `vy` when this component holds the speed-norm row
    /// ([`Ocp::SPEED_NORM`]), whose barrier couples them.
    pub(crate) norm: Option<(usize, usize)>,
}

/// A component's soft rows of one family (the CBF rows, or the clearance rows of the stages
/// past them).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub(crate) struct SoftRows {
    /// The rows (indices into the family's rows of a stage) whose nonzeros lie in this
    /// component.
    pub(crate) rows: Vec<usize>,
    /// Offset of its `rows.len() x nl` Jacobian block in a stage's packed storage.
    pub(crate) g_off: usize,
    /// Its rows grouped by their pattern of structural nonzeros (the rows of one body against
    /// every obstacle point share one), for the sparse path's condensation `Z += J' D J`, one
    /// small dense product per group.
    pub(crate) groups: Vec<RowGroup>,
    /// The groups' local column indices (ascending), concatenated.
    pub(crate) group_cols: Vec<usize>,
    /// The groups' rows as positions in `rows` (ascending), concatenated.
    pub(crate) group_rows: Vec<usize>,
}

impl SoftRows {
    fn heap_bytes(&self) -> usize {
        use super::bytes;
        bytes(&self.rows) + bytes(&self.groups) + bytes(&self.group_cols) + bytes(&self.group_rows)
    }
}

/// Soft rows with one pattern of nonzeros: `cols` and `rows` are ranges of
/// [`SoftRows::group_cols`] and [`SoftRows::group_rows`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct RowGroup {
    pub(crate) cols: core::ops::Range<usize>,
    pub(crate) rows: core::ops::Range<usize>,
}

impl Component {
    /// Heap bytes held.
    pub(crate) fn heap_bytes(&self) -> usize {
        use super::bytes;
        bytes(&self.vars) + bytes(&self.jac_nz) + self.soft.iter().map(SoftRows::heap_bytes).sum::<usize>()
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
    /// Sum of `rows nl`: one stage's packed soft-row Jacobian blocks, per family.
    pub(crate) g_len: [usize; 2],
    /// Largest `cols x rows` of a soft-row group (the sparse path's scratch).
    pub(crate) max_group: usize,
    /// Most rows in a soft-row group.
    pub(crate) max_group_rows: usize,
    /// `(packed, dense)` index pairs of the structural nonzeros of the stage Hessian (both
    /// triangles): `packed` into the stage's packed blocks, `dense` into the `NW x NW` matrix.
    pub(crate) hess_gather: Vec<(usize, usize)>,
    /// Likewise for the Hessian of the stages past the CBF stages.
    pub(crate) hess_gather_tail: Vec<(usize, usize)>,
    /// Likewise for the terminal Hessian: into the packed `m x m` blocks (laid out as `P`'s) from
    /// the `NX x NX` matrix.
    pub(crate) term_gather: Vec<(usize, usize)>,
    /// Likewise for the dynamics Jacobian (`NX x NW`).
    pub(crate) jac_gather: Vec<(usize, usize)>,
    /// Likewise for the soft-row Jacobians (`NG x NW`, `NG_TAIL x NW`), per family.
    pub(crate) g_gather: [Vec<(usize, usize)>; 2],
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
            + bytes(&self.hess_gather_tail)
            + bytes(&self.term_gather)
            + bytes(&self.jac_gather)
            + bytes(&self.g_gather[0])
            + bytes(&self.g_gather[1])
            + bytes(&self.vars)
            + bytes(&self.runs)
    }

    /// The components of `P`'s stage (allocates; called once, at construction).
    pub(crate) fn of<P: Ocp>() -> Structure {
        let (nx, nw) = (P::NX, P::NW);
        let mut parent: Vec<usize> = (0..nw).collect();
        let ok = |i: usize| i < nw;
        for &(r, c) in P::PHI_JAC_NZ.iter().chain(P::HESS_NZ).chain(P::HESS_TAIL_NZ) {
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
        // Each soft row couples the variables it reads.
        let families = [(P::G_JAC_NZ, P::NG), (P::G_TAIL_JAC_NZ, P::NG_TAIL)];
        let mut first_in_row: [Vec<Option<usize>>; 2] = [vec![None; P::NG], vec![None; P::NG_TAIL]];
        for (f, &(nz, ng)) in families.iter().enumerate() {
            for &(r, c) in nz {
                let (r, c) = (r as usize, c as usize);
                if r >= ng || !ok(c) {
                    continue;
                }
                match first_in_row[f][r] {
                    Some(first) => union(&mut parent, first, c),
                    None => first_in_row[f][r] = Some(c),
                }
            }
        }
        let roots: Vec<usize> = (0..nw).map(|i| find(&mut parent, i)).collect();
        let mut components = Vec::new();
        let (mut p_len, mut k_len, mut q_len, mut max_len) = (0, 0, 0, 0);
        let mut l_len = 0;
        let (mut h_len, mut j_len, mut g_len) = (0, 0, [0, 0]);
        for root in 0..nw {
            if roots[root] != root {
                continue;
            }
            let states: Vec<usize> = (0..nx).filter(|&i| roots[i] == root).collect();
            let inputs: Vec<usize> = (nx..nw).filter(|&i| roots[i] == root).collect();
            let (m, r) = (states.len(), inputs.len());
            let local = |i: usize| states.iter().chain(&inputs).position(|&v| v == i);
            let norm = P::SPEED_NORM.and_then(|sn| Some((local(sn.vx)?, local(sn.vy)?)));
            let soft: [SoftRows; 2] = core::array::from_fn(|f| {
                let rows: Vec<usize> = (0..first_in_row[f].len())
                    .filter(|&j| first_in_row[f][j].is_some_and(|c| roots[c] == root))
                    .collect();
                let g_off = g_len[f];
                g_len[f] += rows.len() * (m + r);
                SoftRows { rows, g_off, ..SoftRows::default() }
            });
            components.push(Component {
                vars: states.into_iter().chain(inputs).collect(),
                m,
                r,
                p_off: p_len,
                k_off: k_len,
                q_off: q_len,
                l_off: l_len,
                soft,
                h_off: h_len,
                j_off: j_len,
                jac_nz: Vec::new(),
                norm,
            });
            p_len += m * m;
            k_len += r * m;
            q_len += r;
            l_len += r * r;
            max_len = max_len.max(m + r);
            h_len += (m + r) * (m + r);
            j_len += m * (m + r);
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
            hess_gather_tail: Vec::new(),
            term_gather: Vec::new(),
            jac_gather: Vec::new(),
            g_gather: [Vec::new(), Vec::new()],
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

    /// The `(packed, dense)` pairs of a stage Hessian pattern (lower triangle given, both
    /// triangles gathered).
    fn hessian_gather(&self, nz: &[(u16, u16)], nw: usize) -> Vec<(usize, usize)> {
        let mut hess = Vec::new();
        for &(r, c) in nz {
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
        hess.sort_unstable();
        hess.dedup();
        hess
    }

    /// The `(packed, dense)` pairs of soft-row family `f`'s Jacobian pattern `nz` (`ng` rows).
    fn soft_gather(&self, f: usize, nz: &[(u16, u16)], ng: usize, nw: usize) -> Vec<(usize, usize)> {
        let mut g = Vec::new();
        for &(j, c) in nz {
            let (j, c) = (j as usize, c as usize);
            if let Some((cb, b)) = self.locate(c) {
                let comp = &self.components[cb];
                let soft = &comp.soft[f];
                if let Some(ri) = soft.rows.iter().position(|&row| row == j) {
                    if j < ng && c < nw {
                        g.push((soft.g_off + ri * comp.len() + b, j * nw + c));
                    }
                }
            }
        }
        g.sort_unstable();
        g.dedup();
        g
    }

    /// The gather lists from the generated sparsity patterns (entries out of range or linking
    /// two components cannot occur by construction and are skipped).
    fn build_gathers<P: Ocp>(&mut self) {
        let (nx, nw) = (P::NX, P::NW);
        let hess = self.hessian_gather(P::HESS_NZ, nw);
        let hess_tail = self.hessian_gather(P::HESS_TAIL_NZ, nw);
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
        for list in [&mut term, &mut jac] {
            list.sort_unstable();
            list.dedup();
        }
        let g = [
            self.soft_gather(0, P::G_JAC_NZ, P::NG, nw),
            self.soft_gather(1, P::G_TAIL_JAC_NZ, P::NG_TAIL, nw),
        ];
        // The local nonzero lists of each component, from the packed indices just found.
        for comp in &mut self.components {
            let nl = comp.len();
            let jb = comp.j_off..comp.j_off + comp.m * nl;
            comp.jac_nz = jac
                .iter()
                .filter(|e| jb.contains(&e.0))
                .map(|e| ((e.0 - jb.start) / nl, (e.0 - jb.start) % nl))
                .collect();
            for (soft, g) in comp.soft.iter_mut().zip(&g) {
                group_rows(soft, g, nl);
            }
        }
        let groups = || self.components.iter().flat_map(|c| c.soft.iter().flat_map(|s| s.groups.iter()));
        self.max_group = groups().map(|g| g.cols.len() * g.rows.len()).max().unwrap_or(0);
        self.max_group_rows = groups().map(|g| g.rows.len()).max().unwrap_or(0);
        self.hess_gather = hess;
        self.hess_gather_tail = hess_tail;
        self.term_gather = term;
        self.jac_gather = jac;
        self.g_gather = g;
    }
}

/// Groups a component's soft rows of one family by their pattern of nonzeros (from the packed
/// indices `g` of the family's gather list), in the order of each pattern's first row.
fn group_rows(soft: &mut SoftRows, g: &[(usize, usize)], nl: usize) {
    let gb = soft.g_off..soft.g_off + soft.rows.len() * nl;
    let mut per_row: Vec<Vec<usize>> = vec![Vec::new(); soft.rows.len()];
    for e in g.iter().filter(|e| gb.contains(&e.0)) {
        let local = e.0 - gb.start;
        per_row[local / nl].push(local % nl);
    }
    for row in &mut per_row {
        row.sort_unstable();
        row.dedup();
    }
    let mut patterns: Vec<(Vec<usize>, Vec<usize>)> = Vec::new();
    for (ri, row) in per_row.into_iter().enumerate() {
        match patterns.iter_mut().find(|(cols, _)| *cols == row) {
            Some((_, rows)) => rows.push(ri),
            None => patterns.push((row, vec![ri])),
        }
    }
    for (cols, rows) in patterns {
        let (c0, r0) = (soft.group_cols.len(), soft.group_rows.len());
        soft.group_cols.extend_from_slice(&cols);
        soft.group_rows.extend_from_slice(&rows);
        soft.groups.push(RowGroup { cols: c0..soft.group_cols.len(), rows: r0..soft.group_rows.len() });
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
