//! Live verification: the daemon scores its own forecasts as their leads come true, adapts the
//! published σ to what it sees, and checks the live conditions against the model's training
//! envelope — all inside the pure tick ([`super::tick::step`]), from the ship states it
//! receives anyway.
//!
//! Every published forecast (after the warm-up) is kept until its horizon has passed. When a
//! ship state with the realised outputs arrives at data time `t`, each kept forecast issued at
//! `t0` with `t − t0` within a quarter tick of a lead `h dt` is scored at that lead:
//! - into the *window* ([`Cell`], per DoF and lead): exponentially forgotten sums with the time
//!   constant `window_s` (default 10 min), giving the running skill `1 − MSE/var`, the RMSE,
//!   the share inside ±1σ and ±2σ and the (effective) count;
//! - into the *nowcast window*, lead 0 only, forgotten over `skill_window_s` (default 60 s): a
//!   forecast made while any DoF's nowcast skill there is below `skill_threshold` carries
//!   `live_skill_low` (a change of sea shows within a minute, not ten);
//! - into the *adaptive σ scale* (per DoF and lead, on top of the offline calibration): the
//!   online quantile update of adaptive conformal inference (Gibbs & Candès 2021) in log
//!   scale, `log s ← log s + γ (w · miss − α)`, `miss` = the truth outside the published ±2σ,
//!   `α = 1 − target`, with two refinements:
//!   - a miss weighs by how far it missed, `w = 1 + ln(|e| / 2σ)`: a surge 40σ off moves the
//!     scale in seconds, a near miss as plain ACI (the equilibrium share of misses is then a
//!     little under `α`: 4.5 % for Gaussian errors at `α` = 5 %);
//!   - the scale is the product of a term shared by the DoF's leads (updated every tick by the
//!     mean over the leads up to 10 s that came true, step `adapt_rate_shared`) and a term of its own
//!     (step `adapt_rate`): a change of sea seen at the short leads widens the long leads at
//!     once, a minute before their own truths arrive. The shared term only widens (it stays
//!     ≥ 1): in the sea the calibration was fitted in, narrowing is left to each lead's own,
//!     slower term, so that the long leads are not narrowed by what the short ones see.
//!
//!   - the narrowing side is not left to ACI alone, which narrows `(1 − α)/α` = 19 times
//!     slower than it widens (a band widened for a change of sea stayed wide for the rest of
//!     a six-minute voyage, ±2σ holding up to 100 % at the long leads). Each (DoF, lead) also keeps an exponentially forgotten
//!     histogram (time constant `narrow_window_s`) of the *needed* scale of each verified
//!     error, `|e| / 2σ₀` (σ₀ the σ the forecast had before the adaptive scale): its `target`
//!     quantile is the least scale that would have held `target` of the recent truths (split
//!     conformal over a sliding window). Where the scale is wider than that, each verified
//!     truth pulls the lead's own term a share `narrow_rate` of the way down to it, never
//!     below the offline scale (below it, two minutes of calm between wave groups read as a
//!     band twice too wide: ±2σ fell to 70 % at +60 s in the trained sea). Only down:
//!     widening stays with ACI, which reacts to the first misses while the histogram still
//!     remembers the calm.
//!
//!   Both are bounded (the scale within `[scale_min, scale_max]`). A forecast whose scale is
//!   beyond `adapted_factor` (either way) at any DoF and lead carries `sigma_adapted`.
//!
//! The envelope check ([`shipcast_core::model::envelope`]): the tick's conditions (the received field's
//! Hs, mean period, direction relative to the mean heading and spreading; the ship's mean
//! speed; the probes' RMS and encounter period over the envelope's window) against the model's
//! ranges widened by the margins; beyond them the forecast carries `outside_envelope` and the
//! status names the quantity and how far.
//!
//! Fixed sizes: everything is allocated when the state is made (or, after a keyframe, at the
//! first tick); a tick allocates nothing here.

use serde::{Deserialize, Serialize};

use shipcast_core::model::envelope::{
    self, Conditions, Envelope, FieldStats, ProbeWindow, QUANTITY_COUNT,
};
use shipcast_msg::FORECAST_DOFS;

mod needed;
mod settings;

use needed::{NEEDED_BINS, needed_bin, needed_quantile};
pub use settings::{Margins, VerifySettings};

/// The leads (s) whose truths move the shared term of the adaptive scale: the short ones, whose
/// feedback is quick. Longer leads learn of a change only a lead later: had they a say, the
/// shared term would go on widening for a minute after the short leads were covered again.
const SHARED_LEADS_S: f64 = 10.0;

/// Which quantities are relative (their margin a share of the range's bound).
const RELATIVE: [bool; QUANTITY_COUNT] = [false, false, true, true, false, true, true];

/// Exponentially forgotten sums for one (DoF, lead).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// Σ w, Σ w e², Σ w y, Σ w y², Σ w [|e| ≤ σ], Σ w [|e| ≤ 2σ].
    pub w: f64,
    pub e2: f64,
    pub y: f64,
    pub y2: f64,
    pub in1: f64,
    pub in2: f64,
}

impl Cell {
    fn add(&mut self, mu: f64, sigma: f64, y: f64) {
        let e = mu - y;
        self.w += 1.0;
        self.e2 += e * e;
        self.y += y;
        self.y2 += y * y;
        if e.abs() <= sigma {
            self.in1 += 1.0;
        }
        if e.abs() <= 2.0 * sigma {
            self.in2 += 1.0;
        }
    }

    fn decay(&mut self, f: f64) {
        self.w *= f;
        self.e2 *= f;
        self.y *= f;
        self.y2 *= f;
        self.in1 *= f;
        self.in2 *= f;
    }

    /// `1 − MSE / max(var, floor)` (NaN with nothing scored).
    pub fn skill(&self, var_floor: f64) -> f64 {
        if self.w <= 0.0 {
            return f64::NAN;
        }
        let mse = self.e2 / self.w;
        let var = (self.y2 / self.w - (self.y / self.w).powi(2)).max(var_floor);
        1.0 - mse / var
    }

    pub fn rmse(&self) -> f64 {
        if self.w <= 0.0 {
            f64::NAN
        } else {
            (self.e2 / self.w).sqrt()
        }
    }

    pub fn within_1sigma(&self) -> f64 {
        if self.w <= 0.0 {
            f64::NAN
        } else {
            self.in1 / self.w
        }
    }

    pub fn within_2sigma(&self) -> f64 {
        if self.w <= 0.0 {
            f64::NAN
        } else {
            self.in2 / self.w
        }
    }
}

/// A published forecast awaiting its truth: issue time, the next lead to score, and the mean
/// and published σ `[lead][dof]`, lead `0..=H`.
#[derive(Debug, Clone, Default, PartialEq)]
struct Pending {
    t: f64,
    next: usize,
    /// The last lead the forecast holds.
    last: usize,
    live: bool,
    mean: Vec<f64>,
    std: Vec<f64>,
    /// σ₀: the σ before the adaptive scale (the published one divided by the scale).
    base: Vec<f64>,
}

/// The forecasts in flight: one slot per lead (a forecast per tick, kept `H` ticks), and the
/// slot the next one goes to. A keyframe keeps the live slots from their next lead on
/// ([`SlotsRecord`]), so that a warm restart scores and adapts exactly as if never stopped.
#[derive(Debug, Clone, Default)]
struct Slots {
    pending: Vec<Pending>,
    next: usize,
}

/// [`Slots`] as a keyframe holds them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct SlotsRecord {
    slots: usize,
    next: usize,
    live: Vec<InFlight>,
}

/// A live slot from its next lead on: mean, published σ and σ₀, `[lead][dof]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct InFlight {
    slot: usize,
    t: f64,
    next: usize,
    last: usize,
    mean: Vec<f64>,
    std: Vec<f64>,
    /// Absent in keyframes from before the narrowing: σ₀ is then taken as the published σ.
    #[serde(default)]
    base: Vec<f64>,
}

impl From<&Slots> for SlotsRecord {
    fn from(s: &Slots) -> Self {
        let live = s
            .pending
            .iter()
            .enumerate()
            .filter(|(_, p)| p.live)
            .map(|(slot, p)| {
                let from = (p.next * FORECAST_DOFS).min(p.mean.len());
                InFlight {
                    slot,
                    t: p.t,
                    next: p.next,
                    last: p.last,
                    mean: p.mean[from..].to_vec(),
                    std: p.std[from..].to_vec(),
                    base: p.base[from..].to_vec(),
                }
            })
            .collect();
        Self {
            slots: s.pending.len(),
            next: s.next,
            live,
        }
    }
}

impl Serialize for Slots {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        SlotsRecord::from(self).serialize(s)
    }
}

impl<'de> Deserialize<'de> for Slots {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let r = SlotsRecord::deserialize(d)?;
        let len = r.slots * FORECAST_DOFS;
        let mut pending: Vec<Pending> = (0..r.slots).map(|_| Pending::sized(len)).collect();
        for f in r.live {
            let from = f.next * FORECAST_DOFS;
            let fits = |v: &Vec<f64>| from + v.len() == len;
            let base = if f.base.is_empty() { &f.std } else { &f.base };
            if f.slot >= r.slots || !(fits(&f.mean) && fits(&f.std) && fits(base)) {
                return Err(D::Error::custom(format!(
                    "verification: forecast in flight in slot {} does not fit {} slots",
                    f.slot, r.slots
                )));
            }
            let p = &mut pending[f.slot];
            p.t = f.t;
            p.next = f.next;
            p.last = f.last;
            p.live = true;
            p.mean[from..].copy_from_slice(&f.mean);
            p.std[from..].copy_from_slice(&f.std);
            p.base[from..].copy_from_slice(base);
        }
        Ok(Self {
            pending,
            next: r.next,
        })
    }
}

impl PartialEq for Slots {
    fn eq(&self, o: &Self) -> bool {
        SlotsRecord::from(self) == SlotsRecord::from(o)
    }
}

impl Pending {
    /// A free slot for `len` values (`[lead][dof]`).
    fn sized(len: usize) -> Self {
        Pending {
            t: f64::NAN,
            next: 0,
            last: 0,
            live: false,
            mean: vec![0.0; len],
            std: vec![0.0; len],
            base: vec![0.0; len],
        }
    }
}

/// The verification's state between ticks (in [`super::tick::TickState`]; keyframes keep all
/// of it but the latest tick's envelope values, which every tick recomputes).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Verification {
    /// Leads `0..=H` held.
    pub leads: usize,
    #[serde(default)]
    in_flight: Slots,
    /// Data time of the latest truth scored (NaN: none).
    pub last_truth: Option<f64>,
    /// `[lead][dof]` windowed scores.
    pub window: Vec<[Cell; FORECAST_DOFS]>,
    /// The nowcast's short window per DoF.
    pub nowcast: [Cell; FORECAST_DOFS],
    /// The adaptive scale's log: the term shared by each DoF's leads, and `[lead][dof]` each
    /// lead's own; the scale is `exp(log_shared + log_lead)`.
    pub log_shared: [f64; FORECAST_DOFS],
    pub log_lead: Vec<[f64; FORECAST_DOFS]>,
    /// `[lead][dof][bin]`: each lead's forgotten histogram of the needed scale (the narrowing;
    /// empty in keyframes from before it, sized at the next truth).
    #[serde(default)]
    needed: Vec<f64>,
    /// Leads scored since the start.
    pub scored: u64,
    /// The probe inputs' window of the envelope check.
    pub probes: ProbeWindow,
    /// The latest tick's conditions and how far each lies beyond the envelope's range
    /// (recomputed every tick, not kept).
    #[serde(skip, default = "unknown")]
    pub conditions: Conditions,
    #[serde(skip, default = "unknown")]
    pub outside_by: Conditions,
    /// Bit `q` set: quantity `q` is beyond its margin.
    #[serde(skip)]
    pub outside: u32,
}

fn unknown() -> Conditions {
    [f64::NAN; QUANTITY_COUNT]
}

impl PartialEq for Verification {
    /// Equal in what a keyframe keeps (the envelope's latest values are recomputed).
    fn eq(&self, o: &Self) -> bool {
        self.leads == o.leads
            && self.in_flight == o.in_flight
            && self.last_truth == o.last_truth
            && self.window == o.window
            && self.nowcast == o.nowcast
            && self.log_shared == o.log_shared
            && self.log_lead == o.log_lead
            && self.needed == o.needed
            && self.scored == o.scored
            && self.probes == o.probes
    }
}

/// The adaptive scale at `lead` for DoF `d` from its log terms (1 when there are none).
fn scale_of(
    log_shared: &[f64; FORECAST_DOFS],
    log_lead: &[[f64; FORECAST_DOFS]],
    s: &VerifySettings,
    lead: usize,
    d: usize,
) -> f64 {
    match log_lead.get(lead.min(log_lead.len().saturating_sub(1))) {
        Some(l) => (log_shared[d] + l[d]).exp().clamp(s.scale_min, s.scale_max),
        None => 1.0,
    }
}

/// What the verification says about one tick's forecast.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Verdict {
    pub outside_envelope: bool,
    pub skill_low: bool,
    pub sigma_adapted: bool,
}

impl Verification {
    /// A state for `horizon` steps of `dt` and an envelope window of `envelope_window_s`.
    pub fn new(horizon: usize, dt: f64, envelope_window_s: f64) -> Self {
        let leads = horizon + 1;
        let mut v = Self {
            leads,
            in_flight: Slots::default(),
            last_truth: None,
            window: vec![[Cell::default(); FORECAST_DOFS]; leads],
            nowcast: [Cell::default(); FORECAST_DOFS],
            log_shared: [0.0; FORECAST_DOFS],
            log_lead: vec![[0.0; FORECAST_DOFS]; leads],
            needed: vec![0.0; leads * FORECAST_DOFS * NEEDED_BINS],
            scored: 0,
            probes: ProbeWindow::new(envelope_window_s, dt),
            conditions: [f64::NAN; QUANTITY_COUNT],
            outside_by: [f64::NAN; QUANTITY_COUNT],
            outside: 0,
        };
        v.ensure_slots();
        v
    }

    /// Drops the forecasts in flight and the probe window (a new time line).
    pub fn forget_in_flight(&mut self) {
        for p in &mut self.in_flight.pending {
            p.live = false;
        }
        self.last_truth = None;
        let dt = self.probes.dt();
        if dt > 0.0 {
            self.probes = ProbeWindow::new(self.probes.capacity as f64 * dt, dt);
        }
    }

    /// Sizes the forecasts in flight and the needed-scale histograms for the leads (once).
    fn ensure_slots(&mut self) {
        let bins = self.leads * FORECAST_DOFS * NEEDED_BINS;
        if self.needed.len() != bins {
            self.needed = vec![0.0; bins];
        }
        if self.in_flight.pending.len() != self.leads {
            let len = self.leads * FORECAST_DOFS;
            self.in_flight = Slots {
                pending: (0..self.leads).map(|_| Pending::sized(len)).collect(),
                next: 0,
            };
        }
    }

    /// The adaptive σ scale at `lead` for DoF `d` (1 when not adapting), within the bounds.
    pub fn scale(&self, s: &VerifySettings, lead: usize, d: usize) -> f64 {
        scale_of(&self.log_shared, &self.log_lead, s, lead, d)
    }

    /// Scores the forecasts in flight against the realised outputs `y` at data time `t` (a
    /// truth no newer than the last one scored is not used twice).
    pub fn observe(&mut self, s: &VerifySettings, dt: f64, t: f64, y: &[f64; FORECAST_DOFS]) {
        if !s.enabled || self.last_truth.is_some_and(|l| t <= l + 1e-9) {
            return;
        }
        self.ensure_slots();
        if let Some(last) = self.last_truth {
            let gap = t - last;
            let long = (-gap / s.window_s).exp();
            let short = (-gap / s.skill_window_s).exp();
            for row in &mut self.window {
                for c in row {
                    c.decay(long);
                }
            }
            for c in &mut self.nowcast {
                c.decay(short);
            }
            if s.narrow_window_s > 0.0 {
                let f = (-gap / s.narrow_window_s).exp();
                self.needed.iter_mut().for_each(|w| *w *= f);
            }
        }
        self.last_truth = Some(t);
        let alpha = 1.0 - s.target;
        let bound = (s.scale_max / s.scale_min).ln();
        // The shared terms' mean update over the leads verified now, per DoF.
        let (mut shared, mut verified) = ([0.0; FORECAST_DOFS], 0usize);
        for p in &mut self.in_flight.pending {
            if !p.live {
                continue;
            }
            let ahead = (t - p.t) / dt;
            let h = ahead.round();
            if h < 0.0 || (ahead - h).abs() > 0.25 {
                continue;
            }
            let h = h as usize;
            if h > p.last {
                p.live = false;
                continue;
            }
            if h < p.next {
                continue;
            }
            p.next = h + 1;
            for d in 0..FORECAST_DOFS {
                let i = h * FORECAST_DOFS + d;
                let (mu, sigma) = (p.mean[i], p.std[i]);
                self.window[h][d].add(mu, sigma, y[d]);
                if h == 0 {
                    self.nowcast[d].add(mu, sigma, y[d]);
                }
                if s.adapt {
                    // A miss weighs by how far it missed (ln of the excess over ±2σ).
                    let e = (mu - y[d]).abs();
                    let excess = e / (2.0 * sigma).max(f64::MIN_POSITIVE);
                    let step = if excess > 1.0 {
                        1.0 + excess.ln().min(bound)
                    } else {
                        0.0
                    } - alpha;
                    if h as f64 * dt <= SHARED_LEADS_S + 1e-9 {
                        shared[d] += step;
                    }
                    let l = &mut self.log_lead[h][d];
                    *l = (*l + s.adapt_rate * step).clamp(-bound, bound);
                    if s.narrow_window_s > 0.0 {
                        // The needed scale: what would just have covered this error.
                        let needed = e / (2.0 * p.base[i]).max(f64::MIN_POSITIVE);
                        let at = i * NEEDED_BINS;
                        let bins = &mut self.needed[at..at + NEEDED_BINS];
                        bins[needed_bin(needed.ln())] += 1.0;
                        if let Some(q) = needed_quantile(bins, s.target, s.narrow_min_count) {
                            // Never below the offline calibration: fitted over many voyages,
                            // it knows the wave groups a few minutes of calm have not seen.
                            let over = self.log_shared[d] + *l - q.max(0.0);
                            if over > 0.0 {
                                *l = (*l - s.narrow_rate * over).clamp(-bound, bound);
                            }
                        }
                    }
                }
            }
            if h as f64 * dt <= SHARED_LEADS_S + 1e-9 {
                verified += 1;
            }
            self.scored += 1;
            if p.next > p.last {
                p.live = false;
            }
        }
        if s.adapt && verified > 0 {
            for (g, u) in self.log_shared.iter_mut().zip(shared) {
                *g = (*g + s.adapt_rate_shared * u / verified as f64).clamp(0.0, bound);
            }
        }
    }

    /// Multiplies the forecast's σ (`now_std` `[dof]`, `std` `[step][dof]` for leads `1..`) by
    /// the adaptive scale, the result no larger than `caps[d]` (unless the offline σ already
    /// was).
    pub fn apply_scale(
        &self,
        s: &VerifySettings,
        caps: &[f64; FORECAST_DOFS],
        now_std: &mut [f64],
        std: &mut [f64],
    ) {
        if !(s.enabled && s.adapt) {
            return;
        }
        let scaled =
            |v: f64, lead: usize, d: usize| (v * self.scale(s, lead, d)).min(caps[d].max(v));
        for (d, v) in now_std.iter_mut().enumerate().take(FORECAST_DOFS) {
            *v = scaled(*v, 0, d);
        }
        for (i, row) in std.chunks_mut(FORECAST_DOFS).enumerate() {
            for (d, v) in row.iter_mut().enumerate() {
                *v = scaled(*v, i + 1, d);
            }
        }
    }

    /// Keeps a published forecast (issued at `t`; `now_*` `[dof]`, ahead `[step][dof]` for
    /// leads `1..`, as published) to be scored as its leads come true.
    pub fn keep(
        &mut self,
        s: &VerifySettings,
        t: f64,
        now_mean: &[f64],
        now_std: &[f64],
        mean: &[f64],
        std: &[f64],
    ) {
        if !s.enabled {
            return;
        }
        self.ensure_slots();
        let slot = self.in_flight.next;
        self.in_flight.next = (slot + 1) % self.leads;
        // A slot still live here holds a forecast whose last leads never came true (a gap in
        // the ship states): it is overwritten.
        let p = &mut self.in_flight.pending[slot];
        p.t = t;
        p.next = 0;
        p.live = true;
        p.mean[..FORECAST_DOFS].copy_from_slice(&now_mean[..FORECAST_DOFS]);
        p.std[..FORECAST_DOFS].copy_from_slice(&now_std[..FORECAST_DOFS]);
        let n = mean.len().min((self.leads - 1) * FORECAST_DOFS);
        p.mean[FORECAST_DOFS..FORECAST_DOFS + n].copy_from_slice(&mean[..n]);
        p.std[FORECAST_DOFS..FORECAST_DOFS + n].copy_from_slice(&std[..n]);
        p.last = n / FORECAST_DOFS;
        p.mean[FORECAST_DOFS + n..].fill(0.0);
        p.std[FORECAST_DOFS + n..].fill(0.0);
        // σ₀ as the published σ over the scale it was given (a σ the cap held lower then
        // reads as needing more scale than it had: the narrowing errs wide).
        for h in 0..=p.last {
            for d in 0..FORECAST_DOFS {
                let i = h * FORECAST_DOFS + d;
                let scale = if s.adapt {
                    scale_of(&self.log_shared, &self.log_lead, s, h, d)
                } else {
                    1.0
                };
                p.base[i] = p.std[i] / scale;
            }
        }
        p.base[(p.last + 1) * FORECAST_DOFS..].fill(0.0);
    }

    /// The tick's envelope check: the probes' nowcast inputs `x` at `t`, the field, the ship's
    /// mean heading and speed.
    #[allow(clippy::too_many_arguments)]
    pub fn check_envelope(
        &mut self,
        s: &VerifySettings,
        env: Option<&Envelope>,
        t: f64,
        x: &[f32],
        field: Option<&FieldStats>,
        mean_yaw: f64,
        speed: f64,
    ) {
        self.outside = 0;
        if !(s.enabled && s.envelope) {
            return;
        }
        self.probes.push(t, x);
        self.conditions = envelope::conditions(field, mean_yaw, speed, &self.probes);
        let Some(env) = env else {
            self.outside_by = [f64::NAN; QUANTITY_COUNT];
            return;
        };
        self.outside_by = env.outside_by(&self.conditions);
        let margins = s.margins.values();
        for q in 0..QUANTITY_COUNT {
            let by = self.outside_by[q];
            if by.is_nan() || by <= 0.0 {
                continue;
            }
            let margin = if RELATIVE[q] {
                let r = &env.ranges[q];
                let bound = if self.conditions[q] < r.min {
                    r.min
                } else {
                    r.max
                };
                margins[q] * bound.abs()
            } else {
                margins[q]
            };
            if by > margin {
                self.outside |= 1 << q;
            }
        }
    }

    /// The flags of the forecast about to be published; `var_floor[d]` is the least variance
    /// of the truth the nowcast skill is measured against (a DoF that barely moves is not
    /// judged by its tiny variance).
    pub fn verdict(&self, s: &VerifySettings, var_floor: &[f64; FORECAST_DOFS]) -> Verdict {
        if !s.enabled {
            return Verdict::default();
        }
        let skill_low = self
            .nowcast
            .iter()
            .zip(var_floor)
            .any(|(c, &f)| c.w >= s.skill_min_count && c.skill(f) < s.skill_threshold);
        let lim = s.adapted_factor.ln().abs();
        let sigma_adapted = s.adapt
            && self.leads > 0
            && (0..FORECAST_DOFS).any(|d| {
                let mean = (0..self.leads)
                    .map(|h| self.scale(s, h, d).ln())
                    .sum::<f64>()
                    / self.leads as f64;
                mean.abs() > lim
            });
        Verdict {
            outside_envelope: self.outside != 0,
            skill_low,
            sigma_adapted,
        }
    }

    /// The nowcast skill per DoF in the short window.
    pub fn nowcast_skill(&self, var_floor: &[f64; FORECAST_DOFS]) -> [f64; FORECAST_DOFS] {
        std::array::from_fn(|d| self.nowcast[d].skill(var_floor[d]))
    }
}

/// The variance floor of each DoF's skill: a tenth of the model's output std, squared.
pub fn var_floor(scaler_std: &[f64]) -> [f64; FORECAST_DOFS] {
    std::array::from_fn(|d| (0.1 * scaler_std.get(d).copied().unwrap_or(0.0)).powi(2))
}

#[cfg(test)]
mod tests;
