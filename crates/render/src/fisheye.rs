//! The equidistant fisheye projection of an all-sky camera looking straight up.
//!
//! Convention (stated in every file's metadata):
//! * square image of `size_px` x `size_px` pixels, columns growing to the right, rows growing down;
//!   pixel `(col, row)` covers `[col, col + 1) x [row, row + 1)` and is sampled at its centre;
//! * the zenith is at the image centre `(size_px / 2, size_px / 2)`, the horizon is the inscribed
//!   circle of radius `R = size_px / 2`;
//! * *equidistant*: the distance from the centre is proportional to the zenith angle,
//!   `r = R theta / (pi / 2)`;
//! * *north up, east left*, as the sky is seen by an observer lying on the ground looking up (an
//!   all-sky camera image, not a map seen from above): azimuth A (from north, clockwise, ENU) points
//!   to image offset `(dx, dy) = (-sin A, -cos A) r` (dy grows downwards), i.e. azimuth grows
//!   counter-clockwise on the image.

use glam::DVec3;
use std::f64::consts::FRAC_PI_2;

/// Equidistant fisheye, zenith at the centre, north up, east left (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fisheye {
    size_px: usize,
}

impl Fisheye {
    /// A projection onto a `size_px` x `size_px` image (`size_px >= 1`; callers validate).
    pub fn new(size_px: usize) -> Self {
        Self { size_px: size_px.max(1) }
    }

    /// Image width and height in pixels.
    pub fn size_px(&self) -> usize {
        self.size_px
    }

    /// Radius of the horizon circle in pixels (`size_px / 2`).
    pub fn radius_px(&self) -> f64 {
        self.size_px as f64 * 0.5
    }

    /// The view direction (ENU world frame, observer -> sky, unit) through the centre of pixel
    /// `(col, row)`, or `None` if the pixel centre lies on or outside the horizon circle.
    pub fn view_of_pixel(&self, col: usize, row: usize) -> Option<DVec3> {
        self.view_at(col as f64 + 0.5, row as f64 + 0.5)
    }

    /// The view direction at the continuous image position `(x, y)` (pixels; `x` right, `y` down),
    /// or `None` on or outside the horizon circle (below the horizon).
    pub fn view_at(&self, x: f64, y: f64) -> Option<DVec3> {
        let r_px = self.radius_px();
        // Normalised offsets: u to the right (west), v downwards (south).
        let u = (x - r_px) / r_px;
        let v = (y - r_px) / r_px;
        let rho = u.hypot(v);
        if rho >= 1.0 {
            return None;
        }
        if rho == 0.0 {
            return Some(DVec3::Z);
        }
        let theta = rho * FRAC_PI_2;
        let (st, ct) = theta.sin_cos();
        // East (+x) is to the left (-u), north (+y) is up (-v).
        Some(DVec3::new(-u / rho * st, -v / rho * st, ct))
    }

    /// The continuous image position `(x, y)` (pixels) of a view direction (need not be unit), or
    /// `None` below the horizon (`z < 0`). The inverse of [`Fisheye::view_at`].
    pub fn position_of_view(&self, view: DVec3) -> Option<(f64, f64)> {
        let d = view.normalize();
        if d.z.is_nan() || d.z < 0.0 {
            return None;
        }
        let r_px = self.radius_px();
        let h = d.x.hypot(d.y);
        if h == 0.0 {
            return Some((r_px, r_px));
        }
        let rho = d.z.clamp(-1.0, 1.0).acos() / FRAC_PI_2;
        let u = -d.x / h * rho;
        let v = -d.y / h * rho;
        Some((r_px + u * r_px, r_px + v * r_px))
    }

    /// The sky pixels of image row `row`, left to right: their view directions into `views` and
    /// columns into `cols` (both cleared first), bit for bit [`Fisheye::view_of_pixel`] at half
    /// the cost: column `size - 1 - col` has the offset `-u` of column `col` exactly (pixel centres
    /// are halves of integers), so its view is the mirror image `(-x, y, z)` (`hypot`, `sin_cos`
    /// and the divisions are symmetric in the sign of `u`). Likewise row `size - 1 - row` has the
    /// views `(x, -y, z)` of row `row` ([`Fisheye::mirror_rows`]).
    pub fn row_views(&self, row: usize, views: &mut Vec<DVec3>, cols: &mut Vec<usize>) {
        views.clear();
        cols.clear();
        let n = self.size_px;
        let mid = n / 2;
        for col in mid..n {
            match self.view_of_pixel(col, row) {
                Some(v) => {
                    views.push(v);
                    cols.push(col);
                }
                None => break, // rho grows with |u|: the rest of the row is below the horizon
            }
        }
        // Mirror columns n - 1 - c of the right half (the centre column of an odd size is its own).
        let mirrored: Vec<(DVec3, usize)> = views
            .iter()
            .zip(cols.iter())
            .filter(|(_, c)| n - 1 - **c < mid)
            .map(|(v, c)| (DVec3::new(-v.x, v.y, v.z), n - 1 - c))
            .rev()
            .collect();
        views.splice(0..0, mirrored.iter().map(|m| m.0));
        cols.splice(0..0, mirrored.iter().map(|m| m.1));
    }

    /// The columns of image row `row` whose pixel centres lie inside the horizon circle (the
    /// pixels [`Fisheye::view_of_pixel`] gives a view for), as one range, found with the same test
    /// by bisection over the right half (the distance from the centre grows with `|u|`, as
    /// [`Fisheye::row_views`] relies on) and mirrored to the left: `log2(n)` tests instead of `n`.
    pub fn row_span(&self, row: usize) -> std::ops::Range<usize> {
        let n = self.size_px;
        let mid = n / 2;
        let inside = |col: usize| {
            let r = self.radius_px();
            let (u, v) = ((col as f64 + 0.5 - r) / r, (row as f64 + 0.5 - r) / r);
            u.hypot(v) < 1.0
        };
        // First column at or right of the middle that is outside (n if none).
        let (mut lo, mut hi) = (mid, n);
        while lo < hi {
            let m = lo + (hi - lo) / 2;
            if inside(m) { lo = m + 1 } else { hi = m }
        }
        let end = lo;
        // Column n - 1 - c mirrors c; an empty right half leaves the row empty.
        let start = n - end;
        if start >= end { end..end } else { start..end }
    }

    /// The views of row `size - 1 - row` from those of row `row` ([`Fisheye::row_views`]): the
    /// mirror image `(x, -y, z)`, same columns.
    pub fn mirror_rows(views: &[DVec3], out: &mut Vec<DVec3>) {
        out.clear();
        out.extend(views.iter().map(|v| DVec3::new(v.x, -v.y, v.z)));
    }

    /// The pixel `(col, row)` containing a view direction, or `None` below the horizon or off the
    /// image.
    pub fn pixel_of_view(&self, view: DVec3) -> Option<(usize, usize)> {
        let (x, y) = self.position_of_view(view)?;
        let n = self.size_px as f64;
        if x < 0.0 || y < 0.0 || x >= n || y >= n {
            return None;
        }
        Some((x as usize, y as usize))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;
    use skypol_polar::{dir_from_zenith_azimuth, zenith_azimuth_of};

    #[test]
    fn round_trip_pixel_direction_pixel() {
        let f = Fisheye::new(101);
        let mut inside = 0;
        for row in 0..101 {
            for col in 0..101 {
                if let Some(v) = f.view_of_pixel(col, row) {
                    inside += 1;
                    assert_abs_diff_eq!(v.length(), 1.0, epsilon = 1e-12);
                    assert!(v.z > 0.0);
                    let (x, y) = f.position_of_view(v).unwrap();
                    assert_abs_diff_eq!(x, col as f64 + 0.5, epsilon = 1e-9);
                    assert_abs_diff_eq!(y, row as f64 + 0.5, epsilon = 1e-9);
                    assert_eq!(f.pixel_of_view(v), Some((col, row)));
                }
            }
        }
        // The disc covers pi/4 of the square.
        let frac = inside as f64 / (101.0 * 101.0);
        assert!((frac - std::f64::consts::FRAC_PI_4).abs() < 0.01, "{frac}");
    }

    #[test]
    fn north_up_east_left_zenith_centre() {
        let f = Fisheye::new(200);
        let h = FRAC_PI_2 * 0.999;
        // North on the horizon: top centre.
        let (x, y) = f.position_of_view(dir_from_zenith_azimuth(h, 0.0)).unwrap();
        assert_abs_diff_eq!(x, 100.0, epsilon = 1e-9);
        assert!(y < 1.0);
        // East: left edge; west: right edge; south: bottom.
        let (x, y) = f.position_of_view(dir_from_zenith_azimuth(h, FRAC_PI_2)).unwrap();
        assert!(x < 1.0);
        assert_abs_diff_eq!(y, 100.0, epsilon = 1e-9);
        let (x, _) = f.position_of_view(dir_from_zenith_azimuth(h, 3.0 * FRAC_PI_2)).unwrap();
        assert!(x > 199.0);
        let (_, y) = f.position_of_view(dir_from_zenith_azimuth(h, 2.0 * FRAC_PI_2)).unwrap();
        assert!(y > 199.0);
        // Zenith at the centre.
        assert_eq!(f.position_of_view(DVec3::Z), Some((100.0, 100.0)));
        // Top-left pixel quadrant looks north-east.
        let (_, az) = zenith_azimuth_of(f.view_of_pixel(60, 60).unwrap());
        assert_abs_diff_eq!(az, FRAC_PI_2 / 2.0, epsilon = 1e-12);
    }

    #[test]
    fn equidistant_radius_is_proportional_to_zenith_angle() {
        let f = Fisheye::new(1000);
        for deg in [10.0f64, 30.0, 45.0, 60.0, 89.0] {
            let (x, y) = f.position_of_view(dir_from_zenith_azimuth(deg.to_radians(), 1.234)).unwrap();
            let r = (x - 500.0).hypot(y - 500.0);
            assert_abs_diff_eq!(r, 500.0 * deg / 90.0, epsilon = 1e-9);
        }
    }

    #[test]
    fn row_views_and_mirrored_rows_are_view_of_pixel_bit_for_bit() {
        let bits = |v: DVec3| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
        for n in (1..=41).chain([64, 255, 256, 2048]) {
            let f = Fisheye::new(n);
            let (mut views, mut cols, mut mirrored) = (Vec::new(), Vec::new(), Vec::new());
            for row in 0..n {
                f.row_views(row, &mut views, &mut cols);
                let want: Vec<(usize, DVec3)> =
                    (0..n).filter_map(|c| f.view_of_pixel(c, row).map(|v| (c, v))).collect();
                assert_eq!(cols, want.iter().map(|w| w.0).collect::<Vec<_>>(), "n={n} row={row}");
                for (v, w) in views.iter().zip(&want) {
                    assert_eq!(bits(*v), bits(w.1), "n={n} row={row} col={}", w.0);
                }
                if n - 1 - row == row {
                    continue; // the middle row of an odd size is its own mirror (never mirrored)
                }
                Fisheye::mirror_rows(&views, &mut mirrored);
                for (v, c) in mirrored.iter().zip(&cols) {
                    let w = f.view_of_pixel(*c, n - 1 - row).unwrap();
                    assert_eq!(bits(*v), bits(w), "n={n} mirrored row of {row}, col {c}");
                }
            }
        }
    }

    /// The span of every row is exactly the set of columns with a view, for odd and even sizes.
    #[test]
    fn row_span_is_the_set_of_sky_pixels() {
        for n in (1..=70).chain([255, 256, 511, 512, 1023, 1024, 2047, 2048, 4096]) {
            let f = Fisheye::new(n);
            for row in 0..n {
                let span = f.row_span(row);
                for col in 0..n {
                    let sky = f.view_of_pixel(col, row).is_some();
                    assert_eq!(span.contains(&col), sky, "n={n} row={row} col={col} span={span:?}");
                }
            }
        }
    }

    #[test]
    fn below_horizon_has_no_pixel() {
        let f = Fisheye::new(64);
        assert_eq!(f.position_of_view(DVec3::new(0.3, 0.2, -0.1)), None);
        assert_eq!(f.view_of_pixel(0, 0), None);
        assert_eq!(f.view_of_pixel(63, 63), None);
        // The leftmost pixel of the middle row is just above the eastern horizon.
        let v = f.view_of_pixel(0, 32).unwrap();
        assert!(v.x > 0.99 && v.z > 0.0 && v.z < 0.05, "{v}");
    }
}
