//! Throughput of the least-squares solver: LS solves per second on 1e7 samples of three units,
//! split over all threads with rayon, and single-threaded WLS solves per second
//! (`cargo bench -p skypol-solver --bench solver`).
//! The project's target is >= 50 M solves/s on the 2-core CI machine.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rayon::prelude::*;
use skypol_solver::{LsSolver, Solution, SolveFlags, model_voltages, paper_units, solve_wls};
use std::hint::black_box;

const SAMPLES: usize = 10_000_000;
const CHUNK: usize = 16_384;

fn bench_ls(c: &mut Criterion) {
    let units = paper_units();
    let solver = LsSolver::new(&units).expect("paper units are valid");
    // Deterministic inputs: a sweep of angles and degrees, plus a small voltage offset pattern.
    let mut volts = Vec::with_capacity(SAMPLES * 3);
    for k in 0..SAMPLES {
        let phi = (k as f64 * 0.618_034).rem_euclid(std::f64::consts::PI);
        let d = 0.2 + 0.7 * ((k as f64 * 0.414_213).fract());
        for (i, v) in model_voltages(phi, d, &units).into_iter().enumerate() {
            volts.push(v + 1e-3 * (((k * 3 + i) % 7) as f64 - 3.0));
        }
    }
    let mut out = vec![Solution::invalid(SolveFlags::GOOD); SAMPLES];
    let mut group = c.benchmark_group("ls");
    group.throughput(Throughput::Elements(SAMPLES as u64));
    group.sample_size(10);
    group.bench_function("solve_batch_1e7_par", |b| {
        b.iter(|| {
            out.par_chunks_mut(CHUNK).zip(volts.par_chunks(CHUNK * 3)).for_each(|(o, v)| {
                solver.solve_batch(black_box(v), o).expect("lengths match");
            });
            black_box(&out);
        })
    });
    group.throughput(Throughput::Elements(1_000_000));
    group.bench_function("solve_batch_1e6_single_thread", |b| {
        b.iter(|| {
            solver.solve_batch(black_box(&volts[..3_000_000]), &mut out[..1_000_000]).expect("lengths match");
            black_box(&out);
        })
    });
    group.throughput(Throughput::Elements(100_000));
    group.bench_function("solve_wls_1e5_single_thread", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for v in volts[..300_000].chunks_exact(3) {
                acc += solve_wls(black_box(v), &units, None).map_or(0.0, |s| s.phi_rad);
            }
            black_box(acc)
        })
    });
    group.finish();
}

criterion_group!(benches, bench_ls);
criterion_main!(benches);
