//! TMS single-scatter correction of a delta-M truncated solution (Nakajima & Tanaka 1988,
//! JQSRT 40:51, the "TMS method", their eqs. 13-15).
//!
//! Delta-M (Wiscombe 1977) removes the forward peak `f` of each phase matrix and scales the
//! layer (`tau' = (1 - omega f) tau`, `omega' = (1 - f) omega / (1 - omega f)`): fluxes and
//! radiances away from the sun stay right, but the single-scattered light within a few degrees
//! of the sun, which the peak carries, is lost (docs/PHYSICS.md sec. 6.10). TMS puts it back:
//! the truncated problem's single scattering of the direct beam, computed with the truncated
//! matrix `F*`, is replaced by the same path integral with `F / (1 - f)` (so that
//! `omega' tau' F / (1 - f) = omega tau F`, the exact scattering strength), keeping the scaled
//! extinction along the paths:
//!
//! `Delta S(mu, phi) = F0 / (4 pi) sum_k omega'_k [F_k(Theta) / (1 - f_k) - F*_k(Theta)] col 1
//!   x (1/mu) int_layer k exp(-t/mu0) exp(-(T - t)/mu) dt'`
//!
//! for the downward light at the ground seen at cosine `mu` (`T` the scaled optical depth of
//! the atmosphere, `t` the scaled depth). Only the first column of the matrix matters (the sun
//! is unpolarized): `Delta I = Delta a1 G`, and the polarized part `-Delta b1 G` along the
//! normal of the scattering plane, rotated into the meridian basis of the view (the solver's
//! frame, [`crate::fourier`]). Plane-parallel beam (`exp(-t/mu0)`); with the pseudo-spherical
//! beam of the solver the correction uses the same plane-parallel path, an approximation of
//! the order of the beam's sphericity (small for sun zenith angles below ~75 deg). No I/O.

use crate::phase::{GreekCoefficients, delta_m_scaling};
use crate::solver::Layer;
use std::f64::consts::PI;

/// The TMS correction of the downward Stokes `[I, Q, U]` at the ground for the solar beam at
/// cosine `mu0` (> 0) and flux `solar_flux` (per unit area normal to the beam), view cosine
/// `mu` (>= 0, the light travels downward at that cosine; 0 is the horizon's limit) and
/// azimuth `phi_rad` of travel relative to the beam (the conventions of [`crate::Solution::ground_down`]), for `layers`
/// (top first, unscaled optical depths) whose phase matrices `phases` the solver truncated by
/// delta-M to `2 streams` terms (`streams` = the solver's nodes per hemisphere). A phase with
/// at most `2 streams` terms is not truncated and contributes nothing. Add the result to the
/// solver's radiance.
pub fn tms_correction_down(
    phases: &[GreekCoefficients],
    streams: usize,
    layers: &[Layer],
    mu0: f64,
    mu: f64,
    phi_rad: f64,
    solar_flux: f64,
) -> [f64; 3] {
    debug_assert!(mu >= 0.0 && mu0 > 0.0, "mu {mu}, mu0 {mu0}");
    // the difference matrix per phase (first column) at the scattering angle
    let (s0, su) = ((1.0 - mu0 * mu0).max(0.0).sqrt(), (1.0 - mu * mu).max(0.0).sqrt());
    let k_in = [s0, 0.0, -mu0];
    let k_out = [su * phi_rad.cos(), su * phi_rad.sin(), -mu];
    let c = (k_in[0] * k_out[0] + k_in[1] * k_out[1] + k_in[2] * k_out[2]).clamp(-1.0, 1.0);
    let n_keep = 2 * streams;
    let parts: Vec<(f64, f64, f64)> = phases
        .iter()
        .map(|p| {
            if p.lmax() < n_keep {
                return (0.0, 0.0, 0.0);
            }
            let t = p.delta_m(n_keep);
            let (full, cut) = (p.eval(c), t.coefficients.eval(c));
            let k = 1.0 / (1.0 - t.fraction);
            (t.fraction, k * full[0] - cut[0], k * full[4] - cut[4])
        })
        .collect();
    // scaled layers and the path integral
    let scaled: Vec<(f64, f64)> = layers
        .iter()
        .map(|l| delta_m_scaling(l.optical_depth, l.single_scattering_albedo, parts[l.phase].0))
        .collect();
    let below = depths_below(&scaled.iter().map(|s| s.0).collect::<Vec<_>>());
    let (mut da1, mut db1, mut top) = (0.0, 0.0, 0.0);
    for ((l, &(d, omega)), &b) in layers.iter().zip(&scaled).zip(&below) {
        let (_, a1, b1) = parts[l.phase];
        if a1 != 0.0 || b1 != 0.0 {
            // (1/mu) int_0^d exp(-(top + x)/mu0) exp(-(d + b - x)/mu) dx, without overflow
            let g = path_factor(omega, d, top, b, mu0, mu);
            da1 += a1 * g;
            db1 += b1 * g;
        }
        top += d;
    }
    let norm = solar_flux / (4.0 * PI);
    // polarized part along e = k_in x k_out (perpendicular to the scattering plane) when
    // -b1 > 0; its angle in the view's meridian basis (e_theta, e_phi) of k_out
    let e = [
        k_in[1] * k_out[2] - k_in[2] * k_out[1],
        k_in[2] * k_out[0] - k_in[0] * k_out[2],
        k_in[0] * k_out[1] - k_in[1] * k_out[0],
    ];
    let x = [-mu * phi_rad.cos(), -mu * phi_rad.sin(), -su];
    let y = [-phi_rad.sin(), phi_rad.cos(), 0.0];
    let (ex, ey) = (e[0] * x[0] + e[1] * x[1] + e[2] * x[2], e[0] * y[0] + e[1] * y[1] + e[2] * y[2]);
    let chi2 = 2.0 * ey.atan2(ex);
    let p = -db1 * norm;
    [da1 * norm, p * chi2.cos(), p * chi2.sin()]
}

/// The path factor of a layer (Nakajima & Tanaka 1988 eq. 14, plane-parallel beam):
/// `G = omega' (1/mu) int_layer exp(-t/mu0) exp(-(T - t)/mu) dt` for a layer of scaled optical
/// depth `d` and albedo `omega'` whose top is at scaled depth `top` and which has the scaled
/// depth `below` beneath it (`T = top + d + below`), sun cosine `mu0` > 0, view cosine `mu` >= 0
/// (the horizon's limit at 0: only the lowest layer, `below = 0` exactly, sees the ground; a
/// `below` formed as `T - top - d` can be a rounding error above 0, which would zero the lowest
/// layer at the horizon). The integral is referred to the end of the layer where the integrand
/// is largest, so that no exponential overflows (low sun, thick deck).
pub fn path_factor(omega: f64, d: f64, top: f64, below: f64, mu0: f64, mu: f64) -> f64 {
    if mu <= mu0 {
        // from the bottom: y above the layer's bottom, exponent -(top + d)/mu0 - b/mu - y a
        let b = below.max(0.0);
        if mu <= 0.0 {
            // the lowest layer of non-zero depth: a layer of none scatters nothing
            return if b > 0.0 || d <= 0.0 { 0.0 } else { omega * (-(top + d) / mu0).exp() };
        }
        let a = 1.0 / mu - 1.0 / mu0; // >= 0
        let f = if a * d < 1e-12 { d / mu } else { -(-a * d).exp_m1() / (a * mu) };
        omega * (-(top + d) / mu0 - b / mu).exp() * f
    } else {
        // from the top: x below the layer's top, exponent -top/mu0 - (d + below)/mu - x a
        let a = 1.0 / mu0 - 1.0 / mu; // > 0
        let f = if a * d < 1e-12 { d / mu } else { -(-a * d).exp_m1() / (a * mu) };
        omega * (-top / mu0 - (d + below) / mu).exp() * f
    }
}

/// The optical depth below each of the layers of depths `d` (top first), summed from the ground
/// up: exactly 0 for the lowest layer, as [`path_factor`] needs at the horizon (`total - top -
/// d` can round to a hair above 0 there).
pub fn depths_below(d: &[f64]) -> Vec<f64> {
    let mut below = vec![0.0; d.len()];
    for k in (1..d.len()).rev() {
        below[k - 1] = below[k] + d[k];
    }
    below
}

#[cfg(test)]
#[path = "tms_tests.rs"]
mod tests;
