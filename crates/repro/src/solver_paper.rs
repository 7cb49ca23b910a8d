//! Table 1 and Figures 5-6 of the paper (angle computation), and a WLS-vs-LS figure (beyond it).
//!
//! Xian et al. 2014, sec. 4.1: degree of polarization d = 0.5, the input angle swept over
//! 0..180 deg, three error sources: "B" (voltage biases 5 mV), "B+AE" (+ installation-angle errors
//! 1 deg), "B+AE+N" (+ white voltage noise, sigma 1 mV). The paper gives magnitudes, not signs; the
//! defaults here are the pattern that reproduces its Table 1 to a few hundredths: `b_i = +5 mV` on
//! every unit, `eps = (eps12, eps21, eps22, eps31, eps32) = (-1, +1, -1, -1, +1) deg`, the sweep
//! 0:5:180 deg with both ends (37 angles). The measured voltages follow the error model (paper
//! eq. 11-12, measured = true + error): `V_meas = V(phi, d; alpha_nominal - eps) + b + n`; every
//! solver is given the nominal angles (0/90, 60/150, 120/210 deg) and no bias correction.
//!
//! Statistics of the error `e = wrap(phi_est - phi_true)` into [-90, 90) deg over the sweep:
//! max |e|, mean, and the *sample* standard deviation (n - 1 in the denominator, MATLAB's `std`,
//! which the paper most likely used; the population value is 1.4 % smaller for 37 angles). Noisy
//! rows: the statistics of each of `draws` repeated noise draws, reported as their mean and their
//! spread (standard deviation over draws). All methods see the same noise in a draw. The noise of
//! angle `k` in draw `j` comes from `seed::rng_for(derive_seed(seed, stream), j * n_angles + k)`,
//! so the numbers depend only on the seed, never on threads.
//!
//! Pure computation: results are tables and series; [`crate::solver_report`] formats the files.
//! One concept per file: the error model and one sweep under it (`sweep`), Table 1 with the
//! sign-pattern study (`table1`), Figures 5 and 6 (`figures`), the WLS figure (`wls`); every
//! item is re-exported here.

use skypol_solver::Method;

mod figures;
mod sweep;
mod table1;
mod wls;

pub use figures::{Figure5, Figure6, figure5, figure6};
use sweep::method_stats;
pub use sweep::{ErrorModel, Stats, sweep_errors, wrap_err_deg};
pub use table1::{
    LS_MAX_TOLERANCE_DEG, STD_TOLERANCE_DEG, SignSpread, Table1, Table1Row, published_table1, table1,
};
pub use wls::{FigureWls, WLS_D, figure_wls};

/// Degree of polarization of Table 1 and Figure 5.
pub const TABLE1_D: f64 = 0.5;
/// Voltage bias of every unit ("B"), volts.
pub const TABLE1_BIAS_V: f64 = 0.005;
/// Installation-angle errors ("AE") `(eps12, eps21, eps22, eps31, eps32)`, degrees.
pub const TABLE1_EPS_DEG: [f64; 5] = [-1.0, 1.0, -1.0, -1.0, 1.0];
/// White voltage noise ("N"), sigma, volts.
pub const TABLE1_NOISE_V: f64 = 0.001;
/// Step of the input-angle sweep, degrees (0:5:180, both ends).
pub const TABLE1_STEP_DEG: f64 = 5.0;
/// Degrees of polarization of Figure 6.
pub const FIGURE6_D: [f64; 9] = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9];

/// Random streams of the reproductions (so that they never share noise).
const STREAM_TABLE1: u64 = 1;
const STREAM_FIGURE5: u64 = 5;
const STREAM_FIGURE6: u64 = 6;
const STREAM_WLS: u64 = 7;

/// The three paper methods and WLS, in Table 1 order.
pub const METHODS: [Method; 4] = Method::ALL;

/// The error sources of Table 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ErrorSource {
    /// Voltage biases only.
    B,
    /// Biases and installation-angle errors.
    BAe,
    /// Biases, installation-angle errors and white noise.
    BAeN,
}

impl ErrorSource {
    /// All sources in the paper's order.
    pub const ALL: [ErrorSource; 3] = [ErrorSource::B, ErrorSource::BAe, ErrorSource::BAeN];

    /// The paper's label: `B`, `B+AE`, `B+AE+N`.
    pub fn label(self) -> &'static str {
        match self {
            ErrorSource::B => "B",
            ErrorSource::BAe => "B+AE",
            ErrorSource::BAeN => "B+AE+N",
        }
    }
}

/// Parameters of the reproductions (defaults: the paper's, see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct ReproConfig {
    /// Master seed of the noise draws.
    pub seed: u64,
    /// Number of repeated noise draws of the noisy rows and figures (>= 2 for a spread).
    pub draws: usize,
    /// Degree of polarization (Table 1, Figure 5).
    pub d: f64,
    /// Bias added to every unit, volts.
    pub bias_v: f64,
    /// Installation errors `(eps12, eps21, eps22, eps31, eps32)`, degrees.
    pub eps_deg: [f64; 5],
    /// White noise sigma, volts.
    pub noise_v: f64,
    /// Input-angle step, degrees.
    pub step_deg: f64,
}

impl Default for ReproConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            draws: 100,
            d: TABLE1_D,
            bias_v: TABLE1_BIAS_V,
            eps_deg: TABLE1_EPS_DEG,
            noise_v: TABLE1_NOISE_V,
            step_deg: TABLE1_STEP_DEG,
        }
    }
}

impl ReproConfig {
    /// The input angles `0, step, ..., 180` deg (both ends).
    pub fn angles_deg(&self) -> Vec<f64> {
        let n = (180.0 / self.step_deg).round() as usize;
        (0..=n).map(|k| k as f64 * self.step_deg).collect()
    }
}
