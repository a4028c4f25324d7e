//! `collision_spheres[].name` and `self_collision` (issue 34): the pairs the decoder takes
//! (`pairs`, `auto`, `skip`), their order, the margin's default, and every mistake located at
//! its line and column with what was expected and a hint. On TIAGo's URDF, whose torso, mast
//! and base links hang beside the arm's chain on fixed joints.

use std::path::{Path, PathBuf};

use mpc_spec::{ErrorKind, Kinematics, LoadOptions, Problem, Report, DEFAULT_SELF_MARGIN};

/// A spec named as if it sat in tests/ui/, on TIAGo's URDF, with `rest` after the common part.
fn spec(rest: &str) -> Result<Problem, Report> {
    let text = format!(
        "robot: tiago
urdf: ../../../generated/robots/tiago/tiago.urdf
base: {{ type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.0 }}
joints:
  chain: {{ root: base_footprint, tip: arm_tool_link }}
horizon: {{ steps: 10, dt: 0.1 }}
cost:
  Q: {{ \"*\": 1.0 }}
  R: {{ \"*\": 0.1 }}
{rest}"
    );
    mpc_spec::load_str(Path::new("tests/ui/inline.yaml"), &text, &LoadOptions::default())
}

/// The spec's first line after the common part (`rest` starts on it).
const FIRST: usize = 10;

/// Spheres on the upper arm (arm_3), the forearm (arm_4, named and unnamed), the gripper, the
/// mast (torso_fixed_column_link, fixed to the base), the lifting torso and the base.
const SPHERES: &str = "collision_spheres:
  - { name: upper_arm, link: arm_3_link, radius: 0.075 }
  - { name: elbow, link: arm_4_link, radius: 0.07 }
  - { link: arm_4_link, center: [-0.081, 0.01, 0.0135], radius: 0.06 }
  - { name: gripper, link: gripper_link, center: [0.0, 0.0, -0.06], radius: 0.07 }
  - { name: mast, link: torso_fixed_column_link, center: [0.0, 0.0, 0.3], radius: 0.15 }
  - { name: torso, link: torso_lift_link, center: [0.05, 0.0, -0.1], radius: 0.15 }
  - { name: base, link: base_link, radius: 0.27 }
";

fn kinematics(rest: &str) -> Kinematics {
    match spec(rest) {
        Ok(p) => p.kinematics.expect("kinematics"),
        Err(r) => panic!("spec fails:\n{r}\n--- spec\n{rest}"),
    }
}

/// The one diagnostic of a failing spec, with its kind and place (line, column) checked.
fn fails(rest: &str, kind: ErrorKind, at: (usize, usize)) -> mpc_spec::Diagnostic {
    let r = match spec(rest) {
        Ok(p) => panic!("spec loads but should fail: {:?}\n--- spec\n{rest}", p.kinematics),
        Err(r) => r,
    };
    assert_eq!(r.kinds(), [kind], "{r}");
    let d = r.diagnostics[0].clone();
    assert_eq!((d.line, d.column), (Some(at.0), Some(at.1)), "{r}");
    assert_eq!(d.file, PathBuf::from("tests/ui/inline.yaml"));
    assert!(!d.expected.is_empty() && d.source_line.is_some(), "{r}");
    d
}

fn names(k: &Kinematics) -> Vec<(String, String)> {
    let name = |i: usize| k.spheres[i].name.clone().unwrap_or_else(|| format!("#{i}"));
    k.self_pairs.iter().map(|&(a, b)| (name(a), name(b))).collect()
}

fn pairs_of(list: &[(&str, &str)]) -> Vec<(String, String)> {
    list.iter().map(|(a, b)| (a.to_string(), b.to_string())).collect()
}

#[test]
fn spheres_take_names_and_links_beside_the_chain() {
    let k = kinematics(&format!("{SPHERES}self_collision: {{ pairs: [[gripper, mast]] }}\n"));
    let names: Vec<Option<&str>> = k.spheres.iter().map(|s| s.name.as_deref()).collect();
    assert_eq!(
        names,
        [Some("upper_arm"), Some("elbow"), None, Some("gripper"), Some("mast"), Some("torso"), Some("base")]
    );
    // The mast and the base hang on fixed joints off the chain base_footprint -> arm_tool_link.
    let link = |i: usize| k.links[k.spheres[i].link].link.as_str();
    assert_eq!((link(4), link(5), link(6)), ("torso_fixed_column_link", "torso_lift_link", "base_link"));
    assert_eq!(k.joints_between(k.spheres[4].link, k.spheres[6].link).len(), 0);
    let lift: Vec<&str> =
        k.joints_between(k.spheres[5].link, k.spheres[4].link).iter().map(|j| j.name.as_str()).collect();
    assert_eq!(lift, ["torso_lift_joint"]);
    let to_gripper = k.joints_between(k.spheres[3].link, k.spheres[4].link);
    assert_eq!(to_gripper.len(), 8, "arm_7 .. arm_1 and the torso lift");
    assert_eq!(k.self_pairs, [(3, 4)]);
    assert_eq!(k.self_margin, DEFAULT_SELF_MARGIN);
}

#[test]
fn auto_takes_the_pairs_two_or_more_joints_apart_minus_skip() {
    let k = kinematics(&format!("{SPHERES}self_collision: {{ auto: true, margin: 0.05 }}\n"));
    assert_eq!(k.self_margin, 0.05);
    // Not upper_arm-elbow (arm_4_joint), nor torso-mast and torso-base (the torso lift), nor
    // mast-base (fixed joints only).
    let all = pairs_of(&[
        ("upper_arm", "gripper"),
        ("upper_arm", "mast"),
        ("upper_arm", "torso"),
        ("upper_arm", "base"),
        ("elbow", "gripper"),
        ("elbow", "mast"),
        ("elbow", "torso"),
        ("elbow", "base"),
        ("#2", "gripper"),
        ("#2", "mast"),
        ("#2", "torso"),
        ("#2", "base"),
        ("gripper", "mast"),
        ("gripper", "torso"),
        ("gripper", "base"),
    ]);
    assert_eq!(names(&k), all);
    assert!(k.self_pairs.windows(2).all(|w| w[0] < w[1]) && k.self_pairs.iter().all(|(a, b)| a < b));
    // `skip` removes pairs in either order; `pairs` adds one a joint apart, and a pair auto takes
    // anyway counts once.
    let k = kinematics(&format!(
        "{SPHERES}self_collision:\n  auto: true\n  skip: [[base, gripper], [elbow, mast]]\n  pairs: [[mast, torso], [gripper, upper_arm]]\n"
    ));
    let mut expected = all.clone();
    expected.retain(|p| *p != ("gripper".into(), "base".into()) && *p != ("elbow".into(), "mast".into()));
    expected.push(("mast".into(), "torso".into()));
    expected.sort_by_key(|(a, b)| {
        let i = |n: &str| k.spheres.iter().position(|s| s.name.as_deref() == Some(n)).unwrap_or(2);
        (i(a), i(b))
    });
    assert_eq!(names(&k), expected);
}

#[test]
fn explicit_pairs_are_sorted_and_may_be_one_joint_apart() {
    let k = kinematics(&format!(
        "{SPHERES}self_collision:\n  pairs: [[base, gripper], [elbow, upper_arm], [torso, mast]]\n"
    ));
    assert_eq!(k.self_pairs, [(0, 1), (3, 6), (4, 5)]);
    assert_eq!(k.self_margin, DEFAULT_SELF_MARGIN);
}

#[test]
fn spheres_for_self_collision_alone_need_no_obstacles() {
    let p = spec(&format!("{SPHERES}self_collision: {{ auto: true }}\n")).unwrap_or_else(|r| panic!("{r}"));
    assert!(p.obstacles.is_none());
    assert_eq!(p.kinematics.unwrap().spheres.len(), 7);
    // Without `self_collision`, spheres keep clear of obstacle points: they need `obstacles`.
    let d = fails(SPHERES, ErrorKind::MissingKey, (FIRST, 1));
    assert!(d.message.contains("no `obstacles`"), "{}", d.message);
}

#[test]
fn sphere_names_are_identifiers_given_once() {
    let twice = SPHERES.replace("name: torso,", "name: mast,");
    let d = fails(
        &format!("{twice}self_collision: {{ auto: true }}\n"),
        ErrorKind::DuplicateName,
        (FIRST + 6, 13),
    );
    assert_eq!(d.message, "sphere name `mast` is given twice");
    assert_eq!(d.hint.as_deref(), Some("the first `mast` is on line 15:13; rename one of them"));
    let bad = SPHERES.replace("name: torso,", "name: torso-lift,");
    let d = fails(&bad, ErrorKind::InvalidName, (FIRST + 6, 13));
    assert_eq!(d.expected, "ASCII letters, digits and `_`, not starting with a digit");
    assert_eq!(d.hint.as_deref(), Some("try `torso_lift`"));
}

#[test]
fn unknown_names_suggest_the_spheres() {
    let at = (FIRST + 9, 21);
    let d = fails(
        &format!("{SPHERES}self_collision:\n  pairs: [[gripper, mats]]\n"),
        ErrorKind::UnknownSphere,
        at,
    );
    assert_eq!(d.hint.as_deref(), Some("did you mean `mast`?"));
    assert_eq!(d.expected, "the `name` of a collision sphere: upper_arm, elbow, gripper, mast, torso, base");
    // A link's name: its spheres, and that the unnamed one needs a name.
    let d = fails(
        &format!("{SPHERES}self_collision:\n  pairs: [[gripper, arm_4_link]]\n"),
        ErrorKind::UnknownSphere,
        at,
    );
    assert_eq!(
        d.hint.as_deref(),
        Some("`arm_4_link` is a link, carrying the spheres `elbow`, #2 (unnamed): pair the spheres by their `name` (give the unnamed ones a `name`)")
    );
    // No sphere has a name.
    let unnamed = "collision_spheres:\n  - { link: arm_4_link, radius: 0.07 }\n  - { link: base_link, radius: 0.27 }\nself_collision:\n  pairs: [[forearm, body]]\n";
    let r = spec(unnamed).unwrap_err();
    assert_eq!(r.kinds(), [ErrorKind::UnknownSphere, ErrorKind::UnknownSphere], "{r}");
    assert!(r.diagnostics[0].hint.as_deref().unwrap().starts_with("no sphere has a name"), "{r}");
    // A sphere's index is not its name.
    let d = fails(&format!("{SPHERES}self_collision:\n  pairs: [[gripper, 4]]\n"), ErrorKind::WrongType, at);
    assert!(d.hint.unwrap().contains("give sphere #4 a `name`"));
}

#[test]
fn pairs_that_cannot_move_are_refused_with_the_reason() {
    let cases = [
        ("[[gripper, gripper]]", "pairs a sphere with itself"),
        ("[[elbow, \"#2\"]]", "`#2` is how `mpc check` lists sphere 2 when it has no name: give it a `name` and pair that"),
        ("[[mast, base]]", "has its spheres on links `torso_fixed_column_link` and `base_link`, joined by fixed joints only: their distance never changes"),
    ];
    for (pairs, why) in cases {
        let rest = format!("{SPHERES}self_collision:\n  pairs: {pairs}\n");
        if pairs.contains('#') {
            // How `mpc check` shows the unnamed sphere, not a name.
            let d = fails(&rest, ErrorKind::UnknownSphere, (FIRST + 9, 19));
            assert_eq!(d.hint.as_deref(), Some(why));
            continue;
        }
        let d = fails(&rest, ErrorKind::InvalidValue, (FIRST + 9, 11));
        assert!(d.message.ends_with(why), "{}", d.message);
        assert_eq!(d.expected, "two spheres on links that a movable joint separates");
    }
    let two_on_one = SPHERES.replace("  - { link: arm_4_link,", "  - { name: forearm, link: arm_4_link,");
    let d = fails(
        &format!("{two_on_one}self_collision:\n  pairs: [[elbow, forearm]]\n"),
        ErrorKind::InvalidValue,
        (FIRST + 9, 11),
    );
    assert!(
        d.message.ends_with("has both spheres on link `arm_4_link`: their distance never changes"),
        "{}",
        d.message
    );
}

#[test]
fn a_pair_twice_is_a_duplicate_in_either_order() {
    let d = fails(
        &format!("{SPHERES}self_collision:\n  pairs: [[gripper, mast], [mast, gripper]]\n"),
        ErrorKind::DuplicateName,
        (FIRST + 9, 28),
    );
    assert_eq!(
        d.hint.as_deref(),
        Some(&*format!("the first is on line {}:11; remove one of them", FIRST + 9))
    );
}

#[test]
fn skip_needs_auto_and_a_pair_auto_takes() {
    let d = fails(
        &format!("{SPHERES}self_collision:\n  pairs: [[gripper, mast]]\n  skip: [[gripper, base]]\n"),
        ErrorKind::ForbiddenKey,
        (FIRST + 10, 3),
    );
    assert_eq!(d.expected, "`skip` only with `auto: true`");
    let d = fails(
        &format!("{SPHERES}self_collision:\n  auto: true\n  skip: [[upper_arm, elbow]]\n"),
        ErrorKind::InvalidValue,
        (FIRST + 10, 10),
    );
    assert_eq!(
        d.message,
        "`auto` does not take the pair `[upper_arm, elbow]`: its links are one movable joint (`arm_4_joint`) apart"
    );
    let d = fails(
        &format!(
            "{SPHERES}self_collision:\n  auto: true\n  pairs: [[mast, gripper]]\n  skip: [[gripper, mast]]\n"
        ),
        ErrorKind::InvalidValue,
        (FIRST + 11, 10),
    );
    assert_eq!(d.message, "the pair `[gripper, mast]` is in both `self_collision.pairs` and `skip`");
}

#[test]
fn self_collision_needs_pairs_and_spheres() {
    let d = fails(
        &format!("{SPHERES}self_collision: {{ margin: 0.01 }}\n"),
        ErrorKind::InvalidValue,
        (FIRST + 8, 1),
    );
    assert_eq!(d.message, "`self_collision` declares no pair");
    let mast_and_base = "collision_spheres:\n  - { name: mast, link: torso_fixed_column_link, radius: 0.15 }\n  - { name: base, link: base_link, radius: 0.27 }\nself_collision: { auto: true }\n";
    let d = fails(mast_and_base, ErrorKind::InvalidValue, (FIRST + 3, 1));
    assert!(d.message.starts_with("`self_collision.auto` takes no pair"), "{}", d.message);
    let d = fails("self_collision: { auto: true }\n", ErrorKind::MissingKey, (FIRST, 1));
    assert_eq!(
        d.message,
        "`self_collision` pairs collision spheres, but the spec has no `collision_spheres`"
    );
    // Shapes: an entry that is not a pair, a margin out of range, an unknown key.
    fails(
        &format!("{SPHERES}self_collision: {{ pairs: [[gripper, mast, base]] }}\n"),
        ErrorKind::InvalidValue,
        (FIRST + 8, 27),
    );
    fails(
        &format!("{SPHERES}self_collision: {{ auto: true, margin: -0.1 }}\n"),
        ErrorKind::OutOfRange,
        (FIRST + 8, 39),
    );
    let d = fails(
        &format!("{SPHERES}self_collision: {{ auto: true, skips: [] }}\n"),
        ErrorKind::UnknownKey,
        (FIRST + 8, 31),
    );
    assert_eq!(d.hint.as_deref(), Some("did you mean `skip`?"));
}

/// Every spec of the repository without `self_collision` decodes as before: no pairs, no names.
#[test]
fn specs_without_self_collision_have_no_pairs() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut seen = 0;
    for dir in ["generated/specs", "tests/specs", "docs/porting", "tests/outside"] {
        for entry in std::fs::read_dir(root.join(dir)).unwrap() {
            let path = entry.unwrap().path();
            let Ok(text) = std::fs::read_to_string(&path) else { continue };
            if path.extension().is_none_or(|e| e != "yaml")
                || !text.contains("\nrobot:") && !text.starts_with("robot:")
            {
                continue;
            }
            let Ok(p) = mpc_spec::load(&path) else { continue };
            let with = text.contains("self_collision:");
            if let Some(k) = &p.kinematics {
                assert_eq!(k.self_pairs.is_empty(), !with, "{}", path.display());
                assert!(with || k.spheres.iter().all(|s| s.name.is_none()), "{}", path.display());
            }
            seen += 1;
        }
    }
    assert!(seen >= 20, "{seen} specs");
}
