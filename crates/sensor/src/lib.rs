//! # skypol-sensor: the POLNS forward model
//!
//! From any [`skypol_polar::LightField`] to the numbers the real sensor's MCU sends: the paper's
//! (Xian et al. 2014) three POL-OP units, each a pair of crossed wire-grid polarizers over two
//! Hamamatsu S1087 photodiodes feeding a TI LOG104 log-ratio amplifier, digitised by an AD7734.
//!
//! ```text
//! light field --Stokes per ray--> FOV quadrature x diattenuator --power--> S1087 --current-->
//!   LOG104 --volts--> AD7734 --codes--> Sample (with the true phi, d for evaluation)
//! ```
//!
//! ## What it owns, one file per concept
//!
//! * [`geometry`]: POL-OP units, installation angles and errors, boresights, attitude helpers.
//! * [`quadrature`]: Gauss-Legendre (computed here) x uniform-azimuth rule over each field of view,
//!   with hard-cone or collimator aperture profiles.
//! * [`polarizer`], [`photodiode`], [`log104`], [`ad7734`]: the components, each with its
//!   datasheet defaults (cited there) and every error term settable; assumptions are labelled.
//! * [`sensor`]: validation ([`Sensor::new`]) and the per-sample pipeline
//!   ([`Sensor::sample_into`]), [`sample`]: its output, [`presets`]: `polns-xian2014` and `ideal`.
//!
//! ## Design decisions
//!
//! * The sensor only sees `&dyn LightField`; rays shared by all diodes with the same boresight
//!   are evaluated once per sample and attitude with `eval_batch_weighted` (the sky is the expensive part),
//!   and the spectral sums are folded per ray before the per-diode projection.
//! * No allocation per ray or per sample: buffers live in a [`Workspace`] and a reused [`Sample`].
//! * Randomness comes in through the caller's RNG (the simulator seeds one ChaCha8 stream per
//!   sample), draws in a fixed order, so results are reproducible at any thread count.
//! * No I/O and no serde: `skypol-sim` owns the configuration and validates it into
//!   [`SensorParams`]. SI units and radians throughout.
#![deny(missing_docs)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

pub mod ad7734;
pub mod curve;
pub mod error;
pub mod geometry;
pub mod log104;
pub mod photodiode;
pub mod polarizer;
pub mod presets;
mod projection;
pub mod quadrature;
pub mod sample;
pub mod sensor;

#[cfg(test)]
mod tests;

pub use ad7734::{Ad7734, AdcRange};
pub use curve::SpectralCurve;
pub use error::SensorError;
pub use geometry::{PolOpUnit, attitude_from_heading_pitch_roll, heading_of};
pub use log104::Log104;
pub use photodiode::Photodiode;
pub use polarizer::WireGrid;
pub use quadrature::{Aperture, ConeRule};
pub use sample::{Flags, Sample};
pub use sensor::{Sensor, SensorParams, Workspace};
