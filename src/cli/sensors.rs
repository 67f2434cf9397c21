//! `shipcast ingest` (the ship's sensors in, ship states out over iceoryx2) and the simulated
//! sensors behind `shipcast replay --nmea` (a voyage sent as NMEA and telegrams over UDP).

use std::net::{SocketAddr, UdpSocket};
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, Result};
use clap::Args;

use crate::daemon::clients::ShipStateSink;
use crate::daemon::ipc::{self, Direction, Names};
use crate::ingest::clock::TimeSource;
use crate::ingest::emit::{EmitSettings, Emitter, Framing, Suite};
use crate::ingest::geo::Datum;
use crate::ingest::settings::IngestSettings;
use crate::msg::{ShipState, ShipStateJson};

#[derive(Debug, Args)]
pub struct IngestArgs {
    /// The configuration (TOML; config/ingest.toml documents every key). Default: the
    /// built-in one (UDP on 0.0.0.0:10110, sensor time, data time = UNIX time).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override [input]: listen on this UDP address (a multicast group is joined).
    #[arg(long, value_name = "ADDR", conflicts_with_all = ["file", "serial"])]
    pub udp: Option<String>,
    /// Override [input]: read this file of recorded sentences and telegrams.
    #[arg(long, value_name = "PATH", conflicts_with = "serial")]
    pub file: Option<PathBuf>,
    /// Override [input]: read this serial device (set its line with stty first).
    #[arg(long, value_name = "DEVICE")]
    pub serial: Option<PathBuf>,
    /// Override [time] source: sensor or arrival.
    #[arg(long, value_parser = parse_time)]
    pub time: Option<TimeSource>,
    /// Override [time] epoch_unix_s: the UTC (s since 1970) of data time 0.
    #[arg(long)]
    pub epoch: Option<f64>,
    /// Override [frame]: the datum LAT,LON (degrees) of the east-north-up earth frame.
    #[arg(long, value_name = "LAT,LON", value_parser = parse_datum, allow_hyphen_values = true)]
    pub datum: Option<(f64, f64)>,
    /// Override the iceoryx2 service prefix (as the daemon's [services] prefix).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Print the effective configuration (TOML) and exit.
    #[arg(long)]
    pub print_config: bool,
}

fn parse_time(s: &str) -> Result<TimeSource, String> {
    match s {
        "sensor" => Ok(TimeSource::Sensor),
        "arrival" => Ok(TimeSource::Arrival),
        _ => Err(format!("{s:?}: expected sensor or arrival")),
    }
}

/// `LAT,LON` in degrees.
pub fn parse_datum(s: &str) -> Result<(f64, f64), String> {
    let bad = || format!("{s:?}: expected LAT,LON in degrees, e.g. 43.4,-5.2");
    let (lat, lon) = s.split_once(',').ok_or_else(bad)?;
    let (lat, lon): (f64, f64) = (
        lat.trim().parse().map_err(|_| bad())?,
        lon.trim().parse().map_err(|_| bad())?,
    );
    if !(-89.0..=89.0).contains(&lat) || !(-180.0..=180.0).contains(&lon) {
        return Err(format!(
            "{s:?}: latitude within ±89°, longitude within ±180°"
        ));
    }
    Ok((lat, lon))
}

fn effective(a: &IngestArgs) -> Result<IngestSettings> {
    let mut s = match &a.config {
        Some(p) => IngestSettings::load(p)?,
        None => IngestSettings::default(),
    };
    let input = &mut s.input;
    if a.udp.is_some() || a.file.is_some() || a.serial.is_some() {
        input.udp = a.udp.clone();
        input.file = a.file.clone();
        input.serial = a.serial.clone();
    }
    if let Some(t) = a.time {
        s.time.source = t;
    }
    if let Some(e) = a.epoch {
        s.time.epoch_unix_s = e;
    }
    if let Some((lat, lon)) = a.datum {
        s.frame.datum_lat_deg = Some(lat);
        s.frame.datum_lon_deg = Some(lon);
    }
    if let Some(p) = &a.prefix {
        s.prefix = p.clone();
    }
    s.check()
        .map_err(|(key, reason)| anyhow::anyhow!("{key}: {reason} (from the command line)"))?;
    Ok(s)
}

pub fn ingest(a: IngestArgs) -> Result<()> {
    let s = effective(&a)?;
    if a.print_config {
        print!(
            "{}",
            toml::to_string(&s).context("writing the effective configuration")?
        );
        return Ok(());
    }
    let node = ipc::node("shipcast-ingest")?;
    let name = Names::new(&s.prefix).ship_state();
    let stream = ipc::stream::<ShipState>(&node, &name, Direction::Input)?;
    let sender = stream.sender()?;
    tracing::info!("ingest: publishing {name}");
    let counts = crate::ingest::run::run(
        &s,
        |st| sender.send(st).map_err(anyhow::Error::from),
        || node.wait(Duration::ZERO).is_ok(),
    )?;
    // The counts as the line's last word, JSON, for whoever reads the log (tests, bench).
    tracing::info!(
        "ingest stopped: {}",
        serde_json::to_string(&counts).unwrap_or_default()
    );
    Ok(())
}

/// `replay --nmea`: the simulated sensors.
#[derive(Debug, Args)]
pub struct NmeaArgs {
    /// Send the ship states as a ship's sensors would, over UDP to this address, instead of
    /// publishing /ship_state: for `shipcast ingest` (docs/sensors.md).
    #[arg(long, value_name = "ADDR")]
    pub nmea: Option<SocketAddr>,
    /// The sensors: nmea (GNSS, gyro, speed log, Seapath PSXN), seapath23 (binary 23), or
    /// em3000 (EM Attitude 3000 with GNSS and gyro sentences).
    #[arg(long, default_value = "nmea", requires = "nmea")]
    pub nmea_suite: Suite,
    /// 450 (IEC 61162-450 datagrams with tag blocks) or plain (NMEA lines in datagrams).
    #[arg(long, default_value = "450", requires = "nmea")]
    pub nmea_framing: Framing,
    /// UTC (s since 1970, to the millisecond) of the voyage's t = 0. Default: the wall clock
    /// at the start less the first state's time, so the sensors' clocks read real time at
    /// --speed 1.
    #[arg(long, requires = "nmea")]
    pub epoch: Option<f64>,
    /// Where the voyage's earth origin lies, LAT,LON (degrees): its x is east, its y north.
    /// The ingest must take the same datum ([frame]) for the wave field to line up.
    #[arg(long, value_name = "LAT,LON", default_value = "43.4,-5.2", value_parser = parse_datum, allow_hyphen_values = true, requires = "nmea")]
    pub datum: (f64, f64),
    /// The motion sensor's rate (Hz).
    #[arg(long, default_value_t = 100, requires = "nmea")]
    pub attitude_hz: u32,
    /// The GNSS, gyro and speed log rate (Hz).
    #[arg(long, default_value_t = 10, requires = "nmea")]
    pub gnss_hz: u32,
}

/// The simulated sensors' UDP sender.
pub struct UdpSensors {
    emitter: Emitter,
    socket: UdpSocket,
    to: SocketAddr,
    pub datagrams: u64,
}

impl UdpSensors {
    /// Sensors for a voyage whose first state is at data time `t0`.
    pub fn new(a: &NmeaArgs, to: SocketAddr, t0: f64) -> Result<Self> {
        let epoch_s = a
            .epoch
            .unwrap_or_else(|| crate::ingest::run::now_unix() - t0);
        let s = EmitSettings {
            suite: a.nmea_suite,
            framing: a.nmea_framing,
            epoch_unix_ms: (epoch_s * 1000.0).round() as i64,
            datum: Datum::new(a.datum.0, a.datum.1),
            attitude_hz: a.attitude_hz,
            gnss_hz: a.gnss_hz,
        };
        s.check()
            .map_err(|e| anyhow::anyhow!("--attitude-hz/--gnss-hz: {e}"))?;
        let socket = UdpSocket::bind(("0.0.0.0", 0)).context("binding the sensors' UDP socket")?;
        tracing::info!(
            epoch_unix_s = s.epoch_unix_ms as f64 / 1000.0,
            "sensors: {:?} ({:?} framing), attitude {} Hz, GNSS {} Hz, to udp {to}; the ingest needs --epoch {} --datum {},{}",
            s.suite,
            s.framing,
            s.attitude_hz,
            s.gnss_hz,
            s.epoch_unix_ms as f64 / 1000.0,
            a.datum.0,
            a.datum.1
        );
        Ok(Self {
            emitter: Emitter::new(s),
            socket,
            to,
            datagrams: 0,
        })
    }
}

impl ShipStateSink for UdpSensors {
    fn send(
        &mut self,
        s: &ShipStateJson,
        next: Option<&ShipStateJson>,
        pace: &mut dyn FnMut(f64) -> bool,
    ) -> Result<bool> {
        for (t, d) in self.emitter.between(s, next) {
            if !pace(t) {
                return Ok(false);
            }
            self.socket
                .send_to(&d, self.to)
                .with_context(|| format!("sending to udp {}", self.to))?;
            self.datagrams += 1;
        }
        Ok(true)
    }
}

/// The sensors' datagrams of `voyage` for `suite` (IEC 61162-450 framing), 100 Hz attitude
/// and 10 Hz GNSS, with their data times.
fn voyage_datagrams(
    voyage: &std::path::Path,
    suite: Suite,
    epoch_unix_ms: i64,
) -> Result<Vec<(f64, Vec<u8>)>> {
    let v = crate::voyage::Voyage::read(voyage)?;
    let mut e = Emitter::new(EmitSettings {
        suite,
        framing: Framing::Iec450,
        epoch_unix_ms,
        datum: Datum::new(43.4, -5.2),
        attitude_hz: 100,
        gnss_hz: 10,
    });
    let states = &v.ship_states;
    Ok((0..states.len())
        .flat_map(|i| e.between(&states[i], states.get(i + 1)))
        .collect())
}

/// CPU seconds (user + system) the process `pid` has used so far, from /proc.
fn cpu_seconds(pid: u32) -> Result<f64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .with_context(|| format!("reading /proc/{pid}/stat"))?;
    // The fields after the command name (which may hold spaces) in parentheses.
    let rest = stat.rsplit_once(')').map(|(_, r)| r).unwrap_or_default();
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| {
        f.get(i)
            .and_then(|v| v.parse::<f64>().ok())
            .ok_or_else(|| anyhow::anyhow!("/proc/{pid}/stat: no field {}", i + 3))
    };
    // utime and stime are fields 14 and 15 (1-based), 11 and 12 after the name and state.
    // SAFETY: sysconf has no preconditions.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64;
    Ok((ticks(11)? + ticks(12)?) / hz)
}

/// `shipcast bench ingest`: the ingest's cost at 100 Hz attitude and 10 Hz GNSS (the issue's
/// target: at most 2 % of one core). In this process, the pure ingest (frames, parsing, time,
/// fusion) over the whole voyage as fast as it goes, for each suite; then a real
/// `shipcast ingest` process fed over UDP on loopback in real time for `seconds`, its CPU
/// (user + system, from /proc) over the wall time: sockets, iceoryx2 publishing and the log
/// included.
pub fn bench_ingest(voyage: &std::path::Path, seconds: f64) -> Result<()> {
    let epoch_ms = 1_798_070_400_000;
    let mut settings = IngestSettings::default();
    settings.time.epoch_unix_s = epoch_ms as f64 / 1000.0;
    settings.frame.datum_lat_deg = Some(43.4);
    settings.frame.datum_lon_deg = Some(-5.2);
    println!(
        "ingest cost at 100 Hz attitude + 10 Hz GNSS ({}):",
        voyage.display()
    );
    for suite in [Suite::Nmea, Suite::Seapath23, Suite::Em3000] {
        let d = voyage_datagrams(voyage, suite, epoch_ms)?;
        let span = d.last().map_or(0.0, |x| x.0) - d.first().map_or(0.0, |x| x.0);
        let bytes: usize = d.iter().map(|x| x.1.len()).sum();
        let mut best = f64::INFINITY;
        let mut published = 0;
        for _ in 0..5 {
            let mut ingest = crate::ingest::Ingest::new(&settings);
            let t0 = std::time::Instant::now();
            for (t, bytes) in &d {
                let out =
                    ingest.datagram(std::hint::black_box(bytes), epoch_ms as f64 / 1000.0 + t);
                std::hint::black_box(&out);
            }
            best = best.min(t0.elapsed().as_secs_f64());
            published = ingest.counts.published;
        }
        println!(
            "  {suite:?} in process: {} datagrams ({:.0} per s of data, {:.0} B/s), {published} states; {:.2} µs per datagram, {:.3} % of one core",
            d.len(),
            d.len() as f64 / span,
            bytes as f64 / span,
            1e6 * best / d.len() as f64,
            100.0 * best / span
        );
    }
    // The real process, fed in real time.
    let d = voyage_datagrams(voyage, Suite::Nmea, epoch_ms)?;
    let log =
        std::env::temp_dir().join(format!("shipcast-bench-ingest-{}.log", std::process::id()));
    let exe = std::env::current_exe().context("finding this executable")?;
    let prefix = format!("shipcast-bench-ingest-{}/", std::process::id());
    let mut child = std::process::Command::new(exe)
        .args([
            "ingest",
            "--udp",
            "127.0.0.1:0",
            "--epoch",
            "1798070400",
            "--datum",
            "43.4,-5.2",
            "--prefix",
            &prefix,
        ])
        .env("RUST_LOG", "info")
        .stderr(std::fs::File::create(&log)?)
        .spawn()
        .context("starting shipcast ingest")?;
    let result = (|| -> Result<(f64, f64, u64)> {
        let started = std::time::Instant::now();
        let to: SocketAddr = loop {
            let text = std::fs::read_to_string(&log).unwrap_or_default();
            if let Some(a) = text
                .split("listening on udp ")
                .nth(1)
                .and_then(|r| r.split_whitespace().next())
            {
                break a
                    .parse()
                    .with_context(|| format!("the ingest's address {a:?}"))?;
            }
            if started.elapsed() > Duration::from_secs(30) || child.try_wait()?.is_some() {
                anyhow::bail!("shipcast ingest did not start listening: {text}");
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        let socket = UdpSocket::bind(("127.0.0.1", 0))?;
        // A second at real time before the measurement (start-up, first states), then `seconds`.
        let (settle, span) = (1.0, seconds.min(d.last().map_or(0.0, |x| x.0) - 1.0));
        let (wall0, t0) = (std::time::Instant::now(), d[0].0);
        let mut cpu0 = None;
        let mut sent = 0u64;
        for (t, bytes) in &d {
            let due = t - t0;
            if due > settle + span {
                break;
            }
            if cpu0.is_none() && due >= settle {
                cpu0 = Some((cpu_seconds(child.id())?, std::time::Instant::now()));
            }
            if let Some(wait) = Duration::from_secs_f64(due).checked_sub(wall0.elapsed()) {
                std::thread::sleep(wait);
            }
            socket.send_to(bytes, to)?;
            sent += 1;
        }
        let (c0, w0) =
            cpu0.ok_or_else(|| anyhow::anyhow!("the voyage is shorter than the settling second"))?;
        Ok((
            cpu_seconds(child.id())? - c0,
            w0.elapsed().as_secs_f64(),
            sent,
        ))
    })();
    // SAFETY: kill(2) on our own child, not reaped yet.
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
    let _ = child.wait();
    let text = std::fs::read_to_string(&log).unwrap_or_default();
    let _ = std::fs::remove_file(&log);
    let (cpu, wall, sent) = result?;
    let counts = text
        .split("ingest stopped: ")
        .nth(1)
        .and_then(|r| r.lines().next())
        .unwrap_or("(no final counts)");
    println!(
        "  Nmea, the shipcast ingest process (UDP, IEC 61162-450, publishing on iceoryx2), {sent} datagrams over {wall:.1} s in real time: {:.3} s of CPU, {:.2} % of one core (target ≤ 2 %)",
        cpu,
        100.0 * cpu / wall
    );
    println!("  its counts: {counts}");
    Ok(())
}
