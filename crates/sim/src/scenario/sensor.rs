//! `[sensor]` section of a scenario file. Sensor preset (`polns-xian2014`, `ideal`) and overrides: installation errors, biases, gains, FOV, polarizers, noise, quadrature.

use serde::{Deserialize, Serialize};

/// The `[sensor]` section (to be filled in by its issue).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorConfig {}
