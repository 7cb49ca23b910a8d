//! The layering of the RT sky ([`RtSkyParams::layers`]): a homogeneous atmosphere does not
//! depend on it; a particle sky converges with it (its vertical discretization: each layer
//! holds the average mixture of molecules and particles over its height).

use glam::DVec4;
use skypol_polar::{LightField, SpectralBands, dir_from_zenith_azimuth};

use super::tests::hazy;
use super::view_tests::{site, table_errors};
use super::*;

/// A plane-parallel molecular atmosphere is homogeneous (one phase matrix, albedo 1), so
/// splitting it into layers changes nothing: adding two halves of a slab is the doubling step
/// that builds the whole slab from them. With 1, 2, 4, 8 and 16 layers every layer also starts
/// its doubling from the same thin layer (tau / 2^J), so the skies agree to rounding.
#[test]
fn a_plane_parallel_molecular_sky_does_not_depend_on_the_layers() {
    let sun = SunPosition::new(50f64.to_radians(), 120f64.to_radians()).unwrap();
    let bands = SpectralBands::single(450.0).unwrap();
    let sky = |layers| {
        let params = RtSkyParams { layers, spherical_beam: false, ..RtSkyParams::default() };
        RtSky::new(site(), sun.into(), bands.clone(), params).unwrap()
    };
    let one = sky(1);
    let (mut s, mut r) = ([DVec4::ZERO], [DVec4::ZERO]);
    for layers in [2, 4, 8, 16] {
        let split = sky(layers);
        assert_eq!(split.layers()[0].len(), layers);
        for zenith_deg in [0.0f64, 20.0, 45.0, 70.0, 85.0] {
            for azimuth_deg in [0.0f64, 60.0, 120.0, 200.0, 300.0] {
                let view = dir_from_zenith_azimuth(zenith_deg.to_radians(), azimuth_deg.to_radians());
                split.eval(0.0, view, &mut s);
                one.eval(0.0, view, &mut r);
                for c in 0..3 {
                    assert!(
                        (s[0][c] - r[0][c]).abs() <= 1e-12 * r[0].x,
                        "{layers} layers, zenith {zenith_deg}, azimuth {azimuth_deg}: {} vs {}",
                        s[0],
                        r[0]
                    );
                }
            }
        }
    }
}

/// The particle sky's layering error (AOD 0.3 of each OPAC preset with an exponential profile, 550
/// nm, 8 streams, sun zeniths 50 and 80 deg, 64 view zeniths) against 64 layers, printed for 2 ...
/// 32 layers (`cargo test --release -p skypol-sky --lib layering -- --nocapture`; docs/PHYSICS.md
/// sec. 6.8). Above mu = 0.1 it falls 3-8x per doubling of the layers (asserted to fall, in the
/// aureole too, at both sun zeniths). Toward the horizon (mu
/// <= 0.1) it is set by the lowest layer: a grazing view sees the mixture at the ground, and a
/// homogeneous layer holds its average over the layer's height (first order in that height), so it
/// has a floor where the lowest layer stays the near-ground split's 0.02 H (1 to 50 layers; the
/// reference's is 0.016 H, so the printed floor understates the error there). At the default 8
/// layers the error is below 1e-3 of I above mu = 0.1 (aureole included) and in DoP, and 0.3 deg in
/// AoP where the DoP exceeds 1 %.
#[test]
fn the_layering_error_of_a_particle_sky_falls_with_the_layers() {
    let bands = SpectralBands::single(550.0).unwrap();
    eprintln!(
        "sun zenith  preset       layers  RT layers  dS/I: aureole  mu > 0.1  mu <= 0.1  dDoP      dAoP (deg)"
    );
    for sun_zenith_deg in [50.0f64, 80.0] {
        let sun = SunPosition::new(sun_zenith_deg.to_radians(), 120f64.to_radians()).unwrap();
        for preset in ["continental", "maritime", "desert", "urban"] {
            let sky = |layers| {
                let params = RtSkyParams { layers, ..hazy(preset, 0.3) };
                RtSky::new(site(), sun.into(), bands.clone(), params).unwrap()
            };
            let reference = sky(64);
            let mut previous = f64::INFINITY;
            for layers in [2, 4, 8, 16, 32] {
                let s = sky(layers);
                let e = table_errors(&s, &reference, sun.dir_world());
                eprintln!(
                    "{sun_zenith_deg:10}  {preset:11}  {layers:6}  {:9}  {:13.2e}  {:8.2e}  {:9.2e}  {:8.2e}  {:.2e}",
                    s.layers()[0].len(),
                    e[0],
                    e[1],
                    e[2],
                    e[3],
                    e[4]
                );
                // the aureole (which at sun zenith 80 deg reaches the horizon) and the sky
                // above mu = 0.1
                let worst = e[0].max(e[1]);
                assert!(worst < previous, "{preset}, {layers} layers: {e:?} (must fall with the layers)");
                previous = worst;
                if layers == RtSkyParams::default().layers {
                    assert!(
                        e[0] < 1e-3 && e[1] < 1e-3 && e[3] < 1e-3 && e[4] < 0.3,
                        "{preset} at the default: {e:?}"
                    );
                }
            }
        }
    }
}

/// The grazing views' layering error does not grow with the layers with the TMS correction, as
/// without it (urban aerosol, toward the horizon at sun zenith 50 deg and in the aureole, which
/// reaches the horizon, at 80 deg; printed with `cargo test --release -p skypol-sky --lib grazing
/// -- --nocapture`). Before the correction's horizon node kept the lowest layer
/// (`sky_rt::tms::tests::the_horizon_node_keeps_the_lowest_layer`) the corrected sky's error there
/// did not fall from 24 layers on (3.2e-3 of I at 80 deg against 3.5e-5 without the correction).
#[test]
fn the_grazing_views_do_not_get_worse_with_the_layers_with_the_tms_correction() {
    let bands = SpectralBands::single(550.0).unwrap();
    for (sun_zenith_deg, slot) in [(50.0f64, 2), (80.0, 0)] {
        let sun = SunPosition::new(sun_zenith_deg.to_radians(), 120f64.to_radians()).unwrap();
        let mut errors = Vec::new();
        for correction in [SingleScatterCorrection::Tms, SingleScatterCorrection::None] {
            let sky = |layers| {
                let params =
                    RtSkyParams { layers, single_scatter_correction: correction, ..hazy("urban", 0.3) };
                RtSky::new(site(), sun.into(), bands.clone(), params).unwrap()
            };
            let reference = sky(64);
            let e: Vec<f64> = [16, 24, 32]
                .into_iter()
                .map(|l| table_errors(&sky(l), &reference, sun.dir_world())[slot])
                .collect();
            eprintln!(
                "sun zenith {sun_zenith_deg}, {}: {} at 16 / 24 / 32 layers: {:.2e} / {:.2e} / {:.2e}",
                correction.name(),
                ["aureole", "mu > 0.1", "mu <= 0.1"][slot],
                e[0],
                e[1],
                e[2]
            );
            errors.push(e);
        }
        // with the correction as without it, the error does not rise from 16 to 32 layers
        // (toward the horizon at 50 deg it sits at the floor of the lowest layer, 0.02 H)
        for e in &errors {
            assert!(e[2] <= 1.1 * e[0] && e[1] <= 1.1 * e[0], "{errors:?}");
        }
    }
}
