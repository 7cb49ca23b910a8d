//! [`SkyError`]: every way a sky-model input can be rejected.
//!
//! Each variant names the parameter (the physics-side name, with its unit suffix), the value given
//! and what is allowed, so that the scenario layer can map it to its own key and report it.

/// Why a sky model, site, time or source was rejected.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SkyError {
    /// A scalar parameter outside its allowed closed range `[min, max]` (or not finite).
    #[error("{name} = {value} {unit} is outside the allowed range [{min}, {max}] {unit}")]
    OutOfRange {
        /// Parameter name, e.g. `latitude_rad`, `d_max`, `rho`.
        name: &'static str,
        /// The value given.
        value: f64,
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
        /// Unit of `value`, `min`, `max` (empty for dimensionless).
        unit: &'static str,
    },
    /// A time outside the years NREL SPA supports (-2000..=6000), or not representable.
    #[error(
        "time {t_unix_s} s since the Unix epoch ({what}) is outside NREL SPA's supported years -2000..=6000"
    )]
    TimeOutOfRange {
        /// The time, seconds since 1970-01-01T00:00:00Z (NaN if not representable).
        t_unix_s: f64,
        /// Human-readable description (the UTC date, or why it is not representable).
        what: String,
    },
    /// A band wavelength outside a spectral table.
    #[error(
        "wavelength {wavelength_nm} nm (band {index}) is outside the {table} table, which covers [{min_nm}, {max_nm}] nm"
    )]
    WavelengthOutOfRange {
        /// Index of the band in the band list.
        index: usize,
        /// Its centre wavelength (nm).
        wavelength_nm: f64,
        /// Which table (e.g. "extraterrestrial solar irradiance (ASTM G173-03)").
        table: &'static str,
        /// First wavelength of the table (nm).
        min_nm: f64,
        /// Last wavelength of the table (nm).
        max_nm: f64,
    },
    /// A time span whose end is not after its start (or not finite).
    #[error("sun track time span [{t0_unix_s}, {t1_unix_s}] s is empty or not finite (t1 must be > t0)")]
    BadTimeSpan {
        /// Start (s since the Unix epoch).
        t0_unix_s: f64,
        /// End (s since the Unix epoch).
        t1_unix_s: f64,
    },
    /// A direction vector that is zero or not finite.
    #[error("{name} = ({x}, {y}, {z}) is not a usable direction (must be finite and non-zero)")]
    BadDirection {
        /// Parameter name.
        name: &'static str,
        /// x component.
        x: f64,
        /// y component.
        y: f64,
        /// z component.
        z: f64,
    },
    /// The solar-position library rejected an input we did not catch ourselves.
    #[error("solar position (NREL SPA) failed: {0}")]
    Spa(String),
}

/// Checks `min <= value <= max` (and finiteness), naming the parameter on failure.
pub(crate) fn check_range(
    name: &'static str,
    value: f64,
    min: f64,
    max: f64,
    unit: &'static str,
) -> Result<f64, SkyError> {
    if value.is_finite() && value >= min && value <= max {
        Ok(value)
    } else {
        Err(SkyError::OutOfRange { name, value, min, max, unit })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_of_range_message_names_key_value_and_range() {
        let e = check_range("d_max", 1.5, 0.0, 1.0, "").unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("d_max") && msg.contains("1.5") && msg.contains("[0, 1]"), "{msg}");
        assert!(check_range("rho", f64::NAN, 0.0, 0.1, "").is_err());
        assert_eq!(check_range("rho", 0.05, 0.0, 0.1, ""), Ok(0.05));
    }
}
