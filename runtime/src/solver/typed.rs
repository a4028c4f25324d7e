//! Typed views of the solver's flat values: the stages of a [`Solution`], and its times as
//! [`Duration`]s (the `f64` seconds stay for compatibility).
//!
//! The generated module builds on these: its `Input` (named, fixed-size fields) flattens into
//! [`Params`](super::Params), and its `state_at` / `control_at` return `&[f64; NX]` /
//! `&[f64; NU]` from [`Solution::state`] / [`Solution::control`] (docs/firmware.md).

use core::time::Duration;

use super::types::{Report, Settings, Solution};

/// `secs` seconds as a [`Duration`], saturating instead of panicking
/// ([`Duration::from_secs_f64`] panics on a negative, NaN or too large value): NaN, zero and
/// negative values give [`Duration::ZERO`], values beyond [`Duration::MAX`] (and infinity) give
/// `Duration::MAX`; others are rounded to the nearest nanosecond.
pub fn duration_from_secs(secs: f64) -> Duration {
    if secs.is_nan() || secs <= 0.0 {
        return Duration::ZERO;
    }
    // The only error left for a positive value is overflow.
    Duration::try_from_secs_f64(secs).unwrap_or(Duration::MAX)
}

impl Report {
    /// [`Report::solve_time`] as a [`Duration`] (see [`duration_from_secs`]: a clock that runs
    /// backwards, giving a negative time, reads as zero).
    pub fn solve_duration(&self) -> Duration {
        duration_from_secs(self.solve_time)
    }
}

impl Settings {
    /// These settings with the time limit `limit` ([`Settings::time_limit`] in seconds).
    /// `Duration::ZERO` is invalid ([`Settings::validate`] rejects it); `Duration::MAX` is no
    /// limit in practice (about 585 billion years).
    #[must_use]
    pub fn with_time_limit(mut self, limit: Duration) -> Self {
        self.time_limit = limit.as_secs_f64();
        self
    }

    /// [`Settings::time_limit`] as a [`Duration`], saturating (see [`duration_from_secs`]): an
    /// infinite limit (no limit, as the simulator sets) is `Duration::MAX`.
    pub fn time_limit_duration(&self) -> Duration {
        duration_from_secs(self.time_limit)
    }
}

impl Solution {
    /// States of stage `k` (`NX` values), for `k` in `0..=N`; `None` beyond.
    pub fn state(&self, k: usize) -> Option<&[f64]> {
        self.states().nth(k)
    }

    /// Controls of stage `k` (`NU` values), for `k` in `0..N`; `None` beyond. `control(0)` is the
    /// command ([`Solver::u0`](super::Solver::u0)).
    pub fn control(&self, k: usize) -> Option<&[f64]> {
        self.controls().nth(k)
    }

    /// The states of stages `0..=N`, in order.
    pub fn states(&self) -> core::slice::ChunksExact<'_, f64> {
        // `max(1)`: a problem has states and controls; the guard keeps `chunks_exact` from
        // panicking if one had none (then there are no rows).
        self.x.chunks_exact(self.nx.max(1))
    }

    /// The controls of stages `0..N`, in order.
    pub fn controls(&self) -> core::slice::ChunksExact<'_, f64> {
        self.u.chunks_exact(self.nu.max(1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seconds_saturate_instead_of_panicking() {
        assert_eq!(duration_from_secs(0.0), Duration::ZERO);
        assert_eq!(duration_from_secs(-0.0), Duration::ZERO);
        assert_eq!(duration_from_secs(-1e-300), Duration::ZERO);
        assert_eq!(duration_from_secs(-3.0), Duration::ZERO);
        assert_eq!(duration_from_secs(f64::NAN), Duration::ZERO);
        assert_eq!(duration_from_secs(f64::NEG_INFINITY), Duration::ZERO);
        assert_eq!(duration_from_secs(f64::INFINITY), Duration::MAX);
        assert_eq!(duration_from_secs(1e20), Duration::MAX);
        assert_eq!(duration_from_secs(f64::MAX), Duration::MAX);
        assert_eq!(duration_from_secs(0.05), Duration::from_millis(50));
        assert_eq!(duration_from_secs(1.5), Duration::from_millis(1500));
        assert_eq!(duration_from_secs(2e-9), Duration::from_nanos(2));
    }
}
