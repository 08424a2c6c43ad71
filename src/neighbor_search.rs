//! The state a caller keeps between searches: the direct search, the list, and the Verlet
//! candidates.

use crate::cutoffs::{CutoffRule, PairCutoffs};
use crate::direct_search::DirectSearch;
use crate::error::Error;
use crate::geometry::simulation_box::SimulationBox;
use crate::options::Options;
use crate::output::layout::arrange;
use crate::output::list::{NeighborList, Pair, VisitorSink};
use crate::output::parallel::{thread_count, Pool};
use crate::output::verlet::Verlet;
use std::ops::ControlFlow;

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
    direct: DirectSearch,
    list: NeighborList,
    verlet: Verlet,
    builds: u64,
    pool: Pool,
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
    /// dense grid over its cell limit: each a specific [`Error`], and the previous list is left
    /// as it was. [`Error::OutOfMemory`] and [`Error::TooManyPairs`] (over
    /// [`Options::max_pairs`]) are found while the list is being filled: they leave it empty,
    /// and the next call works.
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
        self.compute_rule(points, simbox, options, None)
    }

    /// As [`compute`](Self::compute), with a cutoff per pair: a radius per point or a matrix
    /// of cutoffs per pair of types (see [`PairCutoffs`]). `options.cutoff` is not read: the
    /// cells are built at the largest cutoff of any pair of the points, and each pair found is
    /// kept when within its own. Everything else in `options` applies as it does to a single
    /// cutoff: half and full lists, both tests, the Verlet skin (candidates within c_ij + skin;
    /// other cutoffs than the build's force a build), ghosts and `newton`, layouts, threads.
    ///
    /// # Errors
    /// As [`compute`](Self::compute), and a specific [`Error`] for cutoffs per pair that are
    /// wrong: a radius or matrix entry that is negative, NaN or infinite, a type out of range,
    /// a matrix that is not square or not symmetric, or per-point arrays of another length than
    /// the points. The previous list is then left as it was.
    ///
    /// ```
    /// use octocell::{NeighborSearch, Options, PairCutoffs, SimulationBox};
    /// // Two types: 0-0 pairs within 1.0, 0-1 within 2.0, 1-1 never.
    /// let matrix = [1.0, 2.0, 2.0, 0.0];
    /// let points = [[0.0; 3], [1.5, 0.0, 0.0], [3.0, 0.0, 0.0]];
    /// let cutoffs = PairCutoffs::Types { types: &[1, 0, 1], matrix: &matrix };
    /// let mut search = NeighborSearch::new();
    /// let list = search.compute_with_cutoffs(&points, &SimulationBox::open(), &Options::new(0.0), cutoffs).unwrap();
    /// assert_eq!(list.len(), 2); // 0-1 and 1-2 at 1.5 < 2.0; 0-2 is a 1-1 pair
    /// ```
    pub fn compute_with_cutoffs(
        &mut self,
        points: &[[f64; 3]],
        simbox: &SimulationBox,
        options: &Options,
        cutoffs: PairCutoffs,
    ) -> Result<&NeighborList, Error> {
        let rule = CutoffRule::new(cutoffs, points.len(), options.inclusive)?;
        if rule.largest() == 0.0 {
            self.verlet = Verlet::default();
            self.direct.no_pairs_into(points, simbox, options, &mut self.list)?;
            self.list.rebuilt = true;
            arrange(&mut self.list, options.layout, points.len(), options.return_shifts, options.wide_indices)?;
            return Ok(&self.list);
        }
        self.compute_rule(points, simbox, &options.cutoff(rule.largest()), Some(&rule))
    }

    /// `compute` with the cutoffs per pair of `cutoffs`, if any (`options.cutoff` covers them).
    fn compute_rule(
        &mut self,
        points: &[[f64; 3]],
        simbox: &SimulationBox,
        options: &Options,
        cutoffs: Option<&CutoffRule>,
    ) -> Result<&NeighborList, Error> {
        // The whole call runs on its pool, and its parallel phases split from there.
        let mut pool = std::mem::take(&mut self.pool);
        let filled = pool.run(thread_count(options, points.len()), || self.fill(points, simbox, options, cutoffs));
        self.pool = pool;
        if let Err(error) = filled {
            if matches!(error, Error::TooManyPairs { .. } | Error::OutOfMemory { .. }) {
                // The rows were emptied while being filled: so is the per-atom form.
                self.list.offsets.clear();
                self.list.neighbors.clear();
                self.list.wide_neighbors.clear();
            }
            return Err(error);
        }
        arrange(&mut self.list, options.layout, points.len(), options.return_shifts, options.wide_indices)?;
        Ok(&self.list)
    }

    /// The list of a valid call: a direct search, or the Verlet candidates brought up to date
    /// and filtered.
    fn fill(
        &mut self,
        points: &[[f64; 3]],
        simbox: &SimulationBox,
        options: &Options,
        cutoffs: Option<&CutoffRule>,
    ) -> Result<(), Error> {
        if options.skin == 0.0 {
            self.verlet = Verlet::default();
            let filled = self.direct.search_into(points, simbox, options, cutoffs, &mut self.list);
            if filled.is_ok() {
                self.builds += 1;
                self.list.rebuilt = true;
            }
            filled
        } else {
            self.update_candidates(points, simbox, options, cutoffs).and_then(|rebuilt| {
                let parallel = &mut self.direct.parallel;
                self.verlet.filter_into_list(points, options, cutoffs, rebuilt, parallel, &mut self.list)
            })
        }
    }

    /// Number of times cells were built and searched: once per call without a skin, once per
    /// rebuild of the Verlet candidates with one.
    ///
    /// ```
    /// use octocell::{NeighborSearch, Options, SimulationBox};
    /// let mut search = NeighborSearch::new();
    /// let options = Options::new(2.0).skin(0.5);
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
    /// let flow = NeighborSearch::new()
    ///     .for_each_pair(&points, &SimulationBox::open(), &Options::new(1.2), |p| {
    ///         energy += 1.0 / p.distance2;
    ///         ControlFlow::Continue(())
    ///     })
    ///     .unwrap();
    /// assert!(flow.is_continue());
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
        self.visit_rule(points, simbox, options, None, visit)
    }

    /// As [`for_each_pair`](Self::for_each_pair), with a cutoff per pair, as
    /// [`compute_with_cutoffs`](Self::compute_with_cutoffs) takes them.
    ///
    /// # Errors
    /// As [`compute_with_cutoffs`](Self::compute_with_cutoffs); on error `visit` is never
    /// called.
    ///
    /// ```
    /// use octocell::{NeighborSearch, Options, PairCutoffs, SimulationBox};
    /// use std::ops::ControlFlow;
    /// let points = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    /// let radii = [0.5, 0.6, 0.4];
    /// let mut found = Vec::new();
    /// let flow = NeighborSearch::new()
    ///     .for_each_pair_with_cutoffs(&points, &SimulationBox::open(), &Options::new(0.0), PairCutoffs::Radii(&radii), |p| {
    ///         found.push((p.i, p.j));
    ///         ControlFlow::Continue(())
    ///     })
    ///     .unwrap();
    /// assert!(flow.is_continue());
    /// assert_eq!(found, [(0, 1)]); // 1.0 < 1.1, but 0-2 at 1.0 is not < 0.9
    /// ```
    pub fn for_each_pair_with_cutoffs<F>(
        &mut self,
        points: &[[f64; 3]],
        simbox: &SimulationBox,
        options: &Options,
        cutoffs: PairCutoffs,
        visit: F,
    ) -> Result<ControlFlow<()>, Error>
    where
        F: FnMut(Pair) -> ControlFlow<()>,
    {
        let rule = CutoffRule::new(cutoffs, points.len(), options.inclusive)?;
        if rule.largest() == 0.0 {
            let mut empty = NeighborList::default();
            self.direct.no_pairs_into(points, simbox, options, &mut empty)?;
            return Ok(ControlFlow::Continue(()));
        }
        self.visit_rule(points, simbox, &options.cutoff(rule.largest()), Some(&rule), visit)
    }

    /// `for_each_pair` with the cutoffs per pair of `cutoffs`, if any.
    fn visit_rule<F>(
        &mut self,
        points: &[[f64; 3]],
        simbox: &SimulationBox,
        options: &Options,
        cutoffs: Option<&CutoffRule>,
        visit: F,
    ) -> Result<ControlFlow<()>, Error>
    where
        F: FnMut(Pair) -> ControlFlow<()>,
    {
        let mut sink = VisitorSink { full: options.full, visit };
        if options.skin != 0.0 {
            self.update_candidates(points, simbox, options, cutoffs)?;
            return Ok(self.verlet.filter(points, options, cutoffs, 0..self.verlet.len(), &mut sink));
        }
        let form = self.direct.prepare(points, simbox, options, cutoffs)?;
        self.builds += 1;
        Ok(self.direct.run(form, options, cutoffs, 1, &mut sink).0)
    }

    /// Brings the Verlet candidates up to date, searching at cutoff + skin when a build is
    /// due. Returns whether it built.
    fn update_candidates(
        &mut self,
        points: &[[f64; 3]],
        simbox: &SimulationBox,
        options: &Options,
        cutoffs: Option<&CutoffRule>,
    ) -> Result<bool, Error> {
        let direct = &mut self.direct;
        let rebuilt = self
            .verlet
            .update(points, simbox, options, cutoffs, |o, c, list| direct.search_into(points, simbox, o, c, list))?;
        self.builds += rebuilt as u64;
        Ok(rebuilt)
    }
}
