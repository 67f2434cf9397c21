//! The motion sensors' binary telegrams: Kongsberg Seapath binary format 23 and the Kongsberg
//! EM Attitude 3000 telegram, decoded to [`Reading`]s and encoded (for the simulator's sensor
//! stream, [`crate::emit`]).
//!
//! | telegram | bytes | order | content (format's own convention) |
//! | --- | ---: | --- | --- |
//! | Seapath 23 | 44 | big-endian | header `AA 51`; time (i32 s since 1970, u16 0.1 ms); latitude, longitude (i32, 2³⁰ = 90°); height (i32 cm); heave (i16 cm, **positive down**); velocity north, east, down (i16 cm/s); roll (i16, 2¹⁴ = 90°, positive port side up); pitch (i16, positive bow up); heading (u16, 2¹⁴ = 90°); roll, pitch, heading rates (i16, 2¹⁴ = 90°/s); status (u16: bits 1, 3, 5, 7 invalid position, heave, roll and pitch, heading); CRC-16 (X.25: CCITT reflected, init and final xor FFFF) of bytes 2–41, low byte first |
//! | EM Attitude 3000 | 10 | little-endian | status byte (`00`; `90` valid; `91`–`99` reduced accuracy; `A0`–`AF` invalid); `90`; roll, pitch (i16 0.01°, positive port side up and bow up); heave (i16 cm, **positive up**); heading (u16 0.01°) — no time and no checksum |
//!
//! Sources: the Seapath 200/300 installation manuals' "Binary format 23" table (as in
//! `../shared/REFERENCES.md`) and its checksum routine; Kongsberg's EM Series attitude
//! telegram (REFERENCES.md). The EM 3000 roll and pitch signs follow the Seapath's output of it
//! (port up, bow up); a sensor that differs is configured with `[formats]` in docs/sensors.md.

use crate::reading::{Kind, Measured, Reading, Rejected, Stamp, within};

/// Length of a Seapath binary 23 telegram.
pub const SEAPATH23_LEN: usize = 44;
/// Its header bytes.
pub const SEAPATH23_HEADER: [u8; 2] = [0xAA, 0x51];
/// Length of an EM Attitude 3000 telegram.
pub const EM3000_LEN: usize = 10;
/// Its second (sync) byte.
pub const EM3000_SYNC: u8 = 0x90;

/// 2¹⁴ counts = 90 degrees (Seapath angles and rates).
const SEAPATH_ANGLE: f64 = 90.0 / 16384.0;
/// 2³⁰ counts = 90 degrees (Seapath latitude and longitude).
const SEAPATH_LATLON: f64 = 90.0 / 1_073_741_824.0;

/// A Seapath binary 23 telegram's values in the format's own units and signs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Seapath23 {
    /// Time (s since 1970).
    pub unix: f64,
    pub lat_deg: f64,
    pub lon_deg: f64,
    /// Height above the ellipsoid (m).
    pub height: f64,
    /// Heave (m, positive down).
    pub heave_down: f64,
    /// Velocity north, east, down (m/s).
    pub vel_ned: [f64; 3],
    /// Roll (degrees, positive port side up).
    pub roll_deg: f64,
    /// Pitch (degrees, positive bow up).
    pub pitch_deg: f64,
    /// Heading (degrees true).
    pub heading_deg: f64,
    /// Roll, pitch and heading rates (degrees/s, in the same senses).
    pub rates_deg: [f64; 3],
    /// Status word (bits 1, 3, 5, 7: invalid position, heave, attitude, heading).
    pub status: u16,
}

/// CRC-16/X.25 of `bytes` (the Seapath checksum).
pub fn crc16_x25(bytes: &[u8]) -> u16 {
    let mut crc: u16 = 0xFFFF;
    for &b in bytes {
        let mut data = u16::from(b);
        for _ in 0..8 {
            if (crc ^ data) & 1 != 0 {
                crc = (crc >> 1) ^ 0x8408;
            } else {
                crc >>= 1;
            }
            data >>= 1;
        }
    }
    !crc
}

fn be_i16(b: &[u8], at: usize) -> f64 {
    f64::from(i16::from_be_bytes([b[at], b[at + 1]]))
}

fn be_i32(b: &[u8], at: usize) -> f64 {
    f64::from(i32::from_be_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]]))
}

fn le_i16(b: &[u8], at: usize) -> f64 {
    f64::from(i16::from_le_bytes([b[at], b[at + 1]]))
}

impl Seapath23 {
    /// Decodes a telegram: exactly [`SEAPATH23_LEN`] bytes, the header, the checksum.
    pub fn decode(b: &[u8]) -> Result<Self, Rejected> {
        if b.len() < SEAPATH23_LEN {
            return Err(Rejected::new(
                Kind::Truncated,
                format!(
                    "seapath23: {} bytes, the telegram has {SEAPATH23_LEN}",
                    b.len()
                ),
            ));
        }
        if b[..2] != SEAPATH23_HEADER {
            return Err(Rejected::new(
                Kind::Garbled,
                format!(
                    "seapath23: header {:02X} {:02X}, expected AA 51",
                    b[0], b[1]
                ),
            ));
        }
        let want = crc16_x25(&b[2..42]);
        let got = u16::from_le_bytes([b[42], b[43]]);
        if want != got {
            return Err(Rejected::new(
                Kind::Checksum,
                format!("seapath23: checksum {got:04X}, computed {want:04X}"),
            ));
        }
        Ok(Self {
            unix: be_i32(b, 2) + f64::from(u16::from_be_bytes([b[6], b[7]])) * 1e-4,
            lat_deg: be_i32(b, 8) * SEAPATH_LATLON,
            lon_deg: be_i32(b, 12) * SEAPATH_LATLON,
            height: be_i32(b, 16) * 0.01,
            heave_down: be_i16(b, 20) * 0.01,
            vel_ned: [
                be_i16(b, 22) * 0.01,
                be_i16(b, 24) * 0.01,
                be_i16(b, 26) * 0.01,
            ],
            roll_deg: be_i16(b, 28) * SEAPATH_ANGLE,
            pitch_deg: be_i16(b, 30) * SEAPATH_ANGLE,
            heading_deg: f64::from(u16::from_be_bytes([b[32], b[33]])) * SEAPATH_ANGLE,
            rates_deg: [
                be_i16(b, 34) * SEAPATH_ANGLE,
                be_i16(b, 36) * SEAPATH_ANGLE,
                be_i16(b, 38) * SEAPATH_ANGLE,
            ],
            status: u16::from_be_bytes([b[40], b[41]]),
        })
    }

    /// The telegram's bytes (values rounded to the format's resolution, saturating at its
    /// range).
    pub fn encode(&self) -> [u8; SEAPATH23_LEN] {
        fn i16c(v: f64) -> [u8; 2] {
            (v.round().clamp(-32768.0, 32767.0) as i16).to_be_bytes()
        }
        fn i32c(v: f64) -> [u8; 4] {
            (v.round().clamp(-2_147_483_648.0, 2_147_483_647.0) as i32).to_be_bytes()
        }
        let mut b = [0u8; SEAPATH23_LEN];
        b[..2].copy_from_slice(&SEAPATH23_HEADER);
        let secs = self.unix.floor();
        let mut frac = ((self.unix - secs) * 1e4).round();
        let mut secs = secs;
        if frac >= 1e4 {
            frac -= 1e4;
            secs += 1.0;
        }
        b[2..6].copy_from_slice(&i32c(secs));
        b[6..8].copy_from_slice(&(frac as u16).to_be_bytes());
        b[8..12].copy_from_slice(&i32c(self.lat_deg / SEAPATH_LATLON));
        b[12..16].copy_from_slice(&i32c(self.lon_deg / SEAPATH_LATLON));
        b[16..20].copy_from_slice(&i32c(self.height * 100.0));
        b[20..22].copy_from_slice(&i16c(self.heave_down * 100.0));
        for (i, v) in self.vel_ned.iter().enumerate() {
            b[22 + 2 * i..24 + 2 * i].copy_from_slice(&i16c(v * 100.0));
        }
        b[28..30].copy_from_slice(&i16c(self.roll_deg / SEAPATH_ANGLE));
        b[30..32].copy_from_slice(&i16c(self.pitch_deg / SEAPATH_ANGLE));
        let h = (self.heading_deg.rem_euclid(360.0) / SEAPATH_ANGLE).round() as u32 % 65536;
        b[32..34].copy_from_slice(&(h as u16).to_be_bytes());
        for (i, v) in self.rates_deg.iter().enumerate() {
            b[34 + 2 * i..36 + 2 * i].copy_from_slice(&i16c(v / SEAPATH_ANGLE));
        }
        b[40..42].copy_from_slice(&self.status.to_be_bytes());
        let crc = crc16_x25(&b[2..42]);
        b[42..44].copy_from_slice(&crc.to_le_bytes());
        b
    }

    /// What it measured, in shipcast's convention: the quantities its status marks invalid
    /// are left out (all of them invalid: an [`Kind::Invalid`] rejection).
    pub fn reading(&self) -> Result<Reading, Rejected> {
        const F: &str = "seapath23";
        let invalid = |bit: u16| self.status & (1 << bit) != 0;
        let mut values = Vec::with_capacity(8);
        if !invalid(1) {
            values.push(Measured::Position {
                lat_deg: within(F, "latitude", self.lat_deg, -90.0, 90.0)?,
                lon_deg: within(F, "longitude", self.lon_deg, -180.0, 180.0)?,
            });
            let [vn, ve, _] = self.vel_ned;
            values.push(Measured::CourseSpeed {
                cog_deg: ve.atan2(vn).to_degrees().rem_euclid(360.0),
                sog: within(F, "speed over ground", vn.hypot(ve), 0.0, 46.0)?,
            });
        }
        if !invalid(3) {
            values.push(Measured::Heave {
                z: -self.heave_down,
            });
            values.push(Measured::VerticalVelocity {
                w: -within(F, "velocity down", self.vel_ned[2], -50.0, 50.0)?,
            });
        }
        if !invalid(5) {
            values.push(Measured::Attitude {
                roll: within(F, "roll", self.roll_deg, -90.0, 90.0)?.to_radians(),
                pitch: -within(F, "pitch", self.pitch_deg, -90.0, 90.0)?.to_radians(),
            });
            values.push(Measured::RollPitchRate {
                p: self.rates_deg[0].to_radians(),
                q: -self.rates_deg[1].to_radians(),
            });
        }
        if !invalid(7) {
            values.push(Measured::Heading {
                deg: within(F, "heading", self.heading_deg, 0.0, 360.0)?,
            });
            values.push(Measured::YawRate {
                r: -self.rates_deg[2].to_radians(),
            });
        }
        if values.is_empty() {
            return Err(Rejected::new(
                Kind::Invalid,
                format!(
                    "seapath23: status {:#06x} marks every quantity invalid",
                    self.status
                ),
            ));
        }
        Ok(Reading::new(F, Stamp::Unix(self.unix), values))
    }
}

/// An EM Attitude 3000 telegram's values in the format's own units and signs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Em3000 {
    /// Status byte (`0x00`, `0x90`–`0x99` valid, `0xA0`–`0xAF` invalid).
    pub status: u8,
    /// Roll (degrees, positive port side up).
    pub roll_deg: f64,
    /// Pitch (degrees, positive bow up).
    pub pitch_deg: f64,
    /// Heave (m, positive up).
    pub heave_up: f64,
    /// Heading (degrees true).
    pub heading_deg: f64,
}

/// Whether `b0`, `b1` can start an EM Attitude 3000 telegram.
pub fn em3000_start(b0: u8, b1: u8) -> bool {
    b1 == EM3000_SYNC && (b0 == 0x00 || (0x90..=0xAF).contains(&b0))
}

impl Em3000 {
    /// Decodes a telegram of [`EM3000_LEN`] bytes.
    pub fn decode(b: &[u8]) -> Result<Self, Rejected> {
        if b.len() < EM3000_LEN {
            return Err(Rejected::new(
                Kind::Truncated,
                format!("em3000: {} bytes, the telegram has {EM3000_LEN}", b.len()),
            ));
        }
        if !em3000_start(b[0], b[1]) {
            return Err(Rejected::new(
                Kind::Garbled,
                format!(
                    "em3000: start {:02X} {:02X}, expected 00 or 90-AF, then 90",
                    b[0], b[1]
                ),
            ));
        }
        Ok(Self {
            status: b[0],
            roll_deg: le_i16(b, 2) * 0.01,
            pitch_deg: le_i16(b, 4) * 0.01,
            heave_up: le_i16(b, 6) * 0.01,
            heading_deg: f64::from(u16::from_le_bytes([b[8], b[9]])) * 0.01,
        })
    }

    /// The telegram's bytes.
    pub fn encode(&self) -> [u8; EM3000_LEN] {
        fn i16c(v: f64) -> [u8; 2] {
            (v.round().clamp(-32768.0, 32767.0) as i16).to_le_bytes()
        }
        let mut b = [0u8; EM3000_LEN];
        b[0] = self.status;
        b[1] = EM3000_SYNC;
        b[2..4].copy_from_slice(&i16c(self.roll_deg * 100.0));
        b[4..6].copy_from_slice(&i16c(self.pitch_deg * 100.0));
        b[6..8].copy_from_slice(&i16c(self.heave_up * 100.0));
        let h = (self.heading_deg.rem_euclid(360.0) * 100.0).round() as u32 % 36000;
        b[8..10].copy_from_slice(&(h as u16).to_le_bytes());
        b
    }

    /// What it measured, in shipcast's convention.
    pub fn reading(&self) -> Result<Reading, Rejected> {
        const F: &str = "em3000";
        if (0xA0..=0xAF).contains(&self.status) {
            return Err(Rejected::new(
                Kind::Invalid,
                format!(
                    "em3000: status {:#04x} says the data are invalid",
                    self.status
                ),
            ));
        }
        Ok(Reading::new(
            F,
            Stamp::None,
            vec![
                Measured::Attitude {
                    roll: within(F, "roll", self.roll_deg, -90.0, 90.0)?.to_radians(),
                    pitch: -within(F, "pitch", self.pitch_deg, -90.0, 90.0)?.to_radians(),
                },
                Measured::Heave { z: self.heave_up },
                Measured::Heading {
                    deg: within(F, "heading", self.heading_deg, 0.0, 360.0)?,
                },
            ],
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_checksum_is_x25() {
        // The CRC catalogue's check value of CRC-16/X-25.
        assert_eq!(crc16_x25(b"123456789"), 0x906E);
    }

    #[test]
    fn seapath23_round_trips_to_its_resolution_and_refuses_a_flipped_bit() {
        let t = Seapath23 {
            unix: 1_798_000_000.123_4,
            lat_deg: 43.123_456_7,
            lon_deg: -5.654_321,
            height: 12.34,
            heave_down: -1.23,
            vel_ned: [3.21, -7.65, 0.12],
            roll_deg: 12.345,
            pitch_deg: -3.21,
            heading_deg: 271.5,
            rates_deg: [1.5, -0.5, 0.25],
            status: 0,
        };
        let b = t.encode();
        let d = Seapath23::decode(&b).unwrap();
        assert!((d.unix - t.unix).abs() < 0.6e-4);
        assert!((d.lat_deg - t.lat_deg).abs() <= SEAPATH_LATLON / 2.0 + 1e-15);
        assert!((d.roll_deg - t.roll_deg).abs() <= SEAPATH_ANGLE / 2.0 + 1e-12);
        assert!((d.heave_down - t.heave_down).abs() <= 0.005 + 1e-12);
        let r = d.reading().unwrap();
        // Heave positive down in the telegram, up in shipcast; pitch bow up there (-3.21: bow
        // down), bow down here.
        assert!(r.values.contains(&Measured::Heave { z: -d.heave_down }));
        assert!(
            r.values
                .iter()
                .any(|m| matches!(m, Measured::Attitude { pitch, .. } if *pitch > 0.0))
        );
        for i in 0..SEAPATH23_LEN * 8 {
            let mut bad = b;
            bad[i / 8] ^= 1 << (i % 8);
            assert!(
                Seapath23::decode(&bad).is_err(),
                "bit {i} flipped went through"
            );
        }
    }

    #[test]
    fn em3000_round_trips_and_its_invalid_status_is_refused() {
        let t = Em3000 {
            status: 0x90,
            roll_deg: -4.56,
            pitch_deg: 1.23,
            heave_up: 0.42,
            heading_deg: 359.99,
        };
        let d = Em3000::decode(&t.encode()).unwrap();
        assert!((d.roll_deg - t.roll_deg).abs() < 1e-9 && (d.heading_deg - 359.99).abs() < 1e-9);
        let r = d.reading().unwrap();
        assert!(r.values.contains(&Measured::Heave { z: d.heave_up }));
        let bad = Em3000 { status: 0xA0, ..t };
        assert_eq!(
            Em3000::decode(&bad.encode())
                .unwrap()
                .reading()
                .unwrap_err()
                .kind,
            Kind::Invalid
        );
    }
}
