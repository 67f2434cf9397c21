//! The wave-radar scan: a sector of one rotation of a wave radar per message (the `/wave_scan`
//! channel and its iceoryx2 payload). Splitting a radar's sweep into messages and reassembling
//! received sectors into whole rotations is the physics' (`shipcast_core::waves::wire`).
//!
//! Payload [`WaveScan`] (`#[repr(C)]`, `ZeroCopySend`, type name `shipcast::WaveScan.v1`): a
//! header (return kind, antenna height, the range cells' geometry, which rotation and which
//! rays of it), up to [`MAX_SCAN_RAYS`] rays ([`ScanRay`]: time, bearing, earth azimuth and the
//! antenna's earth position) and up to [`MAX_SCAN_VALUES`] `f32` returns, ray by ray, near to
//! far. A cell's range is implicit, `range_min_m + (j + ½) range_cell_m`; its azimuth and time
//! are its ray's. A shadowed (or otherwise absent) cell is NaN in the payload and listed in the ray's `shadowed`
//! indices (its value 0) in the JSON twin [`WaveScanJson`] (described by [`WAVE_SCAN_SCHEMA`]);
//! an infinite value is invalid.
//!
//! Why a sector per message, not a rotation: iceoryx2 preallocates every sample a service can
//! hold (about 300 per publisher with the settings of `docs/payloads.md`), so the payload size
//! is multiplied by that; a default rotation (360 rays × 226 cells) as `f32` is 325 kB, which
//! would pin ~100 MB of shared memory per publisher, against ~21 MB for this 70 kB payload
//! (the size of `Operability`). A default rotation goes in 5 messages of 72 rays (0.4 s each),
//! each published as soon as its rays are fired. Values are `f32`: a radar return has far less
//! than 7 significant digits, and it halves the payload and the recording.
//!
//! Owns no I/O.

#[cfg(feature = "iceoryx2")]
use iceoryx2::prelude::*;
use serde::{Deserialize, Serialize};

use super::check::{
    ConversionError, MAX_DIRECTION, MAX_POSITION, ValidationError, check_time, f64_or_null, finite,
    positive, within,
};

/// Version of the wave-scan message this build reads and writes.
pub const WAVE_SCAN_VERSION: u32 = 1;
/// Most rays a wave-scan message holds (payload array length).
pub const MAX_SCAN_RAYS: usize = 128;
/// Most cell values a wave-scan message holds: rays × cells per ray (payload array length).
pub const MAX_SCAN_VALUES: usize = 16_384;
/// Largest magnitude of a returned value (m for elevation, - for tilt; noise included).
pub const MAX_SCAN_VALUE: f64 = 1000.0;
/// Largest antenna height accepted (m).
pub const MAX_ANTENNA_HEIGHT: f64 = 1000.0;
/// Largest range accepted (m): inner edge and cell size alike.
pub const MAX_SCAN_RANGE: f64 = 100_000.0;
/// Longest a message may span (s): its first ray at most this long before its `t`.
pub const MAX_SCAN_SPAN_S: f64 = 60.0;
/// `WaveScan::kind` of an elevation radar (values in m).
pub const SCAN_KIND_ELEVATION: u32 = 0;
/// `WaveScan::kind` of a tilt-modulated radar (values `max(0, n·u)`, dimensionless).
pub const SCAN_KIND_TILT: u32 = 1;
/// JSON Schema (draft 2020-12) of the `/wave_scan` channel's messages ([`WaveScanJson`]).
pub const WAVE_SCAN_SCHEMA: &str = include_str!("../schemas/wave_scan.schema.json");
/// Schema name of [`WAVE_SCAN_SCHEMA`].
pub const WAVE_SCAN_SCHEMA_NAME: &str = "shipcast.WaveScan.v1";

/// One ray of a scan (iceoryx2 payload element, 40 bytes).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("shipcast::ScanRay.v1")
)]
#[repr(C)]
pub struct ScanRay {
    /// Data time at which the ray was fired (s).
    pub t: f64,
    /// Bearing (rad, clockwise from the bow).
    pub bearing: f64,
    /// Earth azimuth of the look direction (rad, counter-clockwise from earth x).
    pub azimuth: f64,
    /// The antenna's earth position at `t` (m).
    pub x: f64,
    pub y: f64,
}

impl ScanRay {
    /// A zero ray (fills the unused slots of a payload).
    pub const ZERO: Self = Self {
        t: 0.0,
        bearing: 0.0,
        azimuth: 0.0,
        x: 0.0,
        y: 0.0,
    };
}

/// A sector of one radar rotation at data time `t` (iceoryx2 payload, 70 728 bytes).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("shipcast::WaveScan.v1")
)]
#[repr(C)]
pub struct WaveScan {
    /// Message format version, [`WAVE_SCAN_VERSION`].
    pub version: u32,
    /// What the values are: [`SCAN_KIND_ELEVATION`] or [`SCAN_KIND_TILT`].
    pub kind: u32,
    /// Sequence number of the publisher.
    pub seq: u64,
    /// Data time of the message (s): its last ray's time.
    pub t: f64,
    /// Index of the rotation the rays belong to (increasing; one rotation spans messages).
    pub rotation: u64,
    /// Antenna height above the mean waterline (m).
    pub height_m: f64,
    /// Inner edge of the first range cell (m) and the cell size (m).
    pub range_min_m: f64,
    pub range_cell_m: f64,
    /// Index within the rotation of this message's first ray.
    pub first_ray: u32,
    /// Rays in the whole rotation (all its messages).
    pub rotation_rays: u32,
    /// Valid entries of `rays` (at most [`MAX_SCAN_RAYS`]).
    pub ray_count: u32,
    /// Range cells per ray; `ray_count × cell_count` ≤ [`MAX_SCAN_VALUES`].
    pub cell_count: u32,
    /// The rays in firing order; the first `ray_count` are valid, the rest zero.
    pub rays: [ScanRay; MAX_SCAN_RAYS],
    /// Value of cell `j` of ray `i` at `i · cell_count + j`; NaN where shadowed; the first
    /// `ray_count × cell_count` are valid, the rest zero.
    pub values: [f32; MAX_SCAN_VALUES],
}

impl Default for WaveScan {
    fn default() -> Self {
        Self {
            version: WAVE_SCAN_VERSION,
            kind: SCAN_KIND_ELEVATION,
            seq: 0,
            t: 0.0,
            rotation: 0,
            height_m: 0.0,
            range_min_m: 0.0,
            range_cell_m: 0.0,
            first_ray: 0,
            rotation_rays: 0,
            ray_count: 0,
            cell_count: 0,
            rays: [ScanRay::ZERO; MAX_SCAN_RAYS],
            values: [0.0; MAX_SCAN_VALUES],
        }
    }
}

impl WaveScan {
    /// Checks a received payload: the counts and kind, then everything
    /// [`WaveScanJson::validate`] does.
    pub fn validate(&self) -> Result<(), ValidationError> {
        ValidationError::check_version(self.version, WAVE_SCAN_VERSION)?;
        check_counts(self.ray_count as usize, self.cell_count as usize)?;
        if kind_of(self.kind).is_none() {
            return Err(ValidationError::Shape {
                field: "kind".into(),
                reason: format!(
                    "{} is unknown ({SCAN_KIND_ELEVATION} elevation, {SCAN_KIND_TILT} tilt)",
                    self.kind
                ),
            });
        }
        WaveScanJson::from(self).validate()
    }

    /// Writes `json` into this (loaned) payload in place. Fails on an unknown version or more
    /// rays or values than the payload holds.
    pub fn fill_from(&mut self, json: &WaveScanJson) -> Result<(), ConversionError> {
        ConversionError::check_version("wave_scan", json.version, WAVE_SCAN_VERSION)?;
        let (rays, cells) = (json.rays.len(), json.cells as usize);
        let capacity = |what: &str, count, max| ConversionError::Capacity {
            message: "wave_scan",
            what: what.to_owned(),
            count,
            max,
        };
        if rays > MAX_SCAN_RAYS {
            return Err(capacity("rays", rays, MAX_SCAN_RAYS));
        }
        if rays.saturating_mul(cells) > MAX_SCAN_VALUES {
            return Err(capacity(
                "rays × cells",
                rays.saturating_mul(cells),
                MAX_SCAN_VALUES,
            ));
        }
        if let Some((i, r)) = json
            .rays
            .iter()
            .enumerate()
            .find(|(_, r)| r.values.len() != cells)
        {
            return Err(capacity(
                &format!("rays[{i}].values (cells = {cells})"),
                r.values.len(),
                cells,
            ));
        }
        self.version = json.version;
        self.kind = match json.kind {
            ReturnKind::Elevation => SCAN_KIND_ELEVATION,
            ReturnKind::Tilt => SCAN_KIND_TILT,
        };
        self.seq = json.seq;
        self.t = json.t;
        self.rotation = json.rotation;
        self.height_m = json.height_m;
        self.range_min_m = json.range_min_m;
        self.range_cell_m = json.range_cell_m;
        self.first_ray = json.first_ray;
        self.rotation_rays = json.rotation_rays;
        self.ray_count = rays as u32;
        self.cell_count = cells as u32;
        self.rays = [ScanRay::ZERO; MAX_SCAN_RAYS];
        self.values = [0.0; MAX_SCAN_VALUES];
        for (i, r) in json.rays.iter().enumerate() {
            self.rays[i] = ScanRay {
                t: r.t,
                bearing: r.bearing,
                azimuth: r.azimuth,
                x: r.x,
                y: r.y,
            };
            for (slot, v) in self.values[i * cells..(i + 1) * cells]
                .iter_mut()
                .zip(&r.values)
            {
                *slot = *v;
            }
            for &j in &r.shadowed {
                if let Some(slot) = self.values.get_mut(i * cells + j as usize)
                    && (j as usize) < cells
                {
                    *slot = f32::NAN;
                }
            }
        }
        Ok(())
    }
}

/// What a scan's values are: a wave radar's return kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReturnKind {
    /// The elevation `η` (m) plus noise.
    Elevation,
    /// The tilt-modulated return `max(0, n·u)` (-) plus noise.
    Tilt,
}

fn kind_of(kind: u32) -> Option<ReturnKind> {
    match kind {
        SCAN_KIND_ELEVATION => Some(ReturnKind::Elevation),
        SCAN_KIND_TILT => Some(ReturnKind::Tilt),
        _ => None,
    }
}

fn check_counts(rays: usize, cells: usize) -> Result<(), ValidationError> {
    if rays > MAX_SCAN_RAYS {
        return Err(ValidationError::TooManySamples {
            count: rays,
            max: MAX_SCAN_RAYS,
        });
    }
    if rays.saturating_mul(cells) > MAX_SCAN_VALUES {
        return Err(ValidationError::TooManySamples {
            count: rays.saturating_mul(cells),
            max: MAX_SCAN_VALUES,
        });
    }
    Ok(())
}

/// One ray of a [`WaveScanJson`]; same meaning as [`ScanRay`] plus its cells' values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScanRayJson {
    /// Data time at which the ray was fired (s).
    #[serde(deserialize_with = "f64_or_null")]
    pub t: f64,
    /// Bearing (rad, clockwise from the bow).
    #[serde(deserialize_with = "f64_or_null")]
    pub bearing: f64,
    /// Earth azimuth of the look direction (rad, counter-clockwise from earth x).
    #[serde(deserialize_with = "f64_or_null")]
    pub azimuth: f64,
    /// The antenna's earth position (m).
    #[serde(deserialize_with = "f64_or_null")]
    pub x: f64,
    #[serde(deserialize_with = "f64_or_null")]
    pub y: f64,
    /// Per range cell, near to far: the return; 0 where shadowed.
    pub values: Vec<f32>,
    /// The shadowed cells' indices, ascending (JSON has no NaN, and the viewers refuse a
    /// `["number", "null"]` array, `tests/schemas/`).
    pub shadowed: Vec<u32>,
}

impl ScanRayJson {
    /// The value of each cell, `None` where shadowed (indices past the values are ignored).
    pub fn cells(&self) -> Vec<Option<f64>> {
        let mut out: Vec<Option<f64>> = self.values.iter().map(|v| Some(f64::from(*v))).collect();
        for &j in &self.shadowed {
            if let Some(slot) = out.get_mut(j as usize) {
                *slot = None;
            }
        }
        out
    }

    /// A ray of `values` (`None` where shadowed, stored as `f32`).
    pub fn of_cells(
        t: f64,
        bearing: f64,
        azimuth: f64,
        x: f64,
        y: f64,
        values: impl Iterator<Item = Option<f32>>,
    ) -> Self {
        let mut ray = Self {
            t,
            bearing,
            azimuth,
            x,
            y,
            values: Vec::new(),
            shadowed: Vec::new(),
        };
        for (j, v) in values.enumerate() {
            match v {
                Some(v) => ray.values.push(v),
                None => {
                    ray.values.push(0.0);
                    ray.shadowed.push(j as u32);
                }
            }
        }
        ray
    }
}

/// JSON twin of [`WaveScan`]: a `/wave_scan` message in a voyage ([`WAVE_SCAN_SCHEMA`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaveScanJson {
    /// Message format version, [`WAVE_SCAN_VERSION`].
    pub version: u32,
    /// Sequence number.
    pub seq: u64,
    /// Data time of the message (s): its last ray's time.
    #[serde(deserialize_with = "f64_or_null")]
    pub t: f64,
    /// What the values are.
    pub kind: ReturnKind,
    /// Index of the rotation.
    pub rotation: u64,
    /// Index within the rotation of the first ray, and the rotation's rays in all.
    pub first_ray: u32,
    pub rotation_rays: u32,
    /// Antenna height (m).
    #[serde(deserialize_with = "f64_or_null")]
    pub height_m: f64,
    /// Inner edge of the first cell (m) and the cell size (m).
    #[serde(deserialize_with = "f64_or_null")]
    pub range_min_m: f64,
    #[serde(deserialize_with = "f64_or_null")]
    pub range_cell_m: f64,
    /// Range cells per ray.
    pub cells: u32,
    /// The rays, in firing order.
    pub rays: Vec<ScanRayJson>,
}

impl WaveScanJson {
    /// Checks the version, the counts, the geometry (antenna height, range cells), that every
    /// number is finite and within its bounds, ray times not negative, strictly ascending, not
    /// after `t` and at most [`MAX_SCAN_SPAN_S`] before it, every ray with `cells` values and
    /// the rays within the rotation. The error names the field: "rays[3].values[17] is inf".
    pub fn validate(&self) -> Result<(), ValidationError> {
        ValidationError::check_version(self.version, WAVE_SCAN_VERSION)?;
        check_time(self.t)?;
        let cells = self.cells as usize;
        check_counts(self.rays.len(), cells)?;
        let shape = |field: &str, reason: String| ValidationError::Shape {
            field: field.to_owned(),
            reason,
        };
        if self.rays.is_empty() || cells == 0 {
            return Err(shape(
                "rays",
                format!(
                    "{} rays of {cells} cells: a scan holds at least one cell",
                    self.rays.len()
                ),
            ));
        }
        positive("height_m", self.height_m)?;
        within("height_m", self.height_m, 0.0, MAX_ANTENNA_HEIGHT, "m")?;
        within("range_min_m", self.range_min_m, 0.0, MAX_SCAN_RANGE, "m")?;
        positive("range_cell_m", self.range_cell_m)?;
        within("range_cell_m", self.range_cell_m, 0.0, MAX_SCAN_RANGE, "m")?;
        let end = u64::from(self.first_ray) + self.rays.len() as u64;
        if end > u64::from(self.rotation_rays) {
            return Err(shape(
                "rotation_rays",
                format!(
                    "rays {}..{end} do not lie in a rotation of {} rays",
                    self.first_ray, self.rotation_rays
                ),
            ));
        }
        let mut previous = f64::NEG_INFINITY;
        for (i, r) in self.rays.iter().enumerate() {
            let name = |f: &'static str| move || format!("rays[{i}].{f}");
            finite(name("t"), r.t)?;
            within(
                name("bearing"),
                r.bearing,
                -MAX_DIRECTION,
                MAX_DIRECTION,
                "rad",
            )?;
            within(
                name("azimuth"),
                r.azimuth,
                -MAX_DIRECTION,
                MAX_DIRECTION,
                "rad",
            )?;
            within(name("x"), r.x, -MAX_POSITION, MAX_POSITION, "m")?;
            within(name("y"), r.y, -MAX_POSITION, MAX_POSITION, "m")?;
            if r.t < 0.0 || r.t <= previous || r.t > self.t || r.t < self.t - MAX_SCAN_SPAN_S {
                return Err(shape(
                    &format!("rays[{i}].t"),
                    format!(
                        "{} s must be >= 0, after the previous ray ({previous} s), not after the \
                         message t = {} s and at most {MAX_SCAN_SPAN_S} s before it",
                        r.t, self.t
                    ),
                ));
            }
            previous = r.t;
            if r.values.len() != cells {
                return Err(shape(
                    &format!("rays[{i}].values"),
                    format!(
                        "{} values, the scan has {cells} cells per ray",
                        r.values.len()
                    ),
                ));
            }
            for (j, v) in r.values.iter().enumerate() {
                let name = || format!("rays[{i}].values[{j}]");
                within(
                    name,
                    f64::from(*v),
                    -MAX_SCAN_VALUE,
                    MAX_SCAN_VALUE,
                    "(m or -)",
                )?;
            }
            let mut last: Option<u32> = None;
            for (n, &j) in r.shadowed.iter().enumerate() {
                if j as usize >= cells || last.is_some_and(|l| j <= l) {
                    return Err(shape(
                        &format!("rays[{i}].shadowed[{n}]"),
                        format!(
                            "cell {j} must be below cells = {cells} and after the previous one \
                             ({last:?}): indices ascending"
                        ),
                    ));
                }
                if r.values[j as usize] != 0.0 {
                    return Err(shape(
                        &format!("rays[{i}].values[{j}]"),
                        format!("{} at a shadowed cell: must be 0", r.values[j as usize]),
                    ));
                }
                last = Some(j);
            }
        }
        Ok(())
    }
}

impl From<&WaveScan> for WaveScanJson {
    /// Infallible: the first `ray_count` rays of `cell_count` values (clamped to the payload's
    /// capacity); NaN values become `null`. An unknown `kind` reads as elevation: call
    /// [`WaveScan::validate`] on a received payload.
    fn from(w: &WaveScan) -> Self {
        let rays = (w.ray_count as usize).min(MAX_SCAN_RAYS);
        let cells = (w.cell_count as usize).min(MAX_SCAN_VALUES / rays.max(1));
        Self {
            version: w.version,
            seq: w.seq,
            t: w.t,
            kind: kind_of(w.kind).unwrap_or(ReturnKind::Elevation),
            rotation: w.rotation,
            first_ray: w.first_ray,
            rotation_rays: w.rotation_rays,
            height_m: w.height_m,
            range_min_m: w.range_min_m,
            range_cell_m: w.range_cell_m,
            cells: cells as u32,
            rays: w.rays[..rays]
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    ScanRayJson::of_cells(
                        r.t,
                        r.bearing,
                        r.azimuth,
                        r.x,
                        r.y,
                        w.values[i * cells..(i + 1) * cells]
                            .iter()
                            .map(|v| (!v.is_nan()).then_some(*v)),
                    )
                })
                .collect(),
        }
    }
}

impl TryFrom<&WaveScanJson> for WaveScan {
    type Error = ConversionError;

    /// Fails on an unknown version or more rays or values than a payload holds.
    fn try_from(json: &WaveScanJson) -> Result<Self, ConversionError> {
        let mut out = WaveScan::default();
        out.fill_from(json)?;
        Ok(out)
    }
}

/// Rays per message for `cells` cells per ray: as many as fit, at most [`MAX_SCAN_RAYS`]
/// (0 if one ray does not fit).
pub fn rays_per_message(cells: usize) -> usize {
    (MAX_SCAN_VALUES / cells.max(1)).min(MAX_SCAN_RAYS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn payload_size_and_layout() {
        assert_eq!(std::mem::size_of::<ScanRay>(), 40);
        assert_eq!(
            std::mem::size_of::<WaveScan>(),
            72 + 40 * MAX_SCAN_RAYS + 4 * MAX_SCAN_VALUES
        );
        assert_eq!(std::mem::size_of::<WaveScan>(), 70_728);
        assert_eq!(std::mem::align_of::<WaveScan>(), 8);
        assert_eq!(std::mem::offset_of!(WaveScan, rays), 72);
    }
}
