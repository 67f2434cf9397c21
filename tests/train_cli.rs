//! `shipcast train` and `shipcast evaluate` end to end on a few short simulated voyages: real
//! training with candle (a tiny network, two epochs), a model directory that loads back, and an
//! evaluation report with the paper's errors for the LSTM and the linear baseline.

use std::path::Path;
use std::process::Command;

fn shipcast(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_shipcast"))
        .args(args)
        .env("RUST_LOG", "warn")
        .output()
        .expect("run shipcast")
}

fn ok(o: &std::process::Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn train_then_evaluate_a_small_model() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let ship = root.join("config/vessels/dtmb5415.toml");
    // A 30 s course-keeping scenario.
    let sc = std::fs::read_to_string(root.join("config/scenarios/course-keeping.toml"))
        .unwrap()
        .replace("duration = 360.0", "duration = 30.0")
        .replace("name = \"course-keeping\"", "name = \"short\"")
        .replace(
            "\"../vessels/dtmb5415.toml\"",
            &format!("{:?}", ship.to_str().unwrap()),
        );
    let sc_path = dir.path().join("short.toml");
    std::fs::write(&sc_path, sc).unwrap();
    let (train, test) = (dir.path().join("train"), dir.path().join("test"));
    let sc_arg = sc_path.to_str().unwrap();
    ok(&shipcast(&[
        "simulate",
        "--scenario",
        sc_arg,
        "--runs",
        "5",
        "--seed",
        "1",
        "--out",
        train.to_str().unwrap(),
    ]));
    ok(&shipcast(&[
        "simulate",
        "--scenario",
        sc_arg,
        "--runs",
        "2",
        "--seed",
        "2",
        "--out",
        test.to_str().unwrap(),
    ]));

    let cfg = std::fs::read_to_string(root.join("config/train/course-keeping.toml"))
        .unwrap()
        .replace("count = 27", "count = 3")
        .replace("hidden = 250", "hidden = 8")
        .replace("epochs = 120", "epochs = 2");
    let cfg_path = dir.path().join("tiny.toml");
    std::fs::write(&cfg_path, cfg).unwrap();
    let model = dir.path().join("model");
    let out = ok(&shipcast(&[
        "train",
        "--config",
        cfg_path.to_str().unwrap(),
        "--voyages",
        train.to_str().unwrap(),
        "--out",
        model.to_str().unwrap(),
    ]));
    assert!(out.contains("4 fit + 1 validation voyages"), "{out}");
    let files = shipcast::model::dir::load(&model).expect("the model directory loads");
    assert_eq!(files.meta.probes.offsets.len(), 3);
    assert_eq!(
        files.meta.dof_names,
        ["u", "v", "heave", "roll", "pitch", "yaw"]
    );
    assert_eq!(files.meta.estimated_frame.poses.len(), 61);

    let report = dir.path().join("report");
    let out = ok(&shipcast(&[
        "evaluate",
        "--model",
        model.to_str().unwrap(),
        "--voyages",
        test.to_str().unwrap(),
        "--train-voyages",
        train.to_str().unwrap(),
        "--out",
        report.to_str().unwrap(),
        "--members",
        "4",
        "--baseline-lags",
        "5",
    ]));
    assert!(out.contains("| roll |"), "{out}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report.join("report.json")).unwrap())
            .unwrap();
    let text = json.to_string();
    assert!(
        text.contains("short-0000") && text.contains("short-0001"),
        "{text:.300}"
    );
    for f in [
        "pdf.svg",
        "pdf_log.svg",
        "time_best_l2.svg",
        "time_worst_linf.svg",
    ] {
        assert!(report.join(f).exists(), "{f} missing");
    }

    // A damaged model directory is refused with the file named.
    std::fs::remove_file(model.join("weights.safetensors")).unwrap();
    let o = shipcast(&[
        "evaluate",
        "--model",
        model.to_str().unwrap(),
        "--voyages",
        test.to_str().unwrap(),
        "--out",
        report.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("weights.safetensors"), "{err}");
}

/// `train.linear_outputs` names outputs of the data's kind: `yaw` in a turning model (whose
/// last output is `yaw_rate`) is refused before any voyage is read, naming the key.
#[test]
fn a_linear_output_of_the_other_kind_is_refused_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let cfg = std::fs::read_to_string(root.join("config/train/turning-circle-hybrid.toml"))
        .unwrap()
        .replace(
            "linear_outputs = [\"heave\", \"pitch\"]",
            "linear_outputs = [\"heave\", \"yaw\"]",
        );
    assert!(cfg.contains("linear_outputs = [\"heave\", \"yaw\"]"));
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, cfg).unwrap();
    let o = shipcast(&[
        "train",
        "--config",
        path.to_str().unwrap(),
        "--voyages",
        dir.path().join("none").to_str().unwrap(),
        "--out",
        dir.path().join("model").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("train.linear_outputs") && err.contains("\"yaw\"") && err.contains("yaw_rate"),
        "{err}"
    );
}
