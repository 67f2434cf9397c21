//! `shipcast study` end to end on a tiny matrix (two sizes × two probe counts plus one model on
//! the actual frame, 20 s voyages, a 1×4 LSTM, one epoch): the matrix is complete, a second run
//! trains nothing and skips every model, the report's files exist with their structure, and the
//! smaller training set (as each model records it) is a prefix of the larger one.

use std::path::Path;

use shipcast::study::{Observer, Progress, StudyConfig, run};

#[derive(Default)]
struct Log {
    lines: Vec<String>,
    last: Option<Progress>,
}

impl Observer for Log {
    fn progress(&mut self, p: Progress) {
        assert!(p.done <= p.total, "{p:?}");
        self.last = Some(p);
    }
    fn line(&mut self, line: String) {
        self.lines.push(line);
    }
}

#[test]
fn a_tiny_study_completes_resumes_and_reports() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let ship = root.join("config/vessels/dtmb5415.toml");
    let sc = std::fs::read_to_string(root.join("config/scenarios/course-keeping.toml"))
        .unwrap()
        .replace("duration = 360.0", "duration = 20.0")
        .replace("preroll = 60.0", "preroll = 10.0")
        .replace("ramp = 30.0", "ramp = 5.0")
        .replace("components = 200", "components = 40")
        .replace(
            "\"../vessels/dtmb5415.toml\"",
            &format!("{:?}", ship.to_str().unwrap()),
        );
    std::fs::write(dir.path().join("short.toml"), sc).unwrap();
    let cfg_path = dir.path().join("tiny.toml");
    std::fs::write(
        &cfg_path,
        r#"
        description = "tiny test study"
        [data]
        validation_voyages = 3
        [matrix]
        runs = [3, 5]
        probes = [1, 3]
        compare_probes = [3]
        compare_runs = [5]
        detail_runs = [3, 5]
        detail_probes = 3
        [inputs]
        tp = 15.0
        [train]
        hidden = 4
        layers = 1
        epochs = 1
        batch_size = 4
        patience = 0
        [schedule]
        min_updates = 2
        [ensemble]
        members = 3
        [baseline]
        lags = 4
        [[scenario]]
        path = "short.toml"
        outputs = "course_keeping"
        "#,
    )
    .unwrap();
    let cfg = StudyConfig::load(&cfg_path).unwrap();
    let out = dir.path().join("study");
    let plan = cfg.plan();
    assert_eq!(plan.len(), 2 * 2 + 1);

    let mut log = Log::default();
    let first = run(&cfg, &cfg_path, &out, &mut log).unwrap();
    assert_eq!((first.trained, first.skipped), (5, 0), "{:?}", log.lines);
    assert_eq!(first.entries.len(), 5);
    let last = log.last.as_ref().unwrap();
    assert_eq!(last.done, last.total);
    // min_updates = 2 with one batch per epoch (2 fit voyages of 3 runs, batch 4): 2 epochs.
    let small = first.entries.iter().find(|e| e.runs == 3).unwrap();
    assert_eq!((small.epochs_planned, small.epochs_run), (2, 2));
    for e in &first.entries {
        assert_eq!(e.validation_voyages, 3);
        assert_eq!(e.lstm.len(), 6);
        assert_eq!(e.fir.len(), 6);
        assert!(
            e.lstm
                .iter()
                .all(|d| d.l2.median.is_finite() && d.l2.median >= 0.0)
        );
        assert!(out.join(&e.dir).join("model.json").exists());
    }

    // Nested sets: each model records the voyages it trained on; the 3-run model's are the
    // first three of the 5-run model's, which are the training directory's first five runs.
    let trained_on = |runs: usize| -> Vec<String> {
        let e = first
            .entries
            .iter()
            .find(|e| e.runs == runs && e.probes == 1)
            .unwrap();
        let m: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(&e.dir).join("model.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(m["training"]["voyages"].as_u64(), Some(runs as u64));
        assert_eq!(e.train_voyages.len(), runs, "{:?}", e.train_voyages);
        e.train_voyages.clone()
    };
    let (three, five) = (trained_on(3), trained_on(5));
    assert_eq!(three[..], five[..3]);
    let runs: Vec<String> = (0..5).map(|i| format!("course-keeping-{i:04}")).collect();
    assert_eq!(five, runs);

    // Resumption: nothing is trained again, everything is skipped, the numbers are the same.
    let mut log2 = Log::default();
    let second = run(&cfg, &cfg_path, &out, &mut log2).unwrap();
    assert_eq!(
        (second.trained, second.evaluated, second.skipped),
        (0, 0, 5),
        "{:?}",
        log2.lines
    );
    assert!(log2.lines.iter().any(|l| l.contains("0 simulated")));
    assert_eq!(second.entries, first.entries);

    the_report_is_there(&out);
}

/// The study's report: the claims' table, `study.json` with every model and claim, every
/// figure an SVG without a NaN (time histories only at the largest detail size), and the data
/// kept out of git.
fn the_report_is_there(out: &Path) {
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("| claim (PAPER.md) | verdict | numbers | rule |"));
    for claim in [
        "Error falls as probes and training runs grow",
        "9 → 27 probes gains much less than 1 → 3",
        "With the actual frame the error is roughly half",
        "The uncertainty is larger where the prediction is worse",
    ] {
        assert!(md.contains(claim), "{claim}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("study.json")).unwrap()).unwrap();
    assert_eq!(json["models"].as_array().unwrap().len(), 5);
    assert!(json["claims"].as_array().unwrap().len() >= 9);
    for f in json["figures"].as_array().unwrap() {
        let p = out.join(f.as_str().unwrap());
        let svg = std::fs::read_to_string(&p).unwrap();
        assert!(
            svg.starts_with("<svg") && !svg.contains("NaN"),
            "{}",
            p.display()
        );
    }
    // Time histories only at the largest detail size.
    assert!(
        !out.join("figures/course-keeping-estimated-k3-n3/time_worst_l2.svg")
            .exists()
    );
    for f in [
        "figures/convergence-course-keeping-l2.svg",
        "figures/convergence-course-keeping-linf.svg",
        "figures/frames-course-keeping.svg",
        "figures/course-keeping-estimated-k3-n5/pdf_log.svg",
        "figures/course-keeping-estimated-k3-n3/pdf.svg",
        "figures/course-keeping-estimated-k3-n5/time_worst_l2.svg",
        "figures/course-keeping-actual-k3-n5/time_best_l2.svg",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    // The data stay out of git.
    assert_eq!(
        std::fs::read_to_string(out.join(".gitignore")).unwrap(),
        "data/\n"
    );
}
