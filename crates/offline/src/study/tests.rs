//! The study's plan, statistics and cache on small hand-made inputs.

use super::stats::ranks;
use super::*;

#[test]
fn spearman_by_hand() {
    // Monotone: 1; reversed: −1; scipy.stats.spearmanr([1, 2, 3, 4], [1, 3, 2, 4]) = 0.8.
    assert!((spearman(&[1.0, 2.0, 3.0], &[10.0, 20.0, 30.0]) - 1.0).abs() < 1e-12);
    assert!((spearman(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]) + 1.0).abs() < 1e-12);
    assert!((spearman(&[1.0, 2.0, 3.0, 4.0], &[1.0, 3.0, 2.0, 4.0]) - 0.8).abs() < 1e-12);
    // Ties take the mean rank: ranks([5, 5, 1]) = [2.5, 2.5, 1].
    assert_eq!(ranks(&[5.0, 5.0, 1.0]), vec![2.5, 2.5, 1.0]);
    assert!(spearman(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0]).is_nan());
}

fn config() -> StudyConfig {
    toml::from_str(
        r#"
        [data]
        validation_voyages = 4
        [matrix]
        runs = [10, 20, 40]
        probes = [1, 3]
        compare_probes = [3]
        compare_runs = [40]
        detail_runs = [10]
        detail_probes = 3
        [inputs]
        tp = 15.0
        [train]
        epochs = 2
        batch_size = 8
        [schedule]
        min_updates = 6
        [[scenario]]
        builtin = "course-keeping"
        outputs = "course_keeping"
        "#,
    )
    .unwrap()
}

#[test]
fn the_plan_orders_by_size_and_adds_the_comparison() {
    let c = config();
    c.validate().unwrap();
    let p = c.plan();
    assert_eq!(p.len(), 3 * 2 + 1);
    assert_eq!((p[0].runs, p[0].probes), (10, 1));
    let last = p.last().unwrap();
    assert_eq!(
        (last.frame, last.probes, last.runs),
        (FrameMode::Actual, 3, 40)
    );
    assert_eq!(last.dir_name(), "actual-k03-n0040");
}

#[test]
fn small_sets_train_at_least_min_updates() {
    let c = config();
    // 10 runs: 8 fit voyages, one batch of 8 per epoch: 6 updates need 6 epochs.
    assert_eq!(c.fit_runs(10), 8);
    assert_eq!(c.epochs(10), 6);
    // 40 runs: 32 fit voyages, 4 batches: 2 epochs give 8 ≥ 6 updates.
    assert_eq!(c.epochs(40), 2);
}

#[test]
fn bad_matrices_are_refused_with_the_key() {
    let mut c = config();
    c.matrix.detail_runs = vec![640];
    assert!(c.validate().unwrap_err().contains("matrix.detail_runs"));
    let mut c = config();
    c.matrix.runs = vec![20, 10];
    assert!(c.validate().unwrap_err().contains("matrix.runs"));
    let mut c = config();
    c.data.validation_seed = c.data.train_seed;
    assert!(c.validate().unwrap_err().contains("validation_seed"));
}
