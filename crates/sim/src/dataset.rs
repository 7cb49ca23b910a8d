//! Dataset writer: `samples.csv` (one row per sample) and `manifest.json`, both written
//! atomically (temporary name, renamed when complete: a failed or interrupted run leaves no file
//! that looks complete).
//!
//! ## `samples.csv` columns (units in the names; degrees at this boundary)
//!
//! `t_s, utc, v1_v..vN_v, code1..codeN, i11_a, i12_a, .., iN2_a, phi_true_deg, d_true,
//! heading_true_deg, pitch_deg, roll_deg, imu_pitch_deg, imu_roll_deg, mag_heading_deg, sun_azimuth_deg,
//! sun_elevation_deg, sun_zenith_deg, rotation_deg, flags`
//!
//! * `v{i}_v`: the measured voltage of unit i (decoded ADC code, or the analog value with
//!   quantization off); `code{i}`: the 24-bit code; `i{i}{j}_a`: photodiode currents.
//! * `phi_true_deg`: angle of polarization along the body-z boresight at the scan start, in the
//!   body frame (from body x toward body y, `[0, 180)`), the solver's target; `d_true` its degree.
//! * `heading_true_deg` (`[0, 360)`, azimuth of body x), `pitch_deg`, `roll_deg`: the true
//!   attitude at the scan start; `imu_*`: what the IMU reports.
//! * `sun_*`: the sun at the scan start (empty for lab sources).
//! * `rotation_deg`: the nominal heading change since the start (the turntable angle; clockwise
//!   seen from above, so for a level sensor phi grows by the same amount, docs/CONVENTIONS.md).
//! * `flags`: bit set, names in the manifest (`skypol_sensor::Flags` and the simulator's).
//!
//! Floats are written in Rust's shortest round-trip form (currents with an exponent, e.g.
//! `1.83e-8`), so the file is exact and its bytes depend only on the scenario and the seed.

use chrono::{DateTime, SecondsFormat, Utc};
use serde_json::{Value, json};
use skypol_sensor::{Flags, Sensor, SensorParams};
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::columns::{Cell, schema, utc_text, visit_row};
use crate::samples_parquet::ParquetSamplesWriter;
use crate::scenario::sampling::Sampling;
use crate::simulate::{SIM_FLAG_NAMES, SampleRow, SimInput, for_each_block};
use skypol_data::io::{AtomicFile, write_atomic};

/// Format identifier written into the manifest.
pub const FORMAT: &str = "skypol-samples/1";

/// The file format of the samples table (`--format`); the manifest records it as
/// `samples_format` and the file as `samples_file`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SamplesFormat {
    /// `samples.csv` (the default).
    #[default]
    Csv,
    /// `samples.parquet` ([`crate::samples_parquet`]): same columns, typed.
    Parquet,
}

impl SamplesFormat {
    /// Every format, in `--format` order.
    pub const ALL: [SamplesFormat; 2] = [SamplesFormat::Csv, SamplesFormat::Parquet];

    /// The name (`csv`, `parquet`), as `--format` and the manifest spell it.
    pub fn name(self) -> &'static str {
        match self {
            SamplesFormat::Csv => "csv",
            SamplesFormat::Parquet => "parquet",
        }
    }

    /// The samples file's name.
    pub fn file_name(self) -> &'static str {
        match self {
            SamplesFormat::Csv => "samples.csv",
            SamplesFormat::Parquet => "samples.parquet",
        }
    }

    /// The format named `name` (exact, lower case).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.name() == name)
    }
}

/// Why a dataset could not be written.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// A file could not be created, written or renamed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// What was written.
#[derive(Clone, Debug, PartialEq)]
pub struct DatasetSummary {
    /// The samples file: `samples.csv`, or `samples.parquet` when [`DatasetSummary::format`] is
    /// [`SamplesFormat::Parquet`] (the manifest names it as `samples_file`).
    pub samples_path: PathBuf,
    /// The samples file's format.
    pub format: SamplesFormat,
    /// The manifest.
    pub manifest_json: PathBuf,
    /// Number of rows.
    pub n_samples: u64,
    /// Rows with any flag set.
    pub n_flagged: u64,
    /// Count of rows with each flag bit, by name.
    pub flag_counts: Vec<(String, u64)>,
    /// The sampling plan (rate, seed) the rows were simulated with.
    pub sampling: Sampling,
}

/// All flag bits with their names: the sensor's then the simulator's.
pub fn flag_names() -> Vec<(u32, &'static str)> {
    Flags::NAMES.iter().map(|(f, n)| (f.0, *n)).chain(SIM_FLAG_NAMES).collect()
}

/// Column names and units of a dataset for `n_units` units (the CSV header, in order), from the
/// one list of the columns, [`crate::columns::schema`].
pub fn columns(n_units: usize) -> Vec<(String, &'static str)> {
    schema(n_units).into_iter().map(|c| (c.name, c.unit)).collect()
}

/// The CSV header line (with its newline).
pub fn header_line(n_units: usize) -> String {
    let names: Vec<String> = columns(n_units).into_iter().map(|(n, _)| n).collect();
    format!("{}\n", names.join(","))
}

/// Formats one row (with its newline) into `out`. `t0` is the run's start.
///
/// Written by hand rather than through the `csv` crate: every cell is a number, a flag word or
/// an RFC 3339 time (nothing to quote), rows are formatted on the worker threads (each into its
/// line, [`row_line`]) and only joined in order by the writer, and the bytes stay the format
/// `samples.csv` has always had (Rust's shortest round-trip float formatting).
pub fn format_row(row: &SampleRow, t0: DateTime<Utc>, out: &mut String) {
    let mut first = true;
    // Writing to a String cannot fail.
    visit_row(row, t0, |cell| {
        if !first {
            out.push(',');
        }
        first = false;
        let _ = match cell {
            Cell::F64(x) | Cell::OptF64(Some(x)) => write!(out, "{x}"),
            // Currents (~1e-8 A) in exponent form: shorter, still shortest round-trip.
            Cell::F64Exp(x) => write!(out, "{x:e}"),
            Cell::OptF64(None) => Ok(()),
            Cell::U32(x) => write!(out, "{x}"),
            Cell::Utc(t) => {
                out.push_str(&utc_text(t));
                Ok(())
            }
        };
    });
    out.push('\n');
}

/// The sensor's parameters as JSON, with every true error value (SI units and radians, as in
/// `skypol_sensor`; degrees added where the scenario uses them).
pub fn sensor_params_json(p: &SensorParams) -> Value {
    let units: Vec<Value> = p
        .units
        .iter()
        .map(|u| {
            json!({
                "alpha_nominal_deg": [u.alpha_nominal_rad[0].to_degrees(), u.alpha_nominal_rad[1].to_degrees()],
                "alpha_error_deg": [u.alpha_error_rad[0].to_degrees(), u.alpha_error_rad[1].to_degrees()],
                "alpha_true_deg": [u.alpha_true_rad(0).to_degrees(), u.alpha_true_rad(1).to_degrees()],
                "boresight_body": [u.boresight_body.x, u.boresight_body.y, u.boresight_body.z],
                "gain": u.gain,
                "log104": {
                    "scale_error": u.log104.scale_error,
                    "offset_v": u.log104.offset_v,
                    "bias_current_a": u.log104.bias_current_a,
                    "log_conformity": u.log104.log_conformity,
                    "output_noise_v": u.log104.output_noise_v,
                },
            })
        })
        .collect();
    let pd = &p.photodiode;
    let a = &p.adc;
    json!({
        "units": units,
        "fov_half_angle_deg": p.fov_half_angle_rad.to_degrees(),
        "aperture": p.aperture.name(),
        "quadrature_rays": p.quadrature_rays,
        "polarizer": {
            "t_max_knots_nm": p.polarizer.t_max.knots,
            "extinction_ratio_knots_nm": p.polarizer.extinction_ratio.knots.iter()
                .map(|(l, e)| json!([l, if e.is_finite() { json!(e) } else { json!("inf") }]))
                .collect::<Vec<_>>(),
        },
        "photodiode": {
            "responsivity_a_per_w_knots_nm": pd.responsivity_a_per_w.knots,
            "area_m2": pd.area_m2,
            "dark_current_a": pd.dark_current_a,
            "shunt_resistance_ohm": pd.shunt_resistance_ohm,
            "temperature_k": pd.temperature_k,
            "noise_bandwidth_hz": pd.noise_bandwidth_hz,
        },
        "adc": {
            "range": a.range.name(),
            "conversion_rate_hz": a.conversion_rate_hz,
            "noise_rms_v": a.noise_rms_v(),
            "offset_error_v": a.offset_error_v,
            "gain_error": a.gain_error,
            "quantize": a.quantize,
            "lsb_v": a.range.lsb_v(),
        },
        "noise": p.noise,
    })
}

/// The manifest for a run: `extra` (the caller's fields: the resolved scenario, its source, ...)
/// merged with the format, versions, seed, sampling, sensor parameters, columns and flag names.
pub fn manifest(input: &SimInput<'_>, sensor: &Sensor, t0: DateTime<Utc>, extra: Value) -> Value {
    let n_units = sensor.n_units();
    let cols: Vec<Value> = columns(n_units).into_iter().map(|(n, u)| json!({"name": n, "unit": u})).collect();
    let flags: Vec<Value> = flag_names().into_iter().map(|(b, n)| json!({"bit": b, "name": n})).collect();
    let offsets: Vec<f64> = (0..n_units).map(|i| sensor.channel_offset_s(i)).collect();
    let mut m = json!({
        "format": FORMAT,
        "skypol_version": env!("CARGO_PKG_VERSION"),
        "seed": input.sampling.seed,
        "start_utc": t0.to_rfc3339_opts(SecondsFormat::Micros, true),
        "rate_hz": input.sampling.rate_hz,
        "n_samples": input.sampling.n_samples,
        "channel_offsets_s": offsets,
        "sensor": sensor_params_json(sensor.params()),
        "columns": cols,
        "flags": flags,
        "conventions": "docs/CONVENTIONS.md: phi from body x toward body y (counter-clockwise seen from above when level), \
                        heading = azimuth of body x clockwise from north; measured = true + error",
    });
    if let (Value::Object(m), Value::Object(e)) = (&mut m, extra) {
        for (k, v) in e {
            m.insert(k, v);
        }
    }
    m
}

/// Row and flag counts of a table being written (they go into the manifest).
struct FlagTally {
    names: Vec<(u32, &'static str)>,
    counts: Vec<u64>,
    n_flagged: u64,
    n_rows: u64,
}

impl FlagTally {
    fn new() -> Self {
        let names = flag_names();
        Self { counts: vec![0; names.len()], names, n_flagged: 0, n_rows: 0 }
    }

    fn add(&mut self, flags: u32) {
        self.n_rows += 1;
        if flags != 0 {
            self.n_flagged += 1;
            for (c, (bit, _)) in self.counts.iter_mut().zip(&self.names) {
                if flags & bit != 0 {
                    *c += 1;
                }
            }
        }
    }

    fn flag_counts(&self) -> Vec<(String, u64)> {
        self.names.iter().zip(&self.counts).map(|((_, n), c)| (n.to_string(), *c)).collect()
    }
}

/// The rows of `samples.csv` as they are written to `out`: the header first, then each row's
/// line in order, counting the rows and each flag bit (the counts go into the manifest). The one
/// writer of the table: `skypol simulate` ([`write_dataset`]), `skypol run` ([`DatasetWriter`])
/// and [`csv_string`] all stream through it.
pub struct SamplesWriter<W: Write> {
    out: W,
    tally: FlagTally,
}

impl<W: Write> SamplesWriter<W> {
    /// Writes the header for `n_units` units.
    pub fn new(mut out: W, n_units: usize) -> std::io::Result<Self> {
        out.write_all(header_line(n_units).as_bytes())?;
        Ok(Self { out, tally: FlagTally::new() })
    }

    /// Writes one row's line ([`row_line`]) and counts its flags.
    pub fn push(&mut self, line: &str, flags: u32) -> std::io::Result<()> {
        self.out.write_all(line.as_bytes())?;
        self.tally.add(flags);
        Ok(())
    }

    /// Rows written so far.
    pub fn n_rows(&self) -> u64 {
        self.tally.n_rows
    }

    /// Rows with any flag set.
    pub fn n_flagged(&self) -> u64 {
        self.tally.n_flagged
    }

    /// Rows with each flag bit, by name, in [`flag_names`] order.
    pub fn flag_counts(&self) -> Vec<(String, u64)> {
        self.tally.flag_counts()
    }

    /// The output.
    pub fn into_inner(self) -> W {
        self.out
    }
}

/// One row as its `samples.csv` line (with its newline); `t0` is the run's start.
pub fn row_line(row: &SampleRow, t0: DateTime<Utc>) -> String {
    let mut s = String::with_capacity(400);
    format_row(row, t0, &mut s);
    s
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> DatasetError + '_ {
    move |source| DatasetError::Io { path: path.to_path_buf(), source }
}

/// One row made ready for a [`DatasetWriter`] on a worker thread ([`encode_row`]): its CSV line,
/// or the row itself for Parquet (columns are built in order by the writer).
pub enum EncodedRow {
    /// The `samples.csv` line ([`row_line`]).
    Line(String),
    /// The row, for [`SamplesFormat::Parquet`].
    Row(Box<SampleRow>),
}

/// `row` as `format`'s writer takes it (call it in the parallel map of
/// [`crate::simulate::for_each_block`]).
pub fn encode_row(format: SamplesFormat, row: &SampleRow, t0: DateTime<Utc>) -> EncodedRow {
    match format {
        SamplesFormat::Csv => EncodedRow::Line(row_line(row, t0)),
        SamplesFormat::Parquet => EncodedRow::Row(Box::new(row.clone())),
    }
}

enum Sink {
    Csv(SamplesWriter<AtomicFile>),
    Parquet(Box<ParquetSamplesWriter<AtomicFile>>, FlagTally),
}

/// A dataset being written into a folder: `samples.csv` (or `samples.parquet`) streamed row by
/// row (atomically), then `manifest.json` with the row and flag counts ([`DatasetWriter::finish`]).
pub struct DatasetWriter {
    samples_path: PathBuf,
    manifest_json: PathBuf,
    format: SamplesFormat,
    /// The run's start: `None` from [`DatasetWriter::create`] (CSV lines only).
    t0: Option<DateTime<Utc>>,
    sink: Sink,
}

impl DatasetWriter {
    /// Starts `dir/samples.csv` (under a temporary name) for `n_units` units, for CSV lines
    /// ([`DatasetWriter::push`]; rows need the run's start: [`DatasetWriter::create_as`]). The
    /// folder must exist.
    pub fn create(dir: &Path, n_units: usize) -> Result<Self, DatasetError> {
        let mut w = Self::create_as(dir, n_units, SamplesFormat::Csv, DateTime::<Utc>::UNIX_EPOCH)?;
        w.t0 = None;
        Ok(w)
    }

    /// Starts the samples file of `format` in `dir` (under a temporary name) for `n_units` units;
    /// `t0` is the run's start (the Parquet writer formats `utc` from it). The folder must exist.
    pub fn create_as(
        dir: &Path,
        n_units: usize,
        format: SamplesFormat,
        t0: DateTime<Utc>,
    ) -> Result<Self, DatasetError> {
        let samples_path = dir.join(format.file_name());
        let file = AtomicFile::create(&samples_path).map_err(io_err(&samples_path))?;
        let sink = match format {
            SamplesFormat::Csv => {
                Sink::Csv(SamplesWriter::new(file, n_units).map_err(io_err(&samples_path))?)
            }
            SamplesFormat::Parquet => Sink::Parquet(
                Box::new(ParquetSamplesWriter::new(file, n_units, t0).map_err(io_err(&samples_path))?),
                FlagTally::new(),
            ),
        };
        Ok(Self { manifest_json: dir.join("manifest.json"), samples_path, format, t0: Some(t0), sink })
    }

    /// The samples file's format.
    pub fn format(&self) -> SamplesFormat {
        self.format
    }

    /// Writes one row's CSV line ([`row_line`]) and counts its flags (a CSV dataset only; use
    /// [`DatasetWriter::push_encoded`] for any format).
    pub fn push(&mut self, line: &str, flags: u32) -> Result<(), DatasetError> {
        match &mut self.sink {
            Sink::Csv(w) => w.push(line, flags).map_err(io_err(&self.samples_path)),
            Sink::Parquet(..) => Err(io_err(&self.samples_path)(std::io::Error::other(
                "a CSV line was pushed into a Parquet dataset (use push_encoded)",
            ))),
        }
    }

    /// Writes one row made by [`encode_row`] and counts its flags.
    pub fn push_encoded(&mut self, row: &EncodedRow, flags: u32) -> Result<(), DatasetError> {
        let path = &self.samples_path;
        match (&mut self.sink, row) {
            (Sink::Csv(w), EncodedRow::Line(line)) => w.push(line, flags).map_err(io_err(path)),
            (Sink::Csv(w), EncodedRow::Row(r)) => match self.t0 {
                Some(t0) => w.push(&row_line(r, t0), flags).map_err(io_err(path)),
                None => Err(io_err(path)(std::io::Error::other(
                    "a row was pushed into a dataset created without the run's start (use create_as)",
                ))),
            },
            (Sink::Parquet(w, tally), EncodedRow::Row(r)) => {
                tally.add(flags);
                w.push(r).map_err(io_err(path))
            }
            (Sink::Parquet(..), EncodedRow::Line(_)) => Err(io_err(path)(std::io::Error::other(
                "a CSV line was pushed into a Parquet dataset (encode rows with encode_row)",
            ))),
        }
    }

    /// Rows written so far.
    pub fn n_rows(&self) -> u64 {
        match &self.sink {
            Sink::Csv(w) => w.n_rows(),
            Sink::Parquet(_, t) => t.n_rows,
        }
    }

    /// Keeps the samples written so far (a CSV dataset only) as `path` instead of committing
    /// them (an interrupted run that can be resumed, `crate::resume`). A Parquet dataset cannot be
    /// continued: its temporary file is removed and `Ok(false)` returned.
    pub fn keep_as(self, path: &Path) -> Result<bool, DatasetError> {
        match self.sink {
            Sink::Csv(rows) => {
                rows.into_inner().keep_as(path).map_err(io_err(path))?;
                Ok(true)
            }
            Sink::Parquet(..) => Ok(false),
        }
    }

    /// Commits the samples file, then writes `manifest.json`: [`manifest`] of the run with
    /// `extra`, the samples file and format (`samples_file`, `samples_format`) and the row and
    /// flag counts (`n_flagged`, `flag_counts`).
    pub fn finish(
        self,
        input: &SimInput<'_>,
        t0: DateTime<Utc>,
        extra: Value,
    ) -> Result<DatasetSummary, DatasetError> {
        let Self { samples_path, manifest_json, format, sink, .. } = self;
        let (n_samples, n_flagged, flag_counts) = match sink {
            Sink::Csv(rows) => {
                let counts = (rows.n_rows(), rows.n_flagged(), rows.flag_counts());
                rows.into_inner().commit().map_err(io_err(&samples_path))?;
                counts
            }
            Sink::Parquet(w, tally) => {
                w.finish().and_then(AtomicFile::commit).map_err(io_err(&samples_path))?;
                (tally.n_rows, tally.n_flagged, tally.flag_counts())
            }
        };
        // A folder reused with --force may hold the other format's samples file from an earlier
        // run: remove it, so the folder holds exactly the table its manifest names.
        for other in SamplesFormat::ALL.into_iter().filter(|f| *f != format) {
            let stale = samples_path.with_file_name(other.file_name());
            if stale.is_file() {
                std::fs::remove_file(&stale).map_err(io_err(&stale))?;
            }
        }
        let mut m = manifest(input, input.sensor, t0, extra);
        if let Value::Object(o) = &mut m {
            o.insert("samples_file".into(), json!(format.file_name()));
            o.insert("samples_format".into(), json!(format.name()));
            o.insert("n_flagged".into(), json!(n_flagged));
            o.insert(
                "flag_counts".into(),
                Value::Object(flag_counts.iter().map(|(n, c)| (n.clone(), json!(c))).collect()),
            );
        }
        let text = serde_json::to_string_pretty(&m).unwrap_or_default() + "\n";
        write_atomic(&manifest_json, text.as_bytes()).map_err(io_err(&manifest_json))?;
        Ok(DatasetSummary {
            samples_path,
            format,
            manifest_json,
            n_samples,
            n_flagged,
            flag_counts,
            sampling: input.sampling,
        })
    }
}

/// Streams the run into `dir/samples.csv`, then writes `dir/manifest.json` (with the row and
/// flag counts added to `extra`). `progress(n)` is called with the number of rows written so far
/// after each block. The folder must exist.
pub fn write_dataset(
    dir: &Path,
    input: &SimInput<'_>,
    t0: DateTime<Utc>,
    extra: Value,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<DatasetSummary, DatasetError> {
    write_dataset_as(dir, input, t0, SamplesFormat::Csv, extra, progress)
}

/// [`write_dataset`] in `format` (`samples.csv` or `samples.parquet`).
pub fn write_dataset_as(
    dir: &Path,
    input: &SimInput<'_>,
    t0: DateTime<Utc>,
    format: SamplesFormat,
    extra: Value,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<DatasetSummary, DatasetError> {
    let mut dataset = DatasetWriter::create_as(dir, input.sensor.n_units(), format, t0)?;
    for_each_block(
        input,
        |row| (encode_row(format, row, t0), row.flags),
        |_, block| {
            for (row, flags) in &block {
                dataset.push_encoded(row, *flags)?;
            }
            progress(dataset.n_rows());
            Ok(())
        },
    )?;
    dataset.finish(input, t0, extra)
}

/// A whole run's `samples.csv` in memory (for tests and short runs).
pub fn csv_string(input: &SimInput<'_>, t0: DateTime<Utc>) -> String {
    // Writing to a Vec cannot fail.
    let Ok(mut rows) = SamplesWriter::new(Vec::new(), input.sensor.n_units()) else {
        return String::new();
    };
    let _ = for_each_block(
        input,
        |row| (row_line(row, t0), row.flags),
        |_, block| block.iter().try_for_each(|(line, flags)| rows.push(line, *flags)),
    );
    String::from_utf8(rows.into_inner()).unwrap_or_default()
}
