//! Four-point (cubic) Lagrange interpolation on unit-spaced nodes: the one stencil the
//! radiance tables, the sun-node blending and the TMS tables share (the lane kernels of
//! `skypol_rt::table` compute the same weights in lane loops).

/// First node `j` and the 4-point Lagrange weights at position `x` (in node units) among
/// `count` equally spaced nodes `0..count`: the nodes `j..j + 4` with `j = floor(x) - 1`, clamped
/// to `0..=count - 4`, so that `x` lies in the central interval where it can
/// (`f(x) ~ sum_k w[k] f(j + k)`, exact for cubic polynomials). `x >= 0`, `count >= 4`.
#[inline(always)]
pub fn lagrange4(x: f64, count: usize) -> (usize, [f64; 4]) {
    let j = (x as usize).saturating_sub(1).min(count.saturating_sub(4));
    let t = x - j as f64; // position relative to node j, in [0, 3] inside the grid
    let (t0, t1, t2, t3) = (t, t - 1.0, t - 2.0, t - 3.0);
    (j, [-t1 * t2 * t3 / 6.0, t0 * t2 * t3 / 2.0, -t0 * t1 * t3 / 2.0, t0 * t1 * t2 / 6.0])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cubic is reproduced exactly (to rounding) anywhere in the grid, the stencil stays inside
    /// it, and the weights sum to 1; at a node the weights select that node.
    #[test]
    fn cubics_are_exact_and_the_stencil_is_clamped() {
        let f = |x: f64| 0.3 * x * x * x - 2.0 * x * x + 1.5 * x - 7.0;
        let count = 9;
        for k in 0..=800 {
            let x = k as f64 * 0.01;
            let (j, w) = lagrange4(x, count);
            assert!(j + 4 <= count, "x {x}: stencil {j}..{}", j + 4);
            let y: f64 = (0..4).map(|i| w[i] * f((j + i) as f64)).sum();
            assert!((y - f(x)).abs() < 1e-11 * (1.0 + f(x).abs()), "x {x}: {y} vs {}", f(x));
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-13);
        }
        assert_eq!(lagrange4(0.0, count), (0, [1.0, 0.0, 0.0, 0.0]));
        assert_eq!(lagrange4(4.0, count).0, 3);
        assert_eq!(lagrange4(4.0, count).1, [0.0, 1.0, 0.0, 0.0]);
        assert_eq!(lagrange4(8.0, count), (5, [0.0, 0.0, 0.0, 1.0]));
    }
}
