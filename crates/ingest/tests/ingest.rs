//! The ingest as a whole: every format read with its units and signs, every kind of bad input
//! refused and counted, the simulator's sensors read back to their resolution, and a million
//! mutated inputs without a panic.

use shipcast_msg::{ShipStateJson, validity};

use shipcast_ingest::Ingest;
use shipcast_ingest::emit::{EmitSettings, Emitter, Framing, Suite, tolerance};
use shipcast_ingest::geo::{Datum, yaw_of_heading};
use shipcast_ingest::reading::{Kind, Measured, Stamp};
use shipcast_ingest::sentence::{Formats, KNOT, PashrHeave, parse};
use shipcast_ingest::settings::{FrameSettings, IngestSettings, TimeSettings};

fn with_checksum(body: &str) -> String {
    let sum = body.bytes().fold(0u8, |a, b| a ^ b);
    format!("${body}*{sum:02X}\r\n")
}

fn values(body: &str) -> Vec<Measured> {
    parse(&with_checksum(body), &Formats::default())
        .unwrap()
        .unwrap()
        .values
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-6
}

#[test]
fn each_sentence_is_read_in_shipcast_units_and_signs() {
    // GGA: 43°30.5' N, 5°15.25' W.
    let v = values("GPGGA,123519.50,4330.500000,N,00515.250000,W,4,12,0.7,10.0,M,48.0,M,,");
    assert!(
        matches!(v[0], Measured::Position { lat_deg, lon_deg } if close(lat_deg, 43.508333333) && close(lon_deg, -5.254166667))
    );
    // ROT positive to starboard; shipcast's yaw rate positive to port.
    let v = values("HEROT,60.00,A");
    assert!(matches!(v[0], Measured::YawRate { r } if close(r, -1f64.to_radians())));
    // VBW transverse ground speed positive to starboard; sway positive to port.
    let v = values("VDVBW,,,V,10.000,2.000,A");
    assert!(
        matches!(v[0], Measured::BodyGroundSpeed { u, v } if close(u, 10.0 * KNOT) && close(v, -2.0 * KNOT))
    );
    // PSXN,23: roll port up (= starboard down, shipcast's positive), pitch bow up (shipcast:
    // bow down positive), heave positive down (shipcast: up).
    let v = values("PSXN,23,2.00,3.00,90.00,0.50");
    assert_eq!(
        v[0],
        Measured::Attitude {
            roll: 2f64.to_radians(),
            pitch: -3f64.to_radians()
        }
    );
    assert_eq!(v[1], Measured::Heading { deg: 90.0 });
    assert_eq!(v[2], Measured::Heave { z: -0.5 });
    let v = values("PSXN,24,1.00,2.00,3.00,0.25");
    assert_eq!(
        v[0],
        Measured::RollPitchRate {
            p: 1f64.to_radians(),
            q: -2f64.to_radians()
        }
    );
    assert_eq!(
        v[1],
        Measured::YawRate {
            r: -3f64.to_radians()
        }
    );
    assert_eq!(v[2], Measured::VerticalVelocity { w: -0.25 });
    // RMC carries the date: its time is then a full UTC time.
    let v = values("GPRMC,000001.00,A,4330.0,N,00500.0,E,10.0,90.0,241226,,,A");
    let day = shipcast_ingest::sentence::days_from_civil(2026, 12, 24) as f64 * 86_400.0;
    assert!(v.contains(&Measured::Date { unix: day + 1.0 }), "{v:?}");
    assert!(v.iter().any(|m| matches!(m, Measured::CourseSpeed { cog_deg, sog } if *cog_deg == 90.0 && close(*sog, 10.0 * KNOT))));
    // PASHR's heave is read only when configured, in the sense configured.
    let line = with_checksum("PASHR,000000.000,10.0,T,1.0,-2.0,0.30,0.01,0.01,0.02,1,1");
    let r = parse(&line, &Formats::default()).unwrap().unwrap();
    assert_eq!(r.stamp, Stamp::TimeOfDay(0.0));
    assert_eq!(
        r.values.len(),
        2,
        "no heave unless configured: {:?}",
        r.values
    );
    let down = Formats {
        pashr_heave: PashrHeave::Down,
    };
    let r = parse(&line, &down).unwrap().unwrap();
    assert!(
        matches!(r.values[2], Measured::Heave { z } if (z + 0.3).abs() < 1e-6),
        "{:?}",
        r.values
    );
    // A tag block's c: stamps a sentence that has no time (milliseconds or seconds).
    let tag = "s:HE0001,c:1798000000250,n:7";
    let sum = tag.bytes().fold(0u8, |a, b| a ^ b);
    let r = parse(
        &format!("\\{tag}*{sum:02X}\\{}", with_checksum("HEHDT,12.34,T")),
        &Formats::default(),
    )
    .unwrap()
    .unwrap();
    assert_eq!(
        (r.stamp, r.source.as_deref(), r.line),
        (Stamp::Unix(1_798_000_000.25), Some("HE0001"), Some(7))
    );
}

#[test]
fn each_kind_of_bad_sentence_is_refused_by_kind_naming_what_was_wrong() {
    let f = Formats::default();
    let kind = |line: &str| parse(line, &f).unwrap_err();
    let good = with_checksum("HEHDT,12.34,T");
    let e = kind(&good.replace("12.34", "12.35"));
    assert_eq!(e.kind, Kind::Checksum, "{e}");
    let e = kind("$HEHDT,12.34,T");
    assert_eq!(e.kind, Kind::Truncated, "{e}");
    let e = kind(&with_checksum("HEHDT,12.x4,T"));
    assert_eq!(
        (e.kind, e.what.contains("heading")),
        (Kind::Garbled, true),
        "{e}"
    );
    let e = kind(&with_checksum("HEHDT,412.00,T"));
    assert_eq!(
        (e.kind, e.what.contains("heading = 412")),
        (Kind::OutOfRange, true),
        "{e}"
    );
    let e = kind(&with_checksum("QQHDT,12.34,T"));
    assert_eq!(e.kind, Kind::UnknownTalker, "{e}");
    let e = kind(&with_checksum(
        "GPGGA,123519.00,4330.5,N,00515.2,W,0,0,,,,,,,",
    ));
    assert_eq!(e.kind, Kind::Invalid, "{e}");
    let e = kind(&with_checksum(
        "GPGGA,123519.00,9130.5,N,00515.2,W,1,8,,,,,,,",
    ));
    assert_eq!(
        (e.kind, e.what.contains("latitude")),
        (Kind::OutOfRange, true),
        "{e}"
    );
    let e = kind(&with_checksum("GPGGA,123519.00,4330.5"));
    assert_eq!(e.kind, Kind::Truncated, "{e}");
    let e = kind(&with_checksum(
        "GPGGA,256019.00,4330.5,N,00515.2,W,1,8,,,,,,,",
    ));
    assert_eq!(
        (e.kind, e.what.contains("UTC time")),
        (Kind::OutOfRange, true),
        "{e}"
    );
    let e = kind(&with_checksum("PSXN,23,1.0,abc,3.0,0.1"));
    assert_eq!(
        (e.kind, e.what.contains("pitch")),
        (Kind::Garbled, true),
        "{e}"
    );
    let e = kind("hello");
    assert_eq!(e.kind, Kind::Garbled, "{e}");
    // Well-formed but unused: not an error.
    assert_eq!(parse(&with_checksum("GPGSV,1,1,00"), &f).unwrap(), None);
    assert_eq!(parse(&with_checksum("PSXN,20,0,0,0,0"), &f).unwrap(), None);
}

fn voyage(n: usize) -> Vec<ShipStateJson> {
    // A ship at 10 m/s turning slowly in waves, every 0.5 s; heading through north.
    (0..n)
        .map(|k| {
            let t = k as f64 * 0.5;
            let yaw = yaw_of_heading(350.0) - 0.01 * t;
            ShipStateJson {
                version: shipcast_msg::SHIP_STATE_VERSION,
                seq: k as u64,
                t,
                x: 200.0 + 10.0 * t * 0.3,
                y: -50.0 + 10.0 * t,
                z: 0.8 * (0.7 * t).sin(),
                roll: 0.1 * (0.5 * t).sin(),
                pitch: 0.03 * (0.9 * t).cos(),
                yaw,
                u: 10.0 + 0.2 * (0.6 * t).sin(),
                v: 0.3 * (0.5 * t).cos(),
                w: 0.56 * (0.7 * t).cos(),
                p: 0.05 * (0.5 * t).cos(),
                q: -0.027 * (0.9 * t).sin(),
                r: -0.01,
                rudder: 0.0,
                validity: validity::ALL,
            }
        })
        .collect()
}

fn settings(epoch_ms: i64, datum: Datum) -> IngestSettings {
    IngestSettings {
        time: TimeSettings {
            epoch_unix_s: epoch_ms as f64 / 1000.0,
            ..TimeSettings::default()
        },
        frame: FrameSettings {
            datum_lat_deg: Some(datum.lat_deg),
            datum_lon_deg: Some(datum.lon_deg),
        },
        ..IngestSettings::default()
    }
}

/// The voyage through `suite`'s sensors and back: every state the ingest published, and its
/// counts.
fn round_trip(
    suite: Suite,
    framing: Framing,
    truth: &[ShipStateJson],
) -> (Vec<shipcast_msg::ShipState>, shipcast_ingest::Counts) {
    let epoch_ms = 1_798_000_000_000;
    let datum = Datum::new(43.4, -5.2);
    let mut emitter = Emitter::new(EmitSettings {
        suite,
        framing,
        epoch_unix_ms: epoch_ms,
        datum,
        attitude_hz: 100,
        gnss_hz: 10,
    });
    let mut ingest = Ingest::new(&settings(epoch_ms, datum));
    let mut states = Vec::new();
    for (i, a) in truth.iter().enumerate() {
        for (t, d) in emitter.between(a, truth.get(i + 1)) {
            // Arrival is the sensor's time: the EM 3000 telegram, which has none, is stamped
            // right.
            let out = ingest.datagram(&d, epoch_ms as f64 / 1000.0 + t);
            assert!(out.rejected.is_empty(), "{suite:?}: {:?}", out.rejected);
            states.extend(out.states);
        }
    }
    (states, ingest.counts)
}

#[test]
fn the_simulated_sensors_read_back_to_each_formats_resolution() {
    let truth = voyage(81);
    for (suite, framing) in [
        (Suite::Nmea, Framing::Iec450),
        (Suite::Nmea, Framing::Plain),
        (Suite::Seapath23, Framing::Iec450),
        (Suite::Em3000, Framing::Plain),
    ] {
        let (states, counts) = round_trip(suite, framing, &truth);
        assert_eq!(counts.lost, 0);
        // Every voyage state but the last (whose successor would complete it) and the first
        // (whose rates have no window yet when derived).
        assert!(
            states.len() >= truth.len() - 2,
            "{suite:?}: {} states of {}",
            states.len(),
            truth.len()
        );
        let tol = tolerance(suite, 11.0);
        let mut worst = [0.0f64; 12];
        for s in &states {
            let k = (s.t / 0.5).round() as usize;
            let want = truth[k];
            assert_eq!(s.t, want.t);
            // From the second tick every quantity is there (the first has no window for the
            // rates the EM 3000 suite derives).
            if s.t >= 0.5 {
                assert_eq!(
                    s.validity, 0x3f,
                    "{suite:?} {framing:?} t {}: validity {:#x}",
                    s.t, s.validity
                );
            }
            let bit = [1, 1, 2, 4, 4, 8, 16, 16, 16, 32, 32, 32];
            let got = [
                s.x, s.y, s.z, s.roll, s.pitch, s.yaw, s.u, s.v, s.w, s.p, s.q, s.r,
            ];
            let exp = [
                want.x, want.y, want.z, want.roll, want.pitch, want.yaw, want.u, want.v, want.w,
                want.p, want.q, want.r,
            ];
            assert!(
                s.validity & validity::POSITION_XY != 0 && s.validity & validity::YAW != 0,
                "{suite:?} {framing:?} t {}: validity {:#x}",
                s.t,
                s.validity
            );
            for i in 0..12 {
                if let Some(tol) = tol[i].filter(|_| s.validity & bit[i] != 0) {
                    // Yaw is compared on the circle: the ingest's starts within ±π.
                    let d = got[i] - exp[i];
                    let e = if i == 5 {
                        shipcast_ingest::geo::wrap(d).abs()
                    } else {
                        d.abs()
                    };
                    worst[i] = worst[i].max(e / tol);
                    assert!(
                        e <= tol,
                        "{suite:?} {framing:?} t {}: quantity {i} off by {e} > {tol}",
                        s.t
                    );
                }
            }
        }
        eprintln!("{suite:?} {framing:?}: worst error / half-resolution per quantity {worst:.2?}");
    }
}

#[test]
fn a_sensor_that_falls_silent_makes_states_without_it_then_comes_back() {
    let truth = voyage(41);
    let epoch_ms = 1_798_000_000_000;
    let datum = Datum::new(43.4, -5.2);
    let mut emitter = Emitter::new(EmitSettings {
        suite: Suite::Nmea,
        framing: Framing::Iec450,
        epoch_unix_ms: epoch_ms,
        datum,
        attitude_hz: 100,
        gnss_hz: 10,
    });
    let mut ingest = Ingest::new(&settings(epoch_ms, datum));
    let mut states = Vec::new();
    for (i, a) in truth.iter().enumerate() {
        for (t, d) in emitter.between(a, truth.get(i + 1)) {
            // The GNSS (GGA, VTG, RMC, ZDA) is silent from 5 s to 10 s.
            let gnss = d.windows(3).any(|w| w == b"$GP");
            if gnss && (5.0..10.0).contains(&t) {
                continue;
            }
            states.extend(ingest.datagram(&d, 0.0).states);
        }
    }
    let at = |t: f64| states.iter().find(|s| s.t == t).unwrap();
    assert!(at(4.5).validity & validity::POSITION_XY != 0);
    assert!(
        at(5.5).validity & validity::POSITION_XY != 0,
        "held a second"
    );
    assert_eq!(at(7.0).validity & validity::POSITION_XY, 0, "stale");
    assert!(
        at(7.0).validity & validity::ROLL_PITCH != 0,
        "the rest goes on"
    );
    assert!(at(11.0).validity & validity::POSITION_XY != 0, "back");
    assert_eq!(ingest.counts.went_stale.get("position"), Some(&1));
    // The missing GNSS datagrams show as gaps in its line count.
    assert!(ingest.counts.lost > 100, "{}", ingest.counts.lost);
}

/// A small deterministic generator (xorshift64*).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Mutates `input`: flipped bits, replaced, inserted and deleted bytes, cuts, splices.
fn mutate(rng: &mut Rng, input: &[u8], pool: &[Vec<u8>]) -> Vec<u8> {
    let mut d = input.to_vec();
    for _ in 0..1 + rng.below(4) {
        if d.is_empty() {
            d.push(rng.next() as u8);
        }
        let i = rng.below(d.len());
        match rng.below(7) {
            0 => d[i] ^= 1 << rng.below(8),
            1 => d[i] = rng.next() as u8,
            2 => {
                let bytes = b",*$\\\r\n0-9.E";
                d.insert(i, bytes[rng.below(bytes.len())]);
            }
            3 => {
                d.remove(i);
            }
            4 => d.truncate(i),
            5 => {
                let other = &pool[rng.below(pool.len())];
                let j = rng.below(other.len().max(1));
                d.splice(i.., other[j..].iter().copied());
            }
            _ => d[i] = b"0123456789"[rng.below(10)],
        }
    }
    d
}

#[test]
fn a_million_mutated_sentences_and_telegrams_never_panic_and_never_make_a_bad_state() {
    let truth = voyage(6);
    let mut pool = Vec::new();
    for suite in [Suite::Nmea, Suite::Seapath23, Suite::Em3000] {
        let mut e = Emitter::new(EmitSettings {
            suite,
            framing: Framing::Iec450,
            epoch_unix_ms: 1_798_000_000_000,
            datum: Datum::new(43.4, -5.2),
            attitude_hz: 100,
            gnss_hz: 10,
        });
        pool.extend(
            e.between(&truth[0], Some(&truth[1]))
                .into_iter()
                .map(|(_, d)| d),
        );
    }
    let s = settings(1_798_000_000_000, Datum::new(43.4, -5.2));
    let (mut datagrams, mut stream) = (Ingest::new(&s), Ingest::new(&s));
    let mut rng = Rng(0x5EED_0001);
    let n = 1_000_000;
    let mut states = 0usize;
    for k in 0..n {
        let base = &pool[rng.below(pool.len())];
        let d = mutate(&mut rng, base, &pool);
        let arrival = 1_798_000_000.0 + k as f64 * 1e-3;
        let a = datagrams.datagram(&d, arrival);
        let b = stream.stream(&d, arrival, false);
        for st in a.states.iter().chain(&b.states) {
            // Whatever got through, nothing of a state is out of the ship-state bounds.
            let j = ShipStateJson::from(st);
            assert!(j.validate().is_ok(), "{j:?}: {:?}", j.validate());
            states += 1;
        }
    }
    let c = &datagrams.counts;
    eprintln!(
        "{n} mutated datagrams: {} readings, {} refused {:?}, {} ignored, {states} states",
        c.readings.values().sum::<u64>(),
        c.rejected_total(),
        c.rejected,
        c.ignored
    );
    for kind in [Kind::Checksum, Kind::Truncated, Kind::Garbled] {
        assert!(
            c.rejected.get(kind.name()).copied().unwrap_or(0) > 1000,
            "{kind:?}: {:?}",
            c.rejected
        );
    }
}
