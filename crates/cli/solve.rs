//! `skypol solve SAMPLES.csv --method ls|lambrinos|zhao|wls [--calib CALIB.json] [--sensor PRESET|FILE
//! | --nominal-deg A11,A12,...] [--delimiter D] [--columns MAP] [--bad-rows error|skip|report]
//! --out ANGLES.csv [--summary FILE.json]`: the angle of polarization of every sample.
//!
//! Input: `v1_v..vN_v` (volts, or `_mv`; from `skypol simulate` or a hardware log), optional
//! `t_s`, `phi_true_deg` ([`skypol_data::samples`], read in blocks: memory is flat in the log's
//! length). Installation angles: `--calib` (calibrated angles and biases, subtracted from the
//! voltages, paper eq. 12) over `--nominal-deg` (2 angles per unit, degrees, as `calibrate`) over
//! `--sensor` (a preset's or a sensor file's nominal angles) over the default nominal layout
//! `alpha_i1 = (i - 1) 180 deg / N`, `alpha_i2 = alpha_i1 + 90 deg` (0/60/120 for N = 3, paper
//! eq. 3; for N = 2 that puts the units at 0 and 90 deg, a degenerate layout: give
//! `--nominal-deg`).
//!
//! Output columns: `t_s` (or `sample`, the 0-based row, when the input has no time), `phi_deg`
//! ([0, 180), body frame), `d`, `residual_v` (RMS voltage residual over all units), `condition`
//! (of the system solved), `flags` (`good`, or `|`-joined names: singular, ill_conditioned,
//! low_degree, degree_above_one) and, when the input has `phi_true_deg`, `phi_err_deg`
//! (wrapped to [-90, 90)). A singular sample has NaN `phi_deg` and `d` and is always flagged; the
//! summary statistics skip it and count it. Under `--bad-rows report` a row with a bad cell gets
//! the flag `bad_input` (NaN where the cell was bad); under `skip` it is not in the output. The
//! summary's p95 is the upper edge of a 0.001-deg histogram bin (`skypol_nav::ErrorAccumulator`).

use std::path::PathBuf;

use anyhow::Context;
use rayon::prelude::*;
use skypol_data::CsvTable;
use skypol_data::calibfile::CalibFile;
use skypol_data::io::AtomicFile;
use skypol_data::layout::read_unit_layout;
use skypol_data::samples::{SampleBlock, SampleReader};
use skypol_nav::ErrorAccumulator;
use skypol_polar::wrap_signed_quarter_turn_rad;
use skypol_solver::{LsSolver, Method, PolOpUnit, Solution, SolveFlags, evenly_spaced_units};

use crate::errors::bad_input;
use crate::run::num_or_dash;
use crate::samples_arg::{ReaderArgs, bad_rows_note, nominal_units};

/// Arguments of `skypol solve`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Samples CSV with columns v1_v..vN_v (and optionally t_s, phi_true_deg).
    pub samples: PathBuf,
    /// Angle computation: ls (paper eq. 4-10), lambrinos (units 1-2), zhao (best pair), wls.
    #[arg(long, default_value = "ls")]
    pub method: String,
    /// Calibration file (calib.json from `skypol calibrate`): installation angles and biases.
    #[arg(long)]
    pub calib: Option<PathBuf>,
    /// Sensor preset (polns-xian2014, ideal) or a TOML file with a `[sensor]` section: its nominal
    /// installation angles are used when no --calib is given (`skypol_data::layout`).
    #[arg(long)]
    pub sensor: Option<String>,
    /// Nominal installation angles in degrees, `a11,a12,a21,a22,...` (2 per unit; as `calibrate`),
    /// used when no --calib is given (over --sensor).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub nominal_deg: Option<Vec<f64>>,
    /// How to read the samples file.
    #[command(flatten)]
    pub reader: ReaderArgs,
    /// Output CSV of angles (written atomically).
    #[arg(long)]
    pub out: PathBuf,
    /// Also write the summary as JSON here.
    #[arg(long)]
    pub summary: Option<PathBuf>,
    /// No summary on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// Installation angles and biases the solver assumes, and where they came from.
struct Geometry {
    units: Vec<PolOpUnit>,
    biases_v: Vec<f64>,
    source: String,
}

/// Nominal installation angles of a sensor preset or sensor/scenario TOML file.
pub(crate) fn sensor_units(spec: &str) -> anyhow::Result<(Vec<PolOpUnit>, String)> {
    let layout = read_unit_layout(spec, &skypol_sim::scenario::sensor::preset_layouts())?;
    Ok((layout.units, layout.source))
}

fn geometry(args: &Args, n_units: usize) -> anyhow::Result<Geometry> {
    let from_sensor = args.sensor.as_deref().map(sensor_units).transpose()?;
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
        let units = c.installation_angles_deg.iter().map(|a| PolOpUnit::from_deg(a[0], a[1])).collect();
        return Ok(Geometry { units, biases_v: c.biases_v, source: format!("--calib {}", path.display()) });
    }
    if let Some(v) = &args.nominal_deg {
        let units = nominal_units(v, n_units, &args.samples.display().to_string())?;
        return Ok(Geometry { units, biases_v: vec![0.0; n_units], source: format!("--nominal-deg {v:?}") });
    }
    let (units, source) = from_sensor.unwrap_or_else(|| {
        (evenly_spaced_units(n_units), format!("nominal layout (i-1)*180/{n_units} deg, crossed pairs"))
    });
    Ok(Geometry { units, biases_v: vec![0.0; n_units], source })
}

/// Solves the samples of one block (in parallel; the result does not depend on the thread count).
fn solve_block(
    method: Method,
    ls: &LsSolver,
    block: &SampleBlock,
    g: &Geometry,
    n: usize,
    source: &str,
) -> anyhow::Result<Vec<Solution>> {
    let mut volts = block.voltages_v.clone();
    for row in volts.chunks_exact_mut(n) {
        skypol_solver::subtract_biases(row, &g.biases_v);
    }
    let mut out = vec![Solution::invalid(SolveFlags::GOOD); block.len()];
    const CHUNK: usize = 4096;
    match method {
        Method::LeastSquares => {
            out.par_chunks_mut(CHUNK)
                .zip(volts.par_chunks(CHUNK * n))
                .try_for_each(|(o, v)| ls.solve_batch(v, o).map_err(|e| anyhow::anyhow!("internal: {e}")))?;
        }
        m => {
            out.par_iter_mut().zip(volts.par_chunks(n)).enumerate().try_for_each(|(i, (o, v))| {
                if v.iter().any(|x| !x.is_finite()) {
                    // Only a row kept under --bad-rows report has a non-finite voltage.
                    *o = Solution::invalid(SolveFlags::NONFINITE_INPUT);
                    return Ok(());
                }
                *o = skypol_solver::solve(m, v, &g.units).map_err(|e| {
                    bad_input(format!("{source}: line {}: {e} ({})", block.lines[i], g.source))
                })?;
                Ok::<(), anyhow::Error>(())
            })?;
        }
    }
    Ok(out)
}

/// The hint for a degenerate default layout (a two-unit sensor puts its units at 0 and 90 deg).
pub fn layout_hint(source: &str) -> &'static str {
    if source.starts_with("nominal layout") {
        "; give the installation angles with --nominal-deg a11,a12,a21,a22,... (or --calib)"
    } else {
        ""
    }
}

/// Rows solved per block (memory is proportional to this, not to the log's length).
const BLOCK_ROWS: usize = 1 << 16;

/// Runs `skypol solve`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let method: Method = args.method.parse().map_err(|e: String| bad_input(format!("--method: {e}")))?;
    if let Some(dir) = args.out.parent().filter(|p| !p.as_os_str().is_empty())
        && !dir.is_dir()
    {
        return Err(bad_input(format!(
            "--out {}: folder {} does not exist",
            args.out.display(),
            dir.display()
        )));
    }
    let opts = args.reader.options(&[])?;
    let mut reader = SampleReader::open(&args.samples, &opts)?;
    let n_units = reader.n_units();
    let g = geometry(&args, n_units)?;
    // Validate the geometry once (degenerate angles are a bad input, not a per-row flag).
    let ls = LsSolver::new(&g.units)
        .map_err(|e| bad_input(format!("{}: {e}{}", g.source, layout_hint(&g.source))))?;
    let source = reader.source().to_string();
    let has_truth = reader.has_phi_true();

    let mut file =
        AtomicFile::create(&args.out).with_context(|| format!("writing {}", args.out.display()))?;
    let mut stats = ErrorAccumulator::new();
    let mut flag_counts = [0usize; skypol_solver::SolveFlags::NAMES.len()];
    let (mut n_flagged, mut n_rows, mut n_bad_input) = (0usize, 0u64, 0usize);
    let mut block = SampleBlock::default();
    let mut first = true;
    while reader.read_block(&mut block, BLOCK_ROWS)? > 0 {
        let sols = solve_block(method, &ls, &block, &g, n_units, &source)?;
        let errors: Option<Vec<f64>> = block.phi_true_deg.as_ref().map(|truth| {
            sols.iter()
                .zip(truth)
                .map(|(s, t)| wrap_signed_quarter_turn_rad(s.phi_rad - t.to_radians()).to_degrees())
                .collect()
        });
        let mut table = match &block.t_s {
            Some(t) => CsvTable::new().with_f64("t_s", t.clone()),
            None => CsvTable::new().with_u64("sample", (n_rows..n_rows + block.len() as u64).collect()),
        };
        let flags: Vec<String> = sols
            .iter()
            .zip(&block.bad)
            .map(|(s, &bad)| match (bad, s.flags.is_good()) {
                (false, _) => s.flags.to_string(),
                (true, true) => "bad_input".to_string(),
                (true, false) => format!("{}|bad_input", s.flags),
            })
            .collect();
        table = table
            .with_f64("phi_deg", sols.iter().map(|s| s.phi_rad.to_degrees()).collect())
            .with_f64("d", sols.iter().map(|s| s.d).collect())
            .with_f64("residual_v", sols.iter().map(|s| s.residual).collect())
            .with_f64("condition", sols.iter().map(|s| s.condition).collect())
            .with_text("flags", flags);
        if let Some(e) = &errors {
            for &x in e {
                stats.push(Some(x).filter(|x| x.is_finite()));
            }
            table = table.with_f64("phi_err_deg", e.clone());
        }
        table.write_to(&mut file, first).with_context(|| format!("writing {}", args.out.display()))?;
        first = false;
        for (s, &bad) in sols.iter().zip(&block.bad) {
            for (c, (flag, _)) in flag_counts.iter_mut().zip(skypol_solver::SolveFlags::NAMES) {
                *c += usize::from(s.flags.contains(flag));
            }
            n_flagged += usize::from(!s.flags.is_good() || bad);
            n_bad_input += usize::from(bad);
        }
        n_rows += block.len() as u64;
    }
    let report = reader.finish()?;
    file.commit().with_context(|| format!("writing {}", args.out.display()))?;

    // Summary: error statistics over the samples with a finite angle, and the flag counts.
    let stats = has_truth.then(|| stats.stats());
    let mut counts = serde_json::Map::new();
    for ((_, name), c) in skypol_solver::SolveFlags::NAMES.iter().zip(flag_counts) {
        counts.insert((*name).into(), c.into());
    }
    counts.insert("bad_input".into(), n_bad_input.into());
    let summary = serde_json::json!({
        "samples_file": args.samples.display().to_string(),
        "method": method.name(),
        "samples": n_rows,
        "units": n_units,
        "geometry": g.source,
        "flagged": n_flagged,
        "flag_counts": counts,
        "bad_rows": {
            "policy": opts.bad_rows.name(),
            "rows": report.bad_rows,
            "cells": report.bad_cells,
            "listed": report.listed.iter().map(|c| c.to_string()).collect::<Vec<_>>(),
        },
        "phi_err_deg": stats,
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
            "solve: {} samples, {} units, method {}, {}; {} flagged; wrote {}",
            n_rows,
            n_units,
            method.name(),
            g.source,
            n_flagged,
            args.out.display()
        );
        if let Some(s) = stats {
            eprintln!(
                "phi error (deg, wrapped to [-90, 90)): max |e| {}, mean {}, std {} over {} samples ({} without an angle)",
                num_or_dash(s.max_abs, 0, 4),
                num_or_dash(s.mean, 0, 4),
                num_or_dash(s.std, 0, 4),
                s.n,
                s.n_missing
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use skypol_solver::{model_voltages, paper_units};
    use std::path::Path;

    fn args(dir: &Path, method: &str) -> Args {
        Args {
            samples: dir.join("s.csv"),
            method: method.into(),
            calib: None,
            sensor: None,
            nominal_deg: None,
            reader: ReaderArgs::default(),
            out: dir.join("a.csv"),
            summary: Some(dir.join("sum.json")),
            quiet: true,
        }
    }

    /// Biased voltages from calibrated-looking true angles; solving with the matching calib file
    /// recovers phi exactly, without it the error shows, and the summary agrees with the CSV.
    #[test]
    fn solve_with_and_without_calib() {
        let dir = tempfile::tempdir().unwrap();
        let truth: Vec<PolOpUnit> = [[0.0, 91.0], [59.0, 151.0], [121.0, 209.0]]
            .iter()
            .map(|a| PolOpUnit::from_deg(a[0], a[1]))
            .collect();
        let biases = [0.004, -0.006, 0.002];
        let phis: Vec<f64> = (0..60).map(|k| k as f64 * 3.0).collect();
        let mut cols = vec![Vec::new(); 3];
        for p in &phis {
            for (i, v) in model_voltages(p.to_radians(), 0.6, &truth).iter().enumerate() {
                cols[i].push(v + biases[i]);
            }
        }
        let mut t = CsvTable::new().with_f64("t_s", phis.iter().map(|p| p / 100.0).collect());
        for (i, c) in cols.into_iter().enumerate() {
            t = t.with_f64(format!("v{}_v", i + 1), c);
        }
        t = t.with_f64("phi_true_deg", phis.clone());
        t.write_atomic(&dir.path().join("s.csv")).unwrap();
        let calib = serde_json::json!({
            "installation_angles_deg": [[0.0, 91.0], [59.0, 151.0], [121.0, 209.0]],
            "biases_v": biases,
        });
        std::fs::write(dir.path().join("calib.json"), calib.to_string()).unwrap();

        for method in ["ls", "lambrinos", "zhao", "wls"] {
            let mut a = args(dir.path(), method);
            a.calib = Some(dir.path().join("calib.json"));
            run(a).unwrap();
            let text = std::fs::read_to_string(dir.path().join("a.csv")).unwrap();
            assert!(text.starts_with("t_s,phi_deg,d,residual_v,condition,flags,phi_err_deg\n"), "{text}");
            let mut rdr = csv::Reader::from_reader(text.as_bytes());
            let mut n = 0;
            for rec in rdr.records() {
                let rec = rec.unwrap();
                let err: f64 = rec[6].parse().unwrap();
                let d: f64 = rec[2].parse().unwrap();
                assert!(err.abs() < 1e-9 && (d - 0.6).abs() < 1e-9, "{method}: {rec:?}");
                assert_eq!(&rec[5], "good");
                n += 1;
            }
            assert_eq!(n, phis.len());
        }
        // Without calibration the biases and angle errors show up in the summary.
        run(args(dir.path(), "ls")).unwrap();
        let sum: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.path().join("sum.json")).unwrap()).unwrap();
        let max = sum["phi_err_deg"]["max_abs"].as_f64().unwrap();
        assert!(max > 0.1 && max < 3.0, "{sum}");
        assert_eq!(sum["samples"], 60);
        assert_eq!(sum["method"], "ls");
    }

    #[test]
    fn bad_inputs_are_exit_code_2() {
        let dir = tempfile::tempdir().unwrap();
        let v = model_voltages(0.3, 0.5, &paper_units());
        std::fs::write(dir.path().join("s.csv"), format!("v1_v,v2_v,v3_v\n{},{},{}\n", v[0], v[1], v[2]))
            .unwrap();
        let code = |a: Args| crate::errors::exit_code_of(&run(a).unwrap_err());
        let mut a = args(dir.path(), "nope");
        assert_eq!(code(a), 2);
        a = args(dir.path(), "ls");
        a.calib = Some(dir.path().join("missing.json"));
        assert_eq!(code(a), 2);
        a = args(dir.path(), "ls");
        a.sensor = Some("no-such-preset".into());
        assert_eq!(code(a), 2);
        std::fs::write(
            dir.path().join("c2.json"),
            r#"{"installation_angles_deg": [[0,90],[60,150]], "biases_v": [0,0]}"#,
        )
        .unwrap();
        a = args(dir.path(), "ls");
        a.calib = Some(dir.path().join("c2.json"));
        assert_eq!(code(a), 2, "2-unit calibration for 3-unit samples");
        std::fs::write(dir.path().join("s.csv"), "v1_v,v2_v,v3_v\n0.1,NaN,0.2\n").unwrap();
        assert_eq!(code(args(dir.path(), "ls")), 2);
        assert!(!dir.path().join("a.csv").exists(), "nothing written on bad input");
    }
}
