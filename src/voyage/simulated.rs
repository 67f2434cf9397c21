//! Voyages from the simulator: a simulated run written as an MCAP voyage (ship states, the
//! true wave field, the scenario's sensor records interleaved by data time), and the ship-state
//! message of a simulator sample. Used by `shipcast simulate`, the study, the demo and the tests.

use std::path::Path;

use anyhow::{Context, Result};

use crate::msg::{ShipStateJson, WaveFieldJson};
use crate::vessel::scenario::Scenario;
use crate::vessel::sim::{Run, Sample};

use super::{ScenarioRecord, VoyageMetadata, VoyageWriter, WAVE_RECORD_PERIOD};

/// The ship state message of a simulator sample.
pub fn ship_state_json(s: &Sample, seq: u64) -> ShipStateJson {
    ShipStateJson {
        version: crate::msg::SHIP_STATE_VERSION,
        seq,
        t: s.t,
        x: s.x,
        y: s.y,
        z: s.z,
        roll: s.roll,
        pitch: s.pitch,
        yaw: s.yaw,
        u: s.u,
        v: s.v,
        w: s.w,
        p: s.p,
        q: s.q,
        r: s.r,
        rudder: s.rudder,
        validity: crate::msg::validity::ALL,
    }
}

/// Writes one simulated run as a voyage.
pub fn write_voyage(
    path: &Path,
    scenario: &Scenario,
    seed: u64,
    index: u64,
    run: &Run,
) -> Result<()> {
    let meta = VoyageMetadata::simulated(ScenarioRecord {
        name: scenario.config.name.clone(),
        toml: scenario.source.clone(),
        seed,
        run: u32::try_from(index).context("run index above 2³²")?,
    });
    let mut w = VoyageWriter::create(path, &meta)
        .with_context(|| format!("creating voyage {}", path.display()))?;
    let mut wave = WaveFieldJson::from_field(&run.field, 0, 0.0);
    if let Some(sea) = &scenario.config.sea {
        wave.hs = Some(sea.spectrum.hs());
        wave.tp = Some(sea.spectrum.tp());
        wave.heading = Some(sea.heading_deg.to_radians());
    }
    w.write_wave_field(&wave)?;
    let sensor: Vec<crate::msg::WaveSampleJson> = scenario
        .sensor_samples(seed, index, run)
        .unwrap_or_default()
        .iter()
        .map(crate::msg::WaveSampleJson::from)
        .collect();
    let mut records = crate::msg::batch_samples(&sensor, WAVE_RECORD_PERIOD).into_iter();
    let mut next = records.next();
    for (i, s) in run.samples.iter().enumerate() {
        w.write_ship_state(&ship_state_json(s, i as u64))?;
        // Interleaved by data time, so a file-order reader sees them as they happened.
        while let Some(r) = next.take_if(|r| r.t <= s.t) {
            w.write_wave_record(&r)?;
            next = records.next();
        }
    }
    for r in next.into_iter().chain(records) {
        w.write_wave_record(&r)?;
    }
    w.finish()?;
    Ok(())
}
