//! `solve` (as `skypol solve`): the angle of polarization of every row, with the LS batch solver
//! (`LsSolver::solve_batch`) or the per-row `skypol_solver::solve` of the other methods, in
//! parallel chunks, after `skypol_solver::subtract_biases`.

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;
use skypol_solver::{LsSolver, Method, PolOpUnit, Solution, SolveFlags};

use super::layout::{geometry, layout_hint};
use super::volts_arg;
use crate::interrupt::{Cancel, detach_interruptible};
use crate::{bad_input, check_finite};

/// Samples per parallel chunk of the LS batch solver (as `skypol solve`).
const CHUNK: usize = 4096;
/// Rows up to which a call runs without checks for Ctrl-C (`interrupt`).
const INTERRUPT_ROWS: usize = 1 << 16;

/// A `method` argument (`ls`, `lambrinos`, `zhao`, `wls`), with the CLI's message.
pub(super) fn method_arg(method: &str) -> PyResult<Method> {
    method.parse().map_err(|e: String| bad_input(format!("method: {e}")))
}

/// Solves every row (bias-corrected) with `method`: the calls of `skypol solve`'s blocks. Stops
/// early (with an error the caller drops) once `cancel` is set.
fn solve_rows(
    method: Method,
    ls: &LsSolver,
    volts: &[f64],
    units: &[PolOpUnit],
    n_units: usize,
    cancel: &Cancel,
) -> Result<Vec<Solution>, (usize, String)> {
    let stop = || (0, "interrupted".to_string());
    let n = volts.len() / n_units;
    let mut out = vec![Solution::invalid(SolveFlags::GOOD); n];
    match method {
        Method::LeastSquares => {
            out.par_chunks_mut(CHUNK).zip(volts.par_chunks(CHUNK * n_units)).try_for_each(|(o, v)| {
                if cancel.is_set() {
                    return Err(stop());
                }
                ls.solve_batch(v, o).map_err(|e| (0, format!("internal: {e}")))
            })?
        }
        m => out.par_iter_mut().zip(volts.par_chunks(n_units)).enumerate().try_for_each(|(i, (o, v))| {
            if cancel.is_set() {
                return Err(stop());
            }
            *o = skypol_solver::solve(m, v, units).map_err(|e| (i, e.to_string()))?;
            Ok(())
        })?,
    }
    Ok(out)
}

/// The angle of polarization of every row, as `skypol solve`.
///
/// `volts`: (N, U) measured voltages, V (U >= 2). Installation angles: `calib` (a `Calibration`
/// or a calib.json path; its biases are subtracted) over `units` (2U angles in degrees, as
/// `--nominal-deg`, or a sensor preset / sensor TOML file, as `--sensor`) over the default layout.
/// Returns a dict of (N,) arrays: `phi_rad` in [0, pi), `d`, `residual_v`, `condition`, `flags`
/// (uint8 bits, `skypol.SOLVE_FLAGS`). Non-finite voltages raise `ValueError`.
#[pyfunction]
#[pyo3(signature = (volts, method = "ls", units = None, calib = None))]
pub(super) fn solve<'py>(
    py: Python<'py>,
    volts: &Bound<'py, PyAny>,
    method: &str,
    units: Option<&Bound<'py, PyAny>>,
    calib: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let method = method_arg(method)?;
    let (mut v, n, n_units) = volts_arg(volts)?;
    check_finite(&v, n_units, "volts")?;
    let (units, biases, source) =
        geometry(calib.filter(|c| !c.is_none()), units.filter(|u| !u.is_none()), n_units)?;
    let ls =
        LsSolver::new(&units).map_err(|e| bad_input(format!("{source}: {e}{}", layout_hint(&source))))?;
    let sols = detach_interruptible(
        py,
        n <= INTERRUPT_ROWS,
        || {},
        |cancel| {
            for row in v.chunks_exact_mut(n_units) {
                skypol_solver::subtract_biases(row, &biases);
            }
            solve_rows(method, &ls, &v, &units, n_units, cancel)
        },
    )?
    .map_err(|(i, e)| bad_input(format!("volts row {i}: {e} ({source})")))?;
    debug_assert_eq!(sols.len(), n);
    let d = PyDict::new(py);
    d.set_item("phi_rad", PyArray1::from_iter(py, sols.iter().map(|s| s.phi_rad)))?;
    d.set_item("d", PyArray1::from_iter(py, sols.iter().map(|s| s.d)))?;
    d.set_item("residual_v", PyArray1::from_iter(py, sols.iter().map(|s| s.residual)))?;
    d.set_item("condition", PyArray1::from_iter(py, sols.iter().map(|s| s.condition)))?;
    d.set_item("flags", PyArray1::from_iter(py, sols.iter().map(|s| s.flags.0)))?;
    Ok(d)
}

/// The names of the set solver flags of `flags` (`"good"` for 0), `|`-joined as the CLI writes
/// them.
#[pyfunction]
pub(super) fn solve_flag_names(flags: u8) -> String {
    SolveFlags(flags).to_string()
}
