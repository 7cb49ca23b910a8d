//! The metadata written with every map (EXR header attributes, as `Text`).

use std::collections::BTreeMap;

/// Projection statement written into every file.
pub const PROJECTION: &str = "equidistant fisheye, zenith at centre, north up, east left \
(as seen looking up); pixel radius = (size/2) * zenith_angle / 90 deg; horizon = inscribed circle";

/// AoP reference statement.
pub const AOP_REFERENCE: &str = "local meridian: the unit vector perpendicular to the view direction, \
in the vertical plane through it, pointing toward the zenith (on the image: toward the centre)";

/// AoP sign statement.
pub const AOP_SIGN: &str = "AoP = atan2(S2, S1)/2 in [-pi/2, pi/2) rad, measured from the meridian toward \
propagation x meridian (propagation = -view); for sky light seen looking up this is counter-clockwise \
on the image (north up, east left), i.e. toward the observer's left when facing the sky; \
S1, S2 are in the same meridian basis; AoP = 0 where DoP = 0";

/// What a map shows: time, place, sun and model (the caller fills it in; it is written as text).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MapHeader {
    /// UTC time, RFC 3339.
    pub time_utc: String,
    /// Site latitude, degrees north.
    pub latitude_deg: f64,
    /// Site longitude, degrees east.
    pub longitude_deg: f64,
    /// Site altitude, metres.
    pub altitude_m: f64,
    /// Sun azimuth, degrees from north, clockwise.
    pub sun_azimuth_deg: f64,
    /// Sun (refracted) zenith angle, degrees.
    pub sun_zenith_deg: f64,
    /// Light-field model and its parameters, free text (e.g. `rayleigh d_max=0.75 rho=0.0279`).
    pub model: String,
    /// Description of the spectral bands integrated into S0..S2.
    pub bands: String,
    /// True when the sun is below the horizon (single scattering gives no skylight).
    pub sun_below_horizon: bool,
    /// Further attributes (name, value).
    pub extra: Vec<(String, String)>,
}

impl MapHeader {
    /// All attributes as (name, value) text, including the fixed statements of projection, AoP
    /// reference and sign, units and channel meanings.
    pub fn attributes(&self) -> BTreeMap<String, String> {
        let mut a = BTreeMap::new();
        let mut put = |k: &str, v: String| {
            a.insert(k.to_string(), v);
        };
        put("skypol_time_utc", self.time_utc.clone());
        put(
            "skypol_site",
            format!(
                "latitude {:.6} deg N, longitude {:.6} deg E, altitude {} m",
                self.latitude_deg, self.longitude_deg, self.altitude_m
            ),
        );
        put("skypol_latitude_deg", format!("{}", self.latitude_deg));
        put("skypol_longitude_deg", format!("{}", self.longitude_deg));
        put("skypol_altitude_m", format!("{}", self.altitude_m));
        put("skypol_sun_azimuth_deg", format!("{:.6}", self.sun_azimuth_deg));
        put("skypol_sun_zenith_deg", format!("{:.6}", self.sun_zenith_deg));
        put(
            "skypol_sun_below_horizon",
            if self.sun_below_horizon {
                "true: the single-scatter model has no skylight; S0 = S1 = S2 = 0, DoP = 0 above the horizon"
                    .to_string()
            } else {
                "false".to_string()
            },
        );
        put("skypol_model", self.model.clone());
        put("skypol_bands", self.bands.clone());
        put("skypol_projection", PROJECTION.to_string());
        put("skypol_aop_reference", AOP_REFERENCE.to_string());
        put("skypol_aop_sign", AOP_SIGN.to_string());
        put(
            "skypol_units",
            "S0, S1, S2: band-integrated spectral radiance sum_b S_b(lambda_b) w_b, W m^-2 sr^-1; \
DoP: 1 (sqrt(S1^2+S2^2+S3^2)/S0); AoP: rad; below the horizon: NaN"
                .to_string(),
        );
        put("skypol_frame", "ENU world frame; azimuth from north, clockwise (east = 90 deg)".to_string());
        for (k, v) in &self.extra {
            put(k, v.clone());
        }
        a
    }
}
