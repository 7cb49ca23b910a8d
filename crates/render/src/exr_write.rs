//! A scan-line OpenEXR writer for [`SkyMap`]s: one part, the five channels as f32, blocks compressed
//! in parallel on rayon's pool straight from the map's channel vectors (no copy of the whole map),
//! header attributes in a fixed (alphabetical, as OpenEXR itself writes them) order so that the same
//! map gives the same bytes.
//!
//! File layout (OpenEXR "Technical Introduction" and "OpenEXR File Layout", openexr.com): magic
//! `76 2f 31 01`, version field `2` (+ the long-names flag `0x400` when an attribute name or type is
//! longer than 31 bytes), the header as `name\0 type\0 size:i32 value` attributes ending in `\0`,
//! the line offset table (one `u64` absolute file offset per block), then the blocks
//! `y:i32 size:i32 data`. A block's pixel data is, line by line, every channel (in the
//! alphabetical order of the channel list) as little-endian f32 samples.
//!
//! ZIP compression (OpenEXR `ImfZip.cpp`): the block's bytes are split into the even-indexed bytes
//! followed by the odd-indexed bytes, each byte replaced by its difference to the previous one plus
//! 128 (mod 256), and the result zlib-compressed (here by the crate's `zlib_runs` module: runs of period 1
//! or 2, the NaN region, as deflate matches, the rest stored); a block whose compressed size is not
//! smaller than its raw size is stored raw (readers tell them apart by size).
//!
//! Measured on the default 2048 px sky (84 MB raw; the 21 % outside the horizon is NaN), CPU
//! seconds per encode on this 2-core machine: this writer ZIPS 66.3 MB ~0.07 s (0.13-0.16 s on
//! 2026-12-23 with the machine loaded, issue 17), no compression
//! 83.9 MB ~0.03 s; `flate2` at level 1 (its default miniz_oxide backend) ZIPS 65.4 MB ~0.6 s
//! (the writer's deflater in between, issue 7 to issue 17: see docs/PERFORMANCE.md); the `exr`
//! crate (1.74, miniz level 4) ZIPS 63.8 MB ~1.9 s, ZIP 60.9 MB ~2.2 s, PIZ 46.9 MB ~1.5 s, RLE
//! 83.9 MB ~0.1 s (`skypol bench --figure render.exr` for this writer).

use rayon::prelude::*;

use crate::error::RenderError;
use crate::map::SkyMap;
use crate::zlib_runs::zlib_compress_runs;

/// Block compression of the EXR writer (all lossless).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExrCompression {
    /// No compression (OpenEXR `NO_COMPRESSION`), one scan line per block.
    None,
    /// zlib of single scan lines (OpenEXR `ZIPS_COMPRESSION`).
    Zips,
    /// zlib of 16 scan lines (OpenEXR `ZIP_COMPRESSION`).
    Zip,
}

impl ExrCompression {
    /// The OpenEXR `compression` attribute value.
    fn code(self) -> u8 {
        match self {
            ExrCompression::None => 0,
            ExrCompression::Zips => 2,
            ExrCompression::Zip => 3,
        }
    }

    /// Scan lines per block (OpenEXR: 1 without compression and for ZIPS, 16 for ZIP).
    pub fn lines_per_block(self) -> usize {
        match self {
            ExrCompression::None | ExrCompression::Zips => 1,
            ExrCompression::Zip => 16,
        }
    }
}

/// The channel names in the file's order (OpenEXR sorts them with `strcmp`) with their data.
fn sorted_channels(map: &SkyMap) -> [(&'static str, &[f32]); 5] {
    [("AoP", &map.aop), ("DoP", &map.dop), ("S0", &map.s0), ("S1", &map.s1), ("S2", &map.s2)]
}

/// Latin-1 bytes of `s` (OpenEXR text), or an error naming `what`.
fn latin1(what: &str, s: &str) -> Result<Vec<u8>, RenderError> {
    s.chars()
        .map(|c| u8::try_from(u32::from(c)).ok())
        .collect::<Option<Vec<u8>>>()
        .ok_or_else(|| RenderError::Exr(format!("{what} is not Latin-1: {s:?}")))
}

/// The standard attributes that text attributes may not replace.
const RESERVED: [&str; 13] = [
    "channels",
    "chunkCount",
    "compression",
    "dataWindow",
    "displayWindow",
    "lineOrder",
    "name",
    "pixelAspectRatio",
    "screenWindowCenter",
    "screenWindowWidth",
    "tiles",
    "type",
    "version",
];

/// The header bytes (magic, version, attributes sorted by name, terminator) of an `n` x `n` map.
fn header_bytes(
    n: usize,
    compression: ExrCompression,
    text: &[(String, String)],
) -> Result<Vec<u8>, RenderError> {
    let side = i32::try_from(n).map_err(|_| RenderError::Exr(format!("size {n} px is too large")))?;
    let mut chlist = Vec::new();
    for name in ["AoP", "DoP", "S0", "S1", "S2"] {
        chlist.extend_from_slice(name.as_bytes());
        chlist.push(0);
        chlist.extend_from_slice(&2i32.to_le_bytes()); // pixel type FLOAT
        chlist.extend_from_slice(&[0, 0, 0, 0]); // pLinear, reserved
        chlist.extend_from_slice(&1i32.to_le_bytes()); // x sampling
        chlist.extend_from_slice(&1i32.to_le_bytes()); // y sampling
    }
    chlist.push(0);
    let window: Vec<u8> = [0, 0, side - 1, side - 1].iter().flat_map(|v: &i32| v.to_le_bytes()).collect();
    let mut attrs: Vec<(Vec<u8>, &'static [u8], Vec<u8>)> = vec![
        (b"channels".to_vec(), b"chlist", chlist),
        (b"compression".to_vec(), b"compression", vec![compression.code()]),
        (b"dataWindow".to_vec(), b"box2i", window.clone()),
        (b"displayWindow".to_vec(), b"box2i", window),
        (b"lineOrder".to_vec(), b"lineOrder", vec![0]), // INCREASING_Y
        (b"pixelAspectRatio".to_vec(), b"float", 1f32.to_le_bytes().to_vec()),
        (b"screenWindowCenter".to_vec(), b"v2f", vec![0; 8]),
        (b"screenWindowWidth".to_vec(), b"float", 1f32.to_le_bytes().to_vec()),
    ];
    for (name, value) in text {
        let key = latin1("attribute name", name)?;
        if key.is_empty() || key.len() > 255 || key.contains(&0) || RESERVED.contains(&name.as_str()) {
            return Err(RenderError::Exr(format!(
                "attribute name {name:?}: must be 1..=255 Latin-1 bytes without NUL and not a standard attribute"
            )));
        }
        attrs.push((key, b"string", latin1(&format!("attribute {name}"), value)?));
    }
    attrs.sort_by(|a, b| a.0.cmp(&b.0));
    if let Some(w) = attrs.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(RenderError::Exr(format!(
            "attribute {:?} given twice",
            String::from_utf8_lossy(&w[0].0)
        )));
    }
    let long_names = attrs.iter().any(|(k, t, _)| k.len() > 31 || t.len() > 31);
    let version: u32 = 2 | if long_names { 0x400 } else { 0 };
    let mut out = vec![0x76, 0x2f, 0x31, 0x01];
    out.extend_from_slice(&version.to_le_bytes());
    for (name, ty, value) in &attrs {
        let size = i32::try_from(value.len()).map_err(|_| {
            RenderError::Exr(format!("attribute {:?} is too long", String::from_utf8_lossy(name)))
        })?;
        out.extend_from_slice(name);
        out.push(0);
        out.extend_from_slice(ty);
        out.push(0);
        out.extend_from_slice(&size.to_le_bytes());
        out.extend_from_slice(value);
    }
    out.push(0);
    Ok(out)
}

/// The raw pixel bytes of lines `y0..y1` (line by line, channel by channel, f32 little-endian).
fn raw_block(map: &SkyMap, y0: usize, y1: usize) -> Vec<u8> {
    let n = map.size_px;
    let mut raw = Vec::with_capacity(4 * 5 * n * (y1 - y0));
    for y in y0..y1 {
        for (_, data) in sorted_channels(map) {
            raw.extend(data[y * n..(y + 1) * n].iter().flat_map(|v| v.to_le_bytes()));
        }
    }
    raw
}

/// OpenEXR's ZIP preprocessing of the raw bytes of lines `y0..y1`, straight from the channels, into
/// `out`: the even-indexed raw bytes, then the odd-indexed ones (so f32 bytes `b0 b1 b2 b3` give
/// `b0 b2` in the first half and `b1 b3` in the second), then every byte but the first replaced by
/// `(b[i] - b[i-1] + 128) mod 256`.
fn predicted_block(map: &SkyMap, y0: usize, y1: usize, out: &mut Vec<u8>) {
    let n = map.size_px;
    let half = 2 * 5 * n * (y1 - y0);
    out.clear();
    out.resize(2 * half, 0);
    let (even, odd) = out.split_at_mut(half);
    let mut pairs = even.chunks_exact_mut(2).zip(odd.chunks_exact_mut(2));
    for y in y0..y1 {
        for (_, data) in sorted_channels(map) {
            for (v, (e, o)) in data[y * n..(y + 1) * n].iter().zip(&mut pairs) {
                let b = v.to_le_bytes();
                e.copy_from_slice(&[b[0], b[2]]);
                o.copy_from_slice(&[b[1], b[3]]);
            }
        }
    }
    let mut prev = out.first().copied().unwrap_or(0);
    for b in out.iter_mut().skip(1) {
        let cur = *b;
        *b = cur.wrapping_sub(prev).wrapping_add(128);
        prev = cur;
    }
}

/// The data of block `k`, compressed as `compression` says (raw if that is not smaller).
fn encode_block(map: &SkyMap, k: usize, compression: ExrCompression, predicted: &mut Vec<u8>) -> Vec<u8> {
    let lines = compression.lines_per_block();
    let (y0, y1) = (k * lines, ((k + 1) * lines).min(map.size_px));
    if compression == ExrCompression::None {
        return raw_block(map, y0, y1);
    }
    predicted_block(map, y0, y1, predicted);
    let mut out = Vec::with_capacity(predicted.len() / 2);
    zlib_compress_runs(predicted, &mut out);
    if out.len() < predicted.len() { out } else { raw_block(map, y0, y1) }
}

/// Encodes `map` with the text attributes `text` (written with the standard ones, sorted by name;
/// names must not be standard attribute names) as a one-part scan-line OpenEXR file in memory.
pub fn write_exr(
    map: &SkyMap,
    text: &[(String, String)],
    compression: ExrCompression,
) -> Result<Vec<u8>, RenderError> {
    let n = map.size_px;
    if n == 0 {
        return Err(RenderError::EmptyMap);
    }
    if sorted_channels(map).iter().any(|(_, d)| d.len() != n * n) {
        return Err(RenderError::Exr(format!("a channel does not have {n} x {n} samples")));
    }
    let header = header_bytes(n, compression, text)?;
    let lines = compression.lines_per_block();
    let count = n.div_ceil(lines);
    let blocks: Vec<Vec<u8>> = (0..count)
        .into_par_iter()
        .map_init(Vec::new, |predicted, k| encode_block(map, k, compression, predicted))
        .collect();
    let table_len = 8 * count;
    let total = header.len() + table_len + blocks.iter().map(|b| 8 + b.len()).sum::<usize>();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(&header);
    let mut offset = (header.len() + table_len) as u64;
    for b in &blocks {
        out.extend_from_slice(&offset.to_le_bytes());
        offset += 8 + b.len() as u64;
    }
    for (k, b) in blocks.iter().enumerate() {
        // Both fit: y < n <= i32::MAX (checked in header_bytes), a block is at most 20 n * lines bytes.
        let size = i32::try_from(b.len()).map_err(|_| RenderError::Exr("block too large".into()))?;
        out.extend_from_slice(&((k * lines) as i32).to_le_bytes());
        out.extend_from_slice(&size.to_le_bytes());
        out.extend_from_slice(b);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use exr::prelude::{AttributeValue, FlatSamples, ReadChannels, ReadLayers, read};
    use std::io::Cursor;

    /// A map of `n` px: smooth values inside the horizon, NaN outside; or, if `full`, random finite
    /// samples everywhere (blocks that do not compress, so they are stored raw).
    fn map(n: usize, full: bool) -> SkyMap {
        let mut m = SkyMap::from_views(n, |_, row, v| {
            [
                1.0 + v.z as f32 / 3.0,
                -(v.x as f32) * 1e-7,
                v.y as f32 * 12345.678,
                (v.x * v.y) as f32,
                if row % 3 == 0 { -0.0 } else { f32::INFINITY },
            ]
        });
        if full {
            let mut x = 7u64;
            let mut noise = move || {
                x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
                // Random sign and mantissa, exponent in 2^-64..2^63: finite, incompressible.
                f32::from_bits(((x >> 32) as u32 & 0xbfff_ffff) | 0x2000_0000)
            };
            for i in 0..n * n {
                for ch in [&mut m.s0, &mut m.s1, &mut m.s2, &mut m.dop, &mut m.aop] {
                    ch[i] = noise();
                }
            }
        }
        m
    }

    fn text() -> Vec<(String, String)> {
        (0..20).map(|k| (format!("skypol_attr_{:02}", (k * 7) % 20), format!("value {k} deg"))).collect()
    }

    /// Reads `bytes` with the `exr` crate (pedantic) and checks every sample bit for bit and the
    /// text attributes.
    fn assert_reads_back(bytes: &[u8], m: &SkyMap, text: &[(String, String)]) {
        let image = read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .first_valid_layer()
            .all_attributes()
            .pedantic()
            .from_buffered(Cursor::new(bytes))
            .unwrap();
        let layer = &image.layer_data;
        assert_eq!((layer.size.width(), layer.size.height()), (m.size_px, m.size_px));
        let names: Vec<String> = layer.channel_data.list.iter().map(|c| c.name.to_string()).collect();
        assert_eq!(names, ["AoP", "DoP", "S0", "S1", "S2"]);
        for (ch, (_, want)) in layer.channel_data.list.iter().zip(sorted_channels(m)) {
            let FlatSamples::F32(got) = &ch.sample_data else { panic!("{} is not f32", ch.name) };
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<u32>>();
            assert_eq!(bits(got), bits(want), "channel {}", ch.name);
        }
        for (k, v) in text {
            let got = layer.attributes.other.iter().find(|(name, _)| name.to_string() == *k);
            match got {
                Some((_, AttributeValue::Text(t))) => assert_eq!(t.to_string(), *v),
                other => panic!("{k}: {other:?}"),
            }
        }
    }

    #[test]
    fn every_compression_reads_back_bit_for_bit_with_the_exr_crate() {
        for c in [ExrCompression::None, ExrCompression::Zips, ExrCompression::Zip] {
            for (n, full) in [(1, false), (2, true), (17, false), (33, true), (64, false)] {
                let m = map(n, full);
                let bytes = write_exr(&m, &text(), c).unwrap();
                assert_reads_back(&bytes, &m, &text());
                let meta = exr::meta::MetaData::read_from_buffered(Cursor::new(&bytes), true).unwrap();
                let want = match c {
                    ExrCompression::None => exr::prelude::Compression::Uncompressed,
                    ExrCompression::Zips => exr::prelude::Compression::ZIP1,
                    ExrCompression::Zip => exr::prelude::Compression::ZIP16,
                };
                assert_eq!(meta.headers[0].compression, want);
            }
        }
    }

    #[test]
    fn zip_compresses_the_nan_corners_and_falls_back_to_raw_for_noise() {
        let n = 64;
        let raw = write_exr(&map(n, false), &[], ExrCompression::None).unwrap().len();
        let zips = write_exr(&map(n, false), &[], ExrCompression::Zips).unwrap().len();
        // 1 - pi/4 of the pixels are NaN and cost next to nothing.
        assert!((zips as f64) < raw as f64 * 0.85, "{zips} vs {raw}");
        let noisy_raw = write_exr(&map(n, true), &[], ExrCompression::None).unwrap().len();
        let noisy = write_exr(&map(n, true), &[], ExrCompression::Zips).unwrap().len();
        assert_eq!(noisy, noisy_raw, "stored raw when compression does not pay");
    }

    #[test]
    fn same_map_same_bytes_attributes_sorted() {
        let m = map(40, false);
        let a = write_exr(&m, &text(), ExrCompression::Zips).unwrap();
        let mut reversed = text();
        reversed.reverse();
        let b = write_exr(&m, &reversed, ExrCompression::Zips).unwrap();
        assert_eq!(a, b);
        // In the file the attribute names follow each other in byte order.
        let mut names = Vec::new();
        let mut i = 8;
        while a[i] != 0 {
            let name_end = i + a[i..].iter().position(|&c| c == 0).unwrap();
            let type_end = name_end + 1 + a[name_end + 1..].iter().position(|&c| c == 0).unwrap();
            let size = i32::from_le_bytes(a[type_end + 1..type_end + 5].try_into().unwrap()) as usize;
            names.push(a[i..name_end].to_vec());
            i = type_end + 5 + size;
        }
        assert_eq!(names.len(), 8 + 20);
        assert!(names.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn bad_attributes_are_refused() {
        let m = map(8, false);
        for (k, v) in [("compression", "x"), ("", "x"), ("a\0b", "x"), ("skypol_x", "\u{3c0}")] {
            let e = write_exr(&m, &[(k.into(), v.into())], ExrCompression::Zips).unwrap_err();
            assert!(matches!(e, RenderError::Exr(_)), "{k:?}");
        }
        let twice = [("k".to_string(), "1".to_string()), ("k".to_string(), "2".to_string())];
        assert!(write_exr(&m, &twice, ExrCompression::Zips).is_err());
        let long = "x".repeat(40);
        let bytes = write_exr(&m, &[(long.clone(), "25 \u{b0}C".into())], ExrCompression::Zips).unwrap();
        assert_eq!(u32::from_le_bytes(bytes[4..8].try_into().unwrap()), 2 | 0x400, "long-names flag");
        assert_reads_back(&bytes, &m, &[(long, "25 \u{b0}C".into())]);
        assert!(matches!(write_exr(&map(0, false), &[], ExrCompression::Zips), Err(RenderError::EmptyMap)));
    }

    /// The reference implementation reads the file too (skipped where Python's OpenEXR is missing).
    #[test]
    fn openexr_reads_the_file() {
        let probe = std::process::Command::new("python3").args(["-c", "import OpenEXR"]).output();
        if !probe.is_ok_and(|o| o.status.success()) {
            eprintln!("skipped: python3 with the OpenEXR module not available");
            return;
        }
        let dir = tempfile::tempdir().unwrap();
        for (c, name) in
            [(ExrCompression::None, "none"), (ExrCompression::Zips, "zips"), (ExrCompression::Zip, "zip")]
        {
            let m = map(37, false);
            let path = dir.path().join(format!("{name}.exr"));
            std::fs::write(&path, write_exr(&m, &text(), c).unwrap()).unwrap();
            let script = r#"
import sys, OpenEXR, numpy as np
with OpenEXR.File(sys.argv[1], separate_channels=True) as f:
    h = f.header(); ch = f.channels()
    print(h["compression"])
    print(h["skypol_attr_03"])
    for k in ["AoP", "DoP", "S0", "S1", "S2"]:
        print(k, ch[k].pixels.dtype, ch[k].pixels.shape, ch[k].pixels.view(np.uint32).astype(np.uint64).sum())
"#;
            let out =
                std::process::Command::new("python3").arg("-c").arg(script).arg(&path).output().unwrap();
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
            let stdout = String::from_utf8(out.stdout).unwrap();
            let mut lines = stdout.lines();
            let want_c = match c {
                ExrCompression::None => "NO_COMPRESSION",
                ExrCompression::Zips => "ZIPS_COMPRESSION",
                ExrCompression::Zip => "ZIP_COMPRESSION",
            };
            assert!(lines.next().unwrap().contains(want_c), "{stdout}");
            assert_eq!(lines.next().unwrap(), "value 9 deg");
            for (k, data) in sorted_channels(&m) {
                let sum: u64 = data.iter().map(|x| u64::from(x.to_bits())).sum();
                assert_eq!(lines.next().unwrap(), format!("{k} float32 (37, 37) {sum}"), "{name}");
            }
        }
    }
}
