//! Loading the scenario named on the command line (or the embedded default) and validating it.

use std::path::Path;

use skypol_sim::Scenario;
use skypol_sim::scenario::{DEFAULT_SCENARIO_NAME, DEFAULT_SCENARIO_TOML};

/// Loads `path`, or the embedded default scenario when `None`. Returns the scenario and the name
/// to use for it in messages.
pub fn load(path: Option<&Path>) -> anyhow::Result<(Scenario, String)> {
    match path {
        Some(p) => Ok((Scenario::load(p)?, p.display().to_string())),
        None => {
            Ok((Scenario::parse(DEFAULT_SCENARIO_TOML, DEFAULT_SCENARIO_NAME)?, DEFAULT_SCENARIO_NAME.into()))
        }
    }
}

/// Validates every section and the scenario as a whole ([`Scenario::validate`]). For a file, the
/// error's source gains the line and column where the offending key is written.
pub fn validate(scenario: &Scenario, source: &str) -> anyhow::Result<()> {
    if let Err(mut e) = scenario.validate(source) {
        let text = if source == DEFAULT_SCENARIO_NAME {
            Some(DEFAULT_SCENARIO_TOML.to_string())
        } else {
            std::fs::read_to_string(source).ok()
        };
        if e.source == source
            && let Some((line, col)) =
                text.as_deref().and_then(|t| skypol_sim::scenario::locate_key(t, &e.key))
        {
            e.source = format!("{source}:{line}:{col}");
        }
        return Err(e.into());
    }
    Ok(())
}
