//! The hardware path on numpy arrays: `solve` (as `skypol solve`), `calibrate` and `Calibration`
//! (as `skypol calibrate` and its `calib.json`), `heading` (as `skypol heading`).
//!
//! The CLI verbs read a CSV in blocks and call, per block, the library functions called here on
//! the caller's arrays: `skypol_solver::subtract_biases`, `LsSolver::solve_batch` (LS) or
//! `skypol_solver::solve` (other methods), `skypol_calib::calibrate_checked` /
//! `train_lssvm_checked` and `skypol_data::calibfile::CalibFile`, `skypol_sky::SunTrack` and
//! `skypol_nav::Navigator`. The installation angles are chosen in the CLI's order (calibration
//! over given angles over a sensor preset or file over the default layout), and the errors carry
//! the CLI's messages with the argument names in place of the flags.
//!
//! Modules: [`solve`], [`calibrate`], [`calibration`] (`Calibration`), [`heading`], and what they
//! share: [`layout`] (the installation angles), [`site`] (the site and the rows' times), and here
//! the array arguments.

use numpy::{PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::{bad_input, f64_array};

mod calibrate;
mod calibration;
mod heading;
mod layout;
mod site;
mod solve;

pub use calibration::Calibration;

/// `volts` as a contiguous (N, U) float64 array with U >= 2, copied into a Vec.
pub(super) fn volts_arg(volts: &Bound<'_, PyAny>) -> PyResult<(Vec<f64>, usize, usize)> {
    let arr = f64_array(volts, "volts", 2, None, "an (N, U) array of voltages, V, U >= 2 units")?;
    let (n, u) = (arr.shape()[0], arr.shape()[1]);
    if u < 2 {
        return Err(bad_input(format!(
            "volts: shape [{n}, {u}]; need an (N, U) array of voltages with U >= 2 units"
        )));
    }
    let v = arr.readonly().as_slice()?.to_vec();
    Ok((v, n, u))
}

/// An optional (N,) float64 argument.
pub(super) fn column_arg(obj: Option<&Bound<'_, PyAny>>, name: &str, n: usize) -> PyResult<Option<Vec<f64>>> {
    let Some(o) = obj.filter(|o| !o.is_none()) else { return Ok(None) };
    let a = f64_array(o, name, 1, None, &format!("an ({n},) array, one value per row of volts"))?;
    let v = a.readonly().as_slice()?.to_vec();
    if v.len() != n {
        return Err(bad_input(format!("{name}: {} values; need {n}, one per row of volts", v.len())));
    }
    Ok(Some(v))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Calibration>()?;
    m.add_function(wrap_pyfunction!(solve::solve, m)?)?;
    m.add_function(wrap_pyfunction!(solve::solve_flag_names, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate::calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(heading::heading, m)?)?;
    Ok(())
}
