//! The iteration's state: the primal-dual iterate, and what the main loop
//! (`Solver::iterate`, `ipm.rs`) carries from one iteration to the next.

use alloc::{vec, vec::Vec};

use super::all_finite;
use super::barrier::Barrier;
use super::line_search::Merit;
use super::{Report, Settings, Status};

/// A primal-dual iterate.
#[derive(Debug, Clone)]
pub(super) struct Iterate {
    /// `[w_0, .., w_{N-1}, x_N]`.
    pub(super) v: Vec<f64>,
    pub(super) sigma: Vec<f64>,
    pub(super) t: Vec<f64>,
    pub(super) y: Vec<f64>,
    pub(super) zt: Vec<f64>,
    pub(super) zl: Vec<f64>,
    pub(super) zu: Vec<f64>,
    pub(super) lam: Vec<f64>,
    /// The speed-norm rows `c(w_k) - tn_k = 0`, one per stage (none without
    /// [`Ocp::SPEED_NORM`]): the slacks `tn >= 0`, their multipliers `zn` and the rows'
    /// multipliers `yn`.
    pub(super) tn: Vec<f64>,
    pub(super) zn: Vec<f64>,
    pub(super) yn: Vec<f64>,
}

impl Iterate {
    pub(super) fn new(nv: usize, nsoft: usize, nlam: usize, nnorm: usize) -> Self {
        Self {
            v: vec![0.0; nv],
            sigma: vec![0.0; nsoft],
            t: vec![0.0; nsoft],
            y: vec![0.0; nsoft],
            zt: vec![0.0; nsoft],
            zl: vec![0.0; nv],
            zu: vec![0.0; nv],
            lam: vec![0.0; nlam],
            tn: vec![0.0; nnorm],
            zn: vec![0.0; nnorm],
            yn: vec![0.0; nnorm],
        }
    }

    pub(super) fn is_finite(&self) -> bool {
        [
            &self.v,
            &self.sigma,
            &self.t,
            &self.y,
            &self.zt,
            &self.zl,
            &self.zu,
            &self.lam,
            &self.tn,
            &self.zn,
            &self.yn,
        ]
        .iter()
        .all(|a| all_finite(a))
    }
}

/// The main loop's state besides the iterates: the barrier parameter and its strategy, the
/// filter's bounds, the best iterate's bookkeeping, the restorations, and what the last accepted
/// step left evaluated.
#[derive(Debug, Clone)]
pub(super) struct IterState {
    /// The barrier parameter, and its floor `tolerance / 10`.
    pub(super) mu: f64,
    pub(super) mu_min: f64,
    /// The strategy that updates `mu` ([`super::MuStrategy`]).
    pub(super) barrier: Barrier,
    /// Whether the iterate still descends from a primal-dual warm start (a restoration's point
    /// is a new, cold start).
    pub(super) warm_mode: bool,
    /// The barrier parameter the filter's entries belong to (it restarts when `mu` changes).
    pub(super) filter_mu: f64,
    /// The filter's bounds on the violation, `1e4` and `1e-4` times the first iterate's.
    pub(super) theta_max: f64,
    pub(super) theta_min: f64,
    /// The least KKT error seen and its report. The best iterate is `self.it` itself (no copy)
    /// while `best_is_it` or, once a step moved away from it, `self.best`: the buffers are
    /// swapped, never copied.
    pub(super) best_err: f64,
    pub(super) best_is_it: bool,
    pub(super) best_report: Report,
    /// Restorations: how many failed to reduce the violation, the least violation of their
    /// points so far, how many there were, and the count of crawling steps since the last.
    pub(super) failed_restorations: usize,
    pub(super) theta_restored: f64,
    pub(super) restorations: usize,
    pub(super) crawl: usize,
    /// The objective scale is chosen at the start point and again at a restoration's point,
    /// whose multipliers are then estimated.
    pub(super) rescale: bool,
    pub(super) estimate: bool,
    /// Newton steps taken.
    pub(super) iterations: usize,
    /// After an accepted trial, `cost`/`phi`/`g` already hold the values at the new `it`, and
    /// `current_merit` its merit parts.
    pub(super) values_current: bool,
    pub(super) current_merit: Option<Merit>,
}

impl IterState {
    /// The state at the start of a solve from a warm (primal-dual) or a cold start.
    pub(super) fn new(s: &Settings, warm_started: bool) -> Self {
        let mut best_report = Report::invalid();
        best_report.status = Status::NumericalError;
        let strategy = if warm_started { s.mu_strategy } else { s.cold_mu_strategy.unwrap_or(s.mu_strategy) };
        IterState {
            mu: if warm_started { s.warm_mu_init } else { s.mu_init },
            mu_min: s.tolerance / 10.0,
            barrier: Barrier::new(strategy),
            warm_mode: warm_started,
            filter_mu: f64::NAN,
            theta_max: f64::NAN,
            theta_min: f64::NAN,
            best_err: f64::INFINITY,
            best_is_it: false,
            best_report,
            failed_restorations: 0,
            theta_restored: f64::INFINITY,
            restorations: 0,
            crawl: 0,
            rescale: true,
            estimate: false,
            iterations: 0,
            values_current: false,
            current_merit: None,
        }
    }
}
