//! The `fk` module of a problem with kinematics: a pose function per link the problem uses, the
//! end-effector pose, the sphere centres, and their constants.

use std::collections::BTreeMap;

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

use mpc_spec::Problem;

use super::kernel::{kernel, Index, InputNames, KernelDef, Param, Write};
use super::{float, EmitError, EmitStats};
use crate::ocp::StageFunctions;
use crate::sym::{Arg, Id};

/// The `fk` module: map-frame poses of the links the problem uses, the end-effector point and
/// the sphere centres, as straight-line functions of the state (empty without kinematics).
pub(super) fn fk_module(
    problem: &Problem,
    funcs: &StageFunctions,
    names: &InputNames,
    stats: &mut EmitStats,
) -> Result<TokenStream, EmitError> {
    let Some(kin) = &problem.kinematics else { return Ok(quote!()) };
    let g = &funcs.graph;
    // A pose function `name(x) -> [f64; 7]` over its kernel `name_matrix(x, m)`, which writes the
    // rotation (row-major, 9) and the translation (3).
    let mut pose_fn =
        |name: &str, what: &str, r: &[[Id; 3]; 3], p: &[Id; 3]| -> Result<TokenStream, EmitError> {
            let matrix = format!("{name}_matrix");
            let ids: Vec<Id> = r.iter().flatten().chain(p).copied().collect();
            let def = KernelDef {
                name: matrix.clone().into(),
                doc: format!("{what} in the map frame as a rotation (row-major, 9) and a translation (3).")
                    .into(),
                params: vec![Param::input("x", Arg::W, "NX"), Param::output("m", "12")],
                ret: None,
                writes: ids
                    .into_iter()
                    .enumerate()
                    .map(|(k, id)| Write { target: "m", index: Index::Flat(k), id })
                    .collect(),
            };
            let (tokens, ops) = kernel(g, &def, names)?;
            stats.kernel_ops.push((format!("fk::{matrix}"), ops));
            let doc = format!("{what} in the map frame: `[x, y, z, qw, qx, qy, qz]`.");
            let (f, fm) = (format_ident!("{}", name), format_ident!("{}", matrix));
            Ok(quote! {
                #tokens
                #[doc = #doc]
                #[inline]
                pub fn #f(x: &[f64; NX]) -> [f64; 7] {
                    let mut m = [0.0; 12];
                    #fm(x, &mut m);
                    ::mpc_runtime::math::pose_from_matrix(&m)
                }
            })
        };
    let mut items = Vec::new();
    let mut seen = BTreeMap::new();
    let mut link_names = Vec::new();
    for (link, pose) in &funcs.link_poses {
        let fname = fn_ident(link, &mut seen)?;
        items.push(pose_fn(&fname, &format!("Pose of link `{link}`"), &pose.r, &pose.p)?);
        link_names.push(link.as_str());
    }
    let nlinks = Literal::usize_unsuffixed(link_names.len());
    let mut consts = vec![quote! {
        /// The links the problem uses (end effector, spheres), each with a pose function here.
        pub const LINKS: [&str; #nlinks] = [#(#link_names),*];
    }];
    if let (Some(e), Some((pos, rot))) = (&kin.end_effector, &funcs.end_effector) {
        let link = kin.links[e.link].link.as_str();
        let what = format!(
            "The end-effector pose (the point `EE_OFFSET` of link `{link}` with the link's orientation; the target the stage cost tracks has the same layout)"
        );
        items.push(pose_fn("end_effector", &what, rot, pos)?);
        let off: Vec<TokenStream> =
            e.offset.iter().map(|&v| float(v, "end_effector.offset")).collect::<Result<_, _>>()?;
        consts.push(quote! {
            /// The end-effector link.
            pub const EE_LINK: &str = #link;
            /// The tracked point in the end-effector link's frame (m).
            pub const EE_OFFSET: [f64; 3] = [#(#off),*];
        });
    }
    if !funcs.sphere_centers.is_empty() {
        let ns = funcs.sphere_centers.len();
        let writes: Vec<Write> = funcs
            .sphere_centers
            .iter()
            .flatten()
            .enumerate()
            .map(|(k, &id)| Write { target: "c", index: Index::Flat(k), id })
            .collect();
        let def = KernelDef {
            name: "sphere_centers".into(),
            doc: "Map-frame centres of the collision spheres, `(x, y, z)` each, in spec order.".into(),
            params: vec![Param::input("x", Arg::W, "NX"), Param::output("c", "3 * NSPHERE")],
            ret: None,
            writes,
        };
        let (tokens, ops) = kernel(g, &def, names)?;
        stats.kernel_ops.push(("fk::sphere_centers".into(), ops));
        items.push(tokens);
        items.push(super::typed::sphere_items());
        let nsl = Literal::usize_unsuffixed(ns);
        let margin = problem.obstacles.as_ref().map_or(0.0, |o| o.sphere_margin);
        let radii: Vec<TokenStream> = kin
            .spheres
            .iter()
            .map(|s| float(s.radius, "collision sphere radius"))
            .collect::<Result<_, _>>()?;
        let links: Vec<&str> = kin.spheres.iter().map(|s| kin.links[s.link].link.as_str()).collect();
        let margin = float(margin, "obstacles.sphere_margin")?;
        consts.push(quote! {
            /// Collision spheres.
            pub const NSPHERE: usize = #nsl;
            /// Radius of each sphere (m); its barrier uses `radius + SPHERE_MARGIN`.
            pub const SPHERE_RADII: [f64; NSPHERE] = [#(#radii),*];
            /// The link carrying each sphere.
            pub const SPHERE_LINKS: [&str; NSPHERE] = [#(#links),*];
            /// Margin added to every sphere's radius in its CBF (m).
            pub const SPHERE_MARGIN: f64 = #margin;
        });
    }
    let doc = format!(
        "Forward kinematics of `{}` from its URDF: map-frame poses as functions of the state `x` (the root link `{}` at the base pose).",
        problem.name, kin.root
    );
    Ok(quote! {
        #[doc = #doc]
        pub mod fk {
            #[allow(unused_imports)]
            use super::NX;
            #(#consts)*
            #(#items)*
        }
    })
}

/// A snake-case function name for a link (`arm_tool_link`), unique within the module.
fn fn_ident(name: &str, seen: &mut BTreeMap<String, String>) -> Result<String, EmitError> {
    let s = mpc_spec::names::link_fn(name);
    // Each link takes two names: its pose function and the `_matrix` kernel under it.
    for taken in [s.clone(), format!("{s}_matrix")] {
        if let Some(prev) = seen.insert(taken.clone(), name.to_string()) {
            return Err(EmitError::NameCollision(format!(
                "links `{prev}` and `{name}` both need `fk::{taken}`"
            )));
        }
    }
    Ok(s)
}
