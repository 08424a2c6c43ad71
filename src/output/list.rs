//! The output of a search: a neighbour list, or pairs handed one by one to a visitor.

use crate::error::Error;
use crate::memory::vec_bytes;
use crate::options::{Algorithm, Layout, Options};
use crate::output::layout::SortScratch;
use crate::search::{each_sorted_pair, HitRows, PairSink, SpareRows};
use std::ops::ControlFlow;

/// One pair as handed to a visitor: r_ij = x_j - x_i + shift . box is `vector`.
///
/// ```
/// let p = octocell::Pair { i: 0, j: 1, shift: [0; 3], vector: [3.0, 4.0, 0.0], distance2: 25.0 };
/// assert_eq!(p.distance(), 5.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair {
    /// First point.
    pub i: usize,
    /// Second point.
    pub j: usize,
    /// Integer shift S of the input positions.
    pub shift: [i32; 3],
    /// r_ij.
    pub vector: [f64; 3],
    /// |r_ij|^2.
    pub distance2: f64,
}

impl Pair {
    /// |r_ij|, computed on demand.
    ///
    /// ```
    /// let p = octocell::Pair { i: 0, j: 0, shift: [1, 0, 0], vector: [2.0, 0.0, 0.0], distance2: 4.0 };
    /// assert_eq!(p.distance(), 2.0);
    /// ```
    pub fn distance(&self) -> f64 {
        distance(self.distance2, self.vector)
    }
}

/// What the caller asked to be stored.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct Wanted {
    pub full: bool,
    pub shifts: bool,
    pub distances: bool,
    pub vectors: bool,
    /// 64-bit indices, written by the search (`Options::wide_indices` in search order; the
    /// sorted layouts sort 32-bit rows and widen them as they lay them out).
    pub wide: bool,
    /// Most rows the list may hold (`Options::max_pairs`).
    pub max_rows: usize,
}

impl Wanted {
    /// Bytes of one row of the wanted columns.
    pub fn row_bytes(&self) -> usize {
        (if self.wide { 16 } else { 8 })
            + if self.shifts { 12 } else { 0 }
            + if self.distances { 8 } else { 0 }
            + if self.vectors { 24 } else { 0 }
    }

    pub fn of(options: &Options) -> Self {
        Wanted {
            full: options.full,
            // A sorted layout orders by the shift: stored for the sort, dropped after it.
            shifts: options.return_shifts || options.layout != Layout::Pairs,
            distances: options.return_distances,
            vectors: options.return_vectors,
            wide: options.wide_indices && options.layout == Layout::Pairs,
            max_rows: options.max_pairs.unwrap_or(usize::MAX),
        }
    }
}

/// Growable pair storage; only the requested columns are filled, and of the two index
/// columns only the one of `wanted.wide`. Growth is fallible: running out of memory, or past
/// `Options::max_pairs`, stops the search with `failure` set instead of aborting the process.
#[derive(Debug, Default)]
pub(crate) struct PairBuffers {
    pub wanted: Wanted,
    pub pairs: Vec<[u32; 2]>,
    pub wide: Vec<[u64; 2]>,
    pub shifts: Vec<[i32; 3]>,
    pub distances: Vec<f64>,
    pub vectors: Vec<[f64; 3]>,
    /// Rows that fit without growing: the smallest capacity of a wanted column, at most
    /// `wanted.max_rows`. The hot path compares the length with this one number.
    room: usize,
    /// Why the last fill stopped early.
    pub failure: Option<Error>,
}

impl PairBuffers {
    /// Empties the buffers for a new search; columns not wanted are freed.
    pub fn reset(&mut self, wanted: Wanted) {
        self.wanted = wanted;
        for_column(&mut self.pairs, !wanted.wide);
        for_column(&mut self.wide, wanted.wide);
        for_column(&mut self.shifts, wanted.shifts);
        for_column(&mut self.distances, wanted.distances);
        for_column(&mut self.vectors, wanted.vectors);
        self.failure = None;
        self.room = self.capacity().min(wanted.max_rows);
    }

    /// Empties the buffers after a failed fill, keeping their allocations.
    pub fn clear(&mut self) {
        self.pairs.clear();
        self.wide.clear();
        self.shifts.clear();
        self.distances.clear();
        self.vectors.clear();
    }

    /// The smallest capacity of a wanted column.
    fn capacity(&self) -> usize {
        let mut cap = if self.wanted.wide { self.wide.capacity() } else { self.pairs.capacity() };
        if self.wanted.shifts {
            cap = cap.min(self.shifts.capacity());
        }
        if self.wanted.distances {
            cap = cap.min(self.distances.capacity());
        }
        if self.wanted.vectors {
            cap = cap.min(self.vectors.capacity());
        }
        cap
    }

    fn row_bytes(&self) -> usize {
        self.wanted.row_bytes()
    }

    /// Reserves `additional` more rows in every wanted column (exactly, or doubling as
    /// `Vec::push` would); false when an allocation fails.
    fn try_reserve(&mut self, additional: usize, exact: bool) -> bool {
        fn column<T>(v: &mut Vec<T>, wanted: bool, additional: usize, exact: bool) -> bool {
            !wanted || if exact { v.try_reserve_exact(additional) } else { v.try_reserve(additional) }.is_ok()
        }
        let w = self.wanted;
        column(&mut self.pairs, !w.wide, additional, exact)
            && column(&mut self.wide, w.wide, additional, exact)
            && column(&mut self.shifts, w.shifts, additional, exact)
            && column(&mut self.distances, w.distances, additional, exact)
            && column(&mut self.vectors, w.vectors, additional, exact)
    }

    /// Makes room for one more row as `Vec::push` would (doubling), without aborting: false
    /// with `failure` set when the limit is reached or the allocation fails.
    #[cold]
    #[inline(never)]
    fn grow(&mut self) -> bool {
        let (len, limit) = (self.len(), self.wanted.max_rows);
        if len >= limit {
            self.failure = Some(Error::TooManyPairs { limit });
            return false;
        }
        if !self.try_reserve(1, false) {
            let pairs = 2 * len.max(2);
            self.failure = Some(Error::OutOfMemory { pairs, bytes: pairs.saturating_mul(self.row_bytes()) });
            return false;
        }
        self.room = self.capacity().min(limit);
        true
    }

    /// Rows pairs take in this list: one, or two in a full list.
    #[inline(always)]
    fn rows_of(&self, pairs: usize) -> usize {
        pairs << self.wanted.full as usize
    }

    /// Rows held: the index column not in use is empty (a sum, not a branch, on the hot path).
    #[inline(always)]
    pub fn len(&self) -> usize {
        debug_assert!(if self.wanted.wide { self.pairs.is_empty() } else { self.wide.is_empty() });
        self.pairs.len() + self.wide.len()
    }

    /// Makes room for `rows` rows in every wanted column, growing them to the next power of
    /// two as `Vec::push` does (so that one thread and several end with the same capacity).
    pub fn reserve_rows(&mut self, rows: usize) -> Result<(), Error> {
        if rows > self.wanted.max_rows {
            return Err(Error::TooManyPairs { limit: self.wanted.max_rows });
        }
        if rows > self.capacity() {
            let grown = rows.next_power_of_two().min(self.wanted.max_rows);
            if !self.try_reserve(grown - self.len(), true) {
                return Err(Error::OutOfMemory { pairs: rows, bytes: rows.saturating_mul(self.row_bytes()) });
            }
        }
        Ok(())
    }

    /// Where threads write rows past the columns' length ([`RowSlots::write`]).
    pub fn slots(&mut self) -> RowSlots {
        RowSlots {
            pairs: self.pairs.as_mut_ptr(),
            wide: if self.wanted.wide { self.wide.as_mut_ptr() } else { std::ptr::null_mut() },
            shifts: self.shifts.as_mut_ptr(),
            distances: self.distances.as_mut_ptr(),
            vectors: self.vectors.as_mut_ptr(),
            capacity: self.capacity(),
        }
    }

    /// Takes the rows up to `rows` as written through [`slots`](Self::slots).
    ///
    /// # Safety
    /// Every row below `rows` of every wanted column has been written, and `rows` is within
    /// the capacity the slots were taken at.
    #[allow(unsafe_code)]
    pub unsafe fn set_rows(&mut self, rows: usize) {
        debug_assert!(rows <= self.capacity());
        let w = self.wanted;
        // SAFETY: the caller's.
        unsafe {
            if w.wide {
                self.wide.set_len(rows);
            } else {
                self.pairs.set_len(rows);
            }
            if w.shifts {
                self.shifts.set_len(rows);
            }
            if w.distances {
                self.distances.set_len(rows);
            }
            if w.vectors {
                self.vectors.set_len(rows);
            }
        }
    }

    pub fn bytes(&self) -> usize {
        vec_bytes(&self.pairs)
            + vec_bytes(&self.wide)
            + vec_bytes(&self.shifts)
            + vec_bytes(&self.distances)
            + vec_bytes(&self.vectors)
    }

    /// Appends one row; false (with `failure` set) when there is no room and none can be made.
    /// One comparison per row: `room` is within the capacity of every wanted column, so the
    /// columns are written without `Vec::push`'s own checks (one per column, and the reloads
    /// of each column's length they force between the stores).
    #[inline(always)]
    #[must_use]
    #[allow(unsafe_code)]
    fn push(&mut self, i: u32, j: u32, shift: [i32; 3], vector: [f64; 3], d: f64) -> bool {
        let len = self.len();
        if len == self.room && !self.grow() {
            return false;
        }
        debug_assert!(len < self.capacity());
        // SAFETY: `len < room <= capacity()`, the smallest capacity of a wanted column, and
        // every wanted column holds `len` rows (they grow together).
        unsafe {
            if self.wanted.wide {
                write_row(&mut self.wide, len, [i as u64, j as u64]);
            } else {
                write_row(&mut self.pairs, len, [i, j]);
            }
            if self.wanted.shifts {
                write_row(&mut self.shifts, len, shift);
            }
            if self.wanted.distances {
                write_row(&mut self.distances, len, d);
            }
            if self.wanted.vectors {
                write_row(&mut self.vectors, len, vector);
            }
        }
        true
    }
}

/// Writes row `len` of `column` and makes it part of the column.
///
/// # Safety
/// `len` is the column's length and below its capacity.
#[inline(always)]
#[allow(unsafe_code)]
unsafe fn write_row<T>(column: &mut Vec<T>, len: usize, value: T) {
    debug_assert!(column.len() == len && len < column.capacity());
    // SAFETY: the caller's.
    unsafe {
        column.as_mut_ptr().add(len).write(value);
        column.set_len(len + 1);
    }
}

/// Writes rows `len..` of `column` from `n` hits: each hit's row, and in a full list its
/// mirror (j, i) right after it.
///
/// # Safety
/// `column` holds `len` rows and has room for `n` (or `2 n` when `full`) more.
#[inline(always)]
#[allow(unsafe_code)]
unsafe fn write_block<T>(column: &mut Vec<T>, len: usize, n: usize, full: bool, row: impl Fn(usize) -> (T, T)) {
    let p = column.as_mut_ptr();
    // SAFETY: the caller's.
    unsafe {
        if full {
            for k in 0..n {
                let (hit, mirror) = row(k);
                p.add(len + 2 * k).write(hit);
                p.add(len + 2 * k + 1).write(mirror);
            }
        } else {
            for k in 0..n {
                p.add(len + k).write(row(k).0);
            }
        }
        column.set_len(len + (n << full as usize));
    }
}

/// The columns of a list as raw pointers, for threads that write disjoint rows of it at once
/// (each chunk of a parallel search at the offset the chunks before it leave).
#[derive(Debug, Clone, Copy)]
pub(crate) struct RowSlots {
    pairs: *mut [u32; 2],
    /// The 64-bit index column where the list has it (null otherwise): chunks hold 32-bit
    /// rows, widened as they are copied, while they are still in the core's cache.
    wide: *mut [u64; 2],
    shifts: *mut [i32; 3],
    distances: *mut f64,
    vectors: *mut [f64; 3],
    capacity: usize,
}

// SAFETY: threads write disjoint rows through it (see `write`).
#[allow(unsafe_code)]
unsafe impl Send for RowSlots {}
#[allow(unsafe_code)]
unsafe impl Sync for RowSlots {}

impl RowSlots {
    /// Rows the columns hold room for.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Copies the rows of `chunk` (32-bit indices) to rows `at..at + chunk.len()`.
    ///
    /// # Safety
    /// The list the slots were taken from has not been moved or grown since, its wanted
    /// columns are `chunk`'s, the rows lie within its capacity, and no other thread writes
    /// them meanwhile.
    #[allow(unsafe_code)]
    pub unsafe fn write(&self, at: usize, chunk: &PairBuffers) {
        let n = chunk.len();
        assert!(at + n <= self.capacity, "rows beyond the list's capacity");
        // SAFETY: the caller's; the sources are the chunk's own columns, of n rows each when
        // wanted (empty otherwise).
        unsafe {
            debug_assert!(!chunk.wanted.wide);
            if self.wide.is_null() {
                std::ptr::copy_nonoverlapping(chunk.pairs.as_ptr(), self.pairs.add(at), n);
            } else {
                for (k, &[i, j]) in chunk.pairs.iter().enumerate() {
                    self.wide.add(at + k).write([i as u64, j as u64]);
                }
            }
            if chunk.wanted.shifts {
                std::ptr::copy_nonoverlapping(chunk.shifts.as_ptr(), self.shifts.add(at), n);
            }
            if chunk.wanted.distances {
                std::ptr::copy_nonoverlapping(chunk.distances.as_ptr(), self.distances.add(at), n);
            }
            if chunk.wanted.vectors {
                std::ptr::copy_nonoverlapping(chunk.vectors.as_ptr(), self.vectors.add(at), n);
            }
        }
    }
}

fn for_column<T>(v: &mut Vec<T>, wanted: bool) {
    if wanted {
        v.clear();
    } else {
        *v = Vec::new();
    }
}

impl PairSink for PairBuffers {
    fn wants_geometry(&self) -> bool {
        self.wanted.distances || self.wanted.vectors
    }

    #[inline(always)]
    fn pair(&mut self, i: u32, j: u32, shift: [i32; 3], vector: [f64; 3], d2: f64) -> ControlFlow<()> {
        let d = if self.wanted.distances { distance(d2, vector) } else { 0.0 };
        if !self.push(i, j, shift, vector, d) {
            return ControlFlow::Break(());
        }
        if self.wanted.full
            && !self.push(j, i, [-shift[0], -shift[1], -shift[2]], [-vector[0], -vector[1], -vector[2]], d)
        {
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
    }

    /// The rows of a block written at once where they fit without growing (the rows and their
    /// order are those of [`pair`](PairSink::pair) called for each).
    #[inline(always)]
    #[allow(unsafe_code)]
    fn sorted_rows(&mut self, si: u32, i: u32, rows: &HitRows) -> ControlFlow<()> {
        let w = self.wanted;
        let len = self.len();
        let count = rows.len << w.full as usize;
        if count > self.room - len {
            return each_sorted_pair(self, si, i, rows);
        }
        let (n, full) = (rows.len, w.full);
        // SAFETY: rows len..len + count are below `room`, within every wanted column's
        // capacity, and every wanted column holds `len` rows.
        unsafe {
            if w.wide {
                let (i, j) = (i as u64, |k: usize| rows.j[k] as u64);
                write_block(&mut self.wide, len, n, full, |k| ([i, j(k)], [j(k), i]));
            } else {
                write_block(&mut self.pairs, len, n, full, |k| ([i, rows.j[k]], [rows.j[k], i]));
            }
            if w.shifts {
                write_block(&mut self.shifts, len, n, full, |k| {
                    let s = rows.shift[k];
                    (s, [-s[0], -s[1], -s[2]])
                });
            }
            if w.distances {
                write_block(&mut self.distances, len, n, full, |k| {
                    let d = distance(rows.d2[k], rows.vector[k]);
                    (d, d)
                });
            }
            if w.vectors {
                write_block(&mut self.vectors, len, n, full, |k| {
                    let r = rows.vector[k];
                    (r, [-r[0], -r[1], -r[2]])
                });
            }
        }
        ControlFlow::Continue(())
    }

    #[inline(always)]
    fn spare_rows(&mut self, rows: usize) -> Option<SpareRows> {
        let w = self.wanted;
        if w.distances || w.vectors || self.rows_of(rows) > self.room - self.len() {
            return None;
        }
        fn spare<T>(column: &mut Vec<T>, wanted: bool) -> *mut T {
            if wanted {
                column.spare_capacity_mut().as_mut_ptr().cast()
            } else {
                std::ptr::null_mut()
            }
        }
        Some(SpareRows {
            pairs: spare(&mut self.pairs, !w.wide),
            wide: spare(&mut self.wide, w.wide),
            shifts: spare(&mut self.shifts, w.shifts),
            full: w.full,
        })
    }

    #[inline(always)]
    #[allow(unsafe_code)]
    fn added_rows(&mut self, rows: usize) {
        let (len, rows) = (self.len(), self.rows_of(rows));
        debug_assert!(len + rows <= self.room);
        // SAFETY: the search wrote rows len..len + rows of every wanted column (`spare_rows`
        // made room for them below `room`, within each wanted column's capacity).
        unsafe {
            if self.wanted.wide {
                self.wide.set_len(len + rows);
            } else {
                self.pairs.set_len(len + rows);
            }
            if self.wanted.shifts {
                self.shifts.set_len(len + rows);
            }
        }
    }
}

/// |r| from its square, or from r itself where the square lost its precision to underflow
/// (|r| below about 1e-154): the distance is then exact too, not 0 or a subnormal's few bits.
#[inline(always)]
pub(crate) fn distance(d2: f64, r: [f64; 3]) -> f64 {
    if d2 >= f64::MIN_POSITIVE {
        d2.sqrt()
    } else {
        scaled_norm(r)
    }
}

#[cold]
fn scaled_norm(r: [f64; 3]) -> f64 {
    let m = r[0].abs().max(r[1].abs()).max(r[2].abs());
    if m == 0.0 {
        return 0.0;
    }
    let s = [r[0] / m, r[1] / m, r[2] / m];
    m * (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt()
}

/// Where a search writes its pairs: the list's buffers, which the leaf-pair search may fill in
/// parallel chunks, or a visitor, called in order on the calling thread.
pub(crate) trait Destination: PairSink {
    /// The buffers parallel chunks are appended to, or None when the pairs must come in order
    /// on the calling thread.
    fn buffers(&mut self) -> Option<&mut PairBuffers>;
}

impl Destination for PairBuffers {
    fn buffers(&mut self) -> Option<&mut PairBuffers> {
        Some(self)
    }
}

impl<F: FnMut(Pair) -> ControlFlow<()>> Destination for VisitorSink<F> {
    fn buffers(&mut self) -> Option<&mut PairBuffers> {
        None
    }
}

/// Hands each pair to a closure; a full list calls it for both orientations.
pub(crate) struct VisitorSink<F> {
    pub full: bool,
    pub visit: F,
}

impl<F: FnMut(Pair) -> ControlFlow<()>> PairSink for VisitorSink<F> {
    #[inline(always)]
    fn pair(&mut self, i: u32, j: u32, shift: [i32; 3], vector: [f64; 3], d2: f64) -> ControlFlow<()> {
        let (i, j) = (i as usize, j as usize);
        (self.visit)(Pair { i, j, shift, vector, distance2: d2 })?;
        if self.full {
            let back = Pair {
                i: j,
                j: i,
                shift: [-shift[0], -shift[1], -shift[2]],
                vector: [-vector[0], -vector[1], -vector[2]],
                distance2: d2,
            };
            (self.visit)(back)?;
        }
        ControlFlow::Continue(())
    }
}

/// A neighbour list: pairs, and the columns that were asked for.
///
/// ```
/// use octocell::{neighbor_list, Options, SimulationBox};
/// let points = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [5.0, 0.0, 0.0]];
/// let options = Options::new(1.5).return_distances(true);
/// let list = neighbor_list(&points, &SimulationBox::open(), &options).unwrap();
/// assert_eq!(list.len(), 1);
/// assert_eq!(list.distances().unwrap(), &[1.0]);
/// assert!(list.vectors().is_none());
/// ```
#[derive(Debug, Default)]
pub struct NeighborList {
    pub(crate) buffers: PairBuffers,
    pub(crate) cell_bytes: usize,
    pub(crate) search_bytes: usize,
    pub(crate) algorithm: Algorithm,
    pub(crate) rebuilt: bool,
    pub(crate) distance_tests: u64,
    pub(crate) leaf_visits: u64,
    pub(crate) layout: Layout,
    /// `Layout::PerAtom` with wide indices: the rows' j are in `wide_neighbors`.
    pub(crate) wide_per_atom: bool,
    /// `Layout::PerAtom`: n_points + 1 row offsets; empty otherwise.
    pub(crate) offsets: Vec<usize>,
    /// `Layout::PerAtom`: the j of each row; empty otherwise, or with wide indices.
    pub(crate) neighbors: Vec<u32>,
    /// `Layout::PerAtom` with wide indices: the j of each row; empty otherwise.
    pub(crate) wide_neighbors: Vec<u64>,
    /// Scratch of the sorted layouts, kept between calls.
    pub(crate) sort: SortScratch,
}

impl NeighborList {
    /// Number of pairs.
    ///
    /// ```
    /// assert_eq!(octocell::NeighborList::default().len(), 0);
    /// ```
    pub fn len(&self) -> usize {
        self.buffers.len().max(self.neighbors.len()).max(self.wide_neighbors.len())
    }

    /// Whether the list holds no pair.
    ///
    /// ```
    /// assert!(octocell::NeighborList::default().is_empty());
    /// ```
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The pairs (i, j); empty in the [`Layout::PerAtom`] layout, which has
    /// [`offsets`](Self::offsets) and [`neighbors`](Self::neighbors) instead, and with
    /// [`Options::wide_indices`], which has [`wide_pairs`](Self::wide_pairs).
    ///
    /// ```
    /// # use octocell::*;
    /// let list = neighbor_list(&[[0.0; 3], [0.5, 0.0, 0.0]], &SimulationBox::open(), &Options::new(1.0)).unwrap();
    /// let [i, j] = list.pairs()[0];
    /// assert_eq!((i.min(j), i.max(j)), (0, 1));
    /// ```
    pub fn pairs(&self) -> &[[u32; 2]] {
        &self.buffers.pairs
    }

    /// With [`Options::wide_indices`], the pairs (i, j) as 64-bit indices (None without it,
    /// and in [`Layout::PerAtom`], which has [`wide_neighbors`](Self::wide_neighbors)).
    ///
    /// ```
    /// # use octocell::*;
    /// let o = Options::new(1.0).wide_indices(true);
    /// let list = neighbor_list(&[[0.0; 3], [0.5, 0.0, 0.0]], &SimulationBox::open(), &o).unwrap();
    /// let [i, j] = list.wide_pairs().unwrap()[0];
    /// assert_eq!((i.min(j), i.max(j)), (0, 1));
    /// assert!(list.pairs().is_empty());
    /// ```
    pub fn wide_pairs(&self) -> Option<&[[u64; 2]]> {
        self.buffers.wanted.wide.then_some(&self.buffers.wide[..])
    }

    /// The layout of the rows.
    ///
    /// ```
    /// assert_eq!(octocell::NeighborList::default().layout(), octocell::Layout::Pairs);
    /// ```
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// [`Layout::PerAtom`]: n_points + 1 offsets, the rows of point i being
    /// `offsets[i]..offsets[i + 1]` (LAMMPS's `numneigh[i]` is their difference). None in
    /// the other layouts.
    ///
    /// ```
    /// # use octocell::*;
    /// let o = Options::new(1.0).layout(Layout::PerAtom);
    /// let list = neighbor_list(&[[0.0; 3], [0.5, 0.0, 0.0]], &SimulationBox::open(), &o).unwrap();
    /// assert_eq!(list.offsets().unwrap(), &[0, 1, 1]); // the half list holds 0-1 once, under 0
    /// ```
    pub fn offsets(&self) -> Option<&[usize]> {
        (self.layout == Layout::PerAtom).then_some(&self.offsets[..])
    }

    /// [`Layout::PerAtom`]: the neighbour j of each row (LAMMPS's `firstneigh[i]` is
    /// `&neighbors[offsets[i]]`). None in the other layouts.
    ///
    /// ```
    /// # use octocell::*;
    /// let o = Options::new(1.0).layout(Layout::PerAtom);
    /// let list = neighbor_list(&[[0.0; 3], [0.5, 0.0, 0.0]], &SimulationBox::open(), &o).unwrap();
    /// assert_eq!(list.neighbors().unwrap(), &[1]);
    /// ```
    pub fn neighbors(&self) -> Option<&[u32]> {
        (self.layout == Layout::PerAtom && !self.wide_per_atom).then_some(&self.neighbors[..])
    }

    /// [`Layout::PerAtom`] with [`Options::wide_indices`]: the neighbour j of each row as a
    /// 64-bit index ([`neighbors`](Self::neighbors) is then None). None otherwise.
    ///
    /// ```
    /// # use octocell::*;
    /// let o = Options::new(1.0).layout(Layout::PerAtom).wide_indices(true);
    /// let list = neighbor_list(&[[0.0; 3], [0.5, 0.0, 0.0]], &SimulationBox::open(), &o).unwrap();
    /// assert_eq!(list.wide_neighbors().unwrap(), &[1]);
    /// assert!(list.neighbors().is_none());
    /// ```
    pub fn wide_neighbors(&self) -> Option<&[u64]> {
        (self.layout == Layout::PerAtom && self.wide_per_atom).then_some(&self.wide_neighbors[..])
    }

    /// The shift S of each pair, if asked for.
    ///
    /// ```
    /// # use octocell::*;
    /// let list = neighbor_list(&[[0.1, 0.0, 0.0], [3.9, 0.0, 0.0]], &SimulationBox::cubic(4.0), &Options::new(1.0)).unwrap();
    /// let s = list.shifts().unwrap()[0];
    /// assert_eq!(s[0].abs(), 1);
    /// ```
    pub fn shifts(&self) -> Option<&[[i32; 3]]> {
        self.buffers.wanted.shifts.then_some(&self.buffers.shifts[..])
    }

    /// |r_ij| of each pair, if asked for.
    ///
    /// ```
    /// # use octocell::*;
    /// let list = neighbor_list(&[[0.0; 3], [0.5, 0.0, 0.0]], &SimulationBox::open(), &Options::new(1.0)).unwrap();
    /// assert!(list.distances().is_none());
    /// ```
    pub fn distances(&self) -> Option<&[f64]> {
        self.buffers.wanted.distances.then_some(&self.buffers.distances[..])
    }

    /// r_ij of each pair, if asked for.
    ///
    /// ```
    /// # use octocell::*;
    /// let o = Options::new(1.0).return_vectors(true).full(true);
    /// let list = neighbor_list(&[[0.0; 3], [0.5, 0.0, 0.0]], &SimulationBox::open(), &o).unwrap();
    /// assert_eq!(list.vectors().unwrap().len(), 2);
    /// ```
    pub fn vectors(&self) -> Option<&[[f64; 3]]> {
        self.buffers.wanted.vectors.then_some(&self.buffers.vectors[..])
    }

    /// Whether this is a full list (both orientations of each pair).
    ///
    /// ```
    /// assert!(!octocell::NeighborList::default().is_full());
    /// ```
    pub fn is_full(&self) -> bool {
        self.buffers.wanted.full
    }

    /// Peak bytes of the part of the search that follows space (tree nodes and leaf tables, or
    /// grid cells), counted from the allocations.
    ///
    /// ```
    /// # use octocell::*;
    /// let list = neighbor_list(&[[0.0; 3]], &SimulationBox::open(), &Options::new(1.0)).unwrap();
    /// assert!(list.cell_bytes() <= list.search_bytes());
    /// ```
    pub fn cell_bytes(&self) -> usize {
        self.cell_bytes
    }

    /// Peak bytes of everything the search held (cells plus per-point arrays and scratch),
    /// output arrays excluded.
    ///
    /// ```
    /// # use octocell::*;
    /// let list = neighbor_list(&[[0.0; 3], [1.0; 3]], &SimulationBox::open(), &Options::new(1.0)).unwrap();
    /// assert!(list.search_bytes() > 0);
    /// ```
    pub fn search_bytes(&self) -> usize {
        self.search_bytes
    }

    /// Bytes held by the output arrays themselves (pairs and requested columns).
    ///
    /// ```
    /// # use octocell::*;
    /// let list = neighbor_list(&[[0.0; 3], [0.5, 0.0, 0.0]], &SimulationBox::open(), &Options::new(1.0)).unwrap();
    /// assert!(list.output_bytes() >= 8 + 12);
    /// ```
    pub fn output_bytes(&self) -> usize {
        self.buffers.bytes()
            + vec_bytes(&self.offsets)
            + vec_bytes(&self.neighbors)
            + vec_bytes(&self.wide_neighbors)
            + self.sort.bytes()
    }

    /// The algorithm that ran (what AUTO resolved to).
    ///
    /// ```
    /// # use octocell::*;
    /// let o = Options::new(1.0).algorithm(Algorithm::Grid);
    /// let list = neighbor_list(&[[0.0; 3]], &SimulationBox::open(), &o).unwrap();
    /// assert_eq!(list.algorithm(), Algorithm::Grid);
    /// ```
    pub fn algorithm(&self) -> Algorithm {
        self.algorithm
    }

    /// Whether the call that made this list built cells (always without a Verlet skin; with
    /// one, only when the candidates had to be rebuilt).
    ///
    /// ```
    /// # use octocell::*;
    /// let list = neighbor_list(&[[0.0; 3]], &SimulationBox::open(), &Options::new(1.0)).unwrap();
    /// assert!(list.rebuilt());
    /// ```
    pub fn rebuilt(&self) -> bool {
        self.rebuilt
    }

    /// Squared distances computed by the call (the leaf-pair traversal and the Verlet filter
    /// count them; 0 for the per-particle traversal and the brute force). `len()` over this
    /// is the fraction of candidates accepted.
    ///
    /// ```
    /// # use octocell::*;
    /// let o = Options::new(1.0).algorithm(Algorithm::Octree);
    /// let list = neighbor_list(&[[0.0; 3], [0.5, 0.0, 0.0], [1.5, 0.0, 0.0]], &SimulationBox::open(), &o).unwrap();
    /// assert_eq!((list.len(), list.distance_tests()), (1, 3));
    /// ```
    pub fn distance_tests(&self) -> u64 {
        self.distance_tests
    }

    /// Leaves visited by the leaf-pair traversal: each non-empty leaf once for itself and
    /// once per non-empty half-stencil neighbour.
    ///
    /// ```
    /// # use octocell::*;
    /// let o = Options::new(1.0).algorithm(Algorithm::Octree);
    /// let list = neighbor_list(&[[0.0; 3], [0.5, 0.0, 0.0], [1.5, 0.0, 0.0]], &SimulationBox::open(), &o).unwrap();
    /// assert_eq!(list.leaf_visits(), 3); // two leaves, and one of them meets the other
    /// ```
    pub fn leaf_visits(&self) -> u64 {
        self.leaf_visits
    }
}
