//! The recorder: a thread that writes what the daemon sees and says into MCAP voyages, fed by
//! a bounded queue so a slow disk never delays a tick.
//!
//! The tick thread [`Recorder::record`]s items; when the queue is full, live mode drops the
//! item (counted in [`RecorderStats::dropped`]) and lockstep mode waits (data time is not
//! wall time there, so waiting delays nothing real). The thread completes and flushes a chunk
//! at most `flush_interval` after the oldest message in it was written (so a kill -9 leaves a
//! file readable up to the last flush, losing at most that much),
//! starts a new file past `rotate_bytes` or `rotate_s` of data time, when asked to
//! ([`Recorder::rotate`], a resynchronised time line), or when a message would go back in
//! sequence or time (a restarted publisher). Files are `<dir>/<prefix>-<UTC start>-<NNNN>.mcap`,
//! each with the configuration in effect and the model's identity in its metadata. Each time a
//! file opens (start and rotations), the oldest finished recordings of that name pattern in the
//! directory are deleted until those left total at most `keep_bytes` ([`enforce_retention`];
//! other files are never touched).
//! A write error (disk full, an I/O error) never stops the daemon: the file is closed as far as
//! it goes (readable to its last flush, `shipcast recover`), the error counted
//! ([`RecorderStats::errors`]), the state set `failed`, and every [`RETRY_AFTER`] a new file is
//! tried; meanwhile messages are dropped and counted ([`RecorderStats::dropped`]). Recording
//! resumes (state `ok`) as soon as a file opens and takes writes again. An invalid message (the
//! writer's own check) is dropped and counted, and logged.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, SyncSender, TrySendError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime};

use shipcast_msg::{
    ForecastJson, OperabilityJson, RECORDER_FAILED, RECORDER_OFF, RECORDER_OK, ShipStateJson,
    StatusJson, WaveFieldJson, WaveRecordJson, WaveScanJson,
};
use shipcast_voyage::{VoyageKind, VoyageMetadata, VoyageWriter, WriteError, WriteErrorKind};

/// One message to record.
#[derive(Debug, Clone)]
pub enum Item {
    ShipState(ShipStateJson),
    WaveField(Box<WaveFieldJson>),
    WaveRecord(Box<WaveRecordJson>),
    WaveScan(Box<WaveScanJson>),
    Forecast(Box<ForecastJson>),
    Operability(Box<OperabilityJson>),
    Status(Box<StatusJson>),
    /// Start a new file before the next message.
    Rotate,
}

impl Item {
    /// The channel the item goes to (none for [`Item::Rotate`]).
    pub fn topic(&self) -> Option<&'static str> {
        use shipcast_voyage::{
            FORECAST_CHANNEL, OPERABILITY_CHANNEL, SHIP_STATE_CHANNEL, STATUS_CHANNEL,
            WAVE_FIELD_CHANNEL, WAVE_RECORD_CHANNEL, WAVE_SCAN_CHANNEL,
        };
        match self {
            Item::ShipState(_) => Some(SHIP_STATE_CHANNEL.topic),
            Item::WaveField(_) => Some(WAVE_FIELD_CHANNEL.topic),
            Item::WaveRecord(_) => Some(WAVE_RECORD_CHANNEL.topic),
            Item::WaveScan(_) => Some(WAVE_SCAN_CHANNEL.topic),
            Item::Forecast(_) => Some(FORECAST_CHANNEL.topic),
            Item::Operability(_) => Some(OPERABILITY_CHANNEL.topic),
            Item::Status(_) => Some(STATUS_CHANNEL.topic),
            Item::Rotate => None,
        }
    }

    /// Its data time (s).
    pub fn t(&self) -> Option<f64> {
        match self {
            Item::ShipState(m) => Some(m.t),
            Item::WaveField(m) => Some(m.t),
            Item::WaveRecord(m) => Some(m.t),
            Item::WaveScan(m) => Some(m.t),
            Item::Forecast(m) => Some(m.t),
            Item::Operability(m) => Some(m.t),
            Item::Status(m) => Some(m.t),
            Item::Rotate => None,
        }
    }
}

/// Where and how to record.
#[derive(Debug, Clone)]
pub struct RecorderConfig {
    pub dir: PathBuf,
    pub prefix: String,
    pub flush_interval: Duration,
    pub rotate_bytes: u64,
    pub rotate_s: f64,
    /// Finished recordings kept in `dir` (bytes, the oldest deleted first); 0 keeps all.
    pub keep_bytes: u64,
    pub queue: usize,
    /// Wait for room in the queue instead of dropping (lockstep mode).
    pub block_when_full: bool,
    /// Metadata of every file (configuration, model identity).
    pub metadata: VoyageMetadata,
}

/// Counters shared with the tick thread (for the status).
#[derive(Debug, Default)]
pub struct RecorderStats {
    pub state: AtomicU32,
    pub written: AtomicU64,
    /// Messages not written: the queue full (live mode), the recorder failing, invalid.
    pub dropped: AtomicU64,
    pub files: AtomicU64,
    /// Write failures (each one closes the file; a new one is tried after [`RETRY_AFTER`]).
    pub errors: AtomicU64,
}

/// Wall time after a write failure before the recorder tries a new file.
pub const RETRY_AFTER: Duration = Duration::from_secs(1);

/// The tick thread's handle on the recorder.
pub struct Recorder {
    tx: Option<SyncSender<Item>>,
    block: bool,
    pub stats: Arc<RecorderStats>,
    thread: Option<JoinHandle<Vec<PathBuf>>>,
}

impl Recorder {
    /// A recorder that records nothing (recording disabled).
    pub fn off() -> Self {
        Self {
            tx: None,
            block: false,
            stats: Arc::new(RecorderStats::default()),
            thread: None,
        }
    }

    /// Creates the directory and starts the thread (the first file opens on the first item).
    pub fn start(config: RecorderConfig) -> std::io::Result<Self> {
        std::fs::create_dir_all(&config.dir)?;
        let (tx, rx) = mpsc::sync_channel(config.queue);
        let stats = Arc::new(RecorderStats::default());
        stats.state.store(RECORDER_OK, Ordering::Relaxed);
        let block = config.block_when_full;
        let st = stats.clone();
        let thread = std::thread::Builder::new()
            .name("shipcast-recorder".to_owned())
            .spawn(move || Writer::new(config, st).run(rx))?;
        Ok(Self {
            tx: Some(tx),
            block,
            stats,
            thread: Some(thread),
        })
    }

    /// Queues an item; never blocks in live mode (a full queue drops and counts).
    pub fn record(&self, item: Item) {
        let Some(tx) = &self.tx else { return };
        let sent = if self.block {
            tx.send(item).is_ok()
        } else {
            match tx.try_send(item) {
                Ok(()) => true,
                Err(TrySendError::Full(_)) => false,
                Err(TrySendError::Disconnected(_)) => false,
            }
        };
        if !sent {
            self.stats.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Starts a new file before the next message (a new time line).
    pub fn rotate(&self) {
        self.record(Item::Rotate);
    }

    /// The state for the status: off, ok or failed.
    pub fn state(&self) -> u32 {
        if self.tx.is_none() {
            RECORDER_OFF
        } else {
            self.stats.state.load(Ordering::Relaxed)
        }
    }

    /// Closes the queue, lets the thread write what is queued and finish the file; returns
    /// the files written.
    pub fn finish(mut self) -> Vec<PathBuf> {
        self.tx = None;
        self.thread
            .take()
            .and_then(|t| t.join().ok())
            .unwrap_or_default()
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        self.tx = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The thread's side.
struct Writer {
    config: RecorderConfig,
    stats: Arc<RecorderStats>,
    file: Option<Open>,
    index: u32,
    stamp: String,
    files: Vec<PathBuf>,
    /// The wave field in effect: every new file starts with it, so each file is a voyage.
    field: Option<Box<WaveFieldJson>>,
    /// After a write failure: no file is tried before this instant; items are dropped.
    failed_until: Option<Instant>,
}

struct Open {
    writer: VoyageWriter,
    /// Ship states written (a rotation request on a file without any is ignored).
    ship_states: u64,
    first_t: Option<f64>,
    /// When the oldest message not yet flushed was written: it is on disk (a complete chunk)
    /// by `flush_interval` after that.
    unflushed_since: Option<Instant>,
}

impl Writer {
    fn new(config: RecorderConfig, stats: Arc<RecorderStats>) -> Self {
        Self {
            config,
            stats,
            file: None,
            index: 0,
            stamp: utc_stamp(SystemTime::now()),
            files: Vec::new(),
            field: None,
            failed_until: None,
        }
    }

    fn run(mut self, rx: Receiver<Item>) -> Vec<PathBuf> {
        loop {
            match rx.recv_timeout(self.until_flush()) {
                Ok(item) => {
                    if self
                        .failed_until
                        .is_some_and(|until| Instant::now() < until)
                    {
                        // Failing: drop (and count), but keep the field in effect for the
                        // next file.
                        if let Item::WaveField(m) = &item {
                            self.field = Some(m.clone());
                        }
                        if !matches!(item, Item::Rotate) {
                            self.stats.dropped.fetch_add(1, Ordering::Relaxed);
                        }
                    } else if let Err(e) = self.write(item) {
                        self.failed(&e, true);
                    }
                }
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
            if let Err(e) = self.flush_if_due() {
                self.failed(&e, false);
            }
        }
        self.close();
        self.files
    }

    /// A write failed (`lost`: the message in hand with it): count it, close the file as far
    /// as it goes, try again after [`RETRY_AFTER`].
    fn failed(&mut self, e: &WriteError, lost: bool) {
        let n = self.stats.errors.fetch_add(1, Ordering::Relaxed) + 1;
        if lost {
            self.stats.dropped.fetch_add(1, Ordering::Relaxed);
        }
        self.stats.state.store(RECORDER_FAILED, Ordering::Relaxed);
        tracing::error!(
            "recording failed ({n} failures so far): {e}; the file is closed as far as it goes, a new one is tried in {} s, messages meanwhile are dropped and counted",
            RETRY_AFTER.as_secs_f64()
        );
        if let Some(f) = self.file.take() {
            let path = f.writer.path().to_path_buf();
            if let Err(e) = f.writer.finish() {
                tracing::warn!(
                    "closing {} after the failure: {e} (`shipcast recover` reads it to its last flush)",
                    path.display()
                );
            }
        }
        self.failed_until = Some(Instant::now() + RETRY_AFTER);
    }

    /// How long the thread may wait for the next item: until the oldest unflushed message
    /// is due on disk, or a whole interval when everything is.
    fn until_flush(&self) -> Duration {
        let interval = self.config.flush_interval;
        match self.file.as_ref().and_then(|f| f.unflushed_since) {
            Some(since) => interval.saturating_sub(since.elapsed()),
            None => interval,
        }
    }

    fn flush_if_due(&mut self) -> Result<(), WriteError> {
        if let Some(f) = &mut self.file
            && f.unflushed_since
                .is_some_and(|since| since.elapsed() >= self.config.flush_interval)
        {
            f.writer.flush()?;
            f.unflushed_since = None;
        }
        Ok(())
    }

    fn close(&mut self) {
        if let Some(f) = self.file.take() {
            match f.writer.finish() {
                Ok(summary) => tracing::info!(
                    "recording {} closed ({} bytes)",
                    summary.path.display(),
                    summary.bytes
                ),
                Err(e) => tracing::error!("closing the recording: {e}"),
            }
        }
    }

    fn open(&mut self) -> Result<(), WriteError> {
        // A daemon restarted within the same second (kill -9 and a quick restart) has the
        // same stamp: the next free index, never over the previous run's unfinished file.
        let path = loop {
            self.index += 1;
            let path = self.config.dir.join(format!(
                "{}-{}-{:04}.mcap",
                self.config.prefix, self.stamp, self.index
            ));
            if !path.exists() {
                break path;
            }
        };
        let mut writer = VoyageWriter::create(&path, &self.config.metadata)?;
        if let Some(field) = &self.field {
            writer.write_wave_field(field)?;
        }
        if self.failed_until.take().is_some() {
            tracing::info!("recording resumes in {}", path.display());
            self.stats.state.store(RECORDER_OK, Ordering::Relaxed);
        }
        tracing::info!("recording to {}", path.display());
        if self.config.keep_bytes > 0 {
            let (dir, prefix) = (&self.config.dir, &self.config.prefix);
            if let Err(e) = enforce_retention(dir, prefix, self.config.keep_bytes, &path) {
                tracing::warn!("recording retention in {}: {e}", dir.display());
            }
        }
        self.files.push(path);
        self.stats.files.fetch_add(1, Ordering::Relaxed);
        self.file = Some(Open {
            writer,
            ship_states: 0,
            first_t: None,
            unflushed_since: None,
        });
        Ok(())
    }

    fn due_for_rotation(&self, t: Option<f64>) -> bool {
        let Some(f) = &self.file else { return false };
        let long = matches!((f.first_t, t), (Some(a), Some(b)) if b - a >= self.config.rotate_s);
        long || f.writer.bytes_on_disk() >= self.config.rotate_bytes
    }

    fn write(&mut self, item: Item) -> Result<(), WriteError> {
        if matches!(item, Item::Rotate) {
            if self.file.as_ref().is_some_and(|f| f.ship_states > 0) {
                self.close();
            }
            return Ok(());
        }
        if self.due_for_rotation(item.t()) {
            self.close();
        }
        match self.write_once(&item) {
            // A message out of order for this file (a restarted publisher's seq, a new time
            // line): it belongs in a new file.
            Err(WriteError {
                kind: WriteErrorKind::Order { .. },
                ..
            }) => {
                self.close();
                self.write_once(&item)
            }
            // An invalid message is not a recorder failure: count it as dropped, and say so
            // (the daemon checks its forecasts before publishing, so this is a bug upstream).
            Err(
                e @ WriteError {
                    kind: WriteErrorKind::Invalid { .. } | WriteErrorKind::TimeOutOfRange { .. },
                    ..
                },
            ) => {
                self.stats.dropped.fetch_add(1, Ordering::Relaxed);
                tracing::warn!("not recorded: {e}");
                Ok(())
            }
            other => other,
        }
    }

    fn write_once(&mut self, item: &Item) -> Result<(), WriteError> {
        if let Item::WaveField(m) = item {
            self.field = Some(m.clone());
        }
        let fresh = self.file.is_none();
        if fresh {
            // A new file starts with the field in effect (this one, if it is a field).
            self.open()?;
        }
        let Some(f) = self.file.as_mut() else {
            return Ok(());
        };
        match item {
            Item::ShipState(m) => {
                f.writer.write_ship_state(m)?;
                f.ship_states += 1;
            }
            Item::WaveField(m) if !fresh => f.writer.write_wave_field(m)?,
            Item::WaveField(_) => {}
            Item::WaveRecord(m) => f.writer.write_wave_record(m)?,
            Item::WaveScan(m) => f.writer.write_wave_scan(m)?,
            Item::Forecast(m) => f.writer.write_forecast(m)?,
            Item::Operability(m) => f.writer.write_operability(m)?,
            Item::Status(m) => f.writer.write_status(m)?,
            Item::Rotate => {}
        }
        f.first_t = f.first_t.or(item.t());
        f.unflushed_since.get_or_insert_with(Instant::now);
        self.stats.written.fetch_add(1, Ordering::Relaxed);
        Ok(())
    }
}

/// The sort key of a recording's file name `<prefix>-<YYYYMMDDTHHMMSSZ>-<index>.mcap` (its
/// start stamp and index: chronological order), `None` for any other name.
pub fn recording_key(name: &str, prefix: &str) -> Option<(String, u64)> {
    let rest = name
        .strip_prefix(prefix)?
        .strip_prefix('-')?
        .strip_suffix(".mcap")?;
    let (stamp, index) = rest.split_once('-')?;
    let b = stamp.as_bytes();
    let stamp_ok = b.len() == 16
        && b[8] == b'T'
        && b[15] == b'Z'
        && b[..8].iter().chain(&b[9..15]).all(u8::is_ascii_digit);
    let index_ok = index.len() >= 4 && index.bytes().all(|c| c.is_ascii_digit());
    if !(stamp_ok && index_ok) {
        return None;
    }
    Some((stamp.to_owned(), index.parse().ok()?))
}

/// Deletes the oldest finished recordings in `dir` (file names of [`recording_key`], oldest
/// start first) until those left total at most `keep_bytes`; `current` (the file being
/// written) is never counted nor deleted, nor is any other file. Logs each deletion at INFO and
/// returns the files deleted with their sizes. A file that cannot be deleted is logged and
/// skipped.
pub fn enforce_retention(
    dir: &Path,
    prefix: &str,
    keep_bytes: u64,
    current: &Path,
) -> std::io::Result<Vec<(PathBuf, u64)>> {
    let mut finished = Vec::new();
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        let path = entry.path();
        let Some(key) = path
            .file_name()
            .and_then(|n| n.to_str())
            .and_then(|n| recording_key(n, prefix))
        else {
            continue;
        };
        let meta = entry.metadata()?;
        if !meta.is_file() || path.file_name() == current.file_name() {
            continue;
        }
        finished.push((key, path, meta.len()));
    }
    finished.sort();
    let mut total: u64 = finished.iter().map(|(_, _, n)| n).sum();
    let mut deleted = Vec::new();
    for (_, path, bytes) in finished {
        if total <= keep_bytes {
            break;
        }
        match std::fs::remove_file(&path) {
            Ok(()) => {
                total -= bytes;
                tracing::info!(
                    "retention: deleted {} ({bytes} bytes); finished recordings now {total} bytes, at most {keep_bytes} kept",
                    path.display()
                );
                deleted.push((path, bytes));
            }
            Err(e) => tracing::warn!("retention: cannot delete {}: {e}", path.display()),
        }
    }
    Ok(deleted)
}

/// `YYYYMMDDTHHMMSSZ` of a system time (UTC), for file names. A time before 1970 reads as
/// 1970-01-01T00:00:00Z; one past the `time` crate's range (after 9999) as its last second.
pub fn utc_stamp(t: SystemTime) -> String {
    let secs = t
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let at = i64::try_from(secs)
        .ok()
        .and_then(|s| time::OffsetDateTime::from_unix_timestamp(s).ok())
        .unwrap_or(time::PrimitiveDateTime::MAX.assume_utc());
    format!(
        "{:04}{:02}{:02}T{:02}{:02}{:02}Z",
        at.year(),
        u8::from(at.month()),
        at.day(),
        at.hour(),
        at.minute(),
        at.second()
    )
}

/// The metadata of a recording: kind `recorded`, the configuration and model records.
pub fn recording_metadata(config_toml: &str, model_dir: &Path, model_id: &str) -> VoyageMetadata {
    VoyageMetadata::new(VoyageKind::Recorded)
        .with_record(
            "config",
            [("toml".to_owned(), config_toml.to_owned())]
                .into_iter()
                .collect(),
        )
        .with_record(
            "model",
            [
                ("dir".to_owned(), model_dir.display().to_string()),
                ("id".to_owned(), model_id.to_owned()),
            ]
            .into_iter()
            .collect(),
        )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_stamps_are_civil_dates() {
        let at = |s: u64| utc_stamp(SystemTime::UNIX_EPOCH + Duration::from_secs(s));
        assert_eq!(at(0), "19700101T000000Z");
        // 2026-12-13 13:45:07 UTC = 1 797 169 507 s (date -d @1797169507 -u).
        assert_eq!(at(1_797_169_507), "20261213T134507Z");
        // 2024-02-29 23:59:59 UTC (leap day).
        assert_eq!(at(1_709_251_199), "20240229T235959Z");
    }

    #[test]
    fn recording_names_are_recognised_and_ordered() {
        let key = |n: &str| recording_key(n, "shipcast");
        assert_eq!(
            key("shipcast-20261213T134507Z-0003.mcap"),
            Some(("20261213T134507Z".to_owned(), 3))
        );
        assert!(
            key("shipcast-20261213T134507Z-9999.mcap")
                < key("shipcast-20261213T134507Z-10000.mcap")
        );
        assert!(
            key("shipcast-20261213T134507Z-0002.mcap") < key("shipcast-20261214T000000Z-0001.mcap")
        );
        for other in [
            "shipcast-20261213T134507Z-0003.mcap.bak",
            "shipcast-20261213T134507Z-3.mcap",
            "shipcast-2026121xT134507Z-0003.mcap",
            "shipcast-20261213T134507Z.mcap",
            "other-20261213T134507Z-0003.mcap",
            "shipcast-extra-20261213T134507Z-0003.mcap",
            "notes.txt",
        ] {
            assert_eq!(key(other), None, "{other}");
        }
    }

    #[test]
    fn retention_deletes_the_oldest_finished_recordings_beyond_the_limit() {
        let dir = tempfile::tempdir().unwrap();
        let file = |name: &str, bytes: usize| {
            let p = dir.path().join(name);
            std::fs::write(&p, vec![0u8; bytes]).unwrap();
            p
        };
        // Two daemon runs (stamps) of 300-byte files, written out of name order.
        let b2 = file("rec-20261214T080000Z-0002.mcap", 300);
        let a1 = file("rec-20261213T120000Z-0001.mcap", 300);
        let a2 = file("rec-20261213T120000Z-0002.mcap", 300);
        let b1 = file("rec-20261214T080000Z-0001.mcap", 300);
        let current = file("rec-20261214T080000Z-0003.mcap", 5000);
        // Never touched: another prefix, another pattern, a directory of the pattern.
        let others = [
            file("shipcast-20261201T000000Z-0001.mcap", 1000),
            file("rec-notes.mcap", 1000),
            file("rec-20261201T000000Z-0001.mcap.partial", 1000),
        ];
        std::fs::create_dir(dir.path().join("rec-20261101T000000Z-0001.mcap")).unwrap();

        // 1200 bytes finished, keep 700: the two oldest go, 600 stay.
        let gone = enforce_retention(dir.path(), "rec", 700, &current).unwrap();
        assert_eq!(gone, [(a1.clone(), 300), (a2.clone(), 300)]);
        assert!(!a1.exists() && !a2.exists());
        assert!(b1.exists() && b2.exists() && current.exists());
        assert!(others.iter().all(|p| p.exists()));
        assert!(dir.path().join("rec-20261101T000000Z-0001.mcap").is_dir());
        // At the limit: nothing more.
        assert!(
            enforce_retention(dir.path(), "rec", 600, &current)
                .unwrap()
                .is_empty()
        );
        // A limit below one file keeps none of the finished ones, never the current.
        let gone = enforce_retention(dir.path(), "rec", 1, &current).unwrap();
        assert_eq!(gone, [(b1, 300), (b2, 300)]);
        assert!(current.exists());
    }

    /// Two recorders started in the same second (a daemon killed and restarted at once): the
    /// second writes a new file, the first one's is left as it was.
    #[test]
    fn a_restart_within_the_second_never_overwrites_the_previous_file() {
        let dir = tempfile::tempdir().unwrap();
        let start = || {
            Recorder::start(RecorderConfig {
                dir: dir.path().to_path_buf(),
                prefix: "shipcast".to_owned(),
                flush_interval: Duration::from_secs(1),
                rotate_bytes: u64::MAX,
                rotate_s: 3600.0,
                keep_bytes: 0,
                queue: 64,
                block_when_full: true,
                metadata: recording_metadata("", Path::new("model"), "id"),
            })
            .unwrap()
        };
        let state = |i: u64| {
            Item::ShipState(shipcast_msg::ShipStateJson {
                seq: i,
                t: i as f64 * 0.5,
                validity: shipcast_msg::validity::ALL,
                ..shipcast_msg::ShipStateJson::from(shipcast_msg::ShipState::default())
            })
        };
        let mut files = Vec::new();
        for run in 0..3u64 {
            let rec = start();
            rec.record(state(run));
            files.extend(rec.finish());
        }
        files.sort();
        files.dedup();
        assert_eq!(files.len(), 3, "{files:?}");
        for (run, f) in files.iter().enumerate() {
            let v = shipcast_voyage::Voyage::read(f).unwrap();
            assert_eq!(v.ship_states[0].seq, run as u64, "{}", f.display());
        }
    }

    #[test]
    fn the_recorder_keeps_its_directory_within_the_retention_limit() {
        use shipcast_msg::ShipStateJson;
        let dir = tempfile::tempdir().unwrap();
        let keep = 12_000; // files here are about 4.7 kB each
        let rec = Recorder::start(RecorderConfig {
            dir: dir.path().to_path_buf(),
            prefix: "shipcast".to_owned(),
            flush_interval: Duration::from_secs(1),
            rotate_bytes: u64::MAX,
            // A new file when a message is 2 s of data time past the file's first: 4 states.
            rotate_s: 2.0,
            keep_bytes: keep,
            queue: 64,
            block_when_full: true,
            metadata: recording_metadata("", Path::new("model"), "id"),
        })
        .unwrap();
        for i in 0..60u64 {
            let s = ShipStateJson {
                seq: i,
                t: i as f64 * 0.5,
                validity: shipcast_msg::validity::ALL,
                ..ShipStateJson::from(shipcast_msg::ShipState::default())
            };
            rec.record(Item::ShipState(s));
        }
        let files = rec.finish();
        // 60 states, 4 per file: 15 files opened; the directory keeps the newest that fit.
        assert_eq!(files.len(), 15, "{files:?}");
        let left: Vec<PathBuf> = {
            let mut v: Vec<PathBuf> = std::fs::read_dir(dir.path())
                .unwrap()
                .map(|e| e.unwrap().path())
                .collect();
            v.sort();
            v
        };
        let sizes: Vec<u64> = left.iter().map(|p| p.metadata().unwrap().len()).collect();
        let (last, finished) = sizes.split_last().unwrap();
        assert!(finished.iter().sum::<u64>() <= keep, "{sizes:?}");
        assert!(*last > 0 && !finished.is_empty(), "{sizes:?}");
        assert!(left.len() < files.len(), "nothing deleted: {sizes:?}");
        assert_eq!(left.last(), files.last(), "the newest file is kept");
    }
}
