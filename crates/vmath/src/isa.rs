//! Which instruction-set level a kernel runs at: detected once per call site, chosen at run time.
//!
//! A kernel written as lane loops (see the crate docs) is compiled once per level, each inside a
//! `#[target_feature(enable = ...)]` function with the feature list below, and dispatched on
//! [`Isa::detect`]. Because the kernels use only IEEE basic operations (no FMA), every level gives
//! the same bits; the levels differ only in speed.

/// An instruction-set level of x86-64 (other architectures only have [`Isa::Plain`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Isa {
    /// The target's baseline (SSE2 on x86-64).
    Plain,
    /// AVX2: `#[target_feature(enable = "avx2")]` (which implies AVX and SSE4.2).
    Avx2,
    /// AVX-512 F + DQ + VL (8 f64 lanes per register, 64-bit integer multiplies and
    /// conversions): `#[target_feature(enable = "avx512f,avx512dq,avx512vl")]`, or a subset of
    /// these. rustc's `avx512f` implies `avx2`, `fma` and `f16c`, so [`Isa::detect`] checks those
    /// too (a VM can hide a feature the hardware has). Enabling `fma` lets LLVM use FMA only
    /// for explicit `mul_add`, which the kernels never call.
    Avx512,
}

impl Isa {
    /// Every level, lowest first.
    pub const ALL: [Isa; 3] = [Isa::Plain, Isa::Avx2, Isa::Avx512];

    /// The best level this CPU runs (the standard library caches the CPUID query).
    #[inline]
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            let avx2 = std::arch::is_x86_feature_detected!("avx2");
            if avx2
                && std::arch::is_x86_feature_detected!("fma")
                && std::arch::is_x86_feature_detected!("f16c")
                && std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512dq")
                && std::arch::is_x86_feature_detected!("avx512vl")
            {
                return Isa::Avx512;
            }
            if avx2 {
                return Isa::Avx2;
            }
        }
        Isa::Plain
    }

    /// Whether this CPU runs `self`.
    #[inline]
    pub fn is_available(self) -> bool {
        self <= Self::detect()
    }

    /// `self`, or the best level below it that this CPU runs.
    #[inline]
    pub fn at_most(self) -> Self {
        self.min(Self::detect())
    }
}

/// Defines a function compiled once per [`Isa`] level and dispatched at run time:
///
/// ```
/// # use skypol_vmath::{Isa, multiversion};
/// #[inline(always)]
/// fn sum_squares_body(x: &[f64]) -> f64 {
///     x.iter().map(|v| v * v).sum()
/// }
/// multiversion! {
///     /// Sum of squares (any level gives the same bits).
///     fn sum_squares(x: &[f64]) -> f64 = sum_squares_body;
/// }
/// assert_eq!(sum_squares(Isa::detect(), &[1.0, 2.0]), 5.0);
/// ```
///
/// expands to `fn sum_squares(isa: Isa, x: &[f64]) -> f64`, which lowers `isa` to what this CPU
/// runs ([`Isa::at_most`]) and calls the body compiled for that level: plain, inside
/// `#[target_feature(enable = "avx2")]`, or inside
/// `#[target_feature(enable = "avx512f,avx512dq,avx512vl")]`. The body should be
/// `#[inline(always)]` (so that it is compiled for each level) and use only IEEE basic operations
/// (then every level gives the same bits: see the crate docs).
#[macro_export]
macro_rules! multiversion {
    (
        $(#[$meta:meta])*
        $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? = $body:path;
    ) => {
        $(#[$meta])*
        $vis fn $name(isa: $crate::Isa, $($arg: $ty),*) $(-> $ret)? {
            fn at_plain($($arg: $ty),*) $(-> $ret)? {
                $body($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2")]
            fn at_avx2($($arg: $ty),*) $(-> $ret)? {
                $body($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx512f,avx512dq,avx512vl")]
            fn at_avx512($($arg: $ty),*) $(-> $ret)? {
                $body($($arg),*)
            }
            match isa.at_most() {
                #[cfg(target_arch = "x86_64")]
                // SAFETY: `at_most` lowered the level to one this CPU runs; `Isa::detect` checks
                // every feature enabled here (and those rustc's avx512f implies).
                $crate::Isa::Avx512 => unsafe { at_avx512($($arg),*) },
                #[cfg(target_arch = "x86_64")]
                // SAFETY: as above, AVX2 is present.
                $crate::Isa::Avx2 => unsafe { at_avx2($($arg),*) },
                _ => at_plain($($arg),*),
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_are_ordered_and_plain_always_runs() {
        assert!(Isa::Plain < Isa::Avx2 && Isa::Avx2 < Isa::Avx512);
        assert!(Isa::Plain.is_available());
        assert_eq!(Isa::Plain.at_most(), Isa::Plain);
        let best = Isa::detect();
        assert!(best.is_available());
        assert_eq!(Isa::Avx512.at_most(), best);
        for isa in Isa::ALL {
            assert_eq!(isa.is_available(), isa <= best);
        }
    }
}
