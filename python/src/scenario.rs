//! `Scenario`: a scenario file (or text) parsed and validated as every CLI verb does
//! (`skypol_sim::Scenario::parse`, `Scenario::validate`, errors located by
//! `skypol_sim::scenario::locate_error`, as the CLI's `scenario_arg::load_valid`).

use std::path::Path;

use pyo3::prelude::*;
use pyo3::types::PyString;
use skypol_sim::scenario::calibration::with_every_key;
use skypol_sim::scenario::{DEFAULT_SCENARIO_NAME, DEFAULT_SCENARIO_TOML, locate_error, read_text};

use crate::{input_error, json_to_py, path_arg};

/// The source name of a scenario given as text.
const TEXT_SOURCE: &str = "<scenario text>";

/// A validated scenario.
#[pyclass(module = "skypol", frozen, from_py_object)]
#[derive(Clone)]
pub struct Scenario {
    /// The parsed, validated scenario.
    pub inner: skypol_sim::Scenario,
    /// Its name in messages: the path, the embedded default's name, or `<scenario text>`.
    pub source: String,
}

impl Scenario {
    /// Parses `text` (named `source` in messages) and validates the whole scenario.
    pub fn parse_valid(text: &str, source: &str) -> PyResult<Self> {
        let inner = skypol_sim::Scenario::parse(text, source).map_err(input_error)?;
        inner.validate(source).map_err(|e| input_error(locate_error(e, text, source)))?;
        Ok(Self { inner, source: source.to_string() })
    }
}

/// Whether a `str` argument names a file rather than holding TOML text: one line that names an
/// existing file or ends in `.toml`.
fn looks_like_path(s: &str) -> bool {
    !s.contains('\n') && (s.trim_end().ends_with(".toml") || Path::new(s).is_file())
}

#[pymethods]
impl Scenario {
    /// Parses and validates a scenario: a path (`str` naming a file, or `os.PathLike`) or TOML
    /// text. Raises `ValueError` with the CLI's message (`FILE:LINE:COL: key `KEY` = VALUE:
    /// ALLOWED`).
    #[staticmethod]
    fn from_toml(path_or_text: &Bound<'_, PyAny>) -> PyResult<Self> {
        let text_arg: Option<String> =
            if path_or_text.is_instance_of::<PyString>() { Some(path_or_text.extract()?) } else { None };
        match text_arg {
            Some(t) if !looks_like_path(&t) => Self::parse_valid(&t, TEXT_SOURCE),
            _ => {
                let path = path_arg(path_or_text, "path_or_text")?;
                let text = read_text(Path::new(&path)).map_err(input_error)?;
                Self::parse_valid(&text, &path)
            }
        }
    }

    /// The embedded default scenario (`skies/default.toml`, what `skypol run` runs without one).
    #[staticmethod]
    fn default() -> PyResult<Self> {
        Self::parse_valid(DEFAULT_SCENARIO_TOML, DEFAULT_SCENARIO_NAME)
    }

    /// The resolved scenario (every default filled in) as a dict: what `skypol check` prints, as
    /// nested dicts (keys the CLI's TOML omits, unset options, are left out here too).
    fn check<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut v = with_every_key(|| serde_json::to_value(&self.inner))
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        drop_nulls(&mut v);
        json_to_py(py, &v)
    }

    /// The resolved scenario as TOML, the text `skypol check` prints after its first line.
    fn to_toml(&self) -> PyResult<String> {
        with_every_key(|| toml::to_string(&self.inner))
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
    }

    /// Where the scenario came from (the path, the embedded default's name, or `<scenario text>`).
    #[getter]
    fn source(&self) -> &str {
        &self.source
    }

    /// The scenario's title (`None` when it has none).
    #[getter]
    fn title(&self) -> Option<String> {
        self.inner.title.clone()
    }

    /// The master seed (`sampling.seed`).
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.sampling.seed
    }

    /// The start of the run, s since the Unix epoch (`site.start_utc`).
    #[getter]
    fn start_unix_s(&self) -> PyResult<f64> {
        self.inner.site.start_unix_s(&self.source).map_err(input_error)
    }

    fn __repr__(&self) -> String {
        format!("Scenario(source={:?}, title={:?})", self.source, self.inner.title.as_deref().unwrap_or(""))
    }
}

/// Removes every `null` (an unset option: TOML has no null and omits them).
fn drop_nulls(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(m) => {
            m.retain(|_, x| !x.is_null());
            m.values_mut().for_each(drop_nulls);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(drop_nulls),
        _ => {}
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Scenario>()
}
