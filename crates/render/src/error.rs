//! Errors of the render crate.

/// Why a map could not be rendered or encoded.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// A map of zero size.
    #[error("the map has zero size")]
    EmptyMap,
    /// The EXR encoder or decoder failed.
    #[error("EXR: {0}")]
    Exr(String),
    /// The PNG encoder failed.
    #[error("PNG: {0}")]
    Png(String),
}
