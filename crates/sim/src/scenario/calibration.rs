//! `[calibration]` section of a scenario file. Calibration phase: turntable protocol, light source, method.

use serde::{Deserialize, Serialize};

/// The `[calibration]` section (to be filled in by its issue).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationConfig {}
