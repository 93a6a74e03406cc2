//! Seeded random streams. Every draw comes from a stream keyed by the scenario seed, what the
//! draw is for (`physics/laser`, `instrument/white_light`, …) and an index (trial, pose), so
//! that results never depend on thread count or evaluation order.

use rand_chacha::ChaCha12Rng;
use rand_chacha::rand_core::SeedableRng;

/// FNV-1a over the purpose, mixed with the seed by SplitMix64: a stable 64-bit key.
fn key(seed: u64, purpose: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in purpose.as_bytes() {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    splitmix(seed ^ splitmix(h))
}

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The stream for `purpose` and `index` under `seed`.
pub fn stream(seed: u64, purpose: &str, index: u64) -> ChaCha12Rng {
    let mut r = ChaCha12Rng::seed_from_u64(key(seed, purpose));
    r.set_stream(index);
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn streams_are_keyed_by_purpose_and_index() {
        let a: u64 = stream(1, "physics/laser", 0).random();
        let b: u64 = stream(1, "physics/laser", 0).random();
        let c: u64 = stream(1, "physics/white_light", 0).random();
        let d: u64 = stream(1, "physics/laser", 1).random();
        let e: u64 = stream(2, "physics/laser", 0).random();
        assert_eq!(a, b);
        assert!(a != c && a != d && a != e && c != d);
    }
}
