//! Sky-model throughput: Stokes evaluations per second through `LightField::eval_batch`.
//!
//! Groups (throughput in *directions*; for the 55-band models each direction is 55 spectral
//! Stokes vectors):
//!
//! * `sky_batch_4096`: one thread, a batch of 4096 random upper-hemisphere directions, for
//!   `RayleighSky` with 1 and 55 bands, `BerrySky` with 1 and 55 bands, and the default
//!   `CloudLayer` (cover 0.4) over the Rayleigh sky with 1 and 55 bands.
//! * `sky_weighted_4096`: the same batch through `eval_batch_weighted` (band-integrated S0, S1,
//!   S2, as the sensor and the renderer use it) for Rayleigh and clouds over Rayleigh, 1, 8 and
//!   55 bands.
//! * `sky_1m_all_threads`: 1 M random upper-hemisphere directions split into batches of 4096 over
//!   rayon's pool (all cores), 1 band and 55 bands (issue 2's benchmark).
//!
//! Run: `cargo bench -p skypol-sky --bench sky` (add `-- --quick` for a short run). Directions
//! are drawn from a seeded ChaCha8 generator, uniform in solid angle over the upper hemisphere.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::DVec3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use skypol_polar::{LightField, SpectralBands, StokesBatch, WeightedBatch};
use skypol_sky::{
    BerrySky, CloudLayer, CloudParams, NeutralPointSeparation, RayleighSky, Site, SkyParams, SunPosition,
};

/// `n` directions uniform in solid angle over the upper hemisphere (z = cos theta uniform).
fn hemisphere(n: usize, seed: u64) -> Vec<DVec3> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let z: f64 = rng.random_range(1e-6..1.0);
            let phi: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let r = (1.0 - z * z).sqrt();
            DVec3::new(r * phi.sin(), r * phi.cos(), z)
        })
        .collect()
}

fn site() -> Site {
    Site::with_standard_atmosphere(28.2f64.to_radians(), 112.9f64.to_radians(), 50.0).expect("valid site")
}

fn sun() -> SunPosition {
    SunPosition::new(40f64.to_radians(), 135f64.to_radians()).expect("valid sun")
}

fn bands(n: usize) -> SpectralBands {
    if n == 1 {
        SpectralBands::single(450.0).expect("valid band")
    } else {
        SpectralBands::uniform(400.0, 950.0, n).expect("valid bands")
    }
}

fn rayleigh(n_bands: usize) -> RayleighSky {
    RayleighSky::new(site(), sun().into(), bands(n_bands), SkyParams::default()).expect("valid sky")
}

fn berry(n_bands: usize) -> BerrySky {
    BerrySky::new(site(), sun().into(), bands(n_bands), SkyParams::default(), NeutralPointSeparation::Pan2023)
        .expect("valid sky")
}

/// Scattered cumulus (the default layer, cover 0.4) over `inner`.
fn clouds(inner: RayleighSky) -> CloudLayer<RayleighSky> {
    CloudLayer::new(inner, sun().into(), CloudParams::default()).expect("valid clouds")
}

fn batch_4096(c: &mut Criterion) {
    let views = hemisphere(4096, 1);
    let mut group = c.benchmark_group("sky_batch_4096");
    group.throughput(Throughput::Elements(views.len() as u64));
    let models: Vec<(String, Box<dyn LightField>)> = vec![
        ("rayleigh".into(), Box::new(rayleigh(1))),
        ("rayleigh".into(), Box::new(rayleigh(55))),
        ("berry".into(), Box::new(berry(1))),
        ("berry".into(), Box::new(berry(55))),
        ("rayleigh_clouds".into(), Box::new(clouds(rayleigh(1)))),
        ("rayleigh_clouds".into(), Box::new(clouds(rayleigh(55)))),
    ];
    for (name, field) in &models {
        let nb = field.bands().len();
        let mut out = StokesBatch::default();
        group.bench_function(BenchmarkId::new(name.as_str(), format!("{nb}_bands")), |b| {
            b.iter(|| {
                field.eval_batch(black_box(0.0), black_box(&views), &mut out);
                black_box(out.s.last().copied())
            })
        });
    }
    group.finish();
}

/// The fused band-weighted path (`eval_batch_weighted`, as the sensor and the renderer call it):
/// Rayleigh (fused kernel) and clouds over Rayleigh (fused), 1, 8 and 55 bands, one thread.
fn weighted_4096(c: &mut Criterion) {
    let views = hemisphere(4096, 1);
    let mut group = c.benchmark_group("sky_weighted_4096");
    group.throughput(Throughput::Elements(views.len() as u64));
    for nb in [1, 8, 55] {
        let models: Vec<(&str, Box<dyn LightField>)> =
            vec![("rayleigh", Box::new(rayleigh(nb))), ("rayleigh_clouds", Box::new(clouds(rayleigh(nb))))];
        let w: Vec<f64> = (0..nb).map(|b| 1.0 + 0.01 * b as f64).collect();
        for (name, field) in &models {
            let mut out = WeightedBatch::default();
            group.bench_function(BenchmarkId::new(*name, format!("{nb}_bands")), |b| {
                b.iter(|| {
                    field.eval_batch_weighted(black_box(0.0), black_box(&views), &w, &w, &mut out);
                    black_box(out.s0.last().copied())
                })
            });
        }
    }
    group.finish();
}

fn million_all_threads(c: &mut Criterion) {
    let views = hemisphere(1 << 20, 2);
    let mut group = c.benchmark_group("sky_1m_all_threads");
    group.sample_size(10);
    group.throughput(Throughput::Elements(views.len() as u64));
    for nb in [1, 55] {
        let field = rayleigh(nb);
        group.bench_function(BenchmarkId::new("rayleigh", format!("{nb}_bands")), |b| {
            b.iter(|| {
                views
                    .par_chunks(4096)
                    .map_init(StokesBatch::default, |out, chunk| {
                        field.eval_batch(0.0, chunk, out);
                        out.s.first().map_or(0.0, |s| s.x)
                    })
                    .sum::<f64>()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, batch_4096, weighted_4096, million_all_threads);
criterion_main!(benches);
