//! [`evaluate`]: the whole evaluation of a model's predictions (and optionally the baseline's)
//! on a set of voyages, written as `report.json` plus the SVG figures into one directory, and
//! returned as a [`Report`] whose [`Report::summary_table`] goes into notes and the CLI.
//!
//! Files written into `out_dir` (created if missing): `report.json`, [`Ranking::file_name`] of
//! each ranking (`time_best_l2.svg`, `time_worst_l2.svg`, `time_best_linf.svg`,
//! `time_worst_linf.svg`), `pdf.svg` and `pdf_log.svg`. Numbers in `report.json` are in the
//! units of [`Dofs`] (SI); the table and figures show angles in degrees.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use super::metrics::{
    Coverage, DofSummary, QUANTILE_DEFINITION, Quantiles, VoyageErrors, coverage, summarise,
    voyage_errors,
};
use super::pdf::{self, DofPdf};
use super::plots::{self, Ranking, display_unit, short};
use super::{Dofs, EvalError, VoyagePrediction, validate_all};

/// Version of the `report.json` layout.
pub const REPORT_VERSION: u32 = 1;

/// The errors of one predictor (the model or the baseline) on every voyage.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// Per voyage, in the order of the model's predictions.
    pub voyages: Vec<VoyageErrors>,
    /// Per DoF: quantiles and best/worst voyages.
    pub summary: Vec<DofSummary>,
}

/// Everything [`evaluate`] computed; serialised as `report.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    pub format_version: u32,
    /// Number of voyages evaluated.
    pub voyages: usize,
    pub dofs: Dofs,
    /// How the 25 %, 50 % and 75 % quantiles are defined.
    pub quantile_definition: String,
    /// Definitions of the metrics, for a reader of the JSON.
    pub metric_definitions: BTreeMap<String, String>,
    pub model: Evaluation,
    pub baseline: Option<Evaluation>,
    /// The model's uncertainty quality per DoF.
    pub coverage: Vec<Coverage>,
    /// Histogram densities per DoF ([`pdf::PDF_BINS`] bins).
    pub pdfs: Vec<DofPdf>,
    /// Names of the figures written beside `report.json`.
    pub figures: Vec<String>,
    /// The warm-up (s) excluded from `l2_after_warmup`, when it was computed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub warmup_excluded_s: Option<f64>,
}

fn definitions() -> BTreeMap<String, String> {
    [
        (
            "l2",
            "sqrt((1/T) Σ_t (y_t − ŷ_t)²) per voyage per DoF, ŷ the ensemble mean",
        ),
        ("linf", "max_t |y_t − ŷ_t| per voyage per DoF"),
        (
            "l2_after_warmup",
            "l2 over the steps with t ≥ t_0 + warmup_excluded_s (the LSTM's zero start forgotten)",
        ),
        (
            "best/worst",
            "smallest/largest error over voyages, ties to the earlier voyage",
        ),
        (
            "within_2sigma/within_5sigma",
            "fraction of all samples of all voyages with |y − ŷ| ≤ 2σ (5σ), inclusive",
        ),
        ("mean_sigma", "mean of σ over all samples of all voyages"),
        (
            "pdfs",
            "histogram densities on equal bins spanning all curves of the DoF",
        ),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_owned(), v.to_owned()))
    .collect()
}

/// Errors and summary of one set of predictions.
fn evaluation<'a>(
    predictions: impl Iterator<Item = &'a VoyagePrediction>,
    dofs: &Dofs,
    warmup_s: Option<f64>,
) -> Result<Evaluation, EvalError> {
    let voyages: Vec<VoyageErrors> = predictions
        .map(|p| voyage_errors(p, dofs.len(), warmup_s))
        .collect();
    let summary = summarise(&voyages, dofs)?;
    Ok(Evaluation { voyages, summary })
}

/// The baseline's predictions in the order of the model's, checked to be the same voyages
/// (names, steps, truth within 1e-5 relative: a baseline built from f32 data still matches).
fn align<'a>(
    model: &[VoyagePrediction],
    baseline: &'a [VoyagePrediction],
    dofs: &Dofs,
) -> Result<Vec<&'a VoyagePrediction>, EvalError> {
    validate_all(baseline, dofs).map_err(|e| EvalError::Baseline(e.to_string()))?;
    if baseline.len() != model.len() {
        return Err(EvalError::Baseline(format!(
            "{} voyages, but the model has {}",
            baseline.len(),
            model.len()
        )));
    }
    let by_name: BTreeMap<&str, &VoyagePrediction> =
        baseline.iter().map(|b| (b.name.as_str(), b)).collect();
    let nd = dofs.len();
    model
        .iter()
        .map(|m| {
            let b = by_name.get(m.name.as_str()).copied().ok_or_else(|| {
                EvalError::Baseline(format!("no prediction for voyage {}", m.name))
            })?;
            if b.steps() != m.steps() {
                return Err(EvalError::Baseline(format!(
                    "voyage {}: {} steps, the model's has {}",
                    m.name,
                    b.steps(),
                    m.steps()
                )));
            }
            if let Some(i) = (0..b.truth.len())
                .find(|&i| (b.truth[i] - m.truth[i]).abs() > 1e-5 * (1.0 + m.truth[i].abs()))
            {
                return Err(EvalError::Baseline(format!(
                    "voyage {}: DoF {}: truth differs from the model's at step {} ({} vs {})",
                    m.name,
                    dofs.names[i % nd],
                    i / nd,
                    b.truth[i],
                    m.truth[i]
                )));
            }
            Ok(b)
        })
        .collect()
}

fn write(path: &Path, contents: &str) -> Result<(), EvalError> {
    std::fs::write(path, contents).map_err(|source| EvalError::Io {
        path: path.to_owned(),
        source,
    })
}

/// Evaluates `predictions` (and the `baseline`'s, same voyages in any order) against their
/// truth, writes `report.json` and the figures into `out_dir`, and returns the report.
/// Refuses invalid or inconsistent input before writing anything.
pub fn evaluate(
    predictions: &[VoyagePrediction],
    dofs: &Dofs,
    baseline: Option<&[VoyagePrediction]>,
    out_dir: &Path,
) -> Result<Report, EvalError> {
    evaluate_with_warmup(predictions, dofs, baseline, out_dir, None)
}

/// [`evaluate`], and with `warmup_s` also the L2 of the steps after each voyage's first
/// `warmup_s` seconds (`l2_after_warmup`), beside the paper's L2 over the whole voyage.
pub fn evaluate_with_warmup(
    predictions: &[VoyagePrediction],
    dofs: &Dofs,
    baseline: Option<&[VoyagePrediction]>,
    out_dir: &Path,
    warmup_s: Option<f64>,
) -> Result<Report, EvalError> {
    validate_all(predictions, dofs)?;
    let aligned = baseline.map(|b| align(predictions, b, dofs)).transpose()?;
    let model = evaluation(predictions.iter(), dofs, warmup_s)?;
    let base_eval = aligned
        .as_ref()
        .map(|b| evaluation(b.iter().copied(), dofs, warmup_s))
        .transpose()?;
    let cov = coverage(predictions, dofs);
    let pdfs = pdf::pdfs(predictions, baseline, dofs);

    std::fs::create_dir_all(out_dir).map_err(|source| EvalError::Io {
        path: out_dir.to_owned(),
        source,
    })?;
    let errors: Vec<(Vec<f64>, Vec<f64>)> = model
        .voyages
        .iter()
        .map(|e| (e.l2.clone(), e.linf.clone()))
        .collect();
    let base_map: Option<BTreeMap<&str, &VoyagePrediction>> = aligned
        .as_ref()
        .map(|b| b.iter().map(|p| (p.name.as_str(), *p)).collect());
    let mut figures = Vec::new();
    for r in Ranking::ALL {
        let svg = plots::time_history(
            r,
            predictions,
            &model.summary,
            &errors,
            base_map.as_ref(),
            dofs,
        );
        write(&out_dir.join(r.file_name()), &svg)?;
        figures.push(r.file_name().to_owned());
    }
    for (name, log) in [("pdf.svg", false), ("pdf_log.svg", true)] {
        write(&out_dir.join(name), &plots::pdf_figure(&pdfs, log))?;
        figures.push(name.to_owned());
    }
    let report = Report {
        format_version: REPORT_VERSION,
        voyages: predictions.len(),
        dofs: dofs.clone(),
        quantile_definition: QUANTILE_DEFINITION.to_owned(),
        metric_definitions: definitions(),
        model,
        baseline: base_eval,
        coverage: cov,
        pdfs,
        figures,
        warmup_excluded_s: warmup_s,
    };
    let json = serde_json::to_string_pretty(&report)?;
    write(&out_dir.join("report.json"), &json)?;
    Ok(report)
}

impl Report {
    /// A Markdown table per DoF: median L2 and L∞ with [25 %, 75 %] for the model and the
    /// baseline, and the model's ±2σ/±5σ coverage and mean σ (angles in degrees).
    pub fn summary_table(&self) -> String {
        let q = |x: &Quantiles, f: f64| {
            format!(
                "{} [{}, {}]",
                short(x.median * f),
                short(x.q25 * f),
                short(x.q75 * f)
            )
        };
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{} voyages; median [25 %, 75 %] over voyages ({QUANTILE_DEFINITION}).\n",
            self.voyages
        );
        let after = self.warmup_excluded_s.filter(|_| {
            self.model
                .summary
                .iter()
                .all(|m| m.l2_after_warmup.is_some())
        });
        let (head, rule) = match after {
            Some(w) => (
                format!(
                    " L2 model, first {w:.0} s excluded | L2 baseline, first {w:.0} s excluded |"
                ),
                " --- | --- |",
            ),
            None => (String::new(), ""),
        };
        let _ = writeln!(
            s,
            "| DoF | unit | L2 model | L2 baseline |{head} L∞ model | L∞ baseline | ≤ 2σ | ≤ 5σ | mean σ |"
        );
        let _ = writeln!(
            s,
            "| --- | --- | --- | --- |{rule} --- | --- | --- | --- | --- |"
        );
        for (d, m) in self.model.summary.iter().enumerate() {
            let (f, unit) = display_unit(&m.unit);
            let b = self.baseline.as_ref().and_then(|b| b.summary.get(d));
            let bl2 = b.map_or("–".to_owned(), |b| q(&b.l2, f));
            let blinf = b.map_or("–".to_owned(), |b| q(&b.linf, f));
            let (c2, c5, ms) = self.coverage.get(d).map_or(
                ("–".to_owned(), "–".to_owned(), "–".to_owned()),
                |c| {
                    (
                        format!("{:.1} %", 100.0 * c.within_2sigma),
                        format!("{:.1} %", 100.0 * c.within_5sigma),
                        short(c.mean_sigma * f),
                    )
                },
            );
            let warm = match (after, &m.l2_after_warmup) {
                (Some(_), Some(a)) => format!(
                    " {} | {} |",
                    q(a, f),
                    b.and_then(|b| b.l2_after_warmup.as_ref())
                        .map_or("–".to_owned(), |x| q(x, f))
                ),
                _ => String::new(),
            };
            let _ = writeln!(
                s,
                "| {} | {unit} | {} | {bl2} |{warm} {} | {blinf} | {c2} | {c5} | {ms} |",
                m.dof,
                q(&m.l2, f),
                q(&m.linf, f),
            );
        }
        s
    }

    /// Median L2 per DoF of the model (units of [`Dofs`]), the number a study compares.
    pub fn median_l2(&self) -> Vec<f64> {
        self.model.summary.iter().map(|s| s.l2.median).collect()
    }
}

/// The training's loss curve from a model's training record (`model.json` `training.history`:
/// `train_loss` and `val_loss` per `epoch`) as an SVG, log-scale loss; `None` when the record
/// has no history. The file `loss.svg` of an evaluation folder.
pub fn loss_curve(training: &serde_json::Value) -> Option<String> {
    use shipcast_core::plot::{Chart, Series, XAxis, YScale, charts};
    let history = training.get("history")?.as_array()?;
    let field = |e: &serde_json::Value, k: &str| e.get(k).and_then(|v| v.as_f64());
    let epochs: Vec<f64> = history.iter().filter_map(|e| field(e, "epoch")).collect();
    if epochs.is_empty() || epochs.len() != history.len() {
        return None;
    }
    let col = |k: &str| -> Vec<f64> {
        history
            .iter()
            .map(|e| field(e, k).unwrap_or(f64::NAN))
            .collect()
    };
    let (train, val, lr) = (col("train_loss"), col("val_loss"), col("learning_rate"));
    let best = training.get("best_epoch").and_then(|v| v.as_u64());
    let note = best.map_or(String::new(), |b| format!("best epoch {b}"));
    let mut loss = Chart {
        ylabel: "MSE (standardised)",
        xlabel: "epoch",
        note: &note,
        series: vec![
            Series {
                label: "training (dropout on)",
                x: &epochs,
                y: &train,
                color: "#1f77b4",
            },
            Series {
                label: "validation",
                x: &epochs,
                y: &val,
                color: "#d62728",
            },
        ],
        yscale: YScale::Log10,
        ..Chart::default()
    };
    if val.iter().all(|v| !v.is_finite()) {
        loss.series.pop();
    }
    let mut panels = vec![loss];
    if lr.iter().any(|v| v.is_finite() && *v > 0.0) {
        panels.push(Chart {
            ylabel: "learning rate",
            xlabel: "epoch",
            series: vec![Series {
                label: "",
                x: &epochs,
                y: &lr,
                color: "#555",
            }],
            yscale: YScale::Log10,
            ..Chart::default()
        });
    }
    Some(charts("Training loss by epoch", XAxis::Shared, &panels))
}

/// For a study: the median L2 per DoF of predictions without writing anything.
pub fn median_l2(predictions: &[VoyagePrediction], dofs: &Dofs) -> Result<Vec<f64>, EvalError> {
    validate_all(predictions, dofs)?;
    Ok(evaluation(predictions.iter(), dofs, None)?
        .summary
        .iter()
        .map(|s| s.l2.median)
        .collect())
}

#[cfg(test)]
mod tests {
    #[test]
    fn loss_curve_draws_both_losses_and_the_rate() {
        let t = serde_json::json!({
            "best_epoch": 2,
            "history": [
                {"epoch": 1, "train_loss": 0.5, "val_loss": 0.4, "learning_rate": 1e-3},
                {"epoch": 2, "train_loss": 0.2, "val_loss": 0.1, "learning_rate": 1e-3},
                {"epoch": 3, "train_loss": 0.1, "val_loss": 0.15, "learning_rate": 5e-4},
            ]
        });
        let svg = super::loss_curve(&t).unwrap();
        assert_eq!(svg.matches("<polyline").count(), 3, "{svg}");
        assert!(svg.contains("validation") && svg.contains("best epoch 2"));
        assert!(super::loss_curve(&serde_json::json!({"epochs": 3})).is_none());
    }
}
