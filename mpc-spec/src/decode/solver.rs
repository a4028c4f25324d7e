//! `solver`: the tolerances, iteration cap and time limit of the solver.

use super::limits::{MAX_ITERATIONS, TIME_LIMIT, TOLERANCE};
use super::Decoder;
use crate::diagnostics::ErrorKind as K;
use crate::model::SolverSettings;
use crate::yaml::Node;

pub(super) const SOLVER_KEYS: &[&str] =
    &["tolerance", "acceptable_tolerance", "max_iterations", "time_limit"];

impl<'a, 'n> Decoder<'a, 'n> {
    pub(super) fn solver(&mut self, node: &'n Node) -> Option<SolverSettings> {
        let f = self.ctx.fields(node, Some(SOLVER_KEYS), "`solver`")?;
        let d = SolverSettings::default();
        let tolerance = self.ctx.opt_num(&f, "tolerance", TOLERANCE).map(|v| v.unwrap_or(d.tolerance));
        let acceptable = self.ctx.opt_num(&f, "acceptable_tolerance", TOLERANCE);
        let max_iterations = match f.get("max_iterations") {
            Some(n) => self.ctx.integer(n, 1, MAX_ITERATIONS as i64, None).map(|v| v as usize),
            None => Some(d.max_iterations),
        };
        let time_limit = self.ctx.opt_num(&f, "time_limit", TIME_LIMIT).map(|v| v.unwrap_or(d.time_limit));
        let tolerance = tolerance?;
        let acceptable = acceptable?;
        let acceptable_tolerance = acceptable.unwrap_or(d.acceptable_tolerance.max(tolerance));
        if acceptable_tolerance < tolerance {
            let at = f.get("acceptable_tolerance").or(f.get("tolerance"))?;
            self.ctx.err(
                at,
                K::InvalidBounds,
                format!("`acceptable_tolerance` {acceptable_tolerance} is below `tolerance` {tolerance}"),
                "acceptable_tolerance >= tolerance".into(),
                Some("the acceptable status is a looser tolerance than convergence".into()),
            );
            return None;
        }
        Some(SolverSettings {
            tolerance,
            acceptable_tolerance,
            max_iterations: max_iterations?,
            time_limit: time_limit?,
        })
    }
}
