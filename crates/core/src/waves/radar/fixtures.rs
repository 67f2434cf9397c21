//! Sweeps for tests elsewhere in the workspace (the message round trips, the iceoryx2 crossing
//! of a scan): built with the feature `fixtures`, and in this crate's own tests.

use super::{RadarConfig, Sweep, straight_track, sweep};
use crate::waves::{Component, Depth, G, WaveField};

/// A small noisy, shadowed, tilt sweep of a regular wave (values rounded to f32, so the
/// f32 payload carries them exactly).
pub fn small_sweep() -> Sweep {
    let field = WaveField {
        depth: Depth::Deep,
        components: vec![Component {
            amplitude: 3.0,
            omega: 0.5,
            k: 0.25 / G,
            direction: 0.7,
            phase: 0.3,
        }],
    };
    let cfg = RadarConfig {
        range_max_m: 900.0,
        range_cell_m: 15.0,
        azimuth_step_deg: 2.0,
        ..RadarConfig::default()
    };
    let mut s = sweep(&field, &cfg, straight_track(0.0, 0.0, 8.0, 1.0, 0.2), 4.0).expect("sweep");
    for v in s
        .rays
        .iter_mut()
        .flat_map(|r| r.values.iter_mut().flatten())
    {
        *v = f64::from(*v as f32);
    }
    s
}
