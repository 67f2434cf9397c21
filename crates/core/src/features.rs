//! What a model sees and says, shared by the model and its training: the output set of a model
//! ([`Outputs`]: course-keeping or turning, their names, units and labels), the condition
//! inputs it may have beside the probes ([`Condition`]: the ship's speed) and the standard
//! scaler of inputs and outputs ([`Scaler`]). Below both `model` and `train`, so that neither
//! imports the other for them; fitting a scaler to a dataset is `train::dataset`'s.

use serde::{Deserialize, Serialize};

use shipcast_msg::ShipStateJson;

use crate::frame::{self, Motion, Pose};

/// Number of outputs (DoFs) of every model.
pub const OUTPUT_COUNT: usize = 6;

/// Which outputs a model has: course-keeping `[u, v, heave, roll, pitch, yaw]` or turning
/// `[u, v, heave, roll, pitch, yaw rate]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outputs {
    CourseKeeping,
    Turning,
}

impl Outputs {
    /// Names of the outputs, in label order: `u, v, heave, roll, pitch` and `yaw`
    /// (course-keeping) or `yaw_rate` (turning).
    pub fn names(self) -> [&'static str; OUTPUT_COUNT] {
        let last = match self {
            Outputs::CourseKeeping => "yaw",
            Outputs::Turning => "yaw_rate",
        };
        ["u", "v", "heave", "roll", "pitch", last]
    }

    /// SI units of [`Outputs::names`]: `m/s, m/s, m, rad, rad` and `rad` or `rad/s`.
    pub fn units(self) -> [&'static str; OUTPUT_COUNT] {
        let last = match self {
            Outputs::CourseKeeping => "rad",
            Outputs::Turning => "rad/s",
        };
        ["m/s", "m/s", "m", "rad", "rad", last]
    }

    /// The label of one ship state: `[u, v, z, roll, pitch, yaw]` (course-keeping) or
    /// `[u, v, z, roll, pitch, r]` (turning); heave is `z`, relative to the calm equilibrium.
    pub fn label(self, s: &ShipStateJson) -> [f64; OUTPUT_COUNT] {
        self.label_of([s.u, s.v, s.z, s.roll, s.pitch, s.yaw, s.r])
    }

    /// [`Outputs::label`] from `[u, v, z, roll, pitch, yaw, r]`.
    pub fn label_of(self, s: [f64; 7]) -> [f64; OUTPUT_COUNT] {
        let last = match self {
            Outputs::CourseKeeping => s[5],
            Outputs::Turning => s[6],
        };
        [s[0], s[1], s[2], s[3], s[4], last]
    }

    /// The name used in configs and `model.json`: `course_keeping` or `turning`.
    pub fn as_str(self) -> &'static str {
        match self {
            Outputs::CourseKeeping => "course_keeping",
            Outputs::Turning => "turning",
        }
    }
}

/// An input a model may have beside its probes, one column each after the probes' (`model.json`
/// `conditions`, `[data] conditions` in a training file): what tells one network for the whole
/// envelope which condition it is in. Every value comes from the ship's own recent track, the
/// same way offline (each step's trailing window of the voyage) and live (the daemon's live
/// frame): its mean motion over the last [`frame::LIVE_MOTION_WINDOW_S`] ([`frame::mean_motion`]).
/// Over a forecast's horizon the nowcast's value holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Condition {
    /// The mean forward speed (m/s): the wave-induced surge averaged out, the speed the ship
    /// is making.
    Speed,
}

impl Condition {
    /// The name in configs and `model.json`.
    pub fn as_str(self) -> &'static str {
        match self {
            Condition::Speed => "speed",
        }
    }

    /// The value from the ship's mean motion; `None` (fewer than two ship states yet): from
    /// the latest state's own reading `surge` (its log's `u`), or 0 without one.
    pub fn value(self, motion: Option<&Motion>, surge: Option<f64>) -> f64 {
        match self {
            Condition::Speed => motion.map_or(surge.unwrap_or(0.0), |m| m.u),
        }
    }
}

/// The values of `conditions` for one mean motion (`surge`: the latest state's reported `u`,
/// what stands in before there is a mean motion; [`Condition::value`]).
pub fn condition_row(
    conditions: &[Condition],
    motion: Option<&Motion>,
    surge: Option<f64>,
) -> Vec<f64> {
    conditions.iter().map(|c| c.value(motion, surge)).collect()
}

/// `[T × C]`: the values of `conditions` at every step of a track (`times` ascending, one pose
/// and one reported surge velocity `u` each), each from the states of the trailing
/// [`frame::LIVE_MOTION_WINDOW_S`] up to and including the step, as the daemon keeps them.
pub fn trailing_conditions(
    conditions: &[Condition],
    times: &[f64],
    poses: &[Pose],
    surge: &[f64],
) -> Vec<f64> {
    if conditions.is_empty() {
        return Vec::new();
    }
    let states: Vec<(f64, Pose)> = times.iter().copied().zip(poses.iter().copied()).collect();
    frame::trailing_mean_motions(&states, frame::LIVE_MOTION_WINDOW_S)
        .into_iter()
        .zip(surge)
        .flat_map(|(m, &u)| condition_row(conditions, m.map(|m| m.0).as_ref(), Some(u)))
        .collect()
}

/// Which outputs a model predicts about one of its condition inputs instead of absolutely, by
/// output name (`model.json` `about`, `[data] about` in a training file): `{ u = "speed" }`
/// makes the label of surge `u − U`, `U` the speed input of the same step (over a forecast's
/// horizon, the nowcast's held), and the forecast adds `U` back. What a linear filter does
/// for free by passing the input through, an LSTM otherwise has to learn: surge across the
/// envelope is mostly the speed, and its wave-induced part a small difference of two large
/// numbers in a label scaled to the speed's spread. Empty: every output absolute (the paper's).
pub type About = std::collections::BTreeMap<String, Condition>;

/// A model's [`About`] resolved against its outputs and conditions: `(output, condition)`
/// index pairs, and how many condition values end every raw input row.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct LabelOffsets {
    pairs: Vec<(usize, usize)>,
    conditions: usize,
}

impl LabelOffsets {
    /// Checks `about` for a model with `outputs` and `conditions`: every key one of the
    /// outputs' names, every value one of the conditions (the message names the entry).
    pub fn new(outputs: Outputs, conditions: &[Condition], about: &About) -> Result<Self, String> {
        let names = outputs.names();
        let mut pairs = Vec::with_capacity(about.len());
        for (name, c) in about {
            let Some(d) = names.iter().position(|n| n == name) else {
                return Err(format!(
                    "about: `{name}` is not an output of a {} model (its outputs: {})",
                    outputs.as_str(),
                    names.join(", ")
                ));
            };
            let Some(j) = conditions.iter().position(|x| x == c) else {
                return Err(format!(
                    "about: `{name}` is predicted about `{}`, which is not one of the conditions \
                     (add it to `conditions`)",
                    c.as_str()
                ));
            };
            pairs.push((d, j));
        }
        Ok(Self {
            pairs,
            conditions: conditions.len(),
        })
    }

    /// No output is relative.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// What each output's label is relative to (`[OUTPUT_COUNT]`, 0 for an absolute one),
    /// from a row (f64, or a network's f32 input row) whose last values are the model's
    /// conditions (a raw input row, or the condition values alone).
    pub fn of<T: Copy + Into<f64>>(&self, row: &[T]) -> [f64; OUTPUT_COUNT] {
        let mut off = [0.0; OUTPUT_COUNT];
        let first = row.len().saturating_sub(self.conditions);
        for &(d, j) in &self.pairs {
            off[d] = row.get(first + j).map_or(0.0, |&v| v.into());
        }
        off
    }
}

/// Rows of `k` probe values followed by `c` condition values, from `[T × k]` probes and
/// `[T × c]` conditions: a network's raw input rows. `c = 0`: the probes.
pub fn with_conditions(probes: &[f32], k: usize, conditions: &[f64], c: usize) -> Vec<f32> {
    if c == 0 {
        return probes.to_vec();
    }
    probes
        .chunks_exact(k)
        .zip(conditions.chunks_exact(c))
        .flat_map(|(p, q)| p.iter().copied().chain(q.iter().map(|&v| v as f32)))
        .collect()
}

/// Zero-mean, unit-std scaling of each column: `z = (v − mean) / std`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scaler {
    pub mean: Vec<f64>,
    pub std: Vec<f64>,
}

/// Why a scaler cannot be used: its shape, or values that do not fit it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("scaler: {reason}")]
pub struct ScalerError {
    pub reason: String,
}

/// A column whose std is at most this times `max(|mean|, 1)` counts as constant (std kept 1).
pub const CONSTANT_COLUMN_RELATIVE_STD: f64 = 1e-12;

impl Scaler {
    /// Mean and population std (divisor n, as scikit-learn's `StandardScaler`) of each of
    /// `columns` columns of the row-major `values`, in f64. A constant column (std ≤
    /// [`CONSTANT_COLUMN_RELATIVE_STD`] · max(|mean|, 1), e.g. a probe in calm water) keeps
    /// std = 1, so it standardises to 0 and inverts back to its mean instead of failing.
    pub fn fit(values: &[f32], columns: usize) -> Result<Self, ScalerError> {
        if columns == 0 || values.is_empty() || !values.len().is_multiple_of(columns) {
            return Err(ScalerError {
                reason: format!("cannot fit {columns} columns to {} values", values.len()),
            });
        }
        let rows = values.len() / columns;
        let mut mean = vec![0.0f64; columns];
        for row in values.chunks_exact(columns) {
            for (m, &v) in mean.iter_mut().zip(row) {
                *m += f64::from(v);
            }
        }
        mean.iter_mut().for_each(|m| *m /= rows as f64);
        let mut var = vec![0.0f64; columns];
        for row in values.chunks_exact(columns) {
            for ((s, &v), m) in var.iter_mut().zip(row).zip(&mean) {
                let d = f64::from(v) - m;
                *s += d * d;
            }
        }
        let std = var
            .iter()
            .zip(&mean)
            .map(|(s, m)| {
                let sd = (s / rows as f64).sqrt();
                if sd <= CONSTANT_COLUMN_RELATIVE_STD * m.abs().max(1.0) {
                    1.0
                } else {
                    sd
                }
            })
            .collect();
        let scaler = Self { mean, std };
        scaler.validate()?;
        Ok(scaler)
    }

    /// Number of columns.
    pub fn columns(&self) -> usize {
        self.mean.len()
    }

    /// Checks the scaler (e.g. after reading `model.json`): as many means as stds, at least
    /// one, means finite, stds finite and > 0.
    pub fn validate(&self) -> Result<(), ScalerError> {
        let bad = |reason: String| Err(ScalerError { reason });
        if self.mean.is_empty() || self.mean.len() != self.std.len() {
            return bad(format!(
                "{} means and {} stds (need the same number, at least 1)",
                self.mean.len(),
                self.std.len()
            ));
        }
        for (i, (m, s)) in self.mean.iter().zip(&self.std).enumerate() {
            if !m.is_finite() {
                return bad(format!("mean[{i}] is not finite ({m})"));
            }
            if !(s.is_finite() && *s > 0.0) {
                return bad(format!("std[{i}] must be finite and > 0, got {s}"));
            }
        }
        Ok(())
    }

    fn check_rows(&self, len: usize) -> Result<(), ScalerError> {
        let c = self.columns();
        if c == 0 || !len.is_multiple_of(c) {
            return Err(ScalerError {
                reason: format!("{len} values are not whole rows of {c} columns"),
            });
        }
        Ok(())
    }

    /// Standardises one row in place: `z = (v − mean) / std`.
    pub fn apply(&self, row: &mut [f64]) -> Result<(), ScalerError> {
        self.apply_rows(row)
    }

    /// Back to physical units, one row in place: `v = z std + mean`.
    pub fn invert(&self, row: &mut [f64]) -> Result<(), ScalerError> {
        self.invert_rows(row)
    }

    /// [`Scaler::apply`] on every row of the row-major `rows`.
    pub fn apply_rows(&self, rows: &mut [f64]) -> Result<(), ScalerError> {
        self.check_rows(rows.len())?;
        for row in rows.chunks_exact_mut(self.columns()) {
            for ((v, m), s) in row.iter_mut().zip(&self.mean).zip(&self.std) {
                *v = (*v - m) / s;
            }
        }
        Ok(())
    }

    /// [`Scaler::invert`] on every row of the row-major `rows` (e.g. a predicted mean).
    pub fn invert_rows(&self, rows: &mut [f64]) -> Result<(), ScalerError> {
        self.check_rows(rows.len())?;
        for row in rows.chunks_exact_mut(self.columns()) {
            for ((v, m), s) in row.iter_mut().zip(&self.mean).zip(&self.std) {
                *v = *v * s + m;
            }
        }
        Ok(())
    }

    /// A spread (standard deviation) back to physical units, every row in place: `σ = σ_z std`
    /// (no mean: a spread is a difference). For an ensemble's standard deviation.
    pub fn invert_spread_rows(&self, rows: &mut [f64]) -> Result<(), ScalerError> {
        self.check_rows(rows.len())?;
        for row in rows.chunks_exact_mut(self.columns()) {
            for (v, s) in row.iter_mut().zip(&self.std) {
                *v *= s;
            }
        }
        Ok(())
    }

    /// Standardises f32 values (row-major, one column per entry) in f64 and rounds back to
    /// f32: how every network input is made, offline and in the daemon alike.
    pub fn apply_f32(&self, values: &[f32]) -> Vec<f32> {
        values
            .chunks_exact(self.columns())
            .flat_map(|row| {
                row.iter()
                    .zip(&self.mean)
                    .zip(&self.std)
                    .map(|((&v, m), s)| ((f64::from(v) - m) / s) as f32)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight track at 5 m/s, then 10 m/s from t = 60 s: the speed input is 0 at the first
    /// step (no motion yet), 5 until the change, and 10 once the window holds only the new
    /// speed (30 s later), a blend in between.
    #[test]
    fn the_speed_input_is_the_trailing_window_mean() {
        let dt = 0.5;
        let times: Vec<f64> = (0..241).map(|i| i as f64 * dt).collect();
        let poses: Vec<Pose> = times
            .iter()
            .map(|&t| Pose {
                x: 5.0 * t.min(60.0) + 10.0 * (t - 60.0).max(0.0),
                y: 0.0,
                yaw: 0.0,
            })
            .collect();
        let surge = vec![4.5; times.len()];
        let v = trailing_conditions(&[Condition::Speed], &times, &poses, &surge);
        assert_eq!(v.len(), 241);
        // One state: its own reported surge stands in.
        assert_eq!(v[0], 4.5);
        assert!((v[1] - 5.0).abs() < 1e-12 && (v[120] - 5.0).abs() < 1e-12);
        assert!(v[140] > 5.0 && v[140] < 10.0, "{}", v[140]);
        assert!((v[180] - 10.0).abs() < 1e-12, "{}", v[180]);
        assert!(trailing_conditions(&[], &times, &poses, &surge).is_empty());
        assert_eq!(Condition::Speed.value(None, None), 0.0);
        let rows = with_conditions(&[1.0, 2.0, 3.0, 4.0], 2, &[9.0, 8.0], 1);
        assert_eq!(rows, vec![1.0, 2.0, 9.0, 3.0, 4.0, 8.0]);
        let c: Vec<Condition> = serde_json::from_str(r#"["speed"]"#).unwrap();
        assert_eq!(c, vec![Condition::Speed]);
        assert!(serde_json::from_str::<Vec<Condition>>(r#"["heading"]"#).is_err());
    }

    /// `{ u = "speed" }` puts surge about the speed column at the end of any row; a wrong
    /// output name or a condition the model lacks is refused by name.
    #[test]
    fn label_offsets_put_an_output_about_a_condition() {
        let about: About = [("u".to_string(), Condition::Speed)].into();
        let off = LabelOffsets::new(Outputs::CourseKeeping, &[Condition::Speed], &about).unwrap();
        assert!(!off.is_empty());
        assert_eq!(off.of(&[0.1, 0.2, 7.5]), [7.5, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(off.of(&[7.5]), off.of(&[0.3f32, 7.5]));
        let none = LabelOffsets::new(Outputs::Turning, &[], &About::new()).unwrap();
        assert!(none.is_empty() && none.of(&[1.0, 2.0]) == [0.0; OUTPUT_COUNT]);
        let bad: About = [("surge".to_string(), Condition::Speed)].into();
        let e = LabelOffsets::new(Outputs::CourseKeeping, &[Condition::Speed], &bad).unwrap_err();
        assert!(e.contains("`surge`") && e.contains("u, v, heave"), "{e}");
        let e = LabelOffsets::new(Outputs::CourseKeeping, &[], &about).unwrap_err();
        assert!(e.contains("`speed`") && e.contains("conditions"), "{e}");
        let a: About = toml::from_str(r#"u = "speed""#).unwrap();
        assert_eq!(a, about);
    }
}
