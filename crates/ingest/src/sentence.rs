//! NMEA 0183 sentences (IEC 61162-1; over UDP with the IEC 61162-450 tag block) to
//! [`Reading`]s.
//!
//! The frame — `$`, the address, the fields, the `*hh` checksum, an optional `\…*hh\` tag
//! block — and the standard sentences' fields are parsed by the `nmea-0183-rs` crate; this
//! module checks what that crate is permissive about (a missing checksum, a field that is not
//! a number, a value out of range, an unassigned talker), converts each sentence's units and
//! signs to shipcast's, and decodes the Seapath `$PSXN` sentences, which no crate parses.
//!
//! | sentence | fields used (format's own convention) | becomes |
//! | --- | --- | --- |
//! | GGA | UTC time, latitude, longitude, fix quality (0 = invalid) | position |
//! | RMC | UTC time, status (V = invalid), latitude, longitude, SOG (kn), COG (° true), date | position, course and speed, the date |
//! | VTG | COG (° true), SOG (kn), mode (N = invalid) | course and speed |
//! | VBW | ground longitudinal and transverse speed (kn; transverse positive to **starboard**), status | body speed over ground (sway to port) |
//! | HDT, THS | heading (° true; THS mode V = invalid) | heading |
//! | ROT | rate of turn (°/min, positive to **starboard**), status | yaw rate (positive to port) |
//! | ZDA | UTC time, day, month, year | the date |
//! | PASHR | UTC time, heading, roll (positive port side up), pitch (positive bow up), field 6 per `[formats] pashr_heave` | attitude, heading, heave |
//! | PSXN,23 | roll (positive port up), pitch (positive bow up), heading, heave (m, **positive down**) | attitude, heading, heave |
//! | PSXN,24 | roll, pitch, yaw rates (°/s, same senses; yaw clockwise), vertical velocity (m/s, **positive down**) | rates, vertical velocity |
//!
//! Sources: IEC 61162-1 (NMEA 0183 4.10) sentence tables as the crate documents them; the
//! Seapath 200/300 manuals' PSXN tables (pynmea2's `types/proprietary/sxn.py` lists the same
//! fields); Applanix POS MV and Trimble for PASHR (field 6 is heave on POS MV and NovAtel,
//! reserved on Trimble: the ingest assumes nothing unless told, docs/sensors.md).

use nmea_0183_rs::nmea::{Gga, Hdt, Pashr, Rmc, Rot, Ths, Vbw, Vtg, Zda, ddmm_to_decimal};
use nmea_0183_rs::{FrameError, NmeaFrame, parse_frame};
use serde::{Deserialize, Serialize};

use crate::reading::{Kind, Measured, Reading, Rejected, Stamp, within};

/// One knot in m/s.
pub const KNOT: f64 = 1852.0 / 3600.0;

/// What PASHR's sixth field is on the sensor at hand.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum PashrHeave {
    /// Heave positive up.
    Up,
    /// Heave positive down.
    Down,
    /// Reserved (Trimble) or unknown: not read.
    #[default]
    Reserved,
}

/// The per-format choices a sensor's manual settles (`[formats]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Formats {
    /// PASHR field 6: `"up"` (POS MV, NovAtel as documented by them), `"down"`, or
    /// `"reserved"` (Trimble; the default: heave is not taken from PASHR unless configured).
    pub pashr_heave: PashrHeave,
}

/// Talker identifiers IEC 61162-1 assigns (proprietary `P…` sentences have none).
const TALKERS: &[&str] = &[
    "AB", "AD", "AG", "AI", "AN", "AP", "AR", "AS", "AT", "AX", "BD", "BI", "BN", "CA", "CD", "CR",
    "CS", "CT", "CV", "CX", "DE", "DF", "DU", "EC", "EI", "EP", "ER", "FD", "FE", "FR", "FS", "GA",
    "GB", "GI", "GL", "GN", "GP", "GQ", "HC", "HD", "HE", "HF", "HN", "HS", "II", "IN", "JA", "JB",
    "JC", "JD", "JE", "JF", "JG", "JH", "JI", "JJ", "JK", "JL", "JM", "JN", "JO", "JP", "LC", "MX",
    "NL", "NV", "NW", "QZ", "RA", "RB", "RC", "RI", "SD", "SG", "SI", "SN", "SP", "SS", "ST", "TC",
    "TI", "U0", "U1", "U2", "U3", "U4", "U5", "U6", "U7", "U8", "U9", "UP", "VA", "VD", "VM", "VR",
    "VS", "VW", "WD", "WI", "WL", "YX", "ZA", "ZC", "ZQ", "ZV",
];

fn frame_error(e: FrameError) -> Rejected {
    let kind = match e {
        FrameError::BadChecksum { .. } | FrameError::BadTagChecksum { .. } => Kind::Checksum,
        FrameError::TooShort | FrameError::Empty => Kind::Truncated,
        _ => Kind::Garbled,
    };
    Rejected::new(kind, format!("not a sentence: {e}"))
}

/// The fields of one frame, with the checks the crate's permissive parse leaves out.
struct Fields<'a> {
    name: &'static str,
    raw: &'a [&'a str],
}

impl Fields<'_> {
    /// Fails unless the sentence has at least `n` fields.
    fn at_least(&self, n: usize) -> Result<(), Rejected> {
        if self.raw.len() < n {
            return Err(Rejected::new(
                Kind::Truncated,
                format!(
                    "{}: {} fields, expected at least {n}",
                    self.name,
                    self.raw.len()
                ),
            ));
        }
        Ok(())
    }

    /// The typed value of field `i` (`field` names it), or an error if the field is there but
    /// did not parse (the crate makes that `None` as it does an empty field).
    fn value<T>(&self, i: usize, field: &str, typed: Option<T>) -> Result<Option<T>, Rejected> {
        match (typed, self.raw.get(i)) {
            (Some(v), _) => Ok(Some(v)),
            (None, Some(s)) if !s.trim().is_empty() => Err(Rejected::new(
                Kind::Garbled,
                format!(
                    "{}: {field} (field {}) = {s:?} is not a valid value",
                    self.name,
                    i + 1
                ),
            )),
            (None, _) => Ok(None),
        }
    }

    /// Like [`Fields::value`], for a field that must be there.
    fn need<T>(&self, i: usize, field: &str, typed: Option<T>) -> Result<T, Rejected> {
        self.value(i, field, typed)?.ok_or_else(|| {
            Rejected::new(
                Kind::Truncated,
                format!("{}: {field} (field {}) is empty", self.name, i + 1),
            )
        })
    }

    /// Field `i` as a number (own parse: the PSXN sentences).
    fn number(&self, i: usize, field: &str) -> Result<f64, Rejected> {
        let typed = self
            .raw
            .get(i)
            .and_then(|s| s.trim().parse::<f64>().ok())
            .filter(|v| v.is_finite());
        self.need(i, field, typed)
    }

    /// Fails with [`Kind::Invalid`] when the status field `i` is present and not `ok`.
    fn status(
        &self,
        i: usize,
        field: &str,
        typed: Option<char>,
        ok: &[char],
    ) -> Result<(), Rejected> {
        match self.value(i, field, typed)? {
            Some(c) if !ok.contains(&c) => Err(Rejected::new(
                Kind::Invalid,
                format!(
                    "{}: {field} is {c:?}: the sensor marks the data invalid",
                    self.name
                ),
            )),
            _ => Ok(()),
        }
    }
}

/// Seconds since midnight of an `hhmmss[.sss]` field.
fn time_of_day(name: &str, s: &str) -> Result<f64, Rejected> {
    let bad = || {
        Rejected::new(
            Kind::Garbled,
            format!("{name}: UTC time {s:?} is not hhmmss.ss"),
        )
    };
    if s.len() < 6 || !s.as_bytes()[..6].iter().all(u8::is_ascii_digit) {
        return Err(bad());
    }
    let h: f64 = s[0..2].parse().map_err(|_| bad())?;
    let m: f64 = s[2..4].parse().map_err(|_| bad())?;
    let sec: f64 = s[4..].parse().map_err(|_| bad())?;
    if h >= 24.0 || m >= 60.0 || !(0.0..61.0).contains(&sec) {
        return Err(Rejected::new(
            Kind::OutOfRange,
            format!("{name}: UTC time {s:?} is not a time of day"),
        ));
    }
    Ok(h * 3600.0 + m * 60.0 + sec)
}

/// Days from 1970-01-01 to the civil date (proleptic Gregorian).
pub fn days_from_civil(y: i64, m: u32, d: u32) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let m = i64::from(m);
    let doy = (153 * (if m > 2 { m - 3 } else { m + 9 }) + 2) / 5 + i64::from(d) - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

fn date_unix(name: &str, y: i64, m: u32, d: u32) -> Result<f64, Rejected> {
    if !(1..=12).contains(&m) || !(1..=31).contains(&d) || !(1980..=2200).contains(&y) {
        return Err(Rejected::new(
            Kind::OutOfRange,
            format!("{name}: date {y:04}-{m:02}-{d:02} is not a date"),
        ));
    }
    Ok(days_from_civil(y, m, d) as f64 * 86_400.0)
}

/// Signed decimal degrees of an NMEA `(d)ddmm.mmmm` field and its hemisphere letter.
fn coordinate(
    f: &Fields,
    i: usize,
    field: &str,
    value: Option<f64>,
    hemi: Option<char>,
    letters: [char; 2],
    max: f64,
) -> Result<f64, Rejected> {
    let ddmm = f.need(i, field, value)?;
    let minutes = ddmm - (ddmm / 100.0).floor() * 100.0;
    if ddmm < 0.0 || minutes >= 60.0 {
        return Err(Rejected::new(
            Kind::OutOfRange,
            format!("{}: {field} {ddmm} is not (d)ddmm.mmmm", f.name),
        ));
    }
    let deg = within(f.name, field, ddmm_to_decimal(ddmm), 0.0, max)?;
    match f.need(i + 1, &format!("{field} hemisphere"), hemi)? {
        c if c == letters[0] => Ok(deg),
        c if c == letters[1] => Ok(-deg),
        c => Err(Rejected::new(
            Kind::Garbled,
            format!(
                "{}: {field} hemisphere {c:?} is not {} or {}",
                f.name, letters[0], letters[1]
            ),
        )),
    }
}

fn position(
    f: &Fields,
    i: usize,
    lat: Option<f64>,
    ns: Option<char>,
    lon: Option<f64>,
    ew: Option<char>,
) -> Result<Measured, Rejected> {
    Ok(Measured::Position {
        lat_deg: coordinate(f, i, "latitude", lat, ns, ['N', 'S'], 90.0)?,
        lon_deg: coordinate(f, i + 2, "longitude", lon, ew, ['E', 'W'], 180.0)?,
    })
}

/// A field `nmea-0183-rs` gives as `f32`, as the decimal the sentence wrote: the shortest
/// decimal that is that `f32` (what the sender wrote, for the 7 significant digits any of these
/// fields has) read as `f64`. `f64::from` would keep the `f32`'s binary error: 19.438 kn becomes
/// 19.4379997253 kn, 1.4e-7 m/s off, on top of the sender's own rounding to half of VBW's
/// 0.001 kn step (found by `tests/ingest.rs`: 0.0002573 m/s off where the step allows 0.0002572).
fn widen(x: f32) -> f64 {
    x.to_string().parse().unwrap_or(f64::from(x))
}

fn heading(f: &Fields, i: usize, value: Option<f32>) -> Result<Measured, Rejected> {
    let deg = f.need(i, "heading", value)?;
    Ok(Measured::Heading {
        deg: within(f.name, "heading", widen(deg), 0.0, 360.0)?,
    })
}

/// Decodes one sentence (a line, with or without its tag block and line end). `Ok(None)`: a
/// well-formed sentence the ingest does not use (GSV, TXT, PSXN,20, …).
pub fn parse(line: &str, formats: &Formats) -> Result<Option<Reading>, Rejected> {
    let frame: NmeaFrame = parse_frame(line).map_err(frame_error)?;
    let sentence = line.trim().rsplit('\\').next().unwrap_or_default();
    let Some(star) = sentence.rfind('*') else {
        return Err(Rejected::new(
            Kind::Truncated,
            format!(
                "{}{}: no checksum (cut short?)",
                frame.talker, frame.sentence_type
            ),
        ));
    };
    if sentence.len() < star + 3 {
        return Err(Rejected::new(Kind::Truncated, "a checksum cut short"));
    }
    if frame.prefix != '$' {
        return Ok(None); // AIS and other encapsulated sentences
    }
    if !frame.talker.is_empty() && !TALKERS.contains(&frame.talker) {
        return Err(Rejected::new(
            Kind::UnknownTalker,
            format!(
                "{}{}: talker {:?} is not one IEC 61162-1 assigns",
                frame.talker, frame.sentence_type, frame.talker
            ),
        ));
    }
    let (mut source, mut line_no, mut tag_unix) = (None, None, None);
    for tag in frame.tag_block.unwrap_or_default().split(',') {
        match tag.split_once(':') {
            Some(("s", s)) => source = Some(s.to_owned()),
            Some(("n", n)) => line_no = n.parse().ok(),
            // UNIX time, in seconds or (as most senders do) milliseconds.
            Some(("c", c)) => {
                tag_unix = c
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite() && *v > 0.0)
                    .map(|v| if v > 1e11 { v * 1e-3 } else { v });
            }
            _ => {}
        }
    }
    let mut r = match decode(&frame, formats)? {
        Some(r) => r,
        None => return Ok(None),
    };
    if r.stamp == Stamp::None
        && let Some(unix) = tag_unix
    {
        r.stamp = Stamp::Unix(unix);
    }
    r.source = source;
    r.line = line_no;
    r.sent_unix = tag_unix;
    Ok(Some(r))
}

fn reading(
    format: &'static str,
    stamp: Stamp,
    values: Vec<Measured>,
) -> Result<Option<Reading>, Rejected> {
    Ok(Some(Reading::new(format, stamp, values)))
}

/// The reading of a frame of a known sentence type; `None` for one that is not read.
fn decode(frame: &NmeaFrame, formats: &Formats) -> Result<Option<Reading>, Rejected> {
    let raw = &frame.fields[..];
    match frame.sentence_type {
        "GGA" => gga(raw),
        "RMC" => rmc(raw),
        "VTG" => vtg(raw),
        "VBW" => vbw(raw),
        "HDT" => hdt(raw),
        "THS" => ths(raw),
        "ROT" => rot(raw),
        "ZDA" => zda(raw),
        "PASHR" => pashr(raw, formats),
        "PSXN" => psxn(raw),
        _ => Ok(None),
    }
}

/// GGA: position fix: time, position (rejected without a fix).
fn gga(raw: &[&str]) -> Result<Option<Reading>, Rejected> {
    let f = Fields { name: "GGA", raw };
    f.at_least(6)?;
    let s = Gga::parse(raw);
    let time = time_of_day("GGA", &f.need(0, "UTC time", s.time.clone())?)?;
    if f.need(5, "fix quality", s.quality)? == 0 {
        return Err(Rejected::new(Kind::Invalid, "GGA: fix quality 0 (no fix)"));
    }
    let p = position(&f, 1, s.lat, s.ns, s.lon, s.ew)?;
    reading("GGA", Stamp::TimeOfDay(time), vec![p])
}

/// RMC: recommended minimum: time, position, course and speed over ground, date.
fn rmc(raw: &[&str]) -> Result<Option<Reading>, Rejected> {
    let f = Fields { name: "RMC", raw };
    f.at_least(9)?;
    let s = Rmc::parse(raw);
    let time = time_of_day("RMC", &f.need(0, "UTC time", s.time.clone())?)?;
    f.status(1, "status", s.status, &['A'])?;
    let mut values = vec![position(&f, 2, s.lat, s.ns, s.lon, s.ew)?];
    let sog = f.value(6, "speed over ground", s.sog)?;
    let cog = f.value(7, "course over ground", s.cog)?;
    if let (Some(sog), Some(cog)) = (sog, cog) {
        values.push(Measured::CourseSpeed {
            cog_deg: within("RMC", "course over ground", widen(cog), 0.0, 360.0)?,
            sog: within("RMC", "speed over ground", widen(sog), 0.0, 90.0)? * KNOT,
        });
    }
    if let Some(d) = f.value(8, "date", s.date.clone())? {
        let bad = || Rejected::new(Kind::Garbled, format!("RMC: date {d:?} is not ddmmyy"));
        if d.len() != 6 || !d.bytes().all(|b| b.is_ascii_digit()) {
            return Err(bad());
        }
        let (dd, mm, yy): (u32, u32, i64) = (
            d[0..2].parse().map_err(|_| bad())?,
            d[2..4].parse().map_err(|_| bad())?,
            d[4..6].parse().map_err(|_| bad())?,
        );
        let year = if yy < 80 { 2000 + yy } else { 1900 + yy };
        values.push(Measured::Date {
            unix: date_unix("RMC", year, mm, dd)? + time,
        });
    }
    reading("RMC", Stamp::TimeOfDay(time), values)
}

/// VTG: course and speed over ground.
fn vtg(raw: &[&str]) -> Result<Option<Reading>, Rejected> {
    let f = Fields { name: "VTG", raw };
    f.at_least(5)?;
    let s = Vtg::parse(raw);
    f.status(8, "mode", s.mode, &['A', 'D', 'P', 'R', 'F', 'E', 'M', 'S'])?;
    let cog = f.need(0, "course over ground", s.course_true)?;
    let sog = f.need(4, "speed over ground", s.speed_kts)?;
    reading(
        "VTG",
        Stamp::None,
        vec![Measured::CourseSpeed {
            cog_deg: within("VTG", "course over ground", widen(cog), 0.0, 360.0)?,
            sog: within("VTG", "speed over ground", widen(sog), 0.0, 90.0)? * KNOT,
        }],
    )
}

/// VBW: ground speed along and across the hull (the transverse one's sign turned to the body
/// frame's).
fn vbw(raw: &[&str]) -> Result<Option<Reading>, Rejected> {
    let f = Fields { name: "VBW", raw };
    f.at_least(6)?;
    let s = Vbw::parse(raw);
    f.status(5, "ground speed status", s.ground_spd_status, &['A'])?;
    let u = f.need(3, "longitudinal ground speed", s.long_ground_spd)?;
    let v = f.need(4, "transverse ground speed", s.trans_ground_spd)?;
    reading(
        "VBW",
        Stamp::None,
        vec![Measured::BodyGroundSpeed {
            u: within("VBW", "longitudinal ground speed", widen(u), -90.0, 90.0)? * KNOT,
            v: -within("VBW", "transverse ground speed", widen(v), -90.0, 90.0)? * KNOT,
        }],
    )
}

/// HDT: true heading.
fn hdt(raw: &[&str]) -> Result<Option<Reading>, Rejected> {
    let f = Fields { name: "HDT", raw };
    f.at_least(1)?;
    reading(
        "HDT",
        Stamp::None,
        vec![heading(&f, 0, Hdt::parse(raw).heading_true)?],
    )
}

/// THS: true heading with its mode.
fn ths(raw: &[&str]) -> Result<Option<Reading>, Rejected> {
    let f = Fields { name: "THS", raw };
    f.at_least(2)?;
    let s = Ths::parse(raw);
    f.status(1, "mode", s.mode, &['A', 'E', 'M', 'S'])?;
    reading("THS", Stamp::None, vec![heading(&f, 0, s.heading_true)?])
}

/// ROT: rate of turn (°/min; its sign turned to the body frame's).
fn rot(raw: &[&str]) -> Result<Option<Reading>, Rejected> {
    let f = Fields { name: "ROT", raw };
    f.at_least(2)?;
    let s = Rot::parse(raw);
    f.status(1, "status", s.valid, &['A'])?;
    let rot = f.need(0, "rate of turn", s.rate_of_turn)?;
    let rot = within("ROT", "rate of turn", widen(rot), -3600.0, 3600.0)?;
    reading(
        "ROT",
        Stamp::None,
        vec![Measured::YawRate {
            r: -(rot / 60.0).to_radians(),
        }],
    )
}

/// ZDA: time and date.
fn zda(raw: &[&str]) -> Result<Option<Reading>, Rejected> {
    let f = Fields { name: "ZDA", raw };
    f.at_least(4)?;
    let s = Zda::parse(raw);
    let time = time_of_day("ZDA", &f.need(0, "UTC time", s.time.clone())?)?;
    let day = f.need(1, "day", s.day)?;
    let month = f.need(2, "month", s.month)?;
    let year = f.need(3, "year", s.year)?;
    let unix = date_unix("ZDA", i64::from(year), u32::from(month), u32::from(day))? + time;
    reading("ZDA", Stamp::TimeOfDay(time), vec![Measured::Date { unix }])
}

/// PASHR: attitude and heave (its sign by `[sensors] pashr_heave`).
fn pashr(raw: &[&str], formats: &Formats) -> Result<Option<Reading>, Rejected> {
    let f = Fields { name: "PASHR", raw };
    f.at_least(6)?;
    let s = Pashr::parse(raw);
    let time = time_of_day("PASHR", &f.need(0, "UTC time", s.time.clone())?)?;
    let roll = widen(f.need(3, "roll", s.roll)?);
    let pitch = widen(f.need(4, "pitch", s.pitch)?);
    let mut values = vec![
        heading(&f, 1, s.heading)?,
        Measured::Attitude {
            roll: within("PASHR", "roll", roll, -90.0, 90.0)?.to_radians(),
            pitch: -within("PASHR", "pitch", pitch, -90.0, 90.0)?.to_radians(),
        },
    ];
    let sense = match formats.pashr_heave {
        PashrHeave::Up => Some(1.0),
        PashrHeave::Down => Some(-1.0),
        PashrHeave::Reserved => None,
    };
    if let Some(sense) = sense
        && let Some(h) = f.value(5, "heave", s.heave)?
    {
        values.push(Measured::Heave {
            z: sense * within("PASHR", "heave", widen(h), -100.0, 100.0)?,
        });
    }
    reading("PASHR", Stamp::TimeOfDay(time), values)
}

/// PSXN: Kongsberg Seatex proprietary: 23 attitude and heave, 24 rates and vertical velocity (others ignored).
fn psxn(raw: &[&str]) -> Result<Option<Reading>, Rejected> {
    let f = Fields { name: "PSXN", raw };
    f.at_least(1)?;
    match raw[0].trim() {
        "23" => {
            let f = Fields {
                name: "PSXN,23",
                raw,
            };
            f.at_least(5)?;
            let roll = within(f.name, "roll", f.number(1, "roll")?, -90.0, 90.0)?;
            let pitch = within(f.name, "pitch", f.number(2, "pitch")?, -90.0, 90.0)?;
            let head = within(f.name, "heading", f.number(3, "heading")?, 0.0, 360.0)?;
            let heave = within(f.name, "heave", f.number(4, "heave")?, -100.0, 100.0)?;
            reading(
                "PSXN,23",
                Stamp::None,
                vec![
                    Measured::Attitude {
                        roll: roll.to_radians(),
                        pitch: -pitch.to_radians(),
                    },
                    Measured::Heading { deg: head },
                    Measured::Heave { z: -heave },
                ],
            )
        }
        "24" => {
            let f = Fields {
                name: "PSXN,24",
                raw,
            };
            f.at_least(5)?;
            let rate = |i, name| -> Result<f64, Rejected> {
                Ok(within(f.name, name, f.number(i, name)?, -572.0, 572.0)?.to_radians())
            };
            let (p, q, yaw) = (
                rate(1, "roll rate")?,
                rate(2, "pitch rate")?,
                rate(3, "yaw rate")?,
            );
            let w = within(
                f.name,
                "vertical velocity",
                f.number(4, "vertical velocity")?,
                -50.0,
                50.0,
            )?;
            reading(
                "PSXN,24",
                Stamp::None,
                vec![
                    Measured::RollPitchRate { p, q: -q },
                    Measured::YawRate { r: -yaw },
                    Measured::VerticalVelocity { w: -w },
                ],
            )
        }
        _ => Ok(None),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_field_read_as_f32_is_widened_to_the_decimal_it_was_written_as() {
        for text in ["19.438", "359.99", "0.001", "-12.345", "89.999"] {
            let f: f32 = text.parse().unwrap();
            assert_eq!(widen(f), text.parse::<f64>().unwrap(), "{text}");
        }
        let body = "VDVBW,,,V,19.438,-0.125,A";
        let sum = body.bytes().fold(0u8, |a, b| a ^ b);
        let line = format!("${body}*{sum:02X}");
        let r = parse(&line, &Formats::default()).unwrap().unwrap();
        assert_eq!(
            r.values,
            vec![Measured::BodyGroundSpeed {
                u: 19.438 * KNOT,
                v: 0.125 * KNOT
            }]
        );
    }
}
