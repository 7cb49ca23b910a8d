//! `skypol simulate [SCENARIO.toml] --out DIR [--seed N] [--force | --resume] [--quiet]`: synthetic sensor
//! samples.
//!
//! Writes `DIR/samples.csv` (one row per sample: time, voltages, codes, currents, the truth and
//! flags; columns in `skypol_sim::dataset`) and `DIR/manifest.json` (skypol version, the full
//! resolved scenario, seed, sensor parameters with their true error values, column units, flag
//! names and counts), both atomically. Without a scenario it runs the embedded default.
//! Everything is validated first: a bad scenario exits with code 2 and writes nothing.
//! Same scenario and seed give the same bytes at any thread count (`RAYON_NUM_THREADS`).

use std::path::PathBuf;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use skypol_sim::dataset::write_dataset;
use skypol_sim::io::{OutDirError, OutDirPolicy, prepare_out_dir};
use skypol_sim::simulate::SimInput;

use crate::errors::bad_input;
use crate::scenario_arg;

/// Arguments of `skypol simulate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario file (TOML); the embedded default scenario when omitted.
    pub scenario: Option<PathBuf>,
    /// Output folder (created if needed; must be empty unless --force).
    #[arg(long)]
    pub out: PathBuf,
    /// Master seed, replacing the scenario's `sampling.seed`.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Write into a non-empty output folder, replacing files of the same name.
    #[arg(long, conflicts_with = "resume")]
    pub force: bool,
    /// Keep a complete earlier output (samples.csv and manifest.json both present) and do
    /// nothing; otherwise simulate.
    #[arg(long)]
    pub resume: bool,
    /// No progress bar and no summary.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `skypol simulate`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let (scenario, source) = scenario_arg::load(args.scenario.as_deref())?;
    scenario_arg::validate(&scenario, &source)?;
    let prep = skypol_sim::run::prepare(&scenario, &source, args.seed)?;
    if args.resume && args.out.join("samples.csv").is_file() && args.out.join("manifest.json").is_file() {
        if !args.quiet {
            eprintln!("{}: samples.csv and manifest.json are complete; nothing to do", args.out.display());
        }
        return Ok(());
    }
    let policy = match (args.force, args.resume) {
        (true, _) => OutDirPolicy::Overwrite,
        (_, true) => OutDirPolicy::Resume,
        _ => OutDirPolicy::RefuseNonEmpty,
    };
    prepare_out_dir(&args.out, policy).map_err(|e| match e {
        OutDirError::NotEmpty(_) | OutDirError::NotADir(_) => bad_input(e.to_string()),
        other => anyhow::Error::new(other),
    })?;
    let input = SimInput {
        sensor: &prep.sensor,
        light: prep.light.as_ref(),
        sun: Some(&prep.sun),
        motion: &prep.motion,
        sampling: prep.sampling,
        t0_unix_s: prep.t0_unix_s,
    };
    let n = prep.sampling.n_samples;
    let bar = if args.quiet { ProgressBar::hidden() } else { ProgressBar::new(n) };
    bar.set_style(
        ProgressStyle::with_template(
            "simulate {bar:40} {pos}/{len} samples [{elapsed_precise} < {eta_precise}]",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let start = Instant::now();
    let extra = serde_json::json!({ "scenario_source": source, "scenario": scenario });
    let summary = write_dataset(&args.out, &input, prep.t0_utc, extra, &|done| bar.set_position(done))?;
    bar.finish_and_clear();
    if !args.quiet {
        let wall_s = start.elapsed().as_secs_f64();
        let sim_s = n as f64 / prep.sampling.rate_hz;
        let flags: Vec<String> = summary
            .flag_counts
            .iter()
            .filter(|(_, c)| *c > 0)
            .map(|(name, c)| format!("{name} {c}"))
            .collect();
        eprintln!(
            "wrote {} samples ({} s simulated, seed {}) to {} in {:.2} s ({:.0}x real time); flagged rows: {}{}",
            summary.n_samples,
            sim_s,
            prep.sampling.seed,
            args.out.display(),
            wall_s,
            sim_s / wall_s.max(1e-9),
            summary.n_flagged,
            if flags.is_empty() { String::new() } else { format!(" ({})", flags.join(", ")) },
        );
    }
    Ok(())
}
