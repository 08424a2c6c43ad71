//! The state a caller keeps between searches: the direct search, the list, and the Verlet
//! candidates.

use crate::direct_search::DirectSearch;
use crate::error::Error;
use crate::geometry::simulation_box::SimulationBox;
use crate::options::Options;
use crate::output::layout::arrange;
use crate::output::list::{NeighborList, Pair, VisitorSink};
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
        let filled = if options.skin == 0.0 {
            self.verlet = Verlet::default();
            let filled = self.direct.search_into(points, simbox, options, &mut self.list);
            if filled.is_ok() {
                self.builds += 1;
                self.list.rebuilt = true;
            }
            filled
        } else {
            self.update_candidates(points, simbox, options).and_then(|rebuilt| {
                self.verlet.filter_into_list(points, options, rebuilt, &mut self.direct.parallel, &mut self.list)
            })
        };
        if let Err(error) = filled {
            if matches!(error, Error::TooManyPairs { .. } | Error::OutOfMemory { .. }) {
                // The rows were emptied while being filled: so is the per-atom form.
                self.list.offsets.clear();
                self.list.neighbors.clear();
            }
            return Err(error);
        }
        arrange(&mut self.list, options.layout, points.len(), options.return_shifts)?;
        Ok(&self.list)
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
        let mut sink = VisitorSink { full: options.full, visit };
        if options.skin != 0.0 {
            self.update_candidates(points, simbox, options)?;
            return Ok(self.verlet.filter(points, options, 0..self.verlet.len(), &mut sink));
        }
        let form = self.direct.prepare(points, simbox, options)?;
        self.builds += 1;
        Ok(self.direct.run(form, options, 1, &mut sink).0)
    }

    /// Brings the Verlet candidates up to date, searching at cutoff + skin when a build is
    /// due. Returns whether it built.
    fn update_candidates(
        &mut self,
        points: &[[f64; 3]],
        simbox: &SimulationBox,
        options: &Options,
    ) -> Result<bool, Error> {
        let direct = &mut self.direct;
        let rebuilt =
            self.verlet.update(points, simbox, options, |o, list| direct.search_into(points, simbox, o, list))?;
        self.builds += rebuilt as u64;
        Ok(rebuilt)
    }
}
