//! `collision_spheres`: spheres on links that keep clear of the obstacle points (their links
//! resolved by [`kinematics`](super::kinematics)).

use super::limits::{DISTANCE, MAX_SPHERES};
use super::Decoder;
use crate::diagnostics::ErrorKind as K;
use crate::model::CollisionSphere;
use crate::yaml::Node;

pub(super) const SPHERE_KEYS: &[&str] = &["link", "center", "radius"];

impl<'a, 'n> Decoder<'a, 'n> {
    /// The `collision_spheres` list: `(link node, link name, sphere)` per entry.
    #[allow(clippy::type_complexity)]
    pub(super) fn sphere_fields(
        &mut self,
        node: &'n Node,
    ) -> Option<Vec<(&'n Node, String, CollisionSphere)>> {
        let items = self.ctx.seq(node, "`collision_spheres`")?;
        if items.is_empty() || items.len() > MAX_SPHERES {
            self.ctx.err(
                node,
                K::InvalidValue,
                format!("`collision_spheres` has {} entries", items.len()),
                format!("1 to {MAX_SPHERES} `{{ link, center, radius }}` entries"),
                Some("remove `collision_spheres` to keep only the base clear, or cover each link with a few spheres".into()),
            );
            return None;
        }
        let mut ok = true;
        let mut out = Vec::new();
        for item in items {
            let Some(f) = self.ctx.fields(item, Some(SPHERE_KEYS), "a collision sphere") else {
                ok = false;
                continue;
            };
            let link = self.ctx.req_str(&f, "link", "a link name");
            let center = match f.get("center") {
                Some(n) => self.ctx.vec3(n, "a sphere's `center`"),
                None => Some([0.0; 3]),
            };
            let radius = self.ctx.req_num(&f, "radius", DISTANCE);
            match (link, center, radius, f.get("link")) {
                (Some(link), Some(center), Some(radius), Some(n)) => {
                    out.push((n, link.to_string(), CollisionSphere { link: 0, center, radius }))
                }
                _ => ok = false,
            }
        }
        ok.then_some(out)
    }
}
