//! `shipcast fit`: one command from a scenario (or recorded voyages) to a model one can trust.
//! It simulates (or takes and splits) the voyages, trains with the bundled models' recipe within
//! the time given, records the training envelope, calibrates σ on voyages of their own, scores
//! the model on held-out voyages (the paper's metrics against the linear FIR baseline, and the
//! daemon's own tick by lead) and writes the model's card.
//!
//! Each stage's output lies in the fit's directory with a ledger (`fit.json`) that keys every
//! finished stage by what it was made from: a rerun skips a stage whose key and outputs are
//! there, training killed mid-way resumes from its checkpoint, and a changed input (another
//! recipe, budget or voyage) redoes that stage and every one after it.
//!
//! The time budget is spent where it buys skill: the voyages, the calibration and the
//! evaluation have fixed sizes ([`Sizes::for_minutes`]), so after the first epoch the pipeline
//! measures what one voyage of the daemon's tick costs with this network on this machine,
//! reserves that for the stages after training, and gives training the rest
//! ([`crate::train::fit::TrainConfig::time_limit_s`]).

mod card;
mod ledger;
#[cfg(test)]
mod tests;

pub use card::{Card, DofCard};
pub use ledger::{Ledger, StageRecord};

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use serde::Serialize;

use crate::horizon::{CalibrationMethod, CalibrationSource, RunConfig};
use crate::train::dataset::{VoyageData, load_voyages, voyages_hash};
use crate::train::fit::EpochReport;
use crate::workflow::{EnsembleConfig, TrainFile};
use shipcast_core::vessel::scenario::Scenario;

/// The bundled course-keeping model's recipe (`config/train/course-keeping-hybrid.toml`).
pub const COURSE_KEEPING_RECIPE: &str =
    include_str!("../../../../config/train/course-keeping-hybrid.toml");
/// The bundled turning-circle model's recipe (`config/train/turning-circle-hybrid.toml`).
pub const TURNING_RECIPE: &str =
    include_str!("../../../../config/train/turning-circle-hybrid.toml");

/// The last share of the training time over which the learning rate decays, unless the
/// recipe says ([`crate::train::fit::TrainConfig::anneal_fraction`]).
pub const ANNEAL_FRACTION: f64 = 0.2;

/// The calibration and the horizon evaluation score every this many ticks (3 s): forecasts
/// 2 s apart err together, so the time buys more as training.
pub const SCORE_EVERY: usize = 6;

/// The stages after training are given this much more than the tick's measured cost says.
const SPARE: f64 = 1.3;
/// And this share of the budget is never planned for (the envelope, saving, the card, and a
/// computer that slows down).
const BUDGET_MARGIN: f64 = 0.03;

/// Where the voyages come from.
#[derive(Debug, Clone)]
pub enum Voyages {
    /// Simulated: training runs with `seed`, evaluation with `seed + 1`, calibration with
    /// `seed + 2` (the bundled models' seeds 1, 2 and 3), each set its own seas.
    Simulate { scenario: Box<Scenario>, seed: u64 },
    /// Recorded voyages (a directory of `.mcap`), split into the three sets by a seeded
    /// shuffle of their file names.
    Recorded { dir: PathBuf, seed: u64 },
}

/// How many voyages each set holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Sizes {
    pub train: usize,
    pub calibration: usize,
    pub evaluation: usize,
}

impl Sizes {
    /// The sets a budget of `minutes` affords on a 2-core computer: up to 20 minutes 64
    /// training, 12 calibration and 12 evaluation voyages; up to an hour 96 / 16 / 16; beyond
    /// that the bundled models' 128 / 24 / 20. (With 8 evaluation voyages, 568 forecasts, one
    /// forecast is 0.18 points of the ±2σ share at a lead: too coarse to judge a 98 % bound.)
    pub fn for_minutes(minutes: f64) -> Sizes {
        let (train, calibration, evaluation) = if minutes <= 20.0 {
            (64, 12, 12)
        } else if minutes <= 60.0 {
            (96, 16, 16)
        } else {
            (128, 24, 20)
        };
        Sizes {
            train,
            calibration,
            evaluation,
        }
    }

    /// The sets of `n` recorded voyages, in the same proportions (each at least one).
    pub fn of_recorded(n: usize) -> Result<Sizes> {
        if n < 3 {
            bail!(
                "{n} recorded voyage(s): a fit needs at least 3 (training, calibration, evaluation)"
            );
        }
        let evaluation = ((n as f64 * 0.1).round() as usize).max(1);
        let calibration = ((n as f64 * 0.15).round() as usize).max(1);
        Ok(Sizes {
            train: n - evaluation - calibration,
            calibration,
            evaluation,
        })
    }
}

/// Everything a fit runs with.
#[derive(Debug, Clone)]
pub struct FitPlan {
    pub voyages: Voyages,
    /// Simulated sets only: the sizes (recorded voyages are split by [`Sizes::of_recorded`]).
    pub sizes: Sizes,
    /// The training recipe; its `time_limit_s` is set from the budget.
    pub recipe: TrainFile,
    /// Where the recipe came from (a path or `bundled course-keeping`).
    pub recipe_origin: String,
    /// The whole pipeline's time budget (s).
    pub budget_s: f64,
    /// The tick of the calibration and of the horizon evaluation (the daemon's defaults;
    /// baselines off).
    pub tick: RunConfig,
    /// The MC-dropout ensemble of the paper's metrics (the evaluation's 32 members).
    pub ensemble: EnsembleConfig,
    /// Skip runs that capsize (a hard turn in SS7).
    pub skip_diverged: bool,
    /// The command line, kept in the model and the card.
    pub command: String,
}

impl FitPlan {
    /// The bundled recipe for a scenario: the turning-circle one for a turning scenario, the
    /// course-keeping one for every other (the rule of [`shipcast_daemon::config::bundled_model`]).
    pub fn bundled_recipe(scenario: &str) -> (TrainFile, &'static str) {
        let turning = shipcast_daemon::config::bundled_model(scenario)
            == Path::new(shipcast_daemon::config::BUNDLED_TURNING_CIRCLE);
        let (text, name) = if turning {
            (TURNING_RECIPE, "bundled turning-circle recipe")
        } else {
            (COURSE_KEEPING_RECIPE, "bundled course-keeping recipe")
        };
        let file = toml::from_str(text).expect("the bundled recipes parse (tested)");
        (file, name)
    }
}

/// The stages, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    Voyages,
    Train,
    Calibrate,
    Evaluate,
    Card,
}

impl Stage {
    pub const ALL: [Stage; 5] = [
        Stage::Voyages,
        Stage::Train,
        Stage::Calibrate,
        Stage::Evaluate,
        Stage::Card,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            Stage::Voyages => "voyages",
            Stage::Train => "train",
            Stage::Calibrate => "calibrate",
            Stage::Evaluate => "evaluate",
            Stage::Card => "card",
        }
    }

    /// 1-based position, for "stage 2/5".
    pub fn number(self) -> usize {
        Stage::ALL.iter().position(|s| *s == self).unwrap_or(0) + 1
    }
}

/// What the pipeline tells as it goes (the CLI draws a bar or logs).
pub trait Observer {
    /// A stage starts (`skipped`: its output is there and current) with a line saying what.
    fn stage(&mut self, stage: Stage, skipped: bool, what: &str);
    /// A training epoch ended; `expected` is the epochs the time limit is expected to allow.
    fn epoch(&mut self, e: &EpochReport, expected: usize);
    /// Anything else worth a line.
    fn line(&mut self, line: &str);
}

/// One set of voyages on disk: the files, and their fingerprint.
#[derive(Debug, Clone)]
struct VoyageSet {
    dir: PathBuf,
    files: Vec<PathBuf>,
    hash: String,
}

impl VoyageSet {
    fn of(dir: PathBuf, files: Vec<PathBuf>) -> Result<Self> {
        let hash = voyages_hash(&files)?;
        Ok(Self { dir, files, hash })
    }
    fn load(&self) -> Result<Vec<VoyageData>> {
        Ok(load_voyages(&self.files)?)
    }
}

/// The three sets.
#[derive(Debug, Clone)]
struct Sets {
    train: VoyageSet,
    calibration: VoyageSet,
    evaluation: VoyageSet,
}

/// The paths of a fit's directory.
#[derive(Debug, Clone)]
pub struct Layout {
    pub root: PathBuf,
}

impl Layout {
    pub fn voyages(&self, set: &str) -> PathBuf {
        self.root.join("voyages").join(set)
    }
    pub fn model(&self) -> PathBuf {
        self.root.join("model")
    }
    pub fn checkpoint(&self) -> PathBuf {
        self.model().join("checkpoint")
    }
    pub fn evaluation(&self) -> PathBuf {
        self.root.join("evaluation")
    }
    pub fn horizon(&self) -> PathBuf {
        self.evaluation().join("horizon")
    }
    pub fn ledger(&self) -> PathBuf {
        self.root.join("fit.json")
    }
}

/// Runs the pipeline into `out` (created); returns the card. Every stage whose output is
/// current is skipped; training resumes from its checkpoint.
pub fn run(plan: &FitPlan, out: &Path, obs: &mut dyn Observer) -> Result<Card> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let layout = Layout {
        root: out.to_owned(),
    };
    let mut ledger = Ledger::open(&layout.ledger())?;

    let sets = voyages_stage(plan, &layout, &mut ledger, obs)?;
    let train_key = train_stage(plan, &layout, &sets, &mut ledger, obs)?;
    let cal_key = calibrate_stage(plan, &layout, &sets, &train_key, &mut ledger, obs)?;
    let eval = evaluate_stage(plan, &layout, &sets, &cal_key, &mut ledger, obs)?;

    obs.stage(Stage::Card, false, "the model's card");
    let t = Instant::now();
    let card = card::write(plan, &layout, &ledger, &eval)?;
    ledger.finish(
        Stage::Card,
        &eval.key,
        t.elapsed().as_secs_f64(),
        serde_json::json!({}),
    )?;
    Ok(card)
}

/// Stage 1: the three sets, simulated (each file reused when it is that run already) or
/// split from the recorded voyages.
fn voyages_stage(
    plan: &FitPlan,
    layout: &Layout,
    ledger: &mut Ledger,
    obs: &mut dyn Observer,
) -> Result<Sets> {
    let t = Instant::now();
    let names = ["train", "calibration", "evaluation"];
    let sets: Vec<VoyageSet> = match &plan.voyages {
        Voyages::Simulate { scenario, seed } => {
            let s = plan.sizes;
            obs.stage(
                Stage::Voyages,
                false,
                &format!(
                    "{} voyages of {}: {} training (seed {seed}), {} calibration (seed {}), {} evaluation (seed {})",
                    s.train + s.calibration + s.evaluation,
                    scenario.config.name,
                    s.train,
                    s.calibration,
                    seed + 2,
                    s.evaluation,
                    seed + 1
                ),
            );
            let wanted = [
                (s.train, *seed),
                (s.calibration, seed + 2),
                (s.evaluation, seed + 1),
            ];
            names
                .iter()
                .zip(wanted)
                .map(|(name, (count, seed))| {
                    let dir = layout.voyages(name);
                    let (voyages, simulated) = crate::study::ensure_voyages(
                        scenario,
                        seed,
                        count,
                        &dir,
                        plan.skip_diverged,
                    )?;
                    obs.line(&format!(
                        "  {name}: {count} voyages ({simulated} simulated, {} already there)",
                        count - simulated
                    ));
                    let files = voyages
                        .iter()
                        .map(|v| dir.join(format!("{}.mcap", v.name)))
                        .collect();
                    VoyageSet::of(dir, files)
                })
                .collect::<Result<_>>()?
        }
        Voyages::Recorded { dir, seed } => {
            let files = crate::train::dataset::voyage_paths(&[dir])?;
            let sizes = Sizes::of_recorded(files.len())?;
            obs.stage(
                Stage::Voyages,
                false,
                &format!(
                    "{} recorded voyages in {}: {} training, {} calibration, {} evaluation (shuffled with seed {seed})",
                    files.len(),
                    dir.display(),
                    sizes.train,
                    sizes.calibration,
                    sizes.evaluation
                ),
            );
            // The sets stay where the recordings are; the ledger names their files.
            split_recorded(&files, sizes, *seed)
                .into_iter()
                .map(|files| VoyageSet::of(dir.clone(), files))
                .collect::<Result<_>>()?
        }
    };
    let [train, calibration, evaluation]: [VoyageSet; 3] = sets
        .try_into()
        .map_err(|_| anyhow::anyhow!("three voyage sets"))?;
    let key = ledger::key(&serde_json::json!([
        train.hash,
        calibration.hash,
        evaluation.hash
    ]));
    // A rerun that found every file in place keeps the record (and the time) of the run
    // that made them.
    if !ledger.current(Stage::Voyages, &key) {
        ledger.finish(
            Stage::Voyages,
            &key,
            t.elapsed().as_secs_f64(),
            serde_json::json!({
                "train": train.files.len(),
                "calibration": calibration.files.len(),
                "evaluation": evaluation.files.len(),
                "dirs": [&train.dir, &calibration.dir, &evaluation.dir],
                "files": [names_of(&train), names_of(&calibration), names_of(&evaluation)],
            }),
        )?;
    }
    Ok(Sets {
        train,
        calibration,
        evaluation,
    })
}

/// The file names of a set.
fn names_of(set: &VoyageSet) -> Vec<String> {
    set.files
        .iter()
        .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect()
}

/// The recorded voyages `files` in three sets of `sizes`, by a shuffle seeded with `seed`
/// (the training set first, then calibration, then evaluation; each sorted by name).
fn split_recorded(files: &[PathBuf], sizes: Sizes, seed: u64) -> [Vec<PathBuf>; 3] {
    use rand::SeedableRng;
    use rand::seq::SliceRandom;
    let mut order: Vec<PathBuf> = files.to_vec();
    order.sort();
    order.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(seed));
    let mut rest = order.into_iter();
    let mut take = |n: usize| {
        let mut v: Vec<PathBuf> = rest.by_ref().take(n).collect();
        v.sort();
        v
    };
    let train = take(sizes.train);
    let calibration = take(sizes.calibration);
    let evaluation = take(sizes.evaluation);
    [train, calibration, evaluation]
}

/// What one voyage of the daemon's tick costs (s) with this network, measured on the first
/// calibration voyage, and the time the stages after training are expected to take.
#[derive(Debug, Clone, Copy, Serialize, serde::Deserialize)]
struct Reserve {
    tick_voyage_s: f64,
    after_training_s: f64,
}

/// Stage 2: training within the budget, then the training envelope. Returns the stage's key.
fn train_stage(
    plan: &FitPlan,
    layout: &Layout,
    sets: &Sets,
    ledger: &mut Ledger,
    obs: &mut dyn Observer,
) -> Result<String> {
    let mut recipe = plan.recipe.clone();
    recipe.train.time_limit_s = None;
    let key = ledger::key(&serde_json::json!({
        "recipe": serde_json::to_value(&recipe)?,
        "budget_s": plan.budget_s,
        "train": sets.train.hash,
        "tick": format!("{:?}", plan.tick),
        "calibration": sets.calibration.files.len(),
        "evaluation": sets.evaluation.files.len(),
    }));
    let model_dir = layout.model();
    if ledger.current(Stage::Train, &key) && model_dir.join("weights.safetensors").is_file() {
        obs.stage(Stage::Train, true, "the model is trained (fit.json)");
        return Ok(key);
    }
    let ckpt = layout.checkpoint();
    // A checkpoint of another plan is not continued.
    let resuming = ledger.started(Stage::Train, &key)
        && ckpt
            .join(crate::train::checkpoint::CHECKPOINT_JSON)
            .is_file();
    if !resuming && ckpt.exists() {
        std::fs::remove_dir_all(&ckpt).with_context(|| format!("removing {}", ckpt.display()))?;
    }
    ledger.start(Stage::Train, &key)?;
    let voyages = sets.train.load()?;
    obs.stage(
        Stage::Train,
        false,
        &format!(
            "{} on {} voyages ({}), {}",
            recipe.train.architecture.as_str(),
            voyages.len(),
            plan.recipe_origin,
            if resuming {
                "resumed from its checkpoint"
            } else {
                "from scratch"
            }
        ),
    );
    let t = Instant::now();
    let mut expected = recipe.train.epochs;
    let (mut timed, mut seconds) = (0usize, 0.0f64);
    // The first epoch alone: its model measures the tick's cost.
    let reserve = match ledger.reserve() {
        Some(r) if resuming => r,
        _ => {
            let mut first = recipe.clone();
            first.train.epochs = 1;
            let (files, _, _) = crate::workflow::train_on(
                &voyages,
                sets.train.hash.clone(),
                &first,
                Some(&ckpt),
                false,
                &plan.command,
                &mut |e| obs.epoch(&e, recipe.train.epochs),
            )?;
            let r = measure_reserve(plan, sets, &files)?;
            ledger.set_reserve(&serde_json::to_value(r)?)?;
            r
        }
    };
    let spent = ledger.seconds(Stage::Voyages) + reserve.tick_voyage_s;
    let limit = (1.0 - BUDGET_MARGIN) * plan.budget_s - spent - reserve.after_training_s;
    let limit = if limit < 60.0 {
        obs.line(&format!(
            "  the budget ({:.0} s) leaves {:.0} s for training after the voyages ({:.0} s) and the calibration and evaluation ({:.0} s expected): training for 60 s; give more time (--minutes) for a better model",
            plan.budget_s,
            limit.max(0.0),
            ledger.seconds(Stage::Voyages),
            reserve.after_training_s
        ));
        60.0
    } else {
        limit
    };
    recipe.train.time_limit_s = Some(limit);
    recipe.train.anneal_fraction = recipe.train.anneal_fraction.or(Some(ANNEAL_FRACTION));
    obs.line(&format!(
        "  one voyage of the tick takes {:.1} s here: {:.0} s kept for calibration and evaluation, training gets {:.0} s",
        reserve.tick_voyage_s, reserve.after_training_s, limit
    ));
    let (files, fitted, split) = crate::workflow::train_on(
        &voyages,
        sets.train.hash.clone(),
        &recipe,
        Some(&ckpt),
        true,
        &plan.command,
        &mut |e| {
            // The epochs the limit allows at the mean epoch time so far.
            (timed, seconds) = (timed + 1, seconds + e.seconds);
            if seconds > 0.0 {
                let mean = seconds / timed as f64;
                expected = ((limit / mean) as usize).clamp(e.epoch, recipe.train.epochs);
            }
            obs.epoch(&e, expected)
        },
    )?;
    shipcast_core::model::dir::save(&model_dir, &files)?;
    let envelope = crate::workflow::envelope_dir(&model_dir, &sets.train.files)?;
    if let Some(w) = fitted.still_falling() {
        obs.line(&format!(
            "  warning: {w}; with `shipcast fit`: a larger --minutes"
        ));
    }
    ledger.finish(
        Stage::Train,
        &key,
        t.elapsed().as_secs_f64(),
        serde_json::json!({
            "fit_voyages": split.train.runs,
            "validation_voyages": split.val.runs,
            "epochs_run": fitted.epochs_run,
            "best_epoch": fitted.best_epoch,
            "best_validation_loss": fitted.best_loss,
            "stopped_early": fitted.stopped_early,
            "stopped_by_time": fitted.stopped_by_time,
            "time_limit_s": limit,
            "training_seconds": fitted.seconds,
            "still_falling": fitted.still_falling(),
            "envelope_windows": envelope.windows,
        }),
    )?;
    Ok(key)
}

/// The tick on the first calibration voyage with the first epoch's model: its cost, and from
/// it the calibration's and the evaluation's.
fn measure_reserve(
    plan: &FitPlan,
    sets: &Sets,
    files: &shipcast_core::model::dir::ModelFiles,
) -> Result<Reserve> {
    let model = shipcast_daemon::tick::Model::from_files(files, [0; 16]);
    let first = crate::train::dataset::load_voyages(&sets.calibration.files[..1])?;
    let mut cfg = plan.tick.clone();
    cfg.baselines = false;
    cfg.verification = false;
    let opts = cfg.options(&model, true);
    // A cold first voyage took 27 % longer than the ones after it (13.2 against 10.3–10.9 s,
    // 17.2 against 13–14 s): the voyage once with one forecast scored warms the tick up.
    let warm = crate::horizon::HorizonOptions {
        score_every: usize::MAX,
        ..opts.clone()
    };
    crate::horizon::run(&model, &first, &warm)?;
    let t = Instant::now();
    crate::horizon::run(&model, &first, &opts)?;
    let tick_voyage_s = t.elapsed().as_secs_f64();
    // The calibration and the horizon evaluation tick every voyage once; the paper's metrics
    // (open loop over the whole voyage, 32 members, and the FIR's fit) cost about a tenth of
    // that per evaluation voyage. On this project's 2-core virtual machine the speed also
    // drifts within a fit: measured warm at 10.7 s, the calibration's and evaluation's
    // voyages then took 13.7–15 s (and 11.6 s cold, then 12.5–15 s, in another): 30 % to spare.
    let voyages = (sets.calibration.files.len() + sets.evaluation.files.len()) as f64;
    let after_training_s =
        SPARE * tick_voyage_s * (voyages + 0.1 * sets.evaluation.files.len() as f64);
    Ok(Reserve {
        tick_voyage_s,
        after_training_s,
    })
}

/// Stage 3: the σ calibration on the calibration voyages. Returns the stage's key.
fn calibrate_stage(
    plan: &FitPlan,
    layout: &Layout,
    sets: &Sets,
    train_key: &str,
    ledger: &mut Ledger,
    obs: &mut dyn Observer,
) -> Result<String> {
    // The smoothing is part of what makes the block: a calibration fitted before it (or with
    // another window) is not current.
    let key = ledger::key(&serde_json::json!([
        train_key,
        sets.calibration.hash,
        format!("{:?}", plan.tick),
        crate::horizon::SMOOTH_S
    ]));
    if ledger.current(Stage::Calibrate, &key) {
        obs.stage(Stage::Calibrate, true, "σ is calibrated (fit.json)");
        return Ok(key);
    }
    obs.stage(
        Stage::Calibrate,
        false,
        &format!(
            "σ on {} calibration voyages, N = {}, every {} ticks",
            sets.calibration.files.len(),
            plan.tick.members,
            plan.tick.score_every
        ),
    );
    let t = Instant::now();
    let block = crate::horizon::calibrate_dir(
        &layout.model(),
        &sets.calibration.files,
        &plan.tick,
        CalibrationMethod::ConformalQ95,
        &CalibrationSource::Received,
        serde_json::json!({
            "note": format!("shipcast fit: {}", plan.command),
            "voyages_dir": sets.calibration.dir.display().to_string(),
        }),
    )?;
    ledger.finish(
        Stage::Calibrate,
        &key,
        t.elapsed().as_secs_f64(),
        serde_json::json!({ "voyages": block.voyages, "forecasts": block.forecasts }),
    )?;
    Ok(key)
}

/// One DoF's median L2 over the evaluation voyages, the model's and the FIR's (over the whole
/// voyage, and once the daemon's warm-up is over).
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct L2Row {
    pub dof: String,
    pub unit: String,
    pub model: f64,
    pub fir: f64,
    pub model_after_warmup: Option<f64>,
    pub fir_after_warmup: Option<f64>,
}

/// What the evaluation stage gives the card.
pub(crate) struct Evaluated {
    key: String,
    voyages: usize,
    l2: Vec<L2Row>,
    horizon: serde_json::Value,
}

/// The L2 rows of the paper's report.
fn l2_rows(r: &crate::eval::report::Report) -> Result<Vec<L2Row>> {
    let base = r
        .baseline
        .as_ref()
        .context("the evaluation has no FIR baseline")?;
    Ok(r.model
        .summary
        .iter()
        .zip(&base.summary)
        .map(|(m, b)| L2Row {
            dof: m.dof.clone(),
            unit: m.unit.clone(),
            model: m.l2.median,
            fir: b.l2.median,
            model_after_warmup: m.l2_after_warmup.as_ref().map(|q| q.median),
            fir_after_warmup: b.l2_after_warmup.as_ref().map(|q| q.median),
        })
        .collect())
}

/// Stage 4: the paper's metrics against the FIR baseline, and the daemon's tick by lead, on
/// the evaluation voyages.
fn evaluate_stage(
    plan: &FitPlan,
    layout: &Layout,
    sets: &Sets,
    cal_key: &str,
    ledger: &mut Ledger,
    obs: &mut dyn Observer,
) -> Result<Evaluated> {
    let key = ledger::key(&serde_json::json!([
        cal_key,
        sets.evaluation.hash,
        format!("{:?} {:?}", plan.tick, plan.ensemble)
    ]));
    let horizon_path = layout.horizon().join("horizon.json");
    let read = |ledger: &Ledger| -> Result<Evaluated> {
        let detail = &ledger
            .get(Stage::Evaluate)
            .context("the ledger has no evaluation")?
            .detail;
        let horizon = serde_json::from_slice(
            &std::fs::read(&horizon_path)
                .with_context(|| format!("reading {}", horizon_path.display()))?,
        )
        .with_context(|| horizon_path.display().to_string())?;
        Ok(Evaluated {
            key: key.clone(),
            voyages: serde_json::from_value(detail["voyages"].clone())?,
            l2: serde_json::from_value(detail["l2"].clone())?,
            horizon,
        })
    };
    if ledger.current(Stage::Evaluate, &key)
        && let Ok(e) = read(ledger)
    {
        obs.stage(Stage::Evaluate, true, "the evaluation is there (fit.json)");
        return Ok(e);
    }
    obs.stage(
        Stage::Evaluate,
        false,
        &format!(
            "{} held-out voyages: the paper's metrics ({} members) against the FIR, the tick by lead (N = {})",
            sets.evaluation.files.len(),
            plan.ensemble.members,
            plan.tick.members
        ),
    );
    let t = Instant::now();
    let files = shipcast_core::model::dir::load(&layout.model())?;
    let voyages = sets.evaluation.load()?;
    let train = sets.train.load()?;
    let preds = crate::workflow::predict_voyages(&files, &voyages, &plan.ensemble)?;
    let baseline = crate::workflow::baseline_predictions(
        &files,
        &train,
        &voyages,
        &crate::eval::baseline::FirConfig::default(),
    )?;
    drop(train);
    let paper = crate::eval::evaluate_with_warmup(
        &preds,
        &crate::workflow::dofs(&files.meta),
        Some(&baseline),
        &layout.evaluation(),
        Some(plan.tick.warmup_s),
    )?;
    if let Some(svg) = crate::eval::report::loss_curve(&files.meta.training) {
        let p = layout.evaluation().join("loss.svg");
        std::fs::write(&p, svg).with_context(|| format!("writing {}", p.display()))?;
    }
    obs.line("  the paper's metrics done; the tick by lead");
    let mut cfg = plan.tick.clone();
    cfg.baselines = false;
    let (model, opts) = cfg.load(&layout.model())?;
    let report = crate::horizon::run(&model, &voyages, &opts)?;
    crate::horizon::write(&report, &layout.horizon())?;
    ledger.finish(
        Stage::Evaluate,
        &key,
        t.elapsed().as_secs_f64(),
        serde_json::json!({
            "voyages": paper.voyages,
            "l2": l2_rows(&paper)?,
            "forecasts": report.forecasts,
        }),
    )?;
    read(ledger)
}
