//! The kernels by the addition theorem against the azimuth quadrature of the rotated phase
//! matrix (the reference: exact for a trigonometric polynomial, no closed-form rotation, so no
//! hidden sign convention), element by element, for every Fourier term, the quadrature and the
//! zero-weight user rows, both column hemispheres and the sun column.

use super::quadrature;
use super::*;
use crate::aerosol::AerosolMixture;
use crate::quadrature::half_range_gauss;

/// Nodes of `nq` Gauss points per hemisphere and user cosines at the zenith, the horizon, near
/// the horizon and in between (the sky table's grid includes mu = 1 and mu = 0).
fn nodes(nq: usize) -> Nodes {
    let (mu_q, w_q) = half_range_gauss(nq);
    Nodes { mu_q, w_q, mu_u: vec![1.0, 0.93, 0.5, 0.21, 0.03, 0.0] }
}

/// A made-up polarizing particle (Henyey-Greenstein-like `(2l+1) g^l` per element, scaled),
/// with every element nonzero, beta2 included (the kernels are linear in the coefficients,
/// physical or not).
fn hg_like(g: f64, lmax: usize) -> GreekCoefficients {
    let hg = |s: f64, from: usize| -> Vec<f64> {
        (0..=lmax)
            .map(|l| if l < from { 0.0 } else { s * (2.0 * l as f64 + 1.0) * g.powi(l as i32) })
            .collect()
    };
    GreekCoefficients::new(hg(1.0, 0), hg(0.9, 2), hg(0.8, 2), hg(0.7, 0), hg(-0.1, 2), hg(0.05, 2)).unwrap()
}

/// The OPAC continental aerosol at 550 nm (Lorenz-Mie), delta-M truncated to `n` terms: a
/// physical phase matrix with polarization (beta2 small but nonzero).
fn continental(n: usize) -> GreekCoefficients {
    let o = AerosolMixture::preset("continental").unwrap().optics(550.0).unwrap();
    o.phase.delta_m(n).coefficients
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, b| a.max(b.abs()))
}

/// The largest |a - b| of the kernels over all terms relative to the largest element of the
/// same kind (pp_q, pm_q, pp_u, pm_u) over all terms.
fn phase_deviation(a: &[TermKernels], b: &[TermKernels]) -> f64 {
    let kinds: [fn(&TermKernels) -> &Mat; 4] = [|t| &t.pp_q, |t| &t.pm_q, |t| &t.pp_u, |t| &t.pm_u];
    assert_eq!(a.len(), b.len());
    let mut worst = 0.0f64;
    for g in kinds {
        let scale = b.iter().map(|t| max_abs(&g(t).data)).fold(0.0, f64::max);
        assert!(scale > 0.0);
        for (x, y) in a.iter().zip(b) {
            assert_eq!(x.ns, y.ns);
            let (x, y) = (g(x), g(y));
            assert_eq!((x.rows, x.cols), (y.rows, y.cols));
            let d = x.data.iter().zip(&y.data).fold(0.0f64, |d, (p, q)| d.max((p - q).abs()));
            worst = worst.max(d / scale);
        }
    }
    worst
}

/// As [`phase_deviation`] for beam kernels (kinds: up, down).
fn beam_deviation(a: &[BeamKernels], b: &[BeamKernels]) -> f64 {
    let kinds: [fn(&BeamKernels) -> &Vec<f64>; 2] = [|k| &k.up, |k| &k.down];
    assert_eq!(a.len(), b.len());
    let mut worst = 0.0f64;
    for g in kinds {
        let scale = b.iter().map(|k| max_abs(g(k))).fold(0.0, f64::max);
        assert!(scale > 0.0);
        for (x, y) in a.iter().zip(b) {
            assert_eq!(g(x).len(), g(y).len());
            let d = g(x).iter().zip(g(y)).fold(0.0f64, |d, (p, q)| d.max((p - q).abs()));
            worst = worst.max(d / scale);
        }
    }
    worst
}

/// Both kernels of `p` against the quadrature for every polarization, with `m_max` terms
/// (above the phase's order too: those must be zero).
fn check(p: &GreekCoefficients, nq: usize, m_max: usize, what: &str) {
    let n = nodes(nq);
    let f = node_functions(&n, m_max.max(p.lmax()), m_max);
    for pol in [Polarization::Scalar, Polarization::Iqu, Polarization::Iquv] {
        let fast = phase_kernels(p, &f, &n, m_max, pol);
        let reference = quadrature::phase_kernels(p, &n, m_max, pol);
        let d = phase_deviation(&fast, &reference);
        println!("{what} {pol:?}: phase kernels {d:e}");
        assert!(d <= 1e-12, "{what} {pol:?}: phase kernels deviate by {d:e} of the largest element");
        // the U and V terms are not all zero (else the test would not test their signs)
        if pol != Polarization::Scalar {
            // U rows from I columns, user and quadrature rows
            let u: f64 = reference[1..]
                .iter()
                .flat_map(|t| {
                    let ns = t.ns;
                    [&t.pm_q, &t.pp_u].into_iter().flat_map(move |k| {
                        (0..k.rows).filter(move |i| i % ns == 2).map(move |i| k.at(i, 0).abs())
                    })
                })
                .sum();
            assert!(u > 1e-3, "{what} {pol:?}: {u}");
        }
        for mu0 in [1.0, 0.87, 0.5, 0.1, 0.0] {
            let fast = beam_kernels(p, &f, &n, mu0, m_max, pol);
            let reference = quadrature::beam_kernels(p, &n, mu0, m_max, pol);
            let d = beam_deviation(&fast, &reference);
            println!("{what} {pol:?} mu0 {mu0}: beam kernels {d:e}");
            assert!(d <= 1e-12, "{what} {pol:?} mu0 {mu0}: beam kernels deviate by {d:e}");
        }
    }
}

#[test]
fn addition_theorem_equals_quadrature_for_rayleigh() {
    // m_max above 2: the higher terms of Rayleigh scattering are zero in both
    check(&GreekCoefficients::rayleigh(0.0279).unwrap(), 6, 5, "rayleigh");
}

#[test]
fn addition_theorem_equals_quadrature_for_a_polarizing_particle() {
    check(&hg_like(0.7, 15), 8, 15, "hg-like");
    // fewer terms than the order: the kernels are those of the phase matrix, the quadrature
    // integrates them exactly all the same
    check(&hg_like(-0.4, 9), 5, 12, "hg-like, m_max > L");
}

#[test]
fn addition_theorem_equals_quadrature_for_mie_continental() {
    // the solver's truncation at N = 8 streams (2N terms) and N = 16
    check(&continental(16), 8, 15, "continental N = 8");
    check(&continental(32), 16, 31, "continental N = 16");
}

#[test]
fn kernels_are_zero_above_the_order_and_node_functions_may_be_longer() {
    // node functions longer than the phase (a solver's other components): same kernels
    let p = hg_like(0.5, 6);
    let n = nodes(4);
    let short = node_functions(&n, 6, 9);
    let long = node_functions(&n, 20, 9);
    let a = phase_kernels(&p, &short, &n, 9, Polarization::Iquv);
    let b = phase_kernels(&p, &long, &n, 9, Polarization::Iquv);
    assert!(phase_deviation(&a, &b) <= 1e-14);
    for t in &a[7..] {
        assert!(t.pp_q.data.iter().chain(&t.pm_u.data).all(|&v| v == 0.0));
    }
}
