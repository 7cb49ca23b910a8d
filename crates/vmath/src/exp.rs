//! `exp(x)`: placeholder delegating to libm until the vectorisable version lands.

/// e^x (placeholder: libm).
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    x.exp()
}
