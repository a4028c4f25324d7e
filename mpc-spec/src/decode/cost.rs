//! `cost`: the weight maps `Q`, `R` and `terminal`, by state and control name.

use super::ctx::{list, quoted_list};
use super::limits::{CONTROL_WEIGHT, WEIGHT};
use super::Decoder;
use crate::diagnostics::ErrorKind as K;
use crate::suggest;
use crate::yaml::Node;

pub(super) const COST_KEYS: &[&str] = &["Q", "R", "terminal"];
/// The key of a weight map (`cost.Q`, `cost.R`, `cost.terminal`) that sets the default weight.
pub(super) const DEFAULT_WEIGHT: &str = "*";

impl<'a, 'n> Decoder<'a, 'n> {
    /// One weight map of `cost`: a weight per name, in `names` order.
    #[allow(clippy::too_many_arguments)]
    fn weights(
        &mut self,
        node: &'n Node,
        which: &str,
        names: &[&str],
        others: &[&str],
        complete: bool,
        control: bool,
    ) -> Option<Vec<f64>> {
        let what = format!("`cost.{which}`");
        let f = self.ctx.fields(node, None, &what)?;
        let (noun, other_noun, other_map) =
            if control { ("control", "state", "cost.Q") } else { ("state", "control", "cost.R") };
        let check = if control { CONTROL_WEIGHT } else { WEIGHT };
        let mut ok = true;
        let mut values: Vec<(&str, f64)> = Vec::new();
        for (key, key_node, value) in &f.entries {
            let known = *key == DEFAULT_WEIGHT || names.contains(key);
            if !known && complete {
                let hint = if others.contains(key) {
                    Some(format!("`{key}` is a {other_noun}: its weight goes in `{other_map}`"))
                } else {
                    suggest::hint(key, names.iter().copied())
                };
                self.ctx.err(
                    key_node,
                    K::UnknownVariable,
                    format!("`{key}` in {what} is not a {noun} of the problem"),
                    format!("a {noun} name ({}) or `\"*\"`", list(names)),
                    hint,
                );
                ok = false;
                continue;
            }
            let Some(v) = self.ctx.number(value, check) else {
                ok = false;
                continue;
            };
            if control && v <= 0.0 {
                let (kind, message) = if v == 0.0 {
                    (K::ZeroControlWeight, format!("control weight `{}` is 0", value.path))
                } else {
                    (
                        K::OutOfRange,
                        format!("`{}` must be > 0, found {}", value.path, value.text().unwrap_or("")),
                    )
                };
                self.ctx.err(
                    value,
                    kind,
                    message,
                    "a weight > 0 for every control".into(),
                    Some(
                        "R must be positive definite for the Newton system: use a small weight such as 1e-3"
                            .into(),
                    ),
                );
                ok = false;
                continue;
            }
            if known {
                values.push((key, v));
            }
        }
        let default = values.iter().find(|(k, _)| *k == DEFAULT_WEIGHT).map(|(_, v)| *v);
        let default_given = f.get(DEFAULT_WEIGHT).is_some();
        let mut out = Vec::with_capacity(names.len());
        let mut missing = Vec::new();
        for name in names {
            match values.iter().find(|(k, _)| k == name).map(|(_, v)| *v).or(default) {
                Some(v) => out.push(v),
                None => {
                    let given = f.get(name).is_some();
                    if !given && !default_given {
                        missing.push(*name);
                    }
                    out.push(0.0);
                }
            }
        }
        if !missing.is_empty() {
            let plural = if missing.len() == 1 { "" } else { "s" };
            let example = if control { "0.1" } else { "1.0" };
            self.ctx.err_key(
                node,
                K::MissingWeight,
                format!("{what} has no weight for the {noun}{plural} {}", quoted_list(&missing)),
                format!("a weight for every {noun}: {}", list(names)),
                Some(format!("add `\"*\": {example}` as a default, or a weight for each missing name")),
            );
            ok = false;
        }
        ok.then_some(out)
    }

    #[allow(clippy::type_complexity)]
    pub(super) fn cost(
        &mut self,
        node: &'n Node,
        states: &[&str],
        controls: &[&str],
        complete: bool,
    ) -> Option<(Vec<f64>, Vec<f64>, Option<Vec<f64>>)> {
        let f = self.ctx.fields(node, Some(COST_KEYS), "`cost`")?;
        let q = match f.get("Q") {
            Some(n) => self.weights(n, "Q", states, controls, complete, false),
            None => {
                self.ctx.missing(node, "Q", "a map of state weights (>= 0)".into(), None);
                None
            }
        };
        let r = match f.get("R") {
            Some(n) => self.weights(n, "R", controls, states, complete, true),
            None => {
                self.ctx.missing(node, "R", "a map of control weights (> 0)".into(), None);
                None
            }
        };
        let terminal = match f.get("terminal") {
            Some(n) => self.weights(n, "terminal", states, controls, complete, false).map(Some),
            None => Some(None),
        };
        Some((q?, r?, terminal?))
    }
}
