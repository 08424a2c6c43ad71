//! The C ABI of octocell: thin `extern "C"` shims over the Rust API, no algorithm.
//!
//! Every entry point runs inside a panic boundary, checks its pointers, and writes its outputs
//! only on success: on failure the caller's list keeps what an earlier call put there.
#![allow(non_camel_case_types)]
#![allow(clippy::missing_safety_doc)] // the safety contract of each function is in its doc comment

use octocell_core::{Algorithm, Error, NeighborSearch, Options, SimulationBox, Traversal};
use std::cell::RefCell;
use std::ffi::{c_char, c_void, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

/// Result of every fallible call. `OCTOCELL_OK` is 0; each failure kind has its own code and
/// `octocell_last_error()` gives the message of the last failure on the calling thread.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum octocell_status {
    /// Success.
    OCTOCELL_OK = 0,
    /// A required pointer argument is NULL.
    OCTOCELL_NULL_POINTER = 1,
    /// The cutoff is NaN, infinite, zero or negative.
    OCTOCELL_INVALID_CUTOFF = 2,
    /// A coordinate is NaN or infinite.
    OCTOCELL_NON_FINITE_POSITION = 3,
    /// A periodic box row has a NaN or infinite entry.
    OCTOCELL_NON_FINITE_BOX = 4,
    /// The periodic rows of the box are singular (relative volume below 1e-10).
    OCTOCELL_SINGULAR_BOX = 5,
    /// More points than 32-bit indices address, or a size that cannot be allocated.
    OCTOCELL_TOO_MANY_POINTS = 6,
    /// The points span more than 2^31 leaves along one axis.
    OCTOCELL_EXTENT_TOO_LARGE = 7,
    /// A point lies more than 1e9 periods outside the box.
    OCTOCELL_FAR_OUTSIDE_BOX = 8,
    /// The dense grid would need more than 2^28 cells (use OCTOCELL_OCTREE).
    OCTOCELL_GRID_TOO_LARGE = 9,
    /// The cutoff is so much larger than the box that over 1e6 images per leaf would be visited.
    OCTOCELL_TOO_MANY_IMAGES = 10,
    /// An options field has a value outside its enumeration.
    OCTOCELL_INVALID_OPTION = 11,
    /// An internal error (a caught panic): please report it.
    OCTOCELL_INTERNAL_ERROR = 12,
    /// The Verlet skin is NaN, infinite or negative.
    OCTOCELL_INVALID_SKIN = 13,
    /// More ghosts than points, or ghosts with a periodic axis.
    OCTOCELL_INVALID_GHOSTS = 14,
}

/// Which search runs. All return the same pairs.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum octocell_algorithm {
    /// The one expected fastest, by the rule of the Rust crate's `Algorithm::Auto` (brute
    /// force for a handful of points, the grid for dense systems, the octree otherwise).
    OCTOCELL_AUTO = 0,
    /// The octree linked-list cell list of Ryu (2013): memory follows the points.
    OCTOCELL_OCTREE = 1,
    /// The dense uniform grid: memory follows the box volume.
    OCTOCELL_GRID = 2,
    /// All pairs: the oracle.
    OCTOCELL_BRUTE_FORCE = 3,
}

/// How the octree and the grid walk their cells.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum octocell_traversal {
    /// Points sorted by leaf, leaf against leaf over a half stencil (fast; default).
    OCTOCELL_LEAF_PAIRS = 0,
    /// The paper's literal per-point Algorithm 1 with `next` chains (single-threaded).
    OCTOCELL_PER_PARTICLE = 1,
}

/// Options of a search. Always start from `octocell_options_default(cutoff)`: fields may be
/// added at the end in later versions.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct octocell_options {
    /// Pairs closer than this are returned.
    pub cutoff: f64,
    /// Default false: a half list (one of (i, j, S), (j, i, -S)); true: both.
    pub full: bool,
    /// Default false: r < cutoff; true: r <= cutoff (LAMMPS's list building test).
    pub inclusive: bool,
    /// Default OCTOCELL_AUTO.
    pub algorithm: octocell_algorithm,
    /// Default true.
    pub return_shifts: bool,
    /// Default false.
    pub return_distances: bool,
    /// Default false.
    pub return_vectors: bool,
    /// 0 = all cores (default), 1 = the calling thread only.
    pub n_threads: u32,
    /// Default OCTOCELL_LEAF_PAIRS.
    pub traversal: octocell_traversal,
    /// Verlet skin, default 0 (every call searches afresh). With a skin > 0, a list passed to
    /// `octocell_neighbors` again keeps candidate pairs found at cutoff + skin and, while the
    /// two largest displacements since they were found add up to at most the skin, only
    /// filters them at the cutoff: every call still returns exactly the pairs within the
    /// cutoff at the positions given. A different box, point count, cutoff, skin, algorithm
    /// or traversal forces a new search, and so does wrapping a point into the box (positions
    /// are compared as given). `octocell_rebuild_count` tells how many searches ran.
    pub skin: f64,
    /// Leaves of side cutoff / leaf_divisions, 1 to 4 (default 1, the paper's r_e; 2 is
    /// LAMMPS's default bin of half the cutoff). Other values: OCTOCELL_INVALID_OPTION.
    pub leaf_divisions: u32,
    /// Ghost atoms of a domain-decomposed code (default 0): the last `ghosts` points are
    /// copies of atoms owned by other processes, periodic images included, and `periodic`
    /// must be all false (else OCTOCELL_INVALID_GHOSTS). Ghost-ghost pairs are never
    /// returned; owned-ghost pairs come as (owned, ghost). A full list holds both
    /// orientations of every pair, so skip i >= n_points - ghosts for per-owned-atom lists.
    pub ghosts: usize,
    /// With ghosts, default false: every owned-ghost pair (LAMMPS's `newton off`: each process
    /// computes the pairs across its boundary). True (`newton on`): only the owned-ghost pairs
    /// whose vector r = x_ghost - x_owned is positive in (z, y, x) order: r_z > 0, or r_z = 0
    /// and r_y > 0, or r_z = r_y = 0 and r_x > 0. The other process sees -r, so the union over
    /// processes holds each pair once (coincident owned and ghost points are kept by neither).
    pub newton: bool,
}

/// A neighbour list. Zero-initialise before first use (`octocell_neighbor_list list = {0};`),
/// pass it to `octocell_neighbors` as often as needed (its buffers are reused), release it with
/// `octocell_neighbor_list_free`. Its arrays belong to the library and stay valid until the
/// next successful `octocell_neighbors` or `octocell_neighbor_list_free` on the same list.
#[repr(C)]
#[derive(Debug)]
pub struct octocell_neighbor_list {
    /// Number of pairs.
    pub length: usize,
    /// 2 * length indices: i0, j0, i1, j1, ... (uint32_t: at most 2^32 - 2 points).
    pub pairs: *const u32,
    /// 3 * length shifts S, or NULL if not requested: r_ij = x_j - x_i + S . box.
    pub shifts: *const i32,
    /// length distances |r_ij|, or NULL if not requested.
    pub distances: *const f64,
    /// 3 * length vectors r_ij, or NULL if not requested.
    pub vectors: *const f64,
    /// Peak bytes of the part of the search that follows space (tree nodes, leaf tables or
    /// grid cells), counted from the allocations.
    pub cell_bytes: usize,
    /// Peak bytes of everything the search held, output arrays excluded.
    pub search_bytes: usize,
    /// Library-owned state; NULL before the first successful call.
    pub opaque: *mut c_void,
}

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn fail(status: octocell_status, message: String) -> octocell_status {
    let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
    LAST_ERROR.with(|e| *e.borrow_mut() = message);
    status
}

fn status_of(error: &Error) -> octocell_status {
    use octocell_status::*;
    match error {
        Error::NonFinitePosition { .. } => OCTOCELL_NON_FINITE_POSITION,
        Error::InvalidCutoff(_) => OCTOCELL_INVALID_CUTOFF,
        Error::InvalidSkin(_) => OCTOCELL_INVALID_SKIN,
        Error::InvalidLeafDivisions(_) => OCTOCELL_INVALID_OPTION,
        Error::TooManyGhosts { .. } | Error::GhostsInPeriodicBox => OCTOCELL_INVALID_GHOSTS,
        Error::NonFiniteBox { .. } => OCTOCELL_NON_FINITE_BOX,
        Error::SingularBox { .. } => OCTOCELL_SINGULAR_BOX,
        Error::TooManyPoints(_) => OCTOCELL_TOO_MANY_POINTS,
        Error::ExtentTooLarge { .. } => OCTOCELL_EXTENT_TOO_LARGE,
        Error::FarOutsideBox { .. } => OCTOCELL_FAR_OUTSIDE_BOX,
        Error::GridTooLarge { .. } => OCTOCELL_GRID_TOO_LARGE,
        Error::TooManyImages { .. } => OCTOCELL_TOO_MANY_IMAGES,
    }
}

/// Runs `body` inside the panic boundary; a panic becomes OCTOCELL_INTERNAL_ERROR.
fn guarded(body: impl FnOnce() -> octocell_status) -> octocell_status {
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(status) => status,
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            fail(octocell_status::OCTOCELL_INTERNAL_ERROR, format!("internal error (please report): {what}"))
        }
    }
}

/// The default options for a cutoff: half list, strict r < cutoff, OCTOCELL_AUTO, shifts
/// only, all cores, leaf-pair traversal. Never fails (a bad cutoff is reported by
/// `octocell_neighbors`).
#[no_mangle]
pub extern "C" fn octocell_options_default(cutoff: f64) -> octocell_options {
    octocell_options {
        cutoff,
        full: false,
        inclusive: false,
        algorithm: octocell_algorithm::OCTOCELL_AUTO,
        return_shifts: true,
        return_distances: false,
        return_vectors: false,
        n_threads: 0,
        traversal: octocell_traversal::OCTOCELL_LEAF_PAIRS,
        skin: 0.0,
        leaf_divisions: 1,
        ghosts: 0,
        newton: false,
    }
}

/// Reads an enum field as its integer so that a value outside the enumeration is reported
/// instead of being undefined behaviour.
unsafe fn raw_enum<T>(field: *const T) -> u32 {
    ptr::read_unaligned(field as *const u32)
}

/// Checks and converts the C arguments. Returns borrowed points and the Rust box and options.
unsafe fn convert<'a>(
    points: *const f64,
    n_points: usize,
    box_rows: *const f64,
    periodic: *const bool,
    options: *const octocell_options,
) -> Result<(&'a [[f64; 3]], SimulationBox, Options), octocell_status> {
    use octocell_status::*;
    if options.is_null() {
        return Err(fail(OCTOCELL_NULL_POINTER, "options is NULL".into()));
    }
    if points.is_null() && n_points > 0 {
        return Err(fail(OCTOCELL_NULL_POINTER, format!("points is NULL but n_points is {n_points}")));
    }
    if n_points > isize::MAX as usize / 24 {
        return Err(fail(OCTOCELL_TOO_MANY_POINTS, format!("n_points {n_points} is larger than memory can hold")));
    }
    let periodic = if periodic.is_null() { [false; 3] } else { [*periodic, *periodic.add(1), *periodic.add(2)] };
    let mut rows = [[0.0; 3]; 3];
    if periodic.iter().any(|&p| p) {
        if box_rows.is_null() {
            return Err(fail(OCTOCELL_NULL_POINTER, "box is NULL but an axis is periodic".into()));
        }
        for (k, row) in rows.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = *box_rows.add(3 * k + c);
            }
        }
    }
    let o = &*options;
    let algorithm = match raw_enum(&o.algorithm) {
        0 => Algorithm::Auto,
        1 => Algorithm::Octree,
        2 => Algorithm::Grid,
        3 => Algorithm::BruteForce,
        other => {
            return Err(fail(
                OCTOCELL_INVALID_OPTION,
                format!("options.algorithm {other} is not an octocell_algorithm (0-3)"),
            ))
        }
    };
    let traversal = match raw_enum(&o.traversal) {
        0 => Traversal::LeafPairs,
        1 => Traversal::PerParticle,
        other => {
            return Err(fail(
                OCTOCELL_INVALID_OPTION,
                format!("options.traversal {other} is not an octocell_traversal (0-1)"),
            ))
        }
    };
    let options = Options {
        cutoff: o.cutoff,
        full: o.full,
        inclusive: o.inclusive,
        algorithm,
        return_shifts: o.return_shifts,
        return_distances: o.return_distances,
        return_vectors: o.return_vectors,
        n_threads: o.n_threads as usize,
        traversal,
        skin: o.skin,
        leaf_divisions: o.leaf_divisions,
        ghosts: o.ghosts,
        newton: o.newton,
    };
    let points: &[[f64; 3]] =
        if n_points == 0 { &[] } else { std::slice::from_raw_parts(points as *const [f64; 3], n_points) };
    Ok((points, SimulationBox::new(rows, periodic), options))
}

/// Finds every pair closer than `options->cutoff`.
///
/// - `points`: `n_points` x 3 doubles, row-major (may be NULL when `n_points` is 0). Any
///   position is accepted: periodic axes wrap internally, open axes extend anywhere.
/// - `box`: 3 x 3 doubles, row k the k-th cell vector; read only when an axis is periodic
///   (may be NULL otherwise). Rows of open axes are ignored.
/// - `periodic`: 3 bools, or NULL for no periodic axis.
/// - `options`: from `octocell_options_default`, then adjusted.
/// - `list`: zero-initialised before the first call, then reused.
///
/// Returns OCTOCELL_OK, or a status naming the failure with the message in
/// `octocell_last_error()`. On failure nothing is written to `list`: a list from an earlier call
/// stays valid. The library owns the arrays of `list`; the caller must not free them.
#[no_mangle]
pub unsafe extern "C" fn octocell_neighbors(
    points: *const f64,
    n_points: usize,
    r#box: *const f64,
    periodic: *const bool,
    options: *const octocell_options,
    list: *mut octocell_neighbor_list,
) -> octocell_status {
    guarded(|| {
        if list.is_null() {
            return fail(octocell_status::OCTOCELL_NULL_POINTER, "list is NULL".into());
        }
        let (points, simbox, options) = match convert(points, n_points, r#box, periodic, options) {
            Ok(v) => v,
            Err(status) => return status,
        };
        let list = &mut *list;
        // A first call creates the state, kept only if the call succeeds.
        let mut fresh: Option<Box<NeighborSearch>> = None;
        let search: &mut NeighborSearch = if list.opaque.is_null() {
            fresh.insert(Box::new(NeighborSearch::new()))
        } else {
            &mut *(list.opaque as *mut NeighborSearch)
        };
        match search.compute(points, &simbox, &options) {
            Ok(result) => {
                list.length = result.len();
                list.pairs = result.pairs().as_ptr() as *const u32;
                list.shifts = result.shifts().map_or(ptr::null(), |s| s.as_ptr() as *const i32);
                list.distances = result.distances().map_or(ptr::null(), |d| d.as_ptr());
                list.vectors = result.vectors().map_or(ptr::null(), |v| v.as_ptr() as *const f64);
                list.cell_bytes = result.cell_bytes();
                list.search_bytes = result.search_bytes();
                if let Some(state) = fresh {
                    list.opaque = Box::into_raw(state) as *mut c_void;
                }
                octocell_status::OCTOCELL_OK
            }
            Err(error) => fail(status_of(&error), error.to_string()),
        }
    })
}

/// Number of cell searches `list` has run since it was zeroed: one per successful
/// `octocell_neighbors` call without a skin, one per rebuild of the Verlet candidates with one.
/// 0 for NULL or a zeroed list.
#[no_mangle]
pub unsafe extern "C" fn octocell_rebuild_count(list: *const octocell_neighbor_list) -> u64 {
    if list.is_null() || (*list).opaque.is_null() {
        return 0;
    }
    (*((*list).opaque as *const NeighborSearch)).builds()
}

/// Called by `octocell_visit_pairs` for each pair: r_ij = x_j - x_i + shift . box is `vector`
/// (3 doubles), `distance2` = |r_ij|^2; `shift` and `vector` are valid during the call only.
/// Return 0 to go on, anything else to stop the search.
pub type octocell_pair_callback = Option<
    unsafe extern "C" fn(
        user_data: *mut c_void,
        i: usize,
        j: usize,
        shift: *const i32,
        vector: *const f64,
        distance2: f64,
    ) -> i32,
>;

/// Calls `callback` for every pair closer than the cutoff without storing a list (both
/// orientations when `options->full`), on the calling thread. Arguments as for
/// `octocell_neighbors`; the `return_*`, `n_threads` and `skin` options are ignored (there is
/// no state kept between calls). `user_data` is
/// passed through untouched. Returns OCTOCELL_OK (also when the callback stopped the search) or
/// a failure status, in which case the callback was never called.
#[no_mangle]
pub unsafe extern "C" fn octocell_visit_pairs(
    points: *const f64,
    n_points: usize,
    r#box: *const f64,
    periodic: *const bool,
    options: *const octocell_options,
    callback: octocell_pair_callback,
    user_data: *mut c_void,
) -> octocell_status {
    guarded(|| {
        let Some(callback) = callback else {
            return fail(octocell_status::OCTOCELL_NULL_POINTER, "callback is NULL".into());
        };
        let (points, simbox, options) = match convert(points, n_points, r#box, periodic, options) {
            Ok(v) => v,
            Err(status) => return status,
        };
        let options = Options { skin: 0.0, ..options };
        let result = NeighborSearch::new().for_each_pair(points, &simbox, &options, |p| {
            let stop = callback(user_data, p.i, p.j, p.shift.as_ptr(), p.vector.as_ptr(), p.distance2);
            if stop == 0 {
                std::ops::ControlFlow::Continue(())
            } else {
                std::ops::ControlFlow::Break(())
            }
        });
        match result {
            Ok(_) => octocell_status::OCTOCELL_OK,
            Err(error) => fail(status_of(&error), error.to_string()),
        }
    })
}

/// Releases the library state of `list` and zeroes it. NULL-safe and idempotent: freeing a
/// zeroed or already freed list does nothing.
#[no_mangle]
pub unsafe extern "C" fn octocell_neighbor_list_free(list: *mut octocell_neighbor_list) {
    let _ = guarded(|| {
        if list.is_null() {
            return octocell_status::OCTOCELL_OK;
        }
        let list = &mut *list;
        if !list.opaque.is_null() {
            drop(Box::from_raw(list.opaque as *mut NeighborSearch));
        }
        *list = octocell_neighbor_list {
            length: 0,
            pairs: ptr::null(),
            shifts: ptr::null(),
            distances: ptr::null(),
            vectors: ptr::null(),
            cell_bytes: 0,
            search_bytes: 0,
            opaque: ptr::null_mut(),
        };
        octocell_status::OCTOCELL_OK
    });
}

/// The message of the last failure on the calling thread ("" if none). The string belongs to
/// the library and stays valid until the next failing call on the same thread.
#[no_mangle]
pub extern "C" fn octocell_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

/// The name of a status ("OCTOCELL_OK", ...), a static string; "unknown status" otherwise.
#[no_mangle]
pub extern "C" fn octocell_status_name(status: octocell_status) -> *const c_char {
    use octocell_status::*;
    let name: &'static [u8] = match status {
        OCTOCELL_OK => b"OCTOCELL_OK\0",
        OCTOCELL_NULL_POINTER => b"OCTOCELL_NULL_POINTER\0",
        OCTOCELL_INVALID_CUTOFF => b"OCTOCELL_INVALID_CUTOFF\0",
        OCTOCELL_NON_FINITE_POSITION => b"OCTOCELL_NON_FINITE_POSITION\0",
        OCTOCELL_NON_FINITE_BOX => b"OCTOCELL_NON_FINITE_BOX\0",
        OCTOCELL_SINGULAR_BOX => b"OCTOCELL_SINGULAR_BOX\0",
        OCTOCELL_TOO_MANY_POINTS => b"OCTOCELL_TOO_MANY_POINTS\0",
        OCTOCELL_EXTENT_TOO_LARGE => b"OCTOCELL_EXTENT_TOO_LARGE\0",
        OCTOCELL_FAR_OUTSIDE_BOX => b"OCTOCELL_FAR_OUTSIDE_BOX\0",
        OCTOCELL_GRID_TOO_LARGE => b"OCTOCELL_GRID_TOO_LARGE\0",
        OCTOCELL_TOO_MANY_IMAGES => b"OCTOCELL_TOO_MANY_IMAGES\0",
        OCTOCELL_INVALID_OPTION => b"OCTOCELL_INVALID_OPTION\0",
        OCTOCELL_INTERNAL_ERROR => b"OCTOCELL_INTERNAL_ERROR\0",
        OCTOCELL_INVALID_SKIN => b"OCTOCELL_INVALID_SKIN\0",
        OCTOCELL_INVALID_GHOSTS => b"OCTOCELL_INVALID_GHOSTS\0",
    };
    name.as_ptr() as *const c_char
}

/// The library version, a static string such as "0.1.0".
#[no_mangle]
pub extern "C" fn octocell_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr() as *const c_char
}
