//! The symbolic forward kinematics (`mpc_spec::kinematics::tree` + `mpc_codegen::fk`, evaluated by
//! the graph interpreter) against an independent run-time implementation written here from
//! `urdf_rs` and nalgebra alone: every link of TIAGo, Panda, HSR and Stretch, mimic joints
//! included, at 1,000 random configurations each, and a moving planar base.

use std::collections::HashMap;
use std::f64::consts::PI;
use std::path::PathBuf;

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use urdf_rs::{JointType, Robot};

use mpc_codegen::fk::{self, Pose};
use mpc_codegen::sym::{Arg, Graph, Id};

/// Configurations per robot.
const SAMPLES: usize = 1000;
/// Largest error allowed on any rotation or translation entry.
const TOL: f64 = 1e-10;

fn urdf(robot: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../generated/robots/{robot}/{robot}.urdf"))
}

/// splitmix64: a small deterministic generator.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

/// An independent forward kinematics of a whole URDF, straight from `urdf_rs`.
struct Reference {
    robot: Robot,
    /// The joint whose child is each link.
    parent: HashMap<String, usize>,
}

fn movable(t: &JointType) -> bool {
    matches!(t, JointType::Revolute | JointType::Continuous | JointType::Prismatic)
}

impl Reference {
    fn new(path: &std::path::Path) -> Reference {
        let robot = urdf_rs::read_file(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut parent = HashMap::new();
        for (k, j) in robot.joints.iter().enumerate() {
            parent.entry(j.child.link.clone()).or_insert(k);
        }
        Reference { robot, parent }
    }

    /// The position of joint `name` given the values of the independent (non-mimic) joints,
    /// following `<mimic>` chains: q = multiplier * q_leader + offset.
    fn joint_value(&self, name: &str, q: &HashMap<String, f64>, depth: usize) -> f64 {
        assert!(depth <= self.robot.joints.len(), "mimic cycle at `{name}`");
        let j =
            self.robot.joints.iter().find(|j| j.name == name).unwrap_or_else(|| panic!("no joint `{name}`"));
        match &j.mimic {
            None => q[name],
            Some(m) => {
                let leader = self.joint_value(&m.joint, q, depth + 1);
                m.multiplier.unwrap_or(1.0) * leader + m.offset.unwrap_or(0.0)
            }
        }
    }

    /// The pose of `link` in the root frame (memoized in `memo`).
    fn pose(
        &self,
        link: &str,
        q: &HashMap<String, f64>,
        memo: &mut HashMap<String, Isometry3<f64>>,
    ) -> Isometry3<f64> {
        if let Some(p) = memo.get(link) {
            return *p;
        }
        let pose = match self.parent.get(link) {
            None => Isometry3::identity(),
            Some(&k) => {
                let j = &self.robot.joints[k];
                let above = self.pose(&j.parent.link, q, memo);
                let [x, y, z] = *j.origin.xyz;
                let [roll, pitch, yaw] = *j.origin.rpy;
                let origin = Isometry3::from_parts(
                    Translation3::new(x, y, z),
                    UnitQuaternion::from_euler_angles(roll, pitch, yaw),
                );
                let [ax, ay, az] = *j.axis.xyz;
                let axis = Unit::new_normalize(Vector3::new(ax, ay, az));
                let motion = match j.joint_type {
                    JointType::Revolute | JointType::Continuous => {
                        let v = self.joint_value(&j.name, q, 0);
                        Isometry3::from_parts(
                            Translation3::identity(),
                            UnitQuaternion::from_axis_angle(&axis, v),
                        )
                    }
                    JointType::Prismatic => {
                        let v = self.joint_value(&j.name, q, 0);
                        Isometry3::from_parts(
                            Translation3::from(axis.into_inner() * v),
                            UnitQuaternion::identity(),
                        )
                    }
                    JointType::Fixed => Isometry3::identity(),
                    ref other => panic!("joint `{}` is {other:?}", j.name),
                };
                above * origin * motion
            }
        };
        memo.insert(link.to_string(), pose);
        pose
    }

    /// A random value for every independent joint: uniform in its limits, in [-pi, pi] for
    /// continuous joints and joints without a usable range.
    fn sample(&self, rng: &mut Rng) -> HashMap<String, f64> {
        let mut q = HashMap::new();
        for j in self.robot.joints.iter().filter(|j| movable(&j.joint_type) && j.mimic.is_none()) {
            let (lo, hi) = (j.limit.lower, j.limit.upper);
            let ranged = j.joint_type != JointType::Continuous && lo.is_finite() && hi.is_finite() && lo < hi;
            let v = if ranged {
                rng.uniform(lo, hi)
            } else if j.joint_type == JointType::Prismatic {
                rng.uniform(-0.5, 0.5)
            } else {
                rng.uniform(-PI, PI)
            };
            q.insert(j.name.clone(), v);
        }
        q
    }

    fn mimics(&self) -> usize {
        self.robot.joints.iter().filter(|j| j.mimic.is_some()).count()
    }
}

/// Largest entry-wise difference between a graph pose (12 values: r row-major, p) and `iso`.
fn error(values: &[f64], iso: &Isometry3<f64>) -> f64 {
    let m = iso.rotation.to_rotation_matrix().into_inner();
    let t = iso.translation.vector;
    let mut e: f64 = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            e = e.max((values[3 * i + j] - m[(i, j)]).abs());
        }
        e = e.max((values[9 + i] - t[i]).abs());
    }
    e
}

fn flatten(p: &Pose) -> [Id; 12] {
    let mut out = [p.p[0]; 12];
    for i in 0..3 {
        for j in 0..3 {
            out[3 * i + j] = p.r[i][j];
        }
        out[9 + i] = p.p[i];
    }
    out
}

struct Checked {
    links: usize,
    variables: usize,
    mimics: usize,
    max_error: f64,
}

/// Checks every link of `robot` at `SAMPLES` random configurations; with `planar_base`, the root
/// sits at a random planar pose (inputs `W` after the tree's variables).
fn check(robot: &str, planar_base: bool, seed: u64) -> Checked {
    check_file(robot, &urdf(robot), planar_base, seed)
}

fn check_file(robot: &str, path: &std::path::Path, planar_base: bool, seed: u64) -> Checked {
    let reference = Reference::new(path);
    let tree = mpc_spec::kinematics::tree(path).unwrap_or_else(|e| panic!("{e}"));
    let n = tree.variables.len();

    // The tree's variables are exactly the movable non-mimic joints.
    let mut expected: Vec<&str> = reference
        .robot
        .joints
        .iter()
        .filter(|j| movable(&j.joint_type) && j.mimic.is_none())
        .map(|j| j.name.as_str())
        .collect();
    let mut got: Vec<&str> = tree.variables.iter().map(String::as_str).collect();
    expected.sort_unstable();
    got.sort_unstable();
    assert_eq!(got, expected, "{robot}: the tree's variables");

    // Every link of the URDF, once.
    let mut urdf_links: Vec<&str> = reference.robot.links.iter().map(|l| l.name.as_str()).collect();
    let mut tree_links: Vec<&str> = tree.links.iter().map(|l| l.link.as_str()).collect();
    urdf_links.sort_unstable();
    tree_links.sort_unstable();
    assert_eq!(tree_links, urdf_links, "{robot}: the tree's links are not the URDF's");

    let mut g = Graph::new();
    let vars: Vec<Id> = (0..n).map(|i| g.input(Arg::W, i)).collect();
    let base = if planar_base {
        let (x, y, th) = (g.input(Arg::W, n), g.input(Arg::W, n + 1), g.input(Arg::W, n + 2));
        Pose::planar(&mut g, x, y, th)
    } else {
        Pose::identity(&mut g)
    };
    let poses: Vec<Pose> = tree.links.iter().map(|l| fk::link_pose(&mut g, &base, l, &vars)).collect();
    let outputs: Vec<Id> = poses.iter().flat_map(flatten).collect();

    let mut rng = Rng(seed);
    let mut max_error: f64 = 0.0;
    let mut checked = 0;
    for _ in 0..SAMPLES {
        let q = reference.sample(&mut rng);
        let (bx, by, bth) = (rng.uniform(-5.0, 5.0), rng.uniform(-5.0, 5.0), rng.uniform(-PI, PI));
        let mut w: Vec<f64> = tree.variables.iter().map(|v| q[v]).collect();
        w.extend([bx, by, bth]);
        let values = g.eval(&outputs, &|i| w[i.index as usize]);
        let world = if planar_base {
            Isometry3::new(Vector3::new(bx, by, 0.0), Vector3::new(0.0, 0.0, bth))
        } else {
            Isometry3::identity()
        };
        let mut memo = HashMap::new();
        checked = 0;
        for (k, l) in tree.links.iter().enumerate() {
            let want = world * reference.pose(&l.link, &q, &mut memo);
            let e = error(&values[12 * k..12 * k + 12], &want);
            assert!(
                e <= TOL,
                "{robot}: link `{}` off by {e:e} at {:?}",
                l.link,
                tree.variables.iter().zip(&w).collect::<Vec<_>>()
            );
            max_error = max_error.max(e);
            checked += 1;
        }
    }
    assert_eq!(checked, reference.robot.links.len(), "{robot}: links checked");
    let c = Checked { links: checked, variables: n, mimics: reference.mimics(), max_error };
    println!(
        "{robot:<8} {}: {} links, {} variables, {} mimic joints, {SAMPLES} configurations, max error {:.3e}",
        if planar_base { "planar base" } else { "fixed root " },
        c.links,
        c.variables,
        c.mimics,
        c.max_error
    );
    c
}

#[test]
fn tiago_every_link_matches_the_reference() {
    let c = check("tiago", false, 1);
    assert!(c.links > 1 && c.variables > 0);
}

#[test]
fn panda_every_link_matches_the_reference() {
    let c = check("panda", false, 2);
    assert!(c.mimics >= 1, "the Panda's second finger mimics the first");
}

#[test]
fn hsrb_every_link_matches_the_reference() {
    let c = check("hsrb", false, 3);
    assert!(c.mimics >= 1, "HSR's torso and hand joints are mimics");
}

#[test]
fn stretch_every_link_matches_the_reference() {
    let c = check("stretch", false, 4);
    assert!(c.links > 1 && c.variables > 0);
}

#[test]
fn a_moving_planar_base_premultiplies_every_link() {
    check("tiago", true, 5);
    check("hsrb", true, 6);
}

/// Chains of mimics (a prismatic joint mimicking a revolute one that mimics a variable), with
/// multipliers and offsets, unnormalized axes and a continuous joint: none of the four robots
/// has a mimic of a mimic.
const CHAINED: &str = r#"<?xml version="1.0"?>
<robot name="chained">
  <link name="base"/> <link name="a"/> <link name="b"/> <link name="c"/> <link name="d"/> <link name="e"/>
  <joint name="j1" type="revolute">
    <origin xyz="0.1 0.2 0.3" rpy="0.3 -0.2 0.1"/> <parent link="base"/> <child link="a"/>
    <axis xyz="0 2 2"/> <limit lower="-2" upper="1.5" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <origin xyz="0 0 0.4" rpy="1.5707963267948966 0 0"/> <parent link="a"/> <child link="b"/>
    <axis xyz="1 0 0"/> <limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="j1" multiplier="2.0" offset="0.1"/>
  </joint>
  <joint name="j3" type="prismatic">
    <origin xyz="0.05 0 0" rpy="0 0 -0.7"/> <parent link="b"/> <child link="c"/>
    <axis xyz="0.3 -0.4 0"/> <limit lower="0" upper="0.2" effort="1" velocity="1"/>
    <mimic joint="j2" multiplier="-0.5" offset="0.02"/>
  </joint>
  <joint name="j4" type="continuous">
    <origin xyz="0 0.1 0" rpy="0 0.5 0"/> <parent link="c"/> <child link="d"/> <axis xyz="0 0 -1"/>
  </joint>
  <joint name="j5" type="fixed">
    <origin xyz="0.01 0.02 0.03" rpy="0.1 0.2 0.3"/> <parent link="d"/> <child link="e"/>
  </joint>
</robot>
"#;

#[test]
fn chained_mimics_follow_their_leaders() {
    let path = std::env::temp_dir().join(format!("mpc_kinematics_chained_{}.urdf", std::process::id()));
    std::fs::write(&path, CHAINED).unwrap();
    let c = check_file("chained", &path, true, 7);
    let _ = std::fs::remove_file(&path);
    assert_eq!((c.links, c.variables, c.mimics), (6, 2, 2));
}

/// The reference itself, on a hand-checkable case: the Panda at zero has its flange straight
/// above the base (x = 0.088, z = 0.333 + 0.316 + 0.384 - 0.107 = 0.926).
#[test]
fn the_reference_is_right_on_a_known_pose() {
    let reference = Reference::new(&urdf("panda"));
    let q: HashMap<String, f64> =
        reference.robot.joints.iter().filter(|j| j.mimic.is_none()).map(|j| (j.name.clone(), 0.0)).collect();
    let mut memo = HashMap::new();
    let flange = reference.pose("panda_link8", &q, &mut memo);
    let t = flange.translation.vector;
    assert!((t - Vector3::new(0.088, 0.0, 0.926)).norm() < 1e-12, "{t}");
}
