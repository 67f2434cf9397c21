//! Voyages from the simulator: a simulated run written as an MCAP voyage (ship states, the
//! true wave field, the scenario's sensor records and radar scans interleaved by data time),
//! the radar's sweeps along the simulated track ([`radar_sweeps`]), and the ship-state message
//! of a simulator sample. Used by `shipcast simulate`, the study, the demo and the tests.

use std::path::Path;

use anyhow::{Context, Result};

use shipcast_core::vessel::scenario::{Scenario, run_seed};
use shipcast_core::vessel::sim::{Run, Sample};
use shipcast_core::waves::radar::{self, RadarConfig, RadarError, RadarPose, Sweep};
use shipcast_msg::{ShipStateJson, WaveScanJson};

use super::{ScenarioRecord, VoyageMetadata, VoyageWriter, WAVE_RECORD_PERIOD};

/// The ship state message of a simulator sample.
pub fn ship_state_json(s: &Sample, seq: u64) -> ShipStateJson {
    shipcast_msg::ship_state_from!(
        ShipStateJson,
        s,
        version: shipcast_msg::SHIP_STATE_VERSION,
        seq: seq,
        validity: shipcast_msg::validity::ALL
    )
}

/// The ship state messages of a simulated run, numbered from 0.
pub fn ship_states_json(run: &Run) -> Vec<ShipStateJson> {
    let each = run.samples.iter().enumerate();
    each.map(|(i, s)| ship_state_json(s, i as u64)).collect()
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
    let mut wave = shipcast_core::waves::wire::field_json(&run.field, 0, 0.0);
    if let Some(sea) = &scenario.config.sea {
        wave.hs = Some(sea.spectrum.hs());
        wave.tp = Some(sea.spectrum.tp());
        wave.heading = Some(sea.heading_deg.to_radians());
    }
    if let Some(regular) = &scenario.config.regular_wave {
        wave.heading = Some(regular.heading_deg.to_radians());
    }
    w.write_wave_field(&wave)?;
    let sensor: Vec<shipcast_msg::WaveSampleJson> = scenario
        .sensor_samples(seed, index, run)
        .unwrap_or_default()
        .iter()
        .map(shipcast_msg::WaveSampleJson::from)
        .collect();
    let mut records = shipcast_msg::batch_samples(&sensor, WAVE_RECORD_PERIOD).into_iter();
    let mut next = records.next();
    // Radar sweeps are made as the track reaches them (a default sweep is 1.3 MB in memory).
    let mut sweeps = radar_sweeps(scenario, seed, index, run);
    let mut scans: std::collections::VecDeque<WaveScanJson> = Default::default();
    let (mut rotation, mut scan_seq) = (0u64, 0u64);
    let mut more_scans =
        |upto: f64, scans: &mut std::collections::VecDeque<WaveScanJson>| -> Result<()> {
            while scans.back().is_none_or(|m| m.t <= upto) {
                let Some(sweep) = sweeps.next() else { break };
                let sweep = sweep.context("simulating the radar")?;
                let msgs = shipcast_core::waves::wire::scan_messages(&sweep, rotation, scan_seq)
                    .context("splitting a radar sweep into /wave_scan messages")?;
                rotation += 1;
                scan_seq += msgs.len() as u64;
                scans.extend(msgs);
            }
            Ok(())
        };
    for (i, s) in run.samples.iter().enumerate() {
        w.write_ship_state(&ship_state_json(s, i as u64))?;
        // Interleaved by data time, so a file-order reader sees them as they happened.
        while let Some(r) = next.take_if(|r| r.t <= s.t) {
            w.write_wave_record(&r)?;
            next = records.next();
        }
        more_scans(s.t, &mut scans)?;
        while let Some(m) = scans.pop_front_if(|m| m.t <= s.t) {
            w.write_wave_scan(&m)?;
        }
    }
    for r in next.into_iter().chain(records) {
        w.write_wave_record(&r)?;
    }
    for m in scans {
        w.write_wave_scan(&m)?;
    }
    w.finish()?;
    Ok(())
}

/// The antenna's earth pose at `t` on the simulated track, the antenna at the CG
/// ([`shipcast_core::waves::radar::pose_on_track`] over the output samples).
pub fn track_pose(samples: &[Sample], t: f64) -> RadarPose {
    shipcast_core::waves::radar::pose_on_track(samples, t, |s| {
        (
            s.t,
            RadarPose {
                x: s.x,
                y: s.y,
                yaw: s.yaw,
            },
        )
    })
}

/// The scenario's radar (`[radar]`; none without one) over run `index` of a study seeded
/// `seed`: one sweep per rotation, rotation `k` started at `k · rotation_period_s` from t = 0,
/// every rotation that ends within the run, along the ship's simulated track
/// ([`track_pose`]) over the run's true sea. The noise seed is the table's `seed` mixed with
/// the run's sea seed (so runs differ). Lazy: each sweep is made when asked for.
pub fn radar_sweeps<'a>(
    scenario: &Scenario,
    seed: u64,
    index: u64,
    run: &'a Run,
) -> impl Iterator<Item = Result<Sweep, RadarError>> + 'a {
    let cfg = scenario.config.radar.map(|c| RadarConfig {
        seed: c.seed ^ run_seed(seed, index).rotate_left(23),
        ..c
    });
    let t_last = run.samples.last().map_or(0.0, |s| s.t);
    let rotations = cfg.map_or(0, |c| {
        ((t_last / c.rotation_period_s) + 1e-9).floor().max(0.0) as u64
    });
    (0..rotations).filter_map(move |k| {
        let c = cfg.as_ref()?;
        let start = k as f64 * c.rotation_period_s;
        Some(radar::sweep(
            &run.field,
            c,
            |t| track_pose(&run.samples, t),
            start,
        ))
    })
}
