//! Directions and reference bases in the ENU world frame (x east, y north, z up).
//!
//! Azimuth is measured from north, clockwise (east = +90 deg), as in NREL SPA; the zenith angle
//! from +z.

use glam::DVec3;

/// Unit vector for zenith angle `zenith_rad` and azimuth `azimuth_rad` (from north, clockwise):
/// `(sin theta sin A, sin theta cos A, cos theta)` in ENU.
pub fn dir_from_zenith_azimuth(zenith_rad: f64, azimuth_rad: f64) -> DVec3 {
    let (st, ct) = zenith_rad.sin_cos();
    let (sa, ca) = azimuth_rad.sin_cos();
    DVec3::new(st * sa, st * ca, ct)
}

/// Zenith angle and azimuth (from north, clockwise, in `[0, 2 pi)`) of a direction; the direction
/// need not be normalised. At the zenith or nadir the azimuth is 0.
pub fn zenith_azimuth_of(dir: DVec3) -> (f64, f64) {
    let d = dir.normalize();
    let zenith_rad = d.z.clamp(-1.0, 1.0).acos();
    let azimuth_rad =
        if d.x == 0.0 && d.y == 0.0 { 0.0 } else { d.x.atan2(d.y).rem_euclid(std::f64::consts::TAU) };
    (zenith_rad, azimuth_rad)
}

/// A deterministic unit vector perpendicular to the unit vector `k` (any `k`).
///
/// Uses the branchless construction of Duff et al. (2017), "Building an orthonormal basis,
/// revisited", JCGT 6(1), which is continuous except where `k.z` changes sign.
pub fn perpendicular_basis(k: DVec3) -> DVec3 {
    let sign = 1.0_f64.copysign(k.z);
    let a = -1.0 / (sign + k.z);
    let b = k.x * k.y * a;
    DVec3::new(1.0 + sign * k.x * k.x * a, sign * b, -sign * k.x)
}

/// The local-meridian basis for a *view* direction `view` (observer -> sky): the unit vector
/// perpendicular to `view`, in the vertical plane through `view`, pointing toward the zenith.
///
/// This is the reference of all-sky AoP maps. At the zenith and nadir the meridian is undefined;
/// there the basis is the direction of north (+y), which is the limit when approaching the zenith
/// from the south along the meridian of azimuth 180 deg.
pub fn meridian_basis(view: DVec3) -> DVec3 {
    let v = view.normalize();
    let m = DVec3::Z - v * v.z;
    let n = m.length();
    if n < 1e-12 { DVec3::Y } else { m / n }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;
    use proptest::prelude::*;

    #[test]
    fn east_is_azimuth_90() {
        let e = dir_from_zenith_azimuth(std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2);
        assert_abs_diff_eq!(e, DVec3::X, epsilon = 1e-15);
        let n = dir_from_zenith_azimuth(std::f64::consts::FRAC_PI_2, 0.0);
        assert_abs_diff_eq!(n, DVec3::Y, epsilon = 1e-15);
    }

    #[test]
    fn meridian_points_up_and_is_perpendicular() {
        let v = dir_from_zenith_azimuth(1.0, 2.0);
        let m = meridian_basis(v);
        assert_abs_diff_eq!(m.dot(v), 0.0, epsilon = 1e-15);
        assert!(m.z > 0.0);
        // Coplanar with the vertical and the view.
        assert_abs_diff_eq!(m.dot(v.cross(DVec3::Z)), 0.0, epsilon = 1e-15);
    }

    proptest! {
        #[test]
        fn zenith_azimuth_round_trip(z in 0.01f64..3.13, a in 0.0f64..std::f64::consts::TAU) {
            let (z2, a2) = zenith_azimuth_of(dir_from_zenith_azimuth(z, a));
            prop_assert!((z - z2).abs() < 1e-12);
            prop_assert!((a - a2).abs() < 1e-9);
        }

        #[test]
        fn perpendicular_basis_is_unit_and_orthogonal(x in -1.0f64..1.0, y in -1.0f64..1.0, z in -1.0f64..1.0) {
            let k = DVec3::new(x, y, z);
            prop_assume!(k.length() > 1e-3);
            let k = k.normalize();
            let b = perpendicular_basis(k);
            prop_assert!((b.length() - 1.0).abs() < 1e-12);
            prop_assert!(b.dot(k).abs() < 1e-12);
        }
    }
}
