//! All-sky snapshots for the run report: the DoP map of the light field at a time with the sensor's
//! fields of view (white circles) and the sun (a white cross) drawn on it, as PNG bytes.
//!
//! Projection and colours are the render crate's (equidistant fisheye, zenith at the centre, north
//! up, east left as seen looking up; viridis DoP with its colour bar).

use glam::{DQuat, DVec3};
use image::ImageEncoder;
use image::codecs::png::PngEncoder;
use skypol_polar::{LightField, perpendicular_basis};
use skypol_render::{Fisheye, preview::Preview, preview::preview_rgba, render_sky_map};

/// Pixels per side of the snapshots.
pub const SNAPSHOT_PX: usize = 384;

fn put(rgba: &mut [u8], n: usize, x: f64, y: f64) {
    if x < 0.0 || y < 0.0 || x >= n as f64 || y >= n as f64 {
        return;
    }
    let i = 4 * (y as usize * n + x as usize);
    rgba[i..i + 4].copy_from_slice(&[255, 255, 255, 255]);
}

/// The DoP map at `t_unix_s` with the FOV cones (boresights `boresights_body`, half-angle
/// `fov_half_angle_rad`, body -> world `attitude`) and the sun (`sun_world`, if above the horizon).
pub fn dop_snapshot_png(
    light: &dyn LightField,
    t_unix_s: f64,
    attitude: DQuat,
    boresights_body: &[DVec3],
    fov_half_angle_rad: f64,
    sun_world: Option<DVec3>,
) -> Result<Vec<u8>, String> {
    let map = render_sky_map(light, t_unix_s, SNAPSHOT_PX);
    let n = map.size_px;
    let mut rgba = preview_rgba(&map, Preview::Dop);
    let fe = Fisheye::new(n);
    for b_body in boresights_body {
        let b = (attitude * *b_body).normalize();
        let u = perpendicular_basis(b);
        let v = b.cross(u);
        let (s, c) = fov_half_angle_rad.sin_cos();
        for k in 0..720 {
            let a = k as f64 * std::f64::consts::TAU / 720.0;
            let d = c * b + s * (a.cos() * u + a.sin() * v);
            if let Some((x, y)) = fe.position_of_view(d) {
                put(&mut rgba, n, x, y);
            }
        }
    }
    if let Some(sun) = sun_world.filter(|s| s.z > 0.0)
        && let Some((x, y)) = fe.position_of_view(sun)
    {
        for k in -6..=6 {
            put(&mut rgba, n, x + k as f64, y);
            put(&mut rgba, n, x, y + k as f64);
        }
    }
    let mut buf = Vec::new();
    PngEncoder::new(&mut buf)
        .write_image(&rgba, n as u32, n as u32, image::ExtendedColorType::Rgba8)
        .map_err(|e| e.to_string())?;
    Ok(buf)
}

#[cfg(test)]
mod tests {
    use super::*;
    use skypol_polar::SpectralBands;

    /// A field of constant DoP 0.5 (AoP 0 in the basis returned).
    struct Uniform(SpectralBands);
    impl LightField for Uniform {
        fn bands(&self) -> &SpectralBands {
            &self.0
        }
        fn eval(&self, _t: f64, view: DVec3, out: &mut [glam::DVec4]) -> DVec3 {
            out[0] = glam::DVec4::new(1.0, 0.5, 0.0, 0.0);
            perpendicular_basis(view)
        }
    }

    /// The PNG decodes to the snapshot size, and a zenith FOV circle of 10 deg is drawn in white
    /// at the radius the equidistant projection puts it (10/90 of the horizon radius).
    #[test]
    fn fov_circle_is_drawn_at_the_projected_radius() {
        let f = Uniform(SpectralBands::single(550.0).unwrap());
        let png = dop_snapshot_png(&f, 0.0, DQuat::IDENTITY, &[DVec3::Z], 10f64.to_radians(), None).unwrap();
        let img = image::load_from_memory(&png).unwrap().to_rgba8();
        assert_eq!(img.width() as usize, SNAPSHOT_PX);
        let fe = Fisheye::new(SNAPSHOT_PX);
        let r = fe.radius_px() * 10.0 / 90.0;
        let (cx, cy) = fe.position_of_view(DVec3::Z).unwrap();
        let px = img.get_pixel((cx + r) as u32, cy as u32);
        assert_eq!(px.0, [255, 255, 255, 255]);
        let inside = img.get_pixel((cx + 0.5 * r) as u32, cy as u32);
        assert_ne!(inside.0, [255, 255, 255, 255]);
    }
}
