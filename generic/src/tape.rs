//! A flattened evaluator for expression graphs: only the nodes some outputs need, in topological
//! order, with operands as slots of one preallocated buffer.

use mpc_codegen::sym::{Arg, Graph, Id, Node};
use mpc_runtime::math::wrap_angle;

#[derive(Debug, Clone, Copy)]
enum Op {
    Const(f64),
    Input(Arg, usize),
    Add(u32, u32),
    Sub(u32, u32),
    Mul(u32, u32),
    Neg(u32),
    Sin(u32),
    Cos(u32),
    Wrap(u32),
    Exp(u32),
    Ln(u32),
    Recip(u32),
}

/// The argument vectors a [`Tape`] reads. An input index past the end of its slice reads 0.
#[derive(Debug, Clone, Copy, Default)]
pub struct Inputs<'a> {
    /// The stage vector `w` (or the state in terminal kernels).
    pub w: &'a [f64],
    /// Stage parameters.
    pub p: &'a [f64],
    /// Multipliers of the dynamics rows.
    pub lam_phi: &'a [f64],
    /// Multipliers of the soft rows.
    pub lam_g: &'a [f64],
}

impl Inputs<'_> {
    fn read(&self, arg: Arg, index: usize) -> f64 {
        let v = match arg {
            Arg::W => self.w,
            Arg::P => self.p,
            Arg::LamPhi => self.lam_phi,
            Arg::LamG => self.lam_g,
        };
        v.get(index).copied().unwrap_or(0.0)
    }
}

/// A compiled list of outputs of a [`Graph`], evaluated without allocating.
#[derive(Debug, Clone)]
pub struct Tape {
    ops: Vec<Op>,
    outputs: Vec<u32>,
    buf: Vec<f64>,
}

impl Tape {
    /// Compiles the nodes that `outputs` depend on.
    pub fn new(graph: &Graph, outputs: &[Id]) -> Tape {
        let mut needed = vec![false; graph.len()];
        let mut stack: Vec<Id> = outputs.to_vec();
        let mut ids = Vec::new();
        while let Some(id) = stack.pop() {
            if needed[id.index()] {
                continue;
            }
            needed[id.index()] = true;
            ids.push(id);
            stack.extend(graph.children(id));
        }
        ids.sort_unstable();
        let mut slot = vec![u32::MAX; graph.len()];
        let mut ops = Vec::with_capacity(ids.len());
        for (k, &id) in ids.iter().enumerate() {
            slot[id.index()] = k as u32;
            let s = |c: Id| slot[c.index()];
            ops.push(match graph.node(id) {
                Node::Const(bits) => Op::Const(f64::from_bits(bits)),
                Node::Input(i) => Op::Input(i.arg, i.index as usize),
                Node::Add(a, b) => Op::Add(s(a), s(b)),
                Node::Sub(a, b) => Op::Sub(s(a), s(b)),
                Node::Mul(a, b) => Op::Mul(s(a), s(b)),
                Node::Neg(a) => Op::Neg(s(a)),
                Node::Sin(a) => Op::Sin(s(a)),
                Node::Cos(a) => Op::Cos(s(a)),
                Node::Wrap(a) => Op::Wrap(s(a)),
                Node::Exp(a) => Op::Exp(s(a)),
                Node::Ln(a) => Op::Ln(s(a)),
                Node::Recip(a) => Op::Recip(s(a)),
            });
        }
        let outputs = outputs.iter().map(|o| slot[o.index()]).collect();
        Tape { buf: vec![0.0; ops.len()], ops, outputs }
    }

    /// Number of outputs.
    pub fn len(&self) -> usize {
        self.outputs.len()
    }

    /// Whether the tape has no outputs.
    pub fn is_empty(&self) -> bool {
        self.outputs.is_empty()
    }

    /// Number of operations evaluated per call.
    pub fn ops(&self) -> usize {
        self.ops.len()
    }

    /// Evaluates every output into `out` (which holds at least [`Tape::len`] entries; extra
    /// entries are left alone, missing ones are skipped).
    pub fn eval(&mut self, inputs: &Inputs<'_>, out: &mut [f64]) {
        let v = &mut self.buf;
        for k in 0..self.ops.len() {
            let r = match self.ops[k] {
                Op::Const(c) => c,
                Op::Input(arg, i) => inputs.read(arg, i),
                Op::Add(a, b) => v[a as usize] + v[b as usize],
                Op::Sub(a, b) => v[a as usize] - v[b as usize],
                Op::Mul(a, b) => v[a as usize] * v[b as usize],
                Op::Neg(a) => -v[a as usize],
                Op::Sin(a) => v[a as usize].sin(),
                Op::Cos(a) => v[a as usize].cos(),
                Op::Wrap(a) => wrap_angle(v[a as usize]),
                Op::Exp(a) => v[a as usize].exp(),
                Op::Ln(a) => v[a as usize].ln(),
                Op::Recip(a) => 1.0 / v[a as usize],
            };
            v[k] = r;
        }
        for (o, &s) in out.iter_mut().zip(&self.outputs) {
            *o = v[s as usize];
        }
    }
}
