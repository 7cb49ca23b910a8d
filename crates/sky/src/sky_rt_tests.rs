//! Tests of [`RtSky`]: the single-scattering limit against [`crate::RayleighSky`], the
//! interpolation between sun positions, the published clear-sky figures of issue 13, twilight
//! and bad input.

use std::f64::consts::PI;

use glam::{DVec3, DVec4};
use skypol_polar::{LightField, SpectralBands, Stokes, WeightedBatch, dir_from_zenith_azimuth};

use super::*;
use crate::radiance::single_scatter_factor;
use crate::sky_params::SkyParams;
use crate::{RayleighSky, SunPosition};

fn site() -> Site {
    Site::new(0.5, 0.2, 0.0, 1013.25, 15.0).unwrap()
}

fn dir(zenith_deg: f64, azimuth_deg: f64) -> DVec3 {
    dir_from_zenith_azimuth(zenith_deg.to_radians(), azimuth_deg.to_radians())
}

fn stokes(field: &dyn LightField, view: DVec3) -> Stokes {
    let mut s = vec![DVec4::ZERO; field.bands().len()];
    let basis_x = field.eval(0.0, view, &mut s);
    Stokes { s: s[0], basis_x, propagation: -view }
}

/// tau -> 0: the RT sky is the single-scatter Rayleigh sky (d_max = 1) in radiance, DoP and the
/// handedness of S2: to 1e-10 relative at the table's exact view zeniths (any azimuth: the
/// Fourier series of Rayleigh scattering ends at m = 2), and to the table's interpolation bound
/// between them, with the same sign of S2 everywhere.
#[test]
fn thin_atmosphere_is_the_single_scatter_sky() {
    let sun = SunPosition::new(50f64.to_radians(), 120f64.to_radians()).unwrap();
    let bands = SpectralBands::single(550.0).unwrap();
    let ray =
        RayleighSky::new(site(), sun.into(), bands.clone(), SkyParams { d_max: 1.0, ..SkyParams::default() })
            .unwrap();
    let tau_rt = 1e-11;
    let params =
        RtSkyParams { ground_albedo: vec![0.0], spherical_beam: false, layers: 1, ..RtSkyParams::default() };
    let rt = RtSky::with_optical_depths(site(), sun.into(), bands, params.clone(), vec![tau_rt]).unwrap();
    let tau_ray = ray.optical_depths()[0];
    let mu0 = sun.dir_world().z;
    let nodes = RadianceTable::grid_mu(params.view_nodes);
    let views: Vec<(f64, f64, f64)> =
        [(0, 0.0), (5, 300.0), (17, 120.0), (30, 121.0), (40, 30.0), (50, 200.0), (60, 300.0)]
            .iter()
            .map(|&(j, a)| (nodes[j].acos().to_degrees(), a, 1e-10))
            .chain([(10.0, 300.0, 1e-4), (35.0, 120.0, 1e-4), (62.0, 30.0, 1e-4), (84.0, 200.0, 1e-4)])
            .collect();
    for (z, a, tol) in views {
        let v = dir(z, a);
        let (r, s) = (stokes(&ray, v), stokes(&rt, v));
        assert!((r.basis_x - s.basis_x).length() < 1e-13, "({z}, {a}): {} vs {}", r.basis_x, s.basis_x);
        // same angular factor, radiance scaled by the optical-depth factor of each
        let scale = single_scatter_factor(v.z, mu0, tau_rt) / single_scatter_factor(v.z, mu0, tau_ray);
        for k in 0..3 {
            assert!(
                (s.s[k] - scale * r.s[k]).abs() < tol * s.s[0],
                "view ({z}, {a}) k {k}: {} vs {}",
                s.s[k],
                scale * r.s[k]
            );
        }
        assert!(s.s.z * r.s.z > 0.0 || r.s.z.abs() < 1e-6 * r.s.x, "S2 sign at ({z}, {a})");
    }
}

/// Interpolation between the solved sun zenith angles (1 deg grid): error of the interpolated
/// tables half-way between nodes, against a direct solution there (midday and low sun).
#[test]
fn sun_zenith_interpolation_is_bounded() {
    let bands = SpectralBands::single(450.0).unwrap();
    let mut worst: f64 = 0.0;
    for sza in [30.5, 60.5, 84.5] {
        let sun = SunPosition::new(f64::to_radians(sza), 0.0).unwrap();
        let fixed = RtSky::new(site(), sun.into(), bands.clone(), RtSkyParams::default()).unwrap();
        let mu0 = sun.dir_world().z;
        let exact = fixed.tables_at(mu0).unwrap();
        let interp = fixed.interpolated_tables(mu0).unwrap();
        for z in [0.0, 20.0, 45.0, 70.0, 85.0] {
            for a in [0.0, 45.0, 90.0, 150.0, 180.0] {
                let mu = f64::to_radians(z).cos();
                let (c, s) = (f64::to_radians(a).cos(), f64::to_radians(a).sin());
                let (e, i) = (exact[0].eval(mu, c, s), interp[0].eval(mu, c, s));
                let err = (0..3).map(|k| (e[k] - i[k]).abs()).fold(0.0, f64::max) / e[0];
                worst = worst.max(err);
            }
        }
    }
    assert!(worst < 1e-3, "{worst}");
    eprintln!("sun-zenith interpolation error (1 deg grid): {worst:.2e}");
}

/// DoP and the zero crossings of the polarization along the solar meridian (Babinet above the sun,
/// Arago above the anti-sun), as elevations above the sun / anti-sun.
fn meridian_figures(sky: &RtSky, sun_az_deg: f64, sun_el_deg: f64) -> (f64, Option<f64>, Option<f64>) {
    let zen = stokes(sky, DVec3::Z).dolp();
    // S1 in the meridian basis changes sign at a neutral point (S2 = 0 on the meridian)
    let s1 = |el: f64, az: f64| stokes(sky, dir(90.0 - el, az)).s.y;
    let crossing = |az: f64, from: f64| -> Option<f64> {
        let mut prev = s1(from, az);
        let mut el = from;
        while el < 89.0 {
            let next = el + 0.05;
            let cur = s1(next, az);
            if prev.signum() != cur.signum() {
                // linear interpolation of the root
                return Some(el + 0.05 * prev / (prev - cur));
            }
            prev = cur;
            el = next;
        }
        None
    };
    let babinet = crossing(sun_az_deg, sun_el_deg + 0.5).map(|e| e - sun_el_deg);
    let arago = crossing(sun_az_deg + 180.0, 0.5).map(|e| e + sun_el_deg);
    (zen, babinet, arago)
}

/// Issue 13: at sunset (sun elevation 4.9 deg, ground albedo 0.2, US-1976 molecular
/// atmosphere) radiative transfer gives a zenith DoP of 0.82 at 550 nm and 0.75 at 450 nm and
/// the Babinet point ~18 / ~23 deg above the sun; tolerance 0.02 in DoP and 2 deg in position.
/// The issue's Arago point (~8 / ~13 deg above the anti-sun) is not asserted: this model puts it
/// 18.2 / 23.5 deg above the anti-sun (elevations 13.3 / 18.6 deg, the anti-sun being 4.9 deg
/// below the horizon), nearly mirror-symmetric to the Babinet point as expected with the sun on
/// the horizon; the issue's values equal those elevations minus 4.9 deg, i.e. distances from a
/// point 4.9 deg *above* the horizon (see docs/PHYSICS.md sec. 5.6). Here it is only required to lie
/// above the anti-sun within 10 deg of the Babinet distance, the near-symmetry.
#[test]
fn sunset_figures_of_issue_13() {
    let sun = SunPosition::new(f64::to_radians(90.0 - 4.9), f64::to_radians(270.0)).unwrap();
    for (wl, dop, bab) in [(550.0, 0.82, 18.0), (450.0, 0.75, 23.0)] {
        let bands = SpectralBands::single(wl).unwrap();
        let sky = RtSky::new(
            site(),
            sun.into(),
            bands,
            RtSkyParams { ground_albedo: vec![0.2], ..RtSkyParams::default() },
        )
        .unwrap();
        let (zen, b, a) = meridian_figures(&sky, 270.0, 4.9);
        eprintln!(
            "sunset {wl} nm: zenith DoP {zen:.4}, Babinet {b:?} deg above the sun, Arago {a:?} deg above the anti-sun"
        );
        assert!((zen - dop).abs() <= 0.02, "{wl} nm zenith DoP {zen}");
        let (b, a) = (b.unwrap(), a.unwrap());
        assert!((b - bab).abs() <= 2.0, "{wl} nm Babinet {b}");
        assert!(a > 0.0 && (a - b).abs() < 10.0, "{wl} nm Arago {a}");
    }
}

/// Issue 13, sun zenith 34 deg: the maximum DoP over the sky is 0.87 with a black ground and
/// 0.56 with albedo 0.3 (550 nm assumed; the issue does not give the wavelength); 0.02.
#[test]
fn sun_zenith_34_maximum_dop() {
    let sun = SunPosition::new(34f64.to_radians(), 180f64.to_radians()).unwrap();
    for (albedo, want) in [(0.0, 0.87), (0.3, 0.56)] {
        let bands = SpectralBands::single(550.0).unwrap();
        let sky = RtSky::new(
            site(),
            sun.into(),
            bands,
            RtSkyParams { ground_albedo: vec![albedo], ..RtSkyParams::default() },
        )
        .unwrap();
        let mut best: f64 = 0.0;
        for z in (0..=88).step_by(2) {
            for a in (0..360).step_by(5) {
                best = best.max(stokes(&sky, dir(f64::from(z), f64::from(a))).dolp());
            }
        }
        eprintln!("sun zenith 34, albedo {albedo}: max DoP {best:.4} (issue: {want})");
        assert!((best - want).abs() <= 0.02, "albedo {albedo}: {best}");
    }
}

#[test]
fn weighted_matches_spectral_and_twilight_is_dark() {
    let sun = SunPosition::new(40f64.to_radians(), 100f64.to_radians()).unwrap();
    let bands = SpectralBands::new(vec![450.0, 550.0, 650.0], vec![10.0, 20.0, 30.0]).unwrap();
    let sky = RtSky::new(
        site(),
        sun.into(),
        bands,
        RtSkyParams { ground_albedo: vec![0.1, 0.2, 0.3], ..RtSkyParams::default() },
    )
    .unwrap();
    let views = [dir(0.0, 0.0), dir(30.0, 10.0), dir(60.0, 250.0), dir(95.0, 0.0)];
    let (w0, wp) = ([1.0, 2.0, 3.0], [0.5, -1.0, 2.0]);
    let mut wb = WeightedBatch::default();
    sky.eval_batch_weighted(0.0, &views, &w0, &wp, &mut wb);
    for (i, v) in views.iter().enumerate() {
        let mut s = [DVec4::ZERO; 3];
        sky.eval(0.0, *v, &mut s);
        let s0: f64 = (0..3).map(|b| w0[b] * s[b].x).sum();
        let s1: f64 = (0..3).map(|b| wp[b] * s[b].y).sum();
        let s2: f64 = (0..3).map(|b| wp[b] * s[b].z).sum();
        assert!((wb.s0[i] - s0).abs() <= 1e-12 * s0.abs().max(1e-300));
        assert!((wb.s1[i] - s1).abs() <= 1e-12 * s0.abs().max(1e-300));
        assert!((wb.s2[i] - s2).abs() <= 1e-12 * s0.abs().max(1e-300));
    }
    assert_eq!(wb.s0[3], 0.0); // below the horizon
    // twilight: zeros, flagged
    let down = SunPosition::new(95f64.to_radians(), 0.0).unwrap();
    let dusk = RtSky::new(site(), down.into(), SpectralBands::single(550.0).unwrap(), RtSkyParams::default())
        .unwrap();
    assert!(!dusk.sun_is_up(0.0) && sky.sun_is_up(0.0));
    let s = stokes(&dusk, DVec3::Z);
    assert_eq!(s.s, DVec4::ZERO);
    assert!(s.basis_x.is_finite());
}

/// A moving sun: the band-fused path (fuse per sun-zenith node, then interpolate) equals the
/// spectral path (interpolate per band) - the two linear operations commute.
#[test]
fn moving_sun_weighted_matches_spectral() {
    let t0 = 1_403_344_800.0; // 2014-06-21T10:00:00Z (local solar time about 10:45)
    let track = crate::SunTrack::new(&site(), t0, t0 + 7200.0, 69.0).unwrap();
    let bands = SpectralBands::new(vec![450.0, 600.0], vec![10.0, 20.0]).unwrap();
    let sky = RtSky::new(site(), SunSource::Track(track), bands, RtSkyParams::default()).unwrap();
    let (w0, wp) = ([1.0, 2.0], [0.5, 1.5]);
    let views = [dir(0.0, 0.0), dir(40.0, 33.0), dir(75.0, 250.0)];
    for t in [t0 + 100.0, t0 + 3000.0] {
        assert!(sky.sun_is_up(t));
        let mut wb = WeightedBatch::default();
        sky.eval_batch_weighted(t, &views, &w0, &wp, &mut wb);
        for (i, v) in views.iter().enumerate() {
            let mut s = [DVec4::ZERO; 2];
            sky.eval(t, *v, &mut s);
            let s0 = w0[0] * s[0].x + w0[1] * s[1].x;
            let s1 = wp[0] * s[0].y + wp[1] * s[1].y;
            let s2 = wp[0] * s[0].z + wp[1] * s[1].z;
            assert!(s0 > 0.0 && (wb.s0[i] - s0).abs() <= 1e-12 * s0, "{} {s0}", wb.s0[i]);
            assert!((wb.s1[i] - s1).abs() <= 1e-12 * s0 && (wb.s2[i] - s2).abs() <= 1e-12 * s0);
        }
    }
}

#[test]
fn bad_input_names_the_key() {
    let sun = SunPosition::new(40f64.to_radians(), 100f64.to_radians()).unwrap();
    let bands = SpectralBands::single(550.0).unwrap();
    let e = RtSky::new(
        site(),
        sun.into(),
        bands.clone(),
        RtSkyParams { ground_albedo: vec![1.5], ..RtSkyParams::default() },
    )
    .unwrap_err();
    assert!(e.to_string().contains("ground_albedo"), "{e}");
    let e =
        RtSky::new(site(), sun.into(), bands.clone(), RtSkyParams { streams: 1, ..RtSkyParams::default() })
            .unwrap_err();
    assert!(e.to_string().contains("streams"), "{e}");
    let e = RtSky::new(
        site(),
        sun.into(),
        bands,
        RtSkyParams { ground_albedo: vec![0.1, 0.2], ..RtSkyParams::default() },
    )
    .unwrap_err();
    assert!(matches!(e, RtSkyError::AlbedoCount { got: 2, bands: 1 }));
    let _ = PI;
}

/// The default RT sky with the OPAC `preset` at `aod` (550 nm; no aerosol at 0), dry.
pub(super) fn hazy(preset: &str, aod: f64) -> RtSkyParams {
    RtSkyParams {
        ground_albedo: vec![0.2],
        aerosol: (aod > 0.0).then(|| AerosolParams {
            preset: preset.to_string(),
            aod_550: aod,
            angstrom: None,
            scale_height_m: None,
            relative_humidity_pct: 0.0,
        }),
        ..RtSkyParams::default()
    }
}

/// Haze lowers the zenith DoP and lifts the Arago point (issue 14): continental aerosol of AOD
/// 0, 0.1, 0.3, 0.6 at 550 nm, sun at elevation 5 deg (so that the clear-sky Arago point, ~18 deg
/// above the anti-sun, is above the horizon). Published support: the Arago point is
/// ~20-25 deg above the anti-sun in turbid air against ~15-18 deg in clear air (Coulson 1988,
/// Polarization and Intensity of Light in the Atmosphere, ch. 6; Horvath et al. 2002, Appl. Opt.
/// 41:543), and aerosol lowers the maximum and zenith DoP. Asserted: the zenith DoP falls and
/// the Arago distance grows monotonically with AOD, and at AOD 0.6 the Arago point is > 20 deg
/// above the anti-sun.
#[test]
fn haze_lowers_the_dop_and_lifts_the_arago_point() {
    let sun = SunPosition::new(85f64.to_radians(), 180f64.to_radians()).unwrap();
    let bands = SpectralBands::single(550.0).unwrap();
    let mut prev: Option<MeridianSummary> = None;
    for aod in [0.0, 0.1, 0.3, 0.6] {
        let sky = RtSky::new(site(), sun.into(), bands.clone(), hazy("continental", aod)).unwrap();
        let m = meridian_summary(&sky, 0.0, 85.0, 180.0);
        eprintln!(
            "continental AOD {aod}: tau_a {:?}, zenith DoP {:.4}, Babinet {:?}, Arago {:?}",
            sky.aerosol_optical_depths(),
            m.zenith_dop,
            m.babinet_above_sun_deg,
            m.arago_above_antisun_deg
        );
        if let Some(p) = prev {
            assert!(m.zenith_dop < p.zenith_dop, "AOD {aod}: {m:?} vs {p:?}");
            assert!(m.arago_above_antisun_deg.unwrap() > p.arago_above_antisun_deg.unwrap(), "AOD {aod}");
        }
        prev = Some(m);
    }
    assert!(prev.unwrap().arago_above_antisun_deg.unwrap() > 20.0, "{prev:?}");
}

/// `vector_terms` (the Fourier terms above it scalar, their Q, U single scattered): the
/// molecular sky, whose phase matrix has terms 0-2 only, is bit for bit the same at 2 and 64; the
/// hazy sky (continental AOD 0.4, 8 streams: terms 0-15) and the sky under cloud decks of
/// optical thickness 5 and 20 change, within the bound measured on the solver (docs/PHYSICS.md
/// sec. 6.12: DoP 3.3e-5, AoP 0.019 deg at 8): asserted DoP within 1e-4 everywhere on a 5-deg
/// grid of the sky, and AoP within 0.06 deg (haze) and 0.2 deg (decks, whose DoP is a few per
/// cent at most) where the DoP exceeds 1 %. Measured: 1.6e-6 / 6e-4 deg (haze), 6.6e-5 / 0.10
/// deg (tau 5), 2.5e-8 / 0 (tau 20).
#[test]
fn vector_terms_cost_little_polarization() {
    let sun = SunPosition::new(50f64.to_radians(), 180f64.to_radians()).unwrap();
    let bands = SpectralBands::single(550.0).unwrap();
    let sky = |p: RtSkyParams| RtSky::new(site(), sun.into(), bands.clone(), p).unwrap();
    let grid: Vec<DVec3> =
        (0..18).flat_map(|i| (0..24).map(move |j| dir(5.0 * i as f64, 15.0 * j as f64))).collect();
    let clear = |c| sky(RtSkyParams { vector_terms: c, ..hazy("continental", 0.0) });
    let (a, b) = (clear(2), clear(64));
    for v in &grid {
        assert_eq!(stokes(&a, *v).s.to_array(), stokes(&b, *v).s.to_array(), "{v}");
    }
    for (name, p) in [
        ("continental AOD 0.4", hazy("continental", 0.4)),
        ("deck tau 5", overcast(5.0)),
        ("deck tau 20", overcast(20.0)),
    ] {
        let (a, b) = (sky(p.clone()), sky(RtSkyParams { vector_terms: 64, ..p }));
        assert_eq!(a.params().vector_terms, VECTOR_TERMS_DEFAULT);
        let (mut d_dop, mut d_aop_deg, mut d_q) = (0.0f64, 0.0f64, 0.0f64);
        for v in &grid {
            let (x, y) = (stokes(&a, *v), stokes(&b, *v));
            d_q = d_q.max((x.s.y - y.s.y).abs() / y.s.x);
            d_dop = d_dop.max((x.dolp() - y.dolp()).abs());
            if y.dolp() > 0.01 {
                let d = 0.5 * (x.s.z.atan2(x.s.y) - y.s.z.atan2(y.s.y));
                let d = (d + PI / 2.0).rem_euclid(PI) - PI / 2.0;
                d_aop_deg = d_aop_deg.max(d.abs().to_degrees());
            }
        }
        eprintln!(
            "{name}: vector_terms 8 vs 64: max |dQ|/I {d_q:.2e}, |dDoP| {d_dop:.2e}, |dAoP| {d_aop_deg:.4} deg"
        );
        assert!(d_q > 0.0, "{name}: the setting does not reach the solver");
        // under a deck the DoP is a few per cent at most, so the same DoP error turns the AoP
        // more where the DoP is just above 1 % (dAoP ~ dDoP / (2 DoP))
        let aop_bound_deg = if name.starts_with("deck") { 0.2 } else { 0.06 };
        assert!(d_dop < 1e-4 && d_aop_deg < aop_bound_deg, "{name}: dDoP {d_dop}, dAoP {d_aop_deg} deg");
    }
}

fn overcast(tau: f64) -> RtSkyParams {
    RtSkyParams {
        ground_albedo: vec![0.2],
        cloud_deck: Some(CloudDeck {
            base_m: 1000.0,
            top_m: 2000.0,
            optical_thickness: tau,
            effective_radius_um: 10.0,
        }),
        ..RtSkyParams::default()
    }
}

/// Overcast (issue 14; Hegedus et al. 2007, JOSA A 24:2347, measured a few per cent of DoP
/// under overcast with the clear sky's AoP pattern). What a *uniform plane-parallel* deck gives
/// (docs/PHYSICS.md sec. 6.9): the diffuse field below a deck of optical thickness tau >> 1
/// loses the memory of the sun's azimuth (diffusion), so the light the air below scatters
/// toward the zenith is nearly unpolarized by symmetry, and the DoP falls with tau. Asserted:
/// the zenith DoP decreases with tau over 5, 20, 50 and is below 1 % at tau = 20 and 50 (the
/// issue's 0.5-10 % is *not* reached by this model; the figures are printed).
#[test]
fn overcast_deck_depolarizes_the_sky() {
    let sun = SunPosition::new(50f64.to_radians(), 120f64.to_radians()).unwrap();
    let bands = SpectralBands::single(550.0).unwrap();
    let clear = RtSky::new(site(), sun.into(), bands.clone(), hazy("continental", 0.0)).unwrap();
    let mut prev = f64::INFINITY;
    for tau in [5.0, 20.0, 50.0] {
        let sky = RtSky::new(site(), sun.into(), bands.clone(), overcast(tau)).unwrap();
        let z = stokes(&sky, DVec3::Z).dolp();
        let (mut n, mut worst, mut max_dop) = (0, 0.0f64, 0.0f64);
        for zen in [10.0, 30.0, 50.0, 70.0] {
            for az in (0..12).map(|k| 30.0 * k as f64 + 5.0) {
                let (a, b) = (stokes(&sky, dir(zen, az)), stokes(&clear, dir(zen, az)));
                max_dop = max_dop.max(a.dolp());
                if a.dolp() > 0.002 {
                    let d = (a.aop_rad() - b.aop_rad()).to_degrees();
                    let d = (d + 90.0).rem_euclid(180.0) - 90.0;
                    worst = worst.max(d.abs());
                    n += 1;
                }
            }
        }
        eprintln!(
            "overcast tau {tau}: zenith DoP {z:.5}, max DoP on the grid {max_dop:.4}, {n} of 48 directions with DoP > 0.2 %, largest AoP difference from the clear sky there {worst:.1} deg"
        );
        assert!(z < prev, "tau {tau}: {z} vs {prev}");
        if tau >= 20.0 {
            assert!(z < 0.01, "tau {tau}: {z}");
        }
        prev = z;
    }
}

/// Energy conservation (issue 14): a non-absorbing layer (maritime aerosol of AOD 0.5 taken
/// with omega = 1 and a cloud deck of optical thickness 10, both conservative) over a white
/// ground in the plane-parallel geometry: the net flux at the top is zero to 1e-3 of the
/// incident flux (everything that enters leaves again).
#[test]
fn conservative_particles_over_a_white_ground_conserve_energy() {
    use skypol_rt::aerosol::AerosolMixture;
    use skypol_rt::atmosphere::{Particles, Profile, mixed_layers};
    let ray = GreekCoefficients::rayleigh(0.0279).unwrap();
    let mut aer = AerosolMixture::preset("maritime").unwrap().optics(550.0).unwrap();
    aer.single_scattering_albedo = 1.0;
    let cloud =
        CloudDeck { base_m: 1000.0, top_m: 2000.0, optical_thickness: 10.0, effective_radius_um: 8.0 }
            .optics(550.0)
            .unwrap();
    let parts = [
        Particles {
            optics: &aer,
            optical_depth: 0.5,
            profile: Profile::Exponential { scale_height_m: 1000.0 },
        },
        Particles {
            optics: &cloud,
            optical_depth: 10.0,
            profile: Profile::Uniform { base_m: 1000.0, top_m: 2000.0 },
        },
    ];
    let atm = mixed_layers(0.0973, &ray, 8, 0.0, &parts);
    for streams in [8, 16] {
        let settings = SolverSettings {
            streams_per_hemisphere: streams,
            geometry: BeamGeometry::PlaneParallel,
            ..SolverSettings::default()
        };
        let solver = RtSolver::new(settings, &atm.phases, &[1.0, 0.5]).unwrap();
        for mu0 in [0.9, 0.5, 0.2] {
            let f = solver.solve(&atm.layers, 1.0, mu0, 1.0).unwrap().fluxes;
            let r = f.net_toa() / f.incident_toa;
            eprintln!("N {streams} mu0 {mu0}: net TOA / incident {r:.2e}, net ground {:.2e}", f.net_ground());
            assert!(r.abs() < 1e-3, "N {streams} mu0 {mu0}: {r}");
        }
    }
}

/// Bad input of the particle atmosphere names the key: an unknown preset, a negative AOD, a
/// deck below the ground or with its top below its base, too few streams.
#[test]
fn bad_particle_input_names_the_key() {
    let sun = SunPosition::new(40f64.to_radians(), 100f64.to_radians()).unwrap();
    let bands = SpectralBands::single(550.0).unwrap();
    let build = |p: RtSkyParams| RtSky::new(site(), sun.into(), bands.clone(), p).unwrap_err().to_string();
    let mut p = hazy("continental", 0.2);
    p.aerosol.as_mut().unwrap().preset = "continentel".into();
    assert!(build(p).contains("not a preset"));
    let mut p = hazy("continental", 0.2);
    p.aerosol.as_mut().unwrap().aod_550 = -0.1;
    assert!(build(p).contains("aod_550"));
    let mut p = overcast(10.0);
    p.cloud_deck.as_mut().unwrap().base_m = -100.0;
    assert!(build(p).contains("base_m"));
    let mut p = overcast(10.0);
    p.cloud_deck.as_mut().unwrap().top_m = 900.0;
    assert!(build(p).contains("top_m"));
    let p = RtSkyParams { streams: 3, ..overcast(10.0) };
    assert!(build(p).contains("streams"));
}

/// The broken-cloud layer over the RT sky: with the sun behind a cloud (cover 1), the opted-in
/// diffuse skylight adds exactly `f_below (1 - T_sun) r S0_in` to S0 and leaves S1, S2 alone;
/// the ratio r of diffuse-sky to solar mean intensity is between 0.01 and 0.5 for a clear
/// molecular sky at 550 nm (Rayleigh optical depth 0.097: roughly tau / 2 to tau of F0 goes
/// into the diffuse field).
#[test]
fn shaded_sun_keeps_the_diffuse_skylight_below_the_base() {
    use crate::clouds::{CloudLayer, CloudParams};
    let sun = SunPosition::new(40f64.to_radians(), 100f64.to_radians()).unwrap();
    let bands = SpectralBands::single(550.0).unwrap();
    let sky = || RtSky::new(site(), sun.into(), bands.clone(), hazy("continental", 0.0)).unwrap();
    let params = CloudParams { cover_fraction: 1.0, ..CloudParams::default() };
    let plain = CloudLayer::new(sky(), sun.into(), params).unwrap();
    let lit = CloudLayer::new(sky(), sun.into(), params).unwrap().with_diffuse_skylight();
    assert!(plain.sun_covered(0.0));
    let r = lit.skylight_ratio(0.0);
    assert!(r > 0.01 && r < 0.5, "r = {r}");
    let t_sun = lit.sun_transmittance(0.0);
    for v in [dir(0.0, 0.0), dir(45.0, 280.0), dir(70.0, 100.0)] {
        let (a, b, inner) = (stokes(&plain, v), stokes(&lit, v), stokes(plain.inner(), v));
        let e = lit.f_below() * (1.0 - t_sun) * r * inner.s.x;
        assert!((b.s.x - a.s.x - e).abs() <= 1e-12 * b.s.x, "{} {} {e}", a.s.x, b.s.x);
        assert_eq!((a.s.y, a.s.z), (b.s.y, b.s.z));
    }
}

/// What delta-M without a single-scatter correction (`single_scatter_correction = "none"`) costs near the sun
/// (docs/PHYSICS.md sec. 6.10): radiance and DoP with 8 streams against 32 at 3..60 deg from
/// the sun in its vertical, for continental aerosol (AOD 0.3) and a cloud deck (tau 20, r_eff
/// 10 um), sun zenith 40 deg, 550 nm. Printed, and asserted as docs/PHYSICS.md sec. 6.10 states
/// it: the aerosol's radiance within 2 % from 10 deg out (measured 1.4 %) and more than 10 % low
/// at 3 deg (measured 55 %), the deck's within 1e-3 everywhere (measured 3e-4). Run:
/// `cargo test --release -p skypol-sky --lib truncation_cost -- --ignored --nocapture`.
#[test]
#[ignore = "slow (~100 s: 32 streams with a cloud deck); the measurement behind docs/PHYSICS.md sec. 6.10"]
fn truncation_cost_near_the_sun() {
    let sun = SunPosition::new(40f64.to_radians(), 180f64.to_radians()).unwrap();
    let bands = SpectralBands::single(550.0).unwrap();
    for (name, p) in
        [("continental AOD 0.3", hazy("continental", 0.3)), ("cloud deck tau 20", overcast(20.0))]
    {
        let p = RtSkyParams { single_scatter_correction: SingleScatterCorrection::None, ..p };
        let low =
            RtSky::new(site(), sun.into(), bands.clone(), RtSkyParams { streams: 8, ..p.clone() }).unwrap();
        let high = RtSky::new(site(), sun.into(), bands.clone(), RtSkyParams { streams: 32, ..p }).unwrap();
        for off in [3.0, 5.0, 10.0, 20.0, 40.0, 60.0] {
            // toward the zenith from the sun (zenith angle 40 - off, through the zenith beyond 40)
            let z: f64 = 40.0 - off;
            let v = if z >= 0.0 { dir(z, 180.0) } else { dir(-z, 0.0) };
            let (a, b) = (stokes(&low, v), stokes(&high, v));
            let di = a.s.x / b.s.x - 1.0;
            eprintln!(
                "{name}: {off} deg from the sun: I(N=8)/I(N=32) - 1 = {di:+.4}, DoP {:.4} vs {:.4}",
                a.dolp(),
                b.dolp()
            );
            let deck = name.starts_with("cloud");
            if deck {
                assert!(di.abs() < 1e-3, "{name} {off}: {di}");
            } else if off >= 10.0 {
                assert!(di.abs() < 0.02, "{name} {off}: {di}");
            } else if off == 3.0 {
                assert!(di < -0.1, "{name} {off}: {di}");
            }
        }
    }
}
