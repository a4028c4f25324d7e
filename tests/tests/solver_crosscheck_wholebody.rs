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
