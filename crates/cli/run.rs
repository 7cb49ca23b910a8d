//! `skypol run [SCENARIO.toml] [--out DIR]`: the main job, one scenario end to end.
//!
//! Simulate -> (calibrate) -> solve with every method -> heading -> report. Without a scenario it
//! runs the embedded default (`skies/default.toml`). With a `[sweep]` section it runs every point
//! of the sweep (or the `--shard K/N` part of them) into `DIR/runs/run-NNNNN/` and writes the
//! one-row-per-run table `DIR/results.csv`; `skypol merge` joins shard tables.

use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use skypol_data::io::{OutDirError, OutDirPolicy};
use skypol_sim::run::{Progress, RunError, RunOptions, run_scenario_as};
use skypol_sim::sweep::Shard;

use crate::errors::bad_input;
use crate::scenario_arg;

/// Arguments of `skypol run`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario file (TOML); the embedded default scenario when omitted.
    pub scenario: Option<PathBuf>,
    /// Output folder (created if needed; must be empty unless --force or --resume).
    #[arg(long, default_value = "out/run")]
    pub out: PathBuf,
    /// Master seed, replacing the scenario's `sampling.seed`.
    #[arg(long)]
    pub seed: Option<u64>,
    /// File format of the samples table: `csv` (samples.csv) or `parquet` (samples.parquet: the
    /// same columns, typed); the navigation tables stay CSV (docs/DATA.md). Single runs only.
    #[arg(long, value_enum, default_value_t = crate::simulate::FormatArg::Csv)]
    pub format: crate::simulate::FormatArg,
    /// Write into a non-empty output folder, replacing files of the same name.
    #[arg(long, conflicts_with = "resume")]
    pub force: bool,
    /// Keep what is complete: a finished single run (summary.json present) is not redone, an
    /// interrupted one continues from its last complete block; in a sweep only the missing runs
    /// are run.
    #[arg(long)]
    pub resume: bool,
    /// Sweeps: run only the K-th of N deterministic parts (e.g. `--shard 3/8`; Slurm:
    /// `--shard $((SLURM_ARRAY_TASK_ID + 1))/$SLURM_ARRAY_TASK_COUNT`).
    #[arg(long)]
    pub shard: Option<String>,
    /// Sweeps: accept more runs than the sweep's `max_runs`.
    #[arg(long)]
    pub yes: bool,
    /// No progress bars and no summary.
    #[arg(long)]
    pub quiet: bool,
}

/// Progress bars on stderr (hidden with `--quiet`); also `skypol simulate`'s.
pub(crate) struct Bars {
    bar: ProgressBar,
    quiet: bool,
}

impl Bars {
    /// A bar on stderr, or none with `quiet`.
    pub(crate) fn new(quiet: bool) -> Self {
        Self { bar: if quiet { ProgressBar::hidden() } else { ProgressBar::new(0) }, quiet }
    }
}

impl Progress for Bars {
    fn start(&self, stage: &str, total: u64) {
        if self.quiet {
            return;
        }
        self.bar.reset();
        self.bar.set_length(total);
        self.bar.set_position(0);
        self.bar.set_message(stage.to_string());
        self.bar.set_style(
            ProgressStyle::with_template(
                "{msg:>22} {bar:40} {pos}/{len} [{elapsed_precise} < {eta_precise}]",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
    }
    fn set(&self, done: u64) {
        self.bar.set_position(done);
    }
    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// What `--force` and `--resume` ask of an existing output folder (`skypol run`, `simulate`,
/// `render`).
pub(crate) fn out_dir_policy(force: bool, resume: bool) -> OutDirPolicy {
    if force {
        OutDirPolicy::Overwrite
    } else if resume {
        OutDirPolicy::Resume
    } else {
        OutDirPolicy::RefuseNonEmpty
    }
}

/// An output folder that cannot be used because of what the user named is bad input (exit 2).
pub(crate) fn map_out_dir_error(e: OutDirError) -> anyhow::Error {
    match e {
        OutDirError::NotEmpty(_) | OutDirError::NotADir(_) => bad_input(e.to_string()),
        other => anyhow::Error::new(other),
    }
}

/// `--resume`: whether `out` holds every one of `files` (written last, atomically, so their
/// presence means the output is complete); says so unless `quiet`.
pub(crate) fn already_complete(out: &Path, files: &[&str], quiet: bool) -> bool {
    let complete = files.iter().all(|f| out.join(f).is_file());
    if complete && !quiet {
        eprintln!("{}: complete ({} present); nothing to do", out.display(), files.join(", "));
    }
    complete
}

/// A run's error for the exit code: bad input (the scenario, the output folder) gives 2.
pub(crate) fn map_run_error(e: RunError) -> anyhow::Error {
    match e {
        RunError::OutDir(o) => map_out_dir_error(o),
        RunError::Input(i) => anyhow::Error::new(i),
        other => anyhow::Error::new(other),
    }
}

/// Exit code of a run stopped by SIGINT (Ctrl-C) or SIGTERM (docs/ERRORS.md), as a shell reports
/// a process killed by SIGINT (128 + 2).
pub(crate) const EXIT_INTERRUPTED: u8 = 130;

/// Whether `err` is a run stopped by a signal ([`RunError::Interrupted`]).
pub(crate) fn is_interrupted(err: &anyhow::Error) -> bool {
    err.chain().any(|c| matches!(c.downcast_ref::<RunError>(), Some(RunError::Interrupted { .. })))
}

/// SIGINT and SIGTERM ask the run to stop after the block it is writing
/// ([`skypol_sim::run::request_interrupt`]); a second signal exits at once (code 130).
///
/// Through the C library's `signal` that the standard library already links: the local cargo
/// registry has neither `ctrlc` nor `signal-hook`, and the handler only stores an atomic flag
/// (async-signal-safe) or calls `_exit`.
#[cfg(unix)]
pub(crate) fn install_interrupt_handler() {
    unsafe extern "C" {
        fn signal(signum: i32, handler: extern "C" fn(i32)) -> usize;
        fn _exit(code: i32) -> !;
    }
    extern "C" fn on_signal(_signum: i32) {
        if skypol_sim::run::interrupt_requested() {
            // SAFETY: `_exit` is async-signal-safe and ends the process at once.
            unsafe { _exit(i32::from(EXIT_INTERRUPTED)) }
        }
        skypol_sim::run::request_interrupt();
    }
    // SIGINT and SIGTERM are 2 and 15 on every Unix skypol builds for (Linux, macOS, BSDs).
    for signum in [2, 15] {
        // SAFETY: the handler is an `extern "C" fn(i32)` that only touches an atomic or exits.
        unsafe {
            signal(signum, on_signal);
        }
    }
}

#[cfg(not(unix))]
pub(crate) fn install_interrupt_handler() {}

/// One command-line word as a POSIX shell reads it back (single-quoted unless plain).
fn shell_word(w: &str) -> String {
    let plain = !w.is_empty() && w.chars().all(|c| c.is_ascii_alphanumeric() || "_-./=:,+@%".contains(c));
    if plain { w.to_string() } else { format!("'{}'", w.replace('\'', "'\\''")) }
}

/// The command line of this process with `--force` dropped and `--resume` added: what continues
/// an interrupted run.
fn resume_command() -> String {
    let mut words: Vec<String> = std::env::args().filter(|a| a != "--force").collect();
    if !words.iter().any(|a| a == "--resume") {
        words.push("--resume".into());
    }
    words.iter().map(|w| shell_word(w)).collect::<Vec<_>>().join(" ")
}

/// What an interrupted run tells the user: what was kept and the command that resumes.
fn interrupted_message(out: &Path, sweep: bool, verb: &str, kept_rows: Option<(u64, u64)>) -> String {
    let kept = if sweep {
        let n = std::fs::read_dir(out.join("runs"))
            .map(|d| d.flatten().filter(|e| e.path().join("result_row.csv").is_file()).count())
            .unwrap_or(0);
        format!(
            "kept: the {n} complete run(s) under {} (each with its result_row.csv); the run being \
             written was removed down to its complete files and is redone on --resume",
            out.join("runs").display()
        )
    } else if let Some((done, n)) = kept_rows {
        format!(
            "kept: the {done} samples of the complete blocks (of {n}) in {} and their checkpoint \
             (hidden: {}, {}); --resume continues from sample {done} (a plain rerun or --force \
             starts over)",
            out.display(),
            skypol_sim::resume::SAMPLES_KEPT,
            skypol_sim::resume::CHECKPOINT_KEPT
        )
    } else {
        format!(
            "kept: nothing of this run; its partial files were removed, so {} is as it was before \
             ({} restarts from its first sample on --resume or a plain rerun)",
            out.display(),
            if verb == "run" { "a single run" } else { "the simulation" }
        )
    };
    format!(
        "skypol {verb}: interrupted by a signal; the block being written was finished\n{kept}\nresume with: {}",
        resume_command()
    )
}

/// Runs `skypol run`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let (scenario, source) = scenario_arg::load_valid(args.scenario.as_deref())?;
    install_interrupt_handler();
    let bars = Bars::new(args.quiet);
    let opts = RunOptions {
        policy: out_dir_policy(args.force, args.resume),
        seed: args.seed,
        progress: &bars,
        resumable: true,
    };
    let start = Instant::now();
    if scenario.sweep.is_some() {
        if args.format != crate::simulate::FormatArg::Csv {
            return Err(bad_input(format!(
                "{source}: --format parquet is for single runs; a sweep's runs write samples.csv (allowed: --format csv)"
            )));
        }
        let shard = match &args.shard {
            Some(s) => Shard::parse(s)?,
            None => Shard::all(),
        };
        let table = skypol_sim::sweep_run::run_sweep(&scenario, &source, &args.out, shard, args.yes, &opts)
            .map_err(|e| interrupted(e, &bars, &args.out, true, "run"))?;
        if !args.quiet {
            eprintln!(
                "sweep: {} runs of shard {}/{} in {:.1} s; table {}",
                table.n_runs,
                shard.k,
                shard.n,
                start.elapsed().as_secs_f64(),
                table.path.display()
            );
        }
        return Ok(());
    }
    if args.shard.is_some() {
        return Err(bad_input(format!("{source}: --shard needs a scenario with a [sweep] section")));
    }
    // A single run writes summary.json last: with --resume, a folder that has it is complete.
    if args.resume && already_complete(&args.out, &["summary.json"], args.quiet) {
        return Ok(());
    }
    let summary = run_scenario_as(&scenario, &source, &args.out, &opts, args.format.samples_format())
        .map_err(|e| interrupted(e, &bars, &args.out, false, "run"))?;
    if !args.quiet {
        let wall_s = start.elapsed().as_secs_f64();
        eprintln!("{}", one_screen_summary(&summary, &args.out, wall_s));
    }
    Ok(())
}

/// [`map_run_error`], and for an interrupted run first the bars cleared and what was kept and
/// how to resume printed (also with `--quiet`).
pub(crate) fn interrupted(e: RunError, bars: &Bars, out: &Path, sweep: bool, verb: &str) -> anyhow::Error {
    if let RunError::Interrupted { rows_done, n_samples, kept } = &e {
        bars.finish();
        let kept_rows = kept.then_some((*rows_done, *n_samples));
        eprintln!("{}", interrupted_message(out, sweep, verb, kept_rows));
    }
    map_run_error(e)
}

/// `x` with `decimals` decimals, right-aligned in `width` characters, or `-` there when it is not
/// a finite number: a statistic over no usable row (NaN), printed as `report.md` prints it.
pub(crate) fn num_or_dash(x: f64, width: usize, decimals: usize) -> String {
    if x.is_finite() { format!("{x:>width$.decimals$}") } else { format!("{:>width$}", "-") }
}

/// The end-of-run summary: the warning first when there is one, then per method the usable
/// rows, heading and phi error figures over the usable rows and the flag counts, then where the
/// files are.
fn one_screen_summary(s: &skypol_sim::report::RunSummary, out: &std::path::Path, wall_s: f64) -> String {
    let mut t = String::new();
    if !s.warning.is_empty() {
        t.push_str(&format!("{}\n", s.warning));
    }
    t.push_str(&format!(
        "skypol run: {} ({}), seed {}, {} samples in {:.2} s\n",
        s.title, s.scenario_source, s.seed, s.n_samples, wall_s
    ));
    if !s.calibration.is_empty() {
        t.push_str(&format!("calibration: {}\n", s.calibration));
    }
    t.push_str(
        "statistics over the usable rows only (docs/ERRORS.md); wrong alt. = heading > 90 deg from the truth\n",
    );
    t.push_str(&format!(
        "{:<16} {:<16} | heading err deg: rms    p95    max | phi err deg: rms    max | wrong alt. | flags\n",
        "method", "usable"
    ));
    for m in &s.methods {
        let (h, p) = (&m.heading_err_deg, &m.phi_err_deg);
        t.push_str(&format!(
            "{:<16} {:>6} ({:>5.1} %) | {} {} {} | {} {} | {:>10} | {}\n",
            format!("{}{}", m.method, if m.calibrated { " (cal)" } else { "" }),
            m.n_usable,
            100.0 * m.usable_fraction,
            num_or_dash(h.rms, 15, 3),
            num_or_dash(h.p95_abs, 6, 3),
            num_or_dash(h.max_abs, 6, 3),
            num_or_dash(p.rms, 16, 3),
            num_or_dash(p.max_abs, 6, 3),
            m.n_wrong_alternative,
            m.flag_list()
        ));
    }
    if !s.sample_flags.is_empty() {
        let f: Vec<String> = s.sample_flags.iter().map(|(k, n)| format!("{k} {n}")).collect();
        t.push_str(&format!("sample flags: {}\n", f.join(", ")));
    }
    t.push_str(&format!("report: {}", out.join("report.md").display()));
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use skypol_nav::ErrorStats;
    use skypol_sim::report::{MethodSummary, RunSummary, report_markdown};

    fn stats(n: usize, x: f64) -> ErrorStats {
        ErrorStats { n, n_missing: 10 - n, max_abs: x, p95_abs: x, mean: x, std: x, rms: x }
    }

    fn method(name: &str, n_usable: usize, s: ErrorStats) -> MethodSummary {
        MethodSummary {
            method: name.into(),
            calibrated: false,
            n_rows: 10,
            n_usable,
            usable_fraction: n_usable as f64 / 10.0,
            solve_flags: Vec::new(),
            heading_flags: vec![("sun_down".into(), 10 - n_usable)],
            n_wrong_alternative: 0,
            phi_err_deg: s,
            heading_err_deg: s,
            n_ambiguous: 0,
            n_weak: 0,
        }
    }

    /// A method without a usable row has NaN statistics (`ErrorStats` of no value): the terminal
    /// table shows `-` there, as `report.md` does, in the columns of the other rows.
    #[test]
    fn statistics_over_no_usable_row_print_a_dash_in_the_terminal_as_in_the_report() {
        assert_eq!(num_or_dash(f64::NAN, 6, 3), "     -");
        assert_eq!(num_or_dash(f64::INFINITY, 0, 4), "-");
        assert_eq!(num_or_dash(1.23456, 6, 3), " 1.235");
        assert_eq!(num_or_dash(-0.5, 0, 4), "-0.5000");
        let s = RunSummary {
            title: "t".into(),
            scenario_source: "s".into(),
            seed: 1,
            n_samples: 10,
            warning: String::new(),
            methods: vec![method("ls", 10, stats(10, 1.5)), method("zhao", 0, stats(0, f64::NAN))],
            sample_flags: Vec::new(),
            calibration: String::new(),
            files: Vec::new(),
        };
        let text = one_screen_summary(&s, Path::new("out"), 0.1);
        assert!(!text.contains("NaN"), "{text}");
        let row = |m: &str| text.lines().find(|l| l.starts_with(m)).unwrap_or_else(|| panic!("{text}"));
        let (good, empty) = (row("ls "), row("zhao "));
        assert!(good.contains("1.500") && !empty.contains("1.500"), "{text}");
        // Five statistics, each a `-` at the right edge of its column.
        assert_eq!(empty.split_whitespace().filter(|w| *w == "-").count(), 5, "{empty}");
        let bars = |l: &str| l.match_indices('|').map(|(i, _)| i).collect::<Vec<_>>();
        assert_eq!(bars(good), bars(empty), "{text}");
        for (g, e) in good.split('|').zip(empty.split('|')).skip(1).take(2) {
            assert_eq!(g.len(), e.len());
            assert!(e.trim_end().ends_with('-'), "{e:?}");
        }
        assert!(report_markdown(&s).contains("| zhao | 0 | 10 | - | - | - | - | - |"));
    }
}
