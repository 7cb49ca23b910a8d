//! The least-squares angle of polarization (paper eq. 4-10) and its analytic Jacobian with respect
//! to the installation angles and voltages (paper appendix, eq. A.1-A.12, re-derived here).
//!
//! ## Model (paper eq. 2, 4-5; PHYSICS.md sec. 4)
//!
//! Unit `i` has polarizers at `alpha_i1`, `alpha_i2` (body frame, radians) and outputs
//! `V_i = 0.5 log10[(1 + d cos(2 phi - 2 alpha_i1)) / (1 + d cos(2 phi - 2 alpha_i2))]`.
//! With `R_i = 10^(2 V_i)`: `a_i1 r_1 + a_i2 r_2 = y_i`, where
//! `a_i1 = R_i cos 2alpha_i2 - cos 2alpha_i1`, `a_i2 = R_i sin 2alpha_i2 - sin 2alpha_i1`,
//! `y_i = 1 - R_i`, `r = (d cos 2phi, d sin 2phi)`. Least squares: `r = (A^T A)^-1 A^T Y` (eq. 8),
//! `phi = atan2(r_2, r_1) / 2` in `(-pi/2, pi/2]` (eq. 9), `d = |r|` (eq. 10).
//!
//! ## Jacobian chain (appendix, re-derived; the printed equations are garbled)
//!
//! * A.3: `D = A^T A = [[D1, D2], [D2, D3]]`, `B = A^T Y = (B1, B2)`:
//!   `D1 = sum a_i1^2`, `D2 = sum a_i1 a_i2`, `D3 = sum a_i2^2`, `B1 = sum a_i1 y_i`, `B2 = sum a_i2 y_i`.
//! * A.4: `T = (T1, T2, T3) = (D3 B1 - D2 B2, D1 B2 - D2 B1, D1 D3 - D2^2)`, `r = (T1, T2) / T3`.
//! * A.5: `d phi / d r = (-r2, r1) / (2 |r|^2)`.
//! * A.6: `d r / d T = (1/T3) [[1, 0, -T1/T3], [0, 1, -T2/T3]]`.
//! * A.7: with `G = (D1, D2, D3, B1, B2)`:
//!   `d T / d G = [[0, -B2, B1, D3, -D2], [B2, -B1, 0, -D2, D1], [D3, -2 D2, D1, 0, 0]]`.
//! * A.8-A.9: `L = (A(:,1), A(:,2), Y)`; `dD1/da_i1 = 2 a_i1`, `dD2/da_i1 = a_i2`, `dD2/da_i2 = a_i1`,
//!   `dD3/da_i2 = 2 a_i2`, `dB1/da_i1 = y_i`, `dB1/dy_i = a_i1`, `dB2/da_i2 = y_i`, `dB2/dy_i = a_i2`.
//! * A.10-A.11: `x = (alpha_11, alpha_12, ..., alpha_N2, V_1, ..., V_N)`;
//!   `da_i1/dalpha_i1 = 2 sin 2alpha_i1`, `da_i1/dalpha_i2 = -2 R_i sin 2alpha_i2`,
//!   `da_i2/dalpha_i1 = -2 cos 2alpha_i1`, `da_i2/dalpha_i2 = 2 R_i cos 2alpha_i2`,
//!   `da_i1/dV_i = 2 ln10 R_i cos 2alpha_i2`, `da_i2/dV_i = 2 ln10 R_i sin 2alpha_i2`,
//!   `dy_i/dV_i = -2 ln10 R_i`.
//! * A.12: `J(x) = J_phi(r) J_r(T) J_T(G) J_G(L) J_L(x)`. The product of the three small factors
//!   is a 1x5 row `g`, formed once; the last two factors are block-sparse (unit `i` only touches
//!   row `i` of `A` and `Y`), so the whole chain costs O(N) per measurement.

use std::f64::consts::LN_10;

/// Result of the LS angle computation for one measurement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LsAngle {
    /// Angle of polarization, radians in `(-pi/2, pi/2]` (eq. 9).
    pub phi_rad: f64,
    /// Degree of polarization `|r|` (eq. 10).
    pub d: f64,
    /// `T3 = det(A^T A)`; zero means the system is singular.
    pub det: f64,
}

/// `cos 2alpha`, `sin 2alpha` of a unit's two polarizers: constant over the measurements of one
/// parameter set, so computed once per iteration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnitTrig {
    /// `cos 2 alpha_i1`.
    pub c1: f64,
    /// `sin 2 alpha_i1`.
    pub s1: f64,
    /// `cos 2 alpha_i2`.
    pub c2: f64,
    /// `sin 2 alpha_i2`.
    pub s2: f64,
}

/// [`UnitTrig`] of every unit.
pub fn unit_trig(alphas_rad: &[[f64; 2]]) -> Vec<UnitTrig> {
    alphas_rad
        .iter()
        .map(|a| {
            let (s1, c1) = (2.0 * a[0]).sin_cos();
            let (s2, c2) = (2.0 * a[1]).sin_cos();
            UnitTrig { c1, s1, c2, s2 }
        })
        .collect()
}

/// Rows of eq. 5 for one unit: `(a_i1, a_i2, y_i)` from `R_i = 10^(2 V_i)`.
#[inline]
fn unit_row(t: &UnitTrig, r: f64) -> (f64, f64, f64) {
    (r * t.c2 - t.c1, r * t.s2 - t.s1, 1.0 - r)
}

/// `R_i = 10^(2 V_i)`.
#[inline]
fn ratio(v: f64) -> f64 {
    (2.0 * LN_10 * v).exp()
}

/// LS angle (eq. 8-10) from installation angles (radians) and bias-corrected voltages (volts).
/// `alphas_rad` and `voltages_v` must have the same length (at least 2 units).
pub fn ls_angle(alphas_rad: &[[f64; 2]], voltages_v: &[f64]) -> LsAngle {
    let mut g = [0.0; 5];
    for (al, &v) in alphas_rad.iter().zip(voltages_v) {
        let (s1, c1) = (2.0 * al[0]).sin_cos();
        let (s2, c2) = (2.0 * al[1]).sin_cos();
        let (a1, a2, y) = unit_row(&UnitTrig { c1, s1, c2, s2 }, ratio(v));
        g[0] += a1 * a1;
        g[1] += a1 * a2;
        g[2] += a2 * a2;
        g[3] += a1 * y;
        g[4] += a2 * y;
    }
    let [d1, d2, d3, b1, b2] = g;
    let t1 = d3 * b1 - d2 * b2;
    let t2 = d1 * b2 - d2 * b1;
    let t3 = d1 * d3 - d2 * d2;
    let (r1, r2) = (t1 / t3, t2 / t3);
    LsAngle { phi_rad: 0.5 * r2.atan2(r1), d: r1.hypot(r2), det: t3 }
}

/// LS angle and its gradient `d phi / d x` (eq. A.12), written into `grad_alpha` (length N, the
/// derivatives with respect to `alpha_i1`, `alpha_i2`) and `grad_v` (length N, `d phi / d V_i`).
pub fn ls_angle_with_jacobian(
    alphas_rad: &[[f64; 2]],
    voltages_v: &[f64],
    grad_alpha: &mut [[f64; 2]],
    grad_v: &mut [f64],
) -> LsAngle {
    ls_angle_with_jacobian_trig(&unit_trig(alphas_rad), voltages_v, grad_alpha, grad_v)
}

/// [`ls_angle_with_jacobian`] with the unit trigonometry precomputed ([`unit_trig`]).
pub fn ls_angle_with_jacobian_trig(
    trig: &[UnitTrig],
    voltages_v: &[f64],
    grad_alpha: &mut [[f64; 2]],
    grad_v: &mut [f64],
) -> LsAngle {
    let n = trig.len();
    debug_assert!(voltages_v.len() == n && grad_alpha.len() == n && grad_v.len() == n);
    // A.3, keeping R_i in grad_v until the second pass overwrites it
    let mut g = [0.0; 5];
    for i in 0..n {
        let r = ratio(voltages_v[i]);
        grad_v[i] = r;
        let (a1, a2, y) = unit_row(&trig[i], r);
        g[0] += a1 * a1;
        g[1] += a1 * a2;
        g[2] += a2 * a2;
        g[3] += a1 * y;
        g[4] += a2 * y;
    }
    let [d1, d2, d3, b1, b2] = g;
    // A.4
    let t1 = d3 * b1 - d2 * b2;
    let t2 = d1 * b2 - d2 * b1;
    let t3 = d1 * d3 - d2 * d2;
    let (r1, r2) = (t1 / t3, t2 / t3);
    let rr = r1 * r1 + r2 * r2;
    // A.5: 1x2
    let jphi_r = [-r2 / (2.0 * rr), r1 / (2.0 * rr)];
    // A.6: 2x3 -> 1x3 product
    let jphi_t = [jphi_r[0] / t3, jphi_r[1] / t3, -(jphi_r[0] * t1 + jphi_r[1] * t2) / (t3 * t3)];
    // A.7: 3x5 -> 1x5 product g
    let jt_g = [[0.0, -b2, b1, d3, -d2], [b2, -b1, 0.0, -d2, d1], [d3, -2.0 * d2, d1, 0.0, 0.0]];
    let mut gr = [0.0; 5];
    for (c, gc) in gr.iter_mut().enumerate() {
        *gc = jphi_t[0] * jt_g[0][c] + jphi_t[1] * jt_g[1][c] + jphi_t[2] * jt_g[2][c];
    }
    for i in 0..n {
        let t = &trig[i];
        let r = grad_v[i];
        let (a1, a2, y) = unit_row(t, r);
        // A.9: d phi / d (a_i1, a_i2, y_i)
        let dphi_a1 = gr[0] * 2.0 * a1 + gr[1] * a2 + gr[3] * y;
        let dphi_a2 = gr[1] * a1 + gr[2] * 2.0 * a2 + gr[4] * y;
        let dphi_y = gr[3] * a1 + gr[4] * a2;
        // A.10-A.11: d (a_i1, a_i2, y_i) / d (alpha_i1, alpha_i2, V_i)
        grad_alpha[i][0] = dphi_a1 * 2.0 * t.s1 + dphi_a2 * (-2.0 * t.c1);
        grad_alpha[i][1] = dphi_a1 * (-2.0 * r * t.s2) + dphi_a2 * (2.0 * r * t.c2);
        let k = 2.0 * LN_10 * r;
        grad_v[i] = dphi_a1 * k * t.c2 + dphi_a2 * k * t.s2 - dphi_y * k;
    }
    LsAngle { phi_rad: 0.5 * r2.atan2(r1), d: rr.sqrt(), det: t3 }
}

/// [`ideal_voltage`] from `cos 2phi`, `sin 2phi` and the unit's [`UnitTrig`]
/// (`cos(2phi - 2alpha) = cos 2phi cos 2alpha + sin 2phi sin 2alpha`).
#[inline]
pub fn ideal_voltage_trig(c2phi: f64, s2phi: f64, d: f64, t: &UnitTrig) -> f64 {
    let num = 1.0 + d * (c2phi * t.c1 + s2phi * t.s1);
    let den = 1.0 + d * (c2phi * t.c2 + s2phi * t.s2);
    0.5 * (num / den).log10()
}

/// The ideal unit voltage of eq. 2 (volts), used for the voltage indicator (eq. 32) and in tests.
pub fn ideal_voltage(phi_rad: f64, d: f64, alpha1_rad: f64, alpha2_rad: f64) -> f64 {
    0.5 * ((1.0 + d * (2.0 * (phi_rad - alpha1_rad)).cos())
        / (1.0 + d * (2.0 * (phi_rad - alpha2_rad)).cos()))
    .log10()
}

/// Wraps an angle of polarization difference into `(-pi/2, pi/2]` (axes are modulo pi).
pub fn wrap_axis_rad(x: f64) -> f64 {
    use std::f64::consts::PI;
    let mut y = x.rem_euclid(PI);
    if y > 0.5 * PI {
        y -= PI;
    }
    y
}

/// The paper's nominal installation angles (eq. 3): `alpha_ij = (i-1) pi/3 + (j-1) pi/2`.
pub fn paper_nominal_rad() -> Vec<[f64; 2]> {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_3};
    (0..3).map(|i| [i as f64 * FRAC_PI_3, i as f64 * FRAC_PI_3 + FRAC_PI_2]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn recovers_phi_and_d_from_ideal_voltages() {
        let units = paper_nominal_rad();
        for k in 0..37 {
            let phi = -1.5 + k as f64 * 0.08;
            let v: Vec<f64> = units.iter().map(|a| ideal_voltage(phi, 0.6, a[0], a[1])).collect();
            let s = ls_angle(&units, &v);
            assert!(wrap_axis_rad(s.phi_rad - phi).abs() < 1e-12, "phi {phi}: {}", s.phi_rad);
            assert!((s.d - 0.6).abs() < 1e-12);
        }
    }

    /// Analytic chain (A.1-A.12) against central differences of `ls_angle`, at random points with
    /// random installation errors, biases, phi and d; max-norm relative error <= 1e-7.
    #[test]
    fn analytic_jacobian_matches_central_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..200 {
            let nu = rng.random_range(3..6usize);
            let alphas: Vec<[f64; 2]> = (0..nu)
                .map(|i| {
                    let a = i as f64 * std::f64::consts::PI / nu as f64 + rng.random_range(-0.2..0.2);
                    [a, a + std::f64::consts::FRAC_PI_2 + rng.random_range(-0.2..0.2)]
                })
                .collect();
            let phi = rng.random_range(-1.5..1.5);
            let d = rng.random_range(0.2..0.95);
            let v: Vec<f64> = alphas
                .iter()
                .map(|a| ideal_voltage(phi, d, a[0], a[1]) + rng.random_range(-0.02..0.02))
                .collect();
            let mut ga = vec![[0.0; 2]; nu];
            let mut gv = vec![0.0; nu];
            let s = ls_angle_with_jacobian(&alphas, &v, &mut ga, &mut gv);
            assert_eq!(s.phi_rad, ls_angle(&alphas, &v).phi_rad);
            let h = 1e-5;
            let f = |al: &[[f64; 2]], vv: &[f64]| ls_angle(al, vv).phi_rad;
            let mut analytic = Vec::new();
            let mut numeric = Vec::new();
            for i in 0..nu {
                for j in 0..2 {
                    let (mut p, mut m) = (alphas.clone(), alphas.clone());
                    p[i][j] += h;
                    m[i][j] -= h;
                    numeric.push(wrap_axis_rad(f(&p, &v) - f(&m, &v)) / (2.0 * h));
                    analytic.push(ga[i][j]);
                }
                let (mut p, mut m) = (v.clone(), v.clone());
                p[i] += h;
                m[i] -= h;
                numeric.push(wrap_axis_rad(f(&alphas, &p) - f(&alphas, &m)) / (2.0 * h));
                analytic.push(gv[i]);
            }
            let scale = analytic.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            for (a, n) in analytic.iter().zip(&numeric) {
                assert!((a - n).abs() <= 1e-7 * scale, "analytic {a} numeric {n} scale {scale}");
            }
        }
    }

    #[test]
    fn trig_voltage_matches_direct_formula() {
        let al = [[0.1, 1.7], [1.1, 2.5]];
        let t = unit_trig(&al);
        for k in 0..20 {
            let phi = k as f64 * 0.17 - 1.3;
            let (s2, c2) = (2.0 * phi).sin_cos();
            for (a, ti) in al.iter().zip(&t) {
                let want = ideal_voltage(phi, 0.6, a[0], a[1]);
                assert!((ideal_voltage_trig(c2, s2, 0.6, ti) - want).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn wrap_axis_range() {
        use std::f64::consts::PI;
        assert!((wrap_axis_rad(PI) - 0.0).abs() < 1e-15);
        assert!((wrap_axis_rad(0.6 * PI) + 0.4 * PI).abs() < 1e-12);
        assert!((wrap_axis_rad(-0.6 * PI) - 0.4 * PI).abs() < 1e-12);
        assert!((wrap_axis_rad(0.5 * PI) - 0.5 * PI).abs() < 1e-12);
    }
}
