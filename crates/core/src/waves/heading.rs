//! The wave-heading convention of DESIGN.md, written once.
//!
//! The heading `β` is the direction the waves come FROM, relative to the bow, positive toward
//! starboard: 0 head seas, π/2 beam seas from starboard, 3π/4 stern-quartering from starboard
//! (the paper's case), π following seas, 3π/2 beam seas from port. The earth frame is
//! right-handed with z up; yaw `ψ` is counter-clockwise from earth x; the body frame has x
//! forward and y to PORT. Waves coming from `β` travel in the body frame toward `π − β`
//! (head seas travel aft, beam seas from starboard travel to port), so in the earth frame
//!
//! ```text
//! θ = ψ + π − β
//! ```
//!
//! where `θ` is the direction of travel, as [`Component::direction`](super::Component).
//! Owns only this rule: nothing here knows spectra or ships.

use std::f64::consts::{PI, TAU};

/// Earth-frame direction of travel `θ` (rad, counter-clockwise from earth x, in (−π, π]) of
/// waves that meet a ship of yaw `ship_yaw` (rad) at relative heading `heading_from_bow` (rad,
/// where the waves come from, positive toward starboard, 0 = head seas): `θ = ψ + π − β`.
pub fn travel_direction(ship_yaw: f64, heading_from_bow: f64) -> f64 {
    wrap_pi(ship_yaw + PI - heading_from_bow)
}

/// The inverse of [`travel_direction`]: the relative heading `β` (rad, in [0, 2π)) at which
/// waves travelling toward earth direction `travel_direction` (rad) meet a ship of yaw
/// `ship_yaw` (rad): `β = ψ + π − θ`.
pub fn heading_from_bow(ship_yaw: f64, travel_direction: f64) -> f64 {
    wrap_tau(ship_yaw + PI - travel_direction)
}

/// Angle wrapped into (−π, π].
pub fn wrap_pi(angle: f64) -> f64 {
    let a = angle.rem_euclid(TAU);
    if a > PI { a - TAU } else { a }
}

/// Angle wrapped into [0, 2π).
fn wrap_tau(angle: f64) -> f64 {
    let a = angle.rem_euclid(TAU);
    // rem_euclid can return TAU itself for tiny negative inputs.
    if a >= TAU { 0.0 } else { a }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Direction of travel in the body frame (x forward, y to port) as a unit vector.
    fn body_travel(ship_yaw: f64, beta_deg: f64) -> (f64, f64) {
        let theta = travel_direction(ship_yaw, beta_deg.to_radians());
        ((theta - ship_yaw).cos(), (theta - ship_yaw).sin())
    }

    fn close(a: (f64, f64), b: (f64, f64)) -> bool {
        (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12
    }

    #[test]
    fn named_cases_of_design_md() {
        // DESIGN.md: 0° head seas, 90° beam seas from starboard, 135° stern-quartering from
        // starboard, 180° following. Checked in the body frame for several ship yaws: the
        // convention must not depend on where the ship points.
        let s = std::f64::consts::FRAC_1_SQRT_2;
        for yaw_deg in [0.0, 30.0, 90.0, -135.0, 400.0] {
            let yaw = f64::to_radians(yaw_deg);
            // Head seas travel aft (−x body).
            assert!(
                close(body_travel(yaw, 0.0), (-1.0, 0.0)),
                "head, yaw {yaw_deg}"
            );
            // Beam seas from starboard travel to port (+y body, y is to port).
            assert!(
                close(body_travel(yaw, 90.0), (0.0, 1.0)),
                "beam, yaw {yaw_deg}"
            );
            // Stern-quartering from starboard: coming from aft-starboard, travelling forward
            // and to port.
            assert!(
                close(body_travel(yaw, 135.0), (s, s)),
                "quartering, yaw {yaw_deg}"
            );
            // Following seas travel forward.
            assert!(
                close(body_travel(yaw, 180.0), (1.0, 0.0)),
                "following, yaw {yaw_deg}"
            );
            // Beam seas from port travel to starboard.
            assert!(
                close(body_travel(yaw, 270.0), (0.0, -1.0)),
                "port beam, yaw {yaw_deg}"
            );
        }
    }

    #[test]
    fn earth_frame_examples() {
        // Ship heading along earth x (ψ = 0): head seas travel toward −x (θ = π).
        assert!((travel_direction(0.0, 0.0) - PI).abs() < 1e-15);
        // Ship heading along earth +y (ψ = 90°): head seas travel toward −y.
        assert!((travel_direction(PI / 2.0, 0.0) + PI / 2.0).abs() < 1e-15);
        // The paper's case with ψ = 0: θ = 45°.
        assert!((travel_direction(0.0, 135_f64.to_radians()) - PI / 4.0).abs() < 1e-15);
        // Following seas with ψ = 0: θ = 0.
        assert!(travel_direction(0.0, PI).abs() < 1e-15);
    }

    #[test]
    fn inverse_round_trips() {
        for yaw_deg in [-170.0, -30.0, 0.0, 45.0, 179.0, 720.0] {
            for beta_deg in [0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 359.0] {
                let yaw = f64::to_radians(yaw_deg);
                let beta = f64::to_radians(beta_deg);
                let back = heading_from_bow(yaw, travel_direction(yaw, beta));
                assert!(
                    (back - beta).abs() < 1e-12,
                    "yaw {yaw_deg}, beta {beta_deg}: {back}"
                );
                assert!((0.0..TAU).contains(&back));
            }
        }
    }

    #[test]
    fn wrap_pi_range() {
        assert_eq!(wrap_pi(PI), PI);
        assert!((wrap_pi(-PI) - PI).abs() < 1e-15);
        assert!((wrap_pi(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert!((wrap_pi(-7.0 * PI / 2.0) - PI / 2.0).abs() < 1e-14);
    }
}
