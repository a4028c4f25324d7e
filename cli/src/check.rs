//! `mpc`: check a whole-body MPC spec, or generate its Rust module.
//!
//! ```text
//! mpc check SPEC [--urdf URDF]               validate and print the resolved problem
//! mpc generate SPEC -o FILE [--urdf URDF]    write the generated module
//! ```

use std::path::PathBuf;
use std::process::ExitCode;

use mpc_codegen::{Builder, Generated};
use mpc_spec::{ControlKind, StateKind};

const USAGE: &str = "usage:
  mpc check SPEC [--urdf URDF]              validate SPEC and print the resolved problem
  mpc generate SPEC -o FILE [--urdf URDF]   write the generated Rust module to FILE";

struct Args {
    command: String,
    spec: PathBuf,
    out: Option<PathBuf>,
    urdf: Option<PathBuf>,
}

fn parse(mut it: impl Iterator<Item = String>) -> Result<Args, String> {
    let command = it.next().ok_or("no command given")?;
    if command != "check" && command != "generate" {
        return Err(format!("unknown command `{command}`"));
    }
    let (mut spec, mut out, mut urdf) = (None, None, None);
    while let Some(a) = it.next() {
        match a.as_str() {
            "-o" | "--out" => out = Some(PathBuf::from(it.next().ok_or("`-o` needs a file")?)),
            "--urdf" => urdf = Some(PathBuf::from(it.next().ok_or("`--urdf` needs a file")?)),
            s if s.starts_with('-') => return Err(format!("unknown option `{s}`")),
            s if spec.is_none() => spec = Some(PathBuf::from(s)),
            s => return Err(format!("unexpected argument `{s}`")),
        }
    }
    let spec = spec.ok_or("no SPEC given")?;
    if command == "generate" && out.is_none() {
        return Err("`generate` needs `-o FILE`".into());
    }
    Ok(Args { command, spec, out, urdf })
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "-h" || a == "--help") {
        println!("{USAGE}");
        return ExitCode::SUCCESS;
    }
    let args = match parse(args.into_iter()) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    let mut builder = Builder::new().spec(&args.spec).cargo_directives(false);
    if let Some(u) = &args.urdf {
        builder = builder.urdf(u);
    }
    let generated = match builder.generate() {
        Ok(g) => g,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::FAILURE;
        }
    };
    match args.out {
        Some(out) if args.command == "generate" => {
            if let Err(e) = mpc_codegen::write_if_changed(&out, &generated.source) {
                eprintln!("{e}");
                return ExitCode::FAILURE;
            }
            println!(
                "wrote {} ({} lines, module `{}`, type `{}`) in {:.1} ms",
                out.display(),
                generated.stats.lines,
                generated.module,
                generated.type_name,
                (generated.load_time + generated.generate_time).as_secs_f64() * 1e3
            );
        }
        _ => print_check(&generated),
    }
    ExitCode::SUCCESS
}

fn bound(lo: f64, hi: f64) -> String {
    if lo == f64::NEG_INFINITY && hi == f64::INFINITY {
        "free".into()
    } else {
        format!("[{lo}, {hi}]")
    }
}

fn print_check(g: &Generated) {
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
