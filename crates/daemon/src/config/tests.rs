use super::*;

fn parse(text: &str) -> Result<ServeConfig, String> {
    ServeConfig::parse(text, Path::new("test.toml")).map_err(|e| e.to_string())
}

#[test]
fn the_shipped_file_is_the_defaults() {
    let text = include_str!("../../../../config/shipcast.toml");
    assert_eq!(parse(text).unwrap(), ServeConfig::default());
    assert_eq!(parse("").unwrap(), ServeConfig::default());
    // What --print-config writes (and recordings carry) reads back as itself.
    let mut on = ServeConfig::default();
    on.reconstruction.enabled = true;
    let text = toml::to_string(&on).unwrap();
    assert_eq!(parse(&text).unwrap(), on);
}

#[test]
fn errors_name_the_key() {
    let e = parse("[ensemble]\nmembers = 0\n").unwrap_err();
    assert!(
        e.contains("ensemble.members") && e.contains("test.toml"),
        "{e}"
    );
    let e = parse("[ensemble]\nmembrs = 3\n").unwrap_err();
    assert!(e.contains("membrs"), "{e}");
    let e = parse("[recording]\nflush_interval_s = 5.0\n").unwrap_err();
    assert!(e.contains("recording.flush_interval_s"), "{e}");
    let e = parse("[ensemble]\nframe = \"closed\"\n").unwrap_err();
    assert!(e.contains("frame") && e.contains("closed_loop"), "{e}");
    let e = parse("[ensemble]\nrollout_masks = \"fixed\"\n").unwrap_err();
    assert!(e.contains("rollout_masks") && e.contains("held"), "{e}");
    let e = parse("[clock]\nmode = \"fast\"\n").unwrap_err();
    assert!(e.contains("mode") || e.contains("fast"), "{e}");
    let e = parse("[inputs]\nship_state_max_age_s = -1\n").unwrap_err();
    assert!(e.contains("inputs.ship_state_max_age_s"), "{e}");
    let e = parse("[recording]\nkeep_mb = 500.0\n").unwrap_err();
    assert!(
        e.contains("recording.keep_mb") && e.contains("rotate_mb"),
        "{e}"
    );
    let e = parse("[recording]\nkeep_mb = -1.0\n").unwrap_err();
    assert!(e.contains("recording.keep_mb"), "{e}");
    assert_eq!(
        parse("[recording]\nkeep_mb = 0\n")
            .unwrap()
            .recording
            .keep_mb,
        0.0
    );
}

/// The plausibility bounds: refused by name where they contradict one another or count
/// nothing; the defaults are the gate's own.
#[test]
fn plausibility_keys_are_checked_by_name() {
    for (text, key) in [
        ("[inputs]\nmax_ahead_s = 20.0\n", "inputs.max_ahead_s"),
        (
            "[inputs]\njump_confirm_states = 0\n",
            "inputs.jump_confirm_states",
        ),
        ("[inputs]\nmax_speed_mps = 0.0\n", "inputs.max_speed_mps"),
        ("[inputs]\nyaw_slack_deg = -1.0\n", "inputs.yaw_slack_deg"),
    ] {
        let e = parse(text).unwrap_err();
        assert!(e.contains(key), "{text}: {e}");
    }
    let p = ServeConfig::default().inputs.plausibility();
    assert_eq!(p.max_speed, Plausibility::default().max_speed);
    assert!((p.max_yaw_rate - Plausibility::default().max_yaw_rate).abs() < 1e-15);
    assert_eq!(p.confirm_after, Plausibility::default().confirm_after);
    let ok = parse("[inputs]\nmax_ahead_s = 4.0\nmax_speed_mps = 40.0\n").unwrap();
    assert_eq!(ok.inputs.plausibility().max_ahead, 4.0);
}

/// Values that are "positive" but absurd are refused with the key named, never reach a
/// `Duration::from_secs_f64` panic (1e30 s, inf).
#[test]
fn absurd_values_are_refused_naming_the_key() {
    for (section, key) in [
        ("inputs", "ship_state_max_age_s"),
        ("inputs", "wave_field_max_age_s"),
        ("inputs", "max_time_jump_s"),
        ("inputs", "max_speed_mps"),
        ("inputs", "position_slack_m"),
        ("inputs", "max_yaw_rate_dps"),
        ("inputs", "yaw_slack_deg"),
        ("clock", "live_latency_s"),
        ("shed", "window_s"),
        ("shed", "restore_after_s"),
        ("shed", "min_horizon_s"),
        ("ensemble", "warmup_s"),
        ("log", "throttle_s"),
        ("log", "summary_s"),
        ("recording", "rotate_s"),
        ("recording", "rotate_mb"),
        ("keyframe", "interval_s"),
        ("keyframe", "max_age_s"),
    ] {
        for v in ["1e30", "inf", "1.8e19"] {
            let e = parse(&format!("[{section}]\n{key} = {v}\n")).unwrap_err();
            assert!(
                e.contains(&format!("{section}.{key}")),
                "{section}.{key} = {v}: {e}"
            );
        }
    }
    for bad in ["0", "-1"] {
        let e = parse(&format!("[keyframe]\nmax_age_s = {bad}\n")).unwrap_err();
        assert!(e.contains("keyframe.max_age_s"), "{e}");
    }
    let e = parse("[keyframe]\npath = \"/var/lib/\"\n").unwrap_err();
    assert!(e.contains("keyframe.path"), "{e}");
    let e = parse("[recording]\nqueue = 100000000000\n").unwrap_err();
    assert!(e.contains("recording.queue"), "{e}");
    // The defaults' neighbourhood still parses.
    parse("[inputs]\nship_state_max_age_s = 3600\n[log]\nthrottle_s = 86400\n").unwrap();
}

/// `[points]` and `[operations.*]` replace the defaults (which stay in
/// `config/operability.toml`); a bad value or key is refused naming it.
#[test]
fn operations_are_configured_and_bad_keys_are_named() {
    let d = OperabilityConfig::defaults();
    assert_eq!(ServeConfig::default().operability_config(), d);
    let heli = "[operations.helicopter]\npoint = \"helideck\"\nwindow_s = 20\nprobability = 0.9\n\
                    limits = [{ quantity = \"roll\", measure = \"rms\", value = 2.0 }]\n";
    let c = parse(heli).unwrap().operability_config();
    assert_eq!(c.operations.keys().collect::<Vec<_>>(), ["helicopter"]);
    assert_eq!(c.points, d.points, "the default points stand");
    // Read back from what --print-config writes.
    let on = parse(heli).unwrap();
    assert_eq!(parse(&toml::to_string(&on).unwrap()).unwrap(), on);
    let e = parse(&heli.replace("window_s = 20", "window_s = 0")).unwrap_err();
    assert!(
        e.contains("operations.helicopter.window_s") && e.contains("test.toml"),
        "{e}"
    );
    let e = parse(&heli.replace("window_s = 20", "window = 20")).unwrap_err();
    assert!(e.contains("window"), "{e}");
    let e = parse(&format!("[points]\nbridge = [38, 0, 16]\n{heli}")).unwrap_err();
    assert!(e.contains("operations.helicopter.point"), "{e}");
    let e = parse("[points]\nmast = [0, 0, 1e9]\n[operations]\n").unwrap_err();
    assert!(e.contains("points.mast[2]"), "{e}");
    let e = parse("[operability]\nderivative_window_s = 0.1\n").unwrap_err();
    assert!(e.contains("operability.derivative_window_s"), "{e}");
    let e = parse("[operability]\nenable = true\n").unwrap_err();
    assert!(e.contains("enable"), "{e}");
}

#[test]
fn the_onboard_example_parses() {
    // deploy/shipcast.toml, what the install page puts in /etc/shipcast/.
    let text = include_str!("../../../../deploy/shipcast.toml");
    let c = ServeConfig::parse(text, Path::new("deploy/shipcast.toml")).unwrap();
    assert_eq!(c.clock.mode, ClockMode::Live);
    assert!(c.recording.dir.starts_with("/var/lib/shipcast"));
    assert!(c.model.dir.starts_with("/usr/local/share/shipcast/models"));
    assert!(c.recording.keep_mb > 0.0);
    assert!(c.crew.enabled && c.crew.host == "127.0.0.1");
    let e = parse("[crew]\nahead_s = 0\n").unwrap_err();
    assert!(e.contains("crew.ahead_s"), "{e}");
    let e = parse("[reconstruction]\nomega_max = 0.1\n").unwrap_err();
    assert!(e.contains("reconstruction.omega_max"), "{e}");
    let e = parse("[reconstruction]\nevery_ticks = 0\n").unwrap_err();
    assert!(e.contains("reconstruction.every_ticks"), "{e}");
    let e = parse("[reconstruction]\nsample_dt_s = 4.0\n").unwrap_err();
    assert!(e.contains("Nyquist"), "{e}");
    let e = parse("[reconstruction]\ndirection = { kind = \"estimate\" }\n").unwrap_err();
    assert!(e.contains("reconstruction.direction"), "{e}");
    let e = parse("[reconstruction]\nsource = \"lidar\"\n").unwrap_err();
    assert!(e.contains("source") && e.contains("radar"), "{e}");
    let e = parse("[reconstruction.radar.inversion]\nomega_count = 0\n").unwrap_err();
    assert!(
        e.contains("reconstruction.radar.inversion.omega_count"),
        "{e}"
    );
    let e = parse("[reconstruction.radar.inversion]\nzone_energy = 2.0\n").unwrap_err();
    assert!(
        e.contains("reconstruction.radar.inversion.zone_energy"),
        "{e}"
    );
    let e = parse("[reconstruction.radar]\nevery_s = 0.0\n").unwrap_err();
    assert!(e.contains("reconstruction.radar.every_s"), "{e}");
    let e = parse("[reconstruction.radar]\nwindow_s = 3\n").unwrap_err();
    assert!(e.contains("window_s"), "{e}");
    let c = parse(
        "[reconstruction]\nsource = \"radar\"\n[reconstruction.radar.inversion]\nwindow_s = 40.0\n",
    )
    .unwrap();
    assert_eq!(c.reconstruction.source, ReconstructionSource::Radar);
    assert_eq!(c.reconstruction.radar.inversion.window_s, 40.0);
    let e = parse("[reconstruction]\nwindow = 3\n").unwrap_err();
    assert!(e.contains("window"), "{e}");
}
