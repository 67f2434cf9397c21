//! The daemon's check of its own output before it publishes a forecast or its operability
//! answers: the message's own validation and physical bounds per DoF or point quantity. A
//! forecast that fails is withheld and counted (`runtime`), and its answers with it; answers
//! that fail on their own are withheld and logged. What clients receive and what is recorded
//! are the same.

use shipcast_msg::{ForecastJson, OperabilityJson};

/// Largest magnitude of a published forecast's mean and std per DoF name, in SI units: far
/// beyond any ship's motion (a runaway or overflowing network, not a rough sea).
pub const OUTPUT_BOUNDS: [(&str, f64); 7] = [
    ("u", 50.0),
    ("v", 50.0),
    ("heave", 50.0),
    ("roll", std::f64::consts::PI),
    ("pitch", std::f64::consts::PI),
    ("yaw", 1000.0),
    ("yaw_rate", 10.0),
];

/// The largest σ the adaptive scale may publish for each DoF of a model with `outputs`: a
/// quarter of the DoF's [`OUTPUT_BOUNDS`] (a roll σ of 45° already says "not known"; a σ
/// beyond the bound would have the forecast withheld and the ensemble restarted).
pub fn sigma_caps(outputs: shipcast_core::features::Outputs) -> [f64; shipcast_msg::FORECAST_DOFS] {
    let names = outputs.names();
    std::array::from_fn(|d| {
        OUTPUT_BOUNDS
            .iter()
            .find(|(n, _)| *n == names[d])
            .map_or(f64::MAX, |(_, b)| b / 4.0)
    })
}

/// The daemon's check of its own output before publishing: [`ForecastJson::validate`]
/// (version, finite numbers, lengths), every std ≥ 0, every mean and std within
/// [`OUTPUT_BOUNDS`]. The error names the value.
pub fn check_forecast(f: &ForecastJson) -> Result<(), String> {
    f.validate().map_err(|e| e.to_string())?;
    for d in &f.dofs {
        let bound = OUTPUT_BOUNDS
            .iter()
            .find(|(n, _)| *n == d.name)
            .map_or(f64::MAX, |(_, b)| *b);
        let values = std::iter::once(("nowcast_mean", 0, d.nowcast_mean))
            .chain(std::iter::once(("nowcast_std", 0, d.nowcast_std)))
            .chain(d.mean.iter().enumerate().map(|(i, &v)| ("mean", i, v)))
            .chain(d.std.iter().enumerate().map(|(i, &v)| ("std", i, v)));
        for (what, i, v) in values {
            if what.ends_with("std") && v < 0.0 {
                return Err(format!("{} {what}[{i}] = {v} is negative", d.name));
            }
            if v.abs() > bound {
                return Err(format!(
                    "{} {what}[{i}] = {v} {} is beyond ±{bound}",
                    d.name, d.unit
                ));
            }
        }
    }
    Ok(())
}

/// Largest magnitude of a published point motion's mean and spread per quantity, in its unit:
/// as [`OUTPUT_BOUNDS`], far beyond any ship's motion (50 m, 50 m/s, 10 g).
pub const POINT_BOUNDS: [(&str, f64); 4] = [
    ("vertical_displacement", 50.0),
    ("vertical_velocity", 50.0),
    ("vertical_acceleration", 10.0),
    ("lateral_acceleration", 10.0),
];

/// The daemon's check of its operability answers before publishing:
/// [`OperabilityJson::validate`] (version, shapes, probabilities in [0, 1], go-now and the
/// next window consistent) and every point motion within [`POINT_BOUNDS`]. The error names the
/// value.
pub fn check_operability(o: &OperabilityJson) -> Result<(), String> {
    o.validate().map_err(|e| e.to_string())?;
    for op in &o.operations {
        for m in &op.motion {
            let bound = POINT_BOUNDS
                .iter()
                .find(|(n, _)| *n == m.quantity)
                .map_or(f64::MAX, |(_, b)| *b);
            let values = m.mean.iter().map(|&v| ("mean", v));
            for (i, (what, v)) in values.chain(m.std.iter().map(|&v| ("std", v))).enumerate() {
                if v.abs() > bound {
                    let i = if what == "std" { i - m.mean.len() } else { i };
                    return Err(format!(
                        "operations[{}] {} {what}[{i}] = {v} {} is beyond ±{bound}",
                        op.name, m.quantity, m.unit
                    ));
                }
            }
        }
    }
    Ok(())
}
