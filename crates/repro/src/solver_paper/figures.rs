//! Figures 5 and 6 of the paper: the error vs the input angle (with the bands where Zhao picks
//! the same photodiode pair as Lambrinos), and the std of the error vs the degree of
//! polarization.

use skypol_data::CsvTable;
use skypol_render::plot::LinePlot;
use skypol_sim::seed::{derive_seed, rng_for};
use skypol_solver::zhao_pair;

use super::{
    ErrorModel, ErrorSource, FIGURE6_D, METHODS, ReproConfig, STREAM_FIGURE5, STREAM_FIGURE6, method_stats,
    sweep_errors,
};

/// Figure 5: the error vs the input angle of every method under B+AE+N (one noise draw).
#[derive(Clone, Debug, PartialEq)]
pub struct Figure5 {
    /// Input angles, degrees (0..180 step 1).
    pub angles_deg: Vec<f64>,
    /// Errors per method in [`METHODS`] order, degrees.
    pub errors_deg: Vec<Vec<f64>>,
    /// Intervals of the input angle where Zhao picks units 1 and 2 (= Lambrinos), degrees.
    pub zhao_equals_lambrinos_deg: Vec<(f64, f64)>,
}

/// Computes Figure 5 (draw 0 of the seed, 1-deg steps).
pub fn figure5(cfg: &ReproConfig) -> Figure5 {
    let angles: Vec<f64> = (0..=180).map(f64::from).collect();
    let model = ErrorModel::of(ErrorSource::BAeN, cfg);
    let errors_deg = sweep_errors(&METHODS, &angles, cfg.d, &model, derive_seed(cfg.seed, STREAM_FIGURE5), 0);
    // The bands where Zhao coincides with Lambrinos, from the noise-free B+AE voltages.
    let clean = ErrorModel::of(ErrorSource::BAe, cfg);
    let mut rng = rng_for(0, 0);
    let same: Vec<bool> = angles
        .iter()
        .map(|a| {
            zhao_pair(&clean.voltages(a.to_radians(), cfg.d, &mut rng), &clean.nominal).ok() == Some((0, 1))
        })
        .collect();
    let mut bands = Vec::new();
    let mut start: Option<usize> = None;
    for (k, &s) in same.iter().chain(std::iter::once(&false)).enumerate() {
        match (s, start) {
            (true, None) => start = Some(k),
            (false, Some(a)) => {
                bands.push(((angles[a] - 0.5).max(0.0), (angles[k - 1] + 0.5).min(180.0)));
                start = None;
            }
            _ => {}
        }
    }
    Figure5 { angles_deg: angles, errors_deg, zhao_equals_lambrinos_deg: bands }
}

impl Figure5 {
    /// CSV: `phi_true_deg`, one error column per method, `zhao_equals_lambrinos` (0/1).
    pub fn csv(&self) -> CsvTable {
        let mut t = CsvTable::new().with_f64("phi_true_deg", self.angles_deg.clone());
        for (m, e) in METHODS.iter().zip(&self.errors_deg) {
            t = t.with_f64(format!("err_{}_deg", m.name()), e.clone());
        }
        let inside = |a: f64| self.zhao_equals_lambrinos_deg.iter().any(|&(lo, hi)| a >= lo && a <= hi);
        t.with_u64("zhao_equals_lambrinos", self.angles_deg.iter().map(|&a| u64::from(inside(a))).collect())
    }

    /// The plot: the three paper methods (WLS omitted to keep the paper's figure), Zhao =
    /// Lambrinos bands shaded.
    pub fn plot(&self) -> LinePlot {
        let mut p = LinePlot::new(
            "Figure 5: angle error before calibration (B+AE+N, d = 0.5)",
            "input angle of polarization (deg)",
            "angle error (deg)",
        );
        for (m, e) in METHODS.iter().zip(&self.errors_deg).take(3) {
            p = p.with_series(m.label(), self.angles_deg.iter().copied().zip(e.iter().copied()).collect());
        }
        p.x_range = Some((0.0, 180.0));
        p.x_bands = self.zhao_equals_lambrinos_deg.clone();
        p.x_bands_label = "shaded: Zhao = Lambrinos (same photodiode pair)".into();
        p
    }
}

/// Figure 6: the std of the error vs the degree of polarization (B+AE+N), mean over draws.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure6 {
    /// Degrees of polarization.
    pub d: Vec<f64>,
    /// Mean over draws of the std of the error, per method in [`METHODS`] order, degrees.
    pub std_deg: Vec<Vec<f64>>,
    /// Spread over draws of that std, same layout (NaN with one draw).
    pub std_spread_deg: Vec<Vec<f64>>,
}

/// Computes Figure 6 over [`FIGURE6_D`].
pub fn figure6(cfg: &ReproConfig) -> Figure6 {
    let model = ErrorModel::of(ErrorSource::BAeN, cfg);
    let mut std_deg = vec![Vec::new(); METHODS.len()];
    let mut spread = vec![Vec::new(); METHODS.len()];
    for (i, &d) in FIGURE6_D.iter().enumerate() {
        let stats = method_stats(cfg, &model, d, STREAM_FIGURE6 + 100 * (i as u64 + 1));
        for (m, (s, sp, _)) in stats.iter().enumerate() {
            std_deg[m].push(s.std_deg);
            spread[m].push(sp.map_or(f64::NAN, |x| x.std_deg));
        }
    }
    Figure6 { d: FIGURE6_D.to_vec(), std_deg, std_spread_deg: spread }
}

impl Figure6 {
    /// CSV: `d`, then `std_<method>_deg` and `std_<method>_spread_deg` per method.
    pub fn csv(&self) -> CsvTable {
        let mut t = CsvTable::new().with_f64("d", self.d.clone());
        for (m, (s, sp)) in METHODS.iter().zip(self.std_deg.iter().zip(&self.std_spread_deg)) {
            t = t.with_f64(format!("std_{}_deg", m.name()), s.clone());
            t = t.with_f64(format!("std_{}_spread_deg", m.name()), sp.clone());
        }
        t
    }

    /// The plot: the three paper methods.
    pub fn plot(&self) -> LinePlot {
        let mut p = LinePlot::new(
            "Figure 6: std of the angle error vs degree of polarization (B+AE+N)",
            "degree of polarization d",
            "std of angle error (deg)",
        );
        for (m, s) in METHODS.iter().zip(&self.std_deg).take(3) {
            p = p.with_series(m.label(), self.d.iter().copied().zip(s.iter().copied()).collect());
        }
        p.y_range = Some((0.0, self.std_deg.iter().take(3).flatten().fold(0.0f64, |a, &b| a.max(b)) * 1.1));
        p
    }
}

#[cfg(test)]
#[path = "figures_tests.rs"]
mod tests;
