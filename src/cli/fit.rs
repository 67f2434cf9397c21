//! `shipcast fit`: parses, builds the plan, runs [`crate::fit::run`] with a progress display
//! (a bar per training on a terminal, log lines otherwise), prints the card's verdict.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::ProgressBar;

use crate::fit::{FitPlan, Observer, Sizes, Stage, Voyages};
use crate::train::fit::EpochReport;

#[derive(Debug, Args)]
pub struct FitArgs {
    /// Scenario file (TOML) to simulate the voyages from [default: the built-in course-keeping].
    #[arg(long, conflicts_with_all = ["builtin", "voyages"])]
    pub scenario: Option<PathBuf>,
    /// A built-in scenario: course-keeping, turning-circle.
    #[arg(long, conflicts_with = "voyages")]
    pub builtin: Option<String>,
    /// Recorded voyages (a directory of .mcap) instead of simulated ones: split into
    /// training, calibration and evaluation sets (75 / 15 / 10 %) by a seeded shuffle.
    #[arg(long)]
    pub voyages: Option<PathBuf>,
    /// The fit's directory: voyages/, model/ (the model), evaluation/, card.md, fit.json.
    /// Rerun with the same --out to continue: finished stages are skipped.
    #[arg(long)]
    pub out: PathBuf,
    /// Time budget of the whole fit (minutes). It sets the sets' sizes (up to 20 min: 64
    /// training, 12 calibration, 12 evaluation voyages; up to 60: 96/16/16; beyond: the
    /// bundled models' 128/24/20) and training gets what the other stages leave of it.
    #[arg(long, default_value_t = 15.0)]
    pub minutes: f64,
    /// Seed of the simulated training set (evaluation seed + 1, calibration seed + 2), or of
    /// the recorded voyages' split.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Training voyages to simulate [default: from --minutes].
    #[arg(long)]
    pub train_runs: Option<usize>,
    /// Calibration voyages to simulate [default: from --minutes].
    #[arg(long)]
    pub calibration_runs: Option<usize>,
    /// Evaluation voyages to simulate [default: from --minutes].
    #[arg(long)]
    pub evaluation_runs: Option<usize>,
    /// Length of each simulated voyage (s) [default: the scenario's].
    #[arg(long)]
    pub duration: Option<f64>,
    /// Training recipe (TOML, as `shipcast train --config`) [default: the bundled model's for
    /// the scenario, config/train/*-hybrid.toml, compiled in].
    #[arg(long)]
    pub recipe: Option<PathBuf>,
    /// MC-dropout members of the calibration and the horizon evaluation [default: the
    /// daemon's 16].
    #[arg(long)]
    pub members: Option<usize>,
    /// Horizon (steps of the model's dt) [default: the daemon's 120].
    #[arg(long)]
    pub horizon_steps: Option<usize>,
    /// Data time not scored at each voyage's start, also the tick's warm-up (s) [default:
    /// the daemon's 90].
    #[arg(long)]
    pub warmup_s: Option<f64>,
    /// Score every this many ticks in the calibration and the evaluation [default: 6, every
    /// 3 s: forecasts 2 s apart err together, and the time goes to training instead].
    #[arg(long)]
    pub score_every: Option<usize>,
    /// Skip simulated runs that capsize (a hard turn in SS7) instead of failing.
    #[arg(long)]
    pub skip_diverged: bool,
}

impl FitArgs {
    fn plan(&self) -> Result<FitPlan> {
        if !(self.minutes.is_finite() && self.minutes > 0.0) {
            bail!("--minutes {}: must be a positive number", self.minutes);
        }
        let voyages = match &self.voyages {
            Some(dir) => Voyages::Recorded {
                dir: dir.clone(),
                seed: self.seed,
            },
            None => {
                let mut scenario =
                    super::load_scenario(self.scenario.as_deref(), self.builtin.as_deref())?;
                if let Some(d) = self.duration {
                    if !(d.is_finite() && d > 0.0) {
                        bail!("--duration {d}: must be a positive number of seconds");
                    }
                    scenario.config.duration = d;
                }
                Voyages::Simulate {
                    scenario: Box::new(scenario),
                    seed: self.seed,
                }
            }
        };
        let by_budget = Sizes::for_minutes(self.minutes);
        let sizes = Sizes {
            train: self.train_runs.unwrap_or(by_budget.train),
            calibration: self.calibration_runs.unwrap_or(by_budget.calibration),
            evaluation: self.evaluation_runs.unwrap_or(by_budget.evaluation),
        };
        if sizes.train < 2 || sizes.calibration == 0 || sizes.evaluation == 0 {
            bail!(
                "--train-runs {} --calibration-runs {} --evaluation-runs {}: need at least 2 training voyages and one of each other",
                sizes.train,
                sizes.calibration,
                sizes.evaluation
            );
        }
        let scenario_name = match &voyages {
            Voyages::Simulate { scenario, .. } => scenario.config.name.clone(),
            Voyages::Recorded { dir, .. } => first_scenario(dir)?,
        };
        let (recipe, recipe_origin) = match &self.recipe {
            Some(p) => (
                crate::workflow::TrainFile::load(p)?,
                p.display().to_string(),
            ),
            None => {
                let (f, name) = FitPlan::bundled_recipe(&scenario_name);
                (f, name.to_owned())
            }
        };
        let d = crate::horizon::RunConfig::daemon_defaults();
        let tick = crate::horizon::RunConfig {
            members: self.members.unwrap_or(d.members),
            horizon: self.horizon_steps.unwrap_or(d.horizon),
            warmup_s: self.warmup_s.unwrap_or(d.warmup_s),
            score_every: self.score_every.unwrap_or(crate::fit::SCORE_EVERY),
            baselines: false,
            ..d
        };
        if tick.members == 0 || tick.score_every == 0 {
            bail!("--members and --score-every must be at least 1");
        }
        Ok(FitPlan {
            voyages,
            sizes,
            recipe,
            recipe_origin,
            budget_s: 60.0 * self.minutes,
            tick,
            ensemble: crate::workflow::EnsembleConfig::default(),
            skip_diverged: self.skip_diverged,
            command: std::env::args().collect::<Vec<_>>().join(" "),
        })
    }
}

/// The scenario name of the first recorded voyage (for the recipe), or "recorded".
fn first_scenario(dir: &std::path::Path) -> Result<String> {
    let first = crate::train::dataset::voyage_paths(&[dir])?
        .into_iter()
        .next()
        .with_context(|| format!("{}: no .mcap voyages", dir.display()))?;
    Ok(crate::train::dataset::load_voyage(&first)?
        .scenario
        .unwrap_or_else(|| "recorded".into()))
}

/// Stage lines on stderr through the log; training epochs on a bar (a terminal) or as log
/// lines (a service, CI, nohup).
struct Progress {
    bar: Option<ProgressBar>,
}

impl Observer for Progress {
    fn stage(&mut self, stage: Stage, skipped: bool, what: &str) {
        if let Some(pb) = self.bar.take() {
            pb.finish_and_clear();
        }
        let n = Stage::ALL.len();
        if skipped {
            tracing::info!(
                "stage {}/{n} {}: skipped, {what}",
                stage.number(),
                stage.as_str()
            );
        } else {
            tracing::info!("stage {}/{n} {}: {what}", stage.number(), stage.as_str());
        }
    }

    fn epoch(&mut self, e: &EpochReport, expected: usize) {
        let pb = self
            .bar
            .get_or_insert_with(|| super::epoch_bar(expected, "train"));
        super::show_epoch(pb, e, expected);
    }

    fn line(&mut self, line: &str) {
        match &self.bar {
            Some(pb) if !pb.is_hidden() => pb.println(line),
            _ => tracing::info!("{line}"),
        }
    }
}

pub fn fit(a: FitArgs) -> Result<()> {
    crate::train::heap::keep_large_buffers_on_the_heap();
    let plan = a.plan()?;
    let card = crate::fit::run(&plan, &a.out, &mut Progress { bar: None })?;
    println!(
        "model in {} ({:.0} s in all); its card: {}",
        card.model,
        card.total_seconds,
        a.out.join("card.md").display()
    );
    for d in &card.dofs {
        println!(
            "  {:<8} L2 {:.2}× the FIR, skill +0/+10/+30/+60 s {}, ±2σ {:.0}–{:.0} %",
            d.name,
            d.ratio(),
            d.skill
                .iter()
                .map(|v| v.map_or("–".into(), |v| format!("{v:.2}")))
                .collect::<Vec<_>>()
                .join("/"),
            100.0 * d.within_2sigma_least.0,
            100.0 * d.within_2sigma_most.0
        );
    }
    println!(
        "targets: L2 ≤ 0.8× the FIR in every DoF {}; ±2σ 88–98 % at every lead to 60 s {}",
        if card.l2_met { "met" } else { "NOT met" },
        if card.coverage_met { "met" } else { "NOT met" }
    );
    Ok(())
}
