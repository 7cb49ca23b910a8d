//! `[sampling]` section of a scenario file. Sample rate, duration, master seed.

use serde::{Deserialize, Serialize};

/// The `[sampling]` section (to be filled in by its issue).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SamplingConfig {}
