//! The installation angles the hardware calls assume, chosen as the CLI chooses them: a
//! calibration (`calib=`, a `Calibration` or a `calib.json` path, as `--calib`) over given angles
//! (`units=[a11, a12, ...]` degrees, as `--nominal-deg`) or a sensor preset or sensor file
//! (`units="NAME"`, as `--sensor`) over the default layout.

use std::path::Path;

use pyo3::prelude::*;
use pyo3::types::PyString;
use skypol_data::calibfile::CalibFile;
use skypol_data::layout::read_unit_layout;
use skypol_solver::{PolOpUnit, evenly_spaced_units};

use super::calibration::Calibration;
use crate::{bad_input, input_error, path_arg};

/// A `calib` argument: a `Calibration` or a path to `calib.json`.
pub(super) fn calib_arg(obj: &Bound<'_, PyAny>) -> PyResult<CalibFile> {
    if let Ok(c) = obj.cast::<Calibration>() {
        return Ok(c.get().file.clone());
    }
    let p = path_arg(obj, "calib")?;
    CalibFile::load(Path::new(&p)).map_err(input_error)
}

/// Installation angles in degrees, 2 per unit (flat or (U, 2)), as `--nominal-deg`.
pub(super) fn nominal_deg_arg(obj: &Bound<'_, PyAny>, name: &str, n_units: usize) -> PyResult<Vec<f64>> {
    let np = obj.py().import("numpy")?;
    let flat = np
        .call_method1("ravel", (np.call_method1("asarray", (obj, "float64"))?,))
        .map_err(|e| bad_input(format!("{name}: {e}; need 2 angles per unit, degrees")))?;
    let v: Vec<f64> = flat.call_method0("tolist")?.extract()?;
    if v.len() != 2 * n_units || v.iter().any(|x| !x.is_finite()) {
        return Err(bad_input(format!(
            "{name}: got {} values {v:?}; need 2 finite angles per unit ({} for the {n_units} units of volts)",
            v.len(),
            2 * n_units
        )));
    }
    Ok(v)
}

/// Installation angles and biases: `calib` over `units` (angles, or a preset / sensor file) over
/// the default layout, as `skypol solve`; with where they came from.
pub(super) fn geometry(
    calib: Option<&Bound<'_, PyAny>>,
    units: Option<&Bound<'_, PyAny>>,
    n_units: usize,
) -> PyResult<(Vec<PolOpUnit>, Vec<f64>, String)> {
    if let Some(c) = calib {
        let f = calib_arg(c)?;
        if f.n_units() != n_units {
            return Err(bad_input(format!(
                "calib: calibration for {} units, but volts has {n_units} columns",
                f.n_units()
            )));
        }
        let source = format!("calib ({} units)", f.n_units());
        return Ok((f.solver_units(), f.biases_v.clone(), source));
    }
    if let Some(u) = units {
        if u.is_instance_of::<PyString>() {
            let spec: String = u.extract()?;
            let layout = read_unit_layout(&spec, &skypol_sim::scenario::sensor::preset_layouts())
                .map_err(input_error)?;
            if layout.units.len() != n_units {
                return Err(bad_input(format!(
                    "{}: the sensor has {} units but volts has {n_units} columns",
                    layout.source,
                    layout.units.len()
                )));
            }
            return Ok((layout.units, vec![0.0; n_units], layout.source));
        }
        let v = nominal_deg_arg(u, "units", n_units)?;
        let units = v.chunks(2).map(|c| PolOpUnit::from_deg(c[0], c[1])).collect();
        return Ok((units, vec![0.0; n_units], format!("units {v:?} deg")));
    }
    Ok((
        evenly_spaced_units(n_units),
        vec![0.0; n_units],
        format!("nominal layout (i-1)*180/{n_units} deg, crossed pairs"),
    ))
}

/// The hint for a degenerate default layout (as `skypol solve`'s, naming the arguments).
pub(super) fn layout_hint(source: &str) -> &'static str {
    if source.starts_with("nominal layout") {
        "; give the installation angles with units=[a11, a12, a21, a22, ...] (degrees) or calib="
    } else {
        ""
    }
}
