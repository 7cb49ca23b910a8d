//! One sample of the sensor: true values for evaluation, currents, volts, codes, flags.

/// Condition flags of a sample (bit set).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Flags(pub u32);

impl Flags {
    /// A LOG104 input was below 100 pA (night, deep shade, or a blocked diode).
    pub const LOG104_UNDER_RANGE: Flags = Flags(1);
    /// A LOG104 input was above 3.5 mA.
    pub const LOG104_OVER_RANGE: Flags = Flags(2);
    /// An ADC input was outside its range (the code is clipped).
    pub const ADC_OVERRANGE: Flags = Flags(4);
    /// No light along the boresight (S0 = 0: night, or outside a lab source): phi_true and d_true
    /// are reported as 0.
    pub const NO_LIGHT: Flags = Flags(8);

    /// Names of the bits, in bit order (for manifests).
    pub const NAMES: [(Flags, &'static str); 4] = [
        (Flags::LOG104_UNDER_RANGE, "log104_under_range"),
        (Flags::LOG104_OVER_RANGE, "log104_over_range"),
        (Flags::ADC_OVERRANGE, "adc_overrange"),
        (Flags::NO_LIGHT, "no_light"),
    ];

    /// No flag set.
    pub const NONE: Flags = Flags(0);

    /// Whether all bits of `other` are set.
    pub fn contains(self, other: Flags) -> bool {
        self.0 & other.0 == other.0
    }

    /// Sets the bits of `other`.
    pub fn insert(&mut self, other: Flags) {
        self.0 |= other.0;
    }

    /// Whether no bit is set.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }
}

/// One sample. Angles in rad, currents in A, voltages in V. Vectors have one entry per unit
/// (currents: one pair per unit, `[diode 1, diode 2]`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Sample {
    /// Start of the channel scan, s since the Unix epoch (UTC).
    pub t_unix_s: f64,
    /// Conversion time of each unit's channel, s since the Unix epoch.
    pub channel_t_unix_s: Vec<f64>,
    /// Heading (azimuth of body x) at `t_unix_s`, rad in `[0, 2 pi)`.
    pub heading_rad: f64,
    /// True angle of polarization along the body-z boresight at `t_unix_s`, body frame, rad in
    /// `[0, pi)` (the e-vector projected into the body xy plane, from body x toward body y;
    /// Stokes weighted by the photodiode responsivity over the bands).
    pub phi_true_rad: f64,
    /// True degree of linear polarization along the boresight (same weighting).
    pub d_true: f64,
    /// Photodiode currents, A (signal + dark current + noise).
    pub currents_a: Vec<[f64; 2]>,
    /// LOG104 outputs (analog, with the amplifier's errors and noise), V.
    pub log_out_v: Vec<f64>,
    /// Measured voltages: the decoded ADC codes (or the analog ADC value if quantization is
    /// off), V.
    pub volts_v: Vec<f64>,
    /// ADC codes (24-bit).
    pub codes: Vec<u32>,
    /// Condition flags.
    pub flags: Flags,
}

impl Sample {
    /// A sample with its vectors sized for `n_units` units (to be reused by
    /// [`crate::Sensor::sample_into`]).
    pub fn with_units(n_units: usize) -> Self {
        Self {
            channel_t_unix_s: vec![0.0; n_units],
            currents_a: vec![[0.0; 2]; n_units],
            log_out_v: vec![0.0; n_units],
            volts_v: vec![0.0; n_units],
            codes: vec![0; n_units],
            ..Self::default()
        }
    }
}
