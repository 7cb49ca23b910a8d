//! TI LOG104 logarithmic and log-ratio amplifier (datasheet SBOS243).
//!
//! Transfer function (SBOS243, "V_OUT = (1 +- dK) K log(I1/I2) +- N m +- V_OS", K = 0.5 V/decade):
//! `V = 0.5 V (1 + dK) log10((I1 - Ib1) / (I2 - Ib2)) + V_os + e_conf`, where:
//!
//! * `dK`: scale-factor error (datasheet 0.15 % typ);
//! * `V_os`: output offset (datasheet 3 mV typ), the paper's voltage bias b_i source;
//! * `Ib1`, `Ib2`: input bias currents (datasheet 5 pA typ), subtracted from the inputs;
//! * `e_conf`: log-conformity error. The datasheet gives only its peak, N = 0.01 % (5 decades,
//!   1 nA-100 uA) and 0.06 % (7.5 decades), as a fraction of K times the decades spanned. ASSUMED
//!   shape: each input's log transistor bows by `b(I) = N K m sin(pi u)`,
//!   `u = (log10 I - log10 1 nA) / m`, `m = 5` decades (zero at both ends of the 5-decade span,
//!   peak `N K m` in the middle; outside the span it continues the sine), and
//!   `e_conf = b(I1) - b(I2)`, so over the span the output error peaks at `N K m` (one input in
//!   the middle, the other at an end: the datasheet's `+- N m` term, N as a fraction of the
//!   `K m` volts the span covers) and vanishes when I1 = I2.
//! * Input range 100 pA - 3.5 mA (SBOS243): inputs outside it are flagged under- or over-range
//!   (the output is still computed, never NaN: effective inputs `I - Ib` below 1 fA are held at
//!   1 fA).
//! * Output noise: not found in the datasheet excerpt. ASSUMED white, 0.2 mV rms over the noise
//!   bandwidth (well below the < 5 mV total noise the paper observes, Xian et al. 2014 sec. 5.2);
//!   settable. Drift and output swing: not modelled (ASSUMED ideal).

/// The LOG104's nominal scale factor, V per decade (SBOS243).
pub const SCALE_V_PER_DECADE: f64 = 0.5;
/// Lower end of the specified input range, A (SBOS243).
pub const INPUT_MIN_A: f64 = 100e-12;
/// Upper end of the specified input range, A (SBOS243).
pub const INPUT_MAX_A: f64 = 3.5e-3;
/// Floor on the effective input current (A) that keeps the logarithm finite.
pub const EFFECTIVE_INPUT_FLOOR_A: f64 = 1e-15;

/// Parameters of one LOG104.
#[derive(Clone, Debug, PartialEq)]
pub struct Log104 {
    /// Scale-factor error dK (fraction; 0.0015 = 0.15 %).
    pub scale_error: f64,
    /// Output offset V_os, V.
    pub offset_v: f64,
    /// Input bias currents `[Ib1, Ib2]`, A.
    pub bias_current_a: [f64; 2],
    /// Peak log conformity N over the 5-decade span (fraction; 1e-4 = 0.01 %).
    pub log_conformity: f64,
    /// Output noise, V rms (assumption, module docs).
    pub output_noise_v: f64,
}

/// Range status of one LOG104 evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Log104Status {
    /// An input was below 100 pA.
    pub under_range: bool,
    /// An input was above 3.5 mA.
    pub over_range: bool,
}

impl Log104 {
    /// Datasheet typical values (SBOS243): dK 0.15 %, V_os 3 mV, Ib 5 pA, conformity 0.01 %;
    /// output noise 0.2 mV rms (assumed).
    pub fn datasheet_typical() -> Self {
        Self {
            scale_error: 0.0015,
            offset_v: 3e-3,
            bias_current_a: [5e-12, 5e-12],
            log_conformity: 1e-4,
            output_noise_v: 0.2e-3,
        }
    }

    /// All errors zero.
    pub fn ideal() -> Self {
        Self {
            scale_error: 0.0,
            offset_v: 0.0,
            bias_current_a: [0.0; 2],
            log_conformity: 0.0,
            output_noise_v: 0.0,
        }
    }

    /// The conformity bow of one input (module docs), V.
    fn conformity_bow_v(&self, i_a: f64) -> f64 {
        if self.log_conformity == 0.0 {
            return 0.0;
        }
        let m = 5.0;
        let u = (i_a.log10() + 9.0) / m;
        self.log_conformity * SCALE_V_PER_DECADE * m * (std::f64::consts::PI * u).sin()
    }

    /// Noise-free output (V) for input currents `i1_a`, `i2_a`, and the range status.
    pub fn output_v(&self, i1_a: f64, i2_a: f64) -> (f64, Log104Status) {
        let status = Log104Status {
            // NaN currents (a light field that returned NaN) count as under-range: flagged.
            under_range: i1_a.is_nan() || i2_a.is_nan() || i1_a < INPUT_MIN_A || i2_a < INPUT_MIN_A,
            over_range: i1_a > INPUT_MAX_A || i2_a > INPUT_MAX_A,
        };
        let e1 = (i1_a - self.bias_current_a[0]).max(EFFECTIVE_INPUT_FLOOR_A);
        let e2 = (i2_a - self.bias_current_a[1]).max(EFFECTIVE_INPUT_FLOOR_A);
        let v = SCALE_V_PER_DECADE * (1.0 + self.scale_error) * (e1 / e2).log10()
            + self.offset_v
            + self.conformity_bow_v(e1)
            - self.conformity_bow_v(e2);
        (v, status)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_current_is_flagged() {
        let (v, st) = Log104::ideal().output_v(f64::NAN, 1e-6);
        assert!(st.under_range);
        assert!(v.is_finite());
    }

    #[test]
    fn half_volt_per_decade_and_terms() {
        let ideal = Log104::ideal();
        assert_eq!(ideal.output_v(1e-6, 1e-7).0, 0.5);
        assert!((ideal.output_v(1e-8, 1e-6).0 + 1.0).abs() < 1e-15);
        let l = Log104 { scale_error: 0.01, offset_v: 2e-3, bias_current_a: [1e-9, 0.0], ..Log104::ideal() };
        // (1 + 0.01) 0.5 log10((11e-9 - 1e-9) / 1e-9) + 2 mV = 0.505 + 0.002.
        assert!((l.output_v(11e-9, 1e-9).0 - 0.507).abs() < 1e-12);
    }

    #[test]
    fn conformity_error_is_bounded_and_vanishes_for_equal_inputs() {
        let l = Log104 { log_conformity: 1e-4, ..Log104::ideal() };
        assert_eq!(l.output_v(3e-7, 3e-7).0, 0.0);
        // Peak output deviation N K m = 1e-4 * 0.5 * 5 = 0.25 mV between 1 nA..100 uA inputs.
        let mut worst: f64 = 0.0;
        for a in 0..=50 {
            for b in 0..=50 {
                let i1 = 10f64.powf(-9.0 + a as f64 * 0.1);
                let i2 = 10f64.powf(-9.0 + b as f64 * 0.1);
                let err = l.output_v(i1, i2).0 - 0.5 * (i1 / i2).log10();
                worst = worst.max(err.abs());
            }
        }
        assert!(worst <= 0.25e-3 * (1.0 + 1e-9) && worst > 0.2e-3, "{worst}");
    }

    #[test]
    fn range_flags_and_no_nan() {
        let l = Log104::datasheet_typical();
        let (v, s) = l.output_v(50e-12, 1e-6);
        assert!(s.under_range && !s.over_range && v.is_finite());
        let (v, s) = l.output_v(0.0, 0.0);
        assert!(s.under_range && v.is_finite());
        let (_, s) = l.output_v(4e-3, 1e-6);
        assert!(s.over_range);
        let (_, s) = l.output_v(1e-9, 1e-3);
        assert_eq!(s, Log104Status::default());
    }
}
