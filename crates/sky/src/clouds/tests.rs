//! Tests of [`CloudLayer`]: exact clear sky at cover 0, the qualitative effects of Pomozi et al.
//! (2001) (DoP falls, AoP kept under sunlit clouds), cover statistics, determinism, advection.

use glam::{DVec3, DVec4};
use proptest::prelude::*;
use skypol_polar::{LightField, SpectralBands, Stokes, StokesBatch, dir_from_zenith_azimuth};

use super::*;
use crate::sky_rayleigh::tests::sky_with;
use crate::{RayleighSky, SunPosition};

const SUN_ZEN_DEG: f64 = 40.0;
const SUN_AZ_DEG: f64 = 150.0;

fn clear() -> RayleighSky {
    sky_with(SUN_ZEN_DEG, SUN_AZ_DEG, 0.75, 0.0279, SpectralBands::uniform(420.0, 680.0, 3).unwrap())
}

fn sun() -> SunSource {
    SunPosition::new(SUN_ZEN_DEG.to_radians(), SUN_AZ_DEG.to_radians()).unwrap().into()
}

fn layer(params: CloudParams) -> CloudLayer<RayleighSky> {
    CloudLayer::new(clear(), sun(), params).unwrap()
}

fn dir(zenith_deg: f64, azimuth_deg: f64) -> DVec3 {
    dir_from_zenith_azimuth(zenith_deg.to_radians(), azimuth_deg.to_radians())
}

fn stokes(field: &dyn LightField, t: f64, v: DVec3) -> Stokes {
    let mut s = vec![DVec4::ZERO; field.bands().len()];
    let basis_x = field.eval(t, v, &mut s);
    Stokes { s: s[0], basis_x, propagation: -v }
}

/// Views spread over the sky down to `max_zen_deg` (deterministic, roughly uniform in solid
/// angle).
fn views(n: usize, max_zen_deg: f64) -> Vec<DVec3> {
    let zmin = max_zen_deg.to_radians().cos();
    (0..n)
        .map(|i| {
            let u = (i as f64 + 0.5) / n as f64;
            let z = 1.0 - u * (1.0 - zmin);
            let phi = i as f64 * 2.399_963_229_728_653; // golden angle
            let r = (1.0 - z * z).sqrt();
            DVec3::new(r * phi.sin(), r * phi.cos(), z)
        })
        .collect()
}

/// AoP difference modulo 180 deg, in degrees.
fn aop_diff_deg(a: &Stokes, b: &Stokes) -> f64 {
    let d = (a.aop_rad() - b.aop_rad()).to_degrees().rem_euclid(180.0);
    d.min(180.0 - d)
}

/// A time at which the sun is (`covered`) or is not behind a cloud, scanning forward.
fn time_with_sun(l: &CloudLayer<RayleighSky>, covered: bool) -> f64 {
    (0..100_000)
        .map(|k| k as f64 * 7.0)
        .find(|&t| l.sun_covered(t) == covered && (!covered || l.sun_transmittance(t) < 0.05))
        .expect("a suitable time within the scan")
}

/// Cover 0 reproduces the inner field exactly (bit for bit), single and batch.
#[test]
fn cover_zero_is_exactly_the_clear_sky() {
    let l = layer(CloudParams { cover_fraction: 0.0, ..CloudParams::default() });
    let c = clear();
    let vs = views(500, 89.0);
    for t in [0.0, 1.4e9, 1.7e9 + 0.25] {
        let (mut a, mut b) = (StokesBatch::default(), StokesBatch::default());
        l.eval_batch(t, &vs, &mut a);
        c.eval_batch(t, &vs, &mut b);
        assert_eq!(a.s, b.s);
        assert_eq!(a.basis_x, b.basis_x);
        for v in vs.iter().take(20) {
            assert_eq!(stokes(&l, t, *v), stokes(&c, t, *v));
        }
        assert!(!l.sun_covered(t) && l.optical_thickness_along(t, DVec3::Z) == 0.0);
    }
}

/// In the gaps, with the sun uncovered, the inner field is returned unchanged.
#[test]
fn gaps_under_an_uncovered_sun_are_the_clear_sky() {
    let l = layer(CloudParams { cover_fraction: 0.5, ..CloudParams::default() });
    let c = clear();
    let t = time_with_sun(&l, false);
    let mut gaps = 0;
    for v in views(400, 80.0) {
        if l.optical_thickness_along(t, v) == 0.0 {
            gaps += 1;
            assert_eq!(stokes(&l, t, v), stokes(&c, t, v));
        }
    }
    assert!(gaps > 50, "{gaps}");
}

/// Under thick sunlit cloud (sun in a gap) the DoP is far below the clear sky's while the AoP
/// is the clear sky's (Pomozi, Horvath & Wehner 2001): here exactly, as both polarized terms are
/// scaled copies of the clear sky; the tolerance stated is 0.01 deg.
#[test]
fn thick_sunlit_cloud_lowers_dop_and_keeps_aop() {
    let l =
        layer(CloudParams { cover_fraction: 0.6, optical_thickness_mean: 20.0, ..CloudParams::default() });
    let c = clear();
    let t = time_with_sun(&l, false);
    let mut n = 0;
    // Within 60 deg of the zenith: toward the horizon the below-base air path grows as 1/mu
    // and its share of the light with it (DoP ratio ~0.27 at the horizon for tau ~ 80).
    for v in views(600, 60.0) {
        let tau = l.optical_thickness_along(t, v);
        if tau < 10.0 {
            continue;
        }
        n += 1;
        let (sc, sl) = (stokes(&c, t, v), stokes(&l, t, v));
        if sc.dolp() < 0.05 {
            continue; // near the sun: no AoP to speak of
        }
        assert!(sl.dolp() < 0.2 * sc.dolp(), "tau {tau}: {} vs clear {}", sl.dolp(), sc.dolp());
        assert!(aop_diff_deg(&sl, &sc) < 0.01, "{}", aop_diff_deg(&sl, &sc));
        assert!(sl.s.x > sc.s.x, "a sunlit cloud is brighter than the blue sky");
    }
    assert!(n > 30, "{n}");
}

/// Issue 6: cover 1 with thick cloud gives DoP near 0 at the zenith; a thin sunlit cloud keeps
/// the zenith AoP of the clear sky (tolerance 0.01 deg) with a lower DoP.
#[test]
fn overcast_and_thin_cloud_at_the_zenith() {
    let c = clear();
    let clear_z = stokes(&c, 0.0, DVec3::Z);
    let thick = layer(CloudParams {
        cover_fraction: 1.0,
        optical_thickness_mean: 40.0,
        optical_thickness_log_sd: 0.3,
        ..CloudParams::default()
    });
    for t in [0.0, 1000.0, 5000.0] {
        let z = stokes(&thick, t, DVec3::Z);
        assert!(thick.sun_covered(t));
        assert!(z.dolp() < 0.02 * clear_z.dolp().max(1.0), "DoP {}", z.dolp());
        assert!(z.s.is_finite() && z.s.x > 0.0);
    }
    let thin = layer(CloudParams {
        cover_fraction: 0.5,
        optical_thickness_mean: 0.5,
        optical_thickness_log_sd: 0.2,
        ..CloudParams::default()
    });
    let t = (0..100_000)
        .map(|k| k as f64 * 3.0)
        .find(|&t| !thin.sun_covered(t) && thin.optical_thickness_along(t, DVec3::Z) > 0.1)
        .unwrap();
    let z = stokes(&thin, t, DVec3::Z);
    assert!(aop_diff_deg(&z, &clear_z) < 0.01);
    assert!(z.dolp() < clear_z.dolp() && z.dolp() > 0.0);
}

/// A cloud in front of the sun shades the air below: the sun transmittance is
/// exp(-tau_sun / mu0) with tau_sun where the sun ray meets the layer, and the polarized
/// radiance (which comes only from the air) drops, also in the gaps.
#[test]
fn cloud_on_the_sun_shades_the_column_below() {
    let p = CloudParams { cover_fraction: 0.5, optical_thickness_mean: 15.0, ..CloudParams::default() };
    let l = layer(p);
    let c = clear();
    let t = time_with_sun(&l, true);
    let sun_dir = sun().dir_at(t);
    let tau_sun = l.optical_thickness_along(t, sun_dir);
    assert!(tau_sun > 0.0);
    let want = (-tau_sun / sun_dir.z).exp();
    assert!((l.sun_transmittance(t) / want - 1.0).abs() < 1e-12);
    let f_below = l.f_below();
    assert!((f_below - (1.0 - (-0.25f64).exp())).abs() < 1e-15);
    let mut gaps = 0;
    for v in views(400, 75.0) {
        let (sc, sl) = (stokes(&c, t, v), stokes(&l, t, v));
        let pol = |s: &Stokes| s.s.y.hypot(s.s.z);
        assert!(pol(&sl) <= pol(&sc) * (want * f_below + (1.0 - f_below)) * (1.0 + 1e-12));
        if l.optical_thickness_along(t, v) == 0.0 {
            gaps += 1;
            // Gap: shaded below-base air plus the unattenuated air above.
            let k = want * f_below + (1.0 - f_below);
            assert!((sl.s.x - k * sc.s.x).abs() < 1e-12 * sc.s.x);
        }
    }
    assert!(gaps > 20);
}

/// The cloudy fraction of the plane, of the sky seen from the ground, and the mean optical
/// thickness of the cloudy part match the configuration.
#[test]
fn measured_cover_and_thickness_match_the_configuration() {
    for (cover, seed) in [(0.1, 1), (0.3, 2), (0.5, 3), (0.8, 4), (1.0, 5)] {
        let p = CloudParams {
            cover_fraction: cover,
            horizontal_scale_m: 100.0,
            base_height_m: 3000.0,
            seed,
            ..CloudParams::default()
        };
        let l = layer(p);
        // The plane: a 300 x 300 grid over ~400 x 400 base cells, away from the quantile sample.
        // The step (1.3171 cells) is incommensurate with the lattice: value noise has a
        // position-dependent variance inside a lattice cell, so a grid that hits only a few
        // sub-cell positions (e.g. a step of 4/3 cells) sees a biased distribution.
        let (mut cloudy, mut tau_sum, mut total) = (0usize, 0.0, 0usize);
        for i in 0..300 {
            for j in 0..300 {
                let tau = l.optical_thickness_at(0.0, 1.0e6 + i as f64 * 131.71, -2.0e6 + j as f64 * 131.71);
                total += 1;
                if tau > 0.0 {
                    cloudy += 1;
                    tau_sum += tau;
                }
            }
        }
        let frac = cloudy as f64 / total as f64;
        assert!((frac - cover).abs() < 0.03, "cover {cover}: plane {frac}");
        let mean = tau_sum / cloudy as f64;
        assert!((mean / p.optical_thickness_mean - 1.0).abs() < 0.06, "cover {cover}: mean tau {mean}");
        // The sky within 60 deg of the zenith (a disk of 52 base cells radius).
        let vs = views(20_000, 60.0);
        let seen = vs.iter().filter(|v| l.optical_thickness_along(0.0, **v) > 0.0).count();
        let frac = seen as f64 / vs.len() as f64;
        assert!((frac - cover).abs() < 0.06, "cover {cover}: sky {frac}");
    }
}

/// Same seed, same values (a second layer built independently); another seed, another sky.
#[test]
fn deterministic_per_seed() {
    let p = CloudParams { cover_fraction: 0.5, ..CloudParams::default() };
    let (a, b) = (layer(p), layer(p));
    let other = layer(CloudParams { seed: 99, ..p });
    let vs = views(300, 85.0);
    let (mut sa, mut sb, mut so) = (StokesBatch::default(), StokesBatch::default(), StokesBatch::default());
    a.eval_batch(1.6e9, &vs, &mut sa);
    b.eval_batch(1.6e9, &vs, &mut sb);
    other.eval_batch(1.6e9, &vs, &mut so);
    assert_eq!(sa.s, sb.s);
    assert_ne!(sa.s, so.s);
    // Batch and single evaluations agree.
    for (i, v) in vs.iter().enumerate() {
        let mut one = [DVec4::ZERO; 3];
        a.eval(1.6e9, *v, &mut one);
        assert_eq!(&one[..], sa.bands_of(i));
    }
}

/// Advection: the field at t + dt equals the field at t shifted by wind x dt, and it does move.
#[test]
fn field_is_advected_with_the_wind() {
    let p = CloudParams {
        cover_fraction: 0.5,
        wind_east_m_per_s: 7.5,
        wind_north_m_per_s: -3.0,
        ..CloudParams::default()
    };
    let l = layer(p);
    let mut changed = 0;
    for (t, dt) in [(0.0, 60.0), (1.7e9, 10.0), (1.7e9 + 0.5, 600.0)] {
        for i in 0..400 {
            let (e, n) = (-3000.0 + i as f64 * 17.1, 2500.0 - i as f64 * 9.3);
            let now = l.optical_thickness_at(t, e, n);
            let later = l.optical_thickness_at(t + dt, e + 7.5 * dt, n - 3.0 * dt);
            assert!((now - later).abs() <= 1e-6 * now.max(1.0), "t {t} dt {dt}: {now} vs {later}");
            if (l.optical_thickness_at(t + dt, e, n) - now).abs() > 1e-3 {
                changed += 1;
            }
        }
    }
    assert!(changed > 100, "{changed}");
}

/// Night: zeros, never NaN; views below the horizon: zeros; grazing views finite, sampled at
/// the layer's horizon distance.
#[test]
fn night_horizon_and_grazing_views() {
    let night_sun: SunSource = SunPosition::new(100f64.to_radians(), 0.3).unwrap().into();
    let inner = RayleighSky::new(
        *clear().site(),
        night_sun.clone(),
        SpectralBands::single(500.0).unwrap(),
        crate::SkyParams::default(),
    )
    .unwrap();
    let p = CloudParams { cover_fraction: 0.7, ..CloudParams::default() };
    let night = CloudLayer::new(inner, night_sun, p).unwrap();
    for v in views(300, 89.0) {
        let s = stokes(&night, 0.0, v);
        assert_eq!(s.s, DVec4::ZERO);
    }
    assert_eq!(night.sun_transmittance(0.0), 1.0);
    let l = layer(p);
    assert_eq!(stokes(&l, 0.0, dir(95.0, 10.0)).s, DVec4::ZERO);
    let grazing = DVec3::new(0.6, 0.8, 1e-9).normalize();
    let ((e, n), mu) = l.hit_point_m(grazing).unwrap();
    let r_max = (2.0 * EARTH_RADIUS_M * 2000.0 + 2000.0f64.powi(2)).sqrt();
    assert!((e.hypot(n) / r_max - 1.0).abs() < 1e-12 && (e / n - 0.75).abs() < 1e-12);
    assert!(mu > 0.012 && mu < 0.013, "{mu}");
    assert!(stokes(&l, 0.0, grazing).s.is_finite());
    // Overhead: the zenith hits the layer straight above.
    assert_eq!(l.hit_point_m(DVec3::Z), Some(((0.0, 0.0), 1.0)));
    let ((e, n), mu) = l.hit_point_m(dir(45.0, 90.0)).unwrap();
    assert!((e - 2000.0).abs() < 1e-9 && n.abs() < 1e-9 && (mu - 0.5f64.sqrt()).abs() < 1e-15);
}

#[test]
fn parameters_are_validated() {
    let bad = [
        CloudParams { cover_fraction: 1.2, ..CloudParams::default() },
        CloudParams { base_height_m: 0.0, ..CloudParams::default() },
        CloudParams { optical_thickness_mean: f64::NAN, ..CloudParams::default() },
        CloudParams { wind_north_m_per_s: 500.0, ..CloudParams::default() },
    ];
    let names = ["cover_fraction", "base_height_m", "optical_thickness_mean", "wind_north_m_per_s"];
    for (p, want) in bad.iter().zip(names) {
        match CloudLayer::new(clear(), sun(), *p) {
            Err(SkyError::OutOfRange { name, .. }) => assert_eq!(name, want),
            other => panic!("{want}: {:?}", other.map(|_| ())),
        }
    }
}

proptest! {
    // Each case builds a layer (~25 ms for the noise quantiles).
    #![proptest_config(ProptestConfig::with_cases(40))]

    /// Finite Stokes with DoP in [0, 1] everywhere, any time, cover and thickness.
    #[test]
    fn physical_everywhere(
        zen in 0.0f64..95.0, az in 0.0f64..360.0, t in 0.0f64..2.0e9,
        cover in 0.0f64..=1.0, tau in 0.0f64..100.0, sd in 0.0f64..2.0,
    ) {
        let l = layer(CloudParams {
            cover_fraction: cover, optical_thickness_mean: tau, optical_thickness_log_sd: sd,
            ..CloudParams::default()
        });
        let s = stokes(&l, t, dir(zen, az));
        prop_assert!(s.s.is_finite() && s.s.x >= 0.0);
        prop_assert!((0.0..=1.0).contains(&s.dolp()));
    }
}

/// The batch path (noise of all hit points at once) equals the per-view path bit for bit, and
/// the fused band-weighted path equals the spectral batch followed by the weighted sums to
/// rounding (a reordered sum), with the sun both covered and uncovered.
#[test]
fn batch_and_weighted_paths_match_the_per_view_path() {
    let l = layer(CloudParams { cover_fraction: 0.6, ..CloudParams::default() });
    let vs = views(700, 89.9);
    let nb = l.bands().len();
    let w_s0: Vec<f64> = (0..nb).map(|b| 0.5 + b as f64).collect();
    let w_pol: Vec<f64> = (0..nb).map(|b| 2.0 - 0.1 * b as f64).collect();
    for covered in [false, true] {
        let t = time_with_sun(&l, covered);
        let mut batch = StokesBatch::default();
        l.eval_batch(t, &vs, &mut batch);
        let mut n_cloudy = 0;
        for (i, v) in vs.iter().enumerate() {
            let mut one = vec![DVec4::ZERO; nb];
            let basis = l.eval(t, *v, &mut one);
            assert_eq!(basis, batch.basis_x[i]);
            assert_eq!(one.as_slice(), batch.bands_of(i), "view {i}");
            n_cloudy += usize::from(l.optical_thickness_along(t, *v) > 0.0);
        }
        assert!(n_cloudy > 50 && n_cloudy < 650, "both cloud and gaps are exercised: {n_cloudy}");
        let mut w = skypol_polar::WeightedBatch::default();
        l.eval_batch_weighted(t, &vs, &w_s0, &w_pol, &mut w);
        let mut want = skypol_polar::WeightedBatch::default();
        want.set_from_spectral(&batch, &w_s0, &w_pol);
        for i in 0..vs.len() {
            let scale = want.s0[i].abs();
            assert_eq!(w.basis_x[i], want.basis_x[i]);
            for (got, exp) in [(w.s0[i], want.s0[i]), (w.s1[i], want.s1[i]), (w.s2[i], want.s2[i])] {
                assert!((got - exp).abs() <= 1e-13 * scale, "view {i}: {got} vs {exp}");
            }
        }
    }
}
