//! `mpc check`: the resolved problem, as a table a person can read.

use mpc_codegen::Generated;
use mpc_spec::{ControlKind, StateKind};

fn bound(lo: f64, hi: f64) -> String {
    if lo == f64::NEG_INFINITY && hi == f64::INFINITY {
        "free".into()
    } else {
        format!("[{lo}, {hi}]")
    }
}

/// Prints the resolved problem: states, controls, limits, sizes, nonzeros, kernels, timing.
pub fn print_check(g: &Generated) {
    let p = &g.problem;
    let sz = mpc_codegen::ocp::Sizes::of(p);
    println!("spec `{}`: robot `{}`, {:?} base — OK", p.spec_path.display(), p.name, p.base);
    println!("inputs: {}", p.inputs.iter().map(|i| i.display().to_string()).collect::<Vec<_>>().join(", "));
    println!();
    println!("states (NX = {}):", sz.nx);
    println!("  {:>3}  {:<22} {:<12} {:>8} {:>8}  {:<24} wraps", "#", "name", "kind", "Q", "Q_N", "bound");
    for (i, s) in p.states.iter().enumerate() {
        let kind = match s.kind {
            StateKind::BaseX => "base x".to_string(),
            StateKind::BaseY => "base y".to_string(),
            StateKind::BaseHeading => "heading".to_string(),
            StateKind::Joint(t) => format!("{t:?}").to_lowercase(),
        };
        let b = if s.bounded { bound(s.position_lower, s.position_upper) } else { "free".into() };
        println!(
            "  {:>3}  {:<22} {:<12} {:>8} {:>8}  {:<24} {}",
            i,
            s.name,
            kind,
            s.weight,
            s.terminal_weight,
            b,
            if s.wraps { "yes" } else { "" }
        );
    }
    println!();
    println!("controls (NU = {}):", sz.nu);
    println!("  {:>3}  {:<22} {:<12} {:>8}  bound", "#", "name", "kind", "R");
    for (i, c) in p.controls.iter().enumerate() {
        let kind = match c.kind {
            ControlKind::BaseForward => "forward".to_string(),
            ControlKind::BaseVx => "body vx".to_string(),
            ControlKind::BaseVy => "body vy".to_string(),
            ControlKind::BaseYawRate => "yaw rate".to_string(),
            ControlKind::JointVelocity { state } => format!("d/dt x[{state}]"),
        };
        println!("  {:>3}  {:<22} {:<12} {:>8}  {}", i, c.name, kind, c.weight, bound(c.lower, c.upper));
    }
    if !p.mimics.is_empty() {
        println!();
        println!("mimic joints (not decision variables):");
        for m in &p.mimics {
            println!("  {} = {} * {} + {}", m.name, m.multiplier, m.leader, m.offset);
        }
    }
    println!();
    println!("horizon: N = {}, dt = {} s", sz.n, p.dt);
    match &p.dynamics_slack {
        Some(s) => {
            println!("dynamics slacks: NS = {} in [{}, {}], alpha1 = {}", sz.ns, s.lower, s.upper, s.weight)
        }
        None => println!("dynamics slacks: none (exact dynamics)"),
    }
    match &p.obstacles {
        Some(o) => println!(
            "obstacles: {} points x {} clearance point(s) = NG = {} rows on stages 0..{}; d_safe = {} m, gamma = {}, alpha2 = {}, voxel {} m",
            o.count,
            o.points.len(),
            sz.ng,
            o.stages,
            o.d_safe,
            o.gamma,
            o.slack_weight,
            o.voxel_size
        ),
        None => println!("obstacles: none"),
    }
    println!("terminal cost: {}", if p.has_terminal_cost { "yes" } else { "no" });
    let s = &p.solver;
    println!(
        "solver: tol {}, acceptable {}, max {} iterations, time limit {} s",
        s.tolerance, s.acceptable_tolerance, s.max_iterations, s.time_limit
    );
    println!();
    println!("sizes: NW = {} (x, u, s), NP = {} parameters per stage", sz.nw, sz.np);
    println!("nonzeros per block:");
    for (name, nz, dense) in &g.stats.blocks {
        println!("  {name:<20} {nz:>5} / {dense:<5}");
    }
    println!("kernels:");
    for (name, ops) in &g.stats.kernel_ops {
        println!("  {name:<20} {ops}");
    }
    println!();
    println!(
        "generated {} lines from {} graph nodes in {:.1} ms (spec {:.1} ms, build + differentiate + emit {:.1} ms)",
        g.stats.lines,
        g.graph_nodes,
        (g.load_time + g.generate_time).as_secs_f64() * 1e3,
        g.load_time.as_secs_f64() * 1e3,
        g.generate_time.as_secs_f64() * 1e3
    );
}
