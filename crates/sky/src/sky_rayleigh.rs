//! [`RayleighSky`]: single-scatter Rayleigh sky with molecular depolarization and an empirical
//! maximum degree of polarization, as a [`LightField`].
//!
//! * Radiance: [`crate::radiance`] (Liou's plane-parallel single scatter) with the depolarized
//!   Rayleigh P11 ([`crate::rayleigh`]), the Hansen & Travis optical depth and the ASTM G173 F0.
//! * Polarization: DoP = d_max x DoP_Rayleigh(gamma); e-vector parallel to sun x view
//!   (perpendicular to the scattering plane, Chandrasekhar 1950).
//! * Reference basis of the returned Stokes vectors: the local meridian
//!   ([`skypol_polar::meridian_basis`]: perpendicular to the view, toward the zenith; north at
//!   the zenith itself); second axis `y = k x x` with `k = -view`.
//! * Below the horizon (view z <= 0) and at night (sun zenith cosine mu0 <= 0) the single-scatter
//!   model has no skylight: zeros, never NaN. [`RayleighSky::sun_is_up`] lets callers flag night.
//!
//! Speed: the inner loop has no trigonometry. With s the unit vector to the sun and v the view,
//! c = s.v; the e-vector s x v has, on the unnormalised meridian axes m = z - v v_z and
//! y = -v x z (both of squared length q = v_x^2 + v_y^2), the components
//! e_m = (s x v)_z = s_x v_y - s_y v_x and e_y = s_z - c v_z, with e_m^2 + e_y^2 = (1 - c^2) q.
//! Hence S1 = S0 DoP cos 2chi = A G d_max f (e_m^2 - e_y^2) / q and S2 = A G d_max f 2 e_m e_y / q,
//! where S0 = A G (1 + f c^2): the sin^2 gamma of the DoP cancels the one of cos 2chi, leaving one
//! division per direction (1/q) besides 1/mu, and one `exp` per band ([`DividedExp`]).

use glam::{DVec3, DVec4};
use skypol_polar::{LightField, SpectralBands, StokesBatch, meridian_basis};

use crate::error::SkyError;
use crate::radiance::DividedExp;
use crate::sky_params::{BandRadiance, SkyParams};
use crate::sun::{Site, SunPosition, SunSource};

/// Below this squared horizontal length of the view, the view is treated as the zenith and the
/// basis is north (+y), as in [`skypol_polar::meridian_basis`].
pub(crate) const ZENITH_Q: f64 = 1e-24;

/// The single-scatter Rayleigh sky (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct RayleighSky {
    site: Site,
    sun: SunSource,
    params: SkyParams,
    bands: SpectralBands,
    rad: BandRadiance,
}

impl RayleighSky {
    /// A Rayleigh sky over `bands` for an observer at `site` under `sun`. The optical depth uses
    /// `params.pressure_hpa`, or the site's pressure if `None`. Errors: invalid site or parameters,
    /// or a band outside the F0 table (300-1100 nm).
    pub fn new(
        site: Site,
        sun: SunSource,
        bands: SpectralBands,
        params: SkyParams,
    ) -> Result<Self, SkyError> {
        site.validate()?;
        let pressure = params.pressure_hpa.unwrap_or(site.pressure_hpa);
        let rad = BandRadiance::new(&bands, &params, pressure)?;
        Ok(Self { site, sun, params, bands, rad })
    }

    /// The observer's site.
    pub fn site(&self) -> &Site {
        &self.site
    }

    /// Where the sun comes from.
    pub fn sun(&self) -> &SunSource {
        &self.sun
    }

    /// The model parameters.
    pub fn params(&self) -> &SkyParams {
        &self.params
    }

    /// The sun position at `t_unix_s`.
    pub fn sun_at(&self, t_unix_s: f64) -> SunPosition {
        self.sun.at(t_unix_s)
    }

    /// True when the sun is above the horizon at `t_unix_s` (otherwise the model gives no light).
    pub fn sun_is_up(&self, t_unix_s: f64) -> bool {
        self.sun.dir_at(t_unix_s).z > 0.0
    }

    /// Rayleigh optical depth of each band.
    pub fn optical_depths(&self) -> &[f64] {
        &self.rad.tau
    }

    /// Extraterrestrial irradiance F0 of each band, W m^-2 nm^-1.
    pub fn f0_w_m2_nm(&self) -> &[f64] {
        &self.rad.f0
    }

    /// The model's degree of polarization at scattering angle cosine `cos_gamma`:
    /// d_max x DoP_Rayleigh(gamma).
    pub fn dop(&self, cos_gamma: f64) -> f64 {
        self.params.d_max * self.rad.phase.dop(cos_gamma)
    }

    /// The band-independent part of one direction: its meridian basis and, when the sky is lit
    /// there, `(ang, s1, s2, inv_mu)` with S_b = g_b (ang, s1, s2) and g_b = amp_b E_b / mu.
    #[inline(always)]
    fn geometry(&self, sun: DVec3, v: DVec3) -> (DVec3, Option<[f64; 4]>) {
        let vz = v.z;
        if !(vz > 0.0 && sun.z > 0.0) {
            return (meridian_basis(v), None);
        }
        let c = sun.dot(v);
        let q = v.x * v.x + v.y * v.y;
        let (basis, e_m, e_y, inv_q) = if q > ZENITH_Q {
            let inv_q = 1.0 / q;
            let basis = DVec3::new(-v.x * vz, -v.y * vz, q) * inv_q.sqrt();
            (basis, sun.x * v.y - sun.y * v.x, sun.z - c * vz, inv_q)
        } else {
            // Zenith: basis north, y = (-z) x north = east.
            let e = sun.cross(v);
            (DVec3::Y, e.y, e.x, 1.0)
        };
        let f = self.rad.phase.f();
        let pol = self.params.d_max * f * inv_q;
        let s1 = pol * (e_m * e_m - e_y * e_y);
        let s2 = pol * 2.0 * e_m * e_y;
        let ang = 1.0 + f * c * c;
        let inv_mu = 1.0 / vz;
        (basis, Some([ang, s1, s2, inv_mu]))
    }
}

impl LightField for RayleighSky {
    fn bands(&self) -> &SpectralBands {
        &self.bands
    }

    fn eval(&self, t_unix_s: f64, view_world: DVec3, s_out: &mut [DVec4]) -> DVec3 {
        let sun = self.sun.dir_at(t_unix_s);
        let (basis, geom) = self.geometry(sun, view_world);
        match geom {
            Some([ang, s1, s2, inv_mu]) => {
                let mu0 = sun.z;
                for ((o, amp), tau) in s_out.iter_mut().zip(&self.rad.amp).zip(&self.rad.tau) {
                    let g = amp * inv_mu * DividedExp::new(tau / mu0).eval(tau * inv_mu);
                    *o = DVec4::new(g * ang, g * s1, g * s2, 0.0);
                }
            }
            None => s_out.fill(DVec4::ZERO),
        }
        basis
    }

    fn eval_batch(&self, t_unix_s: f64, views_world: &[DVec3], out: &mut StokesBatch) {
        let nb = self.bands.len();
        out.resize(views_world.len(), nb);
        let sun = self.sun.dir_at(t_unix_s);
        let mut prepared = Vec::with_capacity(nb);
        if sun.z > 0.0 {
            self.rad.prepare_bands(sun.z, &mut prepared);
        }
        let prepared = &prepared[..];
        for ((v, basis), s) in views_world.iter().zip(out.basis_x.iter_mut()).zip(out.s.chunks_exact_mut(nb))
        {
            let (b, geom) = self.geometry(sun, *v);
            *basis = b;
            match geom {
                Some([ang, s1, s2, inv_mu]) => {
                    for (o, pb) in s.iter_mut().zip(prepared) {
                        let g = pb.amp * inv_mu * pb.e.eval(pb.tau * inv_mu);
                        *o = DVec4::new(g * ang, g * s1, g * s2, 0.0);
                    }
                }
                None => s.fill(DVec4::ZERO),
            }
        }
    }
}

#[cfg(test)]
#[path = "sky_rayleigh_tests.rs"]
pub(crate) mod tests;
