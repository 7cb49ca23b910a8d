//! Tests of the tabulated TMS correction of the particle sky: against the direct evaluation
//! ([`skypol_rt::tms::tms_correction_down`]), against more streams, the molecular sky's bits,
//! U = 0 on the solar meridian, and the moving sun and band-fused paths.

use glam::{DVec3, DVec4};
use skypol_polar::{LightField, SpectralBands, StokesBatch, WeightedBatch, dir_from_zenith_azimuth};
use skypol_rt::tms::tms_correction_down;

use super::super::lanes::{geometry, test_views as spiral};
use super::super::{AerosolParams, CloudDeck, RtSky, RtSkyParams};
use super::*;
use crate::{Site, SunPosition, SunSource, SunTrack};

fn site() -> Site {
    Site::new(0.5, 0.2, 0.0, 1013.25, 15.0).unwrap()
}

fn dir(zenith_deg: f64, azimuth_deg: f64) -> DVec3 {
    dir_from_zenith_azimuth(zenith_deg.to_radians(), azimuth_deg.to_radians())
}

fn hazy(aod: f64, streams: usize, correction: SingleScatterCorrection) -> RtSkyParams {
    RtSkyParams {
        streams,
        aerosol: Some(AerosolParams {
            preset: "continental".into(),
            aod_550: aod,
            angstrom: None,
            scale_height_m: None,
            relative_humidity_pct: 0.0,
        }),
        single_scatter_correction: correction,
        ..RtSkyParams::default()
    }
}

/// The first band's `[I, Q, U]` of `sky` toward `v` at time `t`.
fn iqu(sky: &RtSky, t: f64, v: DVec3) -> [f64; 3] {
    let mut s = vec![DVec4::ZERO; sky.bands().len()];
    sky.eval(t, v, &mut s);
    [s[0].x, s[0].y, s[0].z]
}

/// Views over the sky (zenith angles 0-89 deg every 3 deg, azimuths every 5 deg) and rings at
/// 0.5-10 deg around the sun (every 15 deg of position angle), with their angular distance from
/// the sun in degrees.
fn sky_views(sun: DVec3) -> Vec<(DVec3, f64)> {
    let mut v: Vec<DVec3> = Vec::new();
    for z in (0..=29).map(|k| 3.0 * k as f64 + 0.5) {
        for a in (0..72).map(|k| 5.0 * k as f64 + 1.0) {
            v.push(dir(z, a));
        }
    }
    let e1 = sun.cross(DVec3::Z).normalize();
    let e2 = sun.cross(e1);
    for d in [0.5, 0.7, 1.0, 1.5, 2.0, 3.0, 5.0, 7.0, 10.0] {
        for k in 0..24 {
            let (r, p) = (f64::to_radians(d), f64::to_radians(15.0 * k as f64));
            v.push(sun * r.cos() + (e1 * p.cos() + e2 * p.sin()) * r.sin());
        }
    }
    v.into_iter()
        .filter(|v| v.z > 1e-3)
        .map(|v| (v, v.dot(sun).clamp(-1.0, 1.0).acos().to_degrees()))
        .collect()
}

/// (a) The tabulated correction equals `tms_correction_down` evaluated directly, over the sky
/// and around the sun, for continental aerosol (AOD 0.3, 8 streams) at sun zenith 30, 60 and
/// 80 deg and for a thin cloud deck (tau 2, r_eff 10 um, under AOD 0.1 aerosol) at 40 deg:
/// the difference in I, Q and U is below 2e-4 of the corrected radiance I at >= 1 deg from the
/// sun (1e-3 with the deck, whose droplets' phase matrix has structure finer than the grid at
/// mid angles), 2e-3 at 0.5-1 deg and 1e-3 at view zenith angles beyond 85 deg (the bound, docs/PHYSICS.md sec. 6.10; the measured
/// figures are printed).
#[test]
fn table_equals_the_direct_correction() {
    let bands = SpectralBands::single(550.0).unwrap();
    let deck = RtSkyParams {
        cloud_deck: Some(CloudDeck {
            base_m: 800.0,
            top_m: 1600.0,
            optical_thickness: 2.0,
            effective_radius_um: 10.0,
        }),
        ..hazy(0.1, 8, SingleScatterCorrection::Tms)
    };
    for (name, params, sza, bound) in [
        ("continental", hazy(0.3, 8, SingleScatterCorrection::Tms), 30.0, 2e-4),
        ("continental", hazy(0.3, 8, SingleScatterCorrection::Tms), 60.0, 2e-4),
        ("continental", hazy(0.3, 8, SingleScatterCorrection::Tms), 80.0, 2e-4),
        ("thin deck", deck, 40.0, 1e-3),
    ] {
        let sun = SunPosition::new(f64::to_radians(sza), 2.0).unwrap();
        let sky = RtSky::new(site(), sun.into(), bands.clone(), params).unwrap();
        let c = sky.tms.as_ref().unwrap();
        let (band, table) = (&c.bands[0], &c.fixed.as_ref().unwrap()[0]);
        let s = sun.dir_world();
        let ts = TmsSun::of(s);
        let f0 = crate::solar_spectrum::f0_for_bands(sky.bands()).unwrap()[0];
        let (mut far, mut near, mut horizon, mut largest) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for (v, dist) in sky_views(s) {
            let (_, g) = geometry(s, v);
            let (mu, cp, sp) = g.unwrap();
            let direct = tms_correction_down(&band.phases, 8, &sky.layers()[0], ts.mu0, mu, sp.atan2(cp), f0);
            let tab = table.eval(&ts.stencil(mu, cp, sp));
            let i = iqu(&sky, 0.0, v)[0];
            let err = (0..3).map(|k| (tab[k] - direct[k]).abs()).fold(0.0, f64::max) / i;
            largest = largest.max(direct[0] / i);
            if mu < 85f64.to_radians().cos() {
                horizon = horizon.max(err);
            } else if dist >= 1.0 {
                far = far.max(err);
            } else {
                near = near.max(err);
            }
        }
        eprintln!(
            "{name}, sun zenith {sza}: table - direct, max over I, Q, U / I: {far:.2e} (>= 1 deg from the sun), {near:.2e} (0.5-1 deg), {horizon:.2e} (view zenith > 85 deg); largest Delta I / I {largest:.3}"
        );
        assert!(far < bound, "{name} {sza}: {far}");
        assert!(near < 2e-3, "{name} {sza}: {near}");
        assert!(horizon < 1e-3, "{name} {sza}: {horizon}");
        assert!(largest > 0.1, "the correction matters near the sun: {largest}");
    }
}

/// The table's horizon node keeps the lowest layer. At the horizon (mu = 0) only the lowest
/// layer sees the ground; the depth below a layer was once formed as `total - top - d`, which
/// rounding can leave a hair above 0 for the lowest layer, and the table's horizon node then
/// dropped the whole correction there (found as a layering error of the urban sky at sun
/// zenith 80 deg that did not fall from 24 layers on; with the old formula, measured by
/// reverting it, this test's table was 8.9e-3 of I off the direct correction at 8 layers;
/// docs/PHYSICS.md sec. 6.8). Table against the direct correction at grazing views near the
/// sun's azimuth, for layer counts 8 to 32.
#[test]
fn the_horizon_node_keeps_the_lowest_layer() {
    let bands = SpectralBands::single(550.0).unwrap();
    let sun = SunPosition::new(80f64.to_radians(), 2.0).unwrap();
    let s = sun.dir_world();
    let ts = TmsSun::of(s);
    for layers in [8, 16, 24, 32] {
        let params = RtSkyParams { layers, ..super::super::tests::hazy("urban", 0.3) };
        let sky = RtSky::new(site(), sun.into(), bands.clone(), params).unwrap();
        let c = sky.tms.as_ref().unwrap();
        let (band, table) = (&c.bands[0], &c.fixed.as_ref().unwrap()[0]);
        let f0 = crate::solar_spectrum::f0_for_bands(sky.bands()).unwrap()[0];
        let mut worst = 0.0f64;
        for zenith_deg in [89.9, 89.95, 89.97, 89.99] {
            for azimuth_offset_deg in [-10.0, -3.0, 0.0, 4.0, 12.0] {
                let v = dir_from_zenith_azimuth(
                    f64::to_radians(zenith_deg),
                    2.0 + f64::to_radians(azimuth_offset_deg),
                );
                let (mu, cp, sp) = geometry(s, v).1.unwrap();
                let direct =
                    tms_correction_down(&band.phases, 8, &sky.layers()[0], ts.mu0, mu, sp.atan2(cp), f0);
                let tab = table.eval(&ts.stencil(mu, cp, sp));
                let i = iqu(&sky, 0.0, v)[0];
                worst = worst.max((0..3).map(|k| (tab[k] - direct[k]).abs()).fold(0.0, f64::max) / i);
            }
        }
        assert!(worst < 1e-3, "{layers} layers: table - direct {worst:e} of I at grazing views");
    }
}

/// (b) The corrected 8-stream continental sky (AOD 0.3, 550 nm, sun zenith 40 deg,
/// pseudo-spherical beam, albedo 0.2) against 24 streams (corrected too), in the sun's
/// vertical toward the zenith: within 1 % from 3 deg out, where without the correction it is
/// 30-50 % low at 3 deg; far from the sun (>= 20 deg) the two 8-stream skies agree within 1 %
/// of each other and of the reference. Figures printed (docs/PHYSICS.md sec. 6.10).
#[test]
fn correction_converges_the_aureole_in_streams() {
    let bands = SpectralBands::single(550.0).unwrap();
    let sun = SunPosition::new(40f64.to_radians(), std::f64::consts::PI).unwrap();
    let build = |n, c| RtSky::new(site(), sun.into(), bands.clone(), hazy(0.3, n, c)).unwrap();
    let (plain, tms, reference) = (
        build(8, SingleScatterCorrection::None),
        build(8, SingleScatterCorrection::Tms),
        // the reference with every Fourier term polarized (the exact vector transfer)
        RtSky::new(
            site(),
            sun.into(),
            bands.clone(),
            RtSkyParams { vector_terms: 64, ..hazy(0.3, 24, SingleScatterCorrection::Tms) },
        )
        .unwrap(),
    );
    assert!(!plain.has_single_scatter_correction() && tms.has_single_scatter_correction());
    for off in [3.0, 5.0, 10.0, 20.0, 40.0, 60.0] {
        let z: f64 = 40.0 - off;
        let v = if z >= 0.0 { dir(z, 180.0) } else { dir(-z, 0.0) };
        let (a, b, r) = (iqu(&plain, 0.0, v), iqu(&tms, 0.0, v), iqu(&reference, 0.0, v));
        let (ea, eb) = (a[0] / r[0] - 1.0, b[0] / r[0] - 1.0);
        let dop = |s: [f64; 3]| s[1].hypot(s[2]) / s[0];
        eprintln!(
            "{off} deg from the sun: I(8)/I(24, TMS) - 1 without TMS {ea:+.4}, with TMS {eb:+.4}; DoP {:.4} / {:.4} / {:.4}",
            dop(a),
            dop(b),
            dop(r)
        );
        assert!(eb.abs() < 0.01, "{off}: {eb}");
        assert!(eb.abs() < ea.abs() || off >= 20.0, "{off}: {eb} vs {ea}");
        if off == 3.0 {
            assert!(ea < -0.3, "{off}: {ea}");
        }
        if off >= 20.0 {
            assert!(ea.abs() < 0.01 && (b[0] / a[0] - 1.0).abs() < 0.01, "{off}: {ea} {eb}");
        }
    }
}

/// All outputs of a sky for the spiral at time `t`: spectral batch and weighted batch, as bits.
fn outputs(sky: &RtSky, t: f64) -> Vec<u64> {
    let nb = sky.bands().len();
    let views = spiral();
    let mut batch = StokesBatch::default();
    sky.eval_batch(t, &views, &mut batch);
    let (w0, wp) = (vec![0.7; nb], vec![0.3; nb]);
    let mut wb = WeightedBatch::default();
    sky.eval_batch_weighted(t, &views, &w0, &wp, &mut wb);
    let mut bits: Vec<u64> = batch.s.iter().flat_map(|s| s.to_array()).map(f64::to_bits).collect();
    bits.extend(batch.basis_x.iter().flat_map(|b| b.to_array()).map(f64::to_bits));
    bits.extend(wb.s0.iter().chain(&wb.s1).chain(&wb.s2).map(|x| x.to_bits()));
    bits
}

/// (c) The molecular sky has no correction: with "tms" and "none" the spectral and weighted
/// outputs are bit-identical (fixed and moving sun, 3 bands).
#[test]
fn molecular_sky_is_bit_identical() {
    let t0 = 1_403_344_800.0; // 2014-06-21T10:00:00Z
    let track = SunSource::Track(SunTrack::new(&site(), t0, t0 + 7200.0, 69.0).unwrap());
    let fixed = SunSource::Fixed(SunPosition::new(50f64.to_radians(), 2.0).unwrap());
    let bands = SpectralBands::uniform(400.0, 700.0, 3).unwrap();
    for sun in [fixed, track] {
        let build = |c| {
            let p = RtSkyParams { single_scatter_correction: c, ..RtSkyParams::default() };
            RtSky::new(site(), sun.clone(), bands.clone(), p).unwrap()
        };
        let (a, b) = (build(SingleScatterCorrection::Tms), build(SingleScatterCorrection::None));
        assert!(!a.has_single_scatter_correction());
        let (x, y) = (outputs(&a, t0 + 3000.0), outputs(&b, t0 + 3000.0));
        assert!(x.iter().any(|&v| f64::from_bits(v) > 0.0));
        assert_eq!(x, y);
    }
}

/// (d) With the correction, U = 0 on the solar meridian (to 1e-12 of I, both halves of it; the
/// zenith, whose basis is north, excluded) and
/// the DoP is in [0, 1] over the sky and around the sun; the correction changes the sky.
#[test]
fn solar_meridian_has_no_u_and_dop_is_bounded() {
    let bands = SpectralBands::single(550.0).unwrap();
    let sun = SunPosition::new(50f64.to_radians(), 1.3).unwrap();
    let s = sun.dir_world();
    let tms =
        RtSky::new(site(), sun.into(), bands.clone(), hazy(0.3, 8, SingleScatterCorrection::Tms)).unwrap();
    let plain = RtSky::new(site(), sun.into(), bands, hazy(0.3, 8, SingleScatterCorrection::None)).unwrap();
    let az = 1.3f64.to_degrees();
    let mut changed = 0.0f64;
    for z in (1..=88).map(f64::from) {
        for a in [az, az + 180.0] {
            let v = dir(z, a);
            let [i, _, u] = iqu(&tms, 0.0, v);
            assert!(u.abs() <= 1e-12 * i, "zenith {z} azimuth {a}: U/I = {}", u / i);
            changed = changed.max((i / iqu(&plain, 0.0, v)[0] - 1.0).abs());
        }
    }
    assert!(changed > 0.1, "{changed}");
    for (v, dist) in sky_views(s) {
        let [i, q, u] = iqu(&tms, 0.0, v);
        let dop = q.hypot(u) / i;
        assert!(i > 0.0 && (0.0..=1.0).contains(&dop), "{v} ({dist} deg from the sun): {i} {dop}");
    }
}

/// The particle sky with the correction: the chunked lane path gives the scalar path's bits, and
/// the band-fused path equals the spectral one (1e-12), for a fixed and a moving sun; the moving
/// sun's corrected radiance (tables blended between sun-zenith nodes) is that of a fixed sun at
/// the same position within 1e-3 of I over the sky and at >= 1 deg from the sun.
#[test]
fn particle_sky_paths_agree() {
    let t0 = 1_403_344_800.0; // 2014-06-21T10:00:00Z
    let t = t0 + 3000.0;
    let track = SunTrack::new(&site(), t0, t0 + 7200.0, 69.0).unwrap();
    let bands = SpectralBands::new(vec![450.0, 650.0], vec![10.0, 20.0]).unwrap();
    let params = hazy(0.3, 8, SingleScatterCorrection::Tms);
    let moving = RtSky::new(site(), SunSource::Track(track.clone()), bands.clone(), params.clone()).unwrap();
    let here = SunSource::Track(track).at(t);
    let fixed = RtSky::new(site(), SunSource::Fixed(here), bands, params).unwrap();
    let views = spiral();
    let (w0, wp) = ([1.0, 2.0], [0.5, 1.5]);
    for sky in [&moving, &fixed] {
        let mut batch = StokesBatch::default();
        sky.eval_batch(t, &views, &mut batch);
        let mut wb = WeightedBatch::default();
        sky.eval_batch_weighted(t, &views, &w0, &wp, &mut wb);
        let mut one = WeightedBatch::default();
        for (i, v) in views.iter().enumerate() {
            let mut s = [DVec4::ZERO; 2];
            sky.eval(t, *v, &mut s);
            for (x, y) in s.iter().zip(&batch.s[2 * i..2 * i + 2]) {
                assert_eq!(x.to_array().map(f64::to_bits), y.to_array().map(f64::to_bits), "{i}");
            }
            sky.eval_batch_weighted(t, &[*v], &w0, &wp, &mut one);
            assert_eq!(
                [one.s0[0], one.s1[0], one.s2[0]].map(f64::to_bits),
                [wb.s0[i], wb.s1[i], wb.s2[i]].map(f64::to_bits)
            );
            let s0 = w0[0] * s[0].x + w0[1] * s[1].x;
            let s1 = wp[0] * s[0].y + wp[1] * s[1].y;
            let s2 = wp[0] * s[0].z + wp[1] * s[1].z;
            let tol = 1e-12 * s0.abs().max(1e-300);
            assert!(
                (wb.s0[i] - s0).abs() <= tol && (wb.s1[i] - s1).abs() <= tol && (wb.s2[i] - s2).abs() <= tol
            );
        }
    }
    let s = here.dir_world();
    let mut worst = 0.0f64;
    for (v, dist) in sky_views(s) {
        if dist >= 1.0 {
            let (a, b) = (iqu(&moving, t, v), iqu(&fixed, t, v));
            worst = worst.max((0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max) / b[0]);
        }
    }
    eprintln!("moving against fixed sun, corrected particle sky: {worst:.2e} of I");
    assert!(worst < 1e-3, "{worst}");
}
