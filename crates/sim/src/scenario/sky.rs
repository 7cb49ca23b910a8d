//! `[sky]` section of a scenario file. Which light field: sky model (rayleigh | berry) and its parameters, spectral bands, or the LCD lab source.

use serde::{Deserialize, Serialize};

/// The `[sky]` section (to be filled in by its issue).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkyConfig {}
