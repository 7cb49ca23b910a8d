//! Analog Devices AD7734: 4-channel, 24-bit sigma-delta ADC.
//!
//! Datasheet facts used (AD7734 Rev. B): input ranges +-10 V, 0-10 V, +-5 V, 0-5 V from one 5 V
//! supply; 24-bit data; bipolar ranges code offset binary (0 V -> mid-scale 2^23), unipolar
//! straight binary; +-0.0025 % nonlinearity (not modelled); continuous mode converts the enabled
//! channels in turn, the per-channel output rate being 1 / (sum of the conversion times); max
//! conversion rate 15.4 kHz. Noise from the datasheet's effective-bits figures: 21 effective bits
//! at 500 Hz, 19 at 2 kHz, 18 at 15 kHz, i.e. on +-10 V (20 V span) RMS noise
//! `20 V / 2^ENOB` = 9.5 uV, 38 uV and 76 uV.
//!
//! Model: `V_adc = (1 + gain_error) V_in + offset_error + n`, `n ~ N(0, sigma(rate))`, then
//! `code = round(V_adc / LSB) (+ 2^23 on bipolar ranges)`, clipped to `[0, 2^24 - 1]` with an
//! overrange flag. `LSB = span / 2^24` (1.19 uV on +-10 V). Decoding `code -> volts` is the exact
//! inverse on the code grid.
//!
//! ASSUMPTIONS (labelled): ENOB is interpolated linearly in log(rate) between the datasheet
//! points, held at 18 bits above 15 kHz, and below 500 Hz extrapolated as white noise
//! (`sigma ~ sqrt(rate)`); the same effective bits apply on every range (noise in volts scales
//! with the span). Offset and gain errors were not found in the datasheet excerpts: the presets
//! use 0 (as after the chip's self-calibration); both are settable.

/// Number of code bits.
pub const CODE_BITS: u32 = 24;
/// Largest code.
pub const CODE_MAX: u32 = (1 << CODE_BITS) - 1;
/// Highest conversion rate of the chip, Hz (datasheet).
pub const MAX_CONVERSION_RATE_HZ: f64 = 15_400.0;
/// Channels per chip.
pub const CHANNELS_PER_CHIP: usize = 4;

/// An input range of the AD7734.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AdcRange {
    /// -10 V .. +10 V.
    Bipolar10,
    /// 0 .. 10 V.
    Unipolar10,
    /// -5 V .. +5 V.
    Bipolar5,
    /// 0 .. 5 V.
    Unipolar5,
}

impl AdcRange {
    /// All ranges, with the names used in configuration files.
    pub const ALL: [(AdcRange, &'static str); 4] = [
        (AdcRange::Bipolar10, "+-10V"),
        (AdcRange::Unipolar10, "0-10V"),
        (AdcRange::Bipolar5, "+-5V"),
        (AdcRange::Unipolar5, "0-5V"),
    ];

    /// The configuration name (`+-10V`, `0-10V`, `+-5V`, `0-5V`).
    pub fn name(self) -> &'static str {
        Self::ALL.iter().find(|(r, _)| *r == self).map_or("?", |(_, n)| n)
    }

    /// Parses a configuration name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().find(|(_, n)| *n == name).map(|(r, _)| *r)
    }

    /// Full-scale magnitude, V.
    pub fn full_scale_v(self) -> f64 {
        match self {
            Self::Bipolar10 | Self::Unipolar10 => 10.0,
            Self::Bipolar5 | Self::Unipolar5 => 5.0,
        }
    }

    /// Whether the range is bipolar (offset-binary codes).
    pub fn is_bipolar(self) -> bool {
        matches!(self, Self::Bipolar10 | Self::Bipolar5)
    }

    /// Span (V): 2 FS for bipolar ranges, FS for unipolar.
    pub fn span_v(self) -> f64 {
        if self.is_bipolar() { 2.0 * self.full_scale_v() } else { self.full_scale_v() }
    }

    /// One code step, V (`span / 2^24`; 1.19 uV on +-10 V).
    pub fn lsb_v(self) -> f64 {
        self.span_v() / (1u64 << CODE_BITS) as f64
    }
}

/// Effective number of bits at a per-channel conversion rate (module docs).
pub fn effective_bits(conversion_rate_hz: f64) -> f64 {
    const PTS: [(f64, f64); 3] = [(500.0, 21.0), (2000.0, 19.0), (15000.0, 18.0)];
    let r = conversion_rate_hz;
    if r <= PTS[0].0 {
        // White noise: sigma ~ sqrt(rate) -> ENOB grows by 0.5 log2(500 / rate).
        return PTS[0].1 + 0.5 * (PTS[0].0 / r).log2();
    }
    for w in PTS.windows(2) {
        let ((r0, b0), (r1, b1)) = (w[0], w[1]);
        if r <= r1 {
            let t = (r / r0).ln() / (r1 / r0).ln();
            return b0 + t * (b1 - b0);
        }
    }
    PTS[2].1
}

/// The ADC's parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Ad7734 {
    /// Input range.
    pub range: AdcRange,
    /// Per-channel conversion rate, Hz (1 / conversion time).
    pub conversion_rate_hz: f64,
    /// Offset error, V (assumption, module docs).
    pub offset_error_v: f64,
    /// Gain error (fraction).
    pub gain_error: f64,
    /// RMS noise override, V; `None` = from the effective bits at the conversion rate.
    pub noise_override_v: Option<f64>,
    /// Round to codes; `false` passes the analog value through (the ideal limit; codes are still
    /// reported).
    pub quantize: bool,
}

/// Result of one conversion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conversion {
    /// The 24-bit code.
    pub code: u32,
    /// The measured voltage: the decoded code, or the analog value if quantization is off.
    pub volts: f64,
    /// The input was outside the range (the code is clipped).
    pub overrange: bool,
}

impl Ad7734 {
    /// The preset: +-10 V, 500 Hz per channel (the datasheet's lowest-noise figure in our
    /// sources), zero offset and gain error (assumed calibrated), quantization on.
    pub fn preset() -> Self {
        Self {
            range: AdcRange::Bipolar10,
            conversion_rate_hz: 500.0,
            offset_error_v: 0.0,
            gain_error: 0.0,
            noise_override_v: None,
            quantize: true,
        }
    }

    /// Conversion time of one channel, s.
    pub fn conversion_time_s(&self) -> f64 {
        1.0 / self.conversion_rate_hz
    }

    /// RMS input-referred noise, V.
    pub fn noise_rms_v(&self) -> f64 {
        self.noise_override_v
            .unwrap_or_else(|| self.range.span_v() / 2f64.powf(effective_bits(self.conversion_rate_hz)))
    }

    /// Time of the conversion of scan slot `slot` after the start of a scan, s (the midpoint of
    /// its conversion window: slots follow each other back to back).
    pub fn slot_time_s(&self, slot: usize) -> f64 {
        (slot as f64 + 0.5) * self.conversion_time_s()
    }

    /// Shortest sample period allowed when `channels` channels share one chip, s.
    pub fn scan_time_s(&self, channels: usize) -> f64 {
        channels.min(CHANNELS_PER_CHIP) as f64 * self.conversion_time_s()
    }

    /// Code for a voltage (no noise, no gain/offset error), and whether it had to be clipped.
    pub fn encode(&self, v: f64) -> (u32, bool) {
        let lsb = self.range.lsb_v();
        let mid = if self.range.is_bipolar() { (1u32 << (CODE_BITS - 1)) as f64 } else { 0.0 };
        let raw = (v / lsb).round() + mid;
        if raw.is_nan() {
            return (0, true);
        }
        if raw < 0.0 {
            (0, true)
        } else if raw > CODE_MAX as f64 {
            (CODE_MAX, true)
        } else {
            (raw as u32, false)
        }
    }

    /// Exact decoding of a code to volts (the centre of the code's bin).
    pub fn decode(&self, code: u32) -> f64 {
        let lsb = self.range.lsb_v();
        if self.range.is_bipolar() {
            (code as f64 - (1u32 << (CODE_BITS - 1)) as f64) * lsb
        } else {
            code as f64 * lsb
        }
    }

    /// Converts an input voltage given a standard normal draw `z` for the noise (pass 0 for a
    /// noise-free conversion).
    pub fn convert(&self, v_in: f64, z: f64) -> Conversion {
        let v = (1.0 + self.gain_error) * v_in + self.offset_error_v + self.noise_rms_v() * z;
        let (code, overrange) = self.encode(v);
        let lo = if self.range.is_bipolar() { -self.range.full_scale_v() } else { 0.0 };
        let volts = if self.quantize { self.decode(code) } else { v.clamp(lo, self.range.full_scale_v()) };
        Conversion { code, volts, overrange }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn lsb_and_noise_match_the_datasheet_figures() {
        assert!((AdcRange::Bipolar10.lsb_v() - 1.192_092_895_507_812_5e-6).abs() < 1e-21);
        let mut a = Ad7734::preset();
        assert!((a.noise_rms_v() - 9.54e-6).abs() < 0.01e-6);
        a.conversion_rate_hz = 2000.0;
        assert!((a.noise_rms_v() - 38.1e-6).abs() < 0.1e-6);
        a.conversion_rate_hz = 15000.0;
        assert!((a.noise_rms_v() - 76.3e-6).abs() < 0.1e-6);
        a.conversion_rate_hz = 1000.0;
        let n = a.noise_rms_v();
        assert!(n > 9.54e-6 && n < 38.1e-6);
        // White-noise extrapolation: a quarter of the rate halves the noise.
        a.conversion_rate_hz = 125.0;
        assert!((a.noise_rms_v() - 9.54e-6 / 2.0).abs() < 0.01e-6);
    }

    #[test]
    fn code_conventions() {
        let a = Ad7734::preset();
        assert_eq!(a.encode(0.0), (1 << 23, false));
        assert_eq!(a.encode(-10.0), (0, false));
        assert_eq!(a.encode(10.0), (CODE_MAX, true));
        assert_eq!(a.encode(-10.5), (0, true));
        assert_eq!(a.decode(1 << 23), 0.0);
        assert_eq!(a.decode(0), -10.0);
        let u = Ad7734 { range: AdcRange::Unipolar5, ..Ad7734::preset() };
        assert_eq!(u.encode(0.0), (0, false));
        assert_eq!(u.encode(-0.1), (0, true));
        assert_eq!(u.decode(1 << 23), 2.5);
        assert_eq!(u.encode(2.5), (1 << 23, false));
        for (r, n) in AdcRange::ALL {
            assert_eq!(AdcRange::from_name(n), Some(r));
        }
        assert_eq!(AdcRange::from_name("+-2.5V"), None);
    }

    #[test]
    fn clipping_sets_the_flag() {
        let a = Ad7734::preset();
        let c = a.convert(12.0, 0.0);
        assert!(c.overrange && c.code == CODE_MAX && c.volts < 10.0);
        let c = a.convert(-12.0, 0.0);
        assert!(c.overrange && c.code == 0 && c.volts == -10.0);
        assert!(!a.convert(9.9, 0.0).overrange);
        let ideal = Ad7734 { quantize: false, ..a };
        assert_eq!(ideal.convert(0.123456789, 0.0).volts, 0.123456789);
    }

    #[test]
    fn scan_timing() {
        let a = Ad7734::preset();
        assert!((a.scan_time_s(3) - 6e-3).abs() < 1e-15);
        assert!((a.slot_time_s(2) - 5e-3).abs() < 1e-15);
    }

    proptest! {
        /// volts -> code -> volts within half an LSB on every range, inside the range.
        #[test]
        fn round_trip_within_half_lsb(x in 0.0f64..1.0, k in 0usize..4) {
            let (r, _) = AdcRange::ALL[k];
            let a = Ad7734 { range: r, ..Ad7734::preset() };
            let lo = if r.is_bipolar() { -r.full_scale_v() } else { 0.0 };
            let v = lo + x * (r.full_scale_v() - lo - r.lsb_v());
            let (code, over) = a.encode(v);
            prop_assert!(!over);
            prop_assert!((a.decode(code) - v).abs() <= 0.5 * r.lsb_v() * (1.0 + 1e-9));
            // Decoding then encoding is the identity on codes.
            prop_assert_eq!(a.encode(a.decode(code)).0, code);
        }
    }
}
