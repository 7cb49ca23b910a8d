//! # skypol-vmath: elementary functions written for auto-vectorisation
//!
//! The sky kernels and the batch solvers spend a large share of their instructions in libm's `exp`
//! and `atan2`, which are opaque calls: a loop that calls them cannot be vectorised. This crate
//! gives the same functions as straight-line, branch-free `f64` arithmetic (range reduction, a
//! polynomial, exponent bit manipulation) that LLVM turns into SIMD code when they are inlined into
//! a loop over lanes. It knows nothing about polarization or the sky.
//!
//! It also owns the wrapping of axial angles (quantities modulo pi: [`wrap_half_turn_rad`],
//! [`wrap_signed_quarter_turn_rad`]), the one statement of that convention for the workspace
//! (module `angle`), because every crate that reports an angle or an angle error needs it and
//! this is the crate all of them depend on.
//!
//! ## Design decisions
//!
//! * **Only IEEE-754 basic operations** (`+ - * /`, `sqrt`, comparisons, selects, integer bit
//!   operations): no fused multiply-add, no `f64::floor`/`round` (a libm call on baseline x86-64).
//!   The results are therefore **bit-identical** whether a caller's loop is compiled for SSE2, AVX2
//!   or AVX-512, scalar or vectorised; only speed depends on the target.
//! * **Stated error bounds, tested against libm**: each function documents its maximum error in
//!   ulp, and the tests check it over millions of arguments, plus the edge cases (zeros,
//!   infinities, NaN, overflow and underflow thresholds).
//! * Results differ from libm's by at most the stated bound, i.e. ~1e-16 relative: the project's
//!   rule for speed-ups that change results at that level is in `docs/PERFORMANCE.md` (golden
//!   data to 1e-12).
//! * **Run-time dispatch**: [`Isa`] is the instruction-set level this CPU runs, and
//!   [`multiversion!`] defines a kernel compiled once per level (plain, AVX2, AVX-512) and chosen
//!   at run time.
#![deny(missing_docs)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

mod angle;
mod atan;
mod exp;
mod interp;
mod isa;

pub use angle::{wrap_half_turn_rad, wrap_signed_quarter_turn_rad};
pub use atan::atan2;
pub use exp::{exp, exp_nonpositive};
pub use interp::lagrange4;
pub use isa::Isa;
