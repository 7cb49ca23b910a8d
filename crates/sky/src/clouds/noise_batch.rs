//! [`fbm`](super::fbm) for many points at once, bit for bit.
//!
//! The cloud layer evaluates the noise once per view direction (a sensor sample has ~770 of
//! them), and the scalar [`fbm`](super::fbm) (5 octaves x 4 hashed lattice corners) is ~900
//! instructions per point: two thirds of the cloudy sky's cost (docs/PERFORMANCE.md). Here the
//! same operations run on [`LANES`] points side by side (`[f64; LANES]` / `[u64; LANES]` arrays,
//! no branches: the exact floor is a select), which LLVM vectorises. The 64-bit multiplies of the
//! SplitMix64 hash need AVX-512DQ (`vpmullq`) to vectorise well, so the kernel is compiled three
//! times — baseline, AVX2 and AVX-512 — and chosen at run time. Every version performs the same
//! IEEE operations in the same order per lane as the scalar code (no fused multiply-add), so all
//! give the same bits as [`fbm`](super::fbm); the tests check it.

use super::{OCTAVES, fade, mix64};

/// Points per kernel call.
pub(crate) const LANES: usize = 8;

/// 2^52: at and above this magnitude every f64 is an integer.
const TWO_POW_52: f64 = 4_503_599_627_370_496.0;

/// 2^63: the magnitude from which `f64 as i64` saturates.
const TWO_POW_63: f64 = 9_223_372_036_854_775_808.0;

/// The floor of every lane as a float and as an integer: `(floor_exact(x), floor_exact(x) as
/// i64)` with Rust's saturating `as` (NaN -> 0), up to the sign of a zero floor (which the noise
/// never sees: `x - floor` and the lattice index are the same for +0 and -0).
///
/// Written with selects around an unchecked truncation so that LLVM vectorises it (a saturating
/// `as`, or an if/else chain, is scalarised per lane).
#[inline(always)]
fn floor_lanes(x: &[f64; LANES]) -> ([f64; LANES], [i64; LANES]) {
    let mut fl = [0.0; LANES];
    let mut il = [0i64; LANES];
    for l in 0..LANES {
        let xl = x[l];
        let in_range = xl.abs() < TWO_POW_63;
        let safe = if in_range { xl } else { 0.0 };
        // SAFETY: |safe| < 2^63 and finite: the truncation is representable.
        let t: i64 = unsafe { safe.to_int_unchecked() };
        // Truncation rounds toward zero; step down for negative non-integers. For |x| >= 2^52
        // x is an integer and `t as f64 == x` exactly.
        let i = t - i64::from((t as f64) > safe);
        let sat = if xl > 0.0 { i64::MAX } else { i64::MIN };
        let sat = if xl.is_nan() { 0 } else { sat };
        il[l] = if in_range { i } else { sat };
        // |x| >= 2^52, infinities and NaN are their own floor.
        fl[l] = if xl.abs() < TWO_POW_52 { i as f64 } else { xl };
    }
    (fl, il)
}

/// The lattice values (as [`super::lattice`]) at `(ix + dx, iy + dy)`.
#[inline(always)]
fn lattice_lanes(key: u64, ix: &[i64; LANES], iy: &[i64; LANES], dx: i64, dy: i64) -> [f64; LANES] {
    let mut out = [0.0; LANES];
    for l in 0..LANES {
        let h = mix64(
            key ^ ((ix[l] + dx) as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
                ^ ((iy[l] + dy) as u64).wrapping_mul(0xc2b2_ae3d_27d4_eb4f),
        );
        // h >> 11 < 2^53: the conversion through i64 is exact (and vectorises).
        out[l] = ((h >> 11) as i64) as f64 * (1.0 / (1u64 << 53) as f64);
    }
    out
}

/// [`super::fbm`] on `LANES` points.
#[inline(always)]
fn fbm_lanes(keys: &[u64; OCTAVES as usize], x: &[f64; LANES], y: &[f64; LANES]) -> [f64; LANES] {
    let mut sum = [0.0; LANES];
    let mut amp = 1.0;
    let mut freq = 1.0;
    let mut norm = 0.0;
    for (k, &key) in keys.iter().enumerate() {
        let off = 0.2977 * k as f64 + 0.1234;
        let mut xs = [0.0; LANES];
        let mut ys = [0.0; LANES];
        for l in 0..LANES {
            xs[l] = x[l] * freq + off;
            ys[l] = y[l] * freq + off;
        }
        let ((fx, ix), (fy, iy)) = (floor_lanes(&xs), floor_lanes(&ys));
        let mut u = [0.0; LANES];
        let mut v = [0.0; LANES];
        for l in 0..LANES {
            u[l] = fade(xs[l] - fx[l]);
            v[l] = fade(ys[l] - fy[l]);
        }
        let a = lattice_lanes(key, &ix, &iy, 0, 0);
        let b = lattice_lanes(key, &ix, &iy, 1, 0);
        let c = lattice_lanes(key, &ix, &iy, 0, 1);
        let d = lattice_lanes(key, &ix, &iy, 1, 1);
        for l in 0..LANES {
            let ab = a[l] + (b[l] - a[l]) * u[l];
            let cd = c[l] + (d[l] - c[l]) * u[l];
            sum[l] += amp * (ab + (cd - ab) * v[l]);
        }
        norm += amp;
        amp *= 0.5;
        freq *= 2.0;
    }
    let mut out = [0.0; LANES];
    for l in 0..LANES {
        out[l] = sum[l] / norm;
    }
    out
}

/// The loop over chunks, inlined into each target-specific entry point.
#[inline(always)]
fn fbm_batch_generic(keys: &[u64; OCTAVES as usize], xs: &[f64], ys: &[f64], out: &mut [f64]) {
    let n = out.len().min(xs.len()).min(ys.len());
    let mut start = 0;
    while start < n {
        let len = LANES.min(n - start);
        let mut x = [0.0; LANES];
        let mut y = [0.0; LANES];
        x[..len].copy_from_slice(&xs[start..start + len]);
        y[..len].copy_from_slice(&ys[start..start + len]);
        let v = fbm_lanes(keys, &x, &y);
        out[start..start + len].copy_from_slice(&v[..len]);
        start += len;
    }
}

skypol_vmath::multiversion! {
    /// `out[i] = fbm(keys, xs[i], ys[i])` for `i < out.len()` (bit-identical to the scalar
    /// [`super::fbm`]), with the kernel level `isa` (lowered to what this CPU runs).
    pub(crate) fn fbm_batch_with(keys: &[u64; OCTAVES as usize], xs: &[f64], ys: &[f64], out: &mut [f64]) =
        fbm_batch_generic;
}

#[cfg(test)]
mod tests {
    use super::super::{fbm, floor_exact, octave_keys};
    use super::*;
    use skypol_vmath::Isa;

    fn points(n: usize) -> (Vec<f64>, Vec<f64>) {
        let mut s = 0x1234_5678_9abc_def0u64;
        let mut next = || {
            s = mix64(s.wrapping_add(0x9e37_79b9_7f4a_7c15));
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut xs = Vec::with_capacity(n);
        let mut ys = Vec::with_capacity(n);
        for k in 0..n {
            // Every magnitude the layer sees (metres / scale: |x| up to ~1e4), negative and
            // positive, plus exact lattice points.
            let scale = 10f64.powi((k % 7) as i32 - 2);
            xs.push((next() - 0.5) * scale);
            ys.push(if k % 11 == 0 { (k as f64 - 50.0).round() } else { (next() - 0.5) * 2.0 * scale });
        }
        xs.extend([0.0, -0.0, 1.0, -1.0, 1e15, -1e15, 3.0]);
        ys.extend([0.0, -0.0, -1.0, 1.0, 2.5, -2.5, 1e-300]);
        (xs, ys)
    }

    #[test]
    fn every_version_matches_the_scalar_fbm_bit_for_bit() {
        let keys = octave_keys(42);
        let (xs, ys) = points(10_003); // not a multiple of LANES: the tail is exercised
        let want: Vec<u64> = xs.iter().zip(&ys).map(|(x, y)| fbm(&keys, *x, *y).to_bits()).collect();
        for isa in Isa::ALL.into_iter().filter(|i| i.is_available()) {
            let mut out = vec![f64::NAN; xs.len()];
            fbm_batch_with(isa, &keys, &xs, &ys, &mut out);
            for (i, (o, w)) in out.iter().zip(&want).enumerate() {
                assert_eq!(o.to_bits(), *w, "{isa:?} point {i}: ({}, {})", xs[i], ys[i]);
            }
        }
    }

    #[test]
    fn branch_free_floor_is_floor_exact() {
        let xs = [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            -2.75,
            2.5e15,
            -2.5e15 - 0.5,
            4.5e15,
            -4.5e15,
            1e19,
            -1e19,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e-310,
            -1e-310,
            f64::NAN,
        ];
        for chunk in xs.chunks(LANES) {
            let mut x = [0.0; LANES];
            x[..chunk.len()].copy_from_slice(chunk);
            let (f, i) = floor_lanes(&x);
            for l in 0..chunk.len() {
                let want = floor_exact(x[l]);
                // Equal as values (a zero floor may come out as +0 for -0.0), NaN for NaN.
                assert!(f[l] == want || (f[l].is_nan() && want.is_nan()), "{}: {} vs {want}", x[l], f[l]);
                assert_eq!(i[l], want as i64, "{}", x[l]);
            }
        }
    }

    #[test]
    fn empty_and_short_batches() {
        let keys = octave_keys(7);
        let mut out: Vec<f64> = Vec::new();
        fbm_batch_with(Isa::detect(), &keys, &[], &[], &mut out);
        let (xs, ys) = ([0.1, 0.2, 0.3], [1.0, 2.0, 3.0]);
        let mut out = [0.0; 3];
        fbm_batch_with(Isa::detect(), &keys, &xs, &ys, &mut out);
        for k in 0..3 {
            assert_eq!(out[k].to_bits(), fbm(&keys, xs[k], ys[k]).to_bits());
        }
    }
}
