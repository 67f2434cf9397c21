use super::*;

fn toy() -> Dataset {
    // 2 runs × 4 steps, 2 features (one constant), 6 outputs.
    let mut x = Vec::new();
    let mut y = Vec::new();
    for m in 0..2 {
        for t in 0..4 {
            x.extend([(m * 4 + t) as f32 * 0.5 - 1.0, 3.0]);
            y.extend((0..6).map(|d| (d as f32 + 1.0) * ((m * 7 + t * 3) % 5) as f32 + 10.0));
        }
    }
    Dataset {
        runs: 2,
        steps: 4,
        features: 2,
        outputs: 6,
        x,
        y,
        names: vec!["a".into(), "b".into()],
        standardised: false,
        offsets: Default::default(),
    }
}

fn column_stats(values: &[f32], columns: usize, c: usize) -> (f64, f64) {
    let col: Vec<f64> = values
        .chunks_exact(columns)
        .map(|r| f64::from(r[c]))
        .collect();
    let n = col.len() as f64;
    let mean = col.iter().sum::<f64>() / n;
    let var = col.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

#[test]
fn standardised_training_set_has_zero_mean_unit_std() {
    let d = toy();
    let (sx, sy) = (d.scaler_x().unwrap(), d.scaler_y().unwrap());
    let z = d.standardised(&sx, &sy).unwrap();
    assert!(z.standardised);
    let (m, s) = column_stats(&z.x, 2, 0);
    assert!(m.abs() < 1e-6 && (s - 1.0).abs() < 1e-6, "{m} {s}");
    // The constant column keeps std 1 and standardises to 0.
    assert_eq!(sx.std[1], 1.0);
    assert_eq!(sx.mean[1], 3.0);
    assert!(z.x.chunks_exact(2).all(|r| r[1] == 0.0));
    for c in 0..6 {
        let (m, s) = column_stats(&z.y, 6, c);
        assert!(
            m.abs() < 1e-6 && (s - 1.0).abs() < 1e-6,
            "column {c}: {m} {s}"
        );
    }
    assert!(z.scaler_x().is_err(), "fitting on standardised data");
    assert!(z.standardised(&sx, &sy).is_err());
    assert!(d.standardised(&sy, &sx).is_err(), "swapped scalers");
}

/// Surge about the speed (the last input column): the label scaler is fitted to `u − U`,
/// the standardised surge is `(u − U − μ) / σ`, the other outputs are as before, and the
/// offsets of a run are each row's speed.
#[test]
fn a_relative_output_is_scaled_about_its_condition() {
    use shipcast_core::features::{Condition, Outputs};
    let mut d = toy();
    // The speed is the last column, and varies.
    for row in d.x.chunks_exact_mut(2) {
        row.swap(0, 1);
    }
    let absolute = d.scaler_y().unwrap();
    let about = [("u".to_string(), Condition::Speed)].into();
    d.offsets = LabelOffsets::new(Outputs::CourseKeeping, &[Condition::Speed], &about).unwrap();
    let (sx, sy) = (d.scaler_x().unwrap(), d.scaler_y().unwrap());
    let rel: Vec<f32> =
        d.y.chunks_exact(6)
            .zip(d.x.chunks_exact(2))
            .map(|(y, x)| y[0] - x[1])
            .collect();
    let (m, s) = column_stats(&rel, 1, 0);
    assert!((sy.mean[0] - m).abs() < 1e-9 && (sy.std[0] - s).abs() < 1e-9);
    assert_ne!(sy.mean[0], absolute.mean[0]);
    assert_eq!(sy.mean[1..], absolute.mean[1..]);
    let z = d.standardised(&sx, &sy).unwrap();
    for (i, r) in z.y.chunks_exact(6).enumerate() {
        let want = (f64::from(rel[i]) - sy.mean[0]) / sy.std[0];
        assert!((f64::from(r[0]) - want).abs() < 1e-5, "{} vs {want}", r[0]);
    }
    let off = d.offsets_run(1);
    assert_eq!(off.len(), 4 * 6);
    assert_eq!(off[6], f64::from(d.x_run(1)[3]));
    assert!(off.chunks_exact(6).all(|r| r[1..] == [0.0; 5]));
    assert!(toy().offsets_run(0).is_empty());
}

#[test]
fn invert_undoes_apply() {
    let s = Scaler {
        mean: vec![1.5, -20.0, 0.0],
        std: vec![0.25, 3.0, 1e-3],
    };
    let v = vec![2.0, -17.5, 0.004, -1.0, 0.0, 1e3];
    let mut w = v.clone();
    s.apply_rows(&mut w).unwrap();
    assert!((w[0] - 2.0).abs() < 1e-12 && (w[4] - 20.0 / 3.0).abs() < 1e-12);
    s.invert_rows(&mut w).unwrap();
    for (a, b) in v.iter().zip(&w) {
        assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "{a} {b}");
    }
    let mut row = [0.0, 1.0, -2.0];
    s.invert(&mut row).unwrap();
    assert_eq!(row, [1.5, -17.0, -0.002]);
    s.apply(&mut row).unwrap();
    assert!((row[1] - 1.0).abs() < 1e-12);
    let mut spread = [1.0, 2.0, 3.0];
    s.invert_spread_rows(&mut spread).unwrap();
    assert_eq!(spread, [0.25, 6.0, 0.003]);
    assert!(s.apply(&mut [0.0; 4]).is_err());
    assert!(
        Scaler {
            mean: vec![0.0],
            std: vec![0.0]
        }
        .validate()
        .is_err()
    );
}

#[test]
fn subset_takes_whole_runs() {
    let d = toy();
    let s = d.subset(&[1]).unwrap();
    assert_eq!(
        (s.runs, s.steps, s.names.clone()),
        (1, 4, vec!["b".to_owned()])
    );
    assert_eq!(s.x, d.x_run(1));
    assert_eq!(s.y, d.y_run(1));
    assert!(d.subset(&[2]).is_err());
}

#[test]
fn outputs_names_units_labels() {
    let s: ShipStateJson = serde_json::from_value(serde_json::json!({
        "version": shipcast_msg::SHIP_STATE_VERSION, "seq": 0, "t": 0.0,
        "x": 10.0, "y": 20.0, "z": 3.0, "roll": 4.0, "pitch": 5.0, "yaw": 6.0,
        "u": 1.0, "v": 2.0, "w": 30.0, "p": 40.0, "q": 50.0, "r": 7.0,
        "rudder": 0.1, "validity": 0
    }))
    .unwrap();
    assert_eq!(
        Outputs::CourseKeeping.label(&s),
        [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    );
    assert_eq!(Outputs::Turning.label(&s), [1.0, 2.0, 3.0, 4.0, 5.0, 7.0]);
    assert_eq!(Outputs::CourseKeeping.names()[5], "yaw");
    assert_eq!(Outputs::Turning.names()[5], "yaw_rate");
    assert_eq!(
        Outputs::Turning.units(),
        ["m/s", "m/s", "m", "rad", "rad", "rad/s"]
    );
    assert_eq!(Outputs::CourseKeeping.units()[5], "rad");
}
