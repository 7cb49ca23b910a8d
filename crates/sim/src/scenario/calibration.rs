//! `[calibration]` section of a scenario file: the calibration phase (turntable protocol, light
//! source, method), validated into a [`crate::protocol::TurntableProtocol`], a light source and a
//! [`skypol_calib::CalibConfig`].
//!
//! Degrees and datasheet units at this boundary. Defaults: the paper's procedure (Xian et al.
//! 2014, sec. 5.2): LCD source at d = 0.9, 20 steps of 9.2072 deg, 10 s at 100 Hz, 10 random
//! epochs per step, the iterative least squares (Gauss-Newton).
//!
//! ```toml
//! [calibration]
//! source = "lcd"          # "lcd" (the paper's lab source) or "sky" (the scenario's sky)
//! method = "gn"           # "gn", "lm" or "lssvm"
//! steps = 20
//! step_deg = 9.2072
//! dwell_s = 10.0
//! sample_rate_hz = 100.0
//! epochs_per_step = 10    # 0 = every epoch
//! lcd_dop = 0.9
//! sky_drift = "model"     # under the sky: "model" the sun's motion during the procedure
//!                         # (SPA per epoch) or "ignore" it (then the run warns when it matters)
//! ```

use serde::{Deserialize, Serialize};
use skypol_calib::{CalibConfig, Method};

use crate::protocol::TurntableProtocol;
use crate::scenario::site::check_range;
use skypol_data::InputError;
use skypol_sky::lab::{LCD_RADIANCE_W_M2_SR_NM, LcdSource};

/// The `[calibration]` section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CalibrationConfig {
    /// Light source: `lcd` (the paper's LCD screen) or `sky` (the scenario's sky model).
    pub source: String,
    /// Calibration method: `gn` (paper, Gauss-Newton), `lm` (Levenberg-Marquardt), `lssvm`
    /// (Zhao's error curve, baseline).
    pub method: String,
    /// Turntable positions, in [2, 10000] (at least 9 distinct angles are needed for 3 units).
    pub steps: usize,
    /// Angle between positions, degrees, in (0, 180).
    pub step_deg: f64,
    /// Time at each position, s, in (0, 3600].
    pub dwell_s: f64,
    /// Sampling rate, Hz, in (0, 5000].
    pub sample_rate_hz: f64,
    /// Random epochs per position used for calibration; 0 = all.
    pub epochs_per_step: usize,
    /// Heading of the sensor at the reference position, degrees, in [-360, 360].
    pub start_heading_deg: f64,
    /// Degree of polarization of the LCD source, in [0, 1].
    pub lcd_dop: f64,
    /// World azimuth of the LCD's e-vector, degrees from north clockwise, in [-360, 360].
    pub lcd_aop_azimuth_deg: f64,
    /// LCD radiance, W m^-2 sr^-1 nm^-1 (flat over 400-700 nm), in (0, 10].
    pub lcd_radiance_w_m2_sr_nm: f64,
    /// Half-angle of the screen's cone about the zenith, degrees, in (0, 90].
    pub lcd_half_angle_deg: f64,
    /// Iteration limit (gn, lm), in [1, 10000].
    pub max_iterations: usize,
    /// Indicator threshold (paper eq. 33), in [0, 1].
    pub threshold: f64,
    /// Under the sky (`source = "sky"`): `model` adds the drift of the reference e-vector (the
    /// SPA sun of each epoch) to the rotations; `ignore` leaves it out, as a fit that does not
    /// know the site and time would (the run then warns when the drift moves an installation
    /// error by more than its standard error). Left out of serialisations when `model` (so that
    /// manifests and [`crate::sweep::scenario_hash`] stay those of the scenarios written before
    /// the key existed), except inside [`with_every_key`] (`skypol check`).
    #[serde(skip_serializing_if = "is_omitted_model")]
    pub sky_drift: String,
}

thread_local! {
    /// True while [`with_every_key`] runs on this thread.
    static EVERY_KEY: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Whether `sky_drift` is left out: at its default `model`, outside [`with_every_key`].
fn is_omitted_model(s: &str) -> bool {
    s == "model" && !EVERY_KEY.with(std::cell::Cell::get)
}

/// Runs `f` (a serialisation of a scenario on this thread) with every key written,
/// `calibration.sky_drift` at its default included: the resolved scenario `skypol check` prints.
/// Outside it, `sky_drift = "model"` is left out of serialisations (manifests, the scenario hash).
pub fn with_every_key<T>(f: impl FnOnce() -> T) -> T {
    /// Restores the previous state when `f` returns or panics.
    struct Restore(bool);
    impl Drop for Restore {
        fn drop(&mut self) {
            EVERY_KEY.with(|c| c.set(self.0));
        }
    }
    let _restore = Restore(EVERY_KEY.with(|c| c.replace(true)));
    f()
}

impl Default for CalibrationConfig {
    fn default() -> Self {
        Self {
            source: "lcd".to_string(),
            method: "gn".to_string(),
            steps: 20,
            step_deg: 9.2072,
            dwell_s: 10.0,
            sample_rate_hz: 100.0,
            epochs_per_step: 10,
            start_heading_deg: 0.0,
            lcd_dop: 0.9,
            lcd_aop_azimuth_deg: 0.0,
            lcd_radiance_w_m2_sr_nm: LCD_RADIANCE_W_M2_SR_NM,
            lcd_half_angle_deg: 60.0,
            max_iterations: 50,
            threshold: 1e-12,
            sky_drift: "model".to_string(),
        }
    }
}

/// Light source of the calibration phase.
#[derive(Clone, Debug, PartialEq)]
pub enum CalibrationSource {
    /// The LCD lab source.
    Lcd(LcdSource),
    /// The scenario's sky (built from the `[sky]` section by the caller).
    Sky,
}

/// Calibration method, validated.
#[derive(Clone, Debug, PartialEq)]
pub enum CalibrationMethod {
    /// Iterative least squares (Gauss-Newton or Levenberg-Marquardt) with these settings.
    Iterative(CalibConfig),
    /// Zhao's LS-SVM error curve.
    LsSvm,
}

impl CalibrationMethod {
    /// The name used in files (`gn`, `lm`, `lssvm`).
    pub fn name(&self) -> &'static str {
        match self {
            Self::Iterative(c) if c.method == Method::LevenbergMarquardt => "lm",
            Self::Iterative(_) => "gn",
            Self::LsSvm => "lssvm",
        }
    }
}

/// The validated calibration phase.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationPlan {
    /// Light source.
    pub source: CalibrationSource,
    /// Turntable procedure.
    pub protocol: TurntableProtocol,
    /// Method and its settings.
    pub method: CalibrationMethod,
    /// Whether the drift of the reference e-vector under the sky is modelled (`sky_drift`).
    pub model_sky_drift: bool,
}

impl CalibrationConfig {
    /// Validates the section for the calibration phase of a run (`skypol run`, and every verb that
    /// checks a scenario): as [`CalibrationConfig::validate`], and `lssvm` is refused.
    pub fn validate_for_run(&self, source: &str) -> Result<CalibrationPlan, InputError> {
        let plan = self.validate(source)?;
        if matches!(plan.method, CalibrationMethod::LsSvm) {
            return Err(InputError::new(
                source,
                "calibration.method",
                "lssvm",
                "gn or lm in `skypol run` (the LS-SVM error curve does not transfer from the lab source to \
                 the sky, paper Figure 8; use `skypol calibrate --method lssvm` on a data set instead)",
            ));
        }
        Ok(plan)
    }

    /// Validates the section; errors name the key as `calibration.<key>`.
    pub fn validate(&self, source: &str) -> Result<CalibrationPlan, InputError> {
        let key = |k: &str| format!("calibration.{k}");
        let method = match self.method.as_str() {
            "gn" | "lm" => {
                if !(1..=10_000).contains(&self.max_iterations) {
                    return Err(InputError::new(
                        source,
                        key("max_iterations"),
                        self.max_iterations,
                        "must be in [1, 10000]",
                    ));
                }
                check_range(source, &key("threshold"), self.threshold, 0.0, 1.0, "")?;
                CalibrationMethod::Iterative(CalibConfig {
                    method: if self.method == "lm" {
                        Method::LevenbergMarquardt
                    } else {
                        Method::GaussNewton
                    },
                    max_iterations: self.max_iterations,
                    threshold: self.threshold,
                    ..CalibConfig::default()
                })
            }
            "lssvm" => CalibrationMethod::LsSvm,
            other => {
                return Err(InputError::new(
                    source,
                    key("method"),
                    format!("{other:?}"),
                    "one of \"gn\", \"lm\", \"lssvm\"",
                ));
            }
        };
        if !(2..=10_000).contains(&self.steps) {
            return Err(InputError::new(source, key("steps"), self.steps, "must be in [2, 10000]"));
        }
        let step = self.step_deg;
        if !(step.is_finite() && step > 0.0 && step < 180.0) {
            return Err(InputError::new(source, key("step_deg"), step, "must be in (0, 180) degrees"));
        }
        let dwell = self.dwell_s;
        if !(dwell.is_finite() && dwell > 0.0 && dwell <= 3600.0) {
            return Err(InputError::new(source, key("dwell_s"), dwell, "must be in (0, 3600] s"));
        }
        let rate = self.sample_rate_hz;
        if !(rate.is_finite() && rate > 0.0 && rate <= 5000.0) {
            return Err(InputError::new(source, key("sample_rate_hz"), rate, "must be in (0, 5000] Hz"));
        }
        if dwell * rate < 1.0 {
            return Err(InputError::new(
                source,
                key("dwell_s"),
                dwell,
                format!("must give at least one sample per position at {rate} Hz"),
            ));
        }
        let heading =
            check_range(source, &key("start_heading_deg"), self.start_heading_deg, -360.0, 360.0, "deg")?;
        let protocol = TurntableProtocol {
            steps: self.steps,
            step_rad: step.to_radians(),
            dwell_s: dwell,
            sample_rate_hz: rate,
            epochs_per_step: if self.epochs_per_step == 0 { None } else { Some(self.epochs_per_step) },
            start_heading_rad: heading.to_radians(),
        };
        let light = match self.source.as_str() {
            "lcd" => {
                let dop = check_range(source, &key("lcd_dop"), self.lcd_dop, 0.0, 1.0, "")?;
                let az = check_range(
                    source,
                    &key("lcd_aop_azimuth_deg"),
                    self.lcd_aop_azimuth_deg,
                    -360.0,
                    360.0,
                    "deg",
                )?;
                let l = self.lcd_radiance_w_m2_sr_nm;
                if !(l.is_finite() && l > 0.0 && l <= 10.0) {
                    return Err(InputError::new(
                        source,
                        key("lcd_radiance_w_m2_sr_nm"),
                        l,
                        "must be in (0, 10] W m^-2 sr^-1 nm^-1",
                    ));
                }
                let h = self.lcd_half_angle_deg;
                if !(h.is_finite() && h > 0.0 && h <= 90.0) {
                    return Err(InputError::new(
                        source,
                        key("lcd_half_angle_deg"),
                        h,
                        "must be in (0, 90] degrees",
                    ));
                }
                let bands = skypol_polar::SpectralBands::uniform(400.0, 700.0, 6)
                    .map_err(|e| InputError::new(source, key("source"), "lcd", e.to_string()))?;
                let lcd = LcdSource::new(bands, vec![l; 6], dop, az.to_radians(), h.to_radians())
                    .map_err(|e| InputError::new(source, key("source"), "lcd", e))?;
                CalibrationSource::Lcd(lcd)
            }
            "sky" => CalibrationSource::Sky,
            other => {
                return Err(InputError::new(
                    source,
                    key("source"),
                    format!("{other:?}"),
                    "one of \"lcd\", \"sky\"",
                ));
            }
        };
        let model_sky_drift = match self.sky_drift.as_str() {
            "model" => true,
            "ignore" => false,
            other => {
                return Err(InputError::new(
                    source,
                    key("sky_drift"),
                    format!("{other:?}"),
                    "one of \"model\", \"ignore\"",
                ));
            }
        };
        Ok(CalibrationPlan { source: light, protocol, method, model_sky_drift })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_procedure() {
        let plan = CalibrationConfig::default().validate("x.toml").unwrap();
        assert_eq!(plan.protocol, TurntableProtocol::paper());
        assert_eq!(plan.method.name(), "gn");
        match plan.source {
            CalibrationSource::Lcd(l) => assert_eq!(l.dop, 0.9),
            CalibrationSource::Sky => panic!("default source is the LCD"),
        }
    }

    #[test]
    fn parses_from_toml_and_rejects_unknown_keys() {
        let c: CalibrationConfig = toml::from_str("source = \"sky\"\nmethod = \"lm\"\nsteps = 30\n").unwrap();
        let plan = c.validate("x.toml").unwrap();
        assert_eq!(plan.source, CalibrationSource::Sky);
        assert_eq!(plan.method.name(), "lm");
        assert_eq!(plan.protocol.steps, 30);
        assert!(toml::from_str::<CalibrationConfig>("step = 3\n").is_err());
    }

    #[test]
    fn bad_values_name_the_key() {
        let cases: Vec<(CalibrationConfig, &str)> = vec![
            (CalibrationConfig { source: "led".into(), ..Default::default() }, "calibration.source"),
            (CalibrationConfig { method: "svm".into(), ..Default::default() }, "calibration.method"),
            (CalibrationConfig { sky_drift: "fit".into(), ..Default::default() }, "calibration.sky_drift"),
            (CalibrationConfig { steps: 1, ..Default::default() }, "calibration.steps"),
            (CalibrationConfig { step_deg: 0.0, ..Default::default() }, "calibration.step_deg"),
            (CalibrationConfig { step_deg: f64::NAN, ..Default::default() }, "calibration.step_deg"),
            (CalibrationConfig { dwell_s: -1.0, ..Default::default() }, "calibration.dwell_s"),
            (CalibrationConfig { dwell_s: 0.001, ..Default::default() }, "calibration.dwell_s"),
            (CalibrationConfig { sample_rate_hz: 0.0, ..Default::default() }, "calibration.sample_rate_hz"),
            (CalibrationConfig { lcd_dop: 1.5, ..Default::default() }, "calibration.lcd_dop"),
            (
                CalibrationConfig { lcd_radiance_w_m2_sr_nm: 0.0, ..Default::default() },
                "calibration.lcd_radiance_w_m2_sr_nm",
            ),
            (
                CalibrationConfig { lcd_half_angle_deg: 95.0, ..Default::default() },
                "calibration.lcd_half_angle_deg",
            ),
            (CalibrationConfig { max_iterations: 0, ..Default::default() }, "calibration.max_iterations"),
            (CalibrationConfig { threshold: -1.0, ..Default::default() }, "calibration.threshold"),
        ];
        for (c, key) in cases {
            let e = c.validate("x.toml").unwrap_err();
            assert_eq!(e.key, key, "{e}");
            assert_eq!(e.source, "x.toml");
        }
        // LCD keys are not checked when the source is the sky
        let c = CalibrationConfig { source: "sky".into(), lcd_dop: 7.0, ..Default::default() };
        assert!(c.validate("x.toml").is_ok());
    }

    /// `sky_drift` at its default is left out of serialisations (manifests stay as they were
    /// before the key), but written inside `with_every_key`; a value other than the default is
    /// always written; both read back to the same section.
    #[test]
    fn sky_drift_is_written_at_its_default_only_with_every_key() {
        let def = CalibrationConfig::default();
        let plain = toml::to_string(&def).unwrap();
        assert!(!plain.contains("sky_drift"), "{plain}");
        let every = with_every_key(|| toml::to_string(&def)).unwrap();
        assert!(every.lines().any(|l| l == "sky_drift = \"model\""), "{every}");
        assert_eq!(
            every.lines().filter(|l| !l.starts_with("sky_drift")).collect::<Vec<_>>(),
            plain.lines().collect::<Vec<_>>()
        );
        assert_eq!(toml::from_str::<CalibrationConfig>(&every).unwrap(), def);
        assert!(!toml::to_string(&def).unwrap().contains("sky_drift"), "the flag is reset afterwards");
        let ignore = CalibrationConfig { sky_drift: "ignore".into(), ..Default::default() };
        assert!(toml::to_string(&ignore).unwrap().contains("sky_drift = \"ignore\""));
        let nested =
            with_every_key(|| with_every_key(|| 1) + usize::from(EVERY_KEY.with(std::cell::Cell::get)));
        assert_eq!(nested, 2, "a nested call leaves the outer one's state");
        assert!(std::panic::catch_unwind(|| with_every_key(|| panic!("inside"))).is_err());
        assert!(!EVERY_KEY.with(std::cell::Cell::get), "reset after a panic too");
    }

    #[test]
    fn lssvm_is_refused_for_a_run_with_the_reason() {
        let cfg = CalibrationConfig { method: "lssvm".into(), ..CalibrationConfig::default() };
        assert!(cfg.validate("s.toml").is_ok(), "lssvm is a valid method for `skypol calibrate`");
        let err = cfg.validate_for_run("s.toml").unwrap_err();
        assert_eq!(err.key, "calibration.method");
        assert!(err.allowed.contains("Figure 8"));
    }
}
