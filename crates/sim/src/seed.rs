//! Deterministic seeds: every random stream is derived from the master seed and an index.
//!
//! Streams are never shared between samples, runs or threads, so the bytes of every output are the
//! same at any thread count and for any sharding of a sweep.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// SplitMix64 finaliser (Steele, Lea & Flood 2014, "Fast splittable pseudorandom number
/// generators"): a bijective 64-bit mixer.
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of item `index` (a run of a sweep, a block of samples) under `master`.
pub fn derive_seed(master: u64, index: u64) -> u64 {
    splitmix64(master ^ splitmix64(index.wrapping_add(0x5EED)))
}

/// A ChaCha8 generator for item `index` under `master`.
pub fn rng_for(master: u64, index: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(derive_seed(master, index))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn seeds_differ_by_index_and_master_and_repeat() {
        let a: Vec<u64> = (0..1000).map(|i| derive_seed(7, i)).collect();
        let mut sorted = a.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), a.len(), "no collisions among 1000 indices");
        assert_ne!(derive_seed(7, 3), derive_seed(8, 3));
        assert_eq!(rng_for(7, 3).next_u64(), rng_for(7, 3).next_u64());
    }

    /// SplitMix64 reference value: the first output of the generator seeded with 0 is
    /// 0xE220A8397B1DCDAF (Vigna's reference implementation, splitmix64.c).
    #[test]
    fn splitmix_reference_value() {
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
    }
}
