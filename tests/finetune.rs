//! The onboard model update (`shipcast train --from`): the bundled course-keeping model,
//! trained on the reference DTMB 5415, fine-tuned on recordings of a ship whose viscous roll
//! damping is half the reference's (the ship file's `[roll_damping]`, the scenario otherwise
//! the course-keeping one): on the latest recordings, held out, its loss and its roll error
//! fall, and the update is kept only because it scores better there. (Small for CI: eight
//! recordings of 300 s, six fitted, eight epochs: roll RMS −16 %. With 32 recordings and the
//! defaults `shipcast train --from` cuts the roll RMS by 33 %, the 30 %: docs/hybrid.md.)

use std::path::{Path, PathBuf};

use shipcast::model::dir;
use shipcast::train::dataset::load_voyages;
use shipcast::train::finetune::{FineTuneConfig, fine_tune};
use shipcast::vessel::scenario::Scenario;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The course-keeping scenario on a DTMB 5415 with its roll damping (linear and quadratic)
/// times `scale`, written into `dir`.
pub fn low_damping_scenario(dir: &Path, scale: f64) -> PathBuf {
    let root = Path::new(ROOT);
    let ship = std::fs::read_to_string(root.join("config/vessels/dtmb5415.toml")).unwrap();
    let (lin, quad) = (3.18e7 * scale, 1.16e8 * scale);
    let hull = root.join("config/hulls/dtmb5415.toml");
    let bem = root.join("docs/simulator/bem/capytaine-5415-equilibrium.json");
    let ship = ship
        .replace("linear = 3.18e7", &format!("linear = {lin:e}"))
        .replace("quadratic = 1.16e8", &format!("quadratic = {quad:e}"))
        .replace(
            "hull = \"../hulls/dtmb5415.toml\"",
            &format!("hull = {:?}", hull.display().to_string()),
        )
        .replace(
            "database = \"../../docs/simulator/bem/capytaine-5415-equilibrium.json\"",
            &format!("database = {:?}", bem.display().to_string()),
        );
    assert!(
        ship.contains(&format!("linear = {lin:e}"))
            && ship.contains(&format!("{:?}", bem.display().to_string())),
        "ship file changed?"
    );
    std::fs::write(dir.join("ship.toml"), ship).unwrap();
    let sc = std::fs::read_to_string(root.join("config/scenarios/course-keeping.toml")).unwrap();
    let sc = sc.replace(
        "ship = \"../vessels/dtmb5415.toml\"",
        "ship = \"ship.toml\"",
    );
    let path = dir.join("scenario.toml");
    std::fs::write(&path, sc).unwrap();
    path
}

#[test]
fn fine_tuning_on_a_ship_with_half_the_roll_damping_cuts_its_roll_error() {
    let tmp = tempfile::tempdir().unwrap();
    let mut sc = Scenario::load(&low_damping_scenario(tmp.path(), 0.5)).unwrap();
    sc.config.duration = 300.0;
    let rec = tmp.path().join("recordings");
    std::fs::create_dir_all(&rec).unwrap();
    // Eight recordings of the ship's own voyages (seed 21, never trained on); the latest two are
    // held out. (Five of 150 s were too few for the bundled lstm_fir model: every epoch made
    // the held-out loss worse, and the update was rightly not kept.)
    for i in 0..8 {
        let run = sc.run(21, i).unwrap();
        let path = rec.join(format!("rec-{i:02}.mcap"));
        shipcast::voyage::write_voyage(&path, &sc, 21, i, &run).unwrap();
    }
    let voyages = load_voyages(&[&rec]).unwrap();
    let model = dir::load(&Path::new(ROOT).join("config/models/course-keeping")).unwrap();
    let cfg = FineTuneConfig {
        epochs: 8,
        window_s: 300.0,
        ..FineTuneConfig::default()
    };
    let out = fine_tune(&model, &voyages, &cfg, &mut |_| {}).unwrap();
    let roll = model
        .meta
        .dof_names
        .iter()
        .position(|n| n == "roll")
        .unwrap();
    let (before, after) = (out.before.rms[roll], out.after.rms[roll]);
    println!(
        "held-out {:?}: loss {:.4} → {:.4}, roll RMS {:.3}° → {:.3}° ({} epochs, best {})",
        out.held_out,
        out.before.loss,
        out.after.loss,
        before.to_degrees(),
        after.to_degrees(),
        out.fitted.epochs_run,
        out.fitted.best_epoch
    );
    assert_eq!(out.held_out.len(), 2);
    assert_eq!(out.held_windows, 2);
    assert!(out.improved, "{:?} → {:?}", out.before, out.after);
    // Measured at this size (the bundled model of 2026-12-18): held-out loss 0.0486 → 0.0364,
    // roll RMS 2.59° → 2.17° (−16 %); what must hold is a real gain in roll and that only a
    // better model is kept.
    assert!(
        out.after.loss < out.before.loss,
        "{:?} → {:?}",
        out.before,
        out.after
    );
    assert!(after < 0.9 * before, "roll RMS {before} → {after}");
    // The update is a loadable model that says what it was tuned on, without the stale
    // calibration.
    let d = tmp.path().join("updated");
    dir::save(&d, &out.files).unwrap();
    let back = dir::load(&d).unwrap();
    assert!(back.meta.calibration.is_none());
    assert_eq!(back.meta.training["fine_tunes"][0]["held_out"][0], "rec-06");
}
