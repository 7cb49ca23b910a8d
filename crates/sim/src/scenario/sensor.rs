//! `[sensor]` section of a scenario file: a preset and optional overrides.
//!
//! ```toml
//! [sensor]
//! preset = "polns-xian2014"          # or "ideal" (skypol_sensor::presets)
//! # Every key below is optional; absent keys keep the preset's value.
//! units = 3                           # number of POL-OP units, >= 2 (paper layout (i-1) 180/N)
//! installation_angles_deg = [[0, 90], [60, 150], [120, 210]]   # nominal alpha_ij
//! installation_errors_deg = [[0, 0], [1, -1], [0.5, 0]]        # eps_ij; eps_11 = 0 always
//! biases_mv = [5, -5, 5]              # voltage bias b_i (each LOG104's output offset)
//! gains = [[1, 1], [1.01, 1], [1, 0.99]]                       # photodiode gain factors K_ij
//! boresight_tilts_deg = [[0, 0], [5, 90], [5, 210]]  # per unit: tilt from body z, toward the
//!                                     # body angle given (from x toward y); default all [0, 0]
//! fov_half_angle_deg = 10             # field-of-view (cut-off) half-angle
//! aperture = "collimator"             # "hard" | "collimator"
//! quadrature_rays = 64                # rays per field of view
//! polarizer_t_max = 0.85              # pass-axis transmittance, all wavelengths
//! extinction_ratio = 1000             # T_max / T_min, all wavelengths (inf = ideal)
//! noise = true                        # photodiode, LOG104 and ADC noise on/off
//! dark_current_pa = 10
//! noise_bandwidth_hz = 250
//! log104_scale_error = 0.0015         # dK (fraction)
//! log104_conformity = 1e-4            # N (fraction of K m over 5 decades)
//! log104_noise_mv = 0.2               # output noise, mV rms
//! log104_bias_current_pa = 5
//! adc_range = "+-10V"                 # "+-10V" | "0-10V" | "+-5V" | "0-5V"
//! adc_conversion_rate_hz = 500        # per channel, (0, 15400]
//! adc_quantize = true
//! adc_offset_error_mv = 0
//! adc_gain_error = 0
//! adc_noise_uv = 9.5                  # override of the datasheet noise at the conversion rate
//! ```
//!
//! Sign conventions (paper eq. 12, 17; docs/CONVENTIONS.md): `measured = true + error`, so the
//! physical polarizer axis is at `installation_angles_deg - installation_errors_deg`, and
//! `biases_mv` is added to the true voltage. The per-unit lists must have one entry per unit.
//! Degrees, mV, pA and uV exist only here; [`SensorConfig::build`] converts to SI and radians.

use serde::{Deserialize, Serialize};
use skypol_sensor::presets::{PRESET_NAMES, preset};
use skypol_sensor::{AdcRange, Aperture, PolOpUnit, Sensor, SensorParams, WireGrid};

use skypol_data::InputError;
use skypol_data::layout::{LayoutSection, PresetLayout};

/// Most POL-OP units a scenario may declare: the hardware path's bound.
pub use skypol_data::layout::MAX_UNITS;
/// Most rays per field of view.
pub const MAX_QUADRATURE_RAYS: usize = 100_000;

/// The `[sensor]` section (see the module docs for every key).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[allow(missing_docs)] // each key is documented in the module docs and in `validate`
pub struct SensorConfig {
    /// Preset name: `polns-xian2014` (default) or `ideal`.
    pub preset: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub units: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub installation_angles_deg: Option<Vec<[f64; 2]>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub installation_errors_deg: Option<Vec<[f64; 2]>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub biases_mv: Option<Vec<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gains: Option<Vec<[f64; 2]>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub boresight_tilts_deg: Option<Vec<[f64; 2]>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fov_half_angle_deg: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub aperture: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub quadrature_rays: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub polarizer_t_max: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub extinction_ratio: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dark_current_pa: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_bandwidth_hz: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub log104_scale_error: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub log104_conformity: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub log104_noise_mv: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub log104_bias_current_pa: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub adc_range: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub adc_conversion_rate_hz: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub adc_quantize: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub adc_offset_error_mv: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub adc_gain_error: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub adc_noise_uv: Option<f64>,
}

impl Default for SensorConfig {
    fn default() -> Self {
        Self {
            preset: "polns-xian2014".to_string(),
            units: None,
            installation_angles_deg: None,
            installation_errors_deg: None,
            biases_mv: None,
            gains: None,
            boresight_tilts_deg: None,
            fov_half_angle_deg: None,
            aperture: None,
            quadrature_rays: None,
            polarizer_t_max: None,
            extinction_ratio: None,
            noise: None,
            dark_current_pa: None,
            noise_bandwidth_hz: None,
            log104_scale_error: None,
            log104_conformity: None,
            log104_noise_mv: None,
            log104_bias_current_pa: None,
            adc_range: None,
            adc_conversion_rate_hz: None,
            adc_quantize: None,
            adc_offset_error_mv: None,
            adc_gain_error: None,
            adc_noise_uv: None,
        }
    }
}

/// Checks an optional value against `ok`, naming `sensor.KEY` in the error.
fn check_opt(
    source: &str,
    key: &str,
    value: Option<f64>,
    ok: impl Fn(f64) -> bool,
    allowed: &str,
) -> Result<(), InputError> {
    match value {
        Some(v) if !ok(v) => Err(InputError::new(source, format!("sensor.{key}"), v, allowed)),
        _ => Ok(()),
    }
}

fn fmt_pairs(v: &[[f64; 2]]) -> String {
    let items: Vec<String> = v.iter().map(|p| format!("[{}, {}]", p[0], p[1])).collect();
    format!("[{}]", items.join(", "))
}

impl SensorConfig {
    /// Checks every key against its allowed range; `source` names the file in errors.
    pub fn validate(&self, source: &str) -> Result<(), InputError> {
        self.build_params(source).map(|_| ())
    }

    /// The validated physics parameters (preset, then overrides).
    pub fn build_params(&self, source: &str) -> Result<SensorParams, InputError> {
        let mut p = preset(&self.preset).ok_or_else(|| {
            InputError::new(
                source,
                "sensor.preset",
                format!("{:?}", self.preset),
                format!("must be one of {}", PRESET_NAMES.map(|n| format!("\"{n}\"")).join(", ")),
            )
        })?;
        // Geometry: the unit count and nominal angles through the one layout check of the
        // hardware path (the preset's angles, the listed angles, or n evenly spaced units).
        let layout = LayoutSection {
            preset: Some(self.preset.clone()),
            units: self.units,
            installation_angles_deg: self.installation_angles_deg.clone(),
        };
        let presets = [PresetLayout {
            name: self.preset.clone(),
            angles_rad: p.units.iter().map(|u| u.alpha_nominal_rad).collect(),
        }];
        let nominal = layout.nominal_angles_rad(source, &presets)?;
        let n = nominal.len();
        let per_unit_len = |key: &str, len: usize, shown: String| -> Result<(), InputError> {
            if len == n {
                Ok(())
            } else {
                Err(InputError::new(
                    source,
                    format!("sensor.{key}"),
                    shown,
                    format!("must have one entry per unit ({n} units, {len} given)"),
                ))
            }
        };
        if n != p.units.len() || self.installation_angles_deg.is_some() {
            let template = p.units[0].clone();
            p.units =
                nominal.into_iter().map(|a| PolOpUnit { alpha_nominal_rad: a, ..template.clone() }).collect();
        }
        if let Some(e) = &self.installation_errors_deg {
            per_unit_len("installation_errors_deg", e.len(), fmt_pairs(e))?;
            if e[0][0] != 0.0 {
                return Err(InputError::new(
                    source,
                    "sensor.installation_errors_deg[0][0]",
                    e[0][0],
                    "must be 0: body x is defined by polarizer p11 (eps_11 = 0, Xian et al. 2014 eq. 17)",
                ));
            }
            for (i, pair) in e.iter().enumerate() {
                for (j, v) in pair.iter().enumerate() {
                    if !(v.is_finite() && v.abs() <= 45.0) {
                        return Err(InputError::new(
                            source,
                            format!("sensor.installation_errors_deg[{i}][{j}]"),
                            v,
                            "must be a finite angle in [-45, 45] deg",
                        ));
                    }
                }
                p.units[i].alpha_error_rad = [pair[0].to_radians(), pair[1].to_radians()];
            }
        }
        if let Some(b) = &self.biases_mv {
            per_unit_len("biases_mv", b.len(), format!("{b:?}"))?;
            for (i, v) in b.iter().enumerate() {
                if !(v.is_finite() && v.abs() <= 1000.0) {
                    return Err(InputError::new(
                        source,
                        format!("sensor.biases_mv[{i}]"),
                        v,
                        "must be finite, in [-1000, 1000] mV",
                    ));
                }
                p.units[i].log104.offset_v = v * 1e-3;
            }
        }
        if let Some(g) = &self.gains {
            per_unit_len("gains", g.len(), fmt_pairs(g))?;
            for (i, pair) in g.iter().enumerate() {
                for (j, v) in pair.iter().enumerate() {
                    if !(v.is_finite() && *v > 0.0 && *v <= 100.0) {
                        return Err(InputError::new(
                            source,
                            format!("sensor.gains[{i}][{j}]"),
                            v,
                            "must be a gain factor in (0, 100]",
                        ));
                    }
                }
                p.units[i].gain = *pair;
            }
        }
        if let Some(b) = &self.boresight_tilts_deg {
            per_unit_len("boresight_tilts_deg", b.len(), fmt_pairs(b))?;
            for (i, [tilt, toward]) in b.iter().enumerate() {
                if !(tilt.is_finite() && (0.0..=60.0).contains(tilt)) {
                    return Err(InputError::new(
                        source,
                        format!("sensor.boresight_tilts_deg[{i}][0]"),
                        tilt,
                        "the tilt from body z must be in [0, 60] deg",
                    ));
                }
                if !(toward.is_finite() && toward.abs() <= 360.0) {
                    return Err(InputError::new(
                        source,
                        format!("sensor.boresight_tilts_deg[{i}][1]"),
                        toward,
                        "the direction of the tilt must be a finite body angle in [-360, 360] deg",
                    ));
                }
                let (t, a) = (tilt.to_radians(), toward.to_radians());
                p.units[i].boresight_body = glam::DVec3::new(t.sin() * a.cos(), t.sin() * a.sin(), t.cos());
            }
        }
        check_opt(
            source,
            "fov_half_angle_deg",
            self.fov_half_angle_deg,
            |v| v > 0.0 && v < 90.0,
            "must be in (0, 90) deg",
        )?;
        if let Some(f) = self.fov_half_angle_deg {
            p.fov_half_angle_rad = f.to_radians();
        }
        if let Some(a) = &self.aperture {
            p.aperture = match a.as_str() {
                "hard" => Aperture::HardCone,
                "collimator" => Aperture::Collimator,
                _ => {
                    return Err(InputError::new(
                        source,
                        "sensor.aperture",
                        format!("{a:?}"),
                        "must be \"hard\" or \"collimator\"",
                    ));
                }
            };
        }
        if let Some(q) = self.quadrature_rays {
            if !(1..=MAX_QUADRATURE_RAYS).contains(&q) {
                return Err(InputError::new(
                    source,
                    "sensor.quadrature_rays",
                    q,
                    format!("must be in 1..={MAX_QUADRATURE_RAYS}"),
                ));
            }
            p.quadrature_rays = q;
        }
        check_opt(
            source,
            "polarizer_t_max",
            self.polarizer_t_max,
            |v| v > 0.0 && v <= 1.0,
            "must be in (0, 1]",
        )?;
        check_opt(
            source,
            "extinction_ratio",
            self.extinction_ratio,
            |v| v >= 1.0,
            "must be >= 1 (T_max / T_min; inf = ideal polarizer)",
        )?;
        if self.polarizer_t_max.is_some() || self.extinction_ratio.is_some() {
            let t = self.polarizer_t_max.unwrap_or_else(|| p.polarizer.t_max.at(550.0));
            p.polarizer = match self.extinction_ratio {
                Some(er) => WireGrid::constant(t, er),
                None => WireGrid { t_max: skypol_sensor::SpectralCurve::constant(t), ..p.polarizer },
            };
        }
        if let Some(b) = self.noise {
            p.noise = b;
        }
        let finite_nonneg = |v: f64| v.is_finite() && v >= 0.0;
        check_opt(
            source,
            "dark_current_pa",
            self.dark_current_pa,
            finite_nonneg,
            "must be finite and >= 0 pA",
        )?;
        if let Some(v) = self.dark_current_pa {
            p.photodiode.dark_current_a = v * 1e-12;
        }
        check_opt(
            source,
            "noise_bandwidth_hz",
            self.noise_bandwidth_hz,
            |v| v.is_finite() && v > 0.0,
            "must be finite and > 0 Hz",
        )?;
        if let Some(v) = self.noise_bandwidth_hz {
            p.photodiode.noise_bandwidth_hz = v;
        }
        check_opt(
            source,
            "log104_scale_error",
            self.log104_scale_error,
            |v| v.abs() < 1.0,
            "must be a fraction in (-1, 1) (datasheet 0.0015)",
        )?;
        check_opt(
            source,
            "log104_conformity",
            self.log104_conformity,
            |v| (0.0..=0.01).contains(&v),
            "must be a fraction in [0, 0.01] (datasheet 1e-4)",
        )?;
        check_opt(
            source,
            "log104_noise_mv",
            self.log104_noise_mv,
            finite_nonneg,
            "must be finite and >= 0 mV",
        )?;
        check_opt(
            source,
            "log104_bias_current_pa",
            self.log104_bias_current_pa,
            |v| v.is_finite() && v.abs() <= 1e6,
            "must be finite, in [-1e6, 1e6] pA",
        )?;
        for u in &mut p.units {
            if let Some(v) = self.log104_scale_error {
                u.log104.scale_error = v;
            }
            if let Some(v) = self.log104_conformity {
                u.log104.log_conformity = v;
            }
            if let Some(v) = self.log104_noise_mv {
                u.log104.output_noise_v = v * 1e-3;
            }
            if let Some(v) = self.log104_bias_current_pa {
                u.log104.bias_current_a = [v * 1e-12; 2];
            }
        }
        if let Some(r) = &self.adc_range {
            p.adc.range = AdcRange::from_name(r).ok_or_else(|| {
                let names: Vec<String> = AdcRange::ALL.iter().map(|(_, n)| format!("\"{n}\"")).collect();
                InputError::new(
                    source,
                    "sensor.adc_range",
                    format!("{r:?}"),
                    format!("the AD7734 has the ranges {}", names.join(", ")),
                )
            })?;
        }
        check_opt(
            source,
            "adc_conversion_rate_hz",
            self.adc_conversion_rate_hz,
            |v| v > 0.0 && v <= skypol_sensor::ad7734::MAX_CONVERSION_RATE_HZ,
            "must be in (0, 15400] Hz (AD7734)",
        )?;
        if let Some(v) = self.adc_conversion_rate_hz {
            p.adc.conversion_rate_hz = v;
        }
        if let Some(b) = self.adc_quantize {
            p.adc.quantize = b;
        }
        check_opt(
            source,
            "adc_offset_error_mv",
            self.adc_offset_error_mv,
            |v| v.is_finite() && v.abs() <= 1000.0,
            "must be finite, in [-1000, 1000] mV",
        )?;
        if let Some(v) = self.adc_offset_error_mv {
            p.adc.offset_error_v = v * 1e-3;
        }
        check_opt(
            source,
            "adc_gain_error",
            self.adc_gain_error,
            |v| v.abs() < 0.5,
            "must be a fraction in (-0.5, 0.5)",
        )?;
        if let Some(v) = self.adc_gain_error {
            p.adc.gain_error = v;
        }
        check_opt(source, "adc_noise_uv", self.adc_noise_uv, finite_nonneg, "must be finite and >= 0 uV")?;
        if let Some(v) = self.adc_noise_uv {
            p.adc.noise_override_v = Some(v * 1e-6);
        }
        // The sensor's own checks are a backstop; its keys are physics names.
        Sensor::new(p.clone())
            .map_err(|e| InputError::new(source, format!("sensor ({})", e.key), e.value, e.allowed))?;
        Ok(p)
    }

    /// The validated sensor.
    pub fn build(&self, source: &str) -> Result<Sensor, InputError> {
        let p = self.build_params(source)?;
        Sensor::new(p).map_err(|e| InputError::new(source, format!("sensor ({})", e.key), e.value, e.allowed))
    }
}

/// Every sensor preset's nominal installation angles, radians, for the layout reader of the
/// hardware path (`skypol_data::layout::read_unit_layout`: `--sensor PRESET` in `skypol solve`
/// and `heading`, and the Python `sensor=` argument). The presets belong to the sensor model,
/// the reader to the data crate; this crate knows both.
pub fn preset_layouts() -> Vec<PresetLayout> {
    PRESET_NAMES
        .iter()
        .filter_map(|&name| {
            let p = preset(name)?;
            Some(PresetLayout {
                name: name.into(),
                angles_rad: p.units.iter().map(|u| u.alpha_nominal_rad).collect(),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> SensorConfig {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn default_is_the_paper_preset() {
        let p = parse("").build_params("f").unwrap();
        assert_eq!(p, skypol_sensor::presets::polns_xian2014());
        let p = parse("preset = \"ideal\"").build_params("f").unwrap();
        assert_eq!(p, skypol_sensor::presets::ideal());
    }

    #[test]
    fn overrides_apply_with_the_papers_signs_and_units() {
        let p = parse(
            "installation_errors_deg = [[0, 1], [-2, 0], [0, 3]]\nbiases_mv = [5, -5, 10]\n\
             gains = [[1, 1.1], [1, 1], [0.9, 1]]\nfov_half_angle_deg = 5\nquadrature_rays = 16\n\
             extinction_ratio = 1000\npolarizer_t_max = 0.8\nadc_range = \"+-5V\"\nnoise = false\n\
             dark_current_pa = 2\nlog104_noise_mv = 0.5\nadc_noise_uv = 3",
        )
        .build_params("f")
        .unwrap();
        assert!((p.units[1].alpha_error_rad[0] - (-2f64).to_radians()).abs() < 1e-15);
        // Physical axis = nominal - error: unit 3, polarizer 2 at 210 - 3 deg.
        assert!((p.units[2].alpha_true_rad(1).to_degrees() - 207.0).abs() < 1e-12);
        assert_eq!(p.units[2].log104.offset_v, 0.01);
        assert_eq!(p.units[0].gain, [1.0, 1.1]);
        assert!((p.fov_half_angle_rad.to_degrees() - 5.0).abs() < 1e-12);
        assert_eq!(p.quadrature_rays, 16);
        assert_eq!(p.polarizer.transmittances(450.0), (0.8, 0.8 / 1000.0));
        assert_eq!(p.adc.range, AdcRange::Bipolar5);
        assert!(!p.noise);
        assert_eq!(p.photodiode.dark_current_a, 2e-12);
        assert_eq!(p.units[1].log104.output_noise_v, 0.5e-3);
        assert_eq!(p.adc.noise_override_v, Some(3e-6));
        let p = parse("boresight_tilts_deg = [[0, 0], [10, 90], [0, 0]]").build_params("f").unwrap();
        let b = p.units[1].boresight_body;
        let t = 10f64.to_radians();
        assert!((b - glam::DVec3::new(0.0, t.sin(), t.cos())).length() < 1e-15);
        // The tilted unit's polarizer axes stay perpendicular to its boresight.
        assert!(p.units[1].axis_body(0).dot(b).abs() < 1e-15);
        assert_eq!(p.units[0].boresight_body, glam::DVec3::Z);
    }

    #[test]
    fn unit_count_and_layout() {
        let p = parse("units = 4").build_params("f").unwrap();
        assert_eq!(p.units.len(), 4);
        assert!((p.units[1].alpha_nominal_rad[0].to_degrees() - 45.0).abs() < 1e-12);
        let p = parse("installation_angles_deg = [[0, 90], [58.6, 147.4]]").build_params("f").unwrap();
        assert_eq!(p.units.len(), 2);
        assert!((p.units[1].alpha_nominal_rad[1].to_degrees() - 147.4).abs() < 1e-12);
    }

    #[test]
    fn bad_values_name_key_value_and_allowed() {
        for (text, key, allowed) in [
            ("preset = \"xian\"", "sensor.preset", "polns-xian2014"),
            ("units = 1", "sensor.units", "2..="),
            ("units = 3\ninstallation_angles_deg = [[0, 90], [45, 135]]", "sensor.units", "must equal"),
            ("fov_half_angle_deg = 0", "sensor.fov_half_angle_deg", "(0, 90)"),
            ("fov_half_angle_deg = -3", "sensor.fov_half_angle_deg", "(0, 90)"),
            ("quadrature_rays = 0", "sensor.quadrature_rays", "1..="),
            ("extinction_ratio = 0.5", "sensor.extinction_ratio", ">= 1"),
            ("polarizer_t_max = 1.5", "sensor.polarizer_t_max", "(0, 1]"),
            ("polarizer_t_max = 0", "sensor.polarizer_t_max", "(0, 1]"),
            ("adc_range = \"+-2.5V\"", "sensor.adc_range", "\"+-10V\""),
            ("adc_conversion_rate_hz = 20000", "sensor.adc_conversion_rate_hz", "15400"),
            ("biases_mv = [1, 2]", "sensor.biases_mv", "one entry per unit"),
            (
                "installation_errors_deg = [[1, 0], [0, 0], [0, 0]]",
                "sensor.installation_errors_deg[0][0]",
                "eps_11",
            ),
            ("gains = [[1, 1], [0, 1], [1, 1]]", "sensor.gains[1][0]", "(0, 100]"),
            ("aperture = \"round\"", "sensor.aperture", "collimator"),
            (
                "boresight_tilts_deg = [[0, 0], [70, 0], [0, 0]]",
                "sensor.boresight_tilts_deg[1][0]",
                "[0, 60]",
            ),
        ] {
            let e = parse(text).validate("s.toml").unwrap_err();
            assert_eq!((e.source.as_str(), e.key.as_str()), ("s.toml", key), "{text}: {e}");
            assert!(e.allowed.contains(allowed), "{text}: {e}");
        }
        assert!(toml::from_str::<SensorConfig>("fov_deg = 3").is_err(), "unknown keys are rejected");
    }
}
