//! Sun position: NREL SPA (Reda & Andreas 2004) through the `solar-positioning` crate, and
//! [`SunTrack`], an interpolated track so that a 100 Hz sensor does not call SPA per sample.
//!
//! Conventions: ENU world frame (x east, y north, z up); azimuth from north, clockwise
//! (east = 90 deg), as SPA; zenith angle from +z. Positions are *topocentric and refracted*
//! (SPA's atmospheric refraction with the site's pressure and temperature), i.e. where the sun
//! appears. Time is UTC; inside the crate `t_unix_s` (f64 seconds since 1970-01-01T00:00:00Z).
//! UTC is used as UT1 (|UT1 - UTC| < 0.9 s, i.e. < 0.004 deg of sun motion).

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use chrono::{DateTime, Utc};
use glam::DVec3;
use skypol_polar::dir_from_zenith_azimuth;
use solar_positioning::{Location, RefractionCorrection, SolarPositions};

use crate::error::{SkyError, check_range};

/// An observer on the Earth: position and the air at the site (for refraction and optical depth).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Site {
    /// Geodetic latitude, positive north, radians in `[-pi/2, pi/2]`.
    pub latitude_rad: f64,
    /// Longitude, positive east, radians in `[-pi, pi]`.
    pub longitude_rad: f64,
    /// Height above mean sea level, m in `[-500, 20000]`.
    pub altitude_m: f64,
    /// Air pressure at the site, hPa (= mbar) in `[10, 1100]`.
    pub pressure_hpa: f64,
    /// Air temperature at the site, deg C in `[-100, 60]`.
    pub temperature_c: f64,
}

impl Site {
    /// A validated site. Errors name the parameter, its value and the allowed range.
    pub fn new(
        latitude_rad: f64,
        longitude_rad: f64,
        altitude_m: f64,
        pressure_hpa: f64,
        temperature_c: f64,
    ) -> Result<Self, SkyError> {
        let s = Self { latitude_rad, longitude_rad, altitude_m, pressure_hpa, temperature_c };
        s.validate()?;
        Ok(s)
    }

    /// A site whose pressure and temperature follow the ICAO standard atmosphere at `altitude_m`
    /// (troposphere: T = 15 - 0.0065 h deg C, p = 1013.25 (1 - 2.25577e-5 h)^5.25588 hPa).
    pub fn with_standard_atmosphere(
        latitude_rad: f64,
        longitude_rad: f64,
        altitude_m: f64,
    ) -> Result<Self, SkyError> {
        let h = check_range("altitude_m", altitude_m, -500.0, 20_000.0, "m")?.min(11_000.0);
        let pressure_hpa = 1013.25 * (1.0 - 2.25577e-5 * h).powf(5.25588);
        let temperature_c = 15.0 - 0.0065 * h;
        Self::new(latitude_rad, longitude_rad, altitude_m, pressure_hpa, temperature_c)
    }

    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), SkyError> {
        check_range("latitude_rad", self.latitude_rad, -FRAC_PI_2, FRAC_PI_2, "rad")?;
        check_range("longitude_rad", self.longitude_rad, -PI, PI, "rad")?;
        check_range("altitude_m", self.altitude_m, -500.0, 20_000.0, "m")?;
        check_range("pressure_hpa", self.pressure_hpa, 10.0, 1100.0, "hPa")?;
        check_range("temperature_c", self.temperature_c, -100.0, 60.0, "degC")?;
        Ok(())
    }
}

/// Where the sun appears: refracted topocentric zenith angle and azimuth (from north, clockwise).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SunPosition {
    /// Zenith angle, radians in `[0, pi]`.
    pub zenith_rad: f64,
    /// Azimuth from north, clockwise, radians in `[0, 2 pi)`.
    pub azimuth_rad: f64,
}

impl SunPosition {
    /// A sun position from its zenith angle and azimuth (radians; azimuth is wrapped into
    /// `[0, 2 pi)`). Errors if the zenith angle is outside `[0, pi]` or either is not finite.
    pub fn new(zenith_rad: f64, azimuth_rad: f64) -> Result<Self, SkyError> {
        check_range("sun_zenith_rad", zenith_rad, 0.0, PI, "rad")?;
        check_range("sun_azimuth_rad", azimuth_rad, -1e6, 1e6, "rad")?;
        Ok(Self { zenith_rad, azimuth_rad: azimuth_rad.rem_euclid(TAU) })
    }

    /// The sun position of a world direction toward the sun (need not be normalised; must be
    /// finite and non-zero).
    pub fn from_dir_world(dir: DVec3) -> Result<Self, SkyError> {
        if !dir.is_finite() || dir.length_squared() == 0.0 {
            return Err(SkyError::BadDirection { name: "sun_dir_world", x: dir.x, y: dir.y, z: dir.z });
        }
        Ok(Self::from_unit_dir(dir.normalize()))
    }

    /// As [`Self::from_dir_world`] for a unit vector, without checks.
    pub(crate) fn from_unit_dir(d: DVec3) -> Self {
        let zenith_rad = d.x.hypot(d.y).atan2(d.z);
        let azimuth_rad = if d.x == 0.0 && d.y == 0.0 { 0.0 } else { d.x.atan2(d.y).rem_euclid(TAU) };
        Self { zenith_rad, azimuth_rad: if azimuth_rad >= TAU { 0.0 } else { azimuth_rad } }
    }

    /// Unit vector toward the sun in the ENU world frame.
    pub fn dir_world(&self) -> DVec3 {
        dir_from_zenith_azimuth(self.zenith_rad, self.azimuth_rad)
    }

    /// Elevation above the horizon, `pi/2 - zenith_rad`.
    pub fn elevation_rad(&self) -> f64 {
        FRAC_PI_2 - self.zenith_rad
    }

    /// True when the sun's centre is above the horizon (elevation > 0).
    pub fn is_up(&self) -> bool {
        self.zenith_rad < FRAC_PI_2
    }
}

/// `t_unix_s` (f64 seconds since 1970-01-01T00:00:00Z) as a UTC date-time, to the nanosecond.
pub fn unix_s_to_utc(t_unix_s: f64) -> Result<DateTime<Utc>, SkyError> {
    let bad = |what: &str| SkyError::TimeOutOfRange { t_unix_s, what: what.to_string() };
    // +-2^53 s is far beyond chrono's range; the check keeps the cast below exact.
    if !t_unix_s.is_finite() || t_unix_s.abs() > 9.0e15 {
        return Err(bad("not a representable time"));
    }
    let secs = t_unix_s.floor();
    let nanos = (((t_unix_s - secs) * 1e9).round() as u32).min(999_999_999);
    DateTime::from_timestamp(secs as i64, nanos).ok_or_else(|| bad("outside chrono's date range"))
}

/// A UTC date-time as `t_unix_s` (f64 seconds since 1970-01-01T00:00:00Z).
pub fn utc_to_unix_s(utc: DateTime<Utc>) -> f64 {
    utc.timestamp() as f64 + f64::from(utc.timestamp_subsec_nanos()) * 1e-9
}

/// The sun's refracted topocentric position at `utc` seen from `site`, by NREL SPA.
///
/// `delta_t_s` is TT - UT1 in seconds (about 69 s in the 2020s; `solar_positioning::delta_t`
/// estimates it). Errors: an invalid site, a non-finite Delta T, or a time outside SPA's years
/// -2000..=6000.
pub fn sun_position(site: &Site, utc: DateTime<Utc>, delta_t_s: f64) -> Result<SunPosition, SkyError> {
    site.validate()?;
    check_range("delta_t_s", delta_t_s, -1.0e6, 1.0e6, "s")?;
    let refraction = RefractionCorrection::new(site.pressure_hpa, site.temperature_c)
        .map_err(|e| SkyError::Spa(e.to_string()))?;
    let location =
        Location { latitude: site.latitude_rad.to_degrees(), longitude: site.longitude_rad.to_degrees() };
    let pos = SolarPositions::new()
        .at(&utc, location, site.altitude_m, delta_t_s, Some(refraction))
        .map_err(|e| match e {
            solar_positioning::Error::InvalidDateTime { .. } => {
                SkyError::TimeOutOfRange { t_unix_s: utc_to_unix_s(utc), what: utc.to_rfc3339() }
            }
            other => SkyError::Spa(other.to_string()),
        })?;
    Ok(SunPosition {
        zenith_rad: pos.zenith_angle().to_radians(),
        azimuth_rad: pos.azimuth().to_radians().rem_euclid(TAU),
    })
}

/// [`sun_position`] at `t_unix_s`.
pub fn sun_position_unix(site: &Site, t_unix_s: f64, delta_t_s: f64) -> Result<SunPosition, SkyError> {
    sun_position(site, unix_s_to_utc(t_unix_s)?, delta_t_s)
}

mod track;
pub use track::{SunSource, SunTrack};

#[cfg(test)]
mod tests {
    use super::*;
    use chrono::TimeZone;

    /// Reda & Andreas (2004), NREL/TP-560-34302, Table A4.1: 2003-10-17 12:30:30 local standard
    /// time (UTC-7), 39.742476 N, 105.1786 W, 1830.14 m, 820 mbar, 11 C, Delta T 67 s:
    /// topocentric zenith 50.11162 deg, azimuth 194.34024 deg.
    #[test]
    fn spa_published_case() {
        let site =
            Site::new(39.742476f64.to_radians(), (-105.1786f64).to_radians(), 1830.14, 820.0, 11.0).unwrap();
        let utc = Utc.with_ymd_and_hms(2003, 10, 17, 19, 30, 30).unwrap();
        let p = sun_position(&site, utc, 67.0).unwrap();
        assert!((p.zenith_rad.to_degrees() - 50.11162).abs() < 1e-4, "{}", p.zenith_rad.to_degrees());
        assert!((p.azimuth_rad.to_degrees() - 194.34024).abs() < 1e-4, "{}", p.azimuth_rad.to_degrees());
        assert!((p.elevation_rad().to_degrees() - (90.0 - 50.11162)).abs() < 1e-4);
        // dir_world: azimuth 194 deg is south-south-west: y < 0, x < 0, z = cos(zenith).
        let d = p.dir_world();
        assert!(d.x < 0.0 && d.y < 0.0 && (d.z - p.zenith_rad.cos()).abs() < 1e-15);
        let back = SunPosition::from_dir_world(d).unwrap();
        assert!((back.zenith_rad - p.zenith_rad).abs() < 1e-12);
        assert!((back.azimuth_rad - p.azimuth_rad).abs() < 1e-12);
    }

    #[test]
    fn site_validation_names_the_parameter() {
        let e = Site::new(2.0, 0.0, 0.0, 1013.0, 15.0).unwrap_err();
        assert!(matches!(e, SkyError::OutOfRange { name: "latitude_rad", .. }));
        let e = Site::new(0.0, 0.0, 0.0, -1.0, 15.0).unwrap_err();
        assert!(matches!(e, SkyError::OutOfRange { name: "pressure_hpa", .. }));
        let s = Site::with_standard_atmosphere(0.5, 0.1, 1500.0).unwrap();
        // ICAO standard atmosphere at 1500 m: 845.6 hPa, 5.25 C.
        assert!((s.pressure_hpa - 845.6).abs() < 0.5 && (s.temperature_c - 5.25).abs() < 1e-9);
    }

    #[test]
    fn years_outside_spa_are_rejected() {
        let site = Site::with_standard_atmosphere(0.5, 0.1, 0.0).unwrap();
        let utc = Utc.with_ymd_and_hms(6001, 6, 1, 0, 0, 0).unwrap();
        assert!(matches!(sun_position(&site, utc, 69.0), Err(SkyError::TimeOutOfRange { .. })));
        let utc = Utc.with_ymd_and_hms(-2001, 6, 1, 0, 0, 0).unwrap();
        assert!(matches!(sun_position(&site, utc, 69.0), Err(SkyError::TimeOutOfRange { .. })));
        assert!(unix_s_to_utc(f64::NAN).is_err());
    }

    #[test]
    fn unix_round_trip() {
        let utc = Utc.with_ymd_and_hms(2014, 9, 12, 3, 4, 5).unwrap() + chrono::Duration::milliseconds(250);
        let t = utc_to_unix_s(utc);
        assert_eq!(t, 1_410_491_045.25);
        assert_eq!(unix_s_to_utc(t).unwrap(), utc);
        assert_eq!(
            unix_s_to_utc(-0.5).unwrap(),
            Utc.with_ymd_and_hms(1969, 12, 31, 23, 59, 59).unwrap() + chrono::Duration::milliseconds(500)
        );
    }
}
