//! `Calibration`: a calibration result, what `skypol calibrate` writes to `calib.json`
//! (`skypol_data::calibfile::CalibFile`), read, written and inspected from Python.

use std::path::Path;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyString;
use skypol_data::calibfile::CalibFile;

use crate::{bad_input, input_error, json_to_py, path_arg};

/// A calibration result: what `skypol calibrate` writes to `calib.json`.
#[pyclass(module = "skypol", frozen, from_py_object)]
#[derive(Clone)]
pub struct Calibration {
    /// The file's contents.
    pub file: CalibFile,
}

fn pairs_array<'py>(py: Python<'py>, v: &[[f64; 2]]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = v.iter().flatten().copied().collect();
    PyArray1::from_vec(py, flat).reshape([v.len(), 2])
}

#[pymethods]
impl Calibration {
    /// Reads a `calib.json` (a path, `str` or `os.PathLike`) or parses its JSON text; validated
    /// as `skypol solve --calib` validates it (`ValueError` naming the file and key).
    #[staticmethod]
    fn from_json(path_or_text: &Bound<'_, PyAny>) -> PyResult<Self> {
        if path_or_text.is_instance_of::<PyString>() {
            let t: String = path_or_text.extract()?;
            if t.trim_start().starts_with('{') {
                return Ok(Self { file: CalibFile::parse(&t, "<calibration text>").map_err(input_error)? });
            }
        }
        let p = path_arg(path_or_text, "path_or_text")?;
        Ok(Self { file: CalibFile::load(Path::new(&p)).map_err(input_error)? })
    }

    /// The JSON text `skypol calibrate` writes (byte for byte the same serialisation).
    fn to_json(&self) -> String {
        self.file.to_json()
    }

    /// The contents as a dict (the JSON's keys).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = serde_json::to_value(&self.file).map_err(|e| bad_input(e.to_string()))?;
        json_to_py(py, &v)
    }

    /// Writes the JSON atomically (temporary name, then rename).
    fn save(&self, path: &Bound<'_, PyAny>) -> PyResult<()> {
        let p = path_arg(path, "path")?;
        self.file
            .save(Path::new(&p))
            .map_err(|e| pyo3::exceptions::PyOSError::new_err(format!("writing {p}: {e}")))
    }

    /// Calibrated installation angles, (U, 2) degrees (`alpha = alpha_nominal - eps`).
    #[getter]
    fn installation_angles_deg<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        pairs_array(py, &self.file.installation_angles_deg)
    }
    /// Voltage biases, (U,) V (subtracted from the measured voltages).
    #[getter]
    fn biases_v<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.file.biases_v)
    }
    /// Installation-angle errors eps, (U, 2) degrees (`None` for lssvm).
    #[getter]
    fn installation_errors_deg<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        self.file.installation_errors_deg.as_deref().map(|v| pairs_array(py, v)).transpose()
    }
    /// Standard errors of eps, (U, 2) degrees.
    #[getter]
    fn installation_errors_se_deg<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        self.file.installation_errors_se_deg.as_deref().map(|v| pairs_array(py, v)).transpose()
    }
    /// Standard errors of the biases, (U,) V.
    #[getter]
    fn biases_se_v<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.file.biases_se_v.as_deref().map(|v| PyArray1::from_slice(py, v))
    }
    /// Nominal installation angles, (U, 2) degrees.
    #[getter]
    fn nominal_angles_deg<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        self.file.nominal_angles_deg.as_deref().map(|v| pairs_array(py, v)).transpose()
    }
    /// The reference angle phi_0, degrees.
    #[getter]
    fn phi0_deg(&self) -> Option<f64> {
        self.file.phi0_deg
    }
    /// Standard error of phi_0, degrees.
    #[getter]
    fn phi0_se_deg(&self) -> Option<f64> {
        self.file.phi0_se_deg
    }
    /// `threshold`, `stationary` or `fixed_iterations` (docs/ERRORS.md).
    #[getter]
    fn stop_reason(&self) -> Option<String> {
        self.file.stop_reason.clone()
    }
    /// `gn`, `lm` or `lssvm`.
    #[getter]
    fn method(&self) -> Option<String> {
        self.file.method.clone()
    }
    /// The iterations: a list of dicts (`iteration`, `indicator`, `angle_rms_deg`,
    /// `voltage_rms_v`, `installation_errors_deg`, `biases_v`, `phi0_deg`).
    #[getter]
    fn history<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = serde_json::to_value(&self.file.indicator_history).map_err(|e| bad_input(e.to_string()))?;
        json_to_py(py, &v)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<Calibration>().is_ok_and(|o| o.get().file == self.file)
    }

    fn __repr__(&self) -> String {
        format!(
            "Calibration(method={:?}, units={}, stop_reason={:?})",
            self.file.method.as_deref().unwrap_or("?"),
            self.file.n_units(),
            self.file.stop_reason.as_deref().unwrap_or("")
        )
    }
}
