//! `dynamics_slack`: the bounds and weight of the slacks that relax the dynamics.

use super::limits::{POSITION, POSITIVE_WEIGHT};
use super::Decoder;
use crate::diagnostics::ErrorKind as K;
use crate::model::DynamicsSlack;
use crate::yaml::Node;

pub(super) const SLACK_KEYS: &[&str] = &["lower", "upper", "weight"];

impl<'a, 'n> Decoder<'a, 'n> {
    pub(super) fn slack(&mut self, node: &'n Node) -> Option<DynamicsSlack> {
        let f = self.ctx.fields(node, Some(SLACK_KEYS), "`dynamics_slack`")?;
        let lower = self.ctx.req_num(&f, "lower", POSITION);
        let upper = self.ctx.req_num(&f, "upper", POSITION);
        let weight = self.ctx.req_num(&f, "weight", POSITIVE_WEIGHT);
        let (lower, upper) = (lower?, upper?);
        if lower >= upper {
            let at = f.get("upper")?;
            self.ctx.err(
                at,
                K::InvalidBounds,
                format!("slack lower bound {lower:?} is not below the upper bound {upper:?}"),
                "lower < upper".into(),
                None,
            );
            return None;
        }
        Some(DynamicsSlack { lower, upper, weight: weight? })
    }
}
