//! One direct search: validate and bin the input, resolve AUTO to the form that runs, build
//! its cells, run it into a destination, report its bytes. Nothing is kept for the caller but
//! the buffers, reused by the next call.

use crate::cells::chains::GridChains;
use crate::cells::grid::{grid_cells, Grid};
use crate::cells::levels::{LevelLeaves, LevelPlan};
use crate::cells::morton::{MergeShape, MortonSort};
use crate::cells::octree::{Octree, OctreeLeaves};
use crate::cells::sorted_points::LeafSet;
use crate::cutoffs::CutoffRule;
use crate::error::Error;
use crate::geometry::binning::{validate, Binning};
use crate::geometry::simulation_box::{Basis, SimulationBox};
use crate::memory::vec_bytes;
use crate::options::{
    Algorithm, Options, Traversal, AUTO_BRUTE_FORCE_WORK, AUTO_GRID_CELLS_PER_POINT, AUTO_LEVELS_POINTS,
    AUTO_OCTREE_MERGED,
};
use crate::output::ghosts::validate_ghosts;
use crate::output::list::{Destination, NeighborList, PairBuffers, Wanted};
use crate::output::pair_rule::PairRule;
use crate::output::parallel::{leaf_chunks, thread_count, Parallel, LEAF_CHUNKS, PARALLEL_POINTS};
use crate::search::brute_force::search_all_pairs;
use crate::search::leaf_pairs::{search_leaves, Neighborhood};
use crate::search::owned_points;
use crate::search::per_particle::search_per_particle;
use std::ops::{ControlFlow, Range};

/// The search that runs, once AUTO is resolved: `Algorithm::Auto` never gets past `prepare`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Form {
    BruteForce,
    LeafPairs(Cells),
    PerParticle(Cells),
}

/// The cell structure of a form.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Cells {
    Octree,
    /// The octree with leaves at several levels, for cutoffs per pair (the plan is
    /// `DirectSearch::plan`).
    Levels,
    /// The dense grid and its cell count.
    Grid(usize),
}

impl Form {
    /// The algorithm a list reports.
    fn algorithm(self) -> Algorithm {
        match self {
            Form::BruteForce => Algorithm::BruteForce,
            Form::LeafPairs(Cells::Octree | Cells::Levels) | Form::PerParticle(Cells::Octree | Cells::Levels) => {
                Algorithm::Octree
            }
            Form::LeafPairs(Cells::Grid(_)) | Form::PerParticle(Cells::Grid(_)) => Algorithm::Grid,
        }
    }
}

/// Everything a direct search holds between calls: binning, cells, scratch, threads.
#[derive(Debug, Default)]
pub(crate) struct DirectSearch {
    binning: Binning,
    /// The points in Morton order of their leaves: the octree's build order, and (where the
    /// grid cannot run) the occupancy of the leaves that decides whether to merge them.
    morton: MortonSort,
    octree: OctreeLeaves,
    /// Leaves at several levels: the plan of the last `prepare` that chose them, each point's
    /// reach radius and level in it, and the tree.
    plan: Option<LevelPlan>,
    reach: Vec<f64>,
    point_level: Vec<u8>,
    levels: LevelLeaves,
    grid: Grid,
    tree_chains: Octree,
    grid_chains: GridChains,
    next: Vec<u32>,
    /// One per parallel chunk (the first also serves the sequential search).
    neighborhoods: Vec<Neighborhood>,
    pub parallel: Parallel,
}

impl DirectSearch {
    /// A direct search at `options.cutoff` into `list`, each pair then tested at its own
    /// cutoff when there are `cutoffs` (which `options.cutoff` must cover). On an input error
    /// `list` is untouched; when the list runs out of memory or past `max_pairs`, it is left
    /// empty.
    pub fn search_into(
        &mut self,
        points: &[[f64; 3]],
        simbox: &SimulationBox,
        options: &Options,
        cutoffs: Option<&CutoffRule>,
        list: &mut NeighborList,
    ) -> Result<(), Error> {
        let form = self.prepare(points, simbox, options, cutoffs)?;
        // The input is valid: the list is overwritten (and left empty if it cannot be filled).
        self.neighborhoods.iter_mut().for_each(Neighborhood::reset_counts);
        list.buffers.reset(Wanted::of(options));
        let threads = thread_count(options, points.len());
        let (_, scratch_bytes) = self.run(form, options, cutoffs, threads, &mut list.buffers);
        if let Some(failure) = list.buffers.failure.take() {
            list.buffers.clear();
            return Err(failure);
        }
        let (cell_bytes, structure_bytes) = self.structure_bytes(form);
        list.cell_bytes = cell_bytes;
        list.search_bytes = self.binning.bytes() + structure_bytes + scratch_bytes;
        list.algorithm = form.algorithm();
        list.distance_tests = self.neighborhoods.iter().map(|c| c.tests).sum();
        list.leaf_visits = self.neighborhoods.iter().map(|c| c.visits).sum();
        Ok(())
    }

    /// The list of cutoffs per pair that are all 0, after the checks of a search: no pair,
    /// no cells.
    pub fn no_pairs_into(
        &mut self,
        points: &[[f64; 3]],
        simbox: &SimulationBox,
        options: &Options,
        list: &mut NeighborList,
    ) -> Result<(), Error> {
        validate_ghosts(points.len(), simbox, options)?;
        if !(options.skin.is_finite() && options.skin >= 0.0) {
            return Err(Error::InvalidSkin(options.skin));
        }
        // Any positive cutoff checks the points; the box is checked by its basis.
        validate(points, 1.0)?;
        Basis::new(simbox)?;
        list.buffers.reset(Wanted::of(options));
        (list.cell_bytes, list.search_bytes, list.distance_tests, list.leaf_visits) = (0, 0, 0, 0);
        list.algorithm = Algorithm::BruteForce;
        Ok(())
    }

    /// Validates and bins the input, and resolves AUTO. With `cutoffs` per pair whose reach
    /// radii differ enough, the octree (and AUTO beyond a handful of points) takes leaves at
    /// several levels; every other form runs at `options.cutoff`, the largest pair cutoff.
    pub fn prepare(
        &mut self,
        points: &[[f64; 3]],
        simbox: &SimulationBox,
        options: &Options,
        cutoffs: Option<&CutoffRule>,
    ) -> Result<Form, Error> {
        validate_ghosts(points.len(), simbox, options)?;
        let threads = thread_count(options, points.len());
        if let Some(form) = self.prepare_levels(points, simbox, options, cutoffs, threads) {
            return Ok(form);
        }
        self.plan = None;
        let (cutoff, inclusive, divisions) = (options.cutoff, options.inclusive, options.leaf_divisions);
        self.binning.prepare(points, simbox, cutoff, inclusive, divisions, 1, threads > 1)?;
        let brute_force = match options.algorithm {
            Algorithm::BruteForce => true,
            Algorithm::Auto => auto_brute_force(&self.binning),
            _ => false,
        };
        if brute_force {
            return Ok(Form::BruteForce);
        }
        let mut merged = 0;
        if options.traversal == Traversal::LeafPairs {
            // Leaves holding too few points merge into larger ones (a gas). Where the grid may
            // run (few enough cells), the merge is decided on counts of the points per cell,
            // and the Morton sort, which only the octree is built from, is skipped if the grid
            // is chosen; elsewhere it is decided on the sort.
            let mergeable = self.binning.reach == [1; 3];
            let counted = mergeable
                && matches!(options.algorithm, Algorithm::Grid | Algorithm::Auto)
                && few_grid_cells(&self.binning).is_some();
            let (morton, grid, binning) = (&mut self.morton, &mut self.grid, &mut self.binning);
            let owned = owned_points(binning.wrapped.len(), options.ghosts);
            // The octree's leaves may take boxes, which make wider leaves pay; the grid's
            // cells do not (AUTO runs the octree where the leaves merge most).
            let shape = MergeShape::of(binning, options.algorithm != Algorithm::Grid);
            let counted_levels = if counted { grid.sparse_levels(binning, &shape, threads > 1) } else { 0 };
            // AUTO's choice made now (merging only lowers the cell count) tells whether
            // the octree, the one user of the sort, may run.
            let sorted = !counted
                || options.algorithm == Algorithm::Auto && matches!(auto_cells(binning, counted_levels), Cells::Octree);
            if sorted {
                morton.sort(&binning.coords, binning.dims, threads > 1);
            }
            let levels = if counted {
                counted_levels
            } else if mergeable {
                morton.sparse_levels(&shape)
            } else {
                0
            };
            merged = levels;
            if levels > 0 {
                binning.coarsen(levels);
                if sorted {
                    // Within a merged leaf, owned points come before ghosts, as the
                    // leaf loop needs.
                    morton.coarsen(levels, binning.dims, owned);
                }
            }
        }
        let cells = match options.algorithm {
            Algorithm::Grid => Cells::Grid(grid_cells(&self.binning)?),
            Algorithm::Auto => auto_cells(&self.binning, merged),
            _ => Cells::Octree,
        };
        Ok(match options.traversal {
            Traversal::LeafPairs => Form::LeafPairs(cells),
            Traversal::PerParticle => Form::PerParticle(cells),
        })
    }

    /// The leaves at several levels, when they apply: the binning at the finest level's cells,
    /// periodic leaf counts a multiple of the coarsest cells, the points in Morton order.
    /// None when one level serves or the finest leaves cannot be binned.
    fn prepare_levels(
        &mut self,
        points: &[[f64; 3]],
        simbox: &SimulationBox,
        options: &Options,
        cutoffs: Option<&CutoffRule>,
        threads: usize,
    ) -> Option<Form> {
        let cutoffs = cutoffs?;
        let eligible = matches!(options.algorithm, Algorithm::Octree)
            || options.algorithm == Algorithm::Auto && points.len() > AUTO_LEVELS_POINTS;
        if !eligible || options.traversal != Traversal::LeafPairs || options.leaf_divisions != 1 {
            return None;
        }
        // A box the binning will refuse: let it say why.
        let basis = Basis::new(simbox).ok()?;
        cutoffs.reach_radii(&mut self.reach);
        let mut plan = LevelPlan::new(&self.reach, &basis)?;
        plan.levels_of(&self.reach, &mut self.point_level);
        let (binning, morton, level) = (&mut self.binning, &mut self.morton, &mut self.point_level);
        let owned = owned_points(points.len(), options.ghosts);
        let tile = 1 << (plan.levels - 1);
        let binned = binning.prepare(points, simbox, plan.leaf_cutoff, options.inclusive, 1, tile, threads > 1).is_ok();
        if binned {
            morton.sort(&binning.coords, binning.dims, threads > 1);
            // Leaves too sparse to pay for their lookups merge, as in the one-level octree.
            let merged = if morton.whole_keys() { plan.sparse_levels(&morton.order, morton.keys(), level) } else { 0 };
            if merged > 0 {
                plan = plan.merge(merged, level);
                binning.coarsen(merged);
                morton.coarsen(merged, binning.dims, owned);
            }
        }
        if !binned || !self.morton.whole_keys() {
            // Leaves of the finest level too many for the extent, or a cube deeper than the
            // keys: the one-level search (which reports the input's errors, if any).
            return None;
        }
        self.plan = Some(plan);
        Some(Form::LeafPairs(Cells::Levels))
    }

    /// Runs the search of `form` (the binning prepared) into `out`, on up to `threads`
    /// threads, keeping the pairs within their `cutoffs` if given. Returns whether the
    /// destination stopped it, and the bytes of its scratch.
    pub fn run<D: Destination>(
        &mut self,
        form: Form,
        options: &Options,
        cutoffs: Option<&CutoffRule>,
        threads: usize,
        out: &mut D,
    ) -> (ControlFlow<()>, usize) {
        let b = &self.binning;
        let rule = PairRule::of(b.wrapped.len(), options, cutoffs);
        match form {
            Form::BruteForce => (search_all_pairs(b, &mut rule.sink(out)), 0),
            Form::LeafPairs(Cells::Levels) => {
                let plan = self.plan.expect("prepare planned the levels");
                let (levels, morton, reach, level) = (&mut self.levels, &self.morton, &self.reach, &self.point_level);
                let owned = rule.owned;
                let cutoffs = cutoffs.expect("levels are planned for cutoffs per pair");
                levels.build(b, morton, plan, cutoffs, reach, level, owned, threads > 1);
                let rule = rule.with_sorted(self.levels.sorted_cutoffs());
                leaf_pairs(b, &self.levels, rule, threads, &mut self.neighborhoods, &mut self.parallel, out)
            }
            Form::PerParticle(Cells::Levels) => unreachable!("levels are planned for leaf pairs only"),
            Form::PerParticle(Cells::Octree) => {
                self.tree_chains.reset(b.dims);
                (search_per_particle(b, &mut self.tree_chains, &mut self.next, &mut rule.sink(out)), 0)
            }
            Form::PerParticle(Cells::Grid(cells)) => {
                self.grid_chains.reset(b, cells);
                (search_per_particle(b, &mut self.grid_chains, &mut self.next, &mut rule.sink(out)), 0)
            }
            Form::LeafPairs(Cells::Octree) => {
                self.octree.build(b, &self.morton, threads > 1);
                leaf_pairs(b, &self.octree, rule, threads, &mut self.neighborhoods, &mut self.parallel, out)
            }
            Form::LeafPairs(Cells::Grid(cells)) => {
                self.grid.build(b, cells, threads > 1);
                leaf_pairs(b, &self.grid, rule, threads, &mut self.neighborhoods, &mut self.parallel, out)
            }
        }
    }

    /// (cell_bytes, bytes of the structure and its per-point arrays) of the search that ran.
    fn structure_bytes(&self, form: Form) -> (usize, usize) {
        match form {
            Form::BruteForce => (0, 0),
            // The octree is built from the Morton sort of `prepare`; a grid holds the sort's
            // scratch only where it could not count its merge (or an earlier call sorted).
            Form::LeafPairs(Cells::Octree) => {
                (self.octree.cell_bytes(), self.octree.search_bytes() + self.morton.bytes())
            }
            Form::LeafPairs(Cells::Grid(_)) => (self.grid.cell_bytes(), self.grid.search_bytes() + self.morton.bytes()),
            Form::LeafPairs(Cells::Levels) => (
                self.levels.cell_bytes(),
                self.levels.search_bytes()
                    + self.morton.bytes()
                    + vec_bytes(&self.reach)
                    + vec_bytes(&self.point_level),
            ),
            Form::PerParticle(Cells::Octree | Cells::Levels) => {
                let cells = self.tree_chains.bytes();
                (cells, cells + vec_bytes(&self.next))
            }
            Form::PerParticle(Cells::Grid(_)) => {
                let cells = self.grid_chains.bytes();
                (cells, cells + vec_bytes(&self.next))
            }
        }
    }
}

/// The leaf-pair search of a built leaf set into `out`: over chunks of leaves in parallel
/// when threads are allowed, there are enough points and `out` takes chunks, else in order on
/// the calling thread. Returns whether `out` stopped it, and the bytes of its scratch.
fn leaf_pairs<L: LeafSet, D: Destination>(
    binning: &Binning,
    set: &L,
    rule: PairRule,
    threads: usize,
    neighborhoods: &mut Vec<Neighborhood>,
    parallel: &mut Parallel,
    out: &mut D,
) -> (ControlFlow<()>, usize) {
    let points = binning.wrapped.len();
    if neighborhoods.is_empty() {
        neighborhoods.push(Neighborhood::default());
    }
    if threads > 1 && points >= PARALLEL_POINTS {
        if let Some(buffers) = out.buffers() {
            let per_chunk = parallel.chunk_items(LEAF_CHUNKS, buffers.wanted);
            let ranges = leaf_chunks(&set.sorted().start, points, per_chunk);
            let work = |range: &Range<usize>, neighborhood: &mut Neighborhood, buffer: &mut PairBuffers| {
                let _ = search_leaves(binning, set, rule.owned, range.clone(), neighborhood, &mut rule.sink(buffer));
            };
            parallel.run_chunks((LEAF_CHUNKS, points), &ranges, neighborhoods, buffers, work);
            let scratch = parallel.chunk_bytes()
                + neighborhoods.iter().map(Neighborhood::bytes).sum::<usize>()
                + vec_bytes(neighborhoods);

            return (ControlFlow::Continue(()), scratch);
        }
    }
    let flow = search_leaves(binning, set, rule.owned, 0..set.leaves(), &mut neighborhoods[0], &mut rule.sink(out));
    (flow, vec_bytes(neighborhoods) + neighborhoods[0].bytes())
}

/// The first rule of [`Algorithm::Auto`], on the binned input: the brute force when it tests
/// few enough pairs (of every image the stencil could reach).
fn auto_brute_force(binning: &Binning) -> bool {
    let n = binning.wrapped.len() as f64;
    let basis = binning.basis();
    let images: f64 =
        (0..3).map(|k| if basis.periodic[k] { 2.0 * binning.reach[k] as f64 + 3.0 } else { 1.0 }).product();
    n * n * images <= AUTO_BRUTE_FORCE_WORK
}

/// The second rule of [`Algorithm::Auto`]: the dense grid when its cells are few per point
/// and the leaves merged by fewer than `AUTO_OCTREE_MERGED` levels, else the octree.
fn auto_cells(binning: &Binning, merged: usize) -> Cells {
    match few_grid_cells(binning) {
        Some(cells) if merged < AUTO_OCTREE_MERGED => Cells::Grid(cells),
        _ => Cells::Octree,
    }
}

/// The grid's cell count when it has at most `AUTO_GRID_CELLS_PER_POINT` cells per point: AUTO
/// may pick it, and its merge is decided on counts per cell (`Grid::sparse_levels`).
fn few_grid_cells(binning: &Binning) -> Option<usize> {
    let n = binning.wrapped.len() as f64;
    grid_cells(binning).ok().filter(|&cells| cells as f64 <= AUTO_GRID_CELLS_PER_POINT * n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cutoffs::PairCutoffs;
    use crate::search::leaf_pairs::LeafTests;

    /// Points spread at random over `side`^3 from a fixed seed, and a sixth as many again in
    /// a dense cube of side 2.4 at its centre, which keeps the gas's leaves from merging:
    /// sparse leaves and full ones in one search.
    fn spread(n: usize, side: f64, seed: u64) -> Vec<[f64; 3]> {
        let mut random = crate::test_random::unit_random(seed);
        let mut points: Vec<[f64; 3]> = (0..n).map(|_| [0; 3].map(|_| random() * side)).collect();
        points.extend((0..n / 6).map(|_| [0; 3].map(|_| side / 2.0 + 0.05 + 2.4 * random())));
        points
    }

    /// One row of a list: i, j, shift, and the bits of the distance and of the vector.
    type Row = (u32, u32, [i32; 3], u64, [u64; 3]);
    /// A system: its name, points, box, options, radii per point.
    type Case<'a> = (&'a str, Vec<[f64; 3]>, SimulationBox, Options, Option<&'a [f64]>);

    /// Every column of a list, as bits, row for row.
    fn bits(list: &NeighborList) -> Vec<Row> {
        (0..list.len())
            .map(|k| {
                let [i, j] = list.pairs()[k];
                let shift = list.shifts().map_or([0; 3], |s| s[k]);
                (i, j, shift, list.distances().unwrap()[k].to_bits(), list.vectors().unwrap()[k].map(f64::to_bits))
            })
            .collect()
    }

    /// Every way of testing a leaf gives the list that gathering its candidates gives, row
    /// for row and bit for bit: sparse leaves tested where their points lie (`direct_leaf`),
    /// wide ones against their neighbours' boxes first (`leaf_against_boxes`), and the choice
    /// of the search. On a periodic gas, a thin one (pairs through periodic faces), an open one
    /// with ghosts, a triclinic one periodic on two axes, and radii per point (leaves at
    /// several levels).
    #[test]
    fn every_way_of_testing_a_leaf_gives_the_gathered_list() {
        let radii: Vec<f64> = (0..3500).map(|k| 0.4 + 0.8 * ((k * 37 % 101) as f64 / 101.0)).collect();
        let cases: [Case; 5] = [
            ("gas", spread(3000, 200.0, 1), SimulationBox::cubic(200.0), Options::new(2.5), None),
            // Thin: most pairs cross the z faces.
            (
                "thin gas",
                spread(1500, 200.0, 2).into_iter().map(|p| [p[0], p[1], p[2] / 20.0]).collect(),
                SimulationBox::new([[200.0, 0.0, 0.0], [0.0, 200.0, 0.0], [0.0, 0.0, 10.0]], [true; 3]),
                Options::new(2.5),
                None,
            ),
            ("open gas, ghosts", spread(3000, 200.0, 3), SimulationBox::open(), Options::new(2.5).ghosts(1000), None),
            (
                "tilted",
                // Without the dense cube, whose leaf would keep these from merging.
                spread(2000, 150.0, 4)[..2000].to_vec(),
                SimulationBox::new([[150.0, 0.0, 0.0], [27.0, 150.0, 0.0], [-13.0, 25.0, 150.0]], [true, false, true]),
                Options::new(2.5),
                None,
            ),
            ("radii", spread(3000, 200.0, 5), SimulationBox::cubic(200.0), Options::new(2.4), Some(&radii)),
        ];
        let mut in_place = [0; 2];
        for (name, points, simbox, options, radii) in cases {
            for algorithm in [Algorithm::Octree, Algorithm::Grid] {
                for full in [false, true] {
                    let options = options
                        .algorithm(algorithm)
                        .full(full)
                        .return_distances(true)
                        .return_vectors(true)
                        .n_threads(1);
                    let rule = radii.map(|r| CutoffRule::new(PairCutoffs::Radii(r), points.len(), false).unwrap());
                    let mut lists = Vec::new();
                    let ways = [Some(LeafTests::Gathered), Some(LeafTests::InPlace), Some(LeafTests::Boxes), None];
                    for forced in ways {
                        let mut search = DirectSearch::default();
                        let mut neighborhood = Neighborhood::default();
                        neighborhood.forced = forced;
                        search.neighborhoods.push(neighborhood);
                        let mut list = NeighborList::default();
                        search.search_into(&points, &simbox, &options, rule.as_ref(), &mut list).unwrap();
                        let count = |f: fn(&Neighborhood) -> u64| search.neighborhoods.iter().map(f).sum::<u64>();
                        let (direct, boxes) = (count(|n| n.direct_leaves), count(|n| n.box_leaves));
                        let name = format!("{name} {algorithm:?} full {full} {forced:?}");
                        match forced {
                            Some(LeafTests::Gathered) => assert_eq!(direct + boxes, 0, "{name}: leaves not gathered"),
                            // In place where the leaf and its neighbours fit one block: in
                            // some cases of each algorithm (not where the leaves merge most).
                            Some(LeafTests::InPlace) => {
                                assert_eq!(boxes, 0, "{name}: {boxes} leaves against boxes");
                                in_place[(algorithm == Algorithm::Grid) as usize] += direct;
                            }
                            // Only the octree's merged leaves are wide, and radii keep the leaves
                            // at several levels.
                            Some(LeafTests::Boxes) => assert_eq!(
                                boxes > 0,
                                algorithm == Algorithm::Octree && radii.is_none(),
                                "{name}: {boxes} leaves against boxes"
                            ),
                            None => {}
                        }
                        lists.push(bits(&list));
                    }
                    assert!(!lists[0].is_empty(), "{name}: pairs");
                    for (list, forced) in lists.iter().zip(ways) {
                        assert!(*list == lists[0], "{name} {algorithm:?} full {full} {forced:?}: the lists differ");
                    }
                }
            }
        }
        assert!(in_place.iter().all(|&d| d > 0), "leaves tested in place, octree and grid: {in_place:?}");
    }
}
