//! `skypol heading LOG.csv --site LAT,LON[,ALT_M] (--utc-column COL | --start-utc T)
//! [--pitch-column P --roll-column R] [--calib CALIB.json | --nominal-deg A11,A12,... | --sensor PRESET|FILE]
//! [--method ls] [--compass-column C | --initial-heading-deg H] [--truth-column COL]
//! --out HEADING.csv [--summary FILE.json]`: the heading of every sample of a sensor log.
//!
//! The chain is the one `skypol run` uses, not a copy: the samples reader
//! ([`skypol_data::samples`], streamed in blocks: memory flat in the log's length), the bias
//! subtraction and the angle of polarization, then the heading with the exact tilt model
//! ([`skypol_nav::Navigator`] and `skypol_nav::heading`), with the sun from NREL SPA at each
//! sample's time ([`skypol_sky::SunTrack`] over the log's span plus 1 s, the span `run` gives its
//! track; a first pass reads only the time column).
//!
//! * Time: `--start-utc T` plus the `t_s` column, or an RFC 3339 `--utc-column` (then `t_s`, if
//!   present, is only used for the continuity of the prior). A `--utc-column` cell that is not an
//!   RFC 3339 date-time with offset in SPA's years is a bad cell like any other (`--bad-rows`: the
//!   error lists it with its line and column; `skip` drops the row; `report` keeps it without a
//!   sun or heading, note `no usable time (bad_input)`).
//! * Installation angles: `--calib` over `--nominal-deg` over `--sensor` (a preset's or a sensor
//!   file's nominal angles, as `solve`) over the default nominal layout.
//! * Tilt: `--pitch-column`, `--roll-column` in degrees (the IMU's, docs/CONVENTIONS.md); both or
//!   neither (then level).
//! * The 180-deg ambiguity: by the `--compass-column` (degrees, azimuth of body x) when given (a
//!   coarse magnetometer heading decides); otherwise by continuity, the previous heading when at
//!   most `skypol_nav::navigate::MAX_PRIOR_GAP_S` old, seeded by `--initial-heading-deg`. A row where
//!   neither decides is flagged `ambiguous = 1` and carries both candidates (`heading_deg`,
//!   `heading_alt_deg`).
//! * Output columns: `t_s` (or `sample`), `phi_deg`, `d`, `solve_flags` (with `bad_input` for a row
//!   kept by `--bad-rows report`), `sun_azimuth_deg`, `sun_elevation_deg`, `heading_deg` ([0, 360),
//!   empty when not computable), `heading_alt_deg` (ambiguous rows only), `ambiguous`, `weak`, and
//!   with `--truth-column` `heading_err_deg` (estimate - truth, wrapped to [-180, 180)), with a
//!   `phi_true_deg` column `phi_err_deg` (estimate - truth, wrapped to [-90, 90)), then `note`.
//!   docs/DATA.md has the dictionary.

use std::path::PathBuf;

use anyhow::Context;
use skypol_data::CsvTable;
use skypol_data::calibfile::CalibFile;
use skypol_data::io::AtomicFile;
use skypol_data::samples::{SampleBlock, SampleReader};
use skypol_nav::navigate::{NavConfig, Navigator, Observation};
use skypol_nav::{ErrorAccumulator, ambiguous_alternative_rad};
use skypol_solver::{Method, PolOpUnit};

use crate::errors::bad_input;
use crate::run::num_or_dash;
use crate::samples_arg::{ReaderArgs, bad_rows_note, nominal_units};
use crate::site_arg::{BLOCK_ROWS, SiteArgs, SiteTime, row_unix_s, sun_track};

/// Arguments of `skypol heading`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Sensor log CSV with v1_v..vN_v (or _mv) and the time, tilt, compass columns named below.
    pub samples: PathBuf,
    /// The site and the time of each row (`--site` is required).
    #[command(flatten)]
    pub when: SiteArgs,
    /// Column with the IMU pitch, degrees.
    #[arg(long, requires = "roll_column")]
    pub pitch_column: Option<String>,
    /// Column with the IMU roll, degrees.
    #[arg(long, requires = "pitch_column")]
    pub roll_column: Option<String>,
    /// Column with a coarse compass heading (degrees, azimuth of body x) that resolves the 180-deg
    /// ambiguity.
    #[arg(long, conflicts_with = "initial_heading_deg")]
    pub compass_column: Option<String>,
    /// A coarse heading for the first sample (degrees); later samples follow the previous heading.
    #[arg(long, allow_hyphen_values = true)]
    pub initial_heading_deg: Option<f64>,
    /// Column with a reference heading (degrees) to compare with: `heading_err_deg` and a summary.
    #[arg(long)]
    pub truth_column: Option<String>,
    /// Calibration file (calib.json from `skypol calibrate`): installation angles and biases.
    #[arg(long)]
    pub calib: Option<PathBuf>,
    /// Nominal installation angles in degrees, `a11,a12,a21,a22,...` (2 per unit), used when no
    /// --calib is given (over --sensor).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, conflicts_with = "calib")]
    pub nominal_deg: Option<Vec<f64>>,
    /// Sensor preset (polns-xian2014, ideal) or a TOML file with a `[sensor]` section: its nominal
    /// installation angles are used when neither --calib nor --nominal-deg is given (as `solve`).
    #[arg(long)]
    pub sensor: Option<String>,
    /// Angle computation: ls, lambrinos, zhao, wls.
    #[arg(long, default_value = "ls")]
    pub method: String,
    /// How to read the samples file.
    #[command(flatten)]
    pub reader: ReaderArgs,
    /// Output CSV of headings (written atomically).
    #[arg(long)]
    pub out: PathBuf,
    /// Also write the summary as JSON here.
    #[arg(long)]
    pub summary: Option<PathBuf>,
    /// No summary on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// Installation angles and biases: `--calib` over `--nominal-deg` over `--sensor` over the
/// default layout (the precedence of `solve`).
fn geometry(args: &Args, n_units: usize) -> anyhow::Result<(Vec<PolOpUnit>, Vec<f64>, String)> {
    let from_sensor = args.sensor.as_deref().map(crate::solve::sensor_units).transpose()?;
    if let Some((u, src)) = &from_sensor
        && u.len() != n_units
    {
        return Err(bad_input(format!(
            "{src}: the sensor has {} units but {} has {n_units} voltage columns",
            u.len(),
            args.samples.display()
        )));
    }
    if let Some(path) = &args.calib {
        let c = CalibFile::load(path)?;
        if c.biases_v.len() != n_units {
            return Err(bad_input(format!(
                "{}: calibration for {} units, but {} has {n_units} voltage columns",
                path.display(),
                c.biases_v.len(),
                args.samples.display()
            )));
        }
        return Ok((c.solver_units(), c.biases_v.clone(), format!("--calib {}", path.display())));
    }
    if let Some(v) = &args.nominal_deg {
        let units = nominal_units(v, n_units, &args.samples.display().to_string())?;
        return Ok((units, vec![0.0; n_units], format!("--nominal-deg {v:?}")));
    }
    if let Some((units, source)) = from_sensor {
        return Ok((units, vec![0.0; n_units], source));
    }
    Ok((
        skypol_solver::evenly_spaced_units(n_units),
        vec![0.0; n_units],
        format!("nominal layout (i-1)*180/{n_units} deg, crossed pairs"),
    ))
}

/// Runs `skypol heading`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let method: Method = args.method.parse().map_err(|e: String| bad_input(format!("--method: {e}")))?;
    if let Some(h) = args.initial_heading_deg
        && !h.is_finite()
    {
        return Err(bad_input(format!("--initial-heading-deg: {h}; need a finite number of degrees")));
    }
    if args.when.site.is_none() {
        return Err(bad_input("--site LAT,LON[,ALT_M]: required (the sun's position needs the site)"));
    }
    let Some(SiteTime { site, start }) = args.when.resolve("the sun of each row")? else {
        unreachable!("--site is given");
    };
    let numeric: Vec<&str> =
        [&args.pitch_column, &args.roll_column, &args.compass_column, &args.truth_column]
            .into_iter()
            .flatten()
            .map(String::as_str)
            .collect();
    let mut opts = args.reader.options(&numeric)?;
    opts.times = args.when.utc_column.iter().map(|c| c.to_ascii_lowercase()).collect();
    opts.time_years = Some(skypol_sim::scenario::site::SPA_YEARS);
    let mut reader = SampleReader::open(&args.samples, &opts)?;
    let source = reader.source().to_string();
    let need = |name: &Option<String>, flag: &str, found: Option<usize>| -> anyhow::Result<Option<usize>> {
        match (name, found) {
            (Some(n), None) => Err(bad_input(format!(
                "{source}: {flag} {n}: no such column; the header is {:?} (names ignore case)",
                reader.header().join(",")
            ))),
            (_, f) => Ok(f),
        }
    };
    let idx = |n: &Option<String>| n.as_deref().and_then(|n| reader.extra_index(n));
    let pitch_k = need(&args.pitch_column, "--pitch-column", idx(&args.pitch_column))?;
    let roll_k = need(&args.roll_column, "--roll-column", idx(&args.roll_column))?;
    let compass_k = need(&args.compass_column, "--compass-column", idx(&args.compass_column))?;
    let truth_k = need(&args.truth_column, "--truth-column", idx(&args.truth_column))?;
    let utc_k = need(
        &args.when.utc_column,
        "--utc-column",
        args.when.utc_column.as_deref().and_then(|n| reader.text_index(n)),
    )?;
    if utc_k.is_none() && !reader.has_t() {
        return Err(bad_input(format!(
            "{source}: --start-utc needs a t_s column (or map one with --columns t_s=COL)"
        )));
    }
    let n_units = reader.n_units();
    let (units, biases_v, geometry_source) = geometry(&args, n_units)?;
    skypol_solver::LsSolver::new(&units).map_err(|e| {
        bad_input(format!("{geometry_source}: {e}{}", crate::solve::layout_hint(&geometry_source)))
    })?;
    let mut nav = Navigator::new(NavConfig {
        units,
        biases_v,
        methods: vec![method],
        initial_prior_rad: args.initial_heading_deg.map(f64::to_radians),
    });
    let track =
        sun_track(&args.samples, &opts, args.when.utc_column.as_deref(), &site, start, args.when.delta_t_s)?;

    let mut file =
        AtomicFile::create(&args.out).with_context(|| format!("writing {}", args.out.display()))?;
    let (mut heading_acc, mut phi_acc) = (ErrorAccumulator::new(), ErrorAccumulator::new());
    let (mut n_rows, mut n_heading, mut n_ambiguous, mut n_weak) = (0u64, 0u64, 0u64, 0u64);
    // Rows per solver flag (`SolveFlags::NAMES` order), rows with a bad cell, rows without a time.
    let mut flag_counts = [0u64; skypol_solver::SolveFlags::NAMES.len()];
    let (mut n_bad_input, mut n_no_time) = (0u64, 0u64);
    let mut first_unix: Option<f64> = None;
    let mut block = SampleBlock::default();
    let mut header = true;
    while reader.read_block(&mut block, BLOCK_ROWS)? > 0 {
        let n = block.len();
        let mut cols: [Vec<f64>; 7] = Default::default();
        let (mut flags, mut notes, mut amb, mut weak) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let (mut herr, mut perr) = (Vec::new(), Vec::new());
        for i in 0..n {
            let t_unix = row_unix_s(&block, i, utc_k, start, &source)?;
            let t_s = match &block.t_s {
                Some(t) => t[i],
                None => t_unix - *first_unix.get_or_insert(t_unix),
            };
            // As `run`: the track's position, then its direction.
            // A row kept by --bad-rows report with a bad time has no sun (no heading, see note).
            let sp = if t_unix.is_finite() {
                track.at(t_unix)
            } else {
                skypol_sky::SunPosition { zenith_rad: std::f64::consts::PI, azimuth_rad: 0.0 }
            };
            let sun_dir = sp.dir_world();
            let deg = |k: Option<usize>| k.map_or(0.0, |k| block.extra[k][i].to_radians());
            let obs = Observation {
                t_s,
                voltages_v: block.voltages_v[i * n_units..(i + 1) * n_units].to_vec(),
                sun_world: sun_dir,
                pitch_imu_rad: deg(pitch_k),
                roll_imu_rad: deg(roll_k),
                heading_true_rad: truth_k.map(|k| block.extra[k][i].to_radians()),
                phi_true_rad: block.phi_true_deg.as_ref().map(|p| p[i].to_radians()),
            };
            let compass = compass_k.map(|k| block.extra[k][i].to_radians()).filter(|c| c.is_finite());
            let row = nav.push_with_compass(&obs, compass).remove(0);
            let alt = ambiguous_alternative_rad(&row, &obs).map_or(f64::NAN, f64::to_degrees);
            cols[0].push(t_s);
            cols[1].push(row.phi_rad.to_degrees());
            cols[2].push(row.d);
            cols[3].push(sp.azimuth_rad.to_degrees());
            cols[4].push(sp.elevation_rad().to_degrees());
            cols[5].push(row.heading_rad.map_or(f64::NAN, f64::to_degrees));
            cols[6].push(alt);
            let mut f = row.solve_flags.to_string();
            if block.bad[i] {
                f = if row.solve_flags.is_good() { "bad_input".into() } else { format!("{f}|bad_input") };
            }
            flags.push(f);
            amb.push(u64::from(row.ambiguous));
            weak.push(u64::from(row.weak));
            notes.push(if t_unix.is_finite() {
                row.note.clone()
            } else {
                "no usable time (bad_input)".into()
            });
            let he = row.heading_err_rad.map(f64::to_degrees);
            let pe = row.phi_err_rad.map(f64::to_degrees);
            heading_acc.push(he);
            phi_acc.push(pe);
            herr.push(he.unwrap_or(f64::NAN));
            perr.push(pe.unwrap_or(f64::NAN));
            for (c, (flag, _)) in flag_counts.iter_mut().zip(skypol_solver::SolveFlags::NAMES) {
                *c += u64::from(row.solve_flags.contains(flag));
            }
            n_bad_input += u64::from(block.bad[i]);
            n_no_time += u64::from(!t_unix.is_finite());
            n_heading += u64::from(row.heading_rad.is_some());
            n_ambiguous += u64::from(row.ambiguous);
            n_weak += u64::from(row.weak);
        }
        let [t, phi, d, saz, sel, hd, halt] = cols;
        let mut table = if reader.has_t() || utc_k.is_some() {
            CsvTable::new().with_f64("t_s", t)
        } else {
            CsvTable::new().with_u64("sample", (n_rows..n_rows + n as u64).collect())
        };
        table = table
            .with_f64("phi_deg", phi)
            .with_f64("d", d)
            .with_text("solve_flags", flags)
            .with_f64("sun_azimuth_deg", saz)
            .with_f64("sun_elevation_deg", sel)
            .with_f64("heading_deg", hd)
            .with_f64("heading_alt_deg", halt)
            .with_u64("ambiguous", amb)
            .with_u64("weak", weak);
        if truth_k.is_some() {
            table = table.with_f64("heading_err_deg", herr);
        }
        if block.phi_true_deg.is_some() {
            table = table.with_f64("phi_err_deg", perr);
        }
        table = table.with_text("note", notes);
        table.write_to(&mut file, header).with_context(|| format!("writing {}", args.out.display()))?;
        header = false;
        n_rows += n as u64;
    }
    let report = reader.finish()?;
    file.commit().with_context(|| format!("writing {}", args.out.display()))?;

    let mut counts = serde_json::Map::new();
    for ((_, name), c) in skypol_solver::SolveFlags::NAMES.iter().zip(flag_counts) {
        counts.insert((*name).into(), c.into());
    }
    counts.insert("bad_input".into(), n_bad_input.into());
    counts.insert("no_usable_time".into(), n_no_time.into());
    let flagged: Vec<String> =
        counts.iter().filter(|(_, c)| c.as_u64() != Some(0)).map(|(n, c)| format!("{n} {c}")).collect();
    let heading_stats = truth_k.map(|_| heading_acc.stats());
    let phi_stats = phi_acc.stats();
    let summary = serde_json::json!({
        "samples_file": args.samples.display().to_string(),
        "method": method.name(),
        "samples": n_rows,
        "units": n_units,
        "geometry": geometry_source,
        "with_heading": n_heading,
        "ambiguous": n_ambiguous,
        "weak": n_weak,
        "flag_counts": counts,
        "ambiguity_resolved_by": if args.compass_column.is_some() { "compass column" } else { "continuity (previous heading, --initial-heading-deg)" },
        "bad_rows": { "policy": opts.bad_rows.name(), "rows": report.bad_rows, "cells": report.bad_cells },
        "heading_err_deg": heading_stats,
        "phi_err_deg": (phi_stats.n > 0).then_some(phi_stats),
    });
    if let Some(path) = &args.summary {
        let bytes = serde_json::to_vec_pretty(&summary)?;
        skypol_data::io::write_atomic(path, &bytes).with_context(|| format!("writing {}", path.display()))?;
    }
    if !args.quiet {
        if let Some(note) = bad_rows_note(&source, opts.bad_rows.name(), &report) {
            eprintln!("{note}");
        }
        eprintln!(
            "heading: {n_rows} samples, method {}, {geometry_source}; {n_heading} with a heading, {n_ambiguous} ambiguous, {n_weak} weak; flagged: {}; wrote {}",
            method.name(),
            if flagged.is_empty() { "none".to_string() } else { flagged.join(", ") },
            args.out.display()
        );
        if let Some(s) = heading_stats {
            eprintln!(
                "heading error (deg, estimate - truth, wrapped to [-180, 180)): max |e| {}, p95 {}, mean {}, std {} over {} samples ({} without a heading)",
                num_or_dash(s.max_abs, 0, 4),
                num_or_dash(s.p95_abs, 0, 3),
                num_or_dash(s.mean, 0, 4),
                num_or_dash(s.std, 0, 4),
                s.n,
                s.n_missing
            );
        }
    }
    Ok(())
}
