//! `calib.json`: the result of a calibration, applied by `skypol solve --calib`.
//!
//! The file stores the *calibrated* (true) installation angles and the voltage biases; a solver
//! uses the angles directly and subtracts the biases from the measured voltages
//! (paper eq. 12, 17: measured = true + error).

use serde::{Deserialize, Serialize};
use std::path::Path;

use crate::error::InputError;

/// Contents of a `calib.json` file (the fields every calibration file has; the calibration issue
/// may add more, all optional on reading).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalibFile {
    /// Calibrated installation angles per unit, `[alpha_i1, alpha_i2]` in degrees (body frame,
    /// from body x toward body y).
    pub installation_angles_deg: Vec<[f64; 2]>,
    /// Estimated voltage bias of each unit, volts (subtract from the measured voltage).
    pub biases_v: Vec<f64>,
}

impl CalibFile {
    /// Reads and validates a calibration file.
    pub fn load(path: &Path) -> Result<Self, InputError> {
        let source = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| InputError::new(&source, "(file)", &source, format!("cannot read: {e}")))?;
        let f: Self = serde_json::from_str(&text).map_err(|e| {
            InputError::new(
                &source,
                format!("line {} column {}", e.line(), e.column()),
                "(see message)",
                e.to_string(),
            )
        })?;
        if f.installation_angles_deg.len() != f.biases_v.len() || f.biases_v.len() < 2 {
            return Err(InputError::new(
                &source,
                "biases_v",
                f.biases_v.len(),
                format!(
                    "need one bias per unit and at least 2 units; installation_angles_deg has {} units",
                    f.installation_angles_deg.len()
                ),
            ));
        }
        for (i, a) in f.installation_angles_deg.iter().enumerate() {
            if !(a[0].is_finite() && a[1].is_finite() && f.biases_v[i].is_finite()) {
                return Err(InputError::new(
                    &source,
                    format!("unit {}", i + 1),
                    format!("{a:?}"),
                    "finite numbers",
                ));
            }
        }
        Ok(f)
    }
}
