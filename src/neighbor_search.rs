//! The reusable search state: validation, the choice of algorithm, threads, memory figures.

use crate::cells::chains::GridChains;
use crate::cells::grid::{grid_cells, Grid};
use crate::cells::octree::{Octree, OctreeLeaves};
use crate::cells::sorted_points::LeafSet;
use crate::error::Error;
use crate::geometry::binning::{validate, Binning};
use crate::geometry::simulation_box::SimulationBox;
use crate::memory::vec_bytes;
use crate::options::{Algorithm, Options, Traversal};
use crate::output::ghosts::{validate_ghosts, GhostSink};
use crate::output::list::{NeighborList, Pair, PairBuffers, VisitorSink, Wanted};
use crate::output::verlet::Verlet;
use crate::search::brute_force::search_all_pairs;
use crate::search::leaf_pairs::{search_leaves, Neighborhood};
use crate::search::per_particle::search_per_particle;
use crate::search::PairSink;
use rayon::prelude::*;
use std::ops::{ControlFlow, Range};

/// AUTO runs the brute force when n^2 times the images it visits is at most this.
const AUTO_BRUTE_FORCE_WORK: f64 = 4096.0;
/// AUTO runs the dense grid when it has at most this many cells per point.
const AUTO_GRID_CELLS_PER_POINT: f64 = 8.0;
/// Points per parallel chunk of leaves (chunks do not depend on the thread count, so every
/// thread count gives the same list in the same order).
const POINTS_PER_CHUNK: usize = 4096;
/// Fewer points than this are searched on one thread whatever `n_threads` says: waking the
/// pool and merging the chunks costs more than it saves (measured: 10,648 dense points took
/// 10% longer on 2 threads than on 1, 32,768 took 25% less).
const PARALLEL_POINTS: usize = 4 * POINTS_PER_CHUNK;
/// Verlet candidates per parallel chunk of the filter.
const CANDIDATES_PER_CHUNK: usize = 1 << 16;

/// A neighbour search that keeps its buffers between calls, so that a simulation calling it
/// every step does not reallocate once sizes settle.
///
/// ```
/// use octocell::{NeighborSearch, Options, SimulationBox};
/// let mut search = NeighborSearch::new();
/// let simbox = SimulationBox::cubic(10.0);
/// let mut points = vec![[1.0, 1.0, 1.0], [2.0, 1.0, 1.0], [9.5, 1.0, 1.0]];
/// for _step in 0..3 {
///     let list = search.compute(&points, &simbox, &Options::new(2.0)).unwrap();
///     assert_eq!(list.len(), 2); // 0-1, and 0-2 through the periodic face
///     points[0][1] += 0.01;
/// }
/// ```
#[derive(Debug, Default)]
pub struct NeighborSearch {
    binning: Binning,
    octree: OctreeLeaves,
    grid: Grid,
    tree_chains: Octree,
    grid_chains: GridChains,
    next: Vec<u32>,
    chunks: Vec<PairBuffers>,
    /// Candidate runs, one per chunk (the first also serves the sequential searches).
    neighborhoods: Vec<Neighborhood>,
    list: NeighborList,
    pool: Option<(usize, rayon::ThreadPool)>,
    verlet: Verlet,
    builds: u64,
}

impl NeighborSearch {
    /// An empty search state.
    ///
    /// ```
    /// let search = octocell::NeighborSearch::new();
    /// assert!(search.list().is_empty());
    /// ```
    pub fn new() -> Self {
        Self::default()
    }

    /// The list of the last successful [`compute`](Self::compute).
    ///
    /// ```
    /// let search = octocell::NeighborSearch::new();
    /// assert_eq!(search.list().len(), 0);
    /// ```
    pub fn list(&self) -> &NeighborList {
        &self.list
    }

    /// Gives up the state, keeping the last list.
    ///
    /// ```
    /// let list = octocell::NeighborSearch::new().into_list();
    /// assert!(list.is_empty());
    /// ```
    pub fn into_list(self) -> NeighborList {
        self.list
    }

    /// Finds every pair closer than `options.cutoff` (see [`Options`]) and returns the list.
    ///
    /// # Errors
    /// Non-finite coordinates, an invalid cutoff, a singular periodic box, too many points, a
    /// dense grid over its cell limit: each a specific [`Error`]. On error the previous list is
    /// left as it was.
    ///
    /// ```
    /// use octocell::{Error, NeighborSearch, Options, SimulationBox};
    /// let mut search = NeighborSearch::new();
    /// let open = SimulationBox::open();
    /// assert_eq!(search.compute(&[[0.0; 3], [0.5; 3]], &open, &Options::new(1.0)).unwrap().len(), 1);
    /// let err = search.compute(&[[f64::NAN; 3]], &open, &Options::new(1.0)).unwrap_err();
    /// assert!(matches!(err, Error::NonFinitePosition { index: 0, .. }));
    /// assert_eq!(search.list().len(), 1); // untouched
    /// ```
    pub fn compute(
        &mut self,
        points: &[[f64; 3]],
        simbox: &SimulationBox,
        options: &Options,
    ) -> Result<&NeighborList, Error> {
        if options.skin == 0.0 {
            self.verlet = Verlet::default();
            self.search_into_list(points, simbox, options)?;
            self.builds += 1;
            self.list.rebuilt = true;
            return Ok(&self.list);
        }
        let rebuilt = self.build_candidates_if_needed(points, simbox, options)?;
        let wanted = Wanted::of(options);
        self.list.buffers.reset(wanted);
        let threads = thread_count(options);
        let verlet = &self.verlet;
        let candidates = verlet.len();
        let mut chunk_bytes = 0;
        if threads == 1 || candidates < 2 * CANDIDATES_PER_CHUNK {
            let _ = verlet.filter(points, options, 0..candidates, &mut self.list.buffers);
        } else {
            let ranges: Vec<Range<usize>> = (0..candidates)
                .step_by(CANDIDATES_PER_CHUNK)
                .map(|a| a..(a + CANDIDATES_PER_CHUNK).min(candidates))
                .collect();
            let out = &mut self.list.buffers;
            let work = |range: &Range<usize>, _: &mut (), buffer: &mut PairBuffers| {
                let _ = verlet.filter(points, options, range.clone(), buffer);
            };
            run_chunks(&mut self.pool, threads, &ranges, &mut vec![(); ranges.len()], &mut self.chunks, out, work);
            chunk_bytes = self.chunks.iter().map(PairBuffers::bytes).sum::<usize>() + vec_bytes(&self.chunks);
        }
        let build = &self.verlet.candidates;
        self.list.cell_bytes = build.cell_bytes;
        self.list.search_bytes = build.search_bytes + self.verlet.bytes() + chunk_bytes;
        self.list.algorithm = build.algorithm;
        self.list.rebuilt = rebuilt;
        // The filter tests every candidate once; the build's tests count when it ran.
        self.list.distance_tests = candidates as u64 + if rebuilt { build.distance_tests } else { 0 };
        self.list.leaf_visits = if rebuilt { build.leaf_visits } else { 0 };
        Ok(&self.list)
    }

    /// Number of times cells were built and searched: once per call without a skin, once per
    /// rebuild of the Verlet candidates with one.
    ///
    /// ```
    /// use octocell::{NeighborSearch, Options, SimulationBox};
    /// let mut search = NeighborSearch::new();
    /// let options = Options { skin: 0.5, ..Options::new(2.0) };
    /// let mut points = vec![[0.0; 3], [1.0, 0.0, 0.0]];
    /// for _ in 0..10 {
    ///     search.compute(&points, &SimulationBox::open(), &options).unwrap();
    ///     points[1][0] += 0.02; // 0.2 in all: within the skin
    /// }
    /// assert_eq!(search.builds(), 1);
    /// ```
    pub fn builds(&self) -> u64 {
        self.builds
    }

    /// Builds the Verlet candidates at cutoff + skin when the inputs call for it. Returns
    /// whether it did. On error nothing the caller sees has changed.
    fn build_candidates_if_needed(
        &mut self,
        points: &[[f64; 3]],
        simbox: &SimulationBox,
        options: &Options,
    ) -> Result<bool, Error> {
        if !(options.skin.is_finite() && options.skin >= 0.0) {
            return Err(Error::InvalidSkin(options.skin));
        }
        // The checks of a direct search, also when the candidates are reused (and on the
        // cutoff itself: cutoff + skin may be positive when the cutoff is not).
        validate(points, options.cutoff)?;
        validate_ghosts(points.len(), simbox, options)?;
        if !self.verlet.needs_rebuild(points, simbox, options) {
            return Ok(false);
        }
        // Search into the candidates' storage (reusing its buffers), keeping the caller's list.
        std::mem::swap(&mut self.list, &mut self.verlet.candidates);
        let result = self.search_into_list(points, simbox, &Verlet::build_options(options, simbox));
        std::mem::swap(&mut self.list, &mut self.verlet.candidates);
        if result.is_err() {
            self.verlet.clear();
        }
        result?;
        self.verlet.record(points, simbox, options);
        self.builds += 1;
        Ok(true)
    }

    /// A direct search at `options.cutoff` into `self.list`.
    fn search_into_list(
        &mut self,
        points: &[[f64; 3]],
        simbox: &SimulationBox,
        options: &Options,
    ) -> Result<(), Error> {
        let (algorithm, cells) = self.prepare(points, simbox, options)?;
        self.neighborhoods.iter_mut().for_each(Neighborhood::reset_counts);
        // Nothing can fail from here on: the list is overwritten.
        let wanted = Wanted::of(options);
        self.list.buffers.reset(wanted);
        let threads = thread_count(options);
        let mut chunk_bytes = 0;
        match (algorithm, options.traversal) {
            (Algorithm::Octree, Traversal::LeafPairs) => {
                self.octree.build(&self.binning);
                chunk_bytes = self.leaf_pairs_into_list(Set::Octree, options, threads);
            }
            (Algorithm::Grid, Traversal::LeafPairs) => {
                self.grid.build(&self.binning, cells);
                chunk_bytes = self.leaf_pairs_into_list(Set::Grid, options, threads);
            }
            _ => {
                let mut out = std::mem::take(&mut self.list.buffers);
                let _ = self.run_sequential(algorithm, options, cells, &mut out);
                self.list.buffers = out;
            }
        }
        let (cell_bytes, structure_bytes) = self.structure_bytes(algorithm, options.traversal);
        self.list.cell_bytes = cell_bytes;
        self.list.search_bytes = self.binning.bytes() + structure_bytes + chunk_bytes;
        self.list.algorithm = algorithm;
        self.list.distance_tests = self.neighborhoods.iter().map(|c| c.tests).sum();
        self.list.leaf_visits = self.neighborhoods.iter().map(|c| c.visits).sum();
        Ok(())
    }

    /// Calls `visit` for every pair closer than the cutoff without storing any list (the
    /// paper's future work: apply each neighbour's contribution when it is found). A full list
    /// visits both orientations. Runs on the calling thread; `visit` may stop the search by
    /// returning `ControlFlow::Break`. The `return_*` options are ignored: a [`Pair`] carries
    /// its shift, vector and squared distance.
    ///
    /// # Errors
    /// As [`compute`](Self::compute); on error `visit` is never called.
    ///
    /// ```
    /// use octocell::{NeighborSearch, Options, SimulationBox};
    /// use std::ops::ControlFlow;
    /// let points = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    /// let mut energy = 0.0;
    /// NeighborSearch::new()
    ///     .for_each_pair(&points, &SimulationBox::open(), &Options::new(1.2), |p| {
    ///         energy += 1.0 / p.distance2;
    ///         ControlFlow::Continue(())
    ///     })
    ///     .unwrap();
    /// assert_eq!(energy, 2.0);
    /// ```
    pub fn for_each_pair<F>(
        &mut self,
        points: &[[f64; 3]],
        simbox: &SimulationBox,
        options: &Options,
        visit: F,
    ) -> Result<ControlFlow<()>, Error>
    where
        F: FnMut(Pair) -> ControlFlow<()>,
    {
        let mut sink = VisitorSink { full: options.full, visit };
        if options.skin != 0.0 {
            self.build_candidates_if_needed(points, simbox, options)?;
            return Ok(self.verlet.filter(points, options, 0..self.verlet.len(), &mut sink));
        }
        let (algorithm, cells) = self.prepare(points, simbox, options)?;
        self.builds += 1;
        Ok(self.run_sequential(algorithm, options, cells, &mut sink))
    }

    /// Validates and bins the input, and resolves AUTO. Returns the algorithm and, for the
    /// grid, its cell count.
    fn prepare(
        &mut self,
        points: &[[f64; 3]],
        simbox: &SimulationBox,
        options: &Options,
    ) -> Result<(Algorithm, usize), Error> {
        validate_ghosts(points.len(), simbox, options)?;
        let threads = thread_count(options);
        let binning = &mut self.binning;
        let mut bin = |parallel| {
            binning.prepare(points, simbox, options.cutoff, options.inclusive, options.leaf_divisions, parallel)
        };
        if threads > 1 {
            let mut result = Ok(());
            in_pool(&mut self.pool, threads, || result = bin(true));
            result?;
        } else {
            bin(false)?;
        }
        self.binning.owned = if options.ghosts == 0 { u32::MAX } else { (points.len() - options.ghosts) as u32 };
        let algorithm = match options.algorithm {
            Algorithm::Auto => auto_choice(&self.binning),
            a => a,
        };
        let cells = match algorithm {
            Algorithm::Grid => grid_cells(&self.binning)?,
            _ => 0,
        };
        Ok((algorithm, cells))
    }

    fn run_sequential<S: PairSink>(
        &mut self,
        algorithm: Algorithm,
        options: &Options,
        cells: usize,
        sink: &mut S,
    ) -> ControlFlow<()> {
        let b = &self.binning;
        let traversal = options.traversal;
        let sink = &mut GhostSink::new(b.wrapped.len(), options, sink);
        if self.neighborhoods.is_empty() && traversal == Traversal::LeafPairs {
            self.neighborhoods.push(Neighborhood::default());
        }
        match (algorithm, traversal) {
            // `prepare` has resolved AUTO already.
            (Algorithm::BruteForce, _) | (Algorithm::Auto, _) => search_all_pairs(b, sink),
            (Algorithm::Octree, Traversal::PerParticle) => {
                self.tree_chains.reset(b.dims);
                search_per_particle(b, &mut self.tree_chains, &mut self.next, sink)
            }
            (Algorithm::Grid, Traversal::PerParticle) => {
                self.grid_chains.reset(b, cells);
                search_per_particle(b, &mut self.grid_chains, &mut self.next, sink)
            }
            (Algorithm::Octree, Traversal::LeafPairs) => {
                self.octree.build(b);
                search_leaves(b, &self.octree, 0..self.octree.leaves(), &mut self.neighborhoods[0], sink)
            }
            (Algorithm::Grid, Traversal::LeafPairs) => {
                self.grid.build(b, cells);
                search_leaves(b, &self.grid, 0..self.grid.leaves(), &mut self.neighborhoods[0], sink)
            }
        }
    }

    /// Runs the leaf-pair search of a built set into the list, over chunks of leaves in
    /// parallel when more than one thread is allowed. Returns the bytes of the chunk buffers.
    fn leaf_pairs_into_list(&mut self, set: Set, options: &Options, threads: usize) -> usize {
        let set: &dyn LeafSetDyn = match set {
            Set::Octree => &self.octree,
            Set::Grid => &self.grid,
        };
        let binning = &self.binning;
        let out = &mut self.list.buffers;
        let points = binning.wrapped.len();
        if self.neighborhoods.is_empty() {
            self.neighborhoods.push(Neighborhood::default());
        }
        if threads == 1 || points < PARALLEL_POINTS {
            set.search_into(binning, options, 0..set.leaf_count(), &mut self.neighborhoods[0], out);
            return vec_bytes(&self.neighborhoods) + self.neighborhoods[0].bytes();
        }
        let ranges = chunk_ranges(set.sorted_start(), points);
        if self.neighborhoods.len() < ranges.len() {
            self.neighborhoods.resize_with(ranges.len(), Neighborhood::default);
        }
        let work = |range: &Range<usize>, neighborhood: &mut Neighborhood, buffer: &mut PairBuffers| {
            set.search_into(binning, options, range.clone(), neighborhood, buffer);
        };
        let states = &mut self.neighborhoods[..ranges.len()];
        run_chunks(&mut self.pool, threads, &ranges, states, &mut self.chunks, out, work);
        self.chunks.iter().map(PairBuffers::bytes).sum::<usize>()
            + vec_bytes(&self.chunks)
            + self.neighborhoods.iter().map(Neighborhood::bytes).sum::<usize>()
            + vec_bytes(&self.neighborhoods)
    }

    /// (cell_bytes, bytes of the structure and its per-point arrays) of the search that ran.
    fn structure_bytes(&self, algorithm: Algorithm, traversal: Traversal) -> (usize, usize) {
        match (algorithm, traversal) {
            (Algorithm::Octree, Traversal::LeafPairs) => (self.octree.cell_bytes(), self.octree.search_bytes()),
            (Algorithm::Grid, Traversal::LeafPairs) => (self.grid.cell_bytes(), self.grid.search_bytes()),
            (Algorithm::Octree, Traversal::PerParticle) => {
                let cells = self.tree_chains.bytes();
                (cells, cells + vec_bytes(&self.next))
            }
            (Algorithm::Grid, Traversal::PerParticle) => {
                let cells = self.grid_chains.bytes();
                (cells, cells + vec_bytes(&self.next))
            }
            _ => (0, 0),
        }
    }
}

/// The threads a call may use.
fn thread_count(options: &Options) -> usize {
    match options.n_threads {
        0 => rayon::current_num_threads(),
        n => n,
    }
}

/// Runs `work` over `ranges` in parallel, each range with its own state and its own pair
/// buffer, then appends the buffers to `out` in the order of the ranges (so every thread count
/// gives the same list), copying them in parallel too.
fn run_chunks<R: Sync, C: Send>(
    pool: &mut Option<(usize, rayon::ThreadPool)>,
    threads: usize,
    ranges: &[R],
    states: &mut [C],
    chunks: &mut Vec<PairBuffers>,
    out: &mut PairBuffers,
    work: impl Fn(&R, &mut C, &mut PairBuffers) + Sync,
) {
    if chunks.len() < ranges.len() {
        chunks.resize_with(ranges.len(), PairBuffers::default);
    }
    let chunks = &mut chunks[..ranges.len()];
    let wanted = out.wanted;
    in_pool(pool, threads, || {
        chunks.par_iter_mut().zip(states.par_iter_mut()).zip(ranges.par_iter()).for_each(|((buffer, state), range)| {
            buffer.reset(wanted);
            work(range, state, buffer);
        });
        out.concat(chunks);
    });
}

/// Runs `work` on rayon's global pool when it has `threads` threads, else on a pool of that
/// size kept in `pool` for the next calls.
fn in_pool(pool: &mut Option<(usize, rayon::ThreadPool)>, threads: usize, work: impl FnOnce() + Send) {
    if threads == rayon::current_num_threads() {
        return work();
    }
    if pool.as_ref().map(|(n, _)| *n) != Some(threads) {
        let built = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a thread pool");
        *pool = Some((threads, built));
    }
    pool.as_ref().expect("just built").1.install(work)
}

#[derive(Clone, Copy)]
enum Set {
    Octree,
    Grid,
}

/// The leaf-pair search over either set, callable through one reference from every thread.
trait LeafSetDyn: Sync {
    fn sorted_start(&self) -> &[u32];
    fn leaf_count(&self) -> usize;
    fn search_into(
        &self,
        binning: &Binning,
        options: &Options,
        leaves: Range<usize>,
        neighborhood: &mut Neighborhood,
        out: &mut PairBuffers,
    );
}

impl<L: LeafSet> LeafSetDyn for L {
    fn sorted_start(&self) -> &[u32] {
        &self.sorted().start
    }
    fn leaf_count(&self) -> usize {
        self.leaves()
    }
    fn search_into(
        &self,
        binning: &Binning,
        options: &Options,
        leaves: Range<usize>,
        neighborhood: &mut Neighborhood,
        out: &mut PairBuffers,
    ) {
        let sink = &mut GhostSink::new(binning.wrapped.len(), options, out);
        let _ = search_leaves(binning, self, leaves, neighborhood, sink);
    }
}

/// Contiguous leaf ranges of about `POINTS_PER_CHUNK` points each.
fn chunk_ranges(start: &[u32], points: usize) -> Vec<Range<usize>> {
    let leaves = start.len() - 1;
    let chunks = (points / POINTS_PER_CHUNK).clamp(1, 1024);
    let mut ranges = Vec::with_capacity(chunks);
    let mut begin = 0;
    for c in 1..=chunks {
        let target = (points * c / chunks) as u32;
        let end = if c == chunks { leaves } else { begin + start[begin..leaves].partition_point(|&s| s < target) };
        if end > begin {
            ranges.push(begin..end);
            begin = end;
        }
    }
    if ranges.is_empty() {
        ranges.push(0..leaves);
    }
    ranges
}

/// AUTO's rule, in order:
/// 1. BRUTE_FORCE when n^2 times the periodic images it visits is at most 4096 (a handful of
///    points: building cells costs more than testing every pair);
/// 2. GRID when the dense grid has at most 8 cells per point (a dense or moderately dilute
///    system: the grid's flat indexing is the cheapest neighbour finding, and its 4-byte cells
///    take at most 32 bytes per point, less than the search's sorted copy of the points; measured
///    in docs/benchmarks.md: a gas of 6 cells per point, 3.1 ms on the grid against 5.0 on the
///    octree; a droplet of 84 cells per point, 19 ms against 10);
/// 3. OCTREE otherwise (sparse, clustered or huge boxes: memory follows the points).
fn auto_choice(binning: &Binning) -> Algorithm {
    let n = binning.wrapped.len() as f64;
    let basis = binning.basis();
    let images: f64 =
        (0..3).map(|k| if basis.periodic[k] { 2.0 * binning.reach[k] as f64 + 3.0 } else { 1.0 }).product();
    if n * n * images <= AUTO_BRUTE_FORCE_WORK {
        return Algorithm::BruteForce;
    }
    let cells: f64 = binning.dims.iter().map(|&d| d as f64).product();
    if cells <= AUTO_GRID_CELLS_PER_POINT * n {
        Algorithm::Grid
    } else {
        Algorithm::Octree
    }
}
