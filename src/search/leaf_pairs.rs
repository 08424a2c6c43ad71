//! The leaf-against-leaf distance tests shared by the octree and the grid: points stored
//! contiguously per leaf (structure of arrays), each leaf tested against itself and against
//! its half-stencil neighbours, every pair handed to a `PairSink`. A leaf's candidates are
//! gathered into one run, tested where they lie (sparse leaves), or, in leaves several cutoffs
//! wide, tested only where a point's own test of the neighbours' boxes lets them through
//! (`leaf_against_boxes`): the same list every way.

use crate::cells::levels::CoarseCells;
use crate::cells::sorted_points::{LeafSet, SortedPoints, PADDING};
use crate::geometry::binning::Binning;
use crate::geometry::simulation_box::Basis;
use crate::memory::vec_bytes;
use crate::search::lanes::{block_mask, Limit, Shift, Simd, LANES};
use crate::search::near_boxes::{NeighborBoxes, MAX_BOXES};
use crate::search::{input_shift, norm2, pair_vector, HitRows, PairSink, SpareRows, BLOCK};
use std::ops::{ControlFlow, Range};

/// The points of a leaf and of its half-stencil neighbours gathered in one contiguous run:
/// every point of the leaf is then tested against one long run (a vectorised loop) instead of
/// a dozen short ones. Unshifted candidates come first; only those from periodic images
/// (`shifted..`) carry a shift vector, so most candidates cost 28 bytes to gather, not 64, and
/// their test skips the shift.
#[derive(Debug, Default)]
pub(crate) struct Neighborhood {
    /// The columns, sized ahead for each batch (`begin`): `len` entries are gathered, and
    /// writes go to slots already there rather than through pushes that check the capacity
    /// (in a sparse gas a leaf gathers a dozen runs of one or two points).
    len: usize,
    /// Whether this batch gathers the reach radii.
    reach: bool,
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    /// Each candidate's sorted slot, with `BLOCK` entries past the last candidate: a block's
    /// hits read them from one array of `BLOCK`, without a bound check each.
    slot: Vec<u32>,
    /// The candidates' reach radii, when the points have them (leaves at several levels).
    rho: Vec<f64>,
    /// Number of unshifted neighborhood, which come first.
    shifted: usize,
    /// For candidates `shifted..` (indexed from `shifted`): the shift vector, added after the
    /// difference, (x_j - x_i) + v, and the leaf-level shift.
    vx: Vec<f64>,
    vy: Vec<f64>,
    vz: Vec<f64>,
    shift: Vec<[i32; 3]>,
    /// The half-stencil neighbours of the current leaf, gathered in more than one pass.
    neighbors: Vec<(u32, [i32; 3])>,
    /// The leaf set's scratch from leaf to leaf (the coarser cells of leaves at several levels).
    cache: CoarseCells,
    /// The pairs of one block of candidates, handed to the sink at once (taken out of the
    /// neighbourhood during a search; made at the first).
    rows: Option<Box<HitRows>>,
    /// Distance tests and leaf visits (a leaf and each of its neighbours) since the last
    /// `reset_counts`.
    pub tests: u64,
    pub visits: u64,
    /// Leaves tested without gathering (`direct_leaf`), and leaves whose points were tested
    /// against their neighbours' boxes first (`leaf_against_boxes`), since the last
    /// `reset_counts`.
    pub direct_leaves: u64,
    pub box_leaves: u64,
    /// The neighbours' boxes of the current leaf, for `leaf_against_boxes`.
    boxes: NeighborBoxes,
    /// One way of testing for every leaf that can take it, instead of the cheapest: the tests
    /// compare the ways.
    pub forced: Option<LeafTests>,
}

/// The ways a leaf's points are tested against their candidates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(not(test), allow(dead_code))] // forced by the tests only
pub(crate) enum LeafTests {
    /// The candidates gathered into one run (every leaf can take it).
    Gathered,
    /// Straight from the sorted columns, leaf by leaf (`direct_leaf`: sparse leaves).
    InPlace,
    /// Each point against the neighbours' boxes first (`leaf_against_boxes`: wide leaves).
    Boxes,
}

/// Copies `from` into `to` without a call to memcpy, which costs more than the copy for the
/// runs of a sparse leaf.
#[inline(always)]
fn copy<T: Copy>(to: &mut [T], from: &[T]) {
    for (t, f) in to.iter_mut().zip(from) {
        *t = *f;
    }
}

/// Copies `from[run]` to `to[at..]` in whole registers of `LANES` entries where both columns
/// hold them: the entries written past the run are overwritten by the next run or by the
/// padding (`Neighborhood::pad`), and a run of a few points costs one or two moves per column
/// instead of a loop with its tails.
#[inline(always)]
fn copy_lanes<T: Copy>(to: &mut [T], at: usize, from: &[T], run: Range<usize>) {
    let whole = run.len().div_ceil(LANES) * LANES;
    if run.start + whole > from.len() || at + whole > to.len() {
        copy(&mut to[at..at + run.len()], &from[run]);
        return;
    }
    for k in (0..whole).step_by(LANES) {
        let f = <&[T; LANES]>::try_from(&from[run.start + k..run.start + k + LANES]).expect("LANES entries");
        let t = <&mut [T; LANES]>::try_from(&mut to[at + k..at + k + LANES]).expect("LANES entries");
        *t = *f;
    }
}

impl Neighborhood {
    pub fn reset_counts(&mut self) {
        self.tests = 0;
        self.visits = 0;
        self.direct_leaves = 0;
        self.box_leaves = 0;
    }

    /// Empties the columns and sizes them for `count` candidates and the padding.
    fn begin(&mut self, count: usize, reach: bool) {
        let size = count + LANES;
        if self.x.len() < size {
            for v in [&mut self.x, &mut self.y, &mut self.z, &mut self.vx, &mut self.vy, &mut self.vz] {
                v.resize(size, 0.0);
            }
            self.shift.resize(size, [0; 3]);
        }
        if self.slot.len() < count + BLOCK {
            self.slot.resize(count + BLOCK, 0);
        }
        if reach && self.rho.len() < size {
            self.rho.resize(size, 0.0);
        }
        self.len = 0;
        self.shifted = 0;
        self.reach = reach;
    }

    fn len(&self) -> usize {
        self.len
    }

    /// Appends the sorted points `run` seen through leaf-level `shift` (vector `v`). Unshifted
    /// runs must all come before shifted ones. Inlined into the leaf loop: called once per
    /// neighbour, its call cost as much as a sparse leaf's copy.
    #[inline(always)]
    fn extend(&mut self, sorted: &SortedPoints, run: Range<usize>, shift: [i32; 3], v: [f64; 3]) {
        let n = run.len();
        if n == 0 {
            return;
        }
        let to = self.len..self.len + n;
        copy_lanes(&mut self.x, to.start, &sorted.x, run.clone());
        copy_lanes(&mut self.y, to.start, &sorted.y, run.clone());
        copy_lanes(&mut self.z, to.start, &sorted.z, run.clone());
        if self.reach {
            copy_lanes(&mut self.rho, to.start, &sorted.rho, run.clone());
        }
        for (slot, s) in self.slot[to.clone()].iter_mut().zip(run) {
            *slot = s as u32;
        }
        self.len += n;
        if shift == [0; 3] {
            debug_assert!(self.shifted == to.start, "unshifted candidates first");
            self.shifted = self.len;
        } else {
            let at = to.start - self.shifted..to.end - self.shifted;
            self.vx[at.clone()].fill(v[0]);
            self.vy[at.clone()].fill(v[1]);
            self.vz[at.clone()].fill(v[2]);
            self.shift[at].fill(shift);
        }
    }

    /// `LANES` entries after the last candidate, never within the cutoff (NaN), so that every
    /// run is tested in whole lanes.
    fn pad(&mut self) {
        let (end, shifted_end) = (self.len + LANES, self.len - self.shifted + LANES);
        for v in [&mut self.x, &mut self.y, &mut self.z] {
            v[self.len..end].fill(f64::NAN);
        }
        for v in [&mut self.vx, &mut self.vy, &mut self.vz] {
            v[self.len - self.shifted..shifted_end].fill(0.0);
        }
        if self.reach {
            self.rho[self.len..end].fill(0.0);
        }
    }

    pub fn bytes(&self) -> usize {
        [&self.x, &self.y, &self.z, &self.vx, &self.vy, &self.vz].iter().map(|v| vec_bytes(v)).sum::<usize>()
            + vec_bytes(&self.slot)
            + vec_bytes(&self.rho)
            + vec_bytes(&self.shift)
            + vec_bytes(&self.neighbors)
            + self.rows.as_ref().map_or(0, |_| std::mem::size_of::<HitRows>())
    }
}

/// Most points gathered at once from a leaf's neighbours: bounds the scratch at a few MB
/// whatever the cutoff (a cutoff 20 times a box of 1000 points gathers 34 million images).
const NEIGHBORHOOD_POINTS: usize = 1 << 16;

/// Tests the leaves in `leaves` against themselves and their half-stencil neighbours, handing
/// every pair found to `sink`. Points with an index at or above `owned` are ghosts
/// ([`owned_points`](crate::search::owned_points)): a ghost is tested against owned candidates
/// only, since ghost-ghost pairs are never wanted. Without ghosts `owned` is above every index
/// and the ghost ranges are empty.
///
/// Points keep their input order within a leaf (the counting sort is stable), so each leaf
/// holds its owned points first and its ghosts after. The candidates are gathered as [the
/// leaf's own points][the neighbours' owned points, unshifted, then through periodic faces][the
/// neighbours' ghosts]: an owned point is tested against every later candidate, a ghost only
/// against the neighbours' owned points (the leaf's owned points met it already, as the
/// earlier side). A leaf may be its own periodic image: then i = j is a pair too. Where the
/// neighbours hold more than `NEIGHBORHOOD_POINTS` points they are gathered in batches.
///
/// Compiled once per instruction set (AVX-512, AVX2, portable) and picked at run time by
/// [`Simd::detect`]; the distance tests take the matching path of [`block_mask`]. Rust never
/// fuses or reorders floating-point operations, so every path gives the same bits.
pub(crate) fn search_leaves<L: LeafSet, S: PairSink>(
    binning: &Binning,
    set: &L,
    owned: u32,
    leaves: Range<usize>,
    neighborhood: &mut Neighborhood,
    sink: &mut S,
) -> ControlFlow<()> {
    // Four builds: with or without reach radii, and with or without the pair's vector and
    // squared distance, which a list of indices and shifts never reads (computing them took a
    // fifth of a dense search's time).
    match (set.sorted().rho.is_empty(), sink.wants_geometry()) {
        (true, true) => search_leaves_on::<false, true, L, S>(binning, set, owned, leaves, neighborhood, sink),
        (true, false) => search_leaves_on::<false, false, L, S>(binning, set, owned, leaves, neighborhood, sink),
        (false, true) => search_leaves_on::<true, true, L, S>(binning, set, owned, leaves, neighborhood, sink),
        (false, false) => search_leaves_on::<true, false, L, S>(binning, set, owned, leaves, neighborhood, sink),
    }
}

/// `search_leaves` with one limit for every candidate, or (`REACH`) the reach radii of the
/// points, handing the sink each pair's vector and squared distance (`GEOMETRY`) or zeros, on
/// the best path of the CPU.
#[allow(unsafe_code)]
#[inline(always)]
fn search_leaves_on<const REACH: bool, const GEOMETRY: bool, L: LeafSet, S: PairSink>(
    binning: &Binning,
    set: &L,
    owned: u32,
    leaves: Range<usize>,
    neighborhood: &mut Neighborhood,
    sink: &mut S,
) -> ControlFlow<()> {
    #[cfg(target_arch = "x86_64")]
    match Simd::detect() {
        // SAFETY: `detect` returns a path only where the CPU has its features.
        Simd::Avx512 => {
            return unsafe {
                x86::search_leaves_avx512::<REACH, GEOMETRY, L, S>(binning, set, owned, leaves, neighborhood, sink)
            }
        }
        Simd::Avx2 => {
            return unsafe {
                x86::search_leaves_avx2::<REACH, GEOMETRY, L, S>(binning, set, owned, leaves, neighborhood, sink)
            }
        }
        Simd::Portable => {}
    }
    search_leaves_with::<REACH, GEOMETRY, L, S>(Simd::Portable, binning, set, owned, leaves, neighborhood, sink)
}

/// `search_leaves` compiled with the features of each path: its vector width, and the bit
/// instructions every CPU with it has (`Simd::detect` checks them all), which count and find
/// the set bits of the masks in one instruction each (3% of a dense liquid's search).
#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::*;

    #[target_feature(enable = "avx512f,avx2,bmi1,bmi2,lzcnt,popcnt")]
    pub fn search_leaves_avx512<const REACH: bool, const GEOMETRY: bool, L: LeafSet, S: PairSink>(
        binning: &Binning,
        set: &L,
        owned: u32,
        leaves: Range<usize>,
        neighborhood: &mut Neighborhood,
        sink: &mut S,
    ) -> ControlFlow<()> {
        search_leaves_with::<REACH, GEOMETRY, L, S>(Simd::Avx512, binning, set, owned, leaves, neighborhood, sink)
    }

    #[target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt")]
    pub fn search_leaves_avx2<const REACH: bool, const GEOMETRY: bool, L: LeafSet, S: PairSink>(
        binning: &Binning,
        set: &L,
        owned: u32,
        leaves: Range<usize>,
        neighborhood: &mut Neighborhood,
        sink: &mut S,
    ) -> ControlFlow<()> {
        search_leaves_with::<REACH, GEOMETRY, L, S>(Simd::Avx2, binning, set, owned, leaves, neighborhood, sink)
    }
}

/// The leaf loop on path `simd` (inlined into each compiled path).
#[inline(always)]
fn search_leaves_with<const REACH: bool, const GEOMETRY: bool, L: LeafSet, S: PairSink>(
    simd: Simd,
    binning: &Binning,
    set: &L,
    owned: u32,
    leaves: Range<usize>,
    neighborhood: &mut Neighborhood,
    sink: &mut S,
) -> ControlFlow<()> {
    let sorted = set.sorted();
    let basis = binning.basis();
    let limit = binning.squared_limit();
    let cutoff = limit.sqrt();
    let ghosts = owned != u32::MAX;
    // Leaves at least `BOX_WIDTHS` cutoffs wide test their points against the neighbours'
    // boxes first: a point's sphere then meets few of them.
    let boxes_first =
        !REACH && !sorted.bounds.is_empty() && binning.leaf_width.iter().all(|&w| w >= BOX_WIDTHS * cutoff);
    // The end of a leaf's owned points (a binary search, only when there are ghosts).
    let owned_end = |r: Range<usize>| {
        if ghosts {
            r.start + sorted.order[r].partition_point(|&i| i < owned)
        } else {
            r.end
        }
    };
    let mut neighbors = std::mem::take(&mut neighborhood.neighbors);
    let mut cache = std::mem::take(&mut neighborhood.cache);
    cache.clear();
    let mut rows = neighborhood.rows.take().unwrap_or_default();
    for a in leaves {
        let ra = sorted.range(a);
        if ra.is_empty() {
            continue;
        }
        set.half_neighbors(binning, a, &mut cache, &mut neighbors);
        let against_boxes = boxes_first && neighbors.len() <= MAX_BOXES;
        if !sorted.bounds.is_empty() && !against_boxes {
            cull_neighbors::<REACH>(sorted, basis, a, cutoff, &mut neighbors);
        }
        let a_owned = owned_end(ra.clone());
        neighborhood.visits += 1 + neighbors.len() as u64;
        if against_boxes && neighborhood.forced.is_none_or(|f| f == LeafTests::Boxes) {
            neighborhood.box_leaves += 1;
            neighborhood.boxes.fill(sorted, basis, &neighbors, cutoff, &owned_end);
            let a = (ra.clone(), a_owned, ghosts);
            let tests = &mut neighborhood.tests;
            let boxes = &neighborhood.boxes;
            leaf_against_boxes::<GEOMETRY, S>(simd, sorted, boxes, a, limit, tests, &mut rows, sink)?;
            continue;
        }
        // The neighbours in batches of at most `NEIGHBORHOOD_POINTS` points (one batch but
        // where a cutoff many times the box puts a leaf's images by the thousand around it).
        let mut next = 0;
        loop {
            let first_batch = next == 0;
            let mut end = next;
            let mut count = if first_batch { ra.len() } else { 0 };
            while end < neighbors.len() {
                let more = sorted.range(neighbors[end].0 as usize).len();
                if end > next && count + more > NEIGHBORHOOD_POINTS {
                    break;
                }
                count += more;
                end += 1;
            }
            let batch = &neighbors[next..end];
            let sparse = count <= BLOCK && ra.len() * count <= DIRECT_TESTS;
            let in_place = neighborhood.forced.is_none_or(|f| f == LeafTests::InPlace);
            if first_batch && end == neighbors.len() && sparse && in_place {
                // A sparse leaf: its few candidates cost more to gather than to test where
                // they lie.
                neighborhood.direct_leaves += 1;
                let a = (ra.clone(), a_owned, ghosts);
                let tests = &mut neighborhood.tests;
                direct_leaf::<REACH, GEOMETRY, S>(sorted, basis, a, batch, &owned_end, limit, tests, &mut rows, sink)?;
                break;
            }
            neighborhood.begin(count, REACH);
            if first_batch {
                neighborhood.extend(sorted, ra.clone(), [0; 3], [0.0; 3]);
            }
            let own = neighborhood.len();
            for &(b, shift) in batch.iter().filter(|(_, s)| *s == [0; 3]) {
                let rb = sorted.range(b as usize);
                neighborhood.extend(sorted, rb.start..owned_end(rb), shift, [0.0; 3]);
            }
            for &(b, shift) in batch.iter().filter(|(_, s)| *s != [0; 3]) {
                let rb = sorted.range(b as usize);
                neighborhood.extend(sorted, rb.start..owned_end(rb), shift, basis.shift_vector(shift));
            }
            let owned_candidates = neighborhood.len();
            if ghosts && a_owned > ra.start {
                // Only the leaf's owned points meet the neighbours' ghosts. Ghosts come with
                // an open box: no neighbour is shifted.
                for &(b, shift) in batch {
                    let rb = sorted.range(b as usize);
                    neighborhood.extend(sorted, owned_end(rb.clone())..rb.end, shift, [0.0; 3]);
                }
            }
            let total = neighborhood.len();
            neighborhood.pad();
            for si in ra.clone() {
                // Within the leaf only the later points: i < j.
                let from = if first_batch { si - ra.start + 1 } else { 0 };
                let run = if si < a_owned { from..total } else { own..owned_candidates };
                neighborhood.tests += run.len() as u64;
                point_against_candidates::<REACH, GEOMETRY, S>(
                    sorted,
                    si,
                    neighborhood,
                    run,
                    (limit, simd),
                    &mut rows,
                    sink,
                )?;
            }
            next = end;
            if next >= neighbors.len() {
                break;
            }
        }
    }
    neighborhood.neighbors = neighbors;
    neighborhood.cache = cache;
    neighborhood.rows = Some(rows);
    ControlFlow::Continue(())
}

/// Leaves this many cutoffs wide, or wider, test each point against their neighbours' boxes
/// first (`leaf_against_boxes`). At one cutoff the sphere of a point meets most of the 13 boxes,
/// and the box tests only add to the work.
pub(crate) const BOX_WIDTHS: f64 = 2.0;

/// The leaf `a` = (its sorted points, the end of its owned ones) against its neighbours, given
/// with their `boxes`: each point is tested against the boxes first ([`NeighborBoxes::near`]),
/// then against the points of the near ones only, straight from the sorted columns. The
/// pairs come in the order of the gathered candidates ([`search_leaves`]), each tested with
/// the operations of [`block_mask`]: the same list, bit for bit. Counts its distance tests
/// into `tests`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn leaf_against_boxes<const GEOMETRY: bool, S: PairSink>(
    simd: Simd,
    sorted: &SortedPoints,
    boxes: &NeighborBoxes,
    (ra, a_owned, ghosts): (Range<usize>, usize, bool),
    limit: f64,
    tests: &mut u64,
    rows: &mut HitRows,
    sink: &mut S,
) -> ControlFlow<()> {
    // No closures here: a closure does not take the target features of the function it is
    // in, and the lanes' intrinsics in it were called out of line, each one.
    for si in ra.clone() {
        let owned = si < a_owned;
        // As in `direct_leaf`: an owned point meets the leaf's later points, the near
        // neighbours' owned points and then their ghosts; a ghost only their owned points.
        if owned {
            // The later points of the leaf: none for its last point, and one group of lanes
            // for most others (their count falls point by point, so the branch predicts).
            let own = si + 1..ra.end;
            *tests += own.len() as u64;
            let none = ([0; 3], [0.0; 3]);
            match own.len() {
                0 => {}
                1..=LANES => {
                    point_against_lanes::<LANES, false, GEOMETRY, S>(simd, sorted, si, own, none, limit, rows, sink)?
                }
                _ => point_against_slots::<false, GEOMETRY, S>(simd, sorted, si, own, none, limit, rows, sink)?,
            }
        }
        let near = boxes.near(simd, sorted.point(si));
        let parts: &[bool] = if ghosts && owned { &[true, false] } else { &[true] };
        for &part in parts {
            let (unshifted, shifted) = (near & boxes.unshifted, near & !boxes.unshifted);
            point_against_boxes::<false, GEOMETRY, S>(
                simd, sorted, si, boxes, unshifted, part, limit, tests, rows, sink,
            )?;
            point_against_boxes::<true, GEOMETRY, S>(simd, sorted, si, boxes, shifted, part, limit, tests, rows, sink)?;
        }
    }
    ControlFlow::Continue(())
}

/// Sorted point `si` against the points of the neighbours `bits` of `boxes`, their owned
/// points or (not `owned`) their ghosts, all unshifted or all `SHIFTED`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn point_against_boxes<const SHIFTED: bool, const GEOMETRY: bool, S: PairSink>(
    simd: Simd,
    sorted: &SortedPoints,
    si: usize,
    boxes: &NeighborBoxes,
    mut bits: u32,
    owned: bool,
    limit: f64,
    tests: &mut u64,
    rows: &mut HitRows,
    sink: &mut S,
) -> ControlFlow<()> {
    while bits != 0 {
        let k = bits.trailing_zeros() as usize;
        bits &= bits - 1;
        let (run, shift, v) = boxes.run(k, owned);
        *tests += run.len() as u64;
        point_against_slots::<SHIFTED, GEOMETRY, S>(simd, sorted, si, run, (shift, v), limit, rows, sink)?;
    }
    ControlFlow::Continue(())
}

/// Sorted point `si` against the sorted slots `run`, all seen through leaf-level `shift`
/// (vector `v`) where `SHIFTED`, straight from the sorted columns. A run of at most `PADDING`
/// points (most, in a gas) takes that many lanes whatever its length, and no branch on it;
/// longer ones go in blocks of `LANES` at a time.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn point_against_slots<const SHIFTED: bool, const GEOMETRY: bool, S: PairSink>(
    simd: Simd,
    sorted: &SortedPoints,
    si: usize,
    run: Range<usize>,
    (shift, v): ([i32; 3], [f64; 3]),
    limit: f64,
    rows: &mut HitRows,
    sink: &mut S,
) -> ControlFlow<()> {
    let xi = sorted.point(si);
    let through = if SHIFTED { Shift::Same(v) } else { Shift::None };
    if run.len() <= PADDING {
        return point_against_lanes::<PADDING, SHIFTED, GEOMETRY, S>(
            simd,
            sorted,
            si,
            run,
            (shift, v),
            limit,
            rows,
            sink,
        );
    }
    let mut start = run.start;
    while start < run.end {
        let len = (run.end - start).min(BLOCK);
        let end = start + len.div_ceil(LANES) * LANES;
        let columns = [&sorted.x[start..end], &sorted.y[start..end], &sorted.z[start..end]];
        let hits = block_mask(simd, xi, columns, through, Limit::All(limit)) & (u64::MAX >> (BLOCK - len));
        if hits != 0 {
            let vector = |k: usize| slot_vector::<SHIFTED>(sorted, xi, start + k, v);
            hand_hits::<GEOMETRY, S>(sorted, si, hits, Candidates::Slots(start, shift), rows, sink, vector)?;
        }
        start += len;
    }
    ControlFlow::Continue(())
}

/// [`point_against_slots`] for a run of at most `N` points (`N` a whole number of lane groups,
/// at most `PADDING`): `N` lanes whatever its length, and no branch on it.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn point_against_lanes<const N: usize, const SHIFTED: bool, const GEOMETRY: bool, S: PairSink>(
    simd: Simd,
    sorted: &SortedPoints,
    si: usize,
    run: Range<usize>,
    (shift, v): ([i32; 3], [f64; 3]),
    limit: f64,
    rows: &mut HitRows,
    sink: &mut S,
) -> ControlFlow<()> {
    debug_assert!(run.len() <= N && N <= PADDING);
    let xi = sorted.point(si);
    let through = if SHIFTED { Shift::Same(v) } else { Shift::None };
    let (start, end) = (run.start, run.start + N);
    let columns = [&sorted.x[start..end], &sorted.y[start..end], &sorted.z[start..end]];
    let hits = block_mask(simd, xi, columns, through, Limit::All(limit)) & !(u64::MAX << run.len());
    if hits != 0 {
        let vector = |k: usize| slot_vector::<SHIFTED>(sorted, xi, start + k, v);
        hand_hits::<GEOMETRY, S>(sorted, si, hits, Candidates::Slots(start, shift), rows, sink, vector)?;
    }
    ControlFlow::Continue(())
}

/// The pair vector from `xi` to sorted slot `m`, through `v` where `SHIFTED`: the lanes'
/// operations, so the same bits.
#[inline(always)]
fn slot_vector<const SHIFTED: bool>(sorted: &SortedPoints, xi: [f64; 3], m: usize, v: [f64; 3]) -> [f64; 3] {
    let xj = sorted.point(m);
    if SHIFTED {
        pair_vector(xi, xj, v)
    } else {
        [xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]]
    }
}

/// Where a block's candidates lie: gathered in the neighbourhood from `start`, or sorted slots
/// from `start` seen through one leaf-level shift.
#[derive(Clone, Copy)]
enum Candidates<'a> {
    /// The neighbourhood, the block's first candidate, and whether the block's candidates
    /// are the shifted ones.
    Gathered(&'a Neighborhood, usize, bool),
    Slots(usize, [i32; 3]),
}

/// The accepted candidates of one block (`hits`, bit k for candidate k) to the sink at once:
/// each one's sorted slot, original index and input shift, and with `GEOMETRY` its pair vector
/// `vector(k)`, by the operations of the lanes: the same bits. Without geometry, gathered
/// candidates (a dense search's, a pair every few tests) are written straight into the sink's
/// list where it takes them so ([`PairSink::spare_rows`]); otherwise they go through `rows`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn hand_hits<const GEOMETRY: bool, S: PairSink>(
    sorted: &SortedPoints,
    si: usize,
    hits: u64,
    candidates: Candidates,
    rows: &mut HitRows,
    sink: &mut S,
    vector: impl Fn(usize) -> [f64; 3],
) -> ControlFlow<()> {
    let i = sorted.order[si];
    let image_i = sorted.image(si);
    if let (false, Candidates::Gathered(c, start, shifted)) = (GEOMETRY, candidates) {
        let count = hits.count_ones() as usize;
        if let Some(spare) = sink.spare_rows(count) {
            let slots = block_of(&c.slot, start);
            let shifts = if shifted { &c.shift[start - c.shifted..] } else { &[] };
            let i = (i, image_i);
            match (shifted, sorted.image.is_empty()) {
                (false, true) => write_hits::<false, false>(sorted, slots, shifts, hits, i, spare),
                (false, false) => write_hits::<false, true>(sorted, slots, shifts, hits, i, spare),
                (true, true) => write_hits::<true, false>(sorted, slots, shifts, hits, i, spare),
                (true, false) => write_hits::<true, true>(sorted, slots, shifts, hits, i, spare),
            }
            sink.added_rows(count);
            return ControlFlow::Continue(());
        }
    }
    let (mut bits, mut n) = (hits, 0);
    while bits != 0 {
        let k = bits.trailing_zeros() as usize;
        bits &= bits - 1;
        (rows.slot[n], rows.j[n], rows.shift[n]) = match candidates {
            Candidates::Gathered(c, start, shifted) => {
                let sj = c.slot[start + k];
                let shift = if shifted { c.shift[start + k - c.shifted] } else { [0; 3] };
                (sj, sorted.order[sj as usize], input_shift(shift, image_i, sorted.image(sj as usize)))
            }
            Candidates::Slots(start, shift) => {
                let sj = start + k;
                (sj as u32, sorted.order[sj], input_shift(shift, image_i, sorted.image(sj)))
            }
        };
        if GEOMETRY {
            let r = vector(k);
            (rows.vector[n], rows.d2[n]) = (r, norm2(r));
        }
        n += 1;
    }
    rows.len = n;
    sink.sorted_rows(si as u32, i, rows)
}

/// The pairs of point `i` (image `image_i`) and the gathered candidates `hits` of a block, whose
/// sorted slots are `slots` and, where `SHIFTED`, leaf-level shifts `shifts`, written into
/// `spare` in order. The slots index the sorted columns (they were gathered from the leaves'
/// ranges), so they are read without a bound check: this loop runs once per pair found.
#[inline(always)]
fn write_hits<const SHIFTED: bool, const IMAGES: bool>(
    sorted: &SortedPoints,
    slots: &[u32; BLOCK],
    shifts: &[[i32; 3]],
    hits: u64,
    i: (u32, [i32; 3]),
    spare: SpareRows,
) {
    // The list's form decided once a block, not once a pair.
    macro_rules! write {
        ($($full:literal, $shifts:literal, $wide:literal;)*) => {
            match (spare.full, !spare.shifts.is_null(), !spare.wide.is_null()) {
                $(($full, $shifts, $wide) => {
                    write_rows::<SHIFTED, IMAGES, $full, $shifts, $wide>(sorted, slots, shifts, hits, i, spare)
                })*
            }
        };
    }
    write! {
        false, true, false; false, false, false; true, true, false; true, false, false;
        false, true, true; false, false, true; true, true, true; true, false, true;
    }
}

/// [`write_hits`] into a list that is `FULL` or half, with or without `SHIFTS`, of `WIDE`
/// indices or 32-bit ones.
#[inline(always)]
#[allow(unsafe_code)]
fn write_rows<const SHIFTED: bool, const IMAGES: bool, const FULL: bool, const SHIFTS: bool, const WIDE: bool>(
    sorted: &SortedPoints,
    slots: &[u32; BLOCK],
    shifts: &[[i32; 3]],
    hits: u64,
    (i, image_i): (u32, [i32; 3]),
    spare: SpareRows,
) {
    let shifts_len = shifts.len();
    let (order, image, shifts) = (sorted.order.as_ptr(), sorted.image.as_ptr(), shifts.as_ptr());
    let (mut bits, mut n) = (hits, 0);
    while bits != 0 {
        let k = bits.trailing_zeros() as usize;
        bits &= bits - 1;
        let sj = slots[k] as usize;
        debug_assert!(sj < sorted.order.len() && (!IMAGES || sj < sorted.image.len()));
        debug_assert!(!SHIFTED || k < shifts_len);
        // SAFETY: sj is a sorted slot (above), k a candidate of the block (a shifted one
        // where SHIFTED); n < the pairs `spare_rows` made room for, in the form matched.
        unsafe {
            let shift = if SHIFTED { *shifts.add(k) } else { [0; 3] };
            let image_j = if IMAGES { *image.add(sj) } else { [0; 3] };
            spare.write::<FULL, SHIFTS, WIDE>(n, i, *order.add(sj), input_shift(shift, image_i, image_j));
        }
        n += 1;
    }
}

/// The `BLOCK` entries of a gathered column from `start` (the columns hold `BLOCK` past the
/// last candidate).
#[inline(always)]
fn block_of<T>(column: &[T], start: usize) -> &[T; BLOCK] {
    <&[T; BLOCK]>::try_from(&column[start..start + BLOCK]).expect("BLOCK entries past every candidate")
}

/// Most distance tests (points times candidates) of a leaf tested without gathering its
/// candidates (`direct_leaf`): in a sparse gas a leaf of one or two points meets a dozen
/// runs of one or two, and copying them cost more than the tests.
const DIRECT_TESTS: usize = 24;

/// The leaf `a` = (its sorted points, the end of its owned ones) tested against its
/// `neighbors` straight from the sorted columns, in the order of the gathered candidates
/// ([`search_leaves`]): the same pairs in the same order, each tested with the operations of
/// [`block_mask`], so the same bits. The leaf and its neighbours hold at most `BLOCK` points.
/// Counts its distance tests into `tests`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn direct_leaf<const REACH: bool, const GEOMETRY: bool, S: PairSink>(
    sorted: &SortedPoints,
    basis: &Basis,
    (ra, a_owned, ghosts): (Range<usize>, usize, bool),
    neighbors: &[(u32, [i32; 3])],
    owned_end: &impl Fn(Range<usize>) -> usize,
    limit: f64,
    tests: &mut u64,
    rows: &mut HitRows,
    sink: &mut S,
) -> ControlFlow<()> {
    for si in ra.clone() {
        let xi = sorted.point(si);
        let rho_i = if REACH { sorted.rho[si] } else { 0.0 };
        let mut n = 0;
        let mut test = |run: Range<usize>, shift: [i32; 3], v: Option<[f64; 3]>| {
            *tests += run.len() as u64;
            for sj in run {
                let mut r = [sorted.x[sj] - xi[0], sorted.y[sj] - xi[1], sorted.z[sj] - xi[2]];
                if let Some(v) = v {
                    r = [r[0] + v[0], r[1] + v[1], r[2] + v[2]];
                }
                let d2 = norm2(r);
                let within =
                    if REACH { d2 <= (rho_i + sorted.rho[sj]) * (rho_i + sorted.rho[sj]) } else { d2 <= limit };
                if within {
                    rows.slot[n] = sj as u32;
                    rows.j[n] = sorted.order[sj];
                    rows.shift[n] = input_shift(shift, sorted.image(si), sorted.image(sj));
                    if GEOMETRY {
                        (rows.vector[n], rows.d2[n]) = (r, d2);
                    }
                    n += 1;
                }
            }
        };
        // An owned point meets the leaf's later points, the neighbours' owned points
        // (unshifted, then through periodic faces) and their ghosts; a ghost only the
        // neighbours' owned points.
        let owned = si < a_owned;
        if owned {
            test(si + 1..ra.end, [0; 3], None);
        }
        for &(b, shift) in neighbors.iter().filter(|(_, s)| *s == [0; 3]) {
            let rb = sorted.range(b as usize);
            test(rb.start..owned_end(rb), shift, None);
        }
        for &(b, shift) in neighbors.iter().filter(|(_, s)| *s != [0; 3]) {
            let rb = sorted.range(b as usize);
            test(rb.start..owned_end(rb), shift, Some(basis.shift_vector(shift)));
        }
        if ghosts && owned {
            for &(b, shift) in neighbors {
                let rb = sorted.range(b as usize);
                test(owned_end(rb.clone())..rb.end, shift, None);
            }
        }
        if n > 0 {
            rows.len = n;
            sink.sorted_rows(si as u32, sorted.order[si], rows)?;
        }
    }
    ControlFlow::Continue(())
}

/// Drops the neighbours of leaf `a` whose bounding box lies beyond `cutoff` of `a`'s (with
/// `REACH`, beyond the sum of the two leaves' largest reach radii): no pair of theirs can be
/// within it. The limit carries the points' slack, and that of the shift vector.
#[inline(always)]
fn cull_neighbors<const REACH: bool>(
    sorted: &SortedPoints,
    basis: &Basis,
    a: usize,
    cutoff: f64,
    neighbors: &mut Vec<(u32, [i32; 3])>,
) {
    let bounds = &sorted.bounds[a];
    let reach = if REACH { sorted.leaf_rho[a] } else { cutoff };
    // Compacted by hand: `retain` called its test out of line, once per neighbour.
    let mut kept = 0;
    for k in 0..neighbors.len() {
        let (b, shift) = neighbors[k];
        let (v, slack) = if shift == [0; 3] {
            ([0.0; 3], sorted.slack)
        } else {
            let v = basis.shift_vector(shift);
            (v, sorted.slack + 1e-9 * v.iter().fold(0.0f64, |m, c| m.max(c.abs())))
        };
        let within = if REACH { reach + sorted.leaf_rho[b as usize] } else { reach } + slack;
        if bounds.gap2(&sorted.bounds[b as usize], v) <= within * within {
            neighbors[kept] = (b, shift);
            kept += 1;
        }
    }
    neighbors.truncate(kept);
}

/// Sorted point `si` against the gathered candidates in `run`: the unshifted ones, then those
/// seen through periodic faces.
#[inline(always)]
fn point_against_candidates<const REACH: bool, const GEOMETRY: bool, S: PairSink>(
    sorted: &SortedPoints,
    si: usize,
    c: &Neighborhood,
    run: Range<usize>,
    (limit, simd): (f64, Simd),
    rows: &mut HitRows,
    sink: &mut S,
) -> ControlFlow<()> {
    let split = c.shifted.clamp(run.start, run.end);
    point_against_run::<false, REACH, GEOMETRY, S>(sorted, si, c, run.start..split, (limit, simd), rows, sink)?;
    point_against_run::<true, REACH, GEOMETRY, S>(sorted, si, c, split..run.end, (limit, simd), rows, sink)
}

/// Point `si` against candidates `run`, all unshifted or all shifted (`SHIFTED`), `LANES` at a
/// time (the columns are padded so that the last lanes can be read), within `limit` or, with
/// `REACH`, within the sum of the two reach radii.
#[inline(always)]
fn point_against_run<const SHIFTED: bool, const REACH: bool, const GEOMETRY: bool, S: PairSink>(
    sorted: &SortedPoints,
    si: usize,
    c: &Neighborhood,
    run: Range<usize>,
    (limit, simd): (f64, Simd),
    rows: &mut HitRows,
    sink: &mut S,
) -> ControlFlow<()> {
    let xi = sorted.point(si);
    // The shift columns are indexed from `c.shifted`.
    let vector = |m: usize| {
        let xj = [c.x[m], c.y[m], c.z[m]];
        if SHIFTED {
            let k = m - c.shifted;
            pair_vector(xi, xj, [c.vx[k], c.vy[k], c.vz[k]])
        } else {
            [xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]]
        }
    };
    let rho_i = if REACH { sorted.rho[si] } else { 0.0 };
    // Blocks of up to `BLOCK` candidates: the mask of their lanes first (no branch), then the
    // accepted ones, few of them.
    let mut start = run.start;
    while start < run.end {
        let len = (run.end - start).min(BLOCK);
        let end = start + len.div_ceil(LANES) * LANES;
        let columns = [&c.x[start..end], &c.y[start..end], &c.z[start..end]];
        let limit = if REACH { Limit::Reach { rho_i, rho: &c.rho[start..end] } } else { Limit::All(limit) };
        let v = if SHIFTED {
            let k = start - c.shifted..end - c.shifted;
            Shift::Columns([&c.vx[k.clone()], &c.vy[k.clone()], &c.vz[k]])
        } else {
            Shift::None
        };
        let hits = block_mask(simd, xi, columns, v, limit) & (u64::MAX >> (BLOCK - len));
        if hits != 0 {
            let candidates = Candidates::Gathered(c, start, SHIFTED);
            hand_hits::<GEOMETRY, S>(sorted, si, hits, candidates, rows, sink, |k| vector(start + k))?;
        }
        start += len;
    }
    ControlFlow::Continue(())
}
