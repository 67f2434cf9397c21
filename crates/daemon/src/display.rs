//! The terminal view of a forecast stream (what `shipcast demo` shows): for heave, roll and
//! pitch a chart of the last 30 s of realised motion and the next 60 s of forecast mean with
//! its ± 2σ band, the running skill of the forecasts against the motion that followed, and a
//! go/no-go line per operation with its next quiet window ([`go_no_go`]).
//!
//! Pure: [`Skill`] is fed forecasts and ship states and scores them; [`render`] turns the
//! latest forecast, the recent motion and the skill into text. No I/O here.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use shipcast_msg::{Forecast, MAX_OPERATIONS, Operability, ShipState, dof_names, name_of, quality};

/// The DoFs shown: (forecast index, label, display unit, scale from SI).
const SHOWN: [(usize, &str, &str, f64); 3] = [
    (2, "heave", "m", 1.0),
    (3, "roll", "deg", 180.0 / std::f64::consts::PI),
    (4, "pitch", "deg", 180.0 / std::f64::consts::PI),
];

/// Lead times scored (s): the nowcast and three forecast leads.
pub const LEADS_S: [f64; 4] = [0.0, 10.0, 30.0, 60.0];

/// Seconds of realised motion before "now" in the charts.
const PAST_S: f64 = 30.0;
/// Seconds of forecast in the charts.
const AHEAD_S: f64 = 60.0;
/// Chart size: one column per second, this many rows.
const ROWS: usize = 7;

/// The realised value of shown DoF `k` in a ship state (SI).
fn realised(s: &ShipState, k: usize) -> f64 {
    match SHOWN[k].0 {
        2 => s.z,
        3 => s.roll,
        _ => s.pitch,
    }
}

/// Forecast errors against the motion that followed, over a rolling window of data time.
#[derive(Debug, Clone)]
pub struct Skill {
    window_s: f64,
    /// Forecasts waiting for their truth: (target time, shown DoF, lead index, mean, std).
    pending: VecDeque<(f64, usize, usize, f64, f64)>,
    /// Scored: (target time, shown DoF, lead index, error, inside ± 2σ).
    scored: VecDeque<(f64, usize, usize, f64, bool)>,
    /// Realised values in the window, per shown DoF (for the variance).
    truth: VecDeque<(f64, [f64; 3])>,
}

/// The skill of one DoF at one lead over the window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeadSkill {
    /// Number of scored forecasts.
    pub n: usize,
    /// RMS error (SI).
    pub rms: f64,
    /// 1 − MSE / variance of the realised motion in the window (1 perfect, 0 = its mean).
    pub skill: f64,
    /// Fraction of realised values inside the forecast's ± 2σ.
    pub coverage: f64,
}

impl Skill {
    /// Scores over the last `window_s` seconds of data time.
    pub fn new(window_s: f64) -> Self {
        Self {
            window_s,
            pending: VecDeque::new(),
            scored: VecDeque::new(),
            truth: VecDeque::new(),
        }
    }

    /// Remembers the forecast's values at the scored leads (those within its horizon).
    pub fn add_forecast(&mut self, f: &Forecast) {
        for (l, lead) in LEADS_S.iter().enumerate() {
            let h = (lead / f.dt).round() as usize;
            if h > f.horizon as usize {
                continue;
            }
            for (k, &(d, ..)) in SHOWN.iter().enumerate() {
                let (m, s) = if h == 0 {
                    (f.nowcast_mean[d], f.nowcast_std[d])
                } else {
                    (f.mean[d][h - 1], f.std[d][h - 1])
                };
                let t = f.t + h as f64 * f.dt;
                // The truth may be in already (the nowcast's ship state arrives before it).
                match self.truth.iter().rev().find(|x| (x.0 - t).abs() < 1e-6) {
                    Some(&(_, values)) => {
                        let e = m - values[k];
                        self.scored.push_back((t, k, l, e, e.abs() <= 2.0 * s));
                    }
                    None => self.pending.push_back((t, k, l, m, s)),
                }
            }
        }
    }

    /// Scores every pending forecast for the state's time and drops what left the window.
    pub fn add_state(&mut self, s: &ShipState) {
        let values = [realised(s, 0), realised(s, 1), realised(s, 2)];
        self.truth.push_back((s.t, values));
        let mut keep = VecDeque::with_capacity(self.pending.len());
        for p @ (t, k, l, m, sd) in self.pending.drain(..) {
            if (t - s.t).abs() < 1e-6 {
                let e = m - values[k];
                self.scored.push_back((t, k, l, e, e.abs() <= 2.0 * sd));
            } else if t > s.t {
                keep.push_back(p);
            }
        }
        self.pending = keep;
        let oldest = s.t - self.window_s;
        while self.truth.front().is_some_and(|x| x.0 < oldest) {
            self.truth.pop_front();
        }
        while self.scored.front().is_some_and(|x| x.0 < oldest) {
            self.scored.pop_front();
        }
    }

    /// The skill of shown DoF `k` at lead index `l`, `None` before anything was scored.
    pub fn at(&self, k: usize, l: usize) -> Option<LeadSkill> {
        let errs: Vec<(f64, bool)> = self
            .scored
            .iter()
            .filter(|x| x.1 == k && x.2 == l)
            .map(|x| (x.3, x.4))
            .collect();
        if errs.is_empty() {
            return None;
        }
        let n = errs.len();
        let mse = errs.iter().map(|e| e.0 * e.0).sum::<f64>() / n as f64;
        let tv: Vec<f64> = self.truth.iter().map(|x| x.1[k]).collect();
        let mean = tv.iter().sum::<f64>() / tv.len().max(1) as f64;
        let var = tv.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / tv.len().max(1) as f64;
        Some(LeadSkill {
            n,
            rms: mse.sqrt(),
            skill: if var > 0.0 { 1.0 - mse / var } else { f64::NAN },
            coverage: errs.iter().filter(|e| e.1).count() as f64 / n as f64,
        })
    }

    /// Window length (s).
    pub fn window_s(&self) -> f64 {
        self.window_s
    }
}

/// Draws one DoF: realised motion (`•`) for the last 30 s, then the forecast mean (`━`) and
/// its ± 2σ band (`░`) for the next 60 s, one column per second, `ROWS` rows, value axis
/// labelled at the top and bottom.
fn chart(k: usize, f: &Forecast, past: &[(f64, f64)]) -> Vec<String> {
    let (d, label, unit, scale) = SHOWN[k];
    let cols_past = PAST_S as usize;
    let cols = cols_past + AHEAD_S as usize + 1;
    // Column c is data time f.t + (c − cols_past) seconds.
    let mut band: Vec<Option<(f64, f64, f64)>> = vec![None; cols];
    let mut real: Vec<Option<f64>> = vec![None; cols];
    for &(t, v) in past {
        let c = (t - f.t).round() as i64 + cols_past as i64;
        if (0..=cols_past as i64).contains(&c) {
            real[c as usize] = Some(v * scale);
        }
    }
    band[cols_past] = Some((
        f.nowcast_mean[d] * scale,
        (f.nowcast_mean[d] - 2.0 * f.nowcast_std[d]) * scale,
        (f.nowcast_mean[d] + 2.0 * f.nowcast_std[d]) * scale,
    ));
    for (c, slot) in band.iter_mut().enumerate().skip(cols_past + 1) {
        let h = ((c - cols_past) as f64 / f.dt).round() as usize;
        if h == 0 || h > f.horizon as usize {
            continue;
        }
        let (m, s) = (f.mean[d][h - 1], f.std[d][h - 1]);
        *slot = Some((m * scale, (m - 2.0 * s) * scale, (m + 2.0 * s) * scale));
    }
    let values = band
        .iter()
        .flatten()
        .flat_map(|b| [b.1, b.2])
        .chain(real.iter().flatten().copied())
        .filter(|v| v.is_finite());
    let (mut lo, mut hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !(lo.is_finite() && hi.is_finite()) {
        (lo, hi) = (-1.0, 1.0);
    }
    if hi - lo < 1e-9 {
        (lo, hi) = (lo - 0.5, hi + 0.5);
    }
    let row = |v: f64| -> usize {
        let r = ((hi - v) / (hi - lo) * (ROWS - 1) as f64).round();
        r.clamp(0.0, (ROWS - 1) as f64) as usize
    };
    let mut grid = vec![vec![' '; cols]; ROWS];
    for (c, b) in band.iter().enumerate() {
        if let Some((m, a, z)) = b {
            for cell in grid.iter_mut().take(row(*a) + 1).skip(row(*z)) {
                cell[c] = '░';
            }
            grid[row(*m)][c] = '━';
        }
        if let Some(v) = real[c] {
            grid[row(v)][c] = '•';
        }
    }
    for g in grid.iter_mut() {
        g[cols_past] = if g[cols_past] == ' ' {
            '│'
        } else {
            g[cols_past]
        };
    }
    let name = dof_names(f.outputs)[d];
    debug_assert_eq!(name, label);
    let mut out = Vec::with_capacity(ROWS + 1);
    for (r, g) in grid.iter().enumerate() {
        let axis = match r {
            0 => format!("{hi:>+8.2}"),
            r if r == ROWS - 1 => format!("{lo:>+8.2}"),
            r if r == ROWS / 2 => format!("{:>8}", format!("{label} {unit}")),
            _ => " ".repeat(8),
        };
        out.push(format!("{axis} {}", g.iter().collect::<String>()));
    }
    out.push(format!(
        "{} -{PAST_S:.0} s{}now{}+{AHEAD_S:.0} s",
        " ".repeat(8),
        " ".repeat(cols_past.saturating_sub(6)),
        " ".repeat(cols - cols_past - 7),
    ));
    out
}

/// The whole view: header, three charts, the skill table.
pub fn render(
    f: &Forecast,
    past: &VecDeque<ShipState>,
    skill: &Skill,
    header: &str,
    footer: &str,
) -> String {
    let mut out = String::new();
    let q = quality::names(f.quality);
    let flags = if q.is_empty() {
        "good".to_owned()
    } else {
        q.join(", ")
    };
    out.push_str(&format!(
        "{header}\n t = {:.1} s   N = {}   H = {:.0} s   quality: {flags}{}\n\n",
        f.t,
        f.members,
        f.horizon as f64 * f.dt,
        if f.warmup_remaining > 0 {
            format!(
                " ({:.0} s of warm-up left)",
                f.warmup_remaining as f64 * f.dt
            )
        } else {
            String::new()
        }
    ));
    for k in 0..SHOWN.len() {
        let series: Vec<(f64, f64)> = past.iter().map(|s| (s.t, realised(s, k))).collect();
        for line in chart(k, f, &series) {
            out.push_str(&line);
            out.push('\n');
        }
    }
    out.push_str(&format!(
        "\n skill over the last {:.0} s (RMS error · 1 − MSE/var · inside ±2σ, {}):\n",
        skill.window_s(),
        if f.quality & quality::UNCALIBRATED_SIGMA == 0 {
            "σ calibrated by lead"
        } else {
            "σ uncalibrated: raw MC dropout"
        }
    ));
    out.push_str(&format!("{:>14}", ""));
    for lead in LEADS_S {
        out.push_str(&format!("{:>22}", format!("+{lead:.0} s")));
    }
    out.push('\n');
    for (k, &(_, label, unit, scale)) in SHOWN.iter().enumerate() {
        out.push_str(&format!("{:>14}", format!("{label} ({unit})")));
        for l in 0..LEADS_S.len() {
            let cell = match skill.at(k, l) {
                Some(s) => format!(
                    "{:.2} · {:+.2} · {:3.0} %",
                    s.rms * scale,
                    s.skill,
                    100.0 * s.coverage
                ),
                None => "–".to_owned(),
            };
            out.push_str(&format!("{cell:>28}"));
        }
        out.push('\n');
    }
    out.push_str(footer);
    out
}

/// The daemon's own verification from its status, in two lines: the running nowcast skill per
/// DoF and the share inside ±2σ at the shown leads (its window), and the envelope check (inside,
/// or which quantity is outside and how far); `dt` is the forecasts' step (s).
///
/// ```text
///  live nowcast skill: u 0.99 · v 0.98 · heave 1.00 · roll 0.97 · pitch 1.00 · yaw 0.99   ±2σ (600 s): +0 s 96 % · +10 s 95 % …
///  envelope: OUTSIDE  hs 4.49 m (2.99 beyond) · spreading 22.8 deg (22.8 beyond)
/// ```
pub fn verification_line(s: &shipcast_msg::Status, dt: f64) -> String {
    use shipcast_msg::ENVELOPE_QUANTITIES;
    let n = s.verify_leads as usize;
    if n == 0 {
        return " live verification off\n".to_owned();
    }
    let names = dof_names(s.outputs);
    let mut out = " live nowcast skill:".to_owned();
    for (d, name) in names.iter().enumerate() {
        let v = s.nowcast_skill[d];
        out.push_str(&if v.is_finite() {
            format!(" {name} {v:.2}")
        } else {
            format!(" {name} –")
        });
    }
    out.push_str(&format!("   ±2σ ({:.0} s):", s.verify_window_s));
    for lead in LEADS_S {
        let h = (lead / dt).round() as usize;
        if h >= n {
            continue;
        }
        // The least share over the DoFs at that lead.
        let least = (0..names.len())
            .map(|d| f64::from(s.verify_within_2sigma[d][h]))
            .filter(|v| v.is_finite())
            .fold(f64::INFINITY, f64::min);
        if least.is_finite() {
            out.push_str(&format!(" +{lead:.0} s {:.0} %", 100.0 * least));
        }
    }
    out.push_str("\n envelope: ");
    if s.envelope_known == 0 {
        out.push_str("the model has none");
    } else if s.envelope_outside == 0 {
        out.push_str("inside");
    } else {
        out.push_str("OUTSIDE ");
        let what: Vec<String> = ENVELOPE_QUANTITIES
            .iter()
            .enumerate()
            .filter(|(q, _)| s.envelope_outside & (1 << q) != 0)
            .map(|(q, (name, unit))| {
                format!(
                    "{name} {:.2} {unit} ({:.2} beyond)",
                    s.envelope_value[q], s.envelope_outside_by[q]
                )
            })
            .collect();
        out.push_str(&what.join(" · "));
    }
    out.push('\n');
    out
}

/// The skill as one line: RMS error per shown DoF at each lead.
pub fn skill_line(skill: &Skill) -> String {
    let mut out = format!("skill (RMS error, last {:.0} s):", skill.window_s());
    for (k, &(_, label, unit, scale)) in SHOWN.iter().enumerate() {
        out.push_str(&format!(" | {label}"));
        for (l, lead) in LEADS_S.iter().enumerate() {
            match skill.at(k, l) {
                Some(s) => out.push_str(&format!(" +{lead:.0}s {:.2}{unit}", s.rms * scale)),
                None => out.push_str(&format!(" +{lead:.0}s –")),
            }
        }
    }
    out
}

/// One line per operation of `o`: GO or NO-GO now with the probability that every limit holds
/// over its window starting now (against the required one), and the next quiet window relative
/// to `o.t` with its probability, or none within the horizon.
///
/// ```text
///  helicopter_landing @ helideck   NO-GO  p 0.62 < 0.95   next quiet +12.5 s … +60.0 s (p 0.97)
/// ```
pub fn go_no_go(o: &Operability) -> String {
    let mut out = String::new();
    let horizon = o.samples.saturating_sub(1) as f64 * o.dt;
    for s in &o.slots[..(o.operations as usize).min(MAX_OPERATIONS)] {
        let what = format!("{} @ {}", name_of(&s.name), name_of(&s.point));
        let (state, cmp) = if s.go_now != 0 {
            ("GO", "≥")
        } else {
            ("NO-GO", "<")
        };
        let next = if s.has_next != 0 {
            let lead = |t: f64| t - o.t;
            let start = match lead(s.next_start) {
                l if l < 0.5 * o.dt => "now".to_owned(),
                l => format!("+{l:.1} s"),
            };
            format!(
                "next quiet {start} … +{:.1} s (p {:.2})",
                lead(s.next_end),
                s.next_probability
            )
        } else {
            format!("no quiet {:.0} s within {horizon:.0} s", s.window_s)
        };
        out.push_str(&format!(
            " {what:<32} {state:<5}  p {:.2} {cmp} {:.2}   {next}\n",
            s.quiet_now, s.probability_required
        ));
    }
    out
}

/// The crew display's window as one message (`/forecast_band`, the live view only): for heave,
/// roll and pitch, on one axis of lead time from −30 s to the horizon, the realised motion
/// before now and the forecast mean with its ± 2σ band after it. Angles in degrees (a person
/// reads them).
///
/// Each DoF holds one point per lead (`points[i]` is at `lead_s[i]`), and a series with no
/// value at a lead is absent from that point, never `null`: the Foxglove-family viewers parse
/// no `["number", "null"]` type (`tests/schemas/`), and their Plot panel skips an absent value
/// while keeping the points aligned with the lead axis (`points[:].mean`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BandJson {
    /// Issue time of the forecast (s).
    pub t: f64,
    /// Lead time of each point (s; negative = the past).
    pub lead_s: Vec<f64>,
    pub dofs: Vec<BandDofJson>,
}

/// One DoF of a [`BandJson`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BandDofJson {
    pub name: String,
    pub unit: String,
    /// One per lead of [`BandJson::lead_s`].
    pub points: Vec<BandPointJson>,
}

/// One lead of a [`BandDofJson`]: the series that have a value there.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BandPointJson {
    /// Measured motion (the past, up to now).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub realised: Option<f64>,
    /// Ensemble mean (now and ahead).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean: Option<f64>,
    /// Mean − 2σ.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lower: Option<f64>,
    /// Mean + 2σ.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub upper: Option<f64>,
}

/// JSON Schema of [`BandJson`].
pub const BAND_SCHEMA: &str = include_str!("../schemas/forecast_band.schema.json");
/// Its schema name.
pub const BAND_SCHEMA_NAME: &str = "shipcast.ForecastBand.v2";
/// Its topic.
pub const BAND_TOPIC: &str = "/forecast_band";

/// Builds the band of forecast `f` with the realised motion `past` ((t, [heave, roll, pitch])
/// in SI, oldest first; only the last 30 s are used).
pub fn band(f: &shipcast_msg::ForecastJson, past: &VecDeque<(f64, [f64; 3])>) -> BandJson {
    band_over(f, past, PAST_S, f64::INFINITY)
}

/// [`band`] over `past_s` seconds of the realised motion before now and at most `ahead_s` of
/// the forecast after it (the crew page's minute either side, `crew_view`).
pub fn band_over(
    f: &shipcast_msg::ForecastJson,
    past: &VecDeque<(f64, [f64; 3])>,
    past_s: f64,
    ahead_s: f64,
) -> BandJson {
    let n_past = (past_s.max(0.0) / f.dt).round() as usize;
    let h = (f.horizon as usize).min((ahead_s.max(0.0) / f.dt).round().min(1e9) as usize);
    let lead_s: Vec<f64> = (0..=n_past + h)
        .map(|i| (i as f64 - n_past as f64) * f.dt)
        .collect();
    let dofs = SHOWN
        .iter()
        .enumerate()
        .map(|(k, &(d, label, unit, scale))| {
            let dof = &f.dofs[d];
            let mut realised = vec![None; lead_s.len()];
            for &(t, v) in past {
                let i = ((t - f.t) / f.dt).round() + n_past as f64;
                if (0.0..=n_past as f64).contains(&i) {
                    realised[i as usize] = Some(v[k] * scale);
                }
            }
            let at = |i: usize| -> Option<(f64, f64)> {
                match i.checked_sub(n_past)? {
                    0 => Some((dof.nowcast_mean, dof.nowcast_std)),
                    j => Some((*dof.mean.get(j - 1)?, *dof.std.get(j - 1)?)),
                }
            };
            let points = realised
                .into_iter()
                .enumerate()
                .map(|(i, realised)| {
                    let band = |sign: f64| at(i).map(|(m, s)| (m + sign * 2.0 * s) * scale);
                    BandPointJson {
                        realised,
                        mean: band(0.0),
                        lower: band(-1.0),
                        upper: band(1.0),
                    }
                })
                .collect();
            BandDofJson {
                name: label.to_owned(),
                unit: unit.to_owned(),
                points,
            }
        })
        .collect();
    BandJson {
        t: f.t,
        lead_s,
        dofs,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn forecast(t: f64, heave_now: f64, heave_step: f64, std: f64) -> Box<Forecast> {
        let mut f = Box::<Forecast>::default();
        f.t = t;
        f.dt = 0.5;
        f.horizon = 120;
        f.members = 4;
        f.nowcast_mean[2] = heave_now;
        f.nowcast_std[2] = std;
        for h in 0..120 {
            f.mean[2][h] = heave_now + heave_step * (h + 1) as f64;
            f.std[2][h] = std;
        }
        f
    }

    fn state(t: f64, z: f64) -> ShipState {
        ShipState {
            t,
            z,
            ..ShipState::default()
        }
    }

    #[test]
    fn the_band_puts_the_past_before_now_and_the_forecast_after() {
        let f = shipcast_msg::ForecastJson::from(&*forecast(100.0, 0.2, 0.01, 0.1));
        let past: VecDeque<(f64, [f64; 3])> = (0..80)
            .map(|i| (60.0 + i as f64 * 0.5, [0.3, 0.01, 0.0]))
            .collect();
        let b = band(&f, &past);
        assert_eq!(b.lead_s.len(), 60 + 1 + 120);
        assert_eq!(
            (b.lead_s[0], b.lead_s[60], b.lead_s[180]),
            (-30.0, 0.0, 60.0)
        );
        let heave = &b.dofs[0];
        assert_eq!(heave.name, "heave");
        // The past: realised only (t = 70 … 99.5 s; the state at 100 s is not in `past`).
        assert_eq!(heave.points.len(), b.lead_s.len());
        assert_eq!(heave.points[0].realised, Some(0.3));
        assert_eq!(heave.points[59].realised, Some(0.3));
        assert_eq!(heave.points[60].realised, None);
        assert_eq!(heave.points[59].mean, None);
        // Now and ahead: mean ± 2σ.
        assert_eq!(heave.points[60].mean, Some(0.2));
        assert!((heave.points[60].upper.unwrap() - 0.4).abs() < 1e-12);
        assert!((heave.points[180].mean.unwrap() - (0.2 + 1.2)).abs() < 1e-12);
        assert!((heave.points[180].lower.unwrap() - (1.4 - 0.2)).abs() < 1e-12);
        // Roll in degrees.
        assert!((b.dofs[1].points[0].realised.unwrap() - 0.01f64.to_degrees()).abs() < 1e-12);
        // A series without a value at a lead is absent there, never null.
        let text = serde_json::to_string(&b).unwrap();
        assert!(!text.contains("null"), "{text}");
        assert_eq!(
            serde_json::to_value(heave.points[0]).unwrap(),
            serde_json::json!({"realised": 0.3})
        );
        // The message matches its schema's required keys.
        let schema: serde_json::Value = serde_json::from_str(BAND_SCHEMA).unwrap();
        let v = serde_json::to_value(&b).unwrap();
        for key in schema["required"].as_array().unwrap() {
            assert!(v.get(key.as_str().unwrap()).is_some(), "{key}");
        }
    }

    #[test]
    fn skill_scores_each_lead_against_the_motion_that_followed() {
        let mut s = Skill::new(300.0);
        // Forecast at t = 0: heave 0 now, +0.01 m per step, σ 0.1 m.
        s.add_state(&state(0.0, 0.5)); // the state first, as over iceoryx2
        s.add_forecast(&forecast(0.0, 0.0, 0.01, 0.1)); // nowcast error −0.5, outside ±2σ
        assert_eq!(s.at(0, 0).unwrap().n, 1);
        assert!((s.at(0, 0).unwrap().rms - 0.5).abs() < 1e-12);
        assert_eq!(s.at(0, 0).unwrap().coverage, 0.0);
        assert!(s.at(0, 1).is_none(), "+10 s not due yet");
        for i in 1..=20 {
            s.add_state(&state(i as f64 * 0.5, 0.2));
        }
        // +10 s = step 20: mean 0.2, truth 0.2 → error 0, inside.
        let ten = s.at(0, 1).unwrap();
        assert_eq!(ten.n, 1);
        assert!(ten.rms < 1e-12, "{ten:?}");
        assert_eq!(ten.coverage, 1.0);
        // Roll and pitch are zero in both: error 0, variance 0 → skill undefined.
        assert!(s.at(1, 0).unwrap().skill.is_nan());
    }

    #[test]
    fn the_window_forgets_old_scores() {
        let mut s = Skill::new(10.0);
        s.add_forecast(&forecast(0.0, 1.0, 0.0, 0.1));
        s.add_state(&state(0.0, 0.0));
        assert!(s.at(0, 0).is_some());
        s.add_state(&state(20.0, 0.0));
        assert!(s.at(0, 0).is_none());
    }

    #[test]
    fn the_verification_line_says_the_skill_the_coverage_and_what_is_outside() {
        let mut s = shipcast_msg::Status::default();
        assert!(verification_line(&s, 0.5).contains("off"));
        s.verify_leads = 121;
        s.verify_window_s = 600.0;
        s.nowcast_skill = [0.99, 0.98, 1.0, 0.3, 1.0, 0.9];
        s.verify_within_2sigma[0][20] = 0.95;
        s.verify_within_2sigma[3][20] = 0.81;
        s.envelope_known = 1;
        s.envelope_outside = 1 << 2;
        s.envelope_value[2] = 4.49;
        s.envelope_outside_by[2] = 2.99;
        let line = verification_line(&s, 0.5);
        assert!(line.contains("roll 0.30"), "{line}");
        assert!(
            line.contains("+10 s 81 %"),
            "the least DoF at +10 s: {line}"
        );
        assert!(line.contains("OUTSIDE hs 4.49 m (2.99 beyond)"), "{line}");
        s.envelope_outside = 0;
        assert!(verification_line(&s, 0.5).contains("envelope: inside"));
    }

    #[test]
    fn the_view_shows_each_dof_its_band_and_the_skill() {
        let f = forecast(100.0, 0.0, 0.01, 0.1);
        let past: VecDeque<ShipState> =
            (0..60).map(|i| state(70.0 + i as f64 * 0.5, 0.3)).collect();
        let mut s = Skill::new(300.0);
        s.add_forecast(&f);
        s.add_state(&state(100.0, 0.1));
        let text = render(&f, &past, &s, "shipcast demo", "Ctrl-C stops");
        for want in [
            "heave m",
            "roll deg",
            "pitch deg",
            "━",
            "░",
            "•",
            "now",
            "+60 s",
        ] {
            assert!(text.contains(want), "{want:?} missing in\n{text}");
        }
        assert!(
            text.contains("0.10 ·"),
            "the heave nowcast RMS error:\n{text}"
        );
        assert!(text.ends_with("Ctrl-C stops"));
        assert_eq!(
            text.matches("now").count(),
            3,
            "one time axis per chart:\n{text}"
        );
        let line = skill_line(&s);
        assert!(line.contains("heave +0s 0.10m"), "{line}");
    }

    #[test]
    fn go_no_go_says_the_state_and_the_next_window() {
        use shipcast_msg::put_name;
        let mut o = Box::<Operability>::default();
        (o.t, o.dt, o.samples, o.operations) = (100.0, 0.5, 121, 2);
        for (i, (name, point)) in [
            ("crane_lift", "crane_tip"),
            ("helicopter_landing", "helideck"),
        ]
        .into_iter()
        .enumerate()
        {
            let s = &mut o.slots[i];
            put_name(&mut s.name, name);
            put_name(&mut s.point, point);
            (s.window_s, s.probability_required) = (30.0, 0.95);
        }
        let h = &mut o.slots[1];
        (h.quiet_now, h.has_next) = (0.5, 1);
        (h.next_start, h.next_end, h.next_probability) = (112.5, 160.0, 1.0);
        let text = go_no_go(&o);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 2, "{text}");
        assert!(lines[0].contains("crane_lift @ crane_tip"), "{text}");
        assert!(lines[0].contains("NO-GO") && lines[0].contains("no quiet 30 s within 60 s"));
        assert!(lines[1].contains("p 0.50 < 0.95"), "{text}");
        assert!(
            lines[1].contains("next quiet +12.5 s … +60.0 s (p 1.00)"),
            "{text}"
        );
        let h = &mut o.slots[1];
        (h.quiet_now, h.go_now, h.next_start) = (1.0, 1, 100.0);
        let text = go_no_go(&o);
        assert!(
            text.contains("GO     p 1.00 ≥ 0.95   next quiet now …"),
            "{text}"
        );
    }
}
