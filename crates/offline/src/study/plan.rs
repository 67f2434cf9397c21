//! The study's configuration (`config/study/*.toml`) and the plan it makes: which models
//! (scenario × frame × probes × training runs) and which voyages they need.

use super::*;

/// A study file (`config/study/*.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyConfig {
    /// One line for people: what this configuration is and how it departs from the paper.
    #[serde(default)]
    pub description: String,
    pub data: StudyData,
    pub matrix: Matrix,
    pub inputs: Inputs,
    /// Training settings of every model (the `[train]` table of a training file).
    pub train: TrainConfig,
    #[serde(default)]
    pub schedule: Schedule,
    /// The MC-dropout ensemble every model is evaluated with.
    #[serde(default)]
    pub ensemble: EnsembleConfig,
    /// The linear FIR baseline evaluated beside every model.
    #[serde(default)]
    pub baseline: FirConfig,
    /// The scenarios, each with its own matrix (`[[scenario]]`).
    #[serde(rename = "scenario")]
    pub scenarios: Vec<StudyScenario>,
}

/// The voyages.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyData {
    /// Seed of the training voyages (run i: the sea seeded by SplitMix64(seed, i)). Default 1.
    #[serde(default = "one")]
    pub train_seed: u64,
    /// Seed of the validation voyages; must differ from `train_seed`. Default 2.
    #[serde(default = "two")]
    pub validation_seed: u64,
    /// Held-out validation voyages per scenario, the same for every model. Paper: 1000.
    pub validation_voyages: usize,
    /// Where voyages and models go, relative to the study directory. Default `data`.
    #[serde(default = "data_dir")]
    pub dir: PathBuf,
}

pub(super) fn one() -> u64 {
    1
}
pub(super) fn two() -> u64 {
    2
}
pub(super) fn data_dir() -> PathBuf {
    PathBuf::from("data")
}

/// Which models are trained.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Matrix {
    /// Training-set sizes (runs), ascending, each ≥ 2. Paper: 10, 20, 40, 80, 160, 320, 640.
    pub runs: Vec<usize>,
    /// Probe counts, ascending. Paper: 1, 3, 9, 27.
    pub probes: Vec<usize>,
    /// The frame of the main matrix. Default `estimated` (the paper's).
    #[serde(default = "estimated")]
    pub frame: FrameMode,
    /// The frame of the comparison models; none for no comparison. Default `actual`.
    #[serde(default = "actual")]
    pub compare_frame: Option<FrameMode>,
    /// Probe counts of the comparison models (each in `probes`). Default [27].
    #[serde(default = "k27")]
    pub compare_probes: Vec<usize>,
    /// Training-set sizes of the comparison models (each in `runs`). Default: all of `runs`.
    #[serde(default)]
    pub compare_runs: Option<Vec<usize>>,
    /// Sizes whose PDFs and time histories go into the report (each in `runs`). Default
    /// [10, 80, 640] (the paper's).
    #[serde(default = "detail")]
    pub detail_runs: Vec<usize>,
    /// The probe count of those figures (in `probes`). Default 27.
    #[serde(default = "twenty_seven")]
    pub detail_probes: usize,
}

pub(super) fn estimated() -> FrameMode {
    FrameMode::Estimated
}
pub(super) fn actual() -> Option<FrameMode> {
    Some(FrameMode::Actual)
}
pub(super) fn k27() -> Vec<usize> {
    vec![27]
}
pub(super) fn detail() -> Vec<usize> {
    vec![10, 80, 640]
}
pub(super) fn twenty_seven() -> usize {
    27
}

/// The inputs of every model (the `[data]` table of a training file, without the counts).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Inputs {
    /// Peak period of the sea (s), for the probe extents. Paper: 15.
    pub tp: f64,
    /// The probes span ±this many nominal wavelengths about the CG. Default 0.5.
    #[serde(default = "half")]
    pub half_extent_wavelengths: f64,
    /// Share of each training set held out for early stopping, in [0, 1). Default 0.2.
    #[serde(default = "fifth")]
    pub validation_fraction: f64,
    /// Seed of that split. Default 0.
    #[serde(default)]
    pub split_seed: u64,
}

pub(super) fn half() -> f64 {
    0.5
}
pub(super) fn fifth() -> f64 {
    0.2
}

/// How long each model trains.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Schedule {
    /// At least this many Adam updates: a model whose `train.epochs` would give fewer (small
    /// training sets have few batches per epoch) trains `ceil(min_updates / batches)` epochs
    /// instead. 0 (the default, the paper's) keeps `train.epochs` for every size.
    #[serde(default)]
    pub min_updates: usize,
}

/// One scenario of the study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyScenario {
    /// A built-in scenario (`course-keeping`, `turning-circle`); or give `path`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub builtin: Option<String>,
    /// A scenario file, relative to the study file's directory.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path: Option<PathBuf>,
    /// `course_keeping` (yaw last) or `turning` (yaw rate last).
    pub outputs: Outputs,
    /// Skip runs that capsize (the hard SS7 turn) instead of failing; the sets are then
    /// conditioned on survival. Default false.
    #[serde(default)]
    pub skip_diverged: bool,
}

impl StudyConfig {
    /// Reads and checks a study file.
    pub fn load(path: &Path) -> Result<Self, StudyError> {
        let text = std::fs::read_to_string(path).map_err(io("reading study config", path))?;
        let mut c: Self = toml::from_str(&text).map_err(|e| StudyError::Config {
            path: path.to_owned(),
            why: e.to_string(),
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        for s in &mut c.scenarios {
            if let Some(p) = &s.path {
                s.path = Some(dir.join(p));
            }
        }
        c.validate().map_err(|why| StudyError::Config {
            path: path.to_owned(),
            why,
        })?;
        Ok(c)
    }

    /// Checks every key against the others; the message names the key.
    pub fn validate(&self) -> Result<(), String> {
        let m = &self.matrix;
        let ascending = |v: &[usize]| v.windows(2).all(|w| w[0] < w[1]);
        if m.runs.is_empty() || !ascending(&m.runs) || m.runs[0] < 2 {
            return Err(format!(
                "matrix.runs = {:?}: expected ascending sizes, each ≥ 2 (a validation split needs two runs)",
                m.runs
            ));
        }
        if m.probes.is_empty()
            || !ascending(&m.probes)
            || m.probes[0] == 0
            || m.probes.iter().any(|&k| k > MAX_PROBES)
        {
            return Err(format!(
                "matrix.probes = {:?}: expected ascending counts in 1..={MAX_PROBES}",
                m.probes
            ));
        }
        let within = |key: &str, v: &[usize], of: &[usize]| {
            v.iter()
                .find(|x| !of.contains(x))
                .map_or(Ok(()), |x| Err(format!("{key}: {x} is not in {of:?}")))
        };
        within("matrix.compare_probes", &m.compare_probes, &m.probes)?;
        within("matrix.compare_runs", self.compare_runs(), &m.runs)?;
        within("matrix.detail_runs", &m.detail_runs, &m.runs)?;
        within("matrix.detail_probes", &[m.detail_probes], &m.probes)?;
        if m.compare_frame == Some(m.frame) {
            return Err("matrix.compare_frame equals matrix.frame".into());
        }
        if self.data.validation_voyages == 0 {
            return Err("data.validation_voyages = 0, expected at least 1".into());
        }
        if self.data.train_seed == self.data.validation_seed {
            return Err(format!(
                "data.validation_seed = data.train_seed = {}: the validation seas would repeat the training seas",
                self.data.train_seed
            ));
        }
        let i = &self.inputs;
        if !(i.tp.is_finite() && i.tp > 0.0) {
            return Err(format!("inputs.tp = {}, expected > 0", i.tp));
        }
        if !(0.0..1.0).contains(&i.validation_fraction) || i.validation_fraction == 0.0 {
            return Err(format!(
                "inputs.validation_fraction = {}, expected in (0, 1)",
                i.validation_fraction
            ));
        }
        if !(i.half_extent_wavelengths.is_finite() && i.half_extent_wavelengths >= 0.0) {
            return Err(format!(
                "inputs.half_extent_wavelengths = {}, expected ≥ 0",
                i.half_extent_wavelengths
            ));
        }
        self.train.validate().map_err(|e| format!("train: {e}"))?;
        if self.ensemble.members == 0 {
            return Err("ensemble.members = 0".into());
        }
        if self.scenarios.is_empty() {
            return Err("no [[scenario]]".into());
        }
        let mut labels = Vec::new();
        for (n, s) in self.scenarios.iter().enumerate() {
            if s.builtin.is_some() == s.path.is_some() {
                return Err(format!(
                    "scenario {n}: give exactly one of `builtin` and `path`"
                ));
            }
            let l = self.load_scenario(n).map_err(|e| e.to_string())?;
            if labels.contains(&l.config.name) {
                return Err(format!(
                    "scenario {n}: name {} appears twice",
                    l.config.name
                ));
            }
            labels.push(l.config.name.clone());
        }
        Ok(())
    }

    /// The comparison sizes (default: every size).
    pub fn compare_runs(&self) -> &[usize] {
        self.matrix
            .compare_runs
            .as_deref()
            .unwrap_or(&self.matrix.runs)
    }

    pub(super) fn load_scenario(&self, n: usize) -> Result<Scenario, StudyError> {
        let s = &self.scenarios[n];
        let r = match (&s.builtin, &s.path) {
            (Some(b), _) => Scenario::builtin(b),
            (None, Some(p)) => Scenario::load(p),
            (None, None) => {
                return Err(StudyError::Data {
                    scenario: format!("{n}"),
                    why: "no builtin or path".into(),
                });
            }
        };
        r.map_err(|e| StudyError::Data {
            scenario: format!("{n}"),
            why: e.to_string(),
        })
    }

    /// The models of the study, in training order: by size, then scenario, then the main
    /// frame's probe counts, then the comparison frame's (so a study cut short has every
    /// scenario at the smaller sizes).
    pub fn plan(&self) -> Vec<ModelKey> {
        let m = &self.matrix;
        let mut out = Vec::new();
        for &runs in &m.runs {
            for scenario in 0..self.scenarios.len() {
                for &probes in &m.probes {
                    out.push(ModelKey {
                        scenario,
                        frame: m.frame,
                        probes,
                        runs,
                    });
                }
                if let Some(frame) = m.compare_frame
                    && self.compare_runs().contains(&runs)
                {
                    for &probes in &m.compare_probes {
                        out.push(ModelKey {
                            scenario,
                            frame,
                            probes,
                            runs,
                        });
                    }
                }
            }
        }
        out
    }

    /// Fit voyages of a training set of `runs` runs (the rest is held out for early stopping).
    pub fn fit_runs(&self, runs: usize) -> usize {
        let (fit, _) = crate::train::dataset::split_indices(
            runs,
            self.inputs.validation_fraction,
            self.inputs.split_seed,
        );
        fit.len()
    }

    /// Epochs of a model trained on `runs` runs ([`Schedule::min_updates`]).
    pub fn epochs(&self, runs: usize) -> usize {
        let batches = self.fit_runs(runs).div_ceil(self.train.batch_size).max(1);
        self.train
            .epochs
            .max(self.schedule.min_updates.div_ceil(batches))
    }

    /// The training file of one model.
    pub fn train_file(&self, key: &ModelKey) -> TrainFile {
        TrainFile {
            data: DataConfig {
                outputs: self.scenarios[key.scenario].outputs,
                frame: key.frame,
                tp: self.inputs.tp,
                probes: ProbeConfig {
                    half_extent_wavelengths: self.inputs.half_extent_wavelengths,
                    ..ProbeConfig::new(key.probes)
                },
                conditions: Vec::new(),
                about: Default::default(),
                validation_fraction: self.inputs.validation_fraction,
                split_seed: self.inputs.split_seed,
            },
            train: TrainConfig {
                epochs: self.epochs(key.runs),
                ..self.train.clone()
            },
        }
    }
}

/// One model of the study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ModelKey {
    /// Index into [`StudyConfig::scenarios`].
    pub scenario: usize,
    pub frame: FrameMode,
    pub probes: usize,
    pub runs: usize,
}

impl ModelKey {
    /// Directory name within the scenario's model directory: `estimated-k27-n0640`.
    pub fn dir_name(&self) -> String {
        format!(
            "{}-k{:02}-n{:04}",
            self.frame.as_str(),
            self.probes,
            self.runs
        )
    }
}
