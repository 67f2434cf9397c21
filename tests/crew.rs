//! The crew's page (`serve --crew`): its routes over real HTTP, and the page itself in a real
//! browser (Debian's headless Chromium, driven by `scripts/crew/drive.mjs`) against a daemon
//! fed a recorded voyage, its lights checked against the recorded operability answers.

mod common;

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::*;
use shipcast::daemon::crew_view::CrewTick;
use shipcast::msg::quality;
use shipcast::stats::quantile;
use shipcast::voyage::Voyage;

const VOYAGE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/replay/course-keeping-0000.mcap"
);

/// Starts a lockstep `serve` with the crew page on a free port, for `ticks` ticks, with the
/// extra TOML `config`; returns it, its log and the page's URL.
fn spawn_crew_serve(
    dir: &Path,
    p: &str,
    ticks: u64,
    config: &str,
) -> (std::process::Child, PathBuf, String) {
    let cfg = dir.join("serve.toml");
    std::fs::write(&cfg, config).unwrap();
    let (rec, log) = (dir.join("rec"), dir.join("serve.log"));
    let t = ticks.to_string();
    let serve = spawn(
        &[
            "serve",
            "--config",
            cfg.to_str().unwrap(),
            "--model",
            MODEL,
            "--prefix",
            p,
            "--clock",
            "lockstep",
            "--members",
            "8",
            "--horizon",
            "120",
            "--record-dir",
            rec.to_str().unwrap(),
            "--ticks",
            &t,
            "--crew",
            "0",
        ],
        &log,
    );
    wait_listening(&log);
    let text = std::fs::read_to_string(&log).unwrap();
    let url = text
        .lines()
        .find_map(|l| l.split("crew page on ").nth(1))
        .unwrap_or_else(|| panic!("no crew page line in the log:\n{text}"))
        .trim()
        .to_owned();
    (serve, log, url)
}

/// Replays the voyage into the daemon at `speed` (or at the daemon's pace, whichever is
/// slower: `--flow-control`, so a lockstep daemon slower than `speed` loses no ship state and
/// makes every tick it was asked for) until the daemon has made its ticks and stopped
/// (successfully). Fails a minute after the replay has ended if the daemon is still running.
fn sail(dir: &Path, p: &str, speed: &str, serve: &mut std::process::Child, log: &Path) {
    let rlog = dir.join("r.log");
    let mut replay = spawn_replay_with(
        Path::new(VOYAGE),
        p,
        speed,
        None,
        &["--flow-control"],
        &rlog,
    );
    let t0 = Instant::now();
    let mut replay_ended: Option<Instant> = None;
    let status = loop {
        if let Some(s) = serve.try_wait().unwrap() {
            break s;
        }
        if replay_ended.is_none() && replay.try_wait().unwrap().is_some() {
            replay_ended = Some(Instant::now());
        }
        let stuck = replay_ended.is_some_and(|t| t.elapsed() > Duration::from_secs(60));
        if stuck || t0.elapsed() > Duration::from_secs(1200) {
            let _ = serve.kill();
            let _ = serve.wait();
            panic!(
                "serve still running {:.0} s after the start ({}); serve's log:\n{}\nreplay's log:\n{}",
                t0.elapsed().as_secs_f64(),
                if stuck {
                    "60 s after the replay ended"
                } else {
                    "the replay still running"
                },
                std::fs::read_to_string(log).unwrap_or_default(),
                std::fs::read_to_string(&rlog).unwrap_or_default()
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let _ = replay.kill();
    let _ = replay.wait();
    assert!(
        status.success(),
        "{}",
        std::fs::read_to_string(log).unwrap()
    );
}

/// The page's `host:port`.
fn host(url: &str) -> &str {
    url.trim_start_matches("http://").trim_end_matches('/')
}

/// A connection to the page's server (reads time out after 30 s) and its `host:port`.
fn connect(url: &str) -> (TcpStream, &str) {
    let s = TcpStream::connect(host(url)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    (s, host(url))
}

/// One HTTP/1.1 request (the connection closed after it): the status code, the headers and
/// the body.
fn http(url: &str, method: &str, path: &str) -> (u16, String, String) {
    let (mut s, host) = connect(url);
    write!(
        s,
        "{method} {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\nContent-Length: 0\r\n\r\n"
    )
    .unwrap();
    let mut text = String::new();
    s.read_to_string(&mut text).unwrap();
    let (head, body) = text.split_once("\r\n\r\n").unwrap_or((&text, ""));
    let code = head.split(' ').nth(1).unwrap().parse().unwrap();
    (code, head.to_owned(), body.to_owned())
}

#[test]
fn the_crew_page_serves_its_routes_read_only_and_pushes_each_tick() {
    let _g = serial();
    let dir = tempfile::tempdir().unwrap();
    let p = prefix("crew-routes");
    let (mut serve, log, url) = spawn_crew_serve(dir.path(), &p, 40, "");
    // Before the first tick: the page, but no tick yet.
    let (code, head, page) = http(&url, "GET", "/");
    assert_eq!(code, 200, "{head}");
    assert!(
        head.to_lowercase().contains("content-type: text/html"),
        "{head}"
    );
    assert!(page.contains("new EventSource(\"/events\")"), "{page}");
    let (code, _, body) = http(&url, "GET", "/tick");
    assert_eq!((code, body.contains("no tick yet")), (503, true), "{body}");
    // Read-only: nothing but GET; an unknown path says where things are.
    assert_eq!(http(&url, "POST", "/").0, 405);
    let (code, _, body) = http(&url, "GET", "/admin");
    assert_eq!(code, 404);
    assert!(body.contains("/events"), "{body}");
    let (code, _, legend) = http(&url, "GET", "/legend");
    assert_eq!(code, 200);
    let legend: Vec<serde_json::Value> = serde_json::from_str(&legend).unwrap();
    assert_eq!(legend.len(), quality::NAMES.len());

    sail(dir.path(), &p, "max", &mut serve, &log);
    // The server went with the daemon.
    assert!(TcpStream::connect(host(&url)).is_err());
}

#[test]
fn a_page_that_connects_gets_the_latest_tick_first_then_each_new_one() {
    let _g = serial();
    let dir = tempfile::tempdir().unwrap();
    let p = prefix("crew-events");
    let (mut serve, log, url) = spawn_crew_serve(dir.path(), &p, 60, "");
    let mut replay = spawn_replay(Path::new(VOYAGE), &p, "2", None, &dir.path().join("r.log"));
    wait_for(
        || http(&url, "GET", "/tick").0 == 200,
        "the first tick on /tick",
    );
    let latest: CrewTick = serde_json::from_str(&http(&url, "GET", "/tick").2).unwrap();
    // Three events: the latest first, then ticks as they come (each a whole tick).
    let (mut s, host) = connect(&url);
    write!(s, "GET /events HTTP/1.1\r\nHost: {host}\r\n\r\n").unwrap();
    let mut r = BufReader::new(s);
    let mut ticks: Vec<CrewTick> = Vec::new();
    let t0 = Instant::now();
    while ticks.len() < 3 && t0.elapsed() < Duration::from_secs(60) {
        let mut line = String::new();
        if r.read_line(&mut line).unwrap() == 0 {
            break;
        }
        if let Some(data) = line.strip_prefix("data: ") {
            ticks.push(serde_json::from_str(data.trim_end()).unwrap());
        }
    }
    assert_eq!(ticks.len(), 3, "events read: {}", ticks.len());
    assert!(
        ticks[0].seq >= latest.seq,
        "{} < {}",
        ticks[0].seq,
        latest.seq
    );
    assert!(ticks[1].seq > ticks[0].seq && ticks[2].seq > ticks[1].seq);
    for t in &ticks {
        let m = t
            .motion
            .as_ref()
            .expect("a tick after the first forecast has the charts");
        assert_eq!(m.dofs.len(), 3);
        assert!(!t.operations.is_empty(), "the bundled operations: {t:?}");
    }
    drop(r);
    let status = wait(&mut serve, Duration::from_secs(300), "serve", &log);
    assert!(status.success());
    let _ = replay.kill();
    let _ = replay.wait();
}

/// A helicopter-landing roll limit near the recorded voyage's median (its largest roll over
/// 10 s: 11° at the 10th percentile, 18.6° median, 24.8° at the 90th), so that the light goes
/// from go to no-go and back within its minutes (the bundled limits, CAP 437's, never hold in
/// this SS7 sea).
const CHANGING: &str = r#"
[operations.helicopter_landing]
point = "helideck"
window_s = 10.0
probability = 0.9
limits = [ { quantity = "roll", measure = "amplitude", value = 18.0, source = "tests/crew.rs: a limit the voyage crosses" } ]
"#;

/// The page's lights (the driver's log: forecast seq, then `name=light` pairs) are the
/// daemon's recorded answers, no-go exactly where it said no go; the helicopter landing's
/// light changes at least twice and is neither always go nor always no-go.
fn lights_are_the_answers(report: &serde_json::Value, v: &Voyage) {
    let go: BTreeMap<u64, BTreeMap<String, bool>> = v
        .operabilities
        .iter()
        .map(|o| {
            let ops = o.operations.iter().map(|op| (op.name.clone(), op.go_now));
            (o.seq, ops.collect())
        })
        .collect();
    let mut lights = Vec::new();
    for entry in report["log"].as_array().unwrap() {
        let Some(fseq) = entry[1].as_u64() else {
            continue;
        };
        for pair in entry[2]
            .as_str()
            .unwrap()
            .split(',')
            .filter(|s| !s.is_empty())
        {
            let (name, light) = pair.split_once('=').unwrap();
            let recorded = go[&fseq][name];
            assert_eq!(
                light == "no_go",
                !recorded,
                "forecast {fseq} {name}: the page shows {light}, the daemon answered go_now {recorded}"
            );
            if name == "helicopter_landing" {
                lights.push(light.to_owned());
            }
        }
    }
    let changes = lights.windows(2).filter(|w| w[0] != w[1]).count();
    let nogo = lights.iter().filter(|l| *l == "no_go").count();
    eprintln!(
        "helicopter landing: {} ticks, {nogo} no-go, {changes} changes of light",
        lights.len()
    );
    assert!(
        nogo > 0 && nogo < lights.len() && changes >= 2,
        "{lights:?}"
    );
}

#[test]
#[ignore = "needs Debian's chromium and scripts/crew's node modules: scripts/test runs it when both are there"]
fn the_crew_page_in_a_real_browser_follows_the_daemon_and_its_lights_follow_the_answers() {
    let _g = serial();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let p = prefix("crew-browser");
    let ticks: u64 = std::env::var("SHIPCAST_CREW_TICKS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(356);
    let speed = std::env::var("SHIPCAST_CREW_SPEED").unwrap_or_else(|_| "2".to_owned());
    let (mut serve, log, url) = spawn_crew_serve(dir.path(), &p, ticks, CHANGING);
    let shots = root.join("target/crew-shots");
    let _ = std::fs::remove_dir_all(&shots);
    let driver = Command::new("node")
        .arg(root.join("scripts/crew/drive.mjs"))
        .args([
            url.as_str(),
            "--shots",
            shots.to_str().unwrap(),
            "--timeout",
            "900",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("node (scripts/crew/drive.mjs)");
    // The page is open before the ship starts (its first tick is the voyage's first).
    std::thread::sleep(Duration::from_secs(3));
    sail(dir.path(), &p, &speed, &mut serve, &log);
    let out = driver.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let report: serde_json::Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("the driver's report: {e}\nstderr:\n{stderr}"));
    let errors = report["errors"].as_array().unwrap();
    assert!(
        errors.is_empty(),
        "the page or the driver: {errors:?}\n{stderr}"
    );

    // Every tick shown (a page slower than the ticks would skip some: this one keeps up).
    let shown = report["ticks"].as_u64().unwrap();
    assert!(shown + 2 >= ticks, "{shown} of {ticks} ticks shown");
    // Each within 100 ms of its publication (the frame that shows it).
    let lat: Vec<f64> = report["latencies"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|v| v.as_f64())
        .collect();
    let (p50, p95, p99, max) = (
        quantile(&lat, 0.5),
        quantile(&lat, 0.95),
        quantile(&lat, 0.99),
        quantile(&lat, 1.0),
    );
    eprintln!(
        "crew page: {shown} ticks shown, publication to frame p50 {p50:.1} ms, p95 {p95:.1}, p99 {p99:.1}, max {max:.1}; heap {} -> {} bytes",
        report["heap"]["start"], report["heap"]["end"]
    );
    assert!(p95 < 100.0, "p95 {p95} ms (p50 {p50}, max {max})");

    // The lights are the recorded answers: no-go exactly where the daemon said no go.
    let rec = recordings(&dir.path().join("rec"));
    let v = Voyage::read(&rec[0]).unwrap();
    lights_are_the_answers(&report, &v);

    // Every flag the daemon can set has its words on the page.
    let legend: Vec<(String, String)> = report["legend"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| (e[0].as_str().unwrap().into(), e[1].as_str().unwrap().into()))
        .collect();
    let want: Vec<(String, String)> = quality::NAMES
        .iter()
        .map(|(bit, name)| ((*name).into(), quality::words(*bit).unwrap().into()))
        .collect();
    assert_eq!(legend, want);

    // Heave at the helideck, picked in the chart's title: the chart shows the point's series,
    // not the centre of gravity's.
    let pt = &report["point"];
    assert_eq!(pt["value"], "helideck", "{pt}");
    let (at, cg) = (
        pt["point_now"].as_f64().unwrap(),
        pt["cg_now"].as_f64().unwrap(),
    );
    let shown = pt["shown"].as_str().unwrap();
    assert!(shown.starts_with(&format!("now {at:.2} ±")), "{pt}");
    assert!(format!("{at:.2}") != format!("{cg:.2}"), "{pt}");

    // The daemon gone, the page says its lights are not current.
    assert_eq!(report["stale"], true, "{report}");
    assert!(
        report["banner"].as_str().unwrap().starts_with("NO DATA"),
        "{}",
        report["banner"]
    );
    // Memory: the page holds the latest tick, not the history.
    let (h0, h1) = (
        report["heap"]["start"].as_f64().unwrap(),
        report["heap"]["end"].as_f64().unwrap(),
    );
    assert!(
        h1 < h0 + 4e6,
        "JS heap {h0} -> {h1} bytes over {shown} ticks"
    );

    // The screenshots, made now from this code; into docs/crew/ when asked.
    let names = ["day.png", "no-go.png", "night.png", "tablet-night.png"];
    for n in names {
        let len = std::fs::metadata(shots.join(n)).map_or(0, |m| m.len());
        assert!(len > 20_000, "{n}: {len} bytes");
    }
    if std::env::var_os("SHIPCAST_UPDATE_DOCS").is_some() {
        let docs = root.join("docs/crew");
        std::fs::create_dir_all(&docs).unwrap();
        for n in names {
            std::fs::copy(shots.join(n), docs.join(n)).unwrap();
        }
    }
}
