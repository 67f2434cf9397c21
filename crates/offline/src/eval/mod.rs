//! Evaluation: the paper's L2 and L∞ errors, quantiles, best and worst voyages, PDFs, the linear
//! baseline, uncertainty coverage, and their plots and report.
//!
//! Pure computation on plain numbers plus SVG/JSON writing: this module receives predictions as
//! [`VoyagePrediction`]s (truth, ensemble mean and standard deviation per DoF and time step, in
//! physical units) and knows nothing of candle, the network or voyages on disk. The lead's
//! `shipcast evaluate` builds the predictions (model and [`baseline::Fir`]) and calls
//! [`evaluate`]. Parts:
//! - [`metrics`]: `L2 = sqrt((1/T) Σ (y − ŷ)²)`, `L∞ = max |y − ŷ|` per voyage per DoF (ŷ the
//!   ensemble mean), their median and 25 %/75 % quantiles over voyages (type 7), best and worst
//!   voyages, the ±2σ/±5σ coverage and mean σ;
//! - [`baseline`]: a least-squares FIR model from the probe elevations to each DoF;
//! - [`pdf`]: histogram densities of truth and prediction;
//! - [`plots`]: the SVG figures (time histories of best/worst voyages with mean ± 5σ, PDFs and
//!   their log-scale tails);
//! - [`report`]: [`evaluate`], the [`Report`] written as `report.json`, and its Markdown table;
//!
//! Units are whatever the caller passes (SI: m, m/s, rad, rad/s) and are kept as they are in
//! `report.json`; plots show angles in degrees (labelled).

pub mod baseline;
pub mod metrics;
pub mod operability;
pub mod pdf;
pub mod plots;
pub mod reconstruction;
pub mod report;

use std::path::PathBuf;

pub use baseline::Fir;
pub use report::{Report, evaluate, evaluate_with_warmup};

/// What went wrong in evaluation; each message names the voyage, the DoF and the step where one
/// is at fault.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    #[error("no predictions to evaluate")]
    Empty,
    #[error("DoF list: {0}")]
    Dofs(String),
    #[error("voyage {voyage}: {field} has {got} values, expected {expected} ({why})")]
    Shape {
        voyage: String,
        field: &'static str,
        got: usize,
        expected: usize,
        why: String,
    },
    #[error("voyage {voyage}: DoF {dof}: {field} is {value} at step {step} (t = {t} s)")]
    NotFinite {
        voyage: String,
        dof: String,
        field: &'static str,
        value: f64,
        step: usize,
        t: f64,
    },
    #[error("voyage {voyage}: DoF {dof}: std is negative ({value}) at step {step} (t = {t} s)")]
    NegativeStd {
        voyage: String,
        dof: String,
        value: f64,
        step: usize,
        t: f64,
    },
    #[error("voyage {voyage}: t is {value} at step {step} (not finite)")]
    BadTime {
        voyage: String,
        step: usize,
        value: f64,
    },
    #[error("voyage name {0:?} appears twice")]
    DuplicateVoyage(String),
    #[error("baseline: {0}")]
    Baseline(String),
    #[error("FIR fit: {0}")]
    Fit(String),
    #[error("writing {}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("serialising the report: {0}")]
    Json(#[from] serde_json::Error),
}

/// The prediction for one voyage, in physical units. `truth`, `mean` and `std` are row-major
/// `[T × D]`: value of DoF `d` at step `i` is `[i * D + d]`; `t` has the T data times (s).
#[derive(Debug, Clone, PartialEq)]
pub struct VoyagePrediction {
    pub name: String,
    pub t: Vec<f64>,
    pub truth: Vec<f64>,
    /// Ensemble mean ŷ.
    pub mean: Vec<f64>,
    /// Ensemble standard deviation σ (zeros for a deterministic model such as the baseline).
    pub std: Vec<f64>,
}

/// Names and units of the D degrees of freedom, in column order (`u`/`m/s`, `roll`/`rad`, …).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Dofs {
    pub names: Vec<String>,
    pub units: Vec<String>,
}

impl Dofs {
    /// Number of DoFs.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// True with no DoF.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Checks there is at least one DoF and one unit per name.
    pub fn validate(&self) -> Result<(), EvalError> {
        if self.names.is_empty() {
            return Err(EvalError::Dofs("no DoF".into()));
        }
        if self.units.len() != self.names.len() {
            return Err(EvalError::Dofs(format!(
                "{} names but {} units",
                self.names.len(),
                self.units.len()
            )));
        }
        Ok(())
    }
}

impl VoyagePrediction {
    /// Number of time steps T.
    pub fn steps(&self) -> usize {
        self.t.len()
    }

    /// Checks shapes (`truth`, `mean`, `std` each `T × D` with T = `t.len()` ≥ 1), finiteness
    /// of every value and σ ≥ 0.
    pub fn validate(&self, dofs: &Dofs) -> Result<(), EvalError> {
        let d = dofs.len();
        let steps = self.t.len();
        if steps == 0 {
            return Err(EvalError::Shape {
                voyage: self.name.clone(),
                field: "t",
                got: 0,
                expected: 1,
                why: "a voyage needs at least one step".into(),
            });
        }
        if let Some((step, &value)) = self.t.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(EvalError::BadTime {
                voyage: self.name.clone(),
                step,
                value,
            });
        }
        for (field, v) in [
            ("truth", &self.truth),
            ("mean", &self.mean),
            ("std", &self.std),
        ] {
            if v.len() != steps * d {
                return Err(EvalError::Shape {
                    voyage: self.name.clone(),
                    field,
                    got: v.len(),
                    expected: steps * d,
                    why: format!("{steps} steps × {d} DoFs"),
                });
            }
            for (i, &value) in v.iter().enumerate() {
                let (step, dof) = (i / d, i % d);
                if !value.is_finite() {
                    return Err(EvalError::NotFinite {
                        voyage: self.name.clone(),
                        dof: dofs.names[dof].clone(),
                        field,
                        value,
                        step,
                        t: self.t[step],
                    });
                }
                if field == "std" && value < 0.0 {
                    return Err(EvalError::NegativeStd {
                        voyage: self.name.clone(),
                        dof: dofs.names[dof].clone(),
                        value,
                        step,
                        t: self.t[step],
                    });
                }
            }
        }
        Ok(())
    }

    /// Column `d` of `truth` (T values).
    pub fn truth_of(&self, d: usize, dofs: usize) -> Vec<f64> {
        column(&self.truth, d, dofs)
    }

    /// Column `d` of `mean`.
    pub fn mean_of(&self, d: usize, dofs: usize) -> Vec<f64> {
        column(&self.mean, d, dofs)
    }

    /// Column `d` of `std`.
    pub fn std_of(&self, d: usize, dofs: usize) -> Vec<f64> {
        column(&self.std, d, dofs)
    }
}

fn column(v: &[f64], d: usize, dofs: usize) -> Vec<f64> {
    v.iter().skip(d).step_by(dofs.max(1)).copied().collect()
}

/// Validates a set of predictions against the DoFs: non-empty, each valid, names unique.
pub fn validate_all(predictions: &[VoyagePrediction], dofs: &Dofs) -> Result<(), EvalError> {
    dofs.validate()?;
    if predictions.is_empty() {
        return Err(EvalError::Empty);
    }
    let mut seen = std::collections::BTreeSet::new();
    for p in predictions {
        p.validate(dofs)?;
        if !seen.insert(p.name.as_str()) {
            return Err(EvalError::DuplicateVoyage(p.name.clone()));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dofs() -> Dofs {
        Dofs {
            names: vec!["heave".into(), "roll".into()],
            units: vec!["m".into(), "rad".into()],
        }
    }

    fn one() -> VoyagePrediction {
        VoyagePrediction {
            name: "ck-001".into(),
            t: vec![0.0, 0.5],
            truth: vec![0.0, 0.1, 0.2, 0.3],
            mean: vec![0.0, 0.1, 0.2, 0.3],
            std: vec![0.0; 4],
        }
    }

    #[test]
    fn a_valid_prediction_passes_and_columns_are_strided() {
        let p = one();
        p.validate(&dofs()).unwrap();
        assert_eq!(p.truth_of(1, 2), vec![0.1, 0.3]);
    }

    #[test]
    fn errors_name_the_voyage_the_dof_and_the_step() {
        let mut p = one();
        p.mean[3] = f64::NAN;
        let e = p.validate(&dofs()).unwrap_err().to_string();
        assert_eq!(
            e,
            "voyage ck-001: DoF roll: mean is NaN at step 1 (t = 0.5 s)"
        );
        let mut p = one();
        p.std[2] = -1.0;
        let e = p.validate(&dofs()).unwrap_err().to_string();
        assert!(e.contains("DoF heave: std is negative"), "{e}");
        let mut p = one();
        p.truth.pop();
        let e = p.validate(&dofs()).unwrap_err().to_string();
        assert!(e.contains("truth has 3 values, expected 4"), "{e}");
    }

    #[test]
    fn duplicate_names_and_bad_dofs_are_refused() {
        assert!(matches!(
            validate_all(&[one(), one()], &dofs()),
            Err(EvalError::DuplicateVoyage(_))
        ));
        let bad = Dofs {
            names: vec!["a".into()],
            units: vec![],
        };
        assert!(validate_all(&[one()], &bad).is_err());
        assert!(matches!(validate_all(&[], &dofs()), Err(EvalError::Empty)));
    }
}
