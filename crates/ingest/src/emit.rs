//! The simulator's sensors: a voyage's ship states written as the sentences and telegrams a
//! ship's GNSS, gyro, speed log and motion sensor send, at their own rates, each with its own
//! time — what `shipcast replay --nmea` sends over UDP so that the whole chain (sensors →
//! `shipcast ingest` → `shipcast serve`) runs as on board.
//!
//! Between two of the voyage's states (0.5 s apart) the truth is interpolated linearly; at the
//! voyage's own times every sensor's message is exactly the truth to the format's resolution
//! (a 100 Hz and a 10 Hz grid both hold every 0.5 s tick), which is what the end-to-end test
//! compares. The suites ([`Suite`]):
//!
//! | suite | messages (rate) |
//! | --- | --- |
//! | `nmea` | GGA, VTG (GNSS, `gnss_hz`); RMC, ZDA (1 Hz); HDT, ROT (gyro, `gnss_hz`); VBW (speed log, `gnss_hz`); PSXN,23 and PSXN,24 (motion sensor, `attitude_hz`) |
//! | `seapath23` | Seapath binary 23 (`attitude_hz`): position, velocity, attitude, heading, heave and rates in one telegram; GGA and RMC (1 Hz) beside it |
//! | `em3000` | EM Attitude 3000 (`attitude_hz`: no time in it, so arrival-stamped); GGA, VTG, HDT, ROT (`gnss_hz`) |
//!
//! With the IEC 61162-450 framing each sentence goes in its own datagram with the `UdPbC\0`
//! header and a tag block (`s:` the sending station, `c:` the UTC time in ms, `n:` the line
//! count); plain, the sentences of one instant share a datagram. Telegrams go one per
//! datagram.

use serde::{Deserialize, Serialize};
use shipcast_msg::ShipStateJson;

use crate::binary::{Em3000, Seapath23};
use crate::frames::IEC_450_HEADER;
use crate::geo::{Datum, heading_of_yaw};
use crate::sentence::KNOT;

/// Which sensors the simulated ship carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Suite {
    #[default]
    Nmea,
    Seapath23,
    Em3000,
}

impl std::str::FromStr for Suite {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "nmea" => Ok(Suite::Nmea),
            "seapath23" => Ok(Suite::Seapath23),
            "em3000" => Ok(Suite::Em3000),
            _ => Err(format!("{s:?}: expected nmea, seapath23 or em3000")),
        }
    }
}

/// How sentences are put in datagrams.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Framing {
    /// IEC 61162-450: header, tag block, one sentence per datagram.
    #[default]
    Iec450,
    /// Plain NMEA over UDP: the sentences of one instant in one datagram.
    Plain,
}

impl std::str::FromStr for Framing {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "450" | "iec450" => Ok(Framing::Iec450),
            "plain" => Ok(Framing::Plain),
            _ => Err(format!("{s:?}: expected 450 or plain")),
        }
    }
}

/// The simulated sensors' settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmitSettings {
    pub suite: Suite,
    pub framing: Framing,
    /// UTC of data time 0, whole milliseconds since 1970.
    pub epoch_unix_ms: i64,
    /// Where the voyage's earth origin lies (its x east, y north).
    pub datum: Datum,
    /// Motion sensor rate (Hz; divides 1000).
    pub attitude_hz: u32,
    /// GNSS, gyro and speed log rate (Hz; divides 1000).
    pub gnss_hz: u32,
}

impl EmitSettings {
    /// Checks the rates.
    pub fn check(&self) -> Result<(), String> {
        for (name, hz) in [
            ("attitude rate", self.attitude_hz),
            ("GNSS rate", self.gnss_hz),
        ] {
            if hz == 0 || 1000 % hz != 0 {
                return Err(format!(
                    "{name} {hz} Hz must divide 1000 (1, 2, 5, 10, 20, 25, 50, 100, …)"
                ));
            }
        }
        Ok(())
    }
}

/// One datagram to send: its data time and bytes.
pub type Datagram = (f64, Vec<u8>);

/// The sensors' writer.
#[derive(Debug, Clone)]
pub struct Emitter {
    s: EmitSettings,
    /// IEC 61162-450 line count per sending station.
    lines: [u64; 4],
}

/// The voyage's truth at data time `t` (ms), between `a` and `b`.
fn truth_at(a: &ShipStateJson, b: Option<&ShipStateJson>, t: f64) -> ShipStateJson {
    let Some(b) = b.filter(|b| b.t > a.t) else {
        return *a;
    };
    let f = ((t - a.t) / (b.t - a.t)).clamp(0.0, 1.0);
    let l = |x: f64, y: f64| x + f * (y - x);
    ShipStateJson {
        t,
        x: l(a.x, b.x),
        y: l(a.y, b.y),
        z: l(a.z, b.z),
        roll: l(a.roll, b.roll),
        pitch: l(a.pitch, b.pitch),
        yaw: l(a.yaw, b.yaw),
        u: l(a.u, b.u),
        v: l(a.v, b.v),
        w: l(a.w, b.w),
        p: l(a.p, b.p),
        q: l(a.q, b.q),
        r: l(a.r, b.r),
        rudder: l(a.rudder, b.rudder),
        ..*a
    }
}

/// `hhmmss.` with `decimals` decimals of the UTC time of day of `unix_ms`.
fn hhmmss(unix_ms: i64, decimals: usize) -> String {
    let day_ms = unix_ms.rem_euclid(86_400_000);
    let (h, m) = (day_ms / 3_600_000, (day_ms / 60_000) % 60);
    let s = (day_ms % 60_000) as f64 / 1000.0;
    format!("{h:02}{m:02}{s:0w$.decimals$}", w = decimals + 3)
}

/// `ddmmyy` of `unix_ms`.
fn ddmmyy(unix_ms: i64) -> (u32, u32, i64) {
    // Civil from days (the inverse of sentence::days_from_civil).
    let z = unix_ms.div_euclid(86_400_000) + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (d, m, y)
}

/// `(d)ddmm.mmmmmm` and the hemisphere letter.
fn ddmm(deg: f64, width: usize, letters: [char; 2]) -> (String, char) {
    let letter = if deg < 0.0 { letters[1] } else { letters[0] };
    let a = deg.abs();
    let mut d = a.floor();
    let mut min = (a - d) * 60.0;
    if (min * 1e6).round() >= 60e6 {
        d += 1.0;
        min = 0.0;
    }
    (format!("{:0width$}{:09.6}", d as u32, min), letter)
}

impl Emitter {
    pub fn new(s: EmitSettings) -> Self {
        Self { s, lines: [0; 4] }
    }

    /// Every datagram due in `[a.t, b.t)` (only at `a.t` when `b` is `None`), in time order.
    pub fn between(&mut self, a: &ShipStateJson, b: Option<&ShipStateJson>) -> Vec<Datagram> {
        let ms = |t: f64| (t * 1000.0).round() as i64;
        let (start, end) = (ms(a.t), b.map_or(ms(a.t) + 1, |b| ms(b.t)));
        let (att_step, gnss_step) = (
            1000 / i64::from(self.s.attitude_hz),
            1000 / i64::from(self.s.gnss_hz),
        );
        let mut out = Vec::new();
        let step = gcd(att_step, gnss_step);
        let mut t_ms = start.div_euclid(step) * step;
        if t_ms < start {
            t_ms += step;
        }
        while t_ms < end {
            let t = t_ms as f64 / 1000.0;
            let truth = truth_at(a, b, t);
            let at = self.instant(
                &truth,
                t_ms,
                t_ms % att_step == 0,
                t_ms % gnss_step == 0,
                t_ms % 1000 == 0,
            );
            out.extend(at.into_iter().map(|d| (t, d)));
            t_ms += step;
        }
        out
    }

    /// The datagrams of one instant `t_ms` (data time, ms): the sentences due then, framed,
    /// and the motion sensor's binary telegram when `attitude` is due.
    fn instant(
        &mut self,
        s: &ShipStateJson,
        t_ms: i64,
        attitude: bool,
        gnss: bool,
        second: bool,
    ) -> Vec<Vec<u8>> {
        let at = At::of(s, &self.s.datum, self.s.epoch_unix_ms + t_ms);
        let lines = sentences(self.s.suite, s, &at, attitude, gnss, second);
        let mut out = self.framed(lines, at.unix_ms);
        if attitude && let Some(t) = telegram(self.s.suite, s, &at) {
            out.push(t);
        }
        out
    }

    /// The sentences `(station, talker, sentence)` of one instant in datagrams, by the framing.
    fn framed(&mut self, lines: Vec<(usize, &'static str, String)>, unix_ms: i64) -> Vec<Vec<u8>> {
        match self.s.framing {
            Framing::Iec450 => lines
                .into_iter()
                .map(|(station, talker, line)| {
                    self.lines[station] = self.lines[station] % 999 + 1;
                    let src = match station {
                        0 => "GP0001".to_owned(),
                        1 => "HE0001".to_owned(),
                        2 => "VD0001".to_owned(),
                        _ => format!("{}0001", if talker.is_empty() { "SN" } else { talker }),
                    };
                    let tag = format!("s:{src},c:{unix_ms},n:{}", self.lines[station]);
                    let sum = tag.bytes().fold(0u8, |a, b| a ^ b);
                    let mut d = IEC_450_HEADER.to_vec();
                    d.extend(format!("\\{tag}*{sum:02X}\\{line}").bytes());
                    d
                })
                .collect(),
            Framing::Plain if lines.is_empty() => vec![],
            Framing::Plain => vec![lines.iter().flat_map(|(_, _, l)| l.bytes()).collect()],
        }
    }
}

/// What every message of one instant is made from: the time and the ship's geodetic position,
/// heading and velocity over ground.
struct At {
    unix_ms: i64,
    lat: f64,
    lon: f64,
    /// True heading (deg).
    heading: f64,
    /// Velocity east and north (m/s).
    ve: f64,
    vn: f64,
    /// Speed (m/s) and course (deg) over ground.
    sog: f64,
    cog: f64,
}

impl At {
    fn of(s: &ShipStateJson, datum: &Datum, unix_ms: i64) -> Self {
        let (lat, lon) = datum.to_geodetic(s.x, s.y);
        let (sy, cy) = s.yaw.sin_cos();
        let (ve, vn) = (s.u * cy - s.v * sy, s.u * sy + s.v * cy);
        Self {
            unix_ms,
            lat,
            lon,
            heading: heading_of_yaw(s.yaw),
            ve,
            vn,
            sog: ve.hypot(vn),
            cog: ve.atan2(vn).to_degrees().rem_euclid(360.0),
        }
    }
}

/// The sentences `(station, talker, sentence)` the `suite` sends at one instant: GNSS, gyro and
/// speed log when `gnss` is due, RMC and ZDA on the `second`, the motion sensor's PSXN when
/// `attitude` is (the `nmea` suite; the others send their attitude as telegrams).
fn sentences(
    suite: Suite,
    s: &ShipStateJson,
    at: &At,
    attitude: bool,
    gnss: bool,
    second: bool,
) -> Vec<(usize, &'static str, String)> {
    let mut lines = Vec::new();
    let (heading, knots) = (at.heading, at.sog / KNOT);
    match suite {
        Suite::Nmea | Suite::Em3000 => {
            if gnss {
                lines.push((0, "GP", gga(at)));
                let f = [
                    format!("{:.2}", at.cog),
                    "T".into(),
                    String::new(),
                    "M".into(),
                    format!("{knots:.3}"),
                    "N".into(),
                    format!("{:.3}", at.sog * 3.6),
                    "K".into(),
                    "R".into(),
                ];
                lines.push((0, "GP", sentence("GP", "VTG", &f)));
                let hdt = [format!("{heading:.2}"), "T".into()];
                lines.push((1, "HE", sentence("HE", "HDT", &hdt)));
                let rot = -s.r.to_degrees() * 60.0;
                lines.push((
                    1,
                    "HE",
                    sentence("HE", "ROT", &[format!("{rot:.2}"), "A".into()]),
                ));
            }
            if gnss && suite == Suite::Nmea {
                let f = [
                    String::new(),
                    String::new(),
                    "V".into(),
                    format!("{:.3}", s.u / KNOT),
                    format!("{:.3}", -s.v / KNOT),
                    "A".into(),
                ];
                lines.push((2, "VD", sentence("VD", "VBW", &f)));
            }
            if second {
                lines.push((0, "GP", rmc(at)));
                let (d, m, y) = ddmmyy(at.unix_ms);
                let f = [
                    hhmmss(at.unix_ms, 2),
                    format!("{d:02}"),
                    format!("{m:02}"),
                    format!("{y:04}"),
                    "00".into(),
                    "00".into(),
                ];
                lines.push((0, "GP", sentence("GP", "ZDA", &f)));
            }
            if attitude && suite == Suite::Nmea {
                let f23 = [
                    "23".into(),
                    format!("{:.2}", s.roll.to_degrees()),
                    format!("{:.2}", -s.pitch.to_degrees()),
                    format!("{heading:.2}"),
                    format!("{:.2}", -s.z),
                ];
                lines.push((3, "", sentence("", "PSXN", &f23)));
                let f24 = [
                    "24".into(),
                    format!("{:.2}", s.p.to_degrees()),
                    format!("{:.2}", -s.q.to_degrees()),
                    format!("{:.2}", -s.r.to_degrees()),
                    format!("{:.2}", -s.w),
                ];
                lines.push((3, "", sentence("", "PSXN", &f24)));
            }
        }
        Suite::Seapath23 => {
            if second {
                lines.push((0, "GP", gga(at)));
                lines.push((0, "GP", rmc(at)));
            }
        }
    }
    lines
}

/// The GNSS position fix (GGA) of one instant.
fn gga(at: &At) -> String {
    let (la, ns) = ddmm(at.lat, 2, ['N', 'S']);
    let (lo, ew) = ddmm(at.lon, 3, ['E', 'W']);
    let f = [
        hhmmss(at.unix_ms, 2),
        la,
        ns.to_string(),
        lo,
        ew.to_string(),
        "4".into(),
        "14".into(),
        "0.7".into(),
        "12.3".into(),
        "M".into(),
        "48.1".into(),
        "M".into(),
        String::new(),
        String::new(),
    ];
    sentence("GP", "GGA", &f)
}

/// The GNSS recommended minimum (RMC) of one instant.
fn rmc(at: &At) -> String {
    let (la, ns) = ddmm(at.lat, 2, ['N', 'S']);
    let (lo, ew) = ddmm(at.lon, 3, ['E', 'W']);
    let (d, m, y) = ddmmyy(at.unix_ms);
    let f = [
        hhmmss(at.unix_ms, 2),
        "A".into(),
        la,
        ns.to_string(),
        lo,
        ew.to_string(),
        format!("{:.3}", at.sog / KNOT),
        format!("{:.2}", at.cog),
        format!("{d:02}{m:02}{:02}", y % 100),
        String::new(),
        String::new(),
        "R".into(),
    ];
    sentence("GP", "RMC", &f)
}

/// The motion sensor's binary telegram of one instant (`None` for the `nmea` suite, whose
/// motion sensor sends PSXN sentences).
fn telegram(suite: Suite, s: &ShipStateJson, at: &At) -> Option<Vec<u8>> {
    match suite {
        Suite::Seapath23 => Some(
            Seapath23 {
                unix: at.unix_ms as f64 / 1000.0,
                lat_deg: at.lat,
                lon_deg: at.lon,
                height: s.z,
                heave_down: -s.z,
                vel_ned: [at.vn, at.ve, -s.w],
                roll_deg: s.roll.to_degrees(),
                pitch_deg: -s.pitch.to_degrees(),
                heading_deg: at.heading,
                rates_deg: [s.p.to_degrees(), -s.q.to_degrees(), -s.r.to_degrees()],
                status: 0,
            }
            .encode()
            .to_vec(),
        ),
        Suite::Em3000 => Some(
            Em3000 {
                status: 0x90,
                roll_deg: s.roll.to_degrees(),
                pitch_deg: -s.pitch.to_degrees(),
                heave_up: s.z,
                heading_deg: at.heading,
            }
            .encode()
            .to_vec(),
        ),
        Suite::Nmea => None,
    }
}

fn gcd(a: i64, b: i64) -> i64 {
    if b == 0 { a } else { gcd(b, a % b) }
}

/// One sentence with its checksum and line end.
fn sentence(talker: &str, kind: &str, fields: &[String]) -> String {
    let refs: Vec<&str> = fields.iter().map(String::as_str).collect();
    nmea_0183_rs::encode_frame('$', talker, kind, &refs)
        .map(|s| if s.ends_with("\r\n") { s } else { s + "\r\n" })
        .unwrap_or_default()
}

/// Half the resolution of what `suite` sends, per ship-state quantity (`x y z roll pitch yaw
/// u v w p q r`, SI units and radians): how far an ingested state may be from the truth at
/// the voyage's own times. `None`: derived by the ingest, not sent (a slope; no bound).
/// `speed` is the largest speed over ground (m/s), which scales the error of surge and sway
/// turned from course and speed by a heading.
pub fn tolerance(suite: Suite, speed: f64) -> [Option<f64>; 12] {
    let deg = |d: f64| Some(d.to_radians() / 2.0);
    // Float rounding of the conversions on top of the formats' own steps.
    let eps = 1e-9;
    let nm_per_min = 1852.0;
    match suite {
        Suite::Nmea => [
            Some(1e-6 * nm_per_min / 2.0 + eps), // GGA minutes to 6 decimals
            Some(1e-6 * nm_per_min / 2.0 + eps),
            Some(0.005 + eps), // PSXN,23 heave, cm
            deg(0.01),         // PSXN,23 roll 0.01°
            deg(0.01),
            deg(0.01),                 // HDT and PSXN,23 heading 0.01°
            Some(0.0005 * KNOT + eps), // VBW 0.001 kn
            Some(0.0005 * KNOT + eps),
            Some(0.005 + eps), // PSXN,24 vertical velocity 0.01 m/s
            deg(0.01),         // PSXN,24 rates 0.01°/s
            deg(0.01),
            deg(0.01),
        ],
        Suite::Seapath23 => {
            let ang = Some((90.0f64 / 16384.0).to_radians() / 2.0 + eps);
            let latlon = Some(90.0 / 1_073_741_824.0 / 2.0 * 111_700.0 + eps);
            // North and east velocity in cm/s, turned by a heading of 2¹⁴ = 90° resolution.
            let uv = Some(
                0.005 * std::f64::consts::SQRT_2
                    + speed * (90.0f64 / 16384.0).to_radians() / 2.0
                    + eps,
            );
            [
                latlon,
                latlon,
                Some(0.005 + eps),
                ang,
                ang,
                ang,
                uv,
                uv,
                Some(0.005 + eps),
                ang,
                ang,
                ang,
            ]
        }
        Suite::Em3000 => {
            // VTG's course 0.01° and speed 0.001 kn, turned by HDT's 0.01°.
            let uv = Some(0.0005 * KNOT + speed * 0.01f64.to_radians() + eps);
            [
                Some(1e-6 * nm_per_min / 2.0 + eps),
                Some(1e-6 * nm_per_min / 2.0 + eps),
                Some(0.005 + eps),
                deg(0.01),
                deg(0.01),
                deg(0.01),
                uv,
                uv,
                None,
                None,
                None,
                deg(0.01 / 60.0), // ROT 0.01°/min
            ]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_and_times_are_written_as_nmea_writes_them() {
        // 2026-12-24 21:30:05.250 UTC
        let ms =
            (crate::sentence::days_from_civil(2026, 12, 24) * 86_400 + 21 * 3600 + 30 * 60 + 5)
                * 1000
                + 250;
        assert_eq!(hhmmss(ms, 2), "213005.25");
        assert_eq!(hhmmss(ms, 3), "213005.250");
        assert_eq!(ddmmyy(ms), (24, 12, 2026));
        assert_eq!(ddmm(43.5, 2, ['N', 'S']), ("4330.000000".into(), 'N'));
        assert_eq!(ddmm(-5.25, 3, ['E', 'W']), ("00515.000000".into(), 'W'));
    }
}
