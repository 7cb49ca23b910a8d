//! # skypol-nav: from angles of polarization to headings, and how wrong they are
//!
//! Owns the navigation step of the hardware path: the heading from a measured angle of
//! polarization, the sun direction and the IMU's pitch and roll, with its 180-deg ambiguity
//! ([`heading`]); the streaming navigator that runs every angle-computation method and the heading
//! per sample ([`navigate`](mod@navigate)); and the one implementation of error statistics (max, 95th percentile,
//! mean, standard deviation, RMS, median) that every report, reproduction and benchmark uses
//! ([`stats`]).
//!
//! Why a crate of its own: real sensor logs need exactly this and nothing of the simulator, so it
//! depends only on `skypol-polar` (attitude, angle wraps) and `skypol-solver` (the angle
//! computation). The sun enters as a unit vector the caller gives (from an ephemeris, a
//! simulation or a log); this crate computes no sun position, reads no file and draws no random
//! number. Conventions (frames, signs, units) are those of `docs/CONVENTIONS.md`.
#![deny(missing_docs)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

pub mod heading;
pub mod navigate;
pub mod stats;

pub use heading::{HeadingError, HeadingEstimate, estimate_heading};
pub use navigate::{
    NavConfig, NavRow, Navigator, Observation, ambiguous_alternative_rad, navigate, wrap_heading_err_rad,
};
pub use stats::{ErrorAccumulator, ErrorStats, SweepStats};
