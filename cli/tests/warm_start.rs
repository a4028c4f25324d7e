//! `mpc simulate --shift hold-tail --slot-order stable --warm-step per-component` (the
//! defaults) and `--cold-mu-strategy adaptive`: the same closed loop as `--preset seed` (the
//! seed's spec, the demo's room), in fewer Newton steps; the choices reach the simulator and
//! its summary.json.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// `mpc simulate` of the seed's spec with `flags`; its summary.json.
fn simulate(name: &str, flags: &[&str]) -> Value {
    let out = std::env::temp_dir().join(format!("mpc-warm-{name}-{}", std::process::id()));
    let spec = root().join("generated/specs/fetch_seed.yaml");
    let o = Command::new(env!("CARGO_BIN_EXE_mpc"))
        .args(["simulate", "--spec", spec.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .args(flags)
        .current_dir(root())
        .output()
        .expect("run mpc");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    std::fs::remove_dir_all(&out).unwrap();
    s
}

/// Measured (2026-12-22, 160 steps): mean Newton steps per cycle 4.362 with `--preset seed`,
/// 2.856 with the held tail and stable slots (0.65x), 2.394 with the per-component warm step too
/// (0.55x; the defaults), 2.369 with `--cold-mu-strategy adaptive` as well; the most Newton steps
/// of a cycle 18, 10, 10 (7 after the first) and 7; the smallest clearance 0.4364 m under all
/// (differences below 2e-7). Asserted: the ratios at 0.75 and 0.62, the cold strategy's mean
/// not above and its maximum at most 7, the defaults and `--preset default` the same run as the
/// three flags, the clearance and the mean base error within 1e-4, and the choices in
/// `summary.json`'s `solver`.
#[test]
fn hold_tail_and_stable_slots_drive_the_same_loop_in_fewer_newton_steps() {
    let a = simulate("seed", &["--preset", "seed"]);
    let held = ["--preset", "seed", "--shift", "hold-tail", "--slot-order", "stable"];
    let b = simulate("held", &held);
    let all = [&held[..], &["--warm-step", "per-component"]].concat();
    let c = simulate("all", &all);
    let d = simulate("cold", &[&all[..], &["--cold-mu-strategy", "adaptive"]].concat());
    for (name, s) in
        [("defaults", simulate("defaults", &[])), ("preset", simulate("preset", &["--preset", "default"]))]
    {
        for k in ["iterations_mean", "iterations_max", "clearance_min_m", "mean_base_error_m", "solver"] {
            assert_eq!(s[k], c[k], "{name}: `{k}`");
        }
    }
    let f = |s: &Value, k: &str| s[k].as_f64().unwrap_or_else(|| panic!("`{k}` in {s}"));
    let (ia, ib, ic, id) = (
        f(&a, "iterations_mean"),
        f(&b, "iterations_mean"),
        f(&c, "iterations_mean"),
        f(&d, "iterations_mean"),
    );
    let max = |s: &Value| (f(s, "iterations_max"), f(s, "iterations_max_warm"));
    println!(
        "iterations_mean {ia:.3} -> {ib:.3} -> {ic:.3} -> {id:.3}; iterations_max (all, warm) {:?} -> {:?} -> {:?} -> {:?}; clearance {} -> {} -> {} -> {}",
        max(&a), max(&b), max(&c), max(&d),
        a["clearance_min_m"], b["clearance_min_m"], c["clearance_min_m"], d["clearance_min_m"]
    );
    assert!(ib / ia <= 0.75, "held: {ib:.3} / {ia:.3}");
    assert!(ic / ia <= 0.62, "per component: {ic:.3} / {ia:.3}");
    assert!(id <= ic, "cold adaptive: {id:.3} against {ic:.3}");
    assert!(
        max(&d).0 <= 7.0 && max(&d).0 < max(&c).0,
        "the most Newton steps of a cycle: {:?} -> {:?}",
        max(&c),
        max(&d)
    );
    // The choices reach the simulator and its summary names them.
    let choices = |s: &Value| {
        let c = &s["solver"];
        ["mu_strategy", "cold_mu_strategy", "shift", "slot_order", "warm_step"]
            .map(|k| c[k].as_str().unwrap_or_else(|| panic!("`solver.{k}` in {s}")).to_string())
    };
    assert_eq!(choices(&a), ["monotone", "monotone", "classic", "nearest-first", "uniform"]);
    assert_eq!(choices(&c), ["monotone", "monotone", "hold-tail", "stable", "per-component"]);
    assert_eq!(choices(&d), ["monotone", "adaptive", "hold-tail", "stable", "per-component"]);
    assert_eq!(a["solver"]["rti"], false);
    for s in [&b, &c, &d] {
        for k in ["clearance_min_m", "mean_base_error_m"] {
            assert!((f(&a, k) - f(s, k)).abs() <= 1e-4, "{k}: {} against {}", a[k], s[k]);
        }
        assert_eq!(a["statuses"], s["statuses"]);
    }
}
