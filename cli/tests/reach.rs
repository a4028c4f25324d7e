//! `mpc simulate --scenario reach`, shortened: it writes `summary.json` with the keys issue 11
//! names and the five plots, from outside the workspace too, and rejects bad flags with a message.

use std::process::Command;

use serde_json::Value;

fn mpc(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_mpc"))
        .args(args)
        .current_dir(std::env::temp_dir())
        .output()
        .expect("run mpc")
}

#[test]
fn simulate_scenario_reach_writes_its_summary() {
    let out = std::env::temp_dir().join(format!("mpc-reach-{}", std::process::id()));
    let o = mpc(&["simulate", "--scenario", "reach", "--duration", "6", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("drive-then-reach"), "{stdout}");
    let s: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for plot in [
        "reach_top.svg",
        "reach_side.svg",
        "reach_clearance.svg",
        "reach_ee_error.svg",
        "reach_solve_time.svg",
    ] {
        let svg = std::fs::read_to_string(out.join(plot)).unwrap_or_else(|e| panic!("{plot}: {e}"));
        assert!(svg.starts_with("<svg") && svg.len() > 2000, "{plot}: {} bytes", svg.len());
    }
    // The replay page: both modes' 60 steps, from the start state, TIAGo's tree (docs/replay.md).
    let html = std::fs::read_to_string(out.join("replay.html")).unwrap();
    assert!(stdout.contains("replay: open") && html.starts_with("<!doctype html>"), "{stdout}");
    let start = html.find("id=\"replay-data\">").unwrap() + "id=\"replay-data\">".len();
    let end = start + html[start..].find("</script>").unwrap();
    let page: Value = serde_json::from_str(&html[start..end]).unwrap();
    let names: Vec<&str> =
        page["tracks"].as_array().unwrap().iter().map(|t| t["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["whole-body", "drive-then-reach"]);
    for t in page["tracks"].as_array().unwrap() {
        assert_eq!(t["steps"].as_u64(), Some(60));
        assert_eq!(t["x"][0].as_array().unwrap()[..3], [0.0, 0.0, 0.0]);
        assert_eq!(
            t["plan_base"]["count"][0].as_u64(),
            Some(<mpc_generated::TiagoWb as mpc_runtime::Ocp>::N as u64 + 1)
        );
    }
    let links: Vec<&str> =
        page["robot"]["links"].as_array().unwrap().iter().map(|l| l["name"].as_str().unwrap()).collect();
    assert!(links.contains(&"gripper_link") && links.contains(&"base_footprint"), "{links:?}");
    std::fs::remove_dir_all(&out).unwrap();
    for key in mpc_sim::reach::SUMMARY_KEYS {
        assert!(s.get(key).is_some(), "summary.json lacks `{key}`: {s}");
    }
    assert_eq!(s["steps"].as_u64(), Some(60));
    // In 6 s the whole-body run reaches (3.4 s); drive-then-reach (7.8 s) does not yet.
    assert!(s["reach_time_s"].as_f64().is_some_and(|t| t < 5.0), "{s}");
    assert!(s["reach_time_sequential_s"].is_null(), "{s}");
    assert_eq!(s["clearance_per_body"].as_array().map(Vec::len), Some(6));
    for bad in [["--duration", "1e20"], ["--noise", "-1"], ["--scenario", "fly"]] {
        let o = mpc(&["simulate", "--scenario", "reach", bad[0], bad[1]]);
        assert!(!o.status.success(), "{bad:?} was accepted");
        assert!(!String::from_utf8_lossy(&o.stderr).is_empty());
    }
}
