//! Fourier components in relative azimuth of the phase matrix in meridian-plane bases.
//!
//! # Geometry and Stokes convention (the solver's frame)
//!
//! z up; a propagation direction is `k = (sin t cos phi, sin t sin phi, cos t)` with `mu = cos t`
//! (mu > 0 upward). The incident solar beam propagates in the half-plane phi = 0, i.e. toward
//! `(sin t0, 0, -mu0)`; `phi` of any other ray is its azimuth relative to the beam's, counted
//! from x toward y. Stokes vectors of a ray `k` refer to its meridian-plane basis
//! `x = e_t = (mu cos phi, mu sin phi, -sin t)`, `y = e_phi = (-sin phi, cos phi, 0) = k x e_t`:
//! Q > 0 along the meridian plane, U > 0 at +45 deg from `e_t` toward `e_phi` (the skypol
//! convention `y = k x x`, docs/CONVENTIONS.md, with `x` the local meridian).
//!
//! The phase matrix for light from `k'` into `k` is `Z = L(chi2) F(Theta) L(chi1)`
//! (Hovenier et al. 2004 eq. 2.139; Chandrasekhar 1950 ch. I): `F` in the scattering-plane basis
//! (`x_s = n x k`, `y_s = n`, `n = k' x k / |k' x k|`, see [`crate::phase`]), `L(chi)` the Stokes
//! rotation from a basis to the basis turned by `chi` from its x toward its y
//! (`Q' = Q cos 2chi + U sin 2chi`, `U' = -Q sin 2chi + U cos 2chi`), `chi1` the angle from
//! `e_t(k')` to `x_s(k')` and `chi2` the angle from `x_s(k)` to `e_t(k)`. All angles come from
//! dot products of 3-D unit vectors, so no sign convention is hidden in a closed form.
//!
//! # Fourier reduction
//!
//! For the beam in the plane phi = 0 the field is mirror-symmetric about that plane: I, Q are
//! even and U, V odd in phi (Hovenier et al. 2004 sec. 3.3). With
//! `I(mu, phi) = sum_m C_m(phi) v_m(mu)`, `C_m = diag(cos m phi, cos m phi, sin m phi, sin m phi)`,
//! the azimuth integral of the scattering term reduces to `int dmu' Z_m(mu, mu') v_m(mu')` with
//!
//! ```text
//! Z_m[i][j] = int_0^{2 pi} Z_ij(mu, mu', D) k_ij(m D) dD,
//! k = cos (i, j both in {I,Q} or both in {U,V}),  -sin (i in {I,Q}, j in {U,V}),  +sin (i in {U,V}, j in {I,Q})
//! ```
//!
//! (from `int cos m(p+D) cos mp dp = pi cos mD` etc.). A beam `F0 delta(mu' + mu0) delta(phi')`
//! has Fourier weights `F0 eps_m / (2 pi)` in this basis (`eps_0 = 1`, `eps_m = 2`).
//!
//! # How the solver computes them
//!
//! By the addition theorem of the generalized spherical functions (de Haan, Bosma & Hovenier
//! 1987, A&A 183:371, eqs. 66-72; stated in this frame in the solver's `kernels` module):
//! `Z_m(mu, mu') = 2 pi sum_{l=m}^{L} A^m_l(mu) S_l A^m_l(mu')`, a sum of products of Wigner
//! functions at the two cosines that are computed once per node set.
//!
//! The functions here are the reference it is tested against (tests only): `Z(D)` is a
//! trigonometric polynomial of degree L (the order of the Greek expansion; Hovenier et al.
//! 2004 sec. 5.2), so the trapezoidal rule with `M > L + m` points of the phase matrix rotated
//! into the meridian bases by dot products of 3-D vectors is exact.

#[cfg(test)]
use crate::gsf::wigner_d;
#[cfg(test)]
use crate::phase::GreekCoefficients;

/// Evaluates `[a1, a2, a3, a4, b1, b2]` from Greek coefficients without allocating per call.
#[cfg(test)]
pub(crate) struct PhaseEvaluator<'a> {
    c: &'a GreekCoefficients,
    d00: Vec<f64>,
    d22: Vec<f64>,
    d2m2: Vec<f64>,
    d02: Vec<f64>,
}

#[cfg(test)]
impl<'a> PhaseEvaluator<'a> {
    pub fn new(c: &'a GreekCoefficients) -> Self {
        let n = c.lmax() + 1;
        Self { c, d00: vec![0.0; n], d22: vec![0.0; n], d2m2: vec![0.0; n], d02: vec![0.0; n] }
    }

    pub fn eval(&mut self, x: f64) -> [f64; 6] {
        let l = self.c.lmax();
        wigner_d(0, 0, l, x, &mut self.d00);
        wigner_d(2, 2, l, x, &mut self.d22);
        wigner_d(2, -2, l, x, &mut self.d2m2);
        wigner_d(0, 2, l, x, &mut self.d02);
        let c = self.c;
        let (mut a1, mut a4, mut p, mut m, mut b1, mut b2) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for i in 0..=l {
            a1 += c.alpha1[i] * self.d00[i];
            a4 += c.alpha4[i] * self.d00[i];
            p += (c.alpha2[i] + c.alpha3[i]) * self.d22[i];
            m += (c.alpha2[i] - c.alpha3[i]) * self.d2m2[i];
            b1 += c.beta1[i] * self.d02[i];
            b2 += c.beta2[i] * self.d02[i];
        }
        [a1, 0.5 * (p + m), 0.5 * (p - m), a4, b1, b2]
    }
}

#[cfg(test)]
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

#[cfg(test)]
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[cfg(test)]
/// Direction, meridian basis vectors e_t and e_phi of a ray (mu, phi).
fn ray(mu: f64, cos_phi: f64, sin_phi: f64) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let s = (1.0 - mu * mu).max(0.0).sqrt();
    ([s * cos_phi, s * sin_phi, mu], [mu * cos_phi, mu * sin_phi, -s], [-sin_phi, cos_phi, 0.0])
}

#[cfg(test)]
/// The 4x4 phase matrix `Z(mu_out, mu_in, D)` in meridian bases (module docs), row-major.
pub(crate) fn phase_matrix_meridian(
    ev: &mut PhaseEvaluator<'_>,
    mu_out: f64,
    mu_in: f64,
    cos_d: f64,
    sin_d: f64,
) -> [[f64; 4]; 4] {
    let (k1, t1, p1) = ray(mu_in, 1.0, 0.0);
    let (k2, t2, p2) = ray(mu_out, cos_d, sin_d);
    let cos_theta = dot(k1, k2).clamp(-1.0, 1.0);
    let mut n = cross(k1, k2);
    let nn = dot(n, n).sqrt();
    if nn < 1e-12 {
        // forward or backward: any normal common to both rays (e_phi of the incident ray is one)
        n = p1;
    } else {
        n = [n[0] / nn, n[1] / nn, n[2] / nn];
    }
    let xs1 = cross(n, k1);
    let xs2 = cross(n, k2);
    // chi1: from e_t(k1) to x_s(k1); chi2: from x_s(k2) to e_t(k2)
    let (c1, s1) = (dot(xs1, t1), dot(xs1, p1));
    let (c2, s2) = (dot(t2, xs2), dot(t2, n));
    let _ = p2;
    let (cc1, ss1) = (c1 * c1 - s1 * s1, 2.0 * c1 * s1);
    let (cc2, ss2) = (c2 * c2 - s2 * s2, 2.0 * c2 * s2);
    let [a1, a2, a3, a4, b1, b2] = ev.eval(cos_theta);
    // F L(chi1): columns of L(chi1) = [[1,0,0,0],[0,cc1,ss1,0],[0,-ss1,cc1,0],[0,0,0,1]]
    let f = [[a1, b1, 0.0, 0.0], [b1, a2, 0.0, 0.0], [0.0, 0.0, a3, b2], [0.0, 0.0, -b2, a4]];
    let l1 = [[1.0, 0.0, 0.0, 0.0], [0.0, cc1, ss1, 0.0], [0.0, -ss1, cc1, 0.0], [0.0, 0.0, 0.0, 1.0]];
    let l2 = [[1.0, 0.0, 0.0, 0.0], [0.0, cc2, ss2, 0.0], [0.0, -ss2, cc2, 0.0], [0.0, 0.0, 0.0, 1.0]];
    let mul = |a: &[[f64; 4]; 4], b: &[[f64; 4]; 4]| {
        let mut o = [[0.0; 4]; 4];
        for i in 0..4 {
            for j in 0..4 {
                o[i][j] = (0..4).map(|k| a[i][k] * b[k][j]).sum();
            }
        }
        o
    };
    mul(&l2, &mul(&f, &l1))
}

#[cfg(test)]
/// Fourier components `Z_m(mu_out, mu_in)` for m = 0..=m_max (module docs), each 4x4,
/// by the trapezoidal rule with `n_az` points (exact for n_az > L + m_max).
pub(crate) fn fourier_components(
    ev: &mut PhaseEvaluator<'_>,
    mu_out: f64,
    mu_in: f64,
    m_max: usize,
    n_az: usize,
    out: &mut [[[f64; 4]; 4]],
) {
    for o in out.iter_mut().take(m_max + 1) {
        *o = [[0.0; 4]; 4];
    }
    let h = 2.0 * std::f64::consts::PI / n_az as f64;
    for k in 0..n_az {
        let d = h * k as f64;
        let z = phase_matrix_meridian(ev, mu_out, mu_in, d.cos(), d.sin());
        for (m, o) in out.iter_mut().enumerate().take(m_max + 1) {
            let (cm, sm) = ((m as f64 * d).cos() * h, (m as f64 * d).sin() * h);
            for i in 0..4 {
                for j in 0..4 {
                    let w = match (i < 2, j < 2) {
                        (true, true) | (false, false) => cm,
                        (true, false) => -sm,
                        (false, true) => sm,
                    };
                    o[i][j] += z[i][j] * w;
                }
            }
        }
    }
}

#[cfg(test)]
/// Number of azimuth points that integrates `Z(D) cos(mD)` exactly for m <= m_max.
pub(crate) fn azimuth_points(lmax: usize, m_max: usize) -> usize {
    (lmax + m_max + 2).max(8)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quadrature::gauss_legendre;

    #[test]
    fn meridian_matrix_is_rayleigh_at_90_deg_in_the_principal_plane() {
        // Beam straight down (mu_in = -1), view ray horizontal along +x (D = 0): scattering angle
        // 90 deg; scattering plane = x-z plane = the meridian plane of the outgoing ray, so
        // Z = F with no rotation: Z11 = 3/4, Z21 = -3/4 (rho = 0), U untouched.
        let g = GreekCoefficients::rayleigh(0.0).unwrap();
        let mut ev = PhaseEvaluator::new(&g);
        let z = phase_matrix_meridian(&mut ev, 0.0, -0.999_999_999_999, 1.0, 0.0);
        assert!((z[0][0] - 0.75).abs() < 1e-9 && (z[1][0] + 0.75).abs() < 1e-9);
        assert!(z[2][0].abs() < 1e-9);
        // Outgoing horizontal ray along +y (D = 90 deg): the meridian plane of the outgoing ray
        // (y-z) contains the incident (vertical) ray, so again no U; Q still -3/4.
        let z = phase_matrix_meridian(&mut ev, 0.0, -0.999_999_999_999, 0.0, 1.0);
        // (the incident ray is tilted by 1.4e-6 rad, which leaves a U of that order)
        assert!((z[1][0] + 0.75).abs() < 1e-9 && z[2][0].abs() < 1e-5);
    }

    #[test]
    fn normalisation_symmetry_and_termination() {
        let g = GreekCoefficients::rayleigh(0.0279).unwrap();
        let mut ev = PhaseEvaluator::new(&g);
        let m_max = 5;
        let n_az = 64;
        let mut zs = vec![[[0.0; 4]; 4]; m_max + 1];
        let mut zm = vec![[[0.0; 4]; 4]; m_max + 1];
        let (x, w) = gauss_legendre(12);
        for &mu in &[0.1, 0.5, 0.93, -0.4] {
            // (1/4pi) int dmu' Z_0[I][I] = 1 (phase function normalised over the sphere)
            let mut s = 0.0;
            for (xi, wi) in x.iter().zip(&w) {
                fourier_components(&mut ev, mu, *xi, m_max, n_az, &mut zs);
                s += wi * zs[0][0][0];
                // Rayleigh: no Fourier terms above m = 2
                for m in 3..=m_max {
                    assert!(zs[m].iter().flatten().all(|v| v.abs() < 1e-12));
                }
            }
            assert!((s / (4.0 * std::f64::consts::PI) - 1.0).abs() < 1e-13);
            // mirror in the horizontal plane: Z_m(-mu, -mu') = Delta Z_m(mu, mu') Delta
            for &mu2 in &[0.3, -0.8] {
                fourier_components(&mut ev, mu, mu2, m_max, n_az, &mut zs);
                fourier_components(&mut ev, -mu, -mu2, m_max, n_az, &mut zm);
                let dl = [1.0, 1.0, -1.0, -1.0];
                for m in 0..=m_max {
                    for i in 0..4 {
                        for j in 0..4 {
                            assert!((zm[m][i][j] - dl[i] * dl[j] * zs[m][i][j]).abs() < 1e-12);
                        }
                    }
                }
            }
        }
        // the minimal azimuth rule gives the same components as a fine one
        let na = azimuth_points(g.lmax(), 2);
        let mut coarse = vec![[[0.0; 4]; 4]; 3];
        fourier_components(&mut ev, 0.37, -0.61, 2, na, &mut coarse);
        fourier_components(&mut ev, 0.37, -0.61, 2, 200, &mut zs[..3]);
        for m in 0..3 {
            for i in 0..4 {
                for j in 0..4 {
                    assert!((coarse[m][i][j] - zs[m][i][j]).abs() < 1e-13);
                }
            }
        }
    }
}
