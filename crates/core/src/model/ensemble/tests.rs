//! The MC-dropout ensemble: stepping, rollouts (open and closed loop) against the reference path.

use super::*;
use rand::Rng;

/// [`run`] on [`step_reference`].
fn run_reference(st: &mut EnsembleState, w: &Prepared, x: &[f32], steps: usize) -> Prediction {
    let (i, o) = (w.spec.input, w.spec.outputs);
    let mut mean = vec![0f32; steps * o];
    let mut std = vec![0f32; steps * o];
    for t in 0..steps {
        let y = step_reference(st, w, &x[t * i..(t + 1) * i]).unwrap();
        summarise(
            &y,
            st.members,
            &mut mean[t * o..(t + 1) * o],
            &mut std[t * o..(t + 1) * o],
        );
    }
    Prediction {
        steps,
        outputs: o,
        mean,
        std,
    }
}

#[test]
fn rollout_equals_stepping_a_copy() {
    let spec = Spec {
        input: 5,
        hidden: 24,
        layers: 3,
        dropout: 0.25,
        outputs: 6,
    };
    let w = Prepared::new(&Weights::init(&spec, 4).unwrap());
    let mut r = member_rng(9, 0);
    let x: Vec<f32> = (0..40 * 5).map(|_| r.random_range(-1.0..1.0)).collect();
    for mode in [Mode::MonteCarlo, Mode::Deterministic] {
        let mut live = EnsembleState::new(&spec, 7, 3, mode).unwrap();
        run(&mut live, &w, &x[..10 * 5], 10).unwrap();
        let before = live.clone();
        let fast = rollout(&live, &w, &x[10 * 5..], 30).unwrap();
        assert_eq!(live, before, "rollout must not touch the live state");
        let slow = run_reference(&mut live.clone(), &w, &x[10 * 5..], 30);
        for (a, b) in fast
            .mean
            .iter()
            .zip(&slow.mean)
            .chain(fast.std.iter().zip(&slow.std))
        {
            assert!(
                (a - b).abs() <= 1e-5 * (1.0 + b.abs()),
                "{a} vs {b} ({mode:?})"
            );
        }
    }
}

fn close(a: &[f32], b: &[f32], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= 1e-5 * (1.0 + y.abs()),
            "{what}[{i}]: {x} vs {y}"
        );
    }
}

#[test]
fn closed_rollout_with_precomputed_inputs_equals_rollout_and_run() {
    let spec = Spec {
        input: 5,
        hidden: 24,
        layers: 3,
        dropout: 0.25,
        outputs: 6,
    };
    let w = Prepared::new(&Weights::init(&spec, 4).unwrap());
    let mut r = member_rng(9, 0);
    let x: Vec<f32> = (0..40 * 5).map(|_| r.random_range(-1.0..1.0)).collect();
    let (n, steps) = (7, 30);
    for mode in [Mode::MonteCarlo, Mode::Deterministic] {
        let mut live = EnsembleState::new(&spec, n, 3, mode).unwrap();
        run(&mut live, &w, &x[..10 * 5], 10).unwrap();
        let before = live.clone();
        let ahead = &x[10 * 5..];
        // Reference: stepping a clone, every member's outputs.
        let mut copy = live.clone();
        let mut ref_y = Vec::new();
        for t in 0..steps {
            ref_y.extend(step_reference(&mut copy, &w, &ahead[t * 5..(t + 1) * 5]).unwrap());
        }
        let slow = run_reference(&mut live.clone(), &w, ahead, steps);
        let fast = rollout(&live, &w, ahead, steps).unwrap();
        for per_member in [false, true] {
            let mut calls = Vec::new();
            let mut feed = |h: usize, y_prev: &[f32], xs: &mut [f32]| {
                calls.push(h);
                if h == 0 {
                    assert!(y_prev.is_empty());
                } else {
                    close(y_prev, &ref_y[(h - 1) * n * 6..h * n * 6], "y_prev");
                }
                for row in xs.chunks_mut(5) {
                    row.copy_from_slice(&ahead[h * 5..(h + 1) * 5]);
                }
                Ok(())
            };
            let got = rollout_closed(&live, &w, steps, per_member, &mut feed).unwrap();
            assert_eq!(calls, (0..steps).collect::<Vec<_>>());
            assert_eq!(live, before, "rollout_closed must not touch the live state");
            assert_eq!(got.members, n);
            close(&got.y, &ref_y, "members' outputs");
            let reference = if per_member { &slow } else { &fast };
            close(&got.summary.mean, &reference.mean, "mean");
            close(&got.summary.std, &reference.std, "std");
            close(&got.summary.mean, &slow.mean, "mean vs run");
        }
    }
}

#[test]
fn closed_rollout_stops_on_a_feed_error() {
    let spec = Spec {
        input: 3,
        hidden: 8,
        layers: 2,
        dropout: 0.1,
        outputs: 6,
    };
    let w = Prepared::new(&Weights::init(&spec, 1).unwrap());
    let live = EnsembleState::new(&spec, 2, 0, Mode::MonteCarlo).unwrap();
    let mut feed = |h: usize, _: &[f32], xs: &mut [f32]| {
        xs.fill(0.5);
        if h == 3 {
            Err(ModelError::Input("probe 4 left the zone".into()))
        } else {
            Ok(())
        }
    };
    let e = rollout_closed(&live, &w, 10, true, &mut feed).unwrap_err();
    assert!(e.to_string().contains("zone"), "{e}");
}

/// The fused kernel against the reference path at production size (3×250, 27 probes):
/// `step` on the live state, `rollout` and `rollout_closed` (shared and per member).
#[test]
fn fused_paths_equal_the_reference_at_production_size() {
    let spec = Spec::paper(27);
    let w = Prepared::new(&Weights::init(&spec, 11).unwrap());
    let mut r = member_rng(5, 0);
    let (n, warm, steps, i) = (13, 4, 6, spec.input);
    let x: Vec<f32> = (0..(warm + steps) * i)
        .map(|_| r.random_range(-2.0..2.0))
        .collect();
    for split in [Split::None, Split::Units, Split::Rows] {
        let mut w = w.clone();
        w.split = split;
        let mut fast = EnsembleState::new(&spec, n, 8, Mode::MonteCarlo).unwrap();
        let mut slow = fast.clone();
        for t in 0..warm {
            let a = step(&mut fast, &w, &x[t * i..(t + 1) * i]).unwrap();
            let b = step_reference(&mut slow, &w, &x[t * i..(t + 1) * i]).unwrap();
            close(&a, &b, "step outputs");
        }
        for k in 0..spec.layers {
            close(&fast.h[k], &slow.h[k], "h");
            close(&fast.c[k], &slow.c[k], "c");
        }
        assert_eq!(fast.rngs, slow.rngs, "the same draws");
        let ahead = &x[warm * i..];
        let mut copy = slow.clone();
        let mut ref_y = Vec::new();
        for t in 0..steps {
            ref_y.extend(step_reference(&mut copy, &w, &ahead[t * i..(t + 1) * i]).unwrap());
        }
        let reference = run_reference(&mut slow.clone(), &w, ahead, steps);
        let open = rollout(&fast, &w, ahead, steps).unwrap();
        close(&open.mean, &reference.mean, "rollout mean");
        close(&open.std, &reference.std, "rollout std");
        for per_member in [false, true] {
            let mut feed = |h: usize, _: &[f32], xs: &mut [f32]| {
                for row in xs.chunks_mut(i) {
                    row.copy_from_slice(&ahead[h * i..(h + 1) * i]);
                }
                Ok(())
            };
            let got = rollout_closed(&fast, &w, steps, per_member, &mut feed).unwrap();
            close(&got.y, &ref_y, "closed members' outputs");
            close(&got.summary.std, &reference.std, "closed std");
        }
    }
}

/// Held masks: the first step equals the per-step rollout's first step (same masks drawn), a
/// member's trajectory under a constant input settles instead of jittering, and the live
/// state is untouched.
#[test]
fn held_masks_keep_each_member_one_network_over_the_rollout() {
    let spec = Spec {
        input: 5,
        hidden: 24,
        layers: 3,
        dropout: 0.25,
        outputs: 6,
    };
    let w = Prepared::new(&Weights::init(&spec, 4).unwrap());
    let mut live = EnsembleState::new(&spec, 8, 3, Mode::MonteCarlo).unwrap();
    let x = vec![0.3f32; 5];
    run(&mut live, &w, &x.repeat(10), 10).unwrap();
    let steps = 60;
    let mut feed = |_: usize, _: &[f32], xs: &mut [f32]| {
        xs.copy_from_slice(&x);
        Ok(())
    };
    let per_step = rollout_closed(&live, &w, steps, false, &mut feed).unwrap();
    let mut held_state = live.clone();
    held_state.rollout_masks = RolloutMasks::Held;
    let before = held_state.clone();
    let held = rollout_closed(&held_state, &w, steps, false, &mut feed).unwrap();
    assert_eq!(held_state, before, "rollout must not touch the live state");
    let (n, o) = (8, 6);
    assert_eq!(
        per_step.y[..n * o],
        held.y[..n * o],
        "the first step's masks are shared"
    );
    // Step-to-step change of member 0's first output over the last 20 steps.
    let wiggle = |y: &[f32]| -> f32 {
        (steps - 20..steps)
            .map(|t| (y[t * n * o] - y[(t - 1) * n * o]).abs())
            .sum()
    };
    assert!(
        wiggle(&held.y) < 0.01 * wiggle(&per_step.y),
        "held {} vs per step {}",
        wiggle(&held.y),
        wiggle(&per_step.y)
    );
    // The open-loop rollout holds them too.
    let open = rollout(&held_state, &w, &x.repeat(steps), steps).unwrap();
    for (a, b) in open.mean.iter().zip(&held.summary.mean) {
        assert!((a - b).abs() <= 1e-5 * (1.0 + b.abs()), "{a} vs {b}");
    }
    assert_eq!(RolloutMasks::parse("held"), Ok(RolloutMasks::Held));
    assert!(
        RolloutMasks::parse("fixed")
            .unwrap_err()
            .contains("per_step")
    );
}

/// A rollout of the first `m` members ([`EnsembleState::first`], the daemon shedding work)
/// forecasts exactly those members' part of the whole ensemble's rollout, and the first of
/// all is the whole.
#[test]
fn the_first_members_roll_out_as_they_do_in_the_whole_ensemble() {
    let spec = Spec {
        input: 5,
        hidden: 16,
        layers: 3,
        dropout: 0.2,
        outputs: 6,
    };
    let w = Prepared::new(&Weights::init(&spec, 4).unwrap());
    let mut r = member_rng(5, 0);
    let x: Vec<f32> = (0..30 * 5).map(|_| r.random_range(-1.0..1.0)).collect();
    let (n, steps, o) = (8, 20, 6);
    let mut live = EnsembleState::new(&spec, n, 3, Mode::MonteCarlo).unwrap();
    run(&mut live, &w, &x[..10 * 5], 10).unwrap();
    let ahead = &x[10 * 5..];
    let mut feed = |h: usize, _: &[f32], xs: &mut [f32]| {
        for row in xs.chunks_mut(5) {
            row.copy_from_slice(&ahead[h * 5..(h + 1) * 5]);
        }
        Ok(())
    };
    let whole = rollout_closed(&live, &w, steps, true, &mut feed).unwrap();
    for m in [1, 3, 8, 100] {
        let sub = live.first(m);
        let m = m.min(n);
        assert_eq!(sub.members, m);
        let got = rollout_closed(&sub, &w, steps, true, &mut feed).unwrap();
        for t in 0..steps {
            assert_eq!(
                &got.y[t * m * o..(t + 1) * m * o],
                &whole.y[t * n * o..t * n * o + m * o],
                "{m} members, step {t}"
            );
        }
        let open = rollout(&sub, &w, ahead, steps).unwrap();
        close(
            &open.mean,
            &got.summary.mean,
            "open rollout of the first members",
        );
    }
    assert_eq!(live.first(n), live);
}
