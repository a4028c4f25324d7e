//! The instruction-count gate's records and their comparison (`tools/instructions.sh`,
//! `tests/examples/callgrind_loops.rs`).
//!
//! A record is plain text, one figure a line: `LOOP FIGURE VALUE` (whitespace-separated, the
//! value a non-negative integer); blank lines and lines starting with `#` are comments. The
//! baseline is `tests/records/instructions.txt`. Two figures of every loop are gated
//! ([`GATED`]): a run fails when one of them rose more than [`MARGIN`] above the baseline; one
//! that fell more than [`MARGIN`] is reported (the baseline is then out of date) but passes.
//! The other figures (cycles, Newton steps, instructions) are shown beside them.

use std::fmt::Write as _;

/// The figures the gate fails on.
pub const GATED: [&str; 2] = ["instructions_per_newton_step", "instructions_per_cycle"];

/// How far (as a fraction of the baseline) a gated figure may rise before the gate fails.
pub const MARGIN: f64 = 0.03;

/// A record: every `(loop, figure, value)`, in the order of its lines.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Record(pub Vec<(String, String, u64)>);

impl Record {
    /// Parses a record (see the module docs).
    ///
    /// # Errors
    /// A line that is not `LOOP FIGURE VALUE`, or a `(loop, figure)` given twice, with its line
    /// number.
    pub fn parse(text: &str) -> Result<Record, String> {
        let mut record = Record::default();
        for (i, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = line.split_whitespace().collect();
            let [name, figure, value] = fields[..] else {
                return Err(format!("line {}: expected `LOOP FIGURE VALUE`, not `{line}`", i + 1));
            };
            let value: u64 = value
                .parse()
                .map_err(|_| format!("line {}: `{value}` is not a non-negative integer", i + 1))?;
            if record.get(name, figure).is_some() {
                return Err(format!("line {}: `{name} {figure}` is given twice", i + 1));
            }
            record.0.push((name.to_string(), figure.to_string(), value));
        }
        Ok(record)
    }

    /// The value of `figure` of loop `name`.
    pub fn get(&self, name: &str, figure: &str) -> Option<u64> {
        self.0.iter().find(|(l, f, _)| l == name && f == figure).map(|&(_, _, v)| v)
    }

    /// The loops of the record, in order.
    pub fn loops(&self) -> Vec<&str> {
        let mut loops: Vec<&str> = Vec::new();
        for (l, _, _) in &self.0 {
            if !loops.contains(&l.as_str()) {
                loops.push(l);
            }
        }
        loops
    }
}

/// How a figure compares with its baseline.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Not gated: shown only.
    Shown,
    /// Gated, within the margin.
    Within,
    /// Gated, more than the margin above the baseline: the gate fails.
    Rose,
    /// Gated, more than the margin below the baseline: the baseline is out of date.
    Fell,
}

/// One figure of the comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The loop.
    pub name: String,
    /// The figure.
    pub figure: String,
    /// Its baseline.
    pub baseline: u64,
    /// Its value now.
    pub now: u64,
    /// `now / baseline`.
    pub ratio: f64,
    /// The verdict.
    pub verdict: Verdict,
}

/// A comparison of a run with the baseline, figure by figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// Every figure of the baseline, in its order.
    pub rows: Vec<Row>,
}

impl Comparison {
    /// Whether a gated figure rose more than the margin (the gate fails).
    pub fn rose(&self) -> bool {
        self.rows.iter().any(|r| r.verdict == Verdict::Rose)
    }

    /// Whether a gated figure fell more than the margin.
    pub fn fell(&self) -> bool {
        self.rows.iter().any(|r| r.verdict == Verdict::Fell)
    }

    /// The table: loop, figure, baseline, now, ratio and, for a gated figure, its verdict.
    pub fn table(&self) -> String {
        let mut out =
            format!("{:<12} {:<30} {:>14} {:>14} {:>8}\n", "loop", "figure", "baseline", "now", "ratio");
        for r in &self.rows {
            let verdict = match r.verdict {
                Verdict::Shown => "",
                Verdict::Within => "  ok",
                Verdict::Rose => "  ROSE: more than the margin above the baseline",
                Verdict::Fell => "  fell: more than the margin below the baseline",
            };
            let _ = writeln!(
                out,
                "{:<12} {:<30} {:>14} {:>14} {:>8.4}{verdict}",
                r.name, r.figure, r.baseline, r.now, r.ratio
            );
        }
        out
    }
}

/// Compares `now` with `baseline`: every figure of the baseline, the gated ones against
/// [`MARGIN`].
///
/// # Errors
/// When the two records do not have the same loops and figures (the baseline is out of date,
/// or the run is incomplete), or a gated figure of the baseline is 0.
pub fn compare(baseline: &Record, now: &Record) -> Result<Comparison, String> {
    let absent = |a: &Record, b: &Record| -> Vec<String> {
        a.0.iter().filter(|(l, f, _)| b.get(l, f).is_none()).map(|(l, f, _)| format!("{l} {f}")).collect()
    };
    let (missing, extra) = (absent(baseline, now), absent(now, baseline));
    if !missing.is_empty() || !extra.is_empty() {
        return Err(format!(
            "the run and the baseline differ in their figures (missing now: {missing:?}; not in the baseline: {extra:?}); if that is meant, record it with --update"
        ));
    }
    for name in baseline.loops() {
        if let Some(f) = GATED.iter().find(|f| baseline.get(name, f).is_none()) {
            return Err(format!("the baseline has no `{name} {f}`"));
        }
    }
    let mut rows = Vec::new();
    for (name, figure, base) in &baseline.0 {
        let (base, value) = (*base, now.get(name, figure).unwrap_or_default());
        let gated = GATED.contains(&figure.as_str());
        if gated && base == 0 {
            return Err(format!("the baseline's `{name} {figure}` is 0"));
        }
        let ratio = if base == 0 { f64::NAN } else { value as f64 / base as f64 };
        let verdict = match () {
            _ if !gated => Verdict::Shown,
            _ if ratio > 1.0 + MARGIN => Verdict::Rose,
            _ if ratio < 1.0 - MARGIN => Verdict::Fell,
            _ => Verdict::Within,
        };
        rows.push(Row {
            name: name.clone(),
            figure: figure.clone(),
            baseline: base,
            now: value,
            ratio,
            verdict,
        });
    }
    Ok(Comparison { rows })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A record of one loop whose gated figures are `step` and `cycle`.
    fn record(step: u64, cycle: u64) -> String {
        format!(
            "# a comment\n\nfetch_seed cycles 150\nfetch_seed newton_steps 450\n\
             fetch_seed instructions_per_newton_step {step}\nfetch_seed instructions_per_cycle {cycle}\n"
        )
    }

    fn verdicts(baseline: &str, now: &str) -> Vec<(String, Verdict)> {
        let c = compare(&Record::parse(baseline).unwrap(), &Record::parse(now).unwrap()).unwrap();
        c.rows.into_iter().map(|r| (r.figure, r.verdict)).collect()
    }

    #[test]
    fn a_record_parses_with_its_comments() {
        let r = Record::parse(&record(1_000_000, 3_000_000)).unwrap();
        assert_eq!(r.0.len(), 4);
        assert_eq!(r.get("fetch_seed", "instructions_per_cycle"), Some(3_000_000));
        assert_eq!(r.0[0], ("fetch_seed".into(), "cycles".into(), 150));
        assert_eq!(r.loops(), ["fetch_seed"]);
    }

    #[test]
    fn a_malformed_record_is_refused_with_its_line() {
        for (text, line) in [
            ("a b\n", "line 1"),
            ("# c\na b c d\n", "line 2"),
            ("a b -1\n", "line 1"),
            ("a b 1.5\n", "line 1"),
            ("a b 1\na b 2\n", "line 2"),
        ] {
            let e = Record::parse(text).unwrap_err();
            assert!(e.starts_with(line), "{text:?}: {e}");
        }
    }

    #[test]
    fn within_the_margin_passes() {
        let base = record(1_000_000, 3_000_000);
        for now in [record(1_000_000, 3_000_000), record(1_030_000, 2_910_000)] {
            let c = compare(&Record::parse(&base).unwrap(), &Record::parse(&now).unwrap()).unwrap();
            assert!(!c.rose() && !c.fell(), "{}", c.table());
        }
    }

    #[test]
    fn a_rise_over_the_margin_fails_on_either_gated_figure() {
        let base = record(1_000_000, 3_000_000);
        let v = verdicts(&base, &record(1_030_001, 3_000_000));
        assert!(v.contains(&("instructions_per_newton_step".into(), Verdict::Rose)), "{v:?}");
        assert!(v.contains(&("instructions_per_cycle".into(), Verdict::Within)), "{v:?}");
        let c =
            compare(&Record::parse(&base).unwrap(), &Record::parse(&record(1_000_000, 3_100_000)).unwrap())
                .unwrap();
        assert!(c.rose() && !c.fell());
        assert!(c.table().contains("ROSE"), "{}", c.table());
    }

    #[test]
    fn a_fall_over_the_margin_is_reported_but_passes() {
        let base = record(1_000_000, 3_000_000);
        let c = compare(&Record::parse(&base).unwrap(), &Record::parse(&record(960_000, 3_000_000)).unwrap())
            .unwrap();
        assert!(c.fell() && !c.rose(), "{}", c.table());
    }

    #[test]
    fn figures_that_are_not_gated_never_fail() {
        let base = record(1_000_000, 3_000_000);
        let now = base.replace("newton_steps 450", "newton_steps 900");
        let v = verdicts(&base, &now);
        assert!(v.contains(&("newton_steps".into(), Verdict::Shown)), "{v:?}");
        assert!(v.iter().all(|(_, v)| *v != Verdict::Rose));
    }

    #[test]
    fn records_with_other_figures_do_not_compare() {
        let base = Record::parse(&record(1_000_000, 3_000_000)).unwrap();
        let mut now = base.clone();
        now.0.retain(|(_, f, _)| f != "instructions_per_cycle");
        assert!(compare(&base, &now).unwrap_err().contains("missing now"));
        let mut now = base.clone();
        now.0.push(("tiago_wb".into(), "cycles".into(), 150));
        assert!(compare(&base, &now).unwrap_err().contains("not in the baseline"));
        let ungated = Record::parse("fetch_seed cycles 150\n").unwrap();
        assert!(compare(&ungated, &ungated).unwrap_err().contains("has no"));
    }

    #[test]
    fn the_committed_baseline_is_a_record_with_every_gated_figure() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/records/instructions.txt");
        let text = std::fs::read_to_string(path).unwrap();
        assert!(text.starts_with('#'), "the baseline starts with its header comment");
        let r = Record::parse(&text).unwrap();
        assert_eq!(r.loops(), ["fetch_seed", "fetch_safe", "tiago_wb"]);
        let c = compare(&r, &r).unwrap();
        assert_eq!(c.rows.iter().filter(|r| r.verdict == Verdict::Within).count(), 3 * GATED.len());
    }
}
