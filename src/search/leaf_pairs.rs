//! The leaf-against-leaf distance tests shared by the octree and the grid: points stored
//! contiguously per leaf (structure of arrays), each leaf tested against itself and against
//! its half-stencil neighbours, every pair handed to a `PairSink`.

use crate::geometry::binning::Binning;
use crate::memory::vec_bytes;
use std::ops::{ControlFlow, Range};

/// Receives each pair found: original indices, shift of the input positions, r_ij, |r_ij|^2.
pub(crate) trait PairSink {
    fn pair(&mut self, i: u32, j: u32, shift: [i32; 3], vector: [f64; 3], d2: f64) -> ControlFlow<()>;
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

/// Points sorted by leaf: leaf `c` holds sorted slots `start[c]..start[c + 1]`.
#[derive(Debug, Default)]
pub(crate) struct SortedPoints {
    pub start: Vec<u32>,
    /// Original index of each sorted slot.
    pub order: Vec<u32>,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    /// Whole cell vectors removed from each sorted point (empty when no axis is periodic):
    /// kept in sorted order so that the shift of an accepted pair needs no random access.
    pub image: Vec<[i32; 3]>,
}

impl SortedPoints {
    /// Counting sort of the binned points by `cell[i]` (values below `cells`).
    pub fn sort(&mut self, binning: &Binning, cell: &[u32], cells: usize) {
        let n = cell.len();
        self.start.clear();
        self.start.resize(cells + 1, 0);
        for &c in cell {
            self.start[c as usize + 1] += 1;
        }
        for c in 0..cells {
            self.start[c + 1] += self.start[c];
        }
        resize_exact(&mut self.order, n, 0);
        resize_exact(&mut self.x, n, 0.0);
        resize_exact(&mut self.y, n, 0.0);
        resize_exact(&mut self.z, n, 0.0);
        resize_exact(&mut self.image, if binning.image.is_empty() { 0 } else { n }, [0; 3]);
        // Fill each leaf in input order, using `start[c]` as the cursor and restoring it after.
        for (i, &c) in cell.iter().enumerate() {
            let slot = self.start[c as usize] as usize;
            self.start[c as usize] += 1;
            let p = binning.wrapped[i];
            self.order[slot] = i as u32;
            self.x[slot] = p[0];
            self.y[slot] = p[1];
            self.z[slot] = p[2];
            if !self.image.is_empty() {
                self.image[slot] = binning.image[i];
            }
        }
        for c in (1..=cells).rev() {
            self.start[c] = self.start[c - 1];
        }
        self.start[0] = 0;
    }

    #[inline(always)]
    pub fn range(&self, c: usize) -> Range<usize> {
        self.start[c] as usize..self.start[c + 1] as usize
    }

    #[inline(always)]
    fn point(&self, s: usize) -> [f64; 3] {
        [self.x[s], self.y[s], self.z[s]]
    }

    /// Bytes of the per-point arrays (the `start` array is counted with the cells).
    pub fn point_bytes(&self) -> usize {
        vec_bytes(&self.order) + vec_bytes(&self.x) + vec_bytes(&self.y) + vec_bytes(&self.z) + vec_bytes(&self.image)
    }
}

/// The shift of the input positions for a pair found with leaf-level shift `s` between the
/// wrapped points in slots a and b of `image`: x = x' + image . rows, so S = s - image_b + image_a.
#[inline(always)]
pub(crate) fn input_shift(image: &[[i32; 3]], a: usize, b: usize, s: [i32; 3]) -> [i32; 3] {
    if image.is_empty() {
        return s;
    }
    let (ia, ib) = (image[a], image[b]);
    [s[0] - ib[0] + ia[0], s[1] - ib[1] + ia[1], s[2] - ib[2] + ia[2]]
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

/// A set of leaves (octree leaves or grid cells) whose points are sorted by leaf, and that can
/// list each leaf's half-stencil neighbours.
pub(crate) trait LeafSet: Sync {
    fn sorted(&self) -> &SortedPoints;
    /// Number of leaves (cells), empty ones included for the dense grid.
    fn leaves(&self) -> usize {
        self.sorted().start.len() - 1
    }
    /// Calls `f` with each half-stencil neighbour of leaf `leaf` as (leaf, leaf-level shift).
    fn for_each_half_neighbor(
        &self,
        binning: &Binning,
        leaf: usize,
        f: impl FnMut(u32, [i32; 3]) -> ControlFlow<()>,
    ) -> ControlFlow<()>;
}

/// The points of a leaf and of its half-stencil neighbours gathered in one contiguous run:
/// every point of the leaf is then tested against one long run (a vectorised loop) instead of
/// a dozen short ones. Unshifted candidates come first; only those from periodic images
/// (`shifted..`) carry a shift vector, so most candidates cost 28 bytes to gather, not 64, and
/// their test skips the shift.
#[derive(Debug, Default)]
pub(crate) struct Candidates {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    slot: Vec<u32>,
    /// Number of unshifted candidates, which come first.
    shifted: usize,
    /// For candidates `shifted..` (indexed from `shifted`): the shift vector, added after the
    /// difference, (x_j - x_i) + v, and the leaf-level shift.
    vx: Vec<f64>,
    vy: Vec<f64>,
    vz: Vec<f64>,
    shift: Vec<[i32; 3]>,
    /// The half-stencil neighbours of the current leaf, gathered in more than one pass.
    neighbors: Vec<(u32, [i32; 3])>,
    /// Distance tests and leaf visits (a leaf and each of its neighbours) since the last
    /// `reset_counts`.
    pub tests: u64,
    pub visits: u64,
}

impl Candidates {
    pub fn reset_counts(&mut self) {
        self.tests = 0;
        self.visits = 0;
    }

    fn clear(&mut self) {
        for v in [&mut self.x, &mut self.y, &mut self.z, &mut self.vx, &mut self.vy, &mut self.vz] {
            v.clear();
        }
        self.slot.clear();
        self.shift.clear();
        self.shifted = 0;
    }

    fn len(&self) -> usize {
        self.x.len()
    }

    /// Appends the sorted points `run` seen through leaf-level `shift` (vector `v`). Unshifted
    /// runs must all come before shifted ones.
    #[inline]
    fn extend(&mut self, sorted: &SortedPoints, run: Range<usize>, shift: [i32; 3], v: [f64; 3]) {
        let n = run.len();
        if n <= 4 {
            // Sparse leaves hold a point or two: pushes beat three calls to memcpy.
            for s in run.clone() {
                self.x.push(sorted.x[s]);
                self.y.push(sorted.y[s]);
                self.z.push(sorted.z[s]);
            }
        } else {
            self.x.extend_from_slice(&sorted.x[run.clone()]);
            self.y.extend_from_slice(&sorted.y[run.clone()]);
            self.z.extend_from_slice(&sorted.z[run.clone()]);
        }
        self.slot.extend(run.map(|s| s as u32));
        if shift == [0; 3] {
            debug_assert!(self.shift.is_empty(), "unshifted candidates first");
            self.shifted = self.x.len();
        } else {
            self.vx.extend(std::iter::repeat_n(v[0], n));
            self.vy.extend(std::iter::repeat_n(v[1], n));
            self.vz.extend(std::iter::repeat_n(v[2], n));
            self.shift.extend(std::iter::repeat_n(shift, n));
        }
    }

    pub fn bytes(&self) -> usize {
        [&self.x, &self.y, &self.z, &self.vx, &self.vy, &self.vz].iter().map(|v| vec_bytes(v)).sum::<usize>()
            + vec_bytes(&self.slot)
            + vec_bytes(&self.shift)
            + vec_bytes(&self.neighbors)
    }
}

/// Tests the leaves in `leaves` against themselves and their half-stencil neighbours. With
/// ghosts, a ghost point is tested against owned candidates only (ghost-ghost pairs are never
/// wanted): see `search_leaves_with_ghosts`.
///
/// On x86-64 CPUs with AVX2 the same code is compiled a second time with 256-bit vectors and
/// picked at run time. Rust never fuses or reorders floating-point operations, so both give
/// the same bits.
pub(crate) fn search_leaves<L: LeafSet + ?Sized, S: PairSink>(
    binning: &Binning,
    set: &L,
    leaves: Range<usize>,
    candidates: &mut Candidates,
    sink: &mut S,
) -> ControlFlow<()> {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2.
        return unsafe { search_leaves_avx2(binning, set, leaves, candidates, sink) };
    }
    search_leaves_any_cpu(binning, set, leaves, candidates, sink)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn search_leaves_avx2<L: LeafSet + ?Sized, S: PairSink>(
    binning: &Binning,
    set: &L,
    leaves: Range<usize>,
    candidates: &mut Candidates,
    sink: &mut S,
) -> ControlFlow<()> {
    search_leaves_any_cpu(binning, set, leaves, candidates, sink)
}

#[inline(always)]
fn search_leaves_any_cpu<L: LeafSet + ?Sized, S: PairSink>(
    binning: &Binning,
    set: &L,
    leaves: Range<usize>,
    candidates: &mut Candidates,
    sink: &mut S,
) -> ControlFlow<()> {
    if binning.owned != u32::MAX {
        return search_leaves_with_ghosts(binning, set, leaves, candidates, sink);
    }
    let sorted = set.sorted();
    let frame = binning.frame();
    let limit = binning.squared_limit();
    let mut scratch = Scratch { d2: [0.0; BLOCK] };
    let mut neighbors = std::mem::take(&mut candidates.neighbors);
    for a in leaves {
        let ra = sorted.range(a);
        if ra.is_empty() {
            continue;
        }
        half_neighbors(set, binning, a, &mut neighbors);
        // The leaf's own points first, then its neighbours' unshifted, then through periodic
        // faces (a leaf may be its own periodic image: then i = j is a pair too).
        candidates.clear();
        candidates.extend(sorted, ra.clone(), [0; 3], [0.0; 3]);
        for &(b, shift) in neighbors.iter().filter(|(_, s)| *s == [0; 3]) {
            candidates.extend(sorted, sorted.range(b as usize), shift, [0.0; 3]);
        }
        for &(b, shift) in neighbors.iter().filter(|(_, s)| *s != [0; 3]) {
            candidates.extend(sorted, sorted.range(b as usize), shift, frame.shift_vector(shift));
        }
        let (own, total) = (ra.len() as u64, candidates.len() as u64);
        candidates.visits += 1 + neighbors.len() as u64;
        candidates.tests += own * total - own * (own + 1) / 2;
        for si in ra.clone() {
            // Within the leaf only the later points: i < j.
            let first = si - ra.start + 1;
            point_against_candidates(sorted, si, candidates, first..candidates.len(), limit, &mut scratch, sink)?;
        }
    }
    candidates.neighbors = neighbors;
    ControlFlow::Continue(())
}

/// Leaf `a`'s half-stencil neighbours as (leaf, leaf-level shift), into `out`: both leaf
/// loops gather candidates from them in more than one pass.
#[inline(always)]
fn half_neighbors<L: LeafSet + ?Sized>(set: &L, binning: &Binning, a: usize, out: &mut Vec<(u32, [i32; 3])>) {
    out.clear();
    let _ = set.for_each_half_neighbor(binning, a, |b, shift| {
        out.push((b, shift));
        ControlFlow::Continue(())
    });
}

/// The leaf loop with ghosts. Points keep their input order within a leaf (the counting sort
/// is stable), so each leaf holds its owned points first and its ghosts after. The candidates
/// are gathered as [the leaf's own points][the neighbours' owned points][the neighbours'
/// ghosts]: an owned point is tested against all later candidates, a ghost only against the
/// neighbours' owned points (the leaf's owned points met it already, as the earlier side).
#[inline(always)]
fn search_leaves_with_ghosts<L: LeafSet + ?Sized, S: PairSink>(
    binning: &Binning,
    set: &L,
    leaves: Range<usize>,
    candidates: &mut Candidates,
    sink: &mut S,
) -> ControlFlow<()> {
    let sorted = set.sorted();
    let limit = binning.squared_limit();
    let owned_end = |r: Range<usize>| r.start + sorted.order[r].partition_point(|&i| i < binning.owned);
    let mut scratch = Scratch { d2: [0.0; BLOCK] };
    let mut neighbors = std::mem::take(&mut candidates.neighbors);
    for a in leaves {
        let ra = sorted.range(a);
        if ra.is_empty() {
            continue;
        }
        half_neighbors(set, binning, a, &mut neighbors);
        let a_owned = owned_end(ra.clone());
        // Ghosts come with an open box: no neighbour is shifted.
        candidates.clear();
        candidates.extend(sorted, ra.clone(), [0; 3], [0.0; 3]);
        for &(b, shift) in &neighbors {
            let rb = sorted.range(b as usize);
            candidates.extend(sorted, rb.start..owned_end(rb), shift, [0.0; 3]);
        }
        let owned_candidates = candidates.len();
        if a_owned > ra.start {
            // Only the leaf's owned points meet the neighbours' ghosts.
            for &(b, shift) in &neighbors {
                let rb = sorted.range(b as usize);
                candidates.extend(sorted, owned_end(rb.clone())..rb.end, shift, [0.0; 3]);
            }
        }
        let total = candidates.len();
        candidates.visits += 1 + neighbors.len() as u64;
        for si in ra.clone() {
            let first = si - ra.start + 1;
            let run = if si < a_owned { first..total } else { ra.len()..owned_candidates };
            candidates.tests += run.len() as u64;
            point_against_candidates(sorted, si, candidates, run, limit, &mut scratch, sink)?;
        }
    }
    candidates.neighbors = neighbors;
    ControlFlow::Continue(())
}

/// Candidates tested per block: squared distances first (a loop the compiler vectorises),
/// then a bit mask of the accepted ones, whose set bits are handed to the sink: no branch
/// per candidate (most of them fail, too unpredictably for a branch predictor).
pub(crate) const BLOCK: usize = 64;

/// Per-block buffer, reused across calls (zeroing it per point would cost more than the
/// distance tests).
struct Scratch {
    d2: [f64; BLOCK],
}

/// Sorted point `si` against the gathered candidates in `run`: the unshifted ones, then those
/// seen through periodic faces.
#[inline(always)]
fn point_against_candidates<S: PairSink>(
    sorted: &SortedPoints,
    si: usize,
    c: &Candidates,
    run: Range<usize>,
    limit: f64,
    scratch: &mut Scratch,
    sink: &mut S,
) -> ControlFlow<()> {
    let split = c.shifted.clamp(run.start, run.end);
    point_against_run::<false, S>(sorted, si, c, run.start..split, limit, scratch, sink)?;
    point_against_run::<true, S>(sorted, si, c, split..run.end, limit, scratch, sink)
}

/// Point `si` against candidates `run`, all unshifted or all shifted (`SHIFTED`), in blocks.
#[inline(always)]
fn point_against_run<const SHIFTED: bool, S: PairSink>(
    sorted: &SortedPoints,
    si: usize,
    c: &Candidates,
    run: Range<usize>,
    limit: f64,
    scratch: &mut Scratch,
    sink: &mut S,
) -> ControlFlow<()> {
    let xi = sorted.point(si);
    let Scratch { d2 } = scratch;
    // The shift columns are indexed from `c.shifted`.
    let v = |m: usize| {
        if SHIFTED {
            let k = m - c.shifted;
            [c.vx[k], c.vy[k], c.vz[k]]
        } else {
            [0.0; 3]
        }
    };
    let vector = |m: usize| {
        let xj = [c.x[m], c.y[m], c.z[m]];
        if SHIFTED {
            pair_vector(xi, xj, v(m))
        } else {
            [xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]]
        }
    };
    let mut start = run.start;
    while start < run.end {
        let end = (start + BLOCK).min(run.end);
        for (k, d) in d2[..end - start].iter_mut().enumerate() {
            *d = norm2(vector(start + k));
        }
        let mut hits = hit_mask(&d2[..end - start], limit);
        while hits != 0 {
            let k = hits.trailing_zeros() as usize;
            hits &= hits - 1;
            let m = start + k;
            let sj = c.slot[m] as usize;
            let (i, j) = (sorted.order[si], sorted.order[sj]);
            let shift = if SHIFTED { c.shift[m - c.shifted] } else { [0; 3] };
            sink.pair(i, j, input_shift(&sorted.image, si, sj, shift), vector(m), d2[k])?;
        }
        start = end;
    }
    ControlFlow::Continue(())
}

/// Bit k set when `d2[k]` is within the limit (at most `BLOCK` entries).
#[inline(always)]
pub(crate) fn hit_mask(d2: &[f64], limit: f64) -> u64 {
    let mut mask = 0u64;
    for (k, &d) in d2.iter().enumerate() {
        mask |= ((d <= limit) as u64) << k;
    }
    mask
}
