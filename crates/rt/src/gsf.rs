//! Generalized spherical functions as real Wigner d-functions.
//!
//! Convention: `d^l_{mn}(theta)` is the Wigner d-function of Edmonds / Varshalovich
//! (Mishchenko, Travis & Lacis 2002, "Scattering, Absorption, and Emission of Light by Small
//! Particles", App. B, eqs. B.1-B.24). The complex generalized spherical functions of
//! Gelfand / Hovenier et al. 2004 are `P^l_{mn}(x) = i^{-(m-n)} d^l_{mn}(theta)`; every expansion in
//! this crate is written with the real `d` directly, as in Mishchenko et al. 2002 eqs. 4.75-4.80.
//!
//! Algorithm: the upward three-term recurrence in `l` (Mishchenko et al. 2002 eq. B.22), started at
//! `l = s_min = max(|m|, |n|)` from the closed form eq. B.24 (with `d^{s_min - 1}_{mn} = 0`):
//!
//! ```text
//! d^{s+1}_{mn} = [ (2s+1) (s(s+1) x - m n) d^s_{mn}
//!                  - (s+1) sqrt(s^2-m^2) sqrt(s^2-n^2) d^{s-1}_{mn} ]
//!                / ( s sqrt((s+1)^2-m^2) sqrt((s+1)^2-n^2) )
//! d^{s_min}_{mn} = xi_{mn} sqrt( (2 s_min)! / (|m-n|)! / (|m+n|)! )
//!                  ((1-x)/2)^{|m-n|/2} ((1+x)/2)^{|m+n|/2}
//! ```
//!
//! with `xi_{mn} = 1` for `n >= m` and `(-1)^{m-n}` for `n < m`. The recurrence is the stable
//! direction for these functions (it is the one used by Mishchenko's T-matrix and Mie codes). The
//! start value is computed in logarithms so that large `s_min` does not overflow the binomial.
//! For `m = n = 0` the recurrence at `s = 0` is degenerate; there it is the Legendre recurrence,
//! started from `d^0_{00} = 1`.

/// Fills `out[l] = d^l_{mn}(theta)` for `l = 0..=lmax`, with `x = cos theta` in `[-1, 1]`
/// (values outside are clamped). Entries with `l < max(|m|, |n|)` are zero.
///
/// # Panics
/// If `out.len() < lmax + 1`.
pub fn wigner_d(m: i32, n: i32, lmax: usize, x: f64, out: &mut [f64]) {
    assert!(out.len() > lmax, "wigner_d: out has {} entries, needs lmax + 1 = {}", out.len(), lmax + 1);
    let x = x.clamp(-1.0, 1.0);
    let out = &mut out[..=lmax];
    out.fill(0.0);
    let smin = m.unsigned_abs().max(n.unsigned_abs()) as usize;
    if smin > lmax {
        return;
    }
    out[smin] = start_value(m, n, x);
    if smin == 0 {
        // m = n = 0: Legendre polynomials, P_{l+1} = ((2l+1) x P_l - l P_{l-1}) / (l+1).
        if lmax >= 1 {
            out[1] = x;
        }
        for l in 1..lmax {
            let lf = l as f64;
            out[l + 1] = ((2.0 * lf + 1.0) * x * out[l] - lf * out[l - 1]) / (lf + 1.0);
        }
        return;
    }
    let (mf, nf) = (f64::from(m), f64::from(n));
    let mut prev = 0.0;
    for s in smin..lmax {
        let sf = s as f64;
        let s1 = sf + 1.0;
        let a = (2.0 * sf + 1.0) * (sf * s1 * x - mf * nf);
        let b = s1 * (sf * sf - mf * mf).max(0.0).sqrt() * (sf * sf - nf * nf).max(0.0).sqrt();
        let c = sf * (s1 * s1 - mf * mf).sqrt() * (s1 * s1 - nf * nf).sqrt();
        let next = (a * out[s] - b * prev) / c;
        prev = out[s];
        out[s + 1] = next;
    }
}

/// `d^{s_min}_{mn}(theta)`, Mishchenko et al. 2002 eq. B.24, in logarithms.
pub(crate) fn start_value(m: i32, n: i32, x: f64) -> f64 {
    let smin = m.unsigned_abs().max(n.unsigned_abs());
    let p = (m - n).unsigned_abs(); // exponent of sin(theta/2)
    let q = (m + n).unsigned_abs(); // exponent of cos(theta/2); p + q = 2 smin
    let sin_half = ((1.0 - x) * 0.5).max(0.0).sqrt();
    let cos_half = ((1.0 + x) * 0.5).max(0.0).sqrt();
    if (p > 0 && sin_half == 0.0) || (q > 0 && cos_half == 0.0) {
        return 0.0;
    }
    // ln C(2 smin, p) = sum_{i=1}^{p} ln((2 smin - p + i) / i)
    let ln_binom: f64 = (1..=p).map(|i| (f64::from(2 * smin - p + i) / f64::from(i)).ln()).sum();
    let mut ln_v = 0.5 * ln_binom;
    if p > 0 {
        ln_v += f64::from(p) * sin_half.ln();
    }
    if q > 0 {
        ln_v += f64::from(q) * cos_half.ln();
    }
    let xi = if n >= m || (m - n) % 2 == 0 { 1.0 } else { -1.0 };
    xi * ln_v.exp()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quadrature::gauss_legendre;

    fn d(m: i32, n: i32, l: usize, x: f64) -> f64 {
        let mut out = vec![0.0; l + 1];
        wigner_d(m, n, l, x, &mut out);
        out[l]
    }

    #[test]
    fn closed_forms_l_le_2() {
        for i in 0..=40 {
            let x = -1.0 + 2.0 * f64::from(i) / 40.0;
            let s2 = 1.0 - x * x;
            assert!((d(0, 0, 0, x) - 1.0).abs() < 1e-15);
            assert!((d(0, 0, 1, x) - x).abs() < 1e-15);
            assert!((d(0, 0, 2, x) - 0.5 * (3.0 * x * x - 1.0)).abs() < 1e-14);
            assert!((d(0, 2, 2, x) - (3.0f64 / 8.0).sqrt() * s2).abs() < 1e-14);
            assert!((d(2, 0, 2, x) - (3.0f64 / 8.0).sqrt() * s2).abs() < 1e-14);
            assert!((d(2, 2, 2, x) - (1.0 + x).powi(2) / 4.0).abs() < 1e-14);
            assert!((d(2, -2, 2, x) - (1.0 - x).powi(2) / 4.0).abs() < 1e-14);
            // Edmonds table: d^1_{10} = -sin/sqrt2, d^1_{11} = (1+x)/2, d^1_{1,-1} = (1-x)/2
            assert!((d(1, 0, 1, x) + (s2 / 2.0).sqrt()).abs() < 1e-14);
            assert!((d(0, 1, 1, x) - (s2 / 2.0).sqrt()).abs() < 1e-14);
            assert!((d(1, 1, 1, x) - (1.0 + x) / 2.0).abs() < 1e-14);
            assert!((d(1, -1, 1, x) - (1.0 - x) / 2.0).abs() < 1e-14);
        }
    }

    #[test]
    fn below_smin_is_zero_and_l3_closed_form() {
        let mut out = vec![9.0; 6];
        wigner_d(2, 0, 5, 0.3, &mut out);
        assert_eq!(out[0], 0.0);
        assert_eq!(out[1], 0.0);
        // d^3_{20} = sqrt(15/8) cos sin^2 (Edmonds / Varshalovich table 4.7)
        let x: f64 = 0.3;
        assert!((out[3] - (15.0f64 / 8.0).sqrt() * x * (1.0 - x * x)).abs() < 1e-14);
        // Legendre P_5
        let p5 = (63.0 * x.powi(5) - 70.0 * x.powi(3) + 15.0 * x) / 8.0;
        assert!((d(0, 0, 5, x) - p5).abs() < 1e-14);
    }

    #[test]
    fn orthogonality_by_gauss_legendre() {
        let lmax = 60;
        let (xs, ws) = gauss_legendre(80);
        for &(m, n) in &[(0, 0), (0, 2), (2, 2), (2, -2), (1, 0), (3, 2), (5, -2), (7, 0)] {
            let tab: Vec<Vec<f64>> = xs
                .iter()
                .map(|&x| {
                    let mut o = vec![0.0; lmax + 1];
                    wigner_d(m, n, lmax, x, &mut o);
                    o
                })
                .collect();
            let smin = m.unsigned_abs().max(n.unsigned_abs()) as usize;
            for l in smin..=lmax {
                for k in smin..=lmax {
                    let s: f64 = (0..xs.len()).map(|i| ws[i] * tab[i][l] * tab[i][k]).sum();
                    let want = if l == k { 2.0 / (2.0 * l as f64 + 1.0) } else { 0.0 };
                    assert!((s - want).abs() < 1e-12, "m={m} n={n} l={l} k={k}: {s} vs {want}");
                }
            }
        }
    }

    #[test]
    fn symmetry_relations() {
        // d^l_{mn}(-x) = (-1)^{l+m} d^l_{m,-n}(x); d^l_{nm} = (-1)^{m-n} d^l_{mn}
        let lmax = 40;
        for &x in &[-0.93, -0.2, 0.0, 0.41, 0.999] {
            for &(m, n) in &[(0, 2), (2, 2), (3, 1), (4, -2)] {
                let mut a = vec![0.0; lmax + 1];
                let mut b = vec![0.0; lmax + 1];
                let mut c = vec![0.0; lmax + 1];
                wigner_d(m, n, lmax, -x, &mut a);
                wigner_d(m, -n, lmax, x, &mut b);
                wigner_d(n, m, lmax, x, &mut c);
                let mut dmn = vec![0.0; lmax + 1];
                wigner_d(m, n, lmax, x, &mut dmn);
                for l in 0..=lmax {
                    let s1 = if (l as i32 + m) % 2 == 0 { 1.0 } else { -1.0 };
                    assert!((a[l] - s1 * b[l]).abs() < 1e-12);
                    let s2 = if (m - n).rem_euclid(2) == 0 { 1.0 } else { -1.0 };
                    assert!((c[l] - s2 * dmn[l]).abs() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn large_order_stays_bounded() {
        // |d^l_{mn}| <= 1 for all l (unitarity); a high order start must not overflow.
        let lmax = 3000;
        let mut o = vec![0.0; lmax + 1];
        for &x in &[-0.9999, -0.5, 0.0, 0.7, 0.99999] {
            for &(m, n) in &[(0, 0), (0, 2), (2, 2), (2, -2), (400, 2)] {
                wigner_d(m, n, lmax, x, &mut o);
                assert!(o.iter().all(|v| v.is_finite() && v.abs() <= 1.0 + 1e-10));
            }
        }
    }
}
