//! The TMS single-scatter correction of the particle sky of [`super::RtSky`]
//! (`[atmosphere] single_scatter_correction = "tms"`; Nakajima & Tanaka 1988, JQSRT 40:51,
//! eqs. 13-15, as [`skypol_rt::tms::tms_correction_down`]), tabulated so that a direction costs
//! one 4 x 4 interpolation per band and no Greek series.
//!
//! The correction of the downward radiance at view cosine `mu` is
//! `Delta I = F0/(4 pi) sum_k G_k(mu; mu0) D1_k(Theta)` and the polarized part (along the normal
//! of the scattering plane) `P = -F0/(4 pi) sum_k G_k(mu; mu0) Db_k(Theta)`, with `G_k` the
//! path factor of layer `k` ([`skypol_rt::tms::path_factor`]) and
//! `D_k = [F_k - cut(F_k) + f_k peak] / (1 - f_k)` the first column of the difference of the
//! untruncated (scaled by `1/(1 - f_k)`) and the truncated matrix (`cut` = the first `2N` terms, `peak_l = 2l + 1` in alpha1 only). A layer's
//! matrix is a mixture of a few components (molecules, aerosol, droplets), so `F - cut(F)` is
//! the same mixture of the components' tails: `D_k = sum_i c_ki T_i(Theta) + p_k peak(Theta)`,
//! and the table is `sum_i A_i(mu) T_i(Theta)` (rank <= 3) evaluated on a grid:
//!
//! * view cosine: [`N_MU`] nodes in two segments as [`skypol_rt::RadianceTable`]: uniform in
//!   `sin(theta/2)` from the zenith to `mu = 0.25`, then uniform in `sqrt(mu)` to the horizon;
//! * scattering angle: [`N_FWD`] nodes from 0 to 90 deg uniform in `q = sqrt(sin(Theta/2))`
//!   (node spacing 0.08 deg at 0.5 deg from the sun, 0.2 deg at 3 deg, 0.36 deg at 10 deg,
//!   1.4 deg at 90 deg: the forward peak is resolved where it is steep), then [`N_BACK`] nodes
//!   to 180 deg uniform in `cos(Theta/2)` (2.4 deg at 90 deg to 1.7 deg at 180 deg);
//! * 4-point Lagrange (bicubic) interpolation within a segment of each variable.
//!
//! Per direction: `cos Theta` and the rotation angle `chi` of the scattering-plane normal in the
//! view's meridian basis follow from `(mu, cos phi, sin phi)` with one square root (of
//! `1 - mu^2`): `e = k_in x k_out` has the meridian components `(-s0 sin phi,
//! s0 mu cos phi - mu0 sqrt(1 - mu^2))` (up to the common sign of the basis) and `sin^2 Theta
//! = |e|^2`, so `cos 2 chi`, `sin 2 chi` are ratios, and the grid coordinate costs two more
//! square roots. Tables are per band and per sun position (the fixed sun, or the nodes of the
//! sun-zenith grid, blended with the same 4-point Lagrange weights as the radiance tables);
//! the band-fused table is `sum_b w_s0[b] Delta I_b` and `sum_b w_pol[b] P_b`, exactly as the
//! fused radiance tables. Interpolation error against the direct evaluation: tested in
//! `sky_rt_tms_tests` (docs/PHYSICS.md sec. 6.10).
//!
//! The beam path is plane-parallel (`exp(-t/mu0)`, as `tms_correction_down`) also where the
//! solver's beam is pseudo-spherical; the correction vanishes with the sun on the horizon.

use std::f64::consts::PI;
use std::sync::{Arc, Mutex, OnceLock};

use glam::DVec3;
use skypol_rt::GreekCoefficients;
use skypol_rt::atmosphere::MixedAtmosphere;
use skypol_rt::phase::delta_m_scaling;
use skypol_rt::tms::{depths_below, path_factor};
// the view-cosine layout of the radiance tables, which these tables share
use skypol_rt::table::{MU_SPLIT, S_SPLIT, U_SPLIT};

/// Whether the particle sky applies a single-scatter correction to its delta-M truncated
/// solution (`[atmosphere] single_scatter_correction`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SingleScatterCorrection {
    /// TMS (Nakajima & Tanaka 1988): the truncated single scattering of the direct beam is
    /// replaced by that of the full phase matrix (the default; no effect without particles).
    #[default]
    Tms,
    /// The truncated solution as it is (the aureole within ~5 deg of the sun too dark).
    None,
}

impl SingleScatterCorrection {
    /// The names of the scenario key, in the order of the variants.
    pub const NAMES: &'static [&'static str] = &["tms", "none"];

    /// The variant of a scenario name, None for anything else.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "tms" => Some(Self::Tms),
            "none" => Some(Self::None),
            _ => None,
        }
    }

    /// The scenario name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Tms => "tms",
            Self::None => "none",
        }
    }
}

/// View-cosine nodes of the zenith segment (uniform in `sin(theta/2)`, zenith to `MU_SPLIT`).
const N_MU_A: usize = 20;
/// View-cosine nodes of the horizon segment (uniform in `sqrt(mu)`), including the shared node.
const N_MU_B: usize = 16;
/// View-cosine nodes of a table.
pub const N_MU: usize = N_MU_A + N_MU_B - 1;
/// Scattering-angle nodes from 0 to 90 deg (uniform in `sqrt(sin(Theta/2))`).
pub const N_FWD: usize = 160;
/// Scattering-angle nodes from 90 to 180 deg (uniform in `cos(Theta/2)`), including the shared
/// node at 90 deg.
pub const N_BACK: usize = 48;
/// Scattering-angle nodes of a table.
const N_TH: usize = N_FWD + N_BACK - 1;
const Q_SPLIT: f64 = 0.840_896_415_253_714_6; // (1/2)^(1/4): Theta = 90 deg
const V_SPLIT: f64 = std::f64::consts::FRAC_1_SQRT_2; // cos(45 deg)

/// The view cosines of the nodes (zenith first, horizon last): the radiance tables' layout.
fn grid_mu() -> Vec<f64> {
    skypol_rt::RadianceTable::grid_mu_segments(N_MU_A, N_MU_B)
}

/// The cosines of the scattering angles of the nodes (forward first).
fn grid_cos_theta() -> Vec<f64> {
    let mut c: Vec<f64> = (0..N_FWD)
        .map(|n| {
            let q = Q_SPLIT * n as f64 / (N_FWD - 1) as f64;
            1.0 - 2.0 * q.powi(4)
        })
        .collect();
    c[N_FWD - 1] = 0.0;
    c.extend((1..N_BACK).map(|m| {
        let v = V_SPLIT * (1.0 - m as f64 / (N_BACK - 1) as f64);
        2.0 * v * v - 1.0
    }));
    c
}

/// The interpolation stencil of one direction, shared by the tables of all bands at one sun
/// position: nodes and weights in `mu` and `Theta`, and `cos 2 chi`, `sin 2 chi` of the
/// polarized part.
#[derive(Clone, Copy, Debug)]
pub(super) struct TmsStencil {
    j: usize,
    wm: [f64; 4],
    n: usize,
    wt: [f64; 4],
    c2: f64,
    s2: f64,
}

/// The sun of the stencils: `mu0` and `s0 = sqrt(1 - mu0^2)` (the horizontal part).
#[derive(Clone, Copy, Debug)]
pub(super) struct TmsSun {
    pub mu0: f64,
    pub s0: f64,
}

impl TmsSun {
    /// The sun of direction `sun` (unit, toward the sun).
    pub fn of(sun: DVec3) -> Self {
        Self { mu0: sun.z, s0: (sun.x * sun.x + sun.y * sun.y).sqrt() }
    }

    /// The stencil of the view at cosine `mu` (> 0) and azimuth of travel `(cos_phi, sin_phi)`
    /// relative to the beam (the solver frame of [`skypol_rt::fourier`]).
    #[inline]
    pub fn stencil(&self, mu: f64, cos_phi: f64, sin_phi: f64) -> TmsStencil {
        let (mu0, s0) = (self.mu0, self.s0);
        let su = ((1.0 - mu) * (1.0 + mu)).max(0.0).sqrt();
        let cos_t = (s0 * su * cos_phi + mu0 * mu).clamp(-1.0, 1.0);
        // the normal of the scattering plane in the view's meridian basis (module docs)
        let (ex, ey) = (-s0 * sin_phi, s0 * mu * cos_phi - mu0 * su);
        let sin2 = ex * ex + ey * ey;
        let (c2, s2) =
            if sin2 > 0.0 { ((ex * ex - ey * ey) / sin2, 2.0 * ex * ey / sin2) } else { (1.0, 0.0) };
        // scattering-angle coordinate (segments chosen by selects, not branches: the segment
        // changes from one direction to the next)
        let fwd = cos_t >= 0.0;
        let arg = if fwd { sin2 / (2.0 * (1.0 + cos_t)) } else { 0.5 * (1.0 + cos_t) };
        let r = arg.max(0.0).sqrt(); // sin(Theta/2) forward, cos(Theta/2) backward
        let rq = r.sqrt();
        let x = if fwd {
            rq.min(Q_SPLIT) * ((N_FWD - 1) as f64 / Q_SPLIT)
        } else {
            (V_SPLIT - r.min(V_SPLIT)) * ((N_BACK - 1) as f64 / V_SPLIT)
        };
        let (n, wt) = skypol_vmath::lagrange4(x, if fwd { N_FWD } else { N_BACK });
        let first = if fwd { 0 } else { N_FWD - 1 };
        // view-cosine coordinate
        let upper = mu >= MU_SPLIT;
        let r = (if upper { 0.5 * (1.0 - mu) } else { mu }).max(0.0).sqrt();
        let x = if upper {
            r * ((N_MU_A - 1) as f64 / U_SPLIT)
        } else {
            (S_SPLIT - r) * ((N_MU_B - 1) as f64 / S_SPLIT)
        };
        let (j, wm) = skypol_vmath::lagrange4(x, if upper { N_MU_A } else { N_MU_B });
        let first_mu = if upper { 0 } else { N_MU_A - 1 };
        TmsStencil { j: first_mu + j, wm, n: first + n, wt, c2, s2 }
    }
}

/// The correction of one band (or the band-fused one) at one sun position: `[Delta I, P]` on
/// the `(mu, Theta)` grid (module docs).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct TmsTable {
    /// `[mu node][Theta node][Delta I, P]` flattened
    data: Vec<f64>,
}

impl TmsTable {
    fn zeros() -> Self {
        Self { data: vec![0.0; N_MU * N_TH * 2] }
    }

    /// `[Delta I, Delta Q, Delta U]` at a stencil.
    #[inline]
    pub fn eval(&self, st: &TmsStencil) -> [f64; 3] {
        let (mut di, mut p) = (0.0, 0.0);
        for (a, wa) in st.wm.iter().enumerate() {
            let row = ((st.j + a) * N_TH + st.n) * 2;
            let d = &self.data[row..row + 8];
            let (mut ri, mut rp) = (0.0, 0.0);
            for (b, wb) in st.wt.iter().enumerate() {
                ri += wb * d[2 * b];
                rp += wb * d[2 * b + 1];
            }
            di += wa * ri;
            p += wa * rp;
        }
        [di, p * st.c2, p * st.s2]
    }

    /// `sum_k w_k T_k` with separate weights for the intensity (`w_i`) and the polarized part
    /// (`w_p`): band fusion and sun-position interpolation.
    fn blend(parts: &[(f64, f64, &TmsTable)]) -> TmsTable {
        let mut out = Self::zeros();
        for &(wi, wp, t) in parts {
            for (o, d) in out.data.chunks_exact_mut(2).zip(t.data.chunks_exact(2)) {
                o[0] += wi * d[0];
                o[1] += wp * d[1];
            }
        }
        out
    }
}

/// One layer of a band: scaled optical depth and albedo, and its weights of the band's tail
/// functions (`coef[r]`, shared by alpha1 and beta1) and of the peak.
#[derive(Clone, Debug)]
struct TmsLayer {
    d: f64,
    omega: f64,
    coef: Vec<f64>,
    peak: f64,
}

/// The sun-independent part of the correction of one band: per layer the delta-M scaling and
/// mixture weights, per truncated component its tails on the scattering-angle grid. The default
/// is the empty correction (a band without truncated layers: zero tables).
#[derive(Clone, Debug, Default)]
pub(super) struct TmsBand {
    layers: Vec<TmsLayer>,
    /// per truncated component: `sum_{l >= 2N} alpha1_l d^l_00(Theta)` at the nodes
    tail_a1: Vec<Vec<f64>>,
    /// per truncated component: `sum_{l >= 2N} beta1_l d^l_02(Theta)` at the nodes
    tail_b1: Vec<Vec<f64>>,
    /// `sum_{l < 2N} (2l + 1) P_l(cos Theta)` at the nodes
    peak: Vec<f64>,
    /// `F0 / (4 pi)`
    norm: f64,
    /// the mixed phase matrices of the layers (for the tests against `tms_correction_down`)
    #[cfg(test)]
    pub phases: Vec<GreekCoefficients>,
}

impl TmsBand {
    /// The band of atmosphere `atm` solved with `streams` nodes per hemisphere (delta-M to
    /// `2 streams` terms) and solar flux `solar_flux`. A layer whose phase matrix has at most
    /// `2 streams` terms contributes nothing (as in `tms_correction_down`); None if no layer
    /// is truncated.
    pub fn new(atm: &MixedAtmosphere, streams: usize, solar_flux: f64) -> Option<Self> {
        let n_keep = 2 * streams;
        let truncated: Vec<usize> =
            (0..atm.components.len()).filter(|&i| atm.components[i].lmax() >= n_keep).collect();
        if truncated.is_empty() || atm.layers.iter().all(|l| atm.phases[l.phase].lmax() < n_keep) {
            return None;
        }
        let cos_t = grid_cos_theta();
        let (mut tail_a1, mut tail_b1) = (Vec::new(), Vec::new());
        for &i in &truncated {
            let c = &atm.components[i];
            let tail = |v: &[f64]| -> Vec<f64> {
                v.iter().enumerate().map(|(l, &x)| if l < n_keep { 0.0 } else { x }).collect()
            };
            let z = vec![0.0; c.alpha1.len()];
            let t = GreekCoefficients {
                alpha1: tail(&c.alpha1),
                alpha2: z.clone(),
                alpha3: z.clone(),
                alpha4: z.clone(),
                beta1: tail(&c.beta1),
                beta2: z,
            };
            let e: Vec<[f64; 6]> = cos_t.iter().map(|&x| t.eval(x)).collect();
            tail_a1.push(e.iter().map(|v| v[0]).collect());
            tail_b1.push(e.iter().map(|v| v[4]).collect());
        }
        // sum_{l < n_keep} (2l + 1) P_l(x) by the Legendre recurrence
        let peak = cos_t
            .iter()
            .map(|&x| {
                let (mut p0, mut p1, mut s) = (1.0, x, 1.0);
                for l in 1..n_keep {
                    s += (2 * l + 1) as f64 * p1;
                    let p2 = ((2 * l + 1) as f64 * x * p1 - l as f64 * p0) / (l + 1) as f64;
                    (p0, p1) = (p1, p2);
                }
                s
            })
            .collect();
        let layers = atm
            .layers
            .iter()
            .map(|l| {
                let phase = &atm.phases[l.phase];
                let f = if phase.lmax() < n_keep { 0.0 } else { phase.delta_m(n_keep).fraction };
                let (d, omega) = delta_m_scaling(l.optical_depth, l.single_scattering_albedo, f);
                let mixture = &atm.mixtures[l.phase];
                let total: f64 = mixture.iter().map(|m| m.0).sum();
                let active = phase.lmax() >= n_keep && total > 0.0;
                let coef = truncated
                    .iter()
                    .map(|&i| {
                        let w: f64 = mixture.iter().filter(|m| m.1 == i).map(|m| m.0).sum();
                        if active { w / (total * (1.0 - f)) } else { 0.0 }
                    })
                    .collect();
                TmsLayer { d, omega, coef, peak: if active { f / (1.0 - f) } else { 0.0 } }
            })
            .collect();
        Some(Self {
            layers,
            tail_a1,
            tail_b1,
            peak,
            norm: solar_flux / (4.0 * PI),
            #[cfg(test)]
            phases: atm.phases.clone(),
        })
    }

    /// The table at sun cosine `mu0` (zeros for a sun at or below the horizon).
    fn table(&self, mu0: f64) -> TmsTable {
        let mut out = TmsTable::zeros();
        if mu0 <= 1e-9 {
            return out;
        }
        if self.peak.is_empty() {
            return out;
        }
        let below = depths_below(&self.layers.iter().map(|l| l.d).collect::<Vec<_>>());
        let nr = self.tail_a1.len();
        for (j, &mu) in grid_mu().iter().enumerate() {
            // A_r(mu) = sum_k G_k(mu) c_kr, and the peak's
            let (mut a, mut a_peak, mut top) = (vec![0.0; nr], 0.0, 0.0);
            for (l, &b) in self.layers.iter().zip(&below) {
                if l.peak != 0.0 || l.coef.iter().any(|&c| c != 0.0) {
                    let g = path_factor(l.omega, l.d, top, b, mu0, mu);
                    for (ar, c) in a.iter_mut().zip(&l.coef) {
                        *ar += g * c;
                    }
                    a_peak += g * l.peak;
                }
                top += l.d;
            }
            for n in 0..N_TH {
                let mut di = a_peak * self.peak[n];
                let mut db = 0.0;
                for ((ar, t1), tb) in a.iter().zip(&self.tail_a1).zip(&self.tail_b1) {
                    di += ar * t1[n];
                    db += ar * tb[n];
                }
                let o = (j * N_TH + n) * 2;
                out.data[o] = self.norm * di;
                out.data[o + 1] = -self.norm * db;
            }
        }
        out
    }
}

/// Tables of all bands at one sun position.
pub(super) type TmsTables = Arc<Vec<TmsTable>>;

/// The band-fused tables for one pair of weight vectors (per sun node, and the fixed sun's).
#[derive(Debug)]
struct TmsFused {
    w_s0: Vec<f64>,
    w_pol: Vec<f64>,
    fixed: OnceLock<Arc<TmsTable>>,
    nodes: Vec<OnceLock<Arc<TmsTable>>>,
}

/// The correction of a sky: per band, the fixed sun's tables or those of the sun-zenith grid
/// (built on first use), and the band-fused ones for the last weights used.
#[derive(Debug)]
pub(super) struct TmsSky {
    bands: Vec<TmsBand>,
    fixed: Option<TmsTables>,
    grid: Vec<OnceLock<TmsTables>>,
    step_deg: f64,
    fused: Mutex<Option<Arc<TmsFused>>>,
}

impl TmsSky {
    /// The correction of `bands` for the fixed sun at `fixed_mu0` (Some) or the sun-zenith grid
    /// of `n_grid` nodes `step_deg` apart.
    pub fn new(bands: Vec<TmsBand>, fixed_mu0: Option<f64>, n_grid: usize, step_deg: f64) -> Self {
        let fixed = fixed_mu0.map(|mu0| Arc::new(bands.iter().map(|b| b.table(mu0)).collect()));
        Self {
            bands,
            fixed,
            grid: (0..n_grid).map(|_| OnceLock::new()).collect(),
            step_deg,
            fused: Mutex::new(None),
        }
    }

    /// The sun of the stencils and the per-band tables for the sun direction `sun` (above the
    /// horizon) with the radiance tables' sun-zenith stencil `(i, w)`.
    pub fn at(&self, sun: DVec3, (i, w): (usize, [f64; 4])) -> (TmsSun, TmsTables) {
        (TmsSun::of(sun), self.tables(i, &w))
    }

    /// As [`Self::at`] with the band-fused table for the weights.
    pub fn fused_at(
        &self,
        sun: DVec3,
        (i, w): (usize, [f64; 4]),
        w_s0: &[f64],
        w_pol: &[f64],
    ) -> (TmsSun, Arc<TmsTable>) {
        (TmsSun::of(sun), self.fused(i, &w, w_s0, w_pol))
    }

    fn node(&self, k: usize) -> TmsTables {
        let k = k.min(self.grid.len() - 1);
        self.grid[k]
            .get_or_init(|| {
                let mu0 = (k as f64 * self.step_deg).min(90.0).to_radians().cos();
                Arc::new(self.bands.iter().map(|b| b.table(mu0)).collect())
            })
            .clone()
    }

    /// Per-band tables: the fixed sun's, or the blend of grid nodes `i..i+4` with weights `w`
    /// (the radiance tables' stencil in the sun zenith angle).
    fn tables(&self, i: usize, w: &[f64; 4]) -> TmsTables {
        if let Some(t) = &self.fixed {
            return t.clone();
        }
        let nodes: Vec<TmsTables> = (0..4).map(|k| self.node(i + k)).collect();
        Arc::new(
            (0..self.bands.len())
                .map(|b| {
                    let parts: Vec<(f64, f64, &TmsTable)> =
                        (0..4).map(|k| (w[k], w[k], &nodes[k][b])).collect();
                    TmsTable::blend(&parts)
                })
                .collect(),
        )
    }

    /// The band-fused table (intensity with `w_s0`, polarization with `w_pol`), fixed sun or
    /// blended as [`Self::tables`].
    fn fused(&self, i: usize, w: &[f64; 4], w_s0: &[f64], w_pol: &[f64]) -> Arc<TmsTable> {
        let cache = {
            let mut guard = self.fused.lock().unwrap_or_else(|p| p.into_inner());
            match guard.as_ref() {
                Some(c) if c.w_s0 == w_s0 && c.w_pol == w_pol => c.clone(),
                _ => {
                    let c = Arc::new(TmsFused {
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
        let fuse = |t: &[TmsTable]| -> Arc<TmsTable> {
            let parts: Vec<(f64, f64, &TmsTable)> =
                t.iter().enumerate().map(|(b, tb)| (w_s0[b], w_pol[b], tb)).collect();
            Arc::new(TmsTable::blend(&parts))
        };
        if let Some(t) = &self.fixed {
            return cache.fixed.get_or_init(|| fuse(t)).clone();
        }
        let nodes: Vec<Arc<TmsTable>> = (0..4)
            .map(|k| {
                let j = (i + k).min(self.grid.len() - 1);
                cache.nodes[j].get_or_init(|| fuse(&self.node(j))).clone()
            })
            .collect();
        let parts: Vec<(f64, f64, &TmsTable)> = (0..4).map(|k| (w[k], w[k], nodes[k].as_ref())).collect();
        Arc::new(TmsTable::blend(&parts))
    }
}

#[cfg(test)]
#[path = "sky_rt_tms_tests.rs"]
mod tests;
