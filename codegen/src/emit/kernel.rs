//! One kernel as straight-line code: the graph nodes it needs, each emitted once (a node used
//! more than once bound to a `let`, one used once inlined into its user), `sin_cos` for a sine
//! and cosine of one argument, and only the structural nonzeros written.

use std::borrow::Cow;
use std::collections::{BTreeMap, BTreeSet};

use proc_macro2::{Ident, Literal, TokenStream};
use quote::{format_ident, quote};

use mpc_spec::Problem;

use super::{EmitError, OpCount};
use crate::ocp::Sizes;
use crate::sym::{Arg, Graph, Id, Node};

/// One parameter of a kernel.
pub(super) struct Param {
    pub(super) name: &'static str,
    pub(super) arg: Option<Arg>,
    pub(super) len: &'static str,
}

impl Param {
    pub(super) fn input(name: &'static str, arg: Arg, len: &'static str) -> Param {
        Param { name, arg: Some(arg), len }
    }
    pub(super) fn output(name: &'static str, len: &'static str) -> Param {
        Param { name, arg: None, len }
    }
}

#[derive(Clone, Copy)]
pub(super) enum Index {
    Flat(usize),
    At(&'static str, usize, usize),
}

#[derive(Clone, Copy)]
pub(super) struct Write {
    pub(super) target: &'static str,
    pub(super) index: Index,
    pub(super) id: Id,
}

pub(super) struct KernelDef {
    pub(super) name: Cow<'static, str>,
    pub(super) doc: Cow<'static, str>,
    pub(super) params: Vec<Param>,
    pub(super) ret: Option<Id>,
    pub(super) writes: Vec<Write>,
}

/// Readable local names for kernel inputs.
pub(super) struct InputNames {
    w: Vec<String>,
    p: Vec<String>,
}

impl InputNames {
    pub(super) fn new(problem: &Problem, sz: Sizes) -> InputNames {
        let lower = |s: &str| s.to_lowercase();
        let mut w: Vec<String> = problem.states.iter().map(|s| format!("x_{}", lower(&s.name))).collect();
        w.extend(problem.controls.iter().map(|c| format!("u_{}", lower(&c.name))));
        w.extend(problem.states.iter().take(sz.ns).map(|s| format!("s_{}", lower(&s.name))));
        let mut p: Vec<String> = problem.states.iter().map(|s| format!("xref_{}", lower(&s.name))).collect();
        let axes = ["x", "y", "z"];
        for j in 0..sz.nobs {
            for a in &axes[..sz.obs_dim] {
                p.push(format!("o{j}_{a}"));
            }
        }
        for j in 0..sz.nobs {
            for a in &axes[..sz.obs_dim] {
                p.push(format!("o{j}_next_{a}"));
            }
        }
        if sz.nt == 7 {
            for a in ["x", "y", "z", "qw", "qx", "qy", "qz"] {
                p.push(format!("target_{a}"));
            }
        }
        InputNames { w, p }
    }
}

/// Shared temporaries per kernel above which they go into one local array instead of `let`s.
const MAX_LETS: usize = 400;

/// Precedence levels used to parenthesise only where evaluation order requires it.
const PREC_SUM: u8 = 1;
const PREC_PRODUCT: u8 = 2;
const PREC_UNARY: u8 = 3;
const PREC_ATOM: u8 = 4;

struct Body<'a> {
    g: &'a Graph,
    bound: BTreeMap<Id, TokenStream>,
    input_param: BTreeMap<Arg, &'static str>,
    names: &'a InputNames,
}

impl Body<'_> {
    /// Tokens of node `id` with their precedence.
    fn expr(&self, id: Id) -> (TokenStream, u8) {
        if let Some(name) = self.bound.get(&id) {
            return (name.clone(), PREC_ATOM);
        }
        match self.g.node(id) {
            Node::Const(bits) => {
                let v = f64::from_bits(bits);
                let lit = Literal::f64_unsuffixed(v.abs());
                if v < 0.0 {
                    (quote!(-#lit), PREC_UNARY)
                } else {
                    (quote!(#lit), PREC_ATOM)
                }
            }
            Node::Input(i) => {
                let param = self.input_param.get(&i.arg).copied().unwrap_or("missing");
                let k = i.index as usize;
                let local = match i.arg {
                    Arg::W => self.names.w.get(k),
                    Arg::P => self.names.p.get(k),
                    Arg::LamPhi | Arg::LamG => None,
                };
                match local {
                    Some(n) => {
                        let n = format_ident!("{}", n);
                        (quote!(#n), PREC_ATOM)
                    }
                    None => {
                        let p = format_ident!("{}", param);
                        let k = Literal::usize_unsuffixed(k);
                        (quote!(#p[#k]), PREC_ATOM)
                    }
                }
            }
            Node::Add(a, b) => {
                let (a, b) = (self.operand(a, PREC_SUM), self.operand(b, PREC_PRODUCT));
                (quote!(#a + #b), PREC_SUM)
            }
            Node::Sub(a, b) => {
                let (a, b) = (self.operand(a, PREC_SUM), self.operand(b, PREC_PRODUCT));
                (quote!(#a - #b), PREC_SUM)
            }
            Node::Mul(a, b) => {
                let (a, b) = (self.operand(a, PREC_PRODUCT), self.operand(b, PREC_UNARY));
                (quote!(#a * #b), PREC_PRODUCT)
            }
            Node::Neg(a) => {
                let a = self.operand(a, PREC_ATOM);
                (quote!(-#a), PREC_UNARY)
            }
            Node::Sin(a) => {
                let (a, _) = self.expr(a);
                (quote!(::mpc_runtime::math::sin(#a)), PREC_ATOM)
            }
            Node::Cos(a) => {
                let (a, _) = self.expr(a);
                (quote!(::mpc_runtime::math::cos(#a)), PREC_ATOM)
            }
            Node::Wrap(a) => {
                let (a, _) = self.expr(a);
                (quote!(::mpc_runtime::math::wrap_angle(#a)), PREC_ATOM)
            }
            Node::Exp(a) => {
                let (a, _) = self.expr(a);
                (quote!(::mpc_runtime::math::exp(#a)), PREC_ATOM)
            }
            Node::Ln(a) => {
                let (a, _) = self.expr(a);
                (quote!(::mpc_runtime::math::ln(#a)), PREC_ATOM)
            }
            Node::Recip(a) => {
                let a = self.operand(a, PREC_UNARY);
                (quote!(1.0 / #a), PREC_PRODUCT)
            }
        }
    }

    fn operand(&self, id: Id, min: u8) -> TokenStream {
        let (t, p) = self.expr(id);
        if p < min {
            quote!((#t))
        } else {
            t
        }
    }
}

/// Emits one kernel function.
pub(super) fn kernel(
    g: &Graph,
    k: &KernelDef,
    names: &InputNames,
) -> Result<(TokenStream, OpCount), EmitError> {
    // Outputs that are structural nonzeros.
    let writes: Vec<&Write> = k.writes.iter().filter(|w| !g.is_zero(w.id)).collect();
    let roots: Vec<Id> = writes.iter().map(|w| w.id).chain(k.ret).collect();
    let (needed, uses) = needed_nodes(g, &roots);
    let (used_args, input_bindings) = input_bindings(g, k, names, &needed);

    let mut body = Body {
        g,
        bound: BTreeMap::new(),
        input_param: k.params.iter().filter_map(|p| p.arg.map(|a| (a, p.name))).collect(),
        names,
    };
    let (mut stmts, ops) = statements(&mut body, &needed, &uses);
    for w in &writes {
        let target = format_ident!("{}", w.target);
        let (e, _) = body.expr(w.id);
        let index = match w.index {
            Index::Flat(i) => {
                let i = Literal::usize_unsuffixed(i);
                quote!(#i)
            }
            Index::At(helper, r, c) => {
                let helper = format_ident!("{}", helper);
                let (r, c) = (Literal::usize_unsuffixed(r), Literal::usize_unsuffixed(c));
                quote!(#helper(#r, #c))
            }
        };
        stmts.push(quote!(#target[#index] = #e;));
    }
    let written: BTreeSet<&str> = writes.iter().map(|w| w.target).collect();
    let params = params(k, &used_args, &written);
    let (ret_ty, ret_expr) = match k.ret {
        Some(r) => {
            let (e, _) = body.expr(r);
            (quote!(-> f64), quote!(#e))
        }
        None => (quote!(), quote!()),
    };
    let name = format_ident!("{}", k.name);
    let doc = k.doc.as_ref();
    let ops_doc = format!("Operations: {ops}.");
    Ok((
        quote! {
            #[doc = #doc]
            #[doc = ""]
            #[doc = #ops_doc]
            #[inline]
            pub fn #name(#(#params),*) #ret_ty {
                #(#input_bindings)*
                #(#stmts)*
                #ret_expr
            }
        },
        ops,
    ))
}

/// The nodes the `roots` need, and how often each is used (by needed nodes and by the roots).
fn needed_nodes(g: &Graph, roots: &[Id]) -> (BTreeSet<Id>, BTreeMap<Id, usize>) {
    let mut needed = BTreeSet::new();
    let mut stack = roots.to_vec();
    while let Some(id) = stack.pop() {
        if needed.insert(id) {
            stack.extend(g.children(id));
        }
    }
    let mut uses: BTreeMap<Id, usize> = BTreeMap::new();
    for &id in &needed {
        for c in g.children(id) {
            *uses.entry(c).or_default() += 1;
        }
    }
    for &r in roots {
        *uses.entry(r).or_default() += 1;
    }
    (needed, uses)
}

/// Which inputs are read (for the unused parameters' names), and a local binding of each read
/// entry that has a readable name.
fn input_bindings(
    g: &Graph,
    k: &KernelDef,
    names: &InputNames,
    needed: &BTreeSet<Id>,
) -> (BTreeSet<Arg>, Vec<TokenStream>) {
    let mut used_args = BTreeSet::new();
    let mut input_bindings = Vec::new();
    for &id in needed {
        if let Node::Input(i) = g.node(id) {
            used_args.insert(i.arg);
            let param = k.params.iter().find(|p| p.arg == Some(i.arg)).map(|p| p.name).unwrap_or("missing");
            let local = match i.arg {
                Arg::W => names.w.get(i.index as usize),
                Arg::P => names.p.get(i.index as usize),
                _ => None,
            };
            if let Some(local) = local {
                let local = format_ident!("{}", local);
                let p = format_ident!("{}", param);
                let idx = Literal::usize_unsuffixed(i.index as usize);
                input_bindings.push(quote!(let #local = #p[#idx];));
            }
        }
    }
    (used_args, input_bindings)
}

/// The statements that bind the shared temporaries (and the `sin_cos` pairs), in node order,
/// with the kernel's operation count. `body.bound` gets each bound node's name.
fn statements(
    body: &mut Body<'_>,
    needed: &BTreeSet<Id>,
    uses: &BTreeMap<Id, usize>,
) -> (Vec<TokenStream>, OpCount) {
    let g = body.g;
    let mut ops = OpCount::default();
    let mut stmts = Vec::new();
    let mut temp = 0usize;
    let is_op = |id: Id| !matches!(g.node(id), Node::Const(_) | Node::Input(_));
    // sin and cos of one argument, both needed: one sin_cos.
    let mut trig_pairs: BTreeMap<Id, (Option<Id>, Option<Id>)> = BTreeMap::new();
    for &id in needed {
        match g.node(id) {
            Node::Sin(a) => trig_pairs.entry(a).or_default().0 = Some(id),
            Node::Cos(a) => trig_pairs.entry(a).or_default().1 = Some(id),
            _ => {}
        }
    }
    // Shared temporaries are `let`s, unless there are so many that rustc's debug info, which
    // nests one lexical scope per `let`, would recurse too deep (it overflows its stack at some
    // thousands): then they are the entries of one local array, `t[i]`.
    let shared = needed
        .iter()
        .filter(|&&id| {
            is_op(id)
                && uses.get(&id).copied().unwrap_or(0) > 1
                && !matches!(g.node(id), Node::Sin(a) | Node::Cos(a)
                    if matches!(trig_pairs.get(&a), Some((Some(_), Some(_)))))
        })
        .count();
    let as_array = shared > MAX_LETS;
    if as_array {
        let len = Literal::usize_unsuffixed(shared);
        stmts.push(quote!(let mut t = [0.0f64; #len];));
    }
    let mut slot = 0usize;
    for &id in needed {
        if !is_op(id) {
            continue;
        }
        match g.node(id) {
            Node::Add(..) | Node::Sub(..) => ops.add += 1,
            Node::Mul(..) => ops.mul += 1,
            Node::Neg(_) => ops.neg += 1,
            Node::Wrap(_) => ops.wrap += 1,
            Node::Exp(_) | Node::Ln(_) => ops.elementary += 1,
            Node::Recip(_) => ops.div += 1,
            Node::Sin(a) | Node::Cos(a) => {
                if let Some(&(Some(s), Some(c))) = trig_pairs.get(&a) {
                    if body.bound.contains_key(&id) {
                        continue;
                    }
                    let sn = format_ident!("sin_{}", temp);
                    let cs = format_ident!("cos_{}", temp);
                    temp += 1;
                    let (arg, _) = body.expr(a);
                    stmts.push(quote!(let (#sn, #cs) = ::mpc_runtime::math::sin_cos(#arg);));
                    body.bound.insert(s, quote!(#sn));
                    body.bound.insert(c, quote!(#cs));
                    ops.trig += 1;
                    continue;
                }
                ops.trig += 1;
            }
            Node::Const(_) | Node::Input(_) => {}
        }
        if uses.get(&id).copied().unwrap_or(0) > 1 {
            let (e, _) = body.expr(id);
            if as_array {
                let i = Literal::usize_unsuffixed(slot);
                slot += 1;
                stmts.push(quote!(t[#i] = #e;));
                body.bound.insert(id, quote!(t[#i]));
            } else {
                let t = format_ident!("t{}", temp);
                temp += 1;
                stmts.push(quote!(let #t = #e;));
                body.bound.insert(id, quote!(#t));
            }
        }
    }
    (stmts, ops)
}

/// The kernel's parameters: inputs as `&[f64; len]`, outputs as `&mut [f64; len]`, each named
/// with a leading `_` when the kernel does not use it.
fn params(k: &KernelDef, used_args: &BTreeSet<Arg>, written: &BTreeSet<&str>) -> Vec<TokenStream> {
    k.params
        .iter()
        .map(|p| {
            let used = match p.arg {
                Some(a) => used_args.contains(&a),
                None => written.contains(p.name),
            };
            let name = if used { format_ident!("{}", p.name) } else { format_ident!("_{}", p.name) };
            let len: TokenStream = p.len.parse().unwrap_or_default();
            if p.arg.is_some() {
                quote!(#name: &[f64; #len])
            } else {
                quote!(#name: &mut [f64; #len])
            }
        })
        .collect()
}

/// The trait method forwarding slices to the array kernel.
pub(super) fn trait_forward(k: &KernelDef) -> TokenStream {
    let name = format_ident!("{}", k.name);
    let args: Vec<TokenStream> = k
        .params
        .iter()
        .map(|p| {
            let n = format_ident!("{}", p.name);
            if p.arg.is_some() {
                quote!(#n: &[f64])
            } else {
                quote!(#n: &mut [f64])
            }
        })
        .collect();
    let names: Vec<Ident> = k.params.iter().map(|p| format_ident!("{}", p.name)).collect();
    let conversions: Vec<TokenStream> = names.iter().map(|n| quote!(#n.try_into())).collect();
    let oks: Vec<TokenStream> = names.iter().map(|n| quote!(Ok(#n))).collect();
    if k.ret.is_some() {
        quote! {
            #[inline]
            fn #name(#(#args),*) -> f64 {
                match (#(#conversions),*) {
                    (#(#oks),*) => kernels::#name(#(#names),*),
                    _ => f64::NAN,
                }
            }
        }
    } else {
        quote! {
            #[inline]
            fn #name(#(#args),*) {
                if let (#(#oks),*) = (#(#conversions),*) {
                    kernels::#name(#(#names),*);
                }
            }
        }
    }
}
