//! Single-scatter sky radiance at the bottom of a plane-parallel layer.
//!
//! Liou (2002), An Introduction to Atmospheric Radiation, 2nd ed., sec. 6.3 (single-scattering
//! approximation, diffuse downward radiance at the surface tau): for view and sun zenith cosines
//! mu, mu0 > 0,
//!
//! L = F0 w P11(gamma) mu0 / (4 pi (mu0 - mu)) (exp(-tau/mu0) - exp(-tau/mu)),
//!
//! with the limit L = F0 w P11 tau exp(-tau/mu) / (4 pi mu) at mu = mu0.
//!
//! Numerically stable form used here (no cancellation near mu = mu0, no overflow near the
//! horizon): with a = tau/mu0, b = tau/mu and x = b - a,
//! mu0 / (mu0 - mu) = tau / (mu x), so
//!
//! L = F0 w P11 (tau / (4 pi mu)) E(a, b),   E(a, b) = (exp(-a) - exp(-b)) / (b - a),
//!
//! the divided difference of exp(-t), symmetric in a and b, E(a, a) = exp(-a). It is evaluated as
//! exp(-min(a, b)) h(|b - a|) with h(d) = (1 - exp(-d)) / d = -expm1(-d) / d in (0, 1], h(0) = 1:
//! no cancellation near mu = mu0, no overflow at grazing sun or view, continuous across
//! mu = mu0, and L -> F0 w P11 tau / (4 pi mu) as tau -> 0 (optically thin limit).
//!
//! [`DividedExp`] is the fast per-band variant used by the sky models: exp(-a) is computed once
//! per time and only exp(-b) per direction (one `exp` per band and direction), with a series
//! where |b - a| is small.

use std::f64::consts::PI;

/// `(1 - exp(-x)) / x`, with the value 1 at x = 0; accurate to a few ulp for all finite x.
#[inline]
pub fn one_minus_exp_neg_over_x(x: f64) -> f64 {
    if x == 0.0 { 1.0 } else { -(-x).exp_m1() / x }
}

/// The geometric and optical-depth factor of the single-scatter radiance,
/// `G = L / (F0 w P11) = (tau / (4 pi mu)) exp(-tau/mu0) h(tau/mu - tau/mu0)`, sr^-1.
/// Zero when `mu <= 0` or `mu0 <= 0` (below the horizon, or night).
#[inline]
pub fn single_scatter_factor(mu: f64, mu0: f64, tau: f64) -> f64 {
    if !(mu > 0.0 && mu0 > 0.0) {
        return 0.0;
    }
    let inv_mu = 1.0 / mu;
    let a = tau / mu0;
    let b = tau * inv_mu;
    tau * inv_mu * (-a.min(b)).exp() * one_minus_exp_neg_over_x((b - a).abs()) / (4.0 * PI)
}

/// Below this |b - a| the divided difference uses its Taylor series (error < 1e-16 relative);
/// above it the direct difference loses at most eps / 1e-2 ~ 2e-14 relative.
const SERIES_BELOW: f64 = 1e-2;

/// E(a, b) = (exp(-a) - exp(-b)) / (b - a) for a fixed `a` (one band at one time), evaluated for
/// many `b` with one `exp` each.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DividedExp {
    a: f64,
    exp_neg_a: f64,
}

impl DividedExp {
    /// Prepares E(a, .) for `a >= 0`.
    #[inline]
    pub fn new(a: f64) -> Self {
        Self { a, exp_neg_a: (-a).exp() }
    }

    /// E(a, b) for `b >= 0`. exp(-b) is [`skypol_vmath::exp`] (<= 1 ulp), as in the vectorised
    /// Rayleigh kernel, so that the scalar and batch paths of the sky models agree; near the
    /// series switch the difference amplifies it by exp(-a) / |exp(-a) - exp(-b)| <= ~100: within
    /// ~1e-14 relative of the exact divided difference.
    #[inline(always)]
    pub fn eval(&self, b: f64) -> f64 {
        let x = b - self.a;
        if x.abs() < SERIES_BELOW {
            // exp(-a) (1 - exp(-x)) / x = exp(-a) sum_n (-x)^n / (n + 1)!
            let h = 1.0
                + x * (-1.0 / 2.0
                    + x * (1.0 / 6.0 + x * (-1.0 / 24.0 + x * (1.0 / 120.0 + x * (-1.0 / 720.0)))));
            self.exp_neg_a * h
        } else {
            (self.exp_neg_a - skypol_vmath::exp(-b)) / x
        }
    }
}

/// Single-scatter spectral radiance (unit of `f0_w_m2_nm` per sr, i.e. W m^-2 sr^-1 nm^-1 for F0
/// in W m^-2 nm^-1): `F0 w P11 G(mu, mu0, tau)` ([`single_scatter_factor`]).
#[inline]
pub fn single_scatter_radiance(f0_w_m2_nm: f64, albedo: f64, p11: f64, mu: f64, mu0: f64, tau: f64) -> f64 {
    f0_w_m2_nm * albedo * p11 * single_scatter_factor(mu, mu0, tau)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The textbook form, evaluated naively (fine away from mu = mu0).
    fn textbook(mu: f64, mu0: f64, tau: f64) -> f64 {
        mu0 / (4.0 * PI * (mu0 - mu)) * ((-tau / mu0).exp() - (-tau / mu).exp())
    }

    #[test]
    fn matches_the_textbook_form_away_from_the_diagonal() {
        for (mu, mu0, tau) in [(0.3, 0.8, 0.1), (0.9, 0.2, 0.3), (0.05, 0.5, 0.0973), (0.7, 0.69, 1.0)] {
            let g = single_scatter_factor(mu, mu0, tau);
            let t = textbook(mu, mu0, tau);
            assert!((g / t - 1.0).abs() < 1e-10, "{mu} {mu0} {tau}: {g} vs {t}");
        }
    }

    /// Continuity across mu = mu0, and the published limit exactly there.
    #[test]
    fn continuous_across_mu_equal_mu0() {
        let (mu0, tau): (f64, f64) = (0.6, 0.0973);
        let limit = tau * (-tau / mu0).exp() / (4.0 * PI * mu0);
        assert!((single_scatter_factor(mu0, mu0, tau) / limit - 1.0).abs() < 1e-15);
        for eps in [1e-3, 1e-6, 1e-9, 1e-12, 1e-15] {
            for s in [-1.0, 1.0] {
                let g = single_scatter_factor(mu0 + s * eps, mu0, tau);
                // The derivative of G in mu is O(G / mu), so the change is ~eps relative.
                assert!((g / limit - 1.0).abs() < 5.0 * eps + 1e-14, "eps {eps}: {g} vs {limit}");
            }
        }
    }

    /// tau -> 0: G -> tau / (4 pi mu).
    #[test]
    fn optically_thin_limit() {
        let (mu, mu0) = (0.4, 0.9);
        for tau in [1e-4, 1e-7, 1e-10] {
            let g = single_scatter_factor(mu, mu0, tau);
            let thin = tau / (4.0 * PI * mu);
            assert!((g / thin - 1.0).abs() < 5.0 * tau / mu, "tau {tau}");
        }
        assert_eq!(single_scatter_factor(0.4, 0.9, 0.0), 0.0);
    }

    #[test]
    fn zero_below_the_horizon_and_at_night_and_finite_at_grazing() {
        assert_eq!(single_scatter_factor(-0.1, 0.5, 0.1), 0.0);
        assert_eq!(single_scatter_factor(0.5, -0.1, 0.1), 0.0);
        assert_eq!(single_scatter_factor(0.0, 0.5, 0.1), 0.0);
        let g = single_scatter_factor(1e-300, 0.5, 0.1);
        assert!(g.is_finite() && g >= 0.0);
        let g = single_scatter_factor(0.5, 1e-300, 0.1);
        assert!(g.is_finite() && g >= 0.0);
        assert_eq!(
            single_scatter_radiance(2.0, 1.0, 0.5, 0.5, 0.5, 0.1),
            2.0 * 0.5 * single_scatter_factor(0.5, 0.5, 0.1)
        );
    }

    /// The fast divided difference agrees with the expm1 form on both sides of the series switch.
    #[test]
    fn divided_exp_matches_reference() {
        for a in [0.0, 0.05, 0.3, 2.0, 800.0] {
            let d = DividedExp::new(a);
            for x in [-0.5, -0.0100001, -0.0099999, -1e-7, 0.0, 1e-9, 0.0099999, 0.0100001, 0.7, 50.0, 1e6] {
                let b = a + x;
                if b < 0.0 {
                    continue;
                }
                let reference = (-a.min(b)).exp() * one_minus_exp_neg_over_x((b - a).abs());
                let got = d.eval(b);
                let tol = 1e-13 * reference + 1e-300;
                assert!((got - reference).abs() <= tol, "a {a} x {x}: {got} vs {reference}");
            }
        }
    }
}
