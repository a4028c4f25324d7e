//! UI tests: one bad spec per error kind, its full rendered report checked against
//! `tests/ui/<code>.stderr`. Run with `BLESS=1` to (re)write the expected files.
//!
//! Paths are relative to the crate (cargo runs tests with cwd = mpc-spec/), so the rendered
//! reports hold no absolute paths.

use std::path::Path;

use mpc_spec::{Diagnostic, ErrorKind, Report};

/// Loads a spec that must fail.
fn fail(spec: &str) -> Report {
    match mpc_spec::load(spec) {
        Ok(p) => panic!("{spec} loaded but should fail: {p:#?}"),
        Err(r) => r,
    }
}

/// Compares `actual` with the file `expected_path`, or writes it when `BLESS=1`.
fn compare(expected_path: &str, actual: &str) {
    if std::env::var("BLESS").is_ok_and(|v| v == "1") {
        if let Err(e) = std::fs::write(expected_path, actual) {
            panic!("cannot write {expected_path}: {e}");
        }
        return;
    }
    let expected = match std::fs::read_to_string(expected_path) {
        Ok(s) => s,
        Err(e) => panic!(
            "cannot read {expected_path} ({e}); run with BLESS=1 to create it.\nactual output:\n{actual}"
        ),
    };
    if expected != actual {
        let mut diff = String::new();
        let (e_lines, a_lines): (Vec<&str>, Vec<&str>) =
            (expected.lines().collect(), actual.lines().collect());
        for i in 0..e_lines.len().max(a_lines.len()) {
            let (e, a) = (e_lines.get(i), a_lines.get(i));
            if e != a {
                diff.push_str(&format!(
                    "line {}:\n  - {}\n  + {}\n",
                    i + 1,
                    e.unwrap_or(&"<none>"),
                    a.unwrap_or(&"<none>")
                ));
            }
        }
        panic!(
            "rendered report differs from {expected_path} (run with BLESS=1 to accept):\n{diff}\n--- expected\n{expected}\n--- actual\n{actual}"
        );
    }
}

/// One UI case: the spec fails with exactly one diagnostic of `kind`, located at `file:line:col`
/// (`None` when the kind has no location), with a hint when `hint` is set.
fn ui(kind: ErrorKind, spec: &str, file: &str, at: Option<(usize, usize)>, hint: bool) -> Diagnostic {
    let report = fail(spec);
    compare(&format!("tests/ui/{}.stderr", kind.code()), &format!("{report}\n"));
    assert_eq!(report.kinds(), [kind], "{report}");
    assert!(report.inputs.contains(&spec.into()), "inputs {:?}", report.inputs);
    let d = report.diagnostics[0].clone();
    assert_eq!(d.file, Path::new(file));
    assert_eq!((d.line, d.column), (at.map(|a| a.0), at.map(|a| a.1)), "{report}");
    assert!(!d.expected.is_empty(), "{report}");
    assert!(!d.message.is_empty(), "{report}");
    assert_eq!(d.hint.is_some(), hint, "hint of {report}");
    if at.is_some() {
        assert!(d.source_line.is_some(), "{report}");
    }
    d
}

macro_rules! ui_tests {
    ($( $name:ident: $kind:ident, $at:expr, $hint:expr; )*) => {
        $(
            #[test]
            fn $name() {
                let code = ErrorKind::$kind.code();
                let spec = format!("tests/ui/{code}.yaml");
                ui(ErrorKind::$kind, &spec, &spec, $at, $hint);
            }
        )*

        /// Every kind has its UI test.
        #[test]
        fn every_kind_has_a_ui_test() {
            let mut covered = vec![
                ErrorKind::SpecUnreadable,
                ErrorKind::UnknownJoint,
                ErrorKind::UrdfParse,
                ErrorKind::UnsupportedJoint,
                ErrorKind::ZeroRangeJoint,
                ErrorKind::MissingVelocityLimit,
                ErrorKind::BadMimic,
                $( ErrorKind::$kind, )*
            ];
            covered.sort();
            covered.dedup();
            assert_eq!(covered, ErrorKind::ALL);
            for kind in ErrorKind::ALL {
                let stderr = format!("tests/ui/{}.stderr", kind.code());
                assert!(Path::new(&stderr).exists() || std::env::var("BLESS").is_ok(), "no {stderr}");
            }
        }
    };
}

ui_tests! {
    yaml_syntax: YamlSyntax, Some((11, 18)), false;
    duplicate_key: DuplicateKey, Some((11, 3)), true;
    unknown_key: UnknownKey, Some((12, 1)), true;
    missing_key: MissingKey, Some((8, 1)), false;
    wrong_type: WrongType, Some((10, 7)), false;
    non_finite: NonFinite, Some((7, 54)), true;
    out_of_range: OutOfRange, Some((8, 27)), false;
    invalid_value: InvalidValue, Some((3, 15)), true;
    invalid_name: InvalidName, Some((2, 8)), true;
    name_collision: NameCollision, Some((7, 15)), true;
    duplicate_name: DuplicateName, Some((7, 15)), true;
    forbidden_key: ForbiddenKey, Some((7, 40)), true;
    conflicting_keys: ConflictingKeys, Some((7, 3)), true;
    invalid_bounds: InvalidBounds, Some((6, 57)), false;
    missing_urdf: MissingUrdf, Some((5, 3)), true;
    urdf_unreadable: UrdfUnreadable, Some((3, 7)), false;
    unknown_link: UnknownLink, Some((6, 34)), true;
    no_chain: NoChain, Some((6, 29)), true;
    unknown_variable: UnknownVariable, Some((10, 17)), true;
    missing_weight: MissingWeight, Some((10, 3)), true;
    zero_control_weight: ZeroControlWeight, Some((11, 15)), true;
    fixed_base_obstacles: FixedBaseObstacles, Some((12, 1)), true;
    no_kinematics: NoKinematics, Some((11, 1)), true;
    link_off_chain: LinkOffChain, Some((12, 13)), true;
    unknown_sphere: UnknownSphere, Some((15, 21)), true;
}

#[test]
fn spec_unreadable() {
    let d = ui(
        ErrorKind::SpecUnreadable,
        "tests/ui/does-not-exist.yaml",
        "tests/ui/does-not-exist.yaml",
        None,
        false,
    );
    assert!(d.message.contains("does-not-exist.yaml"));
}

#[test]
fn unknown_joint() {
    let d = ui(
        ErrorKind::UnknownJoint,
        "tests/ui/unknown-joint.yaml",
        "tests/ui/unknown-joint.yaml",
        Some((9, 5)),
        true,
    );
    assert_eq!(d.yaml_path, "joints.overrides.arm_8_joint");
    assert_eq!(d.hint.as_deref(), Some("did you mean `arm_7_joint`?"));
    assert_eq!(d.width, "arm_8_joint".len());
}

#[test]
fn urdf_parse() {
    // Located at the closing tag that breaks the nesting (issue 13: every URDF error has a line).
    let d = ui(ErrorKind::UrdfParse, "tests/ui/urdf-parse.yaml", "tests/ui/broken.urdf", Some((5, 1)), false);
    assert!(d.message.contains("not properly nested"), "{}", d.message);
}

// URDF problems are located in the URDF, at the joint's `name="..."` attribute.
#[test]
fn unsupported_joint() {
    ui(
        ErrorKind::UnsupportedJoint,
        "tests/ui/unsupported-joint.yaml",
        "tests/ui/arm.urdf",
        Some((61, 10)),
        true,
    );
}

#[test]
fn zero_range_joint() {
    let d = ui(
        ErrorKind::ZeroRangeJoint,
        "tests/ui/zero-range-joint.yaml",
        "tests/ui/arm.urdf",
        Some((52, 10)),
        true,
    );
    assert!(d.hint.is_some_and(|h| h.contains("joints.skip")));
}

#[test]
fn missing_velocity_limit() {
    let d = ui(
        ErrorKind::MissingVelocityLimit,
        "tests/ui/missing-velocity-limit.yaml",
        "tests/ui/arm.urdf",
        Some((57, 10)),
        true,
    );
    assert!(d.hint.is_some_and(|h| h.contains("max_velocity")));
}

#[test]
fn bad_mimic() {
    ui(ErrorKind::BadMimic, "tests/ui/bad-mimic.yaml", "tests/ui/arm.urdf", Some((76, 10)), true);
}

#[test]
fn three_independent_mistakes_are_all_reported_in_line_order() {
    let report = fail("tests/ui/three-mistakes.yaml");
    compare("tests/ui/three-mistakes.stderr", &format!("{report}\n"));
    assert_eq!(report.kinds(), [ErrorKind::OutOfRange, ErrorKind::UnknownVariable, ErrorKind::UnknownKey]);
    let at: Vec<(Option<usize>, Option<usize>)> =
        report.diagnostics.iter().map(|d| (d.line, d.column)).collect();
    assert_eq!(at, [(Some(13), Some(7)), (Some(15), Some(38)), (Some(17), Some(1))]);
    let paths: Vec<&str> = report.diagnostics.iter().map(|d| d.yaml_path.as_str()).collect();
    assert_eq!(paths, ["horizon.dt", "cost.Q.wrist_rol_joint", "colour"]);
    assert_eq!(report.diagnostics[1].hint.as_deref(), Some("did you mean `wrist_roll_joint`?"));
    assert!(report.to_string().ends_with("error: 3 errors in tests/ui/three-mistakes.yaml"));
}

/// A bare `*` in a weight map is a YAML alias: the syntax error says to quote it.
#[test]
fn bare_star_weight_gets_a_quoting_hint() {
    let spec = "robot: r\nbase: { type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.0 }\n\
                joints:\n  list:\n    - { name: j, type: prismatic, lower: 0.0, upper: 1.0, max_velocity: 1.0 }\n\
                horizon: { steps: 5, dt: 0.1 }\ncost:\n  Q: { x: 1.0, *: 1.0 }\n  R: { \"*\": 1.0 }\n";
    let r = mpc_spec::load_str(Path::new("bare.yaml"), spec, &mpc_spec::LoadOptions::default()).unwrap_err();
    assert_eq!(r.kinds(), [ErrorKind::YamlSyntax], "{r}");
    let text = r.to_string();
    assert!(text.contains("bare.yaml:8:") && text.contains("quote it, as in `{ \"*\": 1.0 }`"), "{text}");
}
