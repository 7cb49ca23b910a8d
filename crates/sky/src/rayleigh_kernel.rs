//! The vectorised batch kernel of [`crate::RayleighSky`]: the formulas of
//! `RayleighSky::geometry` and [`crate::radiance::DividedExp`], written over lanes of 8
//! directions so that LLVM turns them into SIMD code.
//!
//! * Directions are processed in chunks of [`LANES`] (`[f64; 8]` arrays, the last chunk padded
//!   with unlit zero vectors). The per-direction geometry is branch-free: below the horizon, at night and
//!   at the zenith (q <= [`ZENITH_Q`]) the cases of the scalar code become selects.
//! * Per band, g_b = amp_b / mu E(a_b, tau_b / mu) with a_b = tau_b / mu0 and exp(-a_b) per
//!   batch; E's series switch at |x| < 1e-2 is a select between both branches (both are
//!   computed), and exp(-b) is [`skypol_vmath::exp`] (<= 1 ulp; libm's is within 0.5 ulp), so a
//!   result differs from the scalar formulas by a few ulp at most (tested to 1e-13 relative).
//! * The basis of unlit directions (below the horizon, night) is [`skypol_polar::meridian_basis`]
//!   as in the scalar code, computed lane by lane only in chunks that have such a direction (a
//!   chunk-level branch; fully lit chunks, the common case, never take it).
//! * Compiled twice, plain (SSE2 on x86-64) and with `avx2` enabled, chosen at run time; no FMA,
//!   so both give the same bits (tested).
//!
//! Two outputs: the spectral Stokes vectors of every band ([`spectral`]) and the band-weighted
//! sums ([`weighted`]: S0 = ang sum_b w0_b g_b, S1 = s1 sum_b wp_b g_b, S2 = s2 sum_b wp_b g_b,
//! without storing the bands).

use glam::{DVec3, DVec4};

use crate::sky_rayleigh::ZENITH_Q;

/// Directions per chunk.
pub(crate) const LANES: usize = 8;

/// Below this |b - a| the divided difference uses its Taylor series ([`crate::radiance`]).
const SERIES_BELOW: f64 = 1e-2;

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

/// The band-independent part of a chunk: basis, and (ang, s1, s2, 1/mu) with zeros where unlit.
struct Geometry {
    bx: [f64; LANES],
    by: [f64; LANES],
    bz: [f64; LANES],
    ang: [f64; LANES],
    s1: [f64; LANES],
    s2: [f64; LANES],
    inv_mu: [f64; LANES],
    any_lit: bool,
}

/// Geometry of the first `n <= LANES` directions of `views` (the others are padding: zero
/// vectors, unlit; see `RayleighSky::geometry`).
#[inline(always)]
fn geometry(c: &BatchConsts<'_>, views: &[DVec3; LANES], n: usize) -> Geometry {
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
        any_lit: false,
    };
    let mut lit_count = 0u32;
    for l in 0..LANES {
        let (x, y, z) = (vx[l], vy[l], vz[l]);
        let lit = z > 0.0 && c.sun_up;
        let cg = sx * x + sy * y + sz * z;
        let q = x * x + y * y;
        let off_zenith = q > ZENITH_Q;
        let inv_q = 1.0 / if off_zenith { q } else { 1.0 };
        let root = inv_q.sqrt();
        g.bx[l] = if off_zenith { -x * z * root } else { 0.0 };
        g.by[l] = if off_zenith { -y * z * root } else { 1.0 };
        g.bz[l] = if off_zenith { q * root } else { 0.0 };
        // Zenith: e = sun x v, e_m = e.y, e_y = e.x.
        let e_m = if off_zenith { sx * y - sy * x } else { sz * x - z * sx };
        let e_y = if off_zenith { sz - cg * z } else { sy * z - y * sz };
        let pol = c.dmf * inv_q;
        let s1 = pol * (e_m * e_m - e_y * e_y);
        let s2 = pol * 2.0 * e_m * e_y;
        let ang = 1.0 + c.f * cg * cg;
        g.ang[l] = if lit { ang } else { 0.0 };
        g.s1[l] = if lit { s1 } else { 0.0 };
        g.s2[l] = if lit { s2 } else { 0.0 };
        g.inv_mu[l] = 1.0 / if lit { z } else { 1.0 };
        lit_count += u32::from(lit);
    }
    g.any_lit = lit_count > 0;
    if (lit_count as usize) < n {
        // Mixed or unlit chunk (horizon, night): the unlit bases exactly as the scalar code, from
        // `meridian_basis` (which normalises the view and so differs in the last bits; near the
        // nadir its 1 - v_z^2 loses digits). Rare in sky maps and sensor FOVs above the horizon.
        for (l, v) in views.iter().enumerate().take(n) {
            if !(v.z > 0.0 && c.sun_up) {
                let b = skypol_polar::meridian_basis(*v);
                (g.bx[l], g.by[l], g.bz[l]) = (b.x, b.y, b.z);
            }
        }
    }
    g
}

/// g = amp / mu E(a, tau / mu) for every lane ([`crate::radiance::DividedExp::eval`]).
#[inline(always)]
fn band_g(inv_mu: &[f64; LANES], amp: f64, tau: f64, a: f64, exp_neg_a: f64) -> [f64; LANES] {
    let (mut x, mut e) = ([0.0; LANES], [0.0; LANES]);
    let mut series_lanes = 0u32;
    for l in 0..LANES {
        let b = tau * inv_mu[l];
        x[l] = b - a;
        // b >= 0 in every lane (inv_mu > 0, padding and unlit lanes have inv_mu = 1).
        e[l] = (exp_neg_a - skypol_vmath::exp_nonpositive(-b)) / x[l];
        series_lanes += u32::from(x[l].abs() < SERIES_BELOW);
    }
    // The series only where a lane needs it (mu within ~1 % of mu0: rare); the same select as
    // the scalar code either way.
    if series_lanes > 0 {
        for l in 0..LANES {
            let x = x[l];
            // exp(-a) (1 - exp(-x)) / x = exp(-a) sum_n (-x)^n / (n + 1)!
            let h = 1.0
                + x * (-1.0 / 2.0
                    + x * (1.0 / 6.0 + x * (-1.0 / 24.0 + x * (1.0 / 120.0 + x * (-1.0 / 720.0)))));
            let series = exp_neg_a * h;
            e[l] = if x.abs() < SERIES_BELOW { series } else { e[l] };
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

/// Bands per block of the spectral kernel (the g values of a block stay on the stack).
const BAND_BLOCK: usize = 16;

/// One chunk of the spectral kernel: `n` valid directions of `views`, `basis` and `so` hold
/// exactly the `n` directions' outputs.
#[inline(always)]
fn spectral_chunk(
    c: &BatchConsts<'_>,
    views: &[DVec3; LANES],
    n: usize,
    basis: &mut [DVec3],
    so: &mut [DVec4],
) {
    let nb = c.amp.len();
    let geo = geometry(c, views, n);
    store_basis(&geo, basis);
    if !geo.any_lit {
        so.fill(DVec4::ZERO);
        return;
    }
    // (ang, s1, s2, 0) g with the fourth component set to +0 (0 g is -0 when g underflowed to
    // -0, at a sun on the horizon).
    if nb == 1 {
        let g = band_g(&geo.inv_mu, c.amp[0], c.tau[0], c.a[0], c.exp_neg_a[0]);
        for (l, o) in so.iter_mut().enumerate() {
            let p = DVec4::new(geo.ang[l], geo.s1[l], geo.s2[l], 0.0) * g[l];
            *o = DVec4::new(p.x, p.y, p.z, 0.0);
        }
        return;
    }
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
                    let p = asv * gb[4 * j + i][l];
                    *o = DVec4::new(p.x, p.y, p.z, 0.0);
                }
            }
            let t0 = groups.len() * 4;
            for (i, o) in tail.iter_mut().enumerate() {
                let p = asv * gb[t0 + i][l];
                *o = DVec4::new(p.x, p.y, p.z, 0.0);
            }
        }
        b0 += bn;
    }
}

/// The spectral kernel body: `basis.len()` directions, `s` holds their bands direction-major.
#[inline(always)]
fn spectral_body(c: &BatchConsts<'_>, views: &[DVec3], basis: &mut [DVec3], s: &mut [DVec4]) {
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
        let mut v = [DVec3::ZERO; LANES];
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
    let geo = geometry(c, views, n);
    store_basis(&geo, out.basis);
    if !geo.any_lit {
        out.s0.fill(0.0);
        out.s1.fill(0.0);
        out.s2.fill(0.0);
        return;
    }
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
        let mut v = [DVec3::ZERO; LANES];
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

/// Which compiled version of the kernels to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Isa {
    /// The baseline target (SSE2 on x86-64).
    Plain,
    /// AVX2 (x86-64 only; falls back to `Plain` where not available).
    Avx2,
}

impl Isa {
    /// The best version this CPU runs.
    pub(crate) fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            return Isa::Avx2;
        }
        Isa::Plain
    }
}

fn spectral_plain(c: &BatchConsts<'_>, views: &[DVec3], basis: &mut [DVec3], s: &mut [DVec4]) {
    spectral_body(c, views, basis, s)
}

fn weighted_plain(
    c: &BatchConsts<'_>,
    views: &[DVec3],
    w_s0: &[f64],
    w_pol: &[f64],
    out: &mut WeightedOut<'_>,
) {
    weighted_body(c, views, w_s0, w_pol, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn spectral_avx2(c: &BatchConsts<'_>, views: &[DVec3], basis: &mut [DVec3], s: &mut [DVec4]) {
    spectral_body(c, views, basis, s)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn weighted_avx2(
    c: &BatchConsts<'_>,
    views: &[DVec3],
    w_s0: &[f64],
    w_pol: &[f64],
    out: &mut WeightedOut<'_>,
) {
    weighted_body(c, views, w_s0, w_pol, out)
}

/// Spectral Stokes vectors of `views` into `basis` (one per view) and `s` (`amp.len()` per view,
/// direction-major), with the kernel version `isa`.
pub(crate) fn spectral(isa: Isa, c: &BatchConsts<'_>, views: &[DVec3], basis: &mut [DVec3], s: &mut [DVec4]) {
    debug_assert!(basis.len() == views.len() && s.len() == views.len() * c.amp.len());
    match isa {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Isa::Avx2` is only chosen where the CPU has AVX2 (`Isa::detect`, or tests that
        // check the feature first).
        Isa::Avx2 if std::arch::is_x86_feature_detected!("avx2") => unsafe {
            spectral_avx2(c, views, basis, s)
        },
        _ => spectral_plain(c, views, basis, s),
    }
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
    match isa {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as in `spectral`: the feature is checked.
        Isa::Avx2 if std::arch::is_x86_feature_detected!("avx2") => unsafe {
            weighted_avx2(c, views, w_s0, w_pol, out)
        },
        _ => weighted_plain(c, views, w_s0, w_pol, out),
    }
}
