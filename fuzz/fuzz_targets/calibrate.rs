//! Calibration on arbitrary voltages and rotations: Ok or a CalibError, never a panic, never Ok
//! with non-finite parameters.
#![no_main]

use libfuzzer_sys::fuzz_target;
use skypol_calib::{CalibConfig, CalibData, Method, calibrate};

fuzz_target!(|input: (bool, bool, Vec<f64>, Vec<f64>)| {
    let (three, lm, rotations, voltages) = input;
    let n_units = if three { 3 } else { 2 };
    let n = rotations.len().min(voltages.len() / n_units).min(40);
    let data = CalibData {
        n_units,
        rotations_rad: rotations[..n].to_vec(),
        voltages_v: voltages[..n * n_units].to_vec(),
    };
    let nominal: Vec<[f64; 2]> = (0..n_units)
        .map(|i| {
            let a = i as f64 * std::f64::consts::PI / n_units as f64;
            [a, a + std::f64::consts::FRAC_PI_2]
        })
        .collect();
    let cfg = CalibConfig {
        method: if lm { Method::LevenbergMarquardt } else { Method::GaussNewton },
        max_iterations: 20,
        ..CalibConfig::default()
    };
    match calibrate(&data, &nominal, &cfg) {
        Err(e) => {
            let _ = e.to_string();
        }
        Ok(c) => {
            assert!(c.params.to_vec().iter().all(|x| x.is_finite()), "{:?}", c.params);
            assert!(c.last().indicator.is_finite());
        }
    }
});
