//! Running a `[sweep]`: every run of the shard into its own folder, and the one-row-per-run table.
//!
//! * Run `i` goes to `OUT/runs/run-{i:05}/` with the full outputs of `skypol run`, its seed
//!   derived from the master seed and `i` ([`crate::sweep`]), so its bytes do not depend on the
//!   shard or the thread count.
//! * `OUT/results.csv` has one row per run of this shard, sorted by run index: `run`, `seed`, the
//!   swept values, then per method the heading and angle error figures. The rows of an unsharded
//!   run are exactly the union of the shards' rows, so [`crate::sweep::merge_tables`] of the shard
//!   tables is byte-identical to the unsharded table.
//! * `--resume`: a run whose folder already has `result_row.csv` (written last, atomically) is
//!   not redone; its row is read back.

use std::path::{Path, PathBuf};

use crate::error::InputError;
use crate::io::{OutDirPolicy, prepare_out_dir, write_atomic};
use crate::report::RunSummary;
use crate::run::{RunError, RunOptions, run_scenario};
use crate::scenario::Scenario;
use crate::sweep::{Shard, expand};

/// What a sweep wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepTable {
    /// `OUT/results.csv`.
    pub path: PathBuf,
    /// Runs in this shard.
    pub n_runs: usize,
}

/// Per-method figures in the table, in order.
const METHOD_FIGURES: [&str; 4] = ["heading_rms_deg", "heading_p95_deg", "heading_max_deg", "phi_rms_deg"];

fn fmt(x: f64) -> String {
    if x.is_finite() { format!("{x:.6}") } else { String::new() }
}

fn header(point_keys: &[String], methods: &[String]) -> String {
    let mut cols = vec!["run".to_string(), "seed".to_string()];
    cols.extend(point_keys.iter().cloned());
    for m in methods {
        cols.extend(METHOD_FIGURES.iter().map(|f| format!("{m}_{f}")));
    }
    cols.join(",")
}

fn row(index: usize, seed: u64, point: &[(String, toml::Value)], s: &RunSummary) -> String {
    let mut cells = vec![index.to_string(), seed.to_string()];
    cells.extend(point.iter().map(|(_, v)| v.to_string().replace(',', ";")));
    for m in &s.methods {
        let h = &m.heading_err_deg;
        cells.extend([fmt(h.rms), fmt(h.p95_abs), fmt(h.max_abs), fmt(m.phi_err_deg.rms)]);
    }
    cells.join(",")
}

/// Runs the shard's part of the scenario's sweep into `out_dir`.
pub fn run_sweep(
    scenario: &Scenario,
    source: &str,
    out_dir: &Path,
    shard: Shard,
    accept_many: bool,
    opts: &RunOptions<'_>,
) -> Result<SweepTable, RunError> {
    let Some(sweep) = &scenario.sweep else {
        return Err(InputError::new(source, "sweep", "(missing)", "a [sweep] section").into());
    };
    let master_seed = opts.seed.unwrap_or(scenario.sampling.seed);
    let runs = expand(scenario, source, master_seed)?;
    if runs.len() > sweep.max_runs && !accept_many {
        return Err(InputError::new(
            source,
            "sweep.max_runs",
            sweep.max_runs,
            format!("the sweep expands to {} runs; raise sweep.max_runs or pass --yes", runs.len()),
        )
        .into());
    }
    // Validate every run before writing anything.
    for r in runs.iter().filter(|r| shard.contains(r.index)) {
        crate::run::prepare(&r.scenario, source, Some(r.seed))?;
    }
    prepare_out_dir(out_dir, opts.policy)?;
    let point_keys: Vec<String> =
        runs.first().map(|r| r.point.iter().map(|(k, _)| k.clone()).collect()).unwrap_or_default();
    let methods: Vec<String> = skypol_solver::Method::ALL.iter().map(|m| m.name().to_string()).collect();
    let mut lines = vec![header(&point_keys, &methods)];
    let mine: Vec<_> = runs.iter().filter(|r| shard.contains(r.index)).collect();
    for r in &mine {
        let dir = out_dir.join("runs").join(format!("run-{:05}", r.index));
        let row_path = dir.join("result_row.csv");
        if opts.policy == OutDirPolicy::Resume
            && let Ok(text) = std::fs::read_to_string(&row_path)
        {
            lines.push(text.trim_end().to_string());
            continue;
        }
        std::fs::create_dir_all(&dir)
            .map_err(|e| RunError::Write { path: dir.clone(), message: e.to_string() })?;
        let label = format!("{source} [run {}]", r.index);
        let run_opts =
            RunOptions { policy: OutDirPolicy::Overwrite, seed: Some(r.seed), progress: opts.progress };
        let summary = run_scenario(&r.scenario, &label, &dir, &run_opts)?;
        let line = row(r.index, r.seed, &r.point, &summary);
        write_atomic(&row_path, format!("{line}\n").as_bytes())
            .map_err(|e| RunError::Write { path: row_path.clone(), message: e.to_string() })?;
        lines.push(line);
    }
    let path = out_dir.join("results.csv");
    let text = lines.join("\n") + "\n";
    write_atomic(&path, text.as_bytes())
        .map_err(|e| RunError::Write { path: path.clone(), message: e.to_string() })?;
    Ok(SweepTable { path, n_runs: mine.len() })
}
