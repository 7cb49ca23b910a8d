//! From voltages to headings: each angle-computation method, then the heading estimate, per sample,
//! with the errors against the truth where the truth is known (simulated data).
//!
//! * The solver sees only bias-corrected voltages and the installation angles the user believes in
//!   (nominal, or calibrated by `skypol calibrate`), as on real hardware.
//! * The heading comes from [`crate::heading::estimate_heading`] with the IMU's pitch and roll (not
//!   the true ones) and the sun position; its 180-deg ambiguity is resolved by a prior: the same
//!   coarse compass reading when the caller gives one ([`Navigator::push_with_compass`]),
//!   otherwise the method's previous heading when it is at most [`MAX_PRIOR_GAP_S`] old, and for the
//!   first sample the configured initial prior (a coarse
//!   compass).
//! * Errors are wrapped: angle of polarization to `[-90, 90)` deg, heading to `[-180, 180)` deg.
//!   A sample whose angle or heading cannot be computed is kept with its flags and no error value
//!   (it is counted, not averaged).

use glam::DVec3;
use skypol_polar::wrap_signed_quarter_turn_rad;
use skypol_solver::{Method, PolOpUnit, Solution, SolveFlags};

use crate::heading::estimate_heading;
pub use crate::heading::wrap_heading_err_rad;

/// What is known of one sample: the measurement and (for simulated data) the truth.
#[derive(Clone, Debug, PartialEq)]
pub struct Observation {
    /// Time, seconds from the start of the run.
    pub t_s: f64,
    /// Measured voltages, one per unit (before bias correction), volts.
    pub voltages_v: Vec<f64>,
    /// Unit vector toward the sun, world frame (ENU).
    pub sun_world: DVec3,
    /// Pitch reported by the IMU, radians.
    pub pitch_imu_rad: f64,
    /// Roll reported by the IMU, radians.
    pub roll_imu_rad: f64,
    /// True heading, radians (simulated data only).
    pub heading_true_rad: Option<f64>,
    /// True angle of polarization along the boresight, body frame, radians (simulated data only).
    pub phi_true_rad: Option<f64>,
}

/// How to turn observations into headings.
#[derive(Clone, Debug, PartialEq)]
pub struct NavConfig {
    /// The installation angles to assume (nominal or calibrated).
    pub units: Vec<PolOpUnit>,
    /// Voltage biases to subtract, one per unit, volts (zero if uncalibrated).
    pub biases_v: Vec<f64>,
    /// The methods to run.
    pub methods: Vec<Method>,
    /// Prior for the first sample's heading (a coarse compass), radians; `None`: no prior, the
    /// first heading is flagged ambiguous.
    pub initial_prior_rad: Option<f64>,
}

/// One sample's result for one method.
#[derive(Clone, Debug, PartialEq)]
pub struct NavRow {
    /// Time, seconds from the start of the run.
    pub t_s: f64,
    /// Angle of polarization, body frame, radians in `[0, pi)`; NaN when not computable (flagged).
    pub phi_rad: f64,
    /// Degree of polarization from the solve.
    pub d: f64,
    /// RMS voltage residual of the solve, volts.
    pub residual_v: f64,
    /// Solver flags.
    pub solve_flags: SolveFlags,
    /// Heading estimate, radians in `[0, 2 pi)`; `None` when not computable (see `note`).
    pub heading_rad: Option<f64>,
    /// The heading's 180-deg alternative could not be excluded by the prior.
    pub ambiguous: bool,
    /// The heading is determined only to second order (see [`crate::heading::HeadingEstimate`]).
    pub weak: bool,
    /// Angle error against the truth, radians in `[-pi/2, pi/2)`.
    pub phi_err_rad: Option<f64>,
    /// Heading error against the truth, radians in `[-pi, pi)`.
    pub heading_err_rad: Option<f64>,
    /// The true angle of polarization (the observation's, simulated data only), radians in
    /// `[0, pi)`: written beside the estimate, never used by it.
    pub phi_true_rad: Option<f64>,
    /// The true heading (the observation's, simulated data only), radians in `[0, 2 pi)`.
    pub heading_true_rad: Option<f64>,
    /// Why there is no angle or heading (empty when both exist).
    pub note: String,
}

/// Runs every configured method over the observations (in time order). Returns one vector of rows
/// per method, in the order of `cfg.methods`.
pub fn navigate(observations: &[Observation], cfg: &NavConfig) -> Vec<Vec<NavRow>> {
    let mut nav = Navigator::new(cfg.clone());
    let mut out = vec![Vec::with_capacity(observations.len()); cfg.methods.len()];
    for o in observations {
        for (rows, row) in out.iter_mut().zip(nav.push(o)) {
            rows.push(row);
        }
    }
    out
}

/// A previous heading older than this (s) is not trusted as the prior: after a gap (night, a
/// stretch without a usable angle) the vehicle may have turned, and a stale prior can lock the
/// estimate onto the wrong one of the two 180-deg alternatives.
pub const MAX_PRIOR_GAP_S: f64 = 2.0;

/// The streaming form of [`navigate`]: feed observations in time order, one at a time; each
/// method keeps its previous heading as the prior of the next sample.
#[derive(Clone, Debug)]
pub struct Navigator {
    cfg: NavConfig,
    /// Per method: the last heading and its time.
    priors: Vec<Option<(f64, f64)>>,
    started: bool,
    corrected_v: Vec<f64>,
}

impl Navigator {
    /// A navigator at the start of a run.
    pub fn new(cfg: NavConfig) -> Self {
        let priors = vec![None; cfg.methods.len()];
        Self { cfg, priors, started: false, corrected_v: Vec::new() }
    }

    /// The configuration.
    pub fn config(&self) -> &NavConfig {
        &self.cfg
    }

    /// One row per method (in the order of the configuration) for the next observation.
    pub fn push(&mut self, o: &Observation) -> Vec<NavRow> {
        self.push_with_compass(o, None)
    }

    /// As [`Navigator::push`], with a coarse compass reading (radians) as the prior that resolves
    /// the 180-deg ambiguity (it takes precedence over the previous heading).
    pub fn push_with_compass(&mut self, o: &Observation, compass_rad: Option<f64>) -> Vec<NavRow> {
        let initial = if self.started { None } else { self.cfg.initial_prior_rad };
        self.started = true;
        let biases = self.cfg.biases_v.iter().chain(std::iter::repeat(&0.0));
        self.corrected_v.clear();
        self.corrected_v.extend(o.voltages_v.iter().zip(biases).map(|(x, b)| x - b));
        let mut rows = Vec::with_capacity(self.cfg.methods.len());
        for (m, last) in self.cfg.methods.iter().zip(self.priors.iter_mut()) {
            // A compass, when there is one, decides (it is within tens of degrees, the previous
            // heading can be 180 deg off after a stretch of bad angles); otherwise the previous
            // heading if fresh, the initial prior, or a stale previous heading.
            let fresh = last.filter(|(_, t)| (o.t_s - t).abs() <= MAX_PRIOR_GAP_S).map(|(h, _)| h);
            let prior = compass_rad.or(fresh).or(initial).or(last.map(|(h, _)| h));
            let sol = skypol_solver::solve(*m, &self.corrected_v, &self.cfg.units);
            let row = row_of(o, sol, prior);
            if let Some(h) = row.heading_rad {
                *last = Some((h, o.t_s));
            }
            rows.push(row);
        }
        rows
    }
}

fn row_of(o: &Observation, sol: Result<Solution, skypol_solver::SolveError>, prior: Option<f64>) -> NavRow {
    let mut row = NavRow {
        t_s: o.t_s,
        phi_rad: f64::NAN,
        d: f64::NAN,
        residual_v: f64::NAN,
        solve_flags: SolveFlags::default(),
        heading_rad: None,
        ambiguous: false,
        weak: false,
        phi_err_rad: None,
        heading_err_rad: None,
        phi_true_rad: o.phi_true_rad.map(skypol_polar::wrap_half_turn_rad),
        heading_true_rad: o.heading_true_rad.map(|h| h.rem_euclid(std::f64::consts::TAU)),
        note: String::new(),
    };
    let sol = match sol {
        Ok(s) => s,
        Err(e) => {
            row.note = format!("solve: {e}");
            return row;
        }
    };
    row.phi_rad = sol.phi_rad;
    row.d = sol.d;
    row.residual_v = sol.residual;
    row.solve_flags = sol.flags;
    if !sol.phi_rad.is_finite() {
        row.note = format!("angle undefined ({})", sol.flags.names().join("|"));
        return row;
    }
    row.phi_err_rad = o.phi_true_rad.map(|t| wrap_signed_quarter_turn_rad(sol.phi_rad - t));
    if o.sun_world.z <= 0.0 {
        row.note = "sun below the horizon".into();
        return row;
    }
    match estimate_heading(sol.phi_rad, o.sun_world, o.pitch_imu_rad, o.roll_imu_rad, DVec3::Z, prior) {
        Ok(est) => {
            row.heading_rad = Some(est.heading_rad);
            row.ambiguous = est.ambiguous;
            row.weak = est.weak;
            row.heading_err_rad = o.heading_true_rad.map(|t| wrap_heading_err_rad(est.heading_rad - t));
        }
        Err(e) => row.note = format!("heading: {e}"),
    }
    row
}

/// The 180-deg alternative of an ambiguous row's heading, radians in `[0, 2 pi)`: the other root
/// of [`estimate_heading`] for the row's angle, with the row's heading as the prior (boresight
/// along body z, as [`Navigator`]). `None` when the row has no heading or is not ambiguous, or
/// when no alternative exists.
pub fn ambiguous_alternative_rad(row: &NavRow, o: &Observation) -> Option<f64> {
    let h = row.heading_rad.filter(|_| row.ambiguous)?;
    estimate_heading(row.phi_rad, o.sun_world, o.pitch_imu_rad, o.roll_imu_rad, DVec3::Z, Some(h))
        .ok()
        .map(|e| e.alternative_rad)
}

#[cfg(test)]
mod tests {
    use super::*;
    use skypol_polar::dir_from_zenith_azimuth;
    use skypol_solver::{model_voltages, paper_units};

    use crate::stats::ErrorStats;
    use std::f64::consts::{PI, TAU};

    /// The zenith e-vector of single scattering is parallel to `s x b` (docs/PHYSICS.md sec. 1.3): the
    /// true phi in the body frame of a sensor at this attitude.
    fn phi_true(sun: DVec3, heading: f64, pitch: f64, roll: f64) -> f64 {
        crate::heading::model_phi_rad(sun, heading, pitch, roll, DVec3::Z).unwrap()
    }

    /// A turning, tilted sensor with perfect voltages (paper model, d = 0.5) and a perfect IMU:
    /// every method recovers phi to 1e-9 deg and the heading to 1e-6 deg, following the turn
    /// through 360 deg with the previous heading as the prior.
    #[test]
    fn perfect_data_recovers_heading_through_a_full_turn() {
        let sun = dir_from_zenith_azimuth(50f64.to_radians(), 140f64.to_radians());
        let units = paper_units();
        let obs: Vec<Observation> = (0..360)
            .map(|k| {
                let h = (k as f64 * 1.0_f64).to_radians();
                let (p, r) = (0.05 * (k as f64 * 0.1).sin(), 0.04 * (k as f64 * 0.07).cos());
                let phi = phi_true(sun, h, p, r);
                Observation {
                    t_s: k as f64,
                    voltages_v: model_voltages(phi, 0.5, &units),
                    sun_world: sun,
                    pitch_imu_rad: p,
                    roll_imu_rad: r,
                    heading_true_rad: Some(h),
                    phi_true_rad: Some(phi),
                }
            })
            .collect();
        let cfg = NavConfig {
            units: units.clone(),
            biases_v: vec![0.0; 3],
            methods: Method::ALL.to_vec(),
            initial_prior_rad: Some(0.3),
        };
        for rows in navigate(&obs, &cfg) {
            let phi = ErrorStats::of(rows.iter().map(|r| r.phi_err_rad.map(f64::to_degrees)));
            let head = ErrorStats::of(rows.iter().map(|r| r.heading_err_rad.map(f64::to_degrees)));
            assert_eq!(phi.n, 360);
            assert!(phi.max_abs < 1e-9, "{phi:?}");
            assert_eq!(head.n, 360);
            assert!(head.max_abs < 1e-6, "{head:?}");
        }
    }

    /// Without a prior the first heading is ambiguous: its alternative is the other root of the
    /// level closed form, 180 deg away (docs/PHYSICS.md sec. 7.2), one of the two being the truth;
    /// a row decided by a prior has none.
    #[test]
    fn ambiguous_alternative_is_the_other_root() {
        let units = paper_units();
        let sun = dir_from_zenith_azimuth(0.9, 1.0);
        let phi = phi_true(sun, 0.7, 0.0, 0.0);
        let o = Observation {
            t_s: 0.0,
            voltages_v: model_voltages(phi, 0.6, &units),
            sun_world: sun,
            pitch_imu_rad: 0.0,
            roll_imu_rad: 0.0,
            heading_true_rad: Some(0.7),
            phi_true_rad: Some(phi),
        };
        let mut cfg = NavConfig {
            units,
            biases_v: vec![0.0; 3],
            methods: vec![Method::LeastSquares],
            initial_prior_rad: None,
        };
        let row = &navigate(std::slice::from_ref(&o), &cfg)[0][0];
        assert!(row.ambiguous);
        let (h, alt) = (row.heading_rad.unwrap(), ambiguous_alternative_rad(row, &o).unwrap());
        assert!(((alt - h).rem_euclid(TAU) - PI).abs() < 1e-9, "{h} {alt}");
        let near_truth = |x: f64| wrap_heading_err_rad(x - 0.7).abs() < 1e-9;
        assert!(near_truth(h) || near_truth(alt));
        cfg.initial_prior_rad = Some(0.7);
        let decided = &navigate(std::slice::from_ref(&o), &cfg)[0][0];
        assert!(!decided.ambiguous);
        assert_eq!(ambiguous_alternative_rad(decided, &o), None);
    }

    /// Biases are subtracted before solving: a 20 mV bias on unit 2 with the same bias configured
    /// leaves the angle exact; without it the angle is off.
    #[test]
    fn configured_biases_are_subtracted() {
        let units = paper_units();
        let sun = dir_from_zenith_azimuth(0.9, 1.0);
        let phi = phi_true(sun, 0.7, 0.0, 0.0);
        let mut v = model_voltages(phi, 0.6, &units);
        v[1] += 0.02;
        let o = Observation {
            t_s: 0.0,
            voltages_v: v,
            sun_world: sun,
            pitch_imu_rad: 0.0,
            roll_imu_rad: 0.0,
            heading_true_rad: Some(0.7),
            phi_true_rad: Some(phi),
        };
        let mut cfg = NavConfig {
            units,
            biases_v: vec![0.0, 0.02, 0.0],
            methods: vec![Method::LeastSquares],
            initial_prior_rad: Some(0.7),
        };
        let good = &navigate(std::slice::from_ref(&o), &cfg)[0][0];
        assert!(good.phi_err_rad.unwrap().abs() < 1e-12);
        cfg.biases_v = vec![0.0; 3];
        let bad = &navigate(std::slice::from_ref(&o), &cfg)[0][0];
        assert!(bad.phi_err_rad.unwrap().abs() > 1e-3);
    }

    /// Night: the angle is computed but the heading is not, and the row says why.
    #[test]
    fn sun_below_horizon_is_flagged() {
        let units = paper_units();
        let o = Observation {
            t_s: 0.0,
            voltages_v: model_voltages(0.4, 0.5, &units),
            sun_world: dir_from_zenith_azimuth(100f64.to_radians(), 1.0),
            pitch_imu_rad: 0.0,
            roll_imu_rad: 0.0,
            heading_true_rad: Some(0.0),
            phi_true_rad: Some(0.4),
        };
        let cfg = NavConfig {
            units,
            biases_v: vec![],
            methods: vec![Method::LeastSquares],
            initial_prior_rad: None,
        };
        let row = &navigate(&[o], &cfg)[0][0];
        assert!(row.heading_rad.is_none());
        assert!(row.note.contains("below the horizon"), "{}", row.note);
    }

    /// After a gap longer than MAX_PRIOR_GAP_S the stale previous heading is replaced by the
    /// compass: a vehicle that turned 180 deg during the gap is tracked again at once.
    #[test]
    fn compass_takes_over_after_a_gap() {
        let sun = dir_from_zenith_azimuth(50f64.to_radians(), 140f64.to_radians());
        let units = paper_units();
        let obs = |t: f64, h: f64| {
            let phi = phi_true(sun, h, 0.0, 0.0);
            Observation {
                t_s: t,
                voltages_v: model_voltages(phi, 0.5, &units),
                sun_world: sun,
                pitch_imu_rad: 0.0,
                roll_imu_rad: 0.0,
                heading_true_rad: Some(h),
                phi_true_rad: Some(phi),
            }
        };
        let cfg = NavConfig {
            units: units.clone(),
            biases_v: vec![0.0; 3],
            methods: vec![Method::LeastSquares],
            initial_prior_rad: Some(0.1),
        };
        let mut nav = Navigator::new(cfg);
        assert!(nav.push(&obs(0.0, 0.0))[0].heading_err_rad.unwrap().abs() < 1e-9);
        // 100 s later the vehicle points the other way; the compass (10 deg off) knows it.
        let back = obs(100.0, PI);
        let stale = nav.clone().push(&back)[0].heading_err_rad.unwrap();
        assert!((stale.abs() - PI).abs() < 1e-6, "stale prior picks the wrong alternative: {stale}");
        let fresh = nav.push_with_compass(&back, Some(PI + 0.17))[0].heading_err_rad.unwrap();
        assert!(fresh.abs() < 1e-9, "{fresh}");
    }

    #[test]
    fn wraps() {
        assert!((wrap_signed_quarter_turn_rad(PI - 0.1) + 0.1).abs() < 1e-15);
        assert!((wrap_heading_err_rad(TAU - 0.1) + 0.1).abs() < 1e-15);
        assert_eq!(wrap_signed_quarter_turn_rad(-PI / 2.0), -PI / 2.0);
    }
}
