//! Annotated sky-map figures (`radiance.png`, `dop.png`, `aop.png`, and the run's `sky_start.png` /
//! `sky_end.png`): the sky disc of [`preview_rgba`](crate::preview::preview_rgba) on a white canvas with a margin, and around it
//! the text and marks a reader needs to orient in it.
//!
//! ## Layout (pixels; `n` = map size, `f = max(n / 32, 11)` the font unit)
//! * margins (font units): left 2.4, top 3.9, bottom 2.3, right 12 (colour bar and legend);
//! * the disc's `n x n` square sits at `(left, top)` = [`FigureLayout::disc_origin_px`]; its pixels
//!   are exactly the colour mapping of the map's channels ([`preview_rgba`](crate::preview::preview_rgba); the EXR is not
//!   touched), below the horizon white;
//! * above it: a title (quantity, UTC, site) and a subtitle (the model, cut to the width);
//! * compass letters N (top), S (bottom), E (left), W (right) outside the disc (east left: the sky
//!   seen looking up);
//! * over the disc, thin and half transparent: zenith-angle rings at 30 and 60 deg with labels,
//!   the horizon circle, the sun (circle) and the anti-sun point (triangle); a point below the
//!   horizon is drawn at the rim, outside the disc, at its azimuth; optional outlines (e.g. the
//!   sensor's fields of view, white);
//! * right of it: the colour bar with ticks, numbers and unit (radiance in W m^-2 sr^-1 on the
//!   log scale of the tone mapping, DoP 0..1, AoP -90..90 deg), then a legend of the marks.
//!
//! The canvas is RGB (no alpha): `width = left + n + right`, `height = top + n + bottom`.

use glam::DVec3;
use image::ImageEncoder;
use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use rayon::prelude::*;

use crate::error::RenderError;
use crate::fisheye::Fisheye;
use crate::header::MapHeader;
use crate::map::SkyMap;
use crate::plot::{FONT_FAMILY, ensure_font};
use crate::preview::{AOP_FULL_COLOUR_DOP, Preview, scale_colour, sky_row_rgb, tone_of};

/// Zenith angles of the rings, degrees.
pub const RING_ZENITH_DEG: [f64; 2] = [30.0, 60.0];

/// Where things are on a figure canvas.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FigureLayout {
    /// Map size (disc square side), pixels.
    pub n: usize,
    /// Font unit, pixels.
    pub font_px: f64,
    /// Left margin (disc column 0 is canvas column `left`).
    pub left: usize,
    /// Top margin (disc row 0 is canvas row `top`).
    pub top: usize,
    /// Canvas width, pixels.
    pub width: usize,
    /// Canvas height, pixels.
    pub height: usize,
    /// Colour bar `(x0, y0, width, height)` on the canvas.
    pub bar: (usize, usize, usize, usize),
}

impl FigureLayout {
    /// The layout for a map of `n` pixels.
    pub fn new(n: usize) -> Self {
        let f = (n as f64 / 32.0).max(11.0);
        let r = |k: f64| (k * f).round() as usize;
        let (left, top, bottom, right) = (r(2.4), r(3.9), r(2.3), r(12.0));
        let bar = (left + n + r(2.4), top + n / 8, r(0.9), (n * 2 / 5).max(r(4.0)));
        let height = (top + n + bottom).max(bar.1 + bar.3 + r(9.0));
        Self { n, font_px: f, left, top, width: left + n + right, height, bar }
    }

    /// Canvas position of the disc's pixel `(0, 0)` corner.
    pub fn disc_origin_px(&self) -> (usize, usize) {
        (self.left, self.top)
    }
}

/// The texts of a figure.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct FigureText {
    /// First line (quantity, UTC time, site: the time first, so that it survives a cut).
    pub title: String,
    /// Second line (model), cut to the canvas width.
    pub subtitle: String,
}

impl FigureText {
    /// Title and subtitle from a map header: the preview's quantity, the site, the UTC time; the
    /// model. The AoP reference frame is read from the `skypol_aop_frame` extra attribute
    /// (`solar`; anything else or missing = the local meridian).
    pub fn from_header(h: &MapHeader, p: Preview) -> Self {
        let solar = h.extra.iter().any(|(k, v)| k == "skypol_aop_frame" && v == "solar");
        let q = match p {
            Preview::Radiance => "Radiance S0",
            Preview::Dop => "Degree of polarization",
            Preview::Aop if solar => "AoP (from the solar meridian)",
            Preview::Aop => "AoP (from the local meridian)",
        };
        let (ns, ew) =
            (if h.latitude_deg < 0.0 { 'S' } else { 'N' }, if h.longitude_deg < 0.0 { 'W' } else { 'E' });
        Self {
            title: format!(
                "{q} \u{2014} {} \u{2014} {:.3}\u{b0}{ns} {:.3}\u{b0}{ew}, {} m",
                h.time_utc,
                h.latitude_deg.abs(),
                h.longitude_deg.abs(),
                h.altitude_m
            ),
            subtitle: h.model.clone(),
        }
    }
}

/// What to draw on a figure besides the map: texts, sun and outlines.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct FigureMarks {
    /// Title and subtitle.
    pub text: FigureText,
    /// Sun direction (ENU, observer -> sun), if known; the anti-sun point is `-sun`.
    pub sun_world: Option<DVec3>,
    /// Closed outlines as view directions (ENU), drawn white (e.g. the sensor's fields of view).
    pub outlines: Vec<Vec<DVec3>>,
    /// Legend entry for the outlines (e.g. "sensor FOV").
    pub outline_label: Option<String>,
}

/// The sun direction (ENU) of a header's azimuth (deg from north, clockwise) and zenith angle.
pub fn sun_of_header(h: &MapHeader) -> DVec3 {
    let (a, z) = (h.sun_azimuth_deg.to_radians(), h.sun_zenith_deg.to_radians());
    DVec3::new(a.sin() * z.sin(), a.cos() * z.sin(), z.cos())
}

/// Colour-bar ticks `(t in [0, 1], label)` and the unit line of a preview.
fn bar_ticks(map: &SkyMap, p: Preview) -> (Vec<(f64, String)>, String) {
    match p {
        Preview::Radiance => {
            let (max, d) = tone_of(map);
            if max.is_nan() || max <= 0.0 {
                return (vec![(0.0, "0".into())], "S0: no skylight".into());
            }
            let ticks = (0..=4)
                .map(|k| {
                    let t = f64::from(k) / 4.0;
                    let v = max * 10f64.powf((t - 1.0) * d);
                    (t, crate::plot::format_sig(v, 3))
                })
                .collect();
            (ticks, "S0 (W m\u{207b}\u{b2} sr\u{207b}\u{b9}, log)".into())
        }
        Preview::Dop => (
            (0..=5).map(|k| (f64::from(k) / 5.0, format!("{:.1}", f64::from(k) / 5.0))).collect(),
            "DoP".into(),
        ),
        Preview::Aop => (
            (0..=4).map(|k| (f64::from(k) / 4.0, format!("{}\u{b0}", -90 + 45 * k))).collect(),
            "AoP (deg)".into(),
        ),
    }
}

/// Cuts `s` to at most `max_chars` characters (with an ellipsis).
fn cut(s: &str, max_chars: usize) -> String {
    if s.chars().count() <= max_chars {
        return s.to_string();
    }
    let mut t: String = s.chars().take(max_chars.saturating_sub(1)).collect();
    t.push('\u{2026}');
    t
}

/// RGB8 canvas of a figure (`3 * width * height` bytes) and its layout.
pub fn figure_rgb(
    map: &SkyMap,
    p: Preview,
    marks: &FigureMarks,
) -> Result<(Vec<u8>, FigureLayout), RenderError> {
    let n = map.size_px;
    if n == 0 {
        return Err(RenderError::EmptyMap);
    }
    ensure_font()?;
    let lay = FigureLayout::new(n);
    let (w, h) = (lay.width, lay.height);
    let mut buf = vec![255u8; 3 * w * h];
    // The disc: the preview's pixels (those of `preview_rgba`, coloured straight into the
    // canvas), below the horizon white.
    let tone = if p == Preview::Radiance { tone_of(map) } else { (0.0, 0.0) };
    let fe = Fisheye::new(n);
    buf.par_chunks_mut(3 * w).enumerate().skip(lay.top).take(n).for_each(|(y, out)| {
        let row = y - lay.top;
        let span = fe.row_span(row);
        let dst = &mut out[3 * (lay.left + span.start)..3 * (lay.left + span.end)];
        sky_row_rgb(map, p, tone, row, span, dst);
    });
    // The colour bar (top = t 1).
    let (bx, by, bw, bh) = lay.bar;
    for y in by..by + bh {
        let t = 1.0 - (y - by) as f64 / (bh - 1).max(1) as f64;
        let c = scale_colour(p, t);
        for x in bx..bx + bw {
            buf[3 * (y * w + x)..3 * (y * w + x) + 3].copy_from_slice(&c);
        }
    }
    draw_annotations(&mut buf, map, p, marks, &lay, &fe)
        .map_err(|e| RenderError::Png(format!("figure drawing: {e}")))?;
    Ok((buf, lay))
}

fn draw_annotations(
    buf: &mut [u8],
    map: &SkyMap,
    p: Preview,
    marks: &FigureMarks,
    lay: &FigureLayout,
    fe: &Fisheye,
) -> Result<(), Box<dyn std::error::Error>> {
    let f = lay.font_px;
    let root = BitMapBackend::with_buffer(buf, (lay.width as u32, lay.height as u32)).into_drawing_area();
    let font = |k: f64| (FONT_FAMILY, (k * f).max(8.0)).into_font();
    let at = |hp: HPos, vp: VPos| Pos::new(hp, vp);
    let ip = |x: f64, y: f64| ((lay.left as f64 + x).round() as i32, (lay.top as f64 + y).round() as i32);
    let r_px = fe.radius_px();
    let (cx, cy) = (r_px, r_px);
    let lw = ((f / 12.0).round() as u32).max(1);
    // Title and subtitle.
    let max_chars = (lay.width as f64 / (0.62 * f * 0.55)) as usize;
    root.draw(&Text::new(
        cut(&marks.text.title, (lay.width as f64 / (0.9 * f * 0.6)) as usize),
        ((0.4 * f) as i32, (0.8 * f) as i32),
        font(0.9).color(&BLACK).pos(at(HPos::Left, VPos::Center)),
    ))?;
    root.draw(&Text::new(
        cut(&marks.text.subtitle, max_chars),
        ((0.4 * f) as i32, (1.8 * f) as i32),
        font(0.62).color(&RGBColor(60, 60, 60)).pos(at(HPos::Left, VPos::Center)),
    ))?;
    // Horizon and zenith-angle rings.
    let ring = WHITE.mix(0.75).stroke_width(lw);
    for z in RING_ZENITH_DEG {
        let r = r_px * z / 90.0;
        root.draw(&Circle::new(ip(cx, cy), r.round() as i32, ring))?;
        let d = std::f64::consts::FRAC_1_SQRT_2 * r;
        let pos = ip(cx + d + 0.15 * f, cy + d + 0.15 * f);
        let label = format!("{z:.0}\u{b0}");
        root.draw(&Text::new(
            label.clone(),
            (pos.0 + 1, pos.1 + 1),
            font(0.55).color(&BLACK).pos(at(HPos::Left, VPos::Top)),
        ))?;
        root.draw(&Text::new(label, pos, font(0.55).color(&WHITE).pos(at(HPos::Left, VPos::Top))))?;
    }
    root.draw(&Circle::new(ip(cx, cy), r_px.round() as i32, BLACK.stroke_width(lw)))?;
    // Compass letters.
    for (s, x, y) in [
        ("N", cx, -1.4 * f),
        ("S", cx, 2.0 * r_px + 1.4 * f),
        ("E", -1.5 * f, cy),
        ("W", 2.0 * r_px + 1.5 * f, cy),
    ] {
        root.draw(&Text::new(s, ip(x, y), font(0.85).color(&BLACK).pos(at(HPos::Center, VPos::Center))))?;
    }
    // Outlines (FOV).
    for outline in &marks.outlines {
        let mut piece: Vec<(i32, i32)> = Vec::new();
        let mut pieces = Vec::new();
        for v in outline.iter().chain(outline.first()) {
            match fe.position_of_view(*v) {
                Some((x, y)) => piece.push(ip(x, y)),
                None if !piece.is_empty() => pieces.push(std::mem::take(&mut piece)),
                None => {}
            }
        }
        pieces.push(piece);
        for pc in pieces.into_iter().filter(|p| p.len() > 1) {
            root.draw(&PathElement::new(pc.clone(), BLACK.mix(0.6).stroke_width(lw + 2)))?;
            root.draw(&PathElement::new(pc, WHITE.stroke_width(lw)))?;
        }
    }
    // Sun (circle) and anti-sun (triangle); below the horizon: at the rim, outside the disc.
    let mark_r = 0.45 * f;
    if let Some(sun) = marks.sun_world.filter(|s| s.is_finite() && s.length() > 0.0) {
        for (v, is_sun) in [(sun, true), (-sun, false)] {
            let (x, y) = match fe.position_of_view(v) {
                Some(q) => q,
                None => {
                    let h = v.x.hypot(v.y).max(1e-300);
                    let rr = r_px + mark_r + 2.0;
                    (cx - v.x / h * rr, cy - v.y / h * rr)
                }
            };
            let (px, py) = ip(x, y);
            let m = mark_r.round() as i32;
            if is_sun {
                root.draw(&Circle::new((px, py), m, BLACK.stroke_width(lw + 2)))?;
                root.draw(&Circle::new((px, py), m, RGBColor(255, 230, 0).stroke_width(lw)))?;
            } else {
                let tri =
                    vec![(px, py - m), (px + m, py + m * 3 / 4), (px - m, py + m * 3 / 4), (px, py - m)];
                root.draw(&PathElement::new(tri.clone(), BLACK.stroke_width(lw + 2)))?;
                root.draw(&PathElement::new(tri, RGBColor(0, 230, 255).stroke_width(lw)))?;
            }
        }
    }
    // Colour bar frame, ticks, numbers, unit.
    let (bx, by, bw, bh) = lay.bar;
    let (bx, by, bw, bh) = (bx as i32, by as i32, bw as i32, bh as i32);
    root.draw(&Rectangle::new([(bx - 1, by - 1), (bx + bw, by + bh)], BLACK.stroke_width(1)))?;
    let (ticks, unit) = bar_ticks(map, p);
    for (t, label) in ticks {
        let y = by + ((1.0 - t) * f64::from(bh - 1)).round() as i32;
        root.draw(&PathElement::new(
            vec![(bx + bw, y), (bx + bw + (0.3 * f) as i32, y)],
            BLACK.stroke_width(lw),
        ))?;
        root.draw(&Text::new(
            label,
            (bx + bw + (0.45 * f) as i32, y),
            font(0.6).color(&BLACK).pos(at(HPos::Left, VPos::Center)),
        ))?;
    }
    root.draw(&Text::new(
        unit,
        (bx, by - (0.7 * f) as i32),
        font(0.6).color(&BLACK).pos(at(HPos::Left, VPos::Center)),
    ))?;
    // Legend of the marks.
    let mut lines: Vec<String> = vec![
        "rings: zenith angle 30\u{b0}, 60\u{b0}".into(),
        "\u{25cb} sun   \u{25b3} anti-sun".into(),
        "(at the rim: below the horizon,".into(),
        " drawn at its azimuth)".into(),
    ];
    if let Some(l) = &marks.outline_label {
        lines.push(format!("white: {l}"));
    }
    lines.push("fisheye, equidistant; zenith".into());
    lines.push("at the centre, seen looking up".into());
    if p == Preview::Aop {
        lines.push(format!("colour weight min(DoP/{AOP_FULL_COLOUR_DOP}, 1):"));
        lines.push("grey = unpolarized".into());
    }
    let mut y = by + bh + (1.2 * f) as i32;
    for l in lines {
        root.draw(&Text::new(
            l,
            (bx - (0.2 * f) as i32, y),
            font(0.55).color(&BLACK).pos(at(HPos::Left, VPos::Center)),
        ))?;
        y += (0.8 * f) as i32;
    }
    root.present()?;
    Ok(())
}

/// Encodes the annotated figure of a preview as PNG (RGB, fast deflate).
pub fn encode_figure_png(map: &SkyMap, p: Preview, marks: &FigureMarks) -> Result<Vec<u8>, RenderError> {
    let (rgb, lay) = figure_rgb(map, p, marks)?;
    let mut buf = Vec::new();
    PngEncoder::new_with_quality(&mut buf, CompressionType::Fast, FilterType::Sub)
        .write_image(&rgb, lay.width as u32, lay.height as u32, image::ExtendedColorType::Rgb8)
        .map_err(|e| RenderError::Png(e.to_string()))?;
    Ok(buf)
}

/// The annotated figure of a preview with the title, site, time, model and sun of a map header.
pub fn encode_header_figure_png(
    map: &SkyMap,
    p: Preview,
    header: &MapHeader,
) -> Result<Vec<u8>, RenderError> {
    let marks = FigureMarks {
        text: FigureText::from_header(header, p),
        sun_world: Some(sun_of_header(header)),
        ..FigureMarks::default()
    };
    encode_figure_png(map, p, &marks)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::dop_aop;
    use crate::preview::preview_rgba;

    fn map(n: usize) -> SkyMap {
        SkyMap::from_views(n, |_, _, v| {
            let (d, a) = dop_aop(glam::DVec4::new(1.0 + v.z, 0.5 * v.x, 0.5 * v.y, 0.0));
            [(1.0 + v.z) as f32, f32::NAN, f32::NAN, d as f32, a as f32]
        })
    }

    /// The disc pixels away from the drawn marks are exactly the preview's colours, at the offset
    /// of the layout; outside the disc and margins the canvas is white.
    #[test]
    fn disc_pixels_are_the_previews_and_the_marks_are_drawn() {
        let n = 256;
        let m = map(n);
        let header = MapHeader {
            time_utc: "2014-06-21T02:00:00Z".into(),
            sun_azimuth_deg: 100.0,
            sun_zenith_deg: 40.0,
            ..MapHeader::default()
        };
        for p in [Preview::Radiance, Preview::Dop, Preview::Aop] {
            let marks = FigureMarks {
                text: FigureText::from_header(&header, p),
                sun_world: Some(sun_of_header(&header)),
                ..Default::default()
            };
            let (rgb, lay) = figure_rgb(&m, p, &marks).unwrap();
            let rgba = preview_rgba(&m, p);
            let fe = Fisheye::new(n);
            let (r, f) = (fe.radius_px(), lay.font_px);
            let sun = fe.position_of_view(sun_of_header(&header)).unwrap();
            let (mut same, mut checked) = (0, 0);
            for row in 0..n {
                for col in 0..n {
                    let (x, y) = (col as f64 + 0.5 - r, row as f64 + 0.5 - r);
                    let rho = x.hypot(y);
                    // Away from the rings, the horizon, their labels and the sun mark.
                    let near_ring = [30.0, 60.0, 90.0].iter().any(|z| (rho - r * z / 90.0).abs() < 3.0);
                    let near_sun = (col as f64 - sun.0).hypot(row as f64 - sun.1) < f;
                    let label_zone = x > 0.0 && y > 0.0;
                    if rho > r - 3.0 || near_ring || near_sun || label_zone {
                        continue;
                    }
                    checked += 1;
                    let c = 3 * ((lay.top + row) * lay.width + lay.left + col);
                    if rgb[c..c + 3] == rgba[4 * (row * n + col)..4 * (row * n + col) + 3] {
                        same += 1;
                    }
                }
            }
            assert_eq!(same, checked, "{p:?}");
            // The sun ring is yellow somewhere near the sun.
            let yellow = (0..lay.height).flat_map(|y| (0..lay.width).map(move |x| (x, y))).any(|(x, y)| {
                let c = 3 * (y * lay.width + x);
                rgb[c..c + 3] == [255, 230, 0]
            });
            assert!(yellow, "{p:?}: no sun mark");
            // Text: the title band is not blank; the canvas corner is white.
            assert!(rgb[..3 * lay.width * (lay.top / 2)].iter().any(|&b| b < 128));
            assert_eq!(&rgb[3 * (lay.height * lay.width - 1)..], &[255, 255, 255]);
        }
    }

    #[test]
    fn bar_ticks_are_in_the_maps_units() {
        let m = map(64);
        let (ticks, unit) = bar_ticks(&m, Preview::Radiance);
        let (max, d) = tone_of(&m);
        // Top tick = the maximum S0; bottom = max / 10^D.
        assert_eq!(ticks.last().unwrap().1, crate::plot::format_sig(max, 3));
        assert_eq!(ticks[0].1, crate::plot::format_sig(max / 10f64.powf(d), 3));
        assert!(unit.contains("sr"));
        let (ticks, _) = bar_ticks(&m, Preview::Aop);
        assert_eq!(
            ticks.iter().map(|t| t.1.as_str()).collect::<Vec<_>>(),
            ["-90\u{b0}", "-45\u{b0}", "0\u{b0}", "45\u{b0}", "90\u{b0}"]
        );
    }

    #[test]
    fn png_decodes_to_the_layout_size() {
        for n in [16usize, 65, 512] {
            let png = encode_figure_png(&map(n), Preview::Dop, &FigureMarks::default()).unwrap();
            let img = image::load_from_memory(&png).unwrap();
            let lay = FigureLayout::new(n);
            assert_eq!((img.width() as usize, img.height() as usize), (lay.width, lay.height));
        }
    }
}
