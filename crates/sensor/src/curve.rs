//! Piecewise-linear functions of wavelength (responsivity, polarizer transmittance, extinction).

/// A function of wavelength given by `(wavelength_nm, value)` knots in increasing wavelength,
/// linearly interpolated between knots. Outside the knots it is either held at the end values
/// ([`SpectralCurve::clamped`]) or zero ([`SpectralCurve::zero_outside`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SpectralCurve {
    /// Knots `(wavelength_nm, value)`, strictly increasing in wavelength, at least one.
    pub knots: Vec<(f64, f64)>,
    /// Zero outside the knot range instead of holding the end values.
    pub zero_outside: bool,
    /// Interpolate `log(value)` instead of `value` (for quantities spanning decades, such as the
    /// extinction ratio); values must then be positive.
    pub log_interp: bool,
}

impl SpectralCurve {
    /// A constant.
    pub fn constant(value: f64) -> Self {
        Self { knots: vec![(550.0, value)], zero_outside: false, log_interp: false }
    }

    /// Held at the end values outside the knots.
    pub fn clamped(knots: Vec<(f64, f64)>) -> Self {
        Self { knots, zero_outside: false, log_interp: false }
    }

    /// Zero outside the knots.
    pub fn zero_outside(knots: Vec<(f64, f64)>) -> Self {
        Self { knots, zero_outside: true, log_interp: false }
    }

    /// Log-linear interpolation, held at the end values outside the knots.
    pub fn log_clamped(knots: Vec<(f64, f64)>) -> Self {
        Self { knots, zero_outside: false, log_interp: true }
    }

    /// Value at `wavelength_nm`.
    pub fn at(&self, wavelength_nm: f64) -> f64 {
        let k = &self.knots;
        let first = k[0];
        let last = k[k.len() - 1];
        if wavelength_nm < first.0 || wavelength_nm > last.0 {
            if self.zero_outside {
                return 0.0;
            }
            return if wavelength_nm < first.0 { first.1 } else { last.1 };
        }
        let i = k.partition_point(|p| p.0 <= wavelength_nm).clamp(1, k.len().max(2) - 1);
        if k.len() == 1 {
            return first.1;
        }
        let (x0, y0) = k[i - 1];
        let (x1, y1) = k[i];
        let t = (wavelength_nm - x0) / (x1 - x0);
        if self.log_interp { (y0.ln() + t * (y1.ln() - y0.ln())).exp() } else { y0 + t * (y1 - y0) }
    }

    /// Smallest and largest knot value.
    pub fn value_range(&self) -> (f64, f64) {
        self.knots.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p.1), hi.max(p.1)))
    }

    /// Whether the knots are strictly increasing in wavelength and all values finite.
    pub fn is_well_formed(&self) -> bool {
        !self.knots.is_empty()
            && self.knots.iter().all(|p| p.0.is_finite() && p.1.is_finite())
            && self.knots.windows(2).all(|w| w[1].0 > w[0].0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_and_extrapolates() {
        let c = SpectralCurve::zero_outside(vec![(400.0, 0.0), (500.0, 1.0), (600.0, 0.5)]);
        assert_eq!(c.at(450.0), 0.5);
        assert_eq!(c.at(500.0), 1.0);
        assert_eq!(c.at(550.0), 0.75);
        assert_eq!(c.at(600.0), 0.5);
        assert_eq!(c.at(601.0), 0.0);
        assert_eq!(c.at(399.0), 0.0);
        let l = SpectralCurve::log_clamped(vec![(450.0, 100.0), (650.0, 10000.0)]);
        assert!((l.at(550.0) - 1000.0).abs() < 1e-9);
        assert_eq!(l.at(300.0), 100.0);
        assert_eq!(l.at(900.0), 10000.0);
        assert_eq!(SpectralCurve::constant(2.0).at(123.0), 2.0);
    }
}
