//! A `spread` table: a candidate (the same flight with the candidate's overrides, `f32` against
//! `f64`) compared with a baseline under a tolerance, beside the baseline's own spread.
//!
//! Each controller × scenario is flown as the baseline, as the candidate, and once more of each
//! per entry of `perturbations` (an override that moves the flight by about the candidate's
//! rounding: a start moved by a fraction of a micrometre). Where the baseline's perturbed
//! flights themselves leave the tolerance, the flight is sensitive at that scale, and a
//! comparison of one candidate flight with one baseline flight measures that sensitivity as
//! much as the candidate. The verdict of a
//! pair is one of:
//!
//! - **met**: the candidate meets the target against the baseline as written: it completes
//!   wherever the baseline does, and where the baseline completes its metric is within the
//!   tolerance (`max(relative × baseline, absolute)`);
//! - **met within the baseline's own spread**: not met as written, but the candidate's outcome is
//!   one of the baseline's own perturbed flights reaches: lost where one of them is lost, or
//!   completed within the tolerance of one of them that completes;
//! - **missed**: neither.

use super::layout::{cell, column, lost};
use super::{Experiment, Shown};
use crate::eval::summary::Summary;
use crate::scenario::Scenario;
use serde::Deserialize;

/// The candidate of a `spread` table: a label and the overrides that make a flight the
/// candidate's.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Candidate {
    /// The candidate's name in the table (`f32`).
    pub label: String,
    /// `KEY=VALUE` overrides, after the experiment's own `set`.
    pub set: Vec<String>,
}

/// The tolerance of a `spread` table's target, on its metric (in the metric's unit, before
/// `scale`).
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerance {
    /// The allowed difference as a fraction of the baseline's value (0.05: 5 %).
    pub relative: f64,
    /// The allowed difference where the relative one is smaller (2e-4: 0.2 mm of a metre metric).
    pub absolute: f64,
}

/// One flight as a verdict sees it: lost, or completed with the metric's value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Outcome {
    Lost,
    Completed(f64),
}

impl Tolerance {
    /// Whether `candidate` meets the target against `baseline`: it completes wherever the
    /// baseline does, and where the baseline completes, within `max(relative × b, absolute)`.
    pub(super) fn meets(&self, candidate: Outcome, baseline: Outcome) -> bool {
        match (candidate, baseline) {
            (_, Outcome::Lost) => true,
            (Outcome::Lost, Outcome::Completed(_)) => false,
            (Outcome::Completed(c), Outcome::Completed(b)) => self.close(c, b),
        }
    }

    /// Whether `candidate` reaches the outcome `baseline` reaches: both lost, or both completed
    /// within the tolerance.
    pub(super) fn reproduces(&self, candidate: Outcome, baseline: Outcome) -> bool {
        match (candidate, baseline) {
            (Outcome::Lost, Outcome::Lost) => true,
            (Outcome::Completed(c), Outcome::Completed(b)) => self.close(c, b),
            _ => false,
        }
    }

    fn close(&self, c: f64, b: f64) -> bool {
        (c - b).abs() <= (self.relative * b.abs()).max(self.absolute)
    }
}

/// A pair's verdict (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Verdict {
    Met,
    WithinSpread,
    Missed,
}

impl Verdict {
    pub(super) fn of(
        tol: &Tolerance,
        candidate: Outcome,
        baseline: Outcome,
        perturbed: &[Outcome],
    ) -> Verdict {
        if tol.meets(candidate, baseline) {
            Verdict::Met
        } else if perturbed.iter().any(|&b| tol.reproduces(candidate, b)) {
            Verdict::WithinSpread
        } else {
            Verdict::Missed
        }
    }

    fn label(self, baseline: &str) -> String {
        match self {
            Verdict::Met => "met".into(),
            Verdict::WithinSpread => format!("met within {baseline}'s own spread"),
            Verdict::Missed => "**missed**".into(),
        }
    }
}

fn outcome(s: &Summary, m: &Shown) -> Outcome {
    match column(&m.column).value(s) {
        Some(v) if s.completed => Outcome::Completed(v),
        _ => Outcome::Lost,
    }
}

/// `min–max, k of n completed` over perturbed flights.
fn spread_cell(flights: &[&Summary], m: &Shown) -> String {
    let done: Vec<&Summary> = flights.iter().copied().filter(|s| s.completed).collect();
    let n = flights.len();
    let k = done.len();
    if k == 0 {
        return format!("lost, 0 of {n} completed");
    }
    let value = |s: &&Summary| column(&m.column).value(s).unwrap_or(f64::NAN);
    let lo = done
        .iter()
        .copied()
        .min_by(|a, b| value(a).total_cmp(&value(b)));
    let hi = done
        .iter()
        .copied()
        .max_by(|a, b| value(a).total_cmp(&value(b)));
    let (lo, hi) = (lo.expect("k > 0"), hi.expect("k > 0"));
    format!("{}–{}, {k} of {n} completed", cell(lo, m), cell(hi, m))
}

/// The flights of a `spread` table, in the order [`super::render`] flies them: the variants
/// baseline, candidate, then per perturbation the baseline and the candidate perturbed; each
/// variant scenario-major over the controllers.
pub(super) fn variants(exp: &Experiment) -> Vec<Vec<String>> {
    let candidate = exp.candidate.as_ref().expect("checked by parse");
    let base: Vec<String> = exp.set.clone();
    let cand: Vec<String> = base.iter().chain(&candidate.set).cloned().collect();
    let mut out = vec![base.clone(), cand.clone()];
    for p in &exp.perturbations {
        out.push(base.iter().chain([p]).cloned().collect());
        out.push(cand.iter().chain([p]).cloned().collect());
    }
    out
}

/// A row per controller × scenario: the baseline, the candidate, both perturbed (their spread),
/// how many of the baseline's perturbed flights miss the target against the baseline, and the
/// verdict; a count of the verdicts above the table.
pub(super) fn spread_table(
    exp: &Experiment,
    scenarios: &[Scenario],
    controllers: &[String],
    summaries: &[Summary],
) -> String {
    let m = &exp.metrics[0];
    let tol = exp.tolerance.expect("checked by parse");
    let cand = exp.candidate.as_ref().expect("checked by parse");
    let (b, c) = (
        exp.baseline.as_deref().unwrap_or("baseline"),
        cand.label.as_str(),
    );
    let label = m.label.as_deref().unwrap_or(&m.column);
    let per_variant = scenarios.len() * controllers.len();
    let at = |variant: usize, si: usize, ci: usize| {
        &summaries[variant * per_variant + si * controllers.len() + ci]
    };
    let n = exp.perturbations.len();
    let shown = |s: &Summary| if s.completed { cell(s, m) } else { lost(s) };
    let mut rows = String::new();
    let mut counts = [0usize; 3];
    for (ci, ctl) in controllers.iter().enumerate() {
        for (si, sc) in scenarios.iter().enumerate() {
            let base = at(0, si, ci);
            let candidate = at(1, si, ci);
            let pb: Vec<&Summary> = (0..n).map(|p| at(2 + 2 * p, si, ci)).collect();
            let pc: Vec<&Summary> = (0..n).map(|p| at(3 + 2 * p, si, ci)).collect();
            let perturbed: Vec<Outcome> = pb.iter().map(|s| outcome(s, m)).collect();
            let sensitive = perturbed
                .iter()
                .filter(|&&p| !tol.meets(p, outcome(base, m)))
                .count();
            let verdict = Verdict::of(&tol, outcome(candidate, m), outcome(base, m), &perturbed);
            counts[verdict as usize] += 1;
            rows.push_str(&format!(
                "| `{ctl}` | `{}` | {} | {} | {} | {} | {sensitive} of {n} | {} |\n",
                sc.name,
                shown(base),
                shown(candidate),
                spread_cell(&pb, m),
                spread_cell(&pc, m),
                verdict.label(b),
            ));
        }
    }
    let total = per_variant;
    let list: Vec<String> = exp.perturbations.iter().map(|p| format!("`{p}`")).collect();
    let mut t = format!(
        "The target: {c} completes wherever {b} does, with `{}` within {} % of {b}'s (or {} {label}, \
         whichever is larger). The perturbations, each flown on {b} and on {c}: {}.\n\n",
        m.column,
        tol.relative * 100.0,
        tol.absolute * m.scale,
        list.join(", "),
    );
    t.push_str(&format!(
        "Of {total} controller × scenario pairs: the target met as written on {}, met within \
         {b}'s own spread on {}, missed on {}.\n\n",
        counts[Verdict::Met as usize],
        counts[Verdict::WithinSpread as usize],
        counts[Verdict::Missed as usize],
    ));
    t.push_str(&format!(
        "| controller | scenario | {b}: {label} | {c}: {label} | {b} perturbed: {label} | \
         {c} perturbed: {label} | {b} perturbed off the target against {b} | verdict |\n"
    ));
    t.push_str("| --- | --- | --- | --- | --- | --- | --- | --- |\n");
    t.push_str(&rows);
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: Tolerance = Tolerance {
        relative: 0.05,
        absolute: 2e-4,
    };
    use Outcome::{Completed as C, Lost};

    #[test]
    fn the_target_as_written_is_five_percent_or_the_absolute_floor() {
        assert!(TOL.meets(C(0.1049), C(0.1)));
        assert!(!TOL.meets(C(0.1051), C(0.1)));
        assert!(!TOL.meets(C(0.0949), C(0.1)));
        // Below 4 mm the 0.2 mm floor is the larger.
        assert!(TOL.meets(C(0.0011), C(0.001)) && TOL.meets(C(0.0008), C(0.001)));
        assert!(!TOL.meets(C(0.00121), C(0.001)));
        // Completes wherever the baseline does; where the baseline is lost nothing is compared.
        assert!(!TOL.meets(Lost, C(0.1)));
        assert!(TOL.meets(Lost, Lost) && TOL.meets(C(5.0), Lost));
    }

    #[test]
    fn a_verdict_within_the_spread_needs_a_baseline_flight_with_the_same_outcome() {
        let spread = [C(0.25), Lost, C(0.27)];
        assert_eq!(Verdict::of(&TOL, C(0.1), C(0.1), &spread), Verdict::Met);
        // Lost where the baseline completes, and a perturbed baseline is lost too.
        assert_eq!(
            Verdict::of(&TOL, Lost, C(0.41), &spread),
            Verdict::WithinSpread
        );
        // Completed far from the baseline, near one perturbed flight.
        assert_eq!(
            Verdict::of(&TOL, C(0.26), C(0.41), &spread),
            Verdict::WithinSpread
        );
        // A lost perturbed flight does not excuse a completed candidate far from every
        // completed one.
        assert_eq!(
            Verdict::of(&TOL, C(0.35), C(0.41), &spread),
            Verdict::Missed
        );
        assert_eq!(
            Verdict::of(&TOL, Lost, C(0.41), &[C(0.41), C(0.4)]),
            Verdict::Missed
        );
    }
}
