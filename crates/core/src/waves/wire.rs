//! The wave types to and from their messages: a [`WaveField`] and its `/wave_field` twin, a
//! sensor's received `/wave_record` batches as the records a reconstruction fits, and a radar
//! [`Sweep`] split into `/wave_scan` messages and reassembled from them. The messages
//! themselves (`shipcast-msg`) know nothing of the physics; this is the one place that
//! converts between the two.

use std::collections::VecDeque;

use shipcast_msg::{
    DepthJson, MAX_SCAN_VALUES, ScanRayJson, WAVE_FIELD_VERSION, WAVE_SCAN_VERSION,
    WaveComponentJson, WaveFieldJson, WaveRecord, WaveRecordJson, WaveSample, WaveScanJson,
    rays_per_message,
};

use super::radar::{RadarRay, Sweep};
use super::{Component, Depth, ElevationRecords, PointRecord, WaveField};

/// The twin of a [`WaveField`] in effect from data time `t` (s), display parameters
/// unknown (set `hs`, `tp`, `heading` afterwards if the spectrum is known).
pub fn field_json(field: &WaveField, seq: u64, t: f64) -> WaveFieldJson {
    WaveFieldJson {
        version: WAVE_FIELD_VERSION,
        seq,
        t,
        depth: match field.depth {
            Depth::Deep => DepthJson::Deep,
            Depth::Finite { h } => DepthJson::Finite { h },
        },
        components: field
            .components
            .iter()
            .map(|c| WaveComponentJson {
                amplitude: c.amplitude,
                omega: c.omega,
                k: c.k,
                direction: c.direction,
                phase: c.phase,
            })
            .collect(),
        hs: None,
        tp: None,
        heading: None,
    }
}

/// The seaway a message describes (drops `t`, `seq` and the display parameters).
impl From<&WaveFieldJson> for WaveField {
    fn from(w: &WaveFieldJson) -> Self {
        Self {
            depth: match w.depth {
                DepthJson::Deep => Depth::Deep,
                DepthJson::Finite { h } => Depth::Finite { h },
            },
            components: w
                .components
                .iter()
                .map(|c| Component {
                    amplitude: c.amplitude,
                    omega: c.omega,
                    k: c.k,
                    direction: c.direction,
                    phase: c.phase,
                })
                .collect(),
        }
    }
}

/// Why [`WaveRecordWindow::records`] cannot build a window.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WindowError {
    /// The grid arguments are unusable.
    #[error("wave-record window: {0}")]
    Grid(String),
    /// No sample lies in the window.
    #[error("wave-record window: no sample in [{start}, {end}] s")]
    Empty { start: f64, end: f64 },
}

/// A rolling window of one sensor's samples, fed with received batches; builds the input of
/// [`super::reconstruct`]. Keeps samples up to `keep_s` (s) older than the newest one.
#[derive(Debug, Clone)]
pub struct WaveRecordWindow {
    keep_s: f64,
    samples: VecDeque<WaveSample>,
}

impl WaveRecordWindow {
    /// An empty window keeping `keep_s` seconds (make it a little longer than the
    /// reconstruction's `window_s`).
    pub fn new(keep_s: f64) -> Self {
        Self {
            keep_s,
            samples: VecDeque::new(),
        }
    }

    /// Number of samples held.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Whether no sample is held.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Adds the samples of a (validated) batch; samples not after the newest held one are
    /// ignored (duplicates, reordering), non-finite ones too. Old samples are dropped.
    pub fn push(&mut self, batch: &WaveRecordJson) {
        for s in &batch.samples {
            self.push_sample(WaveSample {
                t: s.t,
                x: s.x,
                y: s.y,
                eta: s.eta,
            });
        }
    }

    /// As [`WaveRecordWindow::push`] for a payload.
    pub fn push_payload(&mut self, batch: &WaveRecord) {
        for s in batch.samples() {
            self.push_sample(*s);
        }
    }

    fn push_sample(&mut self, s: WaveSample) {
        let finite = [s.t, s.x, s.y, s.eta].iter().all(|v| v.is_finite());
        if !finite || self.samples.back().is_some_and(|b| s.t <= b.t) {
            return;
        }
        self.samples.push_back(s);
        while self
            .samples
            .front()
            .is_some_and(|f| f.t < s.t - self.keep_s)
        {
            self.samples.pop_front();
        }
    }

    /// The records on the grid `t_end − (n − 1) dt, …, t_end` with `n = round(window_s / dt)`:
    /// each grid time takes the sample within `dt/4` of it (else η is NaN, a gap), and the
    /// position per sample (interpolated linearly between held samples for a gap, held
    /// constant beyond the ends). One moving point.
    pub fn records(
        &self,
        t_end: f64,
        window_s: f64,
        dt: f64,
    ) -> Result<ElevationRecords, WindowError> {
        if !(t_end.is_finite() && window_s.is_finite() && dt.is_finite() && dt > 0.0) {
            return Err(WindowError::Grid(format!(
                "t_end {t_end} s, window_s {window_s} s and dt {dt} s must be finite, dt > 0"
            )));
        }
        let n_f = (window_s / dt).round();
        if !(n_f >= 1.0 && n_f <= super::reconstruct::MAX_SAMPLES as f64) {
            return Err(WindowError::Grid(format!(
                "window_s / dt = {n_f} samples is out of range"
            )));
        }
        let n = n_f as usize;
        let t0 = t_end - (n - 1) as f64 * dt;
        let held: Vec<&WaveSample> = self
            .samples
            .iter()
            .filter(|s| s.t >= t0 - dt && s.t <= t_end + dt)
            .collect();
        if held.is_empty() {
            return Err(WindowError::Empty {
                start: t0,
                end: t_end,
            });
        }
        let mut positions = Vec::with_capacity(n);
        let mut eta = Vec::with_capacity(n);
        let mut k = 0; // first held sample with t ≥ grid time − dt/4
        for i in 0..n {
            let t = t0 + i as f64 * dt;
            while k < held.len() && held[k].t < t - 0.25 * dt {
                k += 1;
            }
            if k < held.len() && (held[k].t - t).abs() <= 0.25 * dt {
                positions.push([held[k].x, held[k].y]);
                eta.push(held[k].eta);
                continue;
            }
            eta.push(f64::NAN);
            let before = k.checked_sub(1).map(|b| held[b]);
            let after = held.get(k).copied();
            positions.push(match (before, after) {
                (Some(a), Some(b)) if b.t > a.t => {
                    let u = ((t - a.t) / (b.t - a.t)).clamp(0.0, 1.0);
                    [a.x + u * (b.x - a.x), a.y + u * (b.y - a.y)]
                }
                (Some(a), _) => [a.x, a.y],
                (None, Some(b)) => [b.x, b.y],
                (None, None) => [0.0, 0.0],
            });
        }
        Ok(ElevationRecords {
            t0,
            dt,
            points: vec![PointRecord { positions, eta }],
        })
    }
}

/// The scan's rays as a [`Sweep`] (a whole rotation if the message holds one, else the
/// sector it holds). Call on a validated message.
pub fn sweep_of(scan: &WaveScanJson) -> Sweep {
    Sweep {
        kind: scan.kind,
        height_m: scan.height_m,
        range_min_m: scan.range_min_m,
        range_cell_m: scan.range_cell_m,
        rays: scan.rays.iter().map(ray_of).collect(),
    }
}

fn ray_of(r: &ScanRayJson) -> RadarRay {
    RadarRay {
        t: r.t,
        bearing: r.bearing,
        azimuth: r.azimuth,
        antenna: [r.x, r.y],
        values: r.cells(),
    }
}

/// Why [`scan_messages`] cannot split a sweep.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScanError {
    /// A ray has more cells than a message holds, or the rays differ in length.
    #[error("wave_scan: {0}")]
    Shape(String),
}

/// Splits one rotation into `/wave_scan` messages of [`rays_per_message`] rays, in firing
/// order: message `m` has `seq = seq0 + m`, `t` = its last ray's time, values as `f32`.
pub fn scan_messages(
    sweep: &Sweep,
    rotation: u64,
    seq0: u64,
) -> Result<Vec<WaveScanJson>, ScanError> {
    let cells = sweep.rays.first().map_or(0, |r| r.values.len());
    if let Some((i, _)) = sweep
        .rays
        .iter()
        .enumerate()
        .find(|(_, r)| r.values.len() != cells)
    {
        return Err(ScanError::Shape(format!(
            "ray {i} has {} cells, ray 0 has {cells}",
            sweep.rays[i].values.len()
        )));
    }
    let per = rays_per_message(cells);
    if per == 0 || cells == 0 {
        return Err(ScanError::Shape(format!(
            "{cells} cells per ray: a message holds 1 to {MAX_SCAN_VALUES}"
        )));
    }
    let total = u32::try_from(sweep.rays.len())
        .map_err(|_| ScanError::Shape(format!("{} rays", sweep.rays.len())))?;
    Ok(sweep
        .rays
        .chunks(per)
        .enumerate()
        .map(|(m, chunk)| WaveScanJson {
            version: WAVE_SCAN_VERSION,
            seq: seq0 + m as u64,
            t: chunk.last().map_or(0.0, |r| r.t),
            kind: sweep.kind,
            rotation,
            first_ray: (m * per) as u32,
            rotation_rays: total,
            height_m: sweep.height_m,
            range_min_m: sweep.range_min_m,
            range_cell_m: sweep.range_cell_m,
            cells: cells as u32,
            rays: chunk
                .iter()
                .map(|r| {
                    ScanRayJson::of_cells(
                        r.t,
                        r.bearing,
                        r.azimuth,
                        r.antenna[0],
                        r.antenna[1],
                        r.values.iter().map(|v| v.map(|v| v as f32)),
                    )
                })
                .collect(),
        })
        .collect())
}

/// Reassembles received (validated) `/wave_scan` messages into whole rotations: a rotation
/// is given back as one [`Sweep`] when its last ray has arrived, or — a message lost — when a
/// message of a later rotation (or of other geometry) arrives, with the rays that came.
/// Messages of an earlier rotation than the one being assembled are ignored.
#[derive(Debug, Clone, Default)]
pub struct SweepAssembler {
    current: Option<(u64, u32, Sweep)>,
    /// Rotations given back with rays missing.
    pub incomplete: u64,
}

impl SweepAssembler {
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a message; returns the rotations it completes (at most two: the previous one
    /// cut short, and this one).
    pub fn push(&mut self, scan: &WaveScanJson) -> Vec<Sweep> {
        let mut out = Vec::new();
        let same_geometry = |s: &Sweep| {
            s.kind == scan.kind
                && s.height_m == scan.height_m
                && s.range_min_m == scan.range_min_m
                && s.range_cell_m == scan.range_cell_m
                && s.rays
                    .first()
                    .is_none_or(|r| r.values.len() == scan.cells as usize)
        };
        match &mut self.current {
            Some((rotation, _, _)) if scan.rotation < *rotation => return out,
            Some((rotation, total, sweep))
                if scan.rotation == *rotation && same_geometry(sweep) =>
            {
                let last_t = sweep.rays.last().map_or(f64::NEG_INFINITY, |r| r.t);
                sweep
                    .rays
                    .extend(scan.rays.iter().filter(|r| r.t > last_t).map(ray_of));
                *total = scan.rotation_rays;
            }
            _ => {
                if let Some((_, _, sweep)) = self.current.take() {
                    self.incomplete += 1;
                    out.push(sweep);
                }
                self.current = Some((scan.rotation, scan.rotation_rays, sweep_of(scan)));
            }
        }
        if let Some((_, total, sweep)) = &self.current
            && sweep.rays.len() >= *total as usize
            && let Some((_, _, sweep)) = self.current.take()
        {
            out.push(sweep);
        }
        out
    }

    /// The rotation being assembled, if any, as it stands (the end of a voyage); counted as
    /// incomplete if rays are missing.
    pub fn finish(&mut self) -> Option<Sweep> {
        let (_, total, sweep) = self.current.take()?;
        if sweep.rays.len() < total as usize {
            self.incomplete += 1;
        }
        Some(sweep)
    }

    /// Forgets the rotation being assembled (a new time line).
    pub fn restart(&mut self) {
        self.current = None;
    }
}

#[cfg(test)]
mod tests {
    use super::super::radar;
    use super::*;
    use shipcast_msg::{
        MAX_SCAN_RAYS, SCAN_KIND_TILT, ValidationError, WaveSampleJson, WaveScan, batch_samples,
    };

    #[test]
    fn waves_field_round_trips_through_the_twin() {
        let field = WaveField {
            depth: Depth::Finite { h: 25.0 },
            components: vec![
                Component {
                    amplitude: 0.5,
                    omega: 0.7,
                    k: 0.08,
                    direction: 2.3,
                    phase: -1.2,
                },
                Component {
                    amplitude: 0.25,
                    omega: 1.1,
                    k: 0.13,
                    direction: 2.4,
                    phase: 0.4,
                },
            ],
        };
        let json = field_json(&field, 4, 12.5);
        assert_eq!((json.seq, json.t), (4, 12.5));
        assert_eq!(json.depth, DepthJson::Finite { h: 25.0 });
        assert_eq!(WaveField::from(&json), field);
    }

    #[test]
    fn window_puts_samples_on_the_grid_and_marks_gaps() {
        let samples: Vec<WaveSampleJson> = (0..=400)
            .filter(|i| *i != 300)
            .map(|i| sample(0.25 * f64::from(i)))
            .collect();
        let mut w = WaveRecordWindow::new(60.0);
        for b in batch_samples(&samples, 0.5) {
            w.push(&b);
        }
        // Kept: the last 60 s (t ≥ 40).
        assert_eq!(w.len(), 241 - 1);
        let r = w.records(100.0, 50.0, 0.25).expect("window");
        assert_eq!(r.points[0].eta.len(), 200);
        assert!((r.t0 - 50.25).abs() < 1e-12);
        // t = 75 is missing: NaN with an interpolated position.
        let i = ((75.0 - r.t0) / 0.25).round() as usize;
        assert!(r.points[0].eta[i].is_nan());
        assert!((r.points[0].positions[i][0] - 750.0).abs() < 1e-9);
        assert_eq!(r.points[0].eta[i + 1], (0.4_f64 * 75.25).sin());
        // A window before any sample is an error.
        assert!(matches!(
            w.records(10.0, 5.0, 0.25),
            Err(WindowError::Empty { .. })
        ));
        assert!(w.records(100.0, 50.0, 0.0).is_err());
    }

    fn sample(t: f64) -> WaveSampleJson {
        WaveSampleJson {
            t,
            x: 10.0 * t,
            y: -3.0,
            eta: (0.4 * t).sin(),
        }
    }

    /// The small sweep of the radar's fixtures (values f32-exact).
    fn sweep() -> Sweep {
        radar::fixtures::small_sweep()
    }

    #[test]
    fn a_sweep_splits_into_messages_and_round_trips() {
        let s = sweep();
        assert_eq!((s.rays.len(), s.rays[0].values.len()), (180, 40));
        assert!(s.rays.iter().flat_map(|r| &r.values).any(|v| v.is_none()));
        assert!(s.rays.iter().flat_map(|r| &r.values).any(|v| v.is_some()));
        let msgs = scan_messages(&s, 3, 10).expect("splits");
        // 40 cells: 128 rays per message (capped), so 128 + 52.
        assert_eq!(msgs.len(), 2);
        assert_eq!((msgs[0].rays.len(), msgs[1].rays.len()), (128, 52));
        assert_eq!(
            (msgs[1].seq, msgs[1].first_ray, msgs[1].rotation_rays),
            (11, 128, 180)
        );
        let mut asm = SweepAssembler::new();
        let mut back = Vec::new();
        for m in &msgs {
            assert!(m.validate().is_ok(), "{:?}", m.validate());
            assert_eq!(m.t, m.rays.last().unwrap().t);
            // Payload and JSON text both carry it exactly.
            let payload = WaveScan::try_from(m).expect("fits");
            assert!(payload.validate().is_ok());
            assert_eq!(&WaveScanJson::from(&payload), m);
            let text = serde_json::to_string(m).unwrap();
            assert!(
                !text.contains("null"),
                "shadowed cells are listed, not null"
            );
            let parsed: WaveScanJson = serde_json::from_str(&text).unwrap();
            assert_eq!(&parsed, m);
            back.extend(asm.push(&parsed));
        }
        assert_eq!(back, vec![s.clone()], "the rotation reassembles exactly");
        assert_eq!(asm.incomplete, 0);
        // A default rotation: 226 cells, 72 rays a message, 5 messages.
        assert_eq!(rays_per_message(226), 72);
    }

    #[test]
    fn a_lost_sector_gives_the_rotation_with_the_rays_that_came() {
        let s = sweep();
        let first = scan_messages(&s, 0, 0).unwrap();
        let second = scan_messages(&s, 1, 2).unwrap();
        let mut asm = SweepAssembler::new();
        assert!(asm.push(&first[0]).is_empty());
        // first[1] lost; the next rotation's first message closes rotation 0.
        let got = asm.push(&second[0]);
        assert_eq!(got.len(), 1);
        assert_eq!(got[0].rays.len(), 128);
        assert_eq!(asm.incomplete, 1);
        // An older rotation's message is ignored; the rest of rotation 1 completes it.
        assert!(asm.push(&first[1]).is_empty());
        assert_eq!(asm.push(&second[1]).len(), 1);
    }

    #[test]
    fn validation_names_what_is_wrong() {
        let good = scan_messages(&sweep(), 0, 0).unwrap().remove(1);
        let check = |f: &dyn Fn(&mut WaveScanJson), want: &str| {
            let mut m = good.clone();
            f(&mut m);
            let e = m.validate().expect_err(want).to_string();
            assert!(e.contains(want), "{want}: {e}");
        };
        check(
            &|m| m.rays[3].values[7] = f32::INFINITY,
            "rays[3].values[7] is inf",
        );
        check(
            &|m| m.rays[2].values[1] = 5000.0,
            "rays[2].values[1] = 5000",
        );
        check(
            &|m| {
                (m.rays[2].values[5], m.rays[2].values[3]) = (0.0, 0.0);
                m.rays[2].shadowed = vec![5, 3];
            },
            "rays[2].shadowed[1]",
        );
        check(&|m| m.rays[2].shadowed = vec![40], "rays[2].shadowed[0]");
        check(
            &|m| {
                m.rays[1].shadowed = vec![2];
                m.rays[1].values[2] = 0.5;
            },
            "rays[1].values[2]: 0.5 at a shadowed cell",
        );
        check(&|m| m.rays[0].x = f64::NAN, "rays[0].x is NaN");
        check(&|m| m.rays[1].azimuth = 45.0, "rays[1].azimuth = 45");
        check(&|m| m.rays[4].t = m.rays[3].t, "rays[4].t");
        check(&|m| m.rays[0].t = -1.0, "rays[0].t");
        check(&|m| m.t = m.rays[5].t, "rays[6].t");
        check(
            &|m| m.rays[2].values.pop().map(|_| ()).unwrap(),
            "rays[2].values: 39 values",
        );
        check(&|m| m.height_m = 0.0, "height_m = 0 is not positive");
        check(&|m| m.range_cell_m = f64::NAN, "range_cell_m is NaN");
        check(&|m| m.rotation_rays = 100, "rotation_rays");
        check(&|m| m.version = 2, "version 2");
        check(&|m| m.rays.clear(), "at least one cell");
        check(&|m| m.cells = 41, "rays[0].values: 40 values");
        let mut big = good.clone();
        big.rays = vec![big.rays[0].clone(); MAX_SCAN_RAYS + 1];
        assert!(matches!(
            big.validate(),
            Err(ValidationError::TooManySamples { .. })
        ));
        assert!(WaveScan::try_from(&big).is_err());
        // null in the JSON is a shadowed cell; null for a number is NaN, named.
        let text = serde_json::to_string(&good).unwrap().replacen(
            "\"height_m\":25.0",
            "\"height_m\":null",
            1,
        );
        let parsed: WaveScanJson = serde_json::from_str(&text).unwrap();
        assert_eq!(
            parsed.validate().unwrap_err().to_string(),
            "height_m is NaN"
        );
        // A payload: bad counts and kinds are named, never a panic.
        let mut p = WaveScan::try_from(&good).unwrap();
        p.kind = 9;
        assert!(p.validate().unwrap_err().to_string().contains("kind"));
        p.kind = SCAN_KIND_TILT;
        p.ray_count = 1000;
        assert!(matches!(
            p.validate(),
            Err(ValidationError::TooManySamples { .. })
        ));
        p.ray_count = 100;
        p.cell_count = u32::MAX;
        assert!(p.validate().is_err());
        let _ = WaveScanJson::from(&p); // clamped, no panic
    }
}
