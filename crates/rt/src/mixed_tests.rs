//! [`RtSolver::new_mixed`] (kernels per component, summed per layer) against [`RtSolver::new`]
//! (kernels per layer from the mixed, truncated phase) on a mixed atmosphere; and solutions with
//! the addition-theorem kernels against the same solver with the azimuth-quadrature kernels.

use super::*;
use crate::aerosol::ParticleOptics;
use crate::atmosphere::{MixedAtmosphere, Particles, Profile, mixed_layers};
use crate::matrix::Mat;

/// A made-up polarizing particle: Henyey-Greenstein-like coefficients `(2l+1) g^l`, scaled per
/// element (the kernels are linear in any coefficients, physical or not).
fn particle(g: f64, lmax: usize, omega: f64) -> ParticleOptics {
    let hg = |s: f64, from: usize| -> Vec<f64> {
        (0..=lmax)
            .map(|l| if l < from { 0.0 } else { s * (2.0 * l as f64 + 1.0) * g.powi(l as i32) })
            .collect()
    };
    ParticleOptics {
        wavelength_nm: 550.0,
        extinction: 1.0,
        single_scattering_albedo: omega,
        phase: GreekCoefficients::new(
            hg(1.0, 0),
            hg(0.9, 2),
            hg(0.8, 2),
            hg(0.7, 0),
            hg(-0.1, 2),
            hg(0.05, 2),
        )
        .unwrap(),
    }
}

fn atmosphere() -> MixedAtmosphere {
    let ray = GreekCoefficients::rayleigh(0.0279).unwrap();
    // a forward-peaked deck (80 terms: truncated by delta-M) inside a short-expansion haze
    let deck = particle(0.85, 80, 0.999);
    let haze = particle(-0.3, 10, 0.9);
    let parts = [
        Particles {
            optics: &deck,
            optical_depth: 2.0,
            profile: Profile::Uniform { base_m: 1000.0, top_m: 2000.0 },
        },
        Particles {
            optics: &haze,
            optical_depth: 0.3,
            profile: Profile::Uniform { base_m: 0.0, top_m: 3000.0 },
        },
    ];
    mixed_layers(0.2, &ray, 6, 0.0, &parts)
}

fn settings() -> SolverSettings {
    SolverSettings {
        streams_per_hemisphere: 8,
        polarization: Polarization::Iquv,
        ..SolverSettings::default()
    }
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, b| a.max(b.abs()))
}

/// `|a - b| <= 1e-12 scale` with `scale` the largest element of b's kind over all Fourier
/// terms (high terms are small differences of the components' ones; what counts is their sum)
fn assert_close(a: &[f64], b: &[f64], scale: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}");
    let diff = a.iter().zip(b).fold(0.0f64, |d, (x, y)| d.max((x - y).abs()));
    assert!(diff <= 1e-12 * scale, "{what}: max diff {diff:e} against max {scale:e}");
}

#[test]
fn the_atmosphere_mixes_three_or_more_different_weights() {
    let a = atmosphere();
    // layers with the deck and the haze, with the haze only, and molecular only
    let with = |n: usize| a.mixtures.iter().filter(|m| m.iter().filter(|p| p.0 > 0.0).count() == n).count();
    assert!(with(3) >= 1 && with(2) >= 1 && with(1) >= 1, "{:?}", a.mixtures);
    let ratios: Vec<f64> = a.mixtures.iter().filter(|m| m.len() >= 2).map(|m| m[1].0 / m[0].0).collect();
    assert!(ratios.windows(2).any(|w| (w[0] / w[1] - 1.0).abs() > 1e-3), "{ratios:?}");
    assert!(a.layers.len() >= 3);
    for (k, m) in a.mixtures.iter().enumerate() {
        let parts: Vec<(f64, &GreekCoefficients)> = m.iter().map(|&(w, i)| (w, &a.components[i])).collect();
        assert_eq!(GreekCoefficients::mix(&parts).unwrap(), a.phases[k]);
    }
}

#[test]
fn kernels_per_component_equal_the_kernels_per_layer() {
    let a = atmosphere();
    let mus = [1.0, 0.7, 0.3, 0.05];
    let direct = RtSolver::new(settings(), &a.phases, &mus).unwrap();
    let fast = RtSolver::new_mixed(settings(), &a.components, &a.mixtures, &mus).unwrap();
    // some phases are delta-M truncated, some not
    assert!(direct.fractions.iter().any(|&f| f > 0.01) && direct.fractions.contains(&0.0));
    assert_eq!(direct.fractions, fast.fractions);
    assert_eq!(direct.m_max, fast.m_max);
    assert_eq!(direct.mixes.len(), fast.mixes.len());
    // the kernels per layer (the fast solver sums its components' per term when solving)
    let per_layer = |s: &RtSolver| -> Vec<Vec<TermKernels>> {
        (0..s.mixes.len())
            .map(|p| (0..=s.m_max).map(|m| s.term_kernels(p, m).into_owned()).collect())
            .collect()
    };
    let (direct_k, fast_k) = (per_layer(&direct), per_layer(&fast));
    for (k, (d, f)) in direct_k.iter().zip(&fast_k).enumerate() {
        let scale = |g: fn(&TermKernels) -> &Mat| d.iter().map(|t| max_abs(&g(t).data)).fold(0.0, f64::max);
        let scales = [scale(|t| &t.pp_q), scale(|t| &t.pm_q), scale(|t| &t.pp_u), scale(|t| &t.pm_u)];
        for (m, (dm, fm)) in d.iter().zip(f).enumerate() {
            assert_eq!(dm.ns, fm.ns);
            for (s, (name, x, y)) in scales.iter().zip([
                ("pp_q", &fm.pp_q, &dm.pp_q),
                ("pm_q", &fm.pm_q, &dm.pm_q),
                ("pp_u", &fm.pp_u, &dm.pp_u),
                ("pm_u", &fm.pm_u, &dm.pm_u),
            ]) {
                assert!(max_abs(&y.data) > 0.0 || m > 0, "layer {k} m {m} {name} is zero");
                assert_close(&x.data, &y.data, *s, &format!("layer {k} m {m} {name}"));
            }
        }
    }
    // and so the radiances
    for mu0 in [0.9, 0.2] {
        let sd = direct.solve(&a.layers, 0.15, mu0, 1.0).unwrap();
        let sf = fast.solve(&a.layers, 0.15, mu0, 1.0).unwrap();
        let down = sd.terms.iter().map(|t| max_abs(&t.down_ground)).fold(0.0, f64::max);
        let up = sd.terms.iter().map(|t| max_abs(&t.up_toa)).fold(0.0, f64::max);
        for (td, tf) in sd.terms.iter().zip(&sf.terms) {
            assert_close(&tf.down_ground, &td.down_ground, down, &format!("mu0 {mu0} m {} down", td.m));
            assert_close(&tf.up_toa, &td.up_toa, up, &format!("mu0 {mu0} m {} up", td.m));
        }
        let (fd, ff) = (sd.fluxes, sf.fluxes);
        for (x, y) in [(ff.up_toa, fd.up_toa), (ff.down_diffuse_ground, fd.down_diffuse_ground)] {
            assert!((x / y - 1.0).abs() < 1e-12, "{x} {y}");
        }
    }
}

#[test]
fn a_component_out_of_range_is_named() {
    let a = atmosphere();
    let mut mixtures = a.mixtures.clone();
    mixtures[2].push((0.1, 7));
    let e = RtSolver::new_mixed(settings(), &a.components, &mixtures, &[1.0]).unwrap_err();
    assert!(matches!(e, RtError::NoSuchPhase { layer: 2, phase: 7, count: 3 }), "{e:?}");
}

/// The largest difference of the solution of `solver` (a [`RtSolver::new`] one: a kernel set
/// per phase) from the same solver with every kernel, phase and beam, by the azimuth quadrature
/// instead of the addition theorem, relative to the largest radiance over the Fourier terms.
fn quadrature_deviation(solver: &RtSolver, layers: &[Layer], mu0: f64) -> f64 {
    use super::kernels::quadrature;
    let pol = solver.settings.polarization;
    assert!(solver.mixes.iter().enumerate().all(|(p, m)| m[..] == [(1.0, p)]));
    let mut reference = solver.clone();
    for (k, p) in reference.kernels.iter_mut().zip(&solver.phases) {
        *k = quadrature::phase_kernels(p, &solver.nodes, k.len() - 1, pol);
    }
    let beam_q: Vec<Vec<BeamKernels>> = solver
        .phases
        .iter()
        .map(|p| quadrature::beam_kernels(p, &solver.nodes, mu0, solver.m_max, pol))
        .collect();
    let fast = solver.solve(layers, 0.2, mu0, 1.0).unwrap();
    let slow = reference.solve_with(layers, 0.2, mu0, 1.0, &beam_q, Adding::Fields).unwrap();
    let scale =
        slow.terms.iter().map(|t| max_abs(&t.down_ground).max(max_abs(&t.up_toa))).fold(0.0, f64::max);
    let mut worst = 0.0f64;
    for (a, b) in fast.terms.iter().zip(&slow.terms) {
        let (xa, xb) = (a.down_ground.iter().chain(&a.up_toa), b.down_ground.iter().chain(&b.up_toa));
        for (x, y) in xa.zip(xb) {
            worst = worst.max((x - y).abs() / scale);
        }
    }
    worst
}

#[test]
fn solutions_with_addition_theorem_kernels_equal_those_with_quadrature_kernels() {
    // molecular: the light field's solver (8 equal layers, 64 view zeniths of the sky table)
    let ray = GreekCoefficients::rayleigh(0.0279).unwrap();
    let grid = crate::RadianceTable::grid_mu(64);
    let s = RtSolver::new(SolverSettings::default(), std::slice::from_ref(&ray), &grid).unwrap();
    let layers = crate::atmosphere::molecular_layers(0.2213, 8, 0.0, 0, 1.0);
    for mu0 in [0.95, 0.5, 0.05] {
        let d = quadrature_deviation(&s, &layers, mu0);
        println!("molecular mu0 {mu0}: {d:e}");
        assert!(d <= 1e-12, "molecular mu0 {mu0}: {d:e}");
    }
    // particles: the mixed atmosphere's per-layer (delta-M truncated) phases, IQUV
    let a = atmosphere();
    let s = RtSolver::new(settings(), &a.phases, &[1.0, 0.7, 0.3, 0.05, 0.0]).unwrap();
    for mu0 in [0.9, 0.2] {
        let d = quadrature_deviation(&s, &a.layers, mu0);
        println!("particles mu0 {mu0}: {d:e}");
        assert!(d <= 1e-12, "particles mu0 {mu0}: {d:e}");
    }
}
