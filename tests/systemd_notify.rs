//! `shipcast serve` under a stand-in for systemd: this test binds the notification socket
//! (`$NOTIFY_SOCKET`, as systemd does for a `Type=notify` unit with `WatchdogSec=`), replays a
//! short voyage and checks the daemon's messages: `READY=1` first, a `WATCHDOG=1` per completed
//! tick (at least), `STOPPING=1` after SIGTERM, and nothing after it.

use std::os::unix::net::UnixDatagram;
use std::process::{Command, Stdio};
use std::time::Duration;

mod common;
use common::*;

#[test]
fn serve_tells_systemd_ready_watchdog_and_stopping() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let path = voyage(dir.path());
    let socket_path = dir.path().join("notify");
    let socket = UnixDatagram::bind(&socket_path).unwrap();
    // A bound on each wait, so a daemon that never says anything fails the test, not hangs it.
    socket
        .set_read_timeout(Some(Duration::from_secs(60)))
        .unwrap();
    let p = prefix("systemd");
    let rec = dir.path().join("rec");
    let serve_log = dir.path().join("serve.log");
    let mut serve = Command::new(BIN)
        .args([
            "serve", "--model", MODEL, "--prefix", &p, "--clock", "lockstep",
        ])
        .args(["--members", "4", "--horizon", "8", "--record-dir"])
        .arg(&rec)
        .env("RUST_LOG", "shipcast=info")
        .env("NOTIFY_SOCKET", &socket_path)
        .env("WATCHDOG_USEC", "10000000")
        .env_remove("WATCHDOG_PID")
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&serve_log).unwrap())
        .spawn()
        .unwrap();
    let messages = std::thread::spawn(move || {
        let mut got = Vec::new();
        let mut buf = [0u8; 4096];
        loop {
            match socket.recv(&mut buf) {
                Ok(n) => {
                    let m = String::from_utf8_lossy(&buf[..n]).into_owned();
                    let last = m.contains("STOPPING=1");
                    got.push(m);
                    if last {
                        // Anything after STOPPING=1 within a short grace would be a bug; the
                        // daemon exits right after finishing the recording.
                        socket
                            .set_read_timeout(Some(Duration::from_millis(500)))
                            .unwrap();
                    }
                }
                Err(_) => return got,
            }
        }
    });
    wait_listening(&serve_log);
    let replay_log = dir.path().join("replay.log");
    let mut replay = spawn_replay(&path, &p, "max", None, &replay_log);
    let r = wait(&mut replay, Duration::from_secs(120), "replay", &replay_log);
    assert!(
        r.success(),
        "{}",
        std::fs::read_to_string(&replay_log).unwrap()
    );
    // The replay has sent everything; SIGTERM the daemon whenever, the count is in its log.
    signal(&serve, libc::SIGTERM);
    let s = wait(&mut serve, Duration::from_secs(60), "serve", &serve_log);
    assert!(
        s.success(),
        "{}",
        std::fs::read_to_string(&serve_log).unwrap()
    );
    let got = messages.join().unwrap();
    let log = std::fs::read_to_string(&serve_log).unwrap();
    let ticks: usize = log
        .lines()
        .find_map(|l| {
            l.split("after ")
                .nth(1)?
                .strip_suffix(" ticks")?
                .parse()
                .ok()
        })
        .unwrap_or_else(|| panic!("no \"stopping … after N ticks\" line in\n{log}"));

    assert!(got[0].starts_with("READY=1\n"), "{got:?}");
    assert!(got[0].contains(&format!("STATUS=listening on {p}ship_state")));
    let stopping: Vec<usize> = (0..got.len())
        .filter(|&i| got[i].contains("STOPPING=1"))
        .collect();
    assert_eq!(stopping, [got.len() - 1], "STOPPING=1 once, last: {got:?}");
    assert!(got.last().unwrap().contains("STATUS=stopping (SIGTERM)"));
    let pings = got.iter().filter(|m| *m == "WATCHDOG=1").count();
    // The 60 s voyage gives 121 ticks in lockstep (one per ship state); SIGTERM comes when the
    // replay has sent the last one, and a full-speed replay runs up to 8 states ahead.
    assert!((121 - 8..=121).contains(&ticks), "{ticks} ticks: {log}");
    assert!(pings >= ticks, "{pings} watchdog pings for {ticks} ticks");
    assert!(
        got.iter().all(|m| m.lines().all(|l| l.contains('='))),
        "every line an assignment: {got:?}"
    );
}
