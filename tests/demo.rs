//! `shipcast demo` as a newcomer runs it: the daemon and the simulated ship as separate
//! processes, the forecasts shown, the recording complete; Ctrl-C (SIGINT to the whole
//! foreground process group, as a terminal sends it) stops everything cleanly.

use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

use shipcast::voyage::Voyage;

mod common;
use common::*;

fn demo(p: &str, rec: &Path, duration: &str, speed: &str) -> Command {
    let mut c = Command::new(BIN);
    c.current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["demo", "--prefix", p, "--record-dir", rec.to_str().unwrap()])
        .args(["--duration", duration, "--speed", speed])
        .args(["--members", "4", "--horizon", "20", "--plain"])
        // The crew page on a free port (the tests run side by side).
        .args(["--crew", "0"])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

/// What a whole 20 s demo voyage left: its stdout, the daemon's log and the one recording
/// (checked to hold all 41 ticks' forecasts and ship states, the ship's log all 41 states).
struct WholeVoyage {
    stdout: String,
    serve_log: String,
    recording: std::path::PathBuf,
}

fn whole_voyage(p: &str, rec: &Path, speed: &str) -> WholeVoyage {
    let out = demo(p, rec, "20", speed).output().unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(out.status.success(), "demo failed:\n{stdout}\n{stderr}");
    // 20 s at 0.5 s: 41 ticks.
    assert!(
        stdout.contains("41 forecasts received (the voyage ended)"),
        "{stdout}"
    );
    let serve_log = std::fs::read_to_string(rec.join("demo/serve.log")).unwrap();
    let ship_log = std::fs::read_to_string(rec.join("demo/ship.log")).unwrap();
    assert!(ship_log.contains("ship_states=41"), "{ship_log}");
    let files = recordings(rec);
    assert_eq!(files.len(), 1, "{files:?}");
    let v = Voyage::read(&files[0]).unwrap();
    assert_eq!(v.forecasts.len(), 41);
    assert_eq!(v.ship_states.len(), 41);
    WholeVoyage {
        stdout,
        serve_log,
        recording: files[0].clone(),
    }
}

#[test]
fn the_demo_forecasts_a_whole_voyage_and_records_it() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let v = whole_voyage(&prefix("demo"), &dir.path().join("rec"), "4");
    // Each forecast shown in the log lines every 10 s of data.
    assert!(
        v.stdout.contains("t     10.0 s | heave now"),
        "{}",
        v.stdout
    );
    // The daemon and the ship ran as their own processes with their own logs.
    assert!(v.serve_log.contains("listening on"), "{}", v.serve_log);
    // The crew's page was served beside the terminal view.
    assert!(
        v.serve_log.contains("crew page on http://127.0.0.1:"),
        "{}",
        v.serve_log
    );
    python_reads(&v.recording);
}

/// A ship far faster than the daemon can tick (2000× real time: a ship state every 0.25 ms)
/// waits for it: every tick runs on one time line, nothing overflows the daemon's buffer.
#[test]
fn a_ship_faster_than_the_daemon_waits_for_its_ticks() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let v = whole_voyage(&prefix("demofast"), &dir.path().join("rec"), "2000");
    assert!(v.stdout.contains("The ship sailed 20 s in"), "{}", v.stdout);
    assert!(!v.serve_log.contains("new time line"), "{}", v.serve_log);
}

#[test]
fn ctrl_c_stops_the_demo_and_leaves_a_clean_recording() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("rec");
    // Its own process group, as a shell gives a foreground job: Ctrl-C signals all of it.
    let mut child = demo(&prefix("demo-int"), &rec, "600", "1")
        .process_group(0)
        .spawn()
        .unwrap();
    let serve_log = rec.join("demo/serve.log");
    wait_for(
        || std::fs::read_to_string(&serve_log).is_ok_and(|l| l.contains("recording to")),
        "the daemon's first recording",
    );
    // A few ticks of real time.
    std::thread::sleep(Duration::from_secs(3));
    signal_group(&child, libc::SIGINT);
    let status = wait(&mut child, Duration::from_secs(20), "demo", &serve_log);
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        status.success(),
        "demo after Ctrl-C: {status}\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("(stopped by Ctrl-C)"), "{stdout}");
    let log = std::fs::read_to_string(&serve_log).unwrap();
    assert!(
        log.contains("stopping (SIGINT)") || log.contains("stopping (SIGTERM)"),
        "{log}"
    );
    // Strictly readable: the daemon closed its file.
    let files = recordings(&rec);
    assert_eq!(files.len(), 1, "{files:?}");
    let v = Voyage::read(&files[0]).unwrap();
    assert!(v.forecasts.len() >= 4, "{} forecasts", v.forecasts.len());
    python_reads(&files[0]);
}

/// A closed terminal: SIGHUP to the whole process group (tmux kill-session), or to the demo
/// alone. Either way the daemon closes its recording and nothing is left running.
#[test]
fn sighup_stops_the_demo_and_leaves_a_clean_recording() {
    let _serial = serial();
    for (case, to_group) in [("group", true), ("alone", false)] {
        let dir = tempfile::tempdir().unwrap();
        let rec = dir.path().join("rec");
        let mut child = demo(&prefix(&format!("demo-hup-{case}")), &rec, "600", "1")
            .process_group(0)
            .spawn()
            .unwrap();
        let serve_log = rec.join("demo/serve.log");
        wait_for(
            || std::fs::read_to_string(&serve_log).is_ok_and(|l| l.contains("recording to")),
            "the daemon's first recording",
        );
        std::thread::sleep(Duration::from_secs(3));
        if to_group {
            signal_group(&child, libc::SIGHUP);
        } else {
            signal(&child, libc::SIGHUP);
        }
        let status = wait(&mut child, Duration::from_secs(20), "demo", &serve_log);
        let out = child.wait_with_output().unwrap();
        assert!(
            status.success(),
            "{case}: demo after SIGHUP: {status}\n{}\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        // The daemon stopped itself (SIGHUP) or was stopped by the demo (SIGTERM), cleanly.
        wait_for(
            || std::fs::read_to_string(&serve_log).is_ok_and(|l| l.contains("recorded ")),
            "the daemon's closed recording",
        );
        let log = std::fs::read_to_string(&serve_log).unwrap();
        assert!(
            log.contains("stopping (SIGHUP)") || log.contains("stopping (SIGTERM)"),
            "{case}: {log}"
        );
        let files = recordings(&rec);
        assert_eq!(files.len(), 1, "{files:?}");
        let v = Voyage::read(&files[0]).unwrap();
        assert!(
            v.forecasts.len() >= 4,
            "{case}: {} forecasts",
            v.forecasts.len()
        );
        python_reads(&files[0]);
    }
}
