//! Tests of the vectorised three-unit batch kernel against the scalar solver and between its
//! compiled versions.

use super::{Isa, LANES, LaneOut, kernel3};
use crate::{LsSolver, PolOpUnit, Solution, SolveFlags, model_voltages, paper_units};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// Random three-unit samples covering every flag and code path: model voltages at random phi
/// and d (incl. d = 0, d = 1, d > 1 via gain errors, phi = 0 exactly, near a unit's extreme at
/// high d: the QR path), noise from 1e-9 V to 0.3 V, and NaN / inf / huge / -huge voltages.
fn samples(units: &[PolOpUnit], n: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut v = Vec::with_capacity(3 * n);
    for _ in 0..n {
        let kind = rng.random_range(0..20u32);
        let phi = match kind {
            0 => 0.0,
            1 => PI / 2.0,
            2 => units[rng.random_range(0..3usize)].alpha1_rad + 1e-3 * (rng.random::<f64>() - 0.5),
            _ => rng.random::<f64>() * PI,
        };
        let d = match kind {
            3 => 0.0,
            4 => 1.0,
            5 => rng.random::<f64>() * 0.02,
            6 | 2 => 1.0 - 1e-9 * rng.random::<f64>(),
            _ => rng.random::<f64>(),
        };
        let mut s = model_voltages(phi, d, units);
        let noise = 10f64.powf(-9.0 + 8.5 * rng.random::<f64>());
        let gain = if kind == 7 { 1.5 } else { 1.0 };
        for x in &mut s {
            *x = gain * *x + if kind < 5 { 0.0 } else { noise * (2.0 * rng.random::<f64>() - 1.0) };
        }
        match kind {
            8 => s[rng.random_range(0..3usize)] = f64::NAN,
            9 => {
                s[rng.random_range(0..3usize)] =
                    [f64::INFINITY, f64::NEG_INFINITY][rng.random_range(0..2usize)]
            }
            10 => {
                s[rng.random_range(0..3usize)] =
                    [f64::MAX, -f64::MAX, 1e3, -1e3, 200.0, -200.0][rng.random_range(0..6usize)]
            }
            11 => s[rng.random_range(0..3usize)] = -100.0,
            12 => s = vec![0.0; 3],
            13 => s = vec![0.9, 0.9, -0.9],
            _ => {}
        }
        v.extend(s);
    }
    v
}

fn close(a: f64, b: f64) -> bool {
    (a.is_nan() && b.is_nan()) || a == b || (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

/// Angles modulo pi (phi = 0 and phi = pi - tiny are the same line).
fn close_angle(a: f64, b: f64) -> bool {
    if a.is_nan() || b.is_nan() {
        return a.is_nan() && b.is_nan();
    }
    let e = (a - b).rem_euclid(PI);
    e.min(PI - e) <= 1e-12
}

fn bits(s: &Solution) -> [u64; 5] {
    [s.phi_rad.to_bits(), s.d.to_bits(), s.residual.to_bits(), s.condition.to_bits(), s.flags.0 as u64]
}

fn unit_sets() -> Vec<Vec<PolOpUnit>> {
    vec![
        paper_units(),
        vec![
            PolOpUnit::from_deg(3.0, 88.0),
            PolOpUnit::from_deg(61.0, 152.0),
            PolOpUnit::from_deg(118.0, 213.0),
        ],
        vec![
            PolOpUnit::from_deg(0.0, 70.0),
            PolOpUnit::from_deg(50.0, 160.0),
            PolOpUnit::from_deg(135.0, 200.0),
        ],
    ]
}

#[test]
fn batch_matches_scalar_solve_with_identical_flags() {
    let mut seen = 0u8;
    for (i, units) in unit_sets().iter().enumerate() {
        let solver = LsSolver::new(units).unwrap();
        let n = 200_003; // not a multiple of 8: the padded tail is covered
        let v = samples(units, n, 11 + i as u64);
        let mut out = vec![Solution::invalid(SolveFlags::GOOD); n];
        solver.solve_batch(&v, &mut out).unwrap();
        for (k, o) in out.iter().enumerate() {
            let x = &v[3 * k..3 * k + 3];
            let want = match solver.solve(x) {
                Ok(s) => s,
                Err(_) => Solution::invalid(SolveFlags::NONFINITE_INPUT),
            };
            assert_eq!(o.flags, want.flags, "sample {k} {x:?}: {o:?} vs {want:?}");
            assert!(close_angle(o.phi_rad, want.phi_rad), "sample {k} {x:?}: {o:?} vs {want:?}");
            assert!(close(o.d, want.d), "sample {k} {x:?}: {o:?} vs {want:?}");
            assert!(close(o.residual, want.residual), "sample {k} {x:?}: {o:?} vs {want:?}");
            assert!(close(o.condition, want.condition), "sample {k} {x:?}: {o:?} vs {want:?}");
            seen |= o.flags.0;
            if o.flags.is_good() {
                assert!((0.0..PI).contains(&o.phi_rad));
            }
        }
    }
    // Every flag occurred, so every fallback path was compared.
    for f in [
        SolveFlags::SINGULAR,
        SolveFlags::ILL_CONDITIONED,
        SolveFlags::LOW_DEGREE,
        SolveFlags::DEGREE_ABOVE_ONE,
        SolveFlags::NONFINITE_INPUT,
        SolveFlags::RESIDUAL_OVERFLOW,
    ] {
        assert!(SolveFlags(seen).contains(f), "flag {f} never occurred");
    }
}

#[test]
fn every_compiled_version_gives_the_same_bits() {
    for (i, units) in unit_sets().iter().enumerate() {
        let solver = LsSolver::new(units).unwrap();
        let n = 100_005;
        let v = samples(units, n, 99 + i as u64);
        let mut want = vec![Solution::invalid(SolveFlags::GOOD); n];
        solver.solve_batch_isa(Isa::Plain, &v, &mut want);
        for isa in Isa::ALL {
            if !isa.is_available() {
                eprintln!("{isa:?} not available on this CPU: not compared");
                continue;
            }
            let mut got = vec![Solution::invalid(SolveFlags::GOOD); n];
            solver.solve_batch_isa(isa, &v, &mut got);
            for k in 0..n {
                assert_eq!(
                    bits(&got[k]),
                    bits(&want[k]),
                    "{isa:?} sample {k}: {:?} vs {:?}",
                    got[k],
                    want[k]
                );
            }
        }
    }
}

#[test]
fn result_does_not_depend_on_the_position_in_the_batch() {
    let units = paper_units();
    let solver = LsSolver::new(&units).unwrap();
    let n = 1000;
    let v = samples(&units, n, 5);
    let mut full = vec![Solution::invalid(SolveFlags::GOOD); n];
    solver.solve_batch(&v, &mut full).unwrap();
    for start in [1usize, 3, 7, 9, 500, 993, 999] {
        for len in [1usize, 2, 7, 8, 9, 17] {
            let len = len.min(n - start);
            let mut part = vec![Solution::invalid(SolveFlags::GOOD); len];
            solver.solve_batch(&v[3 * start..3 * (start + len)], &mut part).unwrap();
            for k in 0..len {
                assert_eq!(bits(&part[k]), bits(&full[start + k]), "start {start} len {len} k {k}");
            }
        }
    }
    // The empty batch is fine.
    solver.solve_batch(&[], &mut []).unwrap();
}

#[test]
fn error_free_inputs_are_exact_on_the_fast_path() {
    // The ideal limit, through the kernel: phi and d to 1e-12 at every angle incl. 0.
    let units = paper_units();
    let solver = LsSolver::new(&units).unwrap();
    let mut v = Vec::new();
    let mut truth = Vec::new();
    for k in 0..360 {
        let phi = k as f64 * PI / 360.0;
        for d in [0.05, 0.3, 0.6, 0.9] {
            v.extend(model_voltages(phi, d, &units));
            truth.push((phi, d));
        }
    }
    let mut out = vec![Solution::invalid(SolveFlags::GOOD); truth.len()];
    solver.solve_batch(&v, &mut out).unwrap();
    for (o, &(phi, d)) in out.iter().zip(&truth) {
        assert!(close_angle(o.phi_rad, phi) && (o.d - d).abs() < 1e-12, "{o:?} vs {phi} {d}");
        assert!(o.flags.is_good() && o.residual < 1e-12, "{o:?}");
    }
}

#[test]
fn ordinary_samples_stay_on_the_fast_path() {
    // Noise-level data at d in [0.1, 0.9] away from phi = 0: no lane needs the scalar code.
    let units = paper_units();
    let trig: Vec<crate::geometry::Trig> = units.iter().map(crate::geometry::Trig::of).collect();
    let t: &[crate::geometry::Trig; 3] = trig.as_slice().try_into().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut lanes = LaneOut::default();
    for _ in 0..1000 {
        let mut v = [0.0; 3 * LANES];
        for l in 0..LANES {
            let phi = 0.01 + rng.random::<f64>() * (PI - 0.02);
            let d = 0.1 + 0.8 * rng.random::<f64>();
            for (i, x) in model_voltages(phi, d, &units).into_iter().enumerate() {
                v[3 * l + i] = x + 1e-3 * (2.0 * rng.random::<f64>() - 1.0);
            }
        }
        kernel3(t, &v, &mut lanes);
        assert!(lanes.redo.iter().all(|&r| r == 0), "{v:?}: {:?}", lanes.redo);
    }
    // And a NaN lane is always redone (by the scalar code, which flags it).
    let mut v = [0.1; 3 * LANES];
    v[4] = f64::NAN;
    kernel3(t, &v, &mut lanes);
    assert_eq!(lanes.redo, [0, 1, 0, 0, 0, 0, 0, 0]);
}
