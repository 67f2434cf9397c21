//! The frame: poses, tracks, the estimated frame and the live frame from the ship's recent track.

use super::*;
use std::f64::consts::{FRAC_PI_2, PI};

fn line(dt: f64, n: usize, x0: f64, vx: f64, vy: f64, r: f64) -> Track {
    Track::new(
        dt,
        (0..n)
            .map(|i| {
                let t = i as f64 * dt;
                Pose {
                    x: x0 + vx * t,
                    y: vy * t,
                    yaw: r * t,
                }
            })
            .collect(),
    )
    .unwrap()
}

fn close(a: Pose, b: Pose, tol: f64) -> bool {
    (a.x - b.x).abs() <= tol && (a.y - b.y).abs() <= tol && (a.yaw - b.yaw).abs() <= tol
}

#[test]
fn validation_names_the_problem() {
    assert_eq!(
        Track::new(0.0, vec![Pose::default()]),
        Err(FrameError::BadDt { dt: 0.0 })
    );
    assert_eq!(Track::new(0.5, vec![]), Err(FrameError::Empty));
    let bad = Track::new(
        0.5,
        vec![
            Pose::default(),
            Pose {
                x: 0.0,
                y: f64::NAN,
                yaw: 0.0,
            },
        ],
    )
    .unwrap_err();
    assert!(
        matches!(
            bad,
            FrameError::NonFinite {
                index: 1,
                field: "y",
                ..
            }
        ),
        "{bad}"
    );
    assert!(bad.to_string().contains("pose 1 (t = 0.5 s): y"), "{bad}");
}

#[test]
fn pose_at_interpolates_and_extrapolates_linearly() {
    // Straight line at 10 m/s turning at 0.01 rad/s: linear in t, so interpolation and
    // extrapolation are both exact (to rounding).
    let tr = line(0.5, 5, 3.0, 10.0, -1.0, 0.01);
    for t in [0.0, 0.25, 1.0, 1.3, 2.0, -1.0, 2.75, 10.0] {
        let want = Pose {
            x: 3.0 + 10.0 * t,
            y: -t,
            yaw: 0.01 * t,
        };
        assert!(close(tr.pose_at(t), want, 1e-12), "t = {t}");
    }
    assert_eq!(tr.pose_at(1.0), tr.poses[2]);
    assert_eq!(tr.len(), 5);
    assert_eq!(tr.duration(), 2.0);
    assert!(tr.pose_at(f64::NAN).x.is_nan());
    let one = Track::new(
        1.0,
        vec![Pose {
            x: 1.0,
            y: 2.0,
            yaw: 3.0,
        }],
    )
    .unwrap();
    assert_eq!(one.pose_at(7.0), one.poses[0]);
}

#[test]
fn mean_of_identical_tracks_is_that_track() {
    let tr = line(0.5, 7, 1.0, 10.0, 0.3, -0.02);
    let mean = Track::mean_of(&[tr.clone(), tr.clone(), tr.clone()]).unwrap();
    assert_eq!(mean.dt, tr.dt);
    for (a, b) in mean.poses.iter().zip(&tr.poses) {
        assert!(close(*a, *b, 1e-12));
    }
}

#[test]
fn mean_of_two_known_tracks() {
    // (x0 + 10 t, 1 t, 0.02 t) and (x0' + 12 t, −1 t, 0): mean (.., 11 t, 0, 0.01 t).
    let a = line(0.5, 4, 0.0, 10.0, 1.0, 0.02);
    let b = line(0.5, 4, 2.0, 12.0, -1.0, 0.0);
    let m = Track::mean_of(&[a, b]).unwrap();
    for (i, p) in m.poses.iter().enumerate() {
        let t = i as f64 * 0.5;
        let want = Pose {
            x: 1.0 + 11.0 * t,
            y: 0.0,
            yaw: 0.01 * t,
        };
        assert!(close(*p, want, 1e-12), "step {i}: {p:?}");
    }
}

#[test]
fn mean_of_rejects_mismatches() {
    let a = line(0.5, 4, 0.0, 1.0, 0.0, 0.0);
    assert_eq!(Track::mean_of(&[]), Err(FrameError::NoTracks));
    let e = Track::mean_of(&[a.clone(), line(0.5, 5, 0.0, 1.0, 0.0, 0.0)]).unwrap_err();
    assert_eq!(
        e,
        FrameError::LengthMismatch {
            index: 1,
            len: 5,
            expected: 4
        }
    );
    let e = Track::mean_of(&[a.clone(), line(0.25, 4, 0.0, 1.0, 0.0, 0.0)]).unwrap_err();
    assert!(matches!(e, FrameError::DtMismatch { index: 1, .. }));
    let e = Track::mean_of(&[
        a,
        Track {
            dt: 0.5,
            poses: vec![],
        },
    ])
    .unwrap_err();
    assert!(e.to_string().contains("track 1: track: no poses"), "{e}");
}

#[test]
fn rotation_is_orthonormal_and_turns_x_to_y() {
    for yaw in [-3.0, -0.7, 0.0, 0.4, FRAC_PI_2, PI, 12.0] {
        let r = rotation(yaw);
        // RᵀR = I, det R = 1.
        let rtr = [
            [
                r[0][0] * r[0][0] + r[1][0] * r[1][0],
                r[0][0] * r[0][1] + r[1][0] * r[1][1],
            ],
            [
                r[0][1] * r[0][0] + r[1][1] * r[1][0],
                r[0][1] * r[0][1] + r[1][1] * r[1][1],
            ],
        ];
        assert!((rtr[0][0] - 1.0).abs() < 1e-15 && (rtr[1][1] - 1.0).abs() < 1e-15);
        assert!(rtr[0][1].abs() < 1e-15 && rtr[1][0].abs() < 1e-15);
        assert!((r[0][0] * r[1][1] - r[0][1] * r[1][0] - 1.0).abs() < 1e-15);
    }
    let r = rotation(FRAC_PI_2);
    let v = [r[0][0], r[1][0]]; // R · (1, 0)
    assert!(v[0].abs() < 1e-15 && (v[1] - 1.0).abs() < 1e-15);
    // A probe 10 m forward of a ship at (5, 5) heading +y (90°) is at (5, 15).
    let (x, y) = to_earth(
        Pose {
            x: 5.0,
            y: 5.0,
            yaw: FRAC_PI_2,
        },
        10.0,
        0.0,
    );
    assert!((x - 5.0).abs() < 1e-12 && (y - 15.0).abs() < 1e-12);
    // 2 m to port of it: (3, 15).
    let (x, y) = to_earth(
        Pose {
            x: 5.0,
            y: 5.0,
            yaw: FRAC_PI_2,
        },
        10.0,
        2.0,
    );
    assert!((x - 3.0).abs() < 1e-12 && (y - 15.0).abs() < 1e-12);
}

#[test]
fn anchored_at_zero_horizon_is_the_live_pose() {
    let e = line(0.5, 20, 0.0, 10.0, 0.5, 0.03);
    let live = Pose {
        x: -4.0,
        y: 17.0,
        yaw: 0.7,
    };
    for t in [0.0, 1.5, 9.5] {
        assert_eq!(anchored(&e, live, t, 0.0), live);
    }
}

#[test]
fn anchored_on_the_estimated_frame_reproduces_it() {
    // A mean circle: radius 300 m at 0.05 rad/s.
    let (rad, r) = (300.0, 0.05);
    let e = Track::new(
        0.5,
        (0..200)
            .map(|i| {
                let t = i as f64 * 0.5;
                Pose {
                    x: rad * (r * t).sin(),
                    y: rad * (1.0 - (r * t).cos()),
                    yaw: r * t,
                }
            })
            .collect(),
    )
    .unwrap();
    for (t_now, tau) in [(0.0, 10.0), (20.0, 30.0), (50.5, 0.5), (90.0, 9.5)] {
        let got = anchored(&e, e.pose_at(t_now), t_now, tau);
        assert!(
            close(got, e.pose_at(t_now + tau), 1e-9),
            "{t_now} {tau}: {got:?}"
        );
    }
}

#[test]
fn anchored_turns_the_mean_motion_into_the_live_heading() {
    // Mean motion: 10 m/s along earth x, no turn. A live ship heading +y (90°) at (1, 2):
    // after 3 s it has moved 30 m along +y, heading unchanged.
    let e = line(0.5, 20, 0.0, 10.0, 0.0, 0.0);
    let live = Pose {
        x: 1.0,
        y: 2.0,
        yaw: FRAC_PI_2,
    };
    let p = anchored(&e, live, 2.0, 3.0);
    assert!(
        close(
            p,
            Pose {
                x: 1.0,
                y: 32.0,
                yaw: FRAC_PI_2
            },
            1e-9
        ),
        "{p:?}"
    );
    let mut path = Vec::new();
    anchored_path(&e, live, 2.0, 0.5, 4, &mut path);
    assert_eq!(path.len(), 4);
    assert_eq!(path[0], live);
    assert!(close(
        path[3],
        Pose {
            x: 1.0,
            y: 17.0,
            yaw: FRAC_PI_2
        },
        1e-9
    ));
}

#[test]
fn offline_tracks_per_mode() {
    let e = line(0.5, 3, 0.0, 1.0, 0.0, 0.0);
    let own = line(0.5, 3, 5.0, 1.0, 0.0, 0.0);
    assert_eq!(FrameMode::Estimated.offline_track(&e, &own), &e);
    assert_eq!(FrameMode::Actual.offline_track(&e, &own), &own);
    assert_eq!(FrameMode::Anchored.offline_track(&e, &own), &own);
    assert_eq!(
        serde_json::to_string(&FrameMode::Anchored).unwrap(),
        format!("\"{}\"", FrameMode::Anchored.as_str())
    );
}

fn circle(rad: f64, r: f64, dt: f64, n: usize, t0: f64) -> Vec<(f64, Pose)> {
    (0..n)
        .map(|i| {
            let t = t0 + i as f64 * dt;
            (
                t,
                Pose {
                    x: rad * (r * t).sin(),
                    y: rad * (1.0 - (r * t).cos()),
                    yaw: r * t,
                },
            )
        })
        .collect()
}

#[test]
fn advance_follows_a_circle_and_chord_motion_inverts_it() {
    // Radius 300 m at 0.05 rad/s: surge 15 m/s, no sway. From any pose on the circle,
    // advancing by τ lands on the circle τ later.
    let m = Motion {
        u: 15.0,
        v: 0.0,
        r: 0.05,
    };
    let c = circle(300.0, 0.05, 0.5, 200, 0.0);
    for (i, j) in [(0, 1), (3, 40), (10, 199)] {
        let tau = c[j].0 - c[i].0;
        assert!(close(advance(c[i].1, m, tau), c[j].1, 1e-9), "{i} {j}");
        let back = chord_motion(c[i].1, c[j].1, tau);
        assert!((back.u - 15.0).abs() < 1e-9 && back.v.abs() < 1e-9);
        assert!((back.r - 0.05).abs() < 1e-12);
    }
    // Straight with sway: heading +y, 10 m/s surge and 1 m/s to port move (−1, 10) per s.
    let p = advance(
        Pose {
            x: 0.0,
            y: 0.0,
            yaw: FRAC_PI_2,
        },
        Motion {
            u: 10.0,
            v: 1.0,
            r: 0.0,
        },
        2.0,
    );
    assert!(
        close(
            p,
            Pose {
                x: -2.0,
                y: 20.0,
                yaw: FRAC_PI_2
            },
            1e-12
        ),
        "{p:?}"
    );
}

#[test]
fn mean_motion_averages_the_yaw_oscillation_out() {
    // 10 m/s along x with yaw oscillating ±2° at 10 s period about 0 over exactly three
    // periods: the fitted yaw rate is nearly 0, the surge nearly 10 m/s; the mean heading
    // is nearly 0 whatever the phase of the oscillation at the end.
    let w: Vec<(f64, Pose)> = (0..=60)
        .map(|i| {
            let t = 0.5 * i as f64;
            (
                t,
                Pose {
                    x: 10.0 * t,
                    y: 0.0,
                    yaw: 2f64.to_radians() * (2.0 * PI * t / 10.0).sin(),
                },
            )
        })
        .collect();
    let (m, yaw) = mean_motion(&w).unwrap();
    assert!(m.r.abs() < 2e-3, "{m:?}");
    assert!((m.u - 10.0).abs() < 0.05 && m.v.abs() < 0.2, "{m:?}");
    assert!(yaw.abs() < 0.03, "{yaw}");
    // On an exact circle it is the circle's motion.
    let (m, yaw) = mean_motion(&circle(300.0, 0.05, 0.5, 61, 17.0)).unwrap();
    assert!((m.u - 15.0).abs() < 1e-9 && m.v.abs() < 1e-9 && (m.r - 0.05).abs() < 1e-12);
    assert!((yaw - 0.05 * 47.0).abs() < 1e-9);
    assert!(mean_motion(&w[..1]).is_none());
}

#[test]
fn the_profile_finds_the_phase_of_a_turn_and_holds_its_end() {
    // A turn whose rate builds up linearly from 0 to 0.04 rad/s over 40 s, then holds, at a
    // constant 8 m/s: the phase of a ship turning at 0.02 rad/s is ≈ 20 s into the turn.
    let dt = 0.5;
    let mut p = Pose::default();
    let rate = |t: f64| 0.04 * (t / 40.0).min(1.0);
    let mut poses = vec![p];
    for i in 0..400 {
        let t = (i as f64 + 0.5) * dt;
        p = advance(
            p,
            Motion {
                u: 8.0,
                v: 0.0,
                r: rate(t),
            },
            dt,
        );
        poses.push(p);
    }
    let track = Track::new(dt, poses).unwrap();
    let prof = MotionProfile::of(&track, 5.0);
    let ph = prof.phase(Motion {
        u: 8.0,
        v: 0.0,
        r: 0.02,
    });
    assert!((ph - 20.0).abs() < 1.5, "{ph}");
    assert!((prof.at(150.0).r - 0.04).abs() < 1e-6);
    // Beyond the end the last motion holds (a circle, not a line).
    assert_eq!(prof.at(1e4), *prof.motion.last().unwrap());
    // The mean-motion path from a live ship 20 s into the turn (its own heading 1.0 rad)
    // turns at the growing rate: after 20 s its yaw has grown by ≈ ∫ r = 0.6 rad.
    let live = Pose {
        x: 5.0,
        y: 7.0,
        yaw: 1.0,
    };
    let mut out = Vec::new();
    mean_motion_path(
        &prof,
        ph,
        live,
        1.0,
        Motion {
            u: 8.0,
            v: 0.0,
            r: 0.02,
        },
        dt,
        41,
        &mut out,
    );
    assert_eq!(out.len(), 41);
    assert_eq!(out[0], live);
    assert!((out[40].yaw - 1.6).abs() < 0.03, "{}", out[40].yaw);
}

#[test]
fn nearest_time_projects_onto_the_mean_track() {
    let e = line(0.5, 20, 0.0, 10.0, 0.0, 0.0);
    assert!((nearest_time(&e, 23.0, 4.0) - 2.3).abs() < 1e-12);
    assert_eq!(nearest_time(&e, -50.0, 0.0), 0.0);
    assert!((nearest_time(&e, 1e3, 0.0) - 9.5).abs() < 1e-12);
}
