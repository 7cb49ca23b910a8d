//! Validation errors of the sensor parameters.

/// A sensor parameter outside its allowed range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("sensor parameter `{key}` = {value}: {allowed}")]
pub struct SensorError {
    /// Parameter name (field of [`crate::SensorParams`], with a unit index where relevant).
    pub key: String,
    /// The offending value.
    pub value: String,
    /// What is allowed.
    pub allowed: String,
}

impl SensorError {
    /// Builds an error.
    pub fn new(key: impl Into<String>, value: impl std::fmt::Display, allowed: impl Into<String>) -> Self {
        Self { key: key.into(), value: value.to_string(), allowed: allowed.into() }
    }
}
