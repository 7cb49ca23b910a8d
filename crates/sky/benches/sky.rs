//! Placeholder so the workspace manifest parses; helper A replaces it with the criterion bench.
fn main() {}
