//! The simulator's figures for `docs/simulator.md`: the calm-water decays and turning circle
//! of the validation, and a six-DoF time history of one run (SVG through [`crate::plot`]).

use std::path::Path;

use anyhow::{Context, Result};

use super::sim::Sample;
use super::validation;

fn deg(v: impl Iterator<Item = f64>) -> Vec<f64> {
    v.map(f64::to_degrees).collect()
}

/// Writes `decays.svg` and `turning-circle.svg` of the calm-water validation runs into `dir`.
pub fn write_validation_plots(dir: &Path, runs: &validation::ReportRuns) -> Result<()> {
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

/// Writes the six DoF and the rudder of one run against time (yaw rate instead of yaw when
/// `yaw_rate`).
pub fn write_six_dof_plot(path: &Path, s: &[Sample], title: &str, yaw_rate: bool) -> Result<()> {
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

/// The BEM's curve `b` (x, y) and the simulator's `s` of one RAO panel.
fn bem_and_simulator<'a>(
    b: (&'a [f64], &'a [f64]),
    s: (&'a [f64], &'a [f64]),
) -> Vec<crate::plot::Series<'a>> {
    use crate::plot::Series;
    vec![
        Series {
            label: "BEM (Capytaine), 0 kn",
            x: b.0,
            y: b.1,
            color: "#7f7f7f",
        },
        Series {
            label: "simulator, 0 kn",
            x: s.0,
            y: s.1,
            color: "#1f77b4",
        },
    ]
}

/// Writes the RAO figures into `dir`: `rao-{heave,pitch,roll,sway,yaw}.svg` (zero speed,
/// amplitude and lead per heading, the simulator beside the BEM database) and
/// `rao-speed.svg` (heave and pitch in head seas, roll in stern-quartering seas, against the
/// encounter frequency at every speed measured).
pub fn write_rao_plots(
    dir: &Path,
    points: &[super::rao::RaoPoint],
    db: &super::bem::BemDatabase,
) -> Result<()> {
    use crate::plot::{Chart, Series, XAxis, charts};
    let mut headings: Vec<f64> = points.iter().map(|p| p.heading_deg).collect();
    headings.sort_by(f64::total_cmp);
    headings.dedup();
    let scale = |d: usize| if d < 3 { 1.0 } else { 1f64.to_degrees() };
    for (d, name, unit) in [
        (2, "heave", "m/m"),
        (4, "pitch", "deg/m"),
        (3, "roll", "deg/m"),
        (1, "sway", "m/m"),
        (5, "yaw", "deg/m"),
    ] {
        // Per heading: (simulator ω, amplitude, lead), (BEM ω, amplitude, lead).
        type Curves = (Vec<f64>, Vec<f64>, Vec<f64>);
        let mut data: Vec<(String, String, Curves, Curves)> = Vec::new();
        for &h in &headings {
            let sim: Vec<&super::rao::RaoPoint> = points
                .iter()
                .filter(|p| p.speed_kn == 0.0 && p.heading_deg == h)
                .collect();
            let s = (
                sim.iter().map(|p| p.omega).collect(),
                sim.iter().map(|p| scale(d) * p.amplitude[d]).collect(),
                sim.iter().map(|p| p.phase_deg[d]).collect(),
            );
            let b: Curves = if db.heading_index(h).is_some() {
                let r: Vec<_> = db.omegas.iter().filter_map(|&w| db.rao(w, h)).collect();
                (
                    db.omegas.clone(),
                    r.iter().map(|r| scale(d) * r[d].norm()).collect(),
                    r.iter().map(|r| r[d].arg().to_degrees()).collect(),
                )
            } else {
                Default::default()
            };
            data.push((
                format!("{name} amplitude ({unit})"),
                format!("heading {h:.0}° (0 head, 90 beam, 180 following)"),
                s,
                b,
            ));
        }
        let mut cs = Vec::new();
        for (ylabel, note, s, b) in &data {
            for (ylabel, bem, sim) in [
                (ylabel.as_str(), &b.1, &s.1),
                ("lead over η at CG (deg)", &b.2, &s.2),
            ] {
                cs.push(Chart {
                    ylabel,
                    xlabel: "wave frequency ω (rad/s)",
                    note,
                    series: bem_and_simulator((&b.0, bem), (&s.0, sim)),
                    ..Chart::default()
                });
            }
        }
        let svg = charts(
            &format!("{name} RAO at zero speed: simulator against the BEM database"),
            XAxis::Shared,
            &cs,
        );
        std::fs::write(dir.join(format!("rao-{name}.svg")), svg)
            .with_context(|| format!("writing rao-{name}.svg"))?;
    }
    // Forward speed, in encounter frequency.
    let mut speeds: Vec<f64> = points.iter().map(|p| p.speed_kn).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    const COLORS: [&str; 5] = ["#1f77b4", "#2ca02c", "#d62728", "#9467bd", "#ff7f0e"];
    let mut data = Vec::new();
    for (d, h, name, unit) in [
        (2, 0.0, "heave", "m/m"),
        (4, 0.0, "pitch", "deg/m"),
        (3, 135.0, "roll", "deg/m"),
        (3, 90.0, "roll", "deg/m"),
    ] {
        let mut lines = Vec::new();
        for (i, &kn) in speeds.iter().enumerate() {
            let mut ps: Vec<&super::rao::RaoPoint> = points
                .iter()
                .filter(|p| p.speed_kn == kn && p.heading_deg == h)
                .collect();
            ps.sort_by(|a, b| a.omega_e.abs().total_cmp(&b.omega_e.abs()));
            lines.push((
                format!("simulator, {kn:.0} kn"),
                ps.iter().map(|p| p.omega_e.abs()).collect::<Vec<f64>>(),
                ps.iter()
                    .map(|p| scale(d) * p.amplitude[d])
                    .collect::<Vec<f64>>(),
                COLORS[i % COLORS.len()],
            ));
        }
        if db.heading_index(h).is_some() {
            let r: Vec<_> = db.omegas.iter().filter_map(|&w| db.rao(w, h)).collect();
            lines.push((
                "BEM (Capytaine), 0 kn".to_owned(),
                db.omegas.clone(),
                r.iter().map(|r| scale(d) * r[d].norm()).collect(),
                "#7f7f7f",
            ));
        }
        data.push((
            format!("{name} ({unit})"),
            format!("heading {h:.0}°"),
            lines,
        ));
    }
    let cs: Vec<Chart> = data
        .iter()
        .map(|(ylabel, note, lines)| Chart {
            ylabel,
            xlabel: "encounter frequency |ωe| (rad/s)",
            note,
            series: lines
                .iter()
                .map(|(label, x, y, color)| Series { label, x, y, color })
                .collect(),
            ..Chart::default()
        })
        .collect();
    let svg = charts(
        "RAOs at forward speed against the encounter frequency",
        XAxis::PerPanel,
        &cs,
    );
    std::fs::write(dir.join("rao-speed.svg"), svg).context("writing rao-speed.svg")?;
    Ok(())
}

/// `sea.svg` of `shipcast validate --sea`: per sea, the buoy's mean elevation spectrum against
/// the one asked for, and the histogram of the realised directions against `D(Δθ)`.
pub fn write_sea_plots(dir: &Path, checks: &[crate::waves::buoy::SeaCheck]) -> Result<()> {
    use crate::plot::{Chart, Series, XAxis, charts};
    use crate::waves::buoy::distribution;
    const BINS: usize = 72;
    struct Data {
        omega: Vec<f64>,
        measured: Vec<f64>,
        asked: Vec<f64>,
        theta: Vec<f64>,
        share: Vec<f64>,
        d: Vec<f64>,
    }
    let data: Vec<Data> = checks
        .iter()
        .map(|c| {
            let (lo, hi) = c.sea.band();
            let keep: Vec<usize> = (0..c.omega.len())
                .filter(|&b| c.omega[b] >= 0.5 * lo && c.omega[b] <= hi.min(2.5))
                .collect();
            let width = std::f64::consts::TAU / BINS as f64;
            let mut counts = vec![0.0; BINS];
            for &t in &c.dtheta {
                let b = ((t + std::f64::consts::PI) / width).floor() as usize;
                counts[b.min(BINS - 1)] += 1.0;
            }
            let total = c.dtheta.len().max(1) as f64;
            let theta: Vec<f64> = (0..BINS)
                .map(|b| (-std::f64::consts::PI + (b as f64 + 0.5) * width).to_degrees())
                .collect();
            Data {
                omega: keep.iter().map(|&b| c.omega[b]).collect(),
                measured: keep.iter().map(|&b| c.density[b]).collect(),
                asked: keep
                    .iter()
                    .map(|&b| {
                        let w = c.omega[b];
                        if w >= lo && w <= hi {
                            c.sea.spectrum.density(w)
                        } else {
                            0.0
                        }
                    })
                    .collect(),
                // Per radian, so that it reads against D.
                share: counts.iter().map(|n| n / total / width).collect(),
                d: theta
                    .iter()
                    .map(|t| distribution(c.sea.spreading, t.to_radians()).unwrap_or(f64::NAN))
                    .collect(),
                theta,
            }
        })
        .collect();
    let mut cs = Vec::new();
    for (c, d) in checks.iter().zip(&data) {
        cs.push(Chart {
            ylabel: "S(ω) (m²·s/rad)",
            xlabel: "wave frequency ω (rad/s)",
            note: &c.name,
            series: vec![
                Series {
                    label: "asked (the sea's spectrum in its band)",
                    x: &d.omega,
                    y: &d.asked,
                    color: "#444",
                },
                Series {
                    label: "buoy at the origin (Welch, mean over seeds)",
                    x: &d.omega,
                    y: &d.measured,
                    color: "#d62728",
                },
            ],
            ..Chart::default()
        });
        cs.push(Chart {
            ylabel: "D(Δθ) (1/rad)",
            xlabel: "direction of travel from the mean, Δθ (deg)",
            note: &c.name,
            series: vec![
                Series {
                    label: "cos-2s asked (none: long-crested)",
                    x: &d.theta,
                    y: &d.d,
                    color: "#444",
                },
                Series {
                    label: "realised components (histogram, 5° bins)",
                    x: &d.theta,
                    y: &d.share,
                    color: "#1f77b4",
                },
            ],
            ..Chart::default()
        });
    }
    let svg = charts(
        "The simulator's seas: spectrum and spreading as realised",
        XAxis::PerPanel,
        &cs,
    );
    std::fs::write(dir.join("sea.svg"), svg).context("writing sea.svg")
}
