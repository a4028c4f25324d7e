//! The flattened tapes agree with the reference interpreter `Graph::eval` on random points.

mod common;

use mpc_codegen::ocp;
use mpc_codegen::sym::{Arg, Id};
use mpc_generic::tape::{Inputs, Tape};

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 8.0 - 4.0
    }
}

fn check(spec: &str) {
    let problem = common::load(spec);
    let f = ocp::build(&problem);
    let sz = f.sizes;
    let mut groups: Vec<(&str, Vec<Id>)> = vec![
        ("phi", f.phi.clone()),
        ("g", f.g.clone()),
        ("cost", vec![f.cost]),
        ("cost_grad", f.cost_grad.clone()),
        ("phi_jac", f.phi_jac.clone()),
        ("g_jac", f.g_jac.clone()),
        ("hess", f.hess.clone()),
        ("terminal", vec![f.terminal]),
        ("terminal_grad", f.terminal_grad.clone()),
        ("terminal_hess", f.terminal_hess.clone()),
    ];
    let mut all = Vec::new();
    for (_, ids) in &groups {
        all.extend(ids.iter().copied());
    }
    groups.push(("all", all));
    let mut rng = Lcg(42);
    for (name, ids) in &groups {
        let mut tape = Tape::new(&f.graph, ids);
        let mut out = vec![0.0; ids.len()];
        for _ in 0..50 {
            let w: Vec<f64> = (0..sz.nw).map(|_| rng.next()).collect();
            let p: Vec<f64> = (0..sz.np).map(|_| rng.next()).collect();
            let lp: Vec<f64> = (0..sz.nx).map(|_| rng.next()).collect();
            let lg: Vec<f64> = (0..sz.ng).map(|_| rng.next()).collect();
            tape.eval(&Inputs { w: &w, p: &p, lam_phi: &lp, lam_g: &lg }, &mut out);
            let reference = f.graph.eval(ids, &|i| match i.arg {
                Arg::W => w[i.index as usize],
                Arg::P => p[i.index as usize],
                Arg::LamPhi => lp[i.index as usize],
                Arg::LamG => lg[i.index as usize],
            });
            for (k, (a, b)) in out.iter().zip(&reference).enumerate() {
                assert!(
                    a.to_bits() == b.to_bits() || (a - b).abs() <= 1e-14 * (1.0 + b.abs()),
                    "{spec} {name}[{k}]: {a} vs {b}"
                );
            }
        }
        assert!(tape.ops() <= f.graph.len());
    }
}

#[test]
fn tape_matches_graph_eval_fetch_seed() {
    check("fetch_seed.yaml");
}

#[test]
fn tape_matches_graph_eval_tiago() {
    check("tiago.yaml");
}
