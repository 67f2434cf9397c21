//! The claims on hand-made entries whose verdicts are known: a matrix whose errors fall (or
//! rise) with runs and probes, an actual frame that halves (or barely changes) the error, a σ
//! that does (or does not) rank the voyages' errors, and the verdicts without the data a claim
//! needs.

use super::*;
use crate::eval::Dofs;
use crate::eval::metrics::{Coverage, Quantiles};
use crate::study::{DofErrors, ModelEntry, STUDY_VERSION};

const RUNS: [usize; 2] = [10, 20];
const PROBES: [usize; 2] = [1, 3];

fn config(probes: &[usize]) -> StudyConfig {
    let kmax = probes.last().copied().unwrap_or(1);
    toml::from_str(&format!(
        r#"
        description = "claims test"
        [data]
        validation_voyages = 3
        [matrix]
        runs = {RUNS:?}
        probes = {probes:?}
        compare_probes = [{kmax}]
        detail_runs = {RUNS:?}
        detail_probes = {kmax}
        [inputs]
        tp = 15.0
        [train]
        hidden = 4
        layers = 1
        epochs = 1
        batch_size = 4
        patience = 0
        [[scenario]]
        path = "course-keeping.toml"
        outputs = "course_keeping"
        "#
    ))
    .expect("study config")
}

fn quantiles(v: f64) -> Quantiles {
    Quantiles {
        q25: 0.8 * v,
        median: v,
        q75: 1.2 * v,
    }
}

/// One model's entry with the same median L2 `l2` and Spearman ρ `rho` in all six DoFs.
fn entry(frame: FrameMode, probes: usize, runs: usize, l2: f64, rho: f64) -> ModelEntry {
    let names = ["u", "v", "heave", "roll", "pitch", "yaw"];
    let errors = |v: f64| DofErrors {
        l2: quantiles(v),
        linf: quantiles(3.0 * v),
    };
    ModelEntry {
        study_version: STUDY_VERSION,
        key_hash: String::new(),
        scenario: "course-keeping".into(),
        frame,
        probes,
        runs,
        dir: String::new(),
        fit_voyages: runs,
        train_voyages: vec![],
        epochs_planned: 1,
        epochs_run: 1,
        best_epoch: 1,
        best_validation_loss: 1.0,
        stopped_early: false,
        train_seconds: 0.0,
        eval_seconds: 0.0,
        validation_voyages: 3,
        dofs: Dofs {
            names: names.iter().map(|s| s.to_string()).collect(),
            units: vec!["-".into(); 6],
        },
        lstm: vec![errors(l2); 6],
        fir: vec![errors(2.0 * l2); 6],
        coverage: names
            .iter()
            .map(|n| Coverage {
                dof: n.to_string(),
                unit: "-".into(),
                within_2sigma: 0.95,
                within_5sigma: 1.0,
                mean_sigma: l2,
                samples: 100,
            })
            .collect(),
        truth_std: vec![1.0; 6],
        sigma_l2_spearman: vec![Some(rho); 6],
        sigma_worst_over_median: vec![Some(1.5); 6],
        pdf_tv: vec![0.1; 6],
        fir_pdf_tv: vec![0.2; 6],
        tail_ratio: vec![1.0; 6],
        fir_tail_ratio: vec![1.0; 6],
    }
}

/// The main matrix with `l2(runs, probes)`, and the actual frame at the largest probe count
/// with the estimated frame's L2 divided by `frame_gain` (none when 0).
fn matrix(l2: impl Fn(usize, usize) -> f64, frame_gain: f64, rho: f64) -> Vec<ModelEntry> {
    let mut out = vec![];
    for &n in &RUNS {
        for &k in &PROBES {
            out.push(entry(FrameMode::Estimated, k, n, l2(n, k), rho));
        }
        if frame_gain > 0.0 {
            let k = PROBES[1];
            out.push(entry(FrameMode::Actual, k, n, l2(n, k) / frame_gain, rho));
        }
    }
    out
}

fn verdicts(entries: &[ModelEntry], probes: &[usize]) -> Vec<Claim> {
    let view = View {
        name: "course-keeping".into(),
        entries: entries.iter().collect(),
    };
    claims(&config(probes), &[view])
}

fn verdict(claims: &[Claim], starts: &str) -> Verdict {
    claims
        .iter()
        .find(|c| c.claim.starts_with(starts))
        .unwrap_or_else(|| panic!("no claim {starts:?}"))
        .verdict
}

#[test]
fn errors_that_fall_with_runs_and_probes_hold_and_rising_ones_do_not() {
    let falling = verdicts(&matrix(|n, k| 1.0 / (n * k) as f64, 2.0, 0.8), &PROBES);
    assert_eq!(
        verdict(&falling, "Error falls as probes"),
        Verdict::Holds,
        "{falling:#?}"
    );
    let rising = verdicts(&matrix(|n, k| (n * k) as f64, 2.0, 0.8), &PROBES);
    assert_eq!(
        verdict(&rising, "Error falls as probes"),
        Verdict::DoesNotHold
    );
    // Falling with runs but rising with probes: the claim needs both.
    let mixed = verdicts(&matrix(|n, k| k as f64 / n as f64, 2.0, 0.8), &PROBES);
    assert_eq!(
        verdict(&mixed, "Error falls as probes"),
        Verdict::DoesNotHold
    );
}

#[test]
fn the_actual_frame_halving_the_error_holds_and_a_small_gain_does_not() {
    let l2 = |n: usize, k: usize| 1.0 / (n * k) as f64;
    let half = verdicts(&matrix(l2, 2.0, 0.8), &PROBES);
    assert_eq!(
        verdict(&half, "With the actual frame the error is roughly half"),
        Verdict::Holds
    );
    let small = verdicts(&matrix(l2, 1.1, 0.8), &PROBES);
    assert_eq!(
        verdict(&small, "With the actual frame the error is roughly half"),
        Verdict::DoesNotHold
    );
    let none = verdicts(&matrix(l2, 0.0, 0.8), &PROBES);
    let c = none
        .iter()
        .find(|c| c.claim.starts_with("With the actual frame"))
        .expect("claim");
    assert_eq!(c.verdict, Verdict::CannotTell);
    assert_eq!(c.evidence, "needs the comparison frame");
}

#[test]
fn a_sigma_that_ranks_the_errors_holds_and_one_that_does_not_fails() {
    let l2 = |n: usize, k: usize| 1.0 / (n * k) as f64;
    let ranks = verdicts(&matrix(l2, 2.0, 0.8), &PROBES);
    assert_eq!(
        verdict(&ranks, "The uncertainty is larger where"),
        Verdict::Holds
    );
    let blind = verdicts(&matrix(l2, 2.0, 0.0), &PROBES);
    assert_eq!(
        verdict(&blind, "The uncertainty is larger where"),
        Verdict::DoesNotHold
    );
}

#[test]
fn claims_without_their_data_cannot_tell() {
    let got = verdicts(&matrix(|n, k| 1.0 / (n * k) as f64, 2.0, 0.8), &PROBES);
    let c = got
        .iter()
        .find(|c| c.claim.starts_with("9 → 27 probes"))
        .expect("claim");
    assert_eq!(c.verdict, Verdict::CannotTell);
    assert_eq!(c.evidence, "needs the probe counts 1, 3, 9 and 27");
    // No turning-circle scenario: its comparisons cannot tell either.
    assert_eq!(
        verdict(&got, "Turning circles are harder"),
        Verdict::CannotTell
    );
}
