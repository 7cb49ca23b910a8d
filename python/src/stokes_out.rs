//! Writing `Sky.stokes`'s output into the caller's numpy arrays, batch by batch.
//!
//! Each rayon worker evaluates a batch of 4096 directions into its own cache-resident
//! `StokesBatch` and writes the batch's rows straight into the output arrays. At a million
//! directions the output (32 bytes of Stokes vector and, with `basis="native"`, 24 bytes of basis
//! per direction) does not stay in cache: a plain store first reads every cache line it writes
//! into (read for ownership), doubling the memory traffic. The rows are therefore written with
//! non-temporal (streaming) stores, which send whole lines to memory without reading them, where
//! the output is 16-byte aligned (numpy's allocations are); a store fence ends each batch.
//!
//! `basis="meridian"` rotates each direction's Stokes vector from the light field's basis into
//! the local-meridian basis with [`meridian_rotation`]: the rotation of
//! `skypol_render::map::meridian_stokes` (Mitsuba 3 `rotator`) from the unnormalised meridian
//! vector (no square root, one division per direction instead of two and six; equal to it to
//! rounding, tested against an independent numpy rotation in `python/tests`).

use glam::{DVec3, DVec4};
use skypol_polar::StokesBatch;

/// A raw output pointer that worker threads write disjoint ranges of.
#[derive(Clone, Copy)]
pub(crate) struct OutPtr(pub(crate) *mut f64);
// SAFETY: every batch writes only its own rows (disjoint ranges of one allocation that outlives
// the parallel loop).
unsafe impl Send for OutPtr {}
unsafe impl Sync for OutPtr {}

impl OutPtr {
    /// Rows `start..start + m` (of `width` floats) as one mutable slice.
    ///
    /// # Safety
    /// The rows are in bounds and no other thread touches them while the slice lives.
    #[allow(clippy::mut_from_ref)]
    pub(crate) unsafe fn rows(&self, start: usize, m: usize, width: usize) -> &mut [f64] {
        unsafe { std::slice::from_raw_parts_mut(self.0.add(start * width), m * width) }
    }
}

/// Whether non-temporal stores can write `dst` (x86_64 only: 16-byte aligned).
#[cfg(target_arch = "x86_64")]
fn streamable(dst: &[f64]) -> bool {
    (dst.as_ptr() as usize).is_multiple_of(16)
}

/// Stores `f(i)` as `dst[4 i..4 i + 4]` for every `i < dst.len() / 4`, with non-temporal stores
/// when `dst` is 16-byte aligned, then a store fence.
#[inline]
pub(crate) fn store4(dst: &mut [f64], f: impl Fn(usize) -> DVec4) {
    let n = dst.len() / 4;
    #[cfg(target_arch = "x86_64")]
    if streamable(dst) {
        use std::arch::x86_64::{_mm_set_pd, _mm_sfence, _mm_stream_pd};
        let p = dst.as_mut_ptr();
        for i in 0..n {
            let q = f(i);
            // SAFETY: p + 4 i .. p + 4 i + 4 lies in dst; p is 16-byte aligned and 4 i f64 are a
            // multiple of 16 bytes.
            unsafe {
                _mm_stream_pd(p.add(4 * i), _mm_set_pd(q.y, q.x));
                _mm_stream_pd(p.add(4 * i + 2), _mm_set_pd(q.w, q.z));
            }
        }
        // SAFETY: a fence has no preconditions (SSE, part of x86_64).
        unsafe { _mm_sfence() };
        return;
    }
    for (i, d) in dst.chunks_exact_mut(4).enumerate().take(n) {
        let q = f(i);
        d.copy_from_slice(&[q.x, q.y, q.z, q.w]);
    }
}

/// Copies `src` into `dst` (same length), with non-temporal stores when `dst` is 16-byte aligned,
/// then a store fence.
pub(crate) fn store_copy(dst: &mut [f64], src: &[f64]) {
    assert_eq!(dst.len(), src.len());
    #[cfg(target_arch = "x86_64")]
    if streamable(dst) {
        use std::arch::x86_64::{_mm_loadu_pd, _mm_sfence, _mm_stream_pd};
        let pairs = dst.len() / 2;
        let (p, q) = (dst.as_mut_ptr(), src.as_ptr());
        for i in 0..pairs {
            // SAFETY: 2 i + 1 < len for both slices; p + 2 i is 16-byte aligned.
            unsafe { _mm_stream_pd(p.add(2 * i), _mm_loadu_pd(q.add(2 * i))) };
        }
        dst[2 * pairs..].copy_from_slice(&src[2 * pairs..]);
        // SAFETY: a fence has no preconditions.
        unsafe { _mm_sfence() };
        return;
    }
    dst.copy_from_slice(src);
}

/// `DVec3`s as their `f64`s.
pub(crate) fn dvec3_as_f64(v: &[DVec3]) -> &[f64] {
    // SAFETY: DVec3 is 3 f64 with the alignment of f64 (asserted in sky.rs).
    unsafe { std::slice::from_raw_parts(v.as_ptr().cast::<f64>(), v.len() * 3) }
}

/// `DVec4`s as their `f64`s.
pub(crate) fn dvec4_as_f64(v: &[DVec4]) -> &[f64] {
    // SAFETY: DVec4 is 4 f64 with the alignment of f64 (asserted in sky.rs).
    unsafe { std::slice::from_raw_parts(v.as_ptr().cast::<f64>(), v.len() * 4) }
}

/// `(cos 2t, sin 2t)` of the rotation from the basis `basis_x` to the local-meridian basis of
/// `view` (t the angle from `basis_x` to the meridian, seen against the propagation `k = -view`),
/// as `skypol_render::map::meridian_stokes` computes it (Mitsuba 3 `rotator`: `c = m . x`,
/// `s = m . (k x x)`, `cos 2t = (c^2 - s^2) / (c^2 + s^2)`, `sin 2t = 2 c s / (c^2 + s^2)`),
/// with the meridian `m = |v|^2 z - v_z v`: `skypol_polar::meridian_basis(v)` (the unit vector
/// `z - v^ v^_z`) times `|v|^2 |z - v^ v^_z|`. Its length cancels in both ratios, so it is not
/// normalised. At the zenith (`|z - v^ v^_z| < 1e-12`) the meridian is north (`y`), as
/// `meridian_basis`'s; `(1, 0)` (no rotation) when the basis is degenerate (`c = s = 0`), as
/// `meridian_stokes`.
///
/// Branch-free (selects), so that [`rotate_to_meridian`] runs 4 directions per AVX2 register.
#[inline(always)]
pub(crate) fn meridian_rotation(view: DVec3, basis_x: DVec3) -> (f64, f64) {
    let (vx, vy, vz) = (view.x, view.y, view.z);
    let vv = vx * vx + vy * vy + vz * vz;
    let (mx, my, mz) = (-vz * vx, -vz * vy, vv - vz * vz);
    let zenith = mx * mx + my * my + mz * mz < 1e-24 * vv * vv;
    let (mx, my, mz) = if zenith { (0.0, 1.0, 0.0) } else { (mx, my, mz) };
    let (bx, by, bz) = (basis_x.x, basis_x.y, basis_x.z);
    // k x b with k = -v.
    let (kx, ky, kz) = (-vy * bz + vz * by, -vz * bx + vx * bz, -vx * by + vy * bx);
    let c = mx * bx + my * by + mz * bz;
    let s = mx * kx + my * ky + mz * kz;
    let norm = c * c + s * s;
    let degenerate = norm == 0.0;
    let inv = 1.0 / if degenerate { 1.0 } else { norm };
    let (cos2, sin2) = ((c * c - s * s) * inv, 2.0 * c * s * inv);
    if degenerate { (1.0, 0.0) } else { (cos2, sin2) }
}

/// Rotates `s[j]` (the Stokes vector of `views[j]` in the basis `basis_x[j]`) into the local
/// meridian basis, for every `j` ([`meridian_rotation`]): 4 directions at a time, with AVX2 when
/// the CPU has it.
pub(crate) fn rotate_to_meridian(s: &mut [DVec4], views: &[DVec3], basis_x: &[DVec3]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2 (checked).
        unsafe { rotate_to_meridian_avx2(s, views, basis_x) };
        return;
    }
    rotate_lanes(s, views, basis_x);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn rotate_to_meridian_avx2(s: &mut [DVec4], views: &[DVec3], basis_x: &[DVec3]) {
    rotate_lanes(s, views, basis_x);
}

#[inline(always)]
fn rotate_lanes(s: &mut [DVec4], views: &[DVec3], basis_x: &[DVec3]) {
    let n = s.len().min(views.len()).min(basis_x.len());
    let n4 = n / 4 * 4;
    for ((sq, vq), bq) in s[..n4].chunks_exact_mut(4).zip(views.chunks_exact(4)).zip(basis_x.chunks_exact(4))
    {
        let mut r = [(1.0, 0.0); 4];
        for l in 0..4 {
            r[l] = meridian_rotation(vq[l], bq[l]);
        }
        for l in 0..4 {
            sq[l] = rotate(sq[l], r[l]);
        }
    }
    for j in n4..n {
        s[j] = rotate(s[j], meridian_rotation(views[j], basis_x[j]));
    }
}

/// `q` rotated by `(cos 2t, sin 2t)`: `S1' = cos 2t S1 + sin 2t S2`, `S2' = -sin 2t S1 + cos 2t S2`
/// (as `meridian_stokes`).
#[inline]
fn rotate(q: DVec4, (cos2, sin2): (f64, f64)) -> DVec4 {
    DVec4::new(q.x, cos2 * q.y + sin2 * q.z, -sin2 * q.y + cos2 * q.z, q.w)
}

/// What `Sky.stokes` writes per direction, and where.
pub(crate) struct StokesOut<'a> {
    /// Per band (`(N, B, 4)`) instead of the band sum (`(N, 4)`).
    pub spectral: bool,
    /// The light field's basis (and the basis into `basis`) instead of the local meridian.
    pub native: bool,
    /// The sky's band weights, nm.
    pub weights_nm: &'a [f64],
    /// The `(N, 4)` or `(N, B, 4)` output.
    pub out: OutPtr,
    /// The `(N, 3)` basis output (`native` only).
    pub basis: Option<OutPtr>,
}

impl StokesOut<'_> {
    /// Writes the rows `start..start + chunk.len()` from `batch`, the light field's output for
    /// the directions `chunk` (the meridian-basis outputs are computed in place in `batch`, in
    /// cache, then copied out).
    pub(crate) fn write(&self, batch: &mut StokesBatch, chunk: &[DVec3], start: usize) {
        let (m, nb, w) = (chunk.len(), self.weights_nm.len(), self.weights_nm);
        let width = 4 * if self.spectral { nb } else { 1 };
        // SAFETY: rows start..start + m belong to this batch only.
        let rows = unsafe { self.out.rows(start, m, width) };
        // The band sum of `meridian_stokes`: zero plus each band times its weight, in band order.
        let sum = |s: &[DVec4], j: usize| {
            let mut q = DVec4::ZERO;
            for (sb, wb) in s[j * nb..(j + 1) * nb].iter().zip(w) {
                q += *sb * *wb;
            }
            q
        };
        match (self.spectral, self.native) {
            (false, true) if nb == 1 => store4(rows, |j| DVec4::ZERO + batch.s[j] * w[0]),
            (false, true) => store4(rows, |j| sum(&batch.s, j)),
            (false, false) => {
                // In place: direction j's band sum goes to s[j], at or before its own bands
                // (s[j nb..]), which are read first, and after those of the directions before it.
                let s = &mut batch.s;
                if nb == 1 {
                    s[..m].iter_mut().for_each(|q| *q = DVec4::ZERO + *q * w[0]);
                } else {
                    for j in 0..m {
                        s[j] = sum(s, j);
                    }
                }
                rotate_to_meridian(&mut s[..m], chunk, &batch.basis_x);
                store_copy(rows, dvec4_as_f64(&s[..m]));
            }
            (true, true) => store_copy(rows, dvec4_as_f64(&batch.s[..m * nb])),
            (true, false) => {
                let s = &mut batch.s;
                for (j, (v, bx)) in chunk.iter().zip(&batch.basis_x).enumerate() {
                    let r = meridian_rotation(*v, *bx);
                    for q in &mut s[j * nb..(j + 1) * nb] {
                        *q = rotate(*q, r);
                    }
                }
                store_copy(rows, dvec4_as_f64(&s[..m * nb]));
            }
        }
        if let Some(b) = self.basis {
            // SAFETY: as above, rows of the (N, 3) basis array.
            let rows = unsafe { b.rows(start, m, 3) };
            store_copy(rows, dvec3_as_f64(&batch.basis_x[..m]));
        }
    }
}

#[cfg(test)]
#[path = "stokes_out_tests.rs"]
mod tests;
