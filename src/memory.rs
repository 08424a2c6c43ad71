//! Byte counts of what a search holds, read from the real allocations (capacities).

/// Bytes of the heap allocation behind a vector.
#[inline]
pub(crate) fn vec_bytes<T>(v: &Vec<T>) -> usize {
    v.capacity() * std::mem::size_of::<T>()
}
