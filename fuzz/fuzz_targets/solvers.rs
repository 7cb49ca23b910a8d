//! Every solver on arbitrary voltages and installation angles (the raw f64 bit patterns, so NaN,
//! inf, subnormals and huge values all occur): never a panic; an Ok solution is NaN only when
//! flagged singular / nonfinite_input, and a good one has phi in [0, pi) and d in [0.01, 1].
#![no_main]

use libfuzzer_sys::fuzz_target;
use skypol_solver::{COND_LIMIT, MIN_DEGREE, Method, PolOpUnit, SolveFlags, solve};

fuzz_target!(|input: (Vec<(f64, f64)>, Vec<f64>)| {
    let (angles, v) = input;
    let units: Vec<PolOpUnit> =
        angles.iter().take(8).map(|&(a, b)| PolOpUnit { alpha1_rad: a, alpha2_rad: b }).collect();
    let v: Vec<f64> = v.into_iter().take(8).collect();
    for m in Method::ALL {
        let Ok(s) = solve(m, &v, &units) else { continue };
        assert!(v.iter().all(|x| x.is_finite()), "{m}: non-finite input solved");
        if s.flags.contains(SolveFlags::SINGULAR) || s.flags.contains(SolveFlags::NONFINITE_INPUT) {
            assert!(s.phi_rad.is_nan() && s.d.is_nan());
        } else {
            assert!((0.0..std::f64::consts::PI).contains(&s.phi_rad), "{m}: {s:?}");
            assert!(s.d.is_finite() && s.d >= 0.0, "{m}: {s:?}");
        }
        if s.flags.is_good() {
            assert!(s.d >= MIN_DEGREE && s.d <= 1.0, "{m}: {s:?}");
            assert!(s.condition <= COND_LIMIT, "{m}: {s:?}");
        }
    }
});
