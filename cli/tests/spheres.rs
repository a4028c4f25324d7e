//! `mpc spheres` (issue 32), run from a directory outside the workspace on a small robot written
//! here with box, cylinder, capsule and sphere collision primitives at turned origins, a
//! mesh-only link, a bare link and a wheel off the chain. What it prints is checked
//! independently: points of every primitive, placed in the link frame by their origin (with
//! nalgebra), each lie in a printed sphere; points of every printed sphere lie no farther from
//! the primitive than the overshoot it states, which is within the tolerance; the lines pasted
//! under `collision_spheres:` make a spec that `mpc check` accepts.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};

/// A collision primitive of the test robot: link, kind with its sizes, origin xyz and rpy.
#[derive(Debug, Clone, Copy)]
enum Kind {
    Box([f64; 3]),
    Cylinder { radius: f64, length: f64 },
    Capsule { radius: f64, length: f64 },
    Sphere(f64),
}

const PRIMITIVES: [(&str, Kind, [f64; 3], [f64; 3]); 4] = [
    ("upper", Kind::Box([0.2, 0.06, 0.05]), [0.15, 0.0, 0.0], [0.1, 0.2, 0.3]),
    ("upper", Kind::Cylinder { radius: 0.03, length: 0.2 }, [0.15, 0.0, 0.05], [0.0, 1.4, 0.0]),
    ("fore", Kind::Capsule { radius: 0.035, length: 0.2 }, [0.125, 0.0, 0.0], [0.0, 1.2, 0.2]),
    ("fore", Kind::Sphere(0.04), [0.25, 0.01, -0.02], [0.0, 0.0, 0.0]),
];

const TOLERANCE: f64 = 0.02;

fn urdf() -> String {
    let mut links = String::new();
    for name in ["upper", "fore"] {
        links += &format!("  <link name=\"{name}\">\n");
        for (l, kind, xyz, rpy) in PRIMITIVES {
            if l != name {
                continue;
            }
            let g = match kind {
                Kind::Box(s) => format!("<box size=\"{} {} {}\"/>", s[0], s[1], s[2]),
                Kind::Cylinder { radius, length } => {
                    format!("<cylinder radius=\"{radius}\" length=\"{length}\"/>")
                }
                Kind::Capsule { radius, length } => {
                    format!("<capsule radius=\"{radius}\" length=\"{length}\"/>")
                }
                Kind::Sphere(r) => format!("<sphere radius=\"{r}\"/>"),
            };
            links += &format!(
                "    <collision><origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/><geometry>{g}</geometry></collision>\n",
                xyz[0], xyz[1], xyz[2], rpy[0], rpy[1], rpy[2]
            );
        }
        links += "  </link>\n";
    }
    format!(
        r#"<?xml version="1.0"?>
<robot name="spherebot">
  <link name="base_link"/>
  <link name="torso">
    <collision><geometry><mesh filename="package://spherebot/torso.stl"/></geometry></collision>
  </link>
{links}  <link name="hand"/>
  <link name="wheel"/>
  <joint name="lift" type="prismatic">
    <parent link="base_link"/><child link="torso"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 0 1"/>
    <limit lower="0" upper="0.3" effort="100" velocity="0.1"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <parent link="torso"/><child link="upper"/>
    <origin xyz="0.1 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="1.0"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="fore"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="10" velocity="1.2"/>
  </joint>
  <joint name="wrist" type="continuous">
    <parent link="fore"/><child link="hand"/>
    <origin xyz="0.25 0 0"/><axis xyz="1 0 0"/>
    <limit effort="5" velocity="2.0"/>
  </joint>
  <joint name="wheel_joint" type="continuous">
    <parent link="base_link"/><child link="wheel"/>
    <origin xyz="0 0.2 0.05"/><axis xyz="0 1 0"/>
    <limit effort="5" velocity="2.0"/>
  </joint>
</robot>
"#
    )
}

const SPEC: &str = "robot: spherebot
urdf: spherebot.urdf
base: { type: differential, max_linear_velocity: 0.8, max_angular_velocity: 1.2 }
joints:
  chain: { root: base_link, tip: hand }
horizon: { steps: 10, dt: 0.1 }
cost:
  Q: { x: 10.0, y: 10.0, theta: 5.0, \"*\": 1.0 }
  R: { v: 0.1, omega: 0.1, \"*\": 0.05 }
obstacles: { dimension: 3, count: 2, d_safe: 0.4, gamma: 0.3, cbf_stages: 3, slack_weight: 1.0e3 }
";

/// A directory outside the workspace with the robot's URDF and spec.
fn outside(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mpc-spheres-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("spherebot.urdf"), urdf()).unwrap();
    std::fs::write(dir.join("spherebot.yaml"), SPEC).unwrap();
    dir
}

fn mpc(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mpc")).args(args).current_dir(dir).output().unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// A printed sphere: link, centre, radius, and the line's comment.
struct Printed {
    link: String,
    center: [f64; 3],
    radius: f64,
    comment: String,
}

fn between<'a>(s: &'a str, from: &str, to: &str) -> &'a str {
    let a = s.find(from).unwrap_or_else(|| panic!("no `{from}` in `{s}`")) + from.len();
    let b = a + s[a..].find(to).unwrap_or_else(|| panic!("no `{to}` after `{from}` in `{s}`"));
    &s[a..b]
}

fn spheres(stdout: &str) -> Vec<Printed> {
    stdout
        .lines()
        .filter(|l| l.trim_start().starts_with("- {"))
        .map(|l| {
            let c: Vec<f64> =
                between(l, "center: [", "]").split(',').map(|v| v.trim().parse().unwrap()).collect();
            Printed {
                link: between(l, "link: ", ",").to_string(),
                center: [c[0], c[1], c[2]],
                radius: between(l, "radius: ", " }").parse().unwrap(),
                comment: l.split_once('#').map_or("", |(_, c)| c).trim().to_string(),
            }
        })
        .collect()
}

/// The distance from `p` (the primitive's frame) to the primitive; 0 inside.
fn distance(kind: Kind, p: Point3<f64>) -> f64 {
    match kind {
        Kind::Box(s) => {
            let q: Vec<f64> = (0..3).map(|i| (p[i].abs() - s[i] / 2.0).max(0.0)).collect();
            (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt()
        }
        Kind::Cylinder { radius, length } => {
            let rho = (p.x * p.x + p.y * p.y).sqrt();
            (rho - radius).max(0.0).hypot((p.z.abs() - length / 2.0).max(0.0))
        }
        Kind::Capsule { radius, length } => {
            let z = p.z.clamp(-length / 2.0, length / 2.0);
            ((p.x * p.x + p.y * p.y + (p.z - z).powi(2)).sqrt() - radius).max(0.0)
        }
        Kind::Sphere(r) => (p.coords.norm() - r).max(0.0),
    }
}

/// Points of the primitive in its frame, its boundary (corners, rims, caps) included.
fn samples(kind: Kind) -> Vec<Point3<f64>> {
    let n = 10;
    let t = |i: usize| i as f64 / n as f64;
    let mut out = Vec::new();
    match kind {
        Kind::Box(s) => {
            for i in 0..=n {
                for j in 0..=n {
                    for k in 0..=n {
                        out.push(Point3::new(s[0] * (t(i) - 0.5), s[1] * (t(j) - 0.5), s[2] * (t(k) - 0.5)));
                    }
                }
            }
        }
        Kind::Cylinder { radius, length } | Kind::Capsule { radius, length } => {
            let cap = matches!(kind, Kind::Capsule { .. });
            for i in 0..=n {
                for a in 0..24 {
                    let phi = a as f64 * std::f64::consts::TAU / 24.0;
                    for k in 0..=n {
                        let rho = radius * t(i);
                        let z = length * (t(k) - 0.5);
                        out.push(Point3::new(rho * phi.cos(), rho * phi.sin(), z));
                        if cap {
                            // The hemispheres: at the ends, points at polar angle k.
                            let theta = t(k) * std::f64::consts::FRAC_PI_2;
                            let end = length / 2.0 + rho * theta.cos();
                            let (x, y) = (rho * theta.sin() * phi.cos(), rho * theta.sin() * phi.sin());
                            out.push(Point3::new(x, y, end));
                            out.push(Point3::new(x, y, -end));
                        }
                    }
                }
            }
        }
        Kind::Sphere(r) => {
            for p in fibonacci(400) {
                for i in 0..=n {
                    out.push(Point3::from(p * r * t(i)));
                }
            }
        }
    }
    out
}

fn fibonacci(n: usize) -> Vec<nalgebra::Vector3<f64>> {
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let phi = i as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt());
            let rho = (1.0 - z * z).sqrt();
            nalgebra::Vector3::new(rho * phi.cos(), rho * phi.sin(), z)
        })
        .collect()
}

fn origin(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

/// The overshoot the note line of primitive `k` (1-based) of `link` states.
fn stated(stdout: &str, link: &str, k: usize) -> f64 {
    let mut in_link = false;
    for l in stdout.lines() {
        if l.contains(&format!("# link `{link}`")) {
            in_link = true;
        } else if l.contains("# link `") {
            in_link = false;
        }
        if in_link && l.contains(&format!("# collision {k}: ")) {
            return between(l, "overshoot ", " m").parse().unwrap();
        }
    }
    panic!("no note for collision {k} of `{link}` in\n{stdout}");
}

#[test]
fn the_printed_spheres_cover_each_primitive_within_the_tolerance_and_the_spec_takes_them() {
    let dir = outside("cover");
    let args = ["spheres", "--spec", "spherebot.yaml", "--link", "upper", "--link", "fore"];
    let out = mpc(
        &dir,
        &[&args[..], &["--link", "torso", "--link", "hand", "--tolerance", "0.02", "--max", "16"]].concat(),
    );
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}\n{stdout}", text(&out.stderr));
    let printed = spheres(&stdout);
    let mut index = [0usize; 2];
    for (link, kind, xyz, rpy) in PRIMITIVES {
        let at = origin(xyz, rpy);
        let k = {
            let i = usize::from(link == "fore");
            index[i] += 1;
            index[i]
        };
        let tag = format!("collision {k} ");
        let own: Vec<&Printed> =
            printed.iter().filter(|s| s.link == link && s.comment.starts_with(&tag)).collect();
        assert!(!own.is_empty(), "no spheres for {link} {kind:?}:\n{stdout}");
        // Every point of the primitive, in the link frame, lies in one of its spheres.
        for p in samples(kind) {
            let q = at * p;
            let inside = own.iter().any(|s| (q - Point3::from(s.center)).norm() <= s.radius + 1e-12);
            assert!(inside, "{link} {kind:?}: {q} is in no sphere\n{stdout}");
        }
        // No point of its spheres is farther from it than the overshoot stated, which is within
        // the tolerance; and the farthest sampled point is near that figure.
        let claimed = stated(&stdout, link, k);
        assert!(claimed <= TOLERANCE, "{link} {kind:?}: overshoot {claimed} over {TOLERANCE}");
        let mut farthest: f64 = 0.0;
        for s in &own {
            for u in fibonacci(3000) {
                let q = Point3::from(s.center) + u * s.radius;
                farthest = farthest.max(distance(kind, at.inverse() * q));
            }
        }
        assert!(farthest <= claimed + 1e-4, "{link} {kind:?}: a point {farthest} m out, stated {claimed}");
        assert!(farthest >= claimed - 2e-3, "{link} {kind:?}: farthest {farthest} m, stated {claimed}");
    }
    // The mesh-only link and the bare one: rough spheres, said to be so.
    let stderr = text(&out.stderr);
    assert!(stderr.contains("note: link `torso` has only meshes (1 collision mesh)"), "{stderr}");
    assert!(stderr.contains("note: link `hand` has no collision elements"), "{stderr}");
    let torso: Vec<&Printed> = printed.iter().filter(|s| s.link == "torso").collect();
    assert!(torso.iter().all(|s| s.comment.starts_with("rough")), "{stdout}");
    // At the link origin and at the origin of the joint along the chain (`shoulder`).
    for c in [[0.0, 0.0, 0.0], [0.1, 0.0, 0.3]] {
        assert!(torso.iter().any(|s| s.center == c), "no rough sphere at {c:?}:\n{stdout}");
    }
    assert!(stdout.contains("# checked: the spec loads with these"), "{stdout}");
    // Pasted under `collision_spheres:`, the lines make a spec that loads.
    std::fs::write(dir.join("pasted.yaml"), format!("{SPEC}collision_spheres:\n{stdout}")).unwrap();
    let check = mpc(&dir, &["check", "pasted.yaml"]);
    assert!(check.status.success(), "{}\n{stdout}", text(&check.stderr));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_output_is_deterministic_and_a_tighter_tolerance_takes_more_spheres() {
    let dir = outside("determinism");
    let run = |tol: &str| {
        let o = mpc(&dir, &["spheres", "--spec", "spherebot.yaml", "--link", "fore", "--tolerance", tol]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        text(&o.stdout)
    };
    let a = run("0.02");
    assert_eq!(a, run("0.02"));
    let tight = run("0.005");
    assert!(spheres(&tight).len() > spheres(&a).len(), "{a}\n{tight}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_link_off_the_chain_is_refused_with_the_reason() {
    let dir = outside("off-chain");
    let out = mpc(&dir, &["spheres", "--spec", "spherebot.yaml", "--link", "wheel", "--link", "fore"]);
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("error: link `wheel` cannot carry collision spheres"), "{stderr}");
    assert!(
        stderr.contains("joint `wheel_joint` (continuous), which is not a state of the problem"),
        "{stderr}"
    );
    assert!(stderr.contains("= hint: "), "{stderr}");
    // The other link's spheres are printed all the same.
    assert!(spheres(&text(&out.stdout)).iter().any(|s| s.link == "fore"));
    assert!(spheres(&text(&out.stdout)).iter().all(|s| s.link != "wheel"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_is_a_usage_error() {
    let dir = outside("bad");
    let out = mpc(&dir, &["spheres", "--spec", "spherebot.yaml", "--link", "uper"]);
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("error: `--link uper`: the URDF has no such link"), "{stderr}");
    assert!(stderr.contains("did you mean `upper`?") && stderr.contains("= hint: "), "{stderr}");
    assert!(out.stdout.is_empty());
    for (flags, says) in [
        (&["--tolerance", "0"][..], "`--tolerance` is a distance in metres"),
        (&["--max", "33"][..], "`--max` is a whole number of spheres from 1 to 32"),
    ] {
        let out = mpc(&dir, &[&["spheres", "--spec", "spherebot.yaml", "--link", "fore"], flags].concat());
        assert_eq!(out.status.code(), Some(2));
        assert!(text(&out.stderr).contains(says), "{}", text(&out.stderr));
    }
    let out = mpc(&dir, &["spheres", "--spec", "spherebot.yaml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("--link <NAME>"), "{}", text(&out.stderr));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn over_the_tolerance_it_says_what_32_spheres_give() {
    // TIAGo's torso column, a box 0.23 x 0.23 x 0.55 m: 4 spheres stay well over 0.02 m.
    let dir = outside("tiago");
    let spec = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../generated/specs/tiago_wb.yaml");
    let run = |max: &str| {
        let args =
            ["spheres", "--spec", spec.to_str().unwrap(), "--link", "torso_fixed_column_link", "--max", max];
        let o = mpc(&dir, &args);
        assert!(o.status.success(), "{}", text(&o.stderr));
        text(&o.stdout)
    };
    let (few, many) = (run("4"), run("32"));
    let note = few.lines().find(|l| l.contains("# collision 1: box 0.23 x 0.23 x 0.55")).expect(&few);
    let at_4: f64 = between(note, "overshoot ", " m").parse().unwrap();
    let at_32: f64 = between(note, "--max 32 gives ", " m)").parse().unwrap();
    assert!(at_4 > TOLERANCE && at_32 < at_4, "{note}");
    assert!(spheres(&few).len() <= 4);
    // The figure it names is the one `--max 32` prints.
    assert_eq!(stated(&many, "torso_fixed_column_link", 1), at_32, "{many}");
    assert!(many.contains("(over the tolerance)"), "{many}");
    let _ = std::fs::remove_dir_all(&dir);
}
