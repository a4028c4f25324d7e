//! `end_effector`: a point of a link that tracks a target pose (its link resolved by
//! [`kinematics`](super::kinematics)).

use super::limits::WEIGHT;
use super::Decoder;
use crate::diagnostics::ErrorKind as K;
use crate::model::EndEffector;
use crate::yaml::Node;

pub(super) const EE_KEYS: &[&str] = &[
    "link",
    "offset",
    "position_weight",
    "orientation_weight",
    "terminal_position_weight",
    "terminal_orientation_weight",
];

impl<'a, 'n> Decoder<'a, 'n> {
    /// The `end_effector` map: `(link node, link name, task)`, the link index set later.
    pub(super) fn end_effector_fields(&mut self, node: &'n Node) -> Option<(&'n Node, String, EndEffector)> {
        let f = self.ctx.fields(node, Some(EE_KEYS), "`end_effector`")?;
        let link = self.ctx.req_str(&f, "link", "a link name");
        let offset = match f.get("offset") {
            Some(n) => self.ctx.vec3(n, "`end_effector.offset`"),
            None => Some([0.0; 3]),
        };
        let wp = self.ctx.req_num(&f, "position_weight", WEIGHT);
        let wo = self.ctx.opt_num(&f, "orientation_weight", WEIGHT);
        let tp = self.ctx.opt_num(&f, "terminal_position_weight", WEIGHT);
        let to = self.ctx.opt_num(&f, "terminal_orientation_weight", WEIGHT);
        let (link, offset, wp, wo, tp, to) = (link?, offset?, wp?, wo?, tp?, to?);
        let e = EndEffector {
            link: 0,
            offset,
            position_weight: wp,
            orientation_weight: wo.unwrap_or(0.0),
            terminal_position_weight: tp.unwrap_or(0.0),
            terminal_orientation_weight: to.unwrap_or(0.0),
        };
        if e.position_weight == 0.0
            && e.orientation_weight == 0.0
            && e.terminal_position_weight == 0.0
            && e.terminal_orientation_weight == 0.0
        {
            let at = f.get("position_weight")?;
            self.ctx.err(
                at,
                K::OutOfRange,
                "every weight of `end_effector` is 0: the task would track nothing".into(),
                "a position or orientation weight > 0".into(),
                Some("give `position_weight` a positive value, or remove `end_effector`".into()),
            );
            return None;
        }
        Some((f.get("link")?, link.to_string(), e))
    }
}
