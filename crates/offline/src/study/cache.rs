//! The study's data cache: voyages reused when their metadata say they are the run wanted,
//! model entries and keys as JSON under the data directory.

use super::*;

/// SHA-256 (hex) of `v`'s JSON text: the key of a cached model, and of a fit's stage.
pub(crate) fn sha(v: &serde_json::Value) -> String {
    Sha256::digest(v.to_string().as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

pub(super) fn write_json<T: Serialize>(path: &Path, v: &T) -> Result<(), StudyError> {
    let text = serde_json::to_string_pretty(v).map_err(|source| StudyError::Json {
        what: format!("serialising {}", path.display()),
        source,
    })?;
    std::fs::write(path, text).map_err(io("writing", path))
}

pub(super) fn read_entry(path: &Path) -> Option<ModelEntry> {
    let text = std::fs::read_to_string(path).ok()?;
    serde_json::from_str(&text).ok()
}

/// The first `count` voyages of `scenario` with `seed` in run order, from `dir` where a file
/// is that run (its metadata: same scenario text, seed and run), simulated (all threads)
/// otherwise. Runs that capsize are skipped when `skip_diverged`, else an error. Returns the
/// voyages and how many of them were simulated (runs simulated beyond `count` are kept on disk
/// for a larger study but not counted).
pub fn ensure_voyages(
    scenario: &Scenario,
    seed: u64,
    count: usize,
    dir: &Path,
    skip_diverged: bool,
) -> Result<(Vec<VoyageData>, usize), StudyError> {
    std::fs::create_dir_all(dir).map_err(io("creating voyage directory", dir))?;
    let name = scenario.config.name.clone();
    let mut out: Vec<VoyageData> = Vec::with_capacity(count);
    let mut simulated = 0;
    let mut next: u64 = 0;
    while out.len() < count {
        let want = (count - out.len()) as u64;
        // A little extra in a set that skips capsized runs.
        let batch = if skip_diverged {
            want + want / 50 + 1
        } else {
            want
        };
        let runs: Vec<u64> = (next..next + batch).collect();
        next += batch;
        if next > 4 * count as u64 + 100 {
            return Err(StudyError::Data {
                scenario: name,
                why: format!("fewer than {count} of {next} runs survived"),
            });
        }
        let got: Vec<Result<Option<(VoyageData, bool)>, StudyError>> = runs
            .par_iter()
            .map(|&i| {
                let path = dir.join(format!("{name}-{i:04}.mcap"));
                if let Some(v) = reuse(&path, scenario, seed, i) {
                    return Ok(Some((v, false)));
                }
                let run = match scenario.run(seed, i) {
                    Ok(r) => r,
                    Err(e)
                        if skip_diverged
                            && shipcast_core::vessel::validation::is_divergence(&e) =>
                    {
                        return Ok(None);
                    }
                    Err(e) => {
                        return Err(StudyError::Simulate {
                            scenario: name.clone(),
                            run: i,
                            why: e.to_string(),
                        });
                    }
                };
                shipcast_voyage::write_voyage(&path, scenario, seed, i, &run).map_err(|e| {
                    StudyError::Simulate {
                        scenario: name.clone(),
                        run: i,
                        why: format!("{e:#}"),
                    }
                })?;
                let v = crate::train::dataset::load_voyage(&path).map_err(|e| {
                    StudyError::Simulate {
                        scenario: name.clone(),
                        run: i,
                        why: e.to_string(),
                    }
                })?;
                Ok(Some((v, true)))
            })
            .collect();
        for g in got {
            if let Some((v, sim)) = g?
                && out.len() < count
            {
                out.push(v);
                simulated += usize::from(sim);
            }
        }
    }
    Ok((out, simulated))
}

/// The voyage at `path` if it is run `run` of `scenario` with `seed`.
pub(super) fn reuse(path: &Path, scenario: &Scenario, seed: u64, run: u64) -> Option<VoyageData> {
    if !path.exists() {
        return None;
    }
    let v = Voyage::read(path).ok()?;
    let sc = v.metadata.scenario.as_ref()?;
    if sc.toml != scenario.source || sc.seed != seed || u64::from(sc.run) != run {
        return None;
    }
    VoyageData::from_voyage(v).ok()
}
