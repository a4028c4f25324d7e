//! The Rust names the generator derives from a spec, in one place: the decoder rejects a spec
//! whose names would collide in the generated module (`name-collision`, `invalid-name`, with a
//! location), and `mpc-codegen` builds its identifiers with these same functions, so the check
//! and the emitted code cannot disagree.
//!
//! The generated file is `pub mod <module> { <MODULE_ITEMS>, pub struct <Type>; ... }` with
//! `pub mod state { <CONST(state)> }`, `pub mod control { <CONST(control)> }` and, with
//! kinematics, `pub mod fk { <link_fn(link)>, <link_fn(link)>_matrix, ... }`.

/// Every item the generator puts at the top level of a robot's module besides its type: the
/// sizes, offsets, tables and submodules (`codegen/src/emit.rs`; a codegen test checks that the
/// emitted module has no other item).
pub const MODULE_ITEMS: &[&str] = &[
    "FINGERPRINT",
    "N",
    "NX",
    "NU",
    "NS",
    "NW",
    "NOBS",
    "NG",
    "M",
    "NP",
    "P_XREF",
    "P_OBS",
    "P_OBS_NEXT",
    "OBS_DIM",
    "NBODY",
    "NT",
    "P_TARGET",
    "NTUNE",
    "P_TUNE",
    "TUNING_NAMES",
    "TUNING_DEFAULTS",
    "TUNING_KINDS",
    "W_STATE",
    "W_CONTROL",
    "W_SLACK",
    "DT",
    "STATE_NAMES",
    "CONTROL_NAMES",
    "STATE_WRAPS",
    "W_LOWER",
    "W_UPPER",
    "XN_LOWER",
    "XN_UPPER",
    "STATE_RATE_LOWER",
    "STATE_RATE_UPPER",
    "G_SOFT_WEIGHT",
    "SPEED_NORM",
    "PHI_JAC_NZ",
    "G_JAC_NZ",
    "COST_GRAD_NZ",
    "HESS_NZ",
    "HESS_NO_SOFT_NZ",
    "TERMINAL_GRAD_NZ",
    "TERMINAL_HESS_NZ",
    "state",
    "control",
    "kernels",
    "fk",
];

/// Names of the `fk` module that are not link functions.
pub const FK_ITEMS: &[&str] = &[
    "LINKS",
    "EE_LINK",
    "EE_OFFSET",
    "NSPHERE",
    "SPHERE_RADII",
    "SPHERE_LINKS",
    "SPHERE_MARGIN",
    "NX",
    "end_effector",
    "end_effector_matrix",
    "sphere_centers",
];

/// Rust keywords, strict and reserved (2015 to 2024 editions), `Self` included.
pub const KEYWORDS: &[&str] = &[
    "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum", "extern", "false",
    "fn", "for", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return",
    "self", "Self", "static", "struct", "super", "trait", "true", "type", "unsafe", "use", "where", "while",
    "abstract", "become", "box", "do", "final", "gen", "macro", "override", "priv", "try", "typeof",
    "unsized", "virtual", "yield",
];

/// Names a robot's type must not take: the prelude's (the module uses `Ok`, `Some`, ... unqualified,
/// and a unit struct of that name would shadow them).
pub const PRELUDE: &[&str] = &[
    "Copy",
    "Send",
    "Sized",
    "Sync",
    "Unpin",
    "Drop",
    "Fn",
    "FnMut",
    "FnOnce",
    "Box",
    "ToOwned",
    "Clone",
    "PartialEq",
    "PartialOrd",
    "Eq",
    "Ord",
    "AsRef",
    "AsMut",
    "Into",
    "From",
    "Default",
    "Iterator",
    "Extend",
    "IntoIterator",
    "DoubleEndedIterator",
    "ExactSizeIterator",
    "Option",
    "Some",
    "None",
    "Result",
    "Ok",
    "Err",
    "String",
    "ToString",
    "Vec",
    "TryFrom",
    "TryInto",
    "FromIterator",
    "Debug",
    "Hash",
];

/// Names a robot's module must not take: primitive types and the crates the generated code and
/// its users name (a module `f64` or `core` next to the user's code would shadow them).
pub const RESERVED_MODULES: &[&str] = &[
    "bool",
    "char",
    "str",
    "u8",
    "u16",
    "u32",
    "u64",
    "u128",
    "usize",
    "i8",
    "i16",
    "i32",
    "i64",
    "i128",
    "isize",
    "f32",
    "f64",
    "std",
    "core",
    "alloc",
    "mpc_runtime",
    "mpc_codegen",
    "mpc_spec",
];

/// The module (and `include!` file stem) of robot `name`: its lower case.
pub fn module_name(robot: &str) -> String {
    robot.to_lowercase()
}

/// The type of robot `name`: CamelCase of its `_`-separated parts (`tiago_pro` -> `TiagoPro`).
pub fn type_name(robot: &str) -> String {
    robot
        .split('_')
        .filter(|p| !p.is_empty())
        .map(|p| {
            let mut c = p.chars();
            match c.next() {
                Some(first) => first.to_ascii_uppercase().to_string() + c.as_str(),
                None => String::new(),
            }
        })
        .collect()
}

/// The index constant of a state or control (in `state` or `control`): its upper case.
pub fn const_name(variable: &str) -> String {
    variable.to_uppercase()
}

/// The `fk` function of a link: lower snake case, prefixed with `link_` where it would not be an
/// identifier or would take one of [`FK_ITEMS`]; its kernel is `<name>_matrix`.
pub fn link_fn(link: &str) -> String {
    let mut s: String =
        link.chars().map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '_' }).collect();
    if s.is_empty()
        || s.starts_with(|c: char| c.is_ascii_digit())
        || s == "_"
        || KEYWORDS.contains(&s.as_str())
    {
        s.insert_str(0, "link_");
    }
    if FK_ITEMS.contains(&s.as_str()) {
        s.insert_str(0, "link_");
    }
    s
}

/// Whether `s` is a plain Rust identifier (ASCII, not a keyword, not `_`).
pub fn is_identifier(s: &str) -> bool {
    s.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')
        && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        && s != "_"
        && !KEYWORDS.contains(&s)
}

/// What is wrong with a name the generator derives.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NameProblem {
    /// The derived name is not a usable Rust identifier (a keyword, a leading digit, ...).
    Invalid(String),
    /// The derived name collides with (or shadows) another name of the generated code.
    Collision(String),
}

/// Why robot `name` (already an identifier stem) gives an unusable module or type, if it does.
pub fn robot_problem(robot: &str) -> Option<NameProblem> {
    let (module, ty) = (module_name(robot), type_name(robot));
    if !is_identifier(&module) {
        Some(NameProblem::Invalid(format!("its module `{module}` is not a Rust identifier (a keyword)")))
    } else if !is_identifier(&ty) {
        Some(NameProblem::Invalid(format!("its type `{ty}` is not a Rust identifier")))
    } else if RESERVED_MODULES.contains(&module.as_str()) {
        Some(NameProblem::Collision(format!(
            "its module `{module}` would shadow the primitive type or crate `{module}`"
        )))
    } else if MODULE_ITEMS.contains(&ty.as_str()) {
        Some(NameProblem::Collision(format!(
            "its type `{ty}` collides with the generated item `{ty}` of the module"
        )))
    } else if PRELUDE.contains(&ty.as_str()) {
        Some(NameProblem::Collision(format!(
            "its type `{ty}` would shadow the prelude's `{ty}` in the generated module"
        )))
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_of_the_reference_robots() {
        assert_eq!((module_name("tiago"), type_name("tiago")), ("tiago".into(), "Tiago".into()));
        assert_eq!(type_name("fetch_seed"), "FetchSeed");
        assert_eq!(robot_problem("fetch_seed"), None);
        for bad in ["n", "N", "m", "N_X", "n_x", "Self", "self", "crate", "super", "ok", "f64", "_1", "Fn"] {
            assert!(robot_problem(bad).is_some(), "{bad}");
        }
        assert_eq!(link_fn("arm-tool link"), "arm_tool_link");
        assert_eq!(link_fn("3d"), "link_3d");
        assert_eq!(link_fn("end_effector"), "link_end_effector");
        assert_eq!(link_fn("self"), "link_self");
    }
}
