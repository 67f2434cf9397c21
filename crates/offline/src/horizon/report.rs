//! What `evaluate --horizon` writes: `horizon.json` in the shape, the Markdown table
//! and the SVG figures (skill against lead with the baselines; coverage against lead).

use shipcast_core::plot::{Chart, Series, XAxis, charts};
use std::path::Path;

use super::*;

/// The per-DoF metric rows of `scores` as `horizon.json` holds them.
pub(super) fn rows(scores: &Scores, names: &[String], full: bool) -> serde_json::Value {
    let mut m = serde_json::Map::new();
    for (d, name) in names.iter().enumerate() {
        let col = |f: fn(&Acc) -> f64| -> Vec<f64> { scores[d].iter().map(f).collect() };
        let mut o = serde_json::Map::new();
        o.insert("skill".into(), serde_json::json!(col(Acc::skill)));
        o.insert("crps".into(), serde_json::json!(col(Acc::crps)));
        if full {
            o.insert(
                "correlation".into(),
                serde_json::json!(col(Acc::correlation)),
            );
            o.insert("rmse".into(), serde_json::json!(col(Acc::rmse)));
            o.insert(
                "within_1sigma".into(),
                serde_json::json!(col(Acc::within_1sigma)),
            );
            o.insert(
                "within_2sigma".into(),
                serde_json::json!(col(Acc::within_2sigma)),
            );
        }
        m.insert(name.clone(), o.into());
    }
    m.into()
}

/// `horizon.json` (the shape of issue 12, more keys beside it).
pub fn to_json(r: &HorizonReport) -> serde_json::Value {
    let mut baselines = serde_json::Map::new();
    baselines.insert(
        "persistence".into(),
        rows(&r.persistence, &r.dof_names, false),
    );
    // When the daemon runs the mean-motion frame its scores are the main ones.
    baselines.insert(
        "mean_motion_frame".into(),
        rows(
            r.mean_motion.as_ref().unwrap_or(&r.main),
            &r.dof_names,
            true,
        ),
    );
    if let Some(s) = &r.true_track {
        baselines.insert("true_track_frame".into(), rows(s, &r.dof_names, true));
    }
    if let Some(s) = &r.start_anchored {
        baselines.insert("start_anchored_frame".into(), rows(s, &r.dof_names, true));
    }
    serde_json::json!({
        "leads_s": r.leads_s(),
        "dofs": rows(&r.main, &r.dof_names, true),
        "baselines": baselines,
        "raw_sigma": rows(&r.raw, &r.dof_names, true),
        "dof_units": r.dof_units,
        "frame": r.frame,
        "rollout_masks": r.masks,
        "calibrated": r.calibrated,
        "calibration_frame": r.calibration_frame,
        "warmup_excluded_s": r.warmup_s,
        "members": r.members,
        "horizon_steps": r.horizon,
        "dt_s": r.dt,
        "voyages": r.voyages,
        "forecasts": r.forecasts,
        "live_verification": r.flags,
        "seconds": r.seconds,
    })
}

/// Leads (s) of the Markdown table.
pub const TABLE_LEADS_S: [f64; 7] = [0.0, 5.0, 10.0, 20.0, 30.0, 45.0, 60.0];

/// The Markdown table: per DoF, skill, ±2σ coverage (published; raw in brackets) and CRPS
/// against persistence's, at [`TABLE_LEADS_S`].
/// The live verification's flags in one line: the share of scored forecasts flagged (and by
/// which flag) and, with a `change` time, how long after it each voyage's first flag came.
pub fn flags_line(f: &super::FlagStats, change: Option<f64>) -> String {
    let pct = |n: u64| 100.0 * n as f64 / f.scored.max(1) as f64;
    let mut line = format!(
        "Live verification: {:.1} % of {} scored forecasts flagged (outside_envelope {:.1} %, live_skill_low {:.1} %; sigma_adapted {:.1} %)",
        pct(f.flagged),
        f.scored,
        pct(f.outside_envelope),
        pct(f.live_skill_low),
        pct(f.sigma_adapted)
    );
    if let Some(c) = change {
        let firsts: Vec<String> = f
            .first_flag_after(c)
            .iter()
            .map(|x| x.map_or("never".to_owned(), |s| format!("+{s:.1} s")))
            .collect();
        let before: usize = f
            .flagged_at
            .iter()
            .map(|v| v.iter().filter(|&&t| t < c).count())
            .sum();
        line.push_str(&format!(
            "; {before} flagged forecasts before the change at {c:.0} s; the first flag after it: {}",
            firsts.join(", ")
        ));
    }
    line.push('.');
    line
}

pub fn markdown(r: &HorizonReport) -> String {
    let steps: Vec<usize> = TABLE_LEADS_S
        .iter()
        .map(|l| (l / r.dt).round() as usize)
        .filter(|&h| h <= r.horizon)
        .collect();
    let mut md = format!(
        "{} voyages, {} forecasts, N = {}, H = {} ({:.0} s), first {:.0} s of each voyage (warm-up) not scored; frame {}, rollout masks {}; σ {}.\n\n",
        r.voyages,
        r.forecasts,
        r.members,
        r.horizon,
        r.horizon as f64 * r.dt,
        r.warmup_s,
        r.frame,
        r.masks,
        match &r.calibration_frame {
            Some(f) if *f == r.frame => "calibrated (raw MC dropout in brackets)".to_owned(),
            Some(f) => format!(
                "calibrated for the {f} frame, not this one: the forecasts say uncalibrated_sigma (raw MC dropout in brackets)"
            ),
            None => "raw MC dropout (no calibration)".to_owned(),
        }
    );
    if let Some(f) = &r.flags {
        md.push_str(&flags_line(f, None));
        md.push_str("\n\n");
    }
    md.push_str("| DoF | metric |");
    for &h in &steps {
        md.push_str(&format!(" {:.0} s |", h as f64 * r.dt));
    }
    md.push_str("\n| --- | --- |");
    md.push_str(&" ---: |".repeat(steps.len()));
    md.push('\n');
    for (d, name) in r.dof_names.iter().enumerate() {
        let mut line = |label: &str, f: &dyn Fn(usize) -> String| {
            md.push_str(&format!("| {name} | {label} |"));
            for &h in &steps {
                md.push_str(&format!(" {} |", f(h)));
            }
            md.push('\n');
        };
        line("skill", &|h| two_decimals(r.main[d][h].skill()));
        if let Some(t) = &r.mean_motion {
            line("skill, mean-motion frame", &|h| {
                two_decimals(t[d][h].skill())
            });
        }
        if let Some(t) = &r.true_track {
            line("skill, true-track frame", &|h| {
                two_decimals(t[d][h].skill())
            });
        }
        if let Some(t) = &r.start_anchored {
            line("skill, start-anchored frame", &|h| {
                two_decimals(t[d][h].skill())
            });
        }
        line("skill, persistence", &|h| {
            two_decimals(r.persistence[d][h].skill())
        });
        line("inside ±2σ", &|h| {
            if r.calibrated {
                format!(
                    "{:.0} % ({:.0} %)",
                    100.0 * r.main[d][h].within_2sigma(),
                    100.0 * r.raw[d][h].within_2sigma()
                )
            } else {
                format!("{:.0} %", 100.0 * r.main[d][h].within_2sigma())
            }
        });
        line("CRPS / persistence's", &|h| {
            format!(
                "{:.3} / {:.3}",
                r.main[d][h].crps(),
                r.persistence[d][h].crps()
            )
        });
    }
    md
}

/// Writes `horizon.json`, `horizon.md`, `skill.svg` (skill against lead, with the baselines)
/// and `coverage.svg` (share inside ±1σ and ±2σ against lead, published and raw) into `out`.
pub fn write(r: &HorizonReport, out: &Path) -> anyhow::Result<()> {
    use anyhow::Context;

    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let json = to_json(r);
    let p = out.join("horizon.json");
    std::fs::write(&p, serde_json::to_string_pretty(&json)? + "\n")
        .with_context(|| format!("writing {}", p.display()))?;
    let md = markdown(r);
    let p = out.join("horizon.md");
    std::fs::write(&p, &md).with_context(|| format!("writing {}", p.display()))?;
    let p = out.join("skill.svg");
    std::fs::write(&p, skill_svg(r)).with_context(|| format!("writing {}", p.display()))?;
    let p = out.join("coverage.svg");
    std::fs::write(&p, coverage_svg(r)).with_context(|| format!("writing {}", p.display()))?;
    Ok(())
}

/// One DoF's score `f` against lead from `s`; a skill below −1 is not drawn (it would squash
/// the rest of the chart).
fn column(s: &Scores, d: usize, f: fn(&Acc) -> f64) -> Vec<f64> {
    s[d].iter()
        .map(f)
        .map(|v| if v < -1.0 { f64::NAN } else { v })
        .collect()
}

/// `skill.svg`: skill against lead per DoF, the daemon's beside the baselines the report holds.
fn skill_svg(r: &HorizonReport) -> String {
    let leads = r.leads_s();
    let daemon = format!("daemon ({} frame)", r.frame.replace('_', "-"));
    let mut sources: Vec<(&str, &Scores, &str)> = vec![
        (&daemon, &r.main, "#1f77b4"),
        ("persistence", &r.persistence, "#7f7f7f"),
    ];
    if let Some(t) = &r.mean_motion {
        sources.push(("mean-motion frame", t, "#ff7f0e"));
    }
    if let Some(t) = &r.true_track {
        sources.push(("true future track as frame (bound)", t, "#2ca02c"));
    }
    if let Some(t) = &r.start_anchored {
        sources.push(("frame anchored at the start (before)", t, "#d62728"));
    }
    let skill: Vec<Vec<Vec<f64>>> = (0..FORECAST_DOFS)
        .map(|d| {
            sources
                .iter()
                .map(|(_, s, _)| column(s, d, Acc::skill))
                .collect()
        })
        .collect();
    let notes: Vec<String> = r.dof_names.clone();
    let list: Vec<Chart> = skill
        .iter()
        .zip(&notes)
        .map(|(ys, note)| Chart {
            ylabel: "skill 1 − MSE/var (-)",
            xlabel: "lead (s)",
            note,
            series: ys
                .iter()
                .zip(&sources)
                .map(|(y, (label, _, color))| Series {
                    label,
                    x: &leads,
                    y,
                    color,
                })
                .collect(),
            ..Chart::default()
        })
        .collect();
    let title = format!(
        "Forecast skill vs lead, {} voyages, {} forecasts, N = {}, warm-up {:.0} s excluded; skill < −1 not drawn",
        r.voyages, r.forecasts, r.members, r.warmup_s
    );
    charts(&title, XAxis::Shared, &list)
}

/// `coverage.svg`: the share inside ±1σ and ±2σ against lead per DoF, published and raw, with
/// the nominal shares.
fn coverage_svg(r: &HorizonReport) -> String {
    let leads = r.leads_s();
    let notes: Vec<String> = r.dof_names.clone();
    let nominal1 = vec![0.6827; leads.len()];
    let nominal2 = vec![0.9545; leads.len()];
    let cov: Vec<[Vec<f64>; 4]> = (0..FORECAST_DOFS)
        .map(|d| {
            [
                column(&r.main, d, Acc::within_2sigma),
                column(&r.main, d, Acc::within_1sigma),
                column(&r.raw, d, Acc::within_2sigma),
                column(&r.raw, d, Acc::within_1sigma),
            ]
        })
        .collect();
    let published = if r.calibrated {
        "calibrated"
    } else {
        "published (raw)"
    };
    let l2 = format!("±2σ, {published}");
    let l1 = format!("±1σ, {published}");
    let list: Vec<Chart> = cov
        .iter()
        .zip(&notes)
        .map(|(c, note)| {
            let mut series = vec![
                Series {
                    label: &l2,
                    x: &leads,
                    y: &c[0],
                    color: "#1f77b4",
                },
                Series {
                    label: &l1,
                    x: &leads,
                    y: &c[1],
                    color: "#17becf",
                },
            ];
            if r.calibrated {
                series.push(Series {
                    label: "±2σ, raw MC dropout",
                    x: &leads,
                    y: &c[2],
                    color: "#d62728",
                });
                series.push(Series {
                    label: "±1σ, raw MC dropout",
                    x: &leads,
                    y: &c[3],
                    color: "#ff9896",
                });
            }
            series.push(Series {
                label: "nominal 95.4 %",
                x: &leads,
                y: &nominal2,
                color: "black",
            });
            series.push(Series {
                label: "nominal 68.3 %",
                x: &leads,
                y: &nominal1,
                color: "#7f7f7f",
            });
            Chart {
                ylabel: "share inside (-)",
                xlabel: "lead (s)",
                note,
                series,
                ..Chart::default()
            }
        })
        .collect();
    let title = format!(
        "Reliability: share of the truth inside the forecast's ±1σ and ±2σ vs lead, {} forecasts",
        r.forecasts
    );
    charts(&title, XAxis::Shared, &list)
}
