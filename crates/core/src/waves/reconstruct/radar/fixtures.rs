//! Zones for tests and measurements elsewhere in the workspace (the daemon's zone-check
//! measurement): built with the feature `fixtures`, and in this crate's own tests.

use super::RadarZone;

/// 20 kn in m/s.
pub const SPEED: f64 = 20.0 * 1852.0 / 3600.0;

/// A hand-made zone of a ship at 20 kn along earth x: sweeps every 2 s over [0, 60] s, waves
/// toward 45° ± 10°, group velocities 4.3–18.7 m/s; `sector` as [`RadarZone::sector`].
pub fn moving_zone(sector: [f64; 2]) -> RadarZone {
    RadarZone {
        t_start: 0.0,
        t_end: 60.0,
        range_min: 300.0,
        range_max: 1200.0,
        track: (0..30)
            .map(|k| {
                let t = 2.0 * f64::from(k);
                [t, SPEED * t, 0.0]
            })
            .collect(),
        sector,
        directions: [35.0f64, 45.0, 55.0]
            .iter()
            .map(|d| d.to_radians())
            .collect(),
        cg_min: 4.3,
        cg_max: 18.7,
    }
}
