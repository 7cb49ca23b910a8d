//! The generalized spherical functions of the addition theorem at a fixed set of cosines.
//!
//! For the Fourier kernels of a phase matrix by the addition theorem ([`crate::fourier`],
//! de Haan, Bosma & Hovenier 1987, A&A 183:371, eqs. 66-72; Hovenier, van der Mee & Domke 2004
//! sec. 5.2, eqs. 5.63-5.71) every Fourier term m needs, at every node cosine `x`, the three real
//! Wigner functions `d^l_{m0}(x)`, `d^l_{m2}(x)` and `d^l_{m,-2}(x)` for `l = m..=lmax` (the
//! `P^l_{m,0}`, `P^l_{m,2}`, `P^l_{m,-2}` of de Haan et al. up to the factor `i^{-(m-n)}`, see
//! [`crate::gsf`]). They depend on the nodes only, so a solver computes them once and uses them
//! for every band, component and phase matrix.
//!
//! They come from the upward recurrence of [`crate::gsf::wigner_d`] (Mishchenko, Travis & Lacis
//! 2002 eqs. B.22, B.24) with its x-independent coefficients computed once per (m, n) instead of
//! once per node (three square roots and a division per step), so a node costs three
//! multiply-adds per step. Same recurrence, so the same values to rounding (tested against
//! `wigner_d`).

use crate::gsf::start_value;

/// The second indices n of the functions kept per term: `d^l_{m0}`, `d^l_{m2}`, `d^l_{m,-2}`.
pub(crate) const KINDS: [i32; 3] = [0, 2, -2];

/// `d^l_{m n}` for n in [`KINDS`], `l = m..=lmax`, at `n_nodes` cosines, for `m = 0..=m_max`.
#[derive(Debug, Clone)]
pub(crate) struct NodeFunctions {
    lmax: usize,
    n_nodes: usize,
    /// per m: three blocks (the kinds) of `n_nodes` rows of `lmax + 1 - m` entries (l = m..)
    tables: Vec<Vec<f64>>,
}

/// x-independent coefficients of the recurrence `d^{s+1} = (a_s x - b_s) d^s - c_s d^{s-1}` for
/// `s = smin..lmax` (Mishchenko et al. 2002 eq. B.22 divided through by its last factor).
struct Recurrence {
    m: i32,
    n: i32,
    smin: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
}

impl Recurrence {
    fn new(m: i32, n: i32, lmax: usize) -> Self {
        let smin = m.unsigned_abs().max(n.unsigned_abs()) as usize;
        let (mf, nf) = (f64::from(m), f64::from(n));
        let (mut a, mut b, mut c) = (Vec::new(), Vec::new(), Vec::new());
        if smin == 0 {
            // Legendre: P_{l+1} = ((2l+1) x P_l - l P_{l-1}) / (l+1); P_1 = x from P_0 = 1, P_{-1} = 0
            for l in 0..lmax {
                let lf = l as f64;
                a.push((2.0 * lf + 1.0) / (lf + 1.0));
                b.push(0.0);
                c.push(lf / (lf + 1.0));
            }
        } else {
            for s in smin..lmax {
                let sf = s as f64;
                let s1 = sf + 1.0;
                let den = sf * (s1 * s1 - mf * mf).sqrt() * (s1 * s1 - nf * nf).sqrt();
                a.push((2.0 * sf + 1.0) * sf * s1 / den);
                b.push((2.0 * sf + 1.0) * mf * nf / den);
                c.push(s1 * (sf * sf - mf * mf).max(0.0).sqrt() * (sf * sf - nf * nf).max(0.0).sqrt() / den);
            }
        }
        Self { m, n, smin, a, b, c }
    }

    /// `block[i * k + (l - l0)] = d^l_{mn}(x[i])` for `l = l0..l0 + k` (`l0 <= smin`; zero below
    /// smin). The nodes are the inner loop, so their recurrences overlap in the pipeline.
    fn eval(&self, x: &[f64], l0: usize, k: usize, block: &mut [f64]) {
        block.fill(0.0);
        if self.smin >= l0 + k {
            return;
        }
        let x: Vec<f64> = x.iter().map(|v| v.clamp(-1.0, 1.0)).collect();
        let first = self.smin - l0;
        for (i, &xi) in x.iter().enumerate() {
            block[i * k + first] = start_value(self.m, self.n, xi);
        }
        for q in first..k - 1 {
            let (a, b, c) = (self.a[q - first], self.b[q - first], self.c[q - first]);
            for (i, &xi) in x.iter().enumerate() {
                let row = &mut block[i * k..(i + 1) * k];
                let prev = if q > first { row[q - 1] } else { 0.0 };
                row[q + 1] = (a * xi - b) * row[q] - c * prev;
            }
        }
    }
}

impl NodeFunctions {
    /// The functions at the cosines `x` for `m = 0..=m_max` and `l <= lmax`.
    pub fn new(x: &[f64], lmax: usize, m_max: usize) -> Self {
        let n_nodes = x.len();
        let tables = (0..=m_max)
            .map(|m| {
                if m > lmax {
                    return Vec::new();
                }
                let k = lmax + 1 - m;
                let mut t = vec![0.0; 3 * n_nodes * k];
                for (kind, block) in KINDS.iter().zip(t.chunks_exact_mut(n_nodes * k)) {
                    Recurrence::new(m as i32, *kind, lmax).eval(x, m, k, block);
                }
                t
            })
            .collect();
        Self { lmax, n_nodes, tables }
    }

    /// The highest order l held.
    pub fn lmax(&self) -> usize {
        self.lmax
    }

    /// The number of orders held for term m (`l = m..=lmax`; 0 for m > lmax).
    pub fn orders(&self, m: usize) -> usize {
        (self.lmax + 1).saturating_sub(m)
    }

    /// `d^{m + p}_{m, KINDS[kind]}(x_i)` at `[i * orders(m) + p]`.
    pub fn block(&self, m: usize, kind: usize) -> &[f64] {
        let len = self.n_nodes * self.orders(m);
        &self.tables[m][kind * len..(kind + 1) * len]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gsf::wigner_d;

    #[test]
    fn node_functions_equal_wigner_d() {
        // the same recurrence with the coefficients factored: equal to rounding over the
        // orders the solver uses (lmax 2N - 1 <= 63) and beyond
        let x = [-1.0, -0.999, -0.71, -0.2, 0.0, 1e-3, 0.33, 0.8, 0.99999, 1.0];
        let lmax = 120;
        let f = NodeFunctions::new(&x, lmax, 70);
        let mut d = vec![0.0; lmax + 1];
        let mut worst = 0.0f64;
        for m in 0..=70 {
            let k = f.orders(m);
            for (kind, &n) in KINDS.iter().enumerate() {
                let b = f.block(m, kind);
                for (i, &xi) in x.iter().enumerate() {
                    wigner_d(m as i32, n, lmax, xi, &mut d);
                    for p in 0..k {
                        worst = worst.max((b[i * k + p] - d[m + p]).abs());
                    }
                }
            }
        }
        // |d| <= 1, so this is relative to the functions' scale
        assert!(worst < 1e-13, "{worst:e}");
        assert_eq!(f.orders(121), 0);
    }
}
