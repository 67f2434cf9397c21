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

/// The arguments of a tiny `shipcast fit` into `out` (4 + 2 + 2 voyages of 100 s, a 16-unit
/// network, a 10 s horizon), the recipe written beside it.
fn tiny_fit(dir: &Path, out: &Path, epochs: usize) -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let recipe = std::fs::read_to_string(root.join("config/train/course-keeping-hybrid.toml"))
        .unwrap()
        .replace("count = 27", "count = 5")
        .replace("hidden = 250", "hidden = 16")
        .replace("layers = 3", "layers = 2")
        .replace("fir_lags = 40", "fir_lags = 10")
        .replace("batch_size = 8", "batch_size = 2")
        .replace("checkpoint_every = 5", "checkpoint_every = 1")
        .replace("epochs = 150", &format!("epochs = {epochs}"));
    assert!(recipe.contains(&format!("epochs = {epochs}")));
    let path = dir.join("tiny-recipe.toml");
    std::fs::write(&path, recipe).unwrap();
    [
        "fit",
        "--out",
        out.to_str().unwrap(),
        "--train-runs",
        "4",
        "--calibration-runs",
        "2",
        "--evaluation-runs",
        "2",
        "--duration",
        "100",
        "--recipe",
        path.to_str().unwrap(),
        "--horizon-steps",
        "20",
        "--warmup-s",
        "20",
        "--members",
        "4",
        "--minutes",
        "60",
    ]
    .map(String::from)
    .to_vec()
}

/// Runs `shipcast fit` with `args` to its end, its log (stderr) returned.
fn fit_to_end(args: &[String]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_shipcast"))
        .args(args)
        .env("RUST_LOG", "shipcast=info")
        .output()
        .expect("run shipcast fit");
    let log = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{log}");
    assert!(String::from_utf8_lossy(&o.stdout).contains("targets:"));
    log
}

/// `shipcast fit` end to end at a tiny size: the voyages, training, the envelope, the σ
/// calibration, the evaluation and the card; killed in the middle of its training it resumes
/// to the very weights of a fit that was never killed, without simulating again; a rerun skips
/// every finished stage.
#[test]
fn fit_makes_a_carded_model_resumes_a_killed_training_and_skips_what_is_done() {
    let dir = tempfile::tempdir().unwrap();
    let epochs = 30;
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));

    fit_to_end(&tiny_fit(dir.path(), &a, epochs));
    let card: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("card.json")).unwrap()).unwrap();
    let dofs = card["dofs"].as_array().unwrap();
    assert_eq!(dofs.len(), 6, "{card}");
    for d in dofs {
        let (l2, fir) = (d["l2"].as_f64().unwrap(), d["l2_fir"].as_f64().unwrap());
        assert!(l2 > 0.0 && fir > 0.0, "{d}");
        let least = d["within_2sigma_least"][0].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&least), "{d}");
        assert!(d["skill"][0].as_f64().unwrap().is_finite(), "{d}");
    }
    assert_eq!(card["training"]["epochs_run"], epochs, "{card}");
    assert!(card["envelope"]["windows"].as_u64().unwrap() > 0, "{card}");
    let meta = shipcast::model::dir::load(&a.join("model")).unwrap().meta;
    assert!(meta.calibration.is_some() && meta.envelope.is_some());
    let md = std::fs::read_to_string(a.join("card.md")).unwrap();
    assert!(md.contains("## Verdict") && md.contains("| roll |"), "{md}");
    assert!(a.join("evaluation/horizon/horizon.json").is_file());
    assert!(a.join("evaluation/loss.svg").is_file());

    // Killed once its training has run a few epochs (a checkpoint after each).
    let log = dir.path().join("b.log");
    let mut child = Command::new(env!("CARGO_BIN_EXE_shipcast"))
        .args(tiny_fit(dir.path(), &b, epochs))
        .env("RUST_LOG", "shipcast=info")
        .stderr(std::fs::File::create(&log).unwrap())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while !std::fs::read_to_string(&log).unwrap().contains("epoch 8/") {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the fit ended before it was killed:\n{}",
            std::fs::read_to_string(&log).unwrap()
        );
        assert!(t0.elapsed().as_secs() < 300, "no 8th epoch in 300 s");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!b.join("card.json").exists(), "killed before its card");

    let log = fit_to_end(&tiny_fit(dir.path(), &b, epochs));
    assert!(log.contains("resumed from its checkpoint"), "{log}");
    assert!(log.contains("(0 simulated, 4 already there)"), "{log}");
    assert_eq!(
        std::fs::read(a.join("model/weights.safetensors")).unwrap(),
        std::fs::read(b.join("model/weights.safetensors")).unwrap(),
        "the resumed training ends on the weights of the one never killed"
    );

    // Nothing left to do: every stage but the card is skipped.
    let log = fit_to_end(&tiny_fit(dir.path(), &b, epochs));
    for stage in ["train", "calibrate", "evaluate"] {
        assert!(
            log.contains(&format!("{stage}: skipped")),
            "{stage}:\n{log}"
        );
    }
    assert!(!log.contains("epoch 1/"), "{log}");
}
