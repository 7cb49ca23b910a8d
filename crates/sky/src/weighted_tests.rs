//! [`LightField::eval_batch_weighted`] of every sky model equals [`LightField::eval_batch`]
//! followed by the weighted band sums ([`WeightedBatch::set_from_spectral`]) to 1e-13 of S0: the
//! fused Rayleigh kernel (sums of g_b, then one multiply), the cloud layer (k S + l F0 on the
//! sums) and Berry's default implementation, with 1, 8 and 55 bands, and for Rayleigh under a
//! night sun, batch sizes that are not a multiple of the kernel's 8 lanes, and a reused output.

use glam::DVec3;
use skypol_polar::{LightField, SpectralBands, StokesBatch, WeightedBatch, dir_from_zenith_azimuth};

use crate::{
    BerrySky, CloudLayer, CloudParams, NeutralPointSeparation, RayleighSky, Site, SkyParams, SunPosition,
};

fn bands(n: usize) -> SpectralBands {
    if n == 1 {
        SpectralBands::single(450.0).unwrap()
    } else {
        SpectralBands::uniform(400.0, 950.0, n).unwrap()
    }
}

fn models(n_bands: usize, sun_zenith_deg: f64) -> Vec<(&'static str, Box<dyn LightField>)> {
    let site = Site::new(0.5, 0.2, 0.0, 1013.25, 15.0).unwrap();
    let sun = SunPosition::new(sun_zenith_deg.to_radians(), 2.1).unwrap();
    let ray = || RayleighSky::new(site, sun.into(), bands(n_bands), SkyParams::default()).unwrap();
    let berry = BerrySky::new(
        site,
        sun.into(),
        bands(n_bands),
        SkyParams::default(),
        NeutralPointSeparation::Pan2023,
    )
    .unwrap();
    let clouds =
        CloudLayer::new(ray(), sun.into(), CloudParams { cover_fraction: 0.6, ..CloudParams::default() })
            .unwrap();
    vec![("rayleigh", Box::new(ray())), ("berry", Box::new(berry)), ("clouds", Box::new(clouds))]
}

/// Views over the whole sphere (some below the horizon), the zenith and the nadir.
fn views(n: usize) -> Vec<DVec3> {
    let mut v: Vec<DVec3> = (0..n)
        .map(|i| dir_from_zenith_azimuth((i as f64 * 0.618_034).rem_euclid(1.0) * 3.1, i as f64 * 2.4))
        .collect();
    v.extend([DVec3::Z, -DVec3::Z]);
    v
}

#[test]
fn weighted_equals_spectral_then_weighted_sum() {
    for nb in [1, 8, 55] {
        let w_s0: Vec<f64> = (0..nb).map(|b| 0.2 + 0.03 * b as f64).collect();
        let w_pol: Vec<f64> = (0..nb).map(|b| 1.5 - 0.02 * b as f64).collect();
        for sun_zen in [35.0, 80.0, 100.0] {
            for (name, field) in models(nb, sun_zen) {
                // Reused outputs across sizes (the second call shrinks them).
                let (mut got, mut batch, mut want) =
                    (WeightedBatch::default(), StokesBatch::default(), WeightedBatch::default());
                for n in [301, 13] {
                    let vs = views(n);
                    for t in [0.0, 3600.0] {
                        field.eval_batch(t, &vs, &mut batch);
                        want.set_from_spectral(&batch, &w_s0, &w_pol);
                        field.eval_batch_weighted(t, &vs, &w_s0, &w_pol, &mut got);
                        assert_eq!(got.len(), vs.len());
                        let mut lit = 0;
                        for i in 0..vs.len() {
                            assert_eq!(got.basis_x[i], want.basis_x[i], "{name} {nb} bands view {i}");
                            let scale = want.s0[i].abs();
                            lit += usize::from(scale > 0.0);
                            for (g, w) in
                                [(got.s0[i], want.s0[i]), (got.s1[i], want.s1[i]), (got.s2[i], want.s2[i])]
                            {
                                assert!(
                                    (g - w).abs() <= 1e-13 * scale,
                                    "{name}, {nb} bands, sun {sun_zen}, view {i}: {g:e} vs {w:e}"
                                );
                            }
                        }
                        // Half the views are above the horizon, and the sun is up at 35 and 80 deg.
                        assert_eq!(lit > 0, sun_zen < 90.0, "{name} sun {sun_zen}");
                    }
                }
            }
        }
    }
}
