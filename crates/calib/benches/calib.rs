//! Time to calibrate (Gauss-Newton, to convergence) from 200 and 20 000 measurements of the
//! paper's Table 2 setting with 1 mV noise (21 positions of 9.2072 deg, d = 0.7).
//! Run: `cargo bench -p skypol-calib --bench calib -- --warm-up-time 1 --measurement-time 3`.

use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use skypol_calib::synth::{ideal_data, table2_truth, turntable_rad};
use skypol_calib::{CalibConfig, calibrate, paper_nominal_rad};

fn bench(c: &mut Criterion) {
    let nominal = paper_nominal_rad();
    for &n in &[200usize, 20_000] {
        let positions = 20;
        let pos = turntable_rad(positions, 9.2072f64.to_radians());
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut draw = move || -> f64 { StandardNormal.sample(&mut rng) };
        let data = ideal_data(&nominal, &table2_truth(), 0.7, &pos, n / positions, 1e-3, &mut draw);
        let cfg = CalibConfig::default();
        c.bench_function(&format!("calibrate_gn_{n}"), |b| {
            b.iter(|| calibrate(std::hint::black_box(&data), &nominal, &cfg).map(|c| c.history.len()))
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
