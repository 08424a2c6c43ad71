//! Cutoffs that differ from pair to pair: a radius per point (ASE's `natural_cutoffs`, granular
//! grains, SPH supports), the pair counting when d < r_i + r_j; or a type per point and a
//! symmetric matrix of cutoffs per pair of types (LAMMPS's `pair_coeff`).
//!
//! The cells are built at the largest cutoff of any pair of the points, and every pair the
//! search finds then passes its own cutoff test (`CutoffRule::keeps`), in the one sink that
//! wraps every search, Verlet build and Verlet filter (`output/pair_rule.rs`).

use crate::error::Error;
use crate::geometry::binning::squared_limit;

/// Cutoffs per pair, for [`NeighborSearch::compute_with_cutoffs`](crate::NeighborSearch::compute_with_cutoffs).
///
/// The test of a pair is the one of [`Options`](crate::Options) with its own cutoff c_ij:
/// d < c_ij, or d <= c_ij with `inclusive`. A pair cutoff of 0 keeps no pair, in both
/// conventions (the two do not interact). With a Verlet skin the candidates hold the pairs
/// within c_ij + skin.
///
/// ```
/// use octocell::{NeighborSearch, Options, PairCutoffs, SimulationBox};
/// let points = [[0.0; 3], [1.0, 0.0, 0.0], [2.5, 0.0, 0.0]];
/// let radii = [0.6, 0.5, 0.2];
/// let mut search = NeighborSearch::new();
/// let list = search
///     .compute_with_cutoffs(&points, &SimulationBox::open(), &Options::new(0.0), PairCutoffs::Radii(&radii))
///     .unwrap();
/// assert_eq!(list.pairs(), &[[0, 1]]); // 1.0 < 0.6 + 0.5; 1.5 > 0.5 + 0.2
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum PairCutoffs<'a> {
    /// One radius per point (finite, at least 0): c_ij = r_i + r_j.
    Radii(&'a [f64]),
    /// One type per point (0 to n_types - 1) and a symmetric n_types x n_types matrix, row
    /// major, of finite cutoffs of at least 0: c_ij = `matrix[types[i] * n_types + types[j]]`.
    Types {
        /// The type of each point.
        types: &'a [u32],
        /// The cutoff of each pair of types.
        matrix: &'a [f64],
    },
}

/// Validated cutoffs and the test of one call: radii (plus `plus`), or the squared limits of
/// the type pairs.
#[derive(Debug, Clone)]
pub(crate) struct CutoffRule<'a> {
    kind: Kind<'a>,
    /// Added to every pair cutoff: the Verlet skin when the candidates are built, else 0.
    plus: f64,
    inclusive: bool,
    /// Types: the largest squared distance each pair of types keeps (below 0 for a cutoff of
    /// 0), n_types x n_types.
    limits: Vec<f64>,
    /// The largest cutoff of any pair of these points, `plus` excluded.
    largest: f64,
}

#[derive(Debug, Clone, Copy)]
enum Kind<'a> {
    Radii(&'a [f64]),
    Types { types: &'a [u32], matrix: &'a [f64], n_types: usize },
}

impl<'a> CutoffRule<'a> {
    /// Checks `cutoffs` for `points` points, for the test d < c_ij (d <= c_ij with
    /// `inclusive`).
    pub fn new(cutoffs: PairCutoffs<'a>, points: usize, inclusive: bool) -> Result<Self, Error> {
        let kind = match cutoffs {
            PairCutoffs::Radii(radii) => {
                check_length(points, radii.len())?;
                if let Some((index, &value)) = radii.iter().enumerate().find(|(_, r)| !(r.is_finite() && **r >= 0.0)) {
                    return Err(Error::InvalidRadius { index, value });
                }
                Kind::Radii(radii)
            }
            PairCutoffs::Types { types, matrix } => {
                check_length(points, types.len())?;
                let n_types = matrix.len().isqrt();
                if n_types == 0 || n_types * n_types != matrix.len() {
                    return Err(Error::CutoffMatrixShape { entries: matrix.len() });
                }
                for a in 0..n_types {
                    for b in 0..n_types {
                        let value = matrix[a * n_types + b];
                        if !(value.is_finite() && value >= 0.0) {
                            return Err(Error::InvalidPairCutoff { a, b, value });
                        }
                        if value != matrix[b * n_types + a] {
                            return Err(Error::AsymmetricCutoffMatrix { a: a.min(b), b: a.max(b) });
                        }
                    }
                }
                if let Some((index, &value)) = types.iter().enumerate().find(|(_, &t)| t as usize >= n_types) {
                    return Err(Error::TypeOutOfRange { index, value, types: n_types });
                }
                Kind::Types { types, matrix, n_types }
            }
        };
        let largest = largest(kind);
        let mut rule = CutoffRule { kind, plus: 0.0, inclusive: false, limits: Vec::new(), largest };
        rule.set_test(0.0, inclusive);
        Ok(rule)
    }

    /// The largest cutoff of any pair of the points (a point's images included), without
    /// `plus`: the cutoff the cells are built for.
    pub fn largest(&self) -> f64 {
        self.largest
    }

    /// Sets the test: pairs within c_ij + `plus`, strict or inclusive.
    pub fn set_test(&mut self, plus: f64, inclusive: bool) {
        self.plus = plus;
        self.inclusive = inclusive;
        if let Kind::Types { matrix, .. } = self.kind {
            self.limits.clear();
            self.limits.extend(matrix.iter().map(|&c| pair_limit(c, plus, inclusive)));
        }
    }

    /// Whether the pair of points i and j at squared distance `d2` is within its cutoff.
    #[inline(always)]
    pub fn keeps(&self, i: u32, j: u32, d2: f64) -> bool {
        let (i, j) = (i as usize, j as usize);
        match self.kind {
            Kind::Radii(radii) => d2 <= pair_limit(radii[i] + radii[j], self.plus, self.inclusive),
            Kind::Types { types, n_types, .. } => d2 <= self.limits[types[i] as usize * n_types + types[j] as usize],
        }
    }

    /// A reach radius per point: rho_i + rho_j covers c_ij + `plus` for every pair (with a
    /// margin of 1e-12 for rounding), so that a distance test at (rho_i + rho_j)^2 keeps every
    /// pair the exact test keeps. Radii are their own; types get radii of their own from the
    /// matrix (`type_radii`).
    pub fn reach_radii(&self, out: &mut Vec<f64>) {
        const MARGIN: f64 = 1.0 + 1e-12;
        let half = self.plus / 2.0;
        out.clear();
        match self.kind {
            Kind::Radii(radii) => out.extend(radii.iter().map(|&r| (r + half) * MARGIN)),
            Kind::Types { types, matrix, n_types } => {
                let rho = type_radii(types, matrix, n_types);
                out.extend(types.iter().map(|&t| (rho[t as usize] + half) * MARGIN));
            }
        }
    }

    /// Whether these are the cutoffs `other` was made from (the same values, not only the
    /// same arrays): a Verlet build is reused only for the cutoffs it was built with.
    pub fn same_cutoffs(&self, other: &CutoffValues) -> bool {
        match (self.kind, other) {
            (Kind::Radii(radii), CutoffValues::Radii(kept)) => radii == &kept[..],
            (Kind::Types { types, matrix, .. }, CutoffValues::Types { types: t, matrix: m }) => {
                types == &t[..] && matrix == &m[..]
            }
            _ => false,
        }
    }

    /// The points' radii or types in the order `order` (a leaf search's sorted points), for
    /// [`keeps_sorted`](Self::keeps_sorted).
    pub fn gather(&self, order: &[u32], out: &mut SortedCutoffs) {
        out.radii.clear();
        out.types.clear();
        match self.kind {
            Kind::Radii(radii) => out.radii.extend(order.iter().map(|&i| radii[i as usize])),
            Kind::Types { types, .. } => out.types.extend(order.iter().map(|&i| types[i as usize])),
        }
    }

    /// [`keeps`](Self::keeps) for the points at slots `si` and `sj` of the order `sorted` was
    /// gathered in: the same test on the same values.
    #[inline(always)]
    pub fn keeps_sorted(&self, sorted: &SortedCutoffs, si: u32, sj: u32, d2: f64) -> bool {
        let (si, sj) = (si as usize, sj as usize);
        match self.kind {
            Kind::Radii(_) => d2 <= pair_limit(sorted.radii[si] + sorted.radii[sj], self.plus, self.inclusive),
            Kind::Types { n_types, .. } => {
                d2 <= self.limits[sorted.types[si] as usize * n_types + sorted.types[sj] as usize]
            }
        }
    }

    /// A copy of the cutoffs, kept with a Verlet build.
    pub fn values(&self) -> CutoffValues {
        match self.kind {
            Kind::Radii(radii) => CutoffValues::Radii(radii.to_vec()),
            Kind::Types { types, matrix, .. } => CutoffValues::Types { types: types.to_vec(), matrix: matrix.to_vec() },
        }
    }
}

/// A rule's radii or types in the order of a leaf search's sorted points
/// ([`CutoffRule::gather`]): its pairs are then tested by their sorted slots, where the input's
/// arrays read at random cost a cache miss per pair in a large sparse system (a tenth of the
/// leaf loop's time in the 1:10 mixture of scripts/cutoff_benchmarks.py).
#[derive(Debug, Default)]
pub(crate) struct SortedCutoffs {
    radii: Vec<f64>,
    types: Vec<u32>,
}

impl SortedCutoffs {
    pub fn bytes(&self) -> usize {
        crate::memory::vec_bytes(&self.radii) + crate::memory::vec_bytes(&self.types)
    }
}

/// The cutoffs a Verlet build was made with.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum CutoffValues {
    Radii(Vec<f64>),
    Types { types: Vec<u32>, matrix: Vec<f64> },
}

impl CutoffValues {
    pub fn bytes(&self) -> usize {
        use crate::memory::vec_bytes;
        match self {
            CutoffValues::Radii(r) => vec_bytes(r),
            CutoffValues::Types { types, matrix } => vec_bytes(types) + vec_bytes(matrix),
        }
    }
}

/// Radii per type with c_ab <= rho_a + rho_b for every pair of types present: half the
/// diagonal, then for each pair still short, the larger radius grows by what is missing, so
/// that small types stay small (an additive matrix, c_ab = r_a + r_b, gives back r). Raising a
/// radius never breaks a pair already covered, so one pass suffices.
fn type_radii(types: &[u32], matrix: &[f64], n_types: usize) -> Vec<f64> {
    let mut present = vec![false; n_types];
    types.iter().for_each(|&t| present[t as usize] = true);
    let mut rho: Vec<f64> = (0..n_types).map(|t| matrix[t * n_types + t] / 2.0).collect();
    for a in (0..n_types).filter(|&t| present[t]) {
        for b in (a + 1..n_types).filter(|&t| present[t]) {
            let missing = matrix[a * n_types + b] - (rho[a] + rho[b]);
            if missing > 0.0 {
                let larger = if rho[a] >= rho[b] { a } else { b };
                rho[larger] += missing;
                // Rounding in the sum: grow until it covers.
                while rho[a] + rho[b] < matrix[a * n_types + b] {
                    rho[larger] = rho[larger].next_up();
                }
            }
        }
    }
    rho
}

fn check_length(points: usize, given: usize) -> Result<(), Error> {
    if points == given {
        Ok(())
    } else {
        Err(Error::CutoffsLength { points, given })
    }
}

/// The largest squared distance a pair of cutoff `cutoff` keeps, `plus` added: below 0 when
/// the cutoff is 0, so that not even coincident points pass.
#[inline(always)]
fn pair_limit(cutoff: f64, plus: f64, inclusive: bool) -> f64 {
    if cutoff == 0.0 {
        return -1.0;
    }
    let c = cutoff + plus;
    squared_limit(c * c, inclusive)
}

/// The largest pair cutoff among the points: twice the largest radius (a point meets its own
/// images), or the largest matrix entry of two types present.
fn largest(kind: Kind) -> f64 {
    match kind {
        Kind::Radii(radii) => 2.0 * radii.iter().fold(0.0f64, |m, &r| m.max(r)),
        Kind::Types { types, matrix, n_types } => {
            let mut present = vec![false; n_types];
            types.iter().for_each(|&t| present[t as usize] = true);
            let present: Vec<usize> = (0..n_types).filter(|&t| present[t]).collect();
            let mut largest = 0.0f64;
            for &a in &present {
                for &b in &present {
                    largest = largest.max(matrix[a * n_types + b]);
                }
            }
            largest
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rule_checks_its_input_and_finds_the_largest_pair_cutoff() {
        let rule = CutoffRule::new(PairCutoffs::Radii(&[0.5, 1.5, 0.0]), 3, false).unwrap();
        assert_eq!(rule.largest(), 3.0);
        assert!(rule.keeps(0, 1, 3.99) && !rule.keeps(0, 1, 4.0));
        assert!(!rule.keeps(2, 2, 0.0), "a cutoff of 0 keeps nothing");
        let bad = CutoffRule::new(PairCutoffs::Radii(&[0.5, -1.0]), 2, false).unwrap_err();
        assert_eq!(bad, Error::InvalidRadius { index: 1, value: -1.0 });
        assert_eq!(
            CutoffRule::new(PairCutoffs::Radii(&[0.5]), 2, false).unwrap_err(),
            Error::CutoffsLength { points: 2, given: 1 }
        );
        // Type 2 is absent: its large cutoffs do not set the cells.
        let matrix = [1.0, 2.0, 9.0, 2.0, 0.0, 9.0, 9.0, 9.0, 9.0];
        let mut rule = CutoffRule::new(PairCutoffs::Types { types: &[0, 1, 1], matrix: &matrix }, 3, false).unwrap();
        assert_eq!(rule.largest(), 2.0);
        assert!(rule.keeps(0, 1, 3.99) && !rule.keeps(1, 2, 0.0));
        rule.set_test(0.5, true);
        assert!(rule.keeps(0, 1, 6.25) && !rule.keeps(0, 1, 6.26) && !rule.keeps(1, 2, 0.0));
        let types = |types: &'static [u32], matrix: &'static [f64]| {
            CutoffRule::new(PairCutoffs::Types { types, matrix }, types.len(), false).unwrap_err()
        };
        assert_eq!(types(&[0, 2], &[1.0, 1.0, 1.0, 1.0]), Error::TypeOutOfRange { index: 1, value: 2, types: 2 });
        assert_eq!(types(&[0], &[1.0, 1.0, 1.0]), Error::CutoffMatrixShape { entries: 3 });
        assert_eq!(types(&[0], &[]), Error::CutoffMatrixShape { entries: 0 });
        assert_eq!(types(&[0], &[1.0, 1.0, 2.0, 1.0]), Error::AsymmetricCutoffMatrix { a: 0, b: 1 });
        assert!(matches!(types(&[0], &[f64::NAN]), Error::InvalidPairCutoff { a: 0, b: 0, .. }));
    }

    #[test]
    fn reach_radii_cover_every_pair_cutoff() {
        // Additive: the radii come back. Not additive: 0-1 needs more than half the diagonals.
        assert_eq!(type_radii(&[0, 1], &[0.2, 1.1, 1.1, 2.0], 2), [0.1, 1.0]);
        let matrix = [0.2, 3.0, 0.1, 3.0, 2.0, 1.0, 0.1, 1.0, 0.0];
        let rho = type_radii(&[0, 1, 2], &matrix, 3);
        for a in 0..3 {
            for b in 0..3 {
                assert!(rho[a] + rho[b] >= matrix[a * 3 + b], "{a} {b}: {rho:?}");
            }
        }
        assert_eq!(rho[0], 0.1, "the small type stays small");
        let mut rule = CutoffRule::new(PairCutoffs::Radii(&[0.5, 1.0]), 2, false).unwrap();
        rule.set_test(0.2, true);
        let mut reach = Vec::new();
        rule.reach_radii(&mut reach);
        assert!(reach[0] + reach[1] >= 1.7 && reach[0] + reach[1] < 1.7 * (1.0 + 1e-11));
    }
}
