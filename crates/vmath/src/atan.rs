//! `atan2(y, x)`: placeholder delegating to libm until the vectorisable version lands.

/// atan2(y, x) in (-pi, pi] (placeholder: libm).
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    y.atan2(x)
}
