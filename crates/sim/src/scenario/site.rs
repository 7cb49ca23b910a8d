//! `[site]` section of a scenario file. Where and when: latitude, longitude, altitude, pressure/temperature, UTC start time (owned with the sky model).

use serde::{Deserialize, Serialize};

/// The `[site]` section (to be filled in by its issue).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SiteConfig {}
