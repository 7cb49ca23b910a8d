//! # skypol-render: all-sky maps of a light field to EXR and PNG, and line plots
//!
//! Owns the picture an all-sky camera would take of any [`skypol_polar::LightField`], and nothing
//! about the sky itself: the caller passes the light field, the time and a [`MapHeader`] (site, sun,
//! model) to write as metadata.
//!
//! ## Conventions
//! * Projection ([`fisheye`]): equidistant fisheye, zenith at the centre, north up, east left (the
//!   sky seen looking up), horizon = inscribed circle; below the horizon NaN in EXR, transparent in PNG.
//! * Channels ([`map`]): band-integrated `S0`, `S1`, `S2` (W m^-2 sr^-1, sum over bands of Stokes x
//!   weight) in the local-meridian basis, `DoP`, `AoP` (rad, `[-pi/2, pi/2)`, from the meridian,
//!   counter-clockwise on the image).
//!
//! ## Design decisions
//! * Pairs of mirror-image rows are rendered in parallel (rayon), one
//!   [`skypol_polar::LightField::eval_batch_weighted`] per row (the spectral Stokes vectors are never
//!   stored), the per-pixel basis change, DoP and AoP over lanes (baseline/AVX2/AVX-512, same bits),
//!   written straight into the five channels.
//! * Encoders return bytes and do no file I/O, so that callers write them atomically
//!   (`skypol_data::io`); the EXR is one part with f32 channels (ZIPS scan lines, lossless), custom
//!   metadata as `string` attributes, written by skypol's own parallel writer ([`exr_write`]) in a
//!   fixed attribute order (same map, same bytes), read with the `exr` crate.
//! * PNG figures ([`figure`]): `radiance.png`, `dop.png`, `aop.png` are the sky disc (pixels = the
//!   colour mapping of the EXR channels, white below the horizon) at offset
//!   [`figure::FigureLayout::disc_origin_px`] on a white RGB canvas of
//!   [`figure::FigureLayout`] `width x height` (larger than the map: margins of 2.4 font units left,
//!   3.9 top, 2.3 bottom, 12 right, font unit `max(n / 32, 11)` px): title (quantity, site,
//!   UTC) and subtitle (model) on top, N/E/S/W outside the disc, zenith-angle rings at 30/60 deg
//!   with labels, sun (circle) and anti-sun (triangle; at the rim when below the horizon), the
//!   colour bar with ticks, numbers and units at the right, and a legend of the marks under it.
//!   The AoP colour is mixed with grey by `min(DoP / 0.5, 1)`
//!   ([`preview::AOP_FULL_COLOUR_DOP`]). The EXR is independent of all of this.
//! * AoP frames ([`aop_frame`]): the EXR's S1, S2, AoP are in the local-meridian basis (default) or,
//!   with `skypol render --aop-frame solar`, in the solar-meridian basis (attributes
//!   `skypol_aop_frame`, `skypol_aop_reference`, `skypol_aop_sign` then say so).
//! * Colormaps ([`colormap`]): viridis from its published table, a cyclic RGB-cosine wheel for AoP,
//!   logarithmic grey tone mapping for radiance.
#![deny(missing_docs)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

pub mod aop_frame;
pub mod colormap;
pub mod error;
pub mod exr_io;
pub mod exr_write;
pub mod figure;
pub mod fisheye;
pub mod header;
pub mod map;
mod map_kernel;
pub mod plot;
pub mod preview;
pub mod products;
mod zlib_runs;

pub use error::RenderError;
pub use exr_io::{CHANNEL_NAMES, decode_exr, encode_exr};
pub use fisheye::Fisheye;
pub use header::MapHeader;
pub use map::{SkyMap, render_sky_map, render_sky_map_with_progress};
pub use preview::{Preview, encode_png, preview_attributes};
pub use products::{EXR_FILE, PREVIEW_FILES, encode_products, encode_products_with};
