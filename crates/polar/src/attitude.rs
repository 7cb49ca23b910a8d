//! Attitude: unit quaternions body -> world from heading, pitch and roll.
//!
//! Body frame (docs/CONVENTIONS.md): x = the sensor's reference direction (polarizer p11), z = the
//! boresight (up when level), y = z x x (to the left of x when level). World frame ENU.
//!
//! * heading psi: azimuth of body x, from north, clockwise (east = +90 deg);
//! * pitch theta: elevation of body x above the horizon (nose up positive);
//! * roll phi: rotation about body x, positive when body y (the left side) goes up.
//!
//! The rotation is `q = Rz(pi/2 - psi) * Ry(-theta) * Rx(phi)` (intrinsic z-y'-x''): the yaw
//! `Rz(pi/2 - psi)` takes east to the azimuth psi, `Ry(-theta)` lifts x toward z, `Rx(phi)` lifts y
//! toward z.

use glam::{DQuat, DVec3};
use std::f64::consts::FRAC_PI_2;

/// Body -> world attitude from heading, pitch and roll (radians; see the module docs).
pub fn from_heading_pitch_roll(heading_rad: f64, pitch_rad: f64, roll_rad: f64) -> DQuat {
    DQuat::from_rotation_z(FRAC_PI_2 - heading_rad)
        * DQuat::from_rotation_y(-pitch_rad)
        * DQuat::from_rotation_x(roll_rad)
}

/// Heading (in `[0, 2 pi)`), pitch and roll (radians) of a body -> world attitude; the inverse of
/// [`from_heading_pitch_roll`] for |pitch| < 90 deg.
pub fn heading_pitch_roll_of(q: DQuat) -> (f64, f64, f64) {
    let x = q * DVec3::X;
    let y = q * DVec3::Y;
    let heading_rad = x.x.atan2(x.y).rem_euclid(std::f64::consts::TAU);
    let pitch_rad = x.z.clamp(-1.0, 1.0).asin();
    // The level "left" axis after yaw and pitch; roll is the angle from it to y about x.
    let y0 = DVec3::Z.cross(x).normalize_or_zero();
    let z0 = x.cross(y0);
    let roll_rad = y.dot(z0).atan2(y.dot(y0));
    (heading_rad, pitch_rad, roll_rad)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;
    use proptest::prelude::*;

    #[test]
    fn level_heading_points_body_x_at_the_azimuth() {
        let q = from_heading_pitch_roll(90f64.to_radians(), 0.0, 0.0);
        assert_abs_diff_eq!(q * DVec3::X, DVec3::X, epsilon = 1e-15); // east
        assert_abs_diff_eq!(q * DVec3::Z, DVec3::Z, epsilon = 1e-15);
        let q = from_heading_pitch_roll(0.0, 0.0, 0.0);
        assert_abs_diff_eq!(q * DVec3::X, DVec3::Y, epsilon = 1e-15); // north
        assert_abs_diff_eq!(q * DVec3::Y, DVec3::NEG_X, epsilon = 1e-15); // left of north is west
    }

    #[test]
    fn pitch_and_roll_signs() {
        let q = from_heading_pitch_roll(0.0, 10f64.to_radians(), 0.0);
        assert!((q * DVec3::X).z > 0.0, "nose up");
        let q = from_heading_pitch_roll(0.0, 0.0, 10f64.to_radians());
        assert!((q * DVec3::Y).z > 0.0, "left side up");
    }

    proptest! {
        #[test]
        fn round_trip(h in 0.0f64..std::f64::consts::TAU, p in -1.5f64..1.5, r in -3.1f64..3.1) {
            let (h2, p2, r2) = heading_pitch_roll_of(from_heading_pitch_roll(h, p, r));
            prop_assert!((h - h2).abs() < 1e-9);
            prop_assert!((p - p2).abs() < 1e-9);
            prop_assert!((r - r2).abs() < 1e-9);
        }
    }
}
