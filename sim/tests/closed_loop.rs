//! The closed loop with the seed's problem: a shortened demo keeps the clearance and reaches the
//! goal; runs are deterministic for a given seed.

use mpc_generated::FetchSeed;
use mpc_sim::run::{simulate, Run, SimConfig};
use mpc_sim::{plot, Summary, World};

fn outcome(run: &Run) -> Vec<String> {
    // Everything but the measured wall-clock solve time.
    run.steps
        .iter()
        .map(|s| {
            format!(
                "{:?} {:?} {:?} {:?} {} {:?} {:?} {:?} {}",
                s.t.to_bits(),
                s.x.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                s.xref,
                s.u.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                s.iterations,
                s.status,
                s.clearance.to_bits(),
                s.centroids,
                s.obstacle_seq
            )
        })
        .collect()
}

#[test]
fn shortened_demo_keeps_clearance_and_reaches_the_goal() {
    let world = World::default_world();
    // The 12 s plan and 1.5 s of holding (the full demo holds 4 s).
    let config = SimConfig { duration: 13.5, ..SimConfig::default() };
    let run = simulate::<FetchSeed>(&world, &config).unwrap();
    let s = Summary::of(&run);
    println!("{s}");
    assert_eq!(s.steps, 135);

    // The plan itself passes closer than d_safe ...
    let plan_min =
        run.steps.iter().map(|st| world.box_clearance(st.xref[0], st.xref[1])).fold(f64::INFINITY, f64::min);
    assert!(plan_min < 0.40, "plan clearance {plan_min}");
    // ... the controller does not, but for the voxels' 14 mm (the seed's spec measures 0.436 m
    // here, 7 steps inside d_safe; bounds with 6 mm and 3 steps of margin). The run is
    // deterministic; the margins cover another machine's libm.
    assert!(s.clearance_min_m >= 0.43, "clearance {}", s.clearance_min_m);
    assert!(s.steps_inside_d_safe <= 10, "{} steps inside d_safe", s.steps_inside_d_safe);
    assert!(s.clearance_min_m > plan_min + 0.02, "clearance {} vs plan {plan_min}", s.clearance_min_m);
    // The obstacles came from the pipeline: centroids were used near the boxes.
    assert!(run.steps.iter().all(|st| st.obstacle_seq == (st.t / 0.2 + 1e-9).floor() as u64 + 1));
    assert!(run.steps.iter().all(|st| st.centroids.len() == 10), "the room's walls are always in range");

    // The goal within 2 s of the plan's end, and staying there.
    let goal = s.goal_time_s.expect("goal reached");
    assert!(goal <= s.plan_end_s + 2.0, "goal at {goal}");
    // Tracking away from the boxes (measured: 9 mm mean base error, arm 0.001 rad and torso
    // 0.4 mm RMS; bounds about twice and five times that), and every solve converged.
    assert!(s.mean_base_error_away_m < 0.02, "{}", s.mean_base_error_away_m);
    assert!(s.rms_arm_rad < 0.005 && s.rms_torso_m < 0.002, "{s}");
    let ok = s.statuses.get("Converged").copied().unwrap_or(0)
        + s.statuses.get("Acceptable").copied().unwrap_or(0);
    assert_eq!(ok, s.steps, "{:?}", s.statuses);

    // The artefacts.
    let dir = std::env::temp_dir().join(format!("mpc-sim-test-{}", std::process::id()));
    let json = s.write_json(&dir).unwrap();
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["clearance_min_m"].as_f64(), Some(s.clearance_min_m));
    assert_eq!(v["steps_inside_d_safe"].as_u64(), Some(s.steps_inside_d_safe as u64));
    assert_eq!(v["goal_time_s"].as_f64(), Some(goal));
    for key in ["base_position_m", "heading_rad", "torso_m", "arm_rad"] {
        assert!(v["tracking_rms"][key].is_f64(), "{key}");
    }
    for key in ["median", "p99", "max"] {
        assert!(v["solve_time_s"][key].as_f64().unwrap() > 0.0, "{key}");
    }
    let plots = plot::write_plots(&run, &dir).unwrap();
    assert_eq!(plots.len(), 5);
    for p in plots {
        let svg = std::fs::read_to_string(&p).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("</svg>") && svg.len() > 5000, "{}", p.display());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_safe_candidate_keeps_d_safe_and_completes_the_task() {
    // M = 10 CBF stages, alpha2 = 1e5 (sim/specs/fetch_safe_m10_w1e5.yaml).
    let world = World::default_world();
    let config = SimConfig { duration: 13.5, ..SimConfig::default() };
    let run = simulate::<mpc_generated::FetchSafe>(&world, &config).unwrap();
    let s = Summary::of(&run);
    println!("{s}");
    // It keeps d_safe: measured 0.472 m, no step inside; mean base error away from the boxes
    // 11 mm (bound 2 cm).
    assert!(s.clearance_min_m >= config.d_safe + 0.015, "clearance {}", s.clearance_min_m);
    assert_eq!(s.steps_inside_d_safe, 0, "{s}");
    assert!(s.goal_time_s.expect("goal reached") <= s.plan_end_s + 2.0, "{s}");
    assert!(s.mean_base_error_away_m < 0.02, "{s}");
}

/// Real-time iterations (one Newton step per cycle after a converged first step) complete the
/// task too. A step the fraction to the boundary cuts below half the Newton step is
/// `RealTimeIterationPoor`, and the simulator falls back to a converged solve in that cycle:
/// measured, 112 of the 134 cycles after the first stay real-time iterations, 22 fall back, and
/// the clearance is the converged loop's (0.437 m against 0.436 m; 0.370 m without the check).
#[test]
fn real_time_iterations_complete_the_task() {
    use mpc_runtime::solver::Status;
    let world = World::default_world();
    let config = SimConfig { duration: 13.5, rti: true, ..SimConfig::default() };
    let run = simulate::<FetchSeed>(&world, &config).unwrap();
    let s = Summary::of(&run);
    println!("{s}");
    let rti = run.steps.iter().skip(1).filter(|st| st.status == Status::RealTimeIteration).count();
    let fallback = run.steps.iter().skip(1).filter(|st| st.status == Status::Converged).count();
    assert_eq!(
        rti + fallback,
        run.steps.len() - 1,
        "every cycle is a real-time iteration or a converged fallback"
    );
    assert!(
        rti >= 100 && fallback >= 10,
        "{rti} real-time iterations, {fallback} fallbacks (measured 112, 22)"
    );
    assert!(s.clearance_min_m >= 0.43, "clearance {}", s.clearance_min_m);
    assert!(s.goal_time_s.expect("goal reached") <= s.plan_end_s + 2.0, "{s}");
    // Measured 8 mm (bound 2 cm).
    assert!(s.mean_base_error_away_m < 0.02, "{s}");
    assert!(run.steps.iter().all(|st| st.feedback_time <= st.solve_time));
}

#[test]
fn runs_are_deterministic_for_a_seed() {
    let world = World::default_world();
    let config = SimConfig { duration: 4.0, seed: 42, ..SimConfig::default() };
    let a = simulate::<FetchSeed>(&world, &config).unwrap();
    let b = simulate::<FetchSeed>(&world, &config).unwrap();
    assert_eq!(outcome(&a), outcome(&b));
    // Another seed gives other LIDAR noise, other centroids and another trajectory.
    let c = simulate::<FetchSeed>(&world, &SimConfig { seed: 43, ..config.clone() }).unwrap();
    assert_ne!(outcome(&a), outcome(&c));
}

#[test]
fn other_problems_run_and_bad_configs_are_refused() {
    // The runner is generic: TIAGo's generated problem has the same layout and runs.
    let world = World::default_world();
    let config = SimConfig { duration: 0.5, ..SimConfig::default() };
    let run = simulate::<mpc_generated::Tiago>(&world, &config).unwrap();
    assert_eq!((run.problem, run.steps.len()), ("tiago", 5));
    let e = simulate::<FetchSeed>(&world, &SimConfig { duration: 0.0, ..SimConfig::default() }).unwrap_err();
    assert!(e.to_string().contains("duration"), "{e}");
    let bad_x0 = SimConfig { x0: Some(vec![0.0; 3]), ..SimConfig::default() };
    assert!(simulate::<FetchSeed>(&world, &bad_x0).unwrap_err().to_string().contains("x0"));
}

/// A spec the demo's loop cannot feed (3-D obstacle points, an end-effector task) is refused
/// before the first solve, with what it has and what runs it instead; before, every one of its
/// solves returned `InvalidInput` (parameters of the wrong length) and the run "succeeded",
/// the robot standing still. The demo's own specs fit.
#[test]
fn a_spec_the_demo_loop_cannot_feed_is_refused_with_a_hint() {
    use mpc_generated::{FetchSafe, TiagoWb};
    use mpc_sim::run::demo_layout;
    assert_eq!(demo_layout::<FetchSeed>(), Ok(()));
    assert_eq!(demo_layout::<FetchSafe>(), Ok(()));
    let e =
        simulate::<TiagoWb>(&World::default_world(), &SimConfig { duration: 0.5, ..SimConfig::default() })
            .unwrap_err()
            .to_string();
    assert!(e.contains("`tiago_wb` has 3-D obstacle points and an end-effector task"), "{e}");
    assert!(e.contains("`obstacles.dimension: 2` and no `end_effector`"), "{e}");
    assert!(
        e.contains("hint: give it a scenario of your own, `mpc simulate --spec SPEC --scenario FILE.yaml`")
            && e.contains("`mpc bench --spec` for its model loop")
            && e.contains("--scenario reach"),
        "{e}"
    );
    assert_eq!(demo_layout::<TiagoWb>().unwrap_err().to_string(), e);
}
