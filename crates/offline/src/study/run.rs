//! Running the study: each model obtained (trained, or reused from the cache) and evaluated
//! beside the FIR baseline, the entries kept, the caller told of progress.

use super::cache::{read_entry, sha, write_json};
use super::stats::{finite, mean, std_of, tail_ratios};
use super::*;

/// The errors of one predictor on one DoF: median and 25/75 % quantiles over the validation
/// voyages (units of the DoF, SI).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DofErrors {
    pub l2: Quantiles,
    pub linf: Quantiles,
}

/// What the study keeps of one evaluated model (`entry.json`; the report reads only these).
/// Per-DoF vectors follow `dofs`. `None` where a number is undefined (e.g. a correlation of a
/// constant).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelEntry {
    pub study_version: u32,
    /// Hash of everything that defines the model and its evaluation.
    pub key_hash: String,
    /// Scenario name (from the scenario file).
    pub scenario: String,
    pub frame: FrameMode,
    pub probes: usize,
    pub runs: usize,
    /// Model directory, relative to the study directory.
    pub dir: String,
    pub fit_voyages: usize,
    /// The voyages the model was trained on (file stems, fit and early-stopping validation
    /// together, in run order): the first `runs` of the scenario's training voyages.
    #[serde(default)]
    pub train_voyages: Vec<String>,
    pub epochs_planned: usize,
    pub epochs_run: usize,
    pub best_epoch: usize,
    pub best_validation_loss: f64,
    pub stopped_early: bool,
    /// Training wall time (s), including before a resume.
    pub train_seconds: f64,
    /// Prediction, baseline and evaluation wall time (s).
    pub eval_seconds: f64,
    pub validation_voyages: usize,
    pub dofs: Dofs,
    pub lstm: Vec<DofErrors>,
    /// The FIR baseline on the same inputs, fitted on the same training runs.
    pub fir: Vec<DofErrors>,
    /// ±2σ/±5σ coverage and mean σ of the LSTM's MC-dropout ensemble.
    pub coverage: Vec<Coverage>,
    /// Standard deviation of the truth over all validation samples.
    pub truth_std: Vec<f64>,
    /// Spearman rank correlation over validation voyages of the voyage's mean σ and its L2.
    pub sigma_l2_spearman: Vec<Option<f64>>,
    /// Mean σ of the worst-L2 voyage over the median of the voyages' mean σ.
    pub sigma_worst_over_median: Vec<Option<f64>>,
    /// Total variation distance `½ Σ |p_truth − p_model| Δ` of the histogram PDFs (0 = same,
    /// 1 = disjoint), LSTM mean and FIR.
    pub pdf_tv: Vec<f64>,
    pub fir_pdf_tv: Vec<f64>,
    /// Tails: share of the prediction's samples outside the truth's 0.5 % and 99.5 %
    /// quantiles, over the truth's 1 % (1 = tails as heavy as the truth's; < 1 thinner).
    pub tail_ratio: Vec<f64>,
    pub fir_tail_ratio: Vec<f64>,
}

/// A progress update: work done of the total (arbitrary units, about a voyage-epoch of
/// training each), and what is running.
#[derive(Debug, Clone, PartialEq)]
pub struct Progress {
    pub done: u64,
    pub total: u64,
    pub message: String,
}

/// What the caller hears: progress, and one line per finished (or skipped) step.
pub trait Observer {
    fn progress(&mut self, p: Progress);
    fn line(&mut self, line: String);
}

/// Work units of one simulated voyage and one evaluated validation voyage, relative to one
/// voyage-epoch of training (rough, for the progress bar only).
pub(super) const SIM_UNITS: u64 = 8;
pub(super) const EVAL_UNITS: u64 = 1;

/// The outcome of [`run`].
#[derive(Debug, Clone)]
pub struct Outcome {
    pub entries: Vec<ModelEntry>,
    /// Models trained (and evaluated) by this invocation, evaluated only, and skipped.
    pub trained: usize,
    pub evaluated: usize,
    pub skipped: usize,
    pub seconds: f64,
}

/// Runs (or resumes) the study of `config` into `out` and writes the report there.
/// `config_path` is recorded in the report.
pub fn run(
    config: &StudyConfig,
    config_path: &Path,
    out: &Path,
    obs: &mut dyn Observer,
) -> Result<Outcome, StudyError> {
    let started = Instant::now();
    let data = make_dirs(config, out)?;
    let scenarios: Vec<Scenario> = (0..config.scenarios.len())
        .map(|n| config.load_scenario(n))
        .collect::<Result<_, _>>()?;
    let plan = config.plan();
    let max_runs = *config.matrix.runs.last().unwrap_or(&0);
    let v = config.data.validation_voyages;
    // The progress total: simulation, training and evaluation of every model.
    let sims = scenarios.len() as u64 * (max_runs + v) as u64 * SIM_UNITS;
    let total = sims + plan.iter().map(|k| work_of(config, k)).sum::<u64>();
    let mut tally = Tally { done: 0, total };
    let sets = stage_voyages(config, &scenarios, &data, max_runs, obs, &mut tally)?;

    let (mut trained, mut evaluated, mut skipped) = (0, 0, 0);
    let mut entries = Vec::new();
    for key in &plan {
        let (train, val) = &sets[key.scenario];
        let name = &scenarios[key.scenario].config.name;
        let base = tally.done;
        let (entry, how) = one_model(config, key, name, train, val, out, obs, &tally)?;
        match how {
            Obtained::Skipped => skipped += 1,
            Obtained::Trained => trained += 1,
            Obtained::Loaded => evaluated += 1,
        }
        tally.done = base + work_of(config, key);
        entries.push(entry);
    }
    obs.progress(Progress {
        done: total,
        total,
        message: "report".into(),
    });
    let seconds = started.elapsed().as_secs_f64();
    report::write(config, config_path, out, &entries, seconds)?;
    Ok(Outcome {
        entries,
        trained,
        evaluated,
        skipped,
        seconds,
    })
}

/// The progress so far and its total (work units).
struct Tally {
    done: u64,
    total: u64,
}

/// How a model's entry was had.
enum Obtained {
    /// Its entry was current: nothing done.
    Skipped,
    /// Trained (or its training resumed) and evaluated.
    Trained,
    /// Loaded from a finished training and evaluated.
    Loaded,
}

/// The work units of one model: its training epochs over its fit voyages, its evaluation.
fn work_of(config: &StudyConfig, k: &ModelKey) -> u64 {
    let v = config.data.validation_voyages as u64;
    (config.fit_runs(k.runs) * config.epochs(k.runs)) as u64 + v * EVAL_UNITS
}

/// The study's directory and its data directory (created; a data directory inside the study's
/// is git-ignored there).
fn make_dirs(config: &StudyConfig, out: &Path) -> Result<PathBuf, StudyError> {
    std::fs::create_dir_all(out).map_err(io("creating study directory", out))?;
    let data = out.join(&config.data.dir);
    std::fs::create_dir_all(&data).map_err(io("creating data directory", &data))?;
    if data.parent() == Some(out)
        && let Some(name) = data.file_name()
    {
        let gi = out.join(".gitignore");
        let line = format!("{}/\n", name.to_string_lossy());
        std::fs::write(&gi, line).map_err(io("writing", &gi))?;
    }
    Ok(data)
}

/// One scenario's training and validation voyages.
type VoyageSets = (Vec<VoyageData>, Vec<VoyageData>);

/// Every scenario's training (`max_runs`) and validation voyages, simulated where they are not
/// there yet: `(train, validation)` per scenario.
fn stage_voyages(
    config: &StudyConfig,
    scenarios: &[Scenario],
    data: &Path,
    max_runs: usize,
    obs: &mut dyn Observer,
    tally: &mut Tally,
) -> Result<Vec<VoyageSets>, StudyError> {
    let mut sets = Vec::new();
    for (n, sc) in scenarios.iter().enumerate() {
        let name = sc.config.name.clone();
        let skip = config.scenarios[n].skip_diverged;
        let mut sets_of = Vec::new();
        for (kind, seed, count) in [
            ("train", config.data.train_seed, max_runs),
            (
                "validation",
                config.data.validation_seed,
                config.data.validation_voyages,
            ),
        ] {
            let dir = data.join("voyages").join(format!("{name}-{kind}-s{seed}"));
            obs.progress(Progress {
                done: tally.done,
                total: tally.total,
                message: format!("voyages {name} {kind}"),
            });
            let (voyages, simulated) = ensure_voyages(sc, seed, count, &dir, skip)?;
            tally.done += count as u64 * SIM_UNITS;
            obs.line(format!(
                "{name} {kind}: {} voyages in {} ({simulated} simulated, {} reused)",
                voyages.len(),
                dir.display(),
                voyages.len() - simulated
            ));
            sets_of.push(voyages);
        }
        let val = sets_of.pop().unwrap_or_default();
        let train = sets_of.pop().unwrap_or_default();
        sets.push((train, val));
    }
    Ok(sets)
}

/// One model of the plan: its entry reused when current, else the model trained (or loaded)
/// on the first `key.runs` of `train` and evaluated on `val`, its entry written.
#[allow(clippy::too_many_arguments)]
fn one_model(
    config: &StudyConfig,
    key: &ModelKey,
    name: &str,
    train: &[VoyageData],
    val: &[VoyageData],
    out: &Path,
    obs: &mut dyn Observer,
    tally: &Tally,
) -> Result<(ModelEntry, Obtained), StudyError> {
    let id = format!("{name}/{}", key.dir_name());
    let rel = Path::new(&config.data.dir)
        .join("models")
        .join(name)
        .join(key.dir_name());
    let dir = out.join(&rel);
    let (base, total) = (tally.done, tally.total);
    let file = config.train_file(key);
    let subset = &train[..key.runs.min(train.len())];
    let hash_train = voyages_hash(&subset.iter().map(|v| v.path.clone()).collect::<Vec<_>>())
        .map_err(|e| model_err(&id, e))?;
    let hash_val = voyages_hash(&val.iter().map(|v| v.path.clone()).collect::<Vec<_>>())
        .map_err(|e| model_err(&id, e))?;
    let model_hash = sha(&serde_json::json!({
        "study_version": STUDY_VERSION,
        "train": file,
        "voyages": hash_train,
    }));
    let key_hash = sha(&serde_json::json!({
        "model": model_hash,
        "validation": hash_val,
        "ensemble": config.ensemble,
        "baseline": config.baseline,
    }));
    if let Some(e) = read_entry(&dir.join("entry.json"))
        && e.key_hash == key_hash
    {
        obs.line(format!("{id}: done before, skipped"));
        return Ok((e, Obtained::Skipped));
    }
    let (model, fitted_record, was_trained) = obtain_model(
        &dir,
        &model_hash,
        subset,
        &hash_train,
        &file,
        &id,
        &mut |epoch, msg| {
            let d = base + (config.fit_runs(key.runs) * epoch) as u64;
            obs.progress(Progress {
                done: d,
                total,
                message: format!("{id} epoch {epoch}/{} {msg}", file.train.epochs),
            });
        },
    )?;
    let train_seconds = fitted_record.seconds;
    obs.progress(Progress {
        done: base + (config.fit_runs(key.runs) * config.epochs(key.runs)) as u64,
        total,
        message: format!("{id} evaluating"),
    });
    let t1 = Instant::now();
    let entry = evaluate_model(
        config,
        key,
        &model,
        subset,
        val,
        &dir,
        rel.to_string_lossy().into_owned(),
        key_hash,
        name,
        &id,
        fitted_record,
    )?;
    let entry = ModelEntry {
        eval_seconds: t1.elapsed().as_secs_f64(),
        ..entry
    };
    write_json(&dir.join("entry.json"), &entry)?;
    obs.line(format!(
        "{id}: {} {} epochs (best {}), {:.0} s training, {:.0} s evaluation; roll L2 {}",
        if was_trained { "trained" } else { "loaded" },
        entry.epochs_run,
        entry.best_epoch,
        train_seconds,
        entry.eval_seconds,
        entry.lstm.get(3).map_or("–".into(), |d| format!(
            "{:.3}°",
            d.l2.median.to_degrees()
        )),
    ));
    let how = if was_trained {
        Obtained::Trained
    } else {
        Obtained::Loaded
    };
    Ok((entry, how))
}

pub(super) fn model_err(id: &str, e: impl std::fmt::Display) -> StudyError {
    StudyError::Model {
        model: id.to_owned(),
        why: e.to_string(),
    }
}

/// The training record a model keeps that the study reports.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(super) struct FitRecord {
    fit_voyages: usize,
    epochs_run: usize,
    best_epoch: usize,
    best_validation_loss: f64,
    stopped_early: bool,
    seconds: f64,
}

/// The model of `dir` if its `key.json` matches `model_hash`; otherwise trained (resumed from
/// its checkpoint when that belongs to the same key) and saved.
pub(super) fn obtain_model(
    dir: &Path,
    model_hash: &str,
    voyages: &[VoyageData],
    voyages_hash: &str,
    file: &TrainFile,
    id: &str,
    on_epoch: &mut dyn FnMut(usize, String),
) -> Result<(shipcast_core::model::dir::ModelFiles, FitRecord, bool), StudyError> {
    let key_path = dir.join("key.json");
    let same_key = std::fs::read_to_string(&key_path)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v.get("model").and_then(|m| m.as_str()).map(str::to_owned))
        .is_some_and(|h| h == model_hash);
    if same_key
        && let Ok(m) = shipcast_core::model::dir::load(dir)
        && let Ok(rec) = serde_json::from_value::<FitRecord>(m.meta.training["study"].clone())
    {
        return Ok((m, rec, false));
    }
    let ckpt = dir.join("checkpoint");
    let resume = same_key && ckpt.join(crate::train::fit::CHECKPOINT_JSON).exists();
    if !same_key && dir.exists() {
        std::fs::remove_dir_all(dir).map_err(io("clearing stale model directory", dir))?;
    }
    std::fs::create_dir_all(dir).map_err(io("creating model directory", dir))?;
    write_json(&key_path, &serde_json::json!({ "model": model_hash }))?;
    let command = format!("shipcast study (model {id})");
    let mut cb = |e: crate::train::fit::EpochReport| {
        on_epoch(
            e.epoch,
            format!(
                "loss {:.4} val {}",
                e.train_loss,
                e.val_loss.map_or("-".into(), |v| format!("{v:.4}"))
            ),
        )
    };
    let attempt = train_on(
        voyages,
        voyages_hash.to_owned(),
        file,
        Some(&ckpt),
        resume,
        &command,
        &mut cb,
    );
    let (mut files, fitted, split) = match attempt {
        Ok(r) => r,
        // A checkpoint that does not resume (e.g. written by another build): start afresh.
        Err(_) if resume => train_on(
            voyages,
            voyages_hash.to_owned(),
            file,
            Some(&ckpt),
            false,
            &command,
            &mut cb,
        )
        .map_err(|e| model_err(id, e))?,
        Err(e) => return Err(model_err(id, e)),
    };
    let rec = FitRecord {
        fit_voyages: split.train.runs,
        epochs_run: fitted.epochs_run,
        best_epoch: fitted.best_epoch,
        best_validation_loss: fitted.best_loss,
        stopped_early: fitted.stopped_early,
        seconds: fitted.seconds,
    };
    if let serde_json::Value::Object(m) = &mut files.meta.training {
        m.insert(
            "study".into(),
            serde_json::to_value(&rec).map_err(|source| StudyError::Json {
                what: format!("model {id}: training record"),
                source,
            })?,
        );
    }
    shipcast_core::model::dir::save(dir, &files).map_err(|e| model_err(id, e))?;
    Ok((files, rec, true))
}

#[allow(clippy::too_many_arguments)]
pub(super) fn evaluate_model(
    config: &StudyConfig,
    key: &ModelKey,
    model: &shipcast_core::model::dir::ModelFiles,
    train: &[VoyageData],
    val: &[VoyageData],
    dir: &Path,
    rel: String,
    key_hash: String,
    scenario: &str,
    id: &str,
    rec: FitRecord,
) -> Result<ModelEntry, StudyError> {
    let preds = predict_voyages(model, val, &config.ensemble).map_err(|e| model_err(id, e))?;
    let base =
        baseline_predictions(model, train, val, &config.baseline).map_err(|e| model_err(id, e))?;
    let d = dofs(&model.meta);
    let report = crate::eval::evaluate(&preds, &d, Some(&base), &dir.join("evaluation"))
        .map_err(|e| model_err(id, e))?;
    let errors = |s: &[crate::eval::metrics::DofSummary]| {
        s.iter()
            .map(|s| DofErrors {
                l2: s.l2,
                linf: s.linf,
            })
            .collect::<Vec<_>>()
    };
    let fir_summary = report
        .baseline
        .as_ref()
        .map(|b| errors(&b.summary))
        .unwrap_or_default();
    let nd = d.len();
    let l2_per_voyage: Vec<Vec<f64>> = (0..nd)
        .map(|k| report.model.voyages.iter().map(|e| e.l2[k]).collect())
        .collect();
    let truth_std = (0..nd)
        .map(|k| std_of(preds.iter().flat_map(|p| p.truth_of(k, nd))))
        .collect();
    let mut spearman_v = Vec::with_capacity(nd);
    let mut worst_ratio = Vec::with_capacity(nd);
    for (k, l2s) in l2_per_voyage.iter().enumerate() {
        let sig: Vec<f64> = preds.iter().map(|p| mean(&p.std_of(k, nd))).collect();
        spearman_v.push(finite(spearman(&sig, l2s)));
        let worst = report.model.summary[k].worst_l2.index;
        let med = quantile(&sig, 0.5);
        worst_ratio.push(finite(sig[worst] / med));
    }
    let tv = |pdf: &crate::eval::pdf::DofPdf, which: Option<&Vec<f64>>| -> f64 {
        let w = (pdf.hi - pdf.lo) / pdf.centres.len().max(1) as f64;
        which.map_or(f64::NAN, |q| {
            0.5 * pdf
                .truth
                .iter()
                .zip(q)
                .map(|(a, b)| (a - b).abs() * w)
                .sum::<f64>()
        })
    };
    let pdf_tv = report.pdfs.iter().map(|p| tv(p, Some(&p.model))).collect();
    let fir_pdf_tv = report
        .pdfs
        .iter()
        .map(|p| tv(p, p.baseline.as_ref()))
        .collect();
    Ok(ModelEntry {
        study_version: STUDY_VERSION,
        key_hash,
        scenario: scenario.to_owned(),
        frame: key.frame,
        probes: key.probes,
        runs: key.runs,
        dir: rel,
        fit_voyages: rec.fit_voyages,
        train_voyages: train.iter().map(|v| v.name.clone()).collect(),
        epochs_planned: config.epochs(key.runs),
        epochs_run: rec.epochs_run,
        best_epoch: rec.best_epoch,
        best_validation_loss: rec.best_validation_loss,
        stopped_early: rec.stopped_early,
        train_seconds: rec.seconds,
        eval_seconds: 0.0,
        validation_voyages: preds.len(),
        dofs: d,
        lstm: errors(&report.model.summary),
        fir: fir_summary,
        coverage: report.coverage.clone(),
        truth_std,
        sigma_l2_spearman: spearman_v,
        sigma_worst_over_median: worst_ratio,
        pdf_tv,
        fir_pdf_tv,
        tail_ratio: tail_ratios(&preds, nd),
        fir_tail_ratio: tail_ratios(&base, nd),
    })
}
