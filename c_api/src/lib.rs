//! The C ABI of octocell: thin `extern "C"` shims over the Rust API, no algorithm.
//!
//! Every entry point runs inside a panic boundary, checks its pointers, and writes its outputs
//! only on success: on failure the caller's list keeps what an earlier call put there.
//!
//! Nothing a caller passes is trusted to be a valid Rust value: `bool` fields and the
//! `periodic` array are read as bytes (any non-zero byte is true, as C and Fortran's `.TRUE.`
//! = 0xFF expect), enumerations and the status of `octocell_status_name` as integers, and no
//! Rust reference is formed to the caller's options: each field is read through a raw pointer.
#![allow(non_camel_case_types)]
#![allow(clippy::missing_safety_doc)] // the safety contract of each function is in its doc comment
#![deny(unsafe_op_in_unsafe_fn, clippy::undocumented_unsafe_blocks)]

use octocell_core::{Algorithm, Error, Layout, NeighborSearch, Options, PairCutoffs, SimulationBox, Traversal};
use std::borrow::Cow;
use std::cell::{Cell, RefCell};
use std::ffi::{c_char, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Once;

/// Major version of this header (the `major` of `octocell_version()`).
pub const OCTOCELL_VERSION_MAJOR: u32 = 0;
/// Minor version of this header.
pub const OCTOCELL_VERSION_MINOR: u32 = 2;
/// Patch version of this header.
pub const OCTOCELL_VERSION_PATCH: u32 = 0;

/// The decimal number `digits` (a version component of Cargo.toml), at compile time.
#[allow(dead_code)] // used only by the assertion below, which rustc before 1.87 does not count
const fn decimal(digits: &str) -> u32 {
    let bytes = digits.as_bytes();
    let mut value = 0;
    let mut k = 0;
    while k < bytes.len() {
        value = 10 * value + (bytes[k] - b'0') as u32;
        k += 1;
    }
    value
}
// The header's macros are these constants: a version bump in Cargo.toml that forgets them
// does not compile.
const _: () = assert!(
    OCTOCELL_VERSION_MAJOR == decimal(env!("CARGO_PKG_VERSION_MAJOR"))
        && OCTOCELL_VERSION_MINOR == decimal(env!("CARGO_PKG_VERSION_MINOR"))
        && OCTOCELL_VERSION_PATCH == decimal(env!("CARGO_PKG_VERSION_PATCH")),
    "OCTOCELL_VERSION_* differ from the crate's version"
);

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
    /// The list would hold more than `options.max_pairs` pairs. The list is left empty
    /// (length 0, still valid to reuse or free).
    OCTOCELL_TOO_MANY_PAIRS = 15,
    /// The memory for the list could not be allocated. The list is left empty (length 0,
    /// still valid to reuse or free); the next call may succeed.
    OCTOCELL_OUT_OF_MEMORY = 16,
    /// A periodic box row is so long that its length overflows a double.
    OCTOCELL_BOX_OVERFLOW = 17,
    OCTOCELL_INVALID_CUTOFFS = 18,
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

/// How the rows of a list are laid out.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum octocell_layout {
    /// Pairs (i, j) in the order the search found them: the fastest (default).
    OCTOCELL_PAIRS = 0,
    /// Pairs sorted by i, then j, then the shift S (lexicographically).
    OCTOCELL_SORTED_PAIRS = 1,
    /// Per atom, LAMMPS's `numneigh` / `firstneigh` shape: `offsets` (n_points + 1 values)
    /// and `neighbors` (the j of each row) instead of `pairs`, rows sorted as
    /// OCTOCELL_SORTED_PAIRS. The neighbours of point i are rows `offsets[i]` to
    /// `offsets[i + 1] - 1` of `neighbors`, `shifts`, `distances` and `vectors`.
    OCTOCELL_PER_ATOM = 2,
}

/// Options of a search. Start from `octocell_options_default(cutoff)`, or, in code that may
/// run against a later library of the same soname, `octocell_options_init(&options,
/// sizeof(options), cutoff)`. Later versions add fields after `struct_size` only, and read
/// only the fields that `struct_size` covers. The `bool` fields are read as bytes: any
/// non-zero byte is true (Fortran's `.TRUE.`, 0xFF, too); an enumeration field outside its
/// values is OCTOCELL_INVALID_OPTION.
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
    /// 0 = all cores (default), 1 = the calling thread only; more than 4 threads per core are
    /// clamped to 4 per core, and fewer than 16,384 points always run on the calling thread.
    pub n_threads: u32,
    /// Default OCTOCELL_LEAF_PAIRS.
    pub traversal: octocell_traversal,
    /// Verlet skin, default 0 (every call searches afresh). With a skin > 0, a list passed to
    /// `octocell_neighbors` again keeps candidate pairs found at cutoff + skin and, while the
    /// two largest displacements since they were found add up to at most the skin, only
    /// filters them at the cutoff: every call still returns exactly the pairs within the
    /// cutoff at the positions given. A different box, point count, cutoff, skin, algorithm,
    /// traversal, leaf division or ghost count forces a new search, and so does wrapping a
    /// point into the box (positions are compared as given). `octocell_rebuild_count` tells
    /// how many searches ran.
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
    /// Most pairs the list may hold (a full list counts both orientations), default 0: no
    /// bound but memory. A search that would return more fails with
    /// OCTOCELL_TOO_MANY_PAIRS before allocating past it (LAMMPS's `neigh_modify one/page`).
    pub max_pairs: usize,
    /// Default OCTOCELL_PAIRS (search order).
    pub layout: octocell_layout,
    /// `sizeof(octocell_options)` of the header the caller was compiled with, set by
    /// `octocell_options_default` and `octocell_options_init`. A value this library does not
    /// know (0 from a zeroed struct, or the size of a later version's struct) is
    /// OCTOCELL_INVALID_OPTION.
    pub struct_size: usize,
    /// Default false: indices of 32 bits in `pairs` and `neighbors`. True: of 64 bits, for
    /// callers that index with those (numpy's intp, `size_t`), read through
    /// `octocell_wide_indices`; `pairs` and `neighbors` are then NULL. The search writes them
    /// as it finds the rows: widening the 32-bit list afterwards is one more pass over memory.
    /// Added after `struct_size`: a caller built with an older header gets false.
    pub wide_indices: bool,
}

/// The size of the options struct of this version.
const OPTIONS_SIZE: usize = std::mem::size_of::<octocell_options>();
/// The smallest options struct this library reads: the first version with `struct_size`,
/// which ended there. Calls from code built with that header still work.
const OLDEST_OPTIONS_SIZE: usize = std::mem::offset_of!(octocell_options, struct_size) + std::mem::size_of::<usize>();

/// Whether `size` is the options size of a header this library knows.
fn known_options_size(size: usize) -> bool {
    size == OLDEST_OPTIONS_SIZE || size == OPTIONS_SIZE
}

/// Whether the caller's options of `size` bytes hold the field at `offset` of `bytes` bytes.
fn covers(size: usize, offset: usize, bytes: usize) -> bool {
    offset + bytes <= size
}

/// A neighbour list. Zero-initialise before first use (`octocell_neighbor_list list = {0};`),
/// pass it to `octocell_neighbors` as often as needed (its buffers are reused), release it with
/// `octocell_neighbor_list_free`. Its arrays belong to the library and stay valid until the
/// next successful `octocell_neighbors` or `octocell_neighbor_list_free` on the same list.
/// Cutoffs that differ from pair to pair, for `octocell_neighbors_with_cutoffs` and
/// `octocell_visit_pairs_with_cutoffs`. Give exactly one of:
/// - `radii`: one radius per point (finite, at least 0); a pair counts when its distance is
///   below r_i + r_j (at most r_i + r_j with `inclusive`). `types` and `matrix` are NULL.
/// - `types` and `matrix`: one type per point (0 to `n_types` - 1) and a symmetric
///   `n_types` x `n_types` row-major matrix of finite cutoffs of at least 0; a pair counts
///   when its distance is below matrix[types[i] * n_types + types[j]]. `radii` is NULL.
///
/// A pair cutoff of 0 keeps no pair, in both conventions. The library reads the arrays during
/// the call only.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct octocell_pair_cutoffs {
    pub radii: *const f64,
    pub types: *const u32,
    pub matrix: *const f64,
    pub n_types: usize,
}

#[repr(C)]
#[derive(Debug)]
pub struct octocell_neighbor_list {
    /// Number of pairs.
    pub length: usize,
    /// 2 * length indices: i0, j0, i1, j1, ... (uint32_t: at most 2^32 - 2 points). NULL in
    /// OCTOCELL_PER_ATOM and with `options.wide_indices` (see `octocell_wide_indices`).
    pub pairs: *const u32,
    /// 3 * length shifts S, or NULL if not requested: r_ij = x_j - x_i + S . box.
    pub shifts: *const i32,
    /// length distances |r_ij|, or NULL if not requested.
    pub distances: *const f64,
    /// 3 * length vectors r_ij, or NULL if not requested.
    pub vectors: *const f64,
    /// OCTOCELL_PER_ATOM: n_points + 1 row offsets (`pairs` is then NULL); NULL otherwise.
    pub offsets: *const usize,
    /// OCTOCELL_PER_ATOM: the neighbour j of each of the `length` rows; NULL otherwise, and
    /// with `options.wide_indices` (see `octocell_wide_indices`).
    pub neighbors: *const u32,
    /// Peak bytes of the part of the search that follows space (tree nodes, leaf tables or
    /// grid cells), counted from the allocations.
    pub cell_bytes: usize,
    /// Peak bytes of everything the search held, output arrays excluded.
    pub search_bytes: usize,
    /// Library-owned state; NULL before the first successful call.
    pub opaque: *mut c_void,
}

impl octocell_neighbor_list {
    /// A list before its first use, and after `octocell_neighbor_list_free`.
    const ZEROED: Self = octocell_neighbor_list {
        length: 0,
        pairs: ptr::null(),
        shifts: ptr::null(),
        distances: ptr::null(),
        vectors: ptr::null(),
        offsets: ptr::null(),
        neighbors: ptr::null(),
        cell_bytes: 0,
        search_bytes: 0,
        opaque: ptr::null_mut(),
    };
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
        Error::InvalidCutoff(_) | Error::CutoffOutOfRange(_) => OCTOCELL_INVALID_CUTOFF,
        Error::InvalidSkin(_) | Error::SkinOutOfRange { .. } => OCTOCELL_INVALID_SKIN,
        Error::InvalidLeafDivisions(_) => OCTOCELL_INVALID_OPTION,
        Error::TooManyGhosts { .. } | Error::GhostsInPeriodicBox => OCTOCELL_INVALID_GHOSTS,
        Error::NonFiniteBox { .. } => OCTOCELL_NON_FINITE_BOX,
        Error::BoxOverflow { .. } => OCTOCELL_BOX_OVERFLOW,
        Error::SingularBox { .. } => OCTOCELL_SINGULAR_BOX,
        Error::TooManyPoints(_) => OCTOCELL_TOO_MANY_POINTS,
        Error::ExtentTooLarge { .. } => OCTOCELL_EXTENT_TOO_LARGE,
        Error::FarOutsideBox { .. } => OCTOCELL_FAR_OUTSIDE_BOX,
        Error::GridTooLarge { .. } => OCTOCELL_GRID_TOO_LARGE,
        Error::TooManyImages { .. } => OCTOCELL_TOO_MANY_IMAGES,
        Error::TooManyPairs { .. } => OCTOCELL_TOO_MANY_PAIRS,
        Error::OutOfMemory { .. } => OCTOCELL_OUT_OF_MEMORY,
        Error::InvalidRadius { .. }
        | Error::TypeOutOfRange { .. }
        | Error::CutoffMatrixShape { .. }
        | Error::InvalidPairCutoff { .. }
        | Error::AsymmetricCutoffMatrix { .. }
        | Error::CutoffsLength { .. } => OCTOCELL_INVALID_CUTOFFS,
        // A kind of error the crate added and this ABI has no code for yet.
        _ => OCTOCELL_INTERNAL_ERROR,
    }
}

thread_local! {
    /// Calls of this thread inside the panic boundary.
    static INSIDE: Cell<u32> = const { Cell::new(0) };
    /// Where the last panic inside the boundary on this thread happened.
    static PANIC_AT: RefCell<String> = const { RefCell::new(String::new()) };
}
/// Calls inside the panic boundary on every thread: while there are any, a panic on a rayon
/// worker is taken to be one of ours.
static ACTIVE: AtomicUsize = AtomicUsize::new(0);
static QUIET_HOOK: Once = Once::new();

/// Installs, once, a panic hook that keeps panics inside the boundary off the caller's stderr
/// (they are reported through `octocell_last_error`) and hands every other panic to the hook
/// that was there before.
fn install_quiet_hook() {
    QUIET_HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let here = INSIDE.with(Cell::get) > 0;
            let worker = ACTIVE.load(Ordering::Relaxed) > 0 && rayon::current_thread_index().is_some();
            if here || worker {
                let at = info.location().map(|l| format!(" at {}:{}", l.file(), l.line())).unwrap_or_default();
                PANIC_AT.with(|p| *p.borrow_mut() = at);
            } else {
                previous(info);
            }
        }));
    });
}

/// Runs `body` inside the panic boundary; a panic becomes OCTOCELL_INTERNAL_ERROR, silently,
/// with its message in `octocell_last_error`.
fn guarded(body: impl FnOnce() -> octocell_status) -> octocell_status {
    install_quiet_hook();
    INSIDE.with(|c| c.set(c.get() + 1));
    ACTIVE.fetch_add(1, Ordering::Relaxed);
    PANIC_AT.with(|p| p.borrow_mut().clear());
    let outcome = catch_unwind(AssertUnwindSafe(body));
    ACTIVE.fetch_sub(1, Ordering::Relaxed);
    INSIDE.with(|c| c.set(c.get() - 1));
    match outcome {
        Ok(status) => status,
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            let at = PANIC_AT.with(|p| std::mem::take(&mut *p.borrow_mut()));
            fail(octocell_status::OCTOCELL_INTERNAL_ERROR, format!("internal error (please report): {what}{at}"))
        }
    }
}

/// The default options for a cutoff: half list, strict r < cutoff, OCTOCELL_AUTO, shifts
/// only, all cores, leaf-pair traversal. Never fails (a bad cutoff is reported by
/// `octocell_neighbors`).
#[no_mangle]
pub extern "C" fn octocell_options_default(cutoff: f64) -> octocell_options {
    // The defaults are the Rust crate's, written there only.
    let o = Options::new(cutoff);
    octocell_options {
        cutoff: o.cutoff,
        full: o.full,
        inclusive: o.inclusive,
        algorithm: match o.algorithm {
            Algorithm::Octree => octocell_algorithm::OCTOCELL_OCTREE,
            Algorithm::Grid => octocell_algorithm::OCTOCELL_GRID,
            Algorithm::BruteForce => octocell_algorithm::OCTOCELL_BRUTE_FORCE,
            _ => octocell_algorithm::OCTOCELL_AUTO,
        },
        return_shifts: o.return_shifts,
        return_distances: o.return_distances,
        return_vectors: o.return_vectors,
        n_threads: o.n_threads as u32,
        traversal: match o.traversal {
            Traversal::LeafPairs => octocell_traversal::OCTOCELL_LEAF_PAIRS,
            Traversal::PerParticle => octocell_traversal::OCTOCELL_PER_PARTICLE,
            _ => octocell_traversal::OCTOCELL_LEAF_PAIRS,
        },
        skin: o.skin,
        leaf_divisions: o.leaf_divisions,
        ghosts: o.ghosts,
        newton: o.newton,
        max_pairs: o.max_pairs.unwrap_or(0),
        layout: match o.layout {
            Layout::SortedPairs => octocell_layout::OCTOCELL_SORTED_PAIRS,
            Layout::PerAtom => octocell_layout::OCTOCELL_PER_ATOM,
            _ => octocell_layout::OCTOCELL_PAIRS,
        },
        struct_size: OPTIONS_SIZE,
        wide_indices: o.wide_indices,
    }
}

/// Writes the default options for `cutoff` into the `size` bytes at `options` (pass
/// `sizeof(octocell_options)`) and sets `struct_size` to `size`. The form to use in code that
/// may run against a later library of the same soname: the library writes only the fields
/// the caller's struct has. Returns OCTOCELL_NULL_POINTER for NULL and
/// OCTOCELL_INVALID_OPTION for a size this library does not know (nothing is written then).
#[no_mangle]
pub unsafe extern "C" fn octocell_options_init(
    options: *mut octocell_options,
    size: usize,
    cutoff: f64,
) -> octocell_status {
    if options.is_null() {
        return fail(octocell_status::OCTOCELL_NULL_POINTER, "options is NULL".into());
    }
    if !known_options_size(size) {
        return fail(octocell_status::OCTOCELL_INVALID_OPTION, options_size_message(size));
    }
    let defaults = octocell_options { struct_size: size, ..octocell_options_default(cutoff) };
    // SAFETY: `options` points to `size` writable bytes (the caller's contract) and `size` is
    // at most the size of `defaults`.
    unsafe { ptr::copy_nonoverlapping(ptr::addr_of!(defaults).cast::<u8>(), options.cast::<u8>(), size) };
    octocell_status::OCTOCELL_OK
}

/// Why an options size is refused.
fn options_size_message(size: usize) -> String {
    if size == 0 {
        "options.struct_size is 0: start from octocell_options_default or octocell_options_init".into()
    } else {
        format!(
            "options.struct_size {size} is not a size this library knows ({OLDEST_OPTIONS_SIZE} or {OPTIONS_SIZE} \
             bytes, octocell {}): the program was compiled with another version's header",
            env!("CARGO_PKG_VERSION")
        )
    }
}

/// Reads field `$field` of the caller's `*const octocell_options` as a `$ty`, through a raw
/// pointer: no reference to the struct is formed, so a field holding bytes that are no valid
/// Rust `bool` or enum is read as the integer it is.
macro_rules! field {
    ($options:expr, $field:ident as $ty:ty) => {
        // SAFETY: `$options` is non-null and points to an `octocell_options` (the caller's
        // contract); `$ty` has the size of the field and every bit pattern is a valid `$ty`.
        unsafe { ptr::addr_of!((*$options).$field).cast::<$ty>().read_unaligned() }
    };
}

/// The points, box, options and cutoffs per pair (if any) of a call, in Rust.
struct Converted<'a> {
    points: Cow<'a, [[f64; 3]]>,
    simbox: SimulationBox,
    options: Options,
    cutoffs: Option<CutoffArrays<'a>>,
}

/// Checks and converts the C arguments. Returns the points (borrowed, or copied when they are
/// not aligned to a double), the Rust box and options, and the cutoffs per pair when `cutoffs`
/// is not NULL.
///
/// # Safety
/// Each pointer is NULL or valid for the reads `octocell_neighbors_with_cutoffs` documents.
unsafe fn convert<'a>(
    points: *const f64,
    n_points: usize,
    box_rows: *const f64,
    periodic: *const bool,
    options: *const octocell_options,
    cutoffs: *const octocell_pair_cutoffs,
) -> Result<Converted<'a>, octocell_status> {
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
    let periodic = if periodic.is_null() {
        [false; 3]
    } else {
        // SAFETY: a non-null `periodic` points to 3 bytes (the caller's contract), read as
        // bytes: any non-zero value is true.
        [0, 1, 2].map(|k| unsafe { periodic.cast::<u8>().add(k).read() } != 0)
    };
    let mut rows = [[0.0; 3]; 3];
    if periodic.iter().any(|&p| p) {
        if box_rows.is_null() {
            return Err(fail(OCTOCELL_NULL_POINTER, "box is NULL but an axis is periodic".into()));
        }
        for (k, row) in rows.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                // SAFETY: a non-null `box` points to 9 doubles (the caller's contract).
                *v = unsafe { box_rows.add(3 * k + c).read_unaligned() };
            }
        }
    }
    let size = field!(options, struct_size as usize);
    if !known_options_size(size) {
        return Err(fail(OCTOCELL_INVALID_OPTION, options_size_message(size)));
    }
    let wide_offset = std::mem::offset_of!(octocell_options, wide_indices);
    let wide_indices = covers(size, wide_offset, 1) && field!(options, wide_indices as u8) != 0;
    let flag = |byte: u8| byte != 0;
    let layout = match field!(options, layout as u32) {
        0 => Layout::Pairs,
        1 => Layout::SortedPairs,
        2 => Layout::PerAtom,
        other => {
            return Err(fail(
                OCTOCELL_INVALID_OPTION,
                format!("options.layout {other} is not an octocell_layout (0-2)"),
            ))
        }
    };
    let algorithm = match field!(options, algorithm as u32) {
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
    let traversal = match field!(options, traversal as u32) {
        0 => Traversal::LeafPairs,
        1 => Traversal::PerParticle,
        other => {
            return Err(fail(
                OCTOCELL_INVALID_OPTION,
                format!("options.traversal {other} is not an octocell_traversal (0-1)"),
            ))
        }
    };
    let max_pairs = field!(options, max_pairs as usize);
    let options = Options::new(field!(options, cutoff as f64))
        .full(flag(field!(options, full as u8)))
        .inclusive(flag(field!(options, inclusive as u8)))
        .algorithm(algorithm)
        .return_shifts(flag(field!(options, return_shifts as u8)))
        .return_distances(flag(field!(options, return_distances as u8)))
        .return_vectors(flag(field!(options, return_vectors as u8)))
        .n_threads(field!(options, n_threads as u32) as usize)
        .traversal(traversal)
        .skin(field!(options, skin as f64))
        .leaf_divisions(field!(options, leaf_divisions as u32))
        .ghosts(field!(options, ghosts as usize))
        .newton(flag(field!(options, newton as u8)))
        .max_pairs((max_pairs != 0).then_some(max_pairs))
        .layout(layout)
        .wide_indices(wide_indices);
    let points: Cow<'a, [[f64; 3]]> = if n_points == 0 {
        Cow::Borrowed(&[])
    } else if points.align_offset(std::mem::align_of::<f64>()) != 0 {
        // Misaligned doubles (a packed buffer): copied, since no slice of them can be formed.
        let read = |i: usize| {
            // SAFETY: `points` is non-null and points to 3 * n_points doubles (the caller's
            // contract); i < 3 * n_points.
            unsafe { points.add(i).read_unaligned() }
        };
        Cow::Owned((0..n_points).map(|i| [read(3 * i), read(3 * i + 1), read(3 * i + 2)]).collect())
    } else {
        // SAFETY: `points` is non-null, aligned, and points to 3 * n_points doubles that
        // the caller does not write during the call (its contract); n_points * 24 fits isize.
        Cow::Borrowed(unsafe { std::slice::from_raw_parts(points.cast::<[f64; 3]>(), n_points) })
    };
    // SAFETY: `cutoffs` follows its documented contract.
    let cutoffs = unsafe { pair_cutoffs(cutoffs, n_points) }?;
    Ok(Converted { points, simbox: SimulationBox::new(rows, periodic), options, cutoffs })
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
/// stays valid; except OCTOCELL_TOO_MANY_PAIRS and OCTOCELL_OUT_OF_MEMORY, found while the list
/// is being filled, which leave `list` empty (length 0, arrays valid). The library owns the
/// arrays of `list`; the caller must not free them. Calls on different lists may run at the
/// same time on different threads; calls on one list may not.
#[no_mangle]
pub unsafe extern "C" fn octocell_neighbors(
    points: *const f64,
    n_points: usize,
    r#box: *const f64,
    periodic: *const bool,
    options: *const octocell_options,
    list: *mut octocell_neighbor_list,
) -> octocell_status {
    // SAFETY: the pointers follow the contract documented above.
    guarded(|| unsafe { neighbors(points, n_points, r#box, periodic, options, ptr::null(), list) })
}

/// As `octocell_neighbors`, with a cutoff per pair from `cutoffs` (see
/// `octocell_pair_cutoffs`): `options->cutoff` is not read. The cells are built at the largest
/// cutoff of any pair of the points, and each pair found is kept when within its own. Every
/// other option applies as it does to one cutoff: half and full lists, `inclusive`, the
/// Verlet skin (candidates within c_ij + skin; other cutoffs than the build's force a build),
/// ghosts and `newton`, layouts, threads.
///
/// Returns what `octocell_neighbors` returns, OCTOCELL_NULL_POINTER for a NULL `cutoffs` or a
/// NULL array it needs, and OCTOCELL_INVALID_CUTOFFS for cutoffs that are wrong: both or
/// neither of `radii` and `types` given, a radius or matrix entry that is negative, NaN or
/// infinite, a type out of range, `n_types` 0 or a matrix that is not symmetric. On failure
/// nothing is written to `list`.
#[no_mangle]
pub unsafe extern "C" fn octocell_neighbors_with_cutoffs(
    points: *const f64,
    n_points: usize,
    r#box: *const f64,
    periodic: *const bool,
    options: *const octocell_options,
    cutoffs: *const octocell_pair_cutoffs,
    list: *mut octocell_neighbor_list,
) -> octocell_status {
    guarded(|| {
        if cutoffs.is_null() {
            return fail(octocell_status::OCTOCELL_NULL_POINTER, "cutoffs is NULL".into());
        }
        // SAFETY: the pointers follow the contract documented above.
        unsafe { neighbors(points, n_points, r#box, periodic, options, cutoffs, list) }
    })
}

/// The caller's cutoffs per pair: its arrays borrowed, or copied when they are not aligned.
enum CutoffArrays<'a> {
    Radii(Cow<'a, [f64]>),
    Types(Cow<'a, [u32]>, Cow<'a, [f64]>),
}

impl CutoffArrays<'_> {
    fn get(&self) -> PairCutoffs<'_> {
        match self {
            CutoffArrays::Radii(radii) => PairCutoffs::Radii(radii),
            CutoffArrays::Types(types, matrix) => PairCutoffs::Types { types, matrix },
        }
    }
}

/// Reads the caller's cutoffs per pair for `n_points` points.
///
/// # Safety
/// `cutoffs` is NULL, or points to an `octocell_pair_cutoffs` whose arrays are NULL or valid
/// for the reads its documentation states, unchanged during the call.
unsafe fn pair_cutoffs<'a>(
    cutoffs: *const octocell_pair_cutoffs,
    n_points: usize,
) -> Result<Option<CutoffArrays<'a>>, octocell_status> {
    use octocell_status::*;
    if cutoffs.is_null() {
        return Ok(None);
    }
    // SAFETY: `cutoffs` is non-null and points to the caller's struct of raw pointers and an
    // integer, valid whatever their bits.
    let c = unsafe { cutoffs.read_unaligned() };
    let arrays = match (c.radii.is_null(), c.types.is_null()) {
        (false, true) => {
            if !c.matrix.is_null() {
                return Err(fail(OCTOCELL_INVALID_CUTOFFS, "cutoffs: radii and a matrix are both given".into()));
            }
            // SAFETY: `radii` holds one double per point (the caller's contract).
            CutoffArrays::Radii(unsafe { array(c.radii, n_points) })
        }
        (true, false) => {
            if c.matrix.is_null() {
                return Err(fail(OCTOCELL_NULL_POINTER, "cutoffs: types are given but matrix is NULL".into()));
            }
            let Some(entries) = c.n_types.checked_mul(c.n_types).filter(|&e| e <= isize::MAX as usize / 8) else {
                return Err(fail(OCTOCELL_INVALID_CUTOFFS, format!("cutoffs: n_types {} is too large", c.n_types)));
            };
            // SAFETY: `types` holds one type per point and `matrix` n_types^2 doubles (the
            // caller's contract).
            CutoffArrays::Types(unsafe { array(c.types, n_points) }, unsafe { array(c.matrix, entries) })
        }
        (false, false) => return Err(fail(OCTOCELL_INVALID_CUTOFFS, "cutoffs: give radii or types, not both".into())),
        (true, true) => return Err(fail(OCTOCELL_INVALID_CUTOFFS, "cutoffs: neither radii nor types is given".into())),
    };
    Ok(Some(arrays))
}

/// The `len` values at `data`: borrowed, or copied when `data` is not aligned for `T`.
///
/// # Safety
/// `data` is non-null and points to `len` values of `T` that live through `'a` unchanged;
/// every bit pattern is a valid `T`.
unsafe fn array<'a, T: Copy>(data: *const T, len: usize) -> Cow<'a, [T]> {
    if len == 0 {
        Cow::Borrowed(&[])
    } else if data.align_offset(std::mem::align_of::<T>()) != 0 {
        // SAFETY: the function's contract, read without alignment; k < len.
        Cow::Owned((0..len).map(|k| unsafe { data.add(k).read_unaligned() }).collect())
    } else {
        // SAFETY: the function's contract, and `data` is aligned.
        Cow::Borrowed(unsafe { std::slice::from_raw_parts(data, len) })
    }
}

/// The body of `octocell_neighbors` and `octocell_neighbors_with_cutoffs` (`cutoffs` NULL for
/// one cutoff), inside the caller's panic boundary.
///
/// # Safety
/// The pointers follow the contract of `octocell_neighbors_with_cutoffs`.
unsafe fn neighbors(
    points: *const f64,
    n_points: usize,
    r#box: *const f64,
    periodic: *const bool,
    options: *const octocell_options,
    cutoffs: *const octocell_pair_cutoffs,
    list: *mut octocell_neighbor_list,
) -> octocell_status {
    if list.is_null() {
        return fail(octocell_status::OCTOCELL_NULL_POINTER, "list is NULL".into());
    }
    // SAFETY: the pointers follow the contract documented above.
    let Converted { points, simbox, options, cutoffs } =
        match unsafe { convert(points, n_points, r#box, periodic, options, cutoffs) } {
            Ok(v) => v,
            Err(status) => return status,
        };
    // SAFETY: `list` is non-null and points to a list the caller zeroed or passed back
    // unchanged, used by no other thread during the call; its fields are integers and raw
    // pointers, valid whatever their bits.
    let list = unsafe { &mut *list };
    // A first call creates the state, kept only if the call succeeds.
    let mut fresh: Option<Box<NeighborSearch>> = None;
    let search: &mut NeighborSearch = if list.opaque.is_null() {
        fresh.insert(Box::new(NeighborSearch::new()))
    } else {
        // SAFETY: a non-null `opaque` is the state this library boxed on an earlier call.
        unsafe { &mut *(list.opaque as *mut NeighborSearch) }
    };
    let computed = match &cutoffs {
        None => search.compute(&points, &simbox, &options),
        Some(cutoffs) => search.compute_with_cutoffs(&points, &simbox, &options, cutoffs.get()),
    };
    match computed {
        Ok(result) => {
            point_at(list, result);
            list.cell_bytes = result.cell_bytes();
            list.search_bytes = result.search_bytes();
            if let Some(state) = fresh {
                list.opaque = Box::into_raw(state) as *mut c_void;
            }
            octocell_status::OCTOCELL_OK
        }
        Err(error) => {
            if matches!(error, Error::TooManyPairs { .. } | Error::OutOfMemory { .. }) {
                // The library's buffers were being filled: point the caller at them, empty.
                point_at(list, search.list());
            }
            fail(status_of(&error), error.to_string())
        }
    }
}

/// Points the caller's list at the arrays of `result`.
fn point_at(list: &mut octocell_neighbor_list, result: &octocell_core::NeighborList) {
    list.length = result.len();
    let narrow_pairs = result.layout() != Layout::PerAtom && result.wide_pairs().is_none();
    list.pairs = if narrow_pairs { result.pairs().as_ptr().cast() } else { ptr::null() };
    list.shifts = result.shifts().map_or(ptr::null(), |s| s.as_ptr() as *const i32);
    list.distances = result.distances().map_or(ptr::null(), |d| d.as_ptr());
    list.vectors = result.vectors().map_or(ptr::null(), |v| v.as_ptr() as *const f64);
    list.offsets = result.offsets().map_or(ptr::null(), |o| o.as_ptr());
    list.neighbors = result.neighbors().map_or(ptr::null(), |n| n.as_ptr());
}

/// With `options.wide_indices`, the list's indices as 64-bit integers, owned by the list like
/// its other arrays: in the pair layouts the `2 * length` indices i0, j0, i1, j1, ... (what
/// `pairs` holds otherwise), in OCTOCELL_PER_ATOM the `length` neighbours j (what `neighbors`
/// holds otherwise). NULL for NULL, a zeroed list, or a list searched without wide indices.
#[no_mangle]
pub unsafe extern "C" fn octocell_wide_indices(list: *const octocell_neighbor_list) -> *const u64 {
    if list.is_null() {
        return ptr::null();
    }
    // SAFETY: a non-null `list` points to a list the caller zeroed or got from this library.
    let opaque = unsafe { (*list).opaque };
    if opaque.is_null() {
        return ptr::null();
    }
    // SAFETY: a non-null `opaque` is the state this library boxed.
    let result = unsafe { (*(opaque as *const NeighborSearch)).list() };
    match (result.wide_pairs(), result.wide_neighbors()) {
        (Some(pairs), _) => pairs.as_ptr().cast(),
        (None, Some(neighbors)) => neighbors.as_ptr(),
        (None, None) => ptr::null(),
    }
}

/// Number of cell searches `list` has run since it was zeroed: one per successful
/// `octocell_neighbors` call without a skin, one per rebuild of the Verlet candidates with one.
/// 0 for NULL or a zeroed list.
#[no_mangle]
pub unsafe extern "C" fn octocell_rebuild_count(list: *const octocell_neighbor_list) -> u64 {
    if list.is_null() {
        return 0;
    }
    // SAFETY: a non-null `list` points to a list the caller zeroed or got from this library.
    let opaque = unsafe { (*list).opaque };
    if opaque.is_null() {
        return 0;
    }
    // SAFETY: a non-null `opaque` is the state this library boxed.
    unsafe { (*(opaque as *const NeighborSearch)).builds() }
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
/// `octocell_neighbors`; the `return_*`, `n_threads`, `skin` and `max_pairs` options are
/// ignored (there is no state kept between calls, and no list). `user_data` is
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
    // SAFETY: the pointers follow the contract of `octocell_neighbors`.
    guarded(|| unsafe { visit_pairs(points, n_points, r#box, periodic, options, ptr::null(), callback, user_data) })
}

/// As `octocell_visit_pairs`, with a cutoff per pair from `cutoffs`, as
/// `octocell_neighbors_with_cutoffs` takes them (`options->cutoff` is not read). Returns
/// OCTOCELL_OK or a failure status of `octocell_neighbors_with_cutoffs`, in which case the
/// callback was never called.
#[no_mangle]
pub unsafe extern "C" fn octocell_visit_pairs_with_cutoffs(
    points: *const f64,
    n_points: usize,
    r#box: *const f64,
    periodic: *const bool,
    options: *const octocell_options,
    cutoffs: *const octocell_pair_cutoffs,
    callback: octocell_pair_callback,
    user_data: *mut c_void,
) -> octocell_status {
    guarded(|| {
        if cutoffs.is_null() {
            return fail(octocell_status::OCTOCELL_NULL_POINTER, "cutoffs is NULL".into());
        }
        // SAFETY: the pointers follow the contract of `octocell_neighbors_with_cutoffs`.
        unsafe { visit_pairs(points, n_points, r#box, periodic, options, cutoffs, callback, user_data) }
    })
}

/// The body of `octocell_visit_pairs` and `octocell_visit_pairs_with_cutoffs` (`cutoffs` NULL
/// for one cutoff), inside the caller's panic boundary.
///
/// # Safety
/// The pointers follow the contract of `octocell_visit_pairs_with_cutoffs`.
#[allow(clippy::too_many_arguments)] // the C arguments, passed on
unsafe fn visit_pairs(
    points: *const f64,
    n_points: usize,
    r#box: *const f64,
    periodic: *const bool,
    options: *const octocell_options,
    cutoffs: *const octocell_pair_cutoffs,
    callback: octocell_pair_callback,
    user_data: *mut c_void,
) -> octocell_status {
    let Some(callback) = callback else {
        return fail(octocell_status::OCTOCELL_NULL_POINTER, "callback is NULL".into());
    };
    // SAFETY: the pointers follow the contract of `octocell_neighbors_with_cutoffs`.
    let Converted { points, simbox, options, cutoffs } =
        match unsafe { convert(points, n_points, r#box, periodic, options, cutoffs) } {
            Ok(v) => v,
            Err(status) => return status,
        };
    let options = options.skin(0.0);
    let visit = |p: octocell_core::Pair| {
        // SAFETY: the caller's callback, called as its type documents; `shift` and `vector`
        // point to 3 values each that live through the call.
        let stop = unsafe { callback(user_data, p.i, p.j, p.shift.as_ptr(), p.vector.as_ptr(), p.distance2) };
        if stop == 0 {
            std::ops::ControlFlow::Continue(())
        } else {
            std::ops::ControlFlow::Break(())
        }
    };
    let mut search = NeighborSearch::new();
    let result = match &cutoffs {
        None => search.for_each_pair(&points, &simbox, &options, visit),
        Some(cutoffs) => search.for_each_pair_with_cutoffs(&points, &simbox, &options, cutoffs.get(), visit),
    };
    match result {
        Ok(_) => octocell_status::OCTOCELL_OK,
        Err(error) => fail(status_of(&error), error.to_string()),
    }
}

/// Releases the library state of `list` and zeroes it. NULL-safe and idempotent: freeing a
/// zeroed or already freed list does nothing.
#[no_mangle]
pub unsafe extern "C" fn octocell_neighbor_list_free(list: *mut octocell_neighbor_list) {
    let _ = guarded(|| {
        if list.is_null() {
            return octocell_status::OCTOCELL_OK;
        }
        // SAFETY: a non-null `list` points to a list the caller zeroed or got from this
        // library, used by no other thread during the call.
        let list = unsafe { &mut *list };
        if !list.opaque.is_null() {
            // SAFETY: a non-null `opaque` is the state this library boxed; it is zeroed below,
            // so it is dropped once.
            drop(unsafe { Box::from_raw(list.opaque as *mut NeighborSearch) });
        }
        *list = octocell_neighbor_list::ZEROED;
        octocell_status::OCTOCELL_OK
    });
}

/// The message of the last failure on the calling thread ("" if none). The string belongs to
/// the library and stays valid until the next failing call on the same thread.
#[no_mangle]
pub extern "C" fn octocell_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

/// Status names, indexed by status value.
const STATUS_NAMES: [&CStr; 19] = [
    c"OCTOCELL_OK",
    c"OCTOCELL_NULL_POINTER",
    c"OCTOCELL_INVALID_CUTOFF",
    c"OCTOCELL_NON_FINITE_POSITION",
    c"OCTOCELL_NON_FINITE_BOX",
    c"OCTOCELL_SINGULAR_BOX",
    c"OCTOCELL_TOO_MANY_POINTS",
    c"OCTOCELL_EXTENT_TOO_LARGE",
    c"OCTOCELL_FAR_OUTSIDE_BOX",
    c"OCTOCELL_GRID_TOO_LARGE",
    c"OCTOCELL_TOO_MANY_IMAGES",
    c"OCTOCELL_INVALID_OPTION",
    c"OCTOCELL_INTERNAL_ERROR",
    c"OCTOCELL_INVALID_SKIN",
    c"OCTOCELL_INVALID_GHOSTS",
    c"OCTOCELL_TOO_MANY_PAIRS",
    c"OCTOCELL_OUT_OF_MEMORY",
    c"OCTOCELL_BOX_OVERFLOW",
    c"OCTOCELL_INVALID_CUTOFFS",
];

/// The name of a status ("OCTOCELL_OK", ...), a static string; "unknown status" for any value
/// that is not an `octocell_status`. Takes the status as an integer, so any value is safe.
#[no_mangle]
pub extern "C" fn octocell_status_name(status: u32) -> *const c_char {
    STATUS_NAMES.get(status as usize).copied().unwrap_or(c"unknown status").as_ptr()
}

/// The library version, a static string such as "0.2.0": the version of the header a
/// program was compiled with is `OCTOCELL_VERSION_STRING`.
#[no_mangle]
pub extern "C" fn octocell_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr() as *const c_char
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every status has its name at its value.
    #[test]
    fn status_names_follow_the_values() {
        use octocell_status::*;
        let all = [
            OCTOCELL_OK,
            OCTOCELL_NULL_POINTER,
            OCTOCELL_INVALID_CUTOFF,
            OCTOCELL_NON_FINITE_POSITION,
            OCTOCELL_NON_FINITE_BOX,
            OCTOCELL_SINGULAR_BOX,
            OCTOCELL_TOO_MANY_POINTS,
            OCTOCELL_EXTENT_TOO_LARGE,
            OCTOCELL_FAR_OUTSIDE_BOX,
            OCTOCELL_GRID_TOO_LARGE,
            OCTOCELL_TOO_MANY_IMAGES,
            OCTOCELL_INVALID_OPTION,
            OCTOCELL_INTERNAL_ERROR,
            OCTOCELL_INVALID_SKIN,
            OCTOCELL_INVALID_GHOSTS,
            OCTOCELL_TOO_MANY_PAIRS,
            OCTOCELL_OUT_OF_MEMORY,
            OCTOCELL_BOX_OVERFLOW,
            OCTOCELL_INVALID_CUTOFFS,
        ];
        assert_eq!(all.len(), STATUS_NAMES.len());
        for status in all {
            // SAFETY: the names are static C strings.
            let name = unsafe { CStr::from_ptr(octocell_status_name(status as u32)) };
            assert_eq!(name.to_str().unwrap(), format!("{status:?}"));
        }
        for bad in [19, 99, u32::MAX] {
            // SAFETY: as above.
            assert_eq!(unsafe { CStr::from_ptr(octocell_status_name(bad)) }, c"unknown status");
        }
    }

    /// The shims as a C caller drives them, small enough for Miri (`cargo +nightly miri test
    /// -p octocell-c --lib`), which checks that no call reads out of bounds, forms an invalid
    /// value or leaks: options with bool bytes of 2 and 0xFF and enums out of range, unaligned
    /// points, a visitor that stops, a list reused then freed twice.
    #[test]
    fn the_shims_as_a_c_caller_drives_them() {
        let points = [0.0, 0.0, 0.0, 0.9, 0.0, 0.0, 2.9, 0.0, 0.0, 1.5, 1.5, 1.5];
        let rows = [3.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 3.0];
        let mut list = octocell_neighbor_list::ZEROED;
        let mut options = octocell_options_default(1.2);
        let periodic = [2u8, 0xff, 1];
        // Bytes that are no Rust bool, written as a C caller may.
        // SAFETY: writing a u8 into the bytes of a bool field of a local, read back only as u8.
        unsafe {
            ptr::addr_of_mut!(options.full).cast::<u8>().write(2);
            ptr::addr_of_mut!(options.return_distances).cast::<u8>().write(0xff);
        }
        // SAFETY: valid pointers to the arrays above and to `list`.
        let status = unsafe {
            octocell_neighbors(
                points.as_ptr(),
                4,
                rows.as_ptr(),
                periodic.as_ptr().cast(),
                ptr::addr_of!(options),
                &mut list,
            )
        };
        assert_eq!(status, octocell_status::OCTOCELL_OK);
        // 0-1 at 0.9, 0-2 and 1-2 through the face at 0.1 and 1.0: both orientations (full).
        assert_eq!(list.length, 6);
        // SAFETY: the library's arrays hold `length` rows.
        let distances = unsafe { std::slice::from_raw_parts(list.distances, list.length) };
        assert!(distances.iter().all(|&d| [0.9, 0.1, 1.0].iter().any(|w| (d - w).abs() < 1e-12)));
        // Unaligned points: the same list.
        let mut bytes = vec![0u8; 8 * points.len() + 1];
        for (k, v) in points.iter().enumerate() {
            bytes[1 + 8 * k..9 + 8 * k].copy_from_slice(&v.to_ne_bytes());
        }
        // SAFETY: as above; the points are read unaligned.
        let status = unsafe {
            octocell_neighbors(
                bytes.as_ptr().add(1).cast(),
                4,
                rows.as_ptr(),
                periodic.as_ptr().cast(),
                ptr::addr_of!(options),
                &mut list,
            )
        };
        assert_eq!((status, list.length), (octocell_status::OCTOCELL_OK, 6));
        // An enumeration out of range: refused, the list kept.
        // SAFETY: writing a u32 into the enum field of a local, read back only as u32.
        unsafe { ptr::addr_of_mut!(options.algorithm).cast::<u32>().write(0x7f7f_7f7f) };
        // SAFETY: as above.
        let status = unsafe {
            octocell_neighbors(
                points.as_ptr(),
                4,
                rows.as_ptr(),
                periodic.as_ptr().cast(),
                ptr::addr_of!(options),
                &mut list,
            )
        };
        assert_eq!((status, list.length), (octocell_status::OCTOCELL_INVALID_OPTION, 6));
        // A visitor that stops after the first pair.
        unsafe extern "C" fn first(user: *mut c_void, _: usize, _: usize, _: *const i32, _: *const f64, _: f64) -> i32 {
            // SAFETY: `user` is the counter passed below.
            unsafe { *user.cast::<u32>() += 1 };
            1
        }
        let mut count = 0u32;
        let options = octocell_options_default(1.2);
        // SAFETY: as above; `count` outlives the call.
        let status = unsafe {
            octocell_visit_pairs(
                points.as_ptr(),
                4,
                rows.as_ptr(),
                periodic.as_ptr().cast(),
                &options,
                Some(first),
                ptr::addr_of_mut!(count).cast(),
            )
        };
        assert_eq!((status, count), (octocell_status::OCTOCELL_OK, 1));
        // SAFETY: `list` came from this library; freeing twice is allowed.
        unsafe {
            assert_eq!(octocell_rebuild_count(&list), 2);
            octocell_neighbor_list_free(&mut list);
            octocell_neighbor_list_free(&mut list);
            octocell_neighbor_list_free(ptr::null_mut());
        }
        assert!(list.opaque.is_null() && list.length == 0);
    }

    /// A panic inside the boundary is a status and a message, and prints nothing: the test
    /// runs itself as a child process and reads the child's stderr.
    #[test]
    #[cfg_attr(miri, ignore = "Miri runs no child process")]
    fn a_caught_panic_prints_nothing() {
        if std::env::var_os("OCTOCELL_PANIC_CHILD").is_some() {
            let status = guarded(|| panic!("deliberate"));
            assert_eq!(status, octocell_status::OCTOCELL_INTERNAL_ERROR);
            // SAFETY: the message is a C string owned by this thread.
            let message = unsafe { CStr::from_ptr(octocell_last_error()) }.to_str().unwrap().to_owned();
            assert!(message.contains("deliberate") && message.contains("lib.rs"), "{message}");
            return;
        }
        let exe = std::env::current_exe().unwrap();
        let child = std::process::Command::new(exe)
            .args(["--exact", "tests::a_caught_panic_prints_nothing", "--nocapture", "--test-threads", "1"])
            .env("OCTOCELL_PANIC_CHILD", "1")
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&child.stderr);
        assert!(child.status.success(), "child failed: {stderr}");
        assert!(!stderr.contains("panicked"), "the caught panic printed: {stderr}");
    }
}
