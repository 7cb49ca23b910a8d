//! Scenario files (`skies/*.toml`): the serializable description of a run.
//!
//! One section per concern, one file per section. Every section denies unknown keys; validation
//! turns a section into the physics types of the library crates and reports an
//! [`InputError`] naming the file, the key, the value and what is allowed.

pub mod calibration;
pub mod clouds;
pub mod motion;
pub mod sampling;
pub mod sensor;
pub mod site;
pub mod sky;
pub mod sweep;

use serde::{Deserialize, Serialize};
use std::path::Path;

use crate::error::InputError;

/// The embedded default scenario, run by `skypol run` without arguments.
pub const DEFAULT_SCENARIO_TOML: &str = include_str!("../../../../skies/default.toml");

/// Name used as the source of the embedded default scenario in messages.
pub const DEFAULT_SCENARIO_NAME: &str = "<embedded default scenario skies/default.toml>";

/// A whole scenario file.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Free-text title shown in reports.
    #[serde(default)]
    pub title: Option<String>,
    /// Where and when.
    #[serde(default)]
    pub site: site::SiteConfig,
    /// The light field.
    #[serde(default)]
    pub sky: sky::SkyConfig,
    /// Optional cloud layer.
    #[serde(default)]
    pub clouds: Option<clouds::CloudsConfig>,
    /// The sensor.
    #[serde(default)]
    pub sensor: sensor::SensorConfig,
    /// Sensor motion.
    #[serde(default)]
    pub motion: motion::MotionConfig,
    /// Sampling: rate, duration, seed.
    #[serde(default)]
    pub sampling: sampling::SamplingConfig,
    /// Optional calibration phase.
    #[serde(default)]
    pub calibration: Option<calibration::CalibrationConfig>,
    /// Optional parameter sweep.
    #[serde(default)]
    pub sweep: Option<sweep::SweepConfig>,
}

impl Scenario {
    /// Parses scenario TOML; `source` names the file in error messages.
    pub fn parse(text: &str, source: &str) -> Result<Self, InputError> {
        toml::from_str(text).map_err(|e| {
            let key = e.span().map(|s| format!("bytes {}..{}", s.start, s.end)).unwrap_or_default();
            InputError::new(source, key, "(see message)", e.message().to_string())
        })
    }

    /// Reads and parses a scenario file.
    pub fn load(path: &Path) -> Result<Self, InputError> {
        let source = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| InputError::new(&source, "(file)", &source, format!("cannot read: {e}")))?;
        Self::parse(&text, &source)
    }

    /// The embedded default scenario.
    pub fn default_scenario() -> Self {
        Self::parse(DEFAULT_SCENARIO_TOML, DEFAULT_SCENARIO_NAME)
            .expect("the embedded default scenario parses (tested)")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_scenario_parses() {
        Scenario::parse(DEFAULT_SCENARIO_TOML, DEFAULT_SCENARIO_NAME).unwrap();
    }

    #[test]
    fn every_file_in_skies_parses() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../skies");
        let mut n = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let p = entry.unwrap().path();
            if p.extension().is_some_and(|e| e == "toml") {
                Scenario::load(&p).unwrap_or_else(|e| panic!("{e}"));
                n += 1;
            }
        }
        assert!(n >= 1, "no scenario files in {}", dir.display());
    }

    #[test]
    fn unknown_keys_are_rejected() {
        let err = Scenario::parse("[site]\nlatitud_deg = 3\n", "x.toml").unwrap_err();
        assert_eq!(err.source, "x.toml");
        assert!(err.allowed.contains("latitud_deg"), "{err}");
    }
}
