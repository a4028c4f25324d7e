//! Issue 13, "Hostile inputs", generator side: the joint cap generates in bounded time, every
//! accepted risky name gives a module without duplicate items or keywords, and a non-finite
//! constant is an error, not a panic. Times are printed, not asserted.

use std::collections::BTreeSet;
use std::path::Path;
use std::time::Instant;

use mpc_codegen::{ocp, Builder, EmitError};
use mpc_spec::{load_str, names, LoadOptions, MAX_JOINTS};

const BASE: &str = "base: { type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.0 }";

fn temp_dir(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("mpc-codegen-hostile-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    dir
}

/// Defect 4a: `check` on 500 / 1,000 / 2,000 joints took 4 s / 18 s / 104 s. At the cap (64
/// joints, with dynamics slacks and obstacles: the largest stage vector a spec can ask for) the
/// spec loads and generates in memory through `Builder`; the figure is printed for the closing
/// note (`cargo test --release -p mpc-codegen --test hostile -- --nocapture`).
#[test]
fn defect_04a_the_joint_cap_generates() {
    let mut s = format!("robot: capped\n{BASE}\njoints:\n  list:\n");
    for i in 0..MAX_JOINTS {
        s.push_str(&format!(
            "    - {{ name: j{i}, type: revolute, lower: -1.0, upper: 1.0, max_velocity: 1.0 }}\n"
        ));
    }
    s.push_str("  position_bounds: true\nhorizon: { steps: 20, dt: 0.1 }\ncost:\n  Q: { \"*\": 1.0 }\n  R: { \"*\": 0.1 }\n  terminal: { \"*\": 10.0 }\n");
    s.push_str("dynamics_slack: { lower: -0.1, upper: 0.1, weight: 100.0 }\n");
    s.push_str("obstacles: { count: 8, d_safe: 0.5, gamma: 0.2, cbf_stages: 5, slack_weight: 10.0 }\n");
    let t = Instant::now();
    let p = load_str(Path::new("capped.yaml"), &s, &LoadOptions::default()).unwrap_or_else(|r| panic!("{r}"));
    let load = t.elapsed();
    assert_eq!(p.nx(), 3 + MAX_JOINTS);
    let dir = temp_dir("cap");
    let spec = dir.join("capped.yaml");
    std::fs::write(&spec, &s).unwrap_or_else(|e| panic!("{e}"));
    let t = Instant::now();
    let g = Builder::new().spec(&spec).cargo_directives(false).generate().unwrap_or_else(|e| panic!("{e}"));
    let total = t.elapsed();
    println!(
        "{MAX_JOINTS} joints (NX = {}, NW = {}): load_str {load:?}; Builder::generate {total:?} (load {:?}, generate {:?}), {} graph nodes, {} lines",
        p.nx(),
        ocp::Sizes::of(&p).nw,
        g.load_time,
        g.generate_time,
        g.graph_nodes,
        g.stats.lines
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The items of a parsed module, by namespace: (name, is a type-namespace item).
fn items(items: &[syn::Item], out: &mut Vec<(String, bool, bool)>) {
    for item in items {
        // (name, type namespace, value namespace)
        let entry = match item {
            syn::Item::Const(c) => Some((c.ident.to_string(), false, true)),
            syn::Item::Static(c) => Some((c.ident.to_string(), false, true)),
            syn::Item::Fn(f) => Some((f.sig.ident.to_string(), false, true)),
            syn::Item::Mod(m) => Some((m.ident.to_string(), true, false)),
            syn::Item::Struct(s) => Some((s.ident.to_string(), true, matches!(s.fields, syn::Fields::Unit))),
            syn::Item::Type(t) => Some((t.ident.to_string(), true, false)),
            _ => None,
        };
        // `const _: () = { assert!(..) };` guards are anonymous.
        out.extend(entry.filter(|e| e.0 != "_"));
    }
}

/// Checks a module and its submodules: no two items share a name in a namespace, no item is a
/// keyword. Returns the top-level item names.
fn check_module(path: &str, body: &[syn::Item]) -> Vec<String> {
    let mut list = Vec::new();
    items(body, &mut list);
    let mut types = BTreeSet::new();
    let mut values = BTreeSet::new();
    for (name, ty, value) in &list {
        assert!(!names::KEYWORDS.contains(&name.as_str()), "{path}::{name} is a keyword");
        assert!(!*ty || types.insert(name.clone()), "{path}::{name} defined twice (types)");
        assert!(!*value || values.insert(name.clone()), "{path}::{name} defined twice (values)");
    }
    for item in body {
        if let syn::Item::Mod(m) = item {
            if let Some((_, inner)) = &m.content {
                check_module(&format!("{path}::{}", m.ident), inner);
            }
        }
    }
    list.into_iter().map(|(n, ..)| n).collect()
}

fn listed(robot: &str, joints: &[&str]) -> String {
    let mut s = format!("robot: {robot}\n{BASE}\njoints:\n  list:\n");
    for j in joints {
        s.push_str(&format!("    - {{ name: {j}, type: continuous, max_velocity: 1.0 }}\n"));
    }
    s.push_str("horizon: { steps: 5, dt: 0.1 }\ncost:\n  Q: { \"*\": 1.0 }\n  R: { \"*\": 0.1 }\n");
    s
}

/// Defect 10: `robot: n` collided with `const N` (E0428), `robot: "Self"` and a joint `Theta`
/// without a location. Every risky name is either rejected at load with a location, or gives a
/// module whose items (at every level) are unique and not keywords, and whose top level holds
/// only `names::MODULE_ITEMS` and the type.
#[test]
fn defect_10_risky_names_generate_or_are_rejected_with_a_location() {
    let mut robots: Vec<String> = names::MODULE_ITEMS.iter().map(|s| s.to_string()).collect();
    robots.extend(names::MODULE_ITEMS.iter().map(|s| s.to_lowercase()));
    robots.extend(names::KEYWORDS.iter().map(|s| s.to_string()));
    robots.extend(names::PRELUDE.iter().map(|s| s.to_lowercase()));
    robots.extend(names::RESERVED_MODULES.iter().map(|s| s.to_string()));
    robots.extend(
        [
            "N_X", "n_x", "n__t", "p_x_ref", "Self", "_", "__", "_1", "a_1", "A1", "state", "kernels", "fk",
            "control", "Ocp", "tiago",
        ]
        .map(String::from),
    );
    let joint_sets: &[&[&str]] = &[
        &["theta", "arm"],
        &["Theta"],
        &["arm_1", "arm1"],
        &["arm", "ARM"],
        &["n", "m", "nx"],
        &["x_ref", "xref"],
        &["self_", "r#type", "Self"],
        &["w", "p", "phi", "g", "hess", "grad", "t0", "t1", "sin_t0", "lam_phi"],
    ];
    let (mut accepted, mut rejected) = (0, 0);
    let check = |src: &str, accepted: &mut usize, rejected: &mut usize| match load_str(
        Path::new("risky.yaml"),
        src,
        &LoadOptions::default(),
    ) {
        Err(r) => {
            assert!(r.diagnostics.iter().all(|d| d.line.is_some() && d.column.is_some()), "unlocated:\n{r}");
            *rejected += 1;
        }
        Ok(p) => {
            let funcs = ocp::build(&p);
            let (src, _) = match mpc_codegen::emit::emit(&p, &funcs, "risky.yaml") {
                Ok(x) => x,
                Err(e) => panic!("accepted `{}` but emit fails: {e}", p.name),
            };
            let file = syn::parse_file(&src).unwrap_or_else(|e| panic!("{e}"));
            let [syn::Item::Mod(m)] = file.items.as_slice() else { panic!("one module expected") };
            let (module, ty) = mpc_codegen::emit::names(&p);
            assert_eq!(m.ident.to_string(), module);
            let top = check_module(&module, m.content.as_ref().map_or(&[][..], |c| c.1.as_slice()));
            for name in top {
                assert!(
                    name == ty || names::MODULE_ITEMS.contains(&name.as_str()),
                    "{module}::{name} is not listed in MODULE_ITEMS"
                );
            }
            *accepted += 1;
        }
    };
    for robot in &robots {
        check(&listed(&format!("\"{robot}\""), &["lift"]), &mut accepted, &mut rejected);
    }
    for joints in joint_sets {
        check(&listed("risky", joints), &mut accepted, &mut rejected);
    }
    println!("{accepted} accepted and checked, {rejected} rejected with a location");
    assert!(accepted > 10 && rejected > 10);
}

/// Defect 1, in the generator: a non-finite constant reachable through the public API is an
/// `EmitError`, not the panic `codegen/src/sym.rs:123: non-finite constant inf`.
#[test]
fn defect_01_overflowing_constants_are_an_emit_error() {
    let mut s = listed("baked", &["lift"]);
    s.push_str("obstacles: { count: 2, d_safe: 0.5, gamma: 0.2, cbf_stages: 2, slack_weight: 10.0 }\n");
    let mut p =
        load_str(Path::new("baked.yaml"), &s, &LoadOptions::default()).unwrap_or_else(|r| panic!("{r}"));
    // The spec cannot say this any more (d_safe <= 1e3); a caller building a Problem can.
    if let Some(o) = &mut p.obstacles {
        o.d_safe = 1e155;
    }
    let funcs = ocp::build_with(&p, false);
    match mpc_codegen::emit::emit(&p, &funcs, "baked.yaml") {
        Err(EmitError::NonFinite(m)) => println!("{m}"),
        other => panic!("expected a non-finite error, got {:?}", other.map(|_| ())),
    }
}

/// A spec file whose name holds newlines: the generated header names the file, and the name's
/// second line used to become code of the module (`fn injected() {}` after the header comment,
/// its third line a syntax error).
/// Escaped, the whole name stays in the comment.
#[cfg(unix)]
#[test]
fn a_newline_in_the_spec_file_name_stays_in_the_header_comment() {
    let dir = temp_dir("name");
    let spec = dir.join("robot\nfn injected() {}\n.yaml");
    let text = format!(
        "robot: named\n{BASE}\njoints:\n  list:\n    - {{ name: lift, type: prismatic, lower: 0.0, upper: 0.3, max_velocity: 0.1 }}\nhorizon: {{ steps: 5, dt: 0.1 }}\ncost:\n  Q: {{ \"*\": 1.0 }}\n  R: {{ \"*\": 0.1 }}\n"
    );
    std::fs::write(&spec, text).unwrap_or_else(|e| panic!("{e}"));
    let g = Builder::new().spec(&spec).cargo_directives(false).generate().unwrap_or_else(|e| panic!("{e}"));
    let header = g.source.lines().next().unwrap_or_default();
    assert!(
        header.starts_with("// @generated") && header.contains("robot\\nfn injected() {}\\n.yaml"),
        "{header}"
    );
    let file: syn::File = syn::parse_str(&g.source).unwrap_or_else(|e| panic!("{e}"));
    let injected = file.items.iter().any(|i| matches!(i, syn::Item::Fn(f) if f.sig.ident == "injected"));
    assert!(!injected, "the file name's second line became code");
    assert!(
        !g.source.lines().any(|l| l.trim_start().starts_with("fn injected")),
        "the file name's second line became code"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
