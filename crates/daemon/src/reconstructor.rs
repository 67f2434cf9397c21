//! The daemon's wave reconstruction (`[reconstruction]`): a rolling window of the received
//! `wave_record` samples (or, with `source = "radar"`, of the received `wave_scan` rotations), a
//! cadence, and a worker thread that turns windows into fields with their prediction zones off
//! the tick's critical path.
//!
//! - [`Feed`] (pure, no thread): keeps the window ([`WaveRecordWindow`]) and says when a
//!   reconstruction is due: every `every_ticks` ticks once the records span `window_s`. The
//!   window ends at the newest sample at or before the tick's time (samples that arrived early
//!   are not used before their time, so a lockstep replay at any speed reconstructs the same).
//! - [`reconstruct_job`]: one reconstruction ([`waves::reconstruct`]), timed. The offline skill
//!   report calls it with the same [`Feed`], so it sees what the daemon sees.
//! - [`Reconstructor`]: the [`Feed`] (or the radar's: the received sectors reassembled into
//!   rotations by [`SweepAssembler`], then [`RadarFeed`] and [`radar_job`], which are
//!   [`super::radar_feed`]'s) plus the worker thread (`shipcast-reconstruct`): the runtime
//!   submits a job at a tick and takes the newest finished field at the next one (in lockstep
//!   it waits for it there, so forecasts follow data time only).
//!
//! Owns no iceoryx2 and no recording; the field goes to the tick as a [`FieldSample`] with its
//! [`waves::PredictionZone`], and to the recording as a `/wave_field` message whose `t` is the
//! end of the window it came from.

use std::collections::VecDeque;
use std::sync::mpsc::{self, Receiver, Sender};
use std::thread::JoinHandle;
use std::time::Instant;

use super::config::{ReconstructionSection, ReconstructionSource};
use super::radar_feed::{RadarFeed, RadarJob, radar_job};
use super::tick::FieldSample;
use shipcast_core::waves::wire::{self, SweepAssembler, WaveRecordWindow};
use shipcast_core::waves::{self, ElevationRecords, ReconstructConfig, Reconstruction};
use shipcast_msg::{WaveFieldJson, WaveRecordJson, WaveScanJson};

/// Seconds of sample times kept to find the newest sample at or before a tick.
const TIMES_KEPT_S: f64 = 10.0;

/// One reconstruction to run: the records of a window ending at `t_end`.
#[derive(Debug, Clone)]
pub struct Job {
    /// Data time of the window's last grid sample (s).
    pub t_end: f64,
    pub records: ElevationRecords,
}

/// A finished reconstruction.
#[derive(Debug, Clone)]
pub struct Finished {
    /// The job's window end (s).
    pub t_end: f64,
    /// The field and its zone, or why it failed.
    pub result: Result<Reconstruction, waves::ReconstructError>,
    /// Wall-clock compute time (s).
    pub compute_s: f64,
}

/// Runs one job (on whichever thread calls it).
pub fn reconstruct_job(job: &Job, cfg: &ReconstructConfig) -> Finished {
    let started = Instant::now();
    let result = waves::reconstruct(&job.records, cfg);
    Finished {
        t_end: job.t_end,
        result,
        compute_s: started.elapsed().as_secs_f64(),
    }
}

/// The window of received records and the cadence (pure).
#[derive(Debug, Clone)]
pub struct Feed {
    window_s: f64,
    dt: f64,
    every: u64,
    window: WaveRecordWindow,
    /// Data time of the oldest sample since the (re)start.
    first: Option<f64>,
    /// Recent sample times, ascending.
    times: VecDeque<f64>,
    ticks: u64,
}

impl Feed {
    pub fn new(cfg: &ReconstructionSection) -> Self {
        Self {
            window_s: cfg.window_s,
            dt: cfg.sample_dt_s,
            every: cfg.every_ticks.max(1),
            window: WaveRecordWindow::new(cfg.window_s + 10.0 * cfg.sample_dt_s + 10.0),
            first: None,
            times: VecDeque::new(),
            ticks: 0,
        }
    }

    /// Adds an accepted record's samples.
    pub fn push(&mut self, record: &WaveRecordJson) {
        self.window.push(record);
        for s in &record.samples {
            if self.times.back().is_some_and(|&b| s.t <= b) || !s.t.is_finite() {
                continue;
            }
            self.first.get_or_insert(s.t);
            self.times.push_back(s.t);
        }
        while let (Some(&f), Some(&b)) = (self.times.front(), self.times.back()) {
            if f >= b - TIMES_KEPT_S || self.times.len() <= 1 {
                break;
            }
            self.times.pop_front();
        }
    }

    /// Forgets everything (a new time line).
    pub fn restart(&mut self) {
        self.window = WaveRecordWindow::new(self.window_s + 10.0 * self.dt + 10.0);
        self.first = None;
        self.times.clear();
        self.ticks = 0;
    }

    /// Called once per tick at data time `t`: the job when a reconstruction is due (every
    /// `every_ticks` ticks from the first) and the records span the window; else `None`. An
    /// error building the window (no sample in it) is returned as the job's error.
    pub fn due(&mut self, t: f64) -> Option<Result<Job, String>> {
        let tick = self.ticks;
        self.ticks += 1;
        if !tick.is_multiple_of(self.every) {
            return None;
        }
        let t_end = self.times.iter().rev().find(|&&s| s <= t + 1e-9).copied()?;
        let n = (self.window_s / self.dt).round().max(1.0);
        let t0 = t_end - (n - 1.0) * self.dt;
        if self.first.is_none_or(|f| f > t0 + 0.25 * self.dt) {
            return None; // still filling the window
        }
        Some(
            self.window
                .records(t_end, self.window_s, self.dt)
                .map(|records| Job { t_end, records })
                .map_err(|e| e.to_string()),
        )
    }
}

/// What [`Reconstructor::poll`] found.
#[derive(Debug, Default)]
pub struct Polled {
    /// The newest successful field, for the tick, and its twin for the recording.
    pub field: Option<(FieldSample, Box<WaveFieldJson>)>,
    /// Failed reconstructions (their messages), oldest first.
    pub failures: Vec<String>,
    /// Compute time of the newest finished job (s).
    pub compute_s: Option<f64>,
}

/// A job for the worker thread: a sensor's window or a radar's.
enum AnyJob {
    Sensor(Job),
    Radar(RadarJob),
}

/// What the worker gives back: the window's end, the field (or why not), the compute time.
struct AnyFinished {
    t_end: f64,
    result: Result<FieldSample, String>,
    compute_s: f64,
}

/// With `source = "radar"`: the rotations being reassembled and the radar's feed.
struct Radar {
    scans: SweepAssembler,
    feed: RadarFeed,
}

/// The feed and its worker thread.
pub struct Reconstructor {
    /// The point sensor's feed (`source = "sensor"`; unused with the radar).
    pub feed: Feed,
    radar: Option<Radar>,
    jobs: Option<Sender<AnyJob>>,
    done: Receiver<AnyFinished>,
    pending: usize,
    seq: u64,
    thread: Option<JoinHandle<()>>,
}

impl Reconstructor {
    /// Starts the worker thread.
    pub fn start(cfg: &ReconstructionSection) -> std::io::Result<Self> {
        let (jobs, rx) = mpsc::channel::<AnyJob>();
        let (tx, done) = mpsc::channel::<AnyFinished>();
        let rc = cfg.reconstruct_config();
        let radar_cfg = cfg.radar;
        let thread = std::thread::Builder::new()
            .name("shipcast-reconstruct".to_owned())
            .spawn(move || {
                for job in rx.iter() {
                    let done = match job {
                        AnyJob::Sensor(job) => {
                            let f = reconstruct_job(&job, &rc);
                            AnyFinished {
                                t_end: f.t_end,
                                compute_s: f.compute_s,
                                result: f
                                    .result
                                    .map(|r| FieldSample {
                                        t: f.t_end,
                                        field: r.field,
                                        zone: Some(r.zone.into()),
                                    })
                                    .map_err(|e| e.to_string()),
                            }
                        }
                        AnyJob::Radar(job) => {
                            let f = radar_job(&job, &radar_cfg);
                            AnyFinished {
                                t_end: f.t_end,
                                compute_s: f.compute_s,
                                result: f.into_sample().map_err(|e| e.to_string()),
                            }
                        }
                    };
                    if tx.send(done).is_err() {
                        break;
                    }
                }
            })?;
        Ok(Self {
            feed: Feed::new(cfg),
            radar: (cfg.source == ReconstructionSource::Radar).then(|| Radar {
                scans: SweepAssembler::new(),
                feed: RadarFeed::new(&cfg.radar),
            }),
            jobs: Some(jobs),
            done,
            pending: 0,
            seq: 0,
            thread: Some(thread),
        })
    }

    /// A received (accepted) `wave_record` batch: used with `source = "sensor"` only.
    pub fn push_record(&mut self, record: &WaveRecordJson) {
        if self.radar.is_none() {
            self.feed.push(record);
        }
    }

    /// A received (accepted) `wave_scan` sector: used with `source = "radar"` only; each
    /// rotation goes to the radar's feed once reassembled.
    pub fn push_scan(&mut self, scan: &WaveScanJson) {
        if let Some(r) = &mut self.radar {
            for sweep in r.scans.push(scan) {
                r.feed.push(sweep);
            }
        }
    }

    /// Forgets every window (a new time line).
    pub fn restart(&mut self) {
        self.feed.restart();
        if let Some(r) = &mut self.radar {
            r.scans.restart();
            r.feed.restart();
        }
    }

    /// Rotations given to the radar's feed with rays missing (a sector lost), if radar.
    pub fn incomplete_rotations(&self) -> Option<u64> {
        self.radar.as_ref().map(|r| r.scans.incomplete)
    }

    /// At a tick at data time `t`: submits a job if one is due and none is running (a job
    /// still running in live mode skips this slot). Returns a window error, if any.
    pub fn on_tick(&mut self, t: f64) -> Option<String> {
        let due = match &mut self.radar {
            Some(r) => Ok(AnyJob::Radar(r.feed.due(t)?)),
            None => self.feed.due(t)?.map(AnyJob::Sensor),
        };
        match due {
            Ok(job) if self.pending == 0 => {
                if self.jobs.as_ref().is_some_and(|j| j.send(job).is_ok()) {
                    self.pending += 1;
                    None
                } else {
                    Some("the reconstruction thread has stopped".to_owned())
                }
            }
            Ok(_) => None,
            Err(e) => Some(e),
        }
    }

    /// Takes the finished jobs; `wait` blocks for a running one first (lockstep).
    pub fn poll(&mut self, wait: bool) -> Polled {
        let mut out = Polled::default();
        let mut finished = Vec::new();
        if wait && self.pending > 0 {
            match self.done.recv() {
                Ok(f) => finished.push(f),
                Err(_) => {
                    self.pending = 0;
                    out.failures
                        .push("the reconstruction thread has stopped".to_owned());
                }
            }
        }
        finished.extend(self.done.try_iter());
        self.pending = self.pending.saturating_sub(finished.len());
        let mut newest = None;
        for f in finished {
            out.compute_s = Some(f.compute_s);
            match f.result {
                Ok(sample) => newest = Some(sample),
                Err(e) => out
                    .failures
                    .push(format!("window ending t = {} s: {e}", f.t_end)),
            }
        }
        if let Some(sample) = newest {
            let json = wire::field_json(&sample.field, self.seq, sample.t);
            self.seq += 1;
            out.field = Some((sample, Box::new(json)));
        }
        out
    }
}

impl Drop for Reconstructor {
    fn drop(&mut self) {
        self.jobs = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shipcast_msg::{WaveSampleJson, batch_samples};

    fn records(until: f64, offset: f64) -> Vec<WaveRecordJson> {
        let samples: Vec<WaveSampleJson> = (0..)
            .map(|i| offset + 0.5 * f64::from(i))
            .take_while(|t| *t <= until)
            .map(|t| WaveSampleJson {
                t,
                x: 7.3 * t,
                y: 0.0,
                eta: (0.5 * t).cos() + 0.3 * (0.8 * t + 1.0).cos(),
            })
            .collect();
        batch_samples(&samples, 0.5)
    }

    fn section() -> ReconstructionSection {
        ReconstructionSection {
            enabled: true,
            window_s: 20.0,
            every_ticks: 2,
            ..ReconstructionSection::default()
        }
    }

    #[test]
    fn the_feed_waits_for_a_full_window_then_follows_the_cadence() {
        let mut feed = Feed::new(&section());
        let batches = records(40.0, 0.0);
        let mut due = Vec::new();
        for (i, b) in batches.iter().enumerate() {
            feed.push(b);
            let t = 0.5 * i as f64;
            if let Some(job) = feed.due(t) {
                due.push((t, job.expect("window")));
            }
        }
        // The window spans 20 s (40 samples, t0 = t_end − 19.5) from t = 19.5; ticks 0, 2, 4,
        // … are due: the first is t = 20 (tick 40).
        assert_eq!(due[0].0, 20.0);
        assert!(due.windows(2).all(|w| w[1].0 - w[0].0 == 1.0));
        let (t, job) = &due[0];
        assert_eq!(job.t_end, *t);
        assert_eq!(job.records.points[0].eta.len(), 40);
        assert!(job.records.points[0].eta.iter().all(|e| e.is_finite()));
    }

    #[test]
    fn records_that_arrive_early_are_not_used_before_their_time() {
        // Records 5 s ahead of the ticks (a full-speed replay runs up to 4 s ahead): the same
        // windows as when they arrive in step.
        let batches = records(45.0, 0.0);
        let mut early = Feed::new(&section());
        let mut trickle = Feed::new(&section());
        let mut jobs = 0;
        for b in &batches[..10] {
            early.push(b);
        }
        for (i, b) in batches.iter().enumerate().take(81) {
            if let Some(ahead) = batches.get(i + 10) {
                early.push(ahead);
            }
            trickle.push(b);
            let t = 0.5 * i as f64;
            let a = early.due(t).map(|j| j.expect("window").records);
            let b = trickle.due(t).map(|j| j.expect("window").records);
            jobs += usize::from(b.is_some());
            assert_eq!(a, b, "t = {t}");
        }
        assert_eq!(jobs, 21, "t = 20, 21, …, 40 s");
    }

    #[test]
    fn a_sensor_off_the_tick_grid_ends_its_window_at_its_own_samples() {
        let mut feed = Feed::new(&section());
        for b in records(40.0, 0.3) {
            feed.push(&b);
        }
        for _ in 0..60 {
            feed.due(0.0);
        }
        let job = feed.due(30.0).expect("due").expect("window");
        assert!((job.t_end - 29.8).abs() < 1e-9, "{}", job.t_end);
        assert!(job.records.points[0].eta.iter().all(|e| e.is_finite()));
    }

    #[test]
    fn the_worker_returns_the_field_with_its_zone() {
        let mut r = Reconstructor::start(&section()).expect("thread");
        for b in records(30.0, 0.0) {
            r.feed.push(&b);
        }
        for _ in 0..60 {
            assert!(r.feed.due(0.0).is_none());
        }
        assert_eq!(r.on_tick(30.0), None);
        let p = r.poll(true);
        assert!(p.failures.is_empty(), "{:?}", p.failures);
        let (field, json) = p.field.expect("a field");
        assert_eq!(field.t, 30.0);
        assert_eq!(json.t, 30.0);
        assert_eq!(json.seq, 0);
        let zone = field.zone.expect("a zone");
        assert_eq!(zone.t_end(), 30.0);
        assert!(!field.field.components.is_empty());
        // Nothing pending: a second poll returns nothing, even waiting.
        assert!(r.poll(true).field.is_none());
    }
}
