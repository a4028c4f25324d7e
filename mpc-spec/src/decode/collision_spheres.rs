//! `collision_spheres`: spheres on links that keep clear of the obstacle points (their links
//! resolved by [`kinematics`](super::kinematics)).

use super::limits::{DISTANCE, MAX_SPHERES};
use super::Decoder;
use crate::diagnostics::ErrorKind as K;
use crate::model::CollisionSphere;
use crate::suggest;
use crate::yaml::Node;

pub(super) const SPHERE_KEYS: &[&str] = &["name", "link", "center", "radius"];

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
        // The names so far, with their nodes (a duplicate names the line of the first).
        let mut names: Vec<(&'n str, &'n Node)> = Vec::new();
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
            let name = match f.get("name") {
                Some(n) => self.sphere_name(n, &mut names).map(Some),
                None => Some(None),
            };
            match (link, center, radius, name, f.get("link")) {
                (Some(link), Some(center), Some(radius), Some(name), Some(n)) => out.push((
                    n,
                    link.to_string(),
                    CollisionSphere { name: name.map(str::to_string), link: 0, center, radius },
                )),
                _ => ok = false,
            }
        }
        ok.then_some(out)
    }

    /// A sphere's `name`: an identifier (ASCII letters, digits and `_`, not starting with a
    /// digit) that no sphere before it has (`names`, which it joins).
    fn sphere_name(&mut self, node: &'n Node, names: &mut Vec<(&'n str, &'n Node)>) -> Option<&'n str> {
        let name = self.ctx.string(node, "a sphere name")?;
        if let Some(why) = suggest::identifier_problem(name, true) {
            self.ctx.err(
                node,
                K::InvalidName,
                format!("sphere name `{name}` is not a valid name: {why}"),
                "ASCII letters, digits and `_`, not starting with a digit".into(),
                Some(format!("try `{}`", suggest::sanitize(name))),
            );
            return None;
        }
        if let Some((_, first)) = names.iter().find(|(n, _)| *n == name) {
            let line = first.span.line;
            self.ctx.err(
                node,
                K::DuplicateName,
                format!("sphere name `{name}` is given twice"),
                "a name no other sphere has".into(),
                Some(format!(
                    "the first `{name}` is on line {line}:{}; rename one of them",
                    first.span.column
                )),
            );
            return None;
        }
        names.push((name, node));
        Some(name)
    }
}
