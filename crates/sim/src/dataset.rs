//! Dataset writer: `samples.csv` (one row per sample) and `manifest.json`.
