//! The learning commands: `train`, `evaluate`, `study` and `bench model`, each parsing its
//! arguments, calling [`crate::workflow`] / [`crate::study`] / [`crate::model`] with a progress
//! bar, and printing the outcome.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use crate::train::finetune::FineTuneConfig;

#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Training file (TOML: [data], [train], [ensemble], [baseline]).
    #[arg(long, required_unless_present = "from", conflicts_with = "from")]
    pub config: Option<PathBuf>,
    /// Directory of training voyages (.mcap); a seeded share is held out for validation.
    /// With --from: the ship's own recordings (the daemon's MCAP files), the latest held out.
    #[arg(long)]
    pub voyages: PathBuf,
    /// Model directory to write (weights.safetensors + model.json); with --from, default the
    /// model itself (updated in place, only if the update scores better).
    #[arg(long, required_unless_present = "from")]
    pub out: Option<PathBuf>,
    /// Continue from OUT/checkpoint.
    #[arg(long, conflicts_with = "from")]
    pub resume: bool,
    /// Onboard update: fine-tune this model on --voyages instead of training a new one.
    #[arg(long)]
    pub from: Option<PathBuf>,
    #[command(flatten)]
    pub fine_tune: FineTuneArgs,
}

/// The settings of `train --from` (defaults: [`crate::train::finetune::FineTuneConfig`]).
#[derive(Debug, Args)]
pub struct FineTuneArgs {
    /// With --from: epochs at most.
    #[arg(long, requires = "from", default_value_t = FineTuneConfig::default().epochs)]
    pub epochs: usize,
    /// With --from: Adam's learning rate.
    #[arg(long, requires = "from", default_value_t = FineTuneConfig::default().learning_rate)]
    pub learning_rate: f64,
    /// With --from: share of the recordings, the latest by data time, held out to score on.
    #[arg(long, requires = "from", default_value_t = FineTuneConfig::default().holdout_fraction)]
    pub holdout: f64,
    /// With --from: windows the recordings are cut into (s).
    #[arg(long, requires = "from", default_value_t = FineTuneConfig::default().window_s)]
    pub window_s: f64,
    /// With --from: seed of shuffling and dropout masks.
    #[arg(long, requires = "from", default_value_t = FineTuneConfig::default().seed)]
    pub seed: u64,
}

#[derive(Debug, Args)]
pub struct EvaluateArgs {
    /// Model directory.
    #[arg(long)]
    pub model: PathBuf,
    /// Held-out voyages to evaluate on (not with --conditions or --envelope).
    #[arg(long, required_unless_present_any = ["conditions", "envelope"])]
    pub voyages: Option<PathBuf>,
    /// The model's training voyages, to fit the linear FIR baseline on (skipped when absent).
    #[arg(long)]
    pub train_voyages: Option<PathBuf>,
    /// Report directory (report.json, SVG figures).
    #[arg(long)]
    pub out: PathBuf,
    /// MC-dropout ensemble members (default 32; with --horizon the daemon's 16).
    #[arg(long)]
    pub members: Option<usize>,
    /// Seed of the ensemble's dropout masks (default 1; with --horizon the daemon's 0).
    #[arg(long)]
    pub seed: Option<u64>,
    /// FIR baseline taps (0.5 s each).
    #[arg(long, default_value_t = 40)]
    pub baseline_lags: usize,
    /// Instead of the paper's metrics: the forecast's skill and calibration against lead time,
    /// the daemon's own tick driven over the voyages as `serve --clock lockstep` does
    /// (horizon.json, horizon.md, skill.svg, coverage.svg in --out; docs/horizon.md).
    #[arg(long)]
    pub horizon: bool,
    /// Instead of the paper's metrics: the operations' answers (go/no-go, quiet windows at
    /// named points) scored against the voyages' own motion — precision and recall across the
    /// probability threshold, the reactive rule beside them (operability.json,
    /// operability.md, one figure per operation in --out; docs/operability.md).
    #[arg(long, conflicts_with = "horizon")]
    pub operability: bool,
    /// With --operability: a TOML file with `[points]` and `[operations.*]` (default: the
    /// built-in config/operability.toml).
    #[arg(long, requires = "operability")]
    pub operations: Option<PathBuf>,
    /// With --horizon: score several voyage sets, each a condition (`NAME=DIR`, repeated; then
    /// --voyages is not needed), into OUT/NAME/ with a summary OUT/conditions.md. With
    /// --verification each row says how many forecasts the daemon flagged.
    #[arg(long, requires = "horizon", value_name = "NAME=DIR")]
    pub conditions: Vec<String>,
    /// With --horizon: every cell of an envelope sweep (`simulate --sweep FILE --cells`: one
    /// directory per cell) as a condition, scored as --conditions does.
    #[arg(
        long,
        requires = "horizon",
        conflicts_with = "conditions",
        value_name = "DIR"
    )]
    pub envelope: Option<PathBuf>,
    /// With --conditions: the data time (s) of a mid-voyage change (a course change) in every
    /// voyage; the summary says how long after it the first flag came, and what was flagged
    /// before it.
    #[arg(long, requires = "conditions")]
    pub change_at: Option<f64>,
    #[command(flatten)]
    pub run: HorizonArgs,
}

/// The tick settings of `evaluate --horizon` and `calibrate` (the daemon's defaults).
#[derive(Debug, Args)]
pub struct HorizonArgs {
    /// Horizon H (steps of the model's dt) [default: the daemon's `[ensemble] horizon`, 120].
    #[arg(long)]
    pub horizon_steps: Option<usize>,
    /// Data time not scored at each voyage's start, also the tick's warm-up (s) [default: the
    /// daemon's `[ensemble] warmup_s`, 90].
    #[arg(long)]
    pub warmup_s: Option<f64>,
    /// Score every this many ticks (the ticks between still step the LSTM) [default: 4].
    #[arg(long)]
    pub score_every: Option<usize>,
    /// Skip the true-track and start-anchored frames (two rollouts less per scored tick).
    #[arg(long)]
    pub no_baselines: bool,
    /// The horizon frame, as `[ensemble] frame`: `mean_motion`, `closed_loop` (each member
    /// along its own predicted track) or `closed_loop_mean` (default: the daemon's).
    #[arg(long)]
    pub frame: Option<String>,
    /// The members' dropout masks over the horizon, as `[ensemble] rollout_masks`: `held`
    /// (one thinned network per member) or `per_step` (default: the daemon's).
    #[arg(long)]
    pub masks: Option<String>,
    /// Run the daemon's live verification as `serve` does (`[verification]`: the forecasts
    /// scored as they come true, the adaptive σ, the envelope check; every tick a full one)
    /// and report, per voyage set, the share of forecasts flagged and the time to the first
    /// flag. `calibrate` ignores it (it fits the offline σ alone).
    #[arg(long)]
    pub verification: bool,
}

impl HorizonArgs {
    fn config(
        &self,
        members: Option<usize>,
        seed: Option<u64>,
    ) -> Result<crate::horizon::RunConfig> {
        let d = crate::horizon::RunConfig::daemon_defaults();
        let frame = match &self.frame {
            Some(f) => crate::daemon::tick::HorizonFrame::parse(f)
                .map_err(|e| anyhow::anyhow!("--frame {e}"))?,
            None => d.frame,
        };
        let rollout_masks = match &self.masks {
            Some(m) => crate::model::ensemble::RolloutMasks::parse(m)
                .map_err(|e| anyhow::anyhow!("--masks {e}"))?,
            None => d.rollout_masks,
        };
        Ok(crate::horizon::RunConfig {
            members: members.unwrap_or(d.members),
            horizon: self.horizon_steps.unwrap_or(d.horizon),
            seed: seed.unwrap_or(d.seed),
            warmup_s: self.warmup_s.unwrap_or(d.warmup_s),
            score_every: self.score_every.unwrap_or(d.score_every),
            baselines: !self.no_baselines,
            frame,
            rollout_masks,
            verification: self.verification,
        })
    }
}

#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// Model directory (its model.json gets the `calibration` block).
    #[arg(long)]
    pub model: PathBuf,
    /// Calibration voyages: kept apart from the training and the evaluation voyages.
    #[arg(long)]
    pub voyages: PathBuf,
    /// MC-dropout ensemble members (the daemon's 16).
    #[arg(long)]
    pub members: Option<usize>,
    /// Seed of the dropout masks (the daemon's 0).
    #[arg(long)]
    pub seed: Option<u64>,
    /// `conformal` (the 95 % quantile of |z|/2: ±2σ holds 95 %) or `rms` (unit variance of z).
    #[arg(long, default_value = "conformal")]
    pub method: String,
    /// A note kept in the block (e.g. how the voyages were made: scenario and seeds).
    #[arg(long, default_value = "")]
    pub note: String,
    /// The wave field to calibrate with: `received` (the voyage's own `/wave_field`, what the
    /// daemon gets without `[reconstruction]`; the block `calibration`), `radar` (inverted from
    /// the voyages' recorded `/wave_scan`) or `sensor` (reconstructed from their
    /// `/wave_record`), as the daemon with `[reconstruction] source = …` does it; those write
    /// `calibration_by_source.<source>`, which such a daemon uses in place of `calibration`.
    #[arg(long, default_value = "received", value_parser = ["received", "radar", "sensor"])]
    pub source: String,
    /// With --source radar or sensor: the serve configuration whose `[reconstruction]` (and
    /// `[reconstruction.radar]`) the daemon will run with [default: the built-in defaults].
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    #[command(flatten)]
    pub run: HorizonArgs,
}

#[derive(Debug, Args)]
pub struct EnvelopeArgs {
    /// Model directory (its model.json gets the `envelope` block; the weights are untouched).
    #[arg(long)]
    pub model: PathBuf,
    /// The model's training voyages (a directory of .mcap or files).
    #[arg(long)]
    pub voyages: PathBuf,
}

pub fn envelope(a: EnvelopeArgs) -> Result<()> {
    let e = crate::workflow::envelope_dir(&a.model, &[&a.voyages])?;
    println!(
        "envelope of {} from {} voyages ({} windows of {} s):",
        a.model.display(),
        e.voyages,
        e.windows,
        e.window_s
    );
    for r in &e.ranges {
        println!(
            "  {:<17} {:>9.3} .. {:<9.3} {}",
            r.name, r.min, r.max, r.unit
        );
    }
    Ok(())
}

pub fn calibrate(a: CalibrateArgs) -> Result<()> {
    use crate::horizon::{CalibrationMethod, CalibrationSource, calibrate_dir};
    let method = match a.method.as_str() {
        "conformal" | "conformal_q95" => CalibrationMethod::ConformalQ95,
        "rms" => CalibrationMethod::Rms,
        m => anyhow::bail!("--method {m}: expected conformal or rms"),
    };
    let serve = match &a.config {
        Some(p) => crate::daemon::config::ServeConfig::load(p)?,
        None => crate::daemon::config::ServeConfig::default(),
    };
    let source = match a.source.as_str() {
        "radar" => CalibrationSource::Radar(serve.reconstruction.radar),
        "sensor" => CalibrationSource::Sensor(serve.reconstruction.clone()),
        _ => CalibrationSource::Received,
    };
    let cfg = a.run.config(a.members, a.seed)?;
    let started = Instant::now();
    let info = serde_json::json!({
        "note": a.note,
        "voyages_dir": a.voyages.display().to_string(),
        "score_every": cfg.score_every,
        "horizon": cfg.horizon,
        "seed": cfg.seed,
        "frame": cfg.frame.as_str(),
        "masks": cfg.rollout_masks.as_str(),
        "source": a.source,
        "config": a.config.as_ref().map(|p| p.display().to_string()),
    });
    let c = calibrate_dir(&a.model, &[&a.voyages], &cfg, method, &source, info)?;
    println!(
        "calibrated {} ({}, field: {}) on {} voyages, {} forecasts, N = {}, in {:.0} s",
        a.model.display(),
        c.method,
        a.source,
        c.voyages,
        c.forecasts,
        c.members,
        started.elapsed().as_secs_f64()
    );
    let leads = [0usize, 10, 20, 60, 120];
    for (d, row) in c.scale.iter().enumerate() {
        let cells: Vec<String> = leads
            .iter()
            .filter(|&&h| h < row.len())
            .map(|&h| format!("+{:.0} s ×{:.2}", h as f64 * c.dt, row[h]))
            .collect();
        println!("  σ scale DoF {d}: {}", cells.join("  "));
    }
    Ok(())
}

/// `train --from MODEL`: the onboard update.
fn fine_tune(a: &TrainArgs, from: &Path) -> Result<()> {
    use crate::train::finetune::fine_tune;
    let model = crate::model::dir::load(from)?;
    let voyages = crate::train::dataset::load_voyages(&[&a.voyages])?;
    let f = &a.fine_tune;
    let cfg = FineTuneConfig {
        epochs: f.epochs,
        learning_rate: f.learning_rate,
        holdout_fraction: f.holdout,
        window_s: f.window_s,
        seed: f.seed,
        ..FineTuneConfig::default()
    };
    let pb = super::epoch_bar(cfg.epochs, "fine-tune");
    let out = fine_tune(&model, &voyages, &cfg, &mut |e| {
        super::show_epoch(&pb, &e, cfg.epochs)
    })?;
    pb.finish_and_clear();
    let names = &model.meta.dof_names;
    let row = |s: &crate::train::finetune::Score| {
        let cells: Vec<String> = names
            .iter()
            .zip(&s.rms)
            .zip(&model.meta.dof_units)
            .map(|((n, v), u)| format!("{n} {v:.4} {u}"))
            .collect();
        format!("loss {:.5}  RMS {}", s.loss, cells.join(", "))
    };
    println!(
        "fine-tuned on {} windows of {} steps, scored on {} held-out windows of the latest recording(s) {}; {} epochs (best {}), {:.0} s",
        out.fit_windows,
        out.window_steps,
        out.held_windows,
        out.held_out.join(", "),
        out.fitted.epochs_run,
        out.fitted.best_epoch,
        out.fitted.seconds
    );
    println!("  before: {}", row(&out.before));
    println!("  after:  {}", row(&out.after));
    let dest = a.out.as_deref().unwrap_or(from);
    if out.improved {
        crate::model::dir::save(dest, &out.files)?;
        println!(
            "updated model written to {} (its σ calibration was dropped: run `shipcast calibrate`)",
            dest.display()
        );
    } else {
        println!(
            "not written: the update does not score better on the held-out recordings ({:.5} ≥ {:.5})",
            out.after.loss, out.before.loss
        );
    }
    Ok(())
}

pub fn train(a: TrainArgs) -> Result<()> {
    use crate::workflow::{TrainFile, train_model};
    crate::train::heap::keep_large_buffers_on_the_heap();
    if let Some(from) = &a.from {
        return fine_tune(&a, from);
    }
    let (Some(config), Some(out)) = (&a.config, &a.out) else {
        anyhow::bail!("train needs --config and --out (or --from MODEL for an onboard update)");
    };
    let file = TrainFile::load(config)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let ckpt = out.join("checkpoint");
    let pb = super::epoch_bar(file.train.epochs, "train");
    let command: Vec<String> = std::env::args().collect();
    let (files, fitted, split) = train_model(
        &a.voyages,
        &file,
        Some(&ckpt),
        a.resume,
        &command.join(" "),
        &mut |e| super::show_epoch(&pb, &e, file.train.epochs),
    )?;
    pb.finish_and_clear();
    crate::model::dir::save(out, &files)?;
    println!(
        "model written to {} ({}): {} fit + {} validation voyages, {} epochs (best {} with validation loss {:.4}{}), {:.0} s",
        out.display(),
        files.meta.architecture.as_str(),
        split.train.runs,
        split.val.runs,
        fitted.epochs_run,
        fitted.best_epoch,
        fitted.best_loss,
        if fitted.stopped_early {
            ", stopped early"
        } else if fitted.stopped_by_time {
            ", stopped at its time limit"
        } else {
            ""
        },
        fitted.seconds
    );
    if let Some(w) = fitted.still_falling() {
        tracing::warn!("{w}");
    }
    Ok(())
}

pub fn evaluate(a: EvaluateArgs) -> Result<()> {
    if a.horizon && (!a.conditions.is_empty() || a.envelope.is_some()) {
        return evaluate_conditions(&a);
    }
    let voyages_dir = a
        .voyages
        .clone()
        .context("--voyages is required (or --horizon --conditions NAME=DIR)")?;
    use crate::workflow::{EnsembleConfig, baseline_predictions, dofs, predict_voyages};
    if a.operability {
        let cfg = a.run.config(a.members, a.seed)?;
        // The operations' windows are in seconds of the model's own dt.
        let dt = crate::model::dir::load(&a.model)?.meta.estimated_frame.dt;
        let horizon_s = cfg.horizon as f64 * dt;
        let config = match &a.operations {
            Some(p) => {
                let text = std::fs::read_to_string(p)
                    .with_context(|| format!("reading --operations {}", p.display()))?;
                crate::operability::OperabilityConfig::from_toml(&text, horizon_s)
                    .map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?
            }
            None => crate::operability::OperabilityConfig::defaults(),
        };
        let started = Instant::now();
        let md = crate::horizon::operability::evaluate_dir(
            &a.model,
            &voyages_dir,
            &a.out,
            &cfg,
            config,
        )?;
        println!("{md}");
        println!(
            "operability report in {} ({:.0} s)",
            a.out.display(),
            started.elapsed().as_secs_f64()
        );
        return Ok(());
    }
    if a.horizon {
        let cfg = a.run.config(a.members, a.seed)?;
        let started = Instant::now();
        let md = crate::horizon::evaluate_dir(&a.model, &voyages_dir, &a.out, &cfg)?;
        println!("{md}");
        println!(
            "horizon report in {} ({:.0} s)",
            a.out.display(),
            started.elapsed().as_secs_f64()
        );
        return Ok(());
    }
    let model = crate::model::dir::load(&a.model)?;
    let voyages = crate::train::dataset::load_voyages(&[&voyages_dir])?;
    let d = EnsembleConfig::default();
    let ensemble = EnsembleConfig {
        members: a.members.unwrap_or(d.members),
        seed: a.seed.unwrap_or(d.seed),
    };
    let started = Instant::now();
    let preds = predict_voyages(&model, &voyages, &ensemble)?;
    let predict_s = started.elapsed().as_secs_f64();
    let baseline = match &a.train_voyages {
        Some(dir) => {
            let train = crate::train::dataset::load_voyages(&[dir])?;
            let config = crate::eval::baseline::FirConfig {
                lags: a.baseline_lags,
                ..Default::default()
            };
            Some(baseline_predictions(&model, &train, &voyages, &config)?)
        }
        None => None,
    };
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    // The paper's L2 over the whole voyage, and beside it the L2 once the daemon's warm-up
    // (`--warmup-s`, the daemon's by default) is over.
    let report = crate::eval::evaluate_with_warmup(
        &preds,
        &dofs(&model.meta),
        baseline.as_deref(),
        &a.out,
        Some(
            a.run
                .warmup_s
                .unwrap_or(crate::horizon::RunConfig::daemon_defaults().warmup_s),
        ),
    )?;
    if let Some(svg) = crate::eval::report::loss_curve(&model.meta.training) {
        let p = a.out.join("loss.svg");
        std::fs::write(&p, svg).with_context(|| format!("writing {}", p.display()))?;
    }
    println!(
        "{} voyages, {} members, predicted in {predict_s:.1} s; report in {}",
        preds.len(),
        ensemble.members,
        a.out.display()
    );
    println!("{}", report.summary_table());
    Ok(())
}

pub fn study(config: &Path, out: &Path) -> Result<()> {
    use crate::study::{Observer, Progress, StudyConfig};
    crate::train::heap::keep_large_buffers_on_the_heap();
    struct Bar(ProgressBar);
    impl Observer for Bar {
        fn progress(&mut self, p: Progress) {
            self.0.set_length(p.total);
            self.0.set_position(p.done);
            self.0.set_message(p.message);
        }
        fn line(&mut self, line: String) {
            // A hidden bar (not a terminal, e.g. under nohup) prints nothing: log to stderr.
            if self.0.is_hidden() {
                eprintln!("[{:.0} s] {line}", self.0.elapsed().as_secs_f64());
            } else {
                self.0.println(line);
            }
        }
    }
    let cfg = StudyConfig::load(config)?;
    let pb = ProgressBar::new(1);
    pb.set_style(
        ProgressStyle::with_template(
            "study [{elapsed_precise}] {wide_bar} {percent} % (eta {eta}) {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut bar = Bar(pb);
    let o = crate::study::run(&cfg, config, out, &mut bar)?;
    bar.0.finish_and_clear();
    println!(
        "study in {}: {} models trained, {} evaluated from saved models, {} skipped (done before); {:.0} s; report {}",
        out.display(),
        o.trained,
        o.evaluated,
        o.skipped,
        o.seconds,
        out.join("report.md").display()
    );
    Ok(())
}

pub fn bench_model() -> Result<()> {
    crate::train::heap::keep_large_buffers_on_the_heap(); // as `train` runs
    let cfg = crate::model::bench::BenchConfig::default();
    let f = crate::model::bench::run(&cfg)?;
    println!("LSTM benchmark ({} threads, {}):", f.threads, f.isa);
    println!(
        "  training step B {} × T {} (3×{}, {} probes): {:.3} s ({:.0} sequence-steps/s, {:.1} GFLOP, {:.1} GFLOP/s; forward alone {:.3} s)",
        cfg.batch,
        cfg.steps,
        cfg.spec.hidden,
        cfg.spec.input,
        f.train_step_seconds,
        f.train_sequence_steps_per_second,
        f.train_step_gflop,
        f.train_gflops,
        f.train_forward_seconds
    );
    println!(
        "  MC ensemble, {} members: {:.2} ms per tick ({:.0} ticks/s, {:.0} member-steps/s)",
        cfg.members, f.ensemble_step_ms, f.ensemble_steps_per_second, f.member_steps_per_second
    );
    println!(
        "  deterministic: {:.0} ticks/s",
        f.deterministic_steps_per_second
    );
    println!("{}", serde_json::to_string(&f)?);
    Ok(())
}

/// The cells of `evaluate --envelope DIR`: its subdirectories holding voyages, by name.
fn envelope_cells(dir: &Path) -> Result<Vec<(String, PathBuf)>> {
    let entries =
        std::fs::read_dir(dir).with_context(|| format!("--envelope {}", dir.display()))?;
    let mut cells = Vec::new();
    for e in entries {
        let path = e?.path();
        let has_voyages = path.is_dir()
            && std::fs::read_dir(&path)?
                .filter_map(|f| f.ok())
                .any(|f| f.path().extension().is_some_and(|x| x == "mcap"));
        if has_voyages {
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
            cells.push((name.unwrap_or_default(), path));
        }
    }
    cells.sort();
    if cells.is_empty() {
        anyhow::bail!(
            "--envelope {}: no cell directories with voyages (made by `shipcast simulate --sweep FILE --cells --out DIR`)",
            dir.display()
        );
    }
    Ok(cells)
}

/// `evaluate --horizon --conditions` (or `--envelope`): each voyage set scored apart, one
/// summary.
fn evaluate_conditions(a: &EvaluateArgs) -> Result<()> {
    let cfg = a.run.config(a.members, a.seed)?;
    let sets = match &a.envelope {
        Some(dir) => envelope_cells(dir)?,
        None => a
            .conditions
            .iter()
            .map(|c| match c.split_once('=') {
                Some((n, d)) if !n.is_empty() && !d.is_empty() => {
                    Ok((n.to_owned(), PathBuf::from(d)))
                }
                _ => Err(anyhow::anyhow!("--conditions {c:?}: expected NAME=DIR")),
            })
            .collect::<Result<Vec<_>>>()?,
    };
    let started = Instant::now();
    let md = crate::horizon::evaluate_conditions(&a.model, &sets, &a.out, &cfg, a.change_at)?;
    println!("{md}");
    println!(
        "conditions report in {} ({:.0} s)",
        a.out.join("conditions.md").display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
