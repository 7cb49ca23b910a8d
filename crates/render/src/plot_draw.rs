//! Drawing [`super::LinePlot`]s and [`super::PanelFigure`]s with plotters into an RGB buffer,
//! and the PNG encoding.

use image::ImageEncoder;
use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use plotters::prelude::*;

use super::{
    BAND_COLOR, FONT_FAMILY, LinePlot, PALETTE, PanelFigure, SeriesStyle, Ticked, auto_range, checked_range,
    clip_segment, clipped_runs, data_note, ensure_font, nice_ticks, tick_labels, tick_step,
};
use crate::error::RenderError;

/// The y values a plot's range must hold: every point, and the ends of its error bars.
fn y_extent(plot: &LinePlot) -> Vec<f64> {
    let mut ys = Vec::new();
    for s in &plot.series {
        for (i, p) in s.points.iter().enumerate() {
            ys.push(p.1);
            if let Some(&e) = s.y_err.get(i).filter(|e| e.is_finite() && **e > 0.0) {
                ys.extend([p.1 - e, p.1 + e]);
            }
        }
    }
    ys
}

/// The x values a plot's range must hold (the categories' slots for a categorical axis).
fn x_extent(plot: &LinePlot) -> Vec<f64> {
    let mut xs: Vec<f64> = plot.series.iter().flat_map(|s| s.points.iter().map(|p| p.0)).collect();
    if !plot.x_categories.is_empty() {
        xs.extend([-0.5, plot.x_categories.len() as f64 - 0.5]);
    }
    xs
}

/// The x and y ranges of a panel: fixed, or the data's (a categorical axis: exactly the slots).
/// An x range and a y range.
type Ranges = ((f64, f64), (f64, f64));

fn ranges_of(plot: &LinePlot, xs: &[f64], ys: &[f64]) -> Result<Ranges, RenderError> {
    let x = match plot.x_range {
        Some(r) => checked_range(r, "x")?,
        None if !plot.x_categories.is_empty() => (-0.5, plot.x_categories.len() as f64 - 0.5),
        None => auto_range(xs.iter().copied()),
    };
    let y = match plot.y_range {
        Some(r) => checked_range(r, "y")?,
        None => auto_range(ys.iter().copied()),
    };
    Ok((x, y))
}

/// Font sizes and strokes for a canvas of `width_px x height_px`.
#[derive(Clone, Copy)]
struct Scale {
    k: f64,
}

impl Scale {
    fn new(width_px: u32, height_px: u32) -> Self {
        Self { k: f64::from(height_px.min(width_px)) / 480.0 }
    }
    fn font(self, base: f64) -> f64 {
        (base * self.k).max(8.0)
    }
    fn stroke(self) -> u32 {
        (2.0 * self.k).round().max(1.0) as u32
    }
}

/// A legend entry: name, palette index, style; `None` palette index = the shaded band.
type LegendEntry = (String, Option<usize>, SeriesStyle);

/// Every named series once (by name and colour), then the band's entry.
fn legend_entries(plots: &[&LinePlot]) -> Vec<LegendEntry> {
    let mut out: Vec<LegendEntry> = Vec::new();
    for p in plots {
        for (k, s) in p.series.iter().enumerate() {
            let e = (s.name.clone(), Some(s.color.unwrap_or(k)), s.style);
            if !s.name.is_empty() && !out.iter().any(|o| o.0 == e.0 && o.1 == e.1) {
                out.push(e);
            }
        }
    }
    for p in plots {
        if !p.x_bands_label.is_empty() && !p.x_bands.is_empty() {
            let e = (p.x_bands_label.clone(), None, SeriesStyle::Line);
            if !out.contains(&e) {
                out.push(e);
            }
        }
    }
    out
}

/// Layout of the legend band: entry width, entries per row, height.
fn legend_layout(
    entries: &[LegendEntry],
    notes: usize,
    width_px: u32,
    height_px: u32,
    sc: Scale,
) -> (u32, usize, u32) {
    let row_h = (sc.font(13.0) * 1.5).ceil() as u32;
    let max_label = entries.iter().map(|e| e.0.chars().count()).max().unwrap_or(0) as f64;
    let entry_w = ((max_label * 0.6 * sc.font(13.0)) + 40.0 * sc.k.max(0.5)).ceil() as u32;
    let per_row = (width_px / entry_w.max(1)).max(1) as usize;
    let rows = entries.len().div_ceil(per_row) as u32 + notes as u32;
    let h = if rows == 0 { 0 } else { rows * row_h + row_h / 2 };
    (entry_w, per_row, h.min(height_px / 3))
}

/// Cuts `s` to at most `max_chars` characters, with an ellipsis when cut.
fn cut_to(s: &str, max_chars: usize) -> String {
    if s.chars().count() <= max_chars {
        return s.to_string();
    }
    let mut t: String = s.chars().take(max_chars.saturating_sub(1)).collect();
    t.push('\u{2026}');
    t
}

/// The legend's entries and notes cut (with an ellipsis) to what fits in one line of the figure's
/// width at the character width [`legend_layout`] assumes, so that a long label neither runs off
/// the canvas nor over the next column.
fn fitted_legend(
    entries: Vec<LegendEntry>,
    notes: Vec<String>,
    width_px: u32,
    sc: Scale,
) -> (Vec<LegendEntry>, Vec<String>) {
    // An entry is its swatch (40 px at scale 1) and its label; a note starts 10 px in.
    let fit = |px: f64, font: f64| ((px.max(0.0) / (0.6 * font)) as usize).max(4);
    let label_px = f64::from(width_px) - 40.0 * sc.k.max(0.5) - 10.0;
    let entries = entries
        .into_iter()
        .map(|(name, c, st)| (cut_to(&name, fit(label_px, sc.font(13.0))), c, st))
        .collect();
    let notes = notes.iter().map(|n| cut_to(n, fit(f64::from(width_px) - 20.0, sc.font(12.0)))).collect();
    (entries, notes)
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

fn draw_err(e: &dyn std::fmt::Display) -> RenderError {
    RenderError::Png(format!("plot drawing: {e}"))
}

/// Draws one panel (caption, axes, bands, series, note) into `area` with the given ranges.
fn draw_panel(
    area: &Area<'_>,
    plot: &LinePlot,
    x_range: (f64, f64),
    y_range: (f64, f64),
    sc: Scale,
    caption_px: f64,
) -> Result<(), RenderError> {
    let err = |e: &dyn std::fmt::Display| draw_err(e);
    let categorical = !plot.x_categories.is_empty();
    let x_ticks: Vec<f64> = if categorical {
        (0..plot.x_categories.len()).map(|i| i as f64).collect()
    } else {
        nice_ticks(x_range.0, x_range.1, 8)
    };
    let y_ticks = nice_ticks(y_range.0, y_range.1, 6);
    let x_labels = if categorical {
        plot.x_categories.clone()
    } else {
        tick_labels(&x_ticks, tick_step(&x_ticks, x_range.0, x_range.1))
    };
    let y_labels = tick_labels(&y_ticks, tick_step(&y_ticks, y_range.0, y_range.1));
    let label_of = |ticks: &[f64], labels: &[String], v: f64| {
        ticks
            .iter()
            .zip(labels)
            .min_by(|a, b| (a.0 - v).abs().total_cmp(&(b.0 - v).abs()))
            .map(|(_, l)| l.clone())
            .unwrap_or_default()
    };
    let stroke = sc.stroke();
    let mut builder = ChartBuilder::on(area);
    if !plot.title.is_empty() {
        builder.caption(&plot.title, (FONT_FAMILY, caption_px));
    }
    let mut chart = builder
        .margin((10.0 * sc.k).max(4.0) as u32)
        .margin_right((30.0 * sc.k).max(12.0) as u32)
        .x_label_area_size((40.0 * sc.k).max(20.0) as u32)
        .y_label_area_size((80.0 * sc.k).max(30.0) as u32)
        .build_cartesian_2d(
            Ticked { range: x_range, ticks: x_ticks.clone() },
            Ticked { range: y_range, ticks: y_ticks.clone() },
        )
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
    let x_fmt = |v: &f64| label_of(&x_ticks, &x_labels, *v);
    let y_fmt = |v: &f64| label_of(&y_ticks, &y_labels, *v);
    chart
        .configure_mesh()
        .x_desc(plot.x_label.as_str())
        .y_desc(plot.y_label.as_str())
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style((FONT_FAMILY, sc.font(13.0)))
        .axis_desc_style((FONT_FAMILY, sc.font(15.0)))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| err(&e))?;
    let rect = (x_range, y_range);
    let inside = |p: (f64, f64)| p.0 >= x_range.0 && p.0 <= x_range.1 && p.1 >= y_range.0 && p.1 <= y_range.1;
    let cap = 0.008 * (x_range.1 - x_range.0);
    for (k, s) in plot.series.iter().enumerate() {
        let color = PALETTE[s.color.unwrap_or(k) % PALETTE.len()];
        let r = stroke as i32 + 1;
        if s.style != SeriesStyle::Points {
            let width = if s.style == SeriesStyle::Line { stroke } else { (stroke / 2).max(1) };
            for run in clipped_runs(&s.points, rect) {
                if run.len() == 1 {
                    chart
                        .draw_series(std::iter::once(Circle::new(run[0], r, color.filled())))
                        .map_err(|e| err(&e))?;
                } else {
                    chart
                        .draw_series(LineSeries::new(run, color.stroke_width(width)))
                        .map_err(|e| err(&e))?;
                }
            }
        }
        if s.style == SeriesStyle::Line {
            continue;
        }
        for (i, &(x, y)) in s.points.iter().enumerate() {
            if !(x.is_finite() && y.is_finite()) {
                continue;
            }
            if let Some(&e) = s.y_err.get(i).filter(|e| e.is_finite() && **e > 0.0) {
                let bar = [
                    ((x, y - e), (x, y + e)),
                    ((x - cap, y - e), (x + cap, y - e)),
                    ((x - cap, y + e), (x + cap, y + e)),
                ];
                for (a, b) in bar {
                    if let Some((a, b)) = clip_segment(a, b, rect) {
                        chart
                            .draw_series(LineSeries::new([a, b], color.stroke_width(stroke.max(2) - 1)))
                            .map_err(|e| err(&e))?;
                    }
                }
            }
            if inside((x, y)) {
                chart
                    .draw_series(std::iter::once(Circle::new((x, y), r + 1, color.filled())))
                    .map_err(|e| err(&e))?;
            }
        }
    }
    if let Some(note) = data_note(plot) {
        let style = (FONT_FAMILY, sc.font(14.0)).into_font().color(&RGBColor(120, 120, 120));
        chart.plotting_area().draw(&Text::new(note, (x_range.0, y_range.1), style)).map_err(|e| err(&e))?;
    }
    Ok(())
}

/// Draws the legend band: a short line (or a marker, or a band swatch) and the name of each
/// entry, left to right, then the notes, one per line.
fn draw_legend(
    lower: &Area<'_>,
    entries: &[LegendEntry],
    notes: &[String],
    (entry_w, per_row): (u32, usize),
    sc: Scale,
) -> Result<(), RenderError> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let err = |e: &dyn std::fmt::Display| draw_err(e);
    let row_h = (sc.font(13.0) * 1.5).ceil() as i32;
    let stroke = sc.stroke();
    let left = Pos::new(HPos::Left, VPos::Center);
    for (j, (name, color, style)) in entries.iter().enumerate() {
        let (col, row) = ((j % per_row) as i32, (j / per_row) as i32);
        let x = 10 + col * entry_w as i32;
        let y = row_h / 2 + row * row_h + row_h / 2;
        let seg = (20.0 * sc.k.max(0.5)) as i32;
        match color {
            Some(k) => {
                let c = PALETTE[k % PALETTE.len()];
                if *style != SeriesStyle::Points {
                    lower
                        .draw(&PathElement::new(vec![(x, y), (x + seg, y)], c.stroke_width(stroke)))
                        .map_err(|e| err(&e))?;
                }
                if *style != SeriesStyle::Line {
                    lower
                        .draw(&Circle::new((x + seg / 2, y), stroke as i32 + 2, c.filled()))
                        .map_err(|e| err(&e))?;
                }
            }
            None => {
                let h = row_h / 3;
                lower
                    .draw(&Rectangle::new([(x, y - h), (x + seg, y + h)], BAND_COLOR.filled()))
                    .map_err(|e| err(&e))?;
            }
        }
        let style = (FONT_FAMILY, sc.font(13.0)).into_font().color(&BLACK).pos(left);
        lower.draw(&Text::new(name.as_str(), (x + seg + 6, y), style)).map_err(|e| err(&e))?;
    }
    let first = entries.len().div_ceil(per_row.max(1)) as i32;
    for (i, note) in notes.iter().enumerate() {
        let y = row_h / 2 + (first + i as i32) * row_h + row_h / 2;
        let style = (FONT_FAMILY, sc.font(12.0)).into_font().color(&RGBColor(70, 70, 70)).pos(left);
        lower.draw(&Text::new(note.as_str(), (10, y), style)).map_err(|e| err(&e))?;
    }
    Ok(())
}

/// Draws a figure of panels into an RGB8 buffer of `width_px * height_px * 3` bytes.
fn draw_figure(fig: &PanelFigure, width_px: u32, height_px: u32) -> Result<Vec<u8>, RenderError> {
    let err = |e: &dyn std::fmt::Display| draw_err(e);
    let sc = Scale::new(width_px, height_px);
    let plots: Vec<&LinePlot> = fig.panels.iter().collect();
    let (entries, notes) = fitted_legend(
        legend_entries(&plots),
        fig.notes.iter().chain(fig.panels.iter().flat_map(|p| p.notes.iter())).cloned().collect(),
        width_px,
        sc,
    );
    let (entry_w, per_row, legend_h) = legend_layout(&entries, notes.len(), width_px, height_px, sc);
    // Shared ranges: the union of every panel's data.
    let all_x: Vec<f64> = fig.panels.iter().flat_map(x_extent).collect();
    let all_y: Vec<f64> = fig.panels.iter().flat_map(y_extent).collect();
    let mut buf = vec![255u8; width_px as usize * height_px as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width_px, height_px)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let (upper, lower) = root.split_vertically(height_px - legend_h);
        let grid = if fig.title.is_empty() {
            upper
        } else {
            let title_h = (sc.font(20.0) * 1.8).ceil() as u32;
            let (top, rest) = upper.split_vertically(title_h);
            let style = (FONT_FAMILY, sc.font(20.0)).into_font().color(&BLACK).pos(
                plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Center,
                ),
            );
            top.draw(&Text::new(fig.title.as_str(), (width_px as i32 / 2, title_h as i32 / 2), style))
                .map_err(|e| err(&e))?;
            rest
        };
        let cols = fig.columns.max(1).min(fig.panels.len().max(1));
        let rows = fig.panels.len().div_ceil(cols).max(1);
        let cells = grid.split_evenly((rows, cols));
        let caption =
            if fig.panels.len() == 1 && fig.title.is_empty() { sc.font(20.0) } else { sc.font(15.0) };
        for (plot, cell) in fig.panels.iter().zip(cells.iter()) {
            let (own_x, own_y) = (x_extent(plot), y_extent(plot));
            let xs = if fig.share_x { &all_x } else { &own_x };
            let ys = if fig.share_y { &all_y } else { &own_y };
            let (x_range, y_range) = ranges_of(plot, xs, ys)?;
            draw_panel(cell, plot, x_range, y_range, sc, caption)?;
        }
        draw_legend(&lower, &entries, &notes, (entry_w, per_row), sc)?;
        root.present().map_err(|e| err(&e))?;
    }
    Ok(buf)
}

/// Checks the size and encodes the RGB8 figure as PNG.
fn encode(fig: &PanelFigure, width_px: u32, height_px: u32) -> Result<Vec<u8>, RenderError> {
    if width_px == 0 || height_px == 0 {
        return Err(RenderError::EmptyMap);
    }
    if width_px < 64 || height_px < 64 {
        return Err(RenderError::Png(format!(
            "plot size {width_px} x {height_px} px is too small (at least 64 x 64)"
        )));
    }
    ensure_font()?;
    let rgb = draw_figure(fig, width_px, height_px)?;
    let mut png = Vec::new();
    PngEncoder::new_with_quality(&mut png, CompressionType::Default, FilterType::Adaptive)
        .write_image(&rgb, width_px, height_px, image::ExtendedColorType::Rgb8)
        .map_err(|e| RenderError::Png(e.to_string()))?;
    Ok(png)
}

/// Renders a line plot to PNG bytes of `width_px` x `height_px` (RGB, 8 bit).
///
/// Errors: a zero size ([`RenderError::EmptyMap`]), a fixed range that is not finite and increasing,
/// or a drawing/encoding failure ([`RenderError::Png`]).
pub fn render_png(plot: &LinePlot, width_px: u32, height_px: u32) -> Result<Vec<u8>, RenderError> {
    let fig = PanelFigure { panels: vec![plot.clone()], columns: 1, ..PanelFigure::default() };
    encode(&fig, width_px, height_px)
}

/// Renders a figure of panels to PNG bytes (errors as [`render_png`]).
pub fn render_panels_png(fig: &PanelFigure, width_px: u32, height_px: u32) -> Result<Vec<u8>, RenderError> {
    encode(fig, width_px, height_px)
}

/// [`PanelFigure::small_multiples`] of `plot` as PNG (one panel per series, shared axes).
pub fn render_small_multiples_png(
    plot: &LinePlot,
    width_px: u32,
    height_px: u32,
) -> Result<Vec<u8>, RenderError> {
    encode(&PanelFigure::small_multiples(plot), width_px, height_px)
}

/// [`y_extent`] for the tests.
#[cfg(test)]
pub(super) fn y_extent_for_tests(plot: &LinePlot) -> Vec<f64> {
    y_extent(plot)
}

#[cfg(test)]
mod legend_tests {
    use super::*;

    /// A label or note longer than the figure is cut to the width (with an ellipsis), so that its
    /// legend column fits the canvas; short ones are kept as they are.
    #[test]
    fn long_legend_labels_are_cut_to_the_width() {
        for (w, h) in [(640u32, 400u32), (1200, 800), (320, 240)] {
            let sc = Scale::new(w, h);
            let long = "calibrated WLS with every unit of the array and a very long description ".repeat(5);
            let entries = vec![
                ("short".to_string(), Some(0), SeriesStyle::Line),
                (long.clone(), Some(1), SeriesStyle::Line),
            ];
            let (fitted, notes) = fitted_legend(entries, vec![long.clone(), "a note".into()], w, sc);
            assert_eq!(fitted[0].0, "short");
            assert_eq!(notes[1], "a note");
            assert!(fitted[1].0.ends_with('\u{2026}') && notes[0].ends_with('\u{2026}'));
            let (entry_w, per_row, _) = legend_layout(&fitted, notes.len(), w, h, sc);
            assert!(entry_w <= w && per_row >= 1, "{w}: entry {entry_w}");
            let note_px = notes[0].chars().count() as f64 * 0.6 * sc.font(12.0);
            assert!(note_px <= f64::from(w) - 20.0 + 1e-9, "{w}: note {note_px}");
        }
    }
}
