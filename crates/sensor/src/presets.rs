//! Sensor presets: `polns-xian2014` (the paper's sensor) and `ideal`.

use glam::DVec3;

use crate::ad7734::Ad7734;
use crate::geometry::{PolOpUnit, paper_layout_rad};
use crate::log104::Log104;
use crate::photodiode::Photodiode;
use crate::polarizer::WireGrid;
use crate::quadrature::Aperture;
use crate::sensor::SensorParams;

/// Names accepted by [`preset`].
pub const PRESET_NAMES: [&str; 2] = ["polns-xian2014", "ideal"];

/// The preset called `name`, if any.
pub fn preset(name: &str) -> Option<SensorParams> {
    match name {
        "polns-xian2014" => Some(polns_xian2014()),
        "ideal" => Some(ideal()),
        _ => None,
    }
}

fn units(log104: Log104) -> Vec<PolOpUnit> {
    paper_layout_rad(3)
        .into_iter()
        .map(|a| PolOpUnit {
            alpha_nominal_rad: a,
            alpha_error_rad: [0.0; 2],
            boresight_body: DVec3::Z,
            gain: [1.0; 2],
            log104: log104.clone(),
        })
        .collect()
}

/// The sensor of Xian et al. 2014 (sec. 2.1): three POL-OP units at 0/60/120 deg with their
/// crossed partners at +90 deg (eq. 3), all looking along body z; S1087 photodiodes; LOG104 with
/// datasheet typical errors (dK 0.15 %, V_os 3 mV, Ib 5 pA, conformity 0.01 %); AD7734 on
/// +-10 V at 500 Hz per channel (a 3-channel scan takes 6 ms, so 100 Hz sampling as in the paper's
/// sec. 5.2 fits). Installation errors 0 and matched gains (set them in the scenario).
///
/// ASSUMED (the paper gives neither): the field of view is a collimating tube with a 10 deg
/// cut-off half-angle, and the polarizers are typical visible wire grids
/// ([`WireGrid::typical_visible`]: T_max 0.85, extinction 500 at 450 nm to 5000 at 650 nm).
/// Quadrature: 64 rays per field of view.
pub fn polns_xian2014() -> SensorParams {
    SensorParams {
        units: units(Log104::datasheet_typical()),
        fov_half_angle_rad: 10f64.to_radians(),
        aperture: Aperture::Collimator,
        quadrature_rays: 64,
        polarizer: WireGrid::typical_visible(),
        photodiode: Photodiode::s1087(),
        adc: Ad7734::preset(),
        noise: true,
    }
}

/// The ideal limit: the paper's geometry with a single boresight ray (Q = 1, 1 deg hard cone),
/// ideal polarizers, matched S1087 diodes without dark current, ideal LOG104s, no noise and no
/// quantization. Its voltages are the paper's eq. (2).
pub fn ideal() -> SensorParams {
    SensorParams {
        units: units(Log104::ideal()),
        fov_half_angle_rad: 1f64.to_radians(),
        aperture: Aperture::HardCone,
        quadrature_rays: 1,
        polarizer: WireGrid::ideal(),
        photodiode: Photodiode { dark_current_a: 0.0, ..Photodiode::s1087() },
        adc: Ad7734 { quantize: false, ..Ad7734::preset() },
        noise: false,
    }
}
