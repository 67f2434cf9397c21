//! The σ calibration: normalised errors of the daemon's tick on calibration voyages (the field
//! received or reconstructed as the daemon would), their 95 % quantile (or RMS) per DoF and
//! lead, smoothed over the leads ([`SMOOTH_S`]), written into the model's `model.json`.

use std::path::Path;

use super::{
    HorizonOptions, HorizonReport, RunConfig, Source, add_voyage_with, radar, reconstructed, run,
};
use shipcast_daemon::tick::Model;

/// The half width (s) of the window the σ scale is smoothed over, lead by lead. Fitted lead by
/// lead alone, a 95 % quantile of a few hundred forecasts jitters by ±5 % between leads half a
/// second apart, and the coverage on other voyages follows the jitter (measured: the most
/// covered lead of a fit's card, 98.4 %, sat on a scale 2–5 % above its neighbours'); the true
/// scale is a smooth function of the lead.
pub const SMOOTH_S: f64 = 2.0;

/// The calibration block from a report run with [`HorizonOptions::keep_z`] on calibration
/// voyages (hash `voyages_hash`): both methods' scales are fitted and smoothed over the leads
/// ([`smooth_over_leads`]), `method`'s is applied; the other's, and `method`'s lead by lead
/// before the smoothing, are kept in `info` for comparison.
pub fn calibration(
    report: &HorizonReport,
    method: CalibrationMethod,
    voyages_hash: String,
    info: serde_json::Value,
) -> shipcast_core::model::dir::Calibration {
    let other = match method {
        CalibrationMethod::ConformalQ95 => CalibrationMethod::Rms,
        CalibrationMethod::Rms => CalibrationMethod::ConformalQ95,
    };
    let mut info = match info {
        serde_json::Value::Object(m) => m,
        serde_json::Value::Null => serde_json::Map::new(),
        v => serde_json::Map::from_iter([("note".to_owned(), v)]),
    };
    let half = (SMOOTH_S / report.dt).round() as usize;
    info.insert(
        format!("scale_{}", other.as_str()),
        serde_json::json!(smooth_over_leads(&fit_calibration(&report.z, other), half)),
    );
    let per_lead = fit_calibration(&report.z, method);
    let scale = smooth_over_leads(&per_lead, half);
    info.insert("scale_per_lead".into(), serde_json::json!(per_lead));
    info.insert("smoothed_over_s".into(), serde_json::json!(SMOOTH_S));
    shipcast_core::model::dir::Calibration {
        method: method.as_str().into(),
        voyages_hash,
        voyages: report.voyages,
        forecasts: report.forecasts,
        members: report.members,
        dt: report.dt,
        frame: report.frame.clone(),
        masks: report.masks.clone(),
        warmup_s: report.warmup_s,
        scale,
        info: info.into(),
    }
}

/// The wave field a calibration is fitted with: the voyage's own (what the daemon receives on
/// `/wave_field`), or the one the daemon reconstructs, as its `[reconstruction]` says, from
/// the voyage's recorded `/wave_record` (a wave sensor) or `/wave_scan` (a wave radar).
#[derive(Debug, Clone)]
pub enum CalibrationSource {
    Received,
    Sensor(shipcast_daemon::config::ReconstructionSection),
    Radar(shipcast_daemon::radar_feed::RadarFeedConfig),
}

impl CalibrationSource {
    /// The name of `model.json`'s `calibration_by_source` entry (`None`: `calibration`).
    pub fn name(&self) -> Option<&'static str> {
        match self {
            CalibrationSource::Received => None,
            CalibrationSource::Sensor(_) => Some("sensor"),
            CalibrationSource::Radar(_) => Some("radar"),
        }
    }
}

/// `shipcast calibrate`: fits the σ calibration of the model in `model_dir` on the
/// calibration voyages in `voyages` (directories of `.mcap` or files) with `method`, the field
/// from `source`, and writes it into its `model.json` (`calibration`, or
/// `calibration_by_source.<source>`; only that file is rewritten, the weights stay byte for
/// byte). Returns the block.
pub fn calibrate_dir<P: AsRef<Path>>(
    model_dir: &Path,
    voyages: &[P],
    cfg: &RunConfig,
    method: CalibrationMethod,
    source: &CalibrationSource,
    info: serde_json::Value,
) -> anyhow::Result<shipcast_core::model::dir::Calibration> {
    let files = shipcast_core::model::dir::load(model_dir)?;
    let model = Model::from_files(&files, [0; 16]);
    let data = crate::train::dataset::load_voyages(voyages)?;
    let hash = crate::train::dataset::voyages_hash(voyages)?;
    if hash == files.meta.training_voyages_hash {
        anyhow::bail!(
            "the calibration voyages are the model's training voyages: calibrate on voyages kept apart"
        );
    }
    let mut cfg = cfg.clone();
    cfg.baselines = false;
    // The offline scale is fitted to the forecasts' own σ, not to an adapted one.
    cfg.verification = false;
    let opts = cfg.options(&model, true);
    let report = match source {
        CalibrationSource::Received => run(&model, &data, &opts)?,
        _ => run_reconstructed(&model, &data, &opts, source)?,
    };
    let block = calibration(&report, method, hash, info);
    let mut meta = files.meta;
    match source.name() {
        None => meta.calibration = Some(block.clone()),
        Some(name) => {
            meta.calibration_by_source
                .insert(name.to_owned(), block.clone());
        }
    }
    shipcast_core::model::dir::save_meta(model_dir, &meta)?;
    Ok(block)
}

/// [`run`] with the field the daemon reconstructs from each voyage's recorded wave records
/// or radar scans (`source`), scored from the first reconstruction's window plus the warm-up,
/// as the lockstep daemon would see it.
fn run_reconstructed(
    model: &Model,
    voyages: &[crate::train::dataset::VoyageData],
    opts: &HorizonOptions,
    source: &CalibrationSource,
) -> anyhow::Result<HorizonReport> {
    use anyhow::Context;
    let mut report = HorizonReport::new(model, opts);
    for v in voyages {
        let recorded = shipcast_voyage::Voyage::read(&v.path)
            .with_context(|| format!("reading {}", v.path.display()))?;
        let first_t = v.states.first().map_or(0.0, |s| s.t);
        let sweeps: Vec<std::sync::Arc<shipcast_core::waves::radar::Sweep>>;
        let (input, window_s) = match source {
            CalibrationSource::Received => unreachable!("the received field needs no source"),
            CalibrationSource::Sensor(section) => {
                anyhow::ensure!(
                    !recorded.wave_records.is_empty(),
                    "{}: no /wave_record to reconstruct from (--source sensor)",
                    v.path.display()
                );
                (
                    Source::Sensor(reconstructed::Input {
                        section,
                        records: &recorded.wave_records,
                    }),
                    section.window_s,
                )
            }
            CalibrationSource::Radar(feed) => {
                sweeps = recorded
                    .sweeps()
                    .into_iter()
                    .map(std::sync::Arc::new)
                    .collect();
                anyhow::ensure!(
                    !sweeps.is_empty(),
                    "{}: no /wave_scan to invert (--source radar)",
                    v.path.display()
                );
                (
                    Source::Radar(radar::Input {
                        cfg: feed,
                        sweeps: &sweeps,
                    }),
                    feed.inversion.window_s + feed.every_s,
                )
            }
        };
        let from = first_t + window_s + opts.warmup_s + 1.0;
        add_voyage_with(
            &mut report,
            model,
            opts,
            &v.states,
            &v.field,
            Some(&input),
            Some(from),
        )?;
        tracing::info!(
            voyage = %v.name,
            forecasts = report.forecasts,
            seconds = report.seconds,
            "voyage scored"
        );
    }
    Ok(report)
}

/// How [`fit_calibration`] turns normalised errors into a σ scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CalibrationMethod {
    /// The 95 % quantile of |z| over 2: ±2σ then holds 95 % of the calibration errors
    /// whatever the errors' shape (split conformal prediction).
    ConformalQ95,
    /// The RMS of z: unit variance; ±2σ holds 95 % only for Gaussian errors.
    Rms,
}

impl CalibrationMethod {
    pub fn as_str(self) -> &'static str {
        match self {
            CalibrationMethod::ConformalQ95 => "conformal_q95",
            CalibrationMethod::Rms => "rms",
        }
    }
}

/// Each DoF's scale over the leads smoothed by a local straight line: at lead `i`, the least
/// squares line through the leads `i − half ..= i + half` (as many as there are at either
/// end), taken at `i`. A trend (the scale's growth with the lead, its fall over the first
/// seconds) passes unbiased; the jitter between neighbouring leads is averaged out.
pub fn smooth_over_leads(scale: &[Vec<f64>], half: usize) -> Vec<Vec<f64>> {
    scale
        .iter()
        .map(|s| {
            let n = s.len();
            (0..n)
                .map(|i| {
                    let (a, b) = (i.saturating_sub(half), (i + half).min(n - 1));
                    let m = (b - a + 1) as f64;
                    let (mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0);
                    for (j, &y) in s.iter().enumerate().take(b + 1).skip(a) {
                        let x = j as f64 - i as f64;
                        (sx, sy, sxx, sxy) = (sx + x, sy + y, sxx + x * x, sxy + x * y);
                    }
                    let var = sxx - sx * sx / m;
                    let slope = if var > 0.0 {
                        (sxy - sx * sy / m) / var
                    } else {
                        0.0
                    };
                    // The line at x = 0 (lead i).
                    (sy / m - slope * sx / m).max(1e-6)
                })
                .collect()
        })
        .collect()
}

/// The σ scale `[dof][lead]` from normalised errors `z[dof][lead]`. The conformal quantile is
/// the `⌈(n + 1) 0.95⌉`-th smallest |z| (finite-sample valid); a lead with no errors gets 1.
pub fn fit_calibration(z: &[Vec<Vec<f64>>], method: CalibrationMethod) -> Vec<Vec<f64>> {
    z.iter()
        .map(|per_lead| {
            per_lead
                .iter()
                .map(|zs| {
                    let zs: Vec<f64> = zs.iter().copied().filter(|v| v.is_finite()).collect();
                    if zs.is_empty() {
                        return 1.0;
                    }
                    let s = match method {
                        CalibrationMethod::Rms => {
                            (zs.iter().map(|v| v * v).sum::<f64>() / zs.len() as f64).sqrt()
                        }
                        CalibrationMethod::ConformalQ95 => {
                            let mut a: Vec<f64> = zs.iter().map(|v| v.abs()).collect();
                            a.sort_by(f64::total_cmp);
                            let n = a.len();
                            let k = ((n as f64 + 1.0) * 0.95).ceil() as usize;
                            a[k.clamp(1, n) - 1] / 2.0
                        }
                    };
                    s.max(1e-6)
                })
                .collect()
        })
        .collect()
}
