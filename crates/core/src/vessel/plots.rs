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
