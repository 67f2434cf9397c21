//! `shipcast demo`: the product in one command. It simulates a voyage of the ship, starts the
//! daemon (`shipcast serve`, a child process) and the ship (`shipcast replay` of that voyage at
//! real-time pace, another child process: the sensors publishing over iceoryx2), subscribes
//! to the forecasts and the ship's motion itself, and shows them in the terminal
//! ([`crate::daemon::display`]) until the voyage ends or Ctrl-C. The daemon records MCAP as it
//! would onboard; the children's logs and the simulated voyage go to `RECORD_DIR/demo/`. The
//! daemon also serves the crew's page (`--crew`, http://127.0.0.1:8780/ by default).

use std::collections::VecDeque;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant, SystemTime};

use anyhow::{Context, Result, bail};
use clap::Args;
use iceoryx2::prelude::{CallbackProgression, WaitSetBuilder};

use crate::daemon::display::{self, Skill};
use crate::daemon::ipc::{self, Direction, Names, Receiver};
use crate::msg::{Forecast, Operability, ShipState};

#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Scenario of the simulated ship (TOML). Default: the built-in course-keeping scenario
    /// (DTMB 5415, 20 kn, SS7 stern-quartering seas, autopilot).
    #[arg(long, conflicts_with = "builtin")]
    pub scenario: Option<PathBuf>,
    /// A built-in scenario instead: course-keeping or turning-circle (which picks the bundled
    /// turning-circle model unless --model says otherwise).
    #[arg(long)]
    pub builtin: Option<String>,
    /// Sea seed of the voyage.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Length of the simulated voyage (s); the demo ends with it.
    #[arg(long, default_value_t = 1800.0)]
    pub duration: f64,
    /// Pace of the ship: 1 = real time, the daemon on its live clock (as onboard); any other
    /// factor (10 = ten times faster) runs the daemon on the lockstep clock (data time), and
    /// the ship never runs ahead of it: at most that factor, at the daemon's pace if slower.
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// The daemon's configuration, model and ensemble, as for `shipcast serve` (default
    /// model: the bundled one for the scenario).
    #[command(flatten)]
    pub daemon: super::live::DaemonArgs,
    /// Where the daemon records; the demo's voyage and logs go to DIR/demo/.
    #[arg(long, default_value = "recordings")]
    pub record_dir: PathBuf,
    /// iceoryx2 service prefix (`shipcast watch` in another terminal sees the demo's forecasts
    /// with the default).
    #[arg(long, default_value = crate::msg::service::DEFAULT_PREFIX)]
    pub prefix: String,
    /// Also serve the live view for Foxglove on this port (ws://127.0.0.1:PORT; the layout is
    /// deploy/foxglove-layout.json).
    #[arg(long, value_name = "PORT")]
    pub foxglove: Option<u16>,
    /// The crew's page (go/no-go lights, the next quiet window, the motion and its forecast)
    /// on http://127.0.0.1:PORT/; 0 picks a free port (the URL is printed).
    #[arg(long, value_name = "PORT", default_value_t = 8780)]
    pub crew: u16,
    /// No crew page.
    #[arg(long)]
    pub no_crew: bool,
    /// A line every 10 s of data instead of the redrawn view (the default when stdout is not
    /// a terminal).
    #[arg(long)]
    pub plain: bool,
}

/// A child process whose stderr goes to a log file.
struct Proc {
    what: &'static str,
    child: Child,
    log: PathBuf,
}

impl Proc {
    fn spawn(what: &'static str, args: &[String], log: PathBuf) -> Result<Self> {
        let exe = std::env::current_exe().context("finding the shipcast executable")?;
        let file = std::fs::File::create(&log)
            .with_context(|| format!("creating the log {}", log.display()))?;
        let mut cmd = Command::new(exe);
        cmd.args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(file);
        if std::env::var_os("RUST_LOG").is_none() {
            cmd.env("RUST_LOG", "shipcast=info");
        }
        let child = cmd
            .spawn()
            .with_context(|| format!("starting the {what}"))?;
        Ok(Self { what, child, log })
    }

    fn log_tail(&self) -> String {
        let text = std::fs::read_to_string(&self.log).unwrap_or_default();
        let lines: Vec<&str> = text.lines().collect();
        lines[lines.len().saturating_sub(15)..].join("\n")
    }

    /// Exited already? An error carries the log's tail.
    fn check(&mut self) -> Result<Option<std::process::ExitStatus>> {
        let s = self
            .child
            .try_wait()
            .with_context(|| format!("checking on the {}", self.what))?;
        match s {
            Some(s) if !s.success() => bail!(
                "the {} exited with {s}; its log ({}) ends:\n{}",
                self.what,
                self.log.display(),
                self.log_tail()
            ),
            s => Ok(s),
        }
    }

    /// SIGTERM, then up to `within` for a clean exit, then SIGKILL.
    fn stop(&mut self, within: Duration) -> Result<std::process::ExitStatus> {
        if let Some(s) = self.child.try_wait()? {
            return Ok(s);
        }
        // SAFETY: kill(2) with the pid of our own child, which has not been reaped yet.
        unsafe {
            libc::kill(self.child.id() as libc::pid_t, libc::SIGTERM);
        }
        let t0 = Instant::now();
        while t0.elapsed() < within {
            if let Some(s) = self.child.try_wait()? {
                return Ok(s);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        self.child.kill()?;
        bail!(
            "the {} did not stop within {within:?} of SIGTERM (killed); its log: {}",
            self.what,
            self.log.display()
        )
    }
}

/// Waits for the daemon's "listening on" line (every service open): clients started before
/// that could create the same services at the same instant, which iceoryx2 0.10 does not
/// always survive.
fn wait_listening(serve: &mut Proc) -> Result<()> {
    let t0 = Instant::now();
    loop {
        let log = std::fs::read_to_string(&serve.log).unwrap_or_default();
        if log.contains("listening on") {
            return Ok(());
        }
        if serve.check()?.is_some() {
            bail!(
                "the daemon exited before listening; log:\n{}",
                serve.log_tail()
            );
        }
        if t0.elapsed() > Duration::from_secs(60) {
            bail!(
                "the daemon did not open its services within 60 s; log:\n{}",
                serve.log_tail()
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The crew page's URL, from the daemon's "crew page on …" line.
fn crew_url(serve: &Proc) -> Option<String> {
    let log = std::fs::read_to_string(&serve.log).ok()?;
    log.lines()
        .find_map(|l| l.split("crew page on ").nth(1))
        .map(|u| u.trim().to_owned())
}

pub fn demo(a: DemoArgs) -> Result<()> {
    if !(a.duration.is_finite() && a.duration > 0.0) {
        bail!(
            "--duration {}: must be a positive number of seconds",
            a.duration
        );
    }
    if !(a.speed.is_finite() && a.speed > 0.0) {
        bail!("--speed {}: must be a positive factor", a.speed);
    }
    // A closed terminal (SIGHUP to the demo or its process group) stops the demo as Ctrl-C
    // does: the children get SIGTERM and the recording is closed.
    crate::daemon::runtime::catch_sighup();
    let started = SystemTime::now();
    let dir = a.record_dir.join("demo");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;

    // The ship's voyage, simulated up front (seconds), then published at real-time pace.
    let mut sc = super::load_scenario(a.scenario.as_deref(), a.builtin.as_deref())?;
    sc.config.duration = a.duration;
    let name = sc.config.name.clone();
    eprintln!(
        "simulating {:.0} s of the ship ({name}, seed {}) …",
        a.duration, a.seed
    );
    let run = sc.run(a.seed, 0)?;
    let voyage = dir.join(format!("ship-{name}-seed{}.mcap", a.seed));
    crate::voyage::write_voyage(&voyage, &sc, a.seed, 0, &run)?;

    let mut serve_args: Vec<String> = vec!["serve".into(), "--prefix".into(), a.prefix.clone()];
    serve_args.extend(["--record-dir".into(), a.record_dir.display().to_string()]);
    let mut daemon = a.daemon.clone();
    if daemon.model.is_none() && daemon.config.is_none() {
        daemon.model = Some(crate::daemon::config::bundled_model(&name));
    }
    serve_args.extend(daemon.to_args());
    if let Some(port) = a.foxglove {
        serve_args.extend(["--foxglove".into(), port.to_string()]);
    }
    if !a.no_crew {
        serve_args.extend(["--crew".into(), a.crew.to_string()]);
    }
    if a.speed != 1.0 {
        // The live clock follows the wall clock (data from 10 s ahead would be an outlier);
        // a faster ship needs the daemon to tick on data time.
        serve_args.extend(["--clock".into(), "lockstep".into()]);
    }
    let mut serve = Proc::spawn("daemon", &serve_args, dir.join("serve.log"))?;
    if let Err(e) = wait_listening(&mut serve) {
        let _ = serve.stop(Duration::from_secs(5));
        return Err(e);
    }

    let crew = crew_url(&serve);
    if let Some(url) = &crew {
        eprintln!("the crew's page: {url} (open it in a browser)");
    }
    let result = watch_while_the_ship_sails(&a, &voyage, &dir, &mut serve, crew.as_deref());
    let stopped = serve.stop(Duration::from_secs(10));
    let view = result?;
    let status = stopped?;
    if !status.success() {
        bail!(
            "the daemon exited with {status}; log ({}):\n{}",
            serve.log.display(),
            serve.log_tail()
        );
    }
    let mut recorded: Vec<PathBuf> = std::fs::read_dir(&a.record_dir)
        .map(|d| {
            d.filter_map(|e| e.ok())
                .filter(|e| {
                    e.path().extension().is_some_and(|x| x == "mcap")
                        && e.metadata()
                            .and_then(|m| m.modified())
                            .is_ok_and(|t| t >= started)
                })
                .map(|e| e.path())
                .collect()
        })
        .unwrap_or_default();
    recorded.sort();
    // The terminal may be gone (SIGHUP): write what we can, never panic on it.
    let mut out = std::io::stdout().lock();
    let _ = writeln!(
        out,
        "\n{} forecasts received{}. Recorded (open in Foxglove, or `shipcast inspect`):",
        view.forecasts,
        if crate::daemon::runtime::hangup_requested() {
            " (stopped by SIGHUP)"
        } else if view.interrupted {
            " (stopped by Ctrl-C)"
        } else {
            " (the voyage ended)"
        }
    );
    for f in &recorded {
        let _ = writeln!(out, "  {}", f.display());
    }
    let (t, wall) = view.sailed;
    if a.speed != 1.0 && wall > Duration::ZERO {
        let _ = writeln!(
            out,
            "The ship sailed {t:.0} s in {:.0} s of wall time: {:.1}× real time (asked {}×; the \
             ship waits for the daemon's ticks when they are slower).",
            wall.as_secs_f64(),
            t / wall.as_secs_f64(),
            a.speed
        );
    }
    let _ = writeln!(
        out,
        "Logs: {} and {}; the ship's voyage: {}",
        dir.join("serve.log").display(),
        dir.join("ship.log").display(),
        voyage.display()
    );
    Ok(())
}

/// What the view saw.
struct Seen {
    forecasts: u64,
    interrupted: bool,
    /// Data time of the latest forecast (s) and the wall time the ship sailed.
    sailed: (f64, Duration),
}

/// Starts the ship, shows the forecasts until the voyage ends or a signal, stops the ship.
fn watch_while_the_ship_sails(
    a: &DemoArgs,
    voyage: &Path,
    dir: &Path,
    serve: &mut Proc,
    crew: Option<&str>,
) -> Result<Seen> {
    let node = ipc::node("shipcast-demo")?;
    let forecasts: Receiver<Forecast> =
        ipc::stream(&node, &Names::new(&a.prefix).forecast(), Direction::Output)?.receiver()?;
    let mut view = View::open(&node, &a.prefix)?;
    let mut ship = spawn_ship(a, voyage, dir)?;

    let waitset = WaitSetBuilder::new()
        .create::<ipc::Svc>()
        .map_err(|e| anyhow::anyhow!("iceoryx2: creating the WaitSet: {e:?}"))?;
    let _wake = waitset
        .attach_notification(&forecasts.listener)
        .map_err(|e| anyhow::anyhow!("iceoryx2: attaching the forecast listener: {e:?}"))?;
    let _poll = waitset
        .attach_interval(Duration::from_millis(100))
        .map_err(|e| anyhow::anyhow!("iceoryx2: attaching the interval: {e:?}"))?;

    let redraw = !a.plain && std::io::stdout().is_terminal();
    let header = header(a, voyage, crew);
    let mut seen = Seen {
        forecasts: 0,
        interrupted: false,
        sailed: (0.0, Duration::ZERO),
    };
    let sailing = Instant::now();
    let mut last_forecast = Instant::now();
    let mut failure: Option<anyhow::Error> = None;
    let mut out = std::io::stdout().lock();
    let result = waitset.wait_and_process(|_| {
        if crate::daemon::runtime::hangup_requested() {
            seen.interrupted = true;
            return CallbackProgression::Stop;
        }
        match view.drain(&forecasts, &mut seen, sailing) {
            Err(e) => {
                failure = Some(e);
                return CallbackProgression::Stop;
            }
            Ok(0) => {}
            Ok(_) => {
                last_forecast = Instant::now();
                let _ = out.write_all(view.text(redraw, &header, dir).as_bytes());
                let _ = out.flush();
            }
        }
        // The voyage over (the ship exited and the daemon has caught up), or a child failed.
        let caught_up = view
            .latest
            .as_ref()
            .is_some_and(|f| f.t >= a.duration - 1e-6)
            || last_forecast.elapsed() > Duration::from_secs(3);
        match ship.check().and_then(|s| Ok((s, serve.check()?))) {
            Ok((Some(_), None)) if !caught_up => CallbackProgression::Continue,
            Ok((Some(_), _)) => CallbackProgression::Stop,
            Ok((None, Some(_))) => {
                failure = Some(anyhow::anyhow!(
                    "the daemon stopped by itself; log:\n{}",
                    serve.log_tail()
                ));
                CallbackProgression::Stop
            }
            Ok((None, None)) => CallbackProgression::Continue,
            Err(e) => {
                failure = Some(e);
                CallbackProgression::Stop
            }
        }
    });
    seen.interrupted |= matches!(
        result,
        Ok(iceoryx2::waitset::WaitSetRunResult::TerminationRequest
            | iceoryx2::waitset::WaitSetRunResult::Interrupt)
    );
    let ship_stopped = ship.stop(Duration::from_secs(5));
    if let Some(e) = failure {
        return Err(e);
    }
    result.map_err(|e| anyhow::anyhow!("iceoryx2: waiting: {e:?}"))?;
    ship_stopped?;
    Ok(seen)
}

/// The simulated ship: `shipcast replay` of the voyage at the demo's pace.
fn spawn_ship(a: &DemoArgs, voyage: &Path, dir: &Path) -> Result<Proc> {
    let mut ship_args: Vec<String> = vec![
        "replay".into(),
        voyage.display().to_string(),
        "--prefix".into(),
        a.prefix.clone(),
        "--speed".into(),
        a.speed.to_string(),
    ];
    if a.speed != 1.0 {
        // The lockstep daemon may tick slower than the factor asks (a closed-loop tick takes
        // tens of ms): the ship waits for it rather than overflowing its input buffer.
        ship_args.push("--flow-control".into());
    }
    Proc::spawn("ship (replay)", &ship_args, dir.join("ship.log"))
}

/// The view's first line: what sails, at what pace, and where the crew's page is.
fn header(a: &DemoArgs, voyage: &Path, crew: Option<&str>) -> String {
    format!(
        "shipcast demo: {} ({}) → serve → this view{}. Ctrl-C stops.",
        voyage.file_name().unwrap_or_default().to_string_lossy(),
        if a.speed == 1.0 {
            "real time".to_owned()
        } else {
            format!("{}× real time", a.speed)
        },
        crew.map(|u| format!(" and the crew's page {u}"))
            .unwrap_or_default()
    )
}

/// The streams the view reads beside the forecasts, and what it keeps of them all.
struct View {
    states: Receiver<ShipState>,
    answers: Receiver<Operability>,
    statuses: Receiver<crate::msg::Status>,
    skill: Skill,
    /// The ship states of the last 30 s.
    past: VecDeque<ShipState>,
    latest: Option<Box<Forecast>>,
    go: Option<Box<Operability>>,
    status: Option<Box<crate::msg::Status>>,
    /// Data times (s) of the next line and the next skill line when not redrawing.
    next_line: f64,
    next_skill: f64,
}

impl View {
    fn open(node: &iceoryx2::node::Node<ipc::Svc>, prefix: &str) -> Result<Self> {
        let names = Names::new(prefix);
        Ok(Self {
            states: ipc::stream(node, &names.ship_state(), Direction::Input)?.receiver()?,
            answers: ipc::stream(node, &names.operability(), Direction::Output)?.receiver()?,
            statuses: ipc::stream(node, &names.status(), Direction::Output)?.receiver()?,
            skill: Skill::new(300.0),
            past: VecDeque::new(),
            latest: None,
            go: None,
            status: None,
            next_line: 0.0,
            next_skill: 60.0,
        })
    }

    /// Takes what arrived on every stream; the number of forecasts among it.
    fn drain(
        &mut self,
        forecasts: &Receiver<Forecast>,
        seen: &mut Seen,
        sailing: Instant,
    ) -> Result<usize> {
        let (skill, past) = (&mut self.skill, &mut self.past);
        self.states.drain(|s, _| {
            skill.add_state(s);
            past.push_back(*s);
            while past.front().is_some_and(|p| p.t < s.t - 30.0) {
                past.pop_front();
            }
        })?;
        let latest = &mut self.latest;
        let n = forecasts.drain(|f, _| {
            skill.add_forecast(f);
            seen.forecasts += 1;
            seen.sailed = (f.t, sailing.elapsed());
            let mut b = latest.take().unwrap_or_default();
            *b = *f;
            *latest = Some(b);
        })?;
        keep_latest(&self.answers, &mut self.go)?;
        keep_latest(&self.statuses, &mut self.status)?;
        Ok(n)
    }

    /// What to show of the latest forecast: the whole screen when redrawing, else a line every
    /// 10 s of data time and the skill every 60 s.
    fn text(&mut self, redraw: bool, header: &str, dir: &Path) -> String {
        let Some(f) = &self.latest else {
            return String::new();
        };
        // The go/no-go lines of the answers to this forecast or the one before (the answers are
        // published just after their forecast).
        let ops = self
            .go
            .as_ref()
            .filter(|o| f.seq.saturating_sub(o.seq) <= 1)
            .map(|o| display::go_no_go(o))
            .unwrap_or_default();
        let verdict = self
            .status
            .as_ref()
            .map(|s| display::verification_line(s, f.dt))
            .unwrap_or_default();
        if redraw {
            let footer = format!(
                "\n the daemon's own check:\n{verdict}\n go / no-go:\n{ops}\n logs and the voyage: {}",
                dir.display()
            );
            format!(
                "\x1b[H\x1b[2J{}",
                display::render(f, &self.past, &self.skill, header, &footer)
            )
        } else if f.t >= self.next_line {
            self.next_line = f.t + 10.0;
            let mut line = format!("{}\n{ops}", super::live::forecast_line(f));
            if f.t >= self.next_skill {
                self.next_skill = f.t + 60.0;
                line.push_str(&format!("{}\n", display::skill_line(&self.skill)));
                line.push_str(&verdict);
            }
            line
        } else {
            String::new()
        }
    }
}

/// The latest message of a stream into `slot` (its box reused).
fn keep_latest<T: Copy + Default + std::fmt::Debug + iceoryx2::prelude::ZeroCopySend + 'static>(
    rx: &Receiver<T>,
    slot: &mut Option<Box<T>>,
) -> Result<()> {
    rx.drain(|m, _| {
        let mut b = slot.take().unwrap_or_default();
        *b = *m;
        *slot = Some(b);
    })?;
    Ok(())
}
