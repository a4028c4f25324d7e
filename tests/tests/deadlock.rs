//! explore
use mpc_sim::detour::{run, trace, DetourConfig, Route};
use mpc_tests::variants::omni_detour::OmniDetour;

#[test]
fn explore() {
    for (name, cfg) in [
        ("omni straight", DetourConfig { heading_aware: false, ..DetourConfig::default() }),
        ("omni centred", DetourConfig { heading_aware: false, obstacle: mpc_sim::world::Aabb::floor(2.9, 3.1, -0.1, 0.1), ..DetourConfig::default() }),
        ("omni via", DetourConfig { heading_aware: false, route: Route::Via([3.0, -0.9]), ..DetourConfig::default() }),
    ] {
        let r = run::<OmniDetour>(&cfg).unwrap();
        println!("== {name}\n{}", trace(&r, 0.1));
        println!("final {:.3} min clearance {:.3} passed {} last5 {:.4} {:?}", r.final_goal_distance(), r.min_clearance(), r.passed(), r.motion_over_last(5.0, 0.1), r.statuses());
    }
}
