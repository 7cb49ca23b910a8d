//! `skypol check`: validate a scenario without running it and print it fully resolved.

use std::path::PathBuf;

/// Arguments of `skypol check`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario file (default: the embedded default scenario).
    pub scenario: Option<PathBuf>,
}

/// Runs `skypol check`: parse, validate the whole scenario (as every verb does), print the
/// resolved scenario (all defaults filled in) as TOML on stdout.
pub fn run(args: Args) -> anyhow::Result<()> {
    let (scenario, source) = crate::scenario_arg::load_valid(args.scenario.as_deref())?;
    println!("# {source}: valid. Resolved scenario (defaults filled in):\n{}", resolved_toml(&scenario)?);
    Ok(())
}

/// The scenario as TOML with every key and its value, defaults included (also
/// `calibration.sky_drift`, which manifests leave out at its default).
fn resolved_toml(scenario: &skypol_sim::Scenario) -> Result<String, toml::ser::Error> {
    skypol_sim::scenario::calibration::with_every_key(|| toml::to_string(scenario))
}

#[cfg(test)]
mod tests {
    use super::*;
    use skypol_sim::Scenario;
    use skypol_sim::scenario::{DEFAULT_SCENARIO_NAME, DEFAULT_SCENARIO_TOML};

    /// The default scenario has a `[calibration]` section that does not set `sky_drift`: the
    /// resolved text shows it at its default, with every other key of the section, and reads
    /// back to the same scenario.
    #[test]
    fn the_resolved_scenario_shows_every_calibration_key_with_its_default() {
        assert!(!DEFAULT_SCENARIO_TOML.contains("sky_drift"));
        let scenario = Scenario::parse(DEFAULT_SCENARIO_TOML, DEFAULT_SCENARIO_NAME).unwrap();
        let text = resolved_toml(&scenario).unwrap();
        let value: toml::Table = toml::from_str(&text).unwrap();
        let cal = value["calibration"].as_table().unwrap();
        assert_eq!(cal["sky_drift"].as_str(), Some("model"), "{text}");
        let all = toml::Table::try_from(skypol_sim::scenario::calibration::CalibrationConfig {
            sky_drift: "ignore".into(),
            ..Default::default()
        })
        .unwrap();
        let missing: Vec<&String> = all.keys().filter(|k| !cal.contains_key(*k)).collect();
        assert!(missing.is_empty(), "keys missing from the resolved [calibration]: {missing:?}");
        assert_eq!(Scenario::parse(&text, "resolved").unwrap(), scenario);
    }
}
