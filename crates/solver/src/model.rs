//! The paper's ideal POL-OP measurement model (Xian et al. 2014, eq. 1-3) and its error model
//! (eq. 11-14).
//!
//! Conventions (docs/CONVENTIONS.md): angles in radians, body frame, measured from body x (the
//! transmission axis of polarizer p11) toward body y, modulo pi. Voltages in volts.
//!
//! Error model (paper eq. 12 and 17, "measured = true + error"):
//! * `V_meas_i = V_true_i + b_i + n_i` (bias `b_i`, white noise `n_i`);
//! * `alpha_nominal_ij = alpha_true_ij + eps_ij`, with `eps_11 = 0` by definition of the reference.
//!
//! The solvers take the *bias-corrected* voltages `V_meas_i - b_i` (the caller subtracts the
//! known or calibrated biases) and the installation angles it believes in (nominal or calibrated).

use std::f64::consts::{FRAC_PI_2, LN_10, PI};

/// One POL-OP unit: two crossed polarizers feeding a log-ratio amplifier. `alpha1_rad` is the
/// installation angle of the polarizer on the numerator input of the LOG104, `alpha2_rad` that of
/// the denominator input (paper eq. 2), both in the body frame, radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PolOpUnit {
    /// Installation angle alpha_i1 (numerator polarizer), radians.
    pub alpha1_rad: f64,
    /// Installation angle alpha_i2 (denominator polarizer), radians.
    pub alpha2_rad: f64,
}

impl PolOpUnit {
    /// A unit from its two installation angles in degrees.
    pub fn from_deg(alpha1_deg: f64, alpha2_deg: f64) -> Self {
        Self { alpha1_rad: alpha1_deg.to_radians(), alpha2_rad: alpha2_deg.to_radians() }
    }

    /// A crossed unit: `alpha2 = alpha1 + 90 deg`.
    pub fn crossed(alpha1_rad: f64) -> Self {
        Self { alpha1_rad, alpha2_rad: alpha1_rad + FRAC_PI_2 }
    }
}

/// The ideal arrangement of the paper, eq. (3): `alpha_i1 = (i - 1) 60 deg`,
/// `alpha_i2 = alpha_i1 + 90 deg`, i = 1, 2, 3 (so 0/90, 60/150, 120/210 deg; Table 3 "initial").
pub fn paper_units() -> Vec<PolOpUnit> {
    (0..3).map(|i| PolOpUnit::crossed(i as f64 * PI / 3.0)).collect()
}

/// `n` crossed units evenly spread over 180 deg (`alpha_i1 = (i - 1) 180 deg / n`); for n = 3 this
/// is [`paper_units`].
pub fn evenly_spaced_units(n: usize) -> Vec<PolOpUnit> {
    (0..n).map(|i| PolOpUnit::crossed(i as f64 * PI / n as f64)).collect()
}

/// Ideal output of one POL-OP unit, paper eq. (2), volts:
/// `V = 0.5 log10((1 + d cos(2 phi - 2 alpha_1)) / (1 + d cos(2 phi - 2 alpha_2)))`.
///
/// `phi_rad` is the angle of polarization (body frame), `d` the degree of polarization in [0, 1].
/// The factor 0.5 is the LOG104's 0.5 V/decade; the common factor K I of eq. (1) cancels.
pub fn model_voltage(phi_rad: f64, d: f64, unit: &PolOpUnit) -> f64 {
    let num = 1.0 + d * (2.0 * phi_rad - 2.0 * unit.alpha1_rad).cos();
    let den = 1.0 + d * (2.0 * phi_rad - 2.0 * unit.alpha2_rad).cos();
    0.5 * (num / den).log10()
}

/// Ideal outputs of all units (eq. 2), volts.
pub fn model_voltages(phi_rad: f64, d: f64, units: &[PolOpUnit]) -> Vec<f64> {
    units.iter().map(|u| model_voltage(phi_rad, d, u)).collect()
}

/// Derivative of [`model_voltage`] with respect to `phi_rad`, volts per radian. Zero at the
/// extremes of the unit's output (there the unit carries no information about phi).
pub fn model_voltage_dphi(phi_rad: f64, d: f64, unit: &PolOpUnit) -> f64 {
    let x1 = 2.0 * phi_rad - 2.0 * unit.alpha1_rad;
    let x2 = 2.0 * phi_rad - 2.0 * unit.alpha2_rad;
    // d/dphi of 0.5 (ln(1 + d cos x1) - ln(1 + d cos x2)) / ln 10.
    (-d * x1.sin() / (1.0 + d * x1.cos()) + d * x2.sin() / (1.0 + d * x2.cos())) / LN_10
}

/// Installation-angle errors `eps_ij` (radians) of every unit, `[eps_i1, eps_i2]`, with the
/// paper's convention `alpha_nominal = alpha_true + eps` (eq. 12) and `eps_11 = 0` (eq. 13).
#[derive(Clone, Debug, PartialEq)]
pub struct InstallationErrors {
    /// `[eps_i1, eps_i2]` per unit, radians; `eps[0][0]` is 0.
    pub eps_rad: Vec<[f64; 2]>,
}

impl InstallationErrors {
    /// No installation errors for `n` units.
    pub fn zero(n: usize) -> Self {
        Self { eps_rad: vec![[0.0; 2]; n] }
    }

    /// From the paper's 5-vector `(eps_12, eps_21, eps_22, eps_31, eps_32)` in degrees (eq. 19,
    /// Table 2) for three units; `eps_11 = 0`.
    pub fn from_paper_deg(eps_deg: [f64; 5]) -> Self {
        let e: Vec<f64> = eps_deg.iter().map(|x| x.to_radians()).collect();
        Self { eps_rad: vec![[0.0, e[0]], [e[1], e[2]], [e[3], e[4]]] }
    }

    /// The true installation angles behind `nominal` ones: `alpha_true = alpha_nominal - eps`.
    /// Units beyond `eps_rad.len()` are taken as error-free.
    pub fn true_units(&self, nominal: &[PolOpUnit]) -> Vec<PolOpUnit> {
        nominal
            .iter()
            .enumerate()
            .map(|(i, u)| {
                let e = self.eps_rad.get(i).copied().unwrap_or([0.0; 2]);
                PolOpUnit { alpha1_rad: u.alpha1_rad - e[0], alpha2_rad: u.alpha2_rad - e[1] }
            })
            .collect()
    }

    /// The nominal angles a solver would use for these `true_units`: `alpha_nominal = alpha_true + eps`.
    pub fn nominal_units(&self, true_units: &[PolOpUnit]) -> Vec<PolOpUnit> {
        true_units
            .iter()
            .enumerate()
            .map(|(i, u)| {
                let e = self.eps_rad.get(i).copied().unwrap_or([0.0; 2]);
                PolOpUnit { alpha1_rad: u.alpha1_rad + e[0], alpha2_rad: u.alpha2_rad + e[1] }
            })
            .collect()
    }
}

/// Measured voltages under the error model (eq. 11-12): `V_meas_i = V_true_i(phi, d; true_units)
/// + b_i + n_i`. `noise_v` may be empty (no noise); otherwise it has one entry per unit, as have
/// `biases_v` (empty means no bias).
pub fn measured_voltages(
    phi_rad: f64,
    d: f64,
    true_units: &[PolOpUnit],
    biases_v: &[f64],
    noise_v: &[f64],
) -> Vec<f64> {
    true_units
        .iter()
        .enumerate()
        .map(|(i, u)| {
            model_voltage(phi_rad, d, u)
                + biases_v.get(i).copied().unwrap_or(0.0)
                + noise_v.get(i).copied().unwrap_or(0.0)
        })
        .collect()
}

/// Bias correction done by the caller before solving: `V_i - b_i` (eq. 12 inverted).
pub fn subtract_biases(voltages_v: &mut [f64], biases_v: &[f64]) {
    for (v, b) in voltages_v.iter_mut().zip(biases_v) {
        *v -= b;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_angles_eq3() {
        let u = paper_units();
        let deg: Vec<[f64; 2]> =
            u.iter().map(|u| [u.alpha1_rad.to_degrees(), u.alpha2_rad.to_degrees()]).collect();
        let want = [[0.0, 90.0], [60.0, 150.0], [120.0, 210.0]];
        for (g, w) in deg.iter().zip(want) {
            assert!((g[0] - w[0]).abs() < 1e-12 && (g[1] - w[1]).abs() < 1e-12, "{g:?} vs {w:?}");
        }
    }

    #[test]
    fn voltage_extremes_and_zero() {
        // At phi = alpha_1 of a crossed unit: V = 0.5 log10((1 + d)/(1 - d)); at 45 deg off: 0.
        let u = PolOpUnit::crossed(0.3);
        let d = 0.5;
        let v = model_voltage(0.3, d, &u);
        assert!((v - 0.5 * (1.5f64 / 0.5).log10()).abs() < 1e-15);
        assert!(model_voltage(0.3 + PI / 4.0, d, &u).abs() < 1e-15);
        assert!((model_voltage(0.3 + PI / 2.0, d, &u) + v).abs() < 1e-15);
        // Period pi in phi.
        assert!((model_voltage(1.1, d, &u) - model_voltage(1.1 + PI, d, &u)).abs() < 1e-14);
    }

    #[test]
    fn dphi_matches_finite_difference() {
        let u = PolOpUnit::from_deg(10.0, 95.0);
        for k in 0..20 {
            let phi = k as f64 * 0.16;
            let h = 1e-6;
            let fd = (model_voltage(phi + h, 0.7, &u) - model_voltage(phi - h, 0.7, &u)) / (2.0 * h);
            assert!((fd - model_voltage_dphi(phi, 0.7, &u)).abs() < 1e-8);
        }
    }

    #[test]
    fn error_model_signs() {
        let e = InstallationErrors::from_paper_deg([-1.0, 1.0, -1.0, -1.0, 1.0]);
        assert_eq!(e.eps_rad[0][0], 0.0);
        let nominal = paper_units();
        let t = e.true_units(&nominal);
        // alpha_true = alpha_nominal - eps: alpha_12 nominal 90, eps_12 = -1 -> true 91 deg.
        assert!((t[0].alpha2_rad.to_degrees() - 91.0).abs() < 1e-12);
        assert!((t[1].alpha1_rad.to_degrees() - 59.0).abs() < 1e-12);
        let back = e.nominal_units(&t);
        for (a, b) in back.iter().zip(&nominal) {
            assert!(
                (a.alpha1_rad - b.alpha1_rad).abs() < 1e-15 && (a.alpha2_rad - b.alpha2_rad).abs() < 1e-15
            );
        }
        let mut v = measured_voltages(0.4, 0.5, &t, &[0.005; 3], &[]);
        let ideal = model_voltages(0.4, 0.5, &t);
        subtract_biases(&mut v, &[0.005; 3]);
        for (a, b) in v.iter().zip(ideal) {
            assert!((a - b).abs() < 1e-15);
        }
    }
}
