//! The σ calibration as the tick applies it: the model's scale per DoF and lead, whether it was
//! fitted for the daemon's settings, and the standing flag when not.

use super::{HorizonFrame, Model, TickSettings};
use shipcast_core::model::ensemble::RolloutMasks;
use shipcast_msg::{FORECAST_DOFS, quality};

/// Applies the model's σ calibration, if it has one, to `std` (`[step][dof]`, physical units)
/// whose first step is lead `first_lead` (0: the nowcast, 1: the first step ahead).
pub fn calibrate(model: &Model, first_lead: usize, std: &mut [f64]) {
    let Some(c) = &model.meta.calibration else {
        return;
    };
    for (i, row) in std.chunks_mut(FORECAST_DOFS).enumerate() {
        for (d, v) in row.iter_mut().enumerate() {
            *v *= c.scale(d, first_lead + i);
        }
    }
}

/// Whether the published σ of `model` is calibrated for the tick's `settings`: the model has
/// a calibration block fitted for the same horizon frame and rollout masks. A block fitted
/// for others is still applied (nearer than the raw MC-dropout σ) but the forecast says it is
/// uncalibrated.
pub fn sigma_calibrated(model: &Model, settings: &TickSettings) -> bool {
    model.meta.calibration.as_ref().is_some_and(|c| {
        HorizonFrame::of_calibration(c) == Some(settings.frame)
            && masks_of_calibration(c) == Some(settings.rollout_masks)
    })
}

/// Why every forecast of `model` under `settings` will carry a flag, whatever the inputs: the
/// flag's bit and the reason in words, with what to do (logged once at start). Today only
/// [`quality::UNCALIBRATED_SIGMA`]: no calibration block, or one fitted for another horizon
/// frame or rollout masks.
pub fn standing_flags(model: &Model, settings: &TickSettings) -> Vec<(u32, String)> {
    if sigma_calibrated(model, settings) {
        return Vec::new();
    }
    let why = match &model.meta.calibration {
        None => "the model has no σ calibration (model.json `calibration`), so the published σ \
                 is the raw MC-dropout spread, which under-covers the truth ahead of the nowcast; \
                 `shipcast calibrate --model DIR --voyages VOYAGES` fits one on voyages it was \
                 not trained on"
            .to_owned(),
        Some(c) => format!(
            "the model's σ calibration was fitted with horizon frame {} and rollout masks {}, \
             the daemon runs {} and {}: it is applied, but was not fitted for these; run \
             `shipcast calibrate` with them, or set [ensemble] to the calibration's",
            HorizonFrame::of_calibration(c).map_or("(unknown)", HorizonFrame::as_str),
            masks_of_calibration(c).map_or("(unknown)", RolloutMasks::as_str),
            settings.frame.as_str(),
            settings.rollout_masks.as_str()
        ),
    };
    vec![(quality::UNCALIBRATED_SIGMA, why)]
}

/// The rollout masks a calibration block was fitted with (`calibration.masks`; blocks written
/// before the choice existed say nothing and were fitted with masks per step).
pub fn masks_of_calibration(c: &shipcast_core::model::dir::Calibration) -> Option<RolloutMasks> {
    if c.masks.is_empty() {
        return Some(RolloutMasks::PerStep);
    }
    RolloutMasks::parse(&c.masks).ok()
}
