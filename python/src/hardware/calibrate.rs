//! `calibrate` (as `skypol calibrate`, `crates/cli/calibrate.rs`): installation-angle errors and
//! voltage biases from turntable data (`skypol_calib::calibrate_checked`, or
//! `train_lssvm_checked` for lssvm), with the CLI's outdoor option: `site=` and the time of every
//! row (`utc=` or `start_utc=` plus `t_s=`, as `--site` with `--utc-column` or `--start-utc`) add
//! to the rotations the drift of the zenith e-vector of a level sensor from the SPA sun at each
//! row's time (`skypol_sim::calibration_phase::sky_drift_rad`, the CLI's call), so that the fit
//! estimates the installation errors, not the sun's motion. Without `site=` but with `t_s=`, the
//! CLI's warning when the sun's mean azimuth rate over the procedure would move an error by more
//! than its standard error (`skypol_calib::drift_effect`) is a Python `UserWarning`.

use pyo3::prelude::*;
use skypol_calib::{
    CalibConfig, CalibData, CalibError, HealthLimits, LsSvmConfig, calibrate_checked, train_lssvm_checked,
};
use skypol_data::calibfile::{CalibFile, DataSource};
use skypol_solver::evenly_spaced_units;

use super::calibration::Calibration;
use super::layout::nominal_deg_arg;
use super::site::{delta_t_arg, row_times, site_arg, sun_track};
use super::{column_arg, volts_arg};
use crate::interrupt::detach_abandonable;
use crate::{CalibrationError, bad_input, check_finite};

/// The hint on a failed fit of rows with times but no site (the CLI's `SKY_HINT`, naming the
/// arguments).
const SKY_HINT: &str = "if these samples were taken under the sky, the sun moved during the procedure: \
     give site=(lat_deg, lon_deg) and utc=[...] (or start_utc=T with t_s) to model it";

/// A calibration error as the CLI reports it (`CalibrationError` for divergence or a failed
/// health check, exit code 3; `ValueError` for bad input, exit code 2).
fn calib_error(e: CalibError, source: &str, negated: bool, sky_hint: bool) -> PyErr {
    let hint = match (&e, negated) {
        (CalibError::RotationReversed { .. }, false) => {
            "; the rotation column looks reversed; rerun with negate_rotation=True".to_string()
        }
        (CalibError::RotationReversed { .. }, true) => {
            "; the rotation column looks reversed; rerun without negate_rotation".to_string()
        }
        _ if sky_hint && e.is_divergence() => format!("; {SKY_HINT}"),
        _ => String::new(),
    };
    let msg = format!("calibrate {source}: {e}{hint}");
    if e.is_divergence() { CalibrationError::new_err(msg) } else { bad_input(msg) }
}

/// Where and when the rows were taken (`site=` and its time arguments), as `--site`.
struct SkyTime<'a> {
    site: Option<Vec<f64>>,
    utc: Option<Vec<String>>,
    start_utc: Option<String>,
    t_s: Option<&'a [f64]>,
    pressure_hpa: Option<f64>,
    temperature_c: Option<f64>,
    delta_t_s: f64,
}

impl SkyTime<'_> {
    /// The drift of the reference e-vector at every row relative to the first (radians), when
    /// `site` is given: the CLI's `sky_drift` (one SPA track over the rows' span, the level
    /// sensor's zenith e-vector, which does not depend on the heading).
    fn drift_rad(&self, n: usize) -> PyResult<Option<Vec<f64>>> {
        let Some(site) = &self.site else {
            if self.utc.is_some() || self.start_utc.is_some() {
                return Err(bad_input(
                    "utc and start_utc need site=(lat_deg, lon_deg) (site models the sun's motion during the procedure)",
                ));
            }
            return Ok(None);
        };
        let site = site_arg(site, self.pressure_hpa, self.temperature_c)?;
        if self.utc.is_none() && self.start_utc.is_none() {
            return Err(bad_input("the time: give utc=[RFC 3339 per row] or start_utc=T (plus t_s)"));
        }
        let delta_t_s = delta_t_arg(self.delta_t_s)?;
        let (times, span) = row_times(self.start_utc.as_deref(), self.utc.as_deref(), self.t_s, n)?;
        let Some(&t0) = times.first() else {
            return Err(bad_input("volts: no rows"));
        };
        let sun = skypol_sky::SunSource::Track(sun_track(&site, span, delta_t_s)?);
        Ok(Some(
            times.iter().map(|&t| skypol_sim::calibration_phase::sky_drift_rad(&sun, 0.0, t0, t)).collect(),
        ))
    }
}

/// Installation-angle errors and voltage biases from turntable data, as `skypol calibrate`.
///
/// `volts`: (N, U) V; `rotation_rad`: (N,) the known change of the body-frame input angle of
/// polarization per row (`negate_rotation` for a turntable-angle column); `method` gn, lm or
/// lssvm; `nominal_deg`: 2U angles (default layout otherwise); `source` is recorded as
/// `data_source.path`. Outdoor data: `site=(lat_deg, lon_deg[, alt_m])` with the rows' times,
/// `utc=[RFC 3339 per row]` or `start_utc=T` plus `t_s` (N,) s (and `pressure_hpa`,
/// `temperature_c`, `delta_t_s`), models the sun's motion during the procedure (as `--site` with
/// `--utc-column` or `--start-utc`). Returns a `Calibration` (`to_json()` is calib.json). Raises
/// `ValueError` for bad input, `CalibrationError` when the fit diverges or fails its health
/// checks. A Ctrl-C returns at once (`KeyboardInterrupt`); the fit, which has no stop point,
/// finishes in the background and is dropped.
#[pyfunction]
#[pyo3(signature = (volts, rotation_rad, method = "gn", max_iter = 50, tol = 1e-12, nominal_deg = None,
    negate_rotation = false, source = "<arrays>", *, site = None, utc = None, start_utc = None, t_s = None,
    pressure_hpa = None, temperature_c = None, delta_t_s = skypol_sim::scenario::site::DEFAULT_DELTA_T_S))]
#[allow(clippy::too_many_arguments)]
pub(super) fn calibrate(
    py: Python<'_>,
    volts: &Bound<'_, PyAny>,
    rotation_rad: &Bound<'_, PyAny>,
    method: &str,
    max_iter: usize,
    tol: f64,
    nominal_deg: Option<&Bound<'_, PyAny>>,
    negate_rotation: bool,
    source: &str,
    site: Option<Vec<f64>>,
    utc: Option<Vec<String>>,
    start_utc: Option<String>,
    t_s: Option<&Bound<'_, PyAny>>,
    pressure_hpa: Option<f64>,
    temperature_c: Option<f64>,
    delta_t_s: f64,
) -> PyResult<Calibration> {
    let m = match method {
        "gn" => Some(skypol_calib::Method::GaussNewton),
        "lm" => Some(skypol_calib::Method::LevenbergMarquardt),
        "lssvm" => None,
        other => return Err(bad_input(format!("method: `{other}`; choose one of gn, lm, lssvm"))),
    };
    if !(tol.is_finite() && tol >= 0.0) {
        return Err(bad_input(format!("tol: {tol}; need a finite number >= 0")));
    }
    if max_iter == 0 {
        return Err(bad_input("max_iter: 0; need at least 1 iteration"));
    }
    let (v, n, n_units) = volts_arg(volts)?;
    check_finite(&v, n_units, "volts")?;
    let rot = column_arg(Some(rotation_rad), "rotation_rad", n)?.unwrap_or_default();
    check_finite(&rot, 1, "rotation_rad")?;
    let t_s = column_arg(t_s, "t_s", n)?;
    if let Some(t) = &t_s {
        check_finite(t, 1, "t_s")?;
    }
    let nominal: Vec<[f64; 2]> = match nominal_deg.filter(|x| !x.is_none()) {
        None => evenly_spaced_units(n_units).iter().map(|u| [u.alpha1_rad, u.alpha2_rad]).collect(),
        Some(o) => nominal_deg_arg(o, "nominal_deg", n_units)?
            .chunks(2)
            .map(|c| [c[0].to_radians(), c[1].to_radians()])
            .collect(),
    };
    let when = SkyTime { site, utc, start_utc, t_s: t_s.as_deref(), pressure_hpa, temperature_c, delta_t_s };
    let drift = when.drift_rad(n)?;
    let sign = if negate_rotation { -1.0 } else { 1.0 };
    let table = CalibData { n_units, rotations_rad: rot.iter().map(|r| r * sign).collect(), voltages_v: v };
    // A failed fit of rows with times but no site may be the sun's motion.
    let sky_hint = drift.is_none() && t_s.is_some();
    let data = match &drift {
        Some(d) => table.with_drift_rad(d).map_err(|e| bad_input(e.to_string()))?,
        None => table,
    };
    let ds = DataSource {
        path: source.to_string(),
        rotation_column: None,
        n_measurements: data.len(),
        n_distinct_angles: data.distinct_angles(),
    };
    let file = match m {
        Some(m) => {
            let cfg =
                CalibConfig { method: m, max_iterations: max_iter, threshold: tol, ..Default::default() };
            let fit = detach_abandonable(py, move || {
                calibrate_checked(&data, &nominal, &cfg, &HealthLimits::default()).map(|cal| {
                    // Without a site, the CLI's warning on the unmodelled drift (from t_s).
                    let warning = match (&t_s, sky_hint) {
                        (Some(t), true) => {
                            let drift = skypol_calib::mean_rate_drift_rad(t);
                            let span_s = t.iter().copied().fold(f64::NEG_INFINITY, f64::max) - t[0];
                            skypol_calib::drift_effect(&data, &nominal, &cfg, &cal, &drift).ok().and_then(|e| {
                                e.warning(
                                    &format!(
                                        "if these samples were taken under the sky, the sun's mean azimuth rate \
                                         (15 deg/h) over their {span_s:.0} s"
                                    ),
                                    "give site=(lat_deg, lon_deg) and utc=[...] or start_utc=T to model it \
                                     (ignore this for a lab source)",
                                )
                            })
                        }
                        _ => None,
                    };
                    (cal, nominal, warning)
                })
            })?;
            let (cal, nominal, warning) =
                fit.map_err(|e| calib_error(e, source, negate_rotation, sky_hint))?;
            if let Some(w) = warning {
                let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
                PyErr::warn(py, &category, &std::ffi::CString::new(w).unwrap_or_default(), 1)?;
            }
            CalibFile::from_calibration(&cal, &nominal, method, ds)
        }
        None => {
            let (nominal, fit) = detach_abandonable(py, move || {
                let fit =
                    train_lssvm_checked(&data, &nominal, &LsSvmConfig::default(), &HealthLimits::default());
                (nominal, fit)
            })?;
            let model = fit.map_err(|e| calib_error(e, source, negate_rotation, sky_hint))?;
            CalibFile::from_lssvm(&model, &nominal, ds)
        }
    };
    Ok(Calibration { file })
}
