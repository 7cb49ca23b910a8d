//! PNG previews (`radiance.png`, `dop.png`, `aop.png`): RGBA, same pixels as the EXR, pixels below
//! the horizon transparent, a vertical colour bar in the top-right corner (outside the sky disc;
//! top = maximum of the scale, bottom = minimum; no text: the scale is stated in the EXR header,
//! see [`preview_attributes`]).
//!
//! * radiance: [`log_tone_over`] grey over `D` decades below the sky's maximum S0, `D` from the
//!   sky's own range ([`radiance_decades`], at most [`crate::colormap::RADIANCE_DECADES`]);
//! * DoP: [`viridis`] over `[0, 1]`;
//! * AoP: [`cyclic`] over `[-90, 90)` deg (the colour at -90 equals the colour at +90), mixed with
//!   mid grey by `min(DoP / AOP_FULL_COLOUR_DOP, 1)` (grey = unpolarized).
//!
//! These are the bare discs (the `skypol run` snapshots and [`crate::figure`] start from them); the
//! files `skypol render` writes are the annotated figures of [`crate::figure`].

use image::ImageEncoder;
use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use rayon::prelude::*;

use crate::colormap::{cyclic, log_tone_over, radiance_decades, viridis};
use crate::error::RenderError;
use crate::fisheye::Fisheye;
use crate::map::SkyMap;

/// Which preview.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preview {
    /// Tone-mapped S0.
    Radiance,
    /// DoP, viridis.
    Dop,
    /// AoP, cyclic.
    Aop,
}

/// The colour-bar rectangle `(x0, y0, width, height)` in pixels for an image of `n` pixels.
pub fn colour_bar_rect(n: usize) -> (usize, usize, usize, usize) {
    let w = (n / 32).max(2);
    let h = (n / 5).max(8);
    let m = (n / 64).max(1);
    (n.saturating_sub(m + w), m, w, h)
}

/// DoP at and above which the AoP preview shows the full colour of its wheel; below it the colour
/// is mixed with mid grey in proportion (weight `min(DoP / AOP_FULL_COLOUR_DOP, 1)`), so that an
/// unpolarized sky (overcast, near the sun) shows grey instead of a meaningless angle.
pub const AOP_FULL_COLOUR_DOP: f64 = 0.5;

/// Colour of scale position `t` in `[0, 1]` for a preview.
pub(crate) fn scale_colour(p: Preview, t: f64) -> [u8; 3] {
    match p {
        Preview::Radiance => {
            let g = (t.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
            [g, g, g]
        }
        Preview::Dop => viridis(t),
        Preview::Aop => cyclic(t),
    }
}

/// The radiance tone mapping of a map: `(S0_max, decades)`.
pub(crate) fn tone_of(map: &SkyMap) -> (f64, f64) {
    let (max, min) = map.s0_range();
    (max as f64, radiance_decades(min as f64, max as f64))
}

/// Scale position of pixel `i` (`None` below the horizon); `tone` from [`tone_of`].
fn scale_of(p: Preview, map: &SkyMap, i: usize, tone: (f64, f64)) -> Option<f64> {
    let v = match p {
        Preview::Radiance => map.s0[i],
        Preview::Dop => map.dop[i],
        Preview::Aop => map.aop[i],
    };
    if v.is_nan() {
        return None;
    }
    Some(match p {
        Preview::Radiance => log_tone_over(v as f64, tone.0, tone.1),
        Preview::Dop => v as f64,
        Preview::Aop => (v as f64 + std::f64::consts::FRAC_PI_2) / std::f64::consts::PI,
    })
}

/// Colour of a sky pixel at scale position `t` with degree of polarization `dop`: the scale colour,
/// for AoP mixed with mid grey by `min(DoP / AOP_FULL_COLOUR_DOP, 1)` (NaN DoP = grey).
fn pixel_colour(p: Preview, t: f64, dop: f32) -> [u8; 3] {
    let c = scale_colour(p, t);
    if p != Preview::Aop {
        return c;
    }
    let w = if dop.is_nan() { 0.0 } else { (f64::from(dop) / AOP_FULL_COLOUR_DOP).clamp(0.0, 1.0) };
    c.map(|v| round_u8(127.5 + w * (f64::from(v) - 127.5)))
}

/// `x.round() as u8` for `x` in `[0, 255]`, bit for bit, without the library call (the baseline
/// target has no rounding instruction): the truncation is exact there, and so is `x - trunc(x)`,
/// so half-way cases round away from zero as `f64::round` does. Other `x` take `f64::round`.
#[inline]
fn round_u8(x: f64) -> u8 {
    if (0.0..=255.0).contains(&x) {
        let i = x as u8;
        if x - f64::from(i) >= 0.5 { i + 1 } else { i }
    } else {
        x.round() as u8
    }
}

/// The colours of the sky pixels `cols` of image row `row` (RGB, 3 bytes each, into `out`): the
/// preview's colour where the channel is a number, black where it is NaN, as the disc of
/// [`preview_rgba`] (without its alpha); `tone` from [`tone_of`] (radiance only).
pub(crate) fn sky_row_rgb(
    map: &SkyMap,
    p: Preview,
    tone: (f64, f64),
    row: usize,
    cols: std::ops::Range<usize>,
    out: &mut [u8],
) {
    let n = map.size_px;
    for (col, px) in cols.zip(out.chunks_exact_mut(3)) {
        let i = row * n + col;
        let c = match scale_of(p, map, i, tone) {
            Some(t) => pixel_colour(p, t, map.dop[i]),
            None => [0, 0, 0],
        };
        px.copy_from_slice(&c);
    }
}

/// RGBA8 pixels of a preview (row-major, `4 * n * n` bytes).
pub fn preview_rgba(map: &SkyMap, p: Preview) -> Vec<u8> {
    let n = map.size_px;
    // Only the radiance preview uses the tone mapping (a pass over S0).
    let tone = if p == Preview::Radiance { tone_of(map) } else { (0.0, 0.0) };
    let fisheye = Fisheye::new(n);
    let (bx, by, bw, bh) = colour_bar_rect(n);
    let mut rgba = vec![0u8; 4 * n * n];
    rgba.par_chunks_mut(4 * n.max(1)).enumerate().for_each(|(row, out)| {
        for col in 0..n {
            let i = row * n + col;
            let px = &mut out[4 * col..4 * col + 4];
            if let Some(t) = scale_of(p, map, i, tone) {
                let c = pixel_colour(p, t, map.dop[i]);
                px.copy_from_slice(&[c[0], c[1], c[2], 255]);
            } else if col >= bx
                && col < bx + bw
                && row >= by
                && row < by + bh
                && fisheye.view_of_pixel(col, row).is_none()
            {
                let t = 1.0 - (row - by) as f64 / (bh - 1) as f64;
                let c = scale_colour(p, t);
                px.copy_from_slice(&[c[0], c[1], c[2], 255]);
            }
        }
    });
    rgba
}

/// Encodes a preview as PNG (fast deflate: the previews are for looking, the EXR holds the data).
pub fn encode_png(map: &SkyMap, p: Preview) -> Result<Vec<u8>, RenderError> {
    let n = map.size_px;
    if n == 0 {
        return Err(RenderError::EmptyMap);
    }
    let rgba = preview_rgba(map, p);
    let mut buf = Vec::new();
    PngEncoder::new_with_quality(&mut buf, CompressionType::Fast, FilterType::Sub)
        .write_image(&rgba, n as u32, n as u32, image::ExtendedColorType::Rgba8)
        .map_err(|e| RenderError::Png(e.to_string()))?;
    Ok(buf)
}

/// Header attributes describing the figures' colour scales, as `skypol render` draws them
/// ([`crate::figure`]): the colour bar right of the disc with ticks, numbers and units.
pub fn preview_attributes(map: &SkyMap) -> Vec<(String, String)> {
    let (m, d) = tone_of(map);
    vec![
        (
            "skypol_preview_radiance".into(),
            format!(
                "radiance.png: grey = 1 + log10(S0 / S0_max) / D, clamped to [0, 1], D = {d:.4} decades; \
white = S0_max = {m:e} W m^-2 sr^-1, black <= S0_max / 10^D; colour bar right of the disc (top = white), \
5 ticks labelled with S0 in W m^-2 sr^-1 on this log scale"
            ),
        ),
        (
            "skypol_preview_dop".into(),
            "dop.png: viridis, DoP 0 (bottom of the colour bar right of the disc) .. 1 (top), ticks every 0.2"
                .into(),
        ),
        (
            "skypol_preview_aop".into(),
            format!(
                "aop.png: cyclic RGB-cosine hue wheel, AoP -90 deg (bottom of the colour bar right of the disc) \
.. +90 deg (top), ticks every 45 deg, same colour at both ends; each pixel's colour mixed with mid grey by \
min(DoP / {AOP_FULL_COLOUR_DOP}, 1) (grey = unpolarized); AoP in the frame of skypol_aop_reference"
            ),
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::dop_aop;

    fn map(n: usize) -> SkyMap {
        SkyMap::from_views(n, |_, _, v| {
            let (d, a) = dop_aop(glam::DVec4::new(1.0 + v.z, 0.5 * v.x, 0.5 * v.y, 0.0));
            [(1.0 + v.z) as f32, f32::NAN, f32::NAN, d as f32, a as f32]
        })
    }

    #[test]
    fn transparent_below_horizon_opaque_colour_mapped_above() {
        let n = 64;
        let m = map(n);
        let f = Fisheye::new(n);
        for p in [Preview::Radiance, Preview::Dop, Preview::Aop] {
            let rgba = preview_rgba(&m, p);
            let (bx, by, bw, bh) = colour_bar_rect(n);
            for row in 0..n {
                for col in 0..n {
                    let px = &rgba[4 * (row * n + col)..4 * (row * n + col) + 4];
                    let in_bar = col >= bx && col < bx + bw && row >= by && row < by + bh;
                    if f.view_of_pixel(col, row).is_some() {
                        let i = row * n + col;
                        let t = scale_of(p, &m, i, tone_of(&m)).unwrap();
                        assert_eq!(&px[..3], &pixel_colour(p, t, m.dop[i]));
                        assert_eq!(px[3], 255);
                    } else if !in_bar {
                        assert_eq!(px, &[0, 0, 0, 0], "{p:?} {col},{row}");
                    } else {
                        assert_eq!(px[3], 255, "bar is opaque");
                    }
                }
            }
        }
    }

    #[test]
    fn colour_bar_lies_outside_the_sky_disc_and_spans_the_scale() {
        for n in [64usize, 256, 2048] {
            let (bx, by, bw, bh) = colour_bar_rect(n);
            let f = Fisheye::new(n);
            for row in by..by + bh {
                for col in bx..bx + bw {
                    assert!(f.view_of_pixel(col, row).is_none(), "n={n} {col},{row}");
                }
            }
        }
        let m = map(256);
        let rgba = preview_rgba(&m, Preview::Dop);
        let (bx, by, _, bh) = colour_bar_rect(256);
        let top = &rgba[4 * (by * 256 + bx)..4 * (by * 256 + bx) + 3];
        let bottom = &rgba[4 * ((by + bh - 1) * 256 + bx)..4 * ((by + bh - 1) * 256 + bx) + 3];
        assert_eq!(top, &viridis(1.0));
        assert_eq!(bottom, &viridis(0.0));
    }

    /// AoP colour weight: full colour at DoP >= 0.5, mid grey at DoP 0, half-way at 0.25.
    #[test]
    fn aop_colour_fades_to_grey_with_dop() {
        let t = 0.1;
        let c = scale_colour(Preview::Aop, t);
        assert_eq!(pixel_colour(Preview::Aop, t, 0.7), c);
        assert_eq!(pixel_colour(Preview::Aop, t, 0.5), c);
        assert_eq!(pixel_colour(Preview::Aop, t, 0.0), [128, 128, 128]);
        assert_eq!(pixel_colour(Preview::Aop, t, f32::NAN), [128, 128, 128]);
        let h = pixel_colour(Preview::Aop, t, 0.25);
        for k in 0..3 {
            let want = 127.5 + 0.5 * (f64::from(c[k]) - 127.5);
            assert!((f64::from(h[k]) - want).abs() <= 0.5, "{h:?} vs {c:?}");
        }
        assert_eq!(pixel_colour(Preview::Dop, t, 0.0), scale_colour(Preview::Dop, t));
    }

    /// The rounding without the library call is `f64::round` for every colour mix the AoP
    /// preview makes (all 256 channel values x a fine grid of weights) and at the half-way points.
    #[test]
    fn round_u8_is_round() {
        for v in 0..=255u8 {
            for k in 0..=4096 {
                let x = 127.5 + f64::from(k) / 4096.0 * (f64::from(v) - 127.5);
                assert_eq!(round_u8(x), x.round() as u8, "{x}");
            }
        }
        for k in 0..=510 {
            let x = f64::from(k) * 0.5;
            for y in [x, f64::from_bits(x.to_bits().saturating_sub(1)), f64::from_bits(x.to_bits() + 1)] {
                assert_eq!(round_u8(y), y.round() as u8, "{y}");
            }
        }
        for x in [-0.4, -1.0, 255.4, 255.6, 1e9, f64::NAN] {
            assert_eq!(round_u8(x), x.round() as u8, "{x}");
        }
    }

    #[test]
    fn png_decodes_with_alpha() {
        let m = map(32);
        let bytes = encode_png(&m, Preview::Aop).unwrap();
        let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png).unwrap().to_rgba8();
        assert_eq!(img.dimensions(), (32, 32));
        assert_eq!(img.as_raw(), &preview_rgba(&m, Preview::Aop));
    }
}
