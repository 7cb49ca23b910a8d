//! skypol-sensor (placeholder; see ARCHITECTURE.md).
#![deny(missing_docs)]
