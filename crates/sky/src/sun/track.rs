//! [`SunTrack`]: the sun over a time span, sampled with SPA and interpolated, and [`SunSource`].
//!
//! Method: nodes every `step_s` (default 60 s) over `[t0, t1]`; at each node the unit vector to
//! the sun and its time derivative (central difference over +-1 s, three SPA calls per node);
//! between nodes a cubic Hermite interpolant of the 3-D unit vector, renormalised. Working on the
//! vector avoids the azimuth wrap and the pole at the zenith. The sun direction turns at most
//! ~7.3e-5 rad/s (Earth's rotation), so the Hermite error (h omega)^4 / 384 is ~5e-12 rad at
//! 60 s; refraction near the horizon is the curviest part and is still far below 1e-4 deg at
//! 60 s steps. The exception is SPA's refraction cut-off (no refraction below an apparent
//! elevation of about -0.83 deg), a jump of ~0.5 deg that the interpolant smooths over within one
//! step: there the sun is below the horizon and the sky models give no skylight.

use glam::DVec3;

use super::{Site, SunPosition, sun_position_unix};
use crate::error::SkyError;

/// Default node spacing of a [`SunTrack`], seconds.
pub const DEFAULT_TRACK_STEP_S: f64 = 60.0;

/// Half-width of the central difference used for node derivatives, seconds.
const DERIV_DT_S: f64 = 1.0;

/// The sun over `[t0_unix_s, t1_unix_s]`, interpolated between SPA nodes (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct SunTrack {
    site: Site,
    delta_t_s: f64,
    t0_unix_s: f64,
    step_s: f64,
    /// Unit vector toward the sun at each node.
    dirs: Vec<DVec3>,
    /// Time derivative of the unit vector at each node, 1/s.
    rates: Vec<DVec3>,
}

impl SunTrack {
    /// A track with the default node spacing (`DEFAULT_TRACK_STEP_S`, 60 s).
    pub fn new(site: &Site, t0_unix_s: f64, t1_unix_s: f64, delta_t_s: f64) -> Result<Self, SkyError> {
        Self::with_step(site, t0_unix_s, t1_unix_s, delta_t_s, DEFAULT_TRACK_STEP_S)
    }

    /// A track with nodes at most `max_step_s` apart (1 s to 3600 s).
    pub fn with_step(
        site: &Site,
        t0_unix_s: f64,
        t1_unix_s: f64,
        delta_t_s: f64,
        max_step_s: f64,
    ) -> Result<Self, SkyError> {
        site.validate()?;
        crate::error::check_range("max_step_s", max_step_s, 1.0, 3600.0, "s")?;
        if !(t0_unix_s.is_finite() && t1_unix_s.is_finite() && t1_unix_s > t0_unix_s) {
            return Err(SkyError::BadTimeSpan { t0_unix_s, t1_unix_s });
        }
        let n_steps = ((t1_unix_s - t0_unix_s) / max_step_s).ceil().max(1.0);
        if n_steps > 1.0e7 {
            return Err(SkyError::OutOfRange {
                name: "sun_track_span_s",
                value: t1_unix_s - t0_unix_s,
                min: 0.0,
                max: 1.0e7 * max_step_s,
                unit: "s",
            });
        }
        let n_steps = n_steps as usize;
        let step_s = (t1_unix_s - t0_unix_s) / n_steps as f64;
        let mut dirs = Vec::with_capacity(n_steps + 1);
        let mut rates = Vec::with_capacity(n_steps + 1);
        for k in 0..=n_steps {
            let t = if k == n_steps { t1_unix_s } else { t0_unix_s + k as f64 * step_s };
            let d = sun_position_unix(site, t, delta_t_s)?.dir_world();
            let dm = sun_position_unix(site, t - DERIV_DT_S, delta_t_s)?.dir_world();
            let dp = sun_position_unix(site, t + DERIV_DT_S, delta_t_s)?.dir_world();
            dirs.push(d);
            rates.push((dp - dm) / (2.0 * DERIV_DT_S));
        }
        Ok(Self { site: *site, delta_t_s, t0_unix_s, step_s, dirs, rates })
    }

    /// Start of the span (s since the Unix epoch).
    pub fn t0_unix_s(&self) -> f64 {
        self.t0_unix_s
    }

    /// End of the span (s since the Unix epoch).
    pub fn t1_unix_s(&self) -> f64 {
        self.t0_unix_s + self.step_s * (self.dirs.len() - 1) as f64
    }

    /// Node spacing actually used (s).
    pub fn step_s(&self) -> f64 {
        self.step_s
    }

    /// The site the track was computed for.
    pub fn site(&self) -> &Site {
        &self.site
    }

    /// Delta T (TT - UT1, s) the track was computed with.
    pub fn delta_t_s(&self) -> f64 {
        self.delta_t_s
    }

    /// Unit vector toward the sun at `t_unix_s`. Inside the span: the interpolant. Outside it: a
    /// direct SPA evaluation (slower); should that fail (a time outside SPA's years), the nearest
    /// end of the span.
    pub fn dir_at(&self, t_unix_s: f64) -> DVec3 {
        let n_steps = self.dirs.len() - 1;
        let u = (t_unix_s - self.t0_unix_s) / self.step_s;
        if !(u >= 0.0 && u <= n_steps as f64) {
            if let Ok(p) = sun_position_unix(&self.site, t_unix_s, self.delta_t_s) {
                return p.dir_world();
            }
            return if u > 0.0 { self.dirs[n_steps] } else { self.dirs[0] };
        }
        let k = (u.floor() as usize).min(n_steps - 1);
        let s = u - k as f64;
        // Cubic Hermite basis on [0, 1].
        let s2 = s * s;
        let s3 = s2 * s;
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        let p = self.dirs[k] * h00
            + self.rates[k] * (h10 * self.step_s)
            + self.dirs[k + 1] * h01
            + self.rates[k + 1] * (h11 * self.step_s);
        p.normalize()
    }

    /// The sun position at `t_unix_s` (see [`Self::dir_at`]).
    pub fn at(&self, t_unix_s: f64) -> SunPosition {
        SunPosition::from_unit_dir(self.dir_at(t_unix_s))
    }
}

/// Where a sky model takes its sun from.
#[derive(Clone, Debug, PartialEq)]
pub enum SunSource {
    /// The same sun at all times (renders, lab studies, tests).
    Fixed(SunPosition),
    /// The sun moving along an SPA track.
    Track(SunTrack),
}

impl SunSource {
    /// The sun position at `t_unix_s`.
    pub fn at(&self, t_unix_s: f64) -> SunPosition {
        match self {
            Self::Fixed(p) => *p,
            Self::Track(tr) => tr.at(t_unix_s),
        }
    }

    /// Unit vector toward the sun at `t_unix_s` (world ENU).
    pub fn dir_at(&self, t_unix_s: f64) -> DVec3 {
        match self {
            Self::Fixed(p) => p.dir_world(),
            Self::Track(tr) => tr.dir_at(t_unix_s),
        }
    }
}

impl From<SunPosition> for SunSource {
    fn from(p: SunPosition) -> Self {
        Self::Fixed(p)
    }
}

impl From<SunTrack> for SunSource {
    fn from(t: SunTrack) -> Self {
        Self::Track(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn angle_between(a: DVec3, b: DVec3) -> f64 {
        a.cross(b).length().atan2(a.dot(b))
    }

    /// The interpolated track agrees with direct SPA to 1e-4 deg at random times, over a span
    /// that includes sunrise (checked where the sun is above -0.5 deg, i.e. away from SPA's
    /// refraction cut-off) at a mid-latitude and a high-latitude site.
    #[test]
    fn track_matches_direct_spa() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for (lat_deg, lon_deg) in [(28.2_f64, 112.9_f64), (69.6, 18.9)] {
            let site =
                Site::with_standard_atmosphere(lat_deg.to_radians(), lon_deg.to_radians(), 50.0).unwrap();
            // 2014-06-21 00:00 UTC + 10 h.
            let t0 = 1_403_308_800.0;
            let t1 = t0 + 10.0 * 3600.0;
            let tr = SunTrack::new(&site, t0, t1, 69.0).unwrap();
            let mut worst: f64 = 0.0;
            let mut checked = 0;
            for _ in 0..300 {
                let t = rng.random_range(t0..t1);
                let direct = sun_position_unix(&site, t, 69.0).unwrap();
                if direct.elevation_rad() < (-0.5f64).to_radians() {
                    continue;
                }
                checked += 1;
                worst = worst.max(angle_between(direct.dir_world(), tr.dir_at(t)));
            }
            assert!(checked > 100);
            assert!(worst.to_degrees() < 1e-4, "worst {} deg at lat {lat_deg}", worst.to_degrees());
            // At the nodes the track is SPA itself (up to rounding).
            let p = tr.at(t0);
            let q = sun_position_unix(&site, t0, 69.0).unwrap();
            assert!((p.zenith_rad - q.zenith_rad).abs() < 1e-12);
            // Outside the span: direct SPA.
            let out = tr.dir_at(t1 + 5000.0);
            let d = sun_position_unix(&site, t1 + 5000.0, 69.0).unwrap().dir_world();
            assert!(angle_between(out, d) < 1e-12);
        }
    }

    #[test]
    fn bad_spans_are_rejected() {
        let site = Site::with_standard_atmosphere(0.5, 0.1, 0.0).unwrap();
        assert!(matches!(SunTrack::new(&site, 10.0, 10.0, 69.0), Err(SkyError::BadTimeSpan { .. })));
        assert!(matches!(SunTrack::new(&site, f64::NAN, 10.0, 69.0), Err(SkyError::BadTimeSpan { .. })));
    }

    #[test]
    fn fixed_source_is_constant() {
        let p = SunPosition::new(0.5, 1.0).unwrap();
        let s = SunSource::from(p);
        assert_eq!(s.at(0.0), p);
        assert_eq!(s.at(1e9), p);
        assert!((s.dir_at(3.0) - p.dir_world()).length() < 1e-15);
    }
}
