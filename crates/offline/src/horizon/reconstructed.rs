//! The horizon harness with a wave field reconstructed from the ship's wave sensor:
//! `shipcast reconstruct-check --forecast-skill` (docs/reconstruction-skill.md). The tick
//! receives what the lockstep daemon's reconstruction thread would give it ([`Feed`],
//! [`reconstruct_job`]: the job submitted at one tick is taken at the next, its field in
//! effect from then on with its prediction zone), and the same scores as `evaluate --horizon`
//! are kept, plus what only a reconstruction has: how far the prediction zone reaches, and the
//! reconstructed elevation at the ship's realised CG against the true one.

use serde::Serialize;

use super::{Acc, HorizonOptions, HorizonReport, RunConfig, add_voyage_with, empty_leads};
use shipcast_core::waves::{self, WaveField};
use shipcast_daemon::config::ReconstructionSection;
use shipcast_daemon::reconstructor::{Feed, Job, reconstruct_job};
use shipcast_daemon::tick::{self, FieldSample, Model, ShipSample, TickState};
use shipcast_msg::{Forecast, ShipStateJson, WaveRecordJson};

/// A voyage's wave records and the `[reconstruction]` that turns them into fields.
#[derive(Debug, Clone, Copy)]
pub struct Input<'a> {
    pub section: &'a ReconstructionSection,
    pub records: &'a [WaveRecordJson],
}

/// What the reconstruction gave over the scored forecasts.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Stats {
    /// Reconstructions run, and failed (a failed one leaves the previous field in effect).
    pub reconstructions: u64,
    pub failures: u64,
    /// `valid_steps` of each scored forecast.
    pub valid_steps: Vec<u32>,
    /// Scored forecasts whose nowcast probes were inside the zone.
    pub nowcast_inside: u64,
    /// Per lead: the reconstructed elevation (as the "forecast") against the true one (m) at the
    /// ship's realised CG position: the wave input's own skill.
    pub eta: Vec<Acc>,
}

/// The lockstep daemon's reconstruction over one voyage.
pub struct Feeder<'a> {
    input: Input<'a>,
    next: usize,
    feed: Feed,
    cfg: waves::ReconstructConfig,
    pending: Option<Job>,
    field: Option<FieldSample>,
}

impl<'a> Feeder<'a> {
    pub fn new(input: &Input<'a>) -> Self {
        Self {
            input: *input,
            next: 0,
            feed: Feed::new(input.section),
            cfg: input.section.reconstruct_config(),
            pending: None,
            field: None,
        }
    }

    /// The field in effect at the tick at data time `t` (None before the first): the job
    /// submitted at the previous tick is taken now, the records up to `t` are fed, and the
    /// next job submitted. Counts into `report.reconstruction`.
    pub fn at(&mut self, t: f64, report: &mut HorizonReport) -> Option<&FieldSample> {
        let stats = report.reconstruction.get_or_insert_with(Stats::default);
        if let Some(job) = self.pending.take() {
            let done = reconstruct_job(&job, &self.cfg);
            stats.reconstructions += 1;
            match done.result {
                Ok(r) => {
                    self.field = Some(FieldSample {
                        t: done.t_end,
                        field: r.field,
                        zone: Some(r.zone.into()),
                    })
                }
                Err(_) => stats.failures += 1,
            }
        }
        while let Some(w) = self.input.records.get(self.next).filter(|w| w.t <= t) {
            self.feed.push(w);
            self.next += 1;
        }
        match self.feed.due(t) {
            Some(Ok(job)) => self.pending = Some(job),
            Some(Err(_)) => stats.failures += 1,
            None => {}
        }
        self.field.as_ref()
    }
}

/// Adds a scored forecast's reconstruction diagnostics: its valid steps, whether its nowcast
/// was inside the zone, and the reconstructed against the true elevation at the realised CG
/// positions `ahead` (`ahead[h]` the ship state at lead h).
#[allow(clippy::too_many_arguments)]
pub fn score(
    report: &mut HorizonReport,
    model: &Model,
    state: &TickState,
    ship: &ShipSample,
    received: &FieldSample,
    truth: &WaveField,
    ahead: &[ShipStateJson],
    out: &Forecast,
) {
    let h = report.horizon;
    let stats = report.reconstruction.get_or_insert_with(Stats::default);
    if stats.eta.is_empty() {
        stats.eta = empty_leads(h);
    }
    stats.valid_steps.push(out.valid_steps);
    for (cell, at) in stats.eta.iter_mut().zip(ahead) {
        cell.add(
            received.field.elevation(at.x, at.y, at.t),
            0.0,
            truth.elevation(at.x, at.y, at.t),
        );
    }
    if let Some(zone) = &received.zone {
        let live = tick::live_frame(model, &state.track, ship, ship.t).pose;
        let t = ship.t;
        if tick::valid_steps(Some(zone), &model.meta.probes, &[live, live], &[t, t]) == 1 {
            stats.nowcast_inside += 1;
        }
    }
}

/// One field the forecast-skill report compares: its label, directory name and
/// `[reconstruction]` (None: the true field).
struct Source {
    label: String,
    dir: &'static str,
    section: Option<ReconstructionSection>,
}

/// What [`report`] returns: the Markdown table and the summary lines.
#[derive(Debug, Clone)]
pub struct Summary {
    pub markdown: String,
    pub lines: Vec<String>,
}

/// `reconstruct-check --forecast-skill`: simulates `voyages` runs (seeds 100, 101, …) of the
/// sensor scenario `scenario` (its duration set to `duration_s`), and scores the model in
/// `model_dir` with the daemon's `[ensemble]` defaults (horizon frame included) from the true
/// field and from the fields reconstructed from the voyage's sensor with the daemon's
/// `[reconstruction]` defaults (and with regularisation 1e-12), each as `evaluate --horizon`
/// does, from the first window plus the warm-up on. Writes one horizon report per field into
/// `out/<field>/` and `out/forecast-skill.md`.
pub fn report(
    scenario: &std::path::Path,
    model_dir: &std::path::Path,
    out: &std::path::Path,
    voyages: u64,
    duration_s: f64,
) -> anyhow::Result<Summary> {
    use anyhow::Context;

    use shipcast_core::vessel::scenario::Scenario;
    use shipcast_msg::{WaveSampleJson, batch_samples};
    let mut sc = Scenario::load(scenario)?;
    sc.config.duration = duration_s;
    let model = Model::load(model_dir).with_context(|| model_dir.display().to_string())?;
    let section = ReconstructionSection {
        enabled: true,
        ..ReconstructionSection::default()
    };
    let sources = [
        Source {
            label: "true field".into(),
            dir: "true-field",
            section: None,
        },
        Source {
            label: "reconstructed (defaults)".into(),
            dir: "reconstructed",
            section: Some(section.clone()),
        },
        Source {
            label: "reconstructed, regularisation 1e-12".into(),
            dir: "reconstructed-reg1e-12",
            section: Some(ReconstructionSection {
                regularisation: 1e-12,
                ..section.clone()
            }),
        },
    ];
    let mut cfg = RunConfig::daemon_defaults();
    cfg.baselines = false;
    let opts: HorizonOptions = cfg.options(&model, false);
    let score_from = section.window_s + cfg.warmup_s + 1.0;
    let mut reports: Vec<HorizonReport> = sources
        .iter()
        .map(|_| HorizonReport::new(&model, &opts))
        .collect();
    for seed in 100..100 + voyages {
        let run = sc.run(seed, 0)?;
        let states = shipcast_voyage::ship_states_json(&run);
        let samples: Vec<WaveSampleJson> = sc
            .sensor_samples(seed, 0, &run)
            .context("the scenario has no [sensor]")?
            .iter()
            .map(WaveSampleJson::from)
            .collect();
        let records = batch_samples(&samples, shipcast_voyage::WAVE_RECORD_PERIOD);
        let from = states.first().map_or(0.0, |s| s.t) + score_from;
        for (src, rep) in sources.iter().zip(&mut reports) {
            let input = src.section.as_ref().map(|section| {
                super::Source::Sensor(Input {
                    section,
                    records: &records,
                })
            });
            add_voyage_with(
                rep,
                &model,
                &opts,
                &states,
                &run.field,
                input.as_ref(),
                Some(from),
            )?;
        }
        tracing::info!(seed, forecasts = reports[0].forecasts, "voyage scored");
    }
    for (src, rep) in sources.iter().zip(&reports) {
        super::write(rep, &out.join(src.dir))?;
        if let Some(stats) = &rep.reconstruction {
            let p = out.join(src.dir).join("reconstruction.json");
            std::fs::write(&p, serde_json::to_string_pretty(stats)? + "\n")
                .with_context(|| format!("writing {}", p.display()))?;
        }
    }
    let labels: Vec<String> = sources.iter().map(|s| s.label.clone()).collect();
    let md = table(&labels, &reports);
    std::fs::write(out.join("forecast-skill.md"), &md)
        .with_context(|| format!("writing {}", out.join("forecast-skill.md").display()))?;
    let mut lines = Vec::new();
    for (src, rep) in sources.iter().zip(&reports) {
        if let Some(st) = &rep.reconstruction {
            lines.push(format!(
                "{}: valid_steps max {}, nowcast inside the zone {:.0} %; {} reconstructions, {} failed",
                src.label,
                st.valid_steps.iter().max().copied().unwrap_or(0),
                100.0 * st.nowcast_inside as f64 / rep.forecasts.max(1) as f64,
                st.reconstructions,
                st.failures,
            ));
        }
    }
    lines.push(format!(
        "{} forecasts per field ({} voyages of {} s, N = {}, frame {}); wrote {}",
        reports[0].forecasts,
        voyages,
        duration_s,
        opts.settings.members,
        opts.settings.frame.as_str(),
        out.display()
    ));
    Ok(Summary {
        markdown: md,
        lines,
    })
}

/// Skill / correlation of the ensemble mean per DoF and field at the table's leads, then the
/// reconstructed η at the CG and the share of forecasts inside the zone.
pub(super) fn table(labels: &[String], reports: &[HorizonReport]) -> String {
    let r0 = &reports[0];
    let steps: Vec<usize> = super::TABLE_LEADS_S
        .iter()
        .map(|l| (l / r0.dt).round() as usize)
        .filter(|&h| h <= r0.horizon)
        .collect();
    let mut md = String::from("| DoF | field |");
    for &h in &steps {
        md.push_str(&format!(" {:.0} s |", h as f64 * r0.dt));
    }
    md.push_str("\n| --- | --- |");
    md.push_str(&" ---: |".repeat(steps.len()));
    md.push('\n');
    for (d, name) in r0.dof_names.iter().enumerate() {
        for (label, rep) in labels.iter().zip(reports) {
            md.push_str(&format!("| {name} | {label} |"));
            for &h in &steps {
                let c = &rep.main[d][h];
                md.push_str(&format!(" {:.2} / {:.2} |", c.skill(), c.correlation()));
            }
            md.push('\n');
        }
    }
    for (label, rep) in labels.iter().zip(reports) {
        let Some(st) = &rep.reconstruction else {
            continue;
        };
        md.push_str(&format!("| (η at the CG) | {label} |"));
        for &h in &steps {
            let c = &st.eta[h];
            md.push_str(&format!(" {:.2} / {:.2} |", c.skill(), c.correlation()));
        }
        md.push('\n');
        md.push_str(&format!("| (inside the zone) | {label} |"));
        let n = st.valid_steps.len().max(1) as f64;
        for &h in &steps {
            let share = if h == 0 {
                st.nowcast_inside as f64 / n
            } else {
                st.valid_steps.iter().filter(|&&v| v as usize >= h).count() as f64 / n
            };
            md.push_str(&format!(" {share:.2} |"));
        }
        md.push('\n');
    }
    md
}
