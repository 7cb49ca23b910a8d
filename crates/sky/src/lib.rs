//! skypol-sky (placeholder; see ARCHITECTURE.md).
#![deny(missing_docs)]
