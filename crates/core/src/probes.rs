//! Wave probes: longitudinal layouts on the centreline (K = 1 at the CG; more probes refine the
//! same extents, by default ±λp/2 about the CG with λp from Tp), or several such lines side by
//! side (a grid, for short-crested seas, whose crests differ across the ship), and the
//! elevation at each probe as it moves with a frame, the paper's `η_k(x_E, R_E, t)`.
//!
//! Owns the layouts ([`ProbeLayout`], [`ProbeConfig`]) and the sampling ([`elevations`],
//! [`sample_into`]); not which frame the probes follow (that is [`crate::frame`] and the
//! dataset) nor the sea itself ([`crate::waves`]).

use serde::{Deserialize, Serialize};

use crate::frame::Pose;
use crate::waves::{self, Depth, WaveField};

pub mod paths;
pub use paths::PathSampler;

/// Probe positions in body axes relative to the CG: `offsets` along x (m, forward +) and, for
/// a grid, `lateral` along y (m, to port +, as [`crate::frame::to_earth`]), one per probe.
/// `lateral` empty (a `model.json` from before grids, and every single-line layout): every
/// probe on the centreline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProbeLayout {
    pub offsets: Vec<f64>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub lateral: Vec<f64>,
}

/// One line of a layout: consecutive probes at one lateral offset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Line {
    /// The probes of the line, as indices of the layout.
    pub start: usize,
    pub end: usize,
    /// Body y of the line (m).
    pub y: f64,
    /// `Some((first offset, spacing))` when the line's probes are equally spaced.
    pub uniform: Option<(f64, f64)>,
}

/// Most probes a layout may have (a guard against a typo such as `count = 27000`).
pub const MAX_PROBES: usize = 1024;

/// What can be wrong with a probe layout, its config, or a sampling request.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProbeError {
    /// A key of [`ProbeConfig`] (or an argument of the layout constructors) is out of range.
    #[error("probes: {key}: {reason}")]
    Config { key: &'static str, reason: String },
    /// A layout's offsets are invalid.
    #[error("probe layout: {reason}")]
    Layout { reason: String },
    /// Poses and times of [`elevations`] differ in length.
    #[error("probe elevations: {poses} poses but {times} times")]
    LengthMismatch { poses: usize, times: usize },
}

fn config_err(key: &'static str, reason: impl Into<String>) -> ProbeError {
    ProbeError::Config {
        key,
        reason: reason.into(),
    }
}

/// The nominal wavelength λp (m) of peak period `tp` (s): `2π / k(ωp)`, `ωp = 2π / Tp`, with `k`
/// from [`waves::dispersion::wavenumber`] under `depth`. Deep water: `g Tp² / 2π` (351.1 m at
/// Tp = 15 s). NaN for invalid input.
pub fn peak_wavelength(tp: f64, depth: Depth) -> f64 {
    let k = waves::dispersion::wavenumber(2.0 * std::f64::consts::PI / tp, depth);
    2.0 * std::f64::consts::PI / k
}

impl ProbeLayout {
    /// `count` probes on the centreline from body x = `aft` to `fwd` (m, forward +, relative to
    /// the CG, `aft ≤ fwd`): one probe at the CG (offset 0, whatever the extents) for
    /// `count = 1`; otherwise equally spaced with both ends included. Odd counts with symmetric
    /// extents (the paper's 3, 9, 27) have a probe exactly at the CG.
    pub fn uniform(count: usize, aft: f64, fwd: f64) -> Result<Self, ProbeError> {
        if count == 0 || count > MAX_PROBES {
            return Err(config_err(
                "count",
                format!("must be 1 to {MAX_PROBES}, got {count}"),
            ));
        }
        if count == 1 {
            return Ok(Self::centreline(vec![0.0]));
        }
        for (key, v) in [("aft_m", aft), ("fwd_m", fwd)] {
            if !v.is_finite() {
                return Err(config_err(key, format!("must be finite, got {v}")));
            }
        }
        if aft > fwd {
            return Err(config_err(
                "aft_m",
                format!("must not be forward of fwd_m: aft_m = {aft} m, fwd_m = {fwd} m"),
            ));
        }
        let last = (count - 1) as f64;
        // aft (1 − s) + fwd s: both ends exact and, for symmetric extents, the middle exactly 0.
        let offsets = (0..count)
            .map(|i| {
                let s = i as f64 / last;
                aft * (1.0 - s) + fwd * s
            })
            .collect();
        Ok(Self::centreline(offsets))
    }

    /// Probes on the centreline at body x `offsets` (m).
    pub fn centreline(offsets: Vec<f64>) -> Self {
        Self {
            offsets,
            lateral: Vec::new(),
        }
    }

    /// A grid: `lines` copies of [`ProbeLayout::uniform`]`(count, aft, fwd)` side by side,
    /// equally spaced in body y over `±half_width` (m; both sides included), line by line from
    /// starboard (−y) to port. `lines = 1` is the centreline line alone.
    pub fn grid(
        count: usize,
        aft: f64,
        fwd: f64,
        lines: usize,
        half_width: f64,
    ) -> Result<Self, ProbeError> {
        let line = Self::uniform(count, aft, fwd)?;
        if lines == 0 || lines * line.len() > MAX_PROBES {
            return Err(config_err(
                "lines",
                format!(
                    "must be 1 to {} for {} probes a line, got {lines}",
                    MAX_PROBES / line.len(),
                    line.len()
                ),
            ));
        }
        if lines == 1 {
            return Ok(line);
        }
        if !(half_width.is_finite() && half_width > 0.0) {
            return Err(config_err(
                "half_width_m",
                format!("must be finite and > 0 with {lines} lines, got {half_width}"),
            ));
        }
        let last = (lines - 1) as f64;
        let mut out = Self {
            offsets: Vec::with_capacity(lines * line.len()),
            lateral: Vec::with_capacity(lines * line.len()),
        };
        for j in 0..lines {
            let s = j as f64 / last;
            let y = -half_width * (1.0 - s) + half_width * s;
            out.offsets.extend_from_slice(&line.offsets);
            out.lateral.extend(std::iter::repeat_n(y, line.len()));
        }
        Ok(out)
    }

    /// Body y of probe `i` (m): 0 on a centreline layout.
    pub fn lateral_of(&self, i: usize) -> f64 {
        self.lateral.get(i).copied().unwrap_or(0.0)
    }

    /// The layout's lines: maximal runs of consecutive probes at one lateral offset.
    pub(crate) fn lines(&self) -> Vec<Line> {
        let mut out = Vec::new();
        let mut start = 0;
        for i in 1..=self.offsets.len() {
            if i == self.offsets.len() || self.lateral_of(i) != self.lateral_of(start) {
                out.push(Line {
                    start,
                    end: i,
                    y: self.lateral_of(start),
                    uniform: uniform_spacing(&self.offsets[start..i]),
                });
                start = i;
            }
        }
        out
    }

    /// The layout's earth positions at `pose`, probe by probe.
    pub fn earth_points(&self, pose: Pose) -> impl Iterator<Item = (f64, f64)> + '_ {
        (0..self.offsets.len())
            .map(move |i| crate::frame::to_earth(pose, self.offsets[i], self.lateral_of(i)))
    }

    /// The paper's layout: `count` probes over ±λp/2 about the CG, λp = [`peak_wavelength`].
    pub fn paper(count: usize, tp: f64, depth: Depth) -> Result<Self, ProbeError> {
        ProbeConfig::new(count).layout(tp, depth)
    }

    /// Number of probes K.
    pub fn len(&self) -> usize {
        self.offsets.len()
    }

    /// True when the layout has no probes (never for a validated layout).
    pub fn is_empty(&self) -> bool {
        self.offsets.is_empty()
    }

    /// Checks the layout: 1 to [`MAX_PROBES`] finite offsets, and `lateral` empty or one
    /// finite value per probe (e.g. after reading `model.json`).
    pub fn validate(&self) -> Result<(), ProbeError> {
        let n = self.offsets.len();
        if n == 0 || n > MAX_PROBES {
            return Err(ProbeError::Layout {
                reason: format!("must have 1 to {MAX_PROBES} probes, has {n}"),
            });
        }
        if !self.lateral.is_empty() && self.lateral.len() != n {
            return Err(ProbeError::Layout {
                reason: format!(
                    "lateral has {} values for {n} offsets (need none or one per probe)",
                    self.lateral.len()
                ),
            });
        }
        for (name, values) in [("offsets", &self.offsets), ("lateral", &self.lateral)] {
            if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(ProbeError::Layout {
                    reason: format!("{name}[{i}] is not finite ({v})"),
                });
            }
        }
        Ok(())
    }
}

/// The probe layout as configured (TOML `[probes]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeConfig {
    /// Number of probes K (1 to [`MAX_PROBES`]). Paper: 1, 3, 9, 27. Required.
    pub count: usize,
    /// Half the extent of the layout, in nominal wavelengths λp (from the sea's Tp): the probes
    /// span ±`half_extent_wavelengths` · λp about the CG. Finite, ≥ 0. Default 0.5 (±λp/2).
    #[serde(default = "default_half_extent")]
    pub half_extent_wavelengths: f64,
    /// Body x of the aftmost probe (m, forward +, so negative aft of the CG); overrides the
    /// aft extent. Default: −`half_extent_wavelengths` · λp.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub aft_m: Option<f64>,
    /// Body x of the foremost probe (m, forward +); overrides the forward extent. Default:
    /// +`half_extent_wavelengths` · λp.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fwd_m: Option<f64>,
    /// Lines of `count` probes side by side (a grid; `count · lines` inputs), equally spaced
    /// over ±`half_width_m` in body y. Default 1: the centreline line alone.
    #[serde(default = "default_lines")]
    pub lines: usize,
    /// Half the grid's width (m, > 0 with more than one line). Default 0.
    #[serde(default)]
    pub half_width_m: f64,
}

fn default_lines() -> usize {
    1
}

fn default_half_extent() -> f64 {
    0.5
}

impl ProbeConfig {
    /// `count` probes with the default extents (±λp/2).
    pub fn new(count: usize) -> Self {
        Self {
            count,
            half_extent_wavelengths: default_half_extent(),
            aft_m: None,
            fwd_m: None,
            lines: default_lines(),
            half_width_m: 0.0,
        }
    }

    /// The layout for a sea of peak period `tp` (s) under `depth`. λp is only needed (and
    /// `tp` only checked) when an extent is not overridden and `count > 1`. Errors name the key.
    pub fn layout(&self, tp: f64, depth: Depth) -> Result<ProbeLayout, ProbeError> {
        let h = self.half_extent_wavelengths;
        if !(h.is_finite() && h >= 0.0) {
            return Err(config_err(
                "half_extent_wavelengths",
                format!("must be finite and ≥ 0, got {h}"),
            ));
        }
        let needs_lambda = self.count > 1 && (self.aft_m.is_none() || self.fwd_m.is_none());
        let half = if needs_lambda {
            let lambda = peak_wavelength(tp, depth);
            if !(tp.is_finite() && tp > 0.0 && lambda.is_finite() && lambda > 0.0) {
                return Err(config_err(
                    "tp",
                    format!("peak period must be finite and > 0 s (with a valid depth), got {tp}"),
                ));
            }
            h * lambda
        } else {
            0.0
        };
        ProbeLayout::grid(
            self.count,
            self.aft_m.unwrap_or(-half),
            self.fwd_m.unwrap_or(half),
            self.lines,
            self.half_width_m,
        )
    }
}

/// A component with its wavenumber vector precomputed.
#[derive(Debug, Clone, Copy)]
struct Wave {
    amplitude: f64,
    omega: f64,
    kx: f64,
    ky: f64,
    phase: f64,
}

fn waves_of(field: &WaveField) -> Vec<Wave> {
    field
        .components
        .iter()
        .map(|c| {
            let (sin, cos) = c.direction.sin_cos();
            Wave {
                amplitude: c.amplitude,
                omega: c.omega,
                kx: c.k * cos,
                ky: c.k * sin,
                phase: c.phase,
            }
        })
        .collect()
}

/// `Some((first offset, spacing))` when `offsets` are equally spaced (within 1e-12 relative),
/// as every [`ProbeLayout::uniform`] layout is.
fn uniform_spacing(offsets: &[f64]) -> Option<(f64, f64)> {
    let (&first, &last) = (offsets.first()?, offsets.last()?);
    if offsets.len() < 3 {
        return None;
    }
    let step = (last - first) / (offsets.len() - 1) as f64;
    let scale = first.abs().max(last.abs()).max(1.0);
    offsets
        .iter()
        .enumerate()
        .all(|(i, &o)| (o - (first + i as f64 * step)).abs() <= 1e-12 * scale)
        .then_some((first, step))
}

fn sample_waves(
    waves: &[Wave],
    offsets: &[f64],
    lines: &[Line],
    pose: Pose,
    t: f64,
    out: &mut [f64],
) {
    out.fill(0.0);
    let (s, c) = pose.yaw.sin_cos();
    for w in waves {
        // Phase at the frame origin, and its rates along the body x and y axes: the probe at
        // (o, y) sits at x_E + R_E (o, y) = (x + o cos ψ − y sin ψ, y + o sin ψ + y cos ψ).
        let base = w.omega * t - (w.kx * pose.x + w.ky * pose.y) + w.phase;
        let along = w.kx * c + w.ky * s;
        let across = w.ky * c - w.kx * s;
        for line in lines {
            let base = base - across * line.y;
            let out = &mut out[line.start..line.end];
            if let Some((first, step)) = line.uniform {
                // Equally spaced probes: the phase falls by `along · step` from one to the
                // next, so rotate (cos, sin) by that angle instead of calling cos per probe
                // (two sin_cos per component and line instead of K cos; the rounding grows as
                // K · 1e-16, far below 1e-9).
                let (mut sn, mut cs) = (base - along * first).sin_cos();
                let (sd, cd) = (along * step).sin_cos();
                for eta in out.iter_mut() {
                    *eta += w.amplitude * cs;
                    (cs, sn) = (cs * cd + sn * sd, sn * cd - cs * sd);
                }
            } else {
                for (eta, &o) in out.iter_mut().zip(&offsets[line.start..line.end]) {
                    *eta += w.amplitude * (base - along * o).cos();
                }
            }
        }
    }
}

/// The elevations (m) of one time step into `out` (length K): `η_k(t)` of the probes of
/// `layout` moving with a frame at `pose` at data time `t` (s). No allocation beyond the
/// per-call component table; for many steps use [`elevations_f64`].
pub fn sample_into(
    field: &WaveField,
    layout: &ProbeLayout,
    pose: Pose,
    t: f64,
    out: &mut [f64],
) -> Result<(), ProbeError> {
    if out.len() != layout.len() {
        return Err(ProbeError::Layout {
            reason: format!(
                "output has room for {} probes, layout has {}",
                out.len(),
                layout.len()
            ),
        });
    }
    sample_waves(
        &waves_of(field),
        &layout.offsets,
        &layout.lines(),
        pose,
        t,
        out,
    );
    Ok(())
}

/// The paper's `η_k(x_E, R_E, t) = Σ_n a_n cos(ω_n t − k_n · (x_E(t) + R_E(t) x_k) + φ_n)` for
/// every probe `x_k = (offset_k, lateral_k)` (body axes) of `layout` along the frame `poses` at data
/// times `times` (s): `[T × K]` row-major, `out[t * K + k]` (m), in f64.
pub fn elevations_f64(
    field: &WaveField,
    layout: &ProbeLayout,
    poses: &[Pose],
    times: &[f64],
) -> Result<Vec<f64>, ProbeError> {
    if poses.len() != times.len() {
        return Err(ProbeError::LengthMismatch {
            poses: poses.len(),
            times: times.len(),
        });
    }
    let k = layout.len();
    let waves = waves_of(field);
    let mut out = vec![0.0; poses.len() * k];
    if k == 0 {
        return Ok(out);
    }
    let lines = layout.lines();
    for ((row, &pose), &t) in out.chunks_exact_mut(k).zip(poses).zip(times) {
        sample_waves(&waves, &layout.offsets, &lines, pose, t, row);
    }
    Ok(out)
}

/// [`elevations_f64`] cast to f32 (the network's input precision).
pub fn elevations(
    field: &WaveField,
    layout: &ProbeLayout,
    poses: &[Pose],
    times: &[f64],
) -> Result<Vec<f32>, ProbeError> {
    Ok(elevations_f64(field, layout, poses, times)?
        .into_iter()
        .map(|v| v as f32)
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::to_earth;
    use crate::waves::{SeaConfig, Spectrum, realise};

    /// λp for Tp = 15 s in deep water: g Tp² / 2π = 9.80665 · 225 / 2π = 351.17 m.
    const LAMBDA_15: f64 = 9.80665 * 225.0 / (2.0 * std::f64::consts::PI);

    #[test]
    fn peak_wavelength_deep_water() {
        let l = peak_wavelength(15.0, Depth::Deep);
        assert!((l - LAMBDA_15).abs() < 1e-9, "{l}");
        assert!((l - 351.1).abs() < 0.1, "{l}");
        // Finite depth shortens the wave (ω² = g k tanh kh: larger k at the same ω).
        assert!(peak_wavelength(15.0, Depth::Finite { h: 50.0 }) < l);
    }

    #[test]
    fn paper_layouts_have_the_documented_positions() {
        let h = LAMBDA_15 / 2.0; // 175.6 m
        for (count, step) in [(1, 0.0), (3, h), (9, h / 4.0), (27, h / 13.0)] {
            let l = ProbeLayout::paper(count, 15.0, Depth::Deep).unwrap();
            assert_eq!(l.len(), count);
            if count == 1 {
                assert_eq!(l.offsets, vec![0.0]);
                continue;
            }
            for (i, &o) in l.offsets.iter().enumerate() {
                let want = -h + i as f64 * step;
                assert!(
                    (o - want).abs() < 1e-9,
                    "K = {count}, probe {i}: {o} vs {want}"
                );
            }
            // Both ends exact and symmetric.
            let lp = peak_wavelength(15.0, Depth::Deep);
            assert_eq!(l.offsets[0], -0.5 * lp);
            assert_eq!(l.offsets[count - 1], 0.5 * lp);
            // The CG is a probe, exactly.
            assert_eq!(l.offsets[count / 2], 0.0);
        }
        // K = 3 at (−175.6, 0, 175.6) m.
        let l3 = ProbeLayout::paper(3, 15.0, Depth::Deep).unwrap();
        assert!((l3.offsets[2] - 175.6).abs() < 0.05);
    }

    #[test]
    fn uniform_and_config_validation_name_the_key() {
        let e = ProbeLayout::uniform(0, -1.0, 1.0).unwrap_err();
        assert!(e.to_string().starts_with("probes: count:"), "{e}");
        let e = ProbeLayout::uniform(3, 1.0, -1.0).unwrap_err();
        assert!(e.to_string().starts_with("probes: aft_m:"), "{e}");
        let e = ProbeLayout::uniform(3, f64::NAN, 1.0).unwrap_err();
        assert!(e.to_string().starts_with("probes: aft_m:"), "{e}");
        assert_eq!(
            ProbeLayout::uniform(2, -10.0, 30.0).unwrap().offsets,
            vec![-10.0, 30.0]
        );
        let mut cfg = ProbeConfig::new(9);
        cfg.half_extent_wavelengths = -0.1;
        let e = cfg.layout(15.0, Depth::Deep).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("probes: half_extent_wavelengths:"),
            "{e}"
        );
        let e = ProbeConfig::new(9).layout(0.0, Depth::Deep).unwrap_err();
        assert!(e.to_string().starts_with("probes: tp:"), "{e}");
        // Overridden extents need no Tp.
        cfg = ProbeConfig {
            count: 5,
            half_extent_wavelengths: 0.5,
            aft_m: Some(-40.0),
            fwd_m: Some(80.0),
            ..ProbeConfig::new(5)
        };
        assert_eq!(
            cfg.layout(f64::NAN, Depth::Deep).unwrap().offsets,
            vec![-40.0, -10.0, 20.0, 50.0, 80.0]
        );
        // A single probe is at the CG whatever the extents.
        assert_eq!(
            ProbeConfig::new(1)
                .layout(f64::NAN, Depth::Deep)
                .unwrap()
                .offsets,
            vec![0.0]
        );
        // TOML: unknown keys are rejected, defaults filled in.
        let c: ProbeConfig = toml::from_str("count = 27").unwrap();
        assert_eq!(c, ProbeConfig::new(27));
        assert!(toml::from_str::<ProbeConfig>("count = 3\nextent = 1.0").is_err());
        assert!(ProbeLayout::centreline(vec![]).validate().is_err());
        assert!(
            ProbeLayout::centreline(vec![f64::INFINITY])
                .validate()
                .is_err()
        );
        let mut bad = ProbeLayout::grid(3, -10.0, 10.0, 2, 5.0).unwrap();
        bad.lateral.pop();
        let e = bad.validate().unwrap_err().to_string();
        assert!(e.contains("lateral has 5 values for 6 offsets"), "{e}");
        bad.lateral.push(f64::NAN);
        let e = bad.validate().unwrap_err().to_string();
        assert!(e.contains("lateral[5] is not finite"), "{e}");
    }

    #[test]
    fn grids_are_lines_side_by_side_and_name_their_keys() {
        let g = ProbeLayout::grid(3, -10.0, 10.0, 3, 20.0).unwrap();
        assert_eq!(g.offsets, [-10.0, 0.0, 10.0].repeat(3));
        assert_eq!(
            g.lateral,
            vec![-20.0, -20.0, -20.0, 0.0, 0.0, 0.0, 20.0, 20.0, 20.0]
        );
        let lines = g.lines();
        assert_eq!(lines.len(), 3);
        assert_eq!((lines[2].start, lines[2].end, lines[2].y), (6, 9, 20.0));
        assert_eq!(lines[1].uniform, Some((-10.0, 10.0)));
        // One line is the centreline layout, with no lateral values written.
        assert_eq!(
            ProbeLayout::grid(3, -10.0, 10.0, 1, 0.0).unwrap(),
            ProbeLayout::uniform(3, -10.0, 10.0).unwrap()
        );
        let e = ProbeLayout::grid(3, -10.0, 10.0, 2, 0.0).unwrap_err();
        assert!(e.to_string().starts_with("probes: half_width_m:"), "{e}");
        let e = ProbeLayout::grid(27, -10.0, 10.0, 0, 5.0).unwrap_err();
        assert!(e.to_string().starts_with("probes: lines:"), "{e}");
        let e = ProbeLayout::grid(27, -10.0, 10.0, 40, 5.0).unwrap_err();
        assert!(e.to_string().contains("must be 1 to 37"), "{e}");
        let c: ProbeConfig = toml::from_str(
            "count = 21\naft_m = -160.0\nfwd_m = 160.0\nlines = 3\nhalf_width_m = 30.0",
        )
        .unwrap();
        let l = c.layout(f64::NAN, Depth::Deep).unwrap();
        assert_eq!(l.len(), 63);
        assert_eq!((l.lateral_of(0), l.lateral_of(62)), (-30.0, 30.0));
        // A model.json of a centreline layout reads and writes without `lateral`.
        let json = serde_json::to_string(&ProbeLayout::uniform(3, -1.0, 1.0).unwrap()).unwrap();
        assert!(!json.contains("lateral"), "{json}");
        let back: ProbeLayout = serde_json::from_str(&json).unwrap();
        assert!(back.lateral.is_empty());
    }

    fn sea() -> WaveField {
        let cfg = SeaConfig::new(Spectrum::Bretschneider { hs: 5.0, tp: 15.0 }, 135.0);
        realise(&cfg, 0.3, 11).unwrap()
    }

    #[test]
    fn elevations_equal_the_field_at_the_rotated_probe_points() {
        let field = sea();
        // Far from the origin and late, where phases are large (k x ~ 10³ rad).
        let poses: Vec<Pose> = (0..25)
            .map(|i| {
                let t = i as f64 * 0.5;
                Pose {
                    x: 3500.0 + 10.0 * t,
                    y: -300.0 + 0.4 * t,
                    yaw: 0.3 + 0.02 * t,
                }
            })
            .collect();
        let times: Vec<f64> = (0..25).map(|i| 350.0 + i as f64 * 0.5).collect();
        let layouts = [
            ProbeLayout::paper(1, 15.0, Depth::Deep).unwrap(),
            ProbeLayout::paper(9, 15.0, Depth::Deep).unwrap(),
            ProbeLayout::paper(27, 15.0, Depth::Deep).unwrap(),
            // Not equally spaced: the direct path.
            ProbeLayout::centreline(vec![-100.0, -3.0, 0.0, 40.0, 170.0]),
            // A grid: lines across the ship.
            ProbeLayout::grid(9, -120.0, 120.0, 3, 40.0).unwrap(),
        ];
        for layout in &layouts {
            let k = layout.len();
            let eta = elevations_f64(&field, layout, &poses, &times).unwrap();
            assert_eq!(eta.len(), 25 * k);
            let mut max_err: f64 = 0.0;
            for (t, (pose, &time)) in poses.iter().zip(&times).enumerate() {
                for (j, &o) in layout.offsets.iter().enumerate() {
                    let (x, y) = to_earth(*pose, o, layout.lateral_of(j));
                    let want = field.elevation(x, y, time);
                    max_err = max_err.max((eta[t * k + j] - want).abs());
                }
            }
            assert!(max_err < 1e-9, "K = {k}: {max_err}");
            let f32s = elevations(&field, layout, &poses, &times).unwrap();
            assert!(
                f32s.iter()
                    .zip(&eta)
                    .all(|(a, b)| (*a as f64 - b).abs() < 1e-5)
            );
            let mut row = vec![0.0; k];
            sample_into(&field, layout, poses[7], times[7], &mut row).unwrap();
            assert_eq!(row, eta[7 * k..8 * k]);
        }
        let layout = &layouts[1];
        assert!(elevations(&field, layout, &poses[..3], &times).is_err());
        assert!(sample_into(&field, layout, poses[0], 0.0, &mut [0.0; 3]).is_err());
        assert_eq!(uniform_spacing(&layouts[3].offsets), None);
        assert!(uniform_spacing(&layouts[2].offsets).is_some());
    }
}
