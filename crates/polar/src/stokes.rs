//! Stokes vectors that carry their reference basis and propagation direction.
//!
//! Convention (crate docs, `docs/CONVENTIONS.md`): `basis_x` is a unit vector perpendicular to the
//! propagation direction `propagation`; the second axis is `y = propagation x basis_x`. The AoP
//! `chi` is measured from `basis_x` toward `y`, so `S1 = S0 d cos 2chi`, `S2 = S0 d sin 2chi`.

use glam::{DVec3, DVec4};

use crate::angle::wrap_half_turn_rad;
use crate::mueller;

/// A Stokes vector `[S0, S1, S2, S3]` with its 3-D reference frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stokes {
    /// Stokes components `[S0, S1, S2, S3]` (any radiometric unit, the same for all four).
    pub s: DVec4,
    /// Reference x axis: unit vector perpendicular to `propagation` (world or body frame, the same
    /// frame as `propagation`).
    pub basis_x: DVec3,
    /// Unit propagation direction of the light (for sky light: minus the view direction).
    pub propagation: DVec3,
}

impl Stokes {
    /// Unpolarized light of intensity `s0` propagating along `propagation` (unit). The basis is the
    /// deterministic [`crate::perpendicular_basis`] of the propagation direction.
    pub fn unpolarized(s0: f64, propagation: DVec3) -> Self {
        Self {
            s: DVec4::new(s0, 0.0, 0.0, 0.0),
            basis_x: crate::perpendicular_basis(propagation),
            propagation,
        }
    }

    /// Partially linearly polarized light of intensity `s0` and degree `dop`, whose electric field
    /// oscillates along `e_vector` (projected onto the plane perpendicular to `propagation`; it
    /// must not be parallel to it). The basis is the projected e-vector, so `S2 = 0`, `S1 = s0 dop`.
    pub fn linear(s0: f64, dop: f64, e_vector: DVec3, propagation: DVec3) -> Self {
        let x = (e_vector - propagation * e_vector.dot(propagation)).normalize();
        Self { s: DVec4::new(s0, s0 * dop, 0.0, 0.0), basis_x: x, propagation }
    }

    /// The second basis axis, `propagation x basis_x`.
    pub fn basis_y(&self) -> DVec3 {
        self.propagation.cross(self.basis_x)
    }

    /// Degree of polarization `sqrt(S1^2 + S2^2 + S3^2) / S0` (0 for `S0 <= 0`).
    pub fn dop(&self) -> f64 {
        if self.s.x <= 0.0 {
            return 0.0;
        }
        (self.s.y * self.s.y + self.s.z * self.s.z + self.s.w * self.s.w).sqrt() / self.s.x
    }

    /// Degree of linear polarization `sqrt(S1^2 + S2^2) / S0` (0 for `S0 <= 0`).
    pub fn dolp(&self) -> f64 {
        if self.s.x <= 0.0 {
            return 0.0;
        }
        self.s.y.hypot(self.s.z) / self.s.x
    }

    /// Angle of polarization in this basis, from `basis_x` toward `basis_y`, in `[0, pi)`.
    pub fn aop_rad(&self) -> f64 {
        wrap_half_turn_rad(0.5 * self.s.z.atan2(self.s.y))
    }

    /// Unit vector along the major axis of the polarization ellipse (the e-vector), in the frame of
    /// `basis_x`. Its sign is arbitrary (an axis).
    pub fn e_vector(&self) -> DVec3 {
        let chi = 0.5 * self.s.z.atan2(self.s.y);
        self.basis_x * chi.cos() + self.basis_y() * chi.sin()
    }

    /// Angle, from `basis_x` toward `basis_y`, of the projection of the 3-D `axis` onto the plane
    /// perpendicular to the propagation direction.
    pub fn linear_angle_of(&self, axis: DVec3) -> f64 {
        axis.dot(self.basis_y()).atan2(axis.dot(self.basis_x))
    }

    /// The same light expressed in another reference basis. `new_x` is projected onto the plane
    /// perpendicular to the propagation direction and normalised (it must not be parallel to it).
    pub fn in_basis(&self, new_x: DVec3) -> Self {
        let theta = self.linear_angle_of(new_x);
        let x = (new_x - self.propagation * new_x.dot(self.propagation)).normalize();
        Self { s: mueller::rotator(theta) * self.s, basis_x: x, propagation: self.propagation }
    }

    /// Intensity transmitted by a linear diattenuator whose 3-D transmission axis `axis` is
    /// projected onto the plane perpendicular to the ray, with intensity transmittances `t_max`
    /// and `t_min` (Mitsuba 3 `diattenuator`, first row of `R^T M R`):
    /// `I = a S0 + b (S1 cos 2theta + S2 sin 2theta)`, `a = (t_max + t_min)/2`, `b = (t_max - t_min)/2`.
    pub fn transmitted_intensity(&self, axis: DVec3, t_max: f64, t_min: f64) -> f64 {
        let theta = self.linear_angle_of(axis);
        let (s2t, c2t) = (2.0 * theta).sin_cos();
        0.5 * (t_max + t_min) * self.s.x + 0.5 * (t_max - t_min) * (self.s.y * c2t + self.s.z * s2t)
    }

    /// The light after a linear diattenuator (see [`Stokes::transmitted_intensity`]), expressed in
    /// the basis of the diattenuator's projected axis.
    pub fn through_diattenuator(&self, axis: DVec3, t_max: f64, t_min: f64) -> Self {
        let local = self.in_basis(axis);
        Self { s: mueller::diattenuator(t_max, t_min) * local.s, ..local }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;
    use proptest::prelude::*;

    fn unit(x: f64, y: f64, z: f64) -> DVec3 {
        DVec3::new(x, y, z).normalize()
    }

    #[test]
    fn handedness_looking_into_the_beam() {
        // Light coming down from the zenith (propagation -z). With basis x = east the second axis is
        // (-z) x (+x) = -y (south), so AoP grows from east toward south: the mirror image of the
        // map seen from above, as expected when looking up into the beam.
        let s = Stokes::linear(1.0, 1.0, DVec3::NEG_Y, DVec3::NEG_Z).in_basis(DVec3::X);
        assert_abs_diff_eq!(s.basis_y(), DVec3::NEG_Y, epsilon = 1e-15);
        assert_abs_diff_eq!(s.aop_rad(), std::f64::consts::FRAC_PI_2, epsilon = 1e-12);
        let s45 = Stokes::linear(1.0, 1.0, unit(1.0, -1.0, 0.0), DVec3::NEG_Z).in_basis(DVec3::X);
        assert_abs_diff_eq!(s45.aop_rad(), std::f64::consts::FRAC_PI_4, epsilon = 1e-12);
        assert_abs_diff_eq!(s45.s.z, 1.0, epsilon = 1e-12);
    }

    proptest! {
        /// Changing the basis changes the components but not the light: intensity, DoP and the
        /// 3-D e-vector are invariant, and a round trip restores the components.
        #[test]
        fn basis_change_preserves_the_light(
            kx in -1.0f64..1.0, ky in -1.0f64..1.0, kz in -1.0f64..1.0,
            ex in -1.0f64..1.0, ey in -1.0f64..1.0, ez in -1.0f64..1.0,
            bx in -1.0f64..1.0, by in -1.0f64..1.0, bz in -1.0f64..1.0,
            d in 0.0f64..1.0,
        ) {
            let k = DVec3::new(kx, ky, kz);
            prop_assume!(k.length() > 0.1);
            let k = k.normalize();
            let e = DVec3::new(ex, ey, ez);
            let b = DVec3::new(bx, by, bz);
            prop_assume!(e.cross(k).length() > 0.1 && b.cross(k).length() > 0.1);
            let s = Stokes::linear(2.0, d, e, k);
            let t = s.in_basis(b);
            prop_assert!((t.s.x - 2.0).abs() < 1e-12);
            prop_assert!((t.dop() - d).abs() < 1e-12);
            prop_assert!(t.basis_x.dot(k).abs() < 1e-12);
            if d > 1e-6 {
                prop_assert!(t.e_vector().cross(s.e_vector()).length() < 1e-9);
            }
            let back = t.in_basis(s.basis_x);
            prop_assert!((back.s - s.s).length() < 1e-12);
        }

        /// Malus' law with 3-D axes: the transmitted intensity depends only on the angle between the
        /// e-vector and the projected polarizer axis.
        #[test]
        fn malus_law_3d(chi in 0.0f64..3.2, theta in 0.0f64..3.2, tilt in -0.9f64..0.9) {
            let k = DVec3::NEG_Z;
            let e = DVec3::new(chi.cos(), chi.sin(), 0.0);
            // A polarizer axis tilted out of the plane projects onto (cos theta, sin theta, 0).
            let axis = DVec3::new(theta.cos(), theta.sin(), tilt);
            let s = Stokes::linear(1.0, 1.0, e, k);
            let i = s.transmitted_intensity(axis, 1.0, 0.0);
            prop_assert!((i - (chi - theta).cos().powi(2)).abs() < 1e-12);
            let full = s.through_diattenuator(axis, 1.0, 0.0);
            prop_assert!((full.s.x - i).abs() < 1e-12);
            prop_assert!(full.dop() > 1.0 - 1e-9 || full.s.x < 1e-12);
        }

        /// The extinction ratio sets the minimum of the transmission exactly: t_min for light
        /// polarized across the axis, t_max along it.
        #[test]
        fn extinction_sets_the_minimum(t_max in 0.1f64..1.0, er in 1.0f64..1e5, chi in 0.0f64..3.2) {
            let k = DVec3::new(0.3, -0.2, -0.9).normalize();
            let s = Stokes::linear(1.0, 1.0, DVec3::new(chi.cos(), chi.sin(), 0.1), k);
            let e = s.e_vector();
            let across = k.cross(e);
            let t_min = t_max / er;
            prop_assert!((s.transmitted_intensity(across, t_max, t_min) - t_min).abs() < 1e-12);
            prop_assert!((s.transmitted_intensity(e, t_max, t_min) - t_max).abs() < 1e-12);
        }
    }
}
