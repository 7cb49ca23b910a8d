//! Cost of preparing the radiative-transfer sky with particles (issue 14): one full-sky
//! solution for a fixed sun, 8 bands (400-750 nm), continental aerosol AOD 0.3, default
//! `vector_terms`, with 8 and 16 Gauss nodes per hemisphere (`_n8`, `_n16`: 16 and 32 streams
//! over the sphere; n16 is the "32 streams" in DISORT's count), and with a cloud deck
//! (tau 20, r_eff 10 um) at 8 and 16 nodes; `_v32`, `_v128`: 32 or 128 view zenith angles in the
//! radiance table instead of the default 64 (`view_nodes`, docs/PHYSICS.md sec. 5.4); `_l4`: 4
//! layers per component instead of the default 8 (`layers`: 9 RT layers for this sky instead
//! of 17, docs/PHYSICS.md sec. 6.8 gives their error); the Mie
//! optics of one band of the continental mixture and of the cloud deck's droplets alone.
//! `RtSky::new` computes the Mie optics of every band (the per-scenario cache) and solves the
//! fixed sun.
//!
//! `rt_sky_eval`: evaluation cost of the prepared sky (continental AOD 0.3, 8 streams, fixed
//! sun), a batch of 4096 random upper-hemisphere directions, with the TMS correction and
//! without (`single_scatter_correction = "tms"` / `"none"`), through `eval_batch` (8 bands) and
//! `eval_batch_weighted` (8 bands fused; the evaluation is single-threaded); and the molecular sky for reference.
//!
//! Run: `cargo bench -p skypol-sky --bench sky_rt_particles` (`-- rt_sky_eval` for the
//! evaluation only).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::DVec3;
use skypol_polar::{LightField, SpectralBands, StokesBatch, WeightedBatch};
use skypol_rt::aerosol::AerosolMixture;
use skypol_sky::sky_rt::{AerosolParams, CloudDeck, RtSky, RtSkyParams, SingleScatterCorrection};
use skypol_sky::{Site, SunPosition};

fn params(streams: usize, deck: bool) -> RtSkyParams {
    RtSkyParams {
        streams,
        aerosol: Some(AerosolParams {
            preset: "continental".into(),
            aod_550: 0.3,
            angstrom: None,
            scale_height_m: None,
            relative_humidity_pct: 0.0,
        }),
        cloud_deck: deck.then_some(CloudDeck {
            base_m: 800.0,
            top_m: 1600.0,
            optical_thickness: 20.0,
            effective_radius_um: 10.0,
        }),
        ..RtSkyParams::default()
    }
}

fn prepare(c: &mut Criterion) {
    let site = Site::new(0.5, 0.2, 50.0, 1007.0, 15.0).unwrap();
    let sun = SunPosition::new(40f64.to_radians(), 100f64.to_radians()).unwrap();
    let bands = SpectralBands::uniform(400.0, 750.0, 8).unwrap();
    let mut g = c.benchmark_group("rt_sky_prepare");
    g.sample_size(10);
    for (name, streams, deck, view_nodes, layers) in [
        ("continental_8_bands_n8", 8, false, 64, 8),
        ("continental_8_bands_n8_l4", 8, false, 64, 4),
        ("continental_8_bands_n16", 16, false, 64, 8),
        ("continental_8_bands_n16_l4", 16, false, 64, 4),
        ("continental_8_bands_n16_v32", 16, false, 32, 8),
        ("continental_8_bands_n16_v128", 16, false, 128, 8),
        ("continental_deck_8_bands_n8", 8, true, 64, 8),
        ("continental_deck_8_bands_n16", 16, true, 64, 8),
    ] {
        let p = RtSkyParams { view_nodes, layers, ..params(streams, deck) };
        g.bench_function(name, |b| {
            b.iter(|| RtSky::new(site, sun.into(), bands.clone(), p.clone()).unwrap())
        });
    }
    let mix = AerosolMixture::preset("continental").unwrap();
    g.bench_function("mie_continental_one_band", |b| b.iter(|| mix.optics(550.0).unwrap()));
    let deck = params(8, true).cloud_deck.unwrap();
    g.bench_function("mie_cloud_deck_one_band", |b| b.iter(|| deck.optics(550.0).unwrap()));
    g.finish();
}

/// `n` directions uniform in solid angle over the upper hemisphere (a fixed low-discrepancy
/// spiral, so the runs with and without the correction see the same directions).
fn hemisphere(n: usize) -> Vec<DVec3> {
    (0..n)
        .map(|k| {
            let z = 1.0 - (k as f64 + 0.5) / n as f64;
            let phi = k as f64 * 2.399_963_229_728_653;
            let r = (1.0 - z * z).sqrt();
            DVec3::new(r * phi.sin(), r * phi.cos(), z)
        })
        .collect()
}

fn eval(c: &mut Criterion) {
    let site = Site::new(0.5, 0.2, 50.0, 1007.0, 15.0).unwrap();
    let sun = SunPosition::new(40f64.to_radians(), 100f64.to_radians()).unwrap();
    let bands = SpectralBands::uniform(400.0, 750.0, 8).unwrap();
    let views = hemisphere(4096);
    let (w0, wp) = (vec![1.0; 8], vec![0.5; 8]);
    let mut g = c.benchmark_group("rt_sky_eval");
    g.throughput(Throughput::Elements(views.len() as u64));
    for (name, correction, particles) in [
        ("continental_tms", SingleScatterCorrection::Tms, true),
        ("continental_none", SingleScatterCorrection::None, true),
        ("molecular", SingleScatterCorrection::Tms, false),
    ] {
        let p = if particles { params(8, false) } else { RtSkyParams::default() };
        let p = RtSkyParams { single_scatter_correction: correction, ..p };
        let sky = RtSky::new(site, sun.into(), bands.clone(), p).unwrap();
        let mut batch = StokesBatch::default();
        g.bench_function(format!("{name}_8_bands_spectral_4096"), |b| {
            b.iter(|| sky.eval_batch(0.0, &views, &mut batch))
        });
        let mut wb = WeightedBatch::default();
        g.bench_function(format!("{name}_8_bands_weighted_4096"), |b| {
            b.iter(|| sky.eval_batch_weighted(0.0, &views, &w0, &wp, &mut wb))
        });
    }
    g.finish();
}

criterion_group!(benches, prepare, eval);
criterion_main!(benches);
