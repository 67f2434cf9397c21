//! End-to-end evaluation on synthetic predictions: 5 voyages of sine truth with errors chosen so
//! every number of the report can be computed by hand, plus a baseline; the report directory's
//! files exist, `report.json` parses and holds those numbers, and the SVGs are well-formed.

use std::f64::consts::PI;
use std::path::Path;

use shipcast::eval::baseline::{Fir, FirConfig};
use shipcast::eval::{Dofs, EvalError, VoyagePrediction, evaluate};

const T: usize = 100;
const DT: f64 = 0.5;

fn dofs() -> Dofs {
    Dofs {
        names: vec!["heave".into(), "roll".into()],
        units: vec!["m".into(), "rad".into()],
    }
}

/// Voyage i: heave truth 2 sin(2π t / 12 + i), roll truth 0.1 sin(2π t / 15 + i).
/// Model errors: heave +0.1 (i + 1) at every step; roll +a_i at every step with a = 0.01 (i + 1),
/// except voyage 0 whose step 10 is off by 0.2. σ: heave 0.06 (i + 1), roll 0.012.
fn model() -> Vec<VoyagePrediction> {
    (0..5)
        .map(|i| {
            let fi = i as f64;
            let t: Vec<f64> = (0..T).map(|s| s as f64 * DT).collect();
            let mut truth = Vec::new();
            let mut mean = Vec::new();
            let mut std = Vec::new();
            for (s, &ts) in t.iter().enumerate() {
                let heave = 2.0 * (2.0 * PI * ts / 12.0 + fi).sin();
                let roll = 0.1 * (2.0 * PI * ts / 15.0 + fi).sin();
                let roll_err = if i == 0 && s == 10 {
                    0.2
                } else {
                    0.01 * (fi + 1.0)
                };
                truth.extend([heave, roll]);
                mean.extend([heave + 0.1 * (fi + 1.0), roll + roll_err]);
                std.extend([0.06 * (fi + 1.0), 0.012]);
            }
            VoyagePrediction {
                name: format!("ck-{i:03}"),
                t,
                truth,
                mean,
                std,
            }
        })
        .collect()
}

/// The baseline: heave off by 0.5 everywhere, roll by 0.05; given in reverse order.
fn baseline(model: &[VoyagePrediction]) -> Vec<VoyagePrediction> {
    model
        .iter()
        .rev()
        .map(|m| {
            let mean = m
                .truth
                .iter()
                .enumerate()
                .map(|(k, y)| y + if k % 2 == 0 { 0.5 } else { -0.05 })
                .collect();
            VoyagePrediction {
                mean,
                std: vec![0.0; m.truth.len()],
                ..m.clone()
            }
        })
        .collect()
}

/// A small well-formedness check of an SVG file: one root `<svg>`, every tag closed in order,
/// quotes balanced inside tags, no NaN or infinity in the numbers.
fn assert_well_formed(path: &Path) {
    let s = std::fs::read_to_string(path).unwrap();
    assert!(s.starts_with("<svg "), "{}: no <svg> root", path.display());
    assert!(
        !s.contains("NaN") && !s.contains("inf"),
        "{}",
        path.display()
    );
    let mut stack: Vec<String> = Vec::new();
    let mut rest = s.as_str();
    let mut roots = 0;
    while let Some(open) = rest.find('<') {
        let close = rest[open..].find('>').expect("unclosed tag") + open;
        let tag = &rest[open + 1..close];
        assert_eq!(tag.matches('"').count() % 2, 0, "quotes in <{tag}>");
        assert!(!tag.contains('<'), "nested < in <{tag}>");
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(
                stack.pop().as_deref(),
                Some(name.trim()),
                "{}",
                path.display()
            );
        } else if !tag.ends_with('/') {
            let name = tag.split_whitespace().next().unwrap().to_owned();
            if stack.is_empty() {
                roots += 1;
            }
            stack.push(name);
        }
        rest = &rest[close + 1..];
    }
    assert!(stack.is_empty(), "{}: unclosed {stack:?}", path.display());
    assert_eq!(roots, 1);
}

#[test]
fn end_to_end_report_with_hand_computed_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let m = model();
    let b = baseline(&m);
    let report = evaluate(&m, &dofs(), Some(&b), &out).unwrap();

    for f in [
        "report.json",
        "time_best_l2.svg",
        "time_worst_l2.svg",
        "time_best_linf.svg",
        "time_worst_linf.svg",
        "pdf.svg",
        "pdf_log.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let num = |v: &serde_json::Value| v.as_f64().unwrap();
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;

    // Heave: L2 = L∞ = 0.1 (i + 1); type-7 quantiles of 0.1..0.5: 0.2, 0.3, 0.4.
    let heave = &json["model"]["summary"][0];
    assert_eq!(heave["dof"], "heave");
    assert!(close(num(&heave["l2"]["median"]), 0.3));
    assert!(close(num(&heave["l2"]["q25"]), 0.2));
    assert!(close(num(&heave["l2"]["q75"]), 0.4));
    assert_eq!(heave["best_l2"]["voyage"], "ck-000");
    assert_eq!(heave["worst_linf"]["voyage"], "ck-004");

    // Roll, voyage 0: 99 errors of 0.01 and one of 0.2 over T = 100:
    // L2 = sqrt((99 · 1e-4 + 0.04) / 100) = sqrt(4.99e-4) = 0.022338…, L∞ = 0.2.
    let v0 = &json["model"]["voyages"][0];
    assert_eq!(v0["voyage"], "ck-000");
    assert!(close(num(&v0["l2"][1]), 4.99e-4f64.sqrt()));
    assert!(close(num(&v0["linf"][1]), 0.2));
    // So for roll the L2 ranking is ck-001 (0.02) best, ck-004 (0.05) worst, while by L∞
    // ck-000 (0.2) is worst.
    let roll = &json["model"]["summary"][1];
    assert_eq!(roll["best_l2"]["voyage"], "ck-001");
    assert_eq!(roll["worst_l2"]["voyage"], "ck-004");
    assert_eq!(roll["best_linf"]["voyage"], "ck-001");
    assert_eq!(roll["worst_linf"]["voyage"], "ck-000");
    assert!(close(num(&roll["worst_linf"]["value"]), 0.2));
    // Roll L2 over voyages: {0.022338, 0.02, 0.03, 0.04, 0.05}: median 0.03, q25 0.022338.
    assert!(close(num(&roll["l2"]["median"]), 0.03));
    assert!(close(num(&roll["l2"]["q25"]), 4.99e-4f64.sqrt()));

    // Coverage. Heave: |e| = 0.1 (i + 1) ≤ 2σ = 0.12 (i + 1) everywhere. Roll (σ = 0.012,
    // 2σ = 0.024, 5σ = 0.06): within 2σ the 99 + 100 samples of voyages 0 and 1 of 500; within
    // 5σ all but the spike.
    let cov = &json["coverage"];
    assert!(close(num(&cov[0]["within_2sigma"]), 1.0));
    assert!(close(num(&cov[1]["within_2sigma"]), 199.0 / 500.0));
    assert!(close(num(&cov[1]["within_5sigma"]), 499.0 / 500.0));
    assert!(close(num(&cov[1]["mean_sigma"]), 0.012));
    assert!(close(num(&cov[0]["mean_sigma"]), 0.18));
    assert_eq!(cov[1]["samples"], 500);

    // The baseline, given in reverse order, is reported in the model's order: heave 0.5, roll 0.05.
    let base = &json["baseline"];
    assert_eq!(base["voyages"][0]["voyage"], "ck-000");
    assert!(close(num(&base["summary"][0]["l2"]["median"]), 0.5));
    assert!(close(num(&base["voyages"][3]["linf"][1]), 0.05));

    // PDFs: each curve integrates to 1.
    for p in json["pdfs"].as_array().unwrap() {
        let w = (num(&p["hi"]) - num(&p["lo"])) / p["centres"].as_array().unwrap().len() as f64;
        for c in ["truth", "model", "baseline"] {
            let s: f64 = p[c].as_array().unwrap().iter().map(num).sum();
            assert!((s * w - 1.0).abs() < 1e-9, "{c} integrates to {}", s * w);
        }
    }

    // The returned report is what was written.
    assert_eq!(report.voyages, 5);
    assert!(close(report.median_l2()[0], 0.3));
    assert_eq!(report.figures.len(), 6);

    // The table: heave in m, roll in degrees (0.03 rad = 1.72 deg).
    let table = report.summary_table();
    assert!(
        table.contains("| heave | m | 0.300 [0.200, 0.400] | 0.500 [0.500, 0.500] |"),
        "{table}"
    );
    assert!(table.contains("| roll | deg | 1.72 ["), "{table}");
    assert!(table.contains("| 39.8 % | 99.8 % |"), "{table}");

    for f in &report.figures {
        assert_well_formed(&out.join(f));
    }
    // The worst-L∞ figure shows each DoF's own worst voyage, with band and baseline.
    let worst = std::fs::read_to_string(out.join("time_worst_linf.svg")).unwrap();
    assert!(worst.contains("heave worst L∞: ck-004") && worst.contains("roll worst L∞: ck-000"));
    assert!(worst.contains("<polygon") && worst.contains("FIR baseline"));
}

#[test]
fn bad_input_is_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never");
    let mut m = model();
    m[2].std[7] = f64::INFINITY;
    let e = evaluate(&m, &dofs(), None, &out).unwrap_err();
    assert_eq!(
        e.to_string(),
        "voyage ck-002: DoF roll: std is inf at step 3 (t = 1.5 s)"
    );
    assert!(!out.exists());

    let m = model();
    let mut b = baseline(&m);
    b.pop();
    let e = evaluate(&m, &dofs(), Some(&b), &out).unwrap_err();
    assert!(matches!(e, EvalError::Baseline(_)), "{e}");
    let mut b = baseline(&m);
    b[0].truth[4] += 1.0;
    let e = evaluate(&m, &dofs(), Some(&b), &out)
        .unwrap_err()
        .to_string();
    assert!(e.contains("voyage ck-004: DoF heave: truth differs"), "{e}");
    assert!(!out.exists());
}

#[test]
fn a_fitted_fir_baseline_evaluates_beside_the_model() {
    // A 2-probe system y = FIR(η) + 0.3 from 6 training runs; the fitted baseline on 3 new runs
    // predicts the truth to rounding, so its L2 is ~0 and far below the model's.
    let (runs, k, d) = (9, 2, 2);
    let mut state = 12345u64;
    let mut next = || {
        // xorshift: deterministic input noise without a dependency on a distribution.
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let x: Vec<f32> = (0..runs * T * k).map(|_| next() as f32).collect();
    let system = Fir {
        inputs: k,
        outputs: d,
        lags: 3,
        ridge: 0.0,
        bias: vec![0.3, -0.3],
        weights: vec![
            1.0, 0.5, 0.25, 0.0, 0.0, -1.0, 0.0, 0.2, // DoF 0
            0.0, 0.0, 0.1, 0.1, 2.0, 0.0, 0.0, 0.0, // DoF 1
        ],
    };
    let y: Vec<f64> = (0..runs)
        .flat_map(|r| system.predict(&x[r * T * k..(r + 1) * T * k]).unwrap())
        .collect();
    let fit = Fir::fit(
        &x[..6 * T * k],
        &y[..6 * T * d],
        6,
        T,
        k,
        d,
        &FirConfig::default(),
    )
    .unwrap();
    let t: Vec<f64> = (0..T).map(|s| s as f64 * DT).collect();
    let mut model = Vec::new();
    let mut base = Vec::new();
    for r in 6..runs {
        let truth = y[r * T * d..(r + 1) * T * d].to_vec();
        let name = format!("v{r}");
        base.push(
            shipcast::eval::baseline::prediction(
                &fit,
                &name,
                t.clone(),
                &x[r * T * k..(r + 1) * T * k],
                truth.clone(),
            )
            .unwrap(),
        );
        model.push(VoyagePrediction {
            name,
            t: t.clone(),
            mean: truth.iter().map(|v| v + 0.1).collect(),
            std: vec![0.05; truth.len()],
            truth,
        });
    }
    let dir = tempfile::tempdir().unwrap();
    let report = evaluate(&model, &dofs(), Some(&base), dir.path()).unwrap();
    let b = report.baseline.unwrap();
    for s in &b.summary {
        // Default ridge 1e-6 against inputs of variance 1/12: bias well under 1e-4.
        assert!(s.l2.median < 1e-4, "{}: baseline L2 {}", s.dof, s.l2.median);
    }
    assert!((report.model.summary[0].l2.median - 0.1).abs() < 1e-12);
}
