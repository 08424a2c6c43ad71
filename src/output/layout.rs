//! The sorted and per-atom layouts of a list (`Layout`), made from the rows in search order.
//!
//! A radix sort of two stable counting passes (by j, then by i), the columns gathered in that
//! order. The scratch (the orders, the counts, the spare columns) and the per-atom arrays keep
//! their allocations between calls: a simulation sorting its list every step allocates nothing
//! once sizes settle; the spare columns double the bytes of the output meanwhile.

use crate::error::Error;
use crate::options::Layout;
use crate::output::list::{NeighborList, PairBuffers};

/// Resizes `v` to `n` values of `T::default()`, or `OutOfMemory`.
fn try_resize<T: Copy + Default>(v: &mut Vec<T>, n: usize) -> Result<(), Error> {
    v.clear();
    v.try_reserve(n).map_err(|_| Error::OutOfMemory { pairs: n, bytes: n.saturating_mul(std::mem::size_of::<T>()) })?;
    v.resize(n, T::default());
    Ok(())
}

/// Scratch of the sort, kept by the list between calls.
#[derive(Debug, Default)]
pub(crate) struct SortScratch {
    /// Row of the search order for each sorted row.
    order: Vec<u32>,
    /// The rows in j order, the first pass of the radix sort.
    by_j: Vec<u32>,
    /// Next free slot of each point, during a counting pass.
    next: Vec<usize>,
    /// The sorted columns are gathered here, then swapped with the list's.
    spare: PairBuffers,
}

impl SortScratch {
    pub fn bytes(&self) -> usize {
        use crate::memory::vec_bytes;
        vec_bytes(&self.order) + vec_bytes(&self.by_j) + vec_bytes(&self.next) + self.spare.bytes()
    }
}

/// Puts the rows of `list` in `layout` for `n_points` points. `keep_shifts`: whether the shift
/// column was asked for (it is stored for the sort in any case, and hidden after it if not).
/// `wide`: 64-bit indices were asked for (the search wrote them in search order; the sorted
/// layouts widen their sorted rows). On failure (out of memory) the list is left empty.
pub(crate) fn arrange(
    list: &mut NeighborList,
    layout: Layout,
    n_points: usize,
    keep_shifts: bool,
    wide: bool,
) -> Result<(), Error> {
    list.layout = layout;
    list.wide_per_atom = wide && layout == Layout::PerAtom;
    list.offsets.clear();
    list.neighbors.clear();
    list.wide_neighbors.clear();
    if layout != Layout::Pairs {
        if let Err(error) = sort_rows(list, layout, n_points).and_then(|()| widen_sorted(list, layout, wide)) {
            list.buffers.clear();
            list.offsets.clear();
            list.neighbors.clear();
            list.wide_neighbors.clear();
            return Err(error);
        }
    }
    if !keep_shifts {
        list.buffers.shifts.clear();
        list.buffers.wanted.shifts = false;
    }
    Ok(())
}

/// Sorts the rows by (i, j, S): two stable counting passes (by j, then by i), then the rare
/// runs of one (i, j) at several shifts (periodic images) by S. For `PerAtom`, the i column
/// becomes offsets.
fn sort_rows(list: &mut NeighborList, layout: Layout, n_points: usize) -> Result<(), Error> {
    let NeighborList { buffers: b, offsets, neighbors, wide_neighbors, wide_per_atom, sort, .. } = list;
    let rows = b.pairs.len();
    try_resize(offsets, n_points + 1)?;
    if !in_order(b) {
        sort_columns(b, sort, offsets, n_points)?;
    }
    if layout == Layout::PerAtom {
        counting_starts(offsets, b.pairs.iter().map(|p| p[0]));
        if *wide_per_atom {
            try_resize(wide_neighbors, rows)?;
            for (n, p) in wide_neighbors.iter_mut().zip(&b.pairs) {
                *n = p[1] as u64;
            }
        } else {
            try_resize(neighbors, rows)?;
            for (n, p) in neighbors.iter_mut().zip(&b.pairs) {
                *n = p[1];
            }
        }
        // The search fills (i, j) rows every call: the buffer keeps its allocation.
        b.pairs.clear();
    } else {
        offsets.clear();
    }
    Ok(())
}

/// `SortedPairs` with wide indices: the sorted 32-bit rows become 64-bit ones (`PerAtom`
/// widened its neighbours as it laid them out).
fn widen_sorted(list: &mut NeighborList, layout: Layout, wide: bool) -> Result<(), Error> {
    if !wide || layout != Layout::SortedPairs {
        return Ok(());
    }
    let b = &mut list.buffers;
    try_resize(&mut b.wide, b.pairs.len())?;
    for (w, p) in b.wide.iter_mut().zip(&b.pairs) {
        *w = [p[0] as u64, p[1] as u64];
    }
    b.pairs.clear();
    b.wanted.wide = true;
    Ok(())
}

/// Whether the rows are in (i, j, S) order already: a Verlet list's half candidates are
/// sorted when they are built, and the filter keeps their order.
fn in_order(b: &PairBuffers) -> bool {
    let key = |p: [u32; 2]| (p[0] as u64) << 32 | p[1] as u64;
    b.pairs.windows(2).enumerate().all(|(r, w)| {
        let (first, second) = (key(w[0]), key(w[1]));
        first < second || (first == second && b.shifts[r] <= b.shifts[r + 1])
    })
}

/// The radix sort: `offsets` (n_points + 1) is scratch here.
fn sort_columns(
    b: &mut PairBuffers,
    sort: &mut SortScratch,
    offsets: &mut [usize],
    n_points: usize,
) -> Result<(), Error> {
    let rows = b.pairs.len();
    try_resize(&mut sort.by_j, rows)?;
    try_resize(&mut sort.order, rows)?;
    try_resize(&mut sort.next, n_points + 1)?;
    // Pass 1: rows in j order.
    counting_starts(&mut sort.next, b.pairs.iter().map(|p| p[1]));
    for (r, p) in b.pairs.iter().enumerate() {
        let slot = &mut sort.next[p[1] as usize];
        sort.by_j[*slot] = r as u32;
        *slot += 1;
    }
    // Pass 2, stable: in i order, j order kept within each i.
    counting_starts(offsets, b.pairs.iter().map(|p| p[0]));
    sort.next.copy_from_slice(offsets);
    for &r in &sort.by_j {
        let slot = &mut sort.next[b.pairs[r as usize][0] as usize];
        sort.order[*slot] = r;
        *slot += 1;
    }
    let (pairs, shifts) = (&b.pairs, &b.shifts);
    let mut k = 0;
    while k < rows {
        let key = pairs[sort.order[k] as usize];
        let run = sort.order[k..].iter().take_while(|&&r| pairs[r as usize] == key).count();
        if run > 1 {
            sort.order[k..k + run].sort_unstable_by_key(|&r| shifts[r as usize]);
        }
        k += run;
    }
    gather(b, &mut sort.spare, &sort.order)
}

/// `starts[v]` = the number of `values` below v, for v in 0..=n (a counting sort's offsets).
fn counting_starts(starts: &mut [usize], values: impl Iterator<Item = u32>) {
    starts.fill(0);
    for v in values {
        starts[v as usize + 1] += 1;
    }
    for v in 1..starts.len() {
        starts[v] += starts[v - 1];
    }
}

/// Row k of every stored column becomes old row `order[k]`: gathered into `spare`, whose
/// columns are then swapped in (both keep their allocations for the next call).
fn gather(b: &mut PairBuffers, spare: &mut PairBuffers, order: &[u32]) -> Result<(), Error> {
    fn column<T: Copy + Default>(column: &mut Vec<T>, spare: &mut Vec<T>, order: &[u32]) -> Result<(), Error> {
        if column.is_empty() {
            return Ok(());
        }
        spare.clear();
        spare
            .try_reserve(order.len())
            .map_err(|_| Error::OutOfMemory { pairs: order.len(), bytes: order.len() * std::mem::size_of::<T>() })?;
        spare.extend(order.iter().map(|&r| column[r as usize]));
        std::mem::swap(column, spare);
        Ok(())
    }
    column(&mut b.pairs, &mut spare.pairs, order)?;
    column(&mut b.shifts, &mut spare.shifts, order)?;
    column(&mut b.distances, &mut spare.distances, order)?;
    column(&mut b.vectors, &mut spare.vectors, order)
}
