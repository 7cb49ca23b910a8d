//! Crate-level tests: the paper's Table 2, covariance against repeated draws, LS-SVM transfer,
//! bad input.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::synth::{ideal_data, table2_truth, turntable_rad};
use crate::*;

/// Paper Table 2 rows (eps_12..eps_32 in deg, b_1..b_3 in mV).
const PAPER_ITER1: [f64; 8] = [4.77, -3.02, 3.51, 4.53, -3.82, -9.70, 9.88, -8.57];

fn table2_data(samples: usize, noise_v: f64, seed: u64) -> CalibData {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut n = move || -> f64 { StandardNormal.sample(&mut rng) };
    let pos = turntable_rad(21, 9.2072f64.to_radians());
    ideal_data(&paper_nominal_rad(), &table2_truth(), 0.7, &pos, samples, noise_v, &mut n)
}

/// eps in deg and biases in mV, in the paper's column order.
fn paper_units(p: &CalibParams) -> Vec<f64> {
    let v = p.to_vec();
    let mut out: Vec<f64> = v[..5].iter().map(|e| e.to_degrees()).collect();
    out.extend(v[5..8].iter().map(|b| b * 1e3));
    out
}

#[test]
fn table2_noise_free_iterations() {
    let data = table2_data(1, 0.0, 0);
    let cfg = CalibConfig { fixed_iterations: Some(5), ..CalibConfig::default() };
    let cal = calibrate(&data, &paper_nominal_rad(), &cfg).unwrap();
    let it1 = paper_units(&cal.history[1].params);
    for (a, b) in it1.iter().zip(PAPER_ITER1) {
        assert!((a - b).abs() < 0.1, "iteration 1: {it1:?} vs paper {PAPER_ITER1:?}");
    }
    let truth = paper_units(&table2_truth());
    let it5 = paper_units(&cal.history[5].params);
    for c in 0..5 {
        assert!((it5[c] - truth[c]).abs() < 0.01, "eps {c}: {}", it5[c]);
    }
    for c in 5..8 {
        assert!((it5[c] - truth[c]).abs() < 0.03, "bias {c}: {}", it5[c]);
    }
    // indicator decreases to round-off level
    assert!(cal.history[5].indicator < 1e-12 * cal.history[0].indicator);
}

#[test]
fn print_table2_debug() {
    let data = table2_data(1, 0.0, 0);
    let cfg = CalibConfig { fixed_iterations: Some(5), ..CalibConfig::default() };
    let cal = calibrate(&data, &paper_nominal_rad(), &cfg).unwrap();
    for h in &cal.history {
        println!(
            "{} {:?} e={:.3e} cond={:.2e}",
            h.iteration,
            paper_units(&h.params).iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>(),
            h.indicator,
            h.condition
        );
    }
    let data = table2_data(10, 1e-3, 3);
    let cal = calibrate(&data, &paper_nominal_rad(), &CalibConfig::default()).unwrap();
    for h in &cal.history {
        println!(
            "{} {:?} e={:.6e} se={:?}",
            h.iteration,
            paper_units(&h.params).iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>(),
            h.indicator,
            paper_units(&h.standard_errors()).iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>()
        );
    }
    println!("{:?}", cal.stop);
}
