//! The recorded voyages in `replay/` through `shipcast serve` (real processes over iceoryx2):
//! the forecasts equal the golden files beside them, replaying twice gives identical forecast
//! messages, and the nowcasts equal the offline prediction (`shipcast evaluate`'s path).
//!
//! `SHIPCAST_UPDATE_GOLDEN=1 cargo test --test replay` rewrites the golden files from what the
//! daemon publishes (after the same twice-identical and offline checks); see replay/README.md.

use std::path::{Path, PathBuf};
use std::time::Duration;

use serde::Deserialize;
use shipcast::msg::ForecastJson;
use shipcast::voyage::{Voyage, VoyageKind, VoyageMetadata, VoyageWriter};

mod common;
use common::*;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    voyage: Vec<Entry>,
}

/// One voyage of replay/voyages.toml.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    name: String,
    file: String,
    made_with: String,
    model: String,
    members: usize,
    horizon: usize,
    golden: String,
}

fn manifest() -> Manifest {
    let path = Path::new(ROOT).join("replay/voyages.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    toml::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Replays `voyage` at full speed through a lockstep daemon with the entry's model, N and H;
/// returns the forecasts it recorded (one per ship state).
fn serve_voyage(e: &Entry, voyage: &Path, dir: &Path, tag: &str) -> Vec<ForecastJson> {
    let ticks = Voyage::read(voyage).unwrap().ship_states.len();
    let p = prefix(&format!("{}-{tag}", e.name));
    let rec = dir.join(format!("rec-{}-{tag}", e.name));
    let serve_log = dir.join(format!("serve-{}-{tag}.log", e.name));
    let model = Path::new(ROOT).join(&e.model);
    let mut serve = spawn_serve_with(
        &p,
        &model,
        "lockstep",
        e.members,
        e.horizon,
        Some(ticks as u64),
        &rec,
        &serve_log,
    );
    wait_listening(&serve_log);
    let replay_log = dir.join(format!("replay-{}-{tag}.log", e.name));
    let mut replay = spawn_replay(voyage, &p, "max", None, &replay_log);
    let status = wait(&mut serve, Duration::from_secs(180), "serve", &serve_log);
    assert!(
        status.success(),
        "serve failed: {}",
        std::fs::read_to_string(&serve_log).unwrap()
    );
    let _ = wait(&mut replay, Duration::from_secs(30), "replay", &replay_log);
    let files = recordings(&rec);
    assert_eq!(
        files.len(),
        1,
        "{files:?}; serve log:\n{}",
        std::fs::read_to_string(&serve_log).unwrap()
    );
    python_reads(&files[0]);
    let forecasts = Voyage::read(&files[0]).unwrap().forecasts;
    assert_eq!(forecasts.len(), ticks, "{}: a forecast per tick", e.name);
    forecasts
}

fn write_golden(e: &Entry, path: &Path, forecasts: &[ForecastJson]) {
    let meta = VoyageMetadata::new(VoyageKind::Recorded).with_record(
        "golden",
        [
            ("voyage", e.file.clone()),
            ("voyage_made_with", e.made_with.clone()),
            ("model", e.model.clone()),
            ("members", e.members.to_string()),
            ("horizon", e.horizon.to_string()),
            ("seed", "0".to_owned()),
            (
                "made_with",
                "SHIPCAST_UPDATE_GOLDEN=1 cargo test --test replay".to_owned(),
            ),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_owned(), v))
        .collect(),
    );
    let mut w = VoyageWriter::create(path, &meta).unwrap();
    for f in forecasts {
        w.write_forecast(f).unwrap();
    }
    w.finish().unwrap();
}

/// Golden comparison: everything but the numbers exactly; the numbers to 1e-5 of their scale.
/// The forecast rollout's matrix products are runtime-dispatched SIMD whose summation order
/// may differ on another CPU; on one machine the daemon is deterministic (checked exactly by
/// the twice-replayed comparison). Returns the largest difference relative to the scale.
fn compare_with_golden(name: &str, got: &[ForecastJson], golden: &[ForecastJson]) -> f64 {
    assert_eq!(got.len(), golden.len(), "{name}: forecasts vs golden");
    // Per DoF scale: the spread of the golden nowcast over the voyage (+ a floor for zeros).
    let scale: Vec<f64> = (0..6)
        .map(|d| {
            let x: Vec<f64> = golden.iter().map(|f| f.dofs[d].nowcast_mean).collect();
            let m = x.iter().sum::<f64>() / x.len() as f64;
            let var = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / x.len() as f64;
            var.sqrt().max(m.abs()).max(1e-12)
        })
        .collect();
    let mut worst: f64 = 0.0;
    for (i, (g, w)) in got.iter().zip(golden).enumerate() {
        let at = format!("{name}: tick {i} (t = {} s)", w.t);
        assert_eq!(
            (g.seq, g.t, g.dt, g.horizon, g.members),
            (w.seq, w.t, w.dt, w.horizon, w.members),
            "{at}"
        );
        assert_eq!((&g.outputs, &g.model_id), (&w.outputs, &w.model_id), "{at}");
        assert_eq!(
            (&g.quality, g.warmup_remaining, g.valid_steps),
            (&w.quality, w.warmup_remaining, w.valid_steps),
            "{at}"
        );
        for ((a, b), s) in g.dofs.iter().zip(&w.dofs).zip(&scale) {
            assert_eq!(a.name, b.name, "{at}");
            let pairs = [
                (a.nowcast_mean, b.nowcast_mean),
                (a.nowcast_std, b.nowcast_std),
            ]
            .into_iter()
            .chain(a.mean.iter().copied().zip(b.mean.iter().copied()))
            .chain(a.std.iter().copied().zip(b.std.iter().copied()));
            assert_eq!(a.mean.len(), b.mean.len(), "{at} {}", a.name);
            for (x, y) in pairs {
                let rel = (x - y).abs() / s;
                worst = worst.max(rel);
                assert!(
                    rel <= 1e-5,
                    "{at} {}: {x} vs golden {y} ({rel:.1e} of the scale {})",
                    a.name,
                    s
                );
            }
        }
    }
    worst
}

#[test]
fn replayed_voyages_reproduce_their_golden_forecasts() {
    let _serial = serial();
    let update = std::env::var_os("SHIPCAST_UPDATE_GOLDEN").is_some();
    let dir = tempfile::tempdir().unwrap();
    let m = manifest();
    assert!(
        m.voyage.len() >= 2,
        "course-keeping and turning-circle voyages"
    );
    for e in &m.voyage {
        let voyage: PathBuf = Path::new(ROOT).join("replay").join(&e.file);
        let a = serve_voyage(e, &voyage, dir.path(), "a");
        let b = serve_voyage(e, &voyage, dir.path(), "b");
        assert!(
            a == b,
            "{}: replaying twice gave different forecasts",
            e.name
        );
        assert_nowcasts_are_offline(&a, &voyage, &Path::new(ROOT).join(&e.model), e.members);

        let golden = Path::new(ROOT).join("replay").join(&e.golden);
        if update {
            write_golden(e, &golden, &a);
            println!(
                "{}: wrote {} forecasts to {}",
                e.name,
                a.len(),
                golden.display()
            );
            continue;
        }
        let g = Voyage::read(&golden)
            .unwrap_or_else(|err| panic!("golden {}: {err}", golden.display()));
        let worst = compare_with_golden(&e.name, &a, &g.forecasts);
        println!(
            "{}: {} forecasts = golden (largest difference {worst:.1e} of the DoF scale)",
            e.name,
            a.len()
        );
    }
}
