//! Line plots to PNG (plotters, bitmap backend, the committed DejaVu Sans font).
//!
//! A [`LinePlot`] is plain data (title, axis labels, named series of `(x, y)` points, optional shaded
//! x-bands); [`render_png`] draws it into an RGB buffer with plotters and encodes it with the `image`
//! crate's PNG encoder. No file I/O: the caller writes the bytes atomically.
//!
//! ## Design decisions
//! * The font is `assets/fonts/DejaVuSans.ttf` compiled in with `include_bytes!` and registered once
//!   with plotters' ab_glyph backend under the family name `sans-serif`, so plots look the same on
//!   every machine and need no system fontconfig.
//! * Non-finite points are skipped and split a series into separate line pieces, so a flagged NaN
//!   sample never draws a line to nowhere.
//! * Axis ranges default to the data's bounding box with 5 % margins (a degenerate range is widened to
//!   +-0.5 around its value); a plot without any finite point gets `[0, 1]` on both axes.

use std::sync::OnceLock;

use image::ImageEncoder;
use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::error::RenderError;

/// The committed DejaVu Sans (see `assets/fonts/DejaVu-LICENSE.txt`).
static FONT_TTF: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// Family name under which the font is registered with plotters.
const FONT_FAMILY: &str = "sans-serif";

/// Line colours, in series order (matplotlib's "tab10" first six), then repeating.
const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// Fill colour of the shaded x-bands (pale yellow, like the paper's Figure 5).
const BAND_COLOR: RGBColor = RGBColor(255, 244, 176);

/// One named series of `(x, y)` points, drawn as a polyline in the given order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// Points `(x, y)`; non-finite ones break the line.
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// A series from a name and its points.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self { name: name.into(), points }
    }
}

/// A line plot: title, axis labels, series, optional fixed ranges and shaded x-intervals.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LinePlot {
    /// Title above the plot area.
    pub title: String,
    /// Label of the x axis (with its unit).
    pub x_label: String,
    /// Label of the y axis (with its unit).
    pub y_label: String,
    /// The series, drawn in order with the palette colours.
    pub series: Vec<Series>,
    /// Fixed x range `(min, max)`; `None` = the data's range with margins.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range `(min, max)`; `None` = the data's range with margins.
    pub y_range: Option<(f64, f64)>,
    /// Shaded x-intervals `(x0, x1)` drawn behind the series (e.g. where two methods coincide).
    pub x_bands: Vec<(f64, f64)>,
}

impl LinePlot {
    /// An empty plot with a title and axis labels.
    pub fn new(title: impl Into<String>, x_label: impl Into<String>, y_label: impl Into<String>) -> Self {
        Self { title: title.into(), x_label: x_label.into(), y_label: y_label.into(), ..Self::default() }
    }

    /// Adds a series (builder style).
    pub fn with_series(mut self, name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        self.series.push(Series::new(name, points));
        self
    }
}

/// Registers the committed font with plotters once per process.
fn ensure_font() -> Result<(), RenderError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED
        .get_or_init(|| plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT_TTF).is_ok());
    if ok {
        Ok(())
    } else {
        Err(RenderError::Png("the committed font DejaVuSans.ttf could not be parsed".into()))
    }
}

/// Range of the finite values, widened by 5 % (or +-0.5 when degenerate); `[0, 1]` when empty.
fn auto_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= f64::EPSILON * lo.abs().max(1.0) {
        return (lo - 0.5, hi + 0.5);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// Checks a user-given range: finite and increasing.
fn checked_range(r: (f64, f64), axis: &str) -> Result<(f64, f64), RenderError> {
    if r.0.is_finite() && r.1.is_finite() && r.0 < r.1 {
        Ok(r)
    } else {
        Err(RenderError::Png(format!("{axis} range ({}, {}) must be finite and increasing", r.0, r.1)))
    }
}

/// The finite runs of a series (a non-finite point ends a run).
fn finite_runs(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut cur = Vec::new();
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            cur.push((x, y));
        } else if !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

/// Draws the plot into an RGB8 buffer of `width_px * height_px * 3` bytes.
fn draw_rgb(plot: &LinePlot, width_px: u32, height_px: u32) -> Result<Vec<u8>, RenderError> {
    let err = |e: &dyn std::fmt::Display| RenderError::Png(format!("plot drawing: {e}"));
    let x_range = match plot.x_range {
        Some(r) => checked_range(r, "x")?,
        None => auto_range(plot.series.iter().flat_map(|s| s.points.iter().map(|p| p.0))),
    };
    let y_range = match plot.y_range {
        Some(r) => checked_range(r, "y")?,
        None => auto_range(plot.series.iter().flat_map(|s| s.points.iter().map(|p| p.1))),
    };
    let mut buf = vec![255u8; width_px as usize * height_px as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width_px, height_px)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let scale = f64::from(height_px.min(width_px)) / 480.0;
        let font_px = |base: f64| (base * scale).max(8.0);
        let mut chart = ChartBuilder::on(&root)
            .caption(&plot.title, (FONT_FAMILY, font_px(20.0)))
            .margin((10.0 * scale).max(4.0) as u32)
            .margin_right((30.0 * scale).max(12.0) as u32)
            .x_label_area_size((40.0 * scale).max(20.0) as u32)
            .y_label_area_size((60.0 * scale).max(30.0) as u32)
            .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)
            .map_err(|e| err(&e))?;
        for &(a, b) in &plot.x_bands {
            let (a, b) = (a.max(x_range.0), b.min(x_range.1));
            if a < b {
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(a, y_range.0), (b, y_range.1)],
                        BAND_COLOR.filled(),
                    )))
                    .map_err(|e| err(&e))?;
            }
        }
        chart
            .configure_mesh()
            .x_desc(plot.x_label.as_str())
            .y_desc(plot.y_label.as_str())
            .label_style((FONT_FAMILY, font_px(13.0)))
            .axis_desc_style((FONT_FAMILY, font_px(15.0)))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| err(&e))?;
        let stroke = (2.0 * scale).round().max(1.0) as u32;
        for (k, s) in plot.series.iter().enumerate() {
            let color = PALETTE[k % PALETTE.len()];
            let style = color.stroke_width(stroke);
            let runs = finite_runs(&s.points);
            for (j, run) in runs.into_iter().enumerate() {
                let drawn = chart.draw_series(LineSeries::new(run, style)).map_err(|e| err(&e))?;
                if j == 0 && !s.name.is_empty() {
                    drawn.label(s.name.as_str()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(stroke))
                    });
                }
            }
        }
        if plot.series.iter().any(|s| !s.name.is_empty()) {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font((FONT_FAMILY, font_px(13.0)))
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
    }
    Ok(buf)
}

/// Renders a line plot to PNG bytes of `width_px` x `height_px` (RGB, 8 bit).
///
/// Errors: a zero size ([`RenderError::EmptyMap`]), a fixed range that is not finite and increasing,
/// or a drawing/encoding failure ([`RenderError::Png`]).
pub fn render_png(plot: &LinePlot, width_px: u32, height_px: u32) -> Result<Vec<u8>, RenderError> {
    if width_px == 0 || height_px == 0 {
        return Err(RenderError::EmptyMap);
    }
    if width_px < 64 || height_px < 64 {
        return Err(RenderError::Png(format!(
            "plot size {width_px} x {height_px} px is too small (at least 64 x 64)"
        )));
    }
    ensure_font()?;
    let rgb = draw_rgb(plot, width_px, height_px)?;
    let mut png = Vec::new();
    PngEncoder::new_with_quality(&mut png, CompressionType::Default, FilterType::Adaptive)
        .write_image(&rgb, width_px, height_px, image::ExtendedColorType::Rgb8)
        .map_err(|e| RenderError::Png(e.to_string()))?;
    Ok(png)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine_plot() -> LinePlot {
        let pts =
            |k: f64| (0..=180).map(|i| (f64::from(i), k * (f64::from(i).to_radians() * 2.0).sin())).collect();
        let mut p = LinePlot::new("error vs input angle", "phi (deg)", "error (deg)")
            .with_series("a", pts(1.0))
            .with_series("b", pts(0.5));
        p.x_bands.push((20.0, 40.0));
        p
    }

    fn decode(png: &[u8]) -> image::RgbImage {
        image::load_from_memory_with_format(png, image::ImageFormat::Png).map(|i| i.to_rgb8()).unwrap()
    }

    #[test]
    fn png_has_size_and_is_not_blank() {
        let png = render_png(&sine_plot(), 640, 400).unwrap();
        let img = decode(&png);
        assert_eq!((img.width(), img.height()), (640, 400));
        let non_white = img.pixels().filter(|p| p.0 != [255, 255, 255]).count();
        // Axes, text and two curves: far more than a few pixels, far less than everything.
        assert!(non_white > 2000, "only {non_white} non-white pixels");
        assert!(non_white < 640 * 400 / 2, "{non_white} non-white pixels");
        // The first series' colour appears (the curve is drawn).
        let c = PALETTE[0].0;
        let blue = img.pixels().filter(|p| p.0 == [PALETTE[0].0, PALETTE[0].1, PALETTE[0].2]).count();
        assert!(blue > 200, "series colour {c} drawn on {blue} pixels only");
        // The shaded band is drawn.
        assert!(img.pixels().any(|p| p.0 == [BAND_COLOR.0, BAND_COLOR.1, BAND_COLOR.2]));
    }

    #[test]
    fn text_is_rendered_with_the_committed_font() {
        // Same data, title differs: the pixels must differ (the caption is actually drawn).
        let a = sine_plot();
        let mut b = sine_plot();
        b.title = "a completely different title".into();
        let (ia, ib) =
            (decode(&render_png(&a, 320, 240).unwrap()), decode(&render_png(&b, 320, 240).unwrap()));
        assert_ne!(ia.as_raw(), ib.as_raw());
    }

    #[test]
    fn nan_points_and_empty_plots_render() {
        let p = LinePlot::new("t", "x", "y")
            .with_series("nan", vec![(0.0, 1.0), (1.0, f64::NAN), (2.0, 3.0), (3.0, 2.0)]);
        assert_eq!(decode(&render_png(&p, 200, 150).unwrap()).width(), 200);
        let empty = LinePlot::new("empty", "x", "y");
        assert_eq!(decode(&render_png(&empty, 200, 150).unwrap()).height(), 150);
    }

    #[test]
    fn bad_sizes_and_ranges_are_errors() {
        assert!(matches!(render_png(&sine_plot(), 0, 100), Err(RenderError::EmptyMap)));
        assert!(matches!(render_png(&sine_plot(), 10, 100), Err(RenderError::Png(_))));
        let mut p = sine_plot();
        p.y_range = Some((1.0, 1.0));
        assert!(matches!(render_png(&p, 200, 200), Err(RenderError::Png(_))));
    }

    #[test]
    fn auto_range_margins() {
        assert_eq!(auto_range([0.0, 10.0].into_iter()), (-0.5, 10.5));
        assert_eq!(auto_range([2.0, 2.0].into_iter()), (1.5, 2.5));
        assert_eq!(auto_range([f64::NAN].into_iter()), (0.0, 1.0));
    }
}
