//! The evaluation's SVG figures, drawn with [`shipcast_core::plot`]:
//! - one figure per ranking (best L2, worst L2, best L∞, worst L∞), as the paper shows them:
//!   one panel per DoF with *that DoF's* best or worst voyage, truth versus the ensemble mean
//!   with a shaded mean ± 5σ band, and the baseline's prediction as a third line when given;
//! - the PDFs of each DoF over all voyages (truth, model, baseline), one panel per DoF, on a
//!   linear and on a log-scale y (the tails).
//!
//! Angles are shown in degrees (units "rad" and "rad/s" become "deg" and "deg/s", densities
//! rescaled to 1/deg); other units as given. Computes nothing it does not draw.

use std::collections::BTreeMap;

use shipcast_core::plot::{Band, Chart, Series, XAxis, YScale, charts};

use super::metrics::{DofSummary, Ranked};
use super::pdf::DofPdf;
use super::{Dofs, VoyagePrediction};

/// Colours: truth, model, baseline.
const TRUTH: &str = "black";
const MODEL: &str = "steelblue";
const BASELINE: &str = "darkorange";

/// A ranking of voyages that gets a time-history figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ranking {
    BestL2,
    WorstL2,
    BestLinf,
    WorstLinf,
}

impl Ranking {
    pub const ALL: [Ranking; 4] = [
        Ranking::BestL2,
        Ranking::WorstL2,
        Ranking::BestLinf,
        Ranking::WorstLinf,
    ];

    /// File name of its figure.
    pub fn file_name(self) -> &'static str {
        match self {
            Ranking::BestL2 => "time_best_l2.svg",
            Ranking::WorstL2 => "time_worst_l2.svg",
            Ranking::BestLinf => "time_best_linf.svg",
            Ranking::WorstLinf => "time_worst_linf.svg",
        }
    }

    /// "best L2" etc.
    pub fn label(self) -> &'static str {
        match self {
            Ranking::BestL2 => "best L2",
            Ranking::WorstL2 => "worst L2",
            Ranking::BestLinf => "best L∞",
            Ranking::WorstLinf => "worst L∞",
        }
    }

    /// The voyage this ranking picks for a DoF.
    pub fn pick(self, s: &DofSummary) -> &Ranked {
        match self {
            Ranking::BestL2 => &s.best_l2,
            Ranking::WorstL2 => &s.worst_l2,
            Ranking::BestLinf => &s.best_linf,
            Ranking::WorstLinf => &s.worst_linf,
        }
    }
}

/// The factor and label that show a unit to a person (radians as degrees).
pub fn display_unit(unit: &str) -> (f64, String) {
    match unit {
        "rad" => (180.0 / std::f64::consts::PI, "deg".into()),
        "rad/s" => (180.0 / std::f64::consts::PI, "deg/s".into()),
        u => (1.0, u.to_owned()),
    }
}

/// A number with about 3 significant digits for captions.
pub fn short(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || !a.is_finite() {
        format!("{v}")
    } else if !(1e-3..1e4).contains(&a) {
        format!("{v:.2e}")
    } else {
        let digits = (2 - a.log10().floor() as i32).clamp(0, 6) as usize;
        format!("{v:.digits$}")
    }
}

/// The time-history figure of one ranking. `errors[i]` are (L2, L∞) per DoF of
/// `predictions[i]`; `baseline` maps voyage names to the baseline's predictions.
pub fn time_history(
    ranking: Ranking,
    predictions: &[VoyagePrediction],
    summaries: &[DofSummary],
    errors: &[(Vec<f64>, Vec<f64>)],
    baseline: Option<&BTreeMap<&str, &VoyagePrediction>>,
    dofs: &Dofs,
) -> String {
    let nd = dofs.len();
    struct Data {
        t: Vec<f64>,
        truth: Vec<f64>,
        mean: Vec<f64>,
        lo: Vec<f64>,
        hi: Vec<f64>,
        base: Option<Vec<f64>>,
        ylabel: String,
        note: String,
    }
    let mut data = Vec::with_capacity(nd);
    for (d, s) in summaries.iter().enumerate().take(nd) {
        let r = ranking.pick(s);
        let Some(p) = predictions.get(r.index) else {
            continue;
        };
        let (f, unit) = display_unit(&dofs.units[d]);
        let scale = |v: Vec<f64>| v.into_iter().map(|x| x * f).collect::<Vec<_>>();
        let mean = scale(p.mean_of(d, nd));
        let std = scale(p.std_of(d, nd));
        let (l2, linf) = errors
            .get(r.index)
            .map(|(a, b)| (a[d] * f, b[d] * f))
            .unwrap_or((f64::NAN, f64::NAN));
        data.push(Data {
            t: p.t.clone(),
            truth: scale(p.truth_of(d, nd)),
            lo: mean.iter().zip(&std).map(|(m, s)| m - 5.0 * s).collect(),
            hi: mean.iter().zip(&std).map(|(m, s)| m + 5.0 * s).collect(),
            mean,
            base: baseline
                .and_then(|b| b.get(p.name.as_str()))
                .map(|b| scale(b.mean_of(d, nd))),
            ylabel: format!("{} ({unit})", dofs.names[d]),
            note: format!(
                "{} {}: {} (L2 {} {unit}, L∞ {} {unit})",
                dofs.names[d],
                ranking.label(),
                p.name,
                short(l2),
                short(linf)
            ),
        });
    }
    let panels: Vec<Chart> = data
        .iter()
        .map(|x| {
            let mut series = vec![
                Series {
                    label: "truth",
                    x: &x.t,
                    y: &x.truth,
                    color: TRUTH,
                },
                Series {
                    label: "model mean",
                    x: &x.t,
                    y: &x.mean,
                    color: MODEL,
                },
            ];
            if let Some(b) = &x.base {
                series.push(Series {
                    label: "FIR baseline",
                    x: &x.t,
                    y: b,
                    color: BASELINE,
                });
            }
            Chart {
                ylabel: &x.ylabel,
                xlabel: "time (s)",
                note: &x.note,
                bands: vec![Band {
                    label: "mean ± 5σ",
                    x: &x.t,
                    lo: &x.lo,
                    hi: &x.hi,
                    color: MODEL,
                }],
                series,
                yscale: YScale::Linear,
                xscale: YScale::Linear,
            }
        })
        .collect();
    charts(
        &format!(
            "Time histories: {} voyage of each DoF, truth vs model mean ± 5σ",
            ranking.label()
        ),
        XAxis::Shared,
        &panels,
    )
}

/// The PDF figure, linear or log-scale y.
pub fn pdf_figure(pdfs: &[DofPdf], log: bool) -> String {
    struct Data {
        x: Vec<f64>,
        truth: Vec<f64>,
        model: Vec<f64>,
        base: Option<Vec<f64>>,
        xlabel: String,
        ylabel: String,
    }
    let data: Vec<Data> = pdfs
        .iter()
        .map(|p| {
            let (f, unit) = display_unit(&p.unit);
            let dens = |v: &[f64]| v.iter().map(|x| x / f).collect::<Vec<_>>();
            Data {
                x: p.centres.iter().map(|c| c * f).collect(),
                truth: dens(&p.truth),
                model: dens(&p.model),
                base: p.baseline.as_deref().map(dens),
                xlabel: format!("{} ({unit})", p.dof),
                ylabel: format!("PDF (1/{unit})"),
            }
        })
        .collect();
    let panels: Vec<Chart> = data
        .iter()
        .map(|x| {
            let mut series = vec![
                Series {
                    label: "truth",
                    x: &x.x,
                    y: &x.truth,
                    color: TRUTH,
                },
                Series {
                    label: "model mean",
                    x: &x.x,
                    y: &x.model,
                    color: MODEL,
                },
            ];
            if let Some(b) = &x.base {
                series.push(Series {
                    label: "FIR baseline",
                    x: &x.x,
                    y: b,
                    color: BASELINE,
                });
            }
            Chart {
                ylabel: &x.ylabel,
                xlabel: &x.xlabel,
                series,
                yscale: if log { YScale::Log10 } else { YScale::Linear },
                ..Chart::default()
            }
        })
        .collect();
    let title = if log {
        "PDFs over all voyages, log scale (tails): truth vs prediction"
    } else {
        "PDFs over all voyages: truth vs prediction"
    };
    charts(title, XAxis::PerPanel, &panels)
}

/// A radar sweep as seen from above ([`shipcast_core::waves::radar::Sweep::plan_view`] on `cell_m`
/// cells): the return (shadowed cells grey), and beside it, when the true sea is known (a
/// simulated voyage), its elevation at the same cells and ray times, so shadowing and the tilt
/// modulation can be seen against what they hide. The antenna is the dot at the centre.
pub fn scan_figure(
    sweep: &shipcast_core::waves::radar::Sweep,
    truth: Option<&shipcast_core::waves::WaveField>,
    cell_m: f64,
    title: &str,
) -> String {
    use shipcast_core::plot::{Map, Pixel, maps};
    use shipcast_core::waves::radar::ReturnKind;
    let view = sweep.plan_view(cell_m);
    let returned: Vec<Pixel> = view
        .cells
        .iter()
        .map(|c| match c {
            None => Pixel::Empty,
            Some(c) => c.value.map_or(Pixel::Masked, Pixel::Value),
        })
        .collect();
    let true_eta: Option<Vec<Pixel>> = truth.map(|f| {
        view.cells
            .iter()
            .map(|c| c.map_or(Pixel::Empty, |c| Pixel::Value(f.elevation(c.x, c.y, c.t))))
            .collect()
    });
    let (caption, unit) = match sweep.kind {
        ReturnKind::Elevation => ("radar return: elevation (shadowed grey)", "m"),
        ReturnKind::Tilt => ("radar return: tilt modulation (shadowed grey)", "-"),
    };
    let centre = sweep
        .rays
        .first()
        .map_or((0.0, 0.0), |r| (r.antenna[0], r.antenna[1]));
    let map = |caption, unit, pixels| Map {
        caption,
        unit,
        x0: view.x0,
        y0: view.y0,
        cell: view.cell_m,
        nx: view.n,
        ny: view.n,
        pixels,
        marks: std::slice::from_ref(&centre),
    };
    let mut panels = vec![map(caption, unit, &returned)];
    if let Some(t) = &true_eta {
        panels.push(map("true elevation at the same cells and times", "m", t));
    }
    maps(title, "earth x (m)", "earth y (m)", &panels)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radians_are_shown_in_degrees() {
        let (f, u) = display_unit("rad/s");
        assert!((f * std::f64::consts::PI - 180.0).abs() < 1e-12 && u == "deg/s");
        assert_eq!(display_unit("m").1, "m");
        assert_eq!(short(0.012345), "0.0123");
        assert_eq!(short(123.456), "123");
        assert_eq!(short(2.5e-5), "2.50e-5");
    }
}
