//! The fit's ledger (`fit.json`): for each stage, the key of what it was made from, whether it
//! finished, its wall time and its figures. Written whole after every change (to a temporary
//! file, then renamed), so a kill leaves the last finished stage recorded.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use super::Stage;

/// One stage's record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageRecord {
    /// SHA-256 over what the stage was made from (its inputs and the keys before it).
    pub key: String,
    /// Whether it finished (a started one may be resumed: training).
    pub finished: bool,
    /// Wall seconds of the run that finished it (0 while started).
    pub seconds: f64,
    /// UTC time it finished.
    #[serde(default)]
    pub at: String,
    /// Its figures.
    #[serde(default)]
    pub detail: serde_json::Value,
}

/// `fit.json`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Ledger {
    #[serde(default)]
    pub stages: BTreeMap<String, StageRecord>,
    /// The tick's measured cost and the time kept for the stages after training.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reserve: Option<serde_json::Value>,
    #[serde(skip)]
    path: PathBuf,
}

/// The key of `v`: SHA-256 (hex) of its JSON text (the study's cache key).
pub fn key(v: &serde_json::Value) -> String {
    crate::study::sha(v)
}

impl Ledger {
    /// The ledger at `path`, or an empty one if there is none yet. A ledger that does not
    /// parse is an error naming the file (delete it to start over).
    pub fn open(path: &Path) -> Result<Self> {
        let mut l: Ledger = match std::fs::read(path) {
            Ok(bytes) => serde_json::from_slice(&bytes).with_context(|| {
                format!(
                    "{}: not a fit ledger (delete it to redo every stage)",
                    path.display()
                )
            })?,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ledger::default(),
            Err(e) => return Err(e).with_context(|| format!("reading {}", path.display())),
        };
        l.path = path.to_owned();
        Ok(l)
    }

    /// Whether `stage` finished with `key`.
    pub fn current(&self, stage: Stage, key: &str) -> bool {
        self.stages
            .get(stage.as_str())
            .is_some_and(|r| r.finished && r.key == key)
    }

    /// Whether `stage` was started (or finished) with `key`.
    pub fn started(&self, stage: Stage, key: &str) -> bool {
        self.stages
            .get(stage.as_str())
            .is_some_and(|r| r.key == key)
    }

    /// The wall seconds of a finished stage (0 if not finished).
    pub fn seconds(&self, stage: Stage) -> f64 {
        self.stages
            .get(stage.as_str())
            .filter(|r| r.finished)
            .map_or(0.0, |r| r.seconds)
    }

    /// The record of `stage`, if any.
    pub fn get(&self, stage: Stage) -> Option<&StageRecord> {
        self.stages.get(stage.as_str())
    }

    /// Records `stage` as started with `key`; every stage after it is forgotten (their inputs
    /// are about to change).
    pub fn start(&mut self, stage: Stage, key: &str) -> Result<()> {
        if !self.started(stage, key) {
            self.reserve = None;
        }
        self.forget_after(stage);
        self.stages.insert(
            stage.as_str().to_owned(),
            StageRecord {
                key: key.to_owned(),
                finished: false,
                seconds: 0.0,
                at: String::new(),
                detail: serde_json::Value::Null,
            },
        );
        self.save()
    }

    /// Records `stage` as finished with `key`, `seconds` and its figures; when its key changed,
    /// every stage after it is forgotten.
    pub fn finish(
        &mut self,
        stage: Stage,
        key: &str,
        seconds: f64,
        detail: serde_json::Value,
    ) -> Result<()> {
        if !self.started(stage, key) {
            self.forget_after(stage);
        }
        self.stages.insert(
            stage.as_str().to_owned(),
            StageRecord {
                key: key.to_owned(),
                finished: true,
                seconds,
                at: shipcast_daemon::recorder::utc_stamp(std::time::SystemTime::now()),
                detail,
            },
        );
        self.save()
    }

    /// The training's measured reserve (kept so a resumed training gets the same time limit).
    pub fn reserve<T: for<'de> Deserialize<'de>>(&self) -> Option<T> {
        self.reserve
            .as_ref()
            .and_then(|v| serde_json::from_value(v.clone()).ok())
    }

    pub fn set_reserve(&mut self, v: &serde_json::Value) -> Result<()> {
        self.reserve = Some(v.clone());
        self.save()
    }

    fn forget_after(&mut self, stage: Stage) {
        for later in Stage::ALL.iter().filter(|s| s.number() > stage.number()) {
            self.stages.remove(later.as_str());
        }
    }

    fn save(&self) -> Result<()> {
        let tmp = self.path.with_extension("json.tmp");
        let text = serde_json::to_string_pretty(self)?;
        std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
        std::fs::rename(&tmp, &self.path)
            .with_context(|| format!("renaming {} to {}", tmp.display(), self.path.display()))
    }
}
