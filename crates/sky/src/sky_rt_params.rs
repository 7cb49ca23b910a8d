//! [`RtSkyParams`]: the parameters of the radiative-transfer sky (the `[atmosphere]` section
//! once validated), their defaults and their ranges.

use std::ops::RangeInclusive;

use super::{AerosolParams, CloudDeck, SingleScatterCorrection};
use crate::error::{SkyError, check_range};
use crate::rayleigh::{RHO_AIR_BODHAINE_1999, RHO_MAX};
#[cfg(doc)]
use skypol_rt::{RadianceTable, SolverSettings};

/// Parameters of the radiative-transfer sky.
#[derive(Clone, Debug, PartialEq)]
pub struct RtSkyParams {
    /// Lambertian ground albedo in [0, 1]: one value, or one per band.
    pub ground_albedo: Vec<f64>,
    /// Gauss nodes per hemisphere (2N streams), 2..=32.
    pub streams: usize,
    /// Layers, 1..=64: the molecules in this many layers of equal optical depth (equal
    /// pressure steps) and every exponential aerosol in as many of its own, plus two thin
    /// layers near the ground ([`skypol_rt::atmosphere::mixed_layers`]). For molecules alone
    /// they matter only through the pseudo-spherical beam; with particles they are the
    /// vertical resolution of the mixture, and the sky's cost grows with their number
    /// (docs/PHYSICS.md sec. 6.8 gives the error, sec. 6.12 the cost). Default
    /// [`LAYERS_DEFAULT`].
    pub layers: usize,
    /// Molecular depolarization ratio, [0, 0.1] (air 0.0279, Bodhaine et al. 1999).
    pub rho: f64,
    /// Surface pressure for the optical depth, hPa in [10, 1100]; None: the site's pressure.
    pub pressure_hpa: Option<f64>,
    /// Exact view zenith angles of the table (see [`RadianceTable::grid_mu`]), 16..=256,
    /// default [`VIEW_NODES_DEFAULT`]. Between them the table interpolates (4-point Lagrange):
    /// docs/PHYSICS.md sec. 5.4 gives the error and what fewer nodes save.
    pub view_nodes: usize,
    /// Step of the sun-zenith grid for a moving sun, deg in [0.25, 5].
    pub sza_step_deg: f64,
    /// Pseudo-spherical (Chapman) solar beam; false: plane-parallel.
    pub spherical_beam: bool,
    /// Aerosol layer (None: molecules only).
    pub aerosol: Option<AerosolParams>,
    /// Uniform water-cloud deck (None: no deck); its `base_m` and `top_m` are heights above
    /// the ground (the site), converted to heights above sea level for the layers.
    pub cloud_deck: Option<CloudDeck>,
    /// Single-scatter correction of the delta-M truncated particle sky (TMS by default); the
    /// molecular sky is not truncated and ignores it.
    pub single_scatter_correction: SingleScatterCorrection,
    /// Fourier terms `m <= vector_terms` get the full polarized (I, Q, U) transfer; the higher
    /// ones the scalar transfer for I and the single scattering of the beam for Q, U
    /// ([`SolverSettings::scalar_above_m`]; docs/PHYSICS.md sec. 6.12 gives the error, ~3e-5 in
    /// DoP and 0.02 deg in AoP at 8 on a hazy sky, for 1.4-3x less CPU). 2..=64, default
    /// [`VECTOR_TERMS_DEFAULT`]; from `2 streams - 1` on every term is polarized (the exact
    /// vector transfer). The molecular sky (terms 0-2) is not affected.
    pub vector_terms: usize,
}

/// Default of [`RtSkyParams::layers`].
pub const LAYERS_DEFAULT: usize = 8;

/// Default of [`RtSkyParams::vector_terms`].
pub const VECTOR_TERMS_DEFAULT: usize = 8;

/// Default of [`RtSkyParams::view_nodes`].
pub const VIEW_NODES_DEFAULT: usize = 64;

impl Default for RtSkyParams {
    fn default() -> Self {
        Self {
            ground_albedo: vec![0.2],
            streams: 8,
            layers: LAYERS_DEFAULT,
            rho: RHO_AIR_BODHAINE_1999,
            pressure_hpa: None,
            view_nodes: VIEW_NODES_DEFAULT,
            sza_step_deg: 1.0,
            spherical_beam: true,
            aerosol: None,
            cloud_deck: None,
            single_scatter_correction: SingleScatterCorrection::Tms,
            vector_terms: VECTOR_TERMS_DEFAULT,
        }
    }
}

impl RtSkyParams {
    /// Allowed [`Self::streams`].
    pub const STREAMS: RangeInclusive<usize> = 2..=32;
    /// Allowed [`Self::layers`].
    pub const LAYERS: RangeInclusive<usize> = 1..=64;
    /// Allowed [`Self::view_nodes`].
    pub const VIEW_NODES: RangeInclusive<usize> = 16..=256;
    /// Allowed [`Self::vector_terms`].
    pub const VECTOR_TERMS: RangeInclusive<usize> = 2..=64;

    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), SkyError> {
        let count = |name, v: usize, r: RangeInclusive<usize>| {
            check_range(name, v as f64, *r.start() as f64, *r.end() as f64, "")
        };
        for a in &self.ground_albedo {
            check_range("ground_albedo", *a, 0.0, 1.0, "")?;
        }
        count("streams", self.streams, Self::STREAMS)?;
        count("layers", self.layers, Self::LAYERS)?;
        check_range("rho", self.rho, 0.0, RHO_MAX, "")?;
        if let Some(p) = self.pressure_hpa {
            check_range("pressure_hpa", p, 10.0, 1100.0, "hPa")?;
        }
        count("view_nodes", self.view_nodes, Self::VIEW_NODES)?;
        check_range("sza_step_deg", self.sza_step_deg, 0.25, 5.0, "deg")?;
        count("vector_terms", self.vector_terms, Self::VECTOR_TERMS)?;
        Ok(())
    }
}
