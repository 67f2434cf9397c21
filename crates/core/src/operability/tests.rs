//! The point kinematics against the simulator's own motion: a point's velocity from the
//! simulator's body velocities and rates, `R (V_b + Ω_b × r)` (exact rigid-body kinematics, no
//! differentiation), and its acceleration from that velocity on the simulator's 0.125 s grid;
//! the operability side sees only what a forecast has (`u, v, heave, roll, pitch, yaw` every
//! 0.5 s) and must agree within 1 % of each quantity's RMS.

use super::*;
use crate::features::Outputs;
use crate::frame::{body_to_earth, rotate as mul};
use crate::vessel::scenario::Scenario;
use crate::vessel::sim::Sample;

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The point's earth velocity from the simulator's state.
fn point_velocity(s: &Sample, r: [f64; 3]) -> [f64; 3] {
    let m = body_to_earth(s.roll, s.pitch, s.yaw);
    let w = cross([s.p, s.q, s.r], r);
    mul(&m, [s.u + w[0], s.v + w[1], s.w + w[2]])
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// RMS of the difference over RMS of the truth.
fn rel(a: &[f64], truth: &[f64]) -> f64 {
    let d: Vec<f64> = a.iter().zip(truth).map(|(x, y)| x - y).collect();
    rms(&d) / rms(truth)
}

struct Case {
    fine: Vec<Sample>,
    /// Every 4th fine sample: the 0.5 s grid.
    coarse: Vec<Sample>,
}

fn simulate(name: &str, duration: f64) -> Case {
    let sc = Scenario::builtin(name).unwrap();
    let field = sc.field(11, 0).unwrap();
    let mut spec = sc.spec(field);
    spec.duration = duration;
    spec.output_dt = spec.step; // 0.125 s
    let run = sc.simulator.run(&spec).unwrap();
    let k = (0.5 / spec.step).round() as usize;
    let coarse = run.samples.iter().step_by(k).copied().collect();
    Case {
        fine: run.samples,
        coarse,
    }
}

/// What a forecast has of a ship state.
fn rows(samples: &[Sample], outputs: Outputs) -> Vec<[f64; 6]> {
    samples
        .iter()
        .map(|s| {
            let last = match outputs {
                Outputs::CourseKeeping => s.yaw,
                Outputs::Turning => s.r,
            };
            [s.u, s.v, s.z, s.roll, s.pitch, last]
        })
        .collect()
}

/// (velocity, vertical acceleration, lateral acceleration) relative errors at `r`, inside
/// (away from the series' ends by the fit's half window) and at the ends.
fn errors(case: &Case, outputs: Outputs, r: [f64; 3], from: usize) -> ([f64; 3], [f64; 3]) {
    let diff = Differentiator::for_window(4.0, 0.5).unwrap();
    let mut motion = PointMotion::default();
    point_motion(
        &rows(&case.coarse, outputs),
        outputs,
        r,
        &diff,
        &mut Default::default(),
        &mut motion,
    );
    // Truth on the fine grid: velocity exact, acceleration by central differences (0.125 s:
    // second-order error (ω dt)²/6 ≈ 0.1 % at 0.6 rad/s), the specific force across the deck.
    let dtf = case.fine[1].t - case.fine[0].t;
    let vel: Vec<[f64; 3]> = case.fine.iter().map(|s| point_velocity(s, r)).collect();
    let n = case.coarse.len();
    let (mut tv, mut tva, mut tla) = (vec![], vec![], vec![]);
    for i in 0..n {
        let j = (4 * i).clamp(1, case.fine.len() - 2);
        let s = &case.fine[j];
        let a: Vec<f64> = (0..3)
            .map(|c| (vel[j + 1][c] - vel[j - 1][c]) / (2.0 * dtf))
            .collect();
        let m = body_to_earth(s.roll, s.pitch, s.yaw);
        let f = [a[0], a[1], a[2] + G];
        tv.push(vel[j][2]);
        tva.push(a[2] / G);
        tla.push((m[0][1] * f[0] + m[1][1] * f[1] + m[2][1] * f[2]) / G);
    }
    let h = diff.half();
    let part = |v: &[f64], inside: bool| -> Vec<f64> {
        if inside {
            v[(h + 1).max(from)..n - h - 1].to_vec()
        } else {
            v[1..h].iter().chain(&v[n - h..n - 1]).copied().collect()
        }
    };
    let e = |inside: bool| {
        [
            rel(&part(&motion.vertical_velocity, inside), &part(&tv, inside)),
            rel(
                &part(&motion.vertical_acceleration, inside),
                &part(&tva, inside),
            ),
            rel(
                &part(&motion.lateral_acceleration, inside),
                &part(&tla, inside),
            ),
        ]
    };
    (e(true), e(false))
}

#[test]
fn point_motions_equal_the_simulator_s_rigid_body_motion_within_one_percent() {
    let case = simulate("course-keeping", 120.0);
    // Displacement: exact by construction; check the fine truth's height of the point too.
    for (name, r) in OperabilityConfig::defaults().points {
        let (inside, ends) = errors(&case, Outputs::CourseKeeping, r, 0);
        eprintln!(
            "{name}: inside vel {:.4} vacc {:.4} lacc {:.4}; ends {:.4} {:.4} {:.4}",
            inside[0], inside[1], inside[2], ends[0], ends[1], ends[2]
        );
        for (q, e) in [
            "vertical velocity",
            "vertical acceleration",
            "lateral acceleration",
        ]
        .iter()
        .zip(inside)
        {
            assert!(e < 0.01, "{name}: {q} off by {:.2} % of its RMS", 100.0 * e);
        }
    }
}

#[test]
fn a_turning_model_s_yaw_rate_gives_the_same_point_motion() {
    let case = simulate("turning-circle", 100.0);
    let r = OperabilityConfig::defaults().points["helideck"];
    for from in [0, 20, 40, 80] {
        let (inside, _) = errors(&case, Outputs::Turning, r, from);
        eprintln!("turning helideck from sample {from}: inside {inside:?}");
    }
    let (inside, _) = errors(&case, Outputs::Turning, r, 0);
    for e in inside {
        assert!(e < 0.01, "{:.2} %", 100.0 * e);
    }
}
