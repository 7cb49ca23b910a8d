//! The per-pixel arithmetic of [`crate::map`] over lanes: band-weighted Stokes in the light field's
//! basis -> the local-meridian basis -> `S0, S1, S2, DoP, AoP` as f32.
//!
//! The operations are exactly those of [`crate::map::meridian_stokes`] and
//! [`crate::map::dop_aop`] (same IEEE operations in the same order, selects instead of branches),
//! except `atan2`, which is [`skypol_vmath::atan2`] (within 2 ulp of libm's): outputs equal the
//! scalar reference's bit for bit except where that 2-ulp difference changes the f32 rounding of
//! the AoP (tested). The loop over lanes is compiled for the baseline target, AVX2 and AVX-512
//! (chosen at run time, bit-identical: no FMA, tested).

use glam::DVec3;
use skypol_polar::wrap_signed_quarter_turn_rad;
pub(crate) use skypol_vmath::Isa;
use std::f64::consts::{FRAC_PI_2, PI};

/// Lanes per step.
const LANES: usize = 8;

/// One row's inputs, all of the same length: the views, the light field's bases and the
/// band-weighted S0, S1, S2 in those bases.
pub(crate) struct PixelsIn<'a> {
    /// View directions (observer -> sky).
    pub views: &'a [DVec3],
    /// Reference bases of the Stokes vectors.
    pub basis_x: &'a [DVec3],
    /// Band-weighted S0.
    pub s0: &'a [f64],
    /// Band-weighted S1 in `basis_x`.
    pub s1: &'a [f64],
    /// Band-weighted S2 in `basis_x`.
    pub s2: &'a [f64],
}

/// One row's outputs (f32, in the order of the inputs): S0, S1, S2 (meridian basis), DoP, AoP.
#[derive(Default)]
pub(crate) struct PixelsOut {
    /// The five channels.
    pub ch: [Vec<f32>; 5],
}

/// Branch-free select.
#[inline(always)]
fn sel(c: bool, a: f64, b: f64) -> f64 {
    if c { a } else { b }
}

/// Eight pixels; returns true if some AoP needs the general wrap (`0.5 atan2` outside `[-pi/2,
/// pi/2]`, which the vmath bound rules out; kept for safety).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn lanes(
    v: &[[f64; LANES]; 3],
    b: &[[f64; LANES]; 3],
    s0: &[f64; LANES],
    s1: &[f64; LANES],
    s2: &[f64; LANES],
    out: &mut [[f32; LANES]; 5],
    aop64: &mut [f64; LANES],
) -> bool {
    let mut wrap_needed = false;
    for i in 0..LANES {
        let (vx, vy, vz) = (v[0][i], v[1][i], v[2][i]);
        let (bx, by, bz) = (b[0][i], b[1][i], b[2][i]);
        // meridian_basis: v.normalize(), m = Z - v v.z, m / |m| (Y at the zenith).
        let r = 1.0 / ((vx * vx + vy * vy) + vz * vz).sqrt();
        let (nx, ny, nz) = (vx * r, vy * r, vz * r);
        let (mx, my, mz) = (0.0 - nx * nz, 0.0 - ny * nz, 1.0 - nz * nz);
        let mn = ((mx * mx + my * my) + mz * mz).sqrt();
        let small = mn < 1e-12;
        let (mx, my, mz) = (sel(small, 0.0, mx / mn), sel(small, 1.0, my / mn), sel(small, 0.0, mz / mn));
        // k = -view; c = m . x, sn = m . (k x x).
        let (kx, ky, kz) = (-vx, -vy, -vz);
        let (cx, cy, cz) = (ky * bz - by * kz, kz * bx - bz * kx, kx * by - bx * ky);
        let c = (mx * bx + my * by) + mz * bz;
        let sn = (mx * cx + my * cy) + mz * cz;
        let norm = c * c + sn * sn;
        let cos2 = (c * c - sn * sn) / norm;
        let sin2 = 2.0 * c * sn / norm;
        let keep = norm == 0.0;
        let q = sel(keep, s1[i], cos2 * s1[i] + sin2 * s2[i]);
        let u = sel(keep, s2[i], -sin2 * s1[i] + cos2 * s2[i]);
        // dop_aop (S3 = 0: (q^2 + u^2) + 0^2 is q^2 + u^2 bit for bit).
        let lit = s0[i] > 0.0;
        let dop = (q * q + u * u).sqrt() / s0[i];
        let half = 0.5 * skypol_vmath::atan2(u, q);
        let w = half + FRAC_PI_2;
        // rem_euclid(w, pi) is w itself for w in [0, pi) (and 0 at pi): the wrap of the reference.
        wrap_needed |= lit && !(0.0..=PI).contains(&w);
        let aop = sel(w >= PI, 0.0, w) - FRAC_PI_2;
        let unpolarized = q == 0.0 && u == 0.0;
        let aop = sel(lit && !unpolarized, aop, 0.0);
        out[0][i] = s0[i] as f32;
        out[1][i] = q as f32;
        out[2][i] = u as f32;
        out[3][i] = sel(lit, dop, 0.0) as f32;
        out[4][i] = aop as f32;
        aop64[i] = sel(lit && !unpolarized, half, 0.0);
    }
    wrap_needed
}

/// The loop over steps of [`LANES`], inlined into each target-specific entry point.
#[inline(always)]
fn pixels_generic(input: &PixelsIn<'_>, out: &mut PixelsOut) {
    let n = input.views.len();
    for ch in &mut out.ch {
        ch.resize(n, 0.0);
    }
    let mut start = 0;
    while start < n {
        let len = LANES.min(n - start);
        // Padding lanes: a valid zenith view with zero light (their outputs are dropped).
        let mut v = [[0.0; LANES], [0.0; LANES], [1.0; LANES]];
        let mut b = [[1.0; LANES], [0.0; LANES], [0.0; LANES]];
        let (mut s0, mut s1, mut s2) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
        for j in 0..len {
            let (vv, bb) = (input.views[start + j], input.basis_x[start + j]);
            (v[0][j], v[1][j], v[2][j]) = (vv.x, vv.y, vv.z);
            (b[0][j], b[1][j], b[2][j]) = (bb.x, bb.y, bb.z);
        }
        s0[..len].copy_from_slice(&input.s0[start..start + len]);
        s1[..len].copy_from_slice(&input.s1[start..start + len]);
        s2[..len].copy_from_slice(&input.s2[start..start + len]);
        let mut o = [[0.0f32; LANES]; 5];
        let mut aop64 = [0.0; LANES];
        if lanes(&v, &b, &s0, &s1, &s2, &mut o, &mut aop64) {
            // The reference's wrap (0 where unlit or unpolarized, as wrap(0) = 0).
            for j in 0..len {
                o[4][j] = wrap_signed_quarter_turn_rad(aop64[j]) as f32;
            }
        }
        for (ch, oc) in out.ch.iter_mut().zip(&o) {
            ch[start..start + len].copy_from_slice(&oc[..len]);
        }
        start += len;
    }
}

skypol_vmath::multiversion! {
    /// The five output channels of a row of pixels, with the given kernel level (or the best one
    /// below it that this CPU runs).
    pub(crate) fn pixels_with(input: &PixelsIn<'_>, out: &mut PixelsOut) = pixels_generic;
}
