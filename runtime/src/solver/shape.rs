//! The sizes of a decoupled component as the Riccati passes see them: compile-time for the
//! common shapes ([`Fixed`]), run-time otherwise ([`Dyn`]), and the scratch blocks of one
//! component step.

use alloc::{vec, vec::Vec};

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
pub(super) use with_shape;

/// The sizes of a component: compile-time for the common shapes ([`Fixed`]), run-time otherwise
/// ([`Dyn`]); the backward step is written once, over this trait.
pub(super) trait Shape: Copy {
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
    pub(super) z: &'a mut [f64],
    pub(super) gz: &'a mut [f64],
    pub(super) t: &'a mut [f64],
    pub(super) cv: &'a mut [f64],
    pub(super) tv: &'a mut [f64],
    pub(super) lq: &'a mut [f64],
    pub(super) rhs: &'a mut [f64],
    pub(super) w: &'a mut [f64],
    pub(super) gu: &'a mut [f64],
    pub(super) gv: &'a mut [f64],
    pub(super) ge: &'a mut [f64],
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

    /// The scratch vector `w`, its first `n` entries (`n` at most the largest component's size).
    pub(super) fn vector(&mut self, n: usize) -> &mut [f64] {
        &mut self.w[..n]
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
pub(super) struct Fixed<const M: usize, const L: usize>;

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
pub(super) struct Dyn {
    pub(super) m: usize,
    pub(super) nl: usize,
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
