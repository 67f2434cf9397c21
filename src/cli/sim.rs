//! The simulator's commands: `simulate`, `inspect`, `hull import`, `validate` and
//! `bench simulate`, each parsing its arguments, calling [`crate::vessel`] / [`crate::voyage`]
//! and printing what they return.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};
use indicatif::ParallelProgressIterator;
use rayon::prelude::*;

use super::{describe, load_scenario, progress};
use crate::vessel::scenario::Scenario;
use crate::vessel::{hull, plots, validation};
use crate::voyage;

/// The simulator's radiation and diffraction, overriding the ship file's
/// `[hydrodynamics] model` (docs/simulator.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Hydrodynamics {
    /// Constant added mass and damping, long-wave strip diffraction.
    Constant,
    /// Cummins radiation with memory and linear diffraction from the BEM database.
    Bem,
}

impl Hydrodynamics {
    fn model(self) -> crate::vessel::ship::HydroModel {
        match self {
            Self::Constant => crate::vessel::ship::HydroModel::Constant,
            Self::Bem => crate::vessel::ship::HydroModel::Bem,
        }
    }
}

/// `scenario` with `over`'s hydrodynamics, if given.
pub fn with_hydrodynamics(scenario: Scenario, over: Option<Hydrodynamics>) -> Result<Scenario> {
    Ok(match over {
        Some(h) => scenario.with_hydrodynamics(h.model())?,
        None => scenario,
    })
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
    /// Radiation and diffraction model (default: the ship file's `[hydrodynamics] model`).
    #[arg(long, value_enum)]
    pub hydrodynamics: Option<Hydrodynamics>,
    /// A sweep over the operating envelope (config/scenarios/envelope/sweep.toml): --runs
    /// voyages, each with its own condition drawn from the sweep's [draw] ranges, into --out
    /// (with conditions.json); with --cells, --runs voyages of every cell of its [grid] into
    /// OUT/CELL/.
    #[arg(long, conflicts_with_all = ["scenario", "builtin"])]
    pub sweep: Option<PathBuf>,
    /// With --sweep: the grid's cells instead of drawn conditions.
    #[arg(long, requires = "sweep")]
    pub cells: bool,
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
    /// Measure response amplitude operators in regular waves instead (rao.json, rao.csv,
    /// rao-*.svg, rao.md into --out) and compare the zero-speed ones with a BEM database.
    #[arg(long)]
    pub rao: bool,
    /// Check the simulator's seas instead, as a heave-pitch-roll buoy would measure them (Hs,
    /// peak, mean direction, directional spread against what the sea asks for; sea.md,
    /// sea.json, sea.svg into --out): the default seas, or --scenario's.
    #[arg(long, conflicts_with = "rao")]
    pub sea: bool,
    /// With --sea: seeds per sea (an hour's record each).
    #[arg(long, default_value_t = 16, requires = "sea")]
    pub sea_seeds: u64,
    /// With --rao: a scenario file whose ship is measured (its sea and timing are not used);
    /// with --sea: a scenario whose sea is checked; default the built-in DTMB 5415 / seas.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// With --rao: the BEM database to compare with (scripts/bem's JSON).
    #[arg(
        long,
        default_value = "docs/simulator/bem/capytaine-5415-equilibrium.json"
    )]
    pub bem: PathBuf,
    /// With --rao: wave frequencies (rad/s, comma-separated); default 0.2–1.6 by 0.1 and
    /// 0.51–0.59 by 0.01 (the roll resonance).
    #[arg(long, value_delimiter = ',')]
    pub omegas: Option<Vec<f64>>,
    /// With --rao: headings (degrees, 0 head seas, 90 beam from starboard, 180 following).
    #[arg(long, value_delimiter = ',', default_values_t = [0.0, 45.0, 90.0, 135.0, 180.0])]
    pub headings: Vec<f64>,
    /// With --rao: ship speeds (kn).
    #[arg(long, value_delimiter = ',', default_values_t = [0.0, 10.0, 20.0])]
    pub speeds: Vec<f64>,
    /// Radiation and diffraction model (default: the ship file's `[hydrodynamics] model`).
    #[arg(long, value_enum)]
    pub hydrodynamics: Option<Hydrodynamics>,
    /// With --rao: wave amplitude (m).
    #[arg(long, default_value_t = crate::vessel::rao::DEFAULT_AMPLITUDE)]
    pub amplitude: f64,
}

pub fn simulate(a: SimulateArgs) -> Result<()> {
    if let Some(sweep) = &a.sweep {
        return simulate_sweep(&a, sweep);
    }
    let mut scenario = with_hydrodynamics(
        load_scenario(a.scenario.as_deref(), a.builtin.as_deref())?,
        a.hydrodynamics,
    )?;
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
            voyage::write_voyage(&path, &scenario, a.seed, i, &run)?;
            Ok(path)
        })
        .collect();
    pb.finish_and_clear();
    let (mut failed, mut diverged) = (0, 0);
    for r in &results {
        if let Err(e) = r {
            if skipped(e, a.skip_diverged, "") {
                diverged += 1;
            } else {
                failed += 1;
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

/// Whether a failed run is a capsize that `--skip-diverged` skips; either way it is said on
/// stderr (`skipped…` or `error…`, `what` after the word).
fn skipped(e: &anyhow::Error, skip_diverged: bool, what: &str) -> bool {
    let capsized = e
        .downcast_ref::<crate::vessel::scenario::ScenarioError>()
        .is_some_and(validation::is_divergence);
    let skip = capsized && skip_diverged;
    eprintln!(
        "{}{what}: {}",
        if skip { "skipped" } else { "error" },
        describe(e)
    );
    skip
}

/// One voyage of a sweep: where it goes, its condition, its scenario and run index.
struct SweepRun {
    path: PathBuf,
    condition: crate::vessel::envelope::Condition,
    name: String,
    index: u64,
}

/// `simulate --sweep FILE [--cells]`.
fn simulate_sweep(a: &SimulateArgs, file: &Path) -> Result<()> {
    use crate::vessel::envelope::Sweep;
    if let Some(d) = a.duration
        && !(d.is_finite() && d > 0.0)
    {
        bail!("--duration {d}: must be a positive number of seconds");
    }
    let mut sweep = Sweep::load(file)?;
    for s in [&mut sweep.course_keeping, &mut sweep.turning] {
        *s = with_hydrodynamics(s.clone(), a.hydrodynamics)?;
        if let Some(d) = a.duration {
            s.config.duration = d;
        }
    }
    let indices = a.first_run..a.first_run + a.runs;
    let runs: Vec<SweepRun> = if a.cells {
        sweep
            .cells()
            .iter()
            .flat_map(|c| {
                let name = c.name();
                let dir = a.out.join(&name);
                indices.clone().map(move |i| SweepRun {
                    path: dir.join(format!("{name}-{i:04}.mcap")),
                    condition: *c,
                    name: name.clone(),
                    index: i,
                })
            })
            .collect()
    } else {
        indices
            .map(|i| {
                let condition = sweep.draw(a.seed, i);
                let name = format!("{}-{}", sweep.config.name, condition.manoeuvre.short());
                SweepRun {
                    path: a.out.join(format!("{name}-{i:04}.mcap")),
                    condition,
                    name,
                    index: i,
                }
            })
            .collect()
    };
    for dir in runs.iter().filter_map(|r| r.path.parent()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    tracing::info!(sweep = %file.display(), voyages = runs.len(), cells = a.cells, seed = a.seed, "simulating the envelope");
    let started = Instant::now();
    let pb = progress(
        runs.len() as u64,
        &format!("simulate {}", sweep.config.name),
    );
    let results: Vec<Result<f64>> = runs
        .par_iter()
        .progress_with(pb.clone())
        .map(|r| {
            let scenario = sweep.scenario(&r.condition, &r.name)?;
            let run = scenario.run(a.seed, r.index)?;
            voyage::write_voyage(&r.path, &scenario, a.seed, r.index, &run)?;
            Ok(scenario.config.duration + scenario.config.preroll)
        })
        .collect();
    pb.finish_and_clear();
    let mut listing = Vec::new();
    let (mut simulated, mut diverged, mut failed) = (0.0, 0, 0);
    for (r, res) in runs.iter().zip(&results) {
        let status = match res {
            Ok(s) => {
                simulated += s;
                "written".to_owned()
            }
            Err(e) => {
                if skipped(
                    e,
                    a.skip_diverged,
                    &format!(" ({})", r.condition.describe()),
                ) {
                    diverged += 1;
                    "diverged".to_owned()
                } else {
                    failed += 1;
                    format!("failed: {}", describe(e))
                }
            }
        };
        listing.push(serde_json::json!({
            "voyage": r.path.strip_prefix(&a.out).unwrap_or(&r.path),
            "condition": r.condition,
            "description": r.condition.describe(),
            "status": status,
        }));
    }
    let list = a.out.join("conditions.json");
    std::fs::write(&list, serde_json::to_string_pretty(&listing)?)
        .with_context(|| format!("writing {}", list.display()))?;
    let secs = started.elapsed().as_secs_f64();
    println!(
        "{} voyages of {} in {} ({} diverged and skipped; {:.1} s, {:.0}× real time on {} threads); conditions in {}",
        runs.len() - diverged - failed,
        if a.cells {
            "its grid's cells"
        } else {
            "drawn conditions"
        },
        a.out.display(),
        diverged,
        secs,
        simulated / secs,
        rayon::current_num_threads(),
        list.display()
    );
    if failed > 0 {
        bail!("{failed} of {} runs failed", runs.len());
    }
    Ok(())
}

/// `shipcast recover FILE [--out OUT]`: the complete copy of an unfinished voyage.
pub fn recover(file: &Path, out: Option<&Path>) -> Result<()> {
    let out = out.map_or_else(|| file.with_extension("recovered.mcap"), Path::to_path_buf);
    let r = voyage::recover(file, &out)?;
    println!("{r}");
    Ok(())
}

/// What `inspect --scan-image` draws.
#[derive(Debug, Clone)]
pub struct ScanImage {
    pub out: PathBuf,
    /// The last rotation starting at or before this data time; `None`: the last one.
    pub at: Option<f64>,
    pub cell_m: f64,
}

pub fn inspect(file: &Path, scan: Option<ScanImage>) -> Result<()> {
    let v = match voyage::Voyage::read(file) {
        Ok(v) => v,
        Err(e)
            if matches!(
                *e.kind,
                voyage::ReadErrorKind::Truncated { .. } | voyage::ReadErrorKind::Corrupt { .. }
            ) =>
        {
            anyhow::bail!(
                "{e}\nThe file is unfinished or damaged: `shipcast recover {}` writes a complete \
                 copy with every message up to the damage.",
                file.display()
            )
        }
        Err(e) => return Err(e.into()),
    };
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
    match scan {
        Some(s) => scan_image(&v, file, &s),
        None => Ok(()),
    }
}

fn scan_image(v: &voyage::Voyage, file: &Path, s: &ScanImage) -> Result<()> {
    if !(s.cell_m.is_finite() && s.cell_m >= 1.0) {
        bail!("--scan-cell-m must be at least 1 m, got {}", s.cell_m);
    }
    let sweeps = v.sweeps();
    let start = |w: &crate::waves::radar::Sweep| w.rays.first().map_or(f64::NAN, |r| r.t);
    let sweep = match s.at {
        Some(at) => sweeps.iter().rev().find(|w| start(w) <= at),
        None => sweeps.last(),
    };
    let Some(sweep) = sweep else {
        bail!(
            "{}: no radar rotation to draw{} ({} /wave_scan messages, {} rotations)",
            file.display(),
            s.at.map_or(String::new(), |t| format!(
                " starting at or before t = {t} s"
            )),
            v.wave_scans.len(),
            sweeps.len()
        );
    };
    let t0 = start(sweep);
    let truth = v.wave_field_at(t0).map(crate::waves::WaveField::from);
    let title = format!(
        "{}: radar rotation from t = {t0:.1} s ({} rays × {} cells)",
        file.file_name().map_or_else(
            || file.display().to_string(),
            |n| n.to_string_lossy().into_owned()
        ),
        sweep.rays.len(),
        sweep.rays.first().map_or(0, |r| r.values.len())
    );
    let svg = crate::eval::plots::scan_figure(sweep, truth.as_ref(), s.cell_m, &title);
    std::fs::write(&s.out, svg).with_context(|| format!("writing {}", s.out.display()))?;
    println!(
        "  radar rotation from t = {t0:.1} s drawn into {}{}",
        s.out.display(),
        if truth.is_some() {
            " (beside the true sea)"
        } else {
            ""
        }
    );
    Ok(())
}

pub fn hull_import(stl: &Path, out: &Path, stations: usize) -> Result<()> {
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

pub fn bench_simulate(runs: u64, hydrodynamics: Option<Hydrodynamics>) -> Result<()> {
    let scenario = with_hydrodynamics(Scenario::builtin("course-keeping")?, hydrodynamics)?;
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
        "simulator benchmark: course-keeping, {comps} wave components, step {} s, {} strips, {} hydrodynamics",
        scenario.config.step,
        scenario.simulator.model().strips(),
        if scenario.simulator.bem().is_some() {
            "BEM (Cummins memory, linear diffraction)"
        } else {
            "constant-coefficient"
        }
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

pub fn validate(a: ValidateArgs) -> Result<()> {
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    if a.rao {
        return validate_rao(&a);
    }
    if a.sea {
        return validate_sea(&a);
    }
    let (report, runs) = validation::report(a.hydrodynamics.map(Hydrodynamics::model))?;
    println!("{}", serde_json::to_string_pretty(&report)?);
    plots::write_validation_plots(&a.out, &runs)?;
    let cks = with_hydrodynamics(Scenario::builtin("course-keeping")?, a.hydrodynamics)?;
    // One SS7 time history for the page.
    let run = cks.run(1, 0)?;
    plots::write_six_dof_plot(
        &a.out.join("ss7-course-keeping.svg"),
        &run.samples,
        "SS7 course-keeping, run 0 (seed 1)",
        false,
    )?;
    let tc =
        with_hydrodynamics(Scenario::builtin("turning-circle")?, a.hydrodynamics)?.run(1, 0)?;
    plots::write_six_dof_plot(
        &a.out.join("ss7-turning-circle.svg"),
        &tc.samples,
        "SS7 turning circle, run 0 (seed 1)",
        true,
    )?;
    let pb = progress(a.seeds, "SS7 course-keeping seeds");
    let batch = validation::batch(&cks, 1, a.seeds, &|| pb.inc(1));
    pb.finish_and_clear();
    println!("{}", serde_json::to_string_pretty(&batch)?);
    let tcs = with_hydrodynamics(Scenario::builtin("turning-circle")?, a.hydrodynamics)?;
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

fn validate_sea(a: &ValidateArgs) -> Result<()> {
    use crate::waves::buoy;
    let seas = match &a.scenario {
        Some(p) => {
            let sc = Scenario::load(p)?;
            let Some(sea) = sc.config.sea.clone() else {
                bail!("--scenario {}: has no [sea] to check", p.display());
            };
            vec![(sc.config.name.clone(), sea)]
        }
        None => buoy::default_seas(),
    };
    if a.sea_seeds == 0 {
        bail!("--sea-seeds: 0, need at least 1");
    }
    let pb = progress(seas.len() as u64, "seas");
    let checks = seas
        .iter()
        .map(|(name, sea)| {
            let c = buoy::check(name, sea, a.sea_seeds);
            pb.inc(1);
            c.with_context(|| format!("sea {name:?}"))
        })
        .collect::<Result<Vec<_>>>()?;
    pb.finish_and_clear();
    let md = buoy::markdown(&checks);
    std::fs::write(a.out.join("sea.md"), &md)?;
    std::fs::write(a.out.join("sea.json"), serde_json::to_string(&checks)?)?;
    plots::write_sea_plots(&a.out, &checks)?;
    println!("{md}");
    let failed: Vec<&str> = checks
        .iter()
        .filter(|c| !c.passed())
        .map(|c| c.name.as_str())
        .collect();
    if !failed.is_empty() {
        bail!("sea check failed for {}", failed.join(", "));
    }
    Ok(())
}

fn validate_rao(a: &ValidateArgs) -> Result<()> {
    use crate::vessel::{bem::BemDatabase, rao};
    let db = BemDatabase::load(&a.bem)?;
    let mut grid = rao::default_grid();
    if let Some(w) = &a.omegas {
        grid.omegas = w.clone();
    }
    grid.headings_deg = a.headings.clone();
    grid.speeds_kn = a.speeds.clone();
    grid.amplitude = a.amplitude;
    if let Some(w) = grid
        .omegas
        .iter()
        .find(|w| !(w.is_finite() && **w > 0.0 && **w <= 20.0))
    {
        bail!("--omegas: {w} is not a wave frequency in (0, 20] rad/s");
    }
    if let Some(h) = grid.headings_deg.iter().find(|h| !h.is_finite()) {
        bail!("--headings: {h} is not an angle");
    }
    if let Some(v) = grid
        .speeds_kn
        .iter()
        .find(|v| !(v.is_finite() && **v >= 0.0))
    {
        bail!("--speeds: {v} is not a speed (kn, 0 or more)");
    }
    if !(grid.amplitude.is_finite() && grid.amplitude > 0.0) {
        bail!(
            "--amplitude: {} is not a wave amplitude (m, above 0)",
            grid.amplitude
        );
    }
    let base = with_hydrodynamics(
        match &a.scenario {
            Some(p) => Scenario::load(p)?,
            None => Scenario::builtin("roll-decay")?,
        },
        a.hydrodynamics,
    )?;
    let timing = rao::Timing::default();
    let n = grid.omegas.len() * grid.headings_deg.len() * grid.speeds_kn.len();
    let pb = progress(n as u64, "regular-wave runs");
    let started = Instant::now();
    let points = rao::sweep(&base, &grid, &timing, &|| pb.inc(1))?;
    pb.finish_and_clear();
    eprintln!(
        "{} runs in {:.0} s ({} below the encounter frequency {} rad/s left out)",
        n,
        started.elapsed().as_secs_f64(),
        n - points.len(),
        rao::MIN_ENCOUNTER
    );
    let fk = rao::froude_krylov_table(
        &base.simulator,
        &db,
        &[0.3, 0.5, 0.7, 0.9, 1.1, 1.3, 1.5],
        &[0.0, 90.0],
    );
    let report = rao::Report::new(&points, &db, &grid, fk);
    std::fs::write(a.out.join("rao.json"), serde_json::to_string(&report)?)?;
    std::fs::write(a.out.join("rao.csv"), rao::csv(&points))?;
    let md = report.markdown();
    std::fs::write(a.out.join("rao.md"), &md)?;
    plots::write_rao_plots(&a.out, &points, &db)?;
    println!("{md}");
    Ok(())
}
