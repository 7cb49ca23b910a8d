//! The error model of the angle-computation reproductions (paper eq. 11-12: measured = true +
//! error) and one sweep of the input angle under it: the wrapped error of every method and its
//! statistics, over one draw or the mean and spread over draws.

use rand_distr::{Distribution, StandardNormal};
use skypol_nav::SweepStats;
use skypol_polar::wrap_signed_quarter_turn_rad;
use skypol_sim::seed::{derive_seed, rng_for};
use skypol_solver::{InstallationErrors, Method, PolOpUnit, measured_voltages, paper_units, solve};

use super::{ErrorSource, METHODS, ReproConfig};

/// Summary statistics of an angle error over a sweep, degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stats {
    /// Largest |e|.
    pub max_abs_deg: f64,
    /// Mean e.
    pub mean_deg: f64,
    /// Sample standard deviation of e (n - 1).
    pub std_deg: f64,
}

impl Stats {
    /// Statistics of `errors_deg` ([`SweepStats`]: two-pass, the sample std NaN for fewer than 2
    /// values).
    pub fn of(errors_deg: &[f64]) -> Self {
        let s = SweepStats::of(errors_deg);
        Self { max_abs_deg: s.max_abs, mean_deg: s.mean, std_deg: s.std_sample }
    }

    /// Mean and sample standard deviation over draws of each statistic.
    fn over_draws(per_draw: &[Stats]) -> (Stats, Option<Stats>) {
        let pick = |f: fn(&Stats) -> f64| -> Vec<f64> { per_draw.iter().map(f).collect() };
        let (mx, mn, sd) = (pick(|s| s.max_abs_deg), pick(|s| s.mean_deg), pick(|s| s.std_deg));
        let mean = |v: &[f64]| SweepStats::of(v).mean;
        let m = Stats { max_abs_deg: mean(&mx), mean_deg: mean(&mn), std_deg: mean(&sd) };
        if per_draw.len() < 2 {
            return (m, None);
        }
        let sp = |v: &[f64]| SweepStats::of(v).std_sample;
        (m, Some(Stats { max_abs_deg: sp(&mx), mean_deg: sp(&mn), std_deg: sp(&sd) }))
    }
}

/// The error model of one configuration: true units behind the nominal ones, biases, noise.
#[derive(Clone, Debug, PartialEq)]
pub struct ErrorModel {
    /// The nominal units every solver assumes (paper eq. 3).
    pub nominal: Vec<PolOpUnit>,
    /// The physical units (`alpha_nominal - eps`).
    pub true_units: Vec<PolOpUnit>,
    /// Bias of each unit, volts.
    pub biases_v: Vec<f64>,
    /// White-noise sigma of each unit, volts (all 0: noise-free).
    pub noise_v: Vec<f64>,
}

impl ErrorModel {
    /// The model of one Table 1 error source under `cfg`.
    pub fn of(source: ErrorSource, cfg: &ReproConfig) -> Self {
        Self::with_eps(source, cfg, cfg.eps_deg)
    }

    /// Like [`ErrorModel::of`] with other installation errors (the sign-pattern study).
    pub fn with_eps(source: ErrorSource, cfg: &ReproConfig, eps_deg: [f64; 5]) -> Self {
        let nominal = paper_units();
        let eps = match source {
            ErrorSource::B => InstallationErrors::zero(3),
            _ => InstallationErrors::from_paper_deg(eps_deg),
        };
        let noise = if source == ErrorSource::BAeN { cfg.noise_v } else { 0.0 };
        Self {
            true_units: eps.true_units(&nominal),
            nominal,
            biases_v: vec![cfg.bias_v; 3],
            noise_v: vec![noise; 3],
        }
    }

    /// True when the model has noise.
    pub fn is_noisy(&self) -> bool {
        self.noise_v.iter().any(|&s| s > 0.0)
    }

    /// Measured voltages at `(phi, d)`, with noise drawn from `rng` when the model has any.
    pub fn voltages(&self, phi_rad: f64, d: f64, rng: &mut impl rand::Rng) -> Vec<f64> {
        let noise: Vec<f64> = if self.is_noisy() {
            self.noise_v
                .iter()
                .map(|&s| {
                    let z: f64 = StandardNormal.sample(rng);
                    s * z
                })
                .collect()
        } else {
            Vec::new()
        };
        measured_voltages(phi_rad, d, &self.true_units, &self.biases_v, &noise)
    }
}

/// Angle error `phi_est - phi_true` wrapped into [-90, 90) deg.
pub fn wrap_err_deg(est_rad: f64, true_rad: f64) -> f64 {
    wrap_signed_quarter_turn_rad(est_rad - true_rad).to_degrees()
}

/// Errors (deg) of `methods` over the angles for one draw: `[method][angle]`. Unsolvable samples
/// (never with these inputs) give NaN.
pub fn sweep_errors(
    methods: &[Method],
    angles_deg: &[f64],
    d: f64,
    model: &ErrorModel,
    stream_seed: u64,
    draw: usize,
) -> Vec<Vec<f64>> {
    let mut out = vec![Vec::with_capacity(angles_deg.len()); methods.len()];
    for (k, &a) in angles_deg.iter().enumerate() {
        let phi = a.to_radians();
        let mut rng = rng_for(stream_seed, (draw * angles_deg.len() + k) as u64);
        let v = model.voltages(phi, d, &mut rng);
        for (m, o) in methods.iter().zip(out.iter_mut()) {
            let e = solve(*m, &v, &model.nominal).map_or(f64::NAN, |s| wrap_err_deg(s.phi_rad, phi));
            o.push(e);
        }
    }
    out
}

/// Statistics of every method for one model: mean over draws and spread (noisy models), or the
/// single noise-free sweep.
pub(super) fn method_stats(
    cfg: &ReproConfig,
    model: &ErrorModel,
    d: f64,
    stream: u64,
) -> Vec<(Stats, Option<Stats>, usize)> {
    let angles = cfg.angles_deg();
    let draws = if model.is_noisy() { cfg.draws.max(1) } else { 1 };
    let seed = derive_seed(cfg.seed, stream);
    let mut per: Vec<Vec<Stats>> = vec![Vec::with_capacity(draws); METHODS.len()];
    for j in 0..draws {
        for (m, e) in sweep_errors(&METHODS, &angles, d, model, seed, j).iter().enumerate() {
            per[m].push(Stats::of(e));
        }
    }
    per.iter()
        .map(|p| {
            let (m, s) = Stats::over_draws(p);
            (m, s, draws)
        })
        .collect()
}

#[cfg(test)]
#[path = "sweep_tests.rs"]
mod tests;
