//! The closed-loop horizon frame: the forecast rolled forward along the ship's own predicted
//! track. Step `h + 1`'s probe inputs are sampled where step `h`'s outputs (surge and sway
//! velocity, and yaw or yaw rate) move the ship from the live pose ([`PredictedTrack`]): per
//! member, each along its own track (layer 1 then runs per member), or one track from the
//! ensemble mean (layer 1 shared). The probes are sampled with per-component phasors along
//! the tracks ([`PathSampler`]). The LSTM's layer steps split over the two cores by units
//! (`kernels::pair`); per-member tracks of 8 members or more are stepped and sampled in two
//! halves of the members, one per core, each with its own tracks and sampler.

use super::{HorizonFrame, Model};
use shipcast_core::features::Outputs;
use shipcast_core::frame::{Pose, PredictedTrack, YawForm};
use shipcast_core::model::ModelError;
use shipcast_core::model::ensemble::{self, EnsembleState, Prediction};
use shipcast_core::model::kernels::pair;
use shipcast_core::probes::PathSampler;
use shipcast_core::waves::WaveField;

/// The forecast ahead along the predicted tracks: the members' mean and std per step
/// (standardised) and the tracks, `[track][h]` for `h = 0..=H` (`[0]` the live pose).
#[derive(Debug, Clone)]
pub struct OwnTracks {
    pub prediction: Prediction,
    pub tracks: Vec<Vec<Pose>>,
    /// Every member's outputs (standardised), `[horizon × members × outputs]`.
    pub members_y: Vec<f32>,
}

/// The live frame's inputs to the closed loop.
#[derive(Debug, Clone, Copy)]
pub struct LiveStart<'a> {
    /// The pose at the tick's time (the nowcast's frame, every track's step 0).
    pub pose: Pose,
    /// The live yaw rate (rad/s): the heading's first step for a model that predicts yaw.
    pub yaw_rate: f64,
    /// The tick's data time (s).
    pub t: f64,
    /// The model's condition inputs, standardised (the nowcast's, held over the horizon).
    pub conditions: &'a [f32],
    /// What each output is predicted about, from the nowcast's conditions
    /// ([`shipcast_core::features::LabelOffsets::of`]; `[outputs]`).
    pub offsets: &'a [f64],
}

/// Which outputs drive the track: indices of u, v and yaw (or r) in the model's outputs.
const U: usize = 0;
const V: usize = 1;
const YAW: usize = 5;

/// Rolls a copy of `ensemble` (already stepped with the nowcast, whose member outputs are
/// `nowcast_y`, `[members × outputs]` standardised) `horizon` steps forward along the tracks
/// of `frame` ([`HorizonFrame::ClosedLoop`] or [`HorizonFrame::ClosedLoopMean`]).
pub fn rollout(
    ensemble: &EnsembleState,
    model: &Model,
    field: &WaveField,
    live: LiveStart<'_>,
    horizon: usize,
    nowcast_y: &[f32],
    frame: HorizonFrame,
) -> Result<OwnTracks, ModelError> {
    let per_member = frame == HorizonFrame::ClosedLoop;
    let n = ensemble.members;
    let o = model.meta.spec.outputs;
    let layout = &model.meta.probes;
    let k = layout.len();
    let width = model.meta.inputs();
    let dt = model.dt();
    let count = if per_member { n } else { 1 };
    let form = match model.meta.outputs {
        Outputs::CourseKeeping => YawForm::Heading,
        Outputs::Turning => YawForm::Rate,
    };
    let sy = &model.meta.scaler_y;
    let sx = &model.meta.scaler_x;
    if o <= YAW
        || sy.mean.len() != o
        || sy.std.len() != o
        || live.offsets.len() != o
        || nowcast_y.len() != n * o
    {
        return Err(ModelError::Input(format!(
            "closed loop: {o} outputs, {} nowcast values for {n} members",
            nowcast_y.len()
        )));
    }
    let phys = |y: &[f32], d: usize| y[d] as f64 * sy.std[d] + sy.mean[d] + live.offsets[d];
    // The motion `[u, v, yaw or r]` that moves track `i` of a part from the outputs `y` of a
    // step (the part's members' outputs, or every member's for the mean track).
    let motion = |y: &[f32], i: usize| -> [f64; 3] {
        if per_member {
            let m = &y[i * o..(i + 1) * o];
            [phys(m, U), phys(m, V), phys(m, YAW)]
        } else {
            let mut q = [0.0; 3];
            for m in y.chunks_exact(o) {
                for (qi, d) in q.iter_mut().zip([U, V, YAW]) {
                    *qi += phys(m, d);
                }
            }
            q.map(|v| v / n as f64)
        }
    };
    // Step `h`'s inputs of a part's tracks `x` from the previous step's outputs (the nowcast's
    // for step 0).
    let feed = |part: &mut Part, h: usize, y_prev: &[f32], x: &mut [f32]| {
        let y = if h == 0 { part.nowcast_y } else { y_prev };
        for (i, (track, path)) in part.tracks.iter_mut().zip(&mut part.poses).enumerate() {
            let pose = track.step(motion(y, i), dt);
            path.push(pose);
            part.sampler.advance(i, pose, &mut part.raw);
            // As `Scaler::apply_f32` on the f32 elevations (the nowcast's path), then the
            // conditions.
            let row = &mut x[i * width..(i + 1) * width];
            for (j, (xv, &r)) in row[..k].iter_mut().zip(&part.raw).enumerate() {
                *xv = ((f64::from(r as f32) - sx.mean[j]) / sx.std[j]) as f32;
            }
            row[k..].copy_from_slice(live.conditions);
        }
        Ok(())
    };
    let part = |r: std::ops::Range<usize>| Part {
        // The outputs that move the part's tracks at step 0: its members' (or all, for the
        // mean track).
        nowcast_y: if per_member {
            &nowcast_y[r.start * o..r.end * o]
        } else {
            nowcast_y
        },
        sampler: PathSampler::new(field, layout, r.len(), live.pose, live.t, dt),
        tracks: vec![PredictedTrack::start(live.pose, form, live.yaw_rate); r.len()],
        poses: (0..r.len())
            .map(|_| {
                let mut v = Vec::with_capacity(horizon + 1);
                v.push(live.pose);
                v
            })
            .collect(),
        raw: vec![0.0; k],
    };
    let halves = ensemble::chunk_split(n).filter(|_| per_member);
    let (ahead, parts) = if let Some(half) = halves {
        // Per-member tracks: one rollout over all members (its layer steps split over the two
        // cores by units), each step's inputs sampled in two halves of the members, one per
        // core, each half with its own tracks and sampler.
        let (mut a, mut b) = (part(0..half), part(half..n));
        let ahead =
            ensemble::rollout_closed(ensemble, &model.prepared, horizon, true, &mut |h, y, x| {
                let (ya, yb) = if h == 0 {
                    (&[][..], &[][..])
                } else {
                    y.split_at(half * o)
                };
                let (xa, xb) = x.split_at_mut(half * width);
                let (ra, rb) = pair::join(|| feed(&mut a, h, ya, xa), || feed(&mut b, h, yb, xb));
                ra.and(rb)
            })?;
        (ahead, vec![a, b])
    } else {
        let mut one = part(0..count);
        let ahead = ensemble::rollout_closed(
            ensemble,
            &model.prepared,
            horizon,
            per_member,
            &mut |h, y, x| feed(&mut one, h, y, x),
        )?;
        (ahead, vec![one])
    };
    Ok(OwnTracks {
        prediction: ahead.summary,
        tracks: parts.into_iter().flat_map(|p| p.poses).collect(),
        members_y: ahead.y,
    })
}

/// A chunk of the tracks, stepped by one task.
struct Part<'a> {
    nowcast_y: &'a [f32],
    sampler: PathSampler,
    tracks: Vec<PredictedTrack>,
    poses: Vec<Vec<Pose>>,
    raw: Vec<f64>,
}

#[cfg(test)]
mod tests {
    use super::super::*;
    use super::{LiveStart, rollout};
    use shipcast_core::model::dir::Calibration;

    fn settings(members: usize, frame: HorizonFrame, monte_carlo: bool) -> TickSettings {
        TickSettings {
            members,
            horizon: 30,
            seed: 2,
            monte_carlo,
            warmup_ticks: 0,
            ship_state_max_age: 1.0,
            wave_field_max_age: 0.0,
            frame,
            rollout_masks: shipcast_core::model::ensemble::RolloutMasks::PerStep,
            verification: crate::verify::VerifySettings::off(),
        }
    }

    fn sea() -> FieldSample {
        let sea = waves::SeaConfig::new(waves::Spectrum::Bretschneider { hs: 3.0, tp: 10.0 }, 30.0);
        FieldSample {
            t: 0.0,
            field: waves::realise(&sea, 0.0, 4).expect("sea"),
            zone: None,
        }
    }

    /// Ticks `n` times along the synthetic model's straight frame; the last forecast.
    fn run(model: &Model, s: &TickSettings, field: &FieldSample, n: usize) -> Forecast {
        let mut state = TickState::new(model, s).expect("state");
        let mut out = Forecast::default();
        for i in 0..n {
            let t = i as f64 * 0.5;
            let ship = ShipSample {
                t,
                pose: model.meta.estimated_frame.pose_at(t),
                y: None,
            };
            let inputs = TickInputs {
                t,
                ship: &ship,
                field,
                degraded: false,
                work: None,
            };
            step(&mut state, &inputs, model, s, &mut out).expect("tick");
        }
        out
    }

    /// The closed loop's inputs are the probes along the track it integrated (and the
    /// conditions, held): rolling the ensemble over the direct sum's inputs along the returned
    /// track gives its forecast. For the paper's line of probes and for the envelope model's
    /// grid with the speed input.
    #[test]
    fn the_closed_loop_forecasts_along_its_own_track() {
        let models = [
            crate::tick::synthetic_model(27).expect("model"),
            crate::tick::synthetic_envelope_model(9, 3).expect("model"),
        ];
        for model in &models {
            closed_loop_matches_the_direct_sum(model);
        }
    }

    fn closed_loop_matches_the_direct_sum(model: &Model) {
        let field = sea();
        let s = settings(4, HorizonFrame::ClosedLoopMean, true);
        let mut state = TickState::new(model, &s).expect("state");
        let (t, pose) = (3.0, model.meta.estimated_frame.pose_at(3.0));
        let speed = vec![10.0; model.meta.conditions.len()];
        let x0 = model_inputs(model, &field.field, &[pose], &[t], &speed).expect("x");
        let y = ensemble::step(&mut state.ensemble, &model.prepared, &x0).expect("step");
        let (k, n) = (model.meta.probes.len(), model.meta.inputs());
        let offsets = model.offsets.of(&speed);
        let live = LiveStart {
            pose,
            yaw_rate: 0.0,
            t,
            conditions: &x0[k..n],
            offsets: &offsets,
        };
        if !model.offsets.is_empty() {
            // Surge about the speed: the nowcast's same outputs carry the first step 10 m/s ×
            // 0.5 s further along the same heading than they would absolutely.
            let absolute = LiveStart {
                offsets: &[0.0; 6],
                ..live
            };
            let f = HorizonFrame::ClosedLoopMean;
            let a = rollout(&state.ensemble, model, &field.field, live, 30, &y, f).expect("a");
            let b = rollout(&state.ensemble, model, &field.field, absolute, 30, &y, f).expect("b");
            let (p, q) = (a.tracks[0][1], b.tracks[0][1]);
            let gap = (p.x - q.x).hypot(p.y - q.y);
            assert!((gap - 5.0).abs() < 1e-9 && p.yaw == q.yaw, "{gap}");
        }
        for frame in [HorizonFrame::ClosedLoopMean, HorizonFrame::ClosedLoop] {
            let own = rollout(&state.ensemble, model, &field.field, live, 30, &y, frame)
                .expect("closed loop");
            assert_eq!(
                own.tracks.len(),
                if frame == HorizonFrame::ClosedLoop {
                    4
                } else {
                    1
                }
            );
            assert!(own.tracks.iter().all(|p| p.len() == 31 && p[0] == pose));
            // The track moved (the synthetic network's outputs are O(1) m/s).
            let end = own.tracks[0][30];
            assert!(
                (end.x - pose.x).abs() + (end.y - pose.y).abs() > 0.1,
                "{end:?}"
            );
            if frame == HorizonFrame::ClosedLoop {
                // Each member on its own track: they part.
                assert!(own.tracks[1][30] != end);
                continue;
            }
            let times: Vec<f64> = (0..=30).map(|h| t + 0.5 * h as f64).collect();
            let x = model_inputs(model, &field.field, &own.tracks[0], &times, &speed).expect("x");
            let want =
                ensemble::rollout(&state.ensemble, &model.prepared, &x[n..], 30).expect("rollout");
            for (a, b) in own.prediction.mean.iter().zip(&want.mean) {
                assert!((a - b).abs() < 1e-4, "{a} vs {b}");
            }
            for (a, b) in own.prediction.std.iter().zip(&want.std) {
                assert!((a - b).abs() < 1e-4, "{a} vs {b}");
            }
        }
    }

    /// With dropout off every member is the same network: per-member tracks coincide with the
    /// ensemble mean's; the nowcast does not depend on the frame; the forecast ahead does.
    #[test]
    fn per_member_tracks_of_equal_members_are_the_mean_track() {
        let model = crate::tick::synthetic_model(27).expect("model");
        let field = sea();
        // 9 members: the tracks are stepped and sampled in two halves (one per core), 4 + 5.
        let per = run(
            &model,
            &settings(9, HorizonFrame::ClosedLoop, false),
            &field,
            6,
        );
        let mean = run(
            &model,
            &settings(9, HorizonFrame::ClosedLoopMean, false),
            &field,
            6,
        );
        let open = run(
            &model,
            &settings(9, HorizonFrame::MeanMotion, false),
            &field,
            6,
        );
        assert_eq!(per.nowcast_mean, open.nowcast_mean);
        assert_eq!(mean.nowcast_mean, open.nowcast_mean);
        let mut moved: f64 = 0.0;
        for d in 0..FORECAST_DOFS {
            for h in 0..30 {
                assert!((per.mean[d][h] - mean.mean[d][h]).abs() < 1e-4);
                moved = moved.max((per.mean[d][h] - open.mean[d][h]).abs());
            }
        }
        assert!(moved > 1e-3, "{moved}");
    }

    /// A calibration fitted for one frame, served with another: the σ is flagged
    /// uncalibrated.
    #[test]
    fn a_calibration_for_another_frame_is_flagged() {
        let mut model = crate::tick::synthetic_model(27).expect("model");
        let field = sea();
        let bit = |f: &Forecast| f.quality & quality::UNCALIBRATED_SIGMA != 0;
        let s_open = settings(2, HorizonFrame::MeanMotion, true);
        let s_closed = settings(2, HorizonFrame::ClosedLoop, true);
        assert!(bit(&run(&model, &s_open, &field, 2)));
        model.meta.calibration = Some(Calibration {
            method: "conformal_q95".into(),
            voyages_hash: String::new(),
            voyages: 1,
            forecasts: 1,
            members: 2,
            dt: 0.5,
            frame: "mean_motion".into(),
            masks: String::new(),
            warmup_s: 0.0,
            scale: vec![vec![2.0; 31]; 6],
            info: serde_json::Value::Null,
        });
        assert!(!bit(&run(&model, &s_open, &field, 2)));
        assert!(bit(&run(&model, &s_closed, &field, 2)));
        // An old block without a frame was fitted on the mean-motion frame.
        model.meta.calibration.as_mut().expect("block").frame = String::new();
        assert!(!bit(&run(&model, &s_open, &field, 2)));
        model.meta.calibration.as_mut().expect("block").frame = "closed_loop".into();
        assert!(!bit(&run(&model, &s_closed, &field, 2)));
        assert!(bit(&run(&model, &s_open, &field, 2)));
        // A block fitted with held masks is not the calibration of per-step masks, and back.
        model.meta.calibration.as_mut().expect("block").masks = "held".into();
        assert!(bit(&run(&model, &s_closed, &field, 2)));
        let mut s_held = s_closed.clone();
        s_held.rollout_masks = shipcast_core::model::ensemble::RolloutMasks::Held;
        assert!(!bit(&run(&model, &s_held, &field, 2)));
    }
}
