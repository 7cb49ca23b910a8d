//! `atan2(y, x)`: branch-free, auto-vectorisable, within 2 ulp of `f64::atan2` (tested).
//!
//! # Algorithm
//!
//! With `ax = |x|`, `ay = |y|` the angle `theta = atan2(ay, x)` in `[0, pi]` is written as
//! `base + atan(u)` with `|u| <= tan(pi/8)`, one of three reductions chosen per argument by
//! selects (no branch):
//!
//! | class | condition | `u` | `base` |
//! |---|---|---|---|
//! | low | `ay cot(pi/8) <= ax` | `ay / x` | `0` (x >= +0) or `pi` (x <= -0) |
//! | mid | otherwise | `(copysign(ay, x) - x) / (ay + ax)` | `pi/4` (x >= +0) or `3pi/4` |
//! | high | `ax cot(pi/8) < ay` | `-x / ay` | `pi/2` |
//!
//! (the mid row is `atan((ay - ax)/(ay + ax)) = atan(ay/ax) - pi/4`, and for x < 0
//! `pi - atan(ay/ax)` folded the same way). The sign of y is applied at the end:
//! `atan2(y, x) = copysign(theta, y)`. `atan(u)` is fdlibm's odd polynomial of degree 23
//! (`s_atan.c`, coefficients `aT[0..10]`, fitted on `|u| <= 7/16`, evaluated as two interleaved
//! Horner chains in `u^4`), and `base` is added as a two-double constant `hi + lo` the way
//! fdlibm does (`hi - ((u P(u) - lo) - u)`), so the reduction adds no error of its own beyond
//! the one division (and the one subtraction and addition of the mid class).
//!
//! Arguments above 2^1020 in magnitude are first scaled by 1/4 (exact), so `ay + ax` cannot
//! overflow; the result is invariant under the common scaling.
//!
//! # Error bound
//!
//! **At most 2 ulp from `f64::atan2`** (glibc's, itself within 1 ulp of the exact value) for
//! every finite argument pair: measured over 4 M arguments of every magnitude, sign and class
//! boundary (test `max_ulp_error_random`) plus proptest. The largest distances occur where
//! `|u|` is near tan(pi/8) (the class boundaries: a division and, in the mid class, a rounded
//! `ay - ax` feed the polynomial); most results are within 1 ulp. Only IEEE-754 basic operations are used (no fused
//! multiply-add, no libm call), so the result is bit-identical for every target (SSE2, AVX2,
//! AVX-512), scalar or vectorised.
//!
//! # Special values
//!
//! Identical to IEEE 754 / C99 `atan2` (and `f64::atan2`) in every case:
//! `atan2(±0, +0) = ±0`, `atan2(±0, -0) = ±pi`, `atan2(±0, x<0) = ±pi`, `atan2(±0, x>0) = ±0`,
//! `atan2(y≠0, ±0) = ±pi/2` (sign of y), `atan2(±y finite, +inf) = ±0`,
//! `atan2(±y finite, -inf) = ±pi`, `atan2(±inf, x finite) = ±pi/2`, `atan2(±inf, +inf) = ±pi/4`,
//! `atan2(±inf, -inf) = ±3pi/4`, and NaN if either argument is NaN (the sign bit of the NaN
//! result is not specified, as in IEEE 754).

/// tan(pi/8) = sqrt(2) - 1, rounded.
#[cfg(test)]
const TAN_PI_8: f64 = 0.414_213_562_373_095_03;
/// 1 / tan(pi/8) = sqrt(2) + 1, rounded (the class boundary, as a factor > 1 so that comparing
/// `K ay <= ax` cannot underflow for subnormal arguments; its rounding only moves the boundary).
const COT_PI_8: f64 = 2.414_213_562_373_095;

/// 2^1020: arguments above this are scaled by 1/4 so that `ax + ay` cannot overflow.
const BIG: f64 = f64::from_bits((1023 + 1020) << 52);

/// pi/4 as `hi + lo` (hi = the rounded value, lo = the rounded remainder; bit patterns as in
/// fdlibm's `atanhi`/`atanlo` tables).
const PI_4_HI: f64 = f64::from_bits(0x3FE9_21FB_5444_2D18);
const PI_4_LO: f64 = f64::from_bits(0x3C81_A626_3314_5C07);
/// pi/2 as `hi + lo`.
const PI_2_HI: f64 = f64::from_bits(0x3FF9_21FB_5444_2D18);
const PI_2_LO: f64 = f64::from_bits(0x3C91_A626_3314_5C07);
/// 3 pi/4 as `hi + lo`.
const PI3_4_HI: f64 = f64::from_bits(0x4002_D97C_7F33_21D2);
const PI3_4_LO: f64 = f64::from_bits(0x3C9A_7939_4C9E_8A0A);
/// pi as `hi + lo`.
const PI_HI: f64 = f64::from_bits(0x4009_21FB_5444_2D18);
const PI_LO: f64 = f64::from_bits(0x3CA1_A626_3314_5C07);

/// fdlibm `s_atan.c` coefficients `aT[0..10]` (its hex bit patterns; decimal 3.33333333333329318027e-01,
/// -1.99999999998764832476e-01, ...): `atan(u) = u - u (z aT0 + z^2 aT1 + ... + z^11 aT10)`,
/// z = u^2, on |u| <= 7/16.
const AT: [f64; 11] = [
    f64::from_bits(0x3FD5_5555_5555_550D),
    f64::from_bits(0xBFC9_9999_9998_EBC4),
    f64::from_bits(0x3FC2_4924_9200_83FF),
    f64::from_bits(0xBFBC_71C6_FE23_1671),
    f64::from_bits(0x3FB7_45CD_C54C_206E),
    f64::from_bits(0xBFB3_B0F2_AF74_9A6D),
    f64::from_bits(0x3FB1_0D66_A0D0_3D51),
    f64::from_bits(0xBFAD_DE2D_52DE_FD9A),
    f64::from_bits(0x3FA9_7B4B_2476_0DEB),
    f64::from_bits(0xBFA2_B444_2C6A_6C2F),
    f64::from_bits(0x3F90_AD3A_E322_DA11),
];

/// Branch-free select (LLVM turns it into a blend inside vectorised loops).
#[inline(always)]
fn sel(c: bool, a: f64, b: f64) -> f64 {
    if c { a } else { b }
}

/// atan2(y, x) in [-pi, pi], the angle of the point (x, y) from the positive x axis.
///
/// Within 2 ulp of `f64::atan2` (module docs); special values (signed zeros, infinities, NaN) exactly as
/// IEEE 754 `atan2` (module documentation). Branch-free and made of basic IEEE operations only,
/// so a loop calling it vectorises and gives the same bits on every target.
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    // Scale huge arguments by 1/4 (exact; the angle is scale invariant).
    let big = x.abs() > BIG || y.abs() > BIG;
    let s = sel(big, 0.25, 1.0);
    let (x, y) = (x * s, y * s);
    let (ax, ay) = (x.abs(), y.abs());
    let xneg = x.is_sign_negative();
    let both_inf = ax == f64::INFINITY && ay == f64::INFINITY;
    let low = COT_PI_8 * ay <= ax && !both_inf;
    let high = !low && COT_PI_8 * ax < ay;
    let sx_ay = sel(xneg, -ay, ay);
    let num = sel(low, ay, sel(high, -x, sx_ay - x));
    let den = sel(low, x, sel(high, ay, ay + ax));
    let u0 = num / den;
    // 0/0 (both zero) and inf/inf (both infinite): the angle is the base alone.
    let u = sel((ax == 0.0 && ay == 0.0) || both_inf, 0.0, u0);
    let bhi = sel(low, sel(xneg, PI_HI, 0.0), sel(high, PI_2_HI, sel(xneg, PI3_4_HI, PI_4_HI)));
    let blo = sel(low, sel(xneg, PI_LO, 0.0), sel(high, PI_2_LO, sel(xneg, PI3_4_LO, PI_4_LO)));
    // atan(u) - u = -u (s1 + s2), two Horner chains in w = u^4 (fdlibm s_atan.c).
    let z = u * u;
    let w = z * z;
    let s1 = z * (AT[0] + w * (AT[2] + w * (AT[4] + w * (AT[6] + w * (AT[8] + w * AT[10])))));
    let s2 = w * (AT[1] + w * (AT[3] + w * (AT[5] + w * (AT[7] + w * AT[9]))));
    let theta = bhi - ((u * (s1 + s2) - blo) - u);
    theta.copysign(y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

    /// Distance in ulp between two finite doubles (on the ordered integer line of their bits).
    fn ulp_dist(a: f64, b: f64) -> u64 {
        fn key(x: f64) -> i64 {
            let b = x.to_bits() as i64;
            if b < 0 { i64::MIN - b } else { b }
        }
        key(a).abs_diff(key(b))
    }

    fn same(a: f64, b: f64) -> bool {
        (a.is_nan() && b.is_nan()) || a.to_bits() == b.to_bits()
    }

    /// A small deterministic generator (splitmix64), so the test needs no dependency.
    struct Mix(u64);
    impl Mix {
        fn next(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
        fn unit(&mut self) -> f64 {
            (self.next() >> 11) as f64 / (1u64 << 53) as f64
        }
        /// A finite double of any magnitude and sign: random exponent, random mantissa.
        fn any_finite(&mut self) -> f64 {
            loop {
                let x = f64::from_bits(self.next());
                if x.is_finite() {
                    return x;
                }
            }
        }
    }

    #[test]
    fn constants_are_the_rounded_values() {
        assert_eq!(PI_4_HI, FRAC_PI_4);
        assert_eq!(PI_2_HI, FRAC_PI_2);
        assert_eq!(PI_HI, PI);
        assert_eq!(PI3_4_HI, 3.0 * FRAC_PI_4);
        assert_eq!(BIG, 2f64.powi(1020));
        // hi + lo carries more than hi: the lo parts are below half an ulp of hi.
        for (hi, lo) in [(PI_4_HI, PI_4_LO), (PI_2_HI, PI_2_LO), (PI3_4_HI, PI3_4_LO), (PI_HI, PI_LO)] {
            assert_eq!(hi + lo, hi);
            assert!(lo > 0.0 && lo < 0.5 * (f64::from_bits(hi.to_bits() + 1) - hi));
        }
        // The fdlibm decimal coefficients round to the same bit patterns.
        #[allow(clippy::excessive_precision)]
        let dec = [
            3.33333333333329318027e-01,
            -1.99999999998764832476e-01,
            1.42857142725034663711e-01,
            -1.11111104054623557880e-01,
            9.09088713343650656196e-02,
            -7.69187620504482999495e-02,
            6.66107313738753120669e-02,
            -5.83357013379057348645e-02,
            4.97687799461593236017e-02,
            -3.65315727442169155270e-02,
            1.62858201153657823623e-02,
        ];
        assert_eq!(dec, AT);
        // Two-double relations: 2 (pi/4) = pi/2 and 4 (pi/4) = pi exactly (power-of-two scaling).
        assert_eq!(2.0 * PI_4_LO, PI_2_LO);
        assert_eq!(4.0 * PI_4_LO, PI_LO);
    }

    #[test]
    fn special_values_match_ieee() {
        let inf = f64::INFINITY;
        let vals = [
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            1.0,
            -1.0,
            3.5,
            -2.25,
            f64::MAX,
            -f64::MAX,
            inf,
            -inf,
            f64::NAN,
            -f64::NAN,
        ];
        for &y in &vals {
            for &x in &vals {
                let (got, want) = (atan2(y, x), y.atan2(x));
                let exact_case =
                    y == 0.0 || x == 0.0 || y.is_infinite() || x.is_infinite() || y.is_nan() || x.is_nan();
                if exact_case {
                    assert!(same(got, want), "atan2({y:e}, {x:e}) = {got:e}, want {want:e}");
                } else {
                    assert!(ulp_dist(got, want) <= 2, "atan2({y:e}, {x:e}) = {got:e}, want {want:e}");
                }
            }
        }
        // The named cases of the documentation.
        assert!(same(atan2(0.0, 0.0), 0.0) && same(atan2(-0.0, 0.0), -0.0));
        assert!(same(atan2(0.0, -0.0), PI) && same(atan2(-0.0, -0.0), -PI));
        assert!(same(atan2(inf, inf), FRAC_PI_4) && same(atan2(-inf, -inf), -3.0 * FRAC_PI_4));
        assert!(same(atan2(-1.0, 0.0), -FRAC_PI_2) && same(atan2(1e-300, -inf), PI));
    }

    /// The largest distance to `f64::atan2` over 4 M random arguments of several distributions
    /// (measured: 2 ulp, at y/x just below tan(pi/8), e.g. atan2(-4.530002969493208e-61,
    /// 1.093638686609686e-60); most arguments are within 1 ulp).
    #[test]
    fn max_ulp_error_random() {
        let mut g = Mix(0x5EED_A7A2);
        let mut worst = (0u64, 0.0, 0.0);
        let mut check = |y: f64, x: f64| {
            let (got, want) = (atan2(y, x), y.atan2(x));
            let e = ulp_dist(got, want);
            if e > worst.0 {
                worst = (e, y, x);
            }
        };
        for _ in 0..1_000_000 {
            // Uniform in the square [-1, 1]^2 (the solver's r vector lives at this scale).
            check(2.0 * g.unit() - 1.0, 2.0 * g.unit() - 1.0);
        }
        for _ in 0..1_000_000 {
            // Any magnitudes and signs (random bit patterns: exponents uniformly distributed).
            check(g.any_finite(), g.any_finite());
        }
        for _ in 0..1_000_000 {
            // Comparable magnitudes, exponent spread +-8: all three classes and every quadrant.
            let x = (2.0 * g.unit() - 1.0) * 2f64.powi((g.next() % 17) as i32 - 8);
            let y = (2.0 * g.unit() - 1.0) * 2f64.powi((g.next() % 17) as i32 - 8);
            check(y, x);
        }
        for _ in 0..1_000_000 {
            // Around the class boundaries y/x = tan(pi/8), 1, 1/tan(pi/8), both signs, any scale.
            let x = (1.0 + g.unit()) * 2f64.powi((g.next() % 2001) as i32 - 1000);
            let k = [TAN_PI_8, 1.0, 1.0 / TAN_PI_8][(g.next() % 3) as usize];
            let y = x * k * (1.0 + 1e-6 * (2.0 * g.unit() - 1.0));
            let sx = if g.next() & 1 == 0 { 1.0 } else { -1.0 };
            let sy = if g.next() & 1 == 0 { 1.0 } else { -1.0 };
            check(sy * y, sx * x);
        }
        assert!(worst.0 <= 2, "worst {} ulp at atan2({:e}, {:e})", worst.0, worst.1, worst.2);
    }

    #[test]
    fn huge_and_tiny_arguments() {
        // Sums that overflow without the scaling, ratios that underflow, subnormals.
        let cases = [
            (f64::MAX, f64::MAX),
            (f64::MAX, 0.7 * f64::MAX),
            (-0.6 * f64::MAX, f64::MAX),
            (f64::MAX, -f64::MAX),
            (1e308, 1e-308),
            (1e-308, 1e308),
            (5e-324, 1.0),
            (5e-324, -1.0),
            (1.0, 5e-324),
            (3e-320, 7e-320),
            (-3e-320, -1e-320),
            (f64::MIN_POSITIVE, 2.5 * f64::MIN_POSITIVE),
        ];
        for (y, x) in cases {
            let (got, want) = (atan2(y, x), y.atan2(x));
            assert!(ulp_dist(got, want) <= 2, "atan2({y:e}, {x:e}) = {got:e}, want {want:e}");
        }
    }

    #[test]
    fn vectorised_loop_gives_the_same_bits() {
        // The function inlined into a loop over lanes (which LLVM vectorises) equals the
        // one-at-a-time call.
        let mut g = Mix(7);
        let ys: Vec<f64> = (0..4096).map(|_| 2.0 * g.unit() - 1.0).collect();
        let xs: Vec<f64> = (0..4096).map(|_| 2.0 * g.unit() - 1.0).collect();
        let mut out = vec![0.0; 4096];
        for ((o, &y), &x) in out.iter_mut().zip(&ys).zip(&xs) {
            *o = atan2(y, x);
        }
        for i in 0..4096 {
            assert_eq!(out[i].to_bits(), std::hint::black_box(atan2)(ys[i], xs[i]).to_bits());
        }
    }

    mod prop {
        use super::super::atan2;
        use super::ulp_dist;
        use proptest::prelude::*;

        proptest! {
            #![proptest_config(ProptestConfig { cases: 4096, ..ProptestConfig::default() })]

            #[test]
            fn within_two_ulp_of_libm(y in proptest::num::f64::ANY, x in proptest::num::f64::ANY) {
                let (got, want) = (atan2(y, x), y.atan2(x));
                if want.is_nan() {
                    prop_assert!(got.is_nan());
                } else {
                    prop_assert!(ulp_dist(got, want) <= 2, "atan2({:e}, {:e}) = {:e}, want {:e}", y, x, got, want);
                    // Sign symmetry: atan2(-y, x) = -atan2(y, x).
                    prop_assert_eq!(atan2(-y, x).to_bits(), (-got).to_bits());
                }
            }

            #[test]
            fn range_and_quadrant(y in -1e6f64..1e6, x in -1e6f64..1e6) {
                let t = atan2(y, x);
                prop_assert!((-std::f64::consts::PI..=std::f64::consts::PI).contains(&t));
                prop_assert_eq!(t.is_sign_negative(), y.is_sign_negative());
                if x > 0.0 {
                    prop_assert!(t.abs() <= std::f64::consts::FRAC_PI_2);
                }
            }
        }
    }
}
