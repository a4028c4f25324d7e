//! Building the solver of a problem (its box rows, sizes, buffers and QP patterns), its accessors
//! and its instance data.

use std::path::Path;

use mpc_codegen::ocp;
use mpc_codegen::ocp::Sizes;
use mpc_spec::Problem;

use crate::assembly::{BoxRow, Csc};
use crate::kernels::StageKernels;
use crate::psd::PsdProjector;
use crate::settings::GenericSettings;
use crate::sqp::SqpBuffers;
use crate::GenericSolver;

/// Why [`GenericSolver::set_tuning`] changed nothing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GenericTuningError {
    /// The problem has no run-time value of that name.
    UnknownName,
    /// The value is outside its kind's range.
    OutOfRange {
        /// The valid range in words.
        range: &'static str,
    },
}

impl std::fmt::Display for GenericTuningError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::UnknownName => f.write_str("the problem has no run-time value of that name"),
            Self::OutOfRange { range } => write!(f, "the value must be {range}"),
        }
    }
}

impl std::error::Error for GenericTuningError {}

impl GenericSolver {
    /// Loads the spec at `path` through [`mpc_spec::load`] and builds its solver (as
    /// [`GenericSolver::new`]).
    ///
    /// The spec is validated once, in `mpc-spec`, exactly as the generator (`mpc_codegen::Builder`)
    /// validates it: the generic path accepts the specs the generator accepts and rejects the
    /// others with the same [`mpc_spec::Report`] (every problem found, rendered identically).
    /// Relative paths are kept as given, as in the generator's diagnostics.
    ///
    /// # Errors
    /// The loader's report when the spec (or its URDF) is unreadable or invalid.
    pub fn from_spec(path: impl AsRef<Path>) -> Result<GenericSolver, mpc_spec::Report> {
        mpc_spec::load(path).map(|problem| GenericSolver::new(&problem))
    }

    /// Builds the solver of a validated problem with [`GenericSettings::of`] the problem.
    pub fn new(problem: &Problem) -> GenericSolver {
        let k = StageKernels::new(problem);
        let sz = k.sizes;
        // One pattern for every stage: the CBF stages' and the clearance stages' together.
        let stage_nz: Vec<(usize, usize)> = k.hess_nz.iter().chain(&k.hess_tail_nz).copied().collect();
        let stage_proj = PsdProjector::new(sz.nw, &stage_nz);
        let term_proj = PsdProjector::new(sz.nx, &k.thess_nz);

        // Bounds.
        let mut lw = vec![f64::NEG_INFINITY; sz.nw];
        let mut uw = vec![f64::INFINITY; sz.nw];
        for (i, st) in problem.states.iter().enumerate() {
            if st.bounded {
                lw[i] = st.position_lower;
                uw[i] = st.position_upper;
            }
        }
        for (j, c) in problem.controls.iter().enumerate() {
            lw[sz.nx + j] = c.lower;
            uw[sz.nx + j] = c.upper;
        }
        if let Some(s) = &problem.dynamics_slack {
            for i in 0..sz.ns {
                lw[sz.nx + sz.nu + i] = s.lower;
                uw[sz.nx + sz.nu + i] = s.upper;
            }
        }
        let mut boxes = Vec::new();
        let push = |boxes: &mut Vec<BoxRow>, var: usize, lo: f64, hi: f64| {
            if lo.is_finite() {
                boxes.push(BoxRow { var, upper: false, bound: lo });
            }
            if hi.is_finite() {
                boxes.push(BoxRow { var, upper: true, bound: hi });
            }
        };
        for st in 0..sz.n {
            for i in 0..sz.nw {
                push(&mut boxes, st * sz.nw + i, lw[i], uw[i]);
            }
        }
        let box_per_stage = boxes.len().checked_div(sz.n).unwrap_or(0);
        for i in 0..sz.nx {
            push(&mut boxes, sz.n * sz.nw + i, lw[i], uw[i]);
        }

        let nvar = sz.n * sz.nw + sz.nx + sz.nsoft();
        let n_eq = (sz.n + 1) * sz.nx;
        let norm = match (
            problem.max_speed,
            problem.control_index(mpc_spec::ControlKind::BaseVx),
            problem.control_index(mpc_spec::ControlKind::BaseVy),
        ) {
            (Some(v), Some(ix), Some(iy)) => Some((sz.nx + ix, sz.nx + iy, v)),
            _ => None,
        };
        let n_norm = if norm.is_some() { sz.n } else { 0 };
        let n_rows = n_eq + boxes.len() + sz.nsoft() + n_norm;
        let alpha2 = problem.obstacles.as_ref().map_or(0.0, |o| o.slack_weight);
        let layout = ocp::tuning_layout(problem);

        let tmp_len = [
            &k.values,
            &k.jacobians,
            &k.hessian,
            &k.values_tail,
            &k.jacobians_tail,
            &k.hessian_tail,
            &k.terminal,
            &k.terminal_hessian,
        ]
        .iter()
        .map(|t| t.len())
        .max()
        .unwrap_or(0);
        let mut solver = GenericSolver {
            sz,
            alpha2,
            settings: GenericSettings::of(problem),
            k,
            stage_proj,
            term_proj,
            boxes,
            box_per_stage,
            nvar,
            n_eq,
            n_rows,
            norm,
            a: Csc::new(0, 0, &[], &[]),
            p: Csc::new(0, 0, &[], &[]),
            targets: (0..(sz.n + 1) * sz.nt).map(|i| if i % 7 == 3 { 1.0 } else { 0.0 }).collect(),
            tuning: layout.iter().map(|e| e.default).collect(),
            layout,
            params: vec![0.0; (sz.n + 1) * sz.np],
            z: vec![0.0; nvar],
            y: vec![0.0; n_rows],
            c: vec![0.0; n_rows],
            grad: vec![0.0; nvar],
            jphi: vec![0.0; sz.n * sz.nx * sz.nw],
            jg: vec![0.0; sz.n * sz.ng.max(sz.ng_tail) * sz.nw],
            hbuf: vec![0.0; sz.n * sz.nw * sz.nw + sz.nx * sz.nx],
            tmp: vec![0.0; tmp_len],
            a_vals: Vec::new(),
            p_vals: Vec::new(),
            bufs: SqpBuffers {
                b: vec![0.0; n_rows],
                ad: vec![0.0; n_rows],
                ztrial: vec![0.0; nvar],
                ctrial: vec![0.0; n_rows],
                yqp: vec![0.0; n_rows],
                d: vec![0.0; nvar],
            },
            resid: vec![0.0; nvar],
            lam_phi: vec![0.0; sz.nx],
            lam_g: vec![0.0; sz.ng.max(sz.ng_tail)],
            eval_time: 0.0,
            qp: None,
            has_solution: false,
            sol_x: vec![0.0; (sz.n + 1) * sz.nx],
            sol_u: vec![0.0; sz.n * sz.nu],
            sol_s: vec![0.0; sz.n * sz.ns],
            sol_sigma: vec![0.0; sz.nsoft()],
        };
        let (mut rows, mut cols) = (Vec::new(), Vec::new());
        solver.a_triplets(&mut |r, c, _| {
            rows.push(r);
            cols.push(c);
        });
        solver.a = Csc::new(n_rows, nvar, &rows, &cols);
        let (mut rows, mut cols) = (Vec::new(), Vec::new());
        solver.p_triplets(&mut |r, c, _| {
            rows.push(r);
            cols.push(c);
        });
        solver.p = Csc::new(nvar, nvar, &rows, &cols);
        // Every stage's parameters end with the run-time problem data: the spec's values.
        solver.write_tuning();
        solver
    }

    /// The run-time problem values in use, in the order of `mpc_codegen::ocp::tuning_layout`
    /// (the generated module's `TUNING_NAMES`).
    pub fn tuning(&self) -> &[f64] {
        &self.tuning
    }

    /// The run-time problem value `name`, if the problem has it.
    pub fn tuning_value(&self, name: &str) -> Option<f64> {
        self.layout.iter().position(|e| e.name == name).map(|i| self.tuning[i])
    }

    /// Sets the run-time problem value `name` (`"Q.x"`, `"obstacles.d_safe"`, any name of
    /// `mpc_codegen::ocp::tuning_layout`) for the following solves, as the generated solver's
    /// `Solver::set_tuning` does: the same names, ranges and effect, so that both backends solve
    /// the same problem.
    ///
    /// # Errors
    /// [`GenericTuningError::UnknownName`] when the problem has no such value,
    /// [`GenericTuningError::OutOfRange`] when `value` is outside its kind's range; nothing is
    /// changed.
    pub fn set_tuning(&mut self, name: &str, value: f64) -> Result<(), GenericTuningError> {
        let i = self.layout.iter().position(|e| e.name == name).ok_or(GenericTuningError::UnknownName)?;
        let kind = self.layout[i].kind;
        if !kind.accepts(value) {
            return Err(GenericTuningError::OutOfRange { range: kind.range() });
        }
        self.tuning[i] = value;
        self.write_tuning();
        Ok(())
    }

    /// Writes the values in use into every stage's parameters, and the soft rows' weight.
    fn write_tuning(&mut self) {
        let sz = self.sz;
        if sz.ntune == self.tuning.len() && sz.ntune > 0 {
            for pk in self.params.chunks_exact_mut(sz.np) {
                pk[sz.p_tune..sz.p_tune + sz.ntune].copy_from_slice(&self.tuning);
            }
        }
        if let Some(i) = self.layout.iter().position(|e| e.kind == mpc_runtime::TuningKind::SoftWeight) {
            self.alpha2 = self.tuning[i];
        }
    }

    /// The problem sizes.
    pub fn sizes(&self) -> Sizes {
        self.sz
    }

    /// Number of decision variables of the QP: `N NW + NX + M NG`.
    pub fn num_variables(&self) -> usize {
        self.nvar
    }

    /// Number of constraint rows: `(N+1) NX` equalities, the finite box bounds, `M NG` soft rows,
    /// and `N` speed-norm rows when the base has `max_speed`.
    pub fn num_rows(&self) -> usize {
        self.n_rows
    }

    /// States of the last solution `[(N+1) x NX]`.
    pub fn x(&self) -> &[f64] {
        &self.sol_x
    }

    /// Controls of the last solution `[N x NU]`.
    pub fn u(&self) -> &[f64] {
        &self.sol_u
    }

    /// Dynamics slacks of the last solution `[N x NS]`.
    pub fn slacks(&self) -> &[f64] {
        &self.sol_s
    }

    /// Soft-row slacks of the last solution, stage-major: `[M x NG]` CBF rows, then
    /// `[(N - M) x NG_TAIL]` clearance rows.
    pub fn sigma(&self) -> &[f64] {
        &self.sol_sigma
    }

    /// Multipliers of the last solution, in row order: `x_0` rows (NX), dynamics rows (N x NX),
    /// box rows (finite bounds of each `w_k`, lower before upper, then of `x_N`), soft rows
    /// (stage-major, as [`GenericSolver::sigma`]), speed-norm rows (N, when the base has `max_speed`). Box, soft and speed-norm
    /// multipliers are `>= 0`; the Lagrangian is `f + y' c` with every constraint written
    /// `c = 0` or `c <= 0`.
    pub fn duals(&self) -> &[f64] {
        &self.y
    }

    /// Whether a previous solve left a solution to warm start from.
    pub fn has_solution(&self) -> bool {
        self.has_solution
    }

    /// The first speed-norm row.
    pub(crate) fn norm_off(&self) -> usize {
        self.n_eq + self.boxes.len() + self.sz.nsoft()
    }

    /// The most soft rows of one stage (the stride of `jg`).
    pub(crate) fn ng_max(&self) -> usize {
        self.sz.ng.max(self.sz.ng_tail)
    }

    pub(crate) fn sig_off(&self) -> usize {
        self.sz.n * self.sz.nw + self.sz.nx
    }

    /// The stage-`k` variables (`w_k` for `k < N`, `x_N` for `k = N`).
    pub(crate) fn stage_var(&self, k: usize) -> usize {
        k * self.sz.nw
    }

    /// Fills the stage parameters from the instance data.
    pub(crate) fn fill_params(&mut self, xref: &[f64], obstacles: &[f64]) {
        let sz = self.sz;
        for k in 0..=sz.n {
            let p = &mut self.params[k * sz.np..(k + 1) * sz.np];
            p[sz.p_xref..sz.p_xref + sz.nx].copy_from_slice(&xref[k * sz.nx..(k + 1) * sz.nx]);
            let kn = (k + 1).min(sz.n);
            let d = sz.obs_dim;
            for j in 0..sz.nobs {
                let o = j * (sz.n + 1) * d;
                for c in 0..d {
                    p[sz.p_obs + d * j + c] = obstacles[o + d * k + c];
                    p[sz.p_obs_next + d * j + c] = obstacles[o + d * kn + c];
                }
            }
            if sz.nt > 0 {
                let t = &self.targets[k * sz.nt..(k + 1) * sz.nt];
                p[sz.p_target..sz.p_target + sz.nt].copy_from_slice(t);
            }
        }
    }

    /// Sets the end-effector target poses `(N + 1) x 7` (`[x, y, z, qw, qx, qy, qz]`, unit
    /// quaternions) used by the following solves; `false` (and nothing changed) when the size
    /// is wrong, a value is not finite or a quaternion is not unit to 1e-6. Until set, every
    /// target is the origin with the identity orientation.
    pub fn set_targets(&mut self, targets: &[f64]) -> bool {
        let sz = self.sz;
        let ok = targets.len() == (sz.n + 1) * sz.nt
            && targets.iter().all(|v| v.is_finite())
            && mpc_runtime::math::unit_quaternions(targets);
        if ok {
            self.targets.copy_from_slice(targets);
        }
        ok
    }
}
