//! `shipcast reconstruct-check`: the reconstruction's skill on simulated seas
//! ([`crate::eval::reconstruction::check`]), or with `--forecast-skill` the daemon's forecast
//! skill from the true against the reconstructed field
//! ([`crate::horizon::reconstructed::report`]; with `--source radar` the field inverted
//! from a wave radar, [`crate::horizon::radar::report`]).

use std::path::Path;

use anyhow::Result;

/// The reconstruction check: summary lines on stdout, files in `out`.
pub fn check(out: &Path, seeds: u64) -> Result<()> {
    crate::eval::reconstruction::check(out, seeds, &mut |line| println!("{line}"))
}

/// The wave source `--forecast-skill` scores beside the true field.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Source {
    /// The scenario's point sensor ([`crate::horizon::reconstructed::report`]).
    Sensor,
    /// A wave radar swept along the realised track ([`crate::horizon::radar::report`]).
    Radar,
}

/// A radar imperfection that `--radar-off` switches off ([`crate::waves::radar::RadarConfig`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Imperfection {
    /// Geometric shadowing behind nearer crests.
    Shadowing,
    /// Tilt modulation (the return follows the slope along the look direction, not η).
    Tilt,
    /// Additive noise.
    Noise,
}

/// Where `--source radar` takes its feed and inversion settings from: a serve configuration's
/// `[reconstruction.radar]` (or the defaults), then the window if given.
pub struct RadarInversion<'a> {
    pub config: Option<&'a Path>,
    pub window_s: Option<f64>,
}

/// The forecast-skill report of `--forecast-skill`: the table and the zone's figures on stdout.
#[allow(clippy::too_many_arguments)] // the command's flags, one each
pub fn forecast_skill(
    scenario: &Path,
    model: &Path,
    out: &Path,
    voyages: u64,
    duration: f64,
    source: Source,
    inversion: RadarInversion<'_>,
    radar_off: &[Imperfection],
) -> Result<()> {
    let mut feed = match inversion.config {
        Some(p) => {
            crate::daemon::config::ServeConfig::load(p)?
                .reconstruction
                .radar
        }
        None => crate::daemon::radar_feed::RadarFeedConfig::default(),
    };
    if let Some(w) = inversion.window_s {
        feed.inversion.window_s = w;
    }
    let mut radar = crate::waves::radar::RadarConfig::default();
    for off in radar_off {
        match off {
            Imperfection::Shadowing => radar.shadowing = false,
            Imperfection::Tilt => radar.tilt = false,
            Imperfection::Noise => radar.noise = 0.0,
        }
    }
    let r = match source {
        Source::Sensor => {
            crate::horizon::reconstructed::report(scenario, model, out, voyages, duration)?
        }
        Source::Radar => {
            crate::horizon::radar::report(scenario, model, out, voyages, duration, &radar, &feed)?
        }
    };
    println!(
        "skill / correlation of the ensemble mean by lead:\n{}",
        r.markdown
    );
    for line in &r.lines {
        println!("{line}");
    }
    Ok(())
}
