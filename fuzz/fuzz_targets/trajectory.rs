//! Motion trajectory CSV: a file that loads gives finite attitudes at any time.
#![no_main]

use libfuzzer_sys::fuzz_target;
use skypol_sim::motion::Trajectory;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    match Trajectory::parse(&text, "fuzz.csv") {
        Err(e) => assert!(!e.key.is_empty(), "{e}"),
        Ok(tr) => {
            for t in [-1e9, 0.0, 0.5, 1.0, 3.7, 1e6, 1e300] {
                let h = tr.hpr_at(t);
                assert!(h.iter().all(|x| x.is_finite()), "hpr_at({t}) = {h:?}");
            }
        }
    }
});
