//! A model loaded for ticking: its metadata, its weights prepared for stepping, its identity.

use std::path::Path;

use sha2::{Digest, Sha256};

use shipcast_core::features::{self, Outputs};
use shipcast_core::frame::{self, MotionProfile};
use shipcast_core::model::ModelError;
use shipcast_core::model::dir::{self, META_FILE, ModelFiles, ModelMeta, WEIGHTS_FILE};
use shipcast_core::model::ensemble::Prepared;
use shipcast_msg::{OUTPUTS_COURSE_KEEPING, OUTPUTS_TURNING};

/// A model loaded for ticking: its metadata, its weights laid out for stepping, its identity.
#[derive(Debug, Clone)]
pub struct Model {
    pub meta: ModelMeta,
    pub prepared: Prepared,
    /// First 16 bytes of SHA-256 over `model.json` then `weights.safetensors`.
    pub id: [u8; 16],
    /// The estimated frame's mean motion against time (windows of [`MOTION_WINDOW_S`]).
    pub profile: MotionProfile,
    /// What each output is predicted about ([`ModelMeta::label_offsets`]).
    pub offsets: features::LabelOffsets,
}

/// The window (s of data time) over which the live ship's mean motion is measured: long enough
/// to average several wave encounters out of the surge, sway and yaw, short against a turn's
/// build-up, and shorter than the default warm-up (90 s), so that after the warm-up no
/// forecast depends on when the daemon started.
pub const MOTION_WINDOW_S: f64 = frame::LIVE_MOTION_WINDOW_S;

impl Model {
    /// Loads and validates a model directory.
    pub fn load(path: &Path) -> Result<Self, ModelError> {
        let files = dir::load(path)?;
        let mut h = Sha256::new();
        for f in [META_FILE, WEIGHTS_FILE] {
            let bytes = std::fs::read(path.join(f)).map_err(|e| ModelError::Dir {
                dir: path.display().to_string(),
                msg: format!("{f}: {e}"),
            })?;
            h.update(&bytes);
        }
        let mut id = [0u8; 16];
        id.copy_from_slice(&h.finalize()[..16]);
        Ok(Self::from_files(&files, id))
    }

    /// A model from files in memory with the given identity.
    pub fn from_files(files: &ModelFiles, id: [u8; 16]) -> Self {
        Self {
            meta: files.meta.clone(),
            prepared: Prepared::new(&files.weights),
            id,
            profile: MotionProfile::of(&files.meta.estimated_frame, MOTION_WINDOW_S),
            offsets: files.meta.label_offsets(),
        }
    }

    /// The model's sample period (s): one tick.
    pub fn dt(&self) -> f64 {
        self.meta.estimated_frame.dt
    }

    /// [`OUTPUTS_COURSE_KEEPING`] or [`OUTPUTS_TURNING`].
    pub fn outputs_code(&self) -> u32 {
        match self.meta.outputs {
            Outputs::CourseKeeping => OUTPUTS_COURSE_KEEPING,
            Outputs::Turning => OUTPUTS_TURNING,
        }
    }

    /// Identity as 32 hex digits.
    pub fn id_hex(&self) -> String {
        self.id.iter().map(|b| format!("{b:02x}")).collect()
    }
}
