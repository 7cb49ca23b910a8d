//! `[sweep]` section: vary scenario parameters over a grid or a random design.
//!
//! ```toml
//! [sweep]
//! design = "grid"            # "grid" (every combination) or "random" (uniform draws)
//! repeats = 2                # each design point is run with this many derived seeds
//! max_runs = 1000            # refuse larger sweeps unless --yes is given
//! [sweep.grid]               # dotted scenario keys -> lists of values
//! "sky.d_max" = [0.5, 0.7]
//! [sweep.random]             # for design = "random"
//! runs = 20
//! [sweep.random.ranges]      # dotted scenario keys -> [low, high]
//! "sky.d_max" = [0.5, 0.8]
//! ```
//! Keys are dotted paths into the scenario file; every expanded scenario is validated like a file
//! of its own, so a misspelt key is an error, not a silently ignored parameter.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The design of a sweep.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Design {
    /// Every combination of the `[sweep.grid]` values (keys in lexical order, the last fastest).
    #[default]
    Grid,
    /// `[sweep.random] runs` points drawn uniformly within `[sweep.random.ranges]`.
    Random,
}

/// Random-design settings.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomDesign {
    /// Number of design points.
    pub runs: usize,
    /// Dotted key -> `[low, high]`.
    #[serde(default)]
    pub ranges: BTreeMap<String, [f64; 2]>,
}

/// The `[sweep]` section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepConfig {
    /// Grid or random design.
    #[serde(default)]
    pub design: Design,
    /// Seeds per design point (>= 1).
    #[serde(default = "one")]
    pub repeats: usize,
    /// Largest number of runs accepted without `--yes`.
    #[serde(default = "default_max_runs")]
    pub max_runs: usize,
    /// Grid values: dotted key -> list of values.
    #[serde(default)]
    pub grid: BTreeMap<String, Vec<toml::Value>>,
    /// Random design settings.
    #[serde(default)]
    pub random: Option<RandomDesign>,
}

fn one() -> usize {
    1
}

fn default_max_runs() -> usize {
    1000
}

impl Default for SweepConfig {
    fn default() -> Self {
        Self {
            design: Design::Grid,
            repeats: 1,
            max_runs: default_max_runs(),
            grid: BTreeMap::new(),
            random: None,
        }
    }
}
