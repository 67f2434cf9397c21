//! How well a reconstructed sea predicts the true one: the skill harness of
//! [`shipcast_core::waves::reconstruct`] on simulated seas ([`SkillStudy`], [`skill`]) and the
//! `shipcast reconstruct-check` experiment built on it ([`check`]). The algorithm itself is
//! `waves`'s; this module only scores it.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};

use shipcast_core::waves::heading;
use shipcast_core::waves::reconstruct::{
    DirectionSetting, ElevationRecords, PointRecord, ReconstructConfig, ReconstructError,
    reconstruct,
};
use shipcast_core::waves::{SeaConfig, realise};

/// A skill study of [`reconstruct`] on simulated seas: a fixed sensor at the earth origin
/// records `η(t)` of a realised sea over windows ending at `window_ends`; the reconstructed
/// field is compared with the true one at points `distances` down-wave (along the sea's mean
/// direction of travel) at lead times `leads` after the window's end.
#[derive(Debug, Clone, PartialEq)]
pub struct SkillStudy {
    /// The sea (realised with ship yaw 0: the direction of travel is `π − heading`).
    pub sea: SeaConfig,
    /// Seeds of the realised seas.
    pub seeds: Vec<u64>,
    /// End times `t_s` (s) of the windows per seed (each ≥ `cfg.window_s`).
    pub window_ends: Vec<f64>,
    /// Sample interval of the sensor (s).
    pub dt: f64,
    /// Gaussian sensor noise (m, standard deviation), 0 for none.
    pub noise_std: f64,
    /// Down-wave distances of the target points (m).
    pub distances: Vec<f64>,
    /// Lead times after the window's end (s); negative leads are inside the window.
    pub leads: Vec<f64>,
    /// The reconstruction (its direction is overridden with the true mean direction).
    pub cfg: ReconstructConfig,
}

/// One (distance, lead) of a [`SkillStudy`], pooled over seeds and windows.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SkillRow {
    /// Down-wave distance (m).
    pub distance: f64,
    /// Lead after the window's end (s).
    pub lead: f64,
    /// Whether every case was inside the prediction zone (the zone is the same for all: same
    /// bins, same sensor).
    pub inside: bool,
    /// Pearson correlation of predicted and true elevation.
    pub correlation: f64,
    /// RMS error (m).
    pub rms_error: f64,
    /// RMS of the true elevation (m).
    pub rms_truth: f64,
}

/// Runs a [`SkillStudy`]; rows in `distances` × `leads` order.
pub fn skill(study: &SkillStudy) -> Result<Vec<SkillRow>, ReconstructError> {
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let theta = heading::travel_direction(0.0, study.sea.heading_deg.to_radians());
    let cfg = ReconstructConfig {
        direction: DirectionSetting::Given {
            direction_deg: theta.to_degrees(),
        },
        ..study.cfg
    };
    let noise = Normal::new(0.0, study.noise_std.max(0.0))
        .map_err(|e| ReconstructError::TimeGrid(format!("noise_std: {e}")))?;
    let cells = study.distances.len() * study.leads.len();
    // Per cell: Σp, Σq, Σpq, Σp², Σq², n, inside-count.
    let mut acc = vec![[0.0_f64; 7]; cells];
    for &seed in &study.seeds {
        let field = realise(&study.sea, 0.0, seed).map_err(|e| ReconstructError::Config {
            key: "sea",
            reason: e.to_string(),
        })?;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5EA5_0001);
        for &t_s in &study.window_ends {
            let n = (cfg.window_s / study.dt).round() as usize;
            let times: Vec<f64> = (0..n)
                .map(|i| t_s - (n - 1 - i) as f64 * study.dt)
                .collect();
            let mut eta = field.elevation_series(0.0, 0.0, &times);
            if study.noise_std > 0.0 {
                eta.iter_mut().for_each(|e| *e += noise.sample(&mut rng));
            }
            let records = ElevationRecords {
                t0: times[0],
                dt: study.dt,
                points: vec![PointRecord::fixed(0.0, 0.0, eta)],
            };
            let rec = reconstruct(&records, &cfg)?;
            for (d, &x) in study.distances.iter().enumerate() {
                let (px, py) = (x * theta.cos(), x * theta.sin());
                for (l, &lead) in study.leads.iter().enumerate() {
                    let t = t_s + lead;
                    let truth = field.elevation(px, py, t);
                    let pred = rec.field.elevation(px, py, t);
                    let a = &mut acc[d * study.leads.len() + l];
                    for (slot, v) in a.iter_mut().zip([
                        truth,
                        pred,
                        truth * pred,
                        truth * truth,
                        pred * pred,
                        1.0,
                        f64::from(u8::from(rec.zone.contains(px, py, t))),
                    ]) {
                        *slot += v;
                    }
                }
            }
        }
    }
    let mut rows = Vec::with_capacity(cells);
    for (d, &distance) in study.distances.iter().enumerate() {
        for (l, &lead) in study.leads.iter().enumerate() {
            let [sp, sq, spq, spp, sqq, n, inside] = acc[d * study.leads.len() + l];
            let cov = spq / n - sp * sq / (n * n);
            let vp = spp / n - sp * sp / (n * n);
            let vq = sqq / n - sq * sq / (n * n);
            rows.push(SkillRow {
                distance,
                lead,
                inside: inside == n,
                correlation: cov / (vp * vq).sqrt(),
                rms_error: ((spp - 2.0 * spq + sqq) / n).max(0.0).sqrt(),
                rms_truth: (spp / n).sqrt(),
            });
        }
    }
    Ok(rows)
}

/// The reconstruction check of `shipcast reconstruct-check`: correlation and RMS error against
/// prediction time inside and outside the prediction zone for SS7 seas seen by one fixed
/// sensor, clean and with noise (SVG charts and `skill.json` in `out`), and the cost of one
/// reconstruction per update. Each summary line goes to `say`.
pub fn check(out: &Path, seeds: u64, say: &mut dyn FnMut(String)) -> Result<()> {
    use shipcast_core::waves::{ReconstructConfig, SeaConfig, Spectrum};
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let sea = SeaConfig::new(Spectrum::Bretschneider { hs: 7.5, tp: 15.0 }, 135.0);
    let distances = [100.0, 200.0, 400.0, 800.0];
    let leads: Vec<f64> = (-12..=36).map(|i| f64::from(i) * 2.5).collect();
    let mut report = serde_json::Map::new();
    for (noise, tag) in [(0.0, "clean"), (0.59, "noise-10db")] {
        let study = SkillStudy {
            sea: sea.clone(),
            seeds: (0..seeds).collect(),
            window_ends: vec![150.0, 300.0, 450.0],
            dt: 0.5,
            noise_std: noise,
            distances: distances.to_vec(),
            leads: leads.clone(),
            cfg: ReconstructConfig::default(),
        };
        let rows = skill(&study)?;
        report.insert(tag.into(), serde_json::to_value(&rows)?);
        let title = |metric: &str| {
            format!(
                "SS7 reconstruction from one fixed sensor, {metric} vs prediction time ({tag}, {} cases per point)",
                seeds * 3
            )
        };
        skill_charts(out, &rows, &distances, &leads, tag, &title)?;
        for &d in &distances {
            say(skill_line(&rows, d, tag));
        }
    }
    let json_path = out.join("skill.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&report)?)
        .with_context(|| format!("writing {}", json_path.display()))?;
    cost(&sea, say)?;
    say(format!(
        "wrote {} and the SVGs in {}",
        json_path.display(),
        out.display()
    ));
    Ok(())
}

/// The correlation and RMS error charts of one noise case (`{metric}-{tag}.svg`): a chart per
/// distance, inside and outside the zone against the lead.
fn skill_charts(
    out: &Path,
    rows: &[SkillRow],
    distances: &[f64],
    leads: &[f64],
    tag: &str,
    title: &dyn Fn(&str) -> String,
) -> Result<()> {
    use shipcast_core::plot::{Chart, Series, XAxis, charts};
    let pick = |d: f64, inside: bool, f: fn(&SkillRow) -> f64| {
        rows.iter()
            .filter(|r| r.distance == d)
            .map(|r| if r.inside == inside { f(r) } else { f64::NAN })
            .collect::<Vec<f64>>()
    };
    for (metric, ylabel, f) in [
        (
            "correlation",
            "correlation (-)",
            (|r: &SkillRow| r.correlation) as fn(&_) -> f64,
        ),
        ("rms-error", "RMS error (m)", |r| r.rms_error),
    ] {
        let data: Vec<(Vec<f64>, Vec<f64>)> = distances
            .iter()
            .map(|&d| (pick(d, true, f), pick(d, false, f)))
            .collect();
        let notes: Vec<String> = distances
            .iter()
            .map(|d| format!("target {d:.0} m down-wave of the sensor"))
            .collect();
        let chart_list: Vec<Chart> = data
            .iter()
            .zip(&notes)
            .map(|((inside, outside), note)| Chart {
                ylabel,
                xlabel: "prediction time after the window's end (s)",
                note,
                series: vec![
                    Series {
                        label: "inside the zone",
                        x: leads,
                        y: inside,
                        color: "#1f77b4",
                    },
                    Series {
                        label: "outside the zone",
                        x: leads,
                        y: outside,
                        color: "#d62728",
                    },
                ],
                ..Chart::default()
            })
            .collect();
        let path = out.join(format!("{metric}-{tag}.svg"));
        std::fs::write(&path, charts(&title(metric), XAxis::Shared, &chart_list))
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

/// The summary line of one distance: mean correlation and RMS error over the leads ≥ 0 inside
/// and outside the zone.
fn skill_line(rows: &[SkillRow], d: f64, tag: &str) -> String {
    let sel = |inside: bool| -> (f64, f64, usize) {
        let r: Vec<_> = rows
            .iter()
            .filter(|r| r.distance == d && r.inside == inside && r.lead >= 0.0)
            .collect();
        let n = r.len().max(1) as f64;
        (
            r.iter().map(|r| r.correlation).sum::<f64>() / n,
            r.iter().map(|r| r.rms_error).sum::<f64>() / n,
            r.len(),
        )
    };
    let (ci, ei, ni) = sel(true);
    let (co, eo, no) = sel(false);
    format!(
        "{tag:10} x {d:4.0} m: leads >= 0 inside ({ni:2}): corr {ci:.3}, RMS err {ei:.3} m | outside ({no:2}): corr {co:.3}, RMS err {eo:.3} m"
    )
}

/// The cost of one reconstruction per update (median of 21 runs) for windows of 60 and 120 s
/// at 2 and 4 Hz from one point (direction given) or three (direction estimated).
fn cost(sea: &shipcast_core::waves::SeaConfig, say: &mut dyn FnMut(String)) -> Result<()> {
    use shipcast_core::waves::{
        ElevationRecords, PointRecord, ReconstructConfig, realise, reconstruct,
    };
    let field = realise(sea, 0.0, 1)?;
    say("reconstruction cost per update (median of 21 runs, this build):".to_string());
    for window_s in [60.0, 120.0] {
        for rate in [2.0, 4.0] {
            for points in [1usize, 3] {
                let dt = 1.0 / rate;
                let n = (window_s / dt) as usize;
                let times: Vec<f64> = (0..n).map(|i| 100.0 + i as f64 * dt).collect();
                let pts = [[0.0, 0.0], [40.0, 0.0], [10.0, 35.0]];
                let records = ElevationRecords {
                    t0: 100.0,
                    dt,
                    points: pts[..points]
                        .iter()
                        .map(|p| {
                            PointRecord::fixed(
                                p[0],
                                p[1],
                                field.elevation_series(p[0], p[1], &times),
                            )
                        })
                        .collect(),
                };
                let cfg = ReconstructConfig {
                    window_s,
                    ..if points == 1 {
                        ReconstructConfig::with_direction(std::f64::consts::FRAC_PI_4)
                    } else {
                        ReconstructConfig::default()
                    }
                };
                let mut times_ms = Vec::new();
                let mut comps = 0;
                for _ in 0..21 {
                    let started = Instant::now();
                    let r = reconstruct(&records, &cfg)?;
                    times_ms.push(started.elapsed().as_secs_f64() * 1e3);
                    comps = r.field.components.len();
                }
                times_ms.sort_by(f64::total_cmp);
                say(format!(
                    "  window {window_s:3.0} s at {rate} Hz, {points} point(s){}: {comps} components, {:.3} ms",
                    if points == 1 {
                        " (direction given)"
                    } else {
                        " (direction estimated)"
                    },
                    times_ms[10]
                ));
            }
        }
    }
    Ok(())
}
