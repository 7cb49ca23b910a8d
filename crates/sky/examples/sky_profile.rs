//! Profiling harness for the sky kernels: `eval_batch` or `eval_batch_weighted` of the Rayleigh
//! sky (or the default cloud layer over it) on a fixed batch of upper-hemisphere directions
//! (golden-angle spiral), one thread, repeated.
//!
//! ```text
//! sky_profile N_BANDS MODE REPS [N_DIRS]    MODE: ray | ray_weighted | cloud | cloud_weighted
//! cargo build --release -p skypol-sky --example sky_profile
//! valgrind --tool=callgrind --toggle-collect='*eval_batch*' target/release/examples/sky_profile 55 ray_weighted 10
//! # Ir per direction = Collected / (REPS x N_DIRS); valgrind hides AVX-512, so this is the AVX2 build
//! /usr/bin/time -f %U target/release/examples/sky_profile 55 ray 400   # CPU s / (REPS x N_DIRS)
//! ```
use skypol_polar::{DVec3, LightField, SpectralBands, StokesBatch, WeightedBatch};
use skypol_sky::{CloudLayer, CloudParams, RayleighSky, Site, SkyParams, SunPosition};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |i: usize| -> usize {
        match args.get(i).map(|a| a.parse()) {
            Some(Ok(v)) if v > 0 => v,
            _ => {
                eprintln!("usage: sky_profile N_BANDS ray|ray_weighted|cloud|cloud_weighted REPS [N_DIRS]");
                std::process::exit(2)
            }
        }
    };
    let nb = arg(1);
    let mode = args.get(2).map_or("ray", String::as_str);
    let reps = arg(3);
    let site = Site::with_standard_atmosphere(28.2f64.to_radians(), 112.9f64.to_radians(), 50.0).unwrap();
    let sun = SunPosition::new(40f64.to_radians(), 135f64.to_radians()).unwrap();
    let bands = if nb == 1 {
        SpectralBands::single(450.0).unwrap()
    } else {
        SpectralBands::uniform(400.0, 950.0, nb).unwrap()
    };
    let ray = RayleighSky::new(site, sun.into(), bands, SkyParams::default()).unwrap();
    let n = if args.len() > 4 { arg(4) } else { 4096 };
    let views: Vec<DVec3> = (0..n)
        .map(|k| {
            let z = 1.0 - (k as f64 + 0.5) / n as f64;
            let phi = k as f64 * 2.399_963_229_728_653;
            let r = (1.0 - z * z).sqrt();
            DVec3::new(r * phi.sin(), r * phi.cos(), z)
        })
        .collect();
    let field: Box<dyn LightField> = if mode.starts_with("cloud") {
        Box::new(CloudLayer::new(ray, sun.into(), CloudParams::default()).unwrap())
    } else {
        Box::new(ray)
    };
    let w: Vec<f64> = (0..nb).map(|b| 1.0 + b as f64 * 0.01).collect();
    let mut sb = StokesBatch::default();
    let mut wb = WeightedBatch::default();
    let mut acc = 0.0;
    let t0 = std::time::Instant::now();
    for _ in 0..reps {
        if mode.ends_with("weighted") {
            field.eval_batch_weighted(0.0, &views, &w, &w, &mut wb);
            acc += wb.s0[7];
        } else {
            field.eval_batch(0.0, &views, &mut sb);
            acc += sb.s[7].x;
        }
    }
    let dt = t0.elapsed().as_secs_f64();
    println!("{acc} {:.2} ns/dir {:.1} M dir/s", dt * 1e9 / (reps * n) as f64, (reps * n) as f64 / dt / 1e6);
}
