//! Byte counts of what a search holds, read from the real allocations (capacities), and the
//! exact resizing that keeps them what the search needs.

/// Bytes of the heap allocation behind a vector.
#[inline]
pub(crate) fn vec_bytes<T>(v: &Vec<T>) -> usize {
    v.capacity() * std::mem::size_of::<T>()
}

/// Resizes without the doubling slack of `Vec::resize`, so that reported bytes are what the
/// search needs.
pub(crate) fn resize_exact<T: Clone>(v: &mut Vec<T>, n: usize, value: T) {
    if v.capacity() < n {
        v.clear();
        v.reserve_exact(n);
    }
    v.resize(n, value);
}
