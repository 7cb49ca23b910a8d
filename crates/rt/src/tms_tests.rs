//! The TMS correction against exact single scattering and against streams.

use super::*;
use crate::aerosol::{AerosolMixture, ParticleOptics};
use crate::atmosphere::{Particles, Profile, mixed_layers};
use crate::{BeamGeometry, Polarization, RtSolver, SolverSettings};

/// A made-up forward-peaked polarizing particle: `(2l+1) g^l` per element (as mixed_tests).
fn particle(g: f64, lmax: usize) -> GreekCoefficients {
    let hg = |s: f64, from: usize| -> Vec<f64> {
        (0..=lmax)
            .map(|l| if l < from { 0.0 } else { s * (2.0 * l as f64 + 1.0) * g.powi(l as i32) })
            .collect()
    };
    GreekCoefficients::new(hg(1.0, 0), hg(0.9, 2), hg(0.8, 2), hg(0.7, 0), hg(-0.1, 2), hg(0.05, 2)).unwrap()
}

fn settings(streams: usize) -> SolverSettings {
    SolverSettings {
        streams_per_hemisphere: streams,
        polarization: Polarization::Iqu,
        geometry: BeamGeometry::PlaneParallel,
        delta_m: true,
        thin_layer_ratio: 1e-3,
        scalar_above_m: None,
        fourier_tolerance: None,
    }
}

/// Exact single scattering of the untruncated matrix by one layer (optical depth `tau`, albedo
/// `omega`), downward at the ground: the closed form of `benchmark_tests::single_scatter` with a
/// general `a1`, `b1`.
fn exact_single_scatter(
    p: &GreekCoefficients,
    tau: f64,
    omega: f64,
    mu0: f64,
    mu: f64,
    phi: f64,
) -> [f64; 3] {
    let (s0, su) = ((1.0 - mu0 * mu0).sqrt(), (1.0 - mu * mu).sqrt());
    let k_in = [s0, 0.0, -mu0];
    let k_out = [su * phi.cos(), su * phi.sin(), -mu];
    let c: f64 = k_in.iter().zip(&k_out).map(|(a, b)| a * b).sum();
    let f = p.eval(c);
    let g = mu0 / (mu0 - mu) * ((-tau / mu0).exp_m1() - (-tau / mu).exp_m1());
    let i = omega * f[0] * g / (4.0 * PI);
    let pol = -f[4] / f[0];
    let e = [
        k_in[1] * k_out[2] - k_in[2] * k_out[1],
        k_in[2] * k_out[0] - k_in[0] * k_out[2],
        k_in[0] * k_out[1] - k_in[1] * k_out[0],
    ];
    let x = [-mu * phi.cos(), -mu * phi.sin(), -su];
    let y = [-phi.sin(), phi.cos(), 0.0];
    let ex: f64 = e.iter().zip(&x).map(|(a, b)| a * b).sum();
    let ey: f64 = e.iter().zip(&y).map(|(a, b)| a * b).sum();
    let chi2 = 2.0 * ey.atan2(ex);
    [i, i * pol * chi2.cos(), i * pol * chi2.sin()]
}

fn layer(tau: f64, omega: f64) -> Layer {
    Layer {
        optical_depth: tau,
        single_scattering_albedo: omega,
        phase: 0,
        z_top_m: 1.0,
        z_bottom_m: 0.0,
        scale_height_m: None,
    }
}

/// A thin layer (tau 1e-5, omega 0.9) of a forward-peaked particle (g 0.85, 81 terms) with
/// 8 streams (delta-M to 16 terms): the truncated solution alone is 44 % / 35 % low 3 / 5 deg
/// from the sun and 1-14 % off elsewhere; with the TMS correction I, Q and U equal the exact
/// single scattering within 1e-4 of I (measured 2e-6 near the sun to 3e-5 at 70 deg zenith) at
/// 3-40 deg from the sun and at other azimuths.
#[test]
fn thin_layer_with_tms_is_exact_single_scattering() {
    let p = particle(0.85, 80);
    let (tau, omega, mu0) = (1e-5, 0.9, 40f64.to_radians().cos());
    let views: Vec<(f64, f64)> =
        [(37.0, 0.0), (35.0, 0.0), (30.0, 0.0), (20.0, 0.0), (0.0, 0.0), (45.0, 60.0), (70.0, 150.0)]
            .iter()
            .map(|&(z, a): &(f64, f64)| (z.to_radians().cos(), a.to_radians()))
            .collect();
    let mus: Vec<f64> = views.iter().map(|v| v.0).collect();
    let solver = RtSolver::new(settings(8), std::slice::from_ref(&p), &mus).unwrap();
    let sol = solver.solve(&[layer(tau, omega)], 0.0, mu0, 1.0).unwrap();
    let mut worst_plain = 0.0f64;
    for (iu, &(mu, phi)) in views.iter().enumerate() {
        let s = sol.ground_down(iu, phi);
        let d = tms_correction_down(std::slice::from_ref(&p), 8, &[layer(tau, omega)], mu0, mu, phi, 1.0);
        let exact = exact_single_scatter(&p, tau, omega, mu0, mu, phi);
        let corrected = [s[0] + d[0], s[1] + d[1], s[2] + d[2]];
        worst_plain = worst_plain.max((s[0] / exact[0] - 1.0).abs());
        eprintln!(
            "mu {mu:.4} phi {:.0}: I truncated/exact - 1 = {:+.3e}, corrected {:+.3e}; Q {:+.4e} vs {:+.4e}, U {:+.4e} vs {:+.4e}",
            phi.to_degrees(),
            s[0] / exact[0] - 1.0,
            corrected[0] / exact[0] - 1.0,
            corrected[1],
            exact[1],
            corrected[2],
            exact[2]
        );
        for k in 0..3 {
            assert!(
                (corrected[k] - exact[k]).abs() <= 1e-4 * exact[0],
                "mu {mu} phi {phi} k {k}: {corrected:?} vs {exact:?}"
            );
        }
    }
    assert!(worst_plain > 0.3, "the truncation should matter near the sun: {worst_plain}");
}

/// Continental aerosol (OPAC, AOD 0.3 at 550 nm) in the molecular atmosphere, plane-parallel,
/// sun zenith 40 deg, black ground, in the sun's vertical 3-40 deg from the sun: with TMS the
/// radiance with 8 streams is within 5 % of that with 24 (both corrected) from 3 deg out
/// (measured 0.2 % at 3 deg, < 0.03 % from 5 deg), against -49 % / -28 % / +3.4 % at 3 / 5 /
/// 10 deg without (docs/PHYSICS.md sec. 6.10).
#[test]
fn tms_makes_the_aureole_converge_in_streams() {
    let ray = GreekCoefficients::rayleigh(0.0279).unwrap();
    let aer: ParticleOptics = AerosolMixture::preset("continental").unwrap().optics(550.0).unwrap();
    let parts = [Particles {
        optics: &aer,
        optical_depth: 0.3,
        profile: Profile::Exponential { scale_height_m: 8000.0 },
    }];
    let atm = mixed_layers(0.0973, &ray, 8, 0.0, &parts);
    let mu0 = 40f64.to_radians().cos();
    let offs = [3.0, 5.0, 10.0, 20.0, 40.0];
    let mus: Vec<f64> = offs.iter().map(|o: &f64| (40.0 - o).to_radians().cos()).collect();
    let run = |n: usize| -> Vec<([f64; 4], [f64; 3])> {
        let solver = RtSolver::new_mixed(settings(n), &atm.components, &atm.mixtures, &mus).unwrap();
        let sol = solver.solve(&atm.layers, 0.0, mu0, 1.0).unwrap();
        (0..mus.len())
            .map(|iu| {
                let phi = if offs[iu] <= 40.0 { 0.0 } else { PI };
                (
                    sol.ground_down(iu, phi),
                    tms_correction_down(&atm.phases, n, &atm.layers, mu0, mus[iu], phi, 1.0),
                )
            })
            .collect()
    };
    let (lo, hi) = (run(8), run(24));
    for (k, off) in offs.iter().enumerate() {
        let (a, da) = lo[k];
        let (b, db) = hi[k];
        let plain = a[0] / b[0] - 1.0;
        let tms = (a[0] + da[0]) / (b[0] + db[0]) - 1.0;
        let dop = |s: [f64; 4], d: [f64; 3]| (s[1] + d[1]).hypot(s[2] + d[2]) / (s[0] + d[0]);
        eprintln!(
            "{off} deg from the sun: I(8)/I(24) - 1 without TMS {plain:+.4}, with TMS {tms:+.4}; TMS adds {:.3} (N 8) / {:.3} (N 24) of I; DoP {:.4} / {:.4}",
            da[0] / a[0],
            db[0] / b[0],
            dop(a, da),
            dop(b, db)
        );
        assert!(tms.abs() < 0.05, "{off}: {tms}");
        if *off == 3.0 {
            assert!(plain < -0.3, "{off}: {plain}");
        }
    }
}

/// The path factor against a midpoint-rule quadrature of its integral, for a view above and
/// below the sun's elevation and at the horizon (its limit), and a thick low-sun layer without
/// overflow.
#[test]
fn path_factor_is_the_layer_integral() {
    let (omega, d, top, total) = (0.9, 0.4, 0.3, 1.0);
    for (mu0, mu) in [(0.7, 0.3), (0.3, 0.7), (0.5, 0.5), (0.5, 1e-3)] {
        let n = 200_000;
        let h = d / n as f64;
        let q: f64 = (0..n)
            .map(|k| {
                let t = top + (k as f64 + 0.5) * h;
                (-t / mu0 - (total - t) / mu).exp()
            })
            .sum::<f64>()
            * h
            / mu;
        let g = path_factor(omega, d, top, total - top - d, mu0, mu);
        assert!((g - omega * q).abs() <= 1e-6 * g, "{mu0} {mu}: {g} vs {}", omega * q);
    }
    // horizon: only the bottom layer sees the ground, at the beam's transmittance to its bottom
    assert_eq!(path_factor(omega, d, top, total - top - d, 0.5, 0.0), 0.0);
    assert!((path_factor(omega, d, 0.6, 0.0, 0.5, 0.0) - omega * (-2.0f64).exp()).abs() < 1e-15);
    let g = path_factor(1.0, 40.0, 0.0, 0.0, 0.02, 0.9);
    assert!(g.is_finite() && g >= 0.0, "{g}");
}

/// The direct correction at grazing views under a thick layer: the path integral is referred
/// to the end of the layer where it is largest (`path_factor`), so `exp(d / mu)` never
/// overflows into `inf * 0` (a NaN before, e.g. tau 20 at mu = 1e-3), and the share of a layer
/// above the lowest vanishes toward the horizon.
#[test]
fn direct_correction_is_finite_at_grazing_views_under_a_thick_layer() {
    let peaked = particle(0.85, 400);
    let phases = vec![GreekCoefficients::rayleigh(0.0).unwrap(), peaked];
    let layer = |tau: f64, phase: usize, z_bottom_m: f64| Layer {
        optical_depth: tau,
        single_scattering_albedo: 1.0,
        phase,
        z_top_m: z_bottom_m + 1000.0,
        z_bottom_m,
        scale_height_m: None,
    };
    let layers = [layer(0.05, 0, 2000.0), layer(20.0, 1, 1000.0), layer(0.05, 0, 0.0)];
    for mu in [1e-2, 1e-3, 1e-5] {
        for phi in [0.0, 0.3, 3.0] {
            let c = tms_correction_down(&phases, 8, &layers, 0.8, mu, phi, 1.0);
            assert!(c.iter().all(|v| v.is_finite()), "mu {mu}, phi {phi}: {c:?}");
            // the deck is not the lowest layer: at grazing views its share falls as
            // exp(-0.05 / mu) (the molecular layer below it, which has no tail)
            if mu < 1e-4 {
                assert!(c.iter().all(|v| v.abs() < 1e-100), "mu {mu}, phi {phi}: {c:?}");
            }
        }
    }
}
