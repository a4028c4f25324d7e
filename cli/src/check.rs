//! `mpc check`: the resolved problem, as a table a person can read.

use mpc_codegen::Generated;
use mpc_spec::{ControlKind, StateKind};

use crate::out::outln;

/// A number printed short: six significant digits, trailing zeros dropped (`3.6`, not
/// `3.5999999999999996`; `2.74889`, `0.000001`, `10000`).
pub(crate) fn short(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let magnitude = v.abs().log10().floor() as i32;
    if !(-7..=15).contains(&magnitude) {
        let s = format!("{v:.5e}");
        let (mantissa, exponent) = s.split_once('e').unwrap_or((&s, "0"));
        let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
        return format!("{mantissa}e{exponent}");
    }
    let decimals = (5 - magnitude).clamp(0, 15) as usize;
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

fn bound(lo: f64, hi: f64) -> String {
    if lo == f64::NEG_INFINITY && hi == f64::INFINITY {
        "free".into()
    } else {
        format!("[{}, {}]", short(lo), short(hi))
    }
}

/// Prints rows as columns as wide as their widest cell (`right[i]`: right-aligned), indented by
/// two spaces, with no trailing blanks.
fn table(header: &[&str], rows: &[Vec<String>], right: &[bool]) {
    let mut width: Vec<usize> = header.iter().map(|h| h.chars().count()).collect();
    for r in rows {
        for (w, c) in width.iter_mut().zip(r) {
            *w = (*w).max(c.chars().count());
        }
    }
    let line = |cells: Vec<String>| {
        let mut out = String::from(" ");
        for (i, c) in cells.iter().enumerate() {
            let pad = width[i].saturating_sub(c.chars().count());
            out.push(' ');
            if right.get(i).copied().unwrap_or(false) {
                out.push_str(&" ".repeat(pad));
                out.push_str(c);
            } else {
                out.push_str(c);
                out.push_str(&" ".repeat(pad));
            }
            out.push(' ');
        }
        outln!("{}", out.trim_end());
    };
    line(header.iter().map(|h| h.to_string()).collect());
    for r in rows {
        line(r.clone());
    }
}

/// The obstacles' soft rows (`points x bodies = NG`) and the base's clearance points.
fn print_obstacles(p: &mpc_spec::Problem, sz: &mpc_codegen::ocp::Sizes) {
    let Some(o) = &p.obstacles else {
        outln!("obstacles: none");
        return;
    };
    let spheres = p.kinematics.as_ref().map_or(0, |k| k.spheres.len());
    let bodies = o.points.len() + spheres;
    let plural = |n: usize, what: &str| format!("{n} {what}{}", if n == 1 { "" } else { "s" });
    let of = if spheres > 0 {
        format!(" ({} + {})", plural(o.points.len(), "base point"), plural(spheres, "sphere"))
    } else {
        String::new()
    };
    outln!(
        "obstacles: {} points x {bodies} {}{of} = NG = {} soft rows on stages 0..{} (cbf_stages = {}); d_safe = {} m, gamma = {}, alpha2 = {}, voxel {} m",
        o.count,
        if bodies == 1 { "body" } else { "bodies" },
        sz.ng,
        o.stages.saturating_sub(1),
        o.stages,
        short(o.d_safe),
        short(o.gamma),
        short(o.slack_weight),
        short(o.voxel_size)
    );
    // The base's clearance points (footprint circles keep their own radius).
    if o.points.len() > 1 || o.points.iter().any(|c| c.radius.is_some()) {
        for c in &o.points {
            let mpc_spec::PointLocation::BaseFrame { x, y } = c.location;
            let how = if c.radius.is_some() { "circle" } else { "point at d_safe" };
            outln!(
                "  {} at ({}, {}) m, clear at {} m ({how})",
                c.name,
                short(x),
                short(y),
                short(c.clearance(o.d_safe))
            );
        }
    }
}

/// The end-effector task, the collision spheres and the terminal cost, as the problem has them.
fn print_tasks(p: &mpc_spec::Problem, sz: &mpc_codegen::ocp::Sizes) {
    let k = p.kinematics.as_ref();
    if let Some((k, e)) = k.and_then(|k| k.end_effector.as_ref().map(|e| (k, e))) {
        outln!(
            "end effector: `{}` + offset [{}] (link frame), from the root `{}`: position weight {}, orientation weight {} on stages 0..{}; terminal position weight {}, orientation weight {} at x_N",
            k.links[e.link].link,
            e.offset.map(short).join(", "),
            k.root,
            short(e.position_weight),
            short(e.orientation_weight),
            sz.n - 1,
            short(e.terminal_position_weight),
            short(e.terminal_orientation_weight)
        );
    }
    if let Some(k) = k.filter(|k| !k.spheres.is_empty()) {
        match &p.obstacles {
            Some(o) => outln!(
                "collision spheres ({}; the CBFs add sphere_margin {} m to each radius):",
                k.spheres.len(),
                short(o.sphere_margin)
            ),
            None => outln!(
                "collision spheres ({}; no obstacles: they keep clear of each other):",
                k.spheres.len()
            ),
        }
        // A name column when a sphere has a name.
        let named = k.spheres.iter().any(|s| s.name.is_some());
        let rows: Vec<Vec<String>> = k
            .spheres
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let mut row = vec![
                    i.to_string(),
                    k.links[s.link].link.clone(),
                    format!("[{}]", s.center.map(short).join(", ")),
                    short(s.radius),
                ];
                if named {
                    row.insert(1, s.name.clone().unwrap_or_default());
                }
                row
            })
            .collect();
        let mut header = vec!["#", "link", "centre (link frame, m)", "radius (m)"];
        let mut right = vec![true, false, false, true];
        if named {
            header.insert(1, "name");
            right.insert(1, false);
        }
        table(&header, &rows, &right);
    }
    if let Some(k) = k.filter(|k| !k.self_pairs.is_empty()) {
        outln!("{}", crate::self_pairs::heading(k));
        table(&crate::self_pairs::HEADER, &crate::self_pairs::rows(k), &crate::self_pairs::RIGHT);
    }
    let states =
        if p.has_terminal_cost { "Q_N on the states (the table's Q_N column)" } else { "none on the states" };
    let ee = k
        .and_then(|k| k.end_effector.as_ref())
        .filter(|e| e.terminal_position_weight > 0.0 || e.terminal_orientation_weight > 0.0);
    match ee {
        Some(e) => outln!(
            "terminal cost: {states}; the end effector's pose at x_N (weights {} and {})",
            short(e.terminal_position_weight),
            short(e.terminal_orientation_weight)
        ),
        None => outln!("terminal cost: {states}"),
    }
}

/// Prints the resolved problem: states, controls, limits, obstacles, tasks, sizes, nonzeros,
/// kernels, timing.
pub fn print_check(g: &Generated, shown: &str) {
    let p = &g.problem;
    let sz = mpc_codegen::ocp::Sizes::of(p);
    let base = format!("{:?}", p.base).to_lowercase();
    outln!("spec `{shown}`: robot `{}`, {base} base — OK", p.name);
    outln!("inputs: {}", p.inputs.iter().map(|i| i.display().to_string()).collect::<Vec<_>>().join(", "));
    outln!();
    outln!("states (NX = {}):", sz.nx);
    let rows: Vec<Vec<String>> = p
        .states
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let kind = match s.kind {
                StateKind::BaseX => "base x".to_string(),
                StateKind::BaseY => "base y".to_string(),
                StateKind::BaseHeading => "heading".to_string(),
                StateKind::Joint(t) => format!("{t:?}").to_lowercase(),
            };
            let b = if s.bounded { bound(s.position_lower, s.position_upper) } else { "free".into() };
            vec![
                i.to_string(),
                s.name.clone(),
                kind,
                short(s.weight),
                short(s.terminal_weight),
                b,
                if s.wraps { "yes".into() } else { String::new() },
            ]
        })
        .collect();
    table(
        &["#", "name", "kind", "Q", "Q_N", "bound", "wraps"],
        &rows,
        &[true, false, false, true, true, false, false],
    );
    outln!();
    outln!("controls (NU = {}):", sz.nu);
    let rows: Vec<Vec<String>> = p
        .controls
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let kind = match c.kind {
                ControlKind::BaseForward => "forward".to_string(),
                ControlKind::BaseVx => "body vx".to_string(),
                ControlKind::BaseVy => "body vy".to_string(),
                ControlKind::BaseYawRate => "yaw rate".to_string(),
                ControlKind::JointVelocity { state } => format!("d/dt x[{state}]"),
            };
            vec![i.to_string(), c.name.clone(), kind, short(c.weight), bound(c.lower, c.upper)]
        })
        .collect();
    table(&["#", "name", "kind", "R", "bound"], &rows, &[true, false, false, true, false]);
    if let Some(v) = p.max_speed {
        outln!("speed norm: sqrt(vx^2 + vy^2) <= {} m/s on every stage", short(v));
    }
    if !p.mimics.is_empty() {
        outln!();
        outln!("mimic joints (not decision variables):");
        for m in &p.mimics {
            outln!("  {} = {} * {} + {}", m.name, short(m.multiplier), m.leader, short(m.offset));
        }
    }
    outln!();
    outln!("horizon: N = {}, dt = {} s", sz.n, short(p.dt));
    match &p.dynamics_slack {
        Some(s) => outln!(
            "dynamics slacks: NS = {} in [{}, {}], alpha1 = {}",
            sz.ns,
            short(s.lower),
            short(s.upper),
            short(s.weight)
        ),
        None => outln!("dynamics slacks: none (exact dynamics)"),
    }
    print_obstacles(p, &sz);
    print_tasks(p, &sz);
    let s = &p.solver;
    outln!(
        "solver: tol {}, acceptable {}, max {} iterations, time limit {} s",
        short(s.tolerance),
        short(s.acceptable_tolerance),
        s.max_iterations,
        short(s.time_limit)
    );
    if sz.ntune > 0 {
        outln!(
            "run-time values (Solver::set_tuning, mpc solve --set NAME=VALUE), with the spec's: {}",
            mpc_codegen::ocp::tuning_layout(p)
                .iter()
                .map(|e| format!("{} = {}", e.name, short(e.default)))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    outln!();
    outln!("sizes: NW = {} (x, u, s), NP = {} parameters per stage", sz.nw, sz.np);
    outln!("nonzeros per block:");
    let rows: Vec<Vec<String>> = g
        .stats
        .blocks
        .iter()
        .map(|(name, nz, dense)| vec![name.to_string(), format!("{nz} / {dense}")])
        .collect();
    table(&["block", "nonzeros"], &rows, &[false, true]);
    outln!("kernels:");
    let rows: Vec<Vec<String>> =
        g.stats.kernel_ops.iter().map(|(name, ops)| vec![name.to_string(), ops.to_string()]).collect();
    table(&["kernel", "operations"], &rows, &[false, true]);
    outln!();
    outln!(
        "generated {} lines from {} graph nodes in {:.1} ms (spec {:.1} ms, build + differentiate + emit {:.1} ms)",
        g.stats.lines,
        g.graph_nodes,
        (g.load_time + g.generate_time).as_secs_f64() * 1e3,
        g.load_time.as_secs_f64() * 1e3,
        g.generate_time.as_secs_f64() * 1e3
    );
}

#[cfg(test)]
mod tests {
    use super::short;

    #[test]
    fn numbers_print_short() {
        for (v, s) in [
            (3.5999999999999996, "3.6"),
            (2.748893571891069, "2.74889"),
            (1e-6, "0.000001"),
            (10000.0, "10000"),
            (0.0, "0"),
            (-std::f64::consts::FRAC_PI_2, "-1.5708"),
            (0.1, "0.1"),
            (1e-10, "1e-10"),
            (-0.0000001, "-0.0000001"),
            (2.5e-12, "2.5e-12"),
            (1e20, "1e20"),
        ] {
            assert_eq!(short(v), s, "{v}");
        }
    }
}
