//! The Rust names the generator derives from a spec, in one place: the decoder rejects a spec
//! whose names would collide in the generated module (`name-collision`, `invalid-name`, with a
//! location), and `mpc-codegen` builds its identifiers with these same functions, so the check
//! and the emitted code cannot disagree.
//!
//! The generated file is `pub mod <module> { <MODULE_ITEMS>, pub struct <Type>; ... }` with
//! `pub mod state { <CONST(state)> }`, `pub mod control { <CONST(control)> }` and, with
//! kinematics, `pub mod fk { <link_fn(link)>, <link_fn(link)>_matrix, ... }`.

/// Every item the generator puts at the top level of a robot's module besides its type: the
/// sizes, offsets, tables and submodules (`codegen/src/emit/constants.rs`; a codegen test checks
/// that the emitted module has no other item).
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
    "NG_TAIL",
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
    "G_TAIL_JAC_NZ",
    "HESS_TAIL_NZ",
    "TERMINAL_GRAD_NZ",
    "TERMINAL_HESS_NZ",
    "NTARGET_ROWS",
    "Input",
    "state_at",
    "control_at",
    "u0",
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
    "sphere_points",
    "sphere_points_at",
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

/// Names a robot's module must not take: primitive types, and the crates that the generated code,
/// a driver crate of `mpc` or a firmware crate name at the root where the module is included (a
/// module `f64`, `core` or `mpc_cli` there would shadow them: a driver's `main` calls
/// `mpc_cli::main_with`, so `robot: mpc_cli` gave a driver that did not compile). The decoder
/// refuses a robot whose module (its lower case) is one of them (`name-collision`), and so does
/// `mpc_codegen::Builder::name` through [`robot_problem`]; [`check_module_name`] checks a name
/// alone.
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
    "proc_macro",
    "test",
    "mpc_runtime",
    "mpc_cli",
    "mpc_codegen",
    "mpc_spec",
    "mpc_sim",
    "mpc_generic",
    "mpc_generated",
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

/// Why `module` cannot be a module name (not an identifier), if it cannot.
fn invalid_module(module: &str) -> Option<String> {
    let keyword = if KEYWORDS.contains(&module) { " (a keyword)" } else { "" };
    (!is_identifier(module)).then(|| format!("its module `{module}` is not a Rust identifier{keyword}"))
}

/// Why `module` would shadow a primitive type or crate ([`RESERVED_MODULES`]), if it would; the
/// message names the reserved list.
fn reserved_module(module: &str) -> Option<String> {
    RESERVED_MODULES.contains(&module).then(|| {
        format!(
            "its module `{module}` would shadow the primitive type or crate `{module}` (reserved module names: {})",
            RESERVED_MODULES.join(", ")
        )
    })
}

/// Checks the module that robot name `name` gives ([`module_name`]: its lower case, so a module
/// name is checked as itself): `Err` with the reason when it is not a Rust identifier or is one
/// of [`RESERVED_MODULES`]. For a generator that takes a module name from elsewhere than a spec
/// (`mpc_codegen::Builder::name`); [`robot_problem`] checks the type name too.
pub fn check_module_name(name: &str) -> Result<(), String> {
    let module = module_name(name);
    match invalid_module(&module).or_else(|| reserved_module(&module)) {
        Some(why) => Err(why),
        None => Ok(()),
    }
}

/// Why robot `name` (already an identifier stem) gives an unusable module or type, if it does.
pub fn robot_problem(robot: &str) -> Option<NameProblem> {
    let (module, ty) = (module_name(robot), type_name(robot));
    if let Some(why) = invalid_module(&module) {
        Some(NameProblem::Invalid(why))
    } else if !is_identifier(&ty) {
        Some(NameProblem::Invalid(format!("its type `{ty}` is not a Rust identifier")))
    } else if let Some(why) = reserved_module(&module) {
        Some(NameProblem::Collision(why))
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

    #[test]
    fn reserved_modules() {
        for name in RESERVED_MODULES {
            for robot in [name.to_string(), name.to_uppercase()] {
                let why = check_module_name(&robot).expect_err(&robot);
                assert!(why.contains(&RESERVED_MODULES.join(", ")), "{why}");
                assert!(
                    matches!(robot_problem(&robot), Some(NameProblem::Collision(w)) if w == why),
                    "{robot}"
                );
            }
        }
        for near in ["mpc_cli2", "mpc", "tests", "std_robot", "mpc_cli_robot", "testbot"] {
            assert_eq!(check_module_name(near), Ok(()), "{near}");
            assert_eq!(robot_problem(near), None, "{near}");
        }
        assert!(check_module_name("type").is_err_and(|w| w.ends_with("(a keyword)")));
        assert!(check_module_name("a-b").is_err_and(|w| w.ends_with("is not a Rust identifier")));
    }
}
