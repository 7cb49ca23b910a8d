//! The per-direction geometry of [`super::RtSky`] for [`LANES`] directions at a time: the
//! local-meridian basis (as [`skypol_polar::meridian_basis`]), the view-zenith cosine and the
//! cosine/sine of the relative azimuth in the solver frame (as `geometry`), written as lane
//! loops with the same operations in the same order (same bits at every instruction-set level,
//! docs/PERFORMANCE.md). Rare lanes (below the horizon, the zenith, a degenerate basis) are
//! flagged; the caller redoes them with the scalar code.

use glam::DVec3;
use skypol_polar::meridian_basis;
pub use skypol_rt::table::LANES;

/// Per-direction geometry in the solver frame: `(mu, cos phi, sin phi)` of the view and its
/// meridian basis, or None below the horizon. The solver's x axis is the horizontal direction of
/// travel of the sunlight, y = z x x; phi is the azimuth of the ray's travel (skypol_rt::fourier).
#[inline]
pub(super) fn geometry(sun: DVec3, v: DVec3) -> (DVec3, Option<(f64, f64, f64)>) {
    let basis = meridian_basis(v);
    if v.z <= 0.0 {
        return (basis, None);
    }
    // beam travel direction (horizontal) and its left normal
    let SunFrame { xs, ys } = SunFrame::new(sun);
    let rho = (v.x * v.x + v.y * v.y).sqrt();
    let (c, s) = if rho > 1e-12 {
        // travel k = -v
        let (kx, ky) = (-v.x / rho, -v.y / rho);
        (kx * xs.0 + ky * xs.1, kx * ys.0 + ky * ys.1)
    } else {
        // zenith: the basis is north, -e_theta(k) = cos phi x_s + sin phi y_s = north
        (xs.1, ys.1)
    };
    (basis, Some((v.z, c, s)))
}

/// Horizontal frame of the sunlight: its direction of travel `xs` and left normal `ys`.
#[derive(Debug, Clone, Copy)]
pub(super) struct SunFrame {
    pub xs: (f64, f64),
    pub ys: (f64, f64),
}

impl SunFrame {
    /// The frame of the sun direction `sun` (toward the sun); the zenith sun takes x = north.
    pub fn new(sun: DVec3) -> Self {
        let sh = (sun.x * sun.x + sun.y * sun.y).sqrt();
        let (xs, ys) = if sh > 1e-12 {
            let x = (-sun.x / sh, -sun.y / sh);
            (x, (-x.1, x.0))
        } else {
            ((0.0, 1.0), (-1.0, 0.0))
        };
        Self { xs, ys }
    }
}

/// Geometry of one chunk: basis components, mu, cos phi, sin phi, and the rare-lane mask.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct GeoLanes {
    pub bx: [f64; LANES],
    pub by: [f64; LANES],
    pub bz: [f64; LANES],
    pub mu: [f64; LANES],
    pub c: [f64; LANES],
    pub s: [f64; LANES],
    /// per lane: the common case does not hold (redo with the scalar code)
    pub rare: [bool; LANES],
}

/// Lane body: `v[0..3]` = x, y, z of the views; `out[0..6]` = basis x, y, z, mu, c, s;
/// `aux[0..2]` = |horizontal part| of the view and the norm of the unnormalised basis.
#[inline(always)]
fn geometry_body(
    xs: (f64, f64),
    ys: (f64, f64),
    v: &[[f64; LANES]; 3],
    out: &mut [[f64; LANES]; 6],
    aux: &mut [[f64; LANES]; 2],
) {
    for l in 0..LANES {
        let (x, y, z) = (v[0][l], v[1][l], v[2][l]);
        // meridian_basis: v / |v|, m = Z - v z, m / |m|
        let r = 1.0 / ((x * x) + (y * y) + (z * z)).sqrt();
        let (nx, ny, nz) = (x * r, y * r, z * r);
        let (mx, my, mz) = (0.0 - nx * nz, 0.0 - ny * nz, 1.0 - nz * nz);
        let n = ((mx * mx) + (my * my) + (mz * mz)).sqrt();
        out[0][l] = mx / n;
        out[1][l] = my / n;
        out[2][l] = mz / n;
        // the ray travels along -v; its azimuth in the sunlight's frame
        let rho = (x * x + y * y).sqrt();
        let (kx, ky) = (-x / rho, -y / rho);
        out[3][l] = z;
        out[4][l] = kx * xs.0 + ky * xs.1;
        out[5][l] = kx * ys.0 + ky * ys.1;
        aux[0][l] = rho;
        aux[1][l] = n;
    }
}

skypol_vmath::multiversion! {
    /// [`geometry_body`] at the best instruction-set level (same bits at every level).
    fn geometry_kernel(xs: (f64, f64), ys: (f64, f64), v: &[[f64; LANES]; 3], out: &mut [[f64; LANES]; 6], aux: &mut [[f64; LANES]; 2]) = geometry_body;
}

/// The geometry of `views` (exactly [`LANES`] of them) in the frame `f`.
#[inline]
pub(super) fn geometry_lanes(f: &SunFrame, views: &[DVec3]) -> GeoLanes {
    let mut v = [[0.0; LANES]; 3];
    for (l, d) in views.iter().take(LANES).enumerate() {
        v[0][l] = d.x;
        v[1][l] = d.y;
        v[2][l] = d.z;
    }
    let mut out = [[0.0; LANES]; 6];
    let mut aux = [[0.0; LANES]; 2];
    geometry_kernel(skypol_rt::table::isa(), f.xs, f.ys, &v, &mut out, &mut aux);
    let mut g = GeoLanes {
        bx: out[0],
        by: out[1],
        bz: out[2],
        mu: out[3],
        c: out[4],
        s: out[5],
        rare: [false; LANES],
    };
    for l in 0..LANES {
        // the scalar code's branches: below the horizon, the zenith, the basis at the zenith
        g.rare[l] = !(v[2][l] > 0.0 && aux[0][l] > 1e-12 && aux[1][l] >= 1e-12);
    }
    g
}

/// Directions covering the chunked path and every rare lane (the bit-level tests of this
/// module and of the TMS correction): a spiral over the sphere (half below the horizon), the
/// zenith, the horizon, a near-zenith view, in a count that leaves a tail.
#[cfg(test)]
pub(super) fn test_views() -> Vec<DVec3> {
    let n = 203;
    let mut v: Vec<DVec3> = (0..n)
        .map(|k| {
            let z = 1.0 - 2.0 * (k as f64 + 0.5) / n as f64;
            let phi = k as f64 * 2.399_963_229_728_653;
            let r = (1.0 - z * z).sqrt();
            DVec3::new(r * phi.sin(), r * phi.cos(), z)
        })
        .collect();
    v.splice(3..3, [DVec3::Z, DVec3::X, DVec3::new(1e-13, 0.0, 1.0), DVec3::new(0.6, 0.0, 0.8)]);
    v
}

#[cfg(test)]
mod tests {
    use super::super::{RtSky, RtSkyParams};
    use crate::{Site, SunPosition, SunSource, SunTrack};
    use glam::{DVec3, DVec4};
    use skypol_polar::{LightField, SpectralBands, StokesBatch, WeightedBatch};

    use super::test_views as views;

    /// The chunked lane path gives the scalar path's bits (one direction per call takes the
    /// scalar code): spectral and weighted, fixed and moving sun, 1 and 3 bands.
    #[test]
    fn lanes_equal_the_scalar_path_bit_for_bit() {
        let site = Site::new(0.5, 0.2, 0.0, 1013.25, 15.0).unwrap();
        let fixed = SunSource::Fixed(SunPosition::new(50f64.to_radians(), 120f64.to_radians()).unwrap());
        let t0 = 1_403_344_800.0; // 2014-06-21T10:00:00Z
        let track = SunSource::Track(SunTrack::new(&site, t0, t0 + 7200.0, 69.0).unwrap());
        for (sun, bands) in [
            (fixed.clone(), SpectralBands::single(550.0).unwrap()),
            (fixed, SpectralBands::uniform(400.0, 700.0, 3).unwrap()),
            (track, SpectralBands::uniform(400.0, 700.0, 3).unwrap()),
        ] {
            let nb = bands.len();
            let sky = RtSky::new(site, sun, bands, RtSkyParams::default()).unwrap();
            let views = views();
            let t = t0 + 3000.0;
            let mut batch = StokesBatch::default();
            sky.eval_batch(t, &views, &mut batch);
            let (w_s0, w_pol) = (vec![0.7; nb], vec![0.3; nb]);
            let mut wb = WeightedBatch::default();
            sky.eval_batch_weighted(t, &views, &w_s0, &w_pol, &mut wb);
            let mut one = WeightedBatch::default();
            let bits = |v: DVec3| v.to_array().map(f64::to_bits);
            for (i, v) in views.iter().enumerate() {
                let mut s = vec![DVec4::ZERO; nb];
                let basis = sky.eval(t, *v, &mut s);
                assert_eq!(bits(basis), bits(batch.basis_x[i]), "{i}: {v}");
                for (x, y) in s.iter().zip(&batch.s[i * nb..(i + 1) * nb]) {
                    assert_eq!(x.to_array().map(f64::to_bits), y.to_array().map(f64::to_bits));
                }
                sky.eval_batch_weighted(t, &[*v], &w_s0, &w_pol, &mut one);
                assert_eq!(bits(one.basis_x[0]), bits(wb.basis_x[i]));
                for (a, b) in [(one.s0[0], wb.s0[i]), (one.s1[0], wb.s1[i]), (one.s2[0], wb.s2[i])] {
                    assert_eq!(a.to_bits(), b.to_bits(), "{i}: {v}");
                }
            }
            assert!(batch.s.iter().any(|s| s.x > 0.0) && wb.s0.iter().any(|&s| s > 0.0));
        }
    }
}
