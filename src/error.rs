//! The errors a search can return. Every check runs before anything is written, so an error
//! leaves a list from an earlier call untouched.

use std::fmt;

/// Why a search was refused. Each variant names the offending input.
///
/// ```
/// use octocell::{neighbor_list, Error, Options, SimulationBox};
/// let err = neighbor_list(&[[0.0; 3]], &SimulationBox::open(), &Options::new(-1.0)).unwrap_err();
/// assert_eq!(err, Error::InvalidCutoff(-1.0));
/// assert_eq!(err.to_string(), "cutoff must be finite and positive, got -1");
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A coordinate is NaN or infinite.
    NonFinitePosition {
        /// Index of the point.
        index: usize,
        /// Axis (0 = x, 1 = y, 2 = z).
        axis: usize,
        /// The value found.
        value: f64,
    },
    /// The cutoff is NaN, infinite, zero or negative.
    InvalidCutoff(f64),
    /// The cutoff is finite and positive but its square is not a normal double (below about
    /// 1.5e-154 it underflows, above about 1.3e154 it overflows), so the squared-distance test
    /// could not be exact.
    CutoffOutOfRange(f64),
    /// The Verlet skin is NaN, infinite or negative.
    InvalidSkin(f64),
    /// cutoff + skin, the reach of the Verlet candidates, overflows or has a square that is not
    /// a normal double.
    SkinOutOfRange {
        /// `Options::cutoff`.
        cutoff: f64,
        /// `Options::skin`.
        skin: f64,
    },
    /// `leaf_divisions` is not between 1 and 4.
    InvalidLeafDivisions(u32),
    /// More ghosts than points.
    TooManyGhosts {
        /// `Options::ghosts`.
        ghosts: usize,
        /// Number of points.
        points: usize,
    },
    /// Ghosts with a periodic axis: in ghost mode the caller supplies the images as ghosts.
    GhostsInPeriodicBox,
    /// An entry of a periodic box row is NaN or infinite.
    NonFiniteBox {
        /// Row of the box (cell vector).
        row: usize,
    },
    /// A periodic box row is so long that its length overflows a double.
    BoxOverflow {
        /// Row of the box (cell vector).
        row: usize,
        /// Its largest entry, in absolute value.
        largest: f64,
    },
    /// The periodic rows of the box are (nearly) linearly dependent.
    SingularBox {
        /// The volume of the periodic rows divided by the product of their lengths (1 for
        /// orthogonal rows, 0 for degenerate ones).
        relative_volume: f64,
    },
    /// More points than the 32-bit pair indices can address.
    TooManyPoints(usize),
    /// The points (or the periodic box) span more leaves along one axis than the octree
    /// addresses (2^31).
    ExtentTooLarge {
        /// Axis of the fractional coordinate.
        axis: usize,
        /// Leaves needed along that axis.
        leaves: f64,
        /// The smallest cutoff whose leaves would fit.
        min_cutoff: f64,
    },
    /// A point lies so many periods away from the box that its image count overflows.
    FarOutsideBox {
        /// Index of the point.
        index: usize,
        /// Periods between the point and the box.
        images: f64,
    },
    /// The dense grid would need more cells than it is allowed to allocate.
    GridTooLarge {
        /// Cells the grid would need.
        cells: f64,
        /// The limit.
        limit: usize,
    },
    /// A periodic image count (cutoff divided by the box width) so large that the number of
    /// images to visit is absurd.
    TooManyImages {
        /// Images that would be visited per leaf.
        images: f64,
    },
    /// The list would hold more than `Options::max_pairs` pairs.
    TooManyPairs {
        /// `Options::max_pairs`.
        limit: usize,
    },
    /// A radius of per-point cutoffs is negative, NaN or infinite.
    InvalidRadius {
        /// Index of the point.
        index: usize,
        /// The radius given.
        value: f64,
    },
    /// A point's type is not below the number of types of the cutoff matrix.
    TypeOutOfRange {
        /// Index of the point.
        index: usize,
        /// The type given.
        value: u32,
        /// Types of the matrix.
        types: usize,
    },
    /// The cutoff matrix is not `types` x `types` for any type count.
    CutoffMatrixShape {
        /// Entries given.
        entries: usize,
    },
    /// An entry of the cutoff matrix is negative, NaN or infinite.
    InvalidPairCutoff {
        /// Row (first type).
        a: usize,
        /// Column (second type).
        b: usize,
        /// The entry given.
        value: f64,
    },
    /// The cutoff matrix differs from its transpose.
    AsymmetricCutoffMatrix {
        /// Row (first type).
        a: usize,
        /// Column (second type).
        b: usize,
    },
    /// A per-point array of the cutoffs (radii or types) has another length than the points.
    CutoffsLength {
        /// Number of points.
        points: usize,
        /// Length of the array.
        given: usize,
    },
    /// The memory for the list could not be allocated.
    OutOfMemory {
        /// Pairs the list was growing to.
        pairs: usize,
        /// Bytes they would need.
        bytes: usize,
    },
}

/// Largest relative volume of the periodic rows that counts as singular: the volume spanned
/// by the periodic rows over the product of their lengths (1 for orthogonal rows).
///
/// ```
/// use octocell::{neighbor_list, Error, Options, SimulationBox, SINGULAR_BOX_TOLERANCE};
/// let flat = SimulationBox::new([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 1e-12]], [true; 3]);
/// let err = neighbor_list(&[[0.0; 3]], &flat, &Options::new(0.1)).unwrap_err();
/// assert!(matches!(err, Error::SingularBox { relative_volume } if relative_volume < SINGULAR_BOX_TOLERANCE));
/// ```
pub const SINGULAR_BOX_TOLERANCE: f64 = 1e-10;

/// Smallest cutoff: its square is the smallest normal double (about 1.5e-154).
///
/// ```
/// assert!((octocell::MIN_CUTOFF * octocell::MIN_CUTOFF).is_normal());
/// ```
pub const MIN_CUTOFF: f64 = 1.4916681462400413e-154;
/// Largest cutoff: its square is at most the largest double over 4 (about 6.7e153), so that
/// the sum of three squares of a pair's components within it cannot overflow either.
///
/// ```
/// assert!((4.0 * octocell::MAX_CUTOFF * octocell::MAX_CUTOFF).is_finite());
/// ```
pub const MAX_CUTOFF: f64 = 6.703903964971298e153;

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::NonFinitePosition { index, axis, value } => {
                write!(f, "point {index} has a non-finite coordinate {} = {value}", ["x", "y", "z"][*axis])
            }
            Error::InvalidCutoff(c) => {
                write!(f, "cutoff must be finite and positive, got {c}")
            }
            Error::CutoffOutOfRange(c) => write!(
                f,
                "cutoff {c:e} is outside [{:e}, {:e}]: its square is not a normal double, so \
                 distances could not be compared exactly (rescale the coordinates)",
                MIN_CUTOFF, MAX_CUTOFF
            ),
            Error::SkinOutOfRange { cutoff, skin } => write!(
                f,
                "cutoff {cutoff:e} + Verlet skin {skin:e} is outside [{:e}, {:e}]: the candidates' \
                 squared reach would not be a normal double",
                MIN_CUTOFF, MAX_CUTOFF
            ),
            Error::InvalidSkin(s) => {
                write!(f, "Verlet skin must be finite and at least 0, got {s}")
            }
            Error::InvalidLeafDivisions(d) => {
                write!(f, "leaf_divisions must be 1 (leaves of side r_e) to 4, got {d}")
            }
            Error::TooManyGhosts { ghosts, points } => {
                write!(f, "{ghosts} ghosts asked for among only {points} points")
            }
            Error::GhostsInPeriodicBox => write!(
                f,
                "ghosts need an open box: a domain-decomposed code supplies the periodic images \
                 as ghosts, so no axis may be periodic"
            ),
            Error::NonFiniteBox { row } => {
                write!(f, "periodic box row {row} has a non-finite entry")
            }
            Error::BoxOverflow { row, largest } => write!(
                f,
                "periodic box row {row} (largest entry {largest:e}) is so long that its length \
                 overflows a double: rescale the coordinates"
            ),
            Error::SingularBox { relative_volume } => write!(
                f,
                "periodic box rows are singular: relative volume {relative_volume:e} is below \
                 the tolerance {SINGULAR_BOX_TOLERANCE:e}"
            ),
            Error::TooManyPoints(n) => {
                write!(f, "{n} points is more than the {} that 32-bit pair indices address", u32::MAX)
            }
            Error::ExtentTooLarge { axis, leaves, min_cutoff } => write!(
                f,
                "the system spans {leaves:.3e} leaves along axis {axis}, more than the 2^31 per \
                 axis that the octree addresses (its depth is at most 31): raise the cutoff to at \
                 least {min_cutoff:.3e}, or split the system"
            ),
            Error::FarOutsideBox { index, images } => {
                write!(f, "point {index} lies {images:e} periods outside the periodic box")
            }
            Error::GridTooLarge { cells, limit } => write!(
                f,
                "the dense grid would need {cells:e} cells, more than its limit of {limit}: \
                 use the OCTREE algorithm, whose memory follows the particles"
            ),
            Error::TooManyImages { images } => write!(
                f,
                "the cutoff is so much larger than the periodic box that {images:e} images \
                 would be visited per leaf"
            ),
            Error::TooManyPairs { limit } => write!(
                f,
                "the list would hold more than max_pairs = {limit} pairs: raise max_pairs or lower \
                 the cutoff (the list is left empty)"
            ),
            Error::InvalidRadius { index, value } => {
                write!(f, "radius of point {index} must be finite and at least 0, got {value}")
            }
            Error::TypeOutOfRange { index, value, types } => {
                write!(
                    f,
                    "type of point {index} is {value}, but the cutoff matrix has {types} types (0 to {})",
                    types.saturating_sub(1)
                )
            }
            Error::CutoffMatrixShape { entries } => {
                write!(
                    f,
                    "the cutoff matrix has {entries} entries, which is not n_types x n_types for any n_types >= 1"
                )
            }
            Error::InvalidPairCutoff { a, b, value } => {
                write!(f, "cutoff of types ({a}, {b}) must be finite and at least 0, got {value}")
            }
            Error::AsymmetricCutoffMatrix { a, b } => {
                write!(f, "the cutoff matrix is not symmetric: entries ({a}, {b}) and ({b}, {a}) differ")
            }
            Error::CutoffsLength { points, given } => {
                write!(f, "{points} points but {given} per-point cutoff values (radii or types)")
            }
            Error::OutOfMemory { pairs, bytes } => write!(
                f,
                "out of memory: {pairs} pairs would need {bytes} bytes (the list is left empty); \
                 set max_pairs to refuse such systems before they allocate"
            ),
        }
    }
}

impl std::error::Error for Error {}

#[cfg(test)]
mod tests {
    use super::*;

    /// One value of every variant: the match is exhaustive, so a new variant fails to compile
    /// here until it is added.
    fn every_variant() -> Vec<Error> {
        let all = vec![
            Error::NonFinitePosition { index: 3, axis: 1, value: f64::NAN },
            Error::InvalidCutoff(-1.0),
            Error::CutoffOutOfRange(1e-300),
            Error::InvalidSkin(f64::INFINITY),
            Error::SkinOutOfRange { cutoff: 1e300, skin: 1e300 },
            Error::InvalidLeafDivisions(7),
            Error::TooManyGhosts { ghosts: 5, points: 2 },
            Error::GhostsInPeriodicBox,
            Error::NonFiniteBox { row: 2 },
            Error::BoxOverflow { row: 1, largest: 1e307 },
            Error::SingularBox { relative_volume: 1e-12 },
            Error::TooManyPoints(1 << 33),
            Error::ExtentTooLarge { axis: 0, leaves: 3e9, min_cutoff: 3.5 },
            Error::FarOutsideBox { index: 4, images: 2e9 },
            Error::GridTooLarge { cells: 1e9, limit: 1 << 28 },
            Error::TooManyImages { images: 2e6 },
            Error::TooManyPairs { limit: 1000 },
            Error::InvalidRadius { index: 2, value: -1.0 },
            Error::TypeOutOfRange { index: 1, value: 4, types: 2 },
            Error::CutoffMatrixShape { entries: 3 },
            Error::InvalidPairCutoff { a: 0, b: 1, value: f64::NAN },
            Error::AsymmetricCutoffMatrix { a: 0, b: 1 },
            Error::CutoffsLength { points: 3, given: 2 },
            Error::OutOfMemory { pairs: 1 << 30, bytes: 8 << 30 },
        ];
        for e in &all {
            match e {
                Error::NonFinitePosition { .. }
                | Error::InvalidCutoff(_)
                | Error::CutoffOutOfRange(_)
                | Error::InvalidSkin(_)
                | Error::SkinOutOfRange { .. }
                | Error::InvalidLeafDivisions(_)
                | Error::TooManyGhosts { .. }
                | Error::GhostsInPeriodicBox
                | Error::NonFiniteBox { .. }
                | Error::BoxOverflow { .. }
                | Error::SingularBox { .. }
                | Error::TooManyPoints(_)
                | Error::ExtentTooLarge { .. }
                | Error::FarOutsideBox { .. }
                | Error::GridTooLarge { .. }
                | Error::TooManyImages { .. }
                | Error::TooManyPairs { .. }
                | Error::InvalidRadius { .. }
                | Error::TypeOutOfRange { .. }
                | Error::CutoffMatrixShape { .. }
                | Error::InvalidPairCutoff { .. }
                | Error::AsymmetricCutoffMatrix { .. }
                | Error::CutoffsLength { .. }
                | Error::OutOfMemory { .. } => {}
            }
        }
        all
    }

    #[test]
    fn every_message_is_one_clean_sentence() {
        for e in every_variant() {
            let text = e.to_string();
            assert!(!text.contains("  "), "a run of spaces in {e:?}: {text:?}");
            assert!(!text.contains('\n') && !text.is_empty() && !text.ends_with('.'), "{e:?}: {text:?}");
        }
    }
}
