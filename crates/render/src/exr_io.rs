//! `sky.exr`: one part, five f32 channels `S0`, `S1`, `S2`, `DoP`, `AoP` (ZIPS scan lines, lossless,
//! readable by OpenEXR, tev and Python), the [`MapHeader`] as `string` attributes in a fixed order.
//!
//! Written by skypol's own writer ([`crate::exr_write`]: parallel blocks, the same bytes for the same
//! map), read back with the `exr` crate.

use exr::prelude::{AttributeValue, FlatSamples, ReadChannels, ReadLayers, read};
use std::collections::BTreeMap;
use std::io::Cursor;
use std::result::Result;

use crate::error::RenderError;
use crate::exr_write::{ExrCompression, write_exr};
use crate::header::MapHeader;
use crate::map::SkyMap;

/// The channel names, exactly as written.
pub const CHANNEL_NAMES: [&str; 5] = ["S0", "S1", "S2", "DoP", "AoP"];

/// The compression of `sky.exr`: zlib of single scan lines (OpenEXR's `ZIPS`), lossless; see
/// [`crate::exr_write`] for the sizes and costs of the alternatives.
pub const COMPRESSION: ExrCompression = ExrCompression::Zips;

/// The text attributes of a map's file: `software` and the [`MapHeader`]'s attributes.
pub fn exr_attributes(header: &MapHeader) -> Vec<(String, String)> {
    let mut text: Vec<(String, String)> = header.attributes().into_iter().collect();
    text.push(("software".into(), "skypol".into()));
    text
}

/// Encodes a map and its header as an OpenEXR file in memory (the same bytes for the same input).
pub fn encode_exr(map: &SkyMap, header: &MapHeader) -> Result<Vec<u8>, RenderError> {
    write_exr(map, &exr_attributes(header), COMPRESSION)
}

/// Decodes a file written by [`encode_exr`]: the map and the text attributes of its layer.
pub fn decode_exr(bytes: &[u8]) -> Result<(SkyMap, BTreeMap<String, String>), RenderError> {
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_buffered(Cursor::new(bytes))
        .map_err(|e| RenderError::Exr(e.to_string()))?;
    let layer = &image.layer_data;
    let size = layer.size;
    if size.width() != size.height() {
        return Err(RenderError::Exr(format!("not square: {} x {}", size.width(), size.height())));
    }
    let get = |name: &str| -> Result<Vec<f32>, RenderError> {
        let ch = layer
            .channel_data
            .list
            .iter()
            .find(|c| c.name.to_string() == name)
            .ok_or_else(|| RenderError::Exr(format!("no channel {name}")))?;
        match &ch.sample_data {
            FlatSamples::F32(v) => Ok(v.clone()),
            _ => Err(RenderError::Exr(format!("channel {name} is not f32"))),
        }
    };
    let map = SkyMap {
        size_px: size.width(),
        s0: get("S0")?,
        s1: get("S1")?,
        s2: get("S2")?,
        dop: get("DoP")?,
        aop: get("AoP")?,
    };
    let mut attrs = BTreeMap::new();
    for (k, v) in &layer.attributes.other {
        if let AttributeValue::Text(t) = v {
            attrs.insert(k.to_string(), t.to_string());
        }
    }
    Ok((map, attrs))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_map(n: usize) -> SkyMap {
        SkyMap::from_views(n, |_, _, v| {
            [
                1.0 + v.z as f32 / 3.0,
                -(v.x as f32) * 1e-7,
                v.y as f32 * 12345.678,
                (v.x * v.y) as f32,
                -std::f32::consts::FRAC_PI_2,
            ]
        })
    }

    #[test]
    fn write_read_back_bit_for_bit() {
        let map = sample_map(37);
        let header = MapHeader {
            time_utc: "2026-06-21T04:00:00Z".into(),
            latitude_deg: 28.2,
            longitude_deg: 112.9,
            model: "test".into(),
            ..Default::default()
        };
        let bytes = encode_exr(&map, &header).unwrap();
        let (back, attrs) = decode_exr(&bytes).unwrap();
        assert_eq!(back.size_px, 37);
        for (a, b) in [
            (&map.s0, &back.s0),
            (&map.s1, &back.s1),
            (&map.s2, &back.s2),
            (&map.dop, &back.dop),
            (&map.aop, &back.aop),
        ] {
            assert_eq!(a.len(), b.len());
            for (x, y) in a.iter().zip(b) {
                assert_eq!(x.is_nan(), y.is_nan());
                if !x.is_nan() {
                    assert_eq!(x.to_bits(), y.to_bits());
                }
            }
        }
        assert_eq!(attrs.get("skypol_time_utc").map(String::as_str), Some("2026-06-21T04:00:00Z"));
        assert!(attrs["skypol_projection"].contains("north up, east left"));
        assert!(attrs["skypol_aop_sign"].contains("counter-clockwise"));
        for k in
            ["skypol_site", "skypol_sun_azimuth_deg", "skypol_sun_zenith_deg", "skypol_model", "skypol_units"]
        {
            assert!(attrs.contains_key(k), "{k}");
        }
    }

    /// The `exr` crate kept custom attributes in a HashMap (a different order on every run); the
    /// writer sorts them: the same map and header give the same bytes.
    #[test]
    fn same_input_same_bytes() {
        let map = sample_map(29);
        let header = MapHeader {
            model: "m".into(),
            extra: (0..12).map(|k| (format!("skypol_extra_{k}"), format!("{k}"))).collect(),
            ..Default::default()
        };
        let a = encode_exr(&map, &header).unwrap();
        for _ in 0..3 {
            assert_eq!(encode_exr(&map.clone(), &header.clone()).unwrap(), a);
        }
    }

    #[test]
    fn channel_names_are_exact() {
        let bytes = encode_exr(&sample_map(8), &MapHeader::default()).unwrap();
        let meta = exr::meta::MetaData::read_from_buffered(Cursor::new(&bytes), false).unwrap();
        assert_eq!(meta.headers.len(), 1, "one part");
        assert_eq!(meta.headers[0].compression, exr::prelude::Compression::ZIP1);
        assert!(!meta.headers[0].deep && meta.headers[0].blocks == exr::meta::BlockDescription::ScanLines);
        let mut names: Vec<String> =
            meta.headers[0].channels.list.iter().map(|c| c.name.to_string()).collect();
        names.sort();
        let mut want: Vec<String> = CHANNEL_NAMES.iter().map(|s| s.to_string()).collect();
        want.sort();
        assert_eq!(names, want);
        assert!(
            meta.headers[0]
                .channels
                .list
                .iter()
                .all(|c| c.sample_type == exr::meta::attribute::SampleType::F32)
        );
    }
}
