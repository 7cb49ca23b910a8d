//! The view-zenith table of the particle sky ([`RtSkyParams::view_nodes`]): its interpolation
//! error on a hazy sky, measured against the exact view zeniths of a 256-node table (a
//! zero-weight view direction gives no light back to the quadrature field, so its radiance does
//! not depend on which other view zeniths are solved, and a table evaluated at one of its own
//! nodes returns that node's solution).

use std::f64::consts::{FRAC_PI_2, PI};

use glam::{DVec3, DVec4};
use skypol_polar::{LightField, SpectralBands, dir_from_zenith_azimuth};

use super::*;

pub(super) fn site() -> Site {
    Site::new(0.5, 0.2, 0.0, 1013.25, 15.0).unwrap()
}

fn continental(aod_550: f64, streams: usize, view_nodes: usize) -> RtSkyParams {
    RtSkyParams { streams, view_nodes, ..super::tests::hazy("continental", aod_550) }
}

/// Largest table errors of `sky` against `reference` over the reference's exact view zeniths
/// and 72 azimuths, both skies in their native basis (the same basis): max over I, Q, U of
/// |dS| / I in the aureole (scattering angle < 30 deg), elsewhere above mu = 0.1, and toward the
/// horizon (mu <= 0.1, outside the aureole); |dDoP|; |dAoP| in deg where the DoP exceeds 1 %.
pub(super) fn table_errors(sky: &RtSky, reference: &RtSky, sun: DVec3) -> [f64; 5] {
    let mut worst = [0.0f64; 5];
    let (mut s, mut r) = ([DVec4::ZERO], [DVec4::ZERO]);
    let sun_azimuth_rad = sun.x.atan2(sun.y);
    for mu in RadianceTable::grid_mu(reference.params.view_nodes) {
        if mu <= 0.0 {
            continue; // the horizon: no light from the upper hemisphere's table
        }
        for k in 0..72 {
            let view: DVec3 =
                dir_from_zenith_azimuth(mu.acos(), sun_azimuth_rad + (5.0 * k as f64).to_radians());
            let bs = sky.eval(0.0, view, &mut s);
            let br = reference.eval(0.0, view, &mut r);
            assert!((bs - br).length() < 1e-12, "same basis");
            let (s, r) = (s[0], r[0]);
            let ds = (1..3).map(|i| (s[i] - r[i]).abs()).fold((s.x - r.x).abs(), f64::max) / r.x;
            let slot = if view.dot(sun) > 30f64.to_radians().cos() {
                0
            } else if mu > 0.1 {
                1
            } else {
                2
            };
            worst[slot] = worst[slot].max(ds);
            let dop = |v: DVec4| v.y.hypot(v.z) / v.x;
            worst[3] = worst[3].max((dop(s) - dop(r)).abs());
            if dop(r) > 0.01 {
                let d = (s.z.atan2(s.y) - r.z.atan2(r.y)) / 2.0;
                let d = (d + FRAC_PI_2).rem_euclid(PI) - FRAC_PI_2;
                worst[4] = worst[4].max(d.abs().to_degrees());
            }
        }
    }
    worst
}

/// The premise of [`view_zenith_table_error_on_a_hazy_sky`]: a table's values at its own
/// nodes do not depend on which other view zeniths are solved. Every node of the 52-node grid
/// is a node of the 256-node grid (34 and 17 intervals in the two segments against 170 and
/// 85), and there the two tables agree to rounding.
#[test]
fn a_table_at_its_own_nodes_does_not_depend_on_the_other_nodes() {
    let sun = SunPosition::new(50f64.to_radians(), 120f64.to_radians()).unwrap();
    let bands = SpectralBands::single(550.0).unwrap();
    let table = |nodes| RtSky::new(site(), sun.into(), bands.clone(), continental(0.3, 16, nodes)).unwrap();
    let (coarse, fine) = (table(52), table(256));
    let fine_mu = RadianceTable::grid_mu(256);
    let (mut s, mut r) = ([DVec4::ZERO], [DVec4::ZERO]);
    let mut checked = 0;
    for (j, mu) in RadianceTable::grid_mu(52).into_iter().enumerate() {
        assert!((mu - fine_mu[5 * j]).abs() < 1e-15, "node {j}: {mu} vs {}", fine_mu[5 * j]);
        if mu <= 0.0 {
            continue;
        }
        for k in 0..12 {
            let view = dir_from_zenith_azimuth(mu.acos(), (120.0 + 30.0 * k as f64).to_radians());
            coarse.eval(0.0, view, &mut s);
            fine.eval(0.0, view, &mut r);
            for c in 0..3 {
                assert!(
                    (s[0][c] - r[0][c]).abs() <= 1e-12 * r[0].x,
                    "mu {mu}, azimuth {k}: {} vs {}",
                    s[0],
                    r[0]
                );
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 51 * 12);
}

/// The table's interpolation error on a hazy sky (continental aerosol, AOD 0.3, 550 nm, sun
/// zenith 50 deg), printed for 24 ... 128 nodes at 8 and 16 streams (`cargo test --release -p
/// skypol-sky --lib view_zenith -- --nocapture`; docs/PHYSICS.md sec. 5.4). At the default 8
/// streams the default 64 nodes keep the bounds of sec. 5.4 everywhere, the aureole included:
/// 1e-4 of I in I, Q, U above mu = 0.1 and 1e-3 toward the horizon. At 16 streams they keep
/// only 1e-3 (the higher Fourier terms are steeper in the view zenith, most of all within 30
/// deg of the sun, where the forward peak of the particles' phase function lies); 96 nodes
/// bring it under 1e-4 outside the aureole, 128 everywhere. The error falls as the nodes are
/// refined.
#[test]
fn view_zenith_table_error_on_a_hazy_sky() {
    let sun = SunPosition::new(50f64.to_radians(), 120f64.to_radians()).unwrap();
    let bands = SpectralBands::single(550.0).unwrap();
    let rt_sky = |streams, nodes| {
        RtSky::new(site(), sun.into(), bands.clone(), continental(0.3, streams, nodes)).unwrap()
    };
    eprintln!("streams  view_nodes  dS/I: aureole  mu > 0.1  mu <= 0.1  dDoP      dAoP (deg, DoP > 1 %)");
    for streams in [8, 16] {
        let reference = rt_sky(streams, 256);
        let mut previous = f64::INFINITY;
        for nodes in [24, 32, 48, 64, 96, 128] {
            let e = table_errors(&rt_sky(streams, nodes), &reference, sun.dir_world());
            eprintln!(
                "{streams:7}  {nodes:10}  {:13.2e}  {:8.2e}  {:9.2e}  {:8.2e}  {:.2e}",
                e[0], e[1], e[2], e[3], e[4]
            );
            let all = e[0].max(e[1]).max(e[2]);
            assert!(all < previous, "{nodes} nodes: the error must fall with the nodes");
            previous = all;
            let (aureole, sky, horizon) = match (streams, nodes) {
                (8, VIEW_NODES_DEFAULT) => (1e-4, 1e-4, 1e-3),
                (16, VIEW_NODES_DEFAULT) => (1e-3, 1e-3, 1e-3),
                (16, 96) => (1e-3, 1e-4, 1e-3),
                (16, 128) => (1e-4, 1e-4, 1e-3),
                _ => (f64::INFINITY, f64::INFINITY, f64::INFINITY),
            };
            assert!(
                e[0] < aureole && e[1] < sky && e[2] < horizon,
                "{streams} streams, {nodes} nodes: {e:?}"
            );
        }
    }
}
