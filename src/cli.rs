//! The `shipcast` command line: argument parsing and each subcommand's I/O (files, progress
//! bars, printing). No physics here: the subcommands call the library and write what it returns.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};
use indicatif::{ParallelProgressIterator, ProgressBar, ProgressStyle};
use rayon::prelude::*;

use crate::msg::{ShipStateJson, WaveFieldJson};
use crate::vessel::scenario::Scenario;
use crate::vessel::sim::{Run, Sample};
use crate::vessel::{hull, validation};
use crate::voyage;

mod demo;
mod live;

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
    #[command(verbatim_doc_comment)]
    Simulate(SimulateArgs),
    /// Print a voyage's channels, duration and the statistics of each degree of freedom.
    Inspect {
        /// The voyage (.mcap).
        file: PathBuf,
    },
    /// Hull geometry: import a mesh into a section table.
    #[command(subcommand)]
    Hull(HullCommand),
    /// Run the simulator's validation (calm speed, decays, turning circle, a batch of SS7
    /// seeds) and write the figures and plots of docs/simulator.md.
    Validate(ValidateArgs),
    /// Train an LSTM on voyages (split, estimated frame, probes, scalers, Adam; progress bar).
    ///
    /// Example:
    ///   shipcast train --config config/train/course-keeping.toml --voyages data/ck --out models/ck
    /// Checkpoints go to OUT/checkpoint; `--resume` continues from there exactly.
    #[command(verbatim_doc_comment)]
    Train(TrainArgs),
    /// Evaluate a model on voyages: the paper's L2 and L∞ per DoF, best/worst time histories
    /// with ± 5σ, PDFs, the linear FIR baseline beside it, uncertainty coverage (report.json +
    /// SVG).
    ///
    /// Example:
    ///   shipcast evaluate --model models/ck --voyages data/ck-val --train-voyages data/ck --out reports/ck
    #[command(verbatim_doc_comment)]
    Evaluate(EvaluateArgs),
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
    /// `shipcast bench tick` the daemon's tick compute against the machine's sgemm rate.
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
    /// Example: shipcast replay voyages/course-keeping-0000.mcap --speed 10
    #[command(verbatim_doc_comment)]
    Replay(live::ReplayArgs),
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
    },
}

#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Training file (TOML: [data], [train], [ensemble], [baseline]).
    #[arg(long)]
    pub config: PathBuf,
    /// Directory of training voyages (.mcap); a seeded share is held out for validation.
    #[arg(long)]
    pub voyages: PathBuf,
    /// Model directory to write (weights.safetensors + model.json).
    #[arg(long)]
    pub out: PathBuf,
    /// Continue from OUT/checkpoint.
    #[arg(long)]
    pub resume: bool,
}

#[derive(Debug, Args)]
pub struct EvaluateArgs {
    /// Model directory.
    #[arg(long)]
    pub model: PathBuf,
    /// Held-out voyages to evaluate on.
    #[arg(long)]
    pub voyages: PathBuf,
    /// The model's training voyages, to fit the linear FIR baseline on (skipped when absent).
    #[arg(long)]
    pub train_voyages: Option<PathBuf>,
    /// Report directory (report.json, SVG figures).
    #[arg(long)]
    pub out: PathBuf,
    /// MC-dropout ensemble members.
    #[arg(long, default_value_t = 32)]
    pub members: usize,
    /// Seed of the ensemble's dropout masks.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// FIR baseline taps (0.5 s each).
    #[arg(long, default_value_t = 40)]
    pub baseline_lags: usize,
}

#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Scenario file (TOML). Default: the built-in course-keeping scenario.
    #[arg(long, conflicts_with = "builtin")]
    pub scenario: Option<PathBuf>,
    /// A built-in scenario: course-keeping, turning-circle, roll-decay, calm-turning-circle.
    #[arg(long)]
    pub builtin: Option<String>,
    /// Number of runs (each its own random sea).
    #[arg(long, default_value_t = 10)]
    pub runs: u64,
    /// First run index (to extend a set: runs first-run .. first-run + runs).
    #[arg(long, default_value_t = 0)]
    pub first_run: u64,
    /// Study seed; run i uses the sea seeded by SplitMix64(seed, i).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output directory (created).
    #[arg(long, default_value = "voyages")]
    pub out: PathBuf,
    /// Do not fail when runs diverge (capsize in the hard SS7 turn): report and skip them.
    #[arg(long)]
    pub skip_diverged: bool,
    /// Recorded duration, s (default: the scenario's `duration`).
    #[arg(long)]
    pub duration: Option<f64>,
}

#[derive(Debug, Subcommand)]
pub enum HullCommand {
    /// Slice an STL mesh into a section table (TOML) for the simulator.
    ///
    /// Example: shipcast hull import ../shared/data/hulls/dtmb5415.stl --out config/hulls/dtmb5415.toml
    Import {
        /// The mesh (ASCII or binary STL, metres, x forward from AP, z up from baseline).
        stl: PathBuf,
        /// Output section table.
        #[arg(long)]
        out: PathBuf,
        /// Number of stations (equally spaced over the hull's length; the simulator needs
        /// equal spacing).
        #[arg(long, default_value_t = 81)]
        stations: usize,
    },
}

#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// Where the SVG plots and validation.json go.
    #[arg(long, default_value = "docs/simulator")]
    pub out: PathBuf,
    /// SS7 course-keeping seeds to run as the stability batch (the issue asks for 1000).
    #[arg(long, default_value_t = 1000)]
    pub seeds: u64,
    /// SS7 turning-circle seeds to run (capsize rate of the hard turn in SS7).
    #[arg(long, default_value_t = 200)]
    pub turning_seeds: u64,
}

#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// The LSTM (3×250, 27 probes): training step B 8 × T 720 (forward + backward + Adam) and
    /// MC-dropout ensemble inference (32 members over 720 ticks).
    Model,
    /// The daemon's tick compute (3×250 LSTM, 27 probes) over ensemble sizes and horizons:
    /// p50/p99, FLOPs per tick, achieved GFLOP/s, beside the machine's sgemm rate.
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
    /// Real-time factor of the simulator on the course-keeping scenario, per core and in all.
    Simulate {
        /// Runs to time (360 s each, plus the pre-roll).
        #[arg(long, default_value_t = 8)]
        runs: u64,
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
        Command::Simulate(a) => simulate(a),
        Command::Inspect { file } => inspect(&file),
        Command::Hull(HullCommand::Import { stl, out, stations }) => {
            hull_import(&stl, &out, stations)
        }
        Command::Validate(a) => validate(a),
        Command::Bench(BenchCommand::Simulate { runs }) => bench_simulate(runs),
        Command::ReconstructCheck {
            out,
            forecast_skill: true,
            voyages,
            duration,
            ..
        } => {
            let r = crate::daemon::skill::report(
                Path::new("config/scenarios/course-keeping-sensor.toml"),
                Path::new("config/models/course-keeping"),
                &out,
                voyages,
                duration,
            )?;
            println!(
                "skill / correlation of the ensemble mean by horizon:\n{}",
                r.markdown
            );
            let rep = &r.report;
            for (i, v) in rep.valid_steps.iter().enumerate() {
                println!(
                    "{}: valid_steps max {}, nowcast inside the zone {:.0} %; {} reconstructions, {} failed",
                    rep.sums[i + 1].0,
                    v.iter().max().copied().unwrap_or(0),
                    100.0 * rep.nowcast_inside[i],
                    rep.reconstructions[i],
                    rep.reconstruction_failures[i],
                );
            }
            println!(
                "{} forecasts per field; wrote {}",
                rep.forecasts,
                out.display()
            );
            Ok(())
        }
        Command::ReconstructCheck { out, seeds, .. } => reconstruct_check(&out, seeds),
        Command::Bench(BenchCommand::Model) => bench_model(),
        Command::Bench(BenchCommand::Tick {
            members,
            horizons,
            ticks,
            warmup_voyages,
        }) => live::bench_tick(&members, &horizons, ticks, &warmup_voyages),
        Command::Train(a) => train(a),
        Command::Evaluate(a) => evaluate(a),
        Command::Serve(a) => live::serve(a),
        Command::Demo(a) => demo::demo(a),
        Command::Replay(a) => live::replay(a),
        Command::Watch(a) => live::watch(a),
        Command::Study { config, out } => study(&config, &out),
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

/// The ship state message of a simulator sample.
pub fn ship_state_json(s: &Sample, seq: u64) -> ShipStateJson {
    ShipStateJson {
        version: crate::msg::SHIP_STATE_VERSION,
        seq,
        t: s.t,
        x: s.x,
        y: s.y,
        z: s.z,
        roll: s.roll,
        pitch: s.pitch,
        yaw: s.yaw,
        u: s.u,
        v: s.v,
        w: s.w,
        p: s.p,
        q: s.q,
        r: s.r,
        rudder: s.rudder,
        validity: crate::msg::validity::ALL,
    }
}

/// Writes one simulated run as a voyage.
pub fn write_voyage(
    path: &Path,
    scenario: &Scenario,
    seed: u64,
    index: u64,
    run: &Run,
) -> Result<()> {
    let meta = voyage::VoyageMetadata::simulated(voyage::ScenarioRecord {
        name: scenario.config.name.clone(),
        toml: scenario.source.clone(),
        seed,
        run: u32::try_from(index).context("run index above 2³²")?,
    });
    let mut w = voyage::VoyageWriter::create(path, &meta)
        .with_context(|| format!("creating voyage {}", path.display()))?;
    let mut wave = WaveFieldJson::from_field(&run.field, 0, 0.0);
    if let Some(sea) = &scenario.config.sea {
        wave.hs = Some(sea.spectrum.hs());
        wave.tp = Some(sea.spectrum.tp());
        wave.heading = Some(sea.heading_deg.to_radians());
    }
    w.write_wave_field(&wave)?;
    let sensor: Vec<crate::msg::WaveSampleJson> = scenario
        .sensor_samples(seed, index, run)
        .unwrap_or_default()
        .iter()
        .map(crate::msg::WaveSampleJson::from)
        .collect();
    let mut records = crate::msg::batch_samples(&sensor, voyage::WAVE_RECORD_PERIOD).into_iter();
    let mut next = records.next();
    for (i, s) in run.samples.iter().enumerate() {
        w.write_ship_state(&ship_state_json(s, i as u64))?;
        // Interleaved by data time, so a file-order reader sees them as they happened.
        while let Some(r) = next.take_if(|r| r.t <= s.t) {
            w.write_wave_record(&r)?;
            next = records.next();
        }
    }
    for r in next.into_iter().chain(records) {
        w.write_wave_record(&r)?;
    }
    w.finish()?;
    Ok(())
}

fn simulate(a: SimulateArgs) -> Result<()> {
    let mut scenario = load_scenario(a.scenario.as_deref(), a.builtin.as_deref())?;
    if let Some(d) = a.duration {
        if !(d.is_finite() && d > 0.0) {
            bail!("--duration {d}: must be a positive number of seconds");
        }
        scenario.config.duration = d;
    }
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("creating output directory {}", a.out.display()))?;
    let name = scenario.config.name.clone();
    tracing::info!(
        scenario = %name,
        origin = %scenario.origin.display(),
        runs = a.runs,
        seed = a.seed,
        rps = scenario.simulator.model().rps,
        "simulating"
    );
    let started = Instant::now();
    let runs: Vec<u64> = (a.first_run..a.first_run + a.runs).collect();
    let pb = progress(runs.len() as u64, &format!("simulate {name}"));
    let results: Vec<Result<PathBuf>> = runs
        .par_iter()
        .progress_with(pb.clone())
        .map(|&i| {
            let path = a.out.join(format!("{name}-{i:04}.mcap"));
            let run = scenario.run(a.seed, i)?;
            write_voyage(&path, &scenario, a.seed, i, &run)?;
            Ok(path)
        })
        .collect();
    pb.finish_and_clear();
    let (mut failed, mut diverged) = (0, 0);
    for r in &results {
        if let Err(e) = r {
            let capsized = e
                .downcast_ref::<crate::vessel::scenario::ScenarioError>()
                .is_some_and(validation::is_divergence);
            if capsized && a.skip_diverged {
                diverged += 1;
                eprintln!("skipped: {}", describe(e));
            } else {
                failed += 1;
                eprintln!("error: {}", describe(e));
            }
        }
    }
    let written = a.runs - failed - diverged;
    let simulated = written as f64 * (scenario.config.duration + scenario.config.preroll);
    let secs = started.elapsed().as_secs_f64();
    if diverged > 0 {
        println!("{diverged} runs diverged (capsize) and were skipped");
    }
    println!(
        "{} voyages of {name} in {} ({:.1} s, {:.0}× real time on {} threads)",
        written,
        a.out.display(),
        secs,
        simulated / secs,
        rayon::current_num_threads()
    );
    if failed > 0 {
        bail!("{failed} of {} runs failed", a.runs);
    }
    Ok(())
}

fn inspect(file: &Path) -> Result<()> {
    let v = voyage::Voyage::read(file)?;
    let st = v.stats();
    println!("{}", file.display());
    println!(
        "  kind {}, written by shipcast {}",
        v.metadata.kind, v.metadata.writer_version
    );
    if let Some(sc) = &v.metadata.scenario {
        println!("  scenario {} (seed {}, run {})", sc.name, sc.seed, sc.run);
    }
    for name in v.metadata.extra.keys() {
        println!("  metadata record {name}");
    }
    println!(
        "  duration {:.1} s ({:.1} … {:.1} s)",
        st.duration, st.start, st.end
    );
    for (topic, count) in &st.channels {
        println!("  channel {topic:<12} {count:>6} messages");
    }
    if let Some(w) = v.wave_fields.first() {
        println!("  wave field: {} components", w.components.len());
    }
    println!(
        "  {:<8} {:>12} {:>12} {:>12} {:>12}  unit",
        "dof", "min", "max", "mean", "std"
    );
    for d in &st.dofs {
        println!(
            "  {:<8} {:>12.4} {:>12.4} {:>12.4} {:>12.4}  {}",
            d.name, d.min, d.max, d.mean, d.std, d.unit
        );
    }
    Ok(())
}

fn hull_import(stl: &Path, out: &Path, stations: usize) -> Result<()> {
    let options = hull::ImportOptions {
        stations,
        ..Default::default()
    };
    let table = hull::import_stl_to_file(stl, out, &options)?;
    println!(
        "{} sections from {} written to {}",
        table.sections.len(),
        stl.display(),
        out.display()
    );
    Ok(())
}

fn bench_simulate(runs: u64) -> Result<()> {
    let scenario = Scenario::builtin("course-keeping")?;
    let per_run = scenario.config.duration + scenario.config.preroll;
    // One core: runs in sequence.
    let t = Instant::now();
    for i in 0..runs {
        scenario.run(1, i)?;
    }
    let one = t.elapsed().as_secs_f64();
    // All cores.
    let t = Instant::now();
    (0..runs)
        .into_par_iter()
        .map(|i| scenario.run(1, i).map(|_| ()))
        .collect::<Result<Vec<()>, _>>()?;
    let all = t.elapsed().as_secs_f64();
    let threads = rayon::current_num_threads();
    let simulated = runs as f64 * per_run;
    let comps = scenario
        .config
        .sea
        .as_ref()
        .map(|s| s.components)
        .unwrap_or(0);
    println!(
        "simulator benchmark: course-keeping, {comps} wave components, step {} s, {} strips",
        scenario.config.step,
        scenario.simulator.model().strips()
    );
    println!("  {runs} runs × {per_run:.0} s simulated (360 s recorded + pre-roll)");
    println!(
        "  one core : {:.2} s/run, real-time factor {:.0}×",
        one / runs as f64,
        simulated / one
    );
    println!(
        "  {threads} threads: real-time factor {:.0}× in all ({:.0}× per core, parallel efficiency {:.0} %)",
        simulated / all,
        simulated / all / threads as f64,
        100.0 * one / all / threads as f64
    );
    let full = 1640.0 * per_run / (simulated / all);
    println!(
        "  the paper's dataset (640 + 1000 runs) would take {:.1} min here",
        full / 60.0
    );
    Ok(())
}

fn train(a: TrainArgs) -> Result<()> {
    use crate::workflow::{TrainFile, train_model};
    let file = TrainFile::load(&a.config)?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let ckpt = a.out.join("checkpoint");
    let pb = ProgressBar::new(file.train.epochs as u64);
    pb.set_style(
        ProgressStyle::with_template(
            "train [{elapsed_precise}] {wide_bar} epoch {pos}/{len} {msg} (eta {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let command: Vec<String> = std::env::args().collect();
    let (files, fitted, split) = train_model(
        &a.voyages,
        &file,
        Some(&ckpt),
        a.resume,
        &command.join(" "),
        &mut |e| {
            pb.set_position(e.epoch as u64);
            pb.set_message(format!(
                "loss {:.4} val {}",
                e.train_loss,
                e.val_loss.map_or("-".into(), |v| format!("{v:.4}"))
            ));
            tracing::debug!(epoch = e.epoch, loss = e.train_loss, val = ?e.val_loss, "epoch");
        },
    )?;
    pb.finish_and_clear();
    crate::model::dir::save(&a.out, &files)?;
    println!(
        "model written to {}: {} fit + {} validation voyages, {} epochs (best {} with validation loss {:.4}{}), {:.0} s",
        a.out.display(),
        split.train.runs,
        split.val.runs,
        fitted.epochs_run,
        fitted.best_epoch,
        fitted.best_loss,
        if fitted.stopped_early {
            ", stopped early"
        } else {
            ""
        },
        fitted.seconds
    );
    Ok(())
}

fn evaluate(a: EvaluateArgs) -> Result<()> {
    use crate::workflow::{EnsembleConfig, baseline_predictions, dofs, predict_voyages};
    let model = crate::model::dir::load(&a.model)?;
    let voyages = crate::train::dataset::load_voyages(&[&a.voyages])?;
    let ensemble = EnsembleConfig {
        members: a.members,
        seed: a.seed,
    };
    let started = Instant::now();
    let preds = predict_voyages(&model, &voyages, &ensemble)?;
    let predict_s = started.elapsed().as_secs_f64();
    let baseline = match &a.train_voyages {
        Some(dir) => {
            let train = crate::train::dataset::load_voyages(&[dir])?;
            let config = crate::eval::baseline::FirConfig {
                lags: a.baseline_lags,
                ..Default::default()
            };
            Some(baseline_predictions(&model, &train, &voyages, &config)?)
        }
        None => None,
    };
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let report = crate::eval::evaluate(&preds, &dofs(&model.meta), baseline.as_deref(), &a.out)?;
    println!(
        "{} voyages, {} members, predicted in {predict_s:.1} s; report in {}",
        preds.len(),
        a.members,
        a.out.display()
    );
    println!("{}", report.summary_table());
    Ok(())
}

fn study(config: &Path, out: &Path) -> Result<()> {
    use crate::study::{Observer, Progress, StudyConfig};
    struct Bar(ProgressBar);
    impl Observer for Bar {
        fn progress(&mut self, p: Progress) {
            self.0.set_length(p.total);
            self.0.set_position(p.done);
            self.0.set_message(p.message);
        }
        fn line(&mut self, line: String) {
            // A hidden bar (not a terminal, e.g. under nohup) prints nothing: log to stderr.
            if self.0.is_hidden() {
                eprintln!("[{:.0} s] {line}", self.0.elapsed().as_secs_f64());
            } else {
                self.0.println(line);
            }
        }
    }
    let cfg = StudyConfig::load(config)?;
    let pb = ProgressBar::new(1);
    pb.set_style(
        ProgressStyle::with_template(
            "study [{elapsed_precise}] {wide_bar} {percent} % (eta {eta}) {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut bar = Bar(pb);
    let o = crate::study::run(&cfg, config, out, &mut bar)?;
    bar.0.finish_and_clear();
    println!(
        "study in {}: {} models trained, {} evaluated from saved models, {} skipped (done before); {:.0} s; report {}",
        out.display(),
        o.trained,
        o.evaluated,
        o.skipped,
        o.seconds,
        out.join("report.md").display()
    );
    Ok(())
}

fn bench_model() -> Result<()> {
    let cfg = crate::model::bench::BenchConfig::default();
    let f = crate::model::bench::run(&cfg)?;
    println!("LSTM benchmark ({} threads, {}):", f.threads, f.isa);
    println!(
        "  training step B {} × T {} (3×{}, {} probes): {:.3} s ({:.0} sequence-steps/s, {:.1} GFLOP, {:.1} GFLOP/s; forward alone {:.3} s)",
        cfg.batch,
        cfg.steps,
        cfg.spec.hidden,
        cfg.spec.input,
        f.train_step_seconds,
        f.train_sequence_steps_per_second,
        f.train_step_gflop,
        f.train_gflops,
        f.train_forward_seconds
    );
    println!(
        "  MC ensemble, {} members: {:.2} ms per tick ({:.0} ticks/s, {:.0} member-steps/s)",
        cfg.members, f.ensemble_step_ms, f.ensemble_steps_per_second, f.member_steps_per_second
    );
    println!(
        "  deterministic: {:.0} ticks/s",
        f.deterministic_steps_per_second
    );
    println!("{}", serde_json::to_string(&f)?);
    Ok(())
}

fn validate(a: ValidateArgs) -> Result<()> {
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let (report, runs) = validation::report()?;
    println!("{}", serde_json::to_string_pretty(&report)?);
    write_validation_plots(&a.out, &runs)?;
    let cks = Scenario::builtin("course-keeping")?;
    // One SS7 time history for the page.
    let run = cks.run(1, 0)?;
    write_six_dof_plot(
        &a.out.join("ss7-course-keeping.svg"),
        &run.samples,
        "SS7 course-keeping, run 0 (seed 1)",
        false,
    )?;
    let tc = Scenario::builtin("turning-circle")?.run(1, 0)?;
    write_six_dof_plot(
        &a.out.join("ss7-turning-circle.svg"),
        &tc.samples,
        "SS7 turning circle, run 0 (seed 1)",
        true,
    )?;
    let pb = progress(a.seeds, "SS7 course-keeping seeds");
    let batch = validation::batch(&cks, 1, a.seeds, &|| pb.inc(1));
    pb.finish_and_clear();
    println!("{}", serde_json::to_string_pretty(&batch)?);
    let tcs = Scenario::builtin("turning-circle")?;
    let pb = progress(a.turning_seeds, "SS7 turning-circle seeds");
    let turning = validation::batch(&tcs, 1, a.turning_seeds, &|| pb.inc(1));
    pb.finish_and_clear();
    println!("{}", serde_json::to_string_pretty(&turning)?);
    let json =
        serde_json::json!({ "calm": report, "ss7_batch": batch, "ss7_turning_batch": turning });
    std::fs::write(
        a.out.join("validation.json"),
        serde_json::to_string_pretty(&json)?,
    )?;
    Ok(())
}

fn deg(v: impl Iterator<Item = f64>) -> Vec<f64> {
    v.map(f64::to_degrees).collect()
}

fn write_validation_plots(dir: &Path, runs: &validation::ReportRuns) -> Result<()> {
    use crate::plot::{Panel, Series, panels, track};
    let t: Vec<f64> = runs.roll.iter().map(|s| s.t).collect();
    let roll = deg(runs.roll.iter().map(|s| s.roll));
    let th: Vec<f64> = runs.heave.iter().map(|s| s.t).collect();
    let heave: Vec<f64> = runs.heave.iter().map(|s| s.z).collect();
    let tp: Vec<f64> = runs.pitch.iter().map(|s| s.t).collect();
    let pitch = deg(runs.pitch.iter().map(|s| s.pitch));
    let svg = panels(
        "Calm-water decays at 20 kn (released at t = 0)",
        "time (s)",
        &[
            Panel {
                ylabel: "roll (deg)",
                series: vec![Series {
                    label: "roll, from 10°",
                    x: &t,
                    y: &roll,
                    color: "#1f77b4",
                }],
            },
            Panel {
                ylabel: "heave (m)",
                series: vec![Series {
                    label: "heave, from 0.5 m",
                    x: &th,
                    y: &heave,
                    color: "#2ca02c",
                }],
            },
            Panel {
                ylabel: "pitch (deg)",
                series: vec![Series {
                    label: "pitch, from 1°",
                    x: &tp,
                    y: &pitch,
                    color: "#d62728",
                }],
            },
        ],
    );
    std::fs::write(dir.join("decays.svg"), svg)?;
    let x: Vec<f64> = runs.turn.iter().map(|s| s.x).collect();
    let y: Vec<f64> = runs.turn.iter().map(|s| s.y).collect();
    let svg = track(
        "Calm-water turning circle, 20 kn approach, rudder 35° (port) at t = 0",
        "x (m, approach course)",
        "y (m)",
        &[Series {
            label: "CG track",
            x: &x,
            y: &y,
            color: "#1f77b4",
        }],
    );
    std::fs::write(dir.join("turning-circle.svg"), svg)?;
    Ok(())
}

fn write_six_dof_plot(path: &Path, s: &[Sample], title: &str, yaw_rate: bool) -> Result<()> {
    use crate::plot::{Panel, Series, panels};
    let t: Vec<f64> = s.iter().map(|s| s.t).collect();
    let u: Vec<f64> = s.iter().map(|s| s.u).collect();
    let v: Vec<f64> = s.iter().map(|s| s.v).collect();
    let z: Vec<f64> = s.iter().map(|s| s.z).collect();
    let roll = deg(s.iter().map(|s| s.roll));
    let pitch = deg(s.iter().map(|s| s.pitch));
    let yaw = if yaw_rate {
        deg(s.iter().map(|s| s.r))
    } else {
        deg(s.iter().map(|s| s.yaw))
    };
    let rudder = deg(s.iter().map(|s| s.rudder));
    let c = "#1f77b4";
    let one = |label, y| {
        vec![Series {
            label,
            x: &t,
            y,
            color: c,
        }]
    };
    let svg = panels(
        title,
        "time (s)",
        &[
            Panel {
                ylabel: "surge u (m/s)",
                series: one("", &u),
            },
            Panel {
                ylabel: "sway v (m/s)",
                series: one("", &v),
            },
            Panel {
                ylabel: "heave (m)",
                series: one("", &z),
            },
            Panel {
                ylabel: "roll (deg)",
                series: one("", &roll),
            },
            Panel {
                ylabel: "pitch (deg)",
                series: one("", &pitch),
            },
            Panel {
                ylabel: if yaw_rate {
                    "yaw rate (deg/s)"
                } else {
                    "yaw (deg)"
                },
                series: one("", &yaw),
            },
            Panel {
                ylabel: "rudder (deg)",
                series: one("", &rudder),
            },
        ],
    );
    std::fs::write(path, svg).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

fn reconstruct_check(out: &Path, seeds: u64) -> Result<()> {
    use crate::plot::{Chart, Series, XAxis, charts};
    use crate::waves::reconstruct::{SkillStudy, skill};
    use crate::waves::{
        ElevationRecords, PointRecord, ReconstructConfig, SeaConfig, Spectrum, realise, reconstruct,
    };
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let sea = SeaConfig::new(Spectrum::Bretschneider { hs: 7.5, tp: 15.0 }, 135.0);
    let distances = [100.0, 200.0, 400.0, 800.0];
    let leads: Vec<f64> = (-12..=36).map(|i| f64::from(i) * 2.5).collect();
    let mut report = serde_json::Map::new();
    for (noise, tag) in [(0.0, "clean"), (0.59, "noise-10db")] {
        let study = SkillStudy {
            sea: sea.clone(),
            seeds: (0..seeds).collect(),
            window_ends: vec![150.0, 300.0, 450.0],
            dt: 0.5,
            noise_std: noise,
            distances: distances.to_vec(),
            leads: leads.clone(),
            cfg: ReconstructConfig::default(),
        };
        let rows = skill(&study)?;
        report.insert(tag.into(), serde_json::to_value(&rows)?);
        let pick = |d: f64, inside: bool, f: fn(&crate::waves::reconstruct::SkillRow) -> f64| {
            rows.iter()
                .filter(|r| r.distance == d)
                .map(|r| if r.inside == inside { f(r) } else { f64::NAN })
                .collect::<Vec<f64>>()
        };
        for (metric, ylabel, f) in [
            (
                "correlation",
                "correlation (-)",
                (|r: &crate::waves::reconstruct::SkillRow| r.correlation) as fn(&_) -> f64,
            ),
            ("rms-error", "RMS error (m)", |r| r.rms_error),
        ] {
            let data: Vec<(Vec<f64>, Vec<f64>)> = distances
                .iter()
                .map(|&d| (pick(d, true, f), pick(d, false, f)))
                .collect();
            let notes: Vec<String> = distances
                .iter()
                .map(|d| format!("target {d:.0} m down-wave of the sensor"))
                .collect();
            let chart_list: Vec<Chart> = data
                .iter()
                .zip(&notes)
                .map(|((inside, outside), note)| Chart {
                    ylabel,
                    xlabel: "prediction time after the window's end (s)",
                    note,
                    series: vec![
                        Series {
                            label: "inside the zone",
                            x: &leads,
                            y: inside,
                            color: "#1f77b4",
                        },
                        Series {
                            label: "outside the zone",
                            x: &leads,
                            y: outside,
                            color: "#d62728",
                        },
                    ],
                    ..Chart::default()
                })
                .collect();
            let title = format!(
                "SS7 reconstruction from one fixed sensor, {metric} vs prediction time ({tag}, {} cases per point)",
                seeds * 3
            );
            let path = out.join(format!("{metric}-{tag}.svg"));
            std::fs::write(&path, charts(&title, XAxis::Shared, &chart_list))
                .with_context(|| format!("writing {}", path.display()))?;
        }
        for &d in &distances {
            let sel = |inside: bool| -> (f64, f64, usize) {
                let r: Vec<_> = rows
                    .iter()
                    .filter(|r| r.distance == d && r.inside == inside && r.lead >= 0.0)
                    .collect();
                let n = r.len().max(1) as f64;
                (
                    r.iter().map(|r| r.correlation).sum::<f64>() / n,
                    r.iter().map(|r| r.rms_error).sum::<f64>() / n,
                    r.len(),
                )
            };
            let (ci, ei, ni) = sel(true);
            let (co, eo, no) = sel(false);
            println!(
                "{tag:10} x {d:4.0} m: leads >= 0 inside ({ni:2}): corr {ci:.3}, RMS err {ei:.3} m | outside ({no:2}): corr {co:.3}, RMS err {eo:.3} m"
            );
        }
    }
    let json_path = out.join("skill.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&report)?)
        .with_context(|| format!("writing {}", json_path.display()))?;
    // Cost of one reconstruction per update.
    let field = realise(&sea, 0.0, 1)?;
    println!("reconstruction cost per update (median of 21 runs, this build):");
    for window_s in [60.0, 120.0] {
        for rate in [2.0, 4.0] {
            for points in [1usize, 3] {
                let dt = 1.0 / rate;
                let n = (window_s / dt) as usize;
                let times: Vec<f64> = (0..n).map(|i| 100.0 + i as f64 * dt).collect();
                let pts = [[0.0, 0.0], [40.0, 0.0], [10.0, 35.0]];
                let records = ElevationRecords {
                    t0: 100.0,
                    dt,
                    points: pts[..points]
                        .iter()
                        .map(|p| {
                            PointRecord::fixed(
                                p[0],
                                p[1],
                                field.elevation_series(p[0], p[1], &times),
                            )
                        })
                        .collect(),
                };
                let cfg = ReconstructConfig {
                    window_s,
                    ..if points == 1 {
                        ReconstructConfig::with_direction(std::f64::consts::FRAC_PI_4)
                    } else {
                        ReconstructConfig::default()
                    }
                };
                let mut times_ms = Vec::new();
                let mut comps = 0;
                for _ in 0..21 {
                    let started = Instant::now();
                    let r = reconstruct(&records, &cfg)?;
                    times_ms.push(started.elapsed().as_secs_f64() * 1e3);
                    comps = r.field.components.len();
                }
                times_ms.sort_by(f64::total_cmp);
                println!(
                    "  window {window_s:3.0} s at {rate} Hz, {points} point(s){}: {comps} components, {:.3} ms",
                    if points == 1 {
                        " (direction given)"
                    } else {
                        " (direction estimated)"
                    },
                    times_ms[10]
                );
            }
        }
    }
    println!(
        "wrote {} and the SVGs in {}",
        json_path.display(),
        out.display()
    );
    Ok(())
}
