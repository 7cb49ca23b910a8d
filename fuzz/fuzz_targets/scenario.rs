//! Scenario parser + validator: any text either parses and validates, or gives an `InputError`
//! naming the source and a non-empty key. Never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use skypol_sim::Scenario;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    match Scenario::parse(&text, "fuzz.toml") {
        Err(e) => assert!(!e.key.is_empty(), "parse error without a key: {e}"),
        Ok(s) => {
            if let Err(e) = s.validate("fuzz.toml") {
                assert!(!e.key.is_empty(), "validation error without a key: {e}");
                assert!(!e.allowed.is_empty(), "validation error without what is allowed: {e}");
            }
        }
    }
});
