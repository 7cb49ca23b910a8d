//! `skypol run`: one scenario end to end; also `skypol simulate`'s dataset alone
//! ([`simulate_scenario`], through the same writer, [`crate::dataset::DatasetWriter`]) and the
//! whole validation every verb runs ([`Scenario::validate`]).
//!
//! ```text
//! scenario --validate--> sky (+ clouds), sensor, motion, sampling
//!   [calibration phase: turntable under the lab source -> calib.json; crate::calibration_phase]
//!   navigation phase: simulate (parallel, per-sample seeds) --stream--> samples.csv
//!                     --in order--> solve (every method) -> heading -> navigation.csv
//!   -> summary.json, report.md, PNG plots
//! ```
//!
//! * Everything is validated before anything is written: a bad scenario leaves no output.
//! * The simulation streams in blocks ([`crate::simulate::for_each_block`]): memory stays flat in
//!   the run's duration except for the error series kept for the statistics and plots (8 bytes per
//!   sample and method; plots are decimated).
//! * The navigation sees only what real hardware gives (voltages, the IMU's pitch and roll, the
//!   time and place for the sun) plus, for the statistics, the truth.
//! * Every sample resolves the 180-deg ambiguity with the modeled magnetometer's reading (a
//!   column of `samples.csv`, `mag_heading_deg`; bias and noise in `[motion]`,
//!   [`crate::motion::Magnetometer`]), never with the truth ([`observation_of`]): following the
//!   previous heading alone locks onto the wrong alternative after a stretch of bad angles
//!   (thick cloud at the zenith, night). The summaries count the headings that took the wrong
//!   alternative.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use glam::DVec3;
use skypol_solver::{Method, PolOpUnit};

use crate::calibration_phase::CalibOutcome;
use crate::dataset::{self, DatasetError, DatasetWriter, SamplesFormat, encode_row};
use crate::report::{self, MethodSummary, RunSummary};
use crate::scenario::Scenario;
use crate::scenario::prepare;
use crate::simulate::{SimInput, for_each_block};
use skypol_data::InputError;
use skypol_data::io::{AtomicFile, OutDirError, OutDirPolicy, prepare_out_dir, write_atomic};
use skypol_nav::navigate::{NavConfig, Navigator, Observation};

/// What the navigation sees of one simulated sample: the [`Observation`] (voltages, the IMU's
/// pitch and roll, the sun from SPA for the time and place; the truth only in the fields the
/// statistics read, `heading_true_rad` and `phi_true_rad`) and the magnetometer's heading, the
/// compass that resolves the 180-deg ambiguity. No estimate depends on the truth fields.
pub fn observation_of(row: &crate::simulate::SampleRow) -> (Observation, Option<f64>) {
    let (ip, ir) = row.imu_pitch_roll_rad;
    let obs = Observation {
        t_s: row.t_s,
        voltages_v: row.sample.volts_v.clone(),
        sun_world: row.sun.map_or(DVec3::NEG_Z, |s| s.dir_world()),
        pitch_imu_rad: ip,
        roll_imu_rad: ir,
        heading_true_rad: Some(row.hpr_rad[0]),
        phi_true_rad: row.sample.phi_true_rad.is_finite().then_some(row.sample.phi_true_rad),
    };
    (obs, Some(row.mag_heading_rad))
}

/// Set when the user asks the run to stop (Ctrl-C, SIGTERM: the CLI's signal handler calls
/// [`request_interrupt`]).
static INTERRUPT: AtomicBool = AtomicBool::new(false);

/// Asks every running [`run_scenario`] to stop after the block it is writing
/// ([`RunError::Interrupted`]). Async-signal-safe (one atomic store).
pub fn request_interrupt() {
    INTERRUPT.store(true, Ordering::SeqCst);
}

/// Whether [`request_interrupt`] was called.
pub fn interrupt_requested() -> bool {
    INTERRUPT.load(Ordering::SeqCst)
}

/// Withdraws a stop asked for with [`request_interrupt`], so that the next [`run_scenario`] of
/// this process runs (a caller that goes on after an interrupted run, e.g. the Python package).
pub fn clear_interrupt() {
    INTERRUPT.store(false, Ordering::SeqCst);
}

/// Progress reporting for long stages (the CLI shows bars; tests pass [`NoProgress`]).
pub trait Progress: Sync {
    /// A stage with `total` steps begins.
    fn start(&self, stage: &str, total: u64);
    /// `done` steps of the current stage are complete.
    fn set(&self, done: u64);
    /// The current stage is finished.
    fn finish(&self);
}

/// No progress output.
pub struct NoProgress;

impl Progress for NoProgress {
    fn start(&self, _: &str, _: u64) {}
    fn set(&self, _: u64) {}
    fn finish(&self) {}
}

/// Options of a run that are not part of the scenario.
pub struct RunOptions<'a> {
    /// What to do with an existing output folder.
    pub policy: OutDirPolicy,
    /// Replaces `sampling.seed` when given (`--seed`).
    pub seed: Option<u64>,
    /// Progress sink.
    pub progress: &'a dyn Progress,
    /// A single `skypol run`: interrupted, it keeps its complete blocks, and with
    /// [`OutDirPolicy::Resume`] it continues from them ([`crate::resume`]). Off for a sweep's runs
    /// and `skypol simulate`, which restart an interrupted run.
    pub resumable: bool,
}

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scenario (or a file it names) is invalid; nothing was written.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The output folder cannot be used.
    #[error(transparent)]
    OutDir(#[from] OutDirError),
    /// Writing an output failed.
    #[error("cannot write `{path}`: {message}")]
    Write {
        /// The file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// The run was asked to stop ([`request_interrupt`]); the block being written was finished,
    /// then every file of this run not yet complete was removed (its temporary `.NAME.partial`
    /// files, and `calib.json` written before the navigation), except, for a resumable run
    /// ([`RunOptions::resumable`]), the samples of its complete blocks and their checkpoint
    /// (`kept`; [`crate::resume`]).
    #[error(
        "interrupted after {rows_done} of {n_samples} samples; {}",
        if *kept { "its complete blocks were kept for --resume" } else { "the partial files of this run were removed" }
    )]
    Interrupted {
        /// Samples written before the stop.
        rows_done: u64,
        /// Samples of the whole run.
        n_samples: u64,
        /// Whether the `rows_done` samples were kept, so that `--resume` continues from there.
        kept: bool,
    },
}

impl From<DatasetError> for RunError {
    fn from(e: DatasetError) -> Self {
        match e {
            DatasetError::Io { path, source } => RunError::Write { path, message: source.to_string() },
        }
    }
}

pub(crate) fn write_err(path: &Path) -> impl Fn(std::io::Error) -> RunError + '_ {
    move |e| RunError::Write { path: path.to_path_buf(), message: e.to_string() }
}

impl Scenario {
    /// The whole validation every verb runs on the scenario it is given (`skypol check`, `run`,
    /// `simulate`, `render`): every section, then the scenario built once ([`prepare`]), or, with
    /// a `[sweep]`, every expanded run built with its own seed. Nothing is written.
    ///
    /// Defined here, beside the verbs, rather than in `crate::scenario`: expanding the sweep
    /// (`crate::sweep`) builds on the scenario types, so the scenario module cannot call it
    /// without a module cycle.
    pub fn validate(&self, source: &str) -> Result<(), InputError> {
        if self.sweep.is_some() {
            self.validate_sections(source)?;
            for run in crate::sweep::expand(self, source, self.sampling.seed)? {
                prepare(&run.scenario, source, Some(run.seed))?;
            }
            return Ok(());
        }
        prepare(self, source, None).map(|_| ())
    }
}

/// What a dataset's manifest records of the scenario: the resolved scenario and where it came from.
fn manifest_scenario(scenario: &Scenario, source: &str) -> serde_json::Value {
    serde_json::json!({ "scenario_source": source, "scenario": scenario })
}

/// `skypol simulate`: the scenario's samples into `out_dir/samples.csv` and
/// `out_dir/manifest.json` (the same writer and manifest as [`run_scenario`]'s), nothing else.
/// Progress counts rows.
pub fn simulate_scenario(
    scenario: &Scenario,
    source: &str,
    out_dir: &Path,
    opts: &RunOptions<'_>,
) -> Result<dataset::DatasetSummary, RunError> {
    simulate_scenario_as(scenario, source, out_dir, opts, SamplesFormat::Csv)
}

/// [`simulate_scenario`] with the samples in `format` (`samples.csv` or `samples.parquet`).
pub fn simulate_scenario_as(
    scenario: &Scenario,
    source: &str,
    out_dir: &Path,
    opts: &RunOptions<'_>,
    format: SamplesFormat,
) -> Result<dataset::DatasetSummary, RunError> {
    let prep = prepare(scenario, source, opts.seed)?;
    prepare_out_dir(out_dir, opts.policy)?;
    let input = SimInput::of(&prep);
    let n = prep.sampling.n_samples;
    let t0 = prep.t0_utc;
    opts.progress.start("simulate", n);
    // As `dataset::write_dataset_as`, and a stop asked for ([`request_interrupt`]) ends the
    // simulation after the block being written; the temporary samples file goes with its writer.
    let mut samples = DatasetWriter::create_as(out_dir, input.sensor.n_units(), format, t0)?;
    for_each_block(
        &input,
        |row| (encode_row(format, row, t0), row.flags),
        |start, block| -> Result<(), RunError> {
            for (row, flags) in &block {
                samples.push_encoded(row, *flags)?;
            }
            let done = start + block.len() as u64;
            opts.progress.set(done);
            if interrupt_requested() && done < n {
                return Err(RunError::Interrupted { rows_done: done, n_samples: n, kept: false });
            }
            Ok(())
        },
    )?;
    opts.progress.finish();
    Ok(samples.finish(&input, t0, manifest_scenario(scenario, source))?)
}

/// The installation angles the solver assumes: the sensor's nominal ones (what a user of the real
/// hardware knows before calibration).
pub fn nominal_units(sensor: &skypol_sensor::Sensor) -> Vec<PolOpUnit> {
    sensor
        .params()
        .units
        .iter()
        .map(|u| {
            PolOpUnit::from_deg(u.alpha_nominal_rad[0].to_degrees(), u.alpha_nominal_rad[1].to_degrees())
        })
        .collect()
}

/// A field with no light (the inner field of the cloud layer used only to chart the clouds).
struct Dark(skypol_polar::SpectralBands);

impl skypol_polar::LightField for Dark {
    fn bands(&self) -> &skypol_polar::SpectralBands {
        &self.0
    }
    fn eval(&self, _t: f64, view: DVec3, s_out: &mut [glam::DVec4]) -> DVec3 {
        s_out.fill(glam::DVec4::ZERO);
        skypol_polar::perpendicular_basis(view)
    }
}

/// One navigation (nominal or calibrated) streamed sample by sample: rows to its CSV, errors into
/// constant-memory statistics, every `stride`-th error into the plot series.
struct NavStream {
    navigator: Navigator,
    path: PathBuf,
    writer: report::NavCsvWriter<AtomicFile>,
    accs: Vec<report::MethodAccumulator>,
    /// Per method: (t, heading error deg), (t, phi error deg).
    plot: Vec<PlotSeries>,
}

impl NavStream {
    fn new(navigator: Navigator, path: PathBuf, calibrated: bool) -> Result<Self, RunError> {
        let file = AtomicFile::create(&path).map_err(write_err(&path))?;
        let writer = report::NavCsvWriter::new(file)
            .map_err(|e| RunError::Write { path: path.clone(), message: e.to_string() })?;
        let methods = navigator.config().methods.clone();
        let accs = methods.iter().map(|m| report::MethodAccumulator::new(*m, calibrated)).collect();
        let plot = vec![(Vec::new(), Vec::new()); methods.len()];
        Ok(Self { navigator, path, writer, accs, plot })
    }

    fn push(&mut self, obs: &Observation, compass_rad: Option<f64>, sampled: bool) -> Result<(), RunError> {
        let rows = self.navigator.push_with_compass(obs, compass_rad);
        let methods = &self.navigator.config().methods;
        for (((m, r), acc), plot) in methods.iter().zip(&rows).zip(&mut self.accs).zip(&mut self.plot) {
            self.writer
                .write_row(*m, r)
                .map_err(|e| RunError::Write { path: self.path.clone(), message: e.to_string() })?;
            acc.push(r);
            if sampled {
                if let Some(e) = r.heading_err_rad {
                    plot.0.push((r.t_s, e.to_degrees()));
                }
                if let Some(e) = r.phi_err_rad {
                    plot.1.push((r.t_s, e.to_degrees()));
                }
            }
        }
        Ok(())
    }

    /// Commits the CSV; returns the summaries and the plot series.
    fn finish(self) -> Result<(Vec<MethodSummary>, Vec<PlotSeries>), RunError> {
        let path = self.path;
        let file = self
            .writer
            .finish()
            .map_err(|e| RunError::Write { path: path.clone(), message: e.to_string() })?;
        file.commit().map_err(write_err(&path))?;
        Ok((self.accs.iter().map(|a| a.summary()).collect(), self.plot))
    }
}

/// One method's error series (for plots), decimated to at most this many points.
const PLOT_POINTS: usize = 4000;

/// Runs a scenario end to end into `out_dir`. Returns the summary (also written as `summary.json`).
pub fn run_scenario(
    scenario: &Scenario,
    source: &str,
    out_dir: &Path,
    opts: &RunOptions<'_>,
) -> Result<RunSummary, RunError> {
    run_scenario_as(scenario, source, out_dir, opts, SamplesFormat::Csv)
}

/// [`run_scenario`] with the samples table in `format` (`samples.csv` or `samples.parquet`; the
/// navigation tables stay CSV, docs/DATA.md).
pub fn run_scenario_as(
    scenario: &Scenario,
    source: &str,
    out_dir: &Path,
    opts: &RunOptions<'_>,
    format: SamplesFormat,
) -> Result<RunSummary, RunError> {
    let prep = prepare(scenario, source, opts.seed)?;
    let resumable = opts.resumable && format == SamplesFormat::Csv;
    if opts.policy != OutDirPolicy::Resume || !resumable {
        // Not resuming: what an interrupted run kept does not count, the run restarts.
        crate::resume::remove_kept(out_dir).map_err(write_err(out_dir))?;
    }
    prepare_out_dir(out_dir, opts.policy)?;
    let run_key = crate::resume::key(&manifest_scenario(scenario, source), prep.sampling.seed, format.name());
    let kept = if opts.policy == OutDirPolicy::Resume && resumable {
        crate::resume::load(
            out_dir,
            &run_key,
            &dataset::header_line(prep.sensor.n_units()),
            prep.sensor.n_units(),
            prep.sampling.n_samples,
            crate::simulate::BLOCK_SAMPLES,
        )?
    } else {
        None
    };
    // Test hook (hidden): request the interrupt after this many blocks of the navigation phase.
    let interrupt_after_blocks: Option<u64> =
        std::env::var("SKYPOL_TEST_INTERRUPT_AFTER_BLOCKS").ok().and_then(|v| v.parse().ok());
    let methods = Method::ALL.to_vec();
    let n_units = prep.sensor.n_units();
    let nav_cfg = NavConfig {
        units: nominal_units(&prep.sensor),
        biases_v: vec![0.0; n_units],
        methods: methods.clone(),
        // The magnetometer decides from the first sample on.
        initial_prior_rad: None,
    };
    let calib = match &scenario.calibration {
        Some(c) => {
            opts.progress.start("calibrate (turntable)", 1);
            let out = crate::calibration_phase::run_calibration(
                c,
                source,
                &prep.sensor,
                prep.light.as_ref(),
                &prep.sun,
                prep.t0_unix_s,
                prep.sampling.seed,
            )?;
            opts.progress.finish();
            Some(out)
        }
        None => None,
    };
    if interrupt_requested() {
        return Err(RunError::Interrupted { rows_done: 0, n_samples: prep.sampling.n_samples, kept: false });
    }
    let mut calibration_line = String::new();
    let mut files = Vec::new();
    let mut cal_navigator = None;
    let drift_note = calib.as_ref().map(|c| c.drift_note.clone()).unwrap_or_default();
    let calib = calib.map(|c| c.outcome);
    match &calib {
        Some(CalibOutcome::Converged(file)) => {
            let path = out_dir.join("calib.json");
            file.save(&path).map_err(write_err(&path))?;
            files.push("calib.json".to_string());
            let stop = file.stop_reason.clone().unwrap_or_default();
            let n_iter = file.indicator_history.len();
            let max_eps = file
                .installation_errors_deg
                .iter()
                .flatten()
                .flat_map(|a| a.iter())
                .fold(0.0f64, |m, x| m.max(x.abs()));
            calibration_line = format!(
                "converged ({stop}) after {n_iter} iterations; largest installation error found {max_eps:.3} deg; \
                 biases {} mV (calib.json)",
                file.biases_v.iter().map(|b| format!("{:.2}", b * 1e3)).collect::<Vec<_>>().join(", ")
            );
            cal_navigator = Some(Navigator::new(NavConfig {
                units: file.solver_units(),
                biases_v: file.biases_v.clone(),
                ..nav_cfg.clone()
            }));
            files.push("navigation_calibrated.csv".to_string());
        }
        Some(CalibOutcome::Failed(why)) => {
            calibration_line = format!("did not converge: {why}; navigation uses the nominal angles only");
        }
        None => {}
    }
    if !drift_note.is_empty() {
        calibration_line.push_str(&format!("; {drift_note}"));
    }
    let mut nominal = NavStream::new(Navigator::new(nav_cfg), out_dir.join("navigation.csv"), false)?;
    let mut calibrated = match cal_navigator {
        Some(nav) => Some(NavStream::new(nav, out_dir.join("navigation_calibrated.csv"), true)?),
        None => None,
    };
    let input = SimInput::of(&prep);

    // The cloud field alone (over a dark inner field) to chart the cloud along the boresight.
    let clouds = match &scenario.clouds {
        Some(c) => Some(
            skypol_sky::CloudLayer::new(Dark(prep.light.bands().clone()), prep.sun.clone(), c.to_params())
                .map_err(|e| InputError::new(source, "clouds", "", e.to_string()))?,
        ),
        None => None,
    };
    let mut zenith_tau: Vec<(f64, f64)> = Vec::new();
    let mut samples = DatasetWriter::create_as(out_dir, n_units, format, prep.t0_utc)?;
    let mut checkpoint = if resumable {
        let ck = crate::resume::CheckpointWriter::create(out_dir, &run_key)
            .map_err(write_err(&out_dir.join(crate::resume::CHECKPOINT)))?;
        Some(ck)
    } else {
        None
    };
    let mut zenith_dop: Vec<(f64, f64)> = Vec::new();
    let n = prep.sampling.n_samples;
    let stride = (n as usize).div_ceil(PLOT_POINTS).max(1);
    let t0 = prep.t0_utc;
    opts.progress.start("simulate + navigate", n);
    // One sample into the navigations, the plots and the checkpoint.
    let mut feed = |r: &crate::resume::FedRow| -> Result<(), RunError> {
        let sampled = (r.index as usize).is_multiple_of(stride);
        nominal.push(&r.obs, r.compass_rad, sampled)?;
        if let Some(c) = calibrated.as_mut() {
            c.push(&r.obs, r.compass_rad, sampled)?;
        }
        if sampled {
            zenith_dop.push((r.obs.t_s, r.d_true));
        }
        if let Some(t) = r.tau {
            zenith_tau.push((r.obs.t_s, t));
        }
        if let Some(ck) = checkpoint.as_mut() {
            ck.push(r).map_err(write_err(ck.path()))?;
        }
        Ok(())
    };
    // A resumed run: the kept blocks, as they were simulated, then the missing ones.
    let mut first = 0;
    if let Some(k) = &kept {
        for (line, r) in k.lines.iter().zip(&k.rows) {
            samples.push(line, r.flags)?;
            feed(r)?;
        }
        first = k.rows.len() as u64;
        opts.progress.set(first);
    }
    drop(kept);
    let mut blocks_done = 0u64;
    let streamed = crate::simulate::for_each_block_from(
        &input,
        first,
        |row| {
            let line = encode_row(format, row, t0);
            let (obs, compass_rad) = observation_of(row);
            // Cloud optical thickness along the boresight, for the decimated chart only.
            let tau = match &clouds {
                Some(layer) if (row.index as usize).is_multiple_of(stride) => {
                    let [h, p, r] = row.hpr_rad;
                    let b = skypol_polar::attitude::from_heading_pitch_roll(h, p, r) * DVec3::Z;
                    Some(layer.optical_thickness_along(prep.t0_unix_s + row.t_s, b))
                }
                _ => None,
            };
            let fed = crate::resume::FedRow {
                obs,
                compass_rad,
                flags: row.flags,
                d_true: row.sample.d_true,
                index: row.index,
                tau,
            };
            (line, fed)
        },
        |start, block| -> Result<(), RunError> {
            for (line, fed) in &block {
                samples.push_encoded(line, fed.flags)?;
                feed(fed)?;
            }
            let done = start + block.len() as u64;
            opts.progress.set(done);
            blocks_done += 1;
            if interrupt_after_blocks == Some(blocks_done) {
                request_interrupt();
            }
            if interrupt_requested() && done < n {
                return Err(RunError::Interrupted { rows_done: done, n_samples: n, kept: false });
            }
            Ok(())
        },
    );
    if let Err(mut e) = streamed {
        // The temporary files are removed as their writers are dropped; calib.json, complete
        // but of a run that is not, goes too, so a rerun finds the folder as it was (it is
        // recomputed on --resume). A resumable run keeps its samples and checkpoint.
        drop((nominal, calibrated));
        if let (RunError::Interrupted { kept, .. }, Some(ck)) = (&mut e, checkpoint.take()) {
            let [samples_kept, ck_kept] = crate::resume::kept_paths(out_dir);
            if samples.keep_as(&samples_kept)? {
                ck.keep(out_dir).map_err(write_err(&ck_kept))?;
                *kept = true;
            }
        } else {
            drop((samples, checkpoint));
        }
        if files.iter().any(|f| f == "calib.json") {
            let path = out_dir.join("calib.json");
            std::fs::remove_file(&path).map_err(write_err(&path))?;
        }
        return Err(e);
    }
    // Complete: the checkpoint's temporary goes, and what an interrupted run kept.
    drop(checkpoint);
    crate::resume::remove_kept(out_dir).map_err(write_err(out_dir))?;
    opts.progress.finish();
    let dataset = samples.finish(&input, t0, manifest_scenario(scenario, source))?;

    let (mut method_summaries, nominal_plot) = nominal.finish()?;
    let calibrated_plot = match calibrated {
        Some(c) => {
            let (sums, plot) = c.finish()?;
            method_summaries.extend(sums);
            Some(plot)
        }
        None => None,
    };
    let mut produced = vec![format.file_name().to_string(), "manifest.json".into(), "navigation.csv".into()];
    produced.append(&mut files);
    let mut files = produced;
    files.extend(crate::run_figures::write_plots(
        out_dir,
        &methods,
        &nominal_plot,
        calibrated_plot.as_deref(),
        &zenith_dop,
        clouds.is_some().then_some(zenith_tau.as_slice()),
    )?);
    files.extend(crate::run_figures::write_snapshots(out_dir, &prep, scenario)?);
    files.push("summary.json".into());
    files.push("report.md".into());

    let summary = RunSummary {
        title: scenario.title.clone().unwrap_or_else(|| "untitled scenario".into()),
        scenario_source: source.to_string(),
        seed: prep.sampling.seed,
        n_samples: n as usize,
        warning: match (&calib, report::usable_warning(&method_summaries)) {
            (Some(CalibOutcome::Failed(_)), w) if w.is_empty() => {
                "WARNING: the calibration phase failed; only the nominal navigation is reported".into()
            }
            (Some(CalibOutcome::Failed(_)), w) => format!("{w}; the calibration phase failed"),
            // The calibration's procedure was too long for its accuracy (the sky's drift).
            (_, w) if drift_note.starts_with("WARNING") && w.is_empty() => {
                "WARNING: the calibration's installation errors are biased by the sky's drift (see Calibration)".into()
            }
            (_, w) if drift_note.starts_with("WARNING") => {
                format!("{w}; the calibration is biased by the sky's drift (see Calibration)")
            }
            (_, w) => w,
        },
        methods: method_summaries,
        sample_flags: dataset
            .flag_counts
            .into_iter()
            .filter(|(_, c)| *c > 0)
            .map(|(name, c)| (name, c as usize))
            .collect(),
        calibration: calibration_line,
        files,
    };
    let json_path = out_dir.join("summary.json");
    let json = serde_json::to_string_pretty(&summary).unwrap_or_default() + "\n";
    write_atomic(&json_path, json.as_bytes()).map_err(write_err(&json_path))?;
    let md_path = out_dir.join("report.md");
    write_atomic(&md_path, report::report_markdown(&summary).as_bytes()).map_err(write_err(&md_path))?;
    Ok(summary)
}

/// One method's decimated (t, heading error deg) and (t, phi error deg) series.
pub(crate) type PlotSeries = (Vec<(f64, f64)>, Vec<(f64, f64)>);

#[cfg(test)]
#[path = "run_tests.rs"]
mod tests;
