//! What the crew's page shows, tick by tick (pure; `crew` serves it): one light per operation
//! (go, caution, no-go) with its probability, its reason and the next quiet window; heave,
//! roll and pitch over the last minute as measured and the next as forecast with the ± 2σ
//! band; how well the forecast has been doing (the live verification) and every quality flag
//! in words.
//!
//! [`CrewView`] is fed the daemon's messages in the order they are published (ship states as
//! accepted; at each tick its forecast, its operability answers, its status) and turns each
//! tick's status into one [`CrewTick`], the page's whole picture of that tick (a page that
//! connects late, or misses a tick, needs nothing else). The lights are decided here, not in
//! the page, so a test reads the same decision the crew sees.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use super::display::{self, BandDofJson, BandJson, BandPointJson};
use shipcast_core::operability::vertical_displacement;
use shipcast_msg::{
    ForecastJson, OperabilityJson, OperationJson, ShipStateJson, StatusJson, quality,
};

/// `[crew]`: the crew's page (`docs/crew.md`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CrewSettings {
    /// Serve the page. Default false (`shipcast demo` turns it on).
    pub enabled: bool,
    /// Address to listen on. Default "127.0.0.1" (this machine only): the page is read-only
    /// but unauthenticated; on the ship's network put it behind a TLS proxy that checks who
    /// asks (`docs/crew.md`).
    pub host: String,
    /// TCP port; 0 picks a free one (logged). Default 8780.
    pub port: u16,
    /// Seconds of measured motion before now in the charts (1..=300). Default 60.
    pub past_s: f64,
    /// Seconds of forecast after now in the charts (1..=600; at most the horizon is shown).
    /// Default 60.
    pub ahead_s: f64,
    /// A go whose probability of staying within every limit is less than this above the
    /// required one shows amber, caution (0..=0.5). Default 0.03.
    pub caution_margin: f64,
}

impl Default for CrewSettings {
    fn default() -> Self {
        Self {
            enabled: false,
            host: "127.0.0.1".to_owned(),
            port: 8780,
            past_s: 60.0,
            ahead_s: 60.0,
            caution_margin: 0.03,
        }
    }
}

impl CrewSettings {
    /// The checks of `[crew]`; the error names the key.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        if self.host.trim().is_empty() {
            return Err(("crew.host", "must name an address".to_owned()));
        }
        let within = |key: &'static str, v: f64, lo: f64, hi: f64, unit: &str| {
            if (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err((key, format!("{v} {unit}: must be from {lo} to {hi}")))
            }
        };
        within("crew.past_s", self.past_s, 1.0, 300.0, "s")?;
        within("crew.ahead_s", self.ahead_s, 1.0, 600.0, "s")?;
        within("crew.caution_margin", self.caution_margin, 0.0, 0.5, "")
    }
}

/// An operation's light.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Light {
    /// Every limit holds over the window from now with the required probability, with room
    /// to spare, and the forecast is trusted.
    Go,
    /// A go, but close to the required probability or on a forecast that says it is not to
    /// be trusted now (warming up, stale inputs, outside its training conditions, wrong
    /// lately).
    Caution,
    /// Some limit is likely to be exceeded within the window from now.
    NoGo,
}

/// The flags under which a go is shown as caution: the forecast itself says it is not to be
/// relied on now.
pub const UNTRUSTED: u32 = quality::WARMING_UP
    | quality::STALE_SHIP_STATE
    | quality::STALE_WAVE_FIELD
    | quality::OUTSIDE_ENVELOPE
    | quality::LIVE_SKILL_LOW;

/// A quality flag as the page shows it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlagJson {
    pub name: String,
    pub words: String,
}

/// Every flag the daemon can set, in words (the page's legend).
pub fn legend() -> Vec<FlagJson> {
    flags(u32::MAX)
}

/// The flags set in `bits`, in words.
fn flags(bits: u32) -> Vec<FlagJson> {
    quality::NAMES
        .iter()
        .zip(quality::WORDS.iter())
        .filter(|((b, _), _)| bits & b != 0)
        .map(|((_, name), (_, words))| FlagJson {
            name: (*name).to_owned(),
            words: (*words).to_owned(),
        })
        .collect()
}

/// The next quiet window, relative to the tick.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuietJson {
    /// Seconds until it starts (0: now).
    pub in_s: f64,
    /// Seconds it lasts (within the horizon: at least the operation's window).
    pub lasts_s: f64,
    /// The probability that every limit holds over all of it.
    pub probability: f64,
}

/// One operation's tile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TileJson {
    pub name: String,
    pub point: String,
    pub light: Light,
    /// The colours the light is drawn in: `cap437` (the helideck's blue / amber / red, CAP 437)
    /// or `traffic` (green / amber / red).
    pub palette: String,
    /// The probability that every limit holds over the window from now.
    pub probability: f64,
    pub required: f64,
    pub window_s: f64,
    /// Why the light is what it is, in words.
    pub reason: String,
    /// Absent: no quiet window within the horizon.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub next_quiet: Option<QuietJson>,
    /// The limits, as configured ("heave amplitude 2 m").
    pub limits: Vec<String>,
}

/// The live verification as the page shows it, per DoF of the charts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkillJson {
    /// Seconds of data the scores cover.
    pub window_s: f64,
    /// Forecasts scored so far.
    pub scored: u64,
    /// The leads shown (s).
    pub leads_s: Vec<f64>,
    pub dofs: Vec<DofSkillJson>,
}

/// One DoF's live scores at [`SkillJson::leads_s`] (absent: not scored yet).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DofSkillJson {
    pub name: String,
    /// 1 − MSE / variance: 1 perfect, 0 no better than the mean.
    pub skill: Vec<Option<f64>>,
    /// The fraction of the truth inside ± 2σ (≈ 0.95 when the band is honest).
    pub within_2sigma: Vec<Option<f64>>,
}

/// The page's whole picture of one tick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrewTick {
    /// The tick's status `seq` and data time (s).
    pub seq: u64,
    pub t: f64,
    /// The forecast shown: its `seq`, and how old it is at this tick (s; more than a tick:
    /// the daemon withheld or could not make the newer ones).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forecast_seq: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forecast_age_s: Option<f64>,
    /// When the forecast was published (Unix ms, the daemon's clock): the page measures how
    /// long it took to show it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub published_unix_ms: Option<f64>,
    /// Ensemble members and horizon (s) of the forecast.
    pub members: u32,
    pub horizon_s: f64,
    /// Heave (m), roll and pitch (deg) at the ship's reference point: the past as measured,
    /// now and ahead as forecast (absent before the first forecast).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<BandJson>,
    /// Heave at each operation's point (its vertical displacement, m, roll and pitch
    /// included), on `motion`'s lead axis: measured before now, the answers' forecast mean
    /// ± 2σ from now (`name` is the point's).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub points: Vec<BandDofJson>,
    pub operations: Vec<TileJson>,
    /// The flags of the forecast shown, in words.
    pub flags: Vec<FlagJson>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub skill: Option<SkillJson>,
    /// What lies outside the model's training conditions, in words (empty: nothing, or not
    /// checked).
    pub outside: Vec<String>,
}

/// Leads the skill row shows (s).
const SKILL_LEADS_S: [f64; 4] = [0.0, 10.0, 30.0, 60.0];
/// The DoFs of the charts and the skill row.
const SHOWN: [&str; 3] = ["heave", "roll", "pitch"];

/// The page's state between ticks: the recent motion and the latest forecast and answers.
#[derive(Debug, Clone)]
pub struct CrewView {
    settings: CrewSettings,
    past: VecDeque<(f64, [f64; 3])>,
    forecast: Option<(ForecastJson, f64)>,
    operability: Option<OperabilityJson>,
}

impl CrewView {
    pub fn new(settings: CrewSettings) -> Self {
        Self {
            settings,
            past: VecDeque::new(),
            forecast: None,
            operability: None,
        }
    }

    /// A ship state as accepted: its heave, roll and pitch for the charts. A state well before
    /// the latest (a new time line) starts the history afresh.
    pub fn ship_state(&mut self, m: &ShipStateJson) {
        if self.past.back().is_some_and(|p| m.t < p.0 - 1.0) {
            self.past.clear();
        }
        self.past.push_back((m.t, [m.z, m.roll, m.pitch]));
        let keep = self.settings.past_s + 1.0;
        while self.past.front().is_some_and(|p| p.0 < m.t - keep) {
            self.past.pop_front();
        }
    }

    /// A published forecast, and when it was published (Unix ms).
    pub fn forecast(&mut self, f: &ForecastJson, published_unix_ms: f64) {
        self.forecast = Some((f.clone(), published_unix_ms));
    }

    /// Published operability answers (those of the latest forecast).
    pub fn operability(&mut self, o: &OperabilityJson) {
        self.operability = Some(o.clone());
    }

    /// The tick that `status` closes, as the page shows it.
    pub fn tick(&self, status: &StatusJson) -> CrewTick {
        let f = self.forecast.as_ref().map(|(f, _)| f);
        let bits = f.map_or(0, |f| quality::from_known_names(&f.quality));
        // Answers are shown only with the forecast they were made from.
        let answers = self
            .operability
            .as_ref()
            .filter(|o| f.is_some_and(|f| f.seq == o.seq && f.t == o.t));
        let motion = f.map(|f| {
            display::band_over(f, &self.past, self.settings.past_s, self.settings.ahead_s)
        });
        let operations = answers.map_or_else(Vec::new, |o| {
            o.operations
                .iter()
                .map(|op| tile(op, o.t, bits, self.settings.caution_margin))
                .collect()
        });
        CrewTick {
            seq: status.seq,
            t: status.t,
            forecast_seq: f.map(|f| f.seq),
            forecast_age_s: f.map(|f| status.t - f.t),
            published_unix_ms: self.forecast.as_ref().map(|(_, ms)| *ms),
            members: f.map_or(status.members, |f| f.members),
            horizon_s: f.map_or(0.0, |f| f64::from(f.horizon) * f.dt),
            points: match (f, answers, &motion) {
                (Some(f), Some(o), Some(m)) => point_heave(f, o, &m.lead_s, &self.past),
                _ => Vec::new(),
            },
            motion,
            operations,
            flags: flags(bits),
            skill: skill(status, f.map_or(0.5, |f| f.dt)),
            outside: outside(status),
        }
    }
}

/// Heave at each distinct point of the answers `o` to forecast `f`, on the motion's lead axis
/// `lead_s` ([`display::band_over`]'s): the measured states' vertical displacement at the point
/// before now ([`vertical_displacement`]), the answers' mean ± 2σ from now.
fn point_heave(
    f: &ForecastJson,
    o: &OperabilityJson,
    lead_s: &[f64],
    past: &VecDeque<(f64, [f64; 3])>,
) -> Vec<BandDofJson> {
    let n_past = lead_s.iter().filter(|&&l| l < 0.0).count();
    let mut out: Vec<BandDofJson> = Vec::new();
    for op in &o.operations {
        if out.iter().any(|p| p.name == op.point) {
            continue;
        }
        let Some(m) = op
            .motion
            .iter()
            .find(|m| m.quantity == "vertical_displacement")
        else {
            continue;
        };
        let mut points = vec![BandPointJson::default(); lead_s.len()];
        for &(t, [z, roll, pitch]) in past {
            let i = ((t - f.t) / f.dt).round() + n_past as f64;
            if (0.0..=n_past as f64).contains(&i) {
                points[i as usize].realised =
                    Some(vertical_displacement(z, roll, pitch, op.offset));
            }
        }
        for (j, p) in points[n_past..].iter_mut().enumerate() {
            if let (Some(&mean), Some(&std)) = (m.mean.get(j), m.std.get(j)) {
                p.mean = Some(mean);
                p.lower = Some(mean - 2.0 * std);
                p.upper = Some(mean + 2.0 * std);
            }
        }
        out.push(BandDofJson {
            name: op.point.clone(),
            unit: m.unit.clone(),
            points,
        });
    }
    out
}

/// The light of operation `op` (answers issued at `t`) under forecast flags `bits`, with its
/// reason.
pub fn light(op: &OperationJson, bits: u32, caution_margin: f64) -> (Light, String) {
    let p = format!(
        "p {:.2} (needed {:.2})",
        op.quiet_now, op.probability_required
    );
    if !op.go_now {
        let why = worst_limit(op).map_or_else(
            || format!("the limits may not hold over the next {:.0} s", op.window_s),
            |(limit, prob, lead)| {
                format!(
                    "{limit} at the {}: exceeded with p {prob:.2} at +{lead:.0} s",
                    words(&op.point)
                )
            },
        );
        return (
            Light::NoGo,
            format!("{why}; {p} of staying within every limit"),
        );
    }
    if bits & UNTRUSTED != 0 {
        let named: Vec<&str> = quality::WORDS
            .iter()
            .filter(|(b, _)| bits & UNTRUSTED & b != 0)
            .map(|(_, w)| w.split(':').next().unwrap_or(w))
            .collect();
        return (
            Light::Caution,
            format!("within limits, {p}, but: {}", named.join("; ")),
        );
    }
    if op.quiet_now < op.probability_required + caution_margin {
        return (
            Light::Caution,
            format!(
                "close to the limits: {p} over the next {:.0} s",
                op.window_s
            ),
        );
    }
    (
        Light::Go,
        format!("every limit holds over the next {:.0} s: {p}", op.window_s),
    )
}

/// The limit most likely exceeded within the window from now: its words, the probability and
/// the lead (s) at which it is highest.
fn worst_limit(op: &OperationJson) -> Option<(String, f64, f64)> {
    let dt = if op.window > 0 {
        op.window_s / f64::from(op.window)
    } else {
        0.0
    };
    op.limits
        .iter()
        .filter_map(|l| {
            // Amplitude: per sample, the window from now is samples 0..=window; RMS: per window
            // start, the window from now is the first.
            let span = if l.measure == "rms" {
                1
            } else {
                op.window as usize + 1
            };
            let (i, p) = l
                .exceed
                .iter()
                .take(span)
                .copied()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(&b.1))?;
            Some((limit_words(l), p, i as f64 * dt))
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
}

/// "roll amplitude 3 deg".
fn limit_words(l: &shipcast_msg::LimitJson) -> String {
    format!(
        "{} {} {} {}",
        words(&l.quantity),
        l.measure,
        trim(l.value),
        l.unit
    )
}

/// A number as a person writes it: 2, 0.15, 12.5.
fn trim(v: f64) -> String {
    let s = format!("{v:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_owned()
}

/// `vertical_displacement` → "vertical displacement".
fn words(name: &str) -> String {
    name.replace('_', " ")
}

fn tile(op: &OperationJson, t: f64, bits: u32, caution_margin: f64) -> TileJson {
    let (light, reason) = light(op, bits, caution_margin);
    TileJson {
        name: op.name.clone(),
        point: op.point.clone(),
        light,
        palette: if op.point.contains("helideck") || op.name.contains("helicopter") {
            "cap437"
        } else {
            "traffic"
        }
        .to_owned(),
        probability: op.quiet_now,
        required: op.probability_required,
        window_s: op.window_s,
        reason,
        next_quiet: op.next_window.as_ref().map(|w| QuietJson {
            in_s: (w.start - t).max(0.0),
            lasts_s: w.end - w.start,
            probability: w.probability,
        }),
        limits: op.limits.iter().map(limit_words).collect(),
    }
}

/// The live verification at the shown DoFs and leads (absent: verification off).
/// Lead index `i` of the status's series is at `i · dt`, `dt` the forecast's sample period.
fn skill(status: &StatusJson, dt: f64) -> Option<SkillJson> {
    let v = status.verification.as_ref()?;
    let leads_s: Vec<f64> = SKILL_LEADS_S
        .iter()
        .copied()
        .filter(|l| ((l / dt).round() as u32) < v.leads)
        .collect();
    let at = |series: &[f32], lead: f64| {
        let i = (lead / dt).round() as usize;
        (i < v.scored_leads as usize)
            .then(|| series.get(i).map(|&x| f64::from(x)))
            .flatten()
            .filter(|x| x.is_finite())
    };
    let dofs = SHOWN
        .iter()
        .filter_map(|name| v.dofs.iter().find(|d| d.name == *name))
        .map(|d| DofSkillJson {
            name: d.name.clone(),
            skill: leads_s.iter().map(|&l| at(&d.skill, l)).collect(),
            within_2sigma: leads_s.iter().map(|&l| at(&d.within_2sigma, l)).collect(),
        })
        .collect();
    Some(SkillJson {
        window_s: v.window_s,
        scored: v.scored,
        leads_s,
        dofs,
    })
}

/// The quantities outside the training envelope, in words with their value.
fn outside(status: &StatusJson) -> Vec<String> {
    let Some(e) = &status.envelope else {
        return Vec::new();
    };
    e.outside
        .iter()
        .map(|name| {
            let q = e.quantities.iter().find(|q| &q.name == name);
            match q.and_then(|q| Some((q.value?, q.outside_by?, &q.unit))) {
                Some((value, by, unit)) => format!(
                    "{} {} {unit}, {} {unit} beyond the training conditions",
                    words(name),
                    trim(value),
                    trim(by)
                ),
                None => format!("{} beyond the training conditions", words(name)),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests;
