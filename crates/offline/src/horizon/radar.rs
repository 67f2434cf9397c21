//! The horizon harness with the wave field inverted from a wave radar (issue 16):
//! `shipcast reconstruct-check --forecast-skill --source radar` (docs/radar.md).
//!
//! For each voyage the radar ([`shipcast_core::waves::radar::sweep`]) sweeps the voyage's true sea
//! from an antenna at the ship's realised CG (its earth pose interpolated between the ship
//! states), one sweep per rotation; the tick receives what the lockstep daemon's
//! reconstruction thread would give it: each sweep is delivered at the first tick at or after
//! its last ray, [`RadarFeed`] says when an inversion is due, and the [`radar_job`] submitted
//! at one tick is taken at the next, its field in effect from then on with its
//! [`shipcast_core::waves::Zone::Radar`]. The scores are `evaluate --horizon`'s ([`super::add_voyage_with`]),
//! the zone's reach and the reconstructed elevation at the ship's realised CG are
//! [`reconstructed::score`]'s (the point sensor's harness, one code path), and this module adds
//! what only a radar has: per probe, whether it stays inside the zone for the whole horizon
//! along the realised track, the estimated direction and each inversion's cost ([`Stats`]).
//! [`report`] runs the true field, the radar and the point sensor side by side.

use std::sync::Arc;

use serde::Serialize;

use super::{HorizonOptions, HorizonReport, RunConfig, Source, add_voyage_with, reconstructed};
use shipcast_core::waves::WaveField;
use shipcast_core::waves::radar::{RadarConfig, RadarPose, Sweep};
use shipcast_daemon::radar_feed::{RadarFeed, RadarFeedConfig, RadarJob, radar_job};
use shipcast_daemon::tick::{FieldSample, Model};
use shipcast_msg::ShipStateJson;

/// A voyage's sweeps (time ascending) and how the daemon inverts them.
#[derive(Debug, Clone, Copy)]
pub struct Input<'a> {
    pub cfg: &'a RadarFeedConfig,
    pub sweeps: &'a [Arc<Sweep>],
}

/// What the radar gave over a report's voyages.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Stats {
    /// Inversions run, and failed (a failed one leaves the previous field in effect).
    pub inversions: u64,
    pub failures: u64,
    /// Per inversion: the window end (s), the wall-clock cost (s, direction estimate
    /// included), the direction of travel used (degrees, earth frame) and the fit's residual.
    pub t_end: Vec<f64>,
    pub compute_s: Vec<f64>,
    pub direction_deg: Vec<f64>,
    pub residual_rms: Vec<f64>,
    /// Scored forecasts.
    pub forecasts: u64,
    /// Per probe: scored forecasts in which the probe, carried along the ship's realised
    /// track, stays inside the zone at every step of the horizon.
    pub probe_inside_horizon: Vec<u64>,
    /// Scored forecasts in which every probe does.
    pub all_inside_horizon: u64,
    /// Per scored forecast of the first voyage: `[t, η reconstructed, η true]` at the realised
    /// CG now, and `[t + H dt, η reconstructed, η true]` at the end of the horizon from the
    /// field in effect at `t` (for the figure).
    pub eta_now: Vec<[f64; 3]>,
    pub eta_horizon: Vec<[f64; 3]>,
}

/// The lockstep daemon's radar reconstruction over one voyage.
pub struct Feeder<'a> {
    input: Input<'a>,
    next: usize,
    feed: RadarFeed,
    pending: Option<RadarJob>,
    field: Option<FieldSample>,
}

impl<'a> Feeder<'a> {
    pub fn new(input: &Input<'a>) -> Self {
        Self {
            input: *input,
            next: 0,
            feed: RadarFeed::new(input.cfg),
            pending: None,
            field: None,
        }
    }

    /// The field in effect at the tick at data time `t` (None before the first): the job
    /// submitted at the previous tick is taken now, the sweeps complete by `t` are delivered,
    /// and the next job submitted.
    pub fn at(&mut self, t: f64, report: &mut HorizonReport) -> Option<&FieldSample> {
        let stats = report.radar.get_or_insert_with(Stats::default);
        let rec = report
            .reconstruction
            .get_or_insert_with(reconstructed::Stats::default);
        if let Some(job) = self.pending.take() {
            let done = radar_job(&job, self.input.cfg);
            stats.inversions += 1;
            rec.reconstructions += 1;
            stats.t_end.push(done.t_end);
            stats.compute_s.push(done.compute_s);
            stats.direction_deg.push(done.direction.to_degrees());
            stats
                .residual_rms
                .push(done.result.as_ref().map_or(f64::NAN, |r| r.residual_rms));
            match done.into_sample() {
                Ok(sample) => self.field = Some(sample),
                Err(_) => {
                    stats.failures += 1;
                    rec.failures += 1;
                }
            }
        }
        while let Some(s) = self
            .input
            .sweeps
            .get(self.next)
            .filter(|s| s.rays.last().is_none_or(|r| r.t <= t + 1e-9))
        {
            self.feed.push(Arc::clone(s));
            self.next += 1;
        }
        if let Some(job) = self.feed.due(t) {
            self.pending = Some(job);
        }
        self.field.as_ref()
    }
}

/// Adds a scored forecast's radar diagnostics: per probe, whether it stays inside the zone
/// along the realised track `ahead` (`ahead[h]` the ship state at lead h) for the whole
/// horizon; on the first voyage, the elevation at the realised CG now and at the horizon's end.
pub fn score(
    report: &mut HorizonReport,
    model: &Model,
    received: &FieldSample,
    truth: &WaveField,
    ahead: &[ShipStateJson],
) {
    let first_voyage = report.voyages == 0;
    let stats = report.radar.get_or_insert_with(Stats::default);
    let layout = &model.meta.probes;
    if stats.probe_inside_horizon.is_empty() {
        stats.probe_inside_horizon = vec![0; layout.len()];
    }
    stats.forecasts += 1;
    let mut all = true;
    if let Some(zone) = &received.zone {
        let mut check = zone.checker();
        for p in 0..layout.len() {
            let (o, lat) = (layout.offsets[p], layout.lateral_of(p));
            let inside = ahead.iter().all(|s| {
                let pose = shipcast_core::frame::Pose {
                    x: s.x,
                    y: s.y,
                    yaw: s.yaw,
                };
                let (x, y) = shipcast_core::frame::to_earth(pose, o, lat);
                check.contains(x, y, s.t)
            });
            stats.probe_inside_horizon[p] += u64::from(inside);
            all &= inside;
        }
    }
    stats.all_inside_horizon += u64::from(all && received.zone.is_some());
    if let (true, Some(now), Some(end)) = (first_voyage, ahead.first(), ahead.last()) {
        for (at, series) in [(now, &mut stats.eta_now), (end, &mut stats.eta_horizon)] {
            series.push([
                at.t,
                received.field.elevation(at.x, at.y, at.t),
                truth.elevation(at.x, at.y, at.t),
            ]);
        }
    }
}

/// The antenna's earth pose at `t` on the realised track `states` (time ascending), the
/// antenna at the CG ([`shipcast_core::waves::radar::pose_on_track`]).
pub fn pose_on_track(states: &[ShipStateJson], t: f64) -> RadarPose {
    shipcast_core::waves::radar::pose_on_track(states, t, |s| {
        (
            s.t,
            RadarPose {
                x: s.x,
                y: s.y,
                yaw: s.yaw,
            },
        )
    })
}

/// The radar's sweeps over a voyage: one per rotation from the first ship state's time until
/// the last, the antenna at the realised CG, from the voyage's true sea `field`.
pub fn sweeps_along(
    field: &WaveField,
    radar: &RadarConfig,
    states: &[ShipStateJson],
) -> anyhow::Result<Vec<Arc<Sweep>>> {
    let (Some(first), Some(last)) = (states.first(), states.last()) else {
        return Ok(Vec::new());
    };
    let period = radar.rotation_period_s;
    let n = ((last.t - first.t) / period).floor() as usize;
    (0..n)
        .map(|k| {
            let t0 = first.t + k as f64 * period;
            shipcast_core::waves::radar::sweep(field, radar, |t| pose_on_track(states, t), t0)
                .map(Arc::new)
                .map_err(anyhow::Error::from)
        })
        .collect()
}

/// What [`report`] returns: the Markdown table and the summary lines.
pub use reconstructed::Summary;

/// One field of the side-by-side report.
enum Field {
    True,
    Radar,
    Sensor,
}

/// `reconstruct-check --forecast-skill --source radar`: simulates `voyages` runs (seeds 100,
/// 101, …) of `scenario` (duration `duration_s`) and scores the model in `model_dir` with the
/// daemon's `[ensemble]` defaults from the true field, from the field inverted from the radar
/// `radar` swept along each voyage's realised track (inverted as `feed` says), and — when the
/// scenario has a `[sensor]` — from the point sensor with the daemon's `[reconstruction]`
/// defaults, all from the same scored ticks: the later of the two sources' first window, plus
/// the warm-up. Writes one horizon report per field into `out/<field>/`, the radar's figures
/// and `out/radar-skill.md`.
pub fn report(
    scenario: &std::path::Path,
    model_dir: &std::path::Path,
    out: &std::path::Path,
    voyages: u64,
    duration_s: f64,
    radar: &RadarConfig,
    feed: &RadarFeedConfig,
) -> anyhow::Result<Summary> {
    use anyhow::Context;

    use shipcast_core::vessel::scenario::Scenario;
    use shipcast_daemon::config::ReconstructionSection;
    use shipcast_msg::{WaveSampleJson, batch_samples};
    radar.validate()?;
    feed.validate()
        .map_err(|(k, m)| anyhow::anyhow!("radar feed: {k}: {m}"))?;
    let mut sc = Scenario::load(scenario)?;
    sc.config.duration = duration_s;
    let has_sensor = sc.config.sensor.is_some();
    let model = Model::load(model_dir).with_context(|| model_dir.display().to_string())?;
    let section = ReconstructionSection {
        enabled: true,
        ..ReconstructionSection::default()
    };
    let mut fields = vec![(Field::True, "true field", "true-field")];
    fields.push((Field::Radar, "radar", "radar"));
    if has_sensor {
        fields.push((Field::Sensor, "point sensor", "point-sensor"));
    }
    let mut cfg = RunConfig::daemon_defaults();
    cfg.baselines = false;
    let opts: HorizonOptions = cfg.options(&model, false);
    opts.settings
        .check(&model)
        .map_err(|(k, m)| anyhow::anyhow!("{k}: {m}"))?;
    let first_window = if has_sensor {
        section.window_s.max(feed.inversion.window_s + feed.every_s)
    } else {
        feed.inversion.window_s + feed.every_s
    };
    let score_from = first_window + cfg.warmup_s + 1.0;
    let mut reports: Vec<HorizonReport> = fields
        .iter()
        .map(|_| HorizonReport::new(&model, &opts))
        .collect();
    for seed in 100..100 + voyages {
        let run = sc.run(seed, 0)?;
        let states = shipcast_voyage::ship_states_json(&run);
        let started = std::time::Instant::now();
        let sweeps = sweeps_along(&run.field, radar, &states)?;
        tracing::info!(
            seed,
            sweeps = sweeps.len(),
            seconds = started.elapsed().as_secs_f64(),
            "radar swept"
        );
        let records = sc.sensor_samples(seed, 0, &run).map(|s| {
            let samples: Vec<WaveSampleJson> = s.iter().map(WaveSampleJson::from).collect();
            batch_samples(&samples, shipcast_voyage::WAVE_RECORD_PERIOD)
        });
        let from = states.first().map_or(0.0, |s| s.t) + score_from;
        for ((kind, _, _), rep) in fields.iter().zip(&mut reports) {
            let source = match kind {
                Field::True => None,
                Field::Radar => Some(Source::Radar(Input {
                    cfg: feed,
                    sweeps: &sweeps,
                })),
                Field::Sensor => Some(Source::Sensor(reconstructed::Input {
                    section: &section,
                    records: records.as_deref().unwrap_or(&[]),
                })),
            };
            add_voyage_with(
                rep,
                &model,
                &opts,
                &states,
                &run.field,
                source.as_ref(),
                Some(from),
            )?;
        }
        tracing::info!(seed, forecasts = reports[0].forecasts, "voyage scored");
    }
    for ((_, _, dir), rep) in fields.iter().zip(&reports) {
        let d = out.join(dir);
        super::write(rep, &d)?;
        for (name, value) in [
            (
                "reconstruction.json",
                rep.reconstruction.as_ref().map(serde_json::to_value),
            ),
            ("radar.json", rep.radar.as_ref().map(serde_json::to_value)),
        ] {
            if let Some(v) = value {
                let p = d.join(name);
                std::fs::write(&p, serde_json::to_string_pretty(&v?)? + "\n")
                    .with_context(|| format!("writing {}", p.display()))?;
            }
        }
    }
    let labels: Vec<String> = fields.iter().map(|f| f.1.to_owned()).collect();
    let mut md = reconstructed::table(&labels, &reports);
    md.push('\n');
    md.push_str(&radar_table(&reports[1], &reports[0]));
    let p = out.join("radar-skill.md");
    std::fs::write(&p, &md).with_context(|| format!("writing {}", p.display()))?;
    figures(out, &labels, &reports)?;
    let mut lines = Vec::new();
    if let Some(st) = &reports[1].radar {
        let mut cost = st.compute_s.clone();
        cost.sort_by(f64::total_cmp);
        lines.push(format!(
            "radar: {} inversions ({} failed), cost median {:.2} s, max {:.2} s; every probe inside the zone over the horizon in {:.1} % of {} forecasts",
            st.inversions,
            st.failures,
            cost.get(cost.len() / 2).copied().unwrap_or(f64::NAN),
            cost.last().copied().unwrap_or(f64::NAN),
            100.0 * st.all_inside_horizon as f64 / st.forecasts.max(1) as f64,
            st.forecasts
        ));
    }
    lines.push(format!(
        "{} forecasts per field ({} voyages of {} s, N = {}, frame {}, scored from t = {:.0} s); wrote {}",
        reports[0].forecasts,
        voyages,
        duration_s,
        opts.settings.members,
        opts.settings.frame.as_str(),
        score_from,
        out.display()
    ));
    Ok(Summary {
        markdown: md,
        lines,
    })
}

/// The radar's own rows: the zone's reach (the tick's `valid_steps`, along the members'
/// predicted tracks, and per probe along the realised track), the elevation at the CG, the
/// skill against the true field's at the table's leads, the direction and the cost.
pub fn radar_table(radar: &HorizonReport, truth: &HorizonReport) -> String {
    let (Some(st), Some(rec)) = (&radar.radar, &radar.reconstruction) else {
        return String::new();
    };
    let h = radar.horizon;
    let n = rec.valid_steps.len().max(1) as f64;
    let full = rec.valid_steps.iter().filter(|&&v| v as usize >= h).count() as f64 / n;
    let per_probe = |f: fn(u64, u64) -> u64| {
        st.probe_inside_horizon
            .iter()
            .copied()
            .reduce(f)
            .unwrap_or(0) as f64
            / st.forecasts.max(1) as f64
    };
    let mut md = String::from("| radar | value |\n| --- | ---: |\n");
    let horizon_s = h as f64 * radar.dt;
    md.push_str(&format!(
        "| forecasts with valid_steps = H ({horizon_s:.0} s; every member's probes inside) | {:.1} % |\n",
        100.0 * full
    ));
    md.push_str(&format!(
        "| forecasts with every probe inside for {horizon_s:.0} s along the realised track | {:.1} % |\n",
        100.0 * st.all_inside_horizon as f64 / st.forecasts.max(1) as f64
    ));
    md.push_str(&format!(
        "| per probe, inside for {horizon_s:.0} s along the realised track: least / most | {:.1} % / {:.1} % |\n",
        100.0 * per_probe(u64::min),
        100.0 * per_probe(u64::max)
    ));
    for lead in [0, h] {
        if let Some(c) = rec.eta.get(lead) {
            md.push_str(&format!(
                "| η at the realised CG, lead {:.0} s: correlation / skill | {:.3} / {:.3} |\n",
                lead as f64 * radar.dt,
                c.correlation(),
                c.skill()
            ));
        }
    }
    for (d, name) in radar.dof_names.iter().enumerate() {
        let worst = (1..=h)
            .map(|l| (radar.main[d][l].skill() / truth.main[d][l].skill(), l))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((ratio, l)) = worst {
            md.push_str(&format!(
                "| {name}: least radar / true-field skill over leads 0.5–{horizon_s:.0} s | {:.3} (at {:.1} s) |\n",
                ratio,
                l as f64 * radar.dt
            ));
        }
    }
    let dirs: Vec<f64> = st
        .direction_deg
        .iter()
        .copied()
        .filter(|d| d.is_finite())
        .collect();
    if !dirs.is_empty() {
        let m = dirs.iter().sum::<f64>() / dirs.len() as f64;
        let sd = (dirs.iter().map(|d| (d - m).powi(2)).sum::<f64>() / dirs.len() as f64).sqrt();
        md.push_str(&format!(
            "| direction of travel used: mean / std (degrees, earth) | {m:.1} / {sd:.1} |\n"
        ));
    }
    let mut cost = st.compute_s.clone();
    cost.sort_by(f64::total_cmp);
    if let (Some(med), Some(max)) = (cost.get(cost.len() / 2), cost.last()) {
        md.push_str(&format!(
            "| inversion cost per update (direction estimate included): median / max | {med:.2} s / {max:.2} s |\n"
        ));
    }
    md.push_str(&format!(
        "| inversions (failed) | {} ({}) |\n",
        st.inversions, st.failures
    ));
    md
}

/// `skill-sources.svg` (skill against lead of heave, roll and pitch, one line per field) and
/// `eta-at-ship.svg` (the radar's elevation at the realised CG against the truth over the
/// first voyage, now and at the horizon's end).
fn figures(
    out: &std::path::Path,
    labels: &[String],
    reports: &[HorizonReport],
) -> anyhow::Result<()> {
    use anyhow::Context;

    use shipcast_core::plot::{Chart, Series, XAxis, charts};
    const COLORS: [&str; 3] = ["#2ca02c", "#1f77b4", "#d62728"];
    let r0 = &reports[0];
    let leads = r0.leads_s();
    let dofs: Vec<(usize, &String)> = r0
        .dof_names
        .iter()
        .enumerate()
        .filter(|(_, n)| matches!(n.as_str(), "heave" | "roll" | "pitch"))
        .collect();
    let skill: Vec<Vec<Vec<f64>>> = dofs
        .iter()
        .map(|&(d, _)| {
            reports
                .iter()
                .map(|r| {
                    r.main[d]
                        .iter()
                        .map(|a| a.skill())
                        .map(|v| if v < -1.0 { f64::NAN } else { v })
                        .collect()
                })
                .collect()
        })
        .collect();
    let list: Vec<Chart> = skill
        .iter()
        .zip(&dofs)
        .map(|(ys, (_, name))| Chart {
            ylabel: "skill 1 − MSE/var (-)",
            xlabel: "lead (s)",
            note: name,
            series: ys
                .iter()
                .zip(labels)
                .zip(COLORS)
                .map(|((y, label), color)| Series {
                    label,
                    x: &leads,
                    y,
                    color,
                })
                .collect(),
            ..Chart::default()
        })
        .collect();
    let title = format!(
        "Forecast skill vs lead by wave source, {} voyages, {} forecasts each; skill < −1 not drawn",
        r0.voyages, r0.forecasts
    );
    let p = out.join("skill-sources.svg");
    std::fs::write(&p, charts(&title, XAxis::Shared, &list))
        .with_context(|| format!("writing {}", p.display()))?;
    let Some(st) = reports.get(1).and_then(|r| r.radar.as_ref()) else {
        return Ok(());
    };
    let col = |s: &[[f64; 3]], i: usize| -> Vec<f64> { s.iter().map(|v| v[i]).collect() };
    let (tn, rn, yn) = (
        col(&st.eta_now, 0),
        col(&st.eta_now, 1),
        col(&st.eta_now, 2),
    );
    let (th, rh, yh) = (
        col(&st.eta_horizon, 0),
        col(&st.eta_horizon, 1),
        col(&st.eta_horizon, 2),
    );
    let horizon = format!(
        "at the horizon's end ({:.0} s ahead of the forecast)",
        r0.horizon as f64 * r0.dt
    );
    let list = [
        Chart {
            ylabel: "η (m)",
            xlabel: "data time (s)",
            note: "now (the field in effect at the tick, at the CG)",
            series: vec![
                Series {
                    label: "true",
                    x: &tn,
                    y: &yn,
                    color: "black",
                },
                Series {
                    label: "radar",
                    x: &tn,
                    y: &rn,
                    color: "#1f77b4",
                },
            ],
            ..Chart::default()
        },
        Chart {
            ylabel: "η (m)",
            xlabel: "data time (s)",
            note: &horizon,
            series: vec![
                Series {
                    label: "true",
                    x: &th,
                    y: &yh,
                    color: "black",
                },
                Series {
                    label: "radar",
                    x: &th,
                    y: &rh,
                    color: "#1f77b4",
                },
            ],
            ..Chart::default()
        },
    ];
    let p = out.join("eta-at-ship.svg");
    std::fs::write(
        &p,
        charts(
            "Wave elevation at the ship's realised CG: the radar's reconstruction against the true sea (first voyage, scored forecasts)",
            XAxis::Shared,
            &list,
        ),
    )
    .with_context(|| format!("writing {}", p.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests;
