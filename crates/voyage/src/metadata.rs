//! What a voyage is: its kind, the scenario that made it and free-form records
//! ([`VoyageMetadata`], the MCAP metadata records).

use mcap::records::Metadata;
use std::collections::BTreeMap;
use std::fmt;

use super::*;

/// Where a voyage's data came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VoyageKind {
    /// Written by the simulator; `log_time` is data time.
    Simulated,
    /// Recorded live by the daemon; `log_time` may be receive time.
    Recorded,
    /// Recorded while replaying another voyage; `log_time` is data time.
    Replayed,
    /// Converted from other data (LAMP, CFD, model tests, full scale); `log_time` is data time.
    Converted,
}

impl VoyageKind {
    /// The name stored in the `shipcast` record (`simulated`, `recorded`, …).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Simulated => "simulated",
            Self::Recorded => "recorded",
            Self::Replayed => "replayed",
            Self::Converted => "converted",
        }
    }

    pub(super) fn parse(s: &str) -> Option<Self> {
        [
            Self::Simulated,
            Self::Recorded,
            Self::Replayed,
            Self::Converted,
        ]
        .into_iter()
        .find(|k| k.as_str() == s)
    }

    /// Whether `log_time` must equal the data time `t`.
    pub(super) fn log_time_is_data_time(self) -> bool {
        self != Self::Recorded
    }
}

impl fmt::Display for VoyageKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The scenario of a simulated voyage (metadata record `scenario`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScenarioRecord {
    /// Scenario name (key `name`), e.g. `ck-135`.
    pub name: String,
    /// The scenario file's TOML text, as it was (key `toml`).
    pub toml: String,
    /// Seed of the run's random generator (key `seed`, decimal).
    pub seed: u64,
    /// Index of the run within the scenario (key `run`, decimal).
    pub run: u32,
}

/// What a voyage is: its kind, the scenario, and free-form metadata records.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VoyageMetadata {
    /// Where the data came from.
    pub kind: VoyageKind,
    /// Version of shipcast that wrote the file (key `version` of record `shipcast`). The
    /// writer stores its own version whatever this says; the reader fills it from the file.
    pub writer_version: String,
    /// The scenario, for simulated voyages.
    pub scenario: Option<ScenarioRecord>,
    /// Other records by name, each a string map (e.g. `config`, `model`). The names
    /// `shipcast` and `scenario` are reserved.
    pub extra: BTreeMap<String, BTreeMap<String, String>>,
}

impl VoyageMetadata {
    /// Metadata of the given kind with no scenario and no extra records.
    pub fn new(kind: VoyageKind) -> Self {
        Self {
            kind,
            writer_version: env!("CARGO_PKG_VERSION").to_string(),
            scenario: None,
            extra: BTreeMap::new(),
        }
    }

    /// Metadata of a simulated voyage of `scenario`.
    pub fn simulated(scenario: ScenarioRecord) -> Self {
        Self {
            scenario: Some(scenario),
            ..Self::new(VoyageKind::Simulated)
        }
    }

    /// Adds (or replaces) a free-form record.
    pub fn with_record(
        mut self,
        name: impl Into<String>,
        record: BTreeMap<String, String>,
    ) -> Self {
        self.extra.insert(name.into(), record);
        self
    }

    pub(super) fn records(&self) -> Vec<Metadata> {
        let mut out = vec![Metadata {
            name: SHIPCAST_RECORD.to_string(),
            metadata: BTreeMap::from([
                ("format".to_string(), FORMAT_VERSION.to_string()),
                ("version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
                ("kind".to_string(), self.kind.as_str().to_string()),
            ]),
        }];
        if let Some(s) = &self.scenario {
            out.push(Metadata {
                name: SCENARIO_RECORD.to_string(),
                metadata: BTreeMap::from([
                    ("name".to_string(), s.name.clone()),
                    ("toml".to_string(), s.toml.clone()),
                    ("seed".to_string(), s.seed.to_string()),
                    ("run".to_string(), s.run.to_string()),
                ]),
            });
        }
        for (name, record) in &self.extra {
            out.push(Metadata {
                name: name.clone(),
                metadata: record.clone(),
            });
        }
        out
    }

    /// Builds the metadata from the records of a file.
    pub(super) fn from_records(
        mut records: BTreeMap<String, BTreeMap<String, String>>,
    ) -> Result<Self, ReadErrorKind> {
        let bad = |record: &'static str, detail: String| ReadErrorKind::Metadata { record, detail };
        let mut shipcast = records
            .remove(SHIPCAST_RECORD)
            .ok_or(ReadErrorKind::NotShipcast)?;
        let take = |map: &mut BTreeMap<String, String>, rec: &'static str, key: &str| {
            map.remove(key)
                .ok_or_else(|| bad(rec, format!("key {key} is missing")))
        };
        let format = take(&mut shipcast, SHIPCAST_RECORD, "format")?;
        if format != FORMAT_VERSION.to_string() {
            return Err(bad(
                SHIPCAST_RECORD,
                format!("format {format:?} is not supported (this build reads {FORMAT_VERSION})"),
            ));
        }
        let writer_version = take(&mut shipcast, SHIPCAST_RECORD, "version")?;
        let kind_text = take(&mut shipcast, SHIPCAST_RECORD, "kind")?;
        let kind = VoyageKind::parse(&kind_text).ok_or_else(|| {
            bad(
                SHIPCAST_RECORD,
                format!(
                    "kind {kind_text:?} is unknown (simulated, recorded, replayed or converted)"
                ),
            )
        })?;
        if let Some(key) = shipcast.keys().next() {
            return Err(bad(SHIPCAST_RECORD, format!("key {key} is unknown")));
        }
        let scenario = match records.remove(SCENARIO_RECORD) {
            None => None,
            Some(mut s) => {
                let name = take(&mut s, SCENARIO_RECORD, "name")?;
                let toml = take(&mut s, SCENARIO_RECORD, "toml")?;
                let seed_text = take(&mut s, SCENARIO_RECORD, "seed")?;
                let run_text = take(&mut s, SCENARIO_RECORD, "run")?;
                let seed = seed_text.parse().map_err(|_| {
                    bad(
                        SCENARIO_RECORD,
                        format!("seed {seed_text:?} is not an unsigned integer"),
                    )
                })?;
                let run = run_text.parse().map_err(|_| {
                    bad(
                        SCENARIO_RECORD,
                        format!("run {run_text:?} is not an unsigned integer"),
                    )
                })?;
                if let Some(key) = s.keys().next() {
                    return Err(bad(SCENARIO_RECORD, format!("key {key} is unknown")));
                }
                Some(ScenarioRecord {
                    name,
                    toml,
                    seed,
                    run,
                })
            }
        };
        Ok(Self {
            kind,
            writer_version,
            scenario,
            extra: records,
        })
    }
}
