//! # skypol-polar: polarization algebra with explicit 3-D reference frames
//!
//! This crate owns the vocabulary every other skypol crate speaks: Stokes vectors that carry their
//! reference basis, Mueller matrices, the [`LightField`] trait through which the sky and lab sources
//! hand polarized radiance to the sensor, and small angle helpers. It does no I/O and knows nothing
//! about the sky or the sensor.
//!
//! ## Conventions (the contract; also in `docs/CONVENTIONS.md`)
//!
//! * **World frame ENU**: x east, y north, z up. Azimuth from north, clockwise (east = 90 deg).
//!   A direction with zenith angle theta and azimuth A is
//!   `(sin theta sin A, sin theta cos A, cos theta)` ([`dir_from_zenith_azimuth`]).
//! * **View vs propagation.** A *view direction* `v` points from the observer toward the sky. Light
//!   seen in that direction *propagates* along `k = -v`.
//! * **Stokes basis** (as Mitsuba 3): a Stokes vector `[S0, S1, S2, S3]` is defined with respect to a
//!   unit vector `x` perpendicular to the propagation direction `k`; the second axis is
//!   `y = k x x`. The electric field of fully linearly polarized light with angle of polarization
//!   `chi` is along `x cos chi + y sin chi`, and `S1 = S0 d cos 2chi`, `S2 = S0 d sin 2chi`. With `k`
//!   toward the observer, `x` right and `y` up: angles grow counter-clockwise as seen *looking back
//!   along the propagation direction* (into the beam).
//! * **Polarizers** act on the projection of their 3-D transmission axis onto the plane
//!   perpendicular to `k` ([`Stokes::linear_angle_of`]); use 3-D vectors wherever handedness can slip.
//! * **Units**: SI and radians inside; names carry their unit (`_rad`, `_nm`, `_w`). Spectral
//!   radiance is W m^-2 sr^-1 nm^-1.
//!
//! ## Design decisions
//!
//! * Mueller matrices are `glam::DMat4` (column-major storage, so construct them with
//!   [`mueller::from_rows`]); Stokes components are a `DVec4`.
//! * A light field is evaluated for a *batch* of view directions at one time
//!   ([`LightField::eval_batch`]), so that everything depending only on the time (the sun) is
//!   computed once per batch.
#![deny(missing_docs)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

pub mod angle;
pub mod attitude;
pub mod frame;
pub mod light;
pub mod mueller;
pub mod stokes;

pub use angle::{wrap_half_turn_rad, wrap_signed_quarter_turn_rad};
pub use frame::{dir_from_zenith_azimuth, meridian_basis, perpendicular_basis, zenith_azimuth_of};
pub use light::{BandsError, LightField, SpectralBands, StokesBatch, WeightedBatch};
pub use stokes::Stokes;

/// Re-export of the glam types used in the public API.
pub use glam::{DMat4, DQuat, DVec3, DVec4};
