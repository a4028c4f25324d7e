//! The generated solver against IPOPT on the whole-body TIAGo problem (`tiago_wb`: forward
//! kinematics, end-effector target, arm spheres and the base against 3-D obstacle points), from
//! each fixture's own start (`tests/fixtures/wholebody/`, made by `tests/ipopt/reference.py
//! make-fixtures --spec generated/specs/tiago_wb.yaml`). Whole-body problems have several local
//! optima, so both solvers start from the same point and the comparison is with the optimum
//! IPOPT reaches from there.

#[path = "solver_common.rs"]
mod common;

use mpc_generated::TiagoWb;

#[test]
fn tiago_wb_matches_ipopt_on_every_fixture() {
    common::match_ipopt_fixtures::<TiagoWb>("wholebody", 10, 300);
}

/// The same with Mehrotra's predictor-corrector (`MuStrategy::Adaptive`). From the fixture's own
/// start it may reach another local optimum (it does on `13_loop_c3`: J 120.76 against IPOPT's
/// 121.32, first-order optimal); from IPOPT's solution it finds IPOPT's.
#[test]
fn tiago_wb_adaptive_barrier_matches_ipopt_on_every_fixture() {
    let steps = common::match_ipopt_fixtures_with::<TiagoWb>(
        "wholebody",
        10,
        300,
        mpc_runtime::solver::MuStrategy::Adaptive,
        true,
    );
    println!("adaptive: Newton steps per fixture {steps:?}");
}
