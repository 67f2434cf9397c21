//! How honest the operability answers are: for each operation, each scored forecast and each
//! window start in its horizon, the predicted probability that every limit holds over the
//! window against whether it really held (the voyage's own motion at the point). Counted
//! across probability thresholds, so that precision (a predicted quiet window really was
//! quiet) and recall (a really quiet window was predicted) make a curve; beside them the
//! reactive rule without a forecast — "go when the last window was quiet" — and how far ahead
//! the forecast announces the windows it finds.
//!
//! The lead time gained ([`OperationScores::add_spells`]): for each real quiet spell (a
//! maximal run of window starts whose window really was quiet) starting at `S`, waiting for
//! the motions to settle — the reactive rule, go once the measured motion has stayed within
//! every limit for the window's length — first says go at `S + window`, and starts then. The
//! forecast announces the spell if a scored forecast, issued at `τ`, gives some start `s'` of
//! the spell's first window (`S ≤ s' ≤ S + window`, `τ ≤ s'`, the window at `s'` really quiet)
//! the required probability; the earliest such forecast counts (its earliest such `s'`). Then
//! the crew knows `S + window − τ` earlier than by waiting (the **lead time gained**), `s' − τ`
//! ahead of the promised start (the announcement lead), and the operation starts
//! `S + window − s'` earlier. A promise at `s' = S` itself (the spell announced at its very
//! start) is counted apart: with N members and a required 0.95 every member must hold, so the
//! promise tends to come a little after the spell really opens.

use serde::Serialize;

/// The thresholds of the curve (the operation's required probability is added).
pub const THRESHOLDS: [f64; 9] = [0.1, 0.25, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 1.0];

/// Counts at one threshold.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Counts {
    pub tp: u64,
    pub fp: u64,
    pub fn_: u64,
    pub tn: u64,
}

impl Counts {
    fn add(&mut self, predicted: bool, truth: bool) {
        match (predicted, truth) {
            (true, true) => self.tp += 1,
            (true, false) => self.fp += 1,
            (false, true) => self.fn_ += 1,
            (false, false) => self.tn += 1,
        }
    }

    /// TP / (TP + FP); `None` when nothing was predicted quiet.
    pub fn precision(&self) -> Option<f64> {
        let p = self.tp + self.fp;
        (p > 0).then(|| self.tp as f64 / p as f64)
    }

    /// TP / (TP + FN); `None` when nothing was quiet.
    pub fn recall(&self) -> Option<f64> {
        let p = self.tp + self.fn_;
        (p > 0).then(|| self.tp as f64 / p as f64)
    }
}

/// One operation's scores.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OperationScores {
    pub name: String,
    pub window_s: f64,
    pub probability_required: f64,
    pub thresholds: Vec<f64>,
    /// Every (forecast, window start) pair, per threshold.
    pub windows: Vec<Counts>,
    /// Go/no-go now (the window starting at the forecast's time), per threshold.
    pub go_now: Vec<Counts>,
    /// The reactive rule: go now when the window that just ended was quiet.
    pub reactive_go_now: Counts,
    /// The first predicted window of each forecast at the required probability: how many,
    /// how many really quiet, and the mean time from the forecast to their start (s).
    pub next_windows: u64,
    pub next_windows_quiet: u64,
    pub next_window_mean_lead_s: f64,
    /// Forecasts scored and the share of window starts that were really quiet.
    pub forecasts: u64,
    pub quiet_share: f64,
    /// Real quiet spells whose start a scored forecast could have announced (the start within
    /// the scored forecasts' reach); those it announced within their first window; those
    /// announced for their very first start.
    pub spells: u64,
    pub spells_announced: u64,
    pub spells_announced_at_start: u64,
    /// Over the announced spells: the announcement lead `s' − τ` (s), mean and median.
    pub announce_lead_mean_s: f64,
    pub announce_lead_median_s: f64,
    /// Over the announced spells: the lead time gained against the reactive rule,
    /// `S + window − τ` (s), mean and median.
    pub gain_mean_s: f64,
    pub gain_median_s: f64,
    /// Over the announced spells: how much earlier the operation starts than the reactive
    /// rule's, `S + window − s'` (s), mean.
    pub start_gain_mean_s: f64,
    quiet_pairs: u64,
    pairs: u64,
    lead_sum: f64,
    /// Per announced spell: `(s' − τ, S + window − τ, S + window − s')` (s).
    #[serde(skip)]
    announcements: Vec<[f64; 3]>,
}

impl OperationScores {
    pub fn new(name: &str, window_s: f64, probability_required: f64) -> Self {
        let mut thresholds: Vec<f64> = THRESHOLDS.to_vec();
        if !thresholds
            .iter()
            .any(|t| (t - probability_required).abs() < 1e-12)
        {
            thresholds.push(probability_required);
            thresholds.sort_by(f64::total_cmp);
        }
        let k = thresholds.len();
        OperationScores {
            name: name.into(),
            window_s,
            probability_required,
            thresholds,
            windows: vec![Counts::default(); k],
            go_now: vec![Counts::default(); k],
            reactive_go_now: Counts::default(),
            next_windows: 0,
            next_windows_quiet: 0,
            next_window_mean_lead_s: 0.0,
            forecasts: 0,
            quiet_share: 0.0,
            spells: 0,
            spells_announced: 0,
            spells_announced_at_start: 0,
            announce_lead_mean_s: 0.0,
            announce_lead_median_s: 0.0,
            gain_mean_s: 0.0,
            gain_median_s: 0.0,
            start_gain_mean_s: 0.0,
            quiet_pairs: 0,
            pairs: 0,
            lead_sum: 0.0,
            announcements: Vec::new(),
        }
    }

    /// One forecast: `predicted[s]` the predicted probability that the window starting at lead
    /// `s` is quiet, `truth[s]` whether it was, `past_quiet` whether the window that ended at
    /// the forecast's time was quiet (the reactive rule's input), `dt` the lead step (s).
    pub fn add(&mut self, predicted: &[f64], truth: &[bool], past_quiet: Option<bool>, dt: f64) {
        let n = predicted.len().min(truth.len());
        if n == 0 {
            return;
        }
        self.forecasts += 1;
        for (k, &th) in self.thresholds.iter().enumerate() {
            for s in 0..n {
                self.windows[k].add(predicted[s] >= th, truth[s]);
            }
            self.go_now[k].add(predicted[0] >= th, truth[0]);
        }
        if let Some(p) = past_quiet {
            self.reactive_go_now.add(p, truth[0]);
        }
        self.pairs += n as u64;
        self.quiet_pairs += truth[..n].iter().filter(|&&q| q).count() as u64;
        self.quiet_share = self.quiet_pairs as f64 / self.pairs as f64;
        if let Some(s) = predicted[..n]
            .iter()
            .position(|&p| p >= self.probability_required)
        {
            self.next_windows += 1;
            self.next_windows_quiet += truth[s] as u64;
            self.lead_sum += s as f64 * dt;
            self.next_window_mean_lead_s = self.lead_sum / self.next_windows as f64;
        }
    }

    /// One voyage's quiet spells: `truth[s]` whether the window starting at sample `s` was
    /// really quiet; `announced[s]` the sample of the first scored forecast (`≤ s`) whose
    /// probability for the window starting at `s` reached the required one; the spells counted
    /// start within `reach` (samples `reach.0..=reach.1`: from the first scored forecast to the
    /// last one's farthest window start), `dt` the sample step (s). See the module doc.
    pub fn add_spells(
        &mut self,
        truth: &[bool],
        announced: &[Option<usize>],
        reach: (usize, usize),
        dt: f64,
    ) {
        let w = (self.window_s / dt).round() as usize;
        let (from, to) = reach;
        for start in from..=to.min(truth.len().saturating_sub(1)) {
            let starts_spell = truth[start] && (start == 0 || !truth[start - 1]);
            if !starts_spell {
                continue;
            }
            self.spells += 1;
            // The earliest forecast promising a start of the spell's first window.
            let promise = (start..=start + w)
                .take_while(|&s| truth.get(s).copied().unwrap_or(false))
                .filter_map(|s| {
                    let tau = announced.get(s).copied().flatten()?;
                    (tau <= s).then_some((tau, s))
                })
                .min();
            if let Some((tau, s)) = promise {
                self.spells_announced += 1;
                self.spells_announced_at_start += (s == start) as u64;
                let go = (start + w) as f64;
                self.announcements.push([
                    (s - tau) as f64 * dt,
                    (go - tau as f64) * dt,
                    (go - s as f64) * dt,
                ]);
            }
        }
        if self.announcements.is_empty() {
            return;
        }
        let n = self.announcements.len() as f64;
        let column = |k: usize| -> Vec<f64> { self.announcements.iter().map(|a| a[k]).collect() };
        let (leads, gains, starts) = (column(0), column(1), column(2));
        self.announce_lead_mean_s = leads.iter().sum::<f64>() / n;
        self.announce_lead_median_s = crate::eval::metrics::quantile(&leads, 0.5);
        self.gain_mean_s = gains.iter().sum::<f64>() / n;
        self.gain_median_s = crate::eval::metrics::quantile(&gains, 0.5);
        self.start_gain_mean_s = starts.iter().sum::<f64>() / n;
    }

    /// The counts at the operation's required probability.
    pub fn at_required(&self) -> (&Counts, &Counts) {
        let k = self
            .thresholds
            .iter()
            .position(|t| (t - self.probability_required).abs() < 1e-12)
            .expect("the required probability is one of the thresholds");
        (&self.windows[k], &self.go_now[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_give_precision_and_recall_across_thresholds() {
        let mut s = OperationScores::new("op", 30.0, 0.95);
        assert!(s.thresholds.contains(&0.95) && s.thresholds.len() == THRESHOLDS.len());
        // Starts 0..4: predicted 1.0, 0.9, 0.5, 0.0; truth quiet, quiet, not, not.
        s.add(
            &[1.0, 0.9, 0.5, 0.0],
            &[true, true, false, false],
            Some(false),
            0.5,
        );
        let (w, g) = s.at_required();
        assert_eq!((w.tp, w.fp, w.fn_, w.tn), (1, 0, 1, 2));
        assert_eq!(w.precision(), Some(1.0));
        assert_eq!(w.recall(), Some(0.5));
        assert_eq!((g.tp, g.fn_), (1, 0));
        let k = s.thresholds.iter().position(|&t| t == 0.5).unwrap();
        assert_eq!(s.windows[k].precision(), Some(2.0 / 3.0));
        assert_eq!(s.windows[k].recall(), Some(1.0));
        assert_eq!(s.reactive_go_now.fn_, 1);
        assert_eq!((s.next_windows, s.next_windows_quiet), (1, 1));
        assert_eq!(s.next_window_mean_lead_s, 0.0);
        assert_eq!(s.quiet_share, 0.5);
        // Nothing predicted: no precision.
        let mut e = OperationScores::new("none", 30.0, 0.8);
        e.add(&[0.0, 0.0], &[false, true], None, 0.5);
        assert_eq!(e.at_required().0.precision(), None);
        assert_eq!(e.thresholds.len(), THRESHOLDS.len());
    }

    #[test]
    fn spells_are_announced_within_their_first_window_and_the_gain_counts_from_the_promise() {
        // dt 0.5 s, window 2 s = 4 samples.
        let mut s = OperationScores::new("op", 2.0, 0.9);
        // Quiet spells start at samples 3 (before the reach: not counted), 8, 15 and 24.
        let truth: Vec<bool> = (0..30)
            .map(|i| {
                (3..5).contains(&i) || (8..12).contains(&i) || (15..20).contains(&i) || i >= 24
            })
            .collect();
        let mut announced = vec![None; 30];
        announced[8] = Some(2); // at its start, six samples ahead
        announced[10] = Some(1); // a later start promised earlier: this forecast counts
        announced[17] = Some(16); // one sample ahead of a start inside the first window
        announced[15] = Some(16); // after its start: not a promise
        announced[29] = Some(20); // beyond the first window (24..=28): not this spell's
        s.add_spells(&truth, &announced, (5, 29), 0.5);
        assert_eq!(
            (s.spells, s.spells_announced, s.spells_announced_at_start),
            (3, 2, 0)
        );
        // Spell 8: tau 1, s' 10, go 12. Spell 15: tau 16, s' 17, go 19.
        assert_eq!(s.announce_lead_mean_s, (4.5 + 0.5) / 2.0);
        assert_eq!(s.gain_mean_s, (5.5 + 1.5) / 2.0);
        assert_eq!(s.start_gain_mean_s, (1.0 + 1.0) / 2.0);
        // A second voyage adds to the same tallies; a promise at the start is counted apart.
        s.add_spells(&[false, true, true], &[None, Some(1), None], (0, 2), 0.5);
        assert_eq!(
            (s.spells, s.spells_announced, s.spells_announced_at_start),
            (4, 3, 1)
        );
        assert_eq!(s.gain_median_s, 2.0, "gains 5.5, 1.5, 2.0");
    }
}
