//! `heading` (as `skypol heading`): the angle of polarization of every row, the SPA sun of its
//! time, the IMU's tilt and the 180-degree ambiguity, through `skypol_nav::Navigator` (the CLI's
//! calls, row by row).

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use skypol_nav::ambiguous_alternative_rad;
use skypol_nav::navigate::{NavConfig, Navigator, Observation};
use skypol_solver::LsSolver;

use super::layout::{geometry, layout_hint};
use super::site::{delta_t_arg, row_times, site_arg, sun_track};
use super::solve::method_arg;
use super::{column_arg, volts_arg};
use crate::interrupt::detach_interruptible;
use crate::{bad_input, check_finite};

/// Rows from which a call checks for Ctrl-C (`interrupt`), and between which it does.
const INTERRUPT_ROWS: usize = 1 << 14;

/// The heading of every row, as `skypol heading` (angle, SPA sun, IMU tilt, 180-deg ambiguity).
///
/// `volts`: (N, U) V; `site`: (lat_deg, lon_deg[, alt_m]). Time: `start_utc` (RFC 3339) plus
/// `t_s` (N,), or `utc` (N RFC 3339 strings; `t_s` then only for the continuity prior).
/// Optional (N,) columns in degrees: `pitch_deg` and `roll_deg` (the IMU's), `compass_deg`
/// (resolves the ambiguity; else continuity from `initial_heading_deg`), `truth_deg` (adds
/// `heading_err_deg`), `phi_true_deg` (adds `phi_err_deg`). Installation angles as `solve`.
/// Returns the CLI's output columns as a dict (NaN where the CLI writes NaN).
#[pyfunction]
#[pyo3(signature = (volts, site, *, t_s = None, start_utc = None, utc = None, pitch_deg = None, roll_deg = None,
    compass_deg = None, initial_heading_deg = None, truth_deg = None, phi_true_deg = None, method = "ls",
    calib = None, units = None, pressure_hpa = None, temperature_c = None,
    delta_t_s = skypol_sim::scenario::site::DEFAULT_DELTA_T_S))]
#[allow(clippy::too_many_arguments)]
pub(super) fn heading<'py>(
    py: Python<'py>,
    volts: &Bound<'py, PyAny>,
    site: Vec<f64>,
    t_s: Option<&Bound<'py, PyAny>>,
    start_utc: Option<String>,
    utc: Option<Vec<String>>,
    pitch_deg: Option<&Bound<'py, PyAny>>,
    roll_deg: Option<&Bound<'py, PyAny>>,
    compass_deg: Option<&Bound<'py, PyAny>>,
    initial_heading_deg: Option<f64>,
    truth_deg: Option<&Bound<'py, PyAny>>,
    phi_true_deg: Option<&Bound<'py, PyAny>>,
    method: &str,
    calib: Option<&Bound<'py, PyAny>>,
    units: Option<&Bound<'py, PyAny>>,
    pressure_hpa: Option<f64>,
    temperature_c: Option<f64>,
    delta_t_s: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let method = method_arg(method)?;
    if utc.is_some() == start_utc.is_some() {
        return Err(bad_input("the time: give utc=[RFC 3339 per row] or start_utc=T (plus t_s), not both"));
    }
    if let Some(h) = initial_heading_deg
        && !h.is_finite()
    {
        return Err(bad_input(format!("initial_heading_deg: {h}; need a finite number of degrees")));
    }
    if compass_deg.is_some_and(|c| !c.is_none()) && initial_heading_deg.is_some() {
        return Err(bad_input("compass_deg and initial_heading_deg: give one of them (as the CLI's flags)"));
    }
    let delta_t_s = delta_t_arg(delta_t_s)?;
    let site = site_arg(&site, pressure_hpa, temperature_c)?;
    let (volts_v, n, n_units) = volts_arg(volts)?;
    check_finite(&volts_v, n_units, "volts")?;
    let t_s = column_arg(t_s, "t_s", n)?;
    if let Some(ts) = &t_s {
        check_finite(ts, 1, "t_s")?;
    }
    let pitch = column_arg(pitch_deg, "pitch_deg", n)?;
    let roll = column_arg(roll_deg, "roll_deg", n)?;
    if pitch.is_some() != roll.is_some() {
        return Err(bad_input("pitch_deg and roll_deg: give both or neither (then level)"));
    }
    let compass = column_arg(compass_deg, "compass_deg", n)?;
    let truth = column_arg(truth_deg, "truth_deg", n)?;
    let phi_true = column_arg(phi_true_deg, "phi_true_deg", n)?;
    // Each row's time, and the span of the sun track, as the CLI computes them.
    let (t_unix, span) = row_times(start_utc.as_deref(), utc.as_deref(), t_s.as_deref(), n)?;
    if n == 0 {
        return Err(bad_input("volts: no rows"));
    }
    if let Some(ts) = &t_s
        && let Some(i) = ts.windows(2).position(|w| w[1] <= w[0])
    {
        return Err(bad_input(format!(
            "t_s[{}] = {}: not increasing (previous {})",
            i + 1,
            ts[i + 1],
            ts[i]
        )));
    }
    let track = sun_track(&site, span, delta_t_s)?;
    let (units, biases_v, source) =
        geometry(calib.filter(|c| !c.is_none()), units.filter(|u| !u.is_none()), n_units)?;
    LsSolver::new(&units).map_err(|e| bad_input(format!("{source}: {e}{}", layout_hint(&source))))?;
    let rows = detach_interruptible(
        py,
        n <= INTERRUPT_ROWS,
        || {},
        |cancel| {
            let mut nav = Navigator::new(NavConfig {
                units,
                biases_v,
                methods: vec![method],
                initial_prior_rad: initial_heading_deg.map(f64::to_radians),
            });
            let first = t_unix[0];
            let deg = |c: &Option<Vec<f64>>, i: usize| c.as_ref().map_or(0.0, |c| c[i].to_radians());
            (0..n)
                .map_while(|i| {
                    if i % INTERRUPT_ROWS == 0 && cancel.is_set() {
                        return None;
                    }
                    let sp = track.at(t_unix[i]);
                    let sun_dir = sp.dir_world();
                    let obs = Observation {
                        t_s: t_s.as_ref().map_or(t_unix[i] - first, |t| t[i]),
                        voltages_v: volts_v[i * n_units..(i + 1) * n_units].to_vec(),
                        sun_world: sun_dir,
                        pitch_imu_rad: deg(&pitch, i),
                        roll_imu_rad: deg(&roll, i),
                        heading_true_rad: truth.as_ref().map(|t| t[i].to_radians()),
                        phi_true_rad: phi_true.as_ref().map(|p| p[i].to_radians()),
                    };
                    let c = compass.as_ref().map(|c| c[i].to_radians()).filter(|c| c.is_finite());
                    let row = nav.push_with_compass(&obs, c).remove(0);
                    let alt = ambiguous_alternative_rad(&row, &obs).map_or(f64::NAN, f64::to_degrees);
                    Some((obs.t_s, sp, row, alt))
                })
                .collect::<Vec<_>>()
        },
    )?;
    let d = PyDict::new(py);
    let col = |f: &dyn Fn(usize) -> f64| PyArray1::from_iter(py, (0..n).map(f));
    d.set_item("t_s", col(&|i| rows[i].0))?;
    d.set_item("phi_deg", col(&|i| rows[i].2.phi_rad.to_degrees()))?;
    d.set_item("d", col(&|i| rows[i].2.d))?;
    d.set_item("solve_flags", PyList::new(py, rows.iter().map(|r| r.2.solve_flags.to_string()))?)?;
    d.set_item("sun_azimuth_deg", col(&|i| rows[i].1.azimuth_rad.to_degrees()))?;
    d.set_item("sun_elevation_deg", col(&|i| rows[i].1.elevation_rad().to_degrees()))?;
    d.set_item("heading_deg", col(&|i| rows[i].2.heading_rad.map_or(f64::NAN, f64::to_degrees)))?;
    d.set_item("heading_alt_deg", col(&|i| rows[i].3))?;
    d.set_item("ambiguous", PyArray1::from_iter(py, rows.iter().map(|r| u8::from(r.2.ambiguous))))?;
    d.set_item("weak", PyArray1::from_iter(py, rows.iter().map(|r| u8::from(r.2.weak))))?;
    if truth.is_some() {
        d.set_item("heading_err_deg", col(&|i| rows[i].2.heading_err_rad.map_or(f64::NAN, f64::to_degrees)))?;
    }
    if phi_true.is_some() {
        d.set_item("phi_err_deg", col(&|i| rows[i].2.phi_err_rad.map_or(f64::NAN, f64::to_degrees)))?;
    }
    d.set_item("note", PyList::new(py, rows.iter().map(|r| r.2.note.clone()))?)?;
    Ok(d)
}
