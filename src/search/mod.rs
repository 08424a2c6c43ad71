//! Layer 3, searches: the walks over the cells that find the pairs. Leaf against leaf (the
//! fast form), one point at a time (the paper's literal Algorithm 1), and all pairs (the
//! oracle).

pub(crate) mod brute_force;
pub(crate) mod lanes;
pub(crate) mod leaf_pairs;
pub(crate) mod near_boxes;
pub(crate) mod per_particle;

use std::ops::ControlFlow;

/// The ghost boundary of `Options::ghosts`: points with an index below it are owned, the last
/// `ghosts` are ghosts. Without ghosts it is `u32::MAX`, above every index. The leaf loop and
/// the ghost rule of the output both take this one value.
pub(crate) fn owned_points(points: usize, ghosts: usize) -> u32 {
    if ghosts == 0 {
        u32::MAX
    } else {
        (points - ghosts) as u32
    }
}

/// Receives each pair found: original indices, shift of the input positions, r_ij, |r_ij|^2.
pub(crate) trait PairSink {
    /// Whether the sink reads a pair's vector and squared distance; where it does not, the
    /// leaf-pair search hands it zeros instead of computing them again for each pair found.
    fn wants_geometry(&self) -> bool {
        true
    }

    fn pair(&mut self, i: u32, j: u32, shift: [i32; 3], vector: [f64; 3], d2: f64) -> ControlFlow<()>;

    /// [`pair`](Self::pair) from the leaf-pair search, which also gives the points' sorted
    /// `slots`: a rule may read its per-point values in that order.
    #[inline(always)]
    fn sorted_pair(
        &mut self,
        slots: [u32; 2],
        i: u32,
        j: u32,
        shift: [i32; 3],
        vector: [f64; 3],
        d2: f64,
    ) -> ControlFlow<()> {
        let _ = slots;
        self.pair(i, j, shift, vector, d2)
    }

    /// The `rows` found for point `i` (sorted slot `si`), in order: as many
    /// [`sorted_pair`](Self::sorted_pair)s unless the sink can take them at once.
    #[inline(always)]
    fn sorted_rows(&mut self, si: u32, i: u32, rows: &HitRows) -> ControlFlow<()> {
        each_sorted_pair(self, si, i, rows)
    }

    /// Room for `rows` more pairs written straight into the sink's columns
    /// ([`SpareRows::write`], then [`added_rows`](Self::added_rows)), where the sink is a list
    /// that keeps every pair as it comes and reads no geometry, and has that room without
    /// growing; None otherwise, and the pairs go through [`sorted_rows`](Self::sorted_rows).
    /// A dense search finds a pair every few tests: one copy less per pair took 13% off the
    /// 1,000 liquid's search and 18% off the 32,768 liquid's.
    #[inline(always)]
    fn spare_rows(&mut self, rows: usize) -> Option<SpareRows> {
        let _ = rows;
        None
    }

    /// The `rows` pairs written into the room of [`spare_rows`](Self::spare_rows) are now the
    /// list's.
    #[inline(always)]
    fn added_rows(&mut self, rows: usize) {
        let _ = rows;
    }
}

/// Room in a list's columns from its length on ([`PairSink::spare_rows`]): the pair column and
/// the shift column where it is wanted (null otherwise); in a full list each pair takes two
/// rows, (i, j, S) and then (j, i, -S).
#[derive(Debug, Clone, Copy)]
pub(crate) struct SpareRows {
    /// The index column: 32-bit, or 64-bit where the list has those (the other is null).
    pub pairs: *mut [u32; 2],
    pub wide: *mut [u64; 2],
    pub shifts: *mut [i32; 3],
    pub full: bool,
}

impl SpareRows {
    /// Writes pair `n` of the room: (i, j) seen through input shift `s`, into a list that is
    /// `FULL` or half, with or without `SHIFTS`, of 32-bit or `WIDE` indices (the caller
    /// matches them to `full`, `shifts` and `wide` once, not once a pair: a test per pair of
    /// which index column to write cost 3% of the 32,768 liquid's search).
    ///
    /// # Safety
    /// `n` is below the rows `spare_rows` was asked for, the list has not changed since, and
    /// `FULL`, `SHIFTS` and `WIDE` are the room's.
    #[inline(always)]
    #[allow(unsafe_code)]
    pub unsafe fn write<const FULL: bool, const SHIFTS: bool, const WIDE: bool>(
        &self,
        n: usize,
        i: u32,
        j: u32,
        s: [i32; 3],
    ) {
        debug_assert!(self.full == FULL && self.shifts.is_null() != SHIFTS && self.wide.is_null() != WIDE);
        // SAFETY: the caller's; the room holds `rows` pairs of one or two rows each.
        unsafe {
            if FULL {
                if !WIDE {
                    self.pairs.add(2 * n).write([i, j]);
                    self.pairs.add(2 * n + 1).write([j, i]);
                } else {
                    self.wide.add(2 * n).write([i as u64, j as u64]);
                    self.wide.add(2 * n + 1).write([j as u64, i as u64]);
                }
                if SHIFTS {
                    self.shifts.add(2 * n).write(s);
                    self.shifts.add(2 * n + 1).write([-s[0], -s[1], -s[2]]);
                }
            } else {
                if !WIDE {
                    self.pairs.add(n).write([i, j]);
                } else {
                    self.wide.add(n).write([i as u64, j as u64]);
                }
                if SHIFTS {
                    self.shifts.add(n).write(s);
                }
            }
        }
    }
}

/// The pairs of one point found in one block of candidates (at most `BLOCK`), gathered by the
/// leaf-pair search before it hands them over at once: the sink's checks (room, rules, wanted
/// columns) then run once per block, not once per pair, and the rows are written with the
/// list's length in a register (pushed one by one, each push reloaded and stored it).
#[derive(Debug)]
pub(crate) struct HitRows {
    pub len: usize,
    /// The sorted slot of each pair's j, its original index, and the input shift.
    pub slot: [u32; BLOCK],
    pub j: [u32; BLOCK],
    pub shift: [[i32; 3]; BLOCK],
    /// r_ij and |r_ij|^2, where the sink wants them ([`PairSink::wants_geometry`]); zeros
    /// otherwise.
    pub vector: [[f64; 3]; BLOCK],
    pub d2: [f64; BLOCK],
}

impl Default for HitRows {
    fn default() -> Self {
        HitRows {
            len: 0,
            slot: [0; BLOCK],
            j: [0; BLOCK],
            shift: [[0; 3]; BLOCK],
            vector: [[0.0; 3]; BLOCK],
            d2: [0.0; BLOCK],
        }
    }
}

/// [`PairSink::sorted_rows`] one pair at a time.
#[inline(always)]
pub(crate) fn each_sorted_pair<S: PairSink + ?Sized>(sink: &mut S, si: u32, i: u32, rows: &HitRows) -> ControlFlow<()> {
    for k in 0..rows.len {
        sink.sorted_pair([si, rows.slot[k]], i, rows.j[k], rows.shift[k], rows.vector[k], rows.d2[k])?;
    }
    ControlFlow::Continue(())
}

/// The vector between two wrapped points under a leaf-level shift vector `v`, computed as
/// (x_j - x_i) + v: swapping i and j and negating v negates it exactly, so both orientations of
/// a pair (and every algorithm) see the same squared distance.
#[inline(always)]
pub(crate) fn pair_vector(xi: [f64; 3], xj: [f64; 3], v: [f64; 3]) -> [f64; 3] {
    [(xj[0] - xi[0]) + v[0], (xj[1] - xi[1]) + v[1], (xj[2] - xi[2]) + v[2]]
}

#[inline(always)]
pub(crate) fn norm2(r: [f64; 3]) -> f64 {
    r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
}

/// The shift of the input positions for a pair found with leaf-level shift `s` between wrapped
/// points a and b of images `ia` and `ib`: x = x' + image . rows, so S = s - image_b + image_a.
#[inline(always)]
pub(crate) fn input_shift(s: [i32; 3], ia: [i32; 3], ib: [i32; 3]) -> [i32; 3] {
    [s[0] - ib[0] + ia[0], s[1] - ib[1] + ia[1], s[2] - ib[2] + ia[2]]
}

/// Candidates tested per block: squared distances first (a loop the compiler vectorises),
/// then a bit mask of the accepted ones, whose set bits are handed to the sink: no branch
/// per candidate (most of them fail, too unpredictably for a branch predictor).
pub(crate) const BLOCK: usize = 64;

/// Bit k set when `d2[k]` is within the limit (at most `BLOCK` entries).
#[inline(always)]
pub(crate) fn hit_mask(d2: &[f64], limit: f64) -> u64 {
    let mut mask = 0u64;
    for (k, &d) in d2.iter().enumerate() {
        mask |= ((d <= limit) as u64) << k;
    }
    mask
}
