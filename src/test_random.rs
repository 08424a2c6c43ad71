//! The unit tests' random numbers: one linear congruential generator (Knuth's MMIX constants),
//! so that each test's inputs follow from its seed alone.

/// Uniform numbers in [0, 1) from `seed`, 53 bits each.
pub(crate) fn unit_random(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}
