//! skypol-solver (placeholder; see ARCHITECTURE.md).
#![deny(missing_docs)]
