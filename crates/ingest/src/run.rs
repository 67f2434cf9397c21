//! `shipcast ingest`'s I/O: the input (a UDP socket, a file, a serial device) read into the
//! [`Ingest`], the states it makes handed to `publish`, and the log: the first refusal of each
//! kind at once, a summary of everything every `report_every_s`, a quantity falling silent and
//! coming back.

use std::collections::BTreeMap;
use std::io::Read;
use std::net::{Ipv4Addr, UdpSocket};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use anyhow::{Context, Result, bail};
use shipcast_msg::ShipState;

use crate::pipeline::{Counts, Ingest, Outcome, quantity_names};
use crate::settings::IngestSettings;

/// The host's clock (s since 1970).
pub fn now_unix() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// What the log has said.
struct Log {
    every: Option<Duration>,
    last: Instant,
    at_last: Counts,
    seen_kind: BTreeMap<&'static str, ()>,
    datum_said: bool,
    silent: u32,
}

impl Log {
    fn new(every_s: f64) -> Self {
        Self {
            every: (every_s > 0.0).then(|| Duration::from_secs_f64(every_s)),
            last: Instant::now(),
            at_last: Counts::default(),
            seen_kind: BTreeMap::new(),
            datum_said: false,
            silent: 0,
        }
    }

    fn outcome(&mut self, ingest: &Ingest, out: &Outcome) {
        for e in &out.rejected {
            if self.seen_kind.insert(e.kind.name(), ()).is_none() {
                tracing::warn!(
                    kind = e.kind.name(),
                    "refused: {e} (the first of its kind; the rest are counted in the summary)"
                );
            }
        }
        if !self.datum_said
            && let Some(d) = ingest.datum()
        {
            tracing::info!(
                lat = d.lat_deg,
                lon = d.lon_deg,
                "earth frame: east-north-up about the datum {:.6}°, {:.6}°",
                d.lat_deg,
                d.lon_deg
            );
            self.datum_said = true;
        }
        if let Some(s) = out.states.last() {
            let gone = out.went_stale & !self.silent;
            if gone != 0 {
                tracing::warn!(
                    t = s.t,
                    "fell silent: {} (published as invalid until they are back)",
                    quantity_names(gone).join(", ")
                );
            }
            let back = self.silent & s.validity;
            if back != 0 {
                tracing::info!(t = s.t, "back: {}", quantity_names(back).join(", "));
            }
            self.silent = (self.silent | out.went_stale) & !s.validity;
        }
    }

    fn report(&mut self, c: &Counts, force: bool) {
        let due = self.every.is_some_and(|e| self.last.elapsed() >= e);
        if !(due || force) {
            return;
        }
        let delta = |now: &BTreeMap<&'static str, u64>, then: &BTreeMap<&'static str, u64>| {
            now.iter()
                .map(|(k, v)| (k, v - then.get(k).copied().unwrap_or(0)))
                .filter(|(_, v)| *v > 0)
                .map(|(k, v)| format!("{k} {v}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let p = &self.at_last;
        tracing::info!(
            published = c.published - p.published,
            refused = c.rejected_total() - p.rejected_total(),
            ignored = c.ignored - p.ignored,
            lost = c.lost - p.lost,
            arrival_stamped = c.arrival_stamped - p.arrival_stamped,
            "since the last report: read {}; refused {}",
            delta(&c.readings, &p.readings),
            {
                let r = delta(&c.rejected, &p.rejected);
                if r.is_empty() { "none".to_owned() } else { r }
            }
        );
        self.at_last = c.clone();
        self.last = Instant::now();
    }
}

/// Reads the configured input until `keep_going` says stop (checked at least every 100 ms) or
/// a file ends, handing every state to `publish`; the counts at the end.
pub fn run(
    s: &IngestSettings,
    mut publish: impl FnMut(&ShipState) -> Result<()>,
    mut keep_going: impl FnMut() -> bool,
) -> Result<Counts> {
    let mut ingest = Ingest::new(s);
    let mut log = Log::new(s.report_every_s);
    let mut handle = |ingest: &mut Ingest, log: &mut Log, out: Outcome| -> Result<Option<f64>> {
        log.outcome(ingest, &out);
        for st in &out.states {
            publish(st)?;
        }
        log.report(&ingest.counts, false);
        Ok(out.states.last().map(|s| s.t))
    };
    if let Some(addr) = s.udp_addr() {
        let addr = addr.map_err(anyhow::Error::msg)?;
        let socket = match addr.ip() {
            std::net::IpAddr::V4(group) if group.is_multicast() => {
                let sock = UdpSocket::bind((Ipv4Addr::UNSPECIFIED, addr.port()))
                    .with_context(|| format!("input.udp: binding port {}", addr.port()))?;
                sock.join_multicast_v4(&group, &Ipv4Addr::UNSPECIFIED)
                    .with_context(|| format!("input.udp: joining the multicast group {group}"))?;
                sock
            }
            _ => UdpSocket::bind(addr).with_context(|| format!("input.udp: binding {addr}"))?,
        };
        socket.set_read_timeout(Some(Duration::from_millis(100)))?;
        tracing::info!("ingest: listening on udp {}", socket.local_addr()?);
        let mut buf = vec![0u8; 65_536];
        while keep_going() {
            match socket.recv_from(&mut buf) {
                Ok((n, _)) => {
                    let out = ingest.datagram(&buf[..n], now_unix());
                    handle(&mut ingest, &mut log, out)?;
                }
                // A signal (the SIGTERM that stops it) interrupts the wait: `keep_going` says.
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock
                            | std::io::ErrorKind::TimedOut
                            | std::io::ErrorKind::Interrupted
                    ) =>
                {
                    log.report(&ingest.counts, false);
                }
                Err(e) => return Err(e).context("input.udp: receiving"),
            }
        }
    } else if let Some(path) = &s.input.file {
        let mut file = std::fs::File::open(path)
            .with_context(|| format!("input.file: opening {}", path.display()))?;
        tracing::info!(
            "ingest: reading {} at {}× real time",
            path.display(),
            s.input.speed
        );
        let (mut buf, start) = (vec![0u8; 4096], Instant::now());
        let mut first_t = None;
        loop {
            if !keep_going() {
                break;
            }
            let n = file
                .read(&mut buf)
                .with_context(|| format!("input.file: reading {}", path.display()))?;
            let out = ingest.stream(&buf[..n], now_unix(), n == 0);
            if let Some(t) = handle(&mut ingest, &mut log, out)?
                && s.input.speed > 0.0
            {
                let t0 = *first_t.get_or_insert(t);
                let due = Duration::from_secs_f64(((t - t0) / s.input.speed).max(0.0));
                if let Some(wait) = due.checked_sub(start.elapsed()) {
                    std::thread::sleep(wait);
                }
            }
            if n == 0 {
                break;
            }
        }
    } else if let Some(path) = &s.input.serial {
        let mut dev = std::fs::File::open(path)
            .with_context(|| format!("input.serial: opening {}", path.display()))?;
        tracing::info!("ingest: reading the serial device {}", path.display());
        let (tx, rx) = std::sync::mpsc::sync_channel::<std::io::Result<Vec<u8>>>(64);
        let name = path.display().to_string();
        std::thread::Builder::new()
            .name("shipcast-ingest-serial".into())
            .spawn(move || {
                let mut buf = vec![0u8; 4096];
                loop {
                    let r = dev.read(&mut buf).map(|n| buf[..n].to_vec());
                    if matches!(&r, Err(e) if e.kind() == std::io::ErrorKind::Interrupted) {
                        continue;
                    }
                    let end = !matches!(&r, Ok(b) if !b.is_empty());
                    if tx.send(r).is_err() || end {
                        break;
                    }
                }
            })?;
        while keep_going() {
            match rx.recv_timeout(Duration::from_millis(100)) {
                Ok(Ok(bytes)) if !bytes.is_empty() => {
                    let out = ingest.stream(&bytes, now_unix(), false);
                    handle(&mut ingest, &mut log, out)?;
                }
                Ok(Ok(_)) => bail!("input.serial: {name} closed"),
                Ok(Err(e)) => {
                    return Err(e).with_context(|| format!("input.serial: reading {name}"));
                }
                Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                    log.report(&ingest.counts, false)
                }
                Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                    bail!("input.serial: {name}: the reader stopped")
                }
            }
        }
    }
    log.report(&ingest.counts, true);
    Ok(ingest.counts)
}
