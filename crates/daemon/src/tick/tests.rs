//! The tick's tests: the prediction zone's steps and flag, the members' trajectories.

use super::*;
use shipcast_core::frame::Motion;
use shipcast_core::model::ensemble::RolloutMasks;
use shipcast_core::waves::reconstruct::{PredictionZone, SensorTrack};

/// A fixed sensor at the origin, waves travelling along +x, group velocities 5–10 m/s,
/// window [0, 100] s: a point at x ≥ 0 is valid for t in [x/5, 100 + x/10]
/// (`PredictionZone`'s rule, Wu 2004).
fn zone() -> PredictionZone {
    PredictionZone {
        t_start: 0.0,
        t_end: 100.0,
        direction: 0.0,
        cg_min: 5.0,
        cg_max: 10.0,
        sensors: vec![SensorTrack {
            start: [0.0, 0.0],
            end: [0.0, 0.0],
        }],
    }
}

fn path(x0: f64, speed: f64, t0: f64, steps: usize) -> (Vec<Pose>, Vec<f64>) {
    let times: Vec<f64> = (0..=steps).map(|h| t0 + 0.5 * h as f64).collect();
    let poses = times
        .iter()
        .map(|t| Pose {
            x: x0 + speed * (t - t0),
            y: 0.0,
            yaw: 0.0,
        })
        .collect();
    (poses, times)
}

/// A 2 m, 10 s sea (seed 1) in effect from t = 0.
fn sea() -> FieldSample {
    let sea = waves::SeaConfig::new(waves::Spectrum::Bretschneider { hs: 2.0, tp: 10.0 }, 0.0);
    FieldSample {
        t: 0.0,
        field: waves::realise(&sea, 0.0, 1).expect("sea"),
        zone: None,
    }
}

/// Monte Carlo settings with held masks.
fn settings(
    members: usize,
    horizon: usize,
    warmup_ticks: u64,
    frame: HorizonFrame,
) -> TickSettings {
    TickSettings {
        members,
        horizon,
        seed: 0,
        monte_carlo: true,
        warmup_ticks,
        ship_state_max_age: 1.0,
        wave_field_max_age: 0.0,
        frame,
        rollout_masks: RolloutMasks::Held,
        verification: VerifySettings::off(),
    }
}

/// The inputs of a tick at `t` with nothing rejected.
fn clean<'a>(t: f64, ship: &'a ShipSample, field: &'a FieldSample) -> TickInputs<'a> {
    TickInputs {
        t,
        ship,
        field,
        degraded: false,
        work: None,
    }
}

/// The ship on the model's estimated frame at `t`.
fn on_frame(model: &Model, t: f64) -> ShipSample {
    ShipSample {
        t,
        pose: model.meta.estimated_frame.pose_at(t),
        y: None,
    }
}

#[test]
fn a_zone_that_ends_mid_horizon_gives_the_steps_before_its_end() {
    let layout = probes::ProbeLayout::centreline(vec![-20.0, 0.0, 20.0]);
    // Ship at rest with its CG at x = 100 m from t = 100 s, H = 40 steps (20 s): the probes
    // at 80, 100, 120 m are valid until 100 + 80/10 = 108 s (the aft probe ends first), so
    // steps h = 0..=16 (t ≤ 108) are inside and 17.. are not: 16 valid steps.
    let (poses, times) = path(100.0, 0.0, 100.0, 40);
    let z: waves::Zone = zone().into();
    assert_eq!(valid_steps(Some(&z), &layout, &poses, &times), 16);
    // Moving down-wave at 2 m/s: the aft probe's x = 80 + 2τ is valid while
    // 100 + τ ≤ 100 + (80 + 2τ)/10, τ ≤ 10 s: 20 steps.
    let (poses, times) = path(100.0, 2.0, 100.0, 40);
    assert_eq!(valid_steps(Some(&z), &layout, &poses, &times), 20);
    // A zone reaching past the horizon (probes at 280–320 m: [64, 128] s and wider):
    // every step; no zone at all: every step.
    let (poses, times) = path(300.0, 0.0, 100.0, 40);
    assert_eq!(valid_steps(Some(&z), &layout, &poses, &times), 40);
    assert_eq!(valid_steps(None, &layout, &poses, &times), 40);
    // The nowcast already outside (up-wave of the sensor after the window): 0.
    let (poses, times) = path(-100.0, 0.0, 100.0, 40);
    assert_eq!(valid_steps(Some(&z), &layout, &poses, &times), 0);
    // An empty zone (the sensor moves at a speed among the group velocities): 0.
    let mut moving = zone();
    moving.sensors[0].end = [700.0, 0.0];
    assert_eq!(
        valid_steps(Some(&moving.into()), &layout, &poses, &times),
        0
    );
}

#[test]
fn the_members_trajectories_give_the_published_mean_and_sigma() {
    let mut model = crate::tick::synthetic_model(3).expect("model");
    let h = 20;
    model.meta.calibration = Some(shipcast_core::model::dir::Calibration {
        method: "conformal_q95".into(),
        voyages_hash: String::new(),
        voyages: 1,
        forecasts: 1,
        members: 5,
        dt: 0.5,
        frame: "closed_loop".into(),
        masks: "held".into(),
        warmup_s: 0.0,
        scale: (0..6)
            .map(|d| {
                (0..=h)
                    .map(|l| 1.0 + 0.1 * d as f64 + 0.05 * l as f64)
                    .collect()
            })
            .collect(),
        info: serde_json::Value::Null,
    });
    let field = sea();
    for frame in HorizonFrame::ALL {
        let settings = settings(5, h, 0, frame);
        let mut state = TickState::new(&model, &settings).expect("state");
        let mut members = Members::default();
        let mut out = Forecast::default();
        for i in 0..4 {
            let t = i as f64 * 0.5;
            let ship = on_frame(&model, t);
            let inputs = clean(t, &ship, &field);
            step_with_members(
                &mut state,
                &inputs,
                &model,
                &settings,
                &mut out,
                Some(&mut members),
            )
            .expect("tick");
        }
        assert_eq!((members.members, members.samples), (5, h + 1));
        for s in 0..=h {
            for d in 0..6 {
                let v: Vec<f64> = (0..5).map(|m| members.y[(s * 5 + m) * 6 + d]).collect();
                let mean = v.iter().sum::<f64>() / 5.0;
                let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 5.0).sqrt();
                let (pm, ps) = if s == 0 {
                    (out.nowcast_mean[d], out.nowcast_std[d])
                } else {
                    (out.mean[d][s - 1], out.std[d][s - 1])
                };
                let tol = 1e-4 * (1.0 + pm.abs());
                assert!(
                    (mean - pm).abs() < tol,
                    "{frame:?} lead {s} dof {d}: {mean} vs {pm}"
                );
                assert!(
                    (sd - ps).abs() < 1e-4 * (1.0 + ps),
                    "{frame:?} lead {s} dof {d}: {sd} vs {ps}"
                );
            }
        }
    }
}

#[test]
fn the_forecast_carries_the_zone_s_steps_and_flag() {
    let model = crate::tick::synthetic_model(3).expect("model");
    let settings = TickSettings {
        rollout_masks: RolloutMasks::PerStep,
        ..settings(2, 40, 0, HorizonFrame::MeanMotion)
    };
    let mut state = TickState::new(&model, &settings).expect("state");
    let mut field = sea();
    let ship = on_frame(&model, 0.0);
    let mut out = Forecast::default();
    let run = |state: &mut TickState, field: &FieldSample, out: &mut Forecast| {
        let inputs = clean(0.0, &ship, field);
        step(state, &inputs, &model, &settings, out).expect("tick");
    };
    run(&mut state, &field, &mut out);
    assert_eq!(out.valid_steps, 40);
    assert_eq!(out.quality & quality::OUTSIDE_PREDICTION_ZONE, 0);
    // The synthetic frame runs anchored at 10.29 m/s along +x from the origin; a zone
    // that ends 5 s after t = 0 everywhere ahead of the sensor (cg_max huge) gives 10 steps.
    let layout = &model.meta.probes;
    let mut z = zone();
    let first = layout.offsets.first().copied().unwrap_or(0.0);
    z.sensors[0].start = [first - 1e4, 0.0];
    z.sensors[0].end = [first - 1e4, 0.0];
    z.t_start = -1e4;
    z.t_end = 5.0;
    z.cg_min = 1e3;
    z.cg_max = 1e9;
    field.zone = Some(z.into());
    let mut state = TickState::new(&model, &settings).expect("state");
    run(&mut state, &field, &mut out);
    assert_eq!(out.valid_steps, 10);
    assert_ne!(out.quality & quality::OUTSIDE_PREDICTION_ZONE, 0);
}

/// The tick's zone check per forecast: 16 member tracks × 27 probes × 121 steps, each point
/// by `RadarZone::contains` against the checker kept across the members (`valid_steps_upto`).
/// `cargo test --release --lib daemon::tick::tests::measure_zone_check -- --ignored --nocapture`
#[test]
#[ignore = "a measurement (docs/radar.md)"]
fn measure_zone_check() {
    use std::time::Instant;

    use shipcast_core::frame::Pose;
    use shipcast_core::probes::ProbeLayout;
    use shipcast_core::waves::reconstruct::radar::fixtures::{SPEED, moving_zone};
    let zone: shipcast_core::waves::Zone = moving_zone([0.0, std::f64::consts::PI]).into();
    let layout = ProbeLayout::centreline(
        (0..27)
            .map(|p| -80.0 + 160.0 * f64::from(p) / 26.0)
            .collect(),
    );
    let times: Vec<f64> = (0..=120).map(|h| 60.0 + 0.5 * f64::from(h)).collect();
    let tracks: Vec<Vec<Pose>> = (0..16)
        .map(|m| {
            let yaw = 0.002 * f64::from(m);
            times
                .iter()
                .map(|t| Pose {
                    x: SPEED * t,
                    y: 0.1 * f64::from(m) * (t - 60.0),
                    yaw,
                })
                .collect()
        })
        .collect();
    let reps = 5;
    let start = Instant::now();
    let mut slow = 0;
    for _ in 0..reps {
        slow = tracks
            .iter()
            .map(|p| {
                // The per-point reference: `contains` at every probe and step.
                let inside = |pose: &Pose, t: f64| {
                    layout.offsets.iter().all(|&o| {
                        zone.contains(pose.x + o * pose.yaw.cos(), pose.y + o * pose.yaw.sin(), t)
                    })
                };
                match p.iter().zip(&times).position(|(q, &t)| !inside(q, t)) {
                    None => 120,
                    Some(0) => 0,
                    Some(k) => k - 1,
                }
            })
            .min()
            .unwrap_or(0);
    }
    let slow_s = start.elapsed().as_secs_f64() / reps as f64;
    let start = Instant::now();
    let mut fast = 0;
    for _ in 0..reps {
        let mut check = zone.checker();
        fast = tracks.iter().fold(usize::MAX, |l, p| {
            valid_steps_upto(&mut check, &layout, p, &times, l)
        });
    }
    let fast_s = start.elapsed().as_secs_f64() / reps as f64;
    let one = valid_steps(Some(&zone), &layout, &tracks[0], &times);
    println!(
        "valid_steps over 16 tracks × 27 probes × 121 steps: per-point contains {:.2} ms, \
         checker {:.3} ms ({:.0}×); valid {slow} = {fast} (track 0 alone {one})",
        1e3 * slow_s,
        1e3 * fast_s,
        slow_s / fast_s
    );
    assert_eq!(slow, fast);
}

/// A caught-up tick leaves the state as a full tick would: the forecasts after it equal, bit
/// for bit, those of a daemon that ran every tick in full (in every horizon frame), and it
/// counts toward the warm-up; only the forecast numbering differs.
#[test]
fn a_caught_up_tick_leaves_the_state_as_a_full_tick() {
    let model = crate::tick::synthetic_model(3).expect("model");
    let field = sea();
    for frame in HorizonFrame::ALL {
        let settings = TickSettings {
            seed: 3,
            ..settings(4, 8, 10, frame)
        };
        let mut full = TickState::new(&model, &settings).expect("state");
        let mut caught = TickState::new(&model, &settings).expect("state");
        let (mut a, mut b) = (Forecast::default(), Forecast::default());
        for i in 0..7 {
            let t = i as f64 * 0.5;
            let ship = on_frame(&model, t);
            let inputs = clean(t, &ship, &field);
            step(&mut full, &inputs, &model, &settings, &mut a).expect("tick");
            if (2..5).contains(&i) {
                catch_up(&mut caught, &inputs, &model, &settings).expect("catch up");
            } else {
                step(&mut caught, &inputs, &model, &settings, &mut b).expect("tick");
            }
        }
        assert_eq!(a.nowcast_mean, b.nowcast_mean, "{frame:?}");
        assert_eq!(a.nowcast_std, b.nowcast_std, "{frame:?}");
        assert_eq!(a.mean, b.mean, "{frame:?}");
        assert_eq!(a.std, b.std, "{frame:?}");
        assert_eq!(a.warmup_remaining, 3, "{frame:?}");
        assert_eq!(b.warmup_remaining, 3, "{frame:?}");
        assert_eq!((a.seq, b.seq), (6, 3), "{frame:?}");
    }
}

/// The envelope model's speed input, live: tick by tick on a voyage whose speed changes, the
/// daemon's condition equals what training computes from the same track
/// ([`features::trailing_conditions`]), and the network's inputs at another speed differ in the
/// speed column alone.
#[test]
fn the_live_speed_input_is_the_trainings() {
    let model = crate::tick::synthetic_envelope_model(5, 3).expect("model");
    assert_eq!(model.meta.inputs(), 16);
    let s = settings(4, 10, 0, HorizonFrame::ClosedLoopMean);
    let field = sea();
    let mut state = TickState::new(&model, &s).expect("state");
    let times: Vec<f64> = (0..160).map(|i| 0.5 * f64::from(i)).collect();
    let poses: Vec<Pose> = times
        .iter()
        .map(|&t| Pose {
            x: 6.0 * t.min(40.0) + 11.0 * (t - 40.0).max(0.0),
            y: 0.2 * t,
            yaw: 0.01,
        })
        .collect();
    // The ship's log reads 5.9 m/s: what stands in at the first tick, before a mean motion.
    let log = [5.9, 0.0, 0.0, 0.0, 0.0, 0.0];
    let want =
        features::trailing_conditions(&model.meta.conditions, &times, &poses, &[log[0]; 160]);
    assert_eq!(want[0], 5.9);
    let mut out = Forecast::default();
    for (i, (&t, &pose)) in times.iter().zip(&poses).enumerate() {
        let ship = ShipSample {
            t,
            pose,
            y: Some(log),
        };
        step(&mut state, &clean(t, &ship, &field), &model, &s, &mut out).expect("tick");
        let live = live_conditions(&model, &live_frame(&model, &state.track, &ship, t), &ship);
        assert!(
            (live[0] - want[i]).abs() < 1e-9,
            "tick {i}: {live:?} vs {}",
            want[i]
        );
    }
    assert!((want[159] - 11.0).abs() < 0.05, "{}", want[159]);
    // The same tick at another speed: the same probes, another speed column.
    let (t, pose) = (80.0, poses[159]);
    let x_fast = model_inputs(&model, &field.field, &[pose], &[t], &[11.0]).expect("x");
    let x_slow = model_inputs(&model, &field.field, &[pose], &[t], &[6.0]).expect("x");
    assert_eq!(x_fast[..15], x_slow[..15]);
    assert_ne!(x_fast[15], x_slow[15]);
}

/// The manoeuvre rule: the curvature in ship lengths is the same turn at any speed; turning
/// above `enter`, back below `leave` only; nothing changes before the window is full or
/// without a measured mean motion.
#[test]
fn the_manoeuvre_rule_has_hysteresis_and_waits_for_a_full_window() {
    let rule = Manoeuvre {
        enter: 0.25,
        leave: 0.15,
        length_m: 142.0,
    };
    let frame = |u: f64, r: f64, measured: bool| LiveFrame {
        pose: Pose::default(),
        motion: Motion { u, v: 0.0, r },
        mean_yaw: 0.0,
        phase: 0.0,
        measured,
    };
    // A 500 m turning radius: L/R = 0.284 at 10 m/s and at 3 m/s.
    for u in [10.0, 3.0] {
        let turn = frame(u, u / 500.0, true);
        assert!((rule.curvature(&turn.motion) - 0.284).abs() < 1e-12);
        assert!(rule.turning(false, &turn, true));
        assert!(!rule.turning(false, &turn, false), "window not full");
    }
    assert!(
        !rule.turning(false, &frame(10.0, 0.02, false), true),
        "unmeasured"
    );
    let between = frame(10.0, 0.2 * 10.0 / 142.0, true);
    assert!(rule.turning(true, &between, true) && !rule.turning(false, &between, true));
    assert!(!rule.turning(true, &frame(10.0, 0.1 * 10.0 / 142.0, true), true));
    assert_eq!(
        rule.curvature(&frame(0.0, 0.0, true).motion),
        0.0,
        "stopped, not turning"
    );
}

/// A tick that sheds work ([`TickInputs::work`]) forecasts ahead exactly what a daemon with
/// only those members and that horizon would, from an ensemble that kept stepping every
/// member (so the full work, given back, is the unshed forecast bit for bit), and says so.
#[test]
fn a_shed_tick_forecasts_what_its_members_alone_would_and_is_flagged() {
    let model = crate::tick::synthetic_model(3).expect("model");
    let field = sea();
    for frame in HorizonFrame::ALL {
        let (all, few) = (settings(6, 20, 0, frame), settings(3, 10, 0, frame));
        let mut whole = TickState::new(&model, &all).expect("state");
        let mut alone = TickState::new(&model, &few).expect("state");
        let mut unshed = whole.clone();
        let (mut a, mut b, mut c) = (
            Forecast::default(),
            Forecast::default(),
            Forecast::default(),
        );
        for i in 0..6 {
            let t = i as f64 * 0.5;
            let ship = on_frame(&model, t);
            let mut inputs = clean(t, &ship, &field);
            // Shed on the odd ticks; the full work on the even ones is the unshed forecast.
            let shed = i % 2 == 1;
            inputs.work = Some(if shed {
                Work {
                    members: 3,
                    horizon: 10,
                }
            } else {
                Work {
                    members: 6,
                    horizon: 20,
                }
            });
            step(&mut whole, &inputs, &model, &all, &mut a).expect("tick");
            step(&mut unshed, &clean(t, &ship, &field), &model, &all, &mut c).expect("tick");
            step(&mut alone, &clean(t, &ship, &field), &model, &few, &mut b).expect("tick");
            assert_eq!(
                a.quality & quality::LOAD_SHED != 0,
                shed,
                "{frame:?} tick {i}"
            );
            if shed {
                assert_eq!((a.members, a.horizon), (3, 10));
                assert_eq!(
                    (a.mean, a.std),
                    (b.mean, b.std),
                    "{frame:?} tick {i}: as 3 members alone"
                );
                // The nowcast stays every member's.
                assert_eq!(a.nowcast_mean, c.nowcast_mean);
            } else {
                assert_eq!(
                    (a.mean, a.std, a.members),
                    (c.mean, c.std, c.members),
                    "{frame:?} tick {i}"
                );
            }
        }
        assert_eq!(
            whole, unshed,
            "{frame:?}: the live ensemble is untouched by shedding"
        );
    }
}

#[test]
fn a_model_without_a_fitting_calibration_says_why_every_forecast_is_flagged() {
    let mut model = crate::tick::synthetic_model(3).expect("model");
    let s = settings(4, 8, 0, HorizonFrame::MeanMotion);
    model.meta.calibration = None;
    let standing = standing_flags(&model, &s);
    assert_eq!(standing.len(), 1);
    assert_eq!(standing[0].0, quality::UNCALIBRATED_SIGMA);
    assert!(
        standing[0].1.contains("shipcast calibrate"),
        "{}",
        standing[0].1
    );
    // A calibration fitted for this frame and these masks: nothing standing.
    model.meta.calibration = Some(shipcast_core::model::dir::Calibration {
        method: "conformal_q95".into(),
        voyages_hash: String::new(),
        voyages: 1,
        forecasts: 1,
        members: 4,
        dt: 0.5,
        frame: HorizonFrame::MeanMotion.as_str().into(),
        masks: RolloutMasks::Held.as_str().into(),
        warmup_s: 0.0,
        scale: vec![vec![1.0; 9]; 6],
        info: serde_json::Value::Null,
    });
    assert!(standing_flags(&model, &s).is_empty());
    // Fitted with other masks: applied, but flagged, and the reason names both.
    let per_step = TickSettings {
        rollout_masks: RolloutMasks::PerStep,
        ..s
    };
    let standing = standing_flags(&model, &per_step);
    assert_eq!(standing.len(), 1);
    assert!(
        standing[0].1.contains("rollout masks held") && standing[0].1.contains("per_step"),
        "{}",
        standing[0].1
    );
}
