//! The symbolic layer: hash-consed expression graphs, simplified as they are built, differentiated
//! exactly.
//!
//! A [`Graph`] is an arena of [`Node`]s. Every node is created through a smart constructor that
//! folds constants, propagates zeros and ones, orders the operands of commutative operations and
//! looks the result up before inserting it, so equal subexpressions are one node (common
//! subexpression elimination by construction). Node ids are creation order, which is a topological
//! order: children always have smaller ids than their parents. Nothing here iterates a hash map,
//! so a graph built twice from the same inputs is identical, id for id.

use std::collections::HashMap;

use mpc_runtime::math::wrap_angle;

/// Handle of a node in a [`Graph`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Id(u32);

impl Id {
    /// Position of the node in its graph (creation order).
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A named input of a kernel: argument `arg` (e.g. the stage vector `w`), element `index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Input {
    /// Which argument vector.
    pub arg: Arg,
    /// Element of that vector.
    pub index: u16,
}

/// The argument vectors a kernel can read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Arg {
    /// The stage vector `w = [x, u, s]` (or the state `x` in terminal kernels).
    W,
    /// The stage parameters `p`.
    P,
    /// Multipliers of the dynamics rows.
    LamPhi,
    /// Multipliers of the soft rows.
    LamG,
}

/// One operation of the graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Node {
    /// A finite constant, stored by its bits so nodes can be hashed.
    Const(u64),
    /// A kernel input.
    Input(Input),
    /// `a + b`.
    Add(Id, Id),
    /// `a - b`.
    Sub(Id, Id),
    /// `a * b` (a constant operand comes first).
    Mul(Id, Id),
    /// `-a`.
    Neg(Id),
    /// `sin(a)`.
    Sin(Id),
    /// `cos(a)`.
    Cos(Id),
    /// `wrap_angle(a)`: `a` wrapped to (-pi, pi]; its derivative is taken as 1.
    Wrap(Id),
    /// `e^a`.
    Exp(Id),
    /// `ln(a)` (natural logarithm; the graph's users keep `a > 0`).
    Ln(Id),
    /// `1 / a` (the graph's users keep `a` away from 0).
    Recip(Id),
}

/// An arena of hash-consed expression nodes.
#[derive(Debug, Default, Clone)]
pub struct Graph {
    nodes: Vec<Node>,
    lookup: HashMap<Node, Id>,
    /// The first constant that was not finite (given, or folded from finite ones).
    non_finite: Option<f64>,
}

impl Graph {
    /// An empty graph.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the graph has no nodes.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The node behind an id.
    pub fn node(&self, id: Id) -> Node {
        self.nodes[id.index()]
    }

    fn intern(&mut self, node: Node) -> Id {
        if let Some(&id) = self.lookup.get(&node) {
            return id;
        }
        let id = Id(u32::try_from(self.nodes.len()).expect("expression graph exceeds u32 nodes"));
        self.nodes.push(node);
        self.lookup.insert(node, id);
        id
    }

    /// Interns a commutative node in the operand order given (so sums read left to right), unless
    /// the swapped node exists already.
    fn intern_commutative(&mut self, node: Node, swapped: Node) -> Id {
        match self.lookup.get(&swapped) {
            Some(&id) => id,
            None => self.intern(node),
        }
    }

    /// A constant. Negative zero is stored as zero so `0.0` and `-0.0` share one node.
    ///
    /// A non-finite `value` (given, or folded from finite constants that overflow, as
    /// `d_safe: 1e155` squared did before the spec bounded its numbers) is kept and recorded:
    /// [`Graph::non_finite`] reports it, and emission fails with an error instead of panicking.
    pub fn constant(&mut self, value: f64) -> Id {
        if !value.is_finite() {
            self.non_finite.get_or_insert(value);
        }
        let value = if value == 0.0 { 0.0 } else { value };
        self.intern(Node::Const(value.to_bits()))
    }

    /// The first non-finite constant created in this graph, if any: a graph that has one cannot
    /// be emitted ([`crate::emit::emit`] returns [`crate::EmitError::NonFinite`]).
    pub fn non_finite(&self) -> Option<f64> {
        self.non_finite
    }

    /// The value of a constant node, if `id` is one.
    pub fn as_const(&self, id: Id) -> Option<f64> {
        match self.node(id) {
            Node::Const(bits) => Some(f64::from_bits(bits)),
            _ => None,
        }
    }

    /// Whether `id` is the constant zero (a structural zero).
    pub fn is_zero(&self, id: Id) -> bool {
        self.as_const(id) == Some(0.0)
    }

    /// A kernel input.
    pub fn input(&mut self, arg: Arg, index: usize) -> Id {
        let index = u16::try_from(index).expect("kernel input index exceeds u16");
        self.intern(Node::Input(Input { arg, index }))
    }

    /// `a + b`, simplified.
    pub fn add(&mut self, a: Id, b: Id) -> Id {
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => return self.constant(x + y),
            (Some(0.0), _) => return b,
            (_, Some(0.0)) => return a,
            _ => {}
        }
        if a == b {
            let two = self.constant(2.0);
            return self.mul(two, a);
        }
        // a + (-c) = a - c for a negative constant c.
        if let Some(y) = self.as_const(b) {
            if y < 0.0 {
                let c = self.constant(-y);
                return self.sub(a, c);
            }
        }
        if let Some(x) = self.as_const(a) {
            if x < 0.0 {
                let c = self.constant(-x);
                return self.sub(b, c);
            }
        }
        // a + (c x) = a - (|c| x) for a negative constant c; likewise with the operands swapped.
        if let Some((c, x)) = self.negative_scaled(b) {
            let m = self.scaled(-c, x);
            return self.sub(a, m);
        }
        if let Some((c, x)) = self.negative_scaled(a) {
            let m = self.scaled(-c, x);
            return self.sub(b, m);
        }
        // a + (-b) = a - b
        if let Node::Neg(nb) = self.node(b) {
            return self.sub(a, nb);
        }
        if let Node::Neg(na) = self.node(a) {
            return self.sub(b, na);
        }
        self.intern_commutative(Node::Add(a, b), Node::Add(b, a))
    }

    /// `a - b`, simplified.
    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => return self.constant(x - y),
            (Some(0.0), _) => return self.neg(b),
            (_, Some(0.0)) => return a,
            _ => {}
        }
        if a == b {
            return self.constant(0.0);
        }
        // a - (-c) = a + c, so no literal is ever subtracted as a negative number.
        if let Some(y) = self.as_const(b) {
            if y < 0.0 {
                let c = self.constant(-y);
                return self.add(a, c);
            }
        }
        if let Node::Neg(nb) = self.node(b) {
            return self.add(a, nb);
        }
        if let Some((c, x)) = self.negative_scaled(b) {
            let m = self.scaled(-c, x);
            return self.add(a, m);
        }
        self.intern(Node::Sub(a, b))
    }

    /// `a * b`, simplified.
    pub fn mul(&mut self, a: Id, b: Id) -> Id {
        // Constant first.
        let (a, b) = match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => return self.constant(x * y),
            (None, Some(_)) => (b, a),
            _ => (a, b),
        };
        if let Some(c) = self.as_const(a) {
            if c == 0.0 {
                return a;
            }
            if c == 1.0 {
                return b;
            }
            if c == -1.0 {
                return self.neg(b);
            }
            match self.node(b) {
                // c * (d * x) = (c d) * x
                Node::Mul(d, x) if self.as_const(d).is_some() => {
                    let cd = self.constant(c * self.as_const(d).unwrap_or(1.0));
                    return self.mul(cd, x);
                }
                // c * (-x) = (-c) * x
                Node::Neg(x) => {
                    let nc = self.constant(-c);
                    return self.mul(nc, x);
                }
                _ => {}
            }
            return self.intern(Node::Mul(a, b));
        }
        // (-x) * y = -(x y)
        if let Node::Neg(x) = self.node(a) {
            let p = self.mul(x, b);
            return self.neg(p);
        }
        if let Node::Neg(y) = self.node(b) {
            let p = self.mul(a, y);
            return self.neg(p);
        }
        // Pull constant factors out: (c x) * y = c (x y).
        if let Node::Mul(c, x) = self.node(a) {
            if self.as_const(c).is_some() {
                let p = self.mul(x, b);
                return self.mul(c, p);
            }
        }
        if let Node::Mul(c, y) = self.node(b) {
            if self.as_const(c).is_some() {
                let p = self.mul(a, y);
                return self.mul(c, p);
            }
        }
        self.intern_commutative(Node::Mul(a, b), Node::Mul(b, a))
    }

    /// `(c, x)` when `id` is `c * x` with a negative constant `c`.
    fn negative_scaled(&self, id: Id) -> Option<(f64, Id)> {
        match self.node(id) {
            Node::Mul(c, x) => self.as_const(c).filter(|&c| c < 0.0).map(|c| (c, x)),
            _ => None,
        }
    }

    fn scaled(&mut self, c: f64, x: Id) -> Id {
        let c = self.constant(c);
        self.mul(c, x)
    }

    /// `-a`, simplified.
    pub fn neg(&mut self, a: Id) -> Id {
        if let Some(x) = self.as_const(a) {
            return self.constant(-x);
        }
        match self.node(a) {
            Node::Neg(x) => x,
            Node::Mul(c, x) if self.as_const(c).is_some() => {
                let nc = self.constant(-self.as_const(c).unwrap_or(0.0));
                self.mul(nc, x)
            }
            Node::Sub(x, y) => self.sub(y, x),
            _ => self.intern(Node::Neg(a)),
        }
    }

    /// `a * a`.
    pub fn square(&mut self, a: Id) -> Id {
        self.mul(a, a)
    }

    /// `sin(a)`.
    pub fn sin(&mut self, a: Id) -> Id {
        match self.as_const(a) {
            Some(x) => self.constant(x.sin()),
            None => self.intern(Node::Sin(a)),
        }
    }

    /// `cos(a)`.
    pub fn cos(&mut self, a: Id) -> Id {
        match self.as_const(a) {
            Some(x) => self.constant(x.cos()),
            None => self.intern(Node::Cos(a)),
        }
    }

    /// `wrap_angle(a)`.
    pub fn wrap(&mut self, a: Id) -> Id {
        match self.as_const(a) {
            Some(x) => self.constant(wrap_angle(x)),
            None => match self.node(a) {
                Node::Wrap(_) => a,
                _ => self.intern(Node::Wrap(a)),
            },
        }
    }

    /// `e^a`.
    pub fn exp(&mut self, a: Id) -> Id {
        match self.as_const(a) {
            Some(x) => self.constant(x.exp()),
            None => self.intern(Node::Exp(a)),
        }
    }

    /// `ln(a)`; `ln(e^x) = x`. A constant `a <= 0` folds to a non-finite constant, which
    /// [`Graph::non_finite`] reports.
    pub fn ln(&mut self, a: Id) -> Id {
        match (self.as_const(a), self.node(a)) {
            (Some(x), _) => self.constant(x.ln()),
            (None, Node::Exp(x)) => x,
            _ => self.intern(Node::Ln(a)),
        }
    }

    /// `1 / a`; `1 / (1 / x) = x`. A constant 0 folds to a non-finite constant.
    pub fn recip(&mut self, a: Id) -> Id {
        match (self.as_const(a), self.node(a)) {
            (Some(x), _) => self.constant(1.0 / x),
            (None, Node::Recip(x)) => x,
            _ => self.intern(Node::Recip(a)),
        }
    }

    /// Sum of many terms (zero for none).
    pub fn sum(&mut self, terms: impl IntoIterator<Item = Id>) -> Id {
        let mut acc = self.constant(0.0);
        for t in terms {
            acc = self.add(acc, t);
        }
        acc
    }

    /// Exact partial derivative of `e` with respect to `var`.
    ///
    /// `memo` caches derivatives for this `var`: pass one fresh map per variable and reuse it across
    /// expressions so shared subexpressions are differentiated once.
    pub fn diff(&mut self, e: Id, var: Input, memo: &mut HashMap<Id, Id>) -> Id {
        if let Some(&d) = memo.get(&e) {
            return d;
        }
        let d = match self.node(e) {
            Node::Const(_) => self.constant(0.0),
            Node::Input(i) => self.constant(if i == var { 1.0 } else { 0.0 }),
            Node::Add(a, b) => {
                let da = self.diff(a, var, memo);
                let db = self.diff(b, var, memo);
                self.add(da, db)
            }
            Node::Sub(a, b) => {
                let da = self.diff(a, var, memo);
                let db = self.diff(b, var, memo);
                self.sub(da, db)
            }
            Node::Mul(a, b) => {
                let da = self.diff(a, var, memo);
                let db = self.diff(b, var, memo);
                let l = self.mul(da, b);
                let r = self.mul(a, db);
                self.add(l, r)
            }
            Node::Neg(a) => {
                let da = self.diff(a, var, memo);
                self.neg(da)
            }
            Node::Sin(a) => {
                let da = self.diff(a, var, memo);
                let c = self.cos(a);
                self.mul(c, da)
            }
            Node::Cos(a) => {
                let da = self.diff(a, var, memo);
                let s = self.sin(a);
                let ns = self.neg(s);
                self.mul(ns, da)
            }
            Node::Wrap(a) => self.diff(a, var, memo),
            Node::Exp(a) => {
                let da = self.diff(a, var, memo);
                self.mul(e, da)
            }
            Node::Ln(a) => {
                let da = self.diff(a, var, memo);
                let r = self.recip(a);
                self.mul(r, da)
            }
            Node::Recip(a) => {
                // d(1/a) = -(1/a)^2 da
                let da = self.diff(a, var, memo);
                let r2 = self.square(e);
                let t = self.mul(r2, da);
                self.neg(t)
            }
        };
        memo.insert(e, d);
        d
    }

    /// Evaluates every node up to the largest of `outputs`, reading inputs through `input`.
    ///
    /// This is the reference interpreter: tests compare it with the emitted code, and the generic
    /// solver path can evaluate graphs with it when no code was generated.
    pub fn eval(&self, outputs: &[Id], input: &dyn Fn(Input) -> f64) -> Vec<f64> {
        let last = outputs.iter().map(|o| o.index() + 1).max().unwrap_or(0);
        let mut v = vec![0.0; last];
        for k in 0..last {
            v[k] = match self.nodes[k] {
                Node::Const(bits) => f64::from_bits(bits),
                Node::Input(i) => input(i),
                Node::Add(a, b) => v[a.index()] + v[b.index()],
                Node::Sub(a, b) => v[a.index()] - v[b.index()],
                Node::Mul(a, b) => v[a.index()] * v[b.index()],
                Node::Neg(a) => -v[a.index()],
                Node::Sin(a) => v[a.index()].sin(),
                Node::Cos(a) => v[a.index()].cos(),
                Node::Wrap(a) => wrap_angle(v[a.index()]),
                Node::Exp(a) => v[a.index()].exp(),
                Node::Ln(a) => v[a.index()].ln(),
                Node::Recip(a) => 1.0 / v[a.index()],
            };
        }
        outputs.iter().map(|o| v[o.index()]).collect()
    }

    /// Children of a node, in order.
    pub fn children(&self, id: Id) -> impl Iterator<Item = Id> {
        let (a, b) = match self.node(id) {
            Node::Const(_) | Node::Input(_) => (None, None),
            Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) => (Some(a), Some(b)),
            Node::Neg(a)
            | Node::Sin(a)
            | Node::Cos(a)
            | Node::Wrap(a)
            | Node::Exp(a)
            | Node::Ln(a)
            | Node::Recip(a) => (Some(a), None),
        };
        a.into_iter().chain(b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn w(i: u16) -> Input {
        Input { arg: Arg::W, index: i }
    }

    #[test]
    fn folds_and_shares() {
        let mut g = Graph::new();
        let x = g.input(Arg::W, 0);
        let y = g.input(Arg::W, 1);
        let a = g.add(x, y);
        let b = g.add(y, x);
        assert_eq!(a, b, "commutative nodes are shared in either operand order");
        let zero = g.constant(0.0);
        assert_eq!(g.mul(zero, x), zero);
        let one = g.constant(1.0);
        assert_eq!(g.mul(x, one), x);
        assert_eq!(g.sub(x, x), zero);
        let c2 = g.constant(2.0);
        let c3 = g.constant(3.0);
        let six = g.mul(c2, c3);
        assert_eq!(g.as_const(six), Some(6.0));
        let nx = g.neg(x);
        assert_eq!(g.neg(nx), x);
        let s = g.sin(c2);
        assert_eq!(g.as_const(s), Some(2f64.sin()));
    }

    #[test]
    fn derivatives_of_the_unicycle() {
        // f = x + dt v cos(theta)
        let mut g = Graph::new();
        let x = g.input(Arg::W, 0);
        let th = g.input(Arg::W, 1);
        let v = g.input(Arg::W, 2);
        let dt = g.constant(0.1);
        let c = g.cos(th);
        let vc = g.mul(v, c);
        let dvc = g.mul(dt, vc);
        let f = g.add(x, dvc);
        let mut memo = HashMap::new();
        let dth = g.diff(f, w(1), &mut memo);
        let mut memo = HashMap::new();
        let dx = g.diff(f, w(0), &mut memo);
        assert_eq!(g.as_const(dx), Some(1.0));
        let vals = g.eval(&[dth], &|i| [0.3, 0.7, 2.0][i.index as usize]);
        assert!((vals[0] + 0.1 * 2.0 * 0.7f64.sin()).abs() < 1e-15);
        let mut memo = HashMap::new();
        let d2 = g.diff(dth, w(0), &mut memo);
        assert!(g.is_zero(d2), "structural zero propagates");
    }

    /// Issue 13: `d_safe: 1e155` squared panicked here (`non-finite constant inf`); now the
    /// overflow is recorded and emission reports it.
    #[test]
    fn overflowing_constants_are_recorded_not_panics() {
        let mut g = Graph::new();
        let d = g.constant(1e155);
        let d2 = g.square(d);
        assert_eq!(g.as_const(d2), Some(f64::INFINITY));
        assert_eq!(g.non_finite(), Some(f64::INFINITY));
        let mut fine = Graph::new();
        let one = fine.constant(1e150);
        let _ = fine.mul(one, one);
        assert_eq!(fine.non_finite(), None);
    }

    #[test]
    fn building_twice_gives_the_same_graph() {
        let build = || {
            let mut g = Graph::new();
            let a = g.input(Arg::W, 0);
            let b = g.input(Arg::P, 0);
            let d = g.sub(a, b);
            let e = g.wrap(d);
            let e2 = g.square(e);
            let mut memo = HashMap::new();
            let de = g.diff(e2, w(0), &mut memo);
            (g.nodes.clone(), de)
        };
        assert_eq!(build(), build());
    }
}
