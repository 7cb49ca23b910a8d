//! The vectorised batch kernel of [`crate::RayleighSky`]: the formulas of
//! `RayleighSky::geometry` and [`crate::radiance::DividedExp`], written over lanes of 8
//! directions so that LLVM turns them into SIMD code.
//!
//! * Directions are processed in chunks of [`LANES`] (`[f64; 8]` arrays; the last chunk is
//!   padded with an ordinary sky direction whose results are dropped). The lanes compute the
//!   common case, a lit direction off the zenith, without branches. The rare other cases of the
//!   scalar code (below the horizon: zeros and the meridian basis; the zenith, q <= [`ZENITH_Q`]:
//!   basis north) are counted per chunk, and only a chunk that has one redoes those lanes with
//!   the scalar formulas ([`special_lane`]), which perform the same IEEE operations as the scalar
//!   code. At night the whole batch is zeros and meridian bases.
//! * Per band, g_b = amp_b / mu E(a_b, tau_b / mu) with a_b = tau_b / mu0 and exp(-a_b) per
//!   batch; E's series branch at |x| < 1e-2 is a select (its polynomial is evaluated only in
//!   chunks where a lane needs it), and exp(-b) is [`skypol_vmath::exp_nonpositive`] (<= 1 ulp;
//!   libm's is within 0.5 ulp), so a result differs from the previous scalar code (libm) by a
//!   few ulp, ~1e-14 relative next to the series switch (tested to 1e-13).
//! * Compiled three times, plain (SSE2 on x86-64), with `avx2` and with `avx512f` enabled (the
//!   lead's cloud-noise kernel does the same), chosen at run time. Only IEEE `+ - * / sqrt`,
//!   comparisons and selects, never `mul_add` (Rust never fuses a multiply and an add on its
//!   own, whatever the target features), so all give the same bits (tested).
//!
//! Two outputs: the spectral Stokes vectors of every band ([`spectral`]) and the band-weighted
//! sums ([`weighted`]: S0 = ang sum_b w0_b g_b, S1 = s1 sum_b wp_b g_b, S2 = s2 sum_b wp_b g_b,
//! without storing the bands).

use glam::{DVec3, DVec4};
use skypol_vmath::Isa;

use crate::sky_rayleigh::ZENITH_Q;

/// Directions per chunk.
pub(crate) const LANES: usize = 8;

/// Below this |b - a| the divided difference uses its Taylor series ([`crate::radiance`]).
const SERIES_BELOW: f64 = 1e-2;

/// The padding direction of a short last chunk (lit when the sun is up, off the zenith).
const PAD_VIEW: DVec3 = DVec3::new(0.6, 0.0, 0.8);

/// Everything that depends only on the time: the sun and the per-band constants (SoA).
#[derive(Clone, Copy, Debug)]
pub(crate) struct BatchConsts<'a> {
    /// Unit vector to the sun.
    pub(crate) sun: DVec3,
    /// True when the sun is above the horizon (mu0 > 0).
    pub(crate) sun_up: bool,
    /// The Rayleigh phase constant f (P11 ~ 1 + f cos^2 gamma).
    pub(crate) f: f64,
    /// d_max f.
    pub(crate) dmf: f64,
    /// F0 w norm tau / (4 pi) per band.
    pub(crate) amp: &'a [f64],
    /// Optical depth per band.
    pub(crate) tau: &'a [f64],
    /// a = tau / mu0 per band.
    pub(crate) a: &'a [f64],
    /// exp(-a) per band.
    pub(crate) exp_neg_a: &'a [f64],
}

/// The band-independent part of a chunk: basis and (ang, s1, s2, 1/mu), valid in the lanes of
/// lit directions off the zenith; `all_common` says whether every lane is such a direction.
struct Geometry {
    bx: [f64; LANES],
    by: [f64; LANES],
    bz: [f64; LANES],
    ang: [f64; LANES],
    s1: [f64; LANES],
    s2: [f64; LANES],
    inv_mu: [f64; LANES],
    all_common: bool,
}

/// Geometry of a chunk, for a lit direction off the zenith in every lane (the `q > ZENITH_Q`
/// branch of `RayleighSky::geometry`, same operations).
#[inline(always)]
fn geometry(c: &BatchConsts<'_>, views: &[DVec3; LANES]) -> Geometry {
    let (mut vx, mut vy, mut vz) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
    for l in 0..LANES {
        vx[l] = views[l].x;
        vy[l] = views[l].y;
        vz[l] = views[l].z;
    }
    let (sx, sy, sz) = (c.sun.x, c.sun.y, c.sun.z);
    let mut g = Geometry {
        bx: [0.0; LANES],
        by: [0.0; LANES],
        bz: [0.0; LANES],
        ang: [0.0; LANES],
        s1: [0.0; LANES],
        s2: [0.0; LANES],
        inv_mu: [0.0; LANES],
        all_common: false,
    };
    let mut common = 0u32;
    for l in 0..LANES {
        let (x, y, z) = (vx[l], vy[l], vz[l]);
        let cg = sx * x + sy * y + sz * z;
        let q = x * x + y * y;
        common += u32::from(z > 0.0 && q > ZENITH_Q);
        let inv_q = 1.0 / q;
        let root = inv_q.sqrt();
        g.bx[l] = -x * z * root;
        g.by[l] = -y * z * root;
        g.bz[l] = q * root;
        let e_m = sx * y - sy * x;
        let e_y = sz - cg * z;
        let pol = c.dmf * inv_q;
        g.s1[l] = pol * (e_m * e_m - e_y * e_y);
        g.s2[l] = pol * 2.0 * e_m * e_y;
        g.ang[l] = 1.0 + c.f * cg * cg;
        g.inv_mu[l] = 1.0 / z;
    }
    g.all_common = common == LANES as u32;
    g
}

/// The scalar `RayleighSky::geometry` (the same operations) for the rare directions: below the
/// horizon (`None`, meridian basis) or at the zenith (basis north); `Some((ang, s1, s2, 1/mu))`
/// when lit.
#[inline(never)]
fn special_lane(c: &BatchConsts<'_>, v: DVec3) -> (DVec3, Option<[f64; 4]>) {
    let vz = v.z;
    if !(vz > 0.0 && c.sun_up) {
        return (skypol_polar::meridian_basis(v), None);
    }
    let sun = c.sun;
    let cg = sun.dot(v);
    let q = v.x * v.x + v.y * v.y;
    let (basis, e_m, e_y, inv_q) = if q > ZENITH_Q {
        let inv_q = 1.0 / q;
        let basis = DVec3::new(-v.x * vz, -v.y * vz, q) * inv_q.sqrt();
        (basis, sun.x * v.y - sun.y * v.x, sun.z - cg * vz, inv_q)
    } else {
        // Zenith: basis north, y = (-z) x north = east.
        let e = sun.cross(v);
        (DVec3::Y, e.y, e.x, 1.0)
    };
    let pol = c.dmf * inv_q;
    let s1 = pol * (e_m * e_m - e_y * e_y);
    let s2 = pol * 2.0 * e_m * e_y;
    let ang = 1.0 + c.f * cg * cg;
    (basis, Some([ang, s1, s2, 1.0 / vz]))
}

/// E(a, b) for one lane: the same operations as a lane of [`band_g`].
#[inline(always)]
fn divided_exp(a: f64, exp_neg_a: f64, b: f64) -> f64 {
    let x = b - a;
    if x.abs() < SERIES_BELOW {
        exp_neg_a * series_h(x)
    } else {
        (exp_neg_a - skypol_vmath::exp_nonpositive(-b)) / x
    }
}

/// (1 - exp(-x)) / x = sum_n (-x)^n / (n + 1)!, truncated after x^5 (|x| < 1e-2).
#[inline(always)]
fn series_h(x: f64) -> f64 {
    1.0 + x * (-1.0 / 2.0 + x * (1.0 / 6.0 + x * (-1.0 / 24.0 + x * (1.0 / 120.0 + x * (-1.0 / 720.0)))))
}

/// g = amp / mu E(a, tau / mu) for every lane ([`crate::radiance::DividedExp::eval`]).
#[inline(always)]
fn band_g(inv_mu: &[f64; LANES], amp: f64, tau: f64, a: f64, exp_neg_a: f64) -> [f64; LANES] {
    let (mut x, mut e) = ([0.0; LANES], [0.0; LANES]);
    let mut series_lanes = 0u32;
    for l in 0..LANES {
        let b = tau * inv_mu[l];
        x[l] = b - a;
        // b >= 0 in the lanes that are kept.
        e[l] = (exp_neg_a - skypol_vmath::exp_nonpositive(-b)) / x[l];
        series_lanes += u32::from(x[l].abs() < SERIES_BELOW);
    }
    // The series only where a lane needs it (mu within ~1 % of mu0: rare); the same select as
    // the scalar code either way.
    if series_lanes > 0 {
        for l in 0..LANES {
            let series = exp_neg_a * series_h(x[l]);
            e[l] = if x[l].abs() < SERIES_BELOW { series } else { e[l] };
        }
    }
    let mut g = [0.0; LANES];
    for l in 0..LANES {
        g[l] = amp * inv_mu[l] * e[l];
    }
    g
}

/// Stores the bases of a chunk.
#[inline(always)]
fn store_basis(geo: &Geometry, basis: &mut [DVec3]) {
    for (l, b) in basis.iter_mut().enumerate() {
        *b = DVec3::new(geo.bx[l], geo.by[l], geo.bz[l]);
    }
}

/// (ang, s1, s2, 0) g, with the fourth component +0 (0 g would be -0 for an underflowed g = -0).
#[inline(always)]
fn stokes(asv: DVec4, g: f64) -> DVec4 {
    let p = asv * g;
    DVec4::new(p.x, p.y, p.z, 0.0)
}

/// Below this view cosine the one-band chunk hands a direction to the scalar path (its merged
/// reciprocal `1/(z x')` would lose range at grazing views).
const ONE_BAND_MIN_Z: f64 = 1e-100;

/// One chunk of the spectral kernel at a single band, with two divisions per lane instead of
/// three: with `x' = tau - a z` (= z (b - a)) and `r = 1/(z x')`, `1/mu = r x'` and
/// `g = amp (exp(-a) - exp(-b)) / x' = amp (exp(-a) - exp(-b)) r z` (the `1/mu` of g cancels the
/// `z` of `1/x`). At one band the divider (a division or square root costs ~2 cycles per lane on
/// AVX-512) is the bottleneck of `sky.rayleigh_1band`. The basis is computed exactly as in
/// [`geometry`] (every path returns the same basis); `1/mu` and g agree with [`geometry`] and
/// [`band_g`] up to the rounding of the reciprocal (a few ulp: the 1e-12 rule). The series is
/// chosen by `|x'| < 1e-2 z`, i.e. `|b - a| < 1e-2` up to rounding, where both forms agree to
/// ~2e-14. Directions that are not lit, at the zenith, or grazing (`z <= ONE_BAND_MIN_Z`) take
/// the scalar path.
#[inline(always)]
fn one_band_chunk(
    c: &BatchConsts<'_>,
    views: &[DVec3; LANES],
    n: usize,
    basis: &mut [DVec3],
    so: &mut [DVec4],
) {
    let (sx, sy, sz) = (c.sun.x, c.sun.y, c.sun.z);
    let (amp, tau, a, ena) = (c.amp[0], c.tau[0], c.a[0], c.exp_neg_a[0]);
    let mut common = 0u32;
    let mut series_lanes = 0u32;
    let (mut bx, mut by, mut bz) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
    let (mut s0, mut s1, mut s2) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
    let (mut xb, mut g_series_base) = ([0.0; LANES], [0.0; LANES]);
    for l in 0..LANES {
        let (x, y, z) = (views[l].x, views[l].y, views[l].z);
        let cg = sx * x + sy * y + sz * z;
        let q = x * x + y * y;
        common += u32::from(z > ONE_BAND_MIN_Z && q > ZENITH_Q);
        let xp = tau - a * z;
        let series = xp.abs() < SERIES_BELOW * z;
        series_lanes += u32::from(series);
        let xs = if series { 1.0 } else { xp };
        // The basis exactly as `geometry` computes it (every path returns the same basis).
        let inv_q = 1.0 / q;
        let root = inv_q.sqrt();
        let r = 1.0 / (z * xs);
        let inv_mu = r * xs;
        bx[l] = -x * z * root;
        by[l] = -y * z * root;
        bz[l] = q * root;
        let e_m = sx * y - sy * x;
        let e_y = sz - cg * z;
        let pol = c.dmf * inv_q;
        let b = tau * inv_mu;
        let g_direct = amp * (ena - skypol_vmath::exp_nonpositive(-b)) * (r * z);
        xb[l] = b - a;
        g_series_base[l] = amp * inv_mu * ena;
        let ang = 1.0 + c.f * cg * cg;
        s0[l] = ang * g_direct;
        s1[l] = pol * (e_m * e_m - e_y * e_y) * g_direct;
        s2[l] = pol * 2.0 * e_m * e_y * g_direct;
        // Keep the un-multiplied Stokes shape for the series lanes (below).
        if series {
            s0[l] = ang;
            s1[l] = pol * (e_m * e_m - e_y * e_y);
            s2[l] = pol * 2.0 * e_m * e_y;
        }
    }
    if series_lanes > 0 {
        // mu within ~1 % of mu0 (rare): g = amp / mu exp(-a) h(b - a), as `band_g`.
        for l in 0..LANES {
            let z = views[l].z;
            if (tau - a * z).abs() < SERIES_BELOW * z {
                let g = g_series_base[l] * series_h(xb[l]);
                s0[l] *= g;
                s1[l] *= g;
                s2[l] *= g;
            }
        }
    }
    // `basis` and `so` hold the chunk's `n` real directions (fewer than LANES in a tail).
    for (l, (bo, o)) in basis.iter_mut().zip(so.iter_mut()).enumerate() {
        *bo = DVec3::new(bx[l], by[l], bz[l]);
        *o = DVec4::new(s0[l], s1[l], s2[l], 0.0);
    }
    if common != LANES as u32 {
        for (v, (bo, o)) in views.iter().zip(basis.iter_mut().zip(so.iter_mut())).take(n) {
            if !(v.z > ONE_BAND_MIN_Z && v.x * v.x + v.y * v.y > ZENITH_Q) {
                special_spectral(c, *v, bo, std::slice::from_mut(o));
            }
        }
    }
}

/// Bands per block of the spectral kernel (the g values of a block stay on the stack).
const BAND_BLOCK: usize = 32;

/// One chunk of the spectral kernel: the first `n` directions of `views` are real, `basis` and
/// `so` hold exactly their outputs.
#[inline(always)]
fn spectral_chunk(
    c: &BatchConsts<'_>,
    views: &[DVec3; LANES],
    n: usize,
    basis: &mut [DVec3],
    so: &mut [DVec4],
) {
    let nb = c.amp.len();
    if nb == 1 {
        return one_band_chunk(c, views, n, basis, so);
    }
    let geo = geometry(c, views);
    store_basis(&geo, basis);
    {
        let mut gb = [[0.0; LANES]; BAND_BLOCK];
        let mut b0 = 0;
        while b0 < nb {
            let bn = BAND_BLOCK.min(nb - b0);
            for (k, gk) in gb.iter_mut().enumerate().take(bn) {
                let b = b0 + k;
                *gk = band_g(&geo.inv_mu, c.amp[b], c.tau[b], c.a[b], c.exp_neg_a[b]);
            }
            for (l, row) in so.chunks_exact_mut(nb).enumerate() {
                let asv = DVec4::new(geo.ang[l], geo.s1[l], geo.s2[l], 0.0);
                let row = &mut row[b0..b0 + bn];
                // Groups of 4 fixed-size stores (one broadcast, multiply and store per band).
                let (groups, tail) = row.as_chunks_mut::<4>();
                for (j, grp) in groups.iter_mut().enumerate() {
                    for (i, o) in grp.iter_mut().enumerate() {
                        *o = stokes(asv, gb[4 * j + i][l]);
                    }
                }
                let t0 = groups.len() * 4;
                for (i, o) in tail.iter_mut().enumerate() {
                    *o = stokes(asv, gb[t0 + i][l]);
                }
            }
            b0 += bn;
        }
    }
    if !geo.all_common {
        for ((v, bo), row) in views.iter().zip(basis.iter_mut()).zip(so.chunks_exact_mut(nb)).take(n) {
            if !(v.z > 0.0 && v.x * v.x + v.y * v.y > ZENITH_Q) {
                special_spectral(c, *v, bo, row);
            }
        }
    }
}

/// One rare direction of the spectral kernel, scalar.
#[inline(never)]
fn special_spectral(c: &BatchConsts<'_>, v: DVec3, basis: &mut DVec3, row: &mut [DVec4]) {
    let (b, geom) = special_lane(c, v);
    *basis = b;
    match geom {
        Some([ang, s1, s2, inv_mu]) => {
            let asv = DVec4::new(ang, s1, s2, 0.0);
            for (k, o) in row.iter_mut().enumerate() {
                let e = divided_exp(c.a[k], c.exp_neg_a[k], c.tau[k] * inv_mu);
                *o = stokes(asv, c.amp[k] * inv_mu * e);
            }
        }
        None => row.fill(DVec4::ZERO),
    }
}

/// Night: no light anywhere, meridian bases.
fn night(views: &[DVec3], basis: &mut [DVec3]) {
    for (v, b) in views.iter().zip(basis) {
        *b = skypol_polar::meridian_basis(*v);
    }
}

/// The spectral kernel body: `basis.len()` directions, `s` holds their bands direction-major.
#[inline(always)]
fn spectral_body(c: &BatchConsts<'_>, views: &[DVec3], basis: &mut [DVec3], s: &mut [DVec4]) {
    if !c.sun_up {
        night(views, basis);
        s.fill(DVec4::ZERO);
        return;
    }
    let nb = c.amp.len();
    let (full, rest) = views.as_chunks::<LANES>();
    let nf = full.len() * LANES;
    let (basis_full, basis_rest) = basis.split_at_mut(nf);
    let (s_full, s_rest) = s.split_at_mut(nf * nb);
    for ((v, bo), so) in
        full.iter().zip(basis_full.chunks_exact_mut(LANES)).zip(s_full.chunks_exact_mut(LANES * nb))
    {
        spectral_chunk(c, v, LANES, bo, so);
    }
    if !rest.is_empty() {
        let mut v = [PAD_VIEW; LANES];
        v[..rest.len()].copy_from_slice(rest);
        spectral_chunk(c, &v, rest.len(), basis_rest, s_rest);
    }
}

/// One chunk of the weighted kernel (as [`spectral_chunk`]; the outputs hold `n` directions).
#[inline(always)]
fn weighted_chunk(
    c: &BatchConsts<'_>,
    views: &[DVec3; LANES],
    n: usize,
    w_s0: &[f64],
    w_pol: &[f64],
    out: &mut WeightedOut<'_>,
) {
    let geo = geometry(c, views);
    store_basis(&geo, out.basis);
    let (mut sum0, mut sump) = ([0.0; LANES], [0.0; LANES]);
    for (b, (w0, wp)) in w_s0.iter().zip(w_pol).enumerate() {
        let g = band_g(&geo.inv_mu, c.amp[b], c.tau[b], c.a[b], c.exp_neg_a[b]);
        for l in 0..LANES {
            sum0[l] += w0 * g[l];
            sump[l] += wp * g[l];
        }
    }
    for l in 0..out.s0.len().min(n) {
        out.s0[l] = geo.ang[l] * sum0[l];
        out.s1[l] = geo.s1[l] * sump[l];
        out.s2[l] = geo.s2[l] * sump[l];
    }
    if !geo.all_common {
        for (l, v) in views.iter().enumerate().take(n) {
            if !(v.z > 0.0 && v.x * v.x + v.y * v.y > ZENITH_Q) {
                let (b, s) = special_weighted(c, *v, w_s0, w_pol);
                out.basis[l] = b;
                (out.s0[l], out.s1[l], out.s2[l]) = (s[0], s[1], s[2]);
            }
        }
    }
}

/// One rare direction of the weighted kernel, scalar (the same sums in the same order).
#[inline(never)]
fn special_weighted(c: &BatchConsts<'_>, v: DVec3, w_s0: &[f64], w_pol: &[f64]) -> (DVec3, [f64; 3]) {
    let (b, geom) = special_lane(c, v);
    match geom {
        Some([ang, s1, s2, inv_mu]) => {
            let (mut sum0, mut sump) = (0.0, 0.0);
            for (k, (w0, wp)) in w_s0.iter().zip(w_pol).enumerate() {
                let g = c.amp[k] * inv_mu * divided_exp(c.a[k], c.exp_neg_a[k], c.tau[k] * inv_mu);
                sum0 += w0 * g;
                sump += wp * g;
            }
            (b, [ang * sum0, s1 * sump, s2 * sump])
        }
        None => (b, [0.0; 3]),
    }
}

/// The weighted kernel body: per direction S0 = ang sum w0 g, S1 = s1 sum wp g, S2 = s2 sum wp g.
#[inline(always)]
fn weighted_body(
    c: &BatchConsts<'_>,
    views: &[DVec3],
    w_s0: &[f64],
    w_pol: &[f64],
    out: &mut WeightedOut<'_>,
) {
    if !c.sun_up {
        night(views, out.basis);
        out.s0.fill(0.0);
        out.s1.fill(0.0);
        out.s2.fill(0.0);
        return;
    }
    let (full, rest) = views.as_chunks::<LANES>();
    let chunks = full
        .iter()
        .zip(out.basis.chunks_mut(LANES))
        .zip(out.s0.chunks_mut(LANES))
        .zip(out.s1.chunks_mut(LANES))
        .zip(out.s2.chunks_mut(LANES));
    let mut done = 0;
    for ((((v, basis), s0), s1), s2) in chunks {
        weighted_chunk(c, v, LANES, w_s0, w_pol, &mut WeightedOut { basis, s0, s1, s2 });
        done += LANES;
    }
    if !rest.is_empty() {
        let mut v = [PAD_VIEW; LANES];
        v[..rest.len()].copy_from_slice(rest);
        let mut o = WeightedOut {
            basis: &mut out.basis[done..],
            s0: &mut out.s0[done..],
            s1: &mut out.s1[done..],
            s2: &mut out.s2[done..],
        };
        weighted_chunk(c, &v, rest.len(), w_s0, w_pol, &mut o);
    }
}

/// Output slices of the weighted kernel (all of the same length as the views).
pub(crate) struct WeightedOut<'a> {
    pub(crate) basis: &'a mut [DVec3],
    pub(crate) s0: &'a mut [f64],
    pub(crate) s1: &'a mut [f64],
    pub(crate) s2: &'a mut [f64],
}

skypol_vmath::multiversion! {
    fn spectral_at(c: &BatchConsts<'_>, views: &[DVec3], basis: &mut [DVec3], s: &mut [DVec4]) = spectral_body;
}

skypol_vmath::multiversion! {
    fn weighted_at(
        c: &BatchConsts<'_>,
        views: &[DVec3],
        w_s0: &[f64],
        w_pol: &[f64],
        out: &mut WeightedOut<'_>,
    ) = weighted_body;
}

/// Spectral Stokes vectors of `views` into `basis` (one per view) and `s` (`amp.len()` per view,
/// direction-major), with the kernel version `isa`.
pub(crate) fn spectral(isa: Isa, c: &BatchConsts<'_>, views: &[DVec3], basis: &mut [DVec3], s: &mut [DVec4]) {
    debug_assert!(basis.len() == views.len() && s.len() == views.len() * c.amp.len());
    spectral_at(isa, c, views, basis, s)
}

/// Band-weighted sums of `views` into `out`, with the kernel version `isa`.
pub(crate) fn weighted(
    isa: Isa,
    c: &BatchConsts<'_>,
    views: &[DVec3],
    w_s0: &[f64],
    w_pol: &[f64],
    out: &mut WeightedOut<'_>,
) {
    weighted_at(isa, c, views, w_s0, w_pol, out)
}
