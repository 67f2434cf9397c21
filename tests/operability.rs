//! The operability layer on the bundled model's real ensemble; its step allocates nothing once
//! warm; and `/operability` end to end: a voyage replayed through a real `serve`, the answers to
//! every tick received live by the Python iceoryx2 client and recorded, read back by the
//! independent Python `mcap` reader. The end-to-end test needs the Python readers:
//! `scripts/test --test operability` sets them up in `.venv/`.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::process::Command;
use std::time::Duration;

use shipcast::features::Outputs;
use shipcast::model::dir;
use shipcast::model::ensemble::{self, EnsembleState, Mode, Prepared, RolloutMasks};
use shipcast::operability::{Differentiator, PointMotion, point_motion};
use shipcast::train::dataset::load_voyage;
use shipcast::workflow::model_dataset;
use std::path::Path;

mod common;
use common::*;

/// Counts this thread's allocations (the tests run on threads of their own).
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: every call forwards to the system allocator with the caller's arguments; the count
// is a thread-local cell.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: the caller's GlobalAlloc contract, forwarded unchanged.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's GlobalAlloc contract, forwarded unchanged.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: the caller's GlobalAlloc contract, forwarded unchanged.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// How much of a member's point motion is its own step-to-step dropout noise: the members of
/// the bundled course-keeping model run over a replayed voyage with the voyage's own inputs;
/// per point quantity, the RMS of (member − ensemble mean) against the RMS of the mean.
#[test]
#[ignore = "a measurement: cargo test --release --test operability member_jitter -- --ignored --nocapture"]
fn member_jitter_in_point_motions() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let files = dir::load(&root.join("config/models/course-keeping")).unwrap();
    let v = load_voyage(root.join("replay/course-keeping-0000.mcap")).unwrap();
    let (_, std) = model_dataset(&files, &[v]).unwrap();
    let prepared = Prepared::new(&files.weights);
    let spec = prepared.spec;
    let n = 16;
    let masks = match std::env::var("SHIPCAST_ROLLOUT_MASKS").as_deref() {
        Ok("per_step") => RolloutMasks::PerStep,
        _ => RolloutMasks::Held,
    };
    eprintln!("rollout masks {masks:?} (SHIPCAST_ROLLOUT_MASKS=per_step|held)");
    let mut state = EnsembleState::new(&spec, n, 0, Mode::MonteCarlo).unwrap();
    state.rollout_masks = masks;
    let steps = std.steps;
    let k = std.features;
    let mut feed = |t: usize, _y: &[f32], x: &mut [f32]| {
        x.copy_from_slice(&std.x[t * k..(t + 1) * k]);
        Ok(())
    };
    let p = ensemble::rollout_closed(&state, &prepared, steps, false, &mut feed).unwrap();
    let sc = &files.meta.scaler_y;
    let o = 6;
    let phys =
        |t: usize, m: usize, d: usize| p.y[(t * n + m) * o + d] as f64 * sc.std[d] + sc.mean[d];
    let skip = 180; // after the warm-up
    let diff = Differentiator::for_window(4.0, 0.5).unwrap();
    let r = [-55.0, 0.0, 4.5];
    let mean_rows: Vec<[f64; 6]> = (skip..steps)
        .map(|t| std::array::from_fn(|d| (0..n).map(|m| phys(t, m, d)).sum::<f64>() / n as f64))
        .collect();
    let mut mean_motion = PointMotion::default();
    point_motion(
        &mean_rows,
        Outputs::CourseKeeping,
        r,
        &diff,
        &mut Default::default(),
        &mut mean_motion,
    );
    for window in [2.0, 4.0, 6.0, 8.0] {
        let diff = Differentiator::for_window(window, 0.5).unwrap();
        let mut dev = vec![vec![]; 4];
        let mut lag1 = (0.0, 0.0);
        for m in 0..n {
            let rows: Vec<[f64; 6]> = (skip..steps)
                .map(|t| std::array::from_fn(|d| phys(t, m, d)))
                .collect();
            let mut mm = PointMotion::default();
            point_motion(
                &rows,
                Outputs::CourseKeeping,
                r,
                &diff,
                &mut Default::default(),
                &mut mm,
            );
            let qs = [
                &mm.vertical_displacement,
                &mm.vertical_velocity,
                &mm.vertical_acceleration,
                &mm.lateral_acceleration,
            ];
            let ms = [
                &mean_motion.vertical_displacement,
                &mean_motion.vertical_velocity,
                &mean_motion.vertical_acceleration,
                &mean_motion.lateral_acceleration,
            ];
            for i in 0..4 {
                dev[i].extend(qs[i].iter().zip(ms[i].iter()).map(|(a, b)| a - b));
            }
            let h: Vec<f64> = (0..rows.len())
                .map(|i| rows[i][2] - mean_rows[i][2])
                .collect();
            for i in 1..h.len() {
                lag1.0 += h[i] * h[i - 1];
                lag1.1 += h[i] * h[i];
            }
        }
        let names = ["vdisp", "vvel", "vacc", "lacc"];
        let ms = [
            &mean_motion.vertical_displacement,
            &mean_motion.vertical_velocity,
            &mean_motion.vertical_acceleration,
            &mean_motion.lateral_acceleration,
        ];
        let line: Vec<String> = (0..4)
            .map(|i| {
                format!(
                    "{} member-dev/mean RMS {:.3}",
                    names[i],
                    rms(&dev[i]) / rms(ms[i])
                )
            })
            .collect();
        eprintln!(
            "window {window} s: heave deviation lag-1 autocorrelation {:.3}; {}",
            lag1.0 / lag1.1,
            line.join(", ")
        );
    }
}

/// `evaluate --operability` end to end on a replayed voyage: an operation that always holds
/// is found every time, one that never holds is never promised.
#[test]
fn evaluate_operability_finds_what_always_holds_and_promises_nothing_that_never_does() {
    use shipcast::horizon::RunConfig;
    use shipcast::operability::OperabilityConfig;
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let voyages = dir.path().join("voyages");
    std::fs::create_dir_all(&voyages).unwrap();
    std::fs::copy(
        root.join("replay/course-keeping-0000.mcap"),
        voyages.join("course-keeping-0000.mcap"),
    )
    .unwrap();
    let config = OperabilityConfig::from_toml(
        r#"
[points]
helideck = [-55.0, 0.0, 4.5]
[operations.always]
point = "helideck"
window_s = 10.0
probability = 0.95
limits = [{ quantity = "roll", measure = "amplitude", value = 89.0, source = "test" }]
[operations.never]
point = "helideck"
window_s = 10.0
probability = 0.95
limits = [{ quantity = "vertical_displacement", measure = "rms", value = 0.001, source = "test" }]
"#,
        60.0,
    )
    .unwrap();
    let mut cfg = RunConfig::daemon_defaults();
    cfg.members = 4;
    cfg.horizon = 40;
    cfg.score_every = 10;
    let out = dir.path().join("report");
    let md = shipcast::horizon::operability::evaluate_dir(
        &root.join("config/models/course-keeping"),
        &voyages,
        &out,
        &cfg,
        config,
    )
    .unwrap();
    eprintln!("{md}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("operability.json")).unwrap())
            .unwrap();
    let ops = report["operations"].as_array().unwrap();
    let by = |name: &str| ops.iter().find(|o| o["name"] == name).unwrap().clone();
    let (always, never) = (by("always"), by("never"));
    // 361 states, 90 s warm-up, H = 40: ticks at 90..160 s, every 10th scored.
    let forecasts = always["forecasts"].as_u64().unwrap();
    assert!(forecasts >= 10, "{forecasts}");
    assert_eq!(never["forecasts"], forecasts);
    let k = always["thresholds"]
        .as_array()
        .unwrap()
        .iter()
        .position(|t| t.as_f64() == Some(0.95))
        .unwrap();
    let w = &always["windows"][k];
    // Window starts per forecast: H + 1 − (window 20 steps) = 21.
    assert_eq!(w["tp"].as_u64().unwrap(), forecasts * 21, "{w}");
    assert_eq!(
        w["fp"].as_u64().unwrap() + w["fn_"].as_u64().unwrap(),
        0,
        "{w}"
    );
    let w = &never["windows"][k];
    assert_eq!(w["tn"].as_u64().unwrap(), forecasts * 21, "{w}");
    assert_eq!(never["next_windows"], 0);
    assert!(out.join("always.svg").exists() && out.join("operability.md").exists());
}

/// Members of a course-keeping ensemble: heave, roll and pitch sinusoids with a spread that
/// grows with lead, phase `phase` (another tick's sea).
fn synthetic_members(n: usize, samples: usize, phase: f64) -> Vec<f64> {
    let mut y = vec![0.0; samples * n * 6];
    for s in 0..samples {
        let t = s as f64 * 0.5 + phase;
        for m in 0..n {
            let k = 1.0 + 0.02 * m as f64 * s as f64 / samples as f64;
            let row = &mut y[(s * n + m) * 6..(s * n + m + 1) * 6];
            row[0] = 10.0;
            row[2] = 1.5 * k * (0.55 * t).sin();
            row[3] = 0.04 * k * (0.4 * t + 0.3).sin();
            row[4] = 0.015 * k * (0.55 * t + 1.0).cos();
            row[5] = 0.01 * (0.3 * t).sin();
        }
    }
    y
}

/// The daemon's operability step at the defaults (N = 16, H = 120, the default operations)
/// allocates nothing once warm: the answers, the work space and the payload are reused.
#[test]
fn the_operability_step_allocates_nothing_per_tick() {
    use shipcast::msg::Operability;
    use shipcast::operability::{ForecastHead, OperabilityConfig, OperabilityStep, Trajectories};
    let (n, samples) = (16, 121);
    let ys: Vec<Vec<f64>> = (0..3)
        .map(|k| synthetic_members(n, samples, 7.0 * k as f64))
        .collect();
    let mut step = OperabilityStep::new(OperabilityConfig::defaults(), 0.5).unwrap();
    let mut out = Box::<Operability>::default();
    let mut counts = Vec::new();
    for (k, y) in ys.iter().enumerate() {
        let traj = Trajectories {
            members: n,
            samples,
            outputs: Outputs::CourseKeeping,
            y,
        };
        let head = ForecastHead {
            seq: k as u64,
            t: 100.0 + k as f64 * 0.5,
            dt: 0.5,
            quality: 0,
            members: n as u32,
            model_id: [0; 16],
        };
        let before = allocations();
        step.run(&traj, &head, &mut out);
        counts.push(allocations() - before);
        shipcast::msg::OperabilityJson::from(&*out)
            .validate()
            .unwrap();
    }
    assert!(
        counts[0] > 0,
        "the first tick warms the buffers up: {counts:?}"
    );
    assert_eq!(&counts[1..], [0, 0], "allocations per tick once warm");
    // Negative control: the counter sees an allocation.
    let before = allocations();
    let v = std::hint::black_box(vec![1u8; 10]);
    assert_eq!(allocations() - before, 1);
    drop(v);
}

/// The Python client's ctypes mirror of `/operability` has the Rust layout (iceoryx2 matches
/// on type name, size and alignment only; the fields must agree too).
#[test]
fn the_python_operability_payload_has_the_rust_layout() {
    use shipcast::msg::{Operability, OperationSlot};
    let v = python_layouts();
    check_layout!(
        v,
        Operability,
        "shipcast::Operability.v1",
        [
            version, quality, seq, t, dt, samples, members, operations, reserved, model_id, slots
        ]
    );
    check_layout!(
        v,
        OperationSlot,
        "shipcast::OperationSlot",
        [
            window_s,
            probability_required,
            quiet_now,
            next_start,
            next_end,
            next_probability,
            offset,
            limit_value,
            name,
            point,
            go_now,
            has_next,
            window,
            starts,
            limits,
            reserved,
            limit_quantity,
            limit_measure,
            quiet,
            exceed,
            motion_mean,
            motion_std,
        ]
    );
}

/// A voyage replayed through a real `serve` (lockstep, N = 8, H = 80: the default operations'
/// 20 and 30 s windows fit): `/operability` is published every tick — received live by the
/// Python iceoryx2 client with the values the daemon recorded, bit for bit — and recorded once
/// per forecast with the forecast's seq and time, each valid against its schema in the
/// independent Python `mcap` reader.
#[test]
fn serve_publishes_and_records_operability_every_tick() {
    use shipcast::msg::{OperabilityJson, QUANTITIES};
    use shipcast::operability::OperabilityConfig;
    use shipcast::voyage::Voyage;
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let path = voyage(dir.path());
    let rec = dir.path().join("rec");
    let p = prefix("operability");
    let ticks = 60;
    let serve_log = dir.path().join("serve.log");
    let mut serve = spawn_serve(&p, "lockstep", 8, 80, Some(ticks as u64), &rec, &serve_log);
    wait_listening(&serve_log);
    let count = ticks.to_string();
    let lines = watched_by_python(
        &mut serve,
        &serve_log,
        &[
            "--prefix",
            &p,
            "--operability",
            "--json",
            "--count",
            &count,
            "--timeout",
            "120",
        ],
        &p,
        &path,
        dir.path(),
        (Duration::from_secs(300), Duration::from_secs(60)),
    );

    // Recorded: one per forecast, every tick, with the forecast's seq and time.
    let files = recordings(&rec);
    assert_eq!(files.len(), 1, "{files:?}");
    let v = Voyage::read(&files[0]).unwrap();
    assert_eq!(v.forecasts.len(), ticks);
    assert_eq!(v.operabilities.len(), ticks, "an /operability per tick");
    let defaults = OperabilityConfig::defaults();
    for (o, f) in v.operabilities.iter().zip(&v.forecasts) {
        assert_eq!((o.seq, o.t.to_bits(), o.dt), (f.seq, f.t.to_bits(), f.dt));
        assert_eq!((o.samples, o.members), (81, 8));
        assert_eq!((&o.quality, &o.model_id), (&f.quality, &f.model_id));
        let names: Vec<&str> = o.operations.iter().map(|op| op.name.as_str()).collect();
        assert_eq!(
            names,
            defaults
                .operations
                .keys()
                .map(String::as_str)
                .collect::<Vec<_>>()
        );
        for op in &o.operations {
            let cfg = &defaults.operations[&op.name];
            assert_eq!(
                (op.point.as_str(), op.window_s),
                (cfg.point.as_str(), cfg.window_s)
            );
            assert_eq!(op.offset, defaults.points[&cfg.point]);
            assert_eq!(op.quiet.len(), 81 - op.window as usize);
            assert_eq!(op.limits.len(), cfg.limits.len());
            for (l, c) in op.limits.iter().zip(&cfg.limits) {
                assert_eq!(
                    (l.quantity.as_str(), l.value),
                    (c.quantity.as_str(), c.value)
                );
            }
            assert_eq!(op.motion[0].quantity, QUANTITIES[0].0);
            // The point's displacement spread is the members' (8 members with dropout).
            assert!(
                op.motion[0].std.iter().skip(1).any(|&s| s > 0.0),
                "{}",
                op.name
            );
        }
    }
    // The independent reader: the channel, its schema name, every message valid.
    let out = Command::new("python3")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/mcap_reader/read_voyage.py"))
        .arg(&files[0])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "the Python mcap reader rejects {}: {}",
        files[0].display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let ch = &summary["channels"]["/operability"];
    assert_eq!(ch["messages"], ticks, "{ch:#}");
    assert_eq!(ch["schema_name"], "shipcast.Operability.v1");
    assert_eq!(ch["first_message"]["seq"], 0);

    // Live: the Python client received every one, equal to the recording bit for bit.
    let received: Vec<OperabilityJson> = lines
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(received.len(), ticks);
    let seqs: Vec<u64> = received.iter().map(|o| o.seq).collect();
    assert_eq!(seqs, (0..ticks as u64).collect::<Vec<_>>());
    for (py, rs) in received.iter().zip(&v.operabilities) {
        for (a, b) in py.operations.iter().zip(&rs.operations) {
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a.quiet), bits(&b.quiet), "seq {} {}", rs.seq, a.name);
            assert_eq!(
                bits(&a.motion[2].mean),
                bits(&b.motion[2].mean),
                "seq {} {}",
                rs.seq,
                a.name
            );
        }
    }
    assert_eq!(&received, &v.operabilities);
}
