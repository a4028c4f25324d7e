//! The angle convention as a choice (issue 32): `base.wrap_heading`, `joints.list[].wrap` and
//! `joints.overrides.<joint>.wrap` set [`mpc_spec::State::wraps`]; the defaults are the kinds'
//! (heading and continuous joints wrap, revolute and prismatic ones do not); `wrap: true` on a
//! prismatic joint and `wrap_heading` on a fixed base are located errors; the unknown-key
//! suggestions know the new keys.

use std::path::Path;

use mpc_spec::{Diagnostic, ErrorKind, LoadOptions, Problem, Report};

/// A spec named as if it sat in tests/ui/ (so `urdf: arm.urdf` is the test URDF).
fn spec(text: &str) -> Result<Problem, Report> {
    mpc_spec::load_str(Path::new("tests/ui/inline.yaml"), text, &LoadOptions::default())
}

fn ok(text: &str) -> Problem {
    spec(text).unwrap_or_else(|r| panic!("spec fails:\n{r}\n--- spec\n{text}"))
}

/// The one diagnostic of a spec that must fail with exactly one error.
fn one_error(text: &str) -> Diagnostic {
    match spec(text) {
        Ok(p) => panic!("spec loads but should fail: {p:#?}\n--- spec\n{text}"),
        Err(r) => {
            assert_eq!(r.diagnostics.len(), 1, "{r}");
            r.diagnostics[0].clone()
        }
    }
}

const TAIL: &str = "horizon: { steps: 10, dt: 0.1 }\ncost:\n  Q: { \"*\": 1.0 }\n  R: { \"*\": 0.1 }\n";
const DIFF: &str = "type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.0";

/// The test URDF's chain `base_link` -> `tool` (shoulder and elbow revolute, wrist continuous),
/// with position bounds, the base map's extra keys and the joints' extra lines.
fn chain(base_extra: &str, joints_extra: &str) -> String {
    format!(
        "robot: demo\nurdf: arm.urdf\nbase: {{ {DIFF}{base_extra} }}\njoints:\n  chain: {{ root: base_link, tip: tool }}\n  position_bounds: true\n{joints_extra}{TAIL}"
    )
}

/// Joints given in the spec: a prismatic lift, a revolute elbow, a continuous roll, each entry
/// followed by its extra keys.
fn listed(lift: &str, elbow: &str, roll: &str, extra: &str) -> String {
    format!(
        "robot: demo\nbase: {{ {DIFF} }}\njoints:\n  list:\n    - {{ name: lift, type: prismatic, lower: 0.0, upper: 0.4, max_velocity: 0.1{lift} }}\n    - {{ name: elbow, type: revolute, lower: -2.5, upper: 2.5, max_velocity: 1.0{elbow} }}\n    - {{ name: roll, type: continuous, max_velocity: 2.0{roll} }}\n  position_bounds: true\n{extra}{TAIL}"
    )
}

/// `(name, wraps)` of every state.
fn wraps(p: &Problem) -> Vec<(&str, bool)> {
    p.states.iter().map(|s| (s.name.as_str(), s.wraps)).collect()
}

#[test]
fn defaults_are_the_kinds() {
    let p = ok(&chain("", ""));
    assert_eq!(
        wraps(&p),
        [("x", false), ("y", false), ("theta", true), ("shoulder", false), ("elbow", false), ("wrist", true)]
    );
    // Written out, the defaults give the same problem.
    let explicit = ok(&chain(
        ", wrap_heading: true",
        "  overrides:\n    shoulder: { wrap: false }\n    wrist: { wrap: true }\n",
    ));
    assert_eq!(explicit, p);
    let l = ok(&listed("", "", "", ""));
    assert_eq!(wraps(&l)[3..], [("lift", false), ("elbow", false), ("roll", true)]);
    let l2 = ok(&listed(", wrap: false", ", wrap: false", ", wrap: true", ""));
    assert_eq!(l2, l);
}

#[test]
fn wrap_heading_false_keeps_the_heading_error_unwrapped() {
    let p = ok(&chain(", wrap_heading: false", ""));
    let theta = &p.states[2];
    assert_eq!(theta.name, "theta");
    assert!(!theta.wraps);
    // Nothing else changes.
    let mut q = ok(&chain("", ""));
    q.states[2].wraps = false;
    assert_eq!(p, q);
}

#[test]
fn overrides_set_wrap_and_a_wrapping_revolute_joint_keeps_its_bounds() {
    let p = ok(&chain("", "  overrides:\n    shoulder: { wrap: true }\n    wrist: { wrap: false }\n"));
    let shoulder = &p.states[3];
    assert!(shoulder.wraps);
    // The error wraps; the limits and the state bound stay.
    assert!(shoulder.bounded);
    assert_eq!((shoulder.position_lower, shoulder.position_upper), (-1.5, 1.5));
    let wrist = &p.states[5];
    assert!(!wrist.wraps);
    // Still continuous: no limits, no bound.
    assert!(!wrist.bounded);
    assert_eq!((wrist.position_lower, wrist.position_upper), (f64::NEG_INFINITY, f64::INFINITY));
    // `type: continuous` with `wrap: false` beside it: a continuous joint that does not wrap.
    let q = ok(&chain("", "  overrides:\n    elbow: { type: continuous, wrap: false }\n"));
    assert!(!q.states[4].wraps && !q.states[4].bounded);
}

#[test]
fn list_entries_set_wrap_and_an_override_wins() {
    let p = ok(&listed(", wrap: false", ", wrap: true", ", wrap: false", ""));
    assert_eq!(wraps(&p)[3..], [("lift", false), ("elbow", true), ("roll", false)]);
    assert!(p.states[4].bounded && (p.states[4].position_lower, p.states[4].position_upper) == (-2.5, 2.5));
    // The override over the list's value.
    let q = ok(&listed(
        "",
        ", wrap: true",
        ", wrap: false",
        "  overrides:\n    elbow: { wrap: false }\n    roll: { wrap: true }\n",
    ));
    assert_eq!(wraps(&q)[3..], [("lift", false), ("elbow", false), ("roll", true)]);
}

#[test]
fn wrap_true_on_a_prismatic_joint_is_a_located_invalid_value() {
    // In the list: line 5, at the value `true`.
    let text = listed(", wrap: true", "", "", "");
    let line5 = text.lines().nth(4).unwrap();
    let d = one_error(&text);
    assert_eq!(d.kind, ErrorKind::InvalidValue);
    assert_eq!(d.file, Path::new("tests/ui/inline.yaml"));
    assert_eq!((d.line, d.column), (Some(5), Some(line5.find("true").unwrap() + 1)), "{d:?}");
    assert_eq!(d.width, "true".len());
    assert_eq!(d.yaml_path, "joints.list[0].wrap");
    assert!(d.message.contains("prismatic joint `lift` cannot wrap"), "{}", d.message);
    assert!(d.expected.contains("wrap: false"), "{}", d.expected);
    assert!(d.hint.as_deref().is_some_and(|h| h.contains("remove `wrap`")), "{:?}", d.hint);
    // `wrap: false` on it is the default written out.
    ok(&listed(", wrap: false", "", "", ""));

    // In the overrides of a chain (the test URDF's `finger_joint` is prismatic): line 9.
    let text = format!(
        "robot: demo\nurdf: arm.urdf\nbase: {{ {DIFF} }}\njoints:\n  chain: {{ root: base_link, tip: finger_mimic_link }}\n  overrides:\n    wrist: {{ wrap: false }}\n    finger_joint:\n      wrap: true\n{TAIL}"
    );
    let d = one_error(&text);
    assert_eq!(d.kind, ErrorKind::InvalidValue);
    assert_eq!((d.line, d.column), (Some(9), Some(13)), "{d:?}");
    assert_eq!(d.yaml_path, "joints.overrides.finger_joint.wrap");
    assert!(d.message.contains("prismatic joint `finger_joint` cannot wrap"), "{}", d.message);
    assert!(d.hint.is_some());
}

#[test]
fn wrap_heading_on_a_fixed_base_is_a_located_forbidden_key() {
    let text = format!(
        "robot: demo\nurdf: arm.urdf\nbase:\n  type: fixed\n  wrap_heading: false\njoints:\n  chain: {{ root: base_link, tip: tool }}\n{TAIL}"
    );
    let d = one_error(&text);
    assert_eq!(d.kind, ErrorKind::ForbiddenKey);
    assert_eq!((d.line, d.column), (Some(5), Some(3)), "{d:?}");
    assert_eq!(d.width, "wrap_heading".len());
    assert!(d.message.contains("`wrap_heading` is not allowed for a fixed base"), "{}", d.message);
    assert!(d.hint.as_deref().is_some_and(|h| h.contains("remove this key")), "{:?}", d.hint);
}

#[test]
fn a_wrap_that_is_not_a_boolean_is_a_wrong_type() {
    for text in [
        chain(", wrap_heading: 1", ""),
        chain("", "  overrides:\n    wrist: { wrap: off }\n"),
        listed("", ", wrap: \"yes\"", "", ""),
    ] {
        let d = one_error(&text);
        assert_eq!(d.kind, ErrorKind::WrongType, "{d:?}");
        assert_eq!(d.expected, "`true` or `false`");
        assert!(d.line.is_some() && d.column.is_some());
    }
}

#[test]
fn unknown_keys_suggest_the_wrap_keys() {
    for (text, key, suggestion) in [
        (chain(", wrap_headin: false", ""), "wrap_headin", "wrap_heading"),
        (chain("", "  overrides:\n    wrist: { wraps: false }\n"), "wraps", "wrap"),
        (listed("", ", warp: true", "", ""), "warp", "wrap"),
    ] {
        let d = one_error(&text);
        assert_eq!(d.kind, ErrorKind::UnknownKey, "{d:?}");
        assert!(d.message.contains(&format!("unknown key `{key}`")), "{}", d.message);
        assert_eq!(d.hint.as_deref(), Some(format!("did you mean `{suggestion}`?").as_str()));
    }
}
