//! `self_collision`: pairs of collision spheres that keep clear of each other, given by name
//! (`pairs`), taken from the kinematic tree (`auto`, minus `skip`), and the margin they keep.
//!
//! A pair is refused when its distance can never change: one sphere twice, two spheres on one
//! link, or on links joined by fixed (or skipped) joints only. `auto` takes the pairs on links two
//! or more movable joints apart; a pair one joint apart is taken only when `pairs` names it
//! (spheres that cover the two sides of a joint usually overlap at that joint, whatever it does).

use std::collections::BTreeSet;

use super::ctx::Fields;
use super::limits::MARGIN;
use super::Decoder;
use crate::diagnostics::ErrorKind as K;
use crate::model::{Kinematics, DEFAULT_SELF_MARGIN};
use crate::suggest;
use crate::yaml::Node;

pub(super) const SELF_KEYS: &[&str] = &["margin", "pairs", "auto", "skip"];

/// One `[name_a, name_b]` entry of `pairs` or `skip`: its node and the nodes of its names.
struct PairEntry<'n> {
    node: &'n Node,
    names: [(&'n Node, &'n str); 2],
}

/// The shapes of `self_collision`, before the names are resolved.
struct SelfSpec<'n> {
    node: &'n Node,
    margin: f64,
    auto: bool,
    pairs: Vec<PairEntry<'n>>,
    skip: Vec<PairEntry<'n>>,
}

impl<'a, 'n> Decoder<'a, 'n> {
    /// `self_collision`, resolved against the spheres of `kinematics` (`None` when the
    /// kinematics failed: then only the shapes are checked). Sets
    /// [`Kinematics::self_pairs`] and [`Kinematics::self_margin`]; `false` on errors.
    pub(super) fn self_collision(
        &mut self,
        top: &Fields<'n>,
        kinematics: Option<&mut Option<Kinematics>>,
    ) -> bool {
        let Some(node) = top.get("self_collision") else { return true };
        let Some(spec) = self.self_shapes(node) else { return false };
        let Some(kinematics) = kinematics else { return false };
        match kinematics.as_mut().filter(|k| !k.spheres.is_empty()) {
            Some(k) => match self.self_pairs(&spec, k) {
                Some(pairs) => {
                    k.self_pairs = pairs;
                    k.self_margin = spec.margin;
                    true
                }
                None => false,
            },
            // Without the joints there are no spheres either (their errors are reported).
            None if top.get("collision_spheres").is_some() => false,
            None => {
                self.ctx.err_key(
                    node,
                    K::MissingKey,
                    "`self_collision` pairs collision spheres, but the spec has no `collision_spheres`"
                        .into(),
                    "a `collision_spheres` list whose spheres have names (`collision_spheres[].name`)".into(),
                    Some(
                        "add named spheres on the links that may collide, or remove `self_collision`".into(),
                    ),
                );
                false
            }
        }
    }

    /// The keys of `self_collision` and the shapes of its pair lists.
    fn self_shapes(&mut self, node: &'n Node) -> Option<SelfSpec<'n>> {
        let f = self.ctx.fields(node, Some(SELF_KEYS), "`self_collision`")?;
        let margin = self.ctx.opt_num(&f, "margin", MARGIN).map(|m| m.unwrap_or(DEFAULT_SELF_MARGIN));
        let auto = match f.get("auto") {
            Some(n) => self.ctx.boolean(n),
            None => Some(false),
        };
        let pairs = match f.get("pairs") {
            Some(n) => self.pair_list(n, "`self_collision.pairs`"),
            None => Some(Vec::new()),
        };
        let skip = match f.get("skip") {
            Some(n) if auto == Some(false) => {
                self.ctx.err_key(
                    n,
                    K::ForbiddenKey,
                    "`self_collision.skip` removes pairs from those `auto` takes, but `auto` is not `true`"
                        .into(),
                    "`skip` only with `auto: true`".into(),
                    Some("add `auto: true`, or remove `skip` (`pairs` lists the pairs to keep clear)".into()),
                );
                None
            }
            Some(n) => self.pair_list(n, "`self_collision.skip`"),
            None => Some(Vec::new()),
        };
        Some(SelfSpec { node, margin: margin?, auto: auto?, pairs: pairs?, skip: skip? })
    }

    /// A list of `[name_a, name_b]` pairs.
    fn pair_list(&mut self, node: &'n Node, what: &str) -> Option<Vec<PairEntry<'n>>> {
        let items = self.ctx.seq(node, what)?;
        let mut ok = true;
        let mut out = Vec::new();
        for item in items {
            let names = match item.as_seq() {
                Some([a, b]) => [(a, self.pair_name(a)), (b, self.pair_name(b))],
                _ => {
                    let found = match item.as_seq() {
                        Some(s) => format!("{} names", s.len()),
                        None => item.describe(),
                    };
                    self.ctx.err(
                        item,
                        K::InvalidValue,
                        format!("an entry of {what} is {found}, not a pair"),
                        "two sphere names `[name_a, name_b]`".into(),
                        Some("write each pair as a list of two `collision_spheres[].name`s".into()),
                    );
                    ok = false;
                    continue;
                }
            };
            match names {
                [(a, Some(na)), (b, Some(nb))] => {
                    out.push(PairEntry { node: item, names: [(a, na), (b, nb)] })
                }
                _ => ok = false,
            }
        }
        ok.then_some(out)
    }

    /// One name of a pair: a string (a number gets the hint that spheres are paired by name).
    fn pair_name(&mut self, node: &'n Node) -> Option<&'n str> {
        if let Some(crate::yaml::Scalar::Int(i)) = node.scalar() {
            self.ctx.err(
                node,
                K::WrongType,
                format!("expected a sphere name, found the number {i}"),
                "the `name` of a collision sphere".into(),
                Some(format!(
                    "spheres are paired by name, not by index: give sphere #{i} a `name` and write that"
                )),
            );
            return None;
        }
        self.ctx.string(node, "a sphere name")
    }

    /// The sphere index of a name of a pair, or an `unknown-sphere` error at it.
    fn sphere_index(&mut self, k: &Kinematics, node: &Node, name: &str) -> Option<usize> {
        if let Some(i) = k.spheres.iter().position(|s| s.name.as_deref() == Some(name)) {
            return Some(i);
        }
        let named: Vec<&str> = k.spheres.iter().filter_map(|s| s.name.as_deref()).collect();
        let on_link: Vec<String> = k
            .spheres
            .iter()
            .enumerate()
            .filter(|(_, s)| k.links[s.link].link == name)
            .map(|(i, s)| match &s.name {
                Some(n) => format!("`{n}`"),
                None => format!("#{i} (unnamed)"),
            })
            .collect();
        let listed =
            name.strip_prefix('#').and_then(|i| i.parse::<usize>().ok()).filter(|&i| i < k.spheres.len());
        let hint = if let Some(i) = listed {
            Some(format!(
                "`#{i}` is how `mpc check` lists sphere {i} when it has no name: give it a `name` and pair that"
            ))
        } else if !on_link.is_empty() {
            Some(format!(
                "`{name}` is a link, carrying the spheres {}: pair the spheres by their `name` (give the unnamed ones a `name`)",
                on_link.join(", ")
            ))
        } else if named.is_empty() {
            Some("no sphere has a name: give the spheres to pair a `name` in `collision_spheres`".into())
        } else {
            suggest::hint(name, named.iter().copied())
        };
        let expected = if named.is_empty() {
            "the `name` of a collision sphere (the spec names none)".to_string()
        } else {
            format!("the `name` of a collision sphere: {}", super::ctx::list(&named))
        };
        self.ctx.err(
            node,
            K::UnknownSphere,
            format!("no collision sphere is named `{name}`"),
            expected,
            hint,
        );
        None
    }

    /// Why a pair can never come closer or move apart, if it cannot: the same sphere, the same
    /// link, or links joined by fixed joints only.
    fn rigid_pair(k: &Kinematics, a: usize, b: usize) -> Option<String> {
        let (la, lb) = (&k.links[k.spheres[a].link].link, &k.links[k.spheres[b].link].link);
        if a == b {
            Some("pairs a sphere with itself".into())
        } else if la == lb {
            Some(format!("has both spheres on link `{la}`: their distance never changes"))
        } else if k.joints_between(k.spheres[a].link, k.spheres[b].link).is_empty() {
            Some(format!(
                "has its spheres on links `{la}` and `{lb}`, joined by fixed joints only: their distance never changes"
            ))
        } else {
            None
        }
    }

    /// The pairs of `pairs` and `skip` as sorted sphere indices, each with its entry; errors
    /// for unknown names, rigid pairs and repeats.
    fn resolve_pairs<'e>(
        &mut self,
        k: &Kinematics,
        entries: &'e [PairEntry<'n>],
        what: &str,
    ) -> Option<Vec<((usize, usize), &'e PairEntry<'n>)>> {
        let mut ok = true;
        let mut out: Vec<((usize, usize), &'e PairEntry<'n>)> = Vec::new();
        for e in entries {
            let [(na, a), (nb, b)] = e.names;
            let (Some(ia), Some(ib)) = (self.sphere_index(k, na, a), self.sphere_index(k, nb, b)) else {
                ok = false;
                continue;
            };
            if let Some(why) = Self::rigid_pair(k, ia, ib) {
                self.ctx.err(
                    e.node,
                    K::InvalidValue,
                    format!("the pair `[{a}, {b}]` of {what} {why}"),
                    "two spheres on links that a movable joint separates".into(),
                    Some(
                        "remove the pair: only spheres that can move relative to each other can collide"
                            .into(),
                    ),
                );
                ok = false;
                continue;
            }
            let pair = (ia.min(ib), ia.max(ib));
            if let Some((_, first)) = out.iter().find(|(p, _)| *p == pair) {
                let (line, column) = (first.node.span.line, first.node.span.column);
                self.ctx.err(
                    e.node,
                    K::DuplicateName,
                    format!("the pair `[{a}, {b}]` is given twice in {what}"),
                    "each pair once (in either order)".into(),
                    Some(format!("the first is on line {line}:{column}; remove one of them")),
                );
                ok = false;
                continue;
            }
            out.push((pair, e));
        }
        ok.then_some(out)
    }

    /// The pairs of `self_collision`: `pairs`, and with `auto` every pair two or more movable
    /// joints apart that `skip` does not name; sorted, without repeats.
    fn self_pairs(&mut self, spec: &SelfSpec<'n>, k: &Kinematics) -> Option<Vec<(usize, usize)>> {
        let explicit = self.resolve_pairs(k, &spec.pairs, "`self_collision.pairs`");
        let skip = self.resolve_pairs(k, &spec.skip, "`self_collision.skip`");
        let (explicit, skip) = (explicit?, skip?);
        let apart = |(a, b): (usize, usize)| k.joints_between(k.spheres[a].link, k.spheres[b].link);
        let mut ok = true;
        for &(pair, e) in &skip {
            let [(_, a), (_, b)] = e.names;
            let why = if explicit.iter().any(|(p, _)| *p == pair) {
                Some(format!("the pair `[{a}, {b}]` is in both `self_collision.pairs` and `skip`"))
            } else if let [j] = apart(pair).as_slice() {
                Some(format!(
                    "`auto` does not take the pair `[{a}, {b}]`: its links are one movable joint (`{}`) apart",
                    j.name
                ))
            } else {
                None
            };
            if let Some(why) = why {
                self.ctx.err(
                    e.node,
                    K::InvalidValue,
                    why,
                    "a pair `auto` takes: spheres on links two or more movable joints apart, not in `pairs`"
                        .into(),
                    Some("remove it from `skip`".into()),
                );
                ok = false;
            }
        }
        if !ok {
            return None;
        }
        let mut pairs: BTreeSet<(usize, usize)> = explicit.iter().map(|(p, _)| *p).collect();
        if spec.auto {
            let skipped: BTreeSet<(usize, usize)> = skip.iter().map(|(p, _)| *p).collect();
            for a in 0..k.spheres.len() {
                for b in a + 1..k.spheres.len() {
                    if apart((a, b)).len() >= 2 && !skipped.contains(&(a, b)) {
                        pairs.insert((a, b));
                    }
                }
            }
        }
        if pairs.is_empty() {
            let (message, hint) = if spec.auto {
                (
                    "`self_collision.auto` takes no pair: no two spheres are on links two or more movable joints apart (after `skip`)",
                    "put spheres on links that can fold into each other (the arm's, the torso's, the base's), or list pairs one joint apart in `pairs`",
                )
            } else {
                (
                    "`self_collision` declares no pair",
                    "list pairs in `pairs: [[name_a, name_b], ...]`, or take them from the kinematic tree with `auto: true`",
                )
            };
            self.ctx.err_key(
                spec.node,
                K::InvalidValue,
                message.into(),
                "at least one pair of spheres that can move relative to each other".into(),
                Some(hint.into()),
            );
            return None;
        }
        Some(pairs.into_iter().collect())
    }
}
