//! The training envelope: what a model was trained on, measured the same way offline (over its
//! training voyages) and live (by the daemon, from the wave field it receives and the ship it
//! rides), so that a forecast made outside it can say so.
//!
//! Seven quantities ([`QUANTITIES`]), in two groups:
//! - the *conditions*, from the wave field's components and the ship's mean motion: the speed,
//!   the direction the waves come from relative to the mean heading (the project's convention,
//!   0° head seas, 180° following), Hs `4 √m0`, the mean period `Tm01 = 2π m0 / m1`, and the
//!   directional spreading (the energy-weighted circular standard deviation of the components'
//!   directions, `√(2 (1 − R))`: 0 long-crested, about 24° for cos-2s with s = 10);
//! - *what the model sees*, independent of how the voyages were made: the RMS of its
//!   standardised probe inputs over the last [`ProbeWindow`] (1 on its training data by
//!   construction of the scaler) and their mean encounter period `2π √(Σx² / Σẋ²)`.
//!
//! [`Envelope::of`] takes the range of every quantity over the measured windows of the training
//! voyages; [`Envelope::outside_by`] says how far a live value lies beyond its range
//! (the wave direction on the circle). Whether that is too far is the daemon's margin
//! (`[verification]`), not the model's. A field with no components, or a window not yet full,
//! gives NaN: unknown, never outside.

use std::collections::VecDeque;
use std::f64::consts::TAU;

use serde::{Deserialize, Serialize};

use crate::frame::{self, Pose};
use crate::probes::ProbeLayout;
use crate::waves::{WaveField, heading};

/// The quantities of an envelope, in order, with their units (defined with the status that
/// reports them).
pub use shipcast_msg::{
    ENVELOPE_QUANTITIES as QUANTITIES, ENVELOPE_QUANTITY_COUNT as QUANTITY_COUNT,
};
/// The probe statistics' window (s) of the envelopes `shipcast train` and `shipcast envelope`
/// measure: about ten encounters of the training sea, short against a change of course.
pub const WINDOW_S: f64 = 60.0;
/// Index of the wave direction (a circular quantity) in [`QUANTITIES`].
pub const WAVE_DIRECTION: usize = 1;
/// An arc of directions at least this wide (deg) is the whole circle (a turning circle meets
/// the waves from every side).
const FULL_CIRCLE_DEG: f64 = 300.0;

/// One tick's values of [`QUANTITIES`] (NaN: not known yet).
pub type Conditions = [f64; QUANTITY_COUNT];

/// The range of one quantity over the training windows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Range {
    pub name: String,
    pub unit: String,
    /// Least and greatest value seen. For `wave_direction` the arc from `min` (in [0, 360))
    /// counter to `max` (≥ `min`, possibly past 360: the arc wraps); `max − min ≥ 360` is the
    /// whole circle.
    pub min: f64,
    pub max: f64,
}

/// What a model was trained on (`model.json`'s `envelope`, `shipcast envelope`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Envelope {
    /// Voyages measured and windows taken (one per ship state once the windows were full).
    pub voyages: usize,
    pub windows: u64,
    /// The probe statistics' window (s).
    pub window_s: f64,
    /// Hash of the voyages measured ([`crate::train::dataset::voyages_hash`]), empty if unknown.
    #[serde(default)]
    pub voyages_hash: String,
    /// One range per quantity, in [`QUANTITIES`] order.
    pub ranges: Vec<Range>,
}

impl Envelope {
    /// The envelope of measured `conditions` (NaN values skipped); `None` with no window.
    pub fn of(conditions: &[Conditions], voyages: usize, window_s: f64) -> Option<Self> {
        if conditions.is_empty() {
            return None;
        }
        let ranges = QUANTITIES
            .iter()
            .enumerate()
            .map(|(q, (name, unit))| {
                let values: Vec<f64> = conditions
                    .iter()
                    .map(|c| c[q])
                    .filter(|v| v.is_finite())
                    .collect();
                let (min, max) = if values.is_empty() {
                    (f64::NAN, f64::NAN)
                } else if q == WAVE_DIRECTION {
                    smallest_arc(&values)
                } else {
                    let min = values.iter().copied().fold(f64::INFINITY, f64::min);
                    let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    (min, max)
                };
                Range {
                    name: (*name).to_owned(),
                    unit: (*unit).to_owned(),
                    min,
                    max,
                }
            })
            .collect();
        Some(Self {
            voyages,
            windows: conditions.len() as u64,
            window_s,
            voyages_hash: String::new(),
            ranges,
        })
    }

    /// Checks the block (`model.json`): one finite range per quantity, in order.
    pub fn validate(&self) -> Result<(), String> {
        if self.ranges.len() != QUANTITY_COUNT {
            return Err(format!(
                "envelope.ranges has {} entries, expected {QUANTITY_COUNT} ({})",
                self.ranges.len(),
                QUANTITIES.map(|q| q.0).join(", ")
            ));
        }
        for (i, (r, (name, _))) in self.ranges.iter().zip(QUANTITIES).enumerate() {
            if r.name != name {
                return Err(format!(
                    "envelope.ranges[{i}].name is {:?}, expected {name:?}",
                    r.name
                ));
            }
            // NaN: never measured (e.g. a calm-water model has no wave direction).
            let unmeasured = r.min.is_nan() && r.max.is_nan();
            if !unmeasured && r.min.partial_cmp(&r.max).is_none_or(|o| o.is_gt()) {
                return Err(format!(
                    "envelope.ranges[{i}] ({name}): min {} is not ≤ max {}",
                    r.min, r.max
                ));
            }
        }
        if self.window_s.is_nan() || self.window_s <= 0.0 {
            return Err(format!(
                "envelope.window_s = {} is not positive",
                self.window_s
            ));
        }
        Ok(())
    }

    /// How far each live value lies beyond its range (the quantity's unit; 0 inside, NaN
    /// unknown: the value or the range).
    pub fn outside_by(&self, c: &Conditions) -> Conditions {
        let mut out = [f64::NAN; QUANTITY_COUNT];
        for (q, (o, r)) in out.iter_mut().zip(&self.ranges).enumerate() {
            let v = c[q];
            if !v.is_finite() || !r.min.is_finite() || !r.max.is_finite() {
                continue;
            }
            *o = if q == WAVE_DIRECTION {
                arc_distance(r.min, r.max, v)
            } else {
                (r.min - v).max(v - r.max).max(0.0)
            };
        }
        out
    }
}

/// The smallest arc (deg, `(start, end)` with `end ≥ start`, `start` in [0, 360)) holding every
/// direction of `deg`: the circle less its largest empty gap.
fn smallest_arc(deg: &[f64]) -> (f64, f64) {
    let mut a: Vec<f64> = deg.iter().map(|d| d.rem_euclid(360.0)).collect();
    a.sort_by(f64::total_cmp);
    let n = a.len();
    let (mut gap, mut after) = (a[0] + 360.0 - a[n - 1], 0);
    for i in 1..n {
        if a[i] - a[i - 1] > gap {
            gap = a[i] - a[i - 1];
            after = i;
        }
    }
    let start = a[after];
    let width = 360.0 - gap;
    if width >= FULL_CIRCLE_DEG {
        (0.0, 360.0)
    } else {
        (start, start + width)
    }
}

/// Degrees from direction `v` to the arc `[start, end]` (0 inside).
fn arc_distance(start: f64, end: f64, v: f64) -> f64 {
    if end - start >= 360.0 {
        return 0.0;
    }
    let off = (v - start).rem_euclid(360.0);
    if off <= end - start {
        0.0
    } else {
        // Beyond the end, or before the start going the other way.
        (off - (end - start)).min(360.0 - off)
    }
}

/// The field's own statistics: Hs, the mean period, the mean direction of travel and the
/// spreading. `None` for a field without energy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldStats {
    /// `4 √m0` (m).
    pub hs: f64,
    /// `2π m0 / m1` (s).
    pub mean_period: f64,
    /// Energy-weighted mean direction of travel (rad, earth frame).
    pub travel: f64,
    /// Circular standard deviation of the directions (rad).
    pub spreading: f64,
}

impl FieldStats {
    pub fn of(field: &WaveField) -> Option<Self> {
        let (mut m0, mut m1, mut sx, mut sy) = (0.0, 0.0, 0.0, 0.0);
        for c in &field.components {
            let e = 0.5 * c.amplitude * c.amplitude;
            m0 += e;
            m1 += e * c.omega;
            let (s, co) = c.direction.sin_cos();
            sx += e * co;
            sy += e * s;
        }
        if !(m0 > 0.0 && m1 > 0.0) {
            return None;
        }
        let r = ((sx * sx + sy * sy).sqrt() / m0).min(1.0);
        Some(Self {
            hs: 4.0 * m0.sqrt(),
            mean_period: TAU * m0 / m1,
            travel: sy.atan2(sx),
            spreading: (2.0 * (1.0 - r)).sqrt(),
        })
    }
}

/// The model inputs' statistics over a window of ticks: per tick the mean square of the
/// standardised probe inputs and of their rate of change. Fixed capacity: pushing allocates
/// nothing once built.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ProbeWindow {
    /// Ticks held (the window over the tick's dt).
    pub capacity: usize,
    dt: f64,
    square: VecDeque<f64>,
    rate: VecDeque<f64>,
    previous: Vec<f32>,
    previous_t: Option<f64>,
}

impl ProbeWindow {
    /// A window of `window_s` seconds of ticks `dt` apart.
    pub fn new(window_s: f64, dt: f64) -> Self {
        let capacity = ((window_s / dt).round() as usize).max(2);
        Self {
            capacity,
            dt,
            square: VecDeque::with_capacity(capacity),
            rate: VecDeque::with_capacity(capacity),
            previous: Vec::new(),
            previous_t: None,
        }
    }

    /// The tick (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Adds one tick's standardised probe inputs `x` at data time `t` (a repeated time is not
    /// added; a gap longer than two ticks starts the rate over).
    pub fn push(&mut self, t: f64, x: &[f32]) {
        if x.is_empty() || self.previous_t.is_some_and(|p| t <= p) {
            return;
        }
        let k = x.len() as f64;
        let sq = x.iter().map(|&v| (v as f64).powi(2)).sum::<f64>() / k;
        if self.square.len() == self.capacity {
            self.square.pop_front();
        }
        self.square.push_back(sq);
        let gap = self.previous_t.map_or(f64::INFINITY, |p| t - p);
        if self.previous.len() == x.len() && gap <= 2.5 * self.dt {
            let rate = x
                .iter()
                .zip(&self.previous)
                .map(|(&a, &b)| ((a - b) as f64 / gap).powi(2))
                .sum::<f64>()
                / k;
            if self.rate.len() == self.capacity {
                self.rate.pop_front();
            }
            self.rate.push_back(rate);
        }
        if self.previous.len() != x.len() {
            self.previous = x.to_vec();
        } else {
            self.previous.copy_from_slice(x);
        }
        self.previous_t = Some(t);
    }

    /// `(probe_rms, encounter_period)`; NaN until the window is full (as the training
    /// envelope measured it).
    pub fn stats(&self) -> (f64, f64) {
        let need = self.capacity.saturating_sub(1);
        if self.square.len() < need || self.rate.len() < need {
            return (f64::NAN, f64::NAN);
        }
        let ms = self.square.iter().sum::<f64>() / self.square.len() as f64;
        let mr = self.rate.iter().sum::<f64>() / self.rate.len() as f64;
        let period = if mr > 0.0 {
            TAU * (ms / mr).sqrt()
        } else {
            f64::NAN
        };
        (ms.sqrt(), period)
    }
}

/// One tick's [`Conditions`]: the field's statistics, the ship's mean heading `mean_yaw` (rad)
/// and mean speed `speed` (m/s, NaN unknown), and the probe window.
pub fn conditions(
    field: Option<&FieldStats>,
    mean_yaw: f64,
    speed: f64,
    probes: &ProbeWindow,
) -> Conditions {
    let (rms, period) = probes.stats();
    let mut c = [f64::NAN; QUANTITY_COUNT];
    c[0] = speed;
    if let Some(f) = field {
        c[WAVE_DIRECTION] = heading::heading_from_bow(mean_yaw, f.travel).to_degrees();
        c[2] = f.hs;
        c[3] = f.mean_period;
        c[4] = f.spreading.to_degrees();
    }
    c[5] = rms;
    c[6] = period;
    c
}

/// The conditions along one voyage as the daemon would measure them live: at each ship state
/// `(t, pose)` (time ascending) the ship's mean motion over the last `motion_window_s`, the
/// probes of `layout` at the pose standardised by `scale` (the model's `scaler_x`), the field's
/// statistics; one entry per state once both windows are full.
pub fn measure_voyage(
    layout: &ProbeLayout,
    scale: &dyn Fn(&[f32]) -> Vec<f32>,
    dt: f64,
    states: &[(f64, Pose)],
    field: &WaveField,
    motion_window_s: f64,
    window_s: f64,
) -> Result<Vec<Conditions>, String> {
    let stats = FieldStats::of(field);
    let mut probes = ProbeWindow::new(window_s, dt);
    let mut out = Vec::new();
    let Some(first) = states.first() else {
        return Ok(out);
    };
    let motions = frame::trailing_mean_motions(states, motion_window_s);
    for (&(t, pose), motion) in states.iter().zip(motions) {
        let raw = crate::probes::elevations(field, layout, &[pose], &[t])
            .map_err(|e| format!("probes at t = {t} s: {e}"))?;
        probes.push(t, &scale(&raw));
        if t - first.0 < motion_window_s.max(window_s) - 1e-9 {
            continue;
        }
        let Some((motion, mean_yaw)) = motion else {
            continue;
        };
        out.push(conditions(stats.as_ref(), mean_yaw, motion.u, &probes));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::waves::{Component, Depth};
    use std::f64::consts::PI;

    fn field(directions: &[f64], amplitude: f64, omega: f64) -> WaveField {
        WaveField {
            depth: Depth::Deep,
            components: directions
                .iter()
                .map(|&d| Component {
                    amplitude,
                    omega,
                    k: omega * omega / 9.81,
                    direction: d,
                    phase: 0.0,
                })
                .collect(),
        }
    }

    #[test]
    fn field_stats_by_hand() {
        // One component a = 2 m: m0 = 2, Hs = 4 √2; one direction: no spreading.
        let f = FieldStats::of(&field(&[0.3], 2.0, 0.5)).unwrap();
        assert!((f.hs - 4.0 * 2f64.sqrt()).abs() < 1e-12);
        assert!((f.mean_period - TAU / 0.5).abs() < 1e-12);
        assert!((f.travel - 0.3).abs() < 1e-12);
        assert!(f.spreading.abs() < 1e-6);
        // Two equal components ±60° about 0: R = cos 60° = 0.5, spread √(2 · 0.5) = 1 rad.
        let f = FieldStats::of(&field(&[PI / 3.0, -PI / 3.0], 1.0, 0.5)).unwrap();
        assert!(f.travel.abs() < 1e-12);
        assert!((f.spreading - 1.0).abs() < 1e-12);
        assert!(FieldStats::of(&field(&[], 1.0, 0.5)).is_none());
    }

    #[test]
    fn the_smallest_arc_wraps_and_a_full_sweep_is_the_circle() {
        assert_eq!(smallest_arc(&[130.0, 140.0, 135.0]), (130.0, 140.0));
        // Across north: 350 … 10.
        let (s, e) = smallest_arc(&[355.0, 5.0, 350.0, 10.0]);
        assert_eq!((s, e), (350.0, 370.0));
        assert_eq!(arc_distance(s, e, 0.0), 0.0);
        assert_eq!(arc_distance(s, e, 20.0), 10.0);
        assert_eq!(arc_distance(s, e, 340.0), 10.0);
        assert_eq!(arc_distance(s, e, 180.0), 170.0);
        let all: Vec<f64> = (0..36).map(|i| i as f64 * 10.0).collect();
        assert_eq!(smallest_arc(&all), (0.0, 360.0));
        assert_eq!(arc_distance(0.0, 360.0, 123.0), 0.0);
    }

    #[test]
    fn outside_by_measures_beyond_the_range() {
        let mut c = [1.0; QUANTITY_COUNT];
        c[WAVE_DIRECTION] = 135.0;
        let env = Envelope::of(&[c, c.map(|v| v + 1.0)], 1, 60.0).unwrap();
        env.validate().unwrap();
        let mut live = [1.5; QUANTITY_COUNT];
        live[0] = 3.5; // 1.5 beyond [1, 2]
        live[WAVE_DIRECTION] = 160.0; // 24 beyond [135, 136]
        live[2] = 0.25; // 0.75 below
        live[3] = f64::NAN;
        let o = env.outside_by(&live);
        assert_eq!(o[0], 1.5);
        assert_eq!(o[WAVE_DIRECTION], 24.0);
        assert_eq!(o[2], 0.75);
        assert!(o[3].is_nan());
        assert_eq!(o[4], 0.0);
    }

    #[test]
    fn the_probe_window_measures_rms_and_period() {
        // x = √2 sin(ω t) on every probe, six periods in the window: RMS 1, period 2π/ω (to
        // the difference quotient).
        let (dt, omega) = (0.5, TAU / 10.0);
        let mut w = ProbeWindow::new(60.0, dt);
        assert!(w.stats().0.is_nan());
        for i in 0..400 {
            let t = i as f64 * dt;
            let v = (2f64.sqrt() * (omega * t).sin()) as f32;
            w.push(t, &[v, v]);
        }
        let (rms, period) = w.stats();
        assert!((rms - 1.0).abs() < 1e-3, "{rms}");
        // The forward difference shrinks the rate by sinc(ω dt / 2): period longer by that.
        let sinc = (omega * dt / 2.0).sin() / (omega * dt / 2.0);
        assert!((period - TAU / omega / sinc).abs() < 0.01, "{period}");
        let cap = w.square.capacity();
        w.push(1e4, &[0.0, 0.0]);
        assert_eq!(w.square.capacity(), cap, "pushing does not grow the window");
    }
}
