//! Sensor geometry: POL-OP units, installation angles, boresights, attitude.
//!
//! Conventions (docs/CONVENTIONS.md): body x = transmission axis of polarizer p11, z = boresight
//! (up when level), y = z x x. Installation angles alpha_ij are measured from body x toward body
//! y. Error model (Xian et al. 2014 eq. 17): `alpha_nominal = alpha_true + eps_ij`, so the
//! physical axis sits at `alpha_nominal - eps_ij`; eps_11 = 0 by definition of body x.
//! A unit may be tilted: its polarizers lie in the plane perpendicular to its boresight, and its
//! axis at angle alpha is `(cos alpha, sin alpha, 0)` carried by the shortest rotation taking body
//! z to the boresight.
//!
//! Attitude: unit quaternion body -> world (ENU). [`attitude_from_heading_pitch_roll`] builds it
//! from the heading (azimuth of body x, clockwise from north), pitch (positive raises body x) and
//! roll (positive raises body y), applied in that order (intrinsic z-y-x).

use glam::{DQuat, DVec3};

use crate::log104::Log104;

/// One POL-OP unit: two crossed polarizers over two photodiodes feeding one LOG104.
#[derive(Clone, Debug, PartialEq)]
pub struct PolOpUnit {
    /// Nominal installation angles `[alpha_i1, alpha_i2]`, rad (body frame).
    pub alpha_nominal_rad: [f64; 2],
    /// Installation errors `[eps_i1, eps_i2]`, rad: the true axis is at nominal - error.
    pub alpha_error_rad: [f64; 2],
    /// Boresight, body frame (unit vector; body z for an untilted unit).
    pub boresight_body: DVec3,
    /// Per-diode gain factors `[K_i1, K_i2]` (1 = nominal).
    pub gain: [f64; 2],
    /// The unit's log-ratio amplifier.
    pub log104: Log104,
}

impl PolOpUnit {
    /// The true installation angle of polarizer `j` (0 or 1), rad.
    pub fn alpha_true_rad(&self, j: usize) -> f64 {
        self.alpha_nominal_rad[j] - self.alpha_error_rad[j]
    }

    /// The true transmission axis of polarizer `j` (0 or 1) in the body frame.
    pub fn axis_body(&self, j: usize) -> DVec3 {
        let a = self.alpha_true_rad(j);
        let rot = DQuat::from_rotation_arc(DVec3::Z, self.boresight_body.normalize());
        rot * DVec3::new(a.cos(), a.sin(), 0.0)
    }
}

/// Nominal angles of the paper's layout (Xian et al. 2014 eq. 3):
/// `alpha_ij = (i - 1) pi / 3 + (j - 1) pi / 2` for `n` units spread over 180 deg
/// (`(i - 1) pi / n` in general; 0, 60, 120 deg for n = 3).
pub fn paper_layout_rad(n: usize) -> Vec<[f64; 2]> {
    use std::f64::consts::{FRAC_PI_2, PI};
    (0..n)
        .map(|i| {
            let a = i as f64 * PI / n as f64;
            [a, a + FRAC_PI_2]
        })
        .collect()
}

/// Body -> world attitude from heading (azimuth of body x, clockwise from north), pitch and roll
/// (module docs), all rad.
/// Delegates to [`skypol_polar::attitude::from_heading_pitch_roll`] (one definition of the
/// convention in the workspace).
pub fn attitude_from_heading_pitch_roll(heading_rad: f64, pitch_rad: f64, roll_rad: f64) -> DQuat {
    skypol_polar::attitude::from_heading_pitch_roll(heading_rad, pitch_rad, roll_rad).normalize()
}

/// Heading (azimuth of body x, clockwise from north, in `[0, 2 pi)`), rad.
pub fn heading_of(attitude: DQuat) -> f64 {
    let x = attitude * DVec3::X;
    x.x.atan2(x.y).rem_euclid(std::f64::consts::TAU)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn heading_pitch_roll_conventions() {
        let h = 30f64.to_radians();
        let q = attitude_from_heading_pitch_roll(h, 0.0, 0.0);
        assert_abs_diff_eq!(q * DVec3::X, DVec3::new(h.sin(), h.cos(), 0.0), epsilon = 1e-15);
        assert_abs_diff_eq!(q * DVec3::Z, DVec3::Z, epsilon = 1e-15);
        assert_abs_diff_eq!(heading_of(q), h, epsilon = 1e-14);
        // Heading 0: body x north, body y = z x x = west.
        let q0 = attitude_from_heading_pitch_roll(0.0, 0.0, 0.0);
        assert_abs_diff_eq!(q0 * DVec3::Y, DVec3::NEG_X, epsilon = 1e-15);
        // Pitch up 10 deg raises body x; roll 10 deg raises body y.
        let p = attitude_from_heading_pitch_roll(0.0, 0.1, 0.0);
        assert!((p * DVec3::X).z > 0.099);
        let r = attitude_from_heading_pitch_roll(0.0, 0.0, 0.1);
        assert!((r * DVec3::Y).z > 0.099);
    }

    #[test]
    fn axes_follow_the_installation_angles() {
        let u = PolOpUnit {
            alpha_nominal_rad: [1.0, 2.0],
            alpha_error_rad: [0.1, -0.2],
            boresight_body: DVec3::Z,
            gain: [1.0; 2],
            log104: Log104::ideal(),
        };
        assert_abs_diff_eq!(u.axis_body(0), DVec3::new(0.9f64.cos(), 0.9f64.sin(), 0.0), epsilon = 1e-15);
        assert_abs_diff_eq!(u.axis_body(1), DVec3::new(2.2f64.cos(), 2.2f64.sin(), 0.0), epsilon = 1e-15);
        let t = PolOpUnit { boresight_body: DVec3::new(0.0, 0.3, 1.0).normalize(), ..u };
        assert!(t.axis_body(0).dot(t.boresight_body).abs() < 1e-15);
        let l = paper_layout_rad(3);
        assert_abs_diff_eq!(l[1][0].to_degrees(), 60.0, epsilon = 1e-12);
        assert_abs_diff_eq!(l[2][1].to_degrees(), 210.0, epsilon = 1e-12);
    }
}
