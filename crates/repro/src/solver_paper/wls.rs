//! The WLS-vs-LS figure (beyond the paper): the RMS angle error of weighted and ordinary least
//! squares under white voltage noise, equal on every unit or larger on one.

use skypol_data::CsvTable;
use skypol_nav::SweepStats;
use skypol_render::plot::LinePlot;
use skypol_sim::seed::{derive_seed, rng_for};
use skypol_solver::paper_units;

use super::{ErrorModel, ReproConfig, STREAM_WLS, wrap_err_deg};

/// The degrees of polarization of the WLS figure.
pub const WLS_D: [f64; 10] = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95];

/// The WLS-vs-LS figure (beyond the paper): RMS angle error vs d under white voltage noise only
/// (no bias, no installation error, so that the noise is the whole error), in two cases:
/// equal noise (`noise_v` on every unit) and one noisy channel (unit 3 at 5x `noise_v`, the
/// sigmas given to WLS). LS weights unit i by `(1 + d cos(2phi - 2a_i1))^2` (see
/// `skypol_solver::ls`), which over-weights the unit near its least sensitive extreme more and
/// more as d grows; WLS removes that and down-weights the noisy channel.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureWls {
    /// Degrees of polarization.
    pub d: Vec<f64>,
    /// RMS error (deg) over all angles and draws: LS, equal noise.
    pub ls_equal_deg: Vec<f64>,
    /// WLS, equal noise.
    pub wls_equal_deg: Vec<f64>,
    /// LS, unit 3 five times noisier.
    pub ls_noisy3_deg: Vec<f64>,
    /// WLS with the per-unit sigmas, unit 3 five times noisier.
    pub wls_noisy3_deg: Vec<f64>,
}

/// Computes the WLS figure (angles 0:step:180, `cfg.draws` draws per angle).
pub fn figure_wls(cfg: &ReproConfig) -> FigureWls {
    let angles = cfg.angles_deg();
    let nominal = paper_units();
    let draws = cfg.draws.max(1);
    let mut f = FigureWls {
        d: WLS_D.to_vec(),
        ls_equal_deg: Vec::new(),
        wls_equal_deg: Vec::new(),
        ls_noisy3_deg: Vec::new(),
        wls_noisy3_deg: Vec::new(),
    };
    for (case, sig3) in [(0usize, 1.0), (1, 5.0)] {
        let sigmas = vec![cfg.noise_v, cfg.noise_v, sig3 * cfg.noise_v];
        let model = ErrorModel {
            nominal: nominal.clone(),
            true_units: nominal.clone(),
            biases_v: vec![0.0; 3],
            noise_v: sigmas.clone(),
        };
        for (i, &d) in WLS_D.iter().enumerate() {
            let seed = derive_seed(cfg.seed, STREAM_WLS + 100 * (i as u64 + 1) + 10_000 * case as u64);
            let n = draws * angles.len();
            let (mut ls_err, mut wls_err) = (Vec::with_capacity(n), Vec::with_capacity(n));
            for j in 0..draws {
                for (k, &a) in angles.iter().enumerate() {
                    let phi = a.to_radians();
                    let mut rng = rng_for(seed, (j * angles.len() + k) as u64);
                    let v = model.voltages(phi, d, &mut rng);
                    let ls = skypol_solver::solve_ls(&v, &nominal)
                        .map_or(f64::NAN, |s| wrap_err_deg(s.phi_rad, phi));
                    let wls = skypol_solver::solve_wls(&v, &nominal, Some(&sigmas))
                        .map_or(f64::NAN, |s| wrap_err_deg(s.phi_rad, phi));
                    ls_err.push(ls);
                    wls_err.push(wls);
                }
            }
            let (ls, wls) = (SweepStats::of(&ls_err).rms, SweepStats::of(&wls_err).rms);
            if case == 0 {
                f.ls_equal_deg.push(ls);
                f.wls_equal_deg.push(wls);
            } else {
                f.ls_noisy3_deg.push(ls);
                f.wls_noisy3_deg.push(wls);
            }
        }
    }
    f
}

impl FigureWls {
    /// CSV: `d` and the four RMS columns.
    pub fn csv(&self) -> CsvTable {
        CsvTable::new()
            .with_f64("d", self.d.clone())
            .with_f64("rms_ls_equal_noise_deg", self.ls_equal_deg.clone())
            .with_f64("rms_wls_equal_noise_deg", self.wls_equal_deg.clone())
            .with_f64("rms_ls_noisy_unit3_deg", self.ls_noisy3_deg.clone())
            .with_f64("rms_wls_noisy_unit3_deg", self.wls_noisy3_deg.clone())
            .with_f64("ratio_wls_ls_equal_noise", self.ratios().0)
            .with_f64("ratio_wls_ls_noisy_unit3", self.ratios().1)
    }

    /// RMS(WLS) / RMS(LS) per d: equal noise, and unit 3 noisier.
    pub fn ratios(&self) -> (Vec<f64>, Vec<f64>) {
        let r = |w: &[f64], l: &[f64]| w.iter().zip(l).map(|(w, l)| w / l).collect::<Vec<f64>>();
        (r(&self.wls_equal_deg, &self.ls_equal_deg), r(&self.wls_noisy3_deg, &self.ls_noisy3_deg))
    }

    /// The plot: the RMS error of WLS relative to LS (below 1: WLS better), both cases, with LS
    /// itself as the reference line at 1.
    pub fn plot(&self) -> LinePlot {
        let (eq, n3) = self.ratios();
        let s = |v: &[f64]| self.d.iter().copied().zip(v.iter().copied()).collect::<Vec<_>>();
        let mut p = LinePlot::new(
            "WLS vs LS under white voltage noise (below 1: WLS better)",
            "degree of polarization d",
            "RMS angle error of WLS / RMS of LS",
        )
        .with_series("LS (reference)", s(&vec![1.0; self.d.len()]))
        .with_series("WLS, 1 mV on all units", s(&eq))
        .with_series("WLS, unit 3 at 5 mV (sigmas known)", s(&n3));
        p.y_range = Some((0.0, 1.2));
        p
    }
}

#[cfg(test)]
#[path = "wls_tests.rs"]
mod tests;
