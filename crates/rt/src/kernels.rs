//! Phase and beam kernels of the solver: the reduced Fourier kernels `Z_m(mu, mu')` of a phase
//! matrix on the solver's nodes by the addition theorem of the generalized spherical functions,
//! and their linear combinations.
//!
//! # The addition theorem in this crate's frame
//!
//! For a phase matrix with Greek coefficients `alpha1..4, beta1, beta2` (order L), the Fourier
//! components defined in [`crate::fourier`] are (de Haan, Bosma & Hovenier 1987, A&A 183:371,
//! eqs. 66-72; Hovenier, van der Mee & Domke 2004 eqs. 5.63-5.71; Siewert 2000, JQSRT 64:227,
//! eqs. 6-10)
//!
//! ```text
//! Z_m(mu, mu') = 2 pi sum_{l=m}^{L} A^m_l(mu) S_l A^m_l(mu')
//! A^m_l = [[d_{m0}, 0, 0, 0], [0, a+, a-, 0], [0, a-, a+, 0], [0, 0, 0, d_{m0}]]
//! a+ = (d^l_{m2} + d^l_{m,-2}) / 2,  a- = (d^l_{m,-2} - d^l_{m2}) / 2,
//! d = d^l_{mn}(mu) the real Wigner functions (crate::gsf)
//! S_l = [[alpha1, beta1, 0, 0], [beta1, alpha2, 0, 0], [0, 0, alpha3, beta2], [0, 0, -beta2, alpha4]]
//! ```
//!
//! de Haan et al.'s `P^l_{m,n} = i^{-(m-n)} d^l_{mn}` carry a common factor `i^{-m}` in every
//! element of `A`, whose square `(-1)^m` cancels their prefactor `(-1)^m`; `2 pi` is this
//! crate's normalisation of `Z_m` (the azimuth integral over `[0, 2 pi]` of `Z cos mD`, where de
//! Haan et al. expand `Z = sum (2 - delta_m0) Z^m cos mD`). The sign of `a-` is the opposite of
//! de Haan et al.'s `P^l_{m,-} = (P^l_{m,2} - P^l_{m,-2}) / 2`: this crate's U is odd as
//! `+sin m phi` with the kernel sign of [`crate::fourier`] and `e_phi = k x e_t`, which flips the
//! {I, Q} x {U, V} blocks (`Z -> K Z K`, `K = diag(1, 1, -1, -1)`, the same as `a- -> -a-`).
//! The tests (`kernels_tests`) check every element against the azimuth quadrature of the
//! rotated phase matrix, which has no hidden convention.
//!
//! The 2 x 2 block `[[a+, a-], [a-, a+]]` is diagonal in the basis (I, Q + U, Q - U, V):
//! with `H = [[1,0,0,0], [0,1,1,0], [0,1,-1,0], [0,0,0,1]]`, `A = H D H^-1 = H^-1 D H`,
//! `D = diag(d_{m0}, a+ + a-, a+ - a-, d_{m0}) = diag(d_{m0}, d_{m,-2}, d_{m2}, d_{m0})`, so
//!
//! ```text
//! Z_m = 2 pi H [ sum_l D(mu) S~_l D(mu') ] H,   S~_l = H^-1 S_l H^-1
//! ```
//!
//! and every element of the bracket is one product `d_s(mu) S~_l[s][t] d_t(mu')` summed over l:
//! one matrix product (nodes x orders times orders x nodes) per pair (s, t), with the functions
//! of [`NodeFunctions`] computed once per node set. Columns at `-mu'` follow from
//! `d^l_{mn}(-x) = (-1)^{l+m} d^l_{m,-n}(x)` (Mishchenko et al. 2002 eq. B.7).

use super::Polarization;
use crate::gsf::wigner_d;
use crate::gsf_nodes::NodeFunctions;
use crate::layer::{BeamKernels, Nodes, TermKernels};
use crate::matrix::{Mat, gemm_acc};
use crate::phase::GreekCoefficients;
use std::f64::consts::PI;

/// The function of each component of the basis (I, Q + U, Q - U, V): index into
/// [`crate::gsf_nodes::KINDS`] (`d_{m0}`, `d_{m,-2}`, `d_{m2}`, `d_{m0}`; module docs).
const KIND_OF: [usize; 4] = [0, 2, 1, 0];
/// The component whose function at `-x` is this one's at `x` (up to `(-1)^{l+m}`).
const MIRROR: [usize; 4] = [0, 2, 1, 3];
/// `H`: Stokes (I, Q, U, V) from the basis (I, Q + U, Q - U, V) (module docs).
const H: [[f64; 4]; 4] =
    [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 1.0, 0.0], [0.0, 1.0, -1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];

/// `S~_l = H^-1 S_l H^-1` (module docs), row-major over the basis (I, Q + U, Q - U, V).
fn greek_tilde(p: &GreekCoefficients, l: usize) -> [[f64; 4]; 4] {
    let (a1, a2, a3, a4) = (p.alpha1[l], p.alpha2[l], p.alpha3[l], p.alpha4[l]);
    let (b1, b2) = (0.5 * p.beta1[l], 0.5 * p.beta2[l]);
    let (sp, sm) = (0.25 * (a2 + a3), 0.25 * (a2 - a3));
    [[a1, b1, b1, 0.0], [b1, sp, sm, b2], [b1, sm, sp, -b2], [0.0, -b2, b2, a4]]
}

/// Components of the basis (I, Q + U, Q - U, V) that the first `ns` Stokes components need.
fn basis_components(ns: usize) -> usize {
    match ns {
        1 => 1,
        2 | 3 => 3,
        _ => 4,
    }
}

/// The node functions of a solver: quadrature then user cosines (all >= 0), `l <= lmax`,
/// `m <= m_max`.
pub(super) fn node_functions(nodes: &Nodes, lmax: usize, m_max: usize) -> NodeFunctions {
    let x: Vec<f64> = nodes.mu_q.iter().chain(&nodes.mu_u).copied().collect();
    NodeFunctions::new(&x, lmax, m_max)
}

/// Zero kernels of the shape of [`phase_kernels`] for a term with `ns` Stokes components.
pub(super) fn zero_term(nodes: &Nodes, ns: usize) -> TermKernels {
    let nq = nodes.mu_q.len();
    let nu = nodes.mu_u.len();
    TermKernels {
        ns,
        pp_q: Mat::zeros(nq * ns, nq * ns),
        pm_q: Mat::zeros(nq * ns, nq * ns),
        pp_u: Mat::zeros(nu * ns, nq * ns),
        pm_u: Mat::zeros(nu * ns, nq * ns),
    }
}

/// Zero kernels of the shape of [`phase_kernels`].
#[cfg(test)]
pub(super) fn zero_kernels(nodes: &Nodes, m_max: usize, pol: Polarization) -> Vec<TermKernels> {
    (0..=m_max).map(|m| zero_term(nodes, pol.components(m))).collect()
}

/// `sum += s * k` for one Fourier term.
pub(super) fn add_term(sum: &mut TermKernels, k: &TermKernels, s: f64) {
    sum.pp_q.add_scaled(&k.pp_q, s);
    sum.pm_q.add_scaled(&k.pm_q, s);
    sum.pp_u.add_scaled(&k.pp_u, s);
    sum.pm_u.add_scaled(&k.pm_u, s);
}

/// Fourier kernels of one phase matrix between the node sets (quad and user rows, quad
/// columns), by the addition theorem (module docs). Terms above the phase matrix's order are
/// zero. `f` from [`node_functions`] with `f.lmax() >= p.lmax()`.
pub(super) fn phase_kernels(
    p: &GreekCoefficients,
    f: &NodeFunctions,
    nodes: &Nodes,
    m_max: usize,
    pol: Polarization,
) -> Vec<TermKernels> {
    use rayon::prelude::*;
    assert!(f.lmax() >= p.lmax(), "node functions to l = {} for a phase of order {}", f.lmax(), p.lmax());
    (0..=m_max).into_par_iter().map(|m| phase_term(p, f, nodes, m, pol.components(m))).collect()
}

/// Term m of [`phase_kernels`].
fn phase_term(p: &GreekCoefficients, f: &NodeFunctions, nodes: &Nodes, m: usize, ns: usize) -> TermKernels {
    let mut out = zero_term(nodes, ns);
    let lp = p.lmax();
    if m > lp {
        return out;
    }
    let nq = nodes.mu_q.len();
    let rows = nq + nodes.mu_u.len();
    let ncol = 2 * nq; // +mu_j then -mu_j
    let stride = f.orders(m);
    let k = lp + 1 - m; // orders l = m..=lp
    let nb = basis_components(ns);
    let s_t: Vec<[[f64; 4]; 4]> = (m..=lp).map(|l| greek_tilde(p, l)).collect();
    // column functions d_t(+-mu_j, l) as [t][p][col]
    let mut cols = vec![0.0; nb * k * ncol];
    for t in 0..nb {
        let plus = f.block(m, KIND_OF[t]);
        let minus = f.block(m, KIND_OF[MIRROR[t]]);
        for q in 0..k {
            let sign = if q % 2 == 0 { 1.0 } else { -1.0 }; // (-1)^{l+m}, l = m + q
            let c = &mut cols[(t * k + q) * ncol..(t * k + q + 1) * ncol];
            for j in 0..nq {
                c[j] = plus[j * stride + q];
                c[nq + j] = sign * minus[j * stride + q];
            }
        }
    }
    // the bracket of the module docs, per (s, t): rows x ncol
    let isa = crate::table::isa();
    let mut zt: Vec<Option<Vec<f64>>> = vec![None; nb * nb];
    let mut w = vec![0.0; k * ncol];
    for s in 0..nb {
        for t in 0..nb {
            if s_t.iter().all(|g| g[s][t] == 0.0) {
                continue;
            }
            for q in 0..k {
                let g = s_t[q][s][t];
                let src = &cols[(t * k + q) * ncol..(t * k + q + 1) * ncol];
                for (d, v) in w[q * ncol..(q + 1) * ncol].iter_mut().zip(src) {
                    *d = g * v;
                }
            }
            let mut z = vec![0.0; rows * ncol];
            gemm_acc(isa, f.block(m, KIND_OF[s]), stride, rows, k, &w, ncol, &mut z);
            zt[s * nb + t] = Some(z);
        }
    }
    // Z = 2 pi H [.] H, into the kernels' layout (row node * ns + s, col node * ns + t)
    let mut acc = vec![0.0; rows * ncol];
    for s in 0..ns {
        for t in 0..ns {
            // acc = sum over the (u, v) present of 2 pi H[s][u] H[v][t] [.]_{uv}
            let mut any = false;
            for u in 0..nb {
                for v in 0..nb {
                    let h = 2.0 * PI * H[s][u] * H[v][t];
                    let Some(z) = zt[u * nb + v].as_ref().filter(|_| h != 0.0) else { continue };
                    if any {
                        acc.iter_mut().zip(z).for_each(|(a, z)| *a += h * z);
                    } else {
                        acc.iter_mut().zip(z).for_each(|(a, z)| *a = h * z);
                        any = true;
                    }
                }
            }
            if !any {
                continue;
            }
            for (i, a) in acc.chunks_exact(ncol).enumerate() {
                let (plus, minus) = if i < nq {
                    (out.pp_q.row_mut(i * ns + s), &mut out.pm_q)
                } else {
                    (out.pp_u.row_mut((i - nq) * ns + s), &mut out.pm_u)
                };
                for (j, v) in a[..nq].iter().enumerate() {
                    plus[j * ns + t] = *v;
                }
                let minus = minus.row_mut(if i < nq { i } else { i - nq } * ns + s);
                for (j, v) in a[nq..].iter().enumerate() {
                    minus[j * ns + t] = *v;
                }
            }
        }
    }
    out
}

/// Beam kernels `Z_m(+-mu, -mu0)[:, I]` for quad then user rows, by the addition theorem
/// (module docs; the column is the sun's, `d^l_{m0}(-mu0)` computed here).
pub(super) fn beam_kernels(
    p: &GreekCoefficients,
    f: &NodeFunctions,
    nodes: &Nodes,
    mu0: f64,
    m_max: usize,
    pol: Polarization,
) -> Vec<BeamKernels> {
    assert!(f.lmax() >= p.lmax(), "node functions to l = {} for a phase of order {}", f.lmax(), p.lmax());
    let lp = p.lmax();
    let rows = nodes.mu_q.len() + nodes.mu_u.len();
    let mut d0 = vec![0.0; lp + 1];
    (0..=m_max)
        .map(|m| {
            let ns = pol.components(m);
            if m > lp {
                return BeamKernels { up: vec![0.0; rows * ns], down: vec![0.0; rows * ns] };
            }
            let stride = f.orders(m);
            let k = lp + 1 - m;
            // sun column: c_u[q] = S~_l[u][I] d^l_{m0}(-mu0), l = m + q, u = I, Q + U, Q - U
            wigner_d(m as i32, 0, lp, -mu0, &mut d0);
            let mut c = [vec![0.0; k], vec![0.0; k], vec![0.0; k]];
            for q in 0..k {
                let g = greek_tilde(p, m + q);
                for u in 0..3 {
                    c[u][q] = g[u][0] * d0[m + q];
                }
            }
            let blocks = [f.block(m, 0), f.block(m, 1), f.block(m, 2)];
            let mut up = Vec::with_capacity(rows * ns);
            let mut down = Vec::with_capacity(rows * ns);
            for i in 0..rows {
                // [.]_{uI} at +mu_i and at -mu_i (d_u(-x) = (-1)^{l+m} d_{mirror u}(x))
                let mut zp = [0.0; 3];
                let mut zm = [0.0; 3];
                for u in 0..3 {
                    let a = &blocks[KIND_OF[u]][i * stride..i * stride + k];
                    let b = &blocks[KIND_OF[MIRROR[u]]][i * stride..i * stride + k];
                    for q in 0..k {
                        zp[u] += a[q] * c[u][q];
                        let sign = if q % 2 == 0 { 1.0 } else { -1.0 };
                        zm[u] += sign * b[q] * c[u][q];
                    }
                }
                for (z, v) in [(zp, &mut up), (zm, &mut down)] {
                    let iquv = [z[0], z[1] + z[2], z[1] - z[2], 0.0];
                    v.extend(iquv[..ns].iter().map(|x| 2.0 * PI * x));
                }
            }
            BeamKernels { up, down }
        })
        .collect()
}

/// The kernels by the azimuth quadrature of the rotated phase matrix ([`crate::fourier`]):
/// the reference the addition theorem is tested against.
#[cfg(test)]
pub(super) mod quadrature {
    use super::{BeamKernels, GreekCoefficients, Nodes, Polarization, TermKernels, zero_kernels};
    use crate::fourier::{PhaseEvaluator, azimuth_points, fourier_components};

    /// [`super::phase_kernels`] by quadrature.
    pub fn phase_kernels(
        p: &GreekCoefficients,
        nodes: &Nodes,
        m_max: usize,
        pol: Polarization,
    ) -> Vec<TermKernels> {
        let n_az = azimuth_points(p.lmax(), m_max);
        let mut ev = PhaseEvaluator::new(p);
        let mut buf = vec![[[0.0; 4]; 4]; m_max + 1];
        let mut out = zero_kernels(nodes, m_max, pol);
        let rows: Vec<(bool, usize, f64)> = nodes
            .mu_q
            .iter()
            .enumerate()
            .map(|(i, &m)| (false, i, m))
            .chain(nodes.mu_u.iter().enumerate().map(|(i, &m)| (true, i, m)))
            .collect();
        for &(user, i, mu) in &rows {
            for (j, &muj) in nodes.mu_q.iter().enumerate() {
                for sign in [1.0, -1.0] {
                    fourier_components(&mut ev, mu, sign * muj, m_max, n_az, &mut buf);
                    for (m, k) in out.iter_mut().enumerate() {
                        let ns = k.ns;
                        let target = match (user, sign > 0.0) {
                            (false, true) => &mut k.pp_q,
                            (false, false) => &mut k.pm_q,
                            (true, true) => &mut k.pp_u,
                            (true, false) => &mut k.pm_u,
                        };
                        for s in 0..ns {
                            for t in 0..ns {
                                *target.at_mut(i * ns + s, j * ns + t) = buf[m][s][t];
                            }
                        }
                    }
                }
            }
        }
        out
    }

    /// [`super::beam_kernels`] by quadrature.
    pub fn beam_kernels(
        p: &GreekCoefficients,
        nodes: &Nodes,
        mu0: f64,
        m_max: usize,
        pol: Polarization,
    ) -> Vec<BeamKernels> {
        let n_az = azimuth_points(p.lmax(), m_max);
        let mut ev = PhaseEvaluator::new(p);
        let mut buf = vec![[[0.0; 4]; 4]; m_max + 1];
        let mut out: Vec<BeamKernels> =
            (0..=m_max).map(|_| BeamKernels { up: Vec::new(), down: Vec::new() }).collect();
        for &mu in nodes.mu_q.iter().chain(&nodes.mu_u) {
            for sign in [1.0, -1.0] {
                fourier_components(&mut ev, sign * mu, -mu0, m_max, n_az, &mut buf);
                for (m, b) in out.iter_mut().enumerate() {
                    let ns = pol.components(m);
                    let v = if sign > 0.0 { &mut b.up } else { &mut b.down };
                    v.extend((0..ns).map(|s| buf[m][s][0]));
                }
            }
        }
        out
    }
}

#[cfg(test)]
#[path = "kernels_tests.rs"]
mod tests;
