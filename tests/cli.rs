//! The `shipcast` binary end to end: `simulate` writes voyages that both our reader and the
//! independent Python `mcap` reader read back with the right counts and values; `inspect`
//! prints them; bad input fails with a message that names what was wrong.
//!
//! Needs `python3` with the `mcap` reader: `scripts/test` sets it up in `.venv/`.

use std::path::Path;
use std::process::Command;

use shipcast::voyage::Voyage;

mod common;

fn shipcast(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_shipcast"))
        .args(args)
        .env("RUST_LOG", "warn")
        .output()
        .expect("run shipcast")
}

#[test]
fn simulate_writes_voyages_that_an_independent_reader_reads() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let o = shipcast(&[
        "simulate",
        "--builtin",
        "course-keeping",
        "--runs",
        "2",
        "--seed",
        "5",
        "--out",
        out,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for run in 0..2 {
        let path = dir.path().join(format!("course-keeping-{run:04}.mcap"));
        let v = Voyage::read(&path).unwrap();
        // 360 s at 0.5 s, t = 0 included.
        assert_eq!(v.ship_states.len(), 721);
        assert_eq!(v.wave_fields.len(), 1);
        assert_eq!(v.wave_fields[0].components.len(), 200);
        let sc = v.metadata.scenario.as_ref().unwrap();
        assert_eq!(
            (sc.name.as_str(), sc.seed, sc.run),
            ("course-keeping", 5, run)
        );
        assert!(sc.toml.contains("heading_deg = 135.0"));
        // The independent reader: counts, times and the last message's values.
        let py = Command::new("python3")
            .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/mcap_reader/read_voyage.py"))
            .arg(&path)
            .output()
            .expect("python3 with the mcap reader (run the tests through scripts/test)");
        let stderr = String::from_utf8_lossy(&py.stderr);
        assert!(py.status.success(), "read_voyage.py failed: {stderr}");
        let j: serde_json::Value = serde_json::from_slice(&py.stdout).unwrap();
        let ship = &j["channels"]["/ship_state"];
        assert_eq!(ship["messages"], 721);
        assert_eq!(ship["last_t"], 360.0);
        let first = &ship["first_message"];
        let s0 = &v.ship_states[0];
        assert_eq!(first["u"].as_f64().unwrap(), s0.u);
        assert_eq!(first["roll"].as_f64().unwrap(), s0.roll);
        assert_eq!(j["channels"]["/wave_field"]["messages"], 1);
    }
    // Different runs are different seas.
    let a = Voyage::read(dir.path().join("course-keeping-0000.mcap")).unwrap();
    let b = Voyage::read(dir.path().join("course-keeping-0001.mcap")).unwrap();
    assert_ne!(a.ship_states[100].roll, b.ship_states[100].roll);

    let o = shipcast(&["inspect", &format!("{out}/course-keeping-0000.mcap")]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("/ship_state") && text.contains("721"),
        "{text}"
    );
    assert!(
        text.contains("roll") && text.contains("duration 360.0 s"),
        "{text}"
    );
}

#[test]
fn a_missing_scenario_file_is_named() {
    let o = shipcast(&["simulate", "--scenario", "no/such.toml", "--runs", "1"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no/such.toml"), "{err}");
}

#[test]
fn a_bad_scenario_key_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let src = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("config/scenarios/course-keeping.toml"),
    )
    .unwrap();
    // The ship path made absolute so the file can live in a temporary directory.
    let ship = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/vessels/dtmb5415.toml");
    let bad = src.replace("step = 0.125 ", "step = 0.3 ").replace(
        "\"../vessels/dtmb5415.toml\"",
        &format!("{:?}", ship.to_str().unwrap()),
    );
    let file = dir.path().join("bad.toml");
    std::fs::write(&file, bad).unwrap();
    let o = shipcast(&[
        "simulate",
        "--scenario",
        file.to_str().unwrap(),
        "--runs",
        "1",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("`step`") && err.contains("whole number"),
        "{err}"
    );
}

#[test]
fn a_corrupt_voyage_is_reported_not_panicked() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.mcap");
    std::fs::write(&path, b"\x89MCAP0\r\nthis is not a voyage").unwrap();
    let o = shipcast(&["inspect", path.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.mcap") && !err.contains("panicked"),
        "{err}"
    );
}

/// `validate --rao` names the flag whose value is not a wave, and runs a small sweep end to end:
/// its report says which BEM database it compared with and writes the CSV the docs quote.
#[test]
fn validate_rao_names_a_bad_flag_and_writes_its_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let bem = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("docs/simulator/bem/capytaine-5415-equilibrium.json");
    let bem = bem.to_str().unwrap();
    let o = shipcast(&[
        "validate", "--rao", "--omegas", "0.5,0", "--bem", bem, "--out", out,
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--omegas: 0 is not a wave frequency"), "{err}");
    let o = shipcast(&[
        "validate",
        "--rao",
        "--hydrodynamics",
        "bem",
        "--omegas",
        "0.5",
        "--headings",
        "90",
        "--speeds",
        "0",
        "--bem",
        bem,
        "--out",
        out,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(dir.path().join("rao.md")).unwrap();
    assert!(md.contains("Capytaine 3.0.0"), "{md}");
    let csv = std::fs::read_to_string(dir.path().join("rao.csv")).unwrap();
    assert_eq!(csv.lines().count(), 2, "a header and one point: {csv}");
}

/// `validate --sea` measures a scenario's short-crested sea as a buoy would and passes it; a
/// scenario without a sea is named, not checked.
#[test]
fn validate_sea_measures_a_scenarios_spreading_and_names_a_calm_one() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let sea = root.join("config/scenarios/envelope/ss7-short-crested.toml");
    let o = shipcast(&[
        "validate",
        "--sea",
        "--sea-seeds",
        "4",
        "--scenario",
        sea.to_str().unwrap(),
        "--out",
        out,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(dir.path().join("sea.md")).unwrap();
    assert!(
        md.contains("| ss7-short-crested | 4 |") && md.contains("| ok |"),
        "{md}"
    );
    assert!(dir.path().join("sea.svg").exists());
    let calm = root.join("config/scenarios/roll-decay.toml");
    let o = shipcast(&[
        "validate",
        "--sea",
        "--scenario",
        calm.to_str().unwrap(),
        "--out",
        out,
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("has no [sea] to check"), "{err}");
}

/// `simulate --sweep` writes one voyage per drawn condition with the list of conditions, and
/// with `--cells` one directory per cell of the grid; each voyage's metadata is its condition.
#[test]
fn simulate_sweep_draws_conditions_and_fills_cells() {
    let dir = tempfile::tempdir().unwrap();
    let text = common::sweep_with(&[
        (
            "heading_deg = [0.0, 45.0, 90.0, 135.0, 180.0]",
            "heading_deg = [30.0]",
        ),
        ("speed_kn = [5.0, 12.5, 20.0, 25.0]", "speed_kn = [10.0]"),
        (
            "spreading_s = [0.0, 5.0, 30.0]",
            "spreading_s = [0.0, 10.0]",
        ),
        (
            "manoeuvres = [\"course_keeping\", \"turning\"]",
            "manoeuvres = [\"course_keeping\"]",
        ),
    ]);
    let sweep = dir.path().join("sweep.toml");
    std::fs::write(&sweep, text).unwrap();
    let drawn = dir.path().join("drawn");
    let o = shipcast(&[
        "simulate",
        "--sweep",
        sweep.to_str().unwrap(),
        "--runs",
        "3",
        "--duration",
        "10",
        "--out",
        drawn.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let list: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(drawn.join("conditions.json")).unwrap())
            .unwrap();
    assert_eq!(list.len(), 3);
    for c in &list {
        let file = drawn.join(c["voyage"].as_str().unwrap());
        let v = Voyage::read(&file).unwrap();
        let recorded: toml::Value =
            toml::from_str(&v.metadata.scenario.as_ref().unwrap().toml).unwrap();
        let speed = c["condition"]["speed_kn"].as_f64().unwrap();
        assert_eq!(recorded["speed_kn"].as_float(), Some(speed), "{recorded}");
        assert!((5.0..=25.0).contains(&speed));
        let heading = c["condition"]["heading_deg"].as_f64();
        assert_eq!(recorded["sea"]["heading_deg"].as_float(), heading);
    }
    let cells = dir.path().join("cells");
    let o = shipcast(&[
        "simulate",
        "--sweep",
        sweep.to_str().unwrap(),
        "--cells",
        "--runs",
        "1",
        "--duration",
        "5",
        "--out",
        cells.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut names: Vec<String> = std::fs::read_dir(&cells)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names.len(),
        6,
        "2 crests × 3 sea states of one heading and speed: {names:?}"
    );
    assert!(
        names.contains(&"ck-h30-v10-hs7.5-tp15-s10".to_owned()),
        "{names:?}"
    );
}
