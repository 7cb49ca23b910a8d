//! `[sweep]` section of a scenario file. Parameter sweeps (grid or random design) for `skypol run`.

use serde::{Deserialize, Serialize};

/// The `[sweep]` section (to be filled in by its issue).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepConfig {}
