//! The `[atmosphere]` section: the atmosphere of the radiative-transfer sky (`sky.model = "vrt"`).
//!
//! ```toml
//! [sky]
//! model = "vrt"
//!
//! [atmosphere]
//! ground_albedo = 0.2        # Lambertian, [0, 1]; one value or one per band
//! aerosol = "continental"    # "none" | "continental" | "maritime" | "urban" | "desert" (OPAC types)
//! aod_550 = 0.2              # aerosol optical depth at 550 nm, [0, 5]; required with an aerosol
//! angstrom = 1.3             # optional: band AOD = aod_550 (lambda/550)^-angstrom, [-1, 4]
//!                            # (default: the spectral dependence of the Mie extinction)
//! aerosol_scale_height_m = 2000.0  # optional, [100, 20000]; default: the preset's (OPAC)
//! relative_humidity = 80.0   # optional, percent, [0, 99]; default 0 (dry particles): OPAC
//!                            # hygroscopic growth of the water-soluble and sea-salt components
//! streams = 8                # Gauss nodes per hemisphere, 2..=32 (>= 4 with particles)
//! layers = 8                 # 1..=64: the molecules and each aerosol in this many layers of
//!                            # equal optical depth (the vertical resolution of a particle
//!                            # sky, whose cost grows with it; docs/PHYSICS.md sec. 6.8)
//! single_scatter_correction = "tms"  # "tms" | "none": TMS correction of the delta-M truncated
//!                            # particle sky near the sun (no effect on a molecular sky)
//! vector_terms = 8           # 2..=64: Fourier terms 0..=8 with polarized multiple scattering,
//!                            # the higher ones scalar with single-scattered Q, U (64: exact
//!                            # vector transfer; no effect on a molecular sky)
//! view_nodes = 64            # 16..=256: exact view zenith angles of the radiance table
//!                            # (4-point Lagrange between them; docs/PHYSICS.md sec. 5.4)
//!
//! [atmosphere.cloud_deck]    # optional: a uniform water-cloud deck in the same transfer
//! base_m = 800.0             # above the ground, >= 0
//! top_m = 1800.0             # above the ground, > base_m, <= 20000
//! optical_thickness = 20.0   # at 550 nm, [0, 200]
//! effective_radius_um = 10.0 # droplets (gamma distribution, v_eff = 0.1), [2, 20]
//! ```
//!
//! Validated into [`RtSkyParams`] (crates/sky `sky_rt`); errors name the key. The physics:
//! docs/PHYSICS.md sec. 6.8-6.11.

use std::ops::RangeInclusive;

use serde::{Deserialize, Serialize};
use skypol_sky::sky_rt::{
    AerosolParams, CloudDeck, LAYERS_DEFAULT, RtSkyParams, SingleScatterCorrection, VECTOR_TERMS_DEFAULT,
    VIEW_NODES_DEFAULT,
};

use super::site::check_range;
use skypol_data::InputError;

/// The aerosol models: none, or an OPAC preset (`skypol_rt::aerosol`).
pub const AEROSOLS: &[&str] = &["none", "continental", "maritime", "urban", "desert"];

/// A ground albedo: one value for all bands or one per band.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Albedo {
    /// the same for every band
    One(f64),
    /// one per band
    PerBand(Vec<f64>),
}

/// The `[atmosphere]` section (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AtmosphereConfig {
    /// Lambertian ground albedo, [0, 1].
    pub ground_albedo: Albedo,
    /// Aerosol model: one of [`AEROSOLS`].
    pub aerosol: String,
    /// Aerosol optical depth at 550 nm (required with an aerosol).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub aod_550: Option<f64>,
    /// Angstrom exponent of the band optical depths (default: from the Mie extinction).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub angstrom: Option<f64>,
    /// Scale height of the aerosol extinction, m (default: the preset's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub aerosol_scale_height_m: Option<f64>,
    /// Relative humidity of the aerosol, percent in [0, 99] (default 0: dry). Left out of
    /// serialisations when absent or 0, so a scenario that omits it keeps its hash, and one
    /// that writes 0 (the same sky) has the same hash.
    #[serde(skip_serializing_if = "is_dry")]
    pub relative_humidity: Option<f64>,
    /// Gauss nodes per hemisphere, 2..=32.
    pub streams: usize,
    /// Layers of equal optical depth of the molecules and of each aerosol, 1..=64
    /// ([`RtSkyParams::layers`]). Always written, so every scenario with an `[atmosphere]`
    /// table got a new hash when it was added (the particle sky's layering changed with it;
    /// a molecular or deck-only sky gives the same results as before under its new hash).
    pub layers: usize,
    /// Single-scatter correction of the truncated particle sky: one of
    /// [`SingleScatterCorrection::NAMES`] ("tms" default).
    pub single_scatter_correction: String,
    /// Fourier terms with polarized multiple scattering, 2..=64 ([`RtSkyParams::vector_terms`]).
    pub vector_terms: usize,
    /// Exact view zenith angles of the radiance table, 16..=256 ([`RtSkyParams::view_nodes`]).
    /// Left out of serialisations at the default, so a scenario that omits it or writes the
    /// default (the same sky) keeps its hash.
    #[serde(skip_serializing_if = "is_default_view_nodes")]
    pub view_nodes: usize,
    /// A uniform water-cloud deck.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cloud_deck: Option<CloudDeckConfig>,
}

/// The `[atmosphere.cloud_deck]` table (heights above the ground).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CloudDeckConfig {
    /// cloud base above the ground, m
    pub base_m: f64,
    /// cloud top above the ground, m
    pub top_m: f64,
    /// optical thickness at 550 nm
    pub optical_thickness: f64,
    /// droplet effective radius, um
    pub effective_radius_um: f64,
}

impl Default for AtmosphereConfig {
    fn default() -> Self {
        Self {
            ground_albedo: Albedo::One(0.2),
            aerosol: "none".to_string(),
            aod_550: None,
            angstrom: None,
            aerosol_scale_height_m: None,
            relative_humidity: None,
            streams: 8,
            layers: LAYERS_DEFAULT,
            single_scatter_correction: "tms".to_string(),
            vector_terms: VECTOR_TERMS_DEFAULT,
            view_nodes: VIEW_NODES_DEFAULT,
            cloud_deck: None,
        }
    }
}

/// No humidity given, or 0 % (the dry default): not serialised.
fn is_dry(rh: &Option<f64>) -> bool {
    rh.is_none_or(|v| v == 0.0)
}

fn is_default_view_nodes(n: &usize) -> bool {
    *n == VIEW_NODES_DEFAULT
}

/// An integer key in `allowed`, else the error "an integer in a..=b (what)".
fn check_count(
    source: &str,
    key: &str,
    value: usize,
    allowed: RangeInclusive<usize>,
    what: &str,
) -> Result<(), InputError> {
    if allowed.contains(&value) {
        Ok(())
    } else {
        let (lo, hi) = (allowed.start(), allowed.end());
        Err(InputError::new(source, key, value, format!("an integer in {lo}..={hi} ({what})")))
    }
}

/// The closest allowed name to `written` when it looks like a typo (Levenshtein distance at most
/// a third of its length).
fn did_you_mean(written: &str, allowed: &[&str]) -> String {
    allowed
        .iter()
        .map(|n| (strsim::levenshtein(n, written), *n))
        .min_by_key(|(d, _)| *d)
        .filter(|(d, _)| *d > 0 && d * 3 <= written.len().max(3))
        .map_or_else(String::new, |(_, n)| format!("; did you mean `{n}`?"))
}

impl AtmosphereConfig {
    /// The RT sky's parameters, validated (keys `atmosphere.*`).
    pub fn params(&self, source: &str) -> Result<RtSkyParams, InputError> {
        let albedo = match &self.ground_albedo {
            Albedo::One(a) => vec![*a],
            Albedo::PerBand(v) => v.clone(),
        };
        if albedo.is_empty() {
            return Err(InputError::new(
                source,
                "atmosphere.ground_albedo",
                "[]",
                "one value or one per band, each in [0, 1]",
            ));
        }
        for (i, a) in albedo.iter().enumerate() {
            let key = match self.ground_albedo {
                Albedo::One(_) => "atmosphere.ground_albedo".to_string(),
                Albedo::PerBand(_) => format!("atmosphere.ground_albedo[{i}]"),
            };
            check_range(source, &key, *a, 0.0, 1.0, "(Lambertian reflectance)")?;
        }
        if !AEROSOLS.contains(&self.aerosol.as_str()) {
            return Err(InputError::new(
                source,
                "atmosphere.aerosol",
                format!("\"{}\"", self.aerosol),
                format!("one of {AEROSOLS:?}{}", did_you_mean(&self.aerosol, AEROSOLS)),
            ));
        }
        check_count(
            source,
            "atmosphere.streams",
            self.streams,
            RtSkyParams::STREAMS,
            "Gauss nodes per hemisphere",
        )?;
        check_count(
            source,
            "atmosphere.layers",
            self.layers,
            RtSkyParams::LAYERS,
            "layers of equal optical depth of the molecules and of each aerosol, which also gets two thin layers near the ground",
        )?;
        let correction = SingleScatterCorrection::from_name(&self.single_scatter_correction).ok_or_else(|| {
            let names = SingleScatterCorrection::NAMES;
            InputError::new(
                source,
                "atmosphere.single_scatter_correction",
                format!("\"{}\"", self.single_scatter_correction),
                format!(
                    "one of {names:?} (TMS correction of the delta-M truncated particle sky near the sun, or none){}",
                    did_you_mean(&self.single_scatter_correction, names)
                ),
            )
        })?;
        check_count(
            source,
            "atmosphere.vector_terms",
            self.vector_terms,
            RtSkyParams::VECTOR_TERMS,
            "Fourier terms with polarized multiple scattering; 64: all of them",
        )?;
        check_count(
            source,
            "atmosphere.view_nodes",
            self.view_nodes,
            RtSkyParams::VIEW_NODES,
            "exact view zenith angles of the radiance table",
        )?;
        let aerosol = self.aerosol_params(source)?;
        let cloud_deck = match &self.cloud_deck {
            Some(d) => Some(d.deck(source)?),
            None => None,
        };
        if (aerosol.is_some() || cloud_deck.is_some()) && self.streams < 4 {
            return Err(InputError::new(
                source,
                "atmosphere.streams",
                self.streams,
                "at least 4 with an aerosol or a cloud deck (the delta-M truncated phase matrix keeps 2 x streams terms; 8 or more recommended)",
            ));
        }
        Ok(RtSkyParams {
            ground_albedo: albedo,
            streams: self.streams,
            layers: self.layers,
            aerosol,
            cloud_deck,
            single_scatter_correction: correction,
            vector_terms: self.vector_terms,
            view_nodes: self.view_nodes,
            ..RtSkyParams::default()
        })
    }

    /// The aerosol of the section (None for "none"), checked.
    fn aerosol_params(&self, source: &str) -> Result<Option<AerosolParams>, InputError> {
        let given = [
            ("atmosphere.aod_550", self.aod_550),
            ("atmosphere.angstrom", self.angstrom),
            ("atmosphere.aerosol_scale_height_m", self.aerosol_scale_height_m),
            ("atmosphere.relative_humidity", self.relative_humidity),
        ];
        if self.aerosol == "none" {
            if let Some((key, Some(v))) = given.iter().find(|(_, v)| v.is_some()) {
                return Err(InputError::new(
                    source,
                    *key,
                    v,
                    "only used with an aerosol (aerosol is \"none\")",
                ));
            }
            return Ok(None);
        }
        let Some(aod) = self.aod_550 else {
            return Err(InputError::new(
                source,
                "atmosphere.aod_550",
                "(missing)",
                format!(
                    "required with aerosol = \"{}\": the optical depth at 550 nm, in [0, 5]",
                    self.aerosol
                ),
            ));
        };
        check_range(source, "atmosphere.aod_550", aod, 0.0, 5.0, "")?;
        if let Some(a) = self.angstrom {
            check_range(source, "atmosphere.angstrom", a, -1.0, 4.0, "")?;
        }
        if let Some(h) = self.aerosol_scale_height_m {
            check_range(source, "atmosphere.aerosol_scale_height_m", h, 100.0, 20_000.0, "m")?;
        }
        let rh = match self.relative_humidity {
            Some(rh) => check_range(
                source,
                "atmosphere.relative_humidity",
                rh,
                0.0,
                AerosolParams::MAX_RELATIVE_HUMIDITY_PCT,
                "% (OPAC tabulates hygroscopic growth up to 99 %)",
            )?,
            None => 0.0,
        };
        Ok(Some(AerosolParams {
            preset: self.aerosol.clone(),
            aod_550: aod,
            angstrom: self.angstrom,
            scale_height_m: self.aerosol_scale_height_m,
            relative_humidity_pct: rh,
        }))
    }
}

impl CloudDeckConfig {
    /// The deck, checked (keys `atmosphere.cloud_deck.*`).
    pub fn deck(&self, source: &str) -> Result<CloudDeck, InputError> {
        let k = |name: &str| format!("atmosphere.cloud_deck.{name}");
        if !(self.base_m.is_finite() && self.base_m >= 0.0) {
            return Err(InputError::new(
                source,
                k("base_m"),
                self.base_m,
                "must be >= 0 m (height above the ground; a deck cannot be below the ground)",
            ));
        }
        check_range(source, &k("top_m"), self.top_m, 0.0, 20_000.0, "m")?;
        if self.top_m <= self.base_m {
            return Err(InputError::new(
                source,
                k("top_m"),
                self.top_m,
                format!("must be above base_m = {} m", self.base_m),
            ));
        }
        check_range(source, &k("optical_thickness"), self.optical_thickness, 0.0, 200.0, "")?;
        check_range(source, &k("effective_radius_um"), self.effective_radius_um, 2.0, 20.0, "um")?;
        Ok(CloudDeck {
            base_m: self.base_m,
            top_m: self.top_m,
            optical_thickness: self.optical_thickness,
            effective_radius_um: self.effective_radius_um,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(t: &str) -> AtmosphereConfig {
        toml::from_str(t).unwrap()
    }

    #[test]
    fn bad_values_name_the_key() {
        assert!(parse("").params("f").is_ok());
        let e = parse("ground_albedo = 1.5").params("f").unwrap_err();
        assert_eq!(e.key, "atmosphere.ground_albedo");
        let e = parse("ground_albedo = [0.1, -0.2]").params("f").unwrap_err();
        assert_eq!((e.key.as_str(), e.value.as_str()), ("atmosphere.ground_albedo[1]", "-0.2"));
        let e = parse("aerosol = \"urbn\"").params("f").unwrap_err();
        assert_eq!(e.key, "atmosphere.aerosol");
        assert!(e.allowed.contains("did you mean `urban`?"), "{e}");
        let e = parse("streams = 1").params("f").unwrap_err();
        assert_eq!(e.key, "atmosphere.streams");
        let e = parse("single_scatter_correction = \"tmss\"").params("f").unwrap_err();
        assert_eq!((e.key.as_str(), e.value.as_str()), ("atmosphere.single_scatter_correction", "\"tmss\""));
        assert!(
            e.allowed.contains("[\"tms\", \"none\"]") && e.allowed.contains("did you mean `tms`?"),
            "{e}"
        );
        assert_eq!(parse("").params("f").unwrap().single_scatter_correction, SingleScatterCorrection::Tms);
        let p = parse("single_scatter_correction = \"none\"").params("f").unwrap();
        assert_eq!(p.single_scatter_correction, SingleScatterCorrection::None);
        assert_eq!(parse("").params("f").unwrap().layers, LAYERS_DEFAULT);
        assert_eq!(parse("layers = 4").params("f").unwrap().layers, 4);
        for bad in ["layers = 0", "layers = 65"] {
            let e = parse(bad).params("f").unwrap_err();
            assert_eq!(e.key, "atmosphere.layers", "{bad}");
            assert!(e.allowed.contains("1..=64") && e.allowed.contains("equal optical depth"), "{e}");
        }
        assert_eq!(parse("").params("f").unwrap().vector_terms, VECTOR_TERMS_DEFAULT);
        assert_eq!(parse("vector_terms = 64").params("f").unwrap().vector_terms, 64);
        for bad in ["vector_terms = 1", "vector_terms = 65"] {
            let e = parse(bad).params("f").unwrap_err();
            assert_eq!(e.key, "atmosphere.vector_terms", "{bad}");
            assert!(e.allowed.contains("2..=64"), "{e}");
        }
        assert_eq!(parse("").params("f").unwrap().view_nodes, VIEW_NODES_DEFAULT);
        assert_eq!(parse("view_nodes = 32").params("f").unwrap().view_nodes, 32);
        for bad in ["view_nodes = 15", "view_nodes = 257"] {
            let e = parse(bad).params("f").unwrap_err();
            assert_eq!(e.key, "atmosphere.view_nodes", "{bad}");
            assert!(e.allowed.contains("16..=256"), "{e}");
        }
        assert!(toml::from_str::<AtmosphereConfig>("albedo = 0.3").is_err());
        let p = parse("ground_albedo = [0.1, 0.2]\nstreams = 6").params("f").unwrap();
        assert_eq!(p.ground_albedo, vec![0.1, 0.2]);
        assert_eq!(p.streams, 6);
    }

    #[test]
    fn aerosol_and_cloud_deck_keys() {
        let p = parse("aerosol = \"maritime\"\naod_550 = 0.1\nangstrom = 0.5").params("f").unwrap();
        let a = p.aerosol.unwrap();
        assert_eq!((a.preset.as_str(), a.aod_550, a.angstrom), ("maritime", 0.1, Some(0.5)));
        for (text, key) in [
            ("aerosol = \"urban\"", "atmosphere.aod_550"),
            ("aerosol = \"urban\"\naod_550 = -0.1", "atmosphere.aod_550"),
            ("aerosol = \"urban\"\naod_550 = 0.1\nangstrom = 9.0", "atmosphere.angstrom"),
            (
                "aerosol = \"desert\"\naod_550 = 0.1\naerosol_scale_height_m = 10.0",
                "atmosphere.aerosol_scale_height_m",
            ),
            ("aod_550 = 0.2", "atmosphere.aod_550"),
            ("aerosol = \"urban\"\naod_550 = 0.1\nstreams = 3", "atmosphere.streams"),
        ] {
            assert_eq!(parse(text).params("f").unwrap_err().key, key, "{text}");
        }
        let deck = |b: f64, t: f64, tau: f64, r: f64| {
            format!(
                "[cloud_deck]\nbase_m = {b:?}\ntop_m = {t:?}\noptical_thickness = {tau:?}\neffective_radius_um = {r:?}\n"
            )
        };
        assert!(parse(&deck(500.0, 1500.0, 20.0, 10.0)).params("f").unwrap().cloud_deck.is_some());
        for (text, key) in [
            (deck(-10.0, 1500.0, 20.0, 10.0), "atmosphere.cloud_deck.base_m"),
            (deck(1500.0, 1500.0, 20.0, 10.0), "atmosphere.cloud_deck.top_m"),
            (deck(500.0, 1500.0, -1.0, 10.0), "atmosphere.cloud_deck.optical_thickness"),
            (deck(500.0, 1500.0, 20.0, 50.0), "atmosphere.cloud_deck.effective_radius_um"),
        ] {
            assert_eq!(parse(&text).params("f").unwrap_err().key, key, "{text}");
        }
        assert!(toml::from_str::<AtmosphereConfig>("[cloud_deck]\nbase = 1.0").is_err());
    }

    #[test]
    fn relative_humidity_key() {
        let base = "aerosol = \"maritime\"\naod_550 = 0.1\n";
        let rh = |text: &str| parse(text).params("f").unwrap().aerosol.unwrap().relative_humidity_pct;
        assert_eq!(rh(base), 0.0);
        assert_eq!(rh(&format!("{base}relative_humidity = 80.0")), 80.0);
        assert_eq!(rh(&format!("{base}relative_humidity = 99")), 99.0);
        for bad in ["-1.0", "99.5", "100", "nan", "inf"] {
            let e = parse(&format!("{base}relative_humidity = {bad}")).params("f").unwrap_err();
            assert_eq!(e.key, "atmosphere.relative_humidity", "{bad}");
            assert!(e.allowed.contains("[0, 99]"), "{bad}: {e}");
        }
        // only with an aerosol
        let e = parse("relative_humidity = 50.0").params("f").unwrap_err();
        assert_eq!(e.key, "atmosphere.relative_humidity");
        assert!(e.allowed.contains("only used with an aerosol"), "{e}");
    }

    /// A key left out of serialisations at its default: a scenario that omits it and one that
    /// writes `default_line` serialise alike and share the hash; `other_line` is written (as
    /// `other_json`), changes the hash and reads back: the atmosphere it gives is returned.
    fn assert_default_keeps_the_hash(
        key: &str,
        default_line: &str,
        other_line: &str,
        other_json: &str,
    ) -> AtmosphereConfig {
        use crate::scenario::Scenario;
        use crate::sweep::scenario_hash;
        let text = "[site]\nlatitude_deg = 28.2\nlongitude_deg = 112.9\nstart_utc = \"2024-06-21T04:00:00Z\"\n\
                    [sky]\nmodel = \"vrt\"\nbands = \"single-550\"\n\
                    [atmosphere]\naerosol = \"continental\"\naod_550 = 0.2\n";
        let with = |line: &str| format!("{text}{line}\n");
        let hash = |t: &str| scenario_hash(&Scenario::parse(t, "t.toml").unwrap());
        let json = |t: &str| serde_json::to_string(&Scenario::parse(t, "t.toml").unwrap()).unwrap();
        assert!(!json(text).contains(key));
        assert_eq!(json(&with(default_line)), json(text));
        assert_eq!(hash(&with(default_line)), hash(text));
        assert!(json(&with(other_line)).contains(other_json), "{}", json(&with(other_line)));
        assert_ne!(hash(&with(other_line)), hash(text));
        // the serialised scenario reads back to the same atmosphere
        let other = Scenario::parse(&with(other_line), "t.toml").unwrap();
        toml::from_str(&toml::to_string(other.atmosphere.as_ref().unwrap()).unwrap()).unwrap()
    }

    /// `relative_humidity`: omitted or 0 (dry) it is not written; 70 % is.
    #[test]
    fn relative_humidity_keeps_the_hash_of_dry_scenarios() {
        let back = assert_default_keeps_the_hash(
            "relative_humidity",
            "relative_humidity = 0.0",
            "relative_humidity = 70.0",
            "\"relative_humidity\":70.0",
        );
        assert_eq!(back.relative_humidity, Some(70.0));
    }

    /// `layers` is always written, at its default too (the particle sky's layering changed
    /// with the key, so the hash of a scenario with an `[atmosphere]` table changed with it).
    #[test]
    fn layers_is_always_written() {
        use crate::scenario::Scenario;
        let text = "[site]\nlatitude_deg = 28.2\nlongitude_deg = 112.9\nstart_utc = \"2024-06-21T04:00:00Z\"\n\
                    [sky]\nmodel = \"vrt\"\nbands = \"single-550\"\n[atmosphere]\n";
        let json = serde_json::to_string(&Scenario::parse(text, "t.toml").unwrap()).unwrap();
        assert!(json.contains("\"layers\":8"), "{json}");
        let json = serde_json::to_string(&Scenario::parse(&format!("{text}layers = 5\n"), "t.toml").unwrap())
            .unwrap();
        assert!(json.contains("\"layers\":5"), "{json}");
    }

    /// `view_nodes`: omitted or at the default 64 it is not written; 128 is.
    #[test]
    fn view_nodes_keeps_the_hash_at_its_default() {
        let back = assert_default_keeps_the_hash(
            "view_nodes",
            "view_nodes = 64",
            "view_nodes = 128",
            "\"view_nodes\":128",
        );
        assert_eq!(back.view_nodes, 128);
    }

    #[test]
    fn scenario_with_the_vrt_sky() {
        use crate::scenario::Scenario;
        use skypol_polar::DVec3;
        let text = "[site]\nlatitude_deg = 28.2\nlongitude_deg = 112.9\nstart_utc = \"2024-06-21T04:00:00Z\"\n\
                    [sky]\nmodel = \"vrt\"\nbands = \"single-550\"\n[atmosphere]\nground_albedo = 0.3\nstreams = 6\n";
        let sc = Scenario::parse(text, "t.toml").unwrap();
        sc.validate("t.toml").unwrap();
        let (field, _, t0) = sc.sky.build_for_site(&sc.site, 0.0, "t.toml").unwrap();
        let mut s = vec![skypol_polar::DVec4::ZERO; field.bands().len()];
        field.eval(t0, DVec3::Z, &mut s);
        let dop = (s[0].y * s[0].y + s[0].z * s[0].z).sqrt() / s[0].x;
        assert!(s[0].x > 0.0 && dop > 0.0 && dop < 1.0, "{s:?}");
        // [atmosphere] with another model, and a bad key, are named
        let e =
            Scenario::parse(&text.replace("\"vrt\"", "\"rayleigh\""), "t.toml").unwrap().validate("t.toml");
        assert_eq!(e.unwrap_err().key, "atmosphere");
        let e = Scenario::parse(&text.replace("streams = 6", "streams = 99"), "t.toml")
            .unwrap()
            .validate("t.toml");
        assert_eq!(e.unwrap_err().key, "atmosphere.streams");
        // night at the start: an error naming the start time
        let night = text.replace("04:00:00Z", "16:00:00Z");
        let sc = Scenario::parse(&night, "t.toml").unwrap();
        let e = sc.sky.build_for_site(&sc.site, 0.0, "t.toml").err().unwrap();
        assert_eq!(e.key, "site.start_utc");
    }
}
