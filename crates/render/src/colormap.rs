//! Colormaps and tone mapping for the PNG previews.
//!
//! * [`viridis`]: the perceptually uniform sequential map of Smith & van der Walt (2015), matplotlib's
//!   default (CC0). Control points: every 16th entry (and the last) of the published 256-entry table
//!   (`_viridis_data` in matplotlib's `lib/matplotlib/_cm_listed.py`); entry `k` sits at `t = k / 255`
//!   and we interpolate linearly between control points (maximum deviation from the full table is
//!   below 1/255 per channel; see the test).
//! * [`cyclic`]: a cyclic hue wheel for 180-deg-periodic AoP, three RGB cosines 120 deg apart,
//!   `c_j(t) = 0.5 + 0.5 cos(2 pi (t - j / 3))`: continuous and exactly periodic (`c(0) = c(1)`),
//!   constant channel sum; *not* perceptually uniform (an HSV-like wheel, as noted in the metadata).
//! * [`log_tone_over`]: radiance tone mapping, logarithmic over `D` decades below the maximum:
//!   `t = clamp(1 + log10(L / L_max) / D, 0, 1)`, shown as grey `t`; the previews choose `D` from
//!   the sky's own dynamic range ([`radiance_decades`]), so that a clear sky (max/min of a few)
//!   shows its gradients and a sky with dark clouds is still capped at [`RADIANCE_DECADES`].

/// `(index in the 256-entry table, [r, g, b])`: viridis control points (see the module docs).
const VIRIDIS_POINTS: [(u8, [f32; 3]); 17] = [
    (0, [0.267004, 0.004874, 0.329415]),
    (16, [0.282327, 0.094955, 0.417331]),
    (32, [0.278826, 0.175490, 0.483397]),
    (48, [0.258965, 0.251537, 0.524736]),
    (64, [0.229739, 0.322361, 0.545706]),
    (80, [0.199430, 0.387607, 0.554642]),
    (96, [0.172719, 0.448791, 0.557885]),
    (112, [0.149039, 0.508051, 0.557250]),
    (128, [0.127568, 0.566949, 0.550556]),
    (144, [0.120638, 0.625828, 0.533488]),
    (160, [0.157851, 0.683765, 0.501686]),
    (176, [0.246070, 0.738910, 0.452024]),
    (192, [0.369214, 0.788888, 0.382914]),
    (208, [0.515992, 0.831158, 0.294279]),
    (224, [0.678489, 0.863742, 0.189503]),
    (240, [0.845561, 0.887322, 0.099702]),
    (255, [0.993248, 0.906157, 0.143936]),
];

/// Largest number of decades of radiance shown by the tone mapping (black = `L_max / 10^D`); the
/// fixed `D` of [`log_tone`].
pub const RADIANCE_DECADES: f64 = 3.0;

/// Smallest number of decades shown by [`radiance_decades`] (a nearly uniform sky stays grey-ish
/// instead of having its noise stretched to black and white).
pub const MIN_RADIANCE_DECADES: f64 = 0.25;

/// Margin on the sky's own range in [`radiance_decades`]: the darkest pixel maps to grey
/// `1 - 1/RANGE_MARGIN` (~0.09), not to black.
const RANGE_MARGIN: f64 = 1.1;

/// Decades for the tone mapping of a sky whose positive radiance spans `[l_min, l_max]`:
/// `clamp(1.1 log10(l_max / l_min), 0.25, 3)`; [`RADIANCE_DECADES`] if the range is empty or not
/// positive.
pub fn radiance_decades(l_min: f64, l_max: f64) -> f64 {
    if !(l_min > 0.0 && l_max >= l_min && l_max.is_finite()) {
        return RADIANCE_DECADES;
    }
    (RANGE_MARGIN * (l_max / l_min).log10()).clamp(MIN_RADIANCE_DECADES, RADIANCE_DECADES)
}

fn to_u8(x: f32) -> u8 {
    (x.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}

/// Viridis colour for `t` in `[0, 1]` (clamped; NaN gives the `t = 0` colour), as 8-bit sRGB.
pub fn viridis(t: f64) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let k = t * 255.0;
    // The segment: the number of inner control points (at 16 p, p = 1..=15) strictly below k.
    // q = k / 16 is exact; p < q for p <= ceil(q) - 1.
    let q = k / 16.0;
    let whole = q as usize; // floor (q >= 0)
    let below = if (whole as f64) < q { whole } else { whole.saturating_sub(1) };
    let j = below.min(VIRIDIS_POINTS.len() - 2);
    let (k0, c0) = VIRIDIS_POINTS[j];
    let (k1, c1) = VIRIDIS_POINTS[j + 1];
    let f = ((k - k0 as f64) / (k1 as f64 - k0 as f64)).clamp(0.0, 1.0) as f32;
    [
        to_u8(c0[0] + (c1[0] - c0[0]) * f),
        to_u8(c0[1] + (c1[1] - c0[1]) * f),
        to_u8(c0[2] + (c1[2] - c0[2]) * f),
    ]
}

/// Cyclic colour for `t` (period 1; any real `t`), as 8-bit sRGB.
pub fn cyclic(t: f64) -> [u8; 3] {
    let t = if t.is_finite() { t.rem_euclid(1.0) } else { 0.0 };
    [0.0, 1.0, 2.0].map(|j: f64| to_u8((0.5 + 0.5 * (std::f64::consts::TAU * (t - j / 3.0)).cos()) as f32))
}

/// Logarithmic tone mapping of radiance `l` against the maximum `l_max` over [`RADIANCE_DECADES`]
/// decades (see the module docs): grey level in `[0, 1]`; 0 if `l_max <= 0` or `l <= 0`.
pub fn log_tone(l: f64, l_max: f64) -> f64 {
    log_tone_over(l, l_max, RADIANCE_DECADES)
}

/// Logarithmic tone mapping of `l` against `l_max` over `decades` (> 0) decades: grey level in
/// `[0, 1]`; 0 if `l_max <= 0`, `l <= 0` or `decades <= 0`.
pub fn log_tone_over(l: f64, l_max: f64, decades: f64) -> f64 {
    if !(l_max > 0.0 && l > 0.0 && decades > 0.0) {
        return 0.0;
    }
    (1.0 + (l / l_max).log10() / decades).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Published viridis values: the table's ends and middle, and the widely quoted hex codes
    /// #440154 (t = 0), #21918c (t = 0.5), #fde725 (t = 1).
    #[test]
    fn viridis_matches_published_values() {
        assert_eq!(viridis(0.0), [0x44, 0x01, 0x54]);
        assert_eq!(viridis(1.0), [0xfd, 0xe7, 0x25]);
        let mid = viridis(0.5);
        for (a, b) in mid.iter().zip([0x21u8, 0x91, 0x8c]) {
            assert!((*a as i32 - b as i32).abs() <= 1, "{mid:?}");
        }
        // Entry 200 of the table: [0.440137, 0.811138, 0.340967] (interpolated between 192 and 208).
        let c = viridis(200.0 / 255.0);
        for (a, b) in c.iter().zip([0.440137f32, 0.811138, 0.340967]) {
            assert!((*a as f32 / 255.0 - b).abs() < 2.0 / 255.0, "{c:?}");
        }
    }

    /// The segment search of the first implementation (a linear scan), kept as the reference.
    fn viridis_scan(t: f64) -> [u8; 3] {
        let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
        let k = t * 255.0;
        let mut j = 0;
        while j + 2 < VIRIDIS_POINTS.len() && k > VIRIDIS_POINTS[j + 1].0 as f64 {
            j += 1;
        }
        let (k0, c0) = VIRIDIS_POINTS[j];
        let (k1, c1) = VIRIDIS_POINTS[j + 1];
        let f = ((k - k0 as f64) / (k1 as f64 - k0 as f64)).clamp(0.0, 1.0) as f32;
        [0, 1, 2].map(|c| to_u8(c0[c] + (c1[c] - c0[c]) * f))
    }

    #[test]
    fn viridis_equals_the_linear_scan() {
        let mut ts: Vec<f64> = (0..=100_000).map(|i| i as f64 / 100_000.0).collect();
        for p in 0..=17u32 {
            // The control points and their neighbours, where the segment changes.
            let t = (16 * p).min(255) as f64 / 255.0;
            ts.extend([t, f64::from_bits(t.to_bits() + 1), f64::from_bits(t.to_bits().saturating_sub(1))]);
        }
        ts.extend([-1.0, -0.0, 1.5, f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e-300]);
        for t in ts {
            assert_eq!(viridis(t), viridis_scan(t), "t = {t:e}");
        }
    }

    /// Viridis is designed so that lightness increases monotonically; a luma proxy must too.
    #[test]
    fn viridis_luma_increases() {
        let luma = |c: [u8; 3]| 0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64;
        let mut last = -1.0;
        for i in 0..=100 {
            let l = luma(viridis(i as f64 / 100.0));
            assert!(l >= last, "at {i}: {l} < {last}");
            last = l;
        }
    }

    #[test]
    fn cyclic_is_periodic_and_continuous() {
        assert_eq!(cyclic(0.0), cyclic(1.0));
        assert_eq!(cyclic(0.25), cyclic(-0.75));
        for i in 0..1000 {
            let (a, b) = (cyclic(i as f64 / 1000.0), cyclic((i + 1) as f64 / 1000.0));
            for c in 0..3 {
                assert!((a[c] as i32 - b[c] as i32).abs() <= 2);
            }
        }
        // Distinct colours a quarter period apart.
        assert_ne!(cyclic(0.0), cyclic(0.25));
    }

    #[test]
    fn log_tone_spans_the_decades() {
        assert_eq!(log_tone(5.0, 5.0), 1.0);
        assert!((log_tone(0.5, 5.0) - (1.0 - 1.0 / RADIANCE_DECADES)).abs() < 1e-12);
        assert_eq!(log_tone(5e-9, 5.0), 0.0);
        assert_eq!(log_tone(0.0, 5.0), 0.0);
        assert_eq!(log_tone(1.0, 0.0), 0.0);
        assert_eq!(log_tone_over(0.5, 5.0, 0.5), 0.0);
        assert!((log_tone_over(5.0 / 10f64.sqrt(), 5.0, 1.0) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn radiance_decades_follow_the_skys_range() {
        // A clear sky with max/min = 4: 1.1 log10 4 = 0.6623 decades; the darkest pixel is grey
        // 1 - 1/1.1.
        let d = radiance_decades(10.0, 40.0);
        assert!((d - 1.1 * 4f64.log10()).abs() < 1e-12, "{d}");
        assert!((log_tone_over(10.0, 40.0, d) - (1.0 - 1.0 / 1.1)).abs() < 1e-12);
        assert_eq!(radiance_decades(1.0, 1.0), MIN_RADIANCE_DECADES);
        assert_eq!(radiance_decades(1e-9, 1.0), RADIANCE_DECADES);
        assert_eq!(radiance_decades(0.0, 1.0), RADIANCE_DECADES);
    }
}
