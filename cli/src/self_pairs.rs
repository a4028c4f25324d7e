//! The self-collision pairs of a spec (`self_collision`), as `mpc check` lists them.

use mpc_spec::Kinematics;

use crate::check::short;

/// The columns of the pairs' table.
pub(crate) const HEADER: [&str; 6] = ["#", "sphere", "link", "sphere", "link", "joints apart"];
/// Which columns are right-aligned.
pub(crate) const RIGHT: [bool; 6] = [true, false, false, false, false, true];

/// How a sphere is named in listings: its `name`, or `#i` when it has none.
pub(crate) fn label(k: &Kinematics, i: usize) -> String {
    k.spheres[i].name.clone().unwrap_or_else(|| format!("#{i}"))
}

/// The line above the table: how many pairs, and the margin they keep.
pub(crate) fn heading(k: &Kinematics) -> String {
    let n = k.self_pairs.len();
    format!(
        "self-collision pairs ({n} pair{}; each keeps |c_a - c_b| >= r_a + r_b + margin, margin {} m):",
        if n == 1 { "" } else { "s" },
        short(k.self_margin)
    )
}

/// One row per pair: the spheres, their links and the movable joints between the links.
pub(crate) fn rows(k: &Kinematics) -> Vec<Vec<String>> {
    k.self_pairs
        .iter()
        .enumerate()
        .map(|(i, &(a, b))| {
            let (la, lb) = (k.spheres[a].link, k.spheres[b].link);
            vec![
                i.to_string(),
                label(k, a),
                k.links[la].link.clone(),
                label(k, b),
                k.links[lb].link.clone(),
                k.joints_between(la, lb).len().to_string(),
            ]
        })
        .collect()
}
