//! `[motion]` section of a scenario file. Sensor motion: fixed attitude, turntable steps, constant yaw rate, trajectory file, vibration/tilt; IMU model.

use serde::{Deserialize, Serialize};

/// The `[motion]` section (to be filled in by its issue).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionConfig {}
