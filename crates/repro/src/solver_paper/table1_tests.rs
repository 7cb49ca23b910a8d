//! Tests of Table 1 against the paper's published numbers (Xian et al. 2014, Sensors
//! 14(9):17068, Table 1 and sec. 4.1) and the tolerances.

use super::*;
use crate::solver_paper::TABLE1_EPS_DEG;

fn cfg(draws: usize) -> ReproConfig {
    ReproConfig { draws, ..ReproConfig::default() }
}

/// Table 1 of the paper, typed in from the publication (not from this code): std of the angle
/// error, degrees, for B / B+AE / B+AE+N.
const PAPER_STD_DEG: [(Method, [f64; 3]); 3] = [
    (Method::Lambrinos, [0.84, 0.94, 0.94]),
    (Method::Zhao, [0.40, 0.44, 0.46]),
    (Method::LeastSquares, [0.10, 0.20, 0.22]),
];
/// Table 1 of the paper: max |e| of the least-squares method ("Ours"), degrees, B / B+AE.
const PAPER_LS_MAX_DEG: [f64; 2] = [0.15, 0.63];

#[test]
fn table1_noise_free_rows_match_the_paper() {
    let t = table1(&cfg(10));
    for (method, std) in PAPER_STD_DEG {
        for (k, source) in [ErrorSource::B, ErrorSource::BAe].into_iter().enumerate() {
            let r = t.row(method, source).unwrap();
            assert!(
                (r.stats.std_deg - std[k]).abs() <= 0.04,
                "{method} {}: std {:.3} vs paper {}",
                source.label(),
                r.stats.std_deg,
                std[k]
            );
            assert_eq!(Table1::within_tolerance(r), Some(true));
            // The published values are what the table carries beside ours.
            assert_eq!(r.paper.unwrap().std_deg, std[k]);
        }
    }
    for (k, source) in [ErrorSource::B, ErrorSource::BAe].into_iter().enumerate() {
        let r = t.row(Method::LeastSquares, source).unwrap();
        assert!(
            (r.stats.max_abs_deg - PAPER_LS_MAX_DEG[k]).abs() <= 0.02,
            "LS {}: max {:.3} vs paper {}",
            source.label(),
            r.stats.max_abs_deg,
            PAPER_LS_MAX_DEG[k]
        );
    }
}

#[test]
fn table1_ordering_ls_zhao_lambrinos_in_every_row() {
    let t = table1(&cfg(20));
    for source in ErrorSource::ALL {
        let std = |m| t.row(m, source).unwrap().stats.std_deg;
        let (l, z, ls) = (std(Method::Lambrinos), std(Method::Zhao), std(Method::LeastSquares));
        assert!(ls < z && z < l, "{}: LS {ls:.3}, Zhao {z:.3}, Lambrinos {l:.3}", source.label());
        // The noisy row within the paper's noise-free-row tolerance too (not required by the
        // issue, but a regression guard): mean over draws.
        let r = t.row(Method::LeastSquares, ErrorSource::BAeN).unwrap();
        assert!((r.stats.std_deg - 0.22).abs() < 0.04, "{:?}", r.stats);
    }
}

#[test]
fn table1_noisy_row_has_draws_and_spread_and_is_seeded() {
    let a = table1(&cfg(8));
    let b = table1(&cfg(8));
    assert_eq!(a, b, "same seed, same numbers");
    let c = table1(&ReproConfig { seed: 2, ..cfg(8) });
    let noisy = |t: &Table1| t.row(Method::LeastSquares, ErrorSource::BAeN).unwrap().clone();
    assert_ne!(noisy(&a).stats, noisy(&c).stats, "another seed draws other noise");
    assert_eq!(
        a.row(Method::Zhao, ErrorSource::B),
        c.row(Method::Zhao, ErrorSource::B),
        "noise-free rows do not depend on it"
    );
    let r = noisy(&a);
    assert_eq!(r.draws, 8);
    let sp = r.spread.unwrap();
    assert!(sp.std_deg > 0.0 && sp.std_deg < 0.1, "{sp:?}");
    assert!(a.row(Method::LeastSquares, ErrorSource::B).unwrap().spread.is_none());
}

#[test]
fn sign_patterns_cover_all_32_and_contain_the_default() {
    let c = cfg(2);
    let t = table1(&c);
    assert_eq!(t.sign_patterns.len(), 32);
    let (_, stats) = t.sign_patterns.iter().find(|(e, _)| *e == TABLE1_EPS_DEG).unwrap();
    let ls = METHODS.iter().position(|&m| m == Method::LeastSquares).unwrap();
    assert_eq!(stats[ls], t.row(Method::LeastSquares, ErrorSource::BAe).unwrap().stats);
    // A common sign flip of all errors mirrors the mean error (eps -> -eps is a reflection of
    // the geometry about body x, up to eps_11 = 0): the mean ranges are symmetric.
    for s in &t.sign_spread {
        assert!((s.min.mean_deg + s.max.mean_deg).abs() < 0.06, "{:?}", s);
        assert!(s.min.std_deg <= s.max.std_deg);
    }
    let md = t.markdown();
    assert!(md.contains("| LS | B+AE |") && md.contains("(0.63)") && md.contains("all 32"));
    let csv = String::from_utf8(t.csv().to_csv_bytes()).unwrap();
    assert_eq!(csv.lines().count(), 1 + 12);
    assert!(csv.starts_with("method,source,draws,max_abs_err_deg"));
}
