//! Verlet lists: candidates found once at cutoff + skin, then filtered at the cutoff on every
//! call while no two points can have closed the skin since the build.
//!
//! Why it is exact: a pair within the cutoff now was within cutoff + d_i + d_j at the build,
//! with d the displacements since then. The candidates hold every pair within cutoff + skin
//! (tested inclusively), so they hold every pair within the cutoff for as long as the two
//! largest displacements add up to at most the skin. The filter then applies the same cutoff
//! test as a direct search to the current positions.

use crate::cutoffs::{CutoffRule, CutoffValues};
use crate::error::{Error, MAX_CUTOFF};
use crate::geometry::binning::{squared_limit, validate};
use crate::geometry::simulation_box::{Basis, SimulationBox};
use crate::memory::vec_bytes;
use crate::options::{Layout, Options};
use crate::output::ghosts::validate_ghosts;
use crate::output::layout::arrange;
use crate::output::list::{NeighborList, PairBuffers, Wanted};
use crate::output::pair_rule::PairRule;
use crate::output::parallel::{candidate_chunks, thread_count, Parallel, FILTER_CHUNKS, PARALLEL_CANDIDATES};
use crate::search::{hit_mask, norm2, pair_vector, PairSink, BLOCK};
use multiversion::multiversion;
use std::ops::{ControlFlow, Range};

/// The skin is shortened by this times the coordinate scale before the displacement check, so
/// that rounding in the distances (of order 1e-16 times the coordinates) cannot let a pair slip.
const ROUNDING_MARGIN: f64 = 1e-12;

/// The state kept between builds.
#[derive(Debug, Default)]
pub(crate) struct Verlet {
    /// Half list with shifts of every pair within cutoff + skin at the build.
    candidates: NeighborList,
    /// Input positions at the build.
    reference: Vec<[f64; 3]>,
    /// What the candidates were built for; `None` before the first build.
    built_for: Option<Built>,
}

#[derive(Debug, Clone)]
struct Built {
    simbox: SimulationBox,
    basis: Basis,
    options: Options,
    /// The cutoffs per pair of the build, if any.
    cutoffs: Option<CutoffValues>,
    /// Largest |coordinate| or box entry at the build.
    scale: f64,
}

impl Verlet {
    /// Brings the candidates up to date for these inputs: checks them as a direct search
    /// would (also when the candidates are reused), and when a build is due runs `build` (a
    /// direct search with the given options into the given list) at cutoff + skin. Returns
    /// whether it built. With `cutoffs` per pair, the candidates are the pairs within
    /// c_ij + skin, and other cutoffs than the build's force a build. On error the caller's list
    /// is untouched and the next call builds.
    pub fn update(
        &mut self,
        points: &[[f64; 3]],
        simbox: &SimulationBox,
        options: &Options,
        cutoffs: Option<&CutoffRule>,
        build: impl FnOnce(&Options, Option<&CutoffRule>, &mut NeighborList) -> Result<(), Error>,
    ) -> Result<bool, Error> {
        if !(options.skin.is_finite() && options.skin >= 0.0) {
            return Err(Error::InvalidSkin(options.skin));
        }
        // The cutoff itself is checked: cutoff + skin may be positive when the cutoff is not.
        validate(points, options.cutoff)?;
        let reach = options.cutoff + options.skin;
        if reach > MAX_CUTOFF {
            return Err(Error::SkinOutOfRange { cutoff: options.cutoff, skin: options.skin });
        }
        validate_ghosts(points.len(), simbox, options)?;
        if !self.needs_rebuild(points, simbox, options, cutoffs) {
            return Ok(false);
        }
        let build_options = Self::build_options(options, simbox);
        let build_cutoffs = cutoffs.map(|c| {
            let mut c = c.clone();
            c.set_test(options.skin, true);
            c
        });
        let built = build(&build_options, build_cutoffs.as_ref(), &mut self.candidates).and_then(|()| {
            // Half candidates in (i, j, S) order give a filtered list in that order: a sorted
            // layout then costs a check, not a sort, between builds.
            let layout = if options.full { Layout::Pairs } else { options.layout };
            let sorted = if layout == Layout::Pairs { Layout::Pairs } else { Layout::SortedPairs };
            arrange(&mut self.candidates, sorted, points.len(), build_options.return_shifts, false)
        });
        if built.is_err() {
            self.clear();
        }
        built?;
        self.record(points, simbox, options, cutoffs);
        Ok(true)
    }

    /// Filters the candidates at the cutoff into `list` (in parallel chunks when the call
    /// allows threads and there are enough candidates), with the memory figures of the build
    /// and the tests of this call. Out of memory or past `max_pairs`, the list is left empty.
    pub fn filter_into_list(
        &self,
        points: &[[f64; 3]],
        options: &Options,
        cutoffs: Option<&CutoffRule>,
        rebuilt: bool,
        parallel: &mut Parallel,
        list: &mut NeighborList,
    ) -> Result<(), Error> {
        list.buffers.reset(Wanted::of(options));
        let threads = thread_count(options, points.len());
        let candidates = self.len();
        let mut chunk_bytes = 0;
        if threads == 1 || candidates < PARALLEL_CANDIDATES {
            let _ = self.filter(points, options, cutoffs, 0..candidates, &mut list.buffers);
        } else {
            let per_chunk = parallel.chunk_items(FILTER_CHUNKS, list.buffers.wanted);
            let ranges = candidate_chunks(candidates, per_chunk);
            let work = |range: &Range<usize>, _: &mut (), buffer: &mut PairBuffers| {
                let _ = self.filter(points, options, cutoffs, range.clone(), buffer);
            };
            parallel.run_chunks((FILTER_CHUNKS, candidates), &ranges, &mut Vec::new(), &mut list.buffers, work);
            chunk_bytes = parallel.chunk_bytes();
        }
        if let Some(failure) = list.buffers.failure.take() {
            list.buffers.clear();
            return Err(failure);
        }
        let build = &self.candidates;
        list.cell_bytes = build.cell_bytes;
        list.search_bytes = build.search_bytes + self.bytes() + chunk_bytes;
        list.algorithm = build.algorithm;
        list.rebuilt = rebuilt;
        // The filter tests every candidate once; the build's tests count when it ran.
        list.distance_tests = candidates as u64 + if rebuilt { build.distance_tests } else { 0 };
        list.leaf_visits = if rebuilt { build.leaf_visits } else { 0 };
        Ok(())
    }

    /// Whether the candidates must be rebuilt for these (validated) inputs.
    fn needs_rebuild(
        &self,
        points: &[[f64; 3]],
        simbox: &SimulationBox,
        options: &Options,
        cutoffs: Option<&CutoffRule>,
    ) -> bool {
        let mut largest = [0.0f64; 2];
        let same_input = match &self.built_for {
            Some(b) => {
                same_box(&b.simbox, simbox)
                    && same_build(&b.options, options)
                    && points.len() == self.reference.len()
                    && match (cutoffs, &b.cutoffs) {
                        (None, None) => true,
                        (Some(now), Some(then)) => now.same_cutoffs(then),
                        _ => false,
                    }
            }
            None => false,
        };
        let Some(built) = self.built_for.as_ref().filter(|_| same_input) else {
            return true;
        };
        for (reference, p) in self.reference.iter().zip(points) {
            let d = norm2(pair_vector(*reference, *p, [0.0; 3])).sqrt();
            if d > largest[1] {
                largest = if d > largest[0] { [d, largest[0]] } else { [largest[0], d] };
            }
        }
        largest[0] + largest[1] > options.skin - ROUNDING_MARGIN * built.scale
    }

    /// The options of the candidate search: a half list at cutoff + skin, inclusive, with
    /// shifts when an axis is periodic, with every owned-ghost pair (the newton rule depends on
    /// the current positions, so the filter applies it).
    fn build_options(options: &Options, simbox: &SimulationBox) -> Options {
        Options {
            cutoff: options.cutoff + options.skin,
            full: false,
            inclusive: true,
            return_shifts: simbox.periodic().iter().any(|&p| p),
            return_distances: false,
            return_vectors: false,
            skin: 0.0,
            newton: false,
            max_pairs: None,
            layout: Layout::Pairs,
            wide_indices: false,
            ..*options
        }
    }

    /// Records the inputs the candidates now in `self.candidates` were built from.
    fn record(&mut self, points: &[[f64; 3]], simbox: &SimulationBox, options: &Options, cutoffs: Option<&CutoffRule>) {
        let basis = Basis::new(simbox).expect("the build validated the box");
        let scale = basis.coordinate_scale(points);
        self.reference.clear();
        self.reference.extend_from_slice(points);
        let cutoffs = cutoffs.map(CutoffRule::values);
        self.built_for = Some(Built { simbox: *simbox, basis, options: *options, cutoffs, scale });
    }

    /// Forgets the build: the next call rebuilds.
    fn clear(&mut self) {
        self.built_for = None;
    }

    /// Bytes of the state kept between calls (candidates and reference positions).
    pub fn bytes(&self) -> usize {
        let cutoffs = self.built_for.as_ref().and_then(|b| b.cutoffs.as_ref()).map_or(0, CutoffValues::bytes);
        self.candidates.output_bytes() + vec_bytes(&self.reference) + cutoffs
    }

    pub fn len(&self) -> usize {
        self.candidates.len()
    }

    /// Hands every candidate in `range` that is within the cutoff (and its own cutoff, with
    /// `cutoffs` per pair) at `points` to `sink`, with the vector r_ij = (x_j - x_i) + S . box
    /// of the input positions.
    pub fn filter<S: PairSink>(
        &self,
        points: &[[f64; 3]],
        options: &Options,
        cutoffs: Option<&CutoffRule>,
        range: Range<usize>,
        sink: &mut S,
    ) -> ControlFlow<()> {
        let built = self.built_for.as_ref().expect("filter after a build");
        let mut sink = PairRule::of(points.len(), options, cutoffs).sink(sink);
        let limit = squared_limit(options.cutoff * options.cutoff, options.inclusive);
        let pairs = &self.candidates.pairs()[range.clone()];
        match self.candidates.shifts() {
            Some(shifts) => filter_blocks::<true, _>(points, &built.basis, pairs, &shifts[range], limit, &mut sink),
            None => filter_blocks::<false, _>(points, &built.basis, pairs, &[], limit, &mut sink),
        }
    }
}

/// The filter over blocks of candidates: squared distances first, then a bit mask of the
/// accepted ones (about a third of the candidates fail, too many for a branch to predict),
/// whose set bits are handed to the sink. Without a periodic axis every shift is zero and none is
/// stored. Compiled per CPU target like the leaf loop, with the same bits from every build.
#[multiversion(targets("x86_64+avx2"))]
fn filter_blocks<const PERIODIC: bool, S: PairSink>(
    points: &[[f64; 3]],
    basis: &Basis,
    pairs: &[[u32; 2]],
    shifts: &[[i32; 3]],
    limit: f64,
    sink: &mut S,
) -> ControlFlow<()> {
    let mut r = [[0.0; 3]; BLOCK];
    let mut d2 = [0.0; BLOCK];
    for (b, pairs) in pairs.chunks(BLOCK).enumerate() {
        let shifts = if PERIODIC { &shifts[b * BLOCK..b * BLOCK + pairs.len()] } else { &[] };
        for (k, &[i, j]) in pairs.iter().enumerate() {
            let v = if PERIODIC { basis.shift_vector(shifts[k]) } else { [0.0; 3] };
            r[k] = pair_vector(points[i as usize], points[j as usize], v);
            d2[k] = norm2(r[k]);
        }
        let mut hits = hit_mask(&d2[..pairs.len()], limit);
        while hits != 0 {
            let k = hits.trailing_zeros() as usize;
            hits &= hits - 1;
            let [i, j] = pairs[k];
            sink.pair(i, j, if PERIODIC { shifts[k] } else { [0; 3] }, r[k], d2[k])?;
        }
    }
    ControlFlow::Continue(())
}

/// Same periodicity and the same periodic rows (open rows are ignored everywhere).
fn same_box(a: &SimulationBox, b: &SimulationBox) -> bool {
    a.periodic() == b.periodic() && (0..3).all(|k| !a.periodic()[k] || a.rows()[k] == b.rows()[k])
}

/// The options that shape the candidates (the output columns, `full`, `inclusive`, `newton`
/// and the thread count only shape the filter).
fn same_build(a: &Options, b: &Options) -> bool {
    a.cutoff == b.cutoff
        && a.skin == b.skin
        && a.algorithm == b.algorithm
        && a.traversal == b.traversal
        && a.leaf_divisions == b.leaf_divisions
        && a.ghosts == b.ghosts
}
