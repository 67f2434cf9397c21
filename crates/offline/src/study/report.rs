//! The study's report, from the models' [`ModelEntry`]s alone (so it can be written again
//! without touching a model): `study.json` (the configuration, every entry, the claims),
//! `report.md`, and the figures in `figures/`:
//! - `convergence-{scenario}-{l2,linf}.svg`: per DoF, the median error against training runs
//!   (log x), one line per probe count, the 25–75 % range shaded (the paper's figures);
//! - `frames-{scenario}.svg`: the main and comparison frames and the FIR baseline on both, at the
//!   comparison probe count;
//! - `{scenario}-{frame}-k{K}-n{runs}/`: the PDFs, log tails and best/worst time histories with
//!   ±5σ of the detail models, copied from their evaluations.
//!
//! The claims table sets each claim of the paper ("What the paper reports") beside the measured
//! numbers with a rule stated in the table, so the verdicts follow from `study.json`.

use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use super::cache::write_json;
use super::claims::Claim;
use super::view::View;
use super::{ModelEntry, StudyConfig, StudyError, io};
use crate::eval::plots::{display_unit, short};
use shipcast_core::frame::FrameMode;
use shipcast_core::plot::{Band, Chart, Series, XAxis, YScale, charts};

/// Version of `study.json`.
pub const REPORT_VERSION: u32 = 1;

/// Line colours per probe count (in order) and for the comparison lines.
const COLOURS: [&str; 6] = [
    "#d62728", "#ff7f0e", "#2ca02c", "#1f77b4", "#9467bd", "#8c564b",
];

/// `study.json`.
#[derive(Debug, Serialize)]
struct StudyJson<'a> {
    format_version: u32,
    config_file: String,
    config: &'a StudyConfig,
    /// Wall time of the invocation that wrote this report (s; a resumed study counts only its
    /// own part), and the sum of the models' training and evaluation times (s).
    invocation_seconds: f64,
    model_seconds: f64,
    models: &'a [ModelEntry],
    claims: &'a [Claim],
    figures: Vec<String>,
}

fn scenario_names(entries: &[ModelEntry]) -> Vec<String> {
    let mut v: Vec<String> = Vec::new();
    for e in entries {
        if !v.contains(&e.scenario) {
            v.push(e.scenario.clone());
        }
    }
    v
}

/// Writes `report.md`, `study.json` and the figures into `out`.
pub fn write(
    config: &StudyConfig,
    config_path: &Path,
    out: &Path,
    entries: &[ModelEntry],
    invocation_seconds: f64,
) -> Result<Vec<Claim>, StudyError> {
    let fig_dir = out.join("figures");
    std::fs::create_dir_all(&fig_dir).map_err(io("creating", &fig_dir))?;
    let views: Vec<View> = scenario_names(entries)
        .into_iter()
        .map(|name| View {
            entries: entries.iter().filter(|e| e.scenario == name).collect(),
            name,
        })
        .collect();
    let mut figures = Vec::new();
    for v in &views {
        for linf in [false, true] {
            let name = format!(
                "convergence-{}-{}.svg",
                v.name,
                if linf { "linf" } else { "l2" }
            );
            let svg = convergence_figure(config, v, linf);
            let p = fig_dir.join(&name);
            std::fs::write(&p, svg).map_err(io("writing", &p))?;
            figures.push(format!("figures/{name}"));
        }
        if let Some(cf) = config.matrix.compare_frame {
            let name = format!("frames-{}.svg", v.name);
            let svg = frames_figure(config, v, cf);
            let p = fig_dir.join(&name);
            std::fs::write(&p, svg).map_err(io("writing", &p))?;
            figures.push(format!("figures/{name}"));
        }
        figures.extend(copy_details(config, out, v)?);
    }
    let claims = super::claims::claims(config, &views);
    let model_seconds = entries
        .iter()
        .map(|e| e.train_seconds + e.eval_seconds)
        .sum();
    let md = markdown(
        config,
        config_path,
        &views,
        &claims,
        invocation_seconds,
        model_seconds,
    );
    let p = out.join("report.md");
    std::fs::write(&p, md).map_err(io("writing", &p))?;
    write_json(
        &out.join("study.json"),
        &StudyJson {
            format_version: REPORT_VERSION,
            config_file: config_path.display().to_string(),
            config,
            invocation_seconds,
            model_seconds,
            models: entries,
            claims: &claims,
            figures,
        },
    )?;
    Ok(claims)
}

/// The detail models: (frame, runs, with time histories). The PDFs and log tails of every
/// detail size on the main frame; the time histories (the largest files) of the largest detail
/// size only, on the main and the comparison frame (whose PDFs come too).
fn detail_models(config: &StudyConfig) -> Vec<(FrameMode, usize, bool)> {
    let m = &config.matrix;
    let last = m.detail_runs.last().copied();
    let mut want: Vec<(FrameMode, usize, bool)> = m
        .detail_runs
        .iter()
        .map(|&r| (m.frame, r, Some(r) == last))
        .collect();
    if let (Some(cf), Some(last)) = (m.compare_frame, last)
        && config.compare_runs().contains(&last)
        && m.compare_probes.contains(&m.detail_probes)
    {
        want.push((cf, last, true));
    }
    want
}

fn detail_dir(v: &View, frame: FrameMode, probes: usize, runs: usize) -> String {
    format!("figures/{}-{}-k{probes}-n{runs}", v.name, frame.as_str())
}

/// The detail models' figures, copied from their evaluations.
fn copy_details(config: &StudyConfig, out: &Path, v: &View) -> Result<Vec<String>, StudyError> {
    let k = config.matrix.detail_probes;
    let mut out_files = Vec::new();
    for (frame, runs, time) in detail_models(config) {
        let Some(e) = v.get(frame, k, runs) else {
            continue;
        };
        let sub = detail_dir(v, frame, k, runs);
        let dst = out.join(&sub);
        std::fs::create_dir_all(&dst).map_err(io("creating", &dst))?;
        let files = PDF_FIGURES
            .iter()
            .chain(if time { &TIME_FIGURES[..] } else { &[] });
        for f in files {
            let src = out.join(&e.dir).join("evaluation").join(f);
            if src.exists() {
                let to = dst.join(f);
                std::fs::copy(&src, &to).map_err(io("copying figure to", &to))?;
                out_files.push(format!("{sub}/{f}"));
            }
        }
    }
    Ok(out_files)
}

const PDF_FIGURES: [&str; 2] = ["pdf.svg", "pdf_log.svg"];
const TIME_FIGURES: [&str; 4] = [
    "time_best_l2.svg",
    "time_worst_l2.svg",
    "time_best_linf.svg",
    "time_worst_linf.svg",
];

/// One curve of a convergence panel: x (runs), median, 25 %, 75 %.
struct Curve {
    label: String,
    colour: &'static str,
    x: Vec<f64>,
    med: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    band: bool,
}

/// Which models a curve follows: frame, probe count, and the FIR baseline instead of the LSTM.
#[derive(Clone, Copy)]
struct Line {
    frame: FrameMode,
    probes: usize,
    fir: bool,
}

/// The points of one curve for DoF `d` (display factor `f`): x, median, 25 %, 75 %.
fn curve(
    v: &View,
    line: Line,
    runs: &[usize],
    d: usize,
    linf: bool,
    f: f64,
) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let Line { frame, probes, fir } = line;
    let (mut x, mut med, mut lo, mut hi) = (vec![], vec![], vec![], vec![]);
    for &r in runs {
        if let Some(e) = v.get(frame, probes, r) {
            let s = if fir { e.fir.get(d) } else { e.lstm.get(d) };
            if let Some(s) = s {
                let q = if linf { s.linf } else { s.l2 };
                x.push(r as f64);
                med.push(q.median * f);
                lo.push(q.q25 * f);
                hi.push(q.q75 * f);
            }
        }
    }
    (x, med, lo, hi)
}

fn panels_svg(title: &str, v: &View, curves_of: &dyn Fn(usize, f64) -> Vec<Curve>) -> String {
    let Some(dofs) = v.dofs() else {
        return charts(title, XAxis::Shared, &[]);
    };
    let data: Vec<(String, Vec<Curve>)> = (0..dofs.len())
        .map(|d| {
            let (f, unit) = display_unit(&dofs.units[d]);
            (format!("{} ({unit})", dofs.names[d]), curves_of(d, f))
        })
        .collect();
    let panels: Vec<Chart> = data
        .iter()
        .map(|(ylabel, cs)| Chart {
            ylabel,
            xlabel: "training runs",
            series: cs
                .iter()
                .map(|c| Series {
                    label: &c.label,
                    x: &c.x,
                    y: &c.med,
                    color: c.colour,
                })
                .collect(),
            bands: cs
                .iter()
                .filter(|c| c.band)
                .map(|c| Band {
                    label: "",
                    x: &c.x,
                    lo: &c.lo,
                    hi: &c.hi,
                    color: c.colour,
                })
                .collect(),
            yscale: YScale::Log10,
            xscale: YScale::Log10,
            ..Chart::default()
        })
        .collect();
    charts(title, XAxis::Shared, &panels)
}

fn convergence_figure(config: &StudyConfig, v: &View, linf: bool) -> String {
    let m = &config.matrix;
    let title = format!(
        "{}: median {} over {} validation voyages vs training runs ({} frame; shaded 25–75 %)",
        v.name,
        if linf { "L∞" } else { "L2" },
        v.entries.first().map_or(0, |e| e.validation_voyages),
        m.frame.as_str()
    );
    panels_svg(&title, v, &|d, f| {
        m.probes
            .iter()
            .enumerate()
            .map(|(i, &k)| {
                let line = Line {
                    frame: m.frame,
                    probes: k,
                    fir: false,
                };
                let (x, med, lo, hi) = curve(v, line, &m.runs, d, linf, f);
                Curve {
                    label: format!("{k} probe{}", if k == 1 { "" } else { "s" }),
                    colour: COLOURS[i % COLOURS.len()],
                    x,
                    med,
                    lo,
                    hi,
                    band: true,
                }
            })
            .collect()
    })
}

fn frames_figure(config: &StudyConfig, v: &View, cf: FrameMode) -> String {
    let m = &config.matrix;
    let k = *m.compare_probes.last().unwrap_or(&m.detail_probes);
    let title = format!(
        "{}: median L2 vs training runs, {k} probes: LSTM and FIR baseline on the {} and {} frames (LSTM shaded 25–75 %)",
        v.name,
        m.frame.as_str(),
        cf.as_str()
    );
    let runs = config.compare_runs().to_vec();
    panels_svg(&title, v, &|d, f| {
        let mut out = Vec::new();
        for (i, (frame, fir)) in [(m.frame, false), (cf, false), (m.frame, true), (cf, true)]
            .into_iter()
            .enumerate()
        {
            let line = Line {
                frame,
                probes: k,
                fir,
            };
            let (x, med, lo, hi) = curve(v, line, &runs, d, false, f);
            out.push(Curve {
                label: format!("{} {}", if fir { "FIR" } else { "LSTM" }, frame.as_str()),
                colour: ["#1f77b4", "#d62728", "#7fb2de", "#f0a0a0"][i],
                x,
                med,
                lo,
                hi,
                band: !fir,
            });
        }
        out
    })
}

// ---------------------------------------------------------------------------------------------
// Markdown.

fn markdown(
    config: &StudyConfig,
    config_path: &Path,
    views: &[View],
    claims: &[Claim],
    invocation_seconds: f64,
    model_seconds: f64,
) -> String {
    let m = &config.matrix;
    let t = &config.train;
    let mut s = String::new();
    let _ = writeln!(s, "# The convergence study\n");
    let _ = writeln!(
        s,
        "Written by `shipcast study --config {}`. {}\n",
        config_path.display(),
        config.description
    );
    let _ = writeln!(s, "## Configuration\n");
    let _ = writeln!(
        s,
        "- Matrix: training runs {:?} × probes {:?} on the {} frame; the {} frame at {:?} probes for runs {:?}.",
        m.runs,
        m.probes,
        m.frame.as_str(),
        m.compare_frame.map_or("(no comparison)", |f| f.as_str()),
        m.compare_probes,
        config.compare_runs()
    );
    let _ = writeln!(
        s,
        "- Training sets are nested: the n-run set is the first n training voyages (seed {}) in run order, so each is a prefix of the next larger one. {} % of each set is held out for early stopping (split seed {}).",
        config.data.train_seed,
        100.0 * config.inputs.validation_fraction,
        config.inputs.split_seed
    );
    let _ = writeln!(
        s,
        "- Validation: the same {} held-out voyages (seed {}) for every model of a scenario.",
        config.data.validation_voyages, config.data.validation_seed
    );
    let _ = writeln!(
        s,
        "- Network: {} LSTM layers × {} units, dropout {}, Adam at {}, batch {}, at most {} epochs (at least {} updates), patience {}; MC dropout with {} members (seed {}). FIR baseline: {} taps, ridge {}.",
        t.layers,
        t.hidden,
        t.dropout,
        t.learning_rate,
        t.batch_size,
        t.epochs,
        config.schedule.min_updates,
        if t.patience == 0 {
            "none".into()
        } else {
            t.patience.to_string()
        },
        config.ensemble.members,
        config.ensemble.seed,
        config.baseline.lags + 1,
        config.baseline.ridge
    );
    let _ = writeln!(
        s,
        "- Probes over ±{} λp (Tp {} s).",
        config.inputs.half_extent_wavelengths, config.inputs.tp
    );
    let n_models: usize = views.iter().map(|v| v.entries.len()).sum();
    let _ = writeln!(
        s,
        "- {n_models} of {} models present; training and evaluation took {:.0} s in all (sum over models); the invocation that wrote this report ran {:.0} s.\n",
        config.plan().len(),
        model_seconds,
        invocation_seconds
    );

    let _ = writeln!(s, "## The paper's claims against this study\n");
    let _ = writeln!(s, "| claim (PAPER.md) | verdict | numbers | rule |");
    let _ = writeln!(s, "| --- | --- | --- | --- |");
    for c in claims {
        let _ = writeln!(
            s,
            "| {} | **{}** | {} | {} |",
            c.claim,
            c.verdict.text(),
            c.evidence.replace('|', "\\|"),
            c.rule.replace('|', "\\|")
        );
    }
    let _ = writeln!(
        s,
        "\nNot tested: the future work the paper names (a wave-excitation-dependent frame estimator; updating a pre-trained model with onboard data).\n"
    );

    for v in views {
        let _ = writeln!(s, "## {}\n", v.name);
        let _ = writeln!(
            s,
            "![median L2](figures/convergence-{0}-l2.svg)\n\n![median L∞](figures/convergence-{0}-linf.svg)\n",
            v.name
        );
        if m.compare_frame.is_some() {
            let _ = writeln!(s, "![frames and baseline](figures/frames-{}.svg)\n", v.name);
        }
        table_l2(&mut s, config, v);
        table_frames(&mut s, config, v);
        table_coverage(&mut s, config, v);
        let _ = writeln!(
            s,
            "### PDFs, log tails and time histories ({} probes)\n",
            m.detail_probes
        );
        for (frame, runs, time) in detail_models(config) {
            if v.get(frame, m.detail_probes, runs).is_none() {
                continue;
            }
            let sub = detail_dir(v, frame, m.detail_probes, runs);
            let _ = write!(
                s,
                "- {} frame, {runs} runs: [PDFs]({sub}/pdf.svg), [log tails]({sub}/pdf_log.svg)",
                frame.as_str()
            );
            if time {
                let _ = write!(
                    s,
                    "; time histories with ±5σ: [best L2]({sub}/time_best_l2.svg), [worst L2]({sub}/time_worst_l2.svg), [best L∞]({sub}/time_best_linf.svg), [worst L∞]({sub}/time_worst_linf.svg)"
                );
            }
            let _ = writeln!(s);
        }
        let _ = writeln!(s);
        for (frame, runs, time) in detail_models(config) {
            if v.get(frame, m.detail_probes, runs).is_none() || frame != m.frame {
                continue;
            }
            let sub = detail_dir(v, frame, m.detail_probes, runs);
            let _ = writeln!(s, "![log tails, {runs} runs]({sub}/pdf_log.svg)\n");
            if time {
                let _ = writeln!(
                    s,
                    "![worst L2, {runs} runs]({sub}/time_worst_l2.svg)\n\n![worst L∞, {runs} runs]({sub}/time_worst_linf.svg)\n"
                );
            }
        }
        let _ = writeln!(s);
    }
    s
}

fn table_l2(s: &mut String, config: &StudyConfig, v: &View) {
    let m = &config.matrix;
    let Some(dofs) = v.dofs() else { return };
    let _ = writeln!(
        s,
        "### Median L2 [25 %, 75 %] of the LSTM, {} frame (angles in degrees)\n",
        m.frame.as_str()
    );
    let _ = write!(s, "| runs | probes |");
    for (n, u) in dofs.names.iter().zip(&dofs.units) {
        let _ = write!(s, " {n} ({}) |", display_unit(u).1);
    }
    let _ = writeln!(s, " epochs (best) | train s |");
    let _ = writeln!(s, "|{}", " --- |".repeat(dofs.len() + 4));
    // The error of predicting the mean, for scale: the truth's standard deviation.
    if let Some(e) = v.entries.first() {
        let _ = write!(s, "| truth std | – |");
        for (d, t) in e.truth_std.iter().enumerate() {
            let _ = write!(s, " {} |", short(t * display_unit(&dofs.units[d]).0));
        }
        let _ = writeln!(s, " – | – |");
    }
    for &n in &m.runs {
        for &k in &m.probes {
            if let Some(e) = v.get(m.frame, k, n) {
                let _ = write!(s, "| {n} | {k} |");
                for (d, x) in e.lstm.iter().enumerate() {
                    let f = display_unit(&dofs.units[d]).0;
                    let _ = write!(
                        s,
                        " {} [{}, {}] |",
                        short(x.l2.median * f),
                        short(x.l2.q25 * f),
                        short(x.l2.q75 * f)
                    );
                }
                let _ = writeln!(
                    s,
                    " {} ({}) | {:.0} |",
                    e.epochs_run, e.best_epoch, e.train_seconds
                );
            }
        }
    }
    let _ = writeln!(s);
}

fn table_frames(s: &mut String, config: &StudyConfig, v: &View) {
    let m = &config.matrix;
    let Some(cf) = m.compare_frame else { return };
    let Some(dofs) = v.dofs() else { return };
    let k = *m.compare_probes.last().unwrap_or(&m.detail_probes);
    let _ = writeln!(
        s,
        "### Frames and the linear baseline: median L2, {k} probes (LSTM / FIR)\n"
    );
    let _ = write!(s, "| runs | frame |");
    for (n, u) in dofs.names.iter().zip(&dofs.units) {
        let _ = write!(s, " {n} ({}) |", display_unit(u).1);
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "|{}", " --- |".repeat(dofs.len() + 2));
    for &n in config.compare_runs() {
        for frame in [m.frame, cf] {
            if let Some(e) = v.get(frame, k, n) {
                let _ = write!(s, "| {n} | {} |", frame.as_str());
                for d in 0..dofs.len() {
                    let f = display_unit(&dofs.units[d]).0;
                    let _ = write!(
                        s,
                        " {} / {} |",
                        short(e.lstm[d].l2.median * f),
                        e.fir.get(d).map_or("–".into(), |b| short(b.l2.median * f))
                    );
                }
                let _ = writeln!(s);
            }
        }
    }
    let _ = writeln!(s);
}

fn table_coverage(s: &mut String, config: &StudyConfig, v: &View) {
    let m = &config.matrix;
    let Some(dofs) = v.dofs() else { return };
    let k = m.detail_probes;
    let _ = writeln!(
        s,
        "### Uncertainty: truth within ±2σ / ±5σ of the MC-dropout mean, {k} probes (Gaussian: 95.4 % / 100 %)\n"
    );
    let _ = write!(s, "| runs | frame |");
    for n in &dofs.names {
        let _ = write!(s, " {n} |");
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "|{}", " --- |".repeat(dofs.len() + 2));
    for &n in &m.runs {
        for frame in std::iter::once(m.frame).chain(m.compare_frame) {
            if let Some(e) = v.get(frame, k, n) {
                let _ = write!(s, "| {n} | {} |", frame.as_str());
                for c in &e.coverage {
                    let _ = write!(
                        s,
                        " {:.0} / {:.0} % |",
                        100.0 * c.within_2sigma,
                        100.0 * c.within_5sigma
                    );
                }
                let _ = writeln!(s);
            }
        }
    }
    let _ = writeln!(s);
}
