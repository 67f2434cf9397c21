//! `shipcast evaluate --operability`: the daemon's tick driven over voyages as
//! `evaluate --horizon` drives it (one tick per ship state, the voyage's true sea, no IPC), each
//! scored forecast's members turned into the operations' answers ([`shipcast_core::operability`]) and
//! scored against the voyage's own motion at each point ([`crate::eval::operability`]).

use std::path::Path;

use serde::Serialize;

use super::{HorizonOptions, RunConfig, ScoredTicks, sample};
use crate::eval::operability::OperationScores;
use shipcast_core::features::Outputs;
use shipcast_core::model::ModelError;
use shipcast_core::operability::{
    Differentiator, OperabilityConfig, Trajectories, Workspace, assess,
};
use shipcast_core::waves::WaveField;
use shipcast_daemon::tick::{self, FieldSample, Members, Model, TickInputs, TickState};
use shipcast_msg::{Forecast, ShipStateJson};

/// Scores over voyages.
#[derive(Debug, Clone, Serialize)]
pub struct OperabilityReport {
    pub members: usize,
    pub horizon: usize,
    pub dt: f64,
    pub frame: String,
    pub rollout_masks: String,
    pub warmup_s: f64,
    pub voyages: usize,
    pub operations: Vec<OperationScores>,
    /// The operations as evaluated (points, limits, sources).
    pub config: OperabilityConfig,
    pub seconds: f64,
}

/// The truth of one voyage: per operation and window start (sample), whether every limit
/// held over the window — the voyage's states as a one-member ensemble.
fn truth_quiet(
    config: &OperabilityConfig,
    states: &[ShipStateJson],
    diff: &Differentiator,
    ws: &mut Workspace,
) -> Vec<Vec<bool>> {
    let y: Vec<f64> = states
        .iter()
        .flat_map(|s| Outputs::CourseKeeping.label(s))
        .collect();
    let traj = Trajectories {
        members: 1,
        samples: states.len(),
        outputs: Outputs::CourseKeeping,
        y: &y,
    };
    assess(config, &traj, diff, ws)
        .into_iter()
        .map(|a| a.quiet.iter().map(|&q| q >= 1.0).collect())
        .collect()
}

/// Adds one voyage to `report` (ticked from its first ship state).
pub fn add_voyage(
    report: &mut OperabilityReport,
    model: &Model,
    opts: &HorizonOptions,
    states: &[ShipStateJson],
    field: &WaveField,
) -> Result<(), ModelError> {
    let started = std::time::Instant::now();
    let Some(first) = states.first() else {
        return Ok(());
    };
    let config = &report.config;
    let dt = model.dt();
    let h = opts.settings.horizon;
    let diff =
        Differentiator::for_window(config.derivative_window_s, dt).map_err(ModelError::Input)?;
    let mut ws = Workspace::default();
    let truth = truth_quiet(config, states, &diff, &mut ws);
    let windows: Vec<usize> = config
        .operations
        .values()
        .map(|op| ((op.window_s / dt).round() as usize).max(1))
        .collect();
    let mut quiet = opts.settings.clone();
    quiet.horizon = 0;
    let sea = FieldSample {
        t: first.t,
        field: field.clone(),
        zone: None,
    };
    // Per operation and window start: the first scored forecast (its sample) that gave the
    // window starting there the required probability; and the scored forecasts' reach.
    let mut announced: Vec<Vec<Option<usize>>> = vec![vec![None; states.len()]; windows.len()];
    let mut reach: Option<(usize, usize)> = None;
    let mut scored = ScoredTicks::new(first.t + opts.warmup_s, opts.score_every);
    let mut state = TickState::new(model, &opts.settings)?;
    let mut out = Box::<Forecast>::default();
    let mut members = Members::default();
    for (i, s) in states.iter().enumerate() {
        let score = scored.score(i, s.t, h, states.len());
        let ship = sample(s, model.meta.outputs);
        let inputs = TickInputs {
            t: s.t,
            ship: &ship,
            field: &sea,
            degraded: false,
            work: None,
        };
        let settings = if score { &opts.settings } else { &quiet };
        let want = score.then_some(&mut members);
        tick::step_with_members(&mut state, &inputs, model, settings, &mut out, want)?;
        if !score {
            continue;
        }
        let traj = Trajectories {
            members: members.members,
            samples: members.samples,
            outputs: model.meta.outputs,
            y: &members.y,
        };
        let answers = assess(config, &traj, &diff, &mut ws);
        for (((a, scores), (t, &w)), ann) in answers
            .iter()
            .zip(report.operations.iter_mut())
            .zip(truth.iter().zip(&windows))
            .zip(announced.iter_mut())
        {
            let n = a.quiet.len();
            for (s, &q) in a.quiet.iter().enumerate() {
                if q >= a.probability_required
                    && let Some(slot) = ann.get_mut(i + s)
                {
                    slot.get_or_insert(i);
                }
            }
            let far = i + n.saturating_sub(1);
            reach = Some(reach.map_or((i, far), |(a, b)| (a, b.max(far))));
            let truth_here: Vec<bool> = (0..n)
                .map(|s| t.get(i + s).copied().unwrap_or(false))
                .collect();
            let past = i.checked_sub(w).and_then(|j| t.get(j).copied());
            scores.add(&a.quiet, &truth_here, past, dt);
        }
    }
    if let Some(reach) = reach {
        for ((scores, t), ann) in report.operations.iter_mut().zip(&truth).zip(&announced) {
            scores.add_spells(t, ann, reach, dt);
        }
    }
    report.voyages += 1;
    report.seconds += started.elapsed().as_secs_f64();
    Ok(())
}

/// `shipcast evaluate --operability`: the report of `config`'s operations for the model in
/// `model_dir` on the voyages in `voyages`, written into `out` (operability.json,
/// operability.md, one precision–recall figure per operation); returns the Markdown.
pub fn evaluate_dir(
    model_dir: &Path,
    voyages: &Path,
    out: &Path,
    cfg: &RunConfig,
    config: OperabilityConfig,
) -> anyhow::Result<String> {
    use anyhow::Context;
    let (model, opts) = cfg.load(model_dir)?;
    config
        .check(opts.settings.horizon as f64 * model.dt())
        .map_err(|e| anyhow::anyhow!("operations: {e}"))?;
    let data = crate::train::dataset::load_voyages(&[voyages])?;
    let mut report = OperabilityReport {
        members: opts.settings.members,
        horizon: opts.settings.horizon,
        dt: model.dt(),
        frame: opts.settings.frame.as_str().into(),
        rollout_masks: opts.settings.rollout_masks.as_str().into(),
        warmup_s: opts.warmup_s,
        voyages: 0,
        operations: config
            .operations
            .iter()
            .map(|(name, op)| OperationScores::new(name, op.window_s, op.probability))
            .collect(),
        config,
        seconds: 0.0,
    };
    for v in &data {
        add_voyage(&mut report, &model, &opts, &v.states, &v.field)?;
        tracing::info!(voyage = %v.name, seconds = report.seconds, "voyage scored");
    }
    std::fs::create_dir_all(out).with_context(|| out.display().to_string())?;
    let md = markdown(&report);
    let write = |name: &str, text: &str| {
        let p = out.join(name);
        std::fs::write(&p, text).with_context(|| p.display().to_string())
    };
    write(
        "operability.json",
        &serde_json::to_string_pretty(&report).expect("report serialises"),
    )?;
    write("operability.md", &md)?;
    for s in &report.operations {
        write(&format!("{}.svg", s.name), &curve(s))?;
    }
    Ok(md)
}

fn pct(v: Option<f64>) -> String {
    v.map_or_else(|| "–".into(), |v| format!("{:.0} %", 100.0 * v))
}

/// "mean s, median s" over `n` cases, or a dash for none.
fn secs(n: u64, mean: f64, median: f64) -> String {
    if n == 0 {
        "–".into()
    } else {
        format!("{mean:.1} s, {median:.1} s")
    }
}

/// The Markdown summary: per operation, at its required probability.
pub fn markdown(r: &OperabilityReport) -> String {
    let mut md = format!(
        "{} voyages, N = {}, H = {} ({:.0} s), frame {}, rollout masks {}, first {:.0} s of each voyage not scored.\n\n\
         | operation | window | required | forecasts | really quiet | precision | recall | go now: precision / recall | reactive go now: precision / recall | next window: found, really quiet, mean lead | quiet spells: announced (at their start) / real | announced ahead: mean, median | lead time gained vs. waiting: mean, median | starts earlier than waiting: mean |\n\
         | --- | ---: | ---: | ---: | ---: | ---: | ---: | --- | --- | --- | ---: | --- | --- | ---: |\n",
        r.voyages,
        r.members,
        r.horizon,
        r.horizon as f64 * r.dt,
        r.frame,
        r.rollout_masks,
        r.warmup_s
    );
    for s in &r.operations {
        let (w, g) = s.at_required();
        md.push_str(&format!(
            "| {} | {:.0} s | {:.2} | {} | {:.0} % | {} | {} | {} / {} | {} / {} | {}, {}, {:.1} s | {} ({}) / {} | {} | {} | {} |\n",
            s.name,
            s.window_s,
            s.probability_required,
            s.forecasts,
            100.0 * s.quiet_share,
            pct(w.precision()),
            pct(w.recall()),
            pct(g.precision()),
            pct(g.recall()),
            pct(s.reactive_go_now.precision()),
            pct(s.reactive_go_now.recall()),
            s.next_windows,
            s.next_windows_quiet,
            s.next_window_mean_lead_s,
            s.spells_announced,
            s.spells_announced_at_start,
            s.spells,
            secs(s.spells_announced, s.announce_lead_mean_s, s.announce_lead_median_s),
            secs(s.spells_announced, s.gain_mean_s, s.gain_median_s),
            if s.spells_announced == 0 {
                "–".to_string()
            } else {
                format!("{:.1} s", s.start_gain_mean_s)
            },
        ));
    }
    md
}

/// Precision and recall of the window predictions against the probability threshold.
fn curve(s: &OperationScores) -> String {
    use shipcast_core::plot::{Panel, Series, panels};
    let x = &s.thresholds;
    let p: Vec<f64> = s
        .windows
        .iter()
        .map(|c| c.precision().unwrap_or(f64::NAN))
        .collect();
    let r: Vec<f64> = s
        .windows
        .iter()
        .map(|c| c.recall().unwrap_or(f64::NAN))
        .collect();
    panels(
        &format!(
            "{}: quiet windows of {:.0} s, precision and recall against the probability threshold",
            s.name, s.window_s
        ),
        "threshold: predicted probability that every limit holds over the window",
        &[Panel {
            ylabel: "share",
            series: vec![
                Series {
                    label: "precision",
                    x,
                    y: &p,
                    color: "#1f77b4",
                },
                Series {
                    label: "recall",
                    x,
                    y: &r,
                    color: "#d62728",
                },
            ],
        }],
    )
}

/// `shipcast bench tick`'s operability line: the operability step ([`OperabilityStep::run`],
/// the default operations) after each of `ticks` closed-loop ticks (after 3 untimed ones) of
/// the synthetic 3×250 model of [`crate::bench`] with `members` and `horizon`, both timed.
#[derive(Debug, Clone, Serialize)]
pub struct OperabilityBench {
    pub members: usize,
    pub horizon: usize,
    pub operations: usize,
    pub ticks: usize,
    /// The operability step alone (ms).
    pub p50_ms: f64,
    pub p99_ms: f64,
    /// Its p99 as a share of the 0.5 s tick (the target: ≤ 5 %).
    pub budget_share: f64,
    /// The forecast tick it follows (`step_with_members`, p50 ms) and the step's share of it.
    pub tick_p50_ms: f64,
    pub tick_share: f64,
}

/// Times the operability step at `members` and `horizon` over `ticks` ticks.
pub fn bench(members: usize, horizon: usize, ticks: usize) -> Result<OperabilityBench, ModelError> {
    use shipcast_core::operability::{ForecastHead, OperabilityStep};
    use std::time::Instant;
    let model = shipcast_daemon::tick::synthetic_model(27)?;
    let dt = model.dt();
    let sea = shipcast_core::waves::SeaConfig::new(
        shipcast_core::waves::Spectrum::Bretschneider { hs: 7.5, tp: 15.0 },
        135.0,
    );
    let field = FieldSample {
        t: 0.0,
        field: shipcast_core::waves::realise(&sea, 0.0, 7)
            .map_err(|e| ModelError::Input(e.to_string()))?,
        zone: None,
    };
    let settings = tick::TickSettings {
        members,
        horizon,
        seed: 0,
        monte_carlo: true,
        warmup_ticks: 0,
        ship_state_max_age: 1.0,
        wave_field_max_age: 0.0,
        frame: tick::HorizonFrame::ClosedLoop,
        rollout_masks: shipcast_core::model::ensemble::RolloutMasks::Held,
        verification: shipcast_daemon::verify::VerifySettings::off(),
    };
    let config = OperabilityConfig::defaults();
    let operations = config.operations.len();
    let mut step =
        OperabilityStep::new(config, dt).map_err(|e| ModelError::Input(e.to_string()))?;
    let mut state = TickState::new(&model, &settings)?;
    let mut forecast = Box::<Forecast>::default();
    let mut answers = Box::<shipcast_msg::Operability>::default();
    let mut m = Members::default();
    let (mut ops, mut ticked) = (Vec::with_capacity(ticks), Vec::with_capacity(ticks));
    for i in 0..ticks + 3 {
        let t = i as f64 * dt;
        let ship = shipcast_daemon::tick::ShipSample {
            t,
            pose: model.meta.estimated_frame.pose_at(t),
            y: None,
        };
        let inputs = TickInputs {
            t,
            ship: &ship,
            field: &field,
            degraded: false,
            work: None,
        };
        let t0 = Instant::now();
        tick::step_with_members(
            &mut state,
            &inputs,
            &model,
            &settings,
            &mut forecast,
            Some(&mut m),
        )?;
        let t1 = Instant::now();
        let traj = Trajectories {
            members: m.members,
            samples: m.samples,
            outputs: model.meta.outputs,
            y: &m.y,
        };
        step.run(&traj, &ForecastHead::from(&*forecast), &mut answers);
        if i >= 3 {
            ticked.push((t1 - t0).as_secs_f64());
            ops.push(t1.elapsed().as_secs_f64());
        }
    }
    let q = |v: &[f64], p: f64| crate::eval::metrics::quantile(v, p);
    Ok(OperabilityBench {
        members,
        horizon,
        operations,
        ticks,
        p50_ms: q(&ops, 0.5) * 1e3,
        p99_ms: q(&ops, 0.99) * 1e3,
        budget_share: q(&ops, 0.99) / 0.5,
        tick_p50_ms: q(&ticked, 0.5) * 1e3,
        tick_share: q(&ops, 0.5) / q(&ticked, 0.5),
    })
}
