//! The `shipcast` command line: argument parsing and each subcommand's I/O (files, progress
//! bars, printing). No physics here: each subcommand parses its arguments, calls one library
//! function and prints what it returns. One file per command family: [`sim`] (simulate,
//! inspect, hull, validate), [`learn`] (train, evaluate, study), [`fit`] (the pipeline), [`live`] (serve, replay,
//! watch), [`demo`], [`reconstruct`] (reconstruct-check); the benchmarks dispatch to each.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Result;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use crate::vessel::scenario::Scenario;

mod demo;
mod fit;
mod learn;
mod live;
mod reconstruct;
mod sensors;
mod sim;

/// shipcast — real-time 6-DoF ship motion forecasting in waves (Silva & Maki's LSTM method).
///
/// A 6-DoF DTMB 5415 simulator that writes voyages (MCAP), training and evaluation of the LSTM,
/// the paper's study, and the real-time daemon over iceoryx2. Start with `shipcast simulate`
/// (the paper's course-keeping scenario), `shipcast inspect voyages/course-keeping-0000.mcap`,
/// then `shipcast serve`, `shipcast watch` and `shipcast replay voyages/course-keeping-0000.mcap`
/// in three terminals (docs/serve.md).
#[derive(Debug, Parser)]
#[command(name = "shipcast", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate voyages of a scenario (one MCAP file per run, all cores, progress bar).
    ///
    /// Examples:
    ///   shipcast simulate                                   # 10 course-keeping runs → voyages/
    ///   shipcast simulate --scenario config/scenarios/turning-circle.toml --runs 640 --seed 1 --out data/tc
    ///   shipcast simulate --builtin roll-decay --runs 1
    ///   shipcast simulate --sweep config/scenarios/envelope/sweep.toml --runs 2000 --out data/envelope-train
    ///   shipcast simulate --sweep config/scenarios/envelope/sweep.toml --cells --runs 2 --seed 2 --out data/envelope-cells
    #[command(verbatim_doc_comment)]
    Simulate(sim::SimulateArgs),
    /// Print a voyage's channels, duration and the statistics of each degree of freedom.
    ///
    /// Examples:
    ///   shipcast inspect replay/course-keeping-0000.mcap
    ///   shipcast inspect data/radar/course-keeping-radar-0000.mcap --scan-image scan.svg --scan-at 120
    #[command(verbatim_doc_comment)]
    Inspect {
        /// The voyage (.mcap).
        file: PathBuf,
        /// Draw one radar rotation of `/wave_scan` seen from above into this SVG: the return
        /// (shadowed cells grey) and, when the voyage holds the true sea (`/wave_field`, a
        /// simulated voyage), the true elevation at the same cells and times beside it.
        #[arg(long)]
        scan_image: Option<PathBuf>,
        /// Data time (s) of the rotation to draw: the last one starting at or before it.
        /// Default: the last rotation.
        #[arg(long, requires = "scan_image", allow_negative_numbers = true)]
        scan_at: Option<f64>,
        /// Grid cell of the image (m).
        #[arg(long, default_value_t = 20.0, requires = "scan_image")]
        scan_cell_m: f64,
    },
    /// Write a complete copy of a voyage left unfinished (kill -9, a power cut, a full disk)
    /// with every message up to the last complete record, and say how many were kept.
    ///
    /// Example:
    ///   shipcast recover recordings/shipcast-20261215T120000Z-0001.mcap
    #[command(verbatim_doc_comment)]
    Recover {
        /// The damaged voyage (.mcap); never modified.
        file: PathBuf,
        /// Where to write the complete copy. Default: FILE with `.recovered.mcap`.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Hull geometry: import a mesh into a section table.
    #[command(subcommand)]
    Hull(sim::HullCommand),
    /// Run the simulator's validation (calm speed, decays, turning circle, a batch of SS7
    /// seeds) and write the figures and plots of docs/simulator.md; with --rao, measure its
    /// RAOs in regular waves and compare them with the BEM database; with --sea, check its
    /// seas (Hs, directional spread) as a buoy would measure them.
    ///
    /// Examples:
    ///   shipcast validate --out docs/simulator
    ///   shipcast validate --rao --hydrodynamics bem --out docs/simulator/rao/bem
    ///   shipcast validate --rao --speeds 0 --headings 90 --omegas 0.5,0.54,0.6 --out /tmp/rao
    ///   shipcast validate --sea --out docs/simulator/sea
    #[command(verbatim_doc_comment)]
    Validate(sim::ValidateArgs),
    /// Make your own model in one command: simulate the voyages of a scenario (or split
    /// recorded ones), train with the bundled models' recipe within the time given, record the
    /// training envelope, calibrate σ on voyages of their own, evaluate on held-out voyages
    /// (the paper's L2 against the linear FIR baseline; skill and ±2σ by lead through the
    /// daemon's own tick) and write the model's card (OUT/card.md). Rerun with the same --out
    /// after a kill or a change: finished, current stages are skipped and training resumes
    /// from its checkpoint. The model is OUT/model: `shipcast serve --model OUT/model`.
    ///
    /// Examples:
    ///   shipcast fit --out models/mine                        # 15 minutes, course keeping
    ///   shipcast fit --builtin turning-circle --skip-diverged --out models/turn
    ///   shipcast fit --minutes 90 --out models/ck-full        # the bundled model's sizes
    ///   shipcast fit --voyages recordings/ --out models/own   # the ship's own recordings
    #[command(verbatim_doc_comment)]
    Fit(fit::FitArgs),
    /// Train an LSTM on voyages (split, estimated frame, probes, scalers, Adam; progress bar).
    ///
    /// Example:
    ///   shipcast train --config config/train/course-keeping.toml --voyages data/ck --out models/ck
    /// Checkpoints go to OUT/checkpoint; `--resume` continues from there exactly.
    #[command(verbatim_doc_comment)]
    Train(learn::TrainArgs),
    /// Evaluate a model on voyages: the paper's L2 and L∞ per DoF, best/worst time histories
    /// with ± 5σ, PDFs, the linear FIR baseline beside it, uncertainty coverage (report.json +
    /// SVG).
    ///
    /// Example:
    ///   shipcast evaluate --model models/ck --voyages data/ck-val --train-voyages data/ck --out reports/ck
    ///   shipcast evaluate --horizon --model config/models/course-keeping --voyages data/ck-test --out reports/ck-horizon
    #[command(verbatim_doc_comment)]
    Evaluate(learn::EvaluateArgs),
    /// Calibrate a model's σ by DoF and lead on calibration voyages (kept apart from training
    /// and evaluation): the daemon's tick over them, the normalised errors' 95 % quantile per
    /// DoF and lead; written into the model's model.json as its `calibration` block, which
    /// serve, evaluate and the demo apply.
    ///
    /// Example:
    ///   shipcast calibrate --model config/models/course-keeping --voyages data/ck-cal
    #[command(verbatim_doc_comment)]
    Calibrate(learn::CalibrateArgs),
    /// Measure a model's training envelope on its training voyages (or voyages of the same
    /// scenario and seeds) and write it into its model.json as the `envelope` block: the
    /// speed, wave direction relative to the heading, Hs, mean period and spreading of the
    /// sea, and the RMS and encounter period of what the probes see, measured as the daemon
    /// measures them live. `serve` flags a forecast `outside_envelope` beyond it (margins in
    /// `[verification.margins]`). `shipcast train` records one by itself.
    ///
    /// Example:
    ///   shipcast envelope --model config/models/course-keeping --voyages data/ck-train
    #[command(verbatim_doc_comment)]
    Envelope(learn::EnvelopeArgs),
    /// The paper's convergence study: training runs × probes on the estimated frame, the
    /// actual frame beside it, the FIR baseline, all on the same held-out voyages; resumable
    /// (finished models in OUT/data are skipped); writes OUT/report.md, OUT/study.json and
    /// OUT/figures/.
    ///
    /// Example:
    ///   RAYON_NUM_THREADS=1 shipcast study --config config/study/cpu.toml --out docs/study
    Study {
        /// Study file (TOML), e.g. config/study/paper.toml.
        #[arg(long)]
        config: PathBuf,
        /// Study directory (report, figures; voyages and models under its data directory).
        #[arg(long)]
        out: PathBuf,
    },
    /// Benchmarks. `shipcast bench simulate` prints the simulator's real-time factor per core;
    /// `shipcast bench model` the LSTM's training and MC-dropout inference throughput;
    /// `shipcast bench tick` the daemon's tick compute against the machine's sgemm rate;
    /// `shipcast bench ingest` the sensors' ingest as a share of one core.
    #[command(subcommand)]
    Bench(BenchCommand),
    /// The forecasting daemon: subscribes to ship_state and wave_field over iceoryx2, ticks the
    /// MC-dropout LSTM every 0.5 s of data time, publishes forecast and status, records MCAP.
    ///
    /// Examples:
    ///   shipcast serve                                      # bundled course-keeping model
    ///   shipcast serve --config config/shipcast.toml
    ///   shipcast serve --clock lockstep --ticks 100 --record-dir /tmp/rec
    /// Stop with SIGTERM or Ctrl-C: the tick finishes, the recording is closed, exit 0.
    #[command(verbatim_doc_comment)]
    Serve(live::ServeArgs),
    /// The product in one command: simulates a voyage, starts the daemon (bundled model) and
    /// the ship publishing live over iceoryx2 as separate processes, and shows the forecasts
    /// (the next 60 s of heave, roll and pitch with their ± 2σ band, the running skill) as
    /// they arrive. The daemon records MCAP into RECORD_DIR; Ctrl-C stops everything cleanly.
    ///
    /// Examples:
    ///   shipcast demo                                       # 30 min of SS7, real time
    ///   shipcast demo --speed 10 --duration 600             # ten times faster
    ///   shipcast demo --builtin turning-circle --speed 4
    #[command(verbatim_doc_comment)]
    Demo(demo::DemoArgs),
    /// Publish a voyage's ship states and wave fields over iceoryx2 (as the onboard sensors
    /// would), for `shipcast serve` to forecast from.
    ///
    /// Examples:
    ///   shipcast replay voyages/course-keeping-0000.mcap --speed 10
    ///   shipcast replay voyages/course-keeping-0000.mcap --nmea 127.0.0.1:10110   # as sensors, for `shipcast ingest`
    #[command(verbatim_doc_comment)]
    Replay(live::ReplayArgs),
    /// Read the ship's own sensors (NMEA 0183 over UDP, IEC 61162-450, a serial line or a
    /// file; Seapath and EM 3000 telegrams), check every sentence, and publish one ship state
    /// per 0.5 s tick on /ship_state for `shipcast serve` (docs/sensors.md).
    ///
    /// Examples:
    ///   shipcast ingest                                     # UDP 0.0.0.0:10110, sensor time
    ///   shipcast ingest --udp 239.192.0.1:60001 --datum 43.4,-5.2
    ///   shipcast ingest --config deploy/ingest.toml
    ///   shipcast ingest --file bridge.nmea --time arrival
    /// With the simulated sensors: shipcast replay VOYAGE --nmea 127.0.0.1:10110 (it prints the
    /// --epoch and --datum the ingest needs).
    #[command(verbatim_doc_comment)]
    Ingest(sensors::IngestArgs),
    /// Subscribe to the daemon's forecasts and print them (a line per tick, or JSON lines).
    ///
    /// Example: shipcast watch --count 10
    #[command(verbatim_doc_comment)]
    Watch(live::WatchArgs),
    /// Check wave reconstruction on simulated SS7 seas: correlation and RMS error against
    /// prediction time inside/outside the prediction zone (SVG + skill.json), and the cost
    /// of one reconstruction (release build: `cargo run --release -- reconstruct-check`).
    ReconstructCheck {
        /// Where the SVG plots and skill.json go.
        #[arg(long, default_value = "docs/reconstruction")]
        out: PathBuf,
        /// Seeds of the realised seas (three windows each).
        #[arg(long, default_value_t = 32)]
        seeds: u64,
        /// Instead: forecast skill against horizon, true field vs the field reconstructed from
        /// the voyage's sensor (voyages of config/scenarios/course-keeping-sensor.toml, the
        /// bundled course-keeping model, the daemon's defaults): SVG + skill.json in --out
        /// (use docs/reconstruction-skill), the table on stdout.
        #[arg(long)]
        forecast_skill: bool,
        /// With --forecast-skill: voyages simulated (seeds 100, 101, …).
        #[arg(long, default_value_t = 4)]
        voyages: u64,
        /// With --forecast-skill: length of each voyage (s).
        #[arg(long, default_value_t = 600.0)]
        duration: f64,
        /// With --forecast-skill: the scenario whose voyages carry the sensor.
        #[arg(long, default_value = "config/scenarios/course-keeping-sensor.toml")]
        scenario: PathBuf,
        /// With --forecast-skill: the model directory.
        #[arg(long, default_value = crate::daemon::config::BUNDLED_COURSE_KEEPING)]
        model: PathBuf,
        /// With --forecast-skill: the wave source scored beside the true field. `sensor`: the
        /// scenario's point sensor (docs/reconstruction-skill.md). `radar`: a wave radar (the
        /// default `[radar]`: 300–2000 m, 2 s rotation, shadowing, tilt and 10 % noise on)
        /// swept along each voyage's realised track from its true sea and inverted as the
        /// lockstep daemon would (80 s window, every 2 s, direction estimated), side by side
        /// with the true field and, if the scenario has one, the point sensor; writes
        /// radar-skill.md, skill-sources.svg and eta-at-ship.svg (use --out docs/radar).
        /// Example: shipcast reconstruct-check --forecast-skill --source radar --voyages 3
        /// --duration 480 --out docs/radar
        #[arg(long, value_enum, default_value_t = reconstruct::Source::Sensor, verbatim_doc_comment)]
        source: reconstruct::Source,
        /// With --source radar: seconds of sweeps each inversion uses (the daemon's
        /// [reconstruction.radar.inversion] window_s, default 80). With 60 the slowest wave
        /// groups do not reach the hull's aft probes from the radar's 300 m blind disc within
        /// the window (docs/radar.md: the zone covered no forecast at 60 s, every one at 80 s).
        #[arg(long)]
        radar_window_s: Option<f64>,
        /// With --source radar: the radar's feed and inversion from this serve configuration's
        /// [reconstruction.radar] (config/shipcast.toml; e.g. omega_count or max_samples under
        /// [reconstruction.radar.inversion]), to score other inversion settings the way the
        /// daemon would run them; --radar-window-s, if given too, sets the window.
        #[arg(long)]
        radar_config: Option<PathBuf>,
        /// With --source radar: imperfections of the radar switched off (comma-separated:
        /// shadowing, tilt, noise), to see what each costs; all three off is an ideal radar
        /// (the elevation itself in every cell): what the inversion and the horizon lose on
        /// their own. Example: --radar-off shadowing,tilt,noise
        #[arg(long, value_enum, value_delimiter = ',')]
        radar_off: Vec<reconstruct::Imperfection>,
    },
}

#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// The LSTM (3×250, 27 probes): training step B 8 × T 720 (forward + backward + Adam) and
    /// MC-dropout ensemble inference (32 members over 720 ticks).
    Model,
    /// The daemon's tick compute (3×250 LSTM, 27 probes) over ensemble sizes and horizons:
    /// p50/p99, FLOPs per tick, achieved GFLOP/s, beside the machine's sgemm rate; then the
    /// jobs beside the tick at the daemon's defaults: the point-sensor reconstruction and the
    /// radar inversion per update (their own thread), and the operability step.
    Tick {
        /// Ensemble sizes N.
        #[arg(long, value_delimiter = ',', default_values_t = [16, 32, 64])]
        members: Vec<usize>,
        /// Horizons H (steps of 0.5 s).
        #[arg(long, value_delimiter = ',', default_values_t = [60, 120, 240])]
        horizons: Vec<usize>,
        /// Timed ticks per cell.
        #[arg(long, default_value_t = 40)]
        ticks: usize,
        /// Also measure the warm-up (ticks until a cold start agrees with a warm state to 1 %
        /// of the output std) of the bundled models on these voyages.
        #[arg(long)]
        warmup_voyages: Vec<PathBuf>,
    },
    /// The cost of `shipcast ingest` at 100 Hz attitude and 10 Hz GNSS: the pure ingest per
    /// suite in this process, then a real ingest process fed over UDP in real time, its CPU
    /// from /proc as a share of one core (docs/sensors.md).
    Ingest {
        /// The voyage whose states the simulated sensors send.
        #[arg(long, default_value = "replay/course-keeping-0000.mcap")]
        voyage: PathBuf,
        /// Seconds the real process is fed in real time.
        #[arg(long, default_value_t = 30.0)]
        seconds: f64,
    },
    /// Real-time factor of the simulator on the course-keeping scenario, per core and in all.
    Simulate {
        /// Runs to time (360 s each, plus the pre-roll).
        #[arg(long, default_value_t = 8)]
        runs: u64,
        /// Radiation and diffraction model (default: the ship file's).
        #[arg(long, value_enum)]
        hydrodynamics: Option<sim::Hydrodynamics>,
    },
}

/// Entry point of the binary.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    // Colours only on a terminal: logs to a file or the journal stay plain text.
    use std::io::IsTerminal;
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .init();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", describe(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes on one line, each cause once (library errors already carry their
/// causes in their messages).
fn describe(e: &anyhow::Error) -> String {
    let mut msg = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !msg.contains(&c) {
            msg.push_str(": ");
            msg.push_str(&c);
        }
    }
    msg
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Simulate(a) => sim::simulate(a),
        Command::Inspect {
            file,
            scan_image,
            scan_at,
            scan_cell_m,
        } => sim::inspect(
            &file,
            scan_image.map(|out| sim::ScanImage {
                out,
                at: scan_at,
                cell_m: scan_cell_m,
            }),
        ),
        Command::Recover { file, out } => sim::recover(&file, out.as_deref()),
        Command::Hull(sim::HullCommand::Import { stl, out, stations }) => {
            sim::hull_import(&stl, &out, stations)
        }
        Command::Validate(a) => sim::validate(a),
        Command::Bench(BenchCommand::Simulate {
            runs,
            hydrodynamics,
        }) => sim::bench_simulate(runs, hydrodynamics),
        Command::ReconstructCheck {
            out,
            forecast_skill: true,
            voyages,
            duration,
            scenario,
            model,
            source,
            radar_window_s,
            radar_config,
            radar_off,
            ..
        } => reconstruct::forecast_skill(
            &scenario,
            &model,
            &out,
            voyages,
            duration,
            source,
            reconstruct::RadarInversion {
                config: radar_config.as_deref(),
                window_s: radar_window_s,
            },
            &radar_off,
        ),
        Command::ReconstructCheck { out, seeds, .. } => reconstruct::check(&out, seeds),
        Command::Bench(BenchCommand::Ingest { voyage, seconds }) => {
            sensors::bench_ingest(&voyage, seconds)
        }
        Command::Bench(BenchCommand::Model) => learn::bench_model(),
        Command::Bench(BenchCommand::Tick {
            members,
            horizons,
            ticks,
            warmup_voyages,
        }) => live::bench_tick(&members, &horizons, ticks, &warmup_voyages),
        Command::Fit(a) => fit::fit(a),
        Command::Train(a) => learn::train(a),
        Command::Evaluate(a) => learn::evaluate(a),
        Command::Calibrate(a) => learn::calibrate(a),
        Command::Envelope(a) => learn::envelope(a),
        Command::Serve(a) => live::serve(a),
        Command::Demo(a) => demo::demo(a),
        Command::Replay(a) => live::replay(a),
        Command::Ingest(a) => sensors::ingest(a),
        Command::Watch(a) => live::watch(a),
        Command::Study { config, out } => learn::study(&config, &out),
    }
}

fn load_scenario(path: Option<&Path>, builtin: Option<&str>) -> Result<Scenario> {
    Ok(match (path, builtin) {
        (Some(p), _) => Scenario::load(p)?,
        (None, Some(name)) => Scenario::builtin(name)?,
        (None, None) => Scenario::builtin("course-keeping")?,
    })
}

fn progress(len: u64, what: &str) -> ProgressBar {
    let pb = ProgressBar::new(len);
    pb.set_style(
        ProgressStyle::with_template(
            "{msg} [{elapsed_precise}] {wide_bar} {pos}/{len} ({per_sec}, eta {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    pb.set_message(what.to_owned());
    pb
}

/// A training's progress bar (`what`: train, fine-tune), hidden off a terminal.
fn epoch_bar(epochs: usize, what: &str) -> ProgressBar {
    let pb = ProgressBar::new(epochs as u64);
    pb.set_style(
        ProgressStyle::with_template(&format!(
            "{what} [{{elapsed_precise}}] {{wide_bar}} epoch {{pos}}/{{len}} {{msg}} (eta {{eta}})"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    pb
}

/// One epoch on the bar of [`epoch_bar`], `expected` epochs in all; off a terminal (a service,
/// CI, nohup) a log line instead: loss, validation loss, learning rate, seconds, eta.
fn show_epoch(pb: &ProgressBar, e: &crate::train::fit::EpochReport, expected: usize) {
    pb.set_length(expected as u64);
    pb.set_position(e.epoch as u64);
    let val = e.val_loss.map_or("-".into(), |v| format!("{v:.4}"));
    pb.set_message(format!(
        "loss {:.4} val {val} lr {:.1e}",
        e.train_loss, e.learning_rate
    ));
    if pb.is_hidden() {
        let eta = expected.saturating_sub(e.epoch) as f64 * e.seconds;
        tracing::info!(
            "epoch {}/{expected}: loss {:.4}, validation {val}, lr {:.1e}, {:.1} s, eta {:.0} s",
            e.epoch,
            e.train_loss,
            e.learning_rate,
            e.seconds,
            eta
        );
    }
}
