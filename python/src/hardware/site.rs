//! Where and when a log was taken, as `skypol heading` and `skypol calibrate --site` take it
//! (`crates/cli/site_arg.rs`): the site `(lat_deg, lon_deg[, alt_m])` with its pressure and
//! temperature, and each row's time from `start_utc` plus `t_s` or from `utc` strings.

use chrono::{DateTime, Utc};
use pyo3::prelude::*;
use skypol_sky::sun::{Site, SunTrack, utc_to_unix_s};

use crate::{bad_input, check_finite, input_error};

/// `--site LAT,LON[,ALT_M]` with `--pressure-hpa` and `--temperature-c` (default: the ICAO
/// standard atmosphere at the altitude).
pub(super) fn site_arg(
    site: &[f64],
    pressure_hpa: Option<f64>,
    temperature_c: Option<f64>,
) -> PyResult<Site> {
    if !(2..=3).contains(&site.len()) {
        return Err(bad_input("site: need (lat_deg, lon_deg[, alt_m]) in degrees (and metres)"));
    }
    let (lat, lon, alt) = (site[0], site[1], site.get(2).copied().unwrap_or(0.0));
    let bad = |e: skypol_sky::error::SkyError| bad_input(format!("site {site:?}: {e}"));
    let std = Site::with_standard_atmosphere(lat.to_radians(), lon.to_radians(), alt).map_err(bad)?;
    Site::new(
        lat.to_radians(),
        lon.to_radians(),
        alt,
        pressure_hpa.unwrap_or(std.pressure_hpa),
        temperature_c.unwrap_or(std.temperature_c),
    )
    .map_err(bad)
}

/// An RFC 3339 time, or a `ValueError` naming `key`.
pub(super) fn parse_time(key: &str, text: &str) -> PyResult<DateTime<Utc>> {
    skypol_sim::scenario::site::parse_utc(key, key, text).map_err(input_error)
}

/// A finite `--delta-t-s`.
pub(super) fn delta_t_arg(delta_t_s: f64) -> PyResult<f64> {
    if delta_t_s.is_finite() {
        Ok(delta_t_s)
    } else {
        Err(bad_input(format!("delta_t_s: {delta_t_s}; need a finite number of seconds")))
    }
}

/// Each of the `n` rows' time, Unix seconds, and the span of the sun track over them, as the CLI
/// computes them: `start_utc` plus `t_s` (`start + t_s`, in this order of operations; the track
/// from `start + min t_s` to `start + (max t_s + 1)`), or the `utc` strings (the track from the
/// first to the last time plus 1 s): `site_arg::row_unix_s` and `site_arg::sun_track`.
pub(super) fn row_times(
    start_utc: Option<&str>,
    utc: Option<&[String]>,
    t_s: Option<&[f64]>,
    n: usize,
) -> PyResult<(Vec<f64>, (f64, f64))> {
    let span = |t: &[f64]| {
        let lo = t.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = t.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    };
    match (start_utc, utc) {
        (Some(s), None) => {
            let t0 = utc_to_unix_s(parse_time("start_utc", s)?);
            let Some(ts) = t_s else {
                return Err(bad_input("start_utc needs t_s (seconds since start_utc per row)"));
            };
            check_finite(ts, 1, "t_s")?;
            let (lo, hi) = span(ts);
            Ok((ts.iter().map(|t| t0 + t).collect(), (t0 + lo, t0 + (hi + 1.0))))
        }
        (None, Some(u)) => {
            if u.len() != n {
                return Err(bad_input(format!("utc: {} values; need {n}, one per row of volts", u.len())));
            }
            let t: Vec<f64> = u
                .iter()
                .enumerate()
                .map(|(i, s)| parse_time(&format!("utc[{i}]"), s).map(utc_to_unix_s))
                .collect::<PyResult<_>>()?;
            let (lo, hi) = span(&t);
            Ok((t, (lo, hi + 1.0)))
        }
        _ => Err(bad_input("the time: give utc=[RFC 3339 per row] or start_utc=T (plus t_s), not both")),
    }
}

/// The SPA sun over `span` (Unix seconds) at `site`.
pub(super) fn sun_track(site: &Site, span: (f64, f64), delta_t_s: f64) -> PyResult<SunTrack> {
    SunTrack::new(site, span.0, span.1, delta_t_s)
        .map_err(|e| bad_input(format!("the sun over the rows' span: {e}")))
}
