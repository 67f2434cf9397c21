//! Where a reconstructed sea is valid: the prediction zone ([`PredictionZone`]) of point
//! sensors' tracks ([`SensorTrack`]), the group velocity that bounds it, and [`Zone`], the one
//! concept the daemon's tick uses whichever sensor the field came from (a point sensor's
//! [`PredictionZone`] or a wave radar's [`RadarZone`]).

use super::radar::{RadarZone, RadarZoneCheck};
use crate::waves::{Depth, G, dispersion};

/// Where and until when a reconstructed field is valid, whichever sensor it came from: what
/// the tick's `valid_steps` and `outside_prediction_zone` are computed from.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Zone {
    /// Point sensors' tracks (a long-crested field): [`PredictionZone`].
    Point(PredictionZone),
    /// A wave radar's observed annulus and the group rays through it: [`RadarZone`].
    Radar(RadarZone),
}

impl Zone {
    /// Whether the field is valid at earth point `(x, y)` (m) and data time `t` (s).
    pub fn contains(&self, x: f64, y: f64, t: f64) -> bool {
        match self {
            Zone::Point(z) => z.contains(x, y, t),
            Zone::Radar(z) => z.contains(x, y, t),
        }
    }

    /// Data time of the window's last observation (s).
    pub fn t_end(&self) -> f64 {
        match self {
            Zone::Point(z) => z.t_end,
            Zone::Radar(z) => z.t_end,
        }
    }

    /// A checker for many points in a row (the tick's probes over the horizon): the same
    /// answers as [`Zone::contains`], cheaper per point ([`RadarZone::checker`]).
    pub fn checker(&self) -> ZoneCheck<'_> {
        match self {
            Zone::Point(z) => ZoneCheck::Point(z),
            Zone::Radar(z) => ZoneCheck::Radar(z.checker()),
        }
    }
}

impl From<PredictionZone> for Zone {
    fn from(z: PredictionZone) -> Self {
        Zone::Point(z)
    }
}

impl From<RadarZone> for Zone {
    fn from(z: RadarZone) -> Self {
        Zone::Radar(z)
    }
}

/// [`Zone::checker`]: [`Zone::contains`] for many points in a row.
#[derive(Debug, Clone)]
pub enum ZoneCheck<'a> {
    Point(&'a PredictionZone),
    Radar(RadarZoneCheck<'a>),
}

impl ZoneCheck<'_> {
    /// Exactly [`Zone::contains`].
    pub fn contains(&mut self, x: f64, y: f64, t: f64) -> bool {
        match self {
            ZoneCheck::Point(z) => z.contains(x, y, t),
            ZoneCheck::Radar(c) => c.contains(x, y, t),
        }
    }
}

/// One sensor's track over the window, for [`PredictionZone`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SensorTrack {
    /// Earth position (m) at the first sample of the window.
    pub start: [f64; 2],
    /// Earth position (m) at the last sample of the window.
    pub end: [f64; 2],
}

/// The space-time region where a reconstructed long-crested field is valid: the standard
/// deterministic sea-wave-prediction bound.
///
/// Linear wave energy travels at the group velocity `c_g`. A point at distance `x` down-wave
/// of a fixed sensor (along the direction of travel) sees at time `t` only energy that passed
/// the sensor at `t − x/c_g`; the window `[t_s − T, t_s]` saw it all if that time lies in the
/// window for every retained component, i.e.
///
/// ```text
/// t ∈ [t_s − T + x / c_g,min ,  t_s + x / c_g,max]      (x ≥ 0)
/// ```
///
/// (Wu 2004, MIT PhD thesis "Nonlinear and stochastic dynamics of ocean waves", §6: the
/// "predictable region"; Naaijen, Trulsen & Blondel-Couprie 2014, "Limits to the extent of the
/// spatio-temporal domain for deterministic wave prediction", Int. Shipbuilding Progress 61,
/// 203–223, doi:10.3233/ISP-140113, who confirm with synthetic and tank data that the group,
/// not the phase, speed bounds the zone; Qi, Wu, Liu & Yue 2018, Wave Motion 77, for the
/// extension to moving and multiple probes). Written as "every ray `s − c_g (t − τ)` through
/// `(s, t)` crosses the sensor's track during the window", the same rule holds up-wave
/// (`x < 0`: a hindcast region) and for a sensor moving at constant speed `U` along the
/// direction of travel: for `c_g > U` the bounds are `t_start + (s − s_start)/c_g` and
/// `t_end + (s − s_end)/c_g` with `s_start`, `s_end` the sensor's projected positions at the
/// window's ends; for `c_g < U` they swap; if `U` lies within `[c_g,min, c_g,max]` some groups
/// never cross the sensor and that sensor's zone is empty. A track is taken as straight from
/// its start to its end. With several sensors the zone is the union of theirs (each alone
/// determines a long-crested sea). Cross-track position does not matter (long-crested).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PredictionZone {
    /// Data time of the window's first sample (s).
    pub t_start: f64,
    /// Data time of the window's last sample, `t_s` (s).
    pub t_end: f64,
    /// Direction of travel (rad, earth frame, as [`Component::direction`]).
    pub direction: f64,
    /// Slowest group velocity of the retained components (m/s).
    pub cg_min: f64,
    /// Fastest group velocity of the retained components (m/s).
    pub cg_max: f64,
    /// The sensors' tracks over the window.
    pub sensors: Vec<SensorTrack>,
}

impl PredictionZone {
    /// The time interval `[lo, hi]` (s) in which sensor `i` alone validates the field at earth
    /// point `(x, y)` (m), `None` if empty.
    pub fn sensor_interval(&self, i: usize, x: f64, y: f64) -> Option<(f64, f64)> {
        let track = self.sensors.get(i)?;
        let (sin, cos) = self.direction.sin_cos();
        let proj = |p: [f64; 2]| p[0] * cos + p[1] * sin;
        let (s, s0, s1) = (proj([x, y]), proj(track.start), proj(track.end));
        let span = self.t_end - self.t_start;
        let u = if span > 0.0 { (s1 - s0) / span } else { 0.0 };
        if !(s.is_finite() && self.cg_min > 0.0 && self.cg_max >= self.cg_min) {
            return None;
        }
        // Rays with c_g = U never cross the track: the zone is empty when U is in range.
        let margin = 1e-9 * self.cg_max;
        if u >= self.cg_min - margin && u <= self.cg_max + margin {
            return None;
        }
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for cg in [self.cg_min, self.cg_max] {
            let first = self.t_start + (s - s0) / cg;
            let last = self.t_end + (s - s1) / cg;
            let (a, b) = if cg > u { (first, last) } else { (last, first) };
            lo = lo.max(a);
            hi = hi.min(b);
        }
        (lo <= hi).then_some((lo, hi))
    }

    /// Whether the field is valid at earth point `(x, y)` (m) and data time `t` (s): inside the
    /// interval of at least one sensor.
    pub fn contains(&self, x: f64, y: f64, t: f64) -> bool {
        (0..self.sensors.len()).any(|i| {
            self.sensor_interval(i, x, y)
                .is_some_and(|(lo, hi)| lo <= t && t <= hi)
        })
    }

    /// The latest data time (s) at which the field is valid at `(x, y)` (m): the largest upper
    /// end of the sensors' intervals, `None` if no sensor validates the point at all. (With
    /// several sensors the union may have holes: [`PredictionZone::contains`] is the exact
    /// test.)
    pub fn valid_until(&self, x: f64, y: f64) -> Option<f64> {
        (0..self.sensors.len())
            .filter_map(|i| self.sensor_interval(i, x, y))
            .map(|(_, hi)| hi)
            .reduce(f64::max)
    }
}

/// Group velocity `c_g = dω/dk` (m/s) of angular frequency `omega` (rad/s) under `depth`: deep
/// water `g / (2ω)`; finite depth `(ω/k) (1 + 2kh / sinh 2kh) / 2`. NaN for invalid input.
pub fn group_velocity(omega: f64, depth: Depth) -> f64 {
    if !(omega.is_finite() && omega > 0.0) {
        return f64::NAN;
    }
    match depth {
        Depth::Deep => G / (2.0 * omega),
        Depth::Finite { h } => {
            let k = dispersion::wavenumber(omega, depth);
            let kh2 = 2.0 * k * h;
            // sinh overflows past ~710; the term is 0 to machine precision long before.
            let term = if kh2 > 700.0 { 0.0 } else { kh2 / kh2.sinh() };
            0.5 * (omega / k) * (1.0 + term)
        }
    }
}
