//! Tests of Figures 5 and 6 against the paper (Xian et al. 2014, Sensors 14(9):17068, sec. 4.1,
//! Figures 5-6 and Table 1).

use super::*;
use skypol_solver::Method;

fn cfg(draws: usize) -> ReproConfig {
    ReproConfig { draws, ..ReproConfig::default() }
}

#[test]
fn figure6_pairwise_grow_as_one_over_d_ls_stays_within_3x() {
    let f = figure6(&cfg(20));
    let idx = |m| METHODS.iter().position(|&x| x == m).unwrap();
    for m in [Method::Lambrinos, Method::Zhao] {
        let s = &f.std_deg[idx(m)];
        // About 1/d: d * std is constant within 25 % for d = 0.1..0.5 ...
        let prod: Vec<f64> = f.d.iter().zip(s).take(5).map(|(d, s)| d * s).collect();
        let mean = prod.iter().sum::<f64>() / prod.len() as f64;
        assert!(prod.iter().all(|p| (p / mean - 1.0).abs() < 0.25), "{m}: d * std = {prod:?}");
        // ... and the std at d = 0.1 is several times that at 0.5.
        assert!(s[0] > 3.0 * s[4], "{m}: {s:?}");
    }
    let ls = &f.std_deg[idx(Method::LeastSquares)];
    let (lo, hi) = ls.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    assert!(hi / lo <= 3.0, "LS std over d: {ls:?}");
    // At d = 0.5 Figure 6 agrees with Table 1's B+AE+N std (paper: 0.94 / 0.46 / 0.22).
    for (m, want) in [(Method::Lambrinos, 0.94), (Method::Zhao, 0.46), (Method::LeastSquares, 0.22)] {
        assert!((f.std_deg[idx(m)][4] - want).abs() < 0.05, "{m}: {:?}", f.std_deg[idx(m)]);
    }
    assert_eq!(f.csv().n_rows(), 9);
}

#[test]
fn figure5_bands_are_where_zhao_equals_lambrinos() {
    let f = figure5(&cfg(1));
    assert_eq!(f.angles_deg.len(), 181);
    // The paper: the same results "from 20 to 40 degree and from 105 to 135 degree".
    assert_eq!(f.zhao_equals_lambrinos_deg.len(), 2, "{:?}", f.zhao_equals_lambrinos_deg);
    let (a, b) = (f.zhao_equals_lambrinos_deg[0], f.zhao_equals_lambrinos_deg[1]);
    // Theory (solver::pair docs): unit 3 is the least sensitive within 15 deg of 30 and 120 deg,
    // so each band is 30 deg wide (the installation errors shift it by a degree or so).
    assert!(a.0 <= 20.0 && a.1 >= 40.0 && (a.1 - a.0 - 30.0).abs() <= 1.0, "{a:?}");
    assert!(b.0 <= 106.0 && b.1 >= 135.0 && (b.1 - b.0 - 30.0).abs() <= 1.0, "{b:?}");
    let (lam, zhao) = (&f.errors_deg[0], &f.errors_deg[1]);
    for (k, &phi) in f.angles_deg.iter().enumerate() {
        let inside = f.zhao_equals_lambrinos_deg.iter().any(|&(lo, hi)| phi > lo + 1.0 && phi < hi - 1.0);
        if inside {
            assert_eq!(lam[k], zhao[k], "phi {phi}");
        }
    }
    let png = skypol_render::plot::render_png(&f.plot(), 320, 240).unwrap();
    assert!(png.starts_with(b"\x89PNG"));
}
