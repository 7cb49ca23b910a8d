//! `skypol reproduce WHAT --out DIR`: the paper's tables and figures.

mod calib;
mod solver;

use std::path::PathBuf;

use crate::errors::bad_input;

/// What can be reproduced.
pub const TARGETS: &[&str] =
    &["table1", "figure5", "figure6", "figure-wls", "table2", "table3", "figure7", "figure8"];

/// Arguments of `skypol reproduce`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Which table or figure: table1, figure5, figure6, figure-wls (angle computation; the last
    /// is beyond the paper: WLS vs LS); table2, table3, figure7, figure8 (calibration).
    pub what: String,
    /// Output folder (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Master seed of all random draws.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Number of repeated noise draws for the rows with noise.
    #[arg(long, default_value_t = 100)]
    pub draws: usize,
    /// Suppress progress output.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `skypol reproduce`.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.what.as_str() {
        "table1" | "figure5" | "figure6" | "figure-wls" => solver::run(&args),
        "table2" | "table3" | "figure7" | "figure8" => calib::run(&args),
        other => Err(bad_input(format!(
            "reproduce: `{other}` is not a reproduction; choose one of {}",
            TARGETS.join(", ")
        ))),
    }
}
