//! A model of the paper's size with random weights on a straight 20 kn frame: what the
//! benchmarks time and the tick's tests run (the figures and the checks do not depend on the
//! weights).

use super::Model;
use shipcast_core::features::{Outputs, Scaler};
use shipcast_core::frame::{FrameMode, Pose, Track};
use shipcast_core::model::dir::{FORMAT_VERSION, ModelFiles, ModelMeta};
use shipcast_core::model::{ModelError, Spec, Weights};
use shipcast_core::probes::ProbeLayout;
use shipcast_core::waves::Depth;

/// A model of the paper's size with random weights, for benchmarks.
pub fn synthetic_model(probes: usize) -> Result<Model, ModelError> {
    let layout = ProbeLayout::paper(probes, 15.0, Depth::Deep)
        .map_err(|e| ModelError::Input(e.to_string()))?;
    synthetic_with(layout, Vec::new(), Default::default())
}

/// [`synthetic_model`] with the envelope model's inputs: a grid of `lines` lines of `per_line`
/// probes over ±160 m × ±30 m, and the speed, surge predicted about it.
pub fn synthetic_envelope_model(per_line: usize, lines: usize) -> Result<Model, ModelError> {
    let layout = ProbeLayout::grid(per_line, -160.0, 160.0, lines, 30.0)
        .map_err(|e| ModelError::Input(e.to_string()))?;
    let speed = shipcast_core::features::Condition::Speed;
    synthetic_with(layout, vec![speed], [("u".to_string(), speed)].into())
}

fn synthetic_with(
    layout: ProbeLayout,
    conditions: Vec<shipcast_core::features::Condition>,
    about: shipcast_core::features::About,
) -> Result<Model, ModelError> {
    let inputs = layout.len() + conditions.len();
    let spec = Spec::paper(inputs);
    let weights = Weights::init(&spec, 1)?;
    let poses = (0..721)
        .map(|i| Pose {
            x: 10.29 * 0.5 * i as f64,
            y: 0.0,
            yaw: 0.0,
        })
        .collect();
    let estimated_frame = Track::new(0.5, poses).map_err(|e| ModelError::Input(e.to_string()))?;
    let outputs = Outputs::CourseKeeping;
    let meta = ModelMeta {
        format_version: FORMAT_VERSION,
        architecture: Default::default(),
        spec,
        outputs,
        dof_names: outputs.names().iter().map(|s| s.to_string()).collect(),
        dof_units: outputs.units().iter().map(|s| s.to_string()).collect(),
        probes: layout,
        about,
        conditions,
        frame_mode: FrameMode::Anchored,
        estimated_frame,
        scaler_x: Scaler {
            mean: vec![0.0; inputs],
            std: vec![1.0; inputs],
        },
        scaler_y: Scaler {
            mean: vec![0.0; 6],
            std: vec![1.0; 6],
        },
        scenario: "bench".into(),
        training_voyages_hash: String::new(),
        training: serde_json::Value::Null,
        calibration: None,
        calibration_by_source: Default::default(),
        envelope: None,
    };
    Ok(Model::from_files(&ModelFiles { meta, weights }, [0; 16]))
}
