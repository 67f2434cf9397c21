//! The envelope forecaster end to end, tiny: voyages drawn across a sweep (`simulate --sweep`),
//! a network trained on them with the envelope recipe's inputs (a probe grid and the ship's
//! speed; `config/train/envelope-course-keeping.toml` shrunk to a few units and epochs), and
//! the horizon evaluation over the sweep's cells (`evaluate --horizon --envelope`), one report
//! row per cell.

use std::process::Command;

mod common;

fn shipcast(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_shipcast"))
        .args(args)
        .env("RUST_LOG", "warn")
        .output()
        .expect("run shipcast");
    assert!(
        o.status.success(),
        "shipcast {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn a_tiny_envelope_model_trains_and_is_scored_cell_by_cell() {
    let dir = tempfile::tempdir().unwrap();
    // Two headings, one speed and sea, long-crested and short-crested: 4 course-keeping cells.
    let sweep = common::sweep_with(&[
        (
            "heading_deg = [0.0, 45.0, 90.0, 135.0, 180.0]",
            "heading_deg = [45.0, 135.0]",
        ),
        ("speed_kn = [5.0, 12.5, 20.0, 25.0]", "speed_kn = [15.0]"),
        (
            "seas = [{ hs = 2.0, tp = 7.0 }, { hs = 4.5, tp = 11.0 }, { hs = 7.5, tp = 15.0 }]",
            "seas = [{ hs = 4.5, tp = 11.0 }]",
        ),
        (
            "spreading_s = [0.0, 5.0, 30.0]",
            "spreading_s = [0.0, 10.0]",
        ),
        (
            "manoeuvres = [\"course_keeping\", \"turning\"]",
            "manoeuvres = [\"course_keeping\"]",
        ),
        ("turning_share = 0.3", "turning_share = 0.0"),
    ]);
    let sweep_path = dir.path().join("sweep.toml");
    std::fs::write(&sweep_path, sweep).unwrap();
    let sweep_arg = sweep_path.to_str().unwrap();
    let (train, cells) = (dir.path().join("train"), dir.path().join("cells"));
    shipcast(&[
        "simulate",
        "--sweep",
        sweep_arg,
        "--runs",
        "5",
        "--seed",
        "1",
        "--duration",
        "40",
        "--out",
        train.to_str().unwrap(),
    ]);
    shipcast(&[
        "simulate",
        "--sweep",
        sweep_arg,
        "--cells",
        "--runs",
        "1",
        "--seed",
        "2",
        "--duration",
        "40",
        "--out",
        cells.to_str().unwrap(),
    ]);

    let cfg = common::edited(
        "config/train/envelope-course-keeping.toml",
        &[
            ("count = 21", "count = 5"),
            ("hidden = 250", "hidden = 8"),
            ("layers = 3", "layers = 1"),
            ("epochs = 40", "epochs = 2"),
        ],
    );
    let cfg_path = dir.path().join("tiny.toml");
    std::fs::write(&cfg_path, cfg).unwrap();
    let model = dir.path().join("model");
    let out = shipcast(&[
        "train",
        "--config",
        cfg_path.to_str().unwrap(),
        "--voyages",
        train.to_str().unwrap(),
        "--out",
        model.to_str().unwrap(),
    ]);
    assert!(out.contains("4 fit + 1 validation voyages"), "{out}");
    let files = shipcast::model::dir::load(&model).expect("the model directory loads");
    let meta = &files.meta;
    // 3 lines of 5 probes across ±30 m, then the speed: 16 inputs, and the scaler's last column
    // is the speed's (the drawn voyages make 5-25 kn: a mean of a few m/s, not a probe's 0).
    assert_eq!(meta.probes.len(), 15);
    assert_eq!(meta.probes.lateral_of(0), -30.0);
    assert_eq!(meta.probes.lateral_of(14), 30.0);
    assert_eq!(meta.conditions, vec![shipcast::features::Condition::Speed]);
    assert_eq!(meta.spec.input, 16);
    let speed_mean = meta.scaler_x.mean[15];
    assert!(
        (2.0..13.0).contains(&speed_mean),
        "speed mean {speed_mean} m/s"
    );
    assert!(meta.scaler_x.mean[..15].iter().all(|m| m.abs() < 1.0));
    // Surge about the speed: its label u − U has a mean near 0 and a spread of the wave-induced
    // surge, well under a metre a second (the speed itself spreads over metres a second).
    assert_eq!(
        meta.about.get("u"),
        Some(&shipcast::features::Condition::Speed)
    );
    let (u_mean, u_std) = (meta.scaler_y.mean[0], meta.scaler_y.std[0]);
    assert!(
        u_mean.abs() < 0.5 && u_std < 1.0,
        "u − U: {u_mean} ± {u_std}"
    );
    let json = std::fs::read_to_string(model.join("model.json")).unwrap();
    assert!(json.contains("\"conditions\"") && json.contains("\"lateral\""));

    let report = dir.path().join("report");
    let md = shipcast(&[
        "evaluate",
        "--horizon",
        "--model",
        model.to_str().unwrap(),
        "--envelope",
        cells.to_str().unwrap(),
        "--members",
        "4",
        "--horizon-steps",
        "20",
        "--warmup-s",
        "10",
        "--score-every",
        "4",
        "--no-baselines",
        "--out",
        report.to_str().unwrap(),
    ]);
    for cell in [
        "ck-h45-v15-hs4.5-tp11-lc",
        "ck-h45-v15-hs4.5-tp11-s10",
        "ck-h135-v15-hs4.5-tp11-lc",
        "ck-h135-v15-hs4.5-tp11-s10",
    ] {
        assert!(md.contains(cell), "no row for {cell}:\n{md}");
        assert!(report.join(cell).is_dir(), "no report for {cell}");
    }
    // The overview: 4 tables (nowcast, +30 s, +60 s, ±2σ) of 2 headings × 2 crests.
    let svg = std::fs::read_to_string(report.join("overview.svg")).expect("overview.svg");
    for text in [
        "45°", "135°", "15 kn", "lc", "s10", "nowcast", "+60 s", "±2σ",
    ] {
        assert!(svg.contains(text), "{text} not in the overview");
    }
    assert_eq!(svg.matches("<rect").count(), 1 + 3 + 4 * 4, "{svg}");
}
