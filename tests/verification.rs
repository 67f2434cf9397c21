//! The live verification end to end (`docs/verification.md`): real `shipcast serve` and
//! `shipcast replay` processes over iceoryx2, the recordings read back (and by the Python
//! `mcap` reader). An in-envelope voyage goes unflagged; a voyage outside the bundled model's
//! training envelope is flagged with the quantity named; the adaptive σ moves the coverage of
//! a model whose offline calibration is wrong toward its target.

mod common;

use std::path::{Path, PathBuf};
use std::time::Duration;

use common::*;
use shipcast::msg::ForecastJson;
use shipcast::voyage::Voyage;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
/// The in-envelope voyage (the training sea, a new seed; 180 s, 361 ship states).
const INSIDE: &str = "replay/course-keeping-0000.mcap";
/// SS6 short-crested from 160° at 15 kn (`config/scenarios/envelope/`, seed 103; 180 s).
const OUTSIDE: &str = "replay/ss6-short-crested-160-15kn-0000.mcap";
const TICKS: u64 = 361;
const WARMUP_S: f64 = 90.0;

/// Replays `voyage` through a lockstep `serve` of `model` (N 8, H 20; `config` the serve
/// configuration, if any) and returns the recording and the daemon's log.
fn serve_replay(tag: &str, voyage: &str, model: &Path, config: Option<&Path>) -> (Voyage, String) {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let (rec, log) = (dir.join("rec"), dir.join("serve.log"));
    let p = prefix(tag);
    let ticks = TICKS.to_string();
    let mut args = vec![
        "serve",
        "--model",
        model.to_str().unwrap(),
        "--prefix",
        &p,
        "--clock",
        "lockstep",
        "--members",
        "8",
        "--horizon",
        "20",
        "--ticks",
        &ticks,
        "--record-dir",
        rec.to_str().unwrap(),
    ];
    if let Some(c) = config {
        args.extend(["--config", c.to_str().unwrap()]);
    }
    let mut serve = spawn(&args, &log);
    wait_listening(&log);
    let voyage = Path::new(ROOT).join(voyage);
    let mut replay = spawn_replay(&voyage, &p, "max", None, &dir.join("replay.log"));
    let status = wait(&mut serve, Duration::from_secs(240), "serve", &log);
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(status.success(), "serve failed: {text}");
    let _ = wait(
        &mut replay,
        Duration::from_secs(30),
        "replay",
        &dir.join("replay.log"),
    );
    let files = recordings(&rec);
    assert_eq!(files.len(), 1, "{files:?}");
    python_reads(&files[0]);
    (Voyage::read(&files[0]).unwrap(), text)
}

fn flagged(f: &ForecastJson) -> bool {
    f.quality
        .iter()
        .any(|q| q == "outside_envelope" || q == "live_skill_low")
}

/// Share of forecasts from data time `from` on that carry a verification flag.
fn share_flagged(v: &Voyage, from: f64) -> (f64, usize) {
    let after: Vec<&ForecastJson> = v.forecasts.iter().filter(|f| f.t >= from).collect();
    assert!(
        after.len() > 100,
        "{} forecasts after {from} s",
        after.len()
    );
    let n = after.iter().filter(|f| flagged(f)).count();
    (n as f64 / after.len() as f64, after.len())
}

#[test]
fn an_in_envelope_replay_is_unflagged_and_one_outside_is_flagged_naming_the_quantity() {
    let _g = serial();
    let model = Path::new(MODEL);

    let (inside, log) = serve_replay("verif-in", INSIDE, model, None);
    let (share, n) = share_flagged(&inside, WARMUP_S);
    eprintln!(
        "inside: {:.1} % of {n} forecasts after the warm-up flagged",
        100.0 * share
    );
    assert!(
        share <= 0.02,
        "{:.1} % flagged inside the envelope",
        100.0 * share
    );
    assert!(
        !log.contains("outside the model's training envelope"),
        "{log}"
    );
    let last = inside.statuses.last().unwrap();
    let env = last
        .envelope
        .as_ref()
        .expect("the status carries the envelope check");
    assert!(env.known && env.outside.is_empty(), "{env:?}");
    let hs = env.quantities.iter().find(|q| q.name == "hs").unwrap();
    assert!(
        hs.value.is_some_and(|v| (v - 7.5).abs() < 0.3) && hs.outside_by == Some(0.0),
        "{hs:?}"
    );
    let ver = last
        .verification
        .as_ref()
        .expect("the status carries the verification");
    assert_eq!(ver.leads, 21);
    assert!(ver.scored > 1000, "{} leads scored", ver.scored);
    // The nowcast is nearly perfect in the trained sea: its running skill says so.
    let heave = ver.dofs.iter().find(|d| d.name == "heave").unwrap();
    assert!(
        heave.skill.first().is_some_and(|&s| s > 0.9),
        "{:?}",
        heave.skill.first()
    );

    let (outside, log) = serve_replay("verif-out", OUTSIDE, model, None);
    let (share, n) = share_flagged(&outside, 60.0);
    eprintln!(
        "outside: {:.1} % of {n} forecasts from 60 s flagged",
        100.0 * share
    );
    assert!(
        share >= 0.95,
        "{:.1} % flagged outside the envelope",
        100.0 * share
    );
    let named = outside
        .forecasts
        .iter()
        .filter(|f| f.t >= 60.0)
        .all(|f| f.quality.iter().any(|q| q == "outside_envelope"));
    assert!(named, "every forecast from 60 s carries outside_envelope");
    let env = outside.statuses.last().unwrap().envelope.clone().unwrap();
    assert!(
        env.outside.iter().any(|q| q == "hs") && env.outside.iter().any(|q| q == "spreading"),
        "{env:?}"
    );
    let hs = env.quantities.iter().find(|q| q.name == "hs").unwrap();
    assert!(
        hs.outside_by.is_some_and(|b| b > 2.5),
        "Hs 4.5 m lies ~3 m below the trained 7.5 m: {hs:?}"
    );
    assert!(
        log.contains("outside the model's training envelope: hs"),
        "the log names the quantity: {log}"
    );
}

/// A copy of the bundled model in `dir` whose offline σ calibration is `factor` times its own.
fn miscalibrated_model(dir: &Path, factor: f64) -> PathBuf {
    let src = Path::new(MODEL);
    std::fs::copy(
        src.join("weights.safetensors"),
        dir.join("weights.safetensors"),
    )
    .unwrap();
    let mut meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(src.join("model.json")).unwrap()).unwrap();
    for row in meta["calibration"]["scale"].as_array_mut().unwrap() {
        for v in row.as_array_mut().unwrap() {
            *v = serde_json::json!(v.as_f64().unwrap() * factor);
        }
    }
    std::fs::write(dir.join("model.json"), meta.to_string()).unwrap();
    dir.to_owned()
}

/// Share of the truth inside the published ±2σ over every DoF and lead of the forecasts from
/// data time `from` on (the ship states of the recording are the truth).
fn coverage(v: &Voyage, from: f64) -> f64 {
    let truth = |t: f64, d: usize| {
        let s = v.ship_states.iter().find(|s| (s.t - t).abs() < 1e-6)?;
        Some([s.u, s.v, s.z, s.roll, s.pitch, s.yaw][d])
    };
    let (mut inside, mut n) = (0usize, 0usize);
    for f in v.forecasts.iter().filter(|f| f.t >= from) {
        for (d, dof) in f.dofs.iter().enumerate() {
            let series = std::iter::once((dof.nowcast_mean, dof.nowcast_std))
                .chain(dof.mean.iter().copied().zip(dof.std.iter().copied()));
            for (h, (mu, sd)) in series.enumerate() {
                if let Some(y) = truth(f.t + h as f64 * f.dt, d) {
                    n += 1;
                    inside += usize::from((mu - y).abs() <= 2.0 * sd);
                }
            }
        }
    }
    inside as f64 / n as f64
}

#[test]
fn the_adaptive_sigma_moves_a_wrong_calibration_toward_its_target() {
    let _g = serial();
    // The calibration a fifth of the right one: ±2σ far too narrow.
    let tmp = tempfile::tempdir().unwrap();
    let model = miscalibrated_model(tmp.path(), 0.2);
    let off = model.join("adapt-off.toml");
    std::fs::write(&off, "[verification]\nadapt = false\n").unwrap();
    let (fixed, _) = serve_replay("verif-fixed", INSIDE, &model, Some(&off));
    let (adapted, _) = serve_replay("verif-adapted", INSIDE, &model, None);
    // From 30 s after the warm-up on (the scale needs some truths to move).
    let (c_fixed, c_adapted) = (coverage(&fixed, 120.0), coverage(&adapted, 120.0));
    eprintln!(
        "±2σ with the offline scale {:.0} %, adapted {:.0} %",
        100.0 * c_fixed,
        100.0 * c_adapted
    );
    assert!(c_fixed < 0.6, "the miscalibrated σ holds {c_fixed}");
    assert!(
        c_adapted > c_fixed + 0.2 && c_adapted > 0.8,
        "adapted {c_adapted} against fixed {c_fixed}"
    );
    // The forecasts say the scale moved far from the offline one.
    let late = adapted.forecasts.iter().filter(|f| f.t >= 150.0);
    assert!(late.clone().count() > 0);
    assert!(
        late.clone()
            .all(|f| f.quality.iter().any(|q| q == "sigma_adapted")),
        "sigma_adapted after the scale moved"
    );
    let st = adapted
        .statuses
        .last()
        .unwrap()
        .verification
        .clone()
        .unwrap();
    let heave = st.dofs.iter().find(|d| d.name == "heave").unwrap();
    assert!(heave.sigma_scale[0] > 2.0, "{:?}", heave.sigma_scale);
    // Fixed: every scale 1.
    let st = fixed.statuses.last().unwrap().verification.clone().unwrap();
    assert!(
        st.dofs
            .iter()
            .all(|d| d.sigma_scale.iter().all(|&s| s == 1.0))
    );
}

/// `evaluate --horizon --verification --conditions`: one report per condition with the share
/// flagged, the in-envelope one unflagged and the outside one flagged (the daemon's tick, no
/// processes: the offline harness).
#[test]
fn evaluate_reports_each_condition_with_its_flags() {
    let tmp = tempfile::tempdir().unwrap();
    let set = |name: &str, file: &str| {
        let d = tmp.path().join(name);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::copy(Path::new(ROOT).join(file), d.join("v.mcap")).unwrap();
        format!("{name}={}", d.display())
    };
    let (inside, outside) = (set("inside", INSIDE), set("outside", OUTSIDE));
    let out = tmp.path().join("report");
    let o = std::process::Command::new(BIN)
        .args(["evaluate", "--horizon", "--verification", "--model", MODEL])
        .args(["--conditions", &inside, "--conditions", &outside])
        .args(["--members", "2", "--horizon-steps", "20", "--no-baselines"])
        .args(["--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("conditions.md")).unwrap();
    assert!(
        md.contains("| inside |") && md.contains("| outside |"),
        "{md}"
    );
    let flags = |name: &str| {
        let j: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(name).join("horizon.json")).unwrap(),
        )
        .unwrap();
        let f = &j["live_verification"];
        f["flagged"].as_f64().unwrap() / f["scored"].as_f64().unwrap()
    };
    let (fi, fo) = (flags("inside"), flags("outside"));
    eprintln!("evaluate: flagged inside {fi:.3}, outside {fo:.3}\n{md}");
    assert!(fi <= 0.02, "inside {fi}");
    assert!(fo >= 0.95, "outside {fo}");
}
