//! The model's card (`card.md`, `card.json` in the fit's directory): what the model was trained
//! on and how, its training envelope, its error against the linear FIR baseline, its skill and
//! ±2σ coverage by lead through the daemon's own tick, the verdict against the targets, and
//! what each stage took.

use anyhow::{Context, Result};
use serde::Serialize;

use super::{Evaluated, FitPlan, Layout, Ledger, Stage, Voyages};

/// Median L2 ≤ this × the FIR's in every DoF.
pub const L2_TARGET: f64 = 0.8;
/// ±2σ holds the truth within this band (shares) at every lead up to [`COVERAGE_LEAD_S`].
pub const COVERAGE_TARGET: (f64, f64) = (0.88, 0.98);
pub const COVERAGE_LEAD_S: f64 = 60.0;
/// The leads of the card's skill columns (s).
pub const CARD_LEADS_S: [f64; 4] = [0.0, 10.0, 30.0, 60.0];

/// One DoF's line of the card.
#[derive(Debug, Clone, Serialize)]
pub struct DofCard {
    pub name: String,
    pub unit: String,
    /// Median L2 over the evaluation voyages, the model's and the FIR's.
    pub l2: f64,
    pub l2_fir: f64,
    /// The same once the daemon's warm-up is over.
    pub l2_after_warmup: Option<f64>,
    pub l2_fir_after_warmup: Option<f64>,
    /// Skill at [`CARD_LEADS_S`] (None where the truth does not move).
    pub skill: Vec<Option<f64>>,
    /// The least and the most share inside ±2σ over the leads to [`COVERAGE_LEAD_S`], with
    /// the leads (s) where they are.
    pub within_2sigma_least: (f64, f64),
    pub within_2sigma_most: (f64, f64),
}

impl DofCard {
    pub fn ratio(&self) -> f64 {
        self.l2 / self.l2_fir
    }
}

/// The card.
#[derive(Debug, Clone, Serialize)]
pub struct Card {
    pub model: String,
    pub command: String,
    pub made: String,
    pub voyages: serde_json::Value,
    pub recipe: String,
    pub training: serde_json::Value,
    pub envelope: Option<shipcast_core::model::envelope::Envelope>,
    pub evaluation_voyages: usize,
    pub members_paper: usize,
    pub members_tick: usize,
    pub dofs: Vec<DofCard>,
    /// Every DoF's median L2 ≤ [`L2_TARGET`] × the FIR's.
    pub l2_met: bool,
    /// Every DoF's ±2σ share within [`COVERAGE_TARGET`] at every lead to 60 s.
    pub coverage_met: bool,
    /// Wall seconds per stage (this run's, or the run that finished it) and in all.
    pub stage_seconds: Vec<(String, f64)>,
    pub total_seconds: f64,
}

/// Builds the card from the evaluation and writes `card.md` and `card.json`.
pub(crate) fn write(
    plan: &FitPlan,
    layout: &Layout,
    ledger: &Ledger,
    eval: &Evaluated,
) -> Result<Card> {
    let meta = shipcast_core::model::dir::load(&layout.model())?.meta;
    let dofs = dof_cards(eval)?;
    let l2_met = dofs.iter().all(|d| d.ratio() <= L2_TARGET);
    let coverage_met = dofs.iter().all(|d| {
        d.within_2sigma_least.0 >= COVERAGE_TARGET.0 && d.within_2sigma_most.0 <= COVERAGE_TARGET.1
    });
    let stage_seconds: Vec<(String, f64)> = Stage::ALL[..4]
        .iter()
        .map(|s| (s.as_str().to_owned(), ledger.seconds(*s)))
        .collect();
    let total: f64 = stage_seconds.iter().map(|(_, s)| s).sum();
    let source = match &plan.voyages {
        Voyages::Simulate { scenario, seed } => serde_json::json!({
            "scenario": scenario.config.name,
            "origin": scenario.origin.display().to_string(),
            "train_seed": seed, "evaluation_seed": seed + 1, "calibration_seed": seed + 2,
        }),
        Voyages::Recorded { dir, seed } => serde_json::json!({
            "recorded": dir.display().to_string(), "split_seed": seed,
        }),
    };
    let mut voyages = ledger
        .get(Stage::Voyages)
        .map(|r| r.detail.clone())
        .unwrap_or_default();
    if let serde_json::Value::Object(m) = &mut voyages {
        m.insert("source".into(), source);
        // The file names stay in fit.json.
        m.remove("files");
    }
    let card = Card {
        model: layout.model().display().to_string(),
        command: plan.command.clone(),
        made: shipcast_daemon::recorder::utc_stamp(std::time::SystemTime::now()),
        voyages,
        recipe: plan.recipe_origin.clone(),
        training: ledger
            .get(Stage::Train)
            .map(|r| r.detail.clone())
            .unwrap_or_default(),
        envelope: meta.envelope.clone(),
        evaluation_voyages: eval.voyages,
        members_paper: plan.ensemble.members,
        members_tick: plan.tick.members,
        dofs,
        l2_met,
        coverage_met,
        stage_seconds,
        total_seconds: total,
    };
    let json = layout.root.join("card.json");
    std::fs::write(&json, serde_json::to_string_pretty(&card)?)
        .with_context(|| format!("writing {}", json.display()))?;
    let md = layout.root.join("card.md");
    std::fs::write(&md, markdown(&card, &meta))
        .with_context(|| format!("writing {}", md.display()))?;
    Ok(card)
}

/// Each DoF's figures from the paper's report and the horizon report.
fn dof_cards(eval: &Evaluated) -> Result<Vec<DofCard>> {
    let h = &eval.horizon;
    let leads: Vec<f64> =
        serde_json::from_value(h["leads_s"].clone()).context("horizon.json leads_s")?;
    let series = |name: &str, key: &str| -> Vec<Option<f64>> {
        h["dofs"][name][key]
            .as_array()
            .map(|a| a.iter().map(|v| v.as_f64()).collect())
            .unwrap_or_default()
    };
    eval.l2
        .iter()
        .map(|m| {
            let skill_all = series(&m.dof, "skill");
            let cover = series(&m.dof, "within_2sigma");
            let at = |s: f64| leads.iter().position(|l| (l - s).abs() < 1e-9);
            let skill = CARD_LEADS_S
                .iter()
                .map(|&s| at(s).and_then(|i| skill_all.get(i).copied().flatten()))
                .collect();
            let within: Vec<(f64, f64)> = leads
                .iter()
                .zip(&cover)
                .filter(|(l, _)| **l <= COVERAGE_LEAD_S + 1e-9)
                .filter_map(|(l, c)| c.map(|c| (c, *l)))
                .collect();
            let least = within
                .iter()
                .copied()
                .fold((f64::INFINITY, 0.0), |a, b| if b.0 < a.0 { b } else { a });
            let most = within
                .iter()
                .copied()
                .fold(
                    (f64::NEG_INFINITY, 0.0),
                    |a, b| if b.0 > a.0 { b } else { a },
                );
            Ok(DofCard {
                name: m.dof.clone(),
                unit: m.unit.clone(),
                l2: m.model,
                l2_fir: m.fir,
                l2_after_warmup: m.model_after_warmup,
                l2_fir_after_warmup: m.fir_after_warmup,
                skill,
                within_2sigma_least: least,
                within_2sigma_most: most,
            })
        })
        .collect()
}

fn yes(b: bool) -> &'static str {
    if b { "**met**" } else { "**not met**" }
}

/// `card.md`.
fn markdown(c: &Card, meta: &shipcast_core::model::dir::ModelMeta) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(s, "# Model card: {}\n", c.model);
    let _ = writeln!(s, "Made by `{}` ({} UTC).\n", c.command, c.made);
    trained_on(&mut s, c, meta);
    results(&mut s, c);
    verdict(&mut s, c);
    s
}

/// The card's "Trained on": the voyages, the recipe, how training ended.
fn trained_on(s: &mut String, c: &Card, meta: &shipcast_core::model::dir::ModelMeta) {
    use std::fmt::Write;
    let _ = writeln!(s, "## Trained on\n");
    let v = &c.voyages;
    let src = &v["source"];
    let from = match src["scenario"].as_str() {
        Some(name) => format!(
            "simulated, scenario {name} ({}), seeds {} / {} / {}",
            src["origin"].as_str().unwrap_or(""),
            src["train_seed"],
            src["calibration_seed"],
            src["evaluation_seed"]
        ),
        None => format!(
            "recorded in {}, split by a shuffle with seed {} (fit.json names the files)",
            src["recorded"].as_str().unwrap_or(""),
            src["split_seed"]
        ),
    };
    let _ = writeln!(
        s,
        "- Voyages: {} training, {} calibration, {} evaluation; {from}",
        v["train"], v["calibration"], v["evaluation"]
    );
    let _ = writeln!(
        s,
        "- Recipe: {} — `{}`, {} probes, {} frame, outputs {}",
        c.recipe,
        meta.architecture.as_str(),
        meta.probes.len(),
        serde_json::to_value(meta.frame_mode)
            .ok()
            .and_then(|v| v.as_str().map(str::to_owned))
            .unwrap_or_default(),
        meta.dof_names.join(", ")
    );
    let t = &c.training;
    let _ = writeln!(
        s,
        "- Training: {} fit + {} validation voyages, {} epochs (best {}, validation loss {:.4}){}, {:.0} s of a {:.0} s limit",
        t["fit_voyages"],
        t["validation_voyages"],
        t["epochs_run"],
        t["best_epoch"],
        t["best_validation_loss"].as_f64().unwrap_or(f64::NAN),
        if t["stopped_early"].as_bool() == Some(true) {
            ", stopped early: the validation loss had flattened"
        } else if t["stopped_by_time"].as_bool() == Some(true) {
            ", stopped by the time limit"
        } else {
            ""
        },
        t["training_seconds"].as_f64().unwrap_or(f64::NAN),
        t["time_limit_s"].as_f64().unwrap_or(f64::NAN),
    );
    if let Some(w) = t["still_falling"].as_str() {
        let _ = writeln!(s, "- **Warning**: {w}");
    }
}

/// The envelope and the figures: L2 against the FIR, the forecast by lead.
fn results(s: &mut String, c: &Card) {
    use std::fmt::Write;
    if let Some(e) = &c.envelope {
        let _ = writeln!(
            s,
            "\n## Training envelope ({} voyages, {} windows of {} s)\n\n| quantity | min | max | unit |\n| --- | ---: | ---: | --- |",
            e.voyages, e.windows, e.window_s
        );
        for r in &e.ranges {
            let _ = writeln!(
                s,
                "| {} | {:.3} | {:.3} | {} |",
                r.name, r.min, r.max, r.unit
            );
        }
    }
    let _ = writeln!(
        s,
        "\n## Against the linear baseline ({} held-out voyages, median L2, {} MC-dropout members)\n\n| DoF | unit | L2 model | L2 FIR | model / FIR | after the warm-up |\n| --- | --- | ---: | ---: | ---: | ---: |",
        c.evaluation_voyages, c.members_paper
    );
    for d in &c.dofs {
        let after = match (d.l2_after_warmup, d.l2_fir_after_warmup) {
            (Some(a), Some(b)) => format!("{:.2}", a / b),
            _ => "–".into(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {:.4} | {:.4} | {:.2} | {after} |",
            d.name,
            d.unit,
            d.l2,
            d.l2_fir,
            d.ratio()
        );
    }
    let heads: Vec<String> = CARD_LEADS_S
        .iter()
        .map(|l| format!("skill +{l:.0} s"))
        .collect();
    let _ = writeln!(
        s,
        "\n## The forecast by lead (the daemon's tick, N = {}, calibrated σ)\n\n| DoF | {} | ±2σ least (lead) | ±2σ most (lead) |\n| --- |{} ---: | ---: |",
        c.members_tick,
        heads.join(" | "),
        " ---: |".repeat(heads.len())
    );
    for d in &c.dofs {
        let sk: Vec<String> = d
            .skill
            .iter()
            .map(|v| v.map_or("–".into(), |v| format!("{v:.2}")))
            .collect();
        let _ = writeln!(
            s,
            "| {} | {} | {:.1} % (+{:.1} s) | {:.1} % (+{:.1} s) |",
            d.name,
            sk.join(" | "),
            100.0 * d.within_2sigma_least.0,
            d.within_2sigma_least.1,
            100.0 * d.within_2sigma_most.0,
            d.within_2sigma_most.1
        );
    }
}

/// The verdict against the targets and each stage's time.
fn verdict(s: &mut String, c: &Card) {
    use std::fmt::Write;
    let worst = c.dofs.iter().max_by(|a, b| a.ratio().total_cmp(&b.ratio()));
    let _ = writeln!(s, "\n## Verdict\n");
    let _ = writeln!(
        s,
        "- Median L2 ≤ {L2_TARGET}× the FIR in every DoF: {}{}",
        yes(c.l2_met),
        worst.map_or(String::new(), |w| format!(
            " (the highest: {} {:.2})",
            w.name,
            w.ratio()
        ))
    );
    let _ = writeln!(
        s,
        "- ±2σ holds the truth {:.0}–{:.0} % at every lead 0–{COVERAGE_LEAD_S:.0} s: {}",
        100.0 * COVERAGE_TARGET.0,
        100.0 * COVERAGE_TARGET.1,
        yes(c.coverage_met)
    );
    let _ = writeln!(s, "\n## Time\n\n| stage | s |\n| --- | ---: |");
    for (name, secs) in &c.stage_seconds {
        let _ = writeln!(s, "| {name} | {secs:.0} |");
    }
    let _ = writeln!(s, "| all | {:.0} |", c.total_seconds);
    let _ = writeln!(
        s,
        "\nThe reports: `evaluation/` (the paper's metrics, `loss.svg`), `evaluation/horizon/` (skill and ±2σ by lead).",
    );
}
