//! A molecular atmosphere in layers of equal optical depth over a standard-atmosphere profile.
//!
//! Pressure profile: U.S. Standard Atmosphere 1976 (NOAA/NASA/USAF 1976, Table 4 and eqs. 33a,
//! 33b): seven layers of constant lapse rate above 0, 11, 20, 32, 47, 51, 71 km with
//! L = -6.5, 0, +1.0, +2.8, 0, -2.8, -2.0 K/km, T0 = 288.15 K, p0 = 101325 Pa,
//! `p = p_b (T_b / (T_b + L (z - z_b)))^(g0 M / (R L))` (or `p_b exp(-g0 M (z - z_b) / (R T_b))`
//! for L = 0), with g0 M / R = 0.034163 K/m; heights are taken as geometric (the geopotential
//! difference, 0.3 % at 20 km, is irrelevant for the beam path). Above 84.852 km the last layer is
//! continued; the atmosphere is cut at 100 km (3e-7 of the column is dropped).
//!
//! Rayleigh optical depth is proportional to the air column, i.e. to pressure: a layer between
//! pressures p_top and p_bot above a ground at pressure p_g holds `tau (p_bot - p_top) / p_g`.
//! Layers of equal optical depth (equal pressure steps) have identical reflection and
//! transmission, so the solver doubles them once ([`crate::RtSolver`] groups identical layers).
//! Within a layer the extinction is taken exponential in height with the scale height that
//! matches the pressures at its two boundaries (for the spherical beam path).

use crate::aerosol::ParticleOptics;
use crate::phase::GreekCoefficients;
use crate::solver::Layer;

/// Top of the model atmosphere (m).
pub const TOP_OF_ATMOSPHERE_M: f64 = 100e3;

const G0_M_OVER_R: f64 = 9.80665 * 0.028_964_4 / 8.314_459_8;
const BASES_M: [f64; 8] = [0.0, 11e3, 20e3, 32e3, 47e3, 51e3, 71e3, 84.852e3];
const LAPSE_K_PER_M: [f64; 7] = [-6.5e-3, 0.0, 1.0e-3, 2.8e-3, 0.0, -2.8e-3, -2.0e-3];

/// U.S. Standard Atmosphere 1976 pressure (Pa) at height `z_m` (0..=100 km; clamped below 0).
pub fn us1976_pressure_pa(z_m: f64) -> f64 {
    let z = z_m.max(0.0);
    let (mut p, mut t) = (101_325.0, 288.15);
    for i in 0..7 {
        let top = if i == 6 { f64::INFINITY } else { BASES_M[i + 1] };
        let dz = z.min(top) - BASES_M[i];
        let l = LAPSE_K_PER_M[i];
        let (p_end, t_end) = if l == 0.0 {
            (p * (-G0_M_OVER_R * dz / t).exp(), t)
        } else {
            let t1 = t + l * dz;
            (p * (t / t1).powf(G0_M_OVER_R / l), t1)
        };
        if z <= top {
            return p_end;
        }
        p = p_end;
        t = t_end;
    }
    p
}

/// Height (m) where the US-1976 pressure equals `p_pa` (bisection, to 1 mm).
fn height_of_pressure(p_pa: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, TOP_OF_ATMOSPHERE_M);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if us1976_pressure_pa(mid) > p_pa {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// `n_layers` layers (top first) of equal optical depth `tau_total / n_layers` between the ground
/// at `ground_altitude_m` and 100 km, with phase index `phase` and single-scattering albedo
/// `omega`, on the US-1976 profile (module docs).
pub fn molecular_layers(
    tau_total: f64,
    n_layers: usize,
    ground_altitude_m: f64,
    phase: usize,
    omega: f64,
) -> Vec<Layer> {
    let n = n_layers.max(1);
    let zg = ground_altitude_m.clamp(0.0, TOP_OF_ATMOSPHERE_M - 1e3);
    let pg = us1976_pressure_pa(zg);
    let ptop = us1976_pressure_pa(TOP_OF_ATMOSPHERE_M);
    // boundaries from the ground up: equal pressure steps between pg and ptop
    let z: Vec<f64> = (0..=n)
        .map(|k| {
            if k == 0 {
                zg
            } else if k == n {
                TOP_OF_ATMOSPHERE_M
            } else {
                height_of_pressure(pg - (pg - ptop) * k as f64 / n as f64)
            }
        })
        .collect();
    (0..n)
        .rev()
        .map(|k| {
            let (zb, zt) = (z[k], z[k + 1]);
            let (pb, pt) = (us1976_pressure_pa(zb), us1976_pressure_pa(zt));
            Layer {
                optical_depth: tau_total / n as f64,
                single_scattering_albedo: omega,
                phase,
                z_top_m: zt,
                z_bottom_m: zb,
                scale_height_m: Some((zt - zb) / (pb / pt).ln()),
            }
        })
        .collect()
}

/// How a particle population is spread in height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Profile {
    /// extinction ~ exp(-(z - z_ground) / H) from the ground to the top of the atmosphere
    Exponential {
        /// scale height H (m)
        scale_height_m: f64,
    },
    /// uniform between two heights (m above sea level), e.g. a cloud deck
    Uniform {
        /// lower bound (m)
        base_m: f64,
        /// upper bound (m)
        top_m: f64,
    },
}

/// A particle population of an atmosphere: its optics at the band, its optical depth and its
/// vertical profile.
#[derive(Debug, Clone, Copy)]
pub struct Particles<'a> {
    /// optics at the band's wavelength
    pub optics: &'a ParticleOptics,
    /// optical depth of the whole population in the band
    pub optical_depth: f64,
    /// vertical profile
    pub profile: Profile,
}

/// Layers (top first) whose `phase` indexes `phases`, one phase matrix per layer.
#[derive(Debug, Clone, PartialEq)]
pub struct MixedAtmosphere {
    /// the layers, top first; layer k has phase index k
    pub layers: Vec<Layer>,
    /// the mixed phase matrix of each layer
    pub phases: Vec<GreekCoefficients>,
    /// the pure components: 0 the molecules, then one per particle population (in input order)
    pub components: Vec<GreekCoefficients>,
    /// per phase, its scattering weights `(weight, component index)`: `phases[k]` is
    /// [`GreekCoefficients::mix`] of them (for [`crate::RtSolver::new_mixed`], which builds the
    /// phase kernels once per component)
    pub mixtures: Vec<Vec<(f64, usize)>>,
}

/// Heights above the ground, in scale heights, where [`mixed_layers`] splits every exponential
/// particle population besides its layers of equal optical depth. A layer is homogeneous, so a
/// grazing view, which sees the air next to the ground, takes the mixture of molecules and
/// particles averaged over the lowest layer (an error of first order in its height); the lowest
/// layer of equal optical depth is `H ln(n / (n - 1))` high, 0.13 H at 8 layers (1.1 km for
/// continental aerosol), and these splits make it 0.02 H (160 m for continental aerosol, 20 m
/// for maritime) for up to 50 layers. docs/PHYSICS.md sec. 6.8 gives the error that remains.
pub const NEAR_GROUND_SPLITS: [f64; 2] = [0.02, 0.05];

/// Molecules (optical depth `tau_rayleigh`, phase matrix `rayleigh`, conservative) on the
/// US-1976 profile in `n_layers` equal-pressure layers, as [`molecular_layers`], with particle
/// populations mixed in. Layer boundaries: the molecular ones; the bounds of every uniform
/// population; for every exponential one (scale height `H`) the `n_layers - 1` heights that
/// split its column into `n_layers` parts of equal optical depth (`-H ln(1 - c k / n)` above the
/// ground with `c = 1 - exp(-(z_top - z_ground) / H)` its column's share below the top of the
/// atmosphere; `H ln(n / (n - k))` for `H` well below 100 km; so the mixing ratio is resolved
/// where the particles are) and the near-ground splits [`NEAR_GROUND_SPLITS`] `H`. Layer k's
/// mixture is its average, so the layering is the particle sky's vertical discretization; its
/// error: docs/PHYSICS.md sec. 6.8. Per layer the optical depths add; the single-scattering
/// albedo is `(tau_R + sum omega_p tau_p) / (tau_R + sum tau_p)` and the phase
/// matrix the scattering-weighted mixture ([`GreekCoefficients::mix`]). The spherical-beam scale
/// height of a layer is that of its largest extinction: molecular (from the pressures),
/// exponential particles (their H), uniform particles (None: constant extinction).
pub fn mixed_layers(
    tau_rayleigh: f64,
    rayleigh: &GreekCoefficients,
    n_layers: usize,
    ground_altitude_m: f64,
    particles: &[Particles<'_>],
) -> MixedAtmosphere {
    let molecular = molecular_layers(tau_rayleigh, n_layers, ground_altitude_m, 0, 1.0);
    let zg = molecular.last().map_or(0.0, |l| l.z_bottom_m);
    let mut z: Vec<f64> = molecular.iter().map(|l| l.z_bottom_m).collect();
    z.push(TOP_OF_ATMOSPHERE_M);
    for p in particles {
        match p.profile {
            Profile::Exponential { scale_height_m: h } => {
                // n_layers - 1 bounds of equal optical depth of the population (the fraction
                // k / n of its column lies below the k-th), then the near-ground splits
                let column = -(-(TOP_OF_ATMOSPHERE_M - zg) / h).exp_m1();
                let n = n_layers as f64;
                z.extend((1..n_layers).map(|k| zg - h * (-(k as f64) * column / n).ln_1p()));
                z.extend(NEAR_GROUND_SPLITS.iter().map(|f| zg + f * h));
            }
            Profile::Uniform { base_m, top_m } => z.extend([base_m, top_m]),
        }
    }
    let mut z: Vec<f64> = z.into_iter().map(|v| v.clamp(zg, TOP_OF_ATMOSPHERE_M)).collect();
    z.sort_by(f64::total_cmp);
    z.dedup_by(|a, b| (*a - *b).abs() < 1.0);
    let column = us1976_pressure_pa(zg) - us1976_pressure_pa(TOP_OF_ATMOSPHERE_M);
    let mut layers = Vec::with_capacity(z.len());
    let mut phases = Vec::with_capacity(z.len());
    let mut mixtures = Vec::with_capacity(z.len());
    for k in (0..z.len() - 1).rev() {
        let (zb, zt) = (z[k], z[k + 1]);
        let (pb, pt) = (us1976_pressure_pa(zb), us1976_pressure_pa(zt));
        let tau_r = tau_rayleigh * (pb - pt) / column;
        let mut tau = tau_r;
        let mut sca = tau_r;
        let mut parts: Vec<(f64, &GreekCoefficients)> = vec![(tau_r, rayleigh)];
        let mut mixture: Vec<(f64, usize)> = vec![(tau_r, 0)];
        let h_mol = (zt - zb) / (pb / pt).ln();
        let (mut largest, mut height) = (tau_r, Some(h_mol));
        for (ip, p) in particles.iter().enumerate() {
            let t = p.optical_depth
                * match p.profile {
                    Profile::Exponential { scale_height_m: h } => {
                        let total = 1.0 - (-(TOP_OF_ATMOSPHERE_M - zg) / h).exp();
                        ((-(zb - zg) / h).exp() - (-(zt - zg) / h).exp()) / total
                    }
                    Profile::Uniform { base_m, top_m } => {
                        let overlap = (zt.min(top_m) - zb.max(base_m)).max(0.0);
                        if top_m > base_m { overlap / (top_m - base_m) } else { 0.0 }
                    }
                };
            if t <= 0.0 {
                continue;
            }
            let omega = p.optics.single_scattering_albedo;
            tau += t;
            sca += omega * t;
            parts.push((omega * t, &p.optics.phase));
            mixture.push((omega * t, ip + 1));
            if t > largest {
                largest = t;
                height = match p.profile {
                    Profile::Exponential { scale_height_m } => Some(scale_height_m),
                    Profile::Uniform { .. } => None,
                };
            }
        }
        let phase = match GreekCoefficients::mix(&parts) {
            Ok(p) => p,
            Err(_) => {
                mixture = vec![(1.0, 0)];
                rayleigh.clone()
            }
        };
        layers.push(Layer {
            optical_depth: tau,
            single_scattering_albedo: if tau > 0.0 { (sca / tau).clamp(0.0, 1.0) } else { 1.0 },
            phase: phases.len(),
            z_top_m: zt,
            z_bottom_m: zb,
            scale_height_m: height,
        });
        phases.push(phase);
        mixtures.push(mixture);
    }
    let components =
        std::iter::once(rayleigh.clone()).chain(particles.iter().map(|p| p.optics.phase.clone())).collect();
    MixedAtmosphere { layers, phases, components, mixtures }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An isotropic scatterer of single-scattering albedo `omega` at 550 nm.
    fn isotropic(omega: f64) -> ParticleOptics {
        ParticleOptics {
            wavelength_nm: 550.0,
            extinction: 1.0,
            single_scattering_albedo: omega,
            phase: GreekCoefficients::isotropic(),
        }
    }

    #[test]
    fn mixed_layers_conserve_the_optical_depths() {
        let ray = GreekCoefficients::rayleigh(0.0).unwrap();
        let iso = isotropic(0.8);
        let cloud = ParticleOptics { single_scattering_albedo: 1.0, ..iso.clone() };
        let parts = [
            Particles {
                optics: &iso,
                optical_depth: 0.3,
                profile: Profile::Exponential { scale_height_m: 1500.0 },
            },
            Particles {
                optics: &cloud,
                optical_depth: 10.0,
                profile: Profile::Uniform { base_m: 1200.0, top_m: 2200.0 },
            },
        ];
        let a = mixed_layers(0.1, &ray, 8, 200.0, &parts);
        let tau: f64 = a.layers.iter().map(|l| l.optical_depth).sum();
        assert!((tau - 10.4).abs() < 1e-12, "{tau}");
        // scattering: 0.1 + 0.8 * 0.3 + 10 (the exponential reaches 100 km: e^-66 is dropped)
        let sca: f64 = a.layers.iter().map(|l| l.optical_depth * l.single_scattering_albedo).sum();
        assert!((sca - 10.34).abs() < 1e-12, "{sca}");
        for w in a.layers.windows(2) {
            assert!((w[0].z_bottom_m - w[1].z_top_m).abs() < 1e-9);
        }
        // the cloud fills exactly its layers: constant extinction there, none outside
        for l in &a.layers {
            let inside = l.z_bottom_m >= 1200.0 - 1e-9 && l.z_top_m <= 2200.0 + 1e-9;
            assert_eq!(l.scale_height_m.is_none(), inside, "{l:?}");
            a.phases[l.phase].validate().unwrap();
        }
    }

    /// An exponential population is split into `n` layers of its own equal optical depth (the
    /// fraction k / n of its column below the k-th bound) and at the near-ground splits, on top
    /// of the molecular layers.
    #[test]
    fn an_exponential_population_gets_layers_of_equal_optical_depth() {
        let ray = GreekCoefficients::rayleigh(0.0).unwrap();
        let iso = isotropic(0.9);
        let (zg, n) = (300.0, 8);
        // 1 km: the column is all below the top; 20 km (the largest scale height the scenario
        // allows): 1 - e^-4.985 of it, so the bounds are not H ln(n / (n - k))
        for h in [1000.0, 20000.0] {
            let parts = [Particles {
                optics: &iso,
                optical_depth: 0.5,
                profile: Profile::Exponential { scale_height_m: h },
            }];
            // without molecules the layers' optical depths are the particles'
            let a = mixed_layers(0.0, &ray, n, zg, &parts);
            let mut below = 0.0;
            let mut cumulative = vec![(zg, 0.0)];
            for l in a.layers.iter().rev() {
                below += l.optical_depth;
                cumulative.push((l.z_top_m, below));
            }
            assert!((below - 0.5).abs() < 1e-12);
            for k in 1..n {
                let want = 0.5 * k as f64 / n as f64;
                assert!(
                    cumulative.iter().any(|&(_, t)| (t - want).abs() < 1e-12),
                    "H {h}: no bound with {want} below it: {cumulative:?}"
                );
            }
            for f in NEAR_GROUND_SPLITS {
                assert!(cumulative.iter().any(|&(z, _)| (z - zg - f * h).abs() < 1e-9), "H {h}: {f} H");
            }
            // with the molecules: their n equal-pressure bounds too, and no other bounds (the
            // n + 1 molecular, n - 1 particle and 2 near-ground bounds, less coincident ones)
            let b = mixed_layers(0.1, &ray, n, zg, &parts);
            for l in molecular_layers(0.1, n, zg, 0, 1.0) {
                assert!(
                    b.layers.iter().any(|x| (x.z_bottom_m - l.z_bottom_m).abs() < 1.0),
                    "{}",
                    l.z_bottom_m
                );
            }
            assert!(b.layers.len() <= 2 * n + 1, "H {h}: {}", b.layers.len());
        }
    }

    #[test]
    fn us1976_table_values() {
        // U.S. Standard Atmosphere 1976, Table I (geopotential heights): 11 km 22632 Pa,
        // 20 km 5474.9 Pa, 32 km 868.02 Pa, 47 km 110.91 Pa, 51 km 66.939 Pa, 71 km 3.9564 Pa
        for (z, p) in
            [(11e3, 22632.0), (20e3, 5474.9), (32e3, 868.02), (47e3, 110.91), (51e3, 66.939), (71e3, 3.9564)]
        {
            let got = us1976_pressure_pa(z);
            assert!((got / p - 1.0).abs() < 2e-4, "{z}: {got} vs {p}");
        }
        assert_eq!(us1976_pressure_pa(0.0), 101_325.0);
    }

    #[test]
    fn layers_are_contiguous_and_equal() {
        let l = molecular_layers(0.1, 8, 500.0, 0, 1.0);
        assert_eq!(l.len(), 8);
        assert!((l[7].z_bottom_m - 500.0).abs() < 1e-9 && l[0].z_top_m == TOP_OF_ATMOSPHERE_M);
        for w in l.windows(2) {
            assert!((w[0].z_bottom_m - w[1].z_top_m).abs() < 1e-9);
            assert!(w[0].z_top_m > w[0].z_bottom_m);
        }
        let t: f64 = l.iter().map(|x| x.optical_depth).sum();
        assert!((t - 0.1).abs() < 1e-15);
        // the lowest of 8 equal-pressure layers reaches about 1 km above ground (p/p0 = 7/8 at
        // 1.1 km in the standard atmosphere)
        assert!(l[7].z_top_m - 500.0 > 900.0 && l[7].z_top_m - 500.0 < 1300.0, "{}", l[7].z_top_m);
    }
}
