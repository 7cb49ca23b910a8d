//! Tests of the WLS-vs-LS figure: where weighting must win, and where it must not matter.

use super::*;

fn cfg(draws: usize) -> ReproConfig {
    ReproConfig { draws, ..ReproConfig::default() }
}

#[test]
fn wls_beats_ls_at_high_d_and_with_a_noisy_channel() {
    let f = figure_wls(&cfg(10));
    let last = f.d.len() - 1;
    // Equal noise: WLS better at high d (LS over-weights the unit near its positive extreme).
    assert!(f.wls_equal_deg[last] < 0.85 * f.ls_equal_deg[last], "{f:?}");
    // Equal at low d, where all weights tend to 1 (within the Monte-Carlo noise).
    assert!((f.wls_equal_deg[0] / f.ls_equal_deg[0] - 1.0).abs() < 0.05, "{f:?}");
    // A channel 5x noisier: WLS with the sigmas wins at every d.
    for i in 0..f.d.len() {
        assert!(f.wls_noisy3_deg[i] < 0.7 * f.ls_noisy3_deg[i], "d {}: {f:?}", f.d[i]);
    }
}
