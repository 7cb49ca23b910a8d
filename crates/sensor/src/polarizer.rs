//! Wire-grid polarizer: a linear diattenuator whose transmittances depend on wavelength.
//!
//! Mueller model (Mitsuba 3 `diattenuator`, see `skypol_polar::mueller`): intensity transmittance
//! `T_max` for light polarized along the transmission axis, `T_min` across it; extinction ratio
//! `ER = T_max / T_min`. Light of intensity S0, degree d and angle chi through an axis at theta
//! transmits `S0 [(T_max + T_min)/2 + (T_max - T_min)/2 d cos 2(chi - theta)]`, so the apparent
//! degree of polarization seen by a crossed pair is `d (T_max - T_min)/(T_max + T_min)`.
//!
//! Typical visible wire grids (Moxtek ProFlux / Thorlabs WP25M-VIS class; typical catalogue
//! values, not a datasheet of the paper's part, which Xian et al. 2014 do not name): pass-axis
//! transmission 0.80-0.88; extinction a few hundred to ~1000 at 450 nm and >= 2000-10 000 at
//! 650 nm (wire grids extinguish better at longer wavelengths, the wire pitch being a smaller
//! fraction of the wavelength). The preset [`WireGrid::typical_visible`] takes T_max = 0.85 and
//! ER 500 at 450 nm rising log-linearly to 5000 at 650 nm (assumed mid-range values).

use crate::curve::SpectralCurve;

/// A linear diattenuator with wavelength-dependent transmittances.
#[derive(Clone, Debug, PartialEq)]
pub struct WireGrid {
    /// Pass-axis intensity transmittance T_max(lambda), in (0, 1].
    pub t_max: SpectralCurve,
    /// Extinction ratio T_max / T_min (lambda), >= 1 (infinite = ideal polarizer).
    pub extinction_ratio: SpectralCurve,
}

impl WireGrid {
    /// An ideal linear polarizer: T_max = 1, T_min = 0 at every wavelength.
    pub fn ideal() -> Self {
        Self { t_max: SpectralCurve::constant(1.0), extinction_ratio: SpectralCurve::constant(f64::INFINITY) }
    }

    /// Typical visible wire grid (module docs; assumed values).
    pub fn typical_visible() -> Self {
        Self {
            t_max: SpectralCurve::constant(0.85),
            extinction_ratio: SpectralCurve::log_clamped(vec![(450.0, 500.0), (650.0, 5000.0)]),
        }
    }

    /// Constant transmittance and extinction ratio.
    pub fn constant(t_max: f64, extinction_ratio: f64) -> Self {
        Self {
            t_max: SpectralCurve::constant(t_max),
            extinction_ratio: SpectralCurve::constant(extinction_ratio),
        }
    }

    /// `(T_max, T_min)` at `wavelength_nm`.
    pub fn transmittances(&self, wavelength_nm: f64) -> (f64, f64) {
        let t_max = self.t_max.at(wavelength_nm);
        let er = self.extinction_ratio.at(wavelength_nm);
        (t_max, if er.is_infinite() { 0.0 } else { t_max / er })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extinction_grows_with_wavelength() {
        let g = WireGrid::typical_visible();
        let (a, b) = g.transmittances(450.0);
        assert!((a / b - 500.0).abs() < 1e-9);
        let (c, d) = g.transmittances(650.0);
        assert!((c / d - 5000.0).abs() < 1e-6);
        assert!(g.transmittances(550.0).1 < b && g.transmittances(550.0).1 > d);
        assert_eq!(WireGrid::ideal().transmittances(500.0), (1.0, 0.0));
    }
}
