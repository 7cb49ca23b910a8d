//! `[clouds]` section of a scenario file. A moving cloud layer over the sky (cover, optical thickness, base height, wind).

use serde::{Deserialize, Serialize};

/// The `[clouds]` section (to be filled in by its issue).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CloudsConfig {}
