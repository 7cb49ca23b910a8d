//! Runs the stages of a render for instruction counting (callgrind) or timing:
//! `render_stages SIZE STAGES` with STAGES a comma list of `map`, `exr`, `png` (the three previews
//! one after another) and `products` (EXR and PNGs concurrently), on the default scenario's sky
//! (Rayleigh, 8 bands 355..705 nm, the default cloud layer), 2014-06-21 02:00 UTC at Changsha.
//! Compare e.g. `map` with `map,exr` to get the EXR's share.
use skypol_polar::SpectralBands;
use skypol_render::{MapHeader, Preview, encode_exr, encode_png, render_sky_map};
use skypol_sky::{CloudLayer, CloudParams, RayleighSky, Site, SkyParams, SunSource, sun_position_unix};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let size: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(512);
    let stages = args.get(2).cloned().unwrap_or_else(|| "map,exr,png".into());
    let site = Site::with_standard_atmosphere(28.2f64.to_radians(), 112.9f64.to_radians(), 50.0).unwrap();
    let t = 1_403_316_000.0;
    let sun = SunSource::Fixed(sun_position_unix(&site, t, 69.0).unwrap());
    let bands = SpectralBands::uniform(355.0, 705.0, 8).unwrap();
    let sky = RayleighSky::new(site, sun.clone(), bands, SkyParams::default()).unwrap();
    let field = CloudLayer::new(sky, sun, CloudParams::default()).unwrap();
    let header = MapHeader { model: "render_stages".into(), ..MapHeader::default() };
    let t0 = Instant::now();
    let map = render_sky_map(&field, t, size);
    let mut bytes = 0;
    let t_map = t0.elapsed().as_secs_f64();
    for stage in stages.split(',') {
        let t1 = Instant::now();
        match stage {
            "map" => {}
            "exr" => bytes += encode_exr(&map, &header).unwrap().len(),
            "png" => {
                for p in [Preview::Radiance, Preview::Dop, Preview::Aop] {
                    bytes += encode_png(&map, p).unwrap().len();
                }
            }
            "products" => {
                bytes += skypol_render::encode_products(&map, &header)
                    .unwrap()
                    .iter()
                    .map(|f| f.1.len())
                    .sum::<usize>()
            }
            other => panic!("unknown stage {other}"),
        }
        eprintln!("{stage}: {:.3} s", if stage == "map" { t_map } else { t1.elapsed().as_secs_f64() });
    }
    println!("{bytes} bytes");
}
