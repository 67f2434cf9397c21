//! Forecast skill against horizon with the true wave field versus the field reconstructed from
//! the voyage's wave sensor: offline, no IPC. Drives [`tick::step`] over a voyage's ship states
//! exactly as `serve` in lockstep mode would: once with the voyage's true field, once with the
//! fields the daemon's [`Feed`] and [`reconstruct_job`] give from its `/wave_record` (each used
//! from the tick after its window ends, with its prediction zone, so `valid_steps` is the
//! daemon's). Scores the ensemble mean against the realised motion per DoF and horizon step.
//! Owns the scoring; the simulation of the voyages and the plots are the caller's.

use serde::Serialize;

use super::config::ReconstructionSection;
use super::reconstructor::{Feed, reconstruct_job};
use super::tick::{self, FieldSample, Model, ShipSample, TickInputs, TickSettings, TickState};
use crate::frame::Pose;
use crate::model::ModelError;
use crate::msg::{FORECAST_DOFS, Forecast, ShipStateJson, WaveRecordJson};
use crate::waves;

/// Sums for one (source, DoF, step).
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Sums {
    pub n: u64,
    pub e2: f64,
    pub y: f64,
    pub y2: f64,
    pub p: f64,
    pub p2: f64,
    pub py: f64,
}

impl Sums {
    fn add(&mut self, p: f64, y: f64) {
        self.n += 1;
        self.e2 += (p - y) * (p - y);
        self.y += y;
        self.y2 += y * y;
        self.p += p;
        self.p2 += p * p;
        self.py += p * y;
    }

    /// RMS error of the mean.
    pub fn rms_error(&self) -> f64 {
        (self.e2 / self.n as f64).sqrt()
    }

    /// Pearson correlation of the mean with the realised value.
    pub fn correlation(&self) -> f64 {
        let n = self.n as f64;
        let cov = self.py / n - (self.p / n) * (self.y / n);
        let vp = self.p2 / n - (self.p / n).powi(2);
        let vy = self.y2 / n - (self.y / n).powi(2);
        cov / (vp * vy).sqrt()
    }

    /// Skill `1 − MSE / var(realised)` (1 perfect, 0 no better than the realised mean).
    pub fn skill(&self) -> f64 {
        let n = self.n as f64;
        let vy = self.y2 / n - (self.y / n).powi(2);
        1.0 - (self.e2 / n) / vy
    }
}

/// One reconstruction setting scored.
#[derive(Debug, Clone)]
pub struct Variant {
    /// Its label in the report.
    pub label: String,
    /// As `[reconstruction]`.
    pub section: ReconstructionSection,
}

/// What to run.
#[derive(Debug, Clone)]
pub struct SkillOptions {
    /// Ensemble members and horizon steps (as `[ensemble]`).
    pub settings: TickSettings,
    /// A forecast is scored every this many ticks (the ticks between still step the LSTM).
    pub score_every: usize,
    /// Data time of the first scored tick (s): after the reconstruction's first window and
    /// the warm-up.
    pub score_from: f64,
    /// The reconstructions compared with the true field.
    pub variants: Vec<Variant>,
}

/// Per source (the true field, then each variant): sums per DoF and step `h = 0..=H` (0 the
/// nowcast), and the zone's reach.
#[derive(Debug, Clone, Serialize)]
pub struct SkillReport {
    pub horizon: usize,
    pub dt: f64,
    pub dof_names: Vec<String>,
    pub dof_units: Vec<String>,
    /// `(label, [dof][h])`, the true field first.
    pub sums: Vec<(String, Vec<Vec<Sums>>)>,
    /// Per variant: `valid_steps` of each scored forecast.
    pub valid_steps: Vec<Vec<u32>>,
    /// Per variant: the share of scored forecasts whose nowcast was inside the zone.
    pub nowcast_inside: Vec<f64>,
    /// Per variant and step: the reconstructed against the true elevation (m) at the ship's
    /// realised CG position at `t + h dt`: the wave input's own skill.
    pub eta: Vec<Vec<Sums>>,
    /// Per variant: reconstructions run and failed.
    pub reconstructions: Vec<u64>,
    pub reconstruction_failures: Vec<u64>,
    /// Scored forecasts per source.
    pub forecasts: u64,
}

impl SkillReport {
    /// An empty report for `model`, `horizon` and the variants' labels.
    pub fn new(model: &Model, horizon: usize, variants: &[Variant]) -> Self {
        let empty = || vec![vec![Sums::default(); horizon + 1]; FORECAST_DOFS];
        let v = variants.len();
        Self {
            horizon,
            dt: model.dt(),
            dof_names: model.meta.dof_names.clone(),
            dof_units: model.meta.dof_units.clone(),
            sums: std::iter::once("true field".to_owned())
                .chain(variants.iter().map(|v| v.label.clone()))
                .map(|l| (l, empty()))
                .collect(),
            valid_steps: vec![Vec::new(); v],
            nowcast_inside: vec![0.0; v],
            eta: vec![vec![Sums::default(); horizon + 1]; v],
            reconstructions: vec![0; v],
            reconstruction_failures: vec![0; v],
            forecasts: 0,
        }
    }
}

fn ship(s: &ShipStateJson) -> ShipSample {
    ShipSample {
        t: s.t,
        pose: Pose {
            x: s.x,
            y: s.y,
            yaw: s.yaw,
        },
    }
}

/// One reconstructed source as the lockstep daemon runs it.
struct Source {
    feed: Feed,
    cfg: waves::ReconstructConfig,
    pending: Option<super::reconstructor::Job>,
    field: Option<FieldSample>,
    state: TickState,
}

/// Adds one voyage (ship states every tick from its start, its true field, its wave records)
/// to `report`.
pub fn add_voyage(
    report: &mut SkillReport,
    model: &Model,
    opts: &SkillOptions,
    states: &[ShipStateJson],
    true_field: &waves::WaveField,
    records: &[WaveRecordJson],
) -> Result<(), ModelError> {
    let h = opts.settings.horizon;
    let outputs = model.meta.outputs;
    let mut quiet = opts.settings.clone();
    quiet.horizon = 0;
    let truth = FieldSample {
        t: 0.0,
        field: true_field.clone(),
        zone: None,
    };
    let mut true_state = TickState::new(model, &opts.settings)?;
    let mut sources = opts
        .variants
        .iter()
        .map(|v| {
            Ok(Source {
                feed: Feed::new(&v.section),
                cfg: v.section.reconstruct_config(),
                pending: None,
                field: None,
                state: TickState::new(model, &opts.settings)?,
            })
        })
        .collect::<Result<Vec<_>, ModelError>>()?;
    let mut records = records.iter().peekable();
    let mut out = Box::<Forecast>::default();
    let labels: Vec<[f64; FORECAST_DOFS]> = states.iter().map(|s| outputs.label(s)).collect();
    let mut scored_ticks = 0usize;
    let mut inside_now = vec![0u64; sources.len()];
    let mut scored = 0u64;
    for (i, s) in states.iter().enumerate() {
        let t = s.t;
        let arrived: Vec<&WaveRecordJson> =
            std::iter::from_fn(|| records.next_if(|w| w.t <= t)).collect();
        // As the lockstep daemon: the job submitted at the previous slot is taken now, then
        // the next one submitted.
        for (v, src) in sources.iter_mut().enumerate() {
            if let Some(job) = src.pending.take() {
                let done = reconstruct_job(&job, &src.cfg);
                report.reconstructions[v] += 1;
                match done.result {
                    Ok(r) => {
                        src.field = Some(FieldSample {
                            t: done.t_end,
                            field: r.field,
                            zone: Some(r.zone),
                        })
                    }
                    Err(_) => report.reconstruction_failures[v] += 1,
                }
            }
            for w in &arrived {
                src.feed.push(w);
            }
            match src.feed.due(t) {
                Some(Ok(job)) => src.pending = Some(job),
                Some(Err(_)) => report.reconstruction_failures[v] += 1,
                None => {}
            }
        }
        let ahead = i + h < states.len();
        let score = ahead && t >= opts.score_from - 1e-9 && {
            scored_ticks += 1;
            (scored_ticks - 1).is_multiple_of(opts.score_every.max(1))
        };
        if score && sources.iter().any(|s| s.field.is_none()) {
            return Err(ModelError::Input(format!(
                "skill: no reconstructed field at the scored tick t = {t} s (score_from too early?)"
            )));
        }
        let settings = if score { &opts.settings } else { &quiet };
        let sample = ship(s);
        let mut runs: Vec<(&mut TickState, Option<&FieldSample>)> =
            vec![(&mut true_state, Some(&truth))];
        runs.extend(sources.iter_mut().map(|s| (&mut s.state, s.field.as_ref())));
        for (k, (state, field)) in runs.into_iter().enumerate() {
            // No field yet: the daemon does not step the model (its frame starts later).
            let Some(field) = field else { continue };
            let inputs = TickInputs {
                t,
                ship: &sample,
                field,
                degraded: false,
            };
            tick::step(state, &inputs, model, settings, &mut out)?;
            if !score {
                continue;
            }
            let sums = &mut report.sums[k].1;
            for (d, row) in sums.iter_mut().enumerate() {
                row[0].add(out.nowcast_mean[d], labels[i][d]);
                for (step, cell) in row.iter_mut().enumerate().skip(1) {
                    cell.add(out.mean[d][step - 1], labels[i + step][d]);
                }
            }
            if k == 0 {
                report.forecasts += 1;
                scored += 1;
                continue;
            }
            report.valid_steps[k - 1].push(out.valid_steps);
            for (step, cell) in report.eta[k - 1].iter_mut().enumerate() {
                let at = &states[i + step];
                cell.add(
                    field.field.elevation(at.x, at.y, at.t),
                    true_field.elevation(at.x, at.y, at.t),
                );
            }
            // Whether the nowcast was inside: the zone at the probes now.
            if let Some(zone) = &field.zone {
                let live = tick::live_frame(model, &state.track, &sample, t).pose;
                if tick::valid_steps(Some(zone), &model.meta.probes, &[live, live], &[t, t]) == 1 {
                    inside_now[k - 1] += 1;
                }
            }
        }
    }
    // Running share over the voyages.
    let before = report.forecasts - scored;
    for (v, n) in inside_now.into_iter().enumerate() {
        let total = report.forecasts.max(1) as f64;
        report.nowcast_inside[v] = (report.nowcast_inside[v] * before as f64 + n as f64) / total;
    }
    Ok(())
}

/// The report of [`report`]: the markdown table and what was run.
#[derive(Debug, Clone)]
pub struct ReportSummary {
    pub markdown: String,
    pub report: SkillReport,
}

/// Simulates `voyages` runs (seeds 100, 101, …) of the sensor scenario `scenario` (its
/// `duration` overridden by `duration_s`), scores the model in `model_dir` with the daemon's
/// default `[ensemble]` and `[reconstruction]` (direction given: the scenario's travel
/// direction), and writes `skill.json` and one SVG per metric to `out`. Returns the table.
pub fn report(
    scenario: &std::path::Path,
    model_dir: &std::path::Path,
    out: &std::path::Path,
    voyages: u64,
    duration_s: f64,
) -> anyhow::Result<ReportSummary> {
    use anyhow::Context;

    use crate::msg::{WaveSampleJson, batch_samples};
    use crate::plot::{Chart, Series, XAxis, charts};
    use crate::vessel::scenario::Scenario;
    let mut sc = Scenario::load(scenario)?;
    sc.config.duration = duration_s;
    let model = Model::load(model_dir).with_context(|| model_dir.display().to_string())?;
    let serve = super::config::ServeConfig::default();
    let settings = serve.tick_settings(model.dt());
    let section = ReconstructionSection {
        enabled: true,
        ..ReconstructionSection::default()
    };
    let variants = vec![
        Variant {
            label: "reconstructed (defaults)".to_owned(),
            section: section.clone(),
        },
        Variant {
            label: "reconstructed, regularisation 1e-12".to_owned(),
            section: ReconstructionSection {
                regularisation: 1e-12,
                ..section.clone()
            },
        },
    ];
    let opts = SkillOptions {
        score_from: section.window_s + serve.ensemble.warmup_s + 1.0,
        score_every: 4,
        settings: settings.clone(),
        variants,
    };
    let mut rep = SkillReport::new(&model, settings.horizon, &opts.variants);
    for seed in 100..100 + voyages {
        let run = sc.run(seed, 0)?;
        let states: Vec<ShipStateJson> = run
            .samples
            .iter()
            .enumerate()
            .map(|(i, s)| crate::voyage::ship_state_json(s, i as u64))
            .collect();
        let samples: Vec<WaveSampleJson> = sc
            .sensor_samples(seed, 0, &run)
            .context("the scenario has no [sensor]")?
            .iter()
            .map(WaveSampleJson::from)
            .collect();
        let records = batch_samples(&samples, crate::voyage::WAVE_RECORD_PERIOD);
        add_voyage(&mut rep, &model, &opts, &states, &run.field, &records)?;
        tracing::info!(seed, forecasts = rep.forecasts, "voyage scored");
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let lead: Vec<f64> = (0..=rep.horizon).map(|h| h as f64 * rep.dt).collect();
    // Share of the forecasts with step h inside the zone (h = 0: the nowcast).
    let inside: Vec<Vec<f64>> = rep
        .valid_steps
        .iter()
        .zip(&rep.nowcast_inside)
        .map(|(vs, &now)| {
            let n = vs.len().max(1) as f64;
            (0..=rep.horizon)
                .map(|h| {
                    if h == 0 {
                        now
                    } else {
                        vs.iter().filter(|&&v| v as usize >= h).count() as f64 / n
                    }
                })
                .collect()
        })
        .collect();
    const COLORS: [&str; 4] = ["#1f77b4", "#d62728", "#ff7f0e", "#9467bd"];
    let metric = |src: usize, d: usize, f: fn(&Sums) -> f64| -> Vec<f64> {
        rep.sums[src].1[d].iter().map(f).collect()
    };
    type Metric = (&'static str, &'static str, fn(&Sums) -> f64);
    let metrics: [Metric; 3] = [
        ("skill", "skill 1 − MSE/var (-)", Sums::skill),
        ("correlation", "correlation (-)", Sums::correlation),
        ("rms-error", "RMS error", Sums::rms_error),
    ];
    let mut json = serde_json::Map::new();
    for (name, ylabel, f) in metrics {
        // Skill below −1 (worse than twice the realised variance) is not drawn: it would
        // squash the rest of the chart.
        let floor = if name == "skill" {
            -1.0
        } else {
            f64::NEG_INFINITY
        };
        let data: Vec<Vec<Vec<f64>>> = (0..FORECAST_DOFS)
            .map(|d| {
                (0..rep.sums.len())
                    .map(|src| {
                        metric(src, d, f)
                            .into_iter()
                            .map(|v| if v < floor { f64::NAN } else { v })
                            .collect()
                    })
                    .collect()
            })
            .collect();
        let labels: Vec<String> = (0..FORECAST_DOFS)
            .map(|d| format!("{ylabel} {} ({})", rep.dof_names[d], rep.dof_units[d]))
            .collect();
        let notes: Vec<String> = (0..FORECAST_DOFS)
            .map(|d| {
                format!(
                    "{}: true field vs reconstructed from the sensor",
                    rep.dof_names[d]
                )
            })
            .collect();
        let mut list: Vec<Chart> = data
            .iter()
            .zip(labels.iter().zip(&notes))
            .map(|(ys, (yl, note))| Chart {
                ylabel: if name == "rms-error" { yl } else { ylabel },
                xlabel: "horizon (s)",
                note,
                series: ys
                    .iter()
                    .zip(&rep.sums)
                    .enumerate()
                    .map(|(i, (y, (label, _)))| Series {
                        label,
                        x: &lead,
                        y,
                        color: COLORS[i % COLORS.len()],
                    })
                    .collect(),
                ..Chart::default()
            })
            .collect();
        list.push(Chart {
            ylabel: "share (-)",
            xlabel: "horizon (s)",
            note: "share of forecasts with this step inside the prediction zone",
            series: inside
                .iter()
                .zip(&rep.sums[1..])
                .enumerate()
                .map(|(i, (y, (label, _)))| Series {
                    label,
                    x: &lead,
                    y,
                    color: COLORS[(i + 1) % COLORS.len()],
                })
                .collect(),
            ..Chart::default()
        });
        let title = format!(
            "Forecast {name} vs horizon, {} voyages of {}, {} forecasts each field (N = {}, ensemble mean){}",
            voyages,
            sc.config.name,
            rep.forecasts,
            settings.members,
            if name == "skill" {
                "; skill < −1 not drawn"
            } else {
                ""
            }
        );
        let path = out.join(format!("{name}.svg"));
        std::fs::write(&path, charts(&title, XAxis::Shared, &list))
            .with_context(|| format!("writing {}", path.display()))?;
        let mut per = serde_json::Map::new();
        for (src, (label, _)) in rep.sums.iter().enumerate() {
            let rows: serde_json::Map<String, serde_json::Value> = (0..FORECAST_DOFS)
                .map(|d| {
                    (
                        rep.dof_names[d].clone(),
                        serde_json::json!(metric(src, d, f)),
                    )
                })
                .collect();
            per.insert(label.clone(), rows.into());
        }
        json.insert(name.to_owned(), per.into());
    }
    json.insert("lead_s".into(), serde_json::json!(lead));
    json.insert("inside_zone_share".into(), serde_json::json!(inside));
    let eta: serde_json::Map<String, serde_json::Value> = rep
        .eta
        .iter()
        .zip(&rep.sums[1..])
        .map(|(sums, (label, _))| {
            let row = |f: fn(&Sums) -> f64| sums.iter().map(f).collect::<Vec<_>>();
            (
                label.clone(),
                serde_json::json!({
                    "skill": row(Sums::skill),
                    "correlation": row(Sums::correlation),
                    "rms_error": row(Sums::rms_error),
                }),
            )
        })
        .collect();
    json.insert("eta_at_cg".into(), eta.into());
    json.insert("forecasts".into(), serde_json::json!(rep.forecasts));
    json.insert(
        "variants".into(),
        serde_json::json!(rep.sums[1..].iter().map(|(l, _)| l).collect::<Vec<_>>()),
    );
    json.insert(
        "reconstructions".into(),
        serde_json::json!(rep.reconstructions),
    );
    json.insert(
        "reconstruction_failures".into(),
        serde_json::json!(rep.reconstruction_failures),
    );
    let path = out.join("skill.json");
    std::fs::write(&path, serde_json::to_string_pretty(&json)?)
        .with_context(|| format!("writing {}", path.display()))?;
    // The table: skill and correlation per DoF at a few horizons.
    let mut md = String::from("| DoF | field |");
    let leads = [0.0, 5.0, 10.0, 20.0, 30.0, 45.0, 60.0];
    let steps: Vec<usize> = leads
        .iter()
        .map(|l| (l / rep.dt).round() as usize)
        .filter(|&h| h <= rep.horizon)
        .collect();
    for &h in &steps {
        md.push_str(&format!(" {:.0} s |", h as f64 * rep.dt));
    }
    md.push_str("\n| --- | --- |");
    md.push_str(&" ---: |".repeat(steps.len()));
    md.push('\n');
    for d in 0..FORECAST_DOFS {
        for (label, sums) in &rep.sums {
            md.push_str(&format!("| {} | {label} |", rep.dof_names[d]));
            for &h in &steps {
                let c = &sums[d][h];
                md.push_str(&format!(" {:.2} / {:.2} |", c.skill(), c.correlation()));
            }
            md.push('\n');
        }
    }
    for (sums, (label, _)) in rep.eta.iter().zip(&rep.sums[1..]) {
        md.push_str(&format!("| (η at the CG) | {label} |"));
        for &h in &steps {
            md.push_str(&format!(
                " {:.2} / {:.2} |",
                sums[h].skill(),
                sums[h].correlation()
            ));
        }
        md.push('\n');
    }
    for (share, (label, _)) in inside.iter().zip(&rep.sums[1..]) {
        md.push_str(&format!("| (inside the zone) | {label} |"));
        for &h in &steps {
            md.push_str(&format!(" {:.2} |", share[h]));
        }
        md.push('\n');
    }
    Ok(ReportSummary {
        markdown: md,
        report: rep,
    })
}
