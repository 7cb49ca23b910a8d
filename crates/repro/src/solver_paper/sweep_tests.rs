//! Tests of the error statistics: the sample std (n - 1) and the wrap into [-90, 90) deg.

use super::*;

#[test]
fn stats_use_sample_std_and_wrap() {
    let s = Stats::of(&[1.0, -1.0, 3.0]);
    assert_eq!(s.max_abs_deg, 3.0);
    assert!((s.mean_deg - 1.0).abs() < 1e-15);
    assert!((s.std_deg - 2.0).abs() < 1e-15, "sample std of 1, -1, 3 is 2");
    assert!((wrap_err_deg(179f64.to_radians(), 1f64.to_radians()) + 2.0).abs() < 1e-12);
    assert!((wrap_err_deg(1f64.to_radians(), 179f64.to_radians()) - 2.0).abs() < 1e-12);
    assert_eq!(wrap_err_deg(90f64.to_radians(), 0.0), -90.0, "[-90, 90)");
}
