//! `obstacles`: the obstacle points, their CBF, and the base's clearance points.

use super::base::BaseSpec;
use super::ctx::Fields;
use super::limits::{
    COORDINATE, DISTANCE, GAMMA, MARGIN, MAX_OBSTACLES, MAX_POINTS, MAX_STEPS, POSITIVE_WEIGHT,
};
use super::Decoder;
use crate::diagnostics::ErrorKind as K;
use crate::model::{BaseKind, ClearancePoint, Obstacles, PointLocation};
use crate::yaml::Node;

pub(super) const OBSTACLE_KEYS: &[&str] = &[
    "count",
    "d_safe",
    "gamma",
    "cbf_stages",
    "slack_weight",
    "voxel_size",
    "points",
    "dimension",
    "sphere_margin",
    "clearance_rows",
    "clearance_smoothing",
];
/// The default smoothing length of the clearance rows' soft minimum (m).
pub(crate) const DEFAULT_SMOOTHING: f64 = 0.005;

pub(super) const POINT_KEYS: &[&str] = &["name", "x", "y", "radius"];

impl<'a, 'n> Decoder<'a, 'n> {
    /// `obstacles` if the spec has it; without it, `Some(None)`, unless collision spheres need it.
    pub(super) fn obstacles_section(
        &mut self,
        top: &Fields<'n>,
        base: Option<BaseSpec>,
        steps: Option<usize>,
        spheres: usize,
    ) -> Option<Option<Obstacles>> {
        match top.get("obstacles") {
            Some(n) => self.obstacles(n, base, steps, spheres).map(Some),
            None => {
                // Spheres that only keep clear of each other need no obstacles.
                let self_only = top.get("self_collision").is_some();
                if let Some(key) = top.key("collision_spheres").filter(|_| spheres > 0 && !self_only) {
                    self.ctx.err(
                        key,
                        K::MissingKey,
                        "`collision_spheres` keep clear of obstacle points, but the spec has no `obstacles`"
                            .into(),
                        "an `obstacles` section (count, d_safe, gamma, cbf_stages, slack_weight)".into(),
                        Some("add `obstacles`, or remove `collision_spheres`".into()),
                    );
                    None
                } else {
                    Some(None)
                }
            }
        }
    }

    fn obstacles(
        &mut self,
        node: &'n Node,
        base: Option<BaseSpec>,
        steps: Option<usize>,
        spheres: usize,
    ) -> Option<Obstacles> {
        let fixed = base.is_some_and(|b| b.kind == BaseKind::Fixed);
        if fixed && spheres == 0 {
            self.ctx.err_key(
                node,
                K::FixedBaseObstacles,
                "obstacle constraints need a moving base or collision spheres, but `base.type` is `fixed` and the spec has no `collision_spheres`".into(),
                "no `obstacles` section with a fixed base, unless `collision_spheres` keep the arm clear".into(),
                Some("remove `obstacles`, add `collision_spheres`, or make the base `differential` or `omnidirectional`".into()),
            );
        }
        let f = self.ctx.fields(node, Some(OBSTACLE_KEYS), "`obstacles`")?;
        let count = match f.get("count") {
            Some(n) => self.ctx.integer(n, 1, MAX_OBSTACLES, None),
            None => {
                self.ctx.missing(node, "count", format!("an integer in 1..={MAX_OBSTACLES}"), None);
                None
            }
        };
        let d_safe = self.ctx.req_num(&f, "d_safe", DISTANCE);
        let gamma = self.ctx.req_num(&f, "gamma", GAMMA);
        let max_stages = steps.map_or(MAX_STEPS, |s| s as i64);
        let stages = match f.get("cbf_stages") {
            Some(n) => {
                let hint =
                    steps.map(|s| format!("the CBF stages must fit in the horizon (`horizon.steps` = {s})"));
                self.ctx.integer(n, 1, max_stages, hint)
            }
            None => {
                self.ctx.missing(
                    node,
                    "cbf_stages",
                    "an integer M with 1 <= M <= horizon.steps".into(),
                    None,
                );
                None
            }
        };
        let slack_weight = self.ctx.req_num(&f, "slack_weight", POSITIVE_WEIGHT);
        let voxel_size = self.ctx.opt_num(&f, "voxel_size", DISTANCE).map(|v| v.unwrap_or(0.2));
        let points = match f.get("points") {
            None if fixed => Some(Vec::new()),
            None => Some(vec![ClearancePoint {
                name: "base_center".into(),
                location: PointLocation::BaseFrame { x: 0.0, y: 0.0 },
                radius: None,
            }]),
            Some(n) if fixed => {
                self.ctx.err_key(
                    n,
                    K::FixedBaseObstacles,
                    "base clearance points need a moving base, but `base.type` is `fixed`".into(),
                    "no `obstacles.points` with a fixed base".into(),
                    Some("remove `points`: the collision spheres keep a fixed arm clear".into()),
                );
                None
            }
            Some(n) => self.points(n),
        };
        let dimension = match f.get("dimension") {
            Some(n) => self.ctx.integer(
                n,
                2,
                3,
                Some("2: (x, y) points of a 2-D LIDAR; 3: (x, y, z) points of a 3-D sensor".into()),
            ),
            None => Some(2),
        };
        let sphere_margin = self.ctx.opt_num(&f, "sphere_margin", MARGIN).map(|v| v.unwrap_or(0.0));
        let clearance_smoothing =
            self.ctx.opt_num(&f, "clearance_smoothing", DISTANCE).map(|v| v.unwrap_or(DEFAULT_SMOOTHING));
        let clearance_rows = match f.get("clearance_rows") {
            Some(n) => self.ctx.boolean(n),
            None => Some(false),
        };
        Some(Obstacles {
            count: count? as usize,
            d_safe: d_safe?,
            gamma: gamma?,
            stages: stages? as usize,
            slack_weight: slack_weight?,
            voxel_size: voxel_size?,
            points: points?,
            dimension: dimension? as usize,
            sphere_margin: sphere_margin?,
            clearance_rows: clearance_rows?,
            clearance_smoothing: clearance_smoothing?,
        })
    }

    fn points(&mut self, node: &'n Node) -> Option<Vec<ClearancePoint>> {
        let items = self.ctx.seq(node, "`obstacles.points`")?;
        if items.len() > MAX_POINTS {
            self.ctx.err(
                node,
                K::InvalidValue,
                format!("`obstacles.points` has {} entries", items.len()),
                format!("1 to {MAX_POINTS} `{{ name, x, y }}` points"),
                Some(
                    "cover the footprint with a few points; each adds `count` soft rows per CBF stage".into(),
                ),
            );
            return None;
        }
        if items.is_empty() {
            self.ctx.err(
                node,
                K::InvalidValue,
                "`obstacles.points` is empty".into(),
                "at least one `{ name, x, y }` point".into(),
                Some("remove `points` to use the base centre".into()),
            );
            return None;
        }
        let mut ok = true;
        let mut out: Vec<(ClearancePoint, &'n Node)> = Vec::new();
        for item in items {
            let Some(p) = self.ctx.fields(item, Some(POINT_KEYS), "a clearance point") else {
                ok = false;
                continue;
            };
            let name = self.ctx.req_str(&p, "name", "a point name");
            let x = self.ctx.req_num(&p, "x", COORDINATE);
            let y = self.ctx.req_num(&p, "y", COORDINATE);
            let radius = self.ctx.opt_num(&p, "radius", DISTANCE);
            let (Some(name), Some(x), Some(y), Some(radius), Some(name_node)) =
                (name, x, y, radius, p.get("name"))
            else {
                ok = false;
                continue;
            };
            if let Some((_, first)) = out.iter().find(|(c, _)| c.name == name) {
                let line = first.span.line;
                self.ctx.err(
                    name_node,
                    K::DuplicateName,
                    format!("clearance point `{name}` is given twice"),
                    "unique point names".into(),
                    Some(format!("the first `{name}` is on line {line}")),
                );
                ok = false;
                continue;
            }
            out.push((
                ClearancePoint {
                    name: name.to_string(),
                    location: PointLocation::BaseFrame { x, y },
                    radius,
                },
                name_node,
            ));
        }
        ok.then(|| out.into_iter().map(|(p, _)| p).collect())
    }
}
