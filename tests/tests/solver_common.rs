//! Shared helpers of the solver tests: instances and an independent check of a solution.
#![allow(dead_code)]

use mpc_runtime::solver::{Params, Settings, Solution};
use mpc_runtime::Ocp;

/// The spec's settings with a generous time limit: the tests assert on statuses, and a loaded
/// machine must not turn a converging solve into `TimeLimit`.
pub fn settings<P: Ocp>() -> Settings {
    let mut s = Settings::for_problem::<P>();
    s.time_limit = 60.0;
    s
}

/// One set of solve parameters, owned.
#[derive(Debug, Clone)]
pub struct Instance {
    /// Measured state.
    pub x0: Vec<f64>,
    /// Reference, `(N + 1) x NX`.
    pub xref: Vec<f64>,
    /// Obstacle points `[NOBS][N + 1][OBS_DIM]`.
    pub obstacles: Vec<f64>,
    /// End-effector targets `(N + 1) x NT` (empty without a task).
    pub targets: Vec<f64>,
}

impl Instance {
    /// Borrowed as solver parameters.
    pub fn params(&self) -> Params<'_> {
        Params { x0: &self.x0, xref: &self.xref, obstacles: &self.obstacles, targets: &self.targets }
    }
}

/// The largest absolute difference between two equally long vectors.
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// `|a - b| / |b|` (with `|b|` at least 1e-12).
pub fn rel_diff(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-12)
}

/// Robot at `x0`, reference moving along +x at `speed` m/s from `x0`, arm reference `arm`, every
/// obstacle far away (100 m).
pub fn straight<P: Ocp>(x0: &[f64], speed: f64, arm: f64) -> Instance {
    let (n, nx) = (P::N, P::NX);
    let mut xref = vec![0.0; (n + 1) * nx];
    for k in 0..=n {
        let r = &mut xref[k * nx..(k + 1) * nx];
        r.copy_from_slice(x0);
        r[0] = x0[0] + speed * P::DT * k as f64;
        for v in &mut r[3..] {
            *v = arm;
        }
    }
    let mut obstacles = vec![0.0; P::NOBS * (n + 1) * 2];
    for j in 0..P::NOBS {
        for k in 0..=n {
            obstacles[(j * (n + 1) + k) * 2] = 100.0 + j as f64;
            obstacles[(j * (n + 1) + k) * 2 + 1] = 100.0;
        }
    }
    Instance { x0: x0.to_vec(), xref, obstacles, targets: Vec::new() }
}

/// Places obstacle `j` statically at `(x, y)`.
pub fn put_obstacle<P: Ocp>(inst: &mut Instance, j: usize, x: f64, y: f64) {
    let n = P::N;
    for k in 0..=n {
        inst.obstacles[(j * (n + 1) + k) * 2] = x;
        inst.obstacles[(j * (n + 1) + k) * 2 + 1] = y;
    }
}

/// The stage parameters `p_k` the way `problem.rs` documents them.
pub fn stage_params<P: Ocp>(inst: &Instance, k: usize) -> Vec<f64> {
    let (n, nx) = (P::N, P::NX);
    let mut p = vec![0.0; P::NP];
    p[P::P_XREF..P::P_XREF + nx].copy_from_slice(&inst.xref[k * nx..(k + 1) * nx]);
    let d = P::OBS_DIM;
    for j in 0..P::NOBS {
        let c = (j * (n + 1) + k) * d;
        let nn = (j * (n + 1) + (k + 1).min(n)) * d;
        p[P::P_OBS + d * j..][..d].copy_from_slice(&inst.obstacles[c..c + d]);
        p[P::P_OBS_NEXT + d * j..][..d].copy_from_slice(&inst.obstacles[nn..nn + d]);
    }
    p[P::P_TARGET..][..P::NT].copy_from_slice(&inst.targets[k * P::NT..][..P::NT]);
    // The run-time problem data: the spec's values, as a new solver has them.
    p[P::P_TUNE..][..P::NTUNE].copy_from_slice(P::TUNING_DEFAULTS);
    p
}

/// The stage vector `w_k` of a solution.
pub fn stage_w<P: Ocp>(sol: &Solution, k: usize) -> Vec<f64> {
    let (nx, nu, ns) = (P::NX, P::NU, P::NS);
    let mut w = Vec::with_capacity(P::NW);
    w.extend_from_slice(&sol.x[k * nx..(k + 1) * nx]);
    w.extend_from_slice(&sol.u[k * nu..(k + 1) * nu]);
    w.extend_from_slice(&sol.slack[k * ns..(k + 1) * ns]);
    w
}

/// Objective J recomputed with the kernels.
pub fn objective<P: Ocp>(inst: &Instance, sol: &Solution) -> f64 {
    let mut j = 0.0;
    let (mut phi, mut g) = (vec![0.0; P::NX], vec![0.0; P::NG.max(P::NG_TAIL)]);
    for k in 0..P::N {
        let (w, p) = (stage_w::<P>(sol, k), stage_params::<P>(inst, k));
        j += if k < P::M {
            P::stage_values(&w, &p, &mut phi, &mut g[..P::NG])
        } else {
            P::stage_values_tail(&w, &p, &mut phi, &mut g[..P::NG_TAIL])
        };
    }
    j += P::terminal_value(&sol.x[P::N * P::NX..], &stage_params::<P>(inst, P::N));
    j + P::G_SOFT_WEIGHT * sol.sigma.iter().map(|s| s * s).sum::<f64>()
}

/// Checks a solution independently of the solver's residuals, with the kernels: `x_0 = x0`,
/// dynamics, bounds, soft rows with `y = 2 alpha2 sigma >= 0` and `y (g + sigma) = 0`, and
/// stationarity of the Lagrangian, the implied bound multipliers `z_l - z_u = grad L` being
/// complementary to their bounds. Returns the largest violation.
pub fn check_first_order<P: Ocp>(inst: &Instance, sol: &Solution) -> f64 {
    let (n, nx, nw) = (P::N, P::NX, P::NW);
    let ng_max = P::NG.max(P::NG_TAIL);
    let mut worst = 0.0f64;
    for i in 0..nx {
        worst = worst.max((sol.x[i] - inst.x0[i]).abs());
    }
    let mut phi = vec![0.0; nx];
    let mut g = vec![0.0; ng_max];
    let mut grad = vec![0.0; nw];
    let mut jphi = vec![0.0; nx * nw];
    let mut jg = vec![0.0; ng_max * nw];
    // Stage k's soft rows: the CBF rows (k < M), then the clearance rows, stage-major.
    let m = P::M.min(n);
    let soft_at = |k: usize| if k < m { k * P::NG } else { m * P::NG + (k - m) * P::NG_TAIL };
    // Gradient of the Lagrangian per variable: stage k's block, then x_N.
    let mut gl = vec![0.0; n * nw + nx];
    for k in 0..n {
        let w = stage_w::<P>(sol, k);
        let p = stage_params::<P>(inst, k);
        let (r0, ng) = (soft_at(k), if k < P::M { P::NG } else { P::NG_TAIL });
        if k < P::M {
            P::stage_values(&w, &p, &mut phi, &mut g[..ng]);
            P::stage_jacobians(&w, &p, &mut grad, &mut jphi, &mut jg[..ng * nw]);
        } else {
            P::stage_values_tail(&w, &p, &mut phi, &mut g[..ng]);
            P::stage_jacobians_tail(&w, &p, &mut grad, &mut jphi, &mut jg[..ng * nw]);
        }
        for i in 0..nx {
            worst = worst.max((phi[i] - sol.x[(k + 1) * nx + i]).abs());
        }
        for i in 0..nw {
            let mut r = grad[i];
            for a in 0..nx {
                r += jphi[a * nw + i] * sol.lam[k * nx + a];
            }
            for j in 0..ng {
                r -= jg[j * nw + i] * sol.y[r0 + j];
            }
            gl[k * nw + i] += r;
        }
        for a in 0..nx {
            gl[(k + 1) * nw + a] -= sol.lam[k * nx + a];
        }
        for j in 0..ng {
            let (s, y) = (sol.sigma[r0 + j], sol.y[r0 + j]);
            worst = worst.max((2.0 * P::G_SOFT_WEIGHT * s - y).abs());
            worst = worst.max((-y).max(0.0));
            let row = g[j] + s;
            worst = worst.max((-row).max(0.0));
            worst = worst.max((y * row).abs());
        }
        for i in 0..nw {
            if k == 0 && i < nx {
                continue;
            }
            let v = w[i];
            worst = worst.max((P::W_LOWER[i] - v).max(0.0)).max((v - P::W_UPPER[i]).max(0.0));
        }
    }
    let xn = &sol.x[n * nx..];
    grad.fill(0.0);
    P::terminal_gradient(xn, &stage_params::<P>(inst, n), &mut grad[..nx]);
    for i in 0..nx {
        gl[n * nw + i] += grad[i];
        worst = worst.max((P::XN_LOWER[i] - xn[i]).max(0.0)).max((xn[i] - P::XN_UPPER[i]).max(0.0));
    }
    // Stationarity with the bound-multiplier sign conditions.
    for k in 0..=n {
        let len = if k < n { nw } else { nx };
        for i in 0..len {
            if k == 0 && i < nx {
                continue;
            }
            let (lo, hi) =
                if k < n { (P::W_LOWER[i], P::W_UPPER[i]) } else { (P::XN_LOWER[i], P::XN_UPPER[i]) };
            let v = if k < n { stage_w::<P>(sol, k)[i] } else { xn[i] };
            let r = gl[k * nw + i];
            // Implied bound multipliers z_l - z_u = r; each must be zero without its bound and
            // complementary to its bound's distance.
            let (zl, zu) = (r.max(0.0), (-r).max(0.0));
            let cl = if lo.is_finite() { zl * (v - lo) } else { zl };
            let cu = if hi.is_finite() { zu * (hi - v) } else { zu };
            let viol = cl.max(cu);
            worst = worst.max(viol);
        }
    }
    worst
}

// ---- The IPOPT cross-check fixtures (`tests/fixtures/crosscheck`, `tests/ipopt/README.md`) ----

/// The fixtures' names and instance files, sorted by name.
pub fn fixture_paths() -> Vec<(String, std::path::PathBuf)> {
    fixture_paths_in("crosscheck")
}

/// The `(name, instance path)` pairs of `tests/fixtures/<folder>/`, sorted.
pub fn fixture_paths_in(folder: &str) -> Vec<(String, std::path::PathBuf)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures").join(folder);
    let mut out: Vec<(String, std::path::PathBuf)> = std::fs::read_dir(&dir)
        .expect("fixture directory")
        .filter_map(|e| {
            let p = e.ok()?.path();
            let stem = p.file_name()?.to_str()?.strip_suffix(".instance.json")?.to_string();
            Some((stem, p))
        })
        .collect();
    out.sort();
    out
}

/// A JSON file.
pub fn read_json(p: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).expect("readable fixture")).expect("JSON fixture")
}

/// Nested arrays of numbers, flattened row-major.
pub fn flatten(v: &serde_json::Value) -> Vec<f64> {
    match v {
        serde_json::Value::Array(a) => a.iter().flat_map(flatten).collect(),
        serde_json::Value::Number(n) => vec![n.as_f64().expect("a number")],
        other => panic!("not a number: {other}"),
    }
}

/// `[n_obs][M]` obstacle-major (files) to the solvers' `[M][NG]` stage-major layout, followed
/// by zeros for the clearance rows of the stages past the CBF stages (`[N - M][NG_TAIL]`).
pub fn cbf_to_stage_major<P: Ocp>(v: &[f64]) -> Vec<f64> {
    let (m, ng) = (P::M, P::NG);
    assert_eq!(v.len(), m * ng, "cbf slack size");
    let mut out = vec![0.0; m * ng + (P::N - m) * P::NG_TAIL];
    for j in 0..ng {
        for k in 0..m {
            out[k * ng + j] = v[j * m + k];
        }
    }
    out
}

/// One fixture: the instance and its start (`X`, `U`, dynamics slacks, sigma stage-major; all
/// empty for a cold start).
pub struct Fixture {
    /// File stem.
    pub name: String,
    /// The instance file.
    pub path: std::path::PathBuf,
    /// The instance's data.
    pub instance: Instance,
    /// Warm-start states.
    pub x: Vec<f64>,
    /// Warm-start controls.
    pub u: Vec<f64>,
    /// Warm-start dynamics slacks.
    pub slack: Vec<f64>,
    /// Warm-start CBF slacks, `[M][NG]`.
    pub sigma: Vec<f64>,
}

impl Fixture {
    /// Loads a fixture for problem `P`, checking its horizon.
    pub fn load<P: Ocp>(name: &str, path: &std::path::Path) -> Fixture {
        let inst = read_json(path);
        assert_eq!(inst["N"].as_u64(), Some(P::N as u64), "{name}: horizon");
        let ws = &inst["warm_start"];
        let get =
            |k: &str| if ws.is_object() { ws.get(k).map(flatten).unwrap_or_default() } else { Vec::new() };
        let sigma = get("cbf_slack");
        let sigma = if sigma.is_empty() { sigma } else { cbf_to_stage_major::<P>(&sigma) };
        Fixture {
            name: name.to_string(),
            path: path.to_path_buf(),
            instance: Instance {
                x0: flatten(&inst["x0"]),
                xref: flatten(&inst["xref"]),
                obstacles: flatten(&inst["obstacles"]),
                targets: if inst["targets"].is_array() { flatten(&inst["targets"]) } else { Vec::new() },
            },
            x: get("X"),
            u: get("U"),
            slack: get("slack_dyn"),
            sigma,
        }
    }

    /// IPOPT's solution of this fixture.
    pub fn reference(&self) -> serde_json::Value {
        let file = self.path.with_file_name(format!("{}.ipopt.json", self.name));
        assert!(file.exists(), "{}: no reference solution", self.name);
        read_json(&file)
    }

    /// The fixture's start for the generated solver.
    pub fn generated_start(&self) -> mpc_runtime::solver::WarmStart<'_> {
        if self.x.is_empty() {
            mpc_runtime::solver::WarmStart::Cold
        } else {
            mpc_runtime::solver::WarmStart::Guess(mpc_runtime::solver::Guess {
                x: &self.x,
                u: &self.u,
                slack: &self.slack,
                sigma: &self.sigma,
                lam: &[],
            })
        }
    }
}

/// The generated solver against IPOPT's reference solutions in `tests/fixtures/<folder>/`: from
/// each fixture's own start (cold, or its warm start), the objective within 1e-6 relative and X
/// and U within 1e-5, at tol 1e-10 with at most `max_iterations`, on at least `min_fixtures`.
/// A fixture that reaches another KKT point of the nonconvex problem must be first-order optimal,
/// not better than IPOPT's, and lead to IPOPT's point when started from it; the test then fails
/// naming it.
pub fn match_ipopt_fixtures<P: Ocp>(folder: &str, min_fixtures: usize, max_iterations: usize) -> Vec<usize> {
    match_ipopt_fixtures_with::<P>(
        folder,
        min_fixtures,
        max_iterations,
        mpc_runtime::solver::MuStrategy::Monotone,
        false,
    )
}

/// [`match_ipopt_fixtures`] with the barrier strategy `mu_strategy`; returns the Newton steps
/// of each fixture's solve from its own start. With `allow_other_local`, a fixture may end at
/// another KKT point than IPOPT's (first-order optimal, checked independently, with any
/// objective: whole-body problems have several local optima), reported; started from IPOPT's
/// solution the solver must still find IPOPT's point.
pub fn match_ipopt_fixtures_with<P: Ocp>(
    folder: &str,
    min_fixtures: usize,
    max_iterations: usize,
    mu_strategy: mpc_runtime::solver::MuStrategy,
    allow_other_local: bool,
) -> Vec<usize> {
    use mpc_runtime::solver::{Guess, Solver, Status, WarmStart};
    let mut steps = Vec::new();
    let list = fixture_paths_in(folder);
    assert!(list.len() >= min_fixtures, "expected at least {min_fixtures} fixtures, found {}", list.len());
    // Tol 1e-10: a reference solved that tightly is matched to 1e-6 only by a solve as tight
    // (a bound active with a zero multiplier leaves an interior point O(sqrt(mu)) away).
    let mut settings = settings::<P>();
    settings.tolerance = 1e-10;
    settings.acceptable_tolerance = 1e-8;
    settings.max_iterations = max_iterations;
    settings.mu_strategy = mu_strategy;
    let mut solver = Solver::<P>::new(settings).unwrap();
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    let mut matched = 0usize;
    let mut other_local: Vec<String> = Vec::new();
    for (name, path) in &list {
        let fixture = Fixture::load::<P>(name, path);
        let reference = fixture.reference();
        let instance = &fixture.instance;
        let warm = fixture.generated_start();
        let r = solver.solve(&instance.params(), warm);
        steps.push(r.iterations);
        let sol = solver.solution();
        let xr = flatten(&reference["X"]);
        let ur = flatten(&reference["U"]);
        let jr = reference["objective"].as_f64().unwrap();
        let (dx, du, dj) = (max_abs_diff(&sol.x, &xr), max_abs_diff(&sol.u, &ur), rel_diff(r.objective, jr));
        eprintln!(
            "{name}: {:?} {} it, {:.2} ms, J {:.10} (ipopt {:.10}, rel {dj:.1e}), |dX| {dx:.1e}, |dU| {du:.1e}",
            r.status,
            r.iterations,
            r.solve_time * 1e3,
            r.objective,
            jr
        );
        assert_eq!(r.status, Status::Converged, "{name}");
        assert!(check_first_order::<P>(instance, sol) <= 1e-5, "{name}");
        if dj <= 1e-6 && dx <= 1e-5 && du <= 1e-5 {
            worst = (worst.0.max(dj), worst.1.max(dx), worst.2.max(du));
            matched += 1;
            continue;
        }
        // A different KKT point of this nonconvex problem (obstacle at the robot): it must not be
        // better than IPOPT's, and started from IPOPT's primal solution the solver must find it.
        eprintln!("  {name}: another KKT point, J {:.10} against IPOPT's {jr:.10}", r.objective);
        assert!(allow_other_local || r.objective >= jr * (1.0 - 1e-6), "{name}: lower objective than IPOPT");
        let su = flatten(&reference["slack_dyn"]);
        let ss = cbf_to_stage_major::<P>(&flatten(&reference["cbf_slack"]));
        let guess = Guess { x: &xr, u: &ur, slack: &su, sigma: &ss, lam: &[] };
        let r2 = solver.solve(&instance.params(), WarmStart::Guess(guess));
        let sol = solver.solution();
        let (dx, du, dj) = (max_abs_diff(&sol.x, &xr), max_abs_diff(&sol.u, &ur), rel_diff(r2.objective, jr));
        eprintln!(
            "  {name} from IPOPT's solution: {:?} {} it, rel J {dj:.1e}, |dX| {dx:.1e}, |dU| {du:.1e}",
            r2.status, r2.iterations
        );
        assert_eq!(r2.status, Status::Converged, "{name}");
        assert!(dj <= 1e-6 && dx <= 1e-5 && du <= 1e-5, "{name} from IPOPT's solution");
        other_local.push(name.clone());
    }
    eprintln!("{matched} of {} fixtures match IPOPT from the fixture's start; other local solutions: {other_local:?}", list.len());
    assert!(
        allow_other_local || other_local.is_empty(),
        "fixtures that reach another local solution: {other_local:?}"
    );
    eprintln!("worst: rel J {:.1e}, X {:.1e}, U {:.1e}", worst.0, worst.1, worst.2);
    steps
}
