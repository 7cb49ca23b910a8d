//! `skypol._skypol`: the native module of the Python package `skypol` (PyO3).
//!
//! Every function calls the library functions the `skypol` CLI calls (ARCHITECTURE.md, "Entry
//! points"); nothing of the physics or of a file format is implemented here. What is here: the
//! conversion of numpy arrays to and from the library's types, the errors as Python exceptions
//! (bad input is a `ValueError` carrying the CLI's message, with argument names where the CLI
//! names a flag; a calibration that did not converge is a `skypol.CalibrationError`), and the
//! GIL released around every call that does per-sample work, with Ctrl-C checked while it runs
//! ([`interrupt`]).
//!
//! Modules: [`scenario`] (`Scenario`), [`sky`] (`Sky`: Stokes, maps, sun) and [`stokes_out`]
//! (its output), [`hardware`] (`solve`, `calibrate`, `Calibration`, `heading`), [`sim`]
//! (`simulate`, `run`).

use numpy::{PyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyString;

mod hardware;
mod interrupt;
mod scenario;
mod sim;
mod sky;
mod stokes_out;

pyo3::create_exception!(
    skypol,
    CalibrationError,
    pyo3::exceptions::PyRuntimeError,
    "A calibration that did not converge or failed its health checks (the CLI's exit code 3); the \
     message carries what failed, the likely cause and the iteration history."
);

/// Bad input: a `ValueError` with the message.
pub(crate) fn bad_input(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

/// A library's input error (scenario key, file, flag) as the CLI prints it, as a `ValueError`.
pub(crate) fn input_error(e: skypol_data::InputError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A run's error: bad input (the scenario, the output folder) is a `ValueError`, a failed write
/// an `OSError`, anything else a `RuntimeError`.
pub(crate) fn run_error(e: skypol_sim::run::RunError) -> PyErr {
    use skypol_data::io::OutDirError;
    use skypol_sim::run::RunError;
    match e {
        RunError::Input(i) => input_error(i),
        RunError::OutDir(o @ (OutDirError::NotEmpty(_) | OutDirError::NotADir(_))) => {
            bad_input(o.to_string())
        }
        RunError::OutDir(o) => PyOSError::new_err(o.to_string()),
        RunError::Write { .. } => PyOSError::new_err(e.to_string()),
        other => PyRuntimeError::new_err(other.to_string()),
    }
}

/// `value` as JSON text, then as Python objects (`json.loads`): dicts, lists, floats, ints, str.
pub(crate) fn json_to_py<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// A path argument (`str` or `os.PathLike`) as a string.
pub(crate) fn path_arg(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<String> {
    if obj.is_instance_of::<PyString>() {
        return obj.extract::<String>();
    }
    let os = obj.py().import("os")?;
    match os.call_method1("fspath", (obj,)) {
        Ok(p) => Ok(p.extract::<String>()?),
        Err(_) => Err(bad_input(format!("{name}: need a path (str or os.PathLike), got {}", type_name(obj)))),
    }
}

/// The Python type name of `obj`, for messages.
pub(crate) fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into())
}

/// `obj` as a C-contiguous float64 array (no copy when it is one already; otherwise
/// `numpy.ascontiguousarray(obj, dtype=float64)`), with `ndim` dimensions and, where `cols` is
/// given, that many columns. Errors name the argument.
pub(crate) fn f64_array<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    ndim: usize,
    cols: Option<usize>,
    what: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let arr = match obj.cast::<PyArrayDyn<f64>>() {
        Ok(a) if a.is_c_contiguous() => a.clone(),
        _ => {
            let np = obj.py().import("numpy")?;
            let conv = np.call_method1("ascontiguousarray", (obj, "float64")).map_err(|e| {
                bad_input(format!(
                    "{name}: cannot convert {} to a float64 array ({e}); need {what}",
                    type_name(obj)
                ))
            })?;
            conv.cast_into::<PyArrayDyn<f64>>()
                .map_err(|_| bad_input(format!("{name}: not a float64 array; need {what}")))?
        }
    };
    let shape = arr.shape().to_vec();
    if shape.len() != ndim || cols.is_some_and(|c| shape.get(1) != Some(&c)) {
        return Err(bad_input(format!("{name}: shape {shape:?}; need {what}")));
    }
    Ok(arr)
}

/// The first non-finite element of `values` (row-major with `cols` columns) as an error naming
/// the argument, the row and the column.
pub(crate) fn check_finite(values: &[f64], cols: usize, name: &str) -> PyResult<()> {
    match values.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(k) if cols > 1 => Err(bad_input(format!(
            "{name}[{}, {}] = {}: not a finite number (the CLI refuses such a row under --bad-rows error)",
            k / cols,
            k % cols,
            values[k]
        ))),
        Some(k) => Err(bad_input(format!("{name}[{k}] = {}: not a finite number", values[k]))),
    }
}

/// The native module.
#[pymodule]
fn _skypol(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("CalibrationError", m.py().get_type::<CalibrationError>())?;
    scenario::register(m)?;
    sky::register(m)?;
    hardware::register(m)?;
    sim::register(m)?;
    Ok(())
}
