//! skypol-render (placeholder; see ARCHITECTURE.md).
#![deny(missing_docs)]

pub mod plot;
