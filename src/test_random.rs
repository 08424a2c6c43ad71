//! The unit tests' random numbers: one linear congruential generator (Knuth's MMIX constants),
//! so that each test's inputs follow from its seed alone.

/// The generator's successive 64-bit states from `seed` (tests take the bits they need).
pub(crate) fn random_states(seed: u64) -> impl FnMut() -> u64 {
    let mut state = seed;
    move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        state
    }
}

/// Uniform numbers in [0, 1) from `seed`, 53 bits each.
pub(crate) fn unit_random(seed: u64) -> impl FnMut() -> f64 {
    let mut next = random_states(seed);
    move || (next() >> 11) as f64 / (1u64 << 53) as f64
}
