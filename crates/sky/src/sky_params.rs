//! [`SkyParams`]: the parameters shared by the single-scatter sky models, and the per-band
//! radiance machinery they share (`BandRadiance`, crate-private).
//!
//! Both [`crate::RayleighSky`] and [`crate::BerrySky`] take their radiance from the
//! single-scatter formula of [`crate::radiance`] with the Rayleigh phase function; they differ only
//! in the polarization pattern.

use skypol_polar::SpectralBands;

use crate::error::{SkyError, check_range};
use crate::optical_depth::rayleigh_optical_depth;
use crate::radiance::DividedExp;
use crate::rayleigh::{RHO_AIR_BODHAINE_1999, RHO_MAX, RayleighPhase};
use crate::solar_spectrum::f0_for_bands;

/// Default empirical maximum degree of polarization. Single scattering would give
/// (1 - rho)/(1 + rho) = 0.946; real clear skies reach about 0.6-0.8 (multiple scattering,
/// aerosols, ground reflection; e.g. Coulson 1988, Polarization and Intensity of Light in the
/// Atmosphere). 0.75 is a typical clear-sky value.
pub const DEFAULT_D_MAX: f64 = 0.75;

/// Parameters of a single-scatter sky.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SkyParams {
    /// Empirical scale of the degree of polarization, in `[0, 1]` (DoP = d_max x model DoP).
    pub d_max: f64,
    /// Molecular depolarization ratio, in `[0, 0.1]` (air: 0.0279, Bodhaine et al. 1999).
    pub rho: f64,
    /// Surface pressure for the optical depth, hPa in `[10, 1100]`; `None`: the site's pressure.
    pub pressure_hpa: Option<f64>,
    /// Single-scattering albedo w in `[0, 1]` (1 for pure Rayleigh scattering).
    pub albedo: f64,
}

impl Default for SkyParams {
    fn default() -> Self {
        Self { d_max: DEFAULT_D_MAX, rho: RHO_AIR_BODHAINE_1999, pressure_hpa: None, albedo: 1.0 }
    }
}

impl SkyParams {
    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), SkyError> {
        check_range("d_max", self.d_max, 0.0, 1.0, "")?;
        check_range("rho", self.rho, 0.0, RHO_MAX, "")?;
        if let Some(p) = self.pressure_hpa {
            check_range("pressure_hpa", p, 10.0, 1100.0, "hPa")?;
        }
        check_range("albedo", self.albedo, 0.0, 1.0, "")?;
        Ok(())
    }
}

/// Per-band constants of the single-scatter radiance: F0 w P11-normalisation tau / (4 pi) and tau.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct BandRadiance {
    pub(crate) phase: RayleighPhase,
    /// Optical depth of each band.
    pub(crate) tau: Vec<f64>,
    /// F0 w norm tau / (4 pi) of each band, W m^-2 nm^-1 sr^-1 (times P11's angular part and
    /// E / mu it is the radiance).
    pub(crate) amp: Vec<f64>,
    /// Extraterrestrial irradiance of each band, W m^-2 nm^-1.
    pub(crate) f0: Vec<f64>,
}

impl BandRadiance {
    pub(crate) fn new(
        bands: &SpectralBands,
        params: &SkyParams,
        pressure_hpa: f64,
    ) -> Result<Self, SkyError> {
        params.validate()?;
        let phase = RayleighPhase::new(params.rho)?;
        let f0 = f0_for_bands(bands)?;
        let tau = bands
            .wavelengths_nm()
            .iter()
            .map(|&l| rayleigh_optical_depth(l, pressure_hpa))
            .collect::<Result<Vec<_>, _>>()?;
        let amp = f0
            .iter()
            .zip(&tau)
            .map(|(f, t)| f * params.albedo * phase.norm() * t / (4.0 * std::f64::consts::PI))
            .collect();
        Ok(Self { phase, tau, amp, f0 })
    }

    /// Per-time divided differences E(tau/mu0, .) of each band (mu0 > 0), into `out`.
    pub(crate) fn prepare(&self, mu0: f64, out: &mut Vec<DividedExp>) {
        out.clear();
        out.extend(self.tau.iter().map(|t| DividedExp::new(t / mu0)));
    }
}
