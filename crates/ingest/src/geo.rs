//! Where the ship is, in the daemon's frame: geodetic latitude and longitude to the local
//! east-north-up plane about a datum, and a true heading to the daemon's yaw.
//!
//! The earth frame of an ingested ship state is east-north-up about the datum (x east, y north,
//! z up; `docs/voyage-format.md`'s right-handed frame with z up), so yaw is counter-clockwise
//! from east: `yaw = π/2 − heading`. The plane is the tangent plane of the WGS-84 ellipsoid at
//! the datum with its radii of curvature there (an equirectangular projection): within 20 km
//! of the datum it is true to about a centimetre in a kilometre (docs/sensors.md); a long
//! passage takes a datum near its middle, or the daemon sees a new datum as a jump.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// WGS-84 semi-major axis (m).
const A: f64 = 6_378_137.0;
/// WGS-84 first eccentricity squared.
const E2: f64 = 6.694_379_990_14e-3;

/// The origin of the local plane and its scales.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Datum {
    /// Latitude of the origin (degrees, north positive).
    pub lat_deg: f64,
    /// Longitude of the origin (degrees, east positive).
    pub lon_deg: f64,
    /// Metres per radian of latitude there (the meridian radius of curvature).
    m: f64,
    /// Metres per radian of longitude there (prime-vertical radius times cos latitude).
    n_cos: f64,
}

impl Datum {
    /// The datum at (`lat_deg`, `lon_deg`).
    pub fn new(lat_deg: f64, lon_deg: f64) -> Self {
        let phi = lat_deg.to_radians();
        let w2 = 1.0 - E2 * phi.sin().powi(2);
        Self {
            lat_deg,
            lon_deg,
            m: A * (1.0 - E2) / w2.powf(1.5),
            n_cos: A / w2.sqrt() * phi.cos(),
        }
    }

    /// East and north (m) of (`lat_deg`, `lon_deg`); longitudes across the antimeridian are
    /// taken the short way.
    pub fn to_local(&self, lat_deg: f64, lon_deg: f64) -> (f64, f64) {
        let mut dlon = lon_deg - self.lon_deg;
        if dlon > 180.0 {
            dlon -= 360.0;
        } else if dlon < -180.0 {
            dlon += 360.0;
        }
        (
            dlon.to_radians() * self.n_cos,
            (lat_deg - self.lat_deg).to_radians() * self.m,
        )
    }

    /// Latitude and longitude (degrees) of the point `east`, `north` (m): the inverse of
    /// [`Datum::to_local`].
    pub fn to_geodetic(&self, east: f64, north: f64) -> (f64, f64) {
        let lat = self.lat_deg + (north / self.m).to_degrees();
        let mut lon = self.lon_deg + (east / self.n_cos).to_degrees();
        if lon > 180.0 {
            lon -= 360.0;
        } else if lon < -180.0 {
            lon += 360.0;
        }
        (lat, lon)
    }
}

/// The daemon's yaw (rad, counter-clockwise from east) of a true heading (degrees clockwise
/// from north), in [-π, π).
pub fn yaw_of_heading(heading_deg: f64) -> f64 {
    wrap(FRAC_PI_2 - heading_deg.to_radians())
}

/// The true heading (degrees clockwise from north, in [0, 360)) of a yaw (rad).
pub fn heading_of_yaw(yaw: f64) -> f64 {
    let h = (FRAC_PI_2 - yaw).to_degrees().rem_euclid(360.0);
    if h >= 360.0 { 0.0 } else { h }
}

/// `a` wrapped to [-π, π).
pub fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(TAU) - PI
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn local_and_geodetic_are_inverse_and_metric() {
        let d = Datum::new(43.2, -5.7);
        for (e, n) in [(0.0, 0.0), (1234.5, -987.25), (-20_000.0, 15_000.0)] {
            let (lat, lon) = d.to_geodetic(e, n);
            let (e2, n2) = d.to_local(lat, lon);
            assert!(
                (e - e2).abs() < 1e-6 && (n - n2).abs() < 1e-6,
                "{e} {n} -> {e2} {n2}"
            );
        }
        // One minute of latitude is about a nautical mile (1852 m; 1843 m at 43°).
        let (_, north) = d.to_local(43.2 + 1.0 / 60.0, -5.7);
        assert!((north - 1852.0).abs() < 15.0, "{north}");
    }

    #[test]
    fn heading_and_yaw() {
        assert!((yaw_of_heading(0.0) - FRAC_PI_2).abs() < 1e-12); // north
        assert!(yaw_of_heading(90.0).abs() < 1e-12); // east
        assert!(
            (yaw_of_heading(270.0) - PI).abs() < 1e-12
                || (yaw_of_heading(270.0) + PI).abs() < 1e-12
        );
        for h in [0.0, 0.01, 45.0, 179.99, 180.0, 359.99] {
            assert!((heading_of_yaw(yaw_of_heading(h)) - h).abs() < 1e-9, "{h}");
        }
    }
}
