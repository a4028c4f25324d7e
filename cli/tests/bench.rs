//! Issue 15: `mpc bench` prints the decomposition of the generated-vs-generic ratio, for the
//! seed's spec (the demo's closed loop) and for the whole-body TIAGo spec (the model loop): the
//! three solvers' rows (generated, generic in today's configuration, generic tuned), the kernel
//! ratio, the two configurations' ratio, the tapes' share, the whole-solve ratios, each with its
//! median and p10/p90, from one run. The figures themselves are timings and are not asserted;
//! what is asserted: every line is there, every ratio is a finite positive number, the
//! generated solver allocates nothing, the tuned configuration allocates less than today's
//! (which sets Clarabel up at every solve), and every solve converged.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn bench(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_mpc"))
        .arg("bench")
        .args(args)
        .current_dir(root())
        .output()
        .expect("run mpc");
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "{out}\n{}", String::from_utf8_lossy(&o.stderr));
    out
}

/// The median and p10/p90 of the line that starts (after spaces) with `label`: `Ax (p10 Bx, p90 Cx)`.
fn ratio(out: &str, label: &str) -> [f64; 3] {
    let line = out
        .lines()
        .find(|l| l.trim_start().starts_with(label))
        .unwrap_or_else(|| panic!("no `{label}`:\n{out}"));
    let tail = line[line.find(':').expect("a colon") + 1..].trim();
    let num = |after: &str, until: &str| -> f64 {
        let from = tail.find(after).unwrap_or_else(|| panic!("`{label}`: {line}")) + after.len();
        let to = from + tail[from..].find(until).unwrap_or_else(|| panic!("`{label}`: {line}"));
        tail[from..to].trim().parse().unwrap_or_else(|_| panic!("`{label}`: {line}"))
    };
    let nums = [num("", "x"), num("p10 ", "x"), num("p90 ", "x")];
    let r = [nums[0], nums[1], nums[2]];
    assert!(r.iter().all(|v| v.is_finite() && *v > 0.0), "`{label}`: {line}");
    assert!(r[1] <= r[0] && r[0] <= r[2], "`{label}`: median outside p10..p90: {line}");
    r
}

/// The allocations column (median per solve) of a solver's row: `{problem:<15} {N:>3} {solver:<13}`,
/// then median, p90, p99, max, iterations median and max, allocations.
fn allocs(out: &str, name: &str, solver: &str) -> f64 {
    let line = out
        .lines()
        .find(|l| l.len() > 34 && l[..15].trim() == name && l[20..33].trim() == solver)
        .unwrap_or_else(|| panic!("no `{solver}` row:\n{out}"));
    assert!(!line.contains("not converged"), "{line}");
    let cols: Vec<&str> = line[33..].split_whitespace().collect();
    cols[6].parse().unwrap_or_else(|_| panic!("allocs of `{line}`"))
}

fn check(out: &str, name: &str) {
    for label in [
        "kernel ratio tape/generated",
        "generic solver, today's / tuned",
        "whole solve, generic tuned / generated",
        "whole solve, generic today's / generated",
        "estimate, generic tuned with generated kernels",
    ] {
        ratio(out, label);
    }
    assert!(out.contains("share of its solve time in the tapes"), "{out}");
    assert!(out.contains("ns per stage evaluation"), "{out}");
    assert_eq!(allocs(out, name, "generated"), 0.0, "{out}");
    let (base, tuned) = (allocs(out, name, "generic"), allocs(out, name, "generic tuned"));
    assert!(tuned < base, "tuned {tuned} vs today's {base} allocations:\n{out}");
}

#[test]
fn bench_decomposes_the_ratio_for_the_seed_and_the_whole_body_spec() {
    let seed = bench(&["--steps", "8", "--horizons", "20"]);
    assert!(seed.contains("on the demo's closed loop"), "{seed}");
    check(&seed, "fetch_seed");
    let wb = bench(&["--spec", "generated/specs/tiago_wb.yaml", "--steps", "8"]);
    assert!(wb.contains("on the model loop"), "{wb}");
    check(&wb, "tiago_wb");
}
