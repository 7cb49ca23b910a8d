//! skypol-calib (placeholder; see ARCHITECTURE.md).
#![deny(missing_docs)]
