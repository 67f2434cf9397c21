use super::*;

#[test]
fn the_budget_sets_the_sizes_and_recorded_voyages_split_in_proportion() {
    assert_eq!(
        Sizes::for_minutes(15.0),
        Sizes {
            train: 64,
            calibration: 12,
            evaluation: 12
        }
    );
    assert_eq!(Sizes::for_minutes(45.0).train, 96);
    // Beyond an hour: the bundled models' sets.
    let full = Sizes::for_minutes(90.0);
    assert_eq!(
        (full.train, full.calibration, full.evaluation),
        (128, 24, 20)
    );
    for n in [3, 4, 10, 37, 200] {
        let s = Sizes::of_recorded(n).unwrap();
        assert_eq!(s.train + s.calibration + s.evaluation, n, "{n}");
        assert!(
            s.train >= 1 && s.calibration >= 1 && s.evaluation >= 1,
            "{n}: {s:?}"
        );
    }
    let e = Sizes::of_recorded(2).unwrap_err().to_string();
    assert!(e.contains("2 recorded voyage(s)"), "{e}");
}

#[test]
fn recorded_voyages_are_split_apart_by_a_seeded_shuffle() {
    let files: Vec<PathBuf> = (0..20)
        .map(|i| PathBuf::from(format!("v{i:02}.mcap")))
        .collect();
    let sizes = Sizes::of_recorded(files.len()).unwrap();
    let [a, b, c] = split_recorded(&files, sizes, 7);
    assert_eq!((a.len(), b.len(), c.len()), (15, 3, 2));
    let mut all: Vec<PathBuf> = a.iter().chain(&b).chain(&c).cloned().collect();
    all.sort();
    assert_eq!(all, files, "every voyage in exactly one set");
    // The order of the listing does not matter; the seed does.
    let mut reversed = files.clone();
    reversed.reverse();
    assert_eq!(split_recorded(&reversed, sizes, 7), [a.clone(), b, c]);
    assert_ne!(split_recorded(&files, sizes, 8)[0], a);
}

#[test]
fn the_ledger_keeps_finished_stages_and_forgets_those_after_a_changed_one() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fit.json");
    let mut l = Ledger::open(&path).unwrap();
    assert!(!l.current(Stage::Voyages, "a"));
    l.finish(Stage::Voyages, "a", 3.0, serde_json::json!({}))
        .unwrap();
    l.start(Stage::Train, "t").unwrap();
    assert!(l.started(Stage::Train, "t") && !l.current(Stage::Train, "t"));
    l.finish(Stage::Train, "t", 5.0, serde_json::json!({"epochs_run": 2}))
        .unwrap();
    l.finish(Stage::Calibrate, "c", 1.0, serde_json::json!({}))
        .unwrap();

    // Read back as a rerun would.
    let mut l = Ledger::open(&path).unwrap();
    assert!(l.current(Stage::Voyages, "a") && l.current(Stage::Train, "t"));
    assert_eq!(l.seconds(Stage::Train), 5.0);
    assert_eq!(l.get(Stage::Train).unwrap().detail["epochs_run"], 2);
    // Training again with another key forgets the calibration made from the old model.
    l.start(Stage::Train, "t2").unwrap();
    assert!(!l.current(Stage::Calibrate, "c"));
    assert!(l.current(Stage::Voyages, "a"), "the stages before it stay");

    std::fs::write(&path, "{ not json").unwrap();
    let e = format!("{:#}", Ledger::open(&path).unwrap_err());
    assert!(
        e.contains("fit.json") && e.contains("not a fit ledger"),
        "{e}"
    );
}

#[test]
fn the_bundled_recipes_parse_and_go_with_their_scenarios() {
    let (ck, name) = FitPlan::bundled_recipe("course-keeping");
    assert_eq!(
        ck.data.outputs,
        crate::train::dataset::Outputs::CourseKeeping
    );
    assert!(name.contains("course-keeping"));
    let (tc, name) = FitPlan::bundled_recipe("turning-circle-radar");
    assert_eq!(tc.data.outputs, crate::train::dataset::Outputs::Turning);
    assert!(name.contains("turning"));
    for f in [&ck, &tc] {
        assert_eq!(f.train.architecture.as_str(), "lstm_fir");
        assert_eq!(
            f.train.time_limit_s, None,
            "the budget sets it, not the file"
        );
        f.train.validate().unwrap();
    }
}
