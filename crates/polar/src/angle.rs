//! Angle helpers for axial (modulo 180 deg) quantities such as angles of polarization.
//!
//! An angle of polarization is an *axis*, not a direction: chi and chi + pi describe the same light.
//! These helpers carry no domain knowledge beyond that.

use std::f64::consts::{FRAC_PI_2, PI};

/// Wraps an axial angle into `[0, pi)` radians.
pub fn wrap_half_turn_rad(angle_rad: f64) -> f64 {
    let w = angle_rad.rem_euclid(PI);
    // rem_euclid can return exactly PI for tiny negative inputs due to rounding.
    if w >= PI { 0.0 } else { w }
}

/// Wraps an axial angle difference into `[-pi/2, pi/2)` radians (the error convention of the
/// paper's Table 1: e = phi_est - phi_true wrapped into [-90, 90) deg).
pub fn wrap_signed_quarter_turn_rad(angle_rad: f64) -> f64 {
    let w = (angle_rad + FRAC_PI_2).rem_euclid(PI);
    let w = if w >= PI { 0.0 } else { w };
    w - FRAC_PI_2
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn half_turn_wraps_into_range() {
        assert_abs_diff_eq!(wrap_half_turn_rad(-0.1), PI - 0.1, epsilon = 1e-15);
        assert_abs_diff_eq!(wrap_half_turn_rad(PI + 0.2), 0.2, epsilon = 1e-15);
        assert_eq!(wrap_half_turn_rad(-1e-300), 0.0);
        for k in -10..10 {
            let a = 0.3 + k as f64 * PI;
            assert_abs_diff_eq!(wrap_half_turn_rad(a), 0.3, epsilon = 1e-12);
        }
    }

    #[test]
    fn signed_quarter_turn_is_half_open() {
        assert_abs_diff_eq!(wrap_signed_quarter_turn_rad(FRAC_PI_2), -FRAC_PI_2, epsilon = 1e-15);
        assert_abs_diff_eq!(wrap_signed_quarter_turn_rad(-FRAC_PI_2), -FRAC_PI_2, epsilon = 1e-15);
        assert_abs_diff_eq!(wrap_signed_quarter_turn_rad(PI - 0.01), -0.01, epsilon = 1e-14);
        assert_abs_diff_eq!(wrap_signed_quarter_turn_rad(0.4), 0.4, epsilon = 1e-15);
    }
}
