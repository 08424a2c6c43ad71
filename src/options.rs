//! What a search is asked for.

/// Which search runs. All give the same pairs; they differ in time and memory.
///
/// ```
/// use octocell::{neighbor_list, Algorithm, Options, SimulationBox};
/// let points = [[0.0; 3], [1.0, 0.0, 0.0]];
/// for algorithm in [Algorithm::Octree, Algorithm::Grid, Algorithm::BruteForce] {
///     let list = neighbor_list(&points, &SimulationBox::open(), &Options::new(1.5).algorithm(algorithm)).unwrap();
///     assert_eq!(list.len(), 1);
/// }
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum Algorithm {
    /// Picks the one expected fastest. This is the rule, written here only (the README, the
    /// C header and the Python docs refer to it):
    /// 0. with cutoffs per pair ([`PairCutoffs`](crate::PairCutoffs)) whose reach radii differ by
    ///    a factor 2 or more, and more than 64 points: OCTREE with leaves at several levels
    ///    (docs/levels.md); otherwise the rules below, at the largest pair cutoff;
    /// 1. BRUTE_FORCE when n^2 times the periodic images it would visit is at most 4096 (a
    ///    handful of points: building cells costs more than testing every pair);
    /// 2. GRID when the dense grid has at most 8 cells per point (a dense or moderately dilute
    ///    system: the grid's flat indexing is the cheapest neighbour finding, and its 4-byte
    ///    cells take at most 32 bytes per point, less than the search's sorted copy of the
    ///    points; measured in docs/benchmarks.md: a droplet of 84 cells per point, 19 ms on the
    ///    grid against 10 on the octree), unless the leaves merged by two levels or more (a gas: leaves
    ///    4 or 8 cutoffs wide, where the octree's leaf boxes skip most neighbours; measured with
    ///    scripts/quick_ratios.py: a 100,000 gas, 28.5 ms on the octree against 35.3 on the
    ///    grid; the open floor, merged by one level, 15.0 against 14.0);
    /// 3. OCTREE otherwise (sparse, clustered or huge boxes: memory follows the points).
    ///
    /// The traversal is the one asked for. [`NeighborList::algorithm`](crate::NeighborList::algorithm)
    /// tells which ran.
    #[default]
    Auto,
    /// The octree linked-list cell list of Ryu (2013): memory follows the points.
    Octree,
    /// The dense uniform grid linked-list method, the paper's baseline: memory follows the box.
    Grid,
    /// All pairs and images: the test oracle.
    BruteForce,
}

/// Rule 1 of [`Algorithm::Auto`]: the brute force when n^2 times the images is at most this.
pub(crate) const AUTO_BRUTE_FORCE_WORK: f64 = 4096.0;
/// Rule 0 of [`Algorithm::Auto`]: leaves at several levels for cutoffs per pair above this many
/// points (below, rule 1's brute force may be cheaper).
pub(crate) const AUTO_LEVELS_POINTS: usize = 64;
/// Rule 2 of [`Algorithm::Auto`]: the grid when it has at most this many cells per point.
pub(crate) const AUTO_GRID_CELLS_PER_POINT: f64 = 8.0;
/// Rule 2 of [`Algorithm::Auto`]: the octree when the leaves merged by this many levels.
pub(crate) const AUTO_OCTREE_MERGED: usize = 2;

/// How the octree and the grid walk their cells.
///
/// ```
/// use octocell::{neighbor_list, Algorithm, Options, SimulationBox, Traversal};
/// let o = Options::new(1.5).algorithm(Algorithm::Octree).traversal(Traversal::PerParticle);
/// assert_eq!(neighbor_list(&[[0.0; 3], [1.0; 3]], &SimulationBox::open(), &o).unwrap().len(), 0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum Traversal {
    /// Points sorted by leaf, neighbour leaves found once per leaf, each leaf tested against
    /// itself and its half stencil. The fast form, and the default.
    #[default]
    LeafPairs,
    /// The paper's literal Algorithm 1: points inserted one at a time, chained per leaf through
    /// `next`, each one searching the 26 adjacent leaves (Algorithm 2) for the points inserted
    /// before it. Kept to reproduce the paper's tables. Single-threaded.
    PerParticle,
}

/// How the rows of a list are laid out.
///
/// ```
/// use octocell::{neighbor_list, Layout, Options, SimulationBox};
/// let points = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
/// let o = Options::new(1.2).full(true).layout(Layout::PerAtom);
/// let list = neighbor_list(&points, &SimulationBox::open(), &o).unwrap();
/// assert_eq!(list.offsets().unwrap(), &[0, 2, 3, 4]);
/// assert_eq!(list.neighbors().unwrap(), &[1, 2, 0, 0]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum Layout {
    /// Pairs (i, j) in the order the search found them: the fastest (default).
    #[default]
    Pairs,
    /// Pairs sorted by i, then j, then the shift S (lexicographically). ASE and vesin's
    /// `sorted=True` order by i only, leaving each i's rows in their search's order.
    SortedPairs,
    /// Per atom, LAMMPS's `numneigh` / `firstneigh` shape: the rows of `SortedPairs` without
    /// their i column. The neighbours of point i are rows `offsets[i]..offsets[i + 1]` of
    /// [`neighbors`](crate::NeighborList::neighbors) and of the other columns.
    PerAtom,
}

/// Options of a search. Start from [`Options::new`] and set what differs from the defaults
/// with the setter of the same name as the field (fields will be added: the struct is
/// `non_exhaustive`, so it cannot be written as a literal outside this crate).
///
/// ```
/// use octocell::{Algorithm, Options};
/// let options = Options::new(2.5).full(true).algorithm(Algorithm::Octree);
/// assert!(options.full && options.return_shifts && !options.return_distances);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Options {
    /// Pairs closer than this are returned.
    pub cutoff: f64,
    /// Full list: both (i, j, S) and (j, i, -S). Default false: a half list, one of the two.
    pub full: bool,
    /// Inclusive cutoff test r <= cutoff (LAMMPS's list building). Default false: r < cutoff.
    pub inclusive: bool,
    /// Which search runs.
    pub algorithm: Algorithm,
    /// Return the integer shift S of each pair (default true).
    pub return_shifts: bool,
    /// Return |r_ij| (default false).
    pub return_distances: bool,
    /// Return r_ij = x_j - x_i + S . box (default false).
    pub return_vectors: bool,
    /// Threads: 0 = all cores (rayon's global pool), 1 = the calling thread only. More than
    /// 4 per available core are clamped to 4 per core; fewer than 16,384 points always run on
    /// the calling thread (no pool is started for them).
    pub n_threads: usize,
    /// How the octree and the grid walk their cells.
    pub traversal: Traversal,
    /// Verlet skin (default 0: every call searches afresh). With a skin > 0 a
    /// [`NeighborSearch`](crate::NeighborSearch) builds its candidates at cutoff + skin and,
    /// while the two largest displacements since that build add up to at most the skin, only
    /// filters them at the cutoff: each call still returns exactly the pairs within the cutoff
    /// at the positions given. A different box, point count, cutoff, skin, algorithm,
    /// traversal, leaf division or ghost count forces a build. Displacements are measured on
    /// the positions as given, so a caller that wraps a point into the box forces a build too.
    pub skin: f64,
    /// Leaves of side cutoff / leaf_divisions (1 to 4, default 1: the paper's r_e). With 2,
    /// like LAMMPS's default bins of half the cutoff, a leaf meets 124 neighbours instead of
    /// 26 but the candidates cover 15.6 cutoff^3 instead of 27: fewer distance tests, more
    /// leaves. Not faster here: on a dense liquid of 1,000 points the tests fell from about
    /// 210,000 to 119,000 but the call took 5x as long, each leaf of two points visiting its
    /// 62 half-stencil neighbours (docs/performance.md, tenth stop).
    pub leaf_divisions: u32,
    /// Ghost atoms (default 0): the last `ghosts` points are copies of atoms owned by other
    /// processes of a domain-decomposed code, periodic images included; the box must then be
    /// open on every axis. Ghost-ghost pairs are never returned; owned-ghost pairs come as
    /// (owned, ghost). See [`newton`](Self::newton).
    pub ghosts: usize,
    /// With ghosts: false (default) returns every owned-ghost pair, as each process of a
    /// `newton off` code needs; true returns only those where the ghost lies above the owned
    /// point by [`ghost_is_above`](crate::ghost_is_above), so that the union over processes
    /// holds each pair once (`newton on`). No effect without ghosts.
    pub newton: bool,
    /// Most pairs the list may hold (a full list counts both orientations), like LAMMPS's
    /// `neigh_modify one/page` bound: a search that would return more stops with
    /// [`Error::TooManyPairs`](crate::Error::TooManyPairs) before allocating past it. Default
    /// None: no bound but memory; running out of it is
    /// [`Error::OutOfMemory`](crate::Error::OutOfMemory), never an abort.
    pub max_pairs: Option<usize>,
    /// How the rows are laid out (default [`Layout::Pairs`], in search order). Sorting costs
    /// a radix sort of two counting passes (by j, then by i); the visitor ignores it.
    pub layout: Layout,
    /// Indices of 64 bits (default false: 32 bits, half the bytes). For front ends whose
    /// indices are 64-bit (numpy's intp, vesin's `size_t`): the search writes them as it finds
    /// the rows, where widening a finished list of 32-bit ones is one more pass over memory
    /// (0.8 ms on the 32,768 liquid, a tenth of its search). The list then has
    /// [`wide_pairs`](crate::NeighborList::wide_pairs), or in [`Layout::PerAtom`]
    /// [`wide_neighbors`](crate::NeighborList::wide_neighbors), instead of the 32-bit column.
    pub wide_indices: bool,
}

impl Options {
    /// Defaults for a cutoff: half list, strict test, AUTO, shifts only, all cores, no skin.
    ///
    /// ```
    /// let o = octocell::Options::new(3.0);
    /// assert_eq!(o.cutoff, 3.0);
    /// assert!(!o.full && !o.inclusive);
    /// ```
    pub fn new(cutoff: f64) -> Self {
        Options {
            cutoff,
            full: false,
            inclusive: false,
            algorithm: Algorithm::Auto,
            return_shifts: true,
            return_distances: false,
            return_vectors: false,
            n_threads: 0,
            traversal: Traversal::LeafPairs,
            skin: 0.0,
            leaf_divisions: 1,
            ghosts: 0,
            newton: false,
            max_pairs: None,
            layout: Layout::Pairs,
            wide_indices: false,
        }
    }
}

/// One setter per field: `Options::new(c).full(true)` sets `full`.
macro_rules! setters {
    ($($field:ident: $ty:ty),* $(,)?) => {
        impl Options {
            $(
                #[doc = concat!("Sets [`", stringify!($field), "`](Self::", stringify!($field), ").")]
                #[must_use]
                pub fn $field(mut self, $field: $ty) -> Self {
                    self.$field = $field;
                    self
                }
            )*

            /// Sets [`max_pairs`](Self::max_pairs): a bound, or `None` for none.
            ///
            /// ```
            /// let o = octocell::Options::new(1.0).max_pairs(1000);
            /// assert_eq!(o.max_pairs, Some(1000));
            /// assert_eq!(o.max_pairs(None).max_pairs, None);
            /// ```
            #[must_use]
            pub fn max_pairs(mut self, max_pairs: impl Into<Option<usize>>) -> Self {
                self.max_pairs = max_pairs.into();
                self
            }
        }
    };
}

setters! {
    cutoff: f64,
    full: bool,
    inclusive: bool,
    algorithm: Algorithm,
    return_shifts: bool,
    return_distances: bool,
    return_vectors: bool,
    n_threads: usize,
    traversal: Traversal,
    skin: f64,
    leaf_divisions: u32,
    ghosts: usize,
    newton: bool,
    layout: Layout,
    wide_indices: bool,
}
