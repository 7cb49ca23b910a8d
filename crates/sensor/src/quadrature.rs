//! Field-of-view quadrature: the deterministic set of rays over which a photodiode's aperture
//! integrates the light field.
//!
//! ## The rule
//!
//! A photodiode whose boresight is `b` receives the irradiance
//! `E = integral over the cone of L(v) cos(theta) A(theta) dOmega`, theta the angle between the
//! ray `v` and `b`, `A` the aperture profile ([`Aperture`]). With `mu = cos theta` and the azimuth
//! `psi` about `b`, `dOmega = dmu dpsi`, so
//! `E = integral_{cos theta_fov}^{1} integral_0^{2 pi} L mu A(theta(mu)) dpsi dmu`.
//!
//! * In `mu`: Gauss-Legendre with `n_rings` nodes mapped onto `[cos theta_fov, 1]` (exact for
//!   polynomials of degree `2 n_rings - 1` in `mu`; the hard cone of a field smooth in direction
//!   converges exponentially).
//! * In `psi`: `n_azimuths` equally spaced nodes offset by half a step (the trapezoid rule on a
//!   periodic integrand, also spectrally accurate).
//! * From the requested ray count `Q`: `Q = 1` is the single boresight ray carrying the whole
//!   weight (the ideal pencil-beam limit); otherwise `n_rings = max(1, round(sqrt(Q / 4)))` and
//!   `n_azimuths = max(3, round(Q / n_rings))` (about four azimuths per ring, so the rays are
//!   spread roughly evenly over the disk). The actual count `n_rings * n_azimuths` is reported by
//!   [`ConeRule::len`]; Q = 64 gives 4 x 16 rays, Q = 256 gives 8 x 32.
//!
//! The Gauss-Legendre nodes are computed here by Newton's iteration on the Legendre polynomials
//! (three-term recurrence), tested against published nodes.

use glam::{DQuat, DVec3};
use std::f64::consts::PI;

/// Gauss-Legendre nodes and weights on `[-1, 1]` for `n >= 1` nodes, nodes in increasing order.
///
/// Newton's iteration on `P_n(x)` from the initial guess `cos(pi (k + 3/4) / (n + 1/2))`
/// (Abramowitz & Stegun 22.16.6 asymptotics), with `P_n` from Bonnet's recurrence
/// `(k + 1) P_{k+1} = (2k + 1) x P_k - k P_{k-1}` and `P_n' = n (x P_n - P_{n-1}) / (x^2 - 1)`;
/// weights `w = 2 / ((1 - x^2) P_n'(x)^2)` (A&S 25.4.29).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut nodes = vec![0.0; n];
    let mut weights = vec![0.0; n];
    for k in 0..n {
        let mut x = (PI * (k as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (p, p_prev) = legendre_pair(n, x);
            dp = n as f64 * (x * p - p_prev) / (x * x - 1.0);
            let dx = p / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let (p, p_prev) = legendre_pair(n, x);
        if p != 0.0 {
            dp = n as f64 * (x * p - p_prev) / (x * x - 1.0);
        }
        // Descending guesses; store ascending.
        nodes[n - 1 - k] = x;
        weights[n - 1 - k] = 2.0 / ((1.0 - x * x) * dp * dp);
    }
    (nodes, weights)
}

/// `(P_n(x), P_{n-1}(x))` by Bonnet's recurrence.
fn legendre_pair(n: usize, x: f64) -> (f64, f64) {
    let (mut p_prev, mut p) = (1.0, x);
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 1..n {
        let next = ((2 * k + 1) as f64 * x * p - k as f64 * p_prev) / (k + 1) as f64;
        p_prev = p;
        p = next;
    }
    (p, p_prev)
}

/// Angular transmission profile of the aperture in front of a photodiode (multiplies the cosine
/// of incidence).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Aperture {
    /// Transmission 1 inside the cone of half-angle theta_fov, 0 outside.
    HardCone,
    /// A cylindrical collimating tube (entrance and exit apertures of equal radius r, length l)
    /// whose cut-off half-angle is theta_fov (`tan theta_fov = 2 r / l`). The transmitted
    /// fraction is the overlap of the two apertures' circles shifted by `l tan theta`: with
    /// `u = tan theta / tan theta_fov`, `A = (2/pi) (acos u - u sqrt(1 - u^2))` (the area of the
    /// lens-shaped intersection of two equal circles a distance `2 r u` apart, over `pi r^2`).
    /// Full transmission on axis, smooth fall-off to 0 at the cut-off.
    Collimator,
}

impl Aperture {
    /// Transmission at incidence `theta_rad` for the cut-off half-angle `fov_rad`.
    pub fn transmission(self, theta_rad: f64, fov_rad: f64) -> f64 {
        if theta_rad > fov_rad {
            return 0.0;
        }
        match self {
            Self::HardCone => 1.0,
            Self::Collimator => {
                let u = (theta_rad.tan() / fov_rad.tan()).clamp(0.0, 1.0);
                (2.0 / PI) * (u.acos() - u * (1.0 - u * u).sqrt())
            }
        }
    }

    /// Name used in configuration files (`hard` or `collimator`).
    pub fn name(self) -> &'static str {
        match self {
            Self::HardCone => "hard",
            Self::Collimator => "collimator",
        }
    }
}

/// A quadrature over one photodiode's field of view: ray directions (in the frame of the
/// boresight's owner, normally the body frame) and weights in steradians that already include
/// `cos(theta) A(theta)`, so that `E = sum_r w_r L(v_r)`.
#[derive(Clone, Debug, PartialEq)]
pub struct ConeRule {
    /// Unit ray (view) directions.
    pub dirs: Vec<DVec3>,
    /// Weights, sr (projected solid angle times aperture transmission).
    pub weights_sr: Vec<f64>,
}

impl ConeRule {
    /// The rule with about `q` rays (module docs) around the unit `boresight`, half-angle
    /// `fov_rad` in `(0, pi/2)`, aperture `aperture`. `q >= 1`.
    pub fn new(boresight: DVec3, fov_rad: f64, aperture: Aperture, q: usize) -> Self {
        let rot = DQuat::from_rotation_arc(DVec3::Z, boresight.normalize());
        let mu0 = fov_rad.cos();
        if q <= 1 {
            return Self { dirs: vec![rot * DVec3::Z], weights_sr: vec![etendue_sr(fov_rad, aperture)] };
        }
        let n_rings = ((q as f64 / 4.0).sqrt().round() as usize).max(1);
        let n_az = ((q as f64 / n_rings as f64).round() as usize).max(3);
        let (x, w) = gauss_legendre(n_rings);
        let mut dirs = Vec::with_capacity(n_rings * n_az);
        let mut weights_sr = Vec::with_capacity(n_rings * n_az);
        let dpsi = 2.0 * PI / n_az as f64;
        for (xk, wk) in x.iter().zip(&w) {
            // Map [-1, 1] -> [mu0, 1].
            let mu = 0.5 * (1.0 - mu0) * xk + 0.5 * (1.0 + mu0);
            let w_mu = 0.5 * (1.0 - mu0) * wk;
            let theta = mu.clamp(-1.0, 1.0).acos();
            let st = (1.0 - mu * mu).max(0.0).sqrt();
            let wr = w_mu * dpsi * mu * aperture.transmission(theta, fov_rad);
            for m in 0..n_az {
                let psi = (m as f64 + 0.5) * dpsi;
                let (sp, cp) = psi.sin_cos();
                dirs.push(rot * DVec3::new(st * cp, st * sp, mu));
                weights_sr.push(wr);
            }
        }
        Self { dirs, weights_sr }
    }

    /// Number of rays.
    pub fn len(&self) -> usize {
        self.dirs.len()
    }

    /// Never true: a rule has at least one ray.
    pub fn is_empty(&self) -> bool {
        self.dirs.is_empty()
    }

    /// Sum of the weights (sr): the aperture's projected solid angle as integrated by the rule.
    pub fn total_weight_sr(&self) -> f64 {
        self.weights_sr.iter().sum()
    }
}

/// The exact projected solid angle of the aperture, `integral cos(theta) A(theta) dOmega` (sr):
/// `pi sin^2 theta_fov` for the hard cone; for the collimator a 400-node Gauss-Legendre rule in
/// `mu` (its integrand has only an integrable square-root edge, so this is accurate to ~1e-7
/// relative, ample for a normalisation).
pub fn etendue_sr(fov_rad: f64, aperture: Aperture) -> f64 {
    match aperture {
        Aperture::HardCone => PI * fov_rad.sin().powi(2),
        Aperture::Collimator => {
            let mu0 = fov_rad.cos();
            let (x, w) = gauss_legendre(400);
            let mut s = 0.0;
            for (xk, wk) in x.iter().zip(&w) {
                let mu = 0.5 * (1.0 - mu0) * xk + 0.5 * (1.0 + mu0);
                s += 0.5 * (1.0 - mu0) * wk * mu * aperture.transmission(mu.acos(), fov_rad);
            }
            2.0 * PI * s
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Published nodes and weights (Abramowitz & Stegun, Table 25.4).
    #[test]
    fn gauss_legendre_matches_published_nodes() {
        let (x, w) = gauss_legendre(2);
        assert!((x[1] - 1.0 / 3f64.sqrt()).abs() < 1e-15 && (x[0] + x[1]).abs() < 1e-15);
        assert!((w[0] - 1.0).abs() < 1e-14 && (w[1] - 1.0).abs() < 1e-14);
        let (x, w) = gauss_legendre(3);
        assert!(x[1].abs() < 1e-15 && (x[2] - 0.6f64.sqrt()).abs() < 1e-15);
        assert!((w[1] - 8.0 / 9.0).abs() < 1e-14 && (w[2] - 5.0 / 9.0).abs() < 1e-14);
        let (x, w) = gauss_legendre(5);
        let xs = [0.0, 0.538_469_310_105_683_1, 0.906_179_845_938_664];
        let ws = [0.568_888_888_888_888_9, 0.478_628_670_499_366_5, 0.236_926_885_056_189_1];
        for k in 0..3 {
            assert!((x[2 + k] - xs[k]).abs() < 1e-15, "node {k}");
            assert!((x[2 - k] + xs[k]).abs() < 1e-15, "node -{k}");
            assert!((w[2 + k] - ws[k]).abs() < 1e-14, "weight {k}");
        }
        // Exactness: integral of x^(2n-2) over [-1,1] = 2/(2n-1) for n = 20.
        let (x, w) = gauss_legendre(20);
        let s: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(38)).sum();
        assert!((s - 2.0 / 39.0).abs() < 1e-14);
        assert!((w.iter().sum::<f64>() - 2.0).abs() < 1e-13);
    }

    #[test]
    fn collimator_profile_limits() {
        let f = 10f64.to_radians();
        assert_eq!(Aperture::Collimator.transmission(0.0, f), 1.0);
        assert!(Aperture::Collimator.transmission(f * 0.999, f) < 1e-3);
        assert_eq!(Aperture::Collimator.transmission(f * 1.01, f), 0.0);
        // u = 1/2: (2/pi)(pi/3 - sqrt(3)/4).
        let theta = (0.5 * f.tan()).atan();
        let expect = (2.0 / PI) * (PI / 3.0 - 3f64.sqrt() / 4.0);
        assert!((Aperture::Collimator.transmission(theta, f) - expect).abs() < 1e-14);
    }

    /// A linear-in-direction field L = 1 + a.v has the closed form over a hard cone about b:
    /// E = pi sin^2 f + (a.b) 2 pi (1 - cos^3 f)/3 (the perpendicular part cancels by symmetry).
    /// In `mu` the integrand is `mu (1 + c mu)`, degree 2, so the rule is exact from two
    /// Gauss-Legendre rings on (Q >= 16; Q = 4 has a single ring, exact only to degree 1, and is
    /// checked to be *not* exact, as the rule's degree predicts).
    #[test]
    fn linear_field_is_integrated_exactly() {
        let b = DVec3::new(0.2, -0.1, 1.0).normalize();
        let a = DVec3::new(0.3, 0.5, -0.4);
        let f = 12f64.to_radians();
        let expect = PI * f.sin().powi(2) + a.dot(b) * 2.0 * PI * (1.0 - f.cos().powi(3)) / 3.0;
        let integrate = |q: usize| {
            let r = ConeRule::new(b, f, Aperture::HardCone, q);
            r.dirs.iter().zip(&r.weights_sr).map(|(v, w)| w * (1.0 + a.dot(*v))).sum::<f64>()
        };
        for q in [16, 64, 256] {
            let e = integrate(q);
            assert!((e - expect).abs() < 1e-14, "q = {q}: {e} vs {expect}");
        }
        assert!((integrate(4) - expect).abs() > 1e-7, "one ring cannot integrate degree 2 in mu");
    }

    /// Convergence with Q for a field that no finite rule integrates exactly:
    /// L = exp(k v.e) with e tilted from the boresight. Reference: an independent brute-force
    /// midpoint rule in (theta, psi) with 2000 x 2000 cells, written out here. Errors fall
    /// steadily with Q for both the hard cone and the collimator.
    #[test]
    fn tilted_exponential_field_converges_with_q() {
        let f = 15f64.to_radians();
        let e = DVec3::new(0.5, 0.0, 1.0).normalize();
        let k = 8.0;
        let field = |v: DVec3| (k * v.dot(e)).exp();
        for ap in [Aperture::HardCone, Aperture::Collimator] {
            let (nt, np) = (2000, 2000);
            let mut reference = 0.0;
            for i in 0..nt {
                let th = (i as f64 + 0.5) * f / nt as f64;
                for j in 0..np {
                    let ps = (j as f64 + 0.5) * 2.0 * PI / np as f64;
                    let v = DVec3::new(th.sin() * ps.cos(), th.sin() * ps.sin(), th.cos());
                    reference += field(v) * th.cos() * ap.transmission(th, f) * th.sin();
                }
            }
            reference *= (f / nt as f64) * (2.0 * PI / np as f64);
            let mut last = f64::INFINITY;
            for q in [4, 16, 64, 256, 1024] {
                let r = ConeRule::new(DVec3::Z, f, ap, q);
                let est: f64 = r.dirs.iter().zip(&r.weights_sr).map(|(v, w)| w * field(*v)).sum();
                let err = ((est - reference) / reference).abs();
                // Below ~1e-7 the reference's own O(h^2) error dominates.
                assert!(err < last || err < 1e-7, "{ap:?}: q = {q} error {err} did not fall below {last}");
                last = err;
            }
            let tol = if ap == Aperture::HardCone { 1e-6 } else { 1e-3 };
            assert!(last < tol, "{ap:?}: final relative error {last}");
        }
    }

    #[test]
    fn weights_sum_to_the_etendue() {
        let f = 5f64.to_radians();
        for q in [1, 16, 256] {
            let r = ConeRule::new(DVec3::Z, f, Aperture::HardCone, q);
            let exact = PI * f.sin().powi(2);
            assert!((r.total_weight_sr() - exact).abs() < 1e-12 * exact);
        }
        assert_eq!(ConeRule::new(DVec3::Z, f, Aperture::HardCone, 64).len(), 64);
        assert_eq!(ConeRule::new(DVec3::Z, f, Aperture::HardCone, 256).len(), 256);
        assert_eq!(ConeRule::new(DVec3::Z, f, Aperture::HardCone, 1).dirs[0], DVec3::Z);
    }
}
