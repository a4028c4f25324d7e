//! docs/formats.md's shapes are the ones `mpc solve` reads and writes (issue 32).
//!
//! The Instance and Solution tables are parsed (field, shape: `[N+1][nx], or [1][nx]`, the
//! warm start's fields from its row's text) and every shape checked with the built `mpc`, run
//! from a directory outside the workspace, on two specs compiled into the binary (no driver
//! build): fetch_seed (2-D obstacles, one body, dynamics slacks) and tiago_wb (3-D obstacles,
//! a base point and five spheres, an end-effector task, no dynamics slacks). The symbols come
//! from the spec (`mpc_spec::load`), checked against what `mpc check` prints: N, nx, nu, n_obs,
//! M (`obstacles.cbf_stages`), D (`obstacles.dimension`), NG = n_obs x bodies, and k = n_obs.
//!
//! - every instance field built to each documented shape (the full and the one-row forms) is
//!   accepted by `mpc solve`, and one row too many or too few in any dimension is refused with
//!   an error naming the field (k, the obstacles, may be fewer than n_obs: they are padded);
//! - every solution field of the file `mpc solve -o` writes has its documented shape.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::{json, Value};

const FORMATS: &str = include_str!("../../docs/formats.md");

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn spec(name: &str) -> PathBuf {
    root().join("generated/specs").join(format!("{name}.yaml"))
}

fn outside(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mpc-formats-doc-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn mpc(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mpc")).args(args).current_dir(dir).output().unwrap()
}

/// A documented field: its name (`X` for the warm start's `X`), whether it is in the warm start,
/// its shapes (each a list of dimension expressions), and the text of its row.
struct Field {
    name: String,
    warm: bool,
    shapes: Vec<Vec<String>>,
    row: String,
}

/// The shapes written in `text`: each run of `[..]` groups is one shape.
fn shapes_in(text: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(start) = rest.find('[') {
        let mut dims = Vec::new();
        let mut s = &rest[start..];
        while let Some(body) = s.strip_prefix('[') {
            let end = body.find(']').expect("a closed [");
            dims.push(body[..end].trim().to_string());
            s = &body[end + 1..];
        }
        out.push(dims);
        rest = s;
    }
    out
}

/// The rows of the first table under the `## {section}` heading: (field, shape, meaning).
fn table(section: &str) -> Vec<(String, String, String)> {
    let heading = format!("## {section}\n");
    let start = FORMATS.find(&heading).unwrap_or_else(|| panic!("docs/formats.md has no `## {section}`"));
    let body = &FORMATS[start + heading.len()..];
    let mut rows = Vec::new();
    for line in body.lines().skip_while(|l| !l.starts_with('|')).take_while(|l| l.starts_with('|')) {
        let cells: Vec<&str> = line.trim_matches('|').split(" | ").map(str::trim).collect();
        let Some(name) = cells[0].strip_prefix('`').and_then(|c| c.strip_suffix('`')) else { continue };
        assert_eq!(cells.len(), 3, "docs/formats.md, {section}: the row {line:?} has not 3 cells");
        rows.push((name.to_string(), cells[1].to_string(), cells[2].to_string()));
    }
    assert!(!rows.is_empty(), "docs/formats.md: no table under `## {section}`");
    rows
}

/// The array fields of a table, the warm start's from its row's text (`` `X` [N+1][nx] ``).
fn fields(section: &str) -> Vec<Field> {
    let mut out = Vec::new();
    for (name, shape, meaning) in table(section) {
        let shapes = shapes_in(&shape.replace("`", ""));
        if !shapes.is_empty() {
            out.push(Field { name, warm: false, shapes, row: format!("{shape} {meaning}") });
            continue;
        }
        if name != "warm_start" {
            continue;
        }
        let mut rest = meaning.as_str();
        while let Some(i) = rest.find('`') {
            let after = &rest[i + 1..];
            let end = after.find('`').expect("a closed `");
            let (sub, tail) = (&after[..end], &after[end + 1..]);
            if tail.trim_start().starts_with('[') {
                let shape: String = tail.split_whitespace().next().unwrap().trim_end_matches(',').into();
                out.push(Field {
                    name: sub.to_string(),
                    warm: true,
                    shapes: shapes_in(&shape),
                    row: meaning.clone(),
                });
            }
            rest = tail;
        }
    }
    out
}

/// The sizes of a spec, from the spec, checked against `mpc check`'s text.
fn symbols(dir: &Path, name: &str) -> (BTreeMap<&'static str, usize>, mpc_spec::Problem) {
    let p = mpc_spec::load(spec(name)).unwrap_or_else(|r| panic!("{name}: {r}"));
    let o = p.obstacles.as_ref().expect("a spec with obstacles");
    let spheres = p.kinematics.as_ref().map_or(0, |k| k.spheres.len());
    let ng = o.count * (o.points.len() + spheres);
    let s = BTreeMap::from([
        ("N", p.horizon),
        ("nx", p.nx()),
        ("nu", p.nu()),
        ("n_obs", o.count),
        ("k", o.count),
        ("M", o.stages),
        ("D", o.dimension),
        ("NG", ng),
    ]);
    let check = mpc(dir, &["check", spec(name).to_str().unwrap()]);
    let text = String::from_utf8_lossy(&check.stdout);
    for printed in [
        format!("states (NX = {})", s["nx"]),
        format!("controls (NU = {})", s["nu"]),
        format!("horizon: N = {},", s["N"]),
        format!("obstacles: {} points x", s["n_obs"]),
        format!("= NG = {ng} soft rows"),
    ] {
        assert!(text.contains(&printed), "{name}: `mpc check` does not print {printed:?}:\n{text}");
    }
    (s, p)
}

/// The value of a dimension expression (`N+1`, `nx`, `7`).
fn dim(expr: &str, s: &BTreeMap<&str, usize>) -> usize {
    expr.split('+')
        .map(|t| {
            let t = t.trim();
            t.parse().unwrap_or_else(|_| {
                *s.get(t).unwrap_or_else(|| panic!("docs/formats.md: unknown size `{t}`"))
            })
        })
        .sum()
}

/// A nested array of `dims` filled by `leaf(index of the outermost row, index of the entry)`.
fn array(dims: &[usize], leaf: &dyn Fn(usize, usize) -> f64, outer: usize) -> Value {
    match dims {
        [n] => Value::Array((0..*n).map(|j| json!(leaf(outer, j))).collect()),
        [n, rest @ ..] => Value::Array(
            (0..*n).map(|i| array(rest, leaf, if dims.len() == 3 { i } else { outer })).collect(),
        ),
        [] => unreachable!(),
    }
}

/// A plausible entry of `field` at (row, column): a state inside the bounds, far obstacle
/// points, a unit quaternion, zero warm starts.
fn leaf<'a>(field: &str, x0: &'a [f64]) -> impl Fn(usize, usize) -> f64 + 'a {
    let field = field.to_string();
    move |i, j| match field.as_str() {
        "x0" | "xref" | "X" => x0.get(j).copied().unwrap_or(0.0),
        "obstacles" => [3.0 + i as f64, 2.0, 0.5].get(j).copied().unwrap_or(0.0),
        "targets" => [0.6, 0.2, 0.9, 1.0, 0.0, 0.0, 0.0].get(j).copied().unwrap_or(0.0),
        _ => 0.0,
    }
}

/// The instance with every field in its first documented shape, the warm start empty.
fn instance(fields: &[Field], s: &BTreeMap<&str, usize>, p: &mpc_spec::Problem, x0: &[f64]) -> Value {
    let mut inst = json!({ "warm_start": {} });
    for f in fields.iter().filter(|f| !f.warm) {
        if f.name == "targets" && p.kinematics.as_ref().is_none_or(|k| k.end_effector.is_none()) {
            continue;
        }
        let dims: Vec<usize> = f.shapes[0].iter().map(|d| dim(d, s)).collect();
        inst[&f.name] = array(&dims, &leaf(&f.name, x0), 0);
    }
    inst
}

/// `mpc solve` on `inst`: Ok(the solution) or Err(stderr).
fn solve(dir: &Path, name: &str, inst: &Value) -> Result<Value, String> {
    std::fs::write(dir.join("i.json"), inst.to_string()).unwrap();
    let _ = std::fs::remove_file(dir.join("s.json"));
    let o =
        mpc(dir, &["solve", "--spec", spec(name).to_str().unwrap(), "--instance", "i.json", "-o", "s.json"]);
    if o.status.success() {
        Ok(serde_json::from_str(&std::fs::read_to_string(dir.join("s.json")).unwrap()).unwrap())
    } else {
        assert!(!dir.join("s.json").exists(), "{name}: a refused instance wrote a solution");
        Err(String::from_utf8_lossy(&o.stderr).into_owned())
    }
}

const STATES: [(&str, &[f64]); 2] =
    [("fetch_seed", &[0.0; 11]), ("tiago_wb", &[0.0, 0.0, 0.0, 0.15, 0.2, -1.0, -0.2, 1.9, -1.57, 1.2, 0.0])];

#[test]
fn every_documented_instance_shape_is_the_one_solve_reads() {
    let fields = fields("Instance");
    let names: Vec<&str> = fields.iter().map(|f| f.name.as_str()).collect();
    for want in ["x0", "xref", "obstacles", "targets", "X", "U", "slack_dyn", "cbf_slack"] {
        assert!(
            names.contains(&want),
            "docs/formats.md's Instance table has no shape for `{want}`: {names:?}"
        );
    }
    // One thread per spec: each case is a process start, and the two specs are independent.
    let results: Vec<(Vec<String>, usize, usize)> = std::thread::scope(|scope| {
        let handles: Vec<_> =
            STATES.iter().map(|&(name, x0)| scope.spawn(|| instance_shapes(&fields, name, x0))).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mut failures = Vec::new();
    let (mut accepted, mut refused) = (0, 0);
    for (f, a, r) in results {
        failures.extend(f);
        accepted += a;
        refused += r;
    }
    eprintln!("{accepted} instances accepted, {refused} refused naming the field");
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

/// The cases of [`every_documented_instance_shape_is_the_one_solve_reads`] on one spec:
/// (failures, instances accepted, instances refused naming the field).
fn instance_shapes(fields: &[Field], name: &str, x0: &[f64]) -> (Vec<String>, usize, usize) {
    let mut failures = Vec::new();
    let (mut accepted, mut refused) = (0, 0);
    {
        let dir = outside(name);
        let (s, p) = symbols(&dir, name);
        let base = instance(fields, &s, &p, x0);
        for f in fields {
            if f.name == "targets" && base.get("targets").is_none() {
                continue;
            }
            let ignored = f.warm && f.name == "slack_dyn" && p.dynamics_slack.is_none();
            if ignored {
                assert!(
                    f.row.contains("ignored"),
                    "docs/formats.md: `warm_start.slack_dyn` of a spec without slacks"
                );
            }
            for shape in &f.shapes {
                let dims: Vec<usize> = shape.iter().map(|d| dim(d, &s)).collect();
                let with = |dims: &[usize]| {
                    let mut inst = base.clone();
                    let v = array(dims, &leaf(&f.name, x0), 0);
                    if f.warm {
                        inst["warm_start"][&f.name] = v;
                    } else {
                        inst[&f.name] = v;
                    }
                    inst
                };
                let label = format!("{name}: `{}` {shape:?} = {dims:?}", f.name);
                match solve(&dir, name, &with(&dims)) {
                    Ok(_) => accepted += 1,
                    Err(e) => failures.push(format!("{label} is refused:\n{e}")),
                }
                for (d, expr) in shape.iter().enumerate() {
                    for delta in [-1i64, 1] {
                        let mut wrong = dims.clone();
                        wrong[d] = (wrong[d] as i64 + delta) as usize;
                        // Fewer obstacles than n_obs are padded; one row more than the one-row
                        // form is the full form when N + 1 = 2 (not these specs).
                        let padded = expr == "k" && delta < 0;
                        let label = format!("{label}, dimension {d} ({expr}) {delta:+} = {wrong:?}");
                        match solve(&dir, name, &with(&wrong)) {
                            Ok(_) if padded || ignored => accepted += 1,
                            Ok(_) => failures.push(format!("{label} is accepted")),
                            Err(e) if padded || ignored => failures.push(format!("{label} is refused:\n{e}")),
                            Err(e) => {
                                let named = if f.warm {
                                    format!("`warm_start.{}", f.name)
                                } else {
                                    format!("`{}", f.name)
                                };
                                if e.contains(&named) {
                                    refused += 1;
                                } else {
                                    failures.push(format!("{label}: the error does not name {named}`:\n{e}"));
                                }
                            }
                        }
                    }
                }
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
    (failures, accepted, refused)
}

#[test]
fn every_documented_solution_shape_is_the_one_solve_writes() {
    let instance_fields = fields("Instance");
    let fields = fields("Solution");
    let names: Vec<&str> = fields.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(
        names,
        ["X", "U", "slack_dyn", "cbf_slack", "clearance_slack"],
        "docs/formats.md's Solution table's array fields"
    );
    let mut failures = Vec::new();
    for (name, x0) in STATES {
        let dir = outside(&format!("sol-{name}"));
        let (s, p) = symbols(&dir, name);
        let sol = solve(&dir, name, &instance(&instance_fields, &s, &p, x0))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(sol["status"], "converged", "{name}");
        for f in &fields {
            if f.name == "clearance_slack" && !p.obstacles.as_ref().is_some_and(|o| o.clearance_rows) {
                // Documented as absent without `obstacles.clearance_rows: true`.
                assert!(f.row.contains("absent without them"), "{}", f.row);
                if sol.get(&f.name).is_some() {
                    failures.push(format!("{name}: `{}` written without clearance rows", f.name));
                }
                continue;
            }
            let mut dims: Vec<usize> = f.shapes[0].iter().map(|d| dim(d, &s)).collect();
            if f.name == "slack_dyn" && p.dynamics_slack.is_none() {
                assert!(f.row.contains("empty rows when the spec has none"), "{}", f.row);
                dims[1] = 0;
            }
            let got = &sol[&f.name];
            let rows = got.as_array().map(Vec::len);
            let cols: Vec<usize> = got
                .as_array()
                .into_iter()
                .flatten()
                .map(|r| r.as_array().map_or(usize::MAX, Vec::len))
                .collect();
            if rows != Some(dims[0]) || cols.iter().any(|&c| c != dims[1]) {
                failures.push(format!(
                    "{name}: `{}` is documented {:?} = {dims:?}, written {rows:?} rows of {cols:?}",
                    f.name, f.shapes[0]
                ));
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
