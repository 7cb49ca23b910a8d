//! [`RtSky`]: the clear molecular sky from polarized multiple scattering (vector radiative
//! transfer, [`skypol_rt`]), as a [`LightField`].
//!
//! * Atmosphere: Rayleigh scattering with depolarization `rho`, optical depth per band from
//!   [`crate::optical_depth::bodhaine_optical_depth`] (Bodhaine et al. 1999 eq. 30) at the site's pressure, in layers of equal
//!   optical depth on the US-1976 profile above the site's altitude
//!   ([`skypol_rt::atmosphere::molecular_layers`]); Lambertian ground, albedo per band; the solar
//!   beam pseudo-spherical (Chapman) unless `spherical_beam = false`; extraterrestrial irradiance
//!   F0 per band from the ASTM table, as the single-scatter sky.
//! * One solution per sun zenith angle and band (the sky depends on the sun's zenith only; the
//!   relative azimuth is geometry). A fixed sun is solved once at its exact zenith angle. A
//!   moving sun uses solutions on a grid of zenith angles (`sza_step_deg`), each solved when first
//!   needed and kept, interpolated by 4-point Lagrange in the zenith angle; the interpolation
//!   error is bounded by a test (`sky_rt_tests`).
//! * Per direction: the tabulated Fourier components ([`RadianceTable`]) at the view's zenith
//!   angle, combined with cos/sin of the relative azimuth. Band weights are applied to the tables
//!   once per batch (`eval_batch_weighted`), so the per-direction cost does not grow with the
//!   number of bands.
//! * With particles, the TMS single-scatter correction of the delta-M truncation
//!   (`single_scatter_correction`, default on) is added per direction from per-band tables in
//!   (view cosine, scattering angle), blended and band-fused like the radiance tables (`sky_rt_tms`).
//! * Stokes basis: the local meridian (toward the zenith; north at the zenith itself), `y = k x x`,
//!   exactly as [`crate::RayleighSky`].
//! * Below the observer's horizon (view z <= 0) and with the sun at or below the horizon
//!   (twilight, night) the model returns zeros with a finite basis, never NaN; callers flag the
//!   twilight with [`RtSky::sun_is_up`] as for the other skies (the model has no twilight sky:
//!   the pseudo-spherical solution stops at sun elevation 0).

use std::sync::{Arc, Mutex, OnceLock};

use glam::{DVec3, DVec4};
use skypol_polar::light::check_weights;
use skypol_polar::{LightField, SpectralBands, StokesBatch, WeightedBatch};
use skypol_rt::atmosphere::molecular_layers;
pub use skypol_rt::cloud::CloudDeck;
use skypol_rt::mie::MieError;
use skypol_rt::{
    BeamGeometry, GreekCoefficients, Layer, Polarization, RadianceTable, RtError, RtSolver, SolverSettings,
};

use crate::error::{SkyError, check_range};
use crate::optical_depth::bodhaine_optical_depth;
use crate::rayleigh::RHO_MAX;
use crate::solar_spectrum::f0_for_bands;
use crate::sun::{Site, SunPosition, SunSource};

/// Why an [`RtSky`] could not be built or solved.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RtSkyError {
    /// A site, band or parameter rejected (names the parameter).
    #[error(transparent)]
    Sky(#[from] SkyError),
    /// The radiative-transfer solver rejected its input.
    #[error("radiative transfer: {0}")]
    Rt(#[from] RtError),
    /// The Mie computation of an aerosol or cloud failed.
    #[error("{what}: {source}")]
    Mie {
        /// "aerosol" or "cloud_deck"
        what: &'static str,
        /// the Mie error
        source: MieError,
    },
    /// An aerosol preset name that does not exist.
    #[error("aerosol = \"{0}\": not a preset")]
    UnknownAerosol(String),
    /// A cloud deck whose base is below the ground or not below its top.
    #[error("cloud_deck: {key} = {value} m: {allowed}")]
    CloudDeck {
        /// base_m or top_m
        key: &'static str,
        /// the value
        value: f64,
        /// what is allowed
        allowed: String,
    },
    /// The albedo list does not match the bands.
    #[error("ground_albedo has {got} values for {bands} bands (give one value or one per band)")]
    AlbedoCount {
        /// values given
        got: usize,
        /// number of bands
        bands: usize,
    },
}

/// Tables of all bands at one sun zenith angle.
type BandTables = Vec<RadianceTable>;

/// Band-fused table of one sun position: I with the S0 weights, Q and U with the polarization
/// weights ([`RadianceTable::with_polarization_of`]).
type Fused = Arc<RadianceTable>;

/// The band-fused tables for one pair of weight vectors, per sun-zenith node (and for the fixed
/// sun), built on first use: a batch then blends 2 x 4 tables, whatever the number of bands.
#[derive(Debug)]
struct FusedCache {
    w_s0: Vec<f64>,
    w_pol: Vec<f64>,
    fixed: OnceLock<Option<Fused>>,
    nodes: Vec<OnceLock<Option<Fused>>>,
}

/// The radiative-transfer sky (see the module docs).
#[derive(Debug)]
pub struct RtSky {
    site: Site,
    sun: SunSource,
    bands: SpectralBands,
    params: RtSkyParams,
    tau: Vec<f64>,
    f0: Vec<f64>,
    albedo: Vec<f64>,
    /// one solver for all bands (molecules only), else one per band
    solvers: Vec<RtSolver>,
    layers: Vec<Vec<Layer>>,
    /// aerosol optical depth of each band (zeros without aerosol)
    aod: Vec<f64>,
    /// the fixed sun's tables
    fixed: Option<Arc<BandTables>>,
    /// grid of sun zenith angles k * step, solved on first use
    grid: Vec<OnceLock<Result<Arc<BandTables>, RtSkyError>>>,
    /// band-fused tables for the last weights used
    fused: Mutex<Option<Arc<FusedCache>>>,
    /// the TMS correction (particle sky with `single_scatter_correction = "tms"` only)
    tms: Option<TmsSky>,
}

impl RtSky {
    /// The RT sky over `bands` for an observer at `site` under `sun`, with the Rayleigh optical
    /// depth of each band at the site's (or `params.pressure_hpa`) pressure. A fixed sun above the
    /// horizon is solved here; a moving sun on first use of each grid node.
    pub fn new(
        site: Site,
        sun: SunSource,
        bands: SpectralBands,
        params: RtSkyParams,
    ) -> Result<Self, RtSkyError> {
        params.validate()?;
        let pressure = params.pressure_hpa.unwrap_or(site.pressure_hpa);
        let tau = bands
            .wavelengths_nm()
            .iter()
            .map(|&l| bodhaine_optical_depth(l, pressure))
            .collect::<Result<Vec<_>, _>>()?;
        Self::with_optical_depths(site, sun, bands, params, tau)
    }

    /// As [`Self::new`] with the molecular optical depth of each band given.
    pub fn with_optical_depths(
        site: Site,
        sun: SunSource,
        bands: SpectralBands,
        params: RtSkyParams,
        tau: Vec<f64>,
    ) -> Result<Self, RtSkyError> {
        site.validate()?;
        params.validate()?;
        let nb = bands.len();
        let albedo = match params.ground_albedo.len() {
            1 => vec![params.ground_albedo[0]; nb],
            n if n == nb => params.ground_albedo.clone(),
            n => return Err(RtSkyError::AlbedoCount { got: n, bands: nb }),
        };
        for t in &tau {
            check_range("optical_depth", *t, 0.0, 100.0, "")?;
        }
        let f0 = f0_for_bands(&bands)?;
        let phase = GreekCoefficients::rayleigh(params.rho).map_err(|_| SkyError::OutOfRange {
            name: "rho",
            value: params.rho,
            min: 0.0,
            max: RHO_MAX,
            unit: "",
        })?;
        let settings = SolverSettings {
            streams_per_hemisphere: params.streams,
            polarization: Polarization::Iqu,
            geometry: if params.spherical_beam {
                BeamGeometry::PseudoSpherical { earth_radius_m: 6371e3 }
            } else {
                BeamGeometry::PlaneParallel
            },
            delta_m: true,
            thin_layer_ratio: 1e-2,
            // terms above 2N - 1 do not exist: None is the exact vector transfer
            scalar_above_m: (params.vector_terms < 2 * params.streams - 1).then_some(params.vector_terms),
            fourier_tolerance: None,
        };
        let user_mu = RadianceTable::grid_mu(params.view_nodes);
        let (solvers, layers, aod, tms) = if params.aerosol.is_none() && params.cloud_deck.is_none() {
            let solver = RtSolver::new(settings, &[phase], &user_mu)?;
            let layers =
                tau.iter().map(|&t| molecular_layers(t, params.layers, site.altitude_m, 0, 1.0)).collect();
            (vec![solver], layers, vec![0.0; nb], None)
        } else {
            particle_atmosphere(&site, &bands, &params, &tau, &phase, settings, &user_mu, &f0)?
        };
        let n_grid = (90.0 / params.sza_step_deg).ceil() as usize + 1;
        let fixed_mu0 = match &sun {
            SunSource::Fixed(p) if p.dir_world().z > 0.0 => Some(p.dir_world().z),
            _ => None,
        };
        let tms = tms.map(|b| TmsSky::new(b, fixed_mu0, n_grid, params.sza_step_deg));
        let mut sky = Self {
            site,
            sun,
            bands,
            params,
            tau,
            f0,
            albedo,
            solvers,
            layers,
            aod,
            fixed: None,
            grid: (0..n_grid).map(|_| OnceLock::new()).collect(),
            fused: Mutex::new(None),
            tms,
        };
        if let SunSource::Fixed(p) = &sky.sun {
            let mu0 = p.dir_world().z;
            if mu0 > 0.0 {
                sky.fixed = Some(Arc::new(sky.solve(mu0)?));
            }
        }
        Ok(sky)
    }

    /// Solves all bands at sun zenith cosine `mu0`.
    fn solve(&self, mu0: f64) -> Result<BandTables, RtSkyError> {
        let jobs: Vec<(&[Layer], f64, f64)> = self
            .layers
            .iter()
            .zip(&self.albedo)
            .zip(&self.f0)
            .map(|((l, a), f)| (l.as_slice(), *a, *f))
            .collect();
        let mu0 = mu0.clamp(0.0, 1.0);
        let sols = if self.solvers.len() == 1 {
            self.solvers[0].solve_many(&jobs, mu0)?
        } else {
            use rayon::prelude::*;
            jobs.par_iter()
                .zip(&self.solvers)
                .map(|((l, a, f), s)| s.solve(l, *a, mu0, *f))
                .collect::<Result<Vec<_>, _>>()?
        };
        Ok(sols.iter().map(RadianceTable::from_solution).collect::<Result<Vec<_>, _>>()?)
    }

    fn node(&self, k: usize) -> Result<Arc<BandTables>, RtSkyError> {
        let k = k.min(self.grid.len() - 1);
        self.grid[k]
            .get_or_init(|| {
                let sza = (k as f64 * self.params.sza_step_deg).min(90.0).to_radians();
                self.solve(sza.cos()).map(Arc::new)
            })
            .clone()
    }

    /// Per-band tables at sun zenith cosine `mu0` (> 0): the fixed sun's, or the Lagrange
    /// interpolation of four grid nodes in the zenith angle.
    pub fn tables_at(&self, mu0: f64) -> Result<BandTables, RtSkyError> {
        if let (Some(t), SunSource::Fixed(_)) = (&self.fixed, &self.sun) {
            return Ok(t.as_ref().clone());
        }
        self.interpolated_tables(mu0)
    }

    /// Per-band tables at `mu0` interpolated from the sun-zenith grid (4-point Lagrange in the
    /// zenith angle; the moving-sun path).
    pub fn interpolated_tables(&self, mu0: f64) -> Result<BandTables, RtSkyError> {
        let (i, w) = self.stencil(mu0);
        let nodes = (0..4).map(|k| self.node(i + k)).collect::<Result<Vec<_>, _>>()?;
        Ok((0..self.bands.len())
            .map(|b| {
                let parts: Vec<(f64, &RadianceTable)> = (0..4).map(|k| (w[k], &nodes[k][b])).collect();
                RadianceTable::blend(&parts).unwrap_or_else(|| nodes[0][b].clone())
            })
            .collect())
    }

    /// First grid node and 4-point Lagrange weights in the sun zenith angle for `mu0`.
    fn stencil(&self, mu0: f64) -> (usize, [f64; 4]) {
        let sza_deg = mu0.clamp(-1.0, 1.0).acos().to_degrees();
        let x = sza_deg / self.params.sza_step_deg;
        skypol_vmath::lagrange4(x, self.grid.len())
    }

    /// The band-fused table at `mu0` for the weights `(w_s0, w_pol)` (cached per node): I with
    /// the S0 weights, Q and U with the polarization weights.
    fn fused_at(&self, mu0: f64, w_s0: &[f64], w_pol: &[f64]) -> Option<RadianceTable> {
        let cache = {
            let mut guard = self.fused.lock().unwrap_or_else(|p| p.into_inner());
            match guard.as_ref() {
                Some(c) if c.w_s0 == w_s0 && c.w_pol == w_pol => c.clone(),
                _ => {
                    let c = Arc::new(FusedCache {
                        w_s0: w_s0.to_vec(),
                        w_pol: w_pol.to_vec(),
                        fixed: OnceLock::new(),
                        nodes: (0..self.grid.len()).map(|_| OnceLock::new()).collect(),
                    });
                    *guard = Some(c.clone());
                    c
                }
            }
        };
        let fuse = |t: &BandTables| -> Option<Fused> {
            let a: Vec<(f64, &RadianceTable)> = w_s0.iter().copied().zip(t.iter()).collect();
            let p: Vec<(f64, &RadianceTable)> = w_pol.iter().copied().zip(t.iter()).collect();
            Some(Arc::new(RadianceTable::blend(&a)?.with_polarization_of(&RadianceTable::blend(&p)?)?))
        };
        if let (Some(t), SunSource::Fixed(_)) = (&self.fixed, &self.sun) {
            let f = cache.fixed.get_or_init(|| fuse(t)).clone()?;
            return Some(f.as_ref().clone());
        }
        let (i, w) = self.stencil(mu0);
        let mut nodes = Vec::with_capacity(4);
        for k in 0..4 {
            let j = (i + k).min(self.grid.len() - 1);
            let f = cache.nodes[j].get_or_init(|| self.node(j).ok().and_then(|t| fuse(&t))).clone()?;
            nodes.push(f);
        }
        let a: Vec<(f64, &RadianceTable)> = (0..4).map(|k| (w[k], nodes[k].as_ref())).collect();
        RadianceTable::blend(&a)
    }

    /// The observer's site.
    pub fn site(&self) -> &Site {
        &self.site
    }

    /// The model parameters.
    pub fn params(&self) -> &RtSkyParams {
        &self.params
    }

    /// The sun position at `t_unix_s`.
    pub fn sun_at(&self, t_unix_s: f64) -> SunPosition {
        self.sun.at(t_unix_s)
    }

    /// True when the sun is above the horizon at `t_unix_s` (otherwise the model gives no light:
    /// twilight and night are flagged, not modelled).
    pub fn sun_is_up(&self, t_unix_s: f64) -> bool {
        self.sun.dir_at(t_unix_s).z > 0.0
    }

    /// Rayleigh optical depth of each band.
    pub fn optical_depths(&self) -> &[f64] {
        &self.tau
    }

    /// Aerosol optical depth of each band (zeros without aerosol).
    pub fn aerosol_optical_depths(&self) -> &[f64] {
        &self.aod
    }

    /// The layers of each band (top first).
    pub fn layers(&self) -> &[Vec<Layer>] {
        &self.layers
    }

    /// True when the sky applies the TMS correction (a particle sky with truncated phase
    /// matrices and `single_scatter_correction = "tms"`).
    pub fn has_single_scatter_correction(&self) -> bool {
        self.tms.is_some()
    }

    /// Tables at time `t` (None at twilight / night, or if a solution failed, which the
    /// constructor's checks rule out for valid inputs).
    fn tables_at_time(&self, t_unix_s: f64) -> (DVec3, Option<BandTables>) {
        let sun = self.sun.dir_at(t_unix_s);
        if sun.z <= 0.0 {
            return (sun, None);
        }
        (sun, self.tables_at(sun.z).ok())
    }
}

impl LightField for RtSky {
    fn bands(&self) -> &SpectralBands {
        &self.bands
    }

    fn eval(&self, t_unix_s: f64, view_world: DVec3, s_out: &mut [DVec4]) -> DVec3 {
        let mut batch = StokesBatch::default();
        self.eval_batch(t_unix_s, &[view_world], &mut batch);
        s_out[..self.bands.len()].copy_from_slice(&batch.s);
        batch.basis_x[0]
    }

    fn eval_batch(&self, t_unix_s: f64, views_world: &[DVec3], out: &mut StokesBatch) {
        let nb = self.bands.len();
        out.resize(views_world.len(), nb);
        let (sun, tables) = self.tables_at_time(t_unix_s);
        let corr = self.tms.as_ref().filter(|_| tables.is_some()).map(|c| c.at(sun, self.stencil(sun.z)));
        let frame = SunFrame::new(sun);
        // one direction with the scalar code
        let scalar = |i: usize, v: DVec3, out: &mut StokesBatch| {
            let (basis, g) = geometry(sun, v);
            out.basis_x[i] = basis;
            let o = &mut out.s[i * nb..(i + 1) * nb];
            match (&tables, g) {
                (Some(t), Some((mu, c, s))) => {
                    for (ob, tb) in o.iter_mut().zip(t) {
                        let [a, q, u] = tb.eval(mu, c, s);
                        *ob = DVec4::new(a, q, u, 0.0);
                    }
                    if let Some((ts, ct)) = &corr {
                        let st = ts.stencil(mu, c, s);
                        for (ob, cb) in o.iter_mut().zip(ct.iter()) {
                            let [a, q, u] = cb.eval(&st);
                            *ob += DVec4::new(a, q, u, 0.0);
                        }
                    }
                }
                _ => o.fill(DVec4::ZERO),
            }
        };
        let Some(t) = tables.as_ref().filter(|t| !t.is_empty()) else {
            for (i, v) in views_world.iter().enumerate() {
                scalar(i, *v, out);
            }
            return;
        };
        // chunks of LANES: geometry and table stencil once per chunk (shared by the bands), the
        // same bits as the scalar code; rare lanes and the tail with the scalar code
        let chunks = views_world.len() / LANES;
        for ch in 0..chunks {
            let i0 = ch * LANES;
            let g = geometry_lanes(&frame, &views_world[i0..i0 + LANES]);
            let mut mu = g.mu;
            for (m, &rare) in mu.iter_mut().zip(&g.rare) {
                if rare {
                    *m = 0.5; // any valid cosine; the lane is redone below
                }
            }
            let st = t[0].stencil_lanes(&mu);
            for (b, tb) in t.iter().enumerate() {
                let v = tb.eval_lanes(&st, &g.c, &g.s);
                for (l, [a, q, u]) in v.into_iter().enumerate() {
                    out.s[(i0 + l) * nb + b] = DVec4::new(a, q, u, 0.0);
                }
            }
            if let Some((ts, ct)) = &corr {
                for l in (0..LANES).filter(|&l| !g.rare[l]) {
                    let st = ts.stencil(g.mu[l], g.c[l], g.s[l]);
                    for (b, cb) in ct.iter().enumerate() {
                        let [a, q, u] = cb.eval(&st);
                        out.s[(i0 + l) * nb + b] += DVec4::new(a, q, u, 0.0);
                    }
                }
            }
            for l in 0..LANES {
                let i = i0 + l;
                if g.rare[l] {
                    scalar(i, views_world[i], out);
                } else {
                    out.basis_x[i] = DVec3::new(g.bx[l], g.by[l], g.bz[l]);
                }
            }
        }
        for (i, v) in views_world.iter().enumerate().skip(chunks * LANES) {
            scalar(i, *v, out);
        }
    }

    /// Fused: the bands are combined into one table (I with the weights `w_s0`, Q and U with
    /// `w_pol`) once per call; each direction then costs one table evaluation, 8 directions
    /// sharing the geometry and stencil arithmetic (same bits as one at a time).
    fn eval_batch_weighted(
        &self,
        t_unix_s: f64,
        views_world: &[DVec3],
        w_s0: &[f64],
        w_pol: &[f64],
        out: &mut WeightedBatch,
    ) {
        check_weights(self.bands.len(), w_s0, w_pol);
        out.resize(views_world.len());
        let sun = self.sun.dir_at(t_unix_s);
        let fused = if sun.z > 0.0 { self.fused_at(sun.z, w_s0, w_pol) } else { None };
        let corr = self
            .tms
            .as_ref()
            .filter(|_| fused.is_some())
            .map(|c| c.fused_at(sun, self.stencil(sun.z), w_s0, w_pol));
        let frame = SunFrame::new(sun);
        let scalar = |i: usize, v: DVec3, out: &mut WeightedBatch| {
            let (basis, g) = geometry(sun, v);
            out.basis_x[i] = basis;
            let [mut s0, mut s1, mut s2] = match (&fused, g) {
                (Some(t), Some((mu, c, s))) => t.eval(mu, c, s),
                _ => [0.0; 3],
            };
            if let (Some((ts, ct)), Some((mu, c, s))) = (&corr, g) {
                let [a, q, u] = ct.eval(&ts.stencil(mu, c, s));
                (s0, s1, s2) = (s0 + a, s1 + q, s2 + u);
            }
            out.s0[i] = s0;
            out.s1[i] = s1;
            out.s2[i] = s2;
        };
        let Some(t) = fused.as_ref() else {
            for (i, v) in views_world.iter().enumerate() {
                scalar(i, *v, out);
            }
            return;
        };
        let chunks = views_world.len() / LANES;
        for ch in 0..chunks {
            let i0 = ch * LANES;
            let g = geometry_lanes(&frame, &views_world[i0..i0 + LANES]);
            let mut mu = g.mu;
            for (m, &rare) in mu.iter_mut().zip(&g.rare) {
                if rare {
                    *m = 0.5; // any valid cosine; the lane is redone below
                }
            }
            let st = t.stencil_lanes(&mu);
            let v = t.eval_lanes(&st, &g.c, &g.s);
            for (l, [s0, s1, s2]) in v.into_iter().enumerate() {
                let i = i0 + l;
                if g.rare[l] {
                    scalar(i, views_world[i], out);
                    continue;
                }
                out.basis_x[i] = DVec3::new(g.bx[l], g.by[l], g.bz[l]);
                out.s0[i] = s0;
                out.s1[i] = s1;
                out.s2[i] = s2;
            }
            if let Some((ts, ct)) = &corr {
                for l in (0..LANES).filter(|&l| !g.rare[l]) {
                    let [a, q, u] = ct.eval(&ts.stencil(g.mu[l], g.c[l], g.s[l]));
                    let i = i0 + l;
                    (out.s0[i], out.s1[i], out.s2[i]) = (out.s0[i] + a, out.s1[i] + q, out.s2[i] + u);
                }
            }
        }
        for (i, v) in views_world.iter().enumerate().skip(chunks * LANES) {
            scalar(i, *v, out);
        }
    }
}

#[path = "sky_rt_lanes.rs"]
mod lanes;
use lanes::{LANES, SunFrame, geometry, geometry_lanes};

#[path = "sky_rt_params.rs"]
mod params;
pub use params::{LAYERS_DEFAULT, RtSkyParams, VECTOR_TERMS_DEFAULT, VIEW_NODES_DEFAULT};

#[path = "sky_rt_particles.rs"]
mod particles;
use particles::particle_atmosphere;
pub use particles::{AerosolParams, MeridianSummary, meridian_summary, validate_cloud_deck};

#[path = "sky_rt_tms.rs"]
mod tms;
pub use tms::SingleScatterCorrection;
use tms::TmsSky;

#[cfg(test)]
#[path = "sky_rt_tests.rs"]
mod tests;

#[cfg(test)]
#[path = "sky_rt_layers_tests.rs"]
mod layers_tests;
#[cfg(test)]
#[path = "sky_rt_view_tests.rs"]
mod view_tests;
