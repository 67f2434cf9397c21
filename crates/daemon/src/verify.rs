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

/// `[verification]` as the tick uses it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VerifySettings {
    /// Score the forecasts, adapt σ and check the envelope. Off: none of it (the forecast as
    /// before: the offline calibration's σ, no verification flag).
    pub enabled: bool,
    /// Time constant of the published scores' forgetting (s of data time).
    pub window_s: f64,
    /// Time constant of the nowcast skill behind `live_skill_low` (s).
    pub skill_window_s: f64,
    /// `live_skill_low` below this nowcast skill (any DoF).
    pub skill_threshold: f64,
    /// Verified nowcasts (effective count in the nowcast window) before `live_skill_low` may
    /// be set.
    pub skill_min_count: f64,
    /// Adapt the σ scale online.
    pub adapt: bool,
    /// The step γ of each lead's own term (log scale, per verified lead).
    pub adapt_rate: f64,
    /// The step of the term shared by a DoF's leads (log scale, per tick, on the mean over
    /// the leads verified in it).
    pub adapt_rate_shared: f64,
    /// Share of the truth the published ±2σ should hold (the update's `1 − α`).
    pub target: f64,
    /// Time constant (s of data time) of each lead's histogram of the needed scale, whose
    /// `target` quantile (but not below the offline scale) the scale is narrowed to where it
    /// is wider; 0: no narrowing beyond ACI's own.
    pub narrow_window_s: f64,
    /// Share of the way from the scale down to that quantile per verified truth (log scale).
    pub narrow_rate: f64,
    /// Verified truths (effective count in the histogram) before it may narrow the scale.
    pub narrow_min_count: f64,
    /// Bounds of the adaptive scale. The upper one is wide (1000): the scale multiplies an
    /// offline σ that can be small (a surge nowcast's, 0.02 m/s in the trained sea) while a
    /// biased nowcast elsewhere is metres per second off (following seas at 10 kn, a model
    /// of 20 kn: ×100 left ±2σ holding 3 % of the surge at the nowcast); the published σ is
    /// capped by the DoF's physical bound anyway (`output::sigma_caps`).
    pub scale_min: f64,
    pub scale_max: f64,
    /// `sigma_adapted` when a DoF's scale (its geometric mean over the leads) is beyond this
    /// factor (or its inverse).
    pub adapted_factor: f64,
    /// Check the model's training envelope (when it has one).
    pub envelope: bool,
    /// How far beyond the envelope's range a quantity may be before `outside_envelope`, in
    /// [`envelope::QUANTITIES`] order: speed m/s, wave direction deg, spreading deg absolute;
    /// Hs, mean period, probe RMS and encounter period as a share of the nearer bound.
    pub margins: Margins,
}

/// The envelope's margins (`[verification.margins]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Margins {
    /// m/s (≈ 2 kn).
    pub speed: f64,
    /// deg.
    pub wave_direction: f64,
    /// Share of the bound.
    pub hs: f64,
    pub mean_period: f64,
    /// deg.
    pub spreading: f64,
    /// Share of the bound.
    pub probe_rms: f64,
    pub encounter_period: f64,
}

impl Default for Margins {
    fn default() -> Self {
        Self {
            speed: 1.0,
            wave_direction: 20.0,
            hs: 0.2,
            mean_period: 0.15,
            spreading: 8.0,
            probe_rms: 0.3,
            encounter_period: 0.2,
        }
    }
}

impl Margins {
    /// The margins in [`envelope::QUANTITIES`] order (the relative ones as shares).
    fn values(&self) -> Conditions {
        [
            self.speed,
            self.wave_direction,
            self.hs,
            self.mean_period,
            self.spreading,
            self.probe_rms,
            self.encounter_period,
        ]
    }
}

/// The leads (s) whose truths move the shared term of the adaptive scale: the short ones, whose
/// feedback is quick. Longer leads learn of a change only a lead later: had they a say, the
/// shared term would go on widening for a minute after the short leads were covered again.
const SHARED_LEADS_S: f64 = 10.0;

/// Bins of a lead's histogram of the needed scale, equal in log scale over
/// `[NEEDED_LO, NEEDED_HI]` (e^0.13 ≈ 14 % a bin; quantiles interpolate within a bin); a needed
/// scale beyond either end counts in the end's bin.
const NEEDED_BINS: usize = 80;
const NEEDED_LO: f64 = -2.772_588_722_239_781; // ln(1/16)
const NEEDED_HI: f64 = 7.624_618_986_159_398; // ln 2048

/// The histogram bin of a needed scale whose log is `ln_a`.
fn needed_bin(ln_a: f64) -> usize {
    let x = (ln_a - NEEDED_LO) / (NEEDED_HI - NEEDED_LO) * NEEDED_BINS as f64;
    if x.is_nan() {
        return NEEDED_BINS - 1;
    }
    (x.max(0.0) as usize).min(NEEDED_BINS - 1)
}

/// The log of the `q` quantile of a histogram of needed scales (linear within a bin), or none
/// while its total weight is under `min_weight`.
fn needed_quantile(bins: &[f64], q: f64, min_weight: f64) -> Option<f64> {
    let total: f64 = bins.iter().sum();
    if !(total > 0.0 && total >= min_weight) {
        return None;
    }
    let width = (NEEDED_HI - NEEDED_LO) / NEEDED_BINS as f64;
    let want = q * total;
    let mut below = 0.0;
    for (b, &w) in bins.iter().enumerate() {
        if below + w >= want && w > 0.0 {
            return Some(NEEDED_LO + width * (b as f64 + (want - below) / w));
        }
        below += w;
    }
    Some(NEEDED_HI)
}

/// Which quantities are relative (their margin a share of the range's bound).
const RELATIVE: [bool; QUANTITY_COUNT] = [false, false, true, true, false, true, true];

impl Default for VerifySettings {
    fn default() -> Self {
        Self {
            enabled: true,
            window_s: 600.0,
            skill_window_s: 60.0,
            skill_threshold: 0.5,
            skill_min_count: 40.0,
            adapt: true,
            adapt_rate: 0.02,
            adapt_rate_shared: 0.05,
            target: 0.95,
            narrow_window_s: 120.0,
            narrow_rate: 0.05,
            narrow_min_count: 60.0,
            scale_min: 0.25,
            scale_max: 1000.0,
            adapted_factor: 2.0,
            envelope: true,
            margins: Margins::default(),
        }
    }
}

impl VerifySettings {
    /// Verification off (settings serialised before it existed; the offline harnesses).
    pub fn off() -> Self {
        Self {
            enabled: false,
            ..Self::default()
        }
    }

    /// Checks the values: the error names the key.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        let positive = |key, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err((key, format!("{v} is not a positive number")))
            }
        };
        positive("verification.window_s", self.window_s)?;
        positive("verification.skill_window_s", self.skill_window_s)?;
        positive("verification.adapt_rate_shared", self.adapt_rate_shared)?;
        positive("verification.adapt_rate", self.adapt_rate)?;
        if !(self.narrow_window_s.is_finite() && self.narrow_window_s >= 0.0) {
            return Err((
                "verification.narrow_window_s",
                format!("{} is not a number ≥ 0 (0: off)", self.narrow_window_s),
            ));
        }
        if !(self.narrow_rate.is_finite() && (0.0..=1.0).contains(&self.narrow_rate)) {
            return Err((
                "verification.narrow_rate",
                format!("{} is not a share from 0 to 1", self.narrow_rate),
            ));
        }
        if self.narrow_min_count.is_nan() || self.narrow_min_count < 0.0 {
            return Err((
                "verification.narrow_min_count",
                format!("{} is negative", self.narrow_min_count),
            ));
        }
        positive("verification.scale_min", self.scale_min)?;
        positive("verification.adapted_factor", self.adapted_factor)?;
        if self.skill_min_count.is_nan() || self.skill_min_count < 0.0 {
            return Err((
                "verification.skill_min_count",
                format!("{} is negative", self.skill_min_count),
            ));
        }
        if !self.skill_threshold.is_finite() || self.skill_threshold > 1.0 {
            return Err((
                "verification.skill_threshold",
                format!("{} is not a number ≤ 1", self.skill_threshold),
            ));
        }
        if !(self.target > 0.0 && self.target < 1.0) {
            return Err((
                "verification.target",
                format!("{} is not in (0, 1)", self.target),
            ));
        }
        if !(self.scale_max.is_finite() && self.scale_max >= self.scale_min) {
            return Err((
                "verification.scale_max",
                format!("{} is not ≥ scale_min {}", self.scale_max, self.scale_min),
            ));
        }
        let m = &self.margins;
        for (key, v) in [
            ("verification.margins.speed", m.speed),
            ("verification.margins.wave_direction", m.wave_direction),
            ("verification.margins.hs", m.hs),
            ("verification.margins.mean_period", m.mean_period),
            ("verification.margins.spreading", m.spreading),
            ("verification.margins.probe_rms", m.probe_rms),
            ("verification.margins.encounter_period", m.encounter_period),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err((key, format!("{v} is not a number ≥ 0")));
            }
        }
        Ok(())
    }
}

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
mod tests {
    use super::*;

    /// Hand-computed: one forecast, truth at lead 0 and 1, window sums and skill.
    #[test]
    fn scores_a_forecast_at_its_leads() {
        let s = VerifySettings {
            adapt: false,
            ..VerifySettings::default()
        };
        let mut v = Verification::new(2, 0.5, 60.0);
        let now = [1.0; FORECAST_DOFS];
        let sd = [0.5; FORECAST_DOFS];
        let ahead = [[2.0; FORECAST_DOFS], [3.0; FORECAST_DOFS]].concat();
        let ahead_sd = [[0.5; FORECAST_DOFS], [0.5; FORECAST_DOFS]].concat();
        v.keep(&s, 10.0, &now, &sd, &ahead, &ahead_sd);
        v.observe(&s, 0.5, 10.0, &[1.2; FORECAST_DOFS]);
        assert_eq!(v.window[0][0].w, 1.0);
        assert!((v.window[0][0].e2 - 0.04).abs() < 1e-12);
        assert_eq!(v.window[0][0].in1, 1.0);
        // A repeated truth time is not scored again.
        v.observe(&s, 0.5, 10.0, &[1.2; FORECAST_DOFS]);
        assert_eq!(v.window[0][0].w, 1.0);
        // Lead 1 (t = 10.5): error 1.5 = 3σ, outside ±2σ; the window decayed by e^{-0.5/600}.
        v.observe(&s, 0.5, 10.5, &[0.5; FORECAST_DOFS]);
        let c = v.window[1][0];
        assert_eq!((c.w, c.in1, c.in2), (1.0, 0.0, 0.0));
        assert!((v.window[0][0].w - (-0.5f64 / 600.0).exp()).abs() < 1e-12);
        assert_eq!(v.scored, 2);
        // Two truths 1 and 3 against a mean of 2: MSE 1, var 1, skill 0.
        let mut c = Cell::default();
        c.add(2.0, 1.0, 1.0);
        c.add(2.0, 1.0, 3.0);
        assert!(c.skill(0.0).abs() < 1e-12);
        assert!(
            (c.skill(4.0) - 0.75).abs() < 1e-12,
            "the floor bounds the variance"
        );
    }

    /// The adaptive scale moves the coverage of a σ that is 3× too small to its target.
    #[test]
    fn the_adaptive_scale_finds_the_target_coverage() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let s = VerifySettings::default();
        let mut v = Verification::new(0, 0.5, 60.0);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let noise = Normal::new(0.0, 3.0).unwrap();
        let (mut inside, mut n) = (0, 0);
        for i in 0..8000 {
            let t = i as f64 * 0.5;
            let mut sd = [1.0; FORECAST_DOFS];
            v.apply_scale(&s, &[f64::MAX; FORECAST_DOFS], &mut sd, &mut []);
            v.keep(&s, t, &[0.0; FORECAST_DOFS], &sd, &[], &[]);
            let y: [f64; FORECAST_DOFS] = std::array::from_fn(|_| noise.sample(&mut rng));
            if i >= 4000 {
                n += 1;
                inside += usize::from(y[0].abs() <= 2.0 * sd[0]);
            }
            v.observe(&s, 0.5, t, &y);
        }
        let share = inside as f64 / n as f64;
        assert!((share - 0.95).abs() < 0.02, "coverage {share}");
        let scale = v.scale(&s, 0, 0);
        assert!((scale - 3.0).abs() < 0.6, "scale {scale}");
        assert!(v.verdict(&s, &[0.0; FORECAST_DOFS]).sigma_adapted);
    }

    /// Leads 0–`h` of every DoF, the truth N(0, 1) and σ₀ 1: the leads up to 10 s (those
    /// that move the shared term) forecast with an extra error N(0, `rough`), the longer ones
    /// as calibrated, for `n` ticks. The scale at lead `h` at the end and the share of its
    /// truths inside ±2σ over the last `last` ticks.
    fn long_lead_after(
        s: &VerifySettings,
        h: usize,
        rough: f64,
        n: usize,
        last: usize,
    ) -> (f64, f64) {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let mut v = Verification::new(h, 0.5, 60.0);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let unit = Normal::new(0.0, 1.0).unwrap();
        let short = (SHARED_LEADS_S / 0.5) as usize;
        let len = (h + 1) * FORECAST_DOFS;
        let (mut inside, mut published) = (0, Vec::new());
        for i in 0..n {
            let t = i as f64 * 0.5;
            let mean: Vec<f64> = (0..len)
                .map(|k| {
                    if k / FORECAST_DOFS <= short {
                        rough * unit.sample(&mut rng)
                    } else {
                        0.0
                    }
                })
                .collect();
            let mut sd = vec![1.0; len];
            let (now_sd, ahead_sd) = sd.split_at_mut(FORECAST_DOFS);
            v.apply_scale(s, &[f64::MAX; FORECAST_DOFS], now_sd, ahead_sd);
            let (now, ahead) = mean.split_at(FORECAST_DOFS);
            v.keep(s, t, now, now_sd, ahead, ahead_sd);
            published.push(sd[h * FORECAST_DOFS]);
            let y: [f64; FORECAST_DOFS] = std::array::from_fn(|_| unit.sample(&mut rng));
            // The lead-h forecast issued h ticks ago comes true now (its mean was 0).
            if i >= n - last {
                inside += usize::from(y[0].abs() <= 2.0 * published[i - h]);
            }
            v.observe(s, 0.5, t, &y);
        }
        (v.scale(s, h, 0), inside as f64 / last as f64)
    }

    /// What the recordings showed (SS6 from 160°, docs/verification.md): the short leads'
    /// misses widen every lead at once (the shared term), and a long lead that needed none of
    /// it narrows back only at ACI's α-sized steps, holding every truth for the rest of a
    /// six-minute voyage. Its needed-scale histogram brings it back to its target within
    /// three minutes; in a calm sea it costs no coverage.
    #[test]
    fn a_long_lead_widened_by_the_short_ones_narrows_back_to_its_target() {
        let s = VerifySettings::default();
        let aci = VerifySettings {
            narrow_window_s: 0.0,
            ..s.clone()
        };
        // Six minutes; the 30 s lead scored over the last three.
        let (scale, share) = long_lead_after(&s, 60, 3.0, 720, 360);
        let (aci_scale, aci_share) = long_lead_after(&aci, 60, 3.0, 720, 360);
        assert!(
            aci_scale > 1.25 && aci_share > 0.99,
            "ACI alone: scale {aci_scale}, ±2σ {aci_share}"
        );
        assert!(
            scale < 1.3 && (0.9..0.985).contains(&share),
            "narrowed: scale {scale} (ACI alone {aci_scale}), ±2σ {share}"
        );
        // Calm throughout (20 min, the last 10 scored).
        let (scale, share) = long_lead_after(&s, 60, 0.0, 2400, 1200);
        assert!(
            (0.75..1.3).contains(&scale) && (0.93..0.975).contains(&share),
            "calm: scale {scale}, ±2σ {share}"
        );
    }

    #[test]
    fn bad_settings_name_the_key() {
        let s = VerifySettings {
            target: 1.0,
            ..VerifySettings::default()
        };
        assert_eq!(s.check().unwrap_err().0, "verification.target");
        let mut s = VerifySettings::default();
        s.margins.hs = -1.0;
        assert_eq!(s.check().unwrap_err().0, "verification.margins.hs");
        let s = VerifySettings {
            narrow_rate: 2.0,
            ..VerifySettings::default()
        };
        assert_eq!(s.check().unwrap_err().0, "verification.narrow_rate");
    }
}
