//! The periodic box: cell vectors as rows, periodic per axis.

use crate::error::{Error, SINGULAR_BOX_TOLERANCE};
use nalgebra::{Matrix3, Vector3};

/// A simulation box: three cell vectors stored as rows (ASE, vesin and LAMMPS's
/// lower-triangular form are all rows) and whether the system repeats along each of them.
///
/// Rows of non-periodic axes are ignored and may be zero.
///
/// ```
/// use octocell::SimulationBox;
/// let cube = SimulationBox::cubic(10.0);
/// assert_eq!(cube.periodic(), [true; 3]);
/// let slab = SimulationBox::new([[10.0, 0.0, 0.0], [0.0, 10.0, 0.0], [0.0; 3]], [true, true, false]);
/// assert!(!slab.periodic()[2]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationBox {
    rows: [[f64; 3]; 3],
    periodic: [bool; 3],
}

impl SimulationBox {
    /// A box from its rows (cell vectors) and per-axis periodicity.
    ///
    /// ```
    /// use octocell::SimulationBox;
    /// let tri = SimulationBox::new([[5.0, 0.0, 0.0], [1.0, 5.0, 0.0], [0.5, 0.5, 5.0]], [true; 3]);
    /// assert_eq!(tri.rows()[1], [1.0, 5.0, 0.0]);
    /// ```
    pub fn new(rows: [[f64; 3]; 3], periodic: [bool; 3]) -> Self {
        SimulationBox { rows, periodic }
    }

    /// No periodic axis: an open system.
    ///
    /// ```
    /// assert_eq!(octocell::SimulationBox::open().periodic(), [false; 3]);
    /// ```
    pub fn open() -> Self {
        SimulationBox { rows: [[0.0; 3]; 3], periodic: [false; 3] }
    }

    /// A periodic orthorhombic box with the given edge lengths.
    ///
    /// ```
    /// let b = octocell::SimulationBox::orthorhombic([1.0, 2.0, 3.0]);
    /// assert_eq!(b.rows()[2], [0.0, 0.0, 3.0]);
    /// ```
    pub fn orthorhombic(lengths: [f64; 3]) -> Self {
        let mut rows = [[0.0; 3]; 3];
        for (k, row) in rows.iter_mut().enumerate() {
            row[k] = lengths[k];
        }
        SimulationBox { rows, periodic: [true; 3] }
    }

    /// A periodic cube of side `length`.
    ///
    /// ```
    /// assert_eq!(octocell::SimulationBox::cubic(2.0).rows()[0], [2.0, 0.0, 0.0]);
    /// ```
    pub fn cubic(length: f64) -> Self {
        Self::orthorhombic([length; 3])
    }

    /// The cell vectors, one per row.
    ///
    /// ```
    /// assert_eq!(octocell::SimulationBox::cubic(1.0).rows()[1], [0.0, 1.0, 0.0]);
    /// ```
    pub fn rows(&self) -> [[f64; 3]; 3] {
        self.rows
    }

    /// Whether the system repeats along each row.
    ///
    /// ```
    /// assert_eq!(octocell::SimulationBox::open().periodic(), [false, false, false]);
    /// ```
    pub fn periodic(&self) -> [bool; 3] {
        self.periodic
    }
}

impl Default for SimulationBox {
    fn default() -> Self {
        Self::open()
    }
}

/// The coordinate basis a search works in: the periodic rows completed by orthonormal vectors
/// on the open axes, so that fractional coordinates along open axes are plain distances.
#[derive(Debug, Clone)]
pub(crate) struct Basis {
    /// Basis rows: periodic rows as given, open axes completed.
    pub rows: [[f64; 3]; 3],
    /// Inverse of the basis (x = s . basis, s = x . inverse).
    pub inverse: Matrix3<f64>,
    /// Distance between opposite faces along each axis (1 on open axes).
    pub face_distance: [f64; 3],
    pub periodic: [bool; 3],
    /// Whether the rows are exactly orthogonal (an orthorhombic box): distances to the faces
    /// of a cell then add in squares.
    pub orthogonal: bool,
    /// Whether each row points along its own Cartesian axis (a diagonal box): the distance of
    /// a point from the plane s_k = 0 is then its coordinate x_k.
    pub axis_aligned: bool,
    /// The diagonal of `inverse` when every other entry is zero: fractional coordinates are
    /// then three products, with the bits of the whole product (the other terms add zeros).
    diagonal: Option<[f64; 3]>,
}

impl Basis {
    pub fn new(simbox: &SimulationBox) -> Result<Basis, Error> {
        let periodic = simbox.periodic;
        let mut lengths = [0.0; 3];
        for k in 0..3 {
            if periodic[k] {
                let row = simbox.rows[k];
                if row.iter().any(|v| !v.is_finite()) {
                    return Err(Error::NonFiniteBox { row: k });
                }
                lengths[k] = robust_norm(row);
                if lengths[k].is_infinite() {
                    let largest = row.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    return Err(Error::BoxOverflow { row: k, largest });
                }
                if lengths[k] == 0.0 {
                    return Err(Error::SingularBox { relative_volume: 0.0 });
                }
            }
        }
        let basis = complete_basis(&simbox.rows, periodic, lengths);
        // The relative volume is the determinant of the rows scaled to unit length: no
        // overflow or underflow whatever the box's scale.
        let unit = Matrix3::from_fn(|r, c| if periodic[r] { basis[r][c] / lengths[r] } else { basis[r][c] });
        let relative_volume = unit.determinant().abs();
        if relative_volume.is_nan() || relative_volume < SINGULAR_BOX_TOLERANCE {
            return Err(Error::SingularBox { relative_volume });
        }
        let m = Matrix3::from_fn(|r, c| basis[r][c]);
        let det = m.determinant().abs();
        let plain = if det.is_finite() && det >= f64::MIN_POSITIVE { m.try_inverse() } else { None };
        let inverse = match plain.filter(|i| i.iter().all(|v| v.is_finite())) {
            Some(inverse) => inverse,
            // Rows so long or so short that the plain inverse over- or underflows: invert the
            // unit rows and scale (B = D U, so B^-1 = U^-1 D^-1).
            None => {
                let u = unit.try_inverse().ok_or(Error::SingularBox { relative_volume })?;
                Matrix3::from_fn(|r, c| if periodic[c] { u[(r, c)] / lengths[c] } else { u[(r, c)] })
            }
        };
        let mut face_distance = [1.0; 3];
        for (k, h) in face_distance.iter_mut().enumerate() {
            if periodic[k] {
                let column = inverse.column(k);
                *h = 1.0 / robust_norm([column[0], column[1], column[2]]);
            }
        }
        let dot = |a: usize, b: usize| (0..3).map(|c| basis[a][c] * basis[b][c]).sum::<f64>();
        let orthogonal = dot(0, 1) == 0.0 && dot(0, 2) == 0.0 && dot(1, 2) == 0.0;
        let axis_aligned = (0..3).all(|r| basis[r][r] > 0.0 && (0..3).all(|c| c == r || basis[r][c] == 0.0));
        let off_diagonal_zero = (0..3).all(|r| (0..3).all(|c| r == c || inverse[(r, c)] == 0.0));
        let diagonal = off_diagonal_zero.then(|| [0, 1, 2].map(|k| inverse[(k, k)]));
        Ok(Basis { rows: basis, inverse, face_distance, periodic, orthogonal, axis_aligned, diagonal })
    }

    /// The coordinate scale of a system: the largest |coordinate| of the points and of the
    /// periodic rows. Rounding margins (leaf sizes, the Verlet skin check) are proportional to it.
    pub fn coordinate_scale(&self, points: &[[f64; 3]]) -> f64 {
        let rows = (0..3).filter(|&k| self.periodic[k]).map(|k| &self.rows[k]);
        points.iter().chain(rows).flatten().fold(0.0f64, |m, v| m.max(v.abs()))
    }

    /// Fractional coordinates s = x . inverse.
    #[inline]
    pub fn fractional(&self, x: [f64; 3]) -> [f64; 3] {
        if let Some(d) = self.diagonal {
            return [x[0] * d[0], x[1] * d[1], x[2] * d[2]];
        }
        let s = self.inverse.transpose() * Vector3::new(x[0], x[1], x[2]);
        [s[0], s[1], s[2]]
    }

    /// The Cartesian vector of an integer shift, S . rows, summed in a fixed order so that
    /// every algorithm (and both orientations of a pair) get bit-identical vectors.
    #[inline]
    pub fn shift_vector(&self, shift: [i32; 3]) -> [f64; 3] {
        let mut v = [0.0; 3];
        for k in 0..3 {
            if shift[k] != 0 {
                let s = shift[k] as f64;
                for (c, vc) in v.iter_mut().enumerate() {
                    *vc += s * self.rows[k][c];
                }
            }
        }
        v
    }
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// |v|, scaled by its largest component where the plain sum of squares would over- or
/// underflow (the plain value, bit for bit, everywhere else). Infinite only when |v| itself
/// exceeds the largest double.
fn robust_norm(v: [f64; 3]) -> f64 {
    let plain = norm(v);
    if plain.is_finite() && plain > 1e-150 {
        return plain;
    }
    let m = v[0].abs().max(v[1].abs()).max(v[2].abs());
    if m == 0.0 {
        return 0.0;
    }
    m * norm([v[0] / m, v[1] / m, v[2] / m])
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn scaled(v: [f64; 3], s: f64) -> [f64; 3] {
    [v[0] * s, v[1] * s, v[2] * s]
}

/// Replaces the rows of open axes by unit vectors orthogonal to the periodic rows (and to each
/// other), giving a basis in which open coordinates are distances.
fn complete_basis(rows: &[[f64; 3]; 3], periodic: [bool; 3], lengths: [f64; 3]) -> [[f64; 3]; 3] {
    // Axes listed periodic first, then open, without allocating.
    let mut axes = [0usize; 3];
    for (slot, k) in (0..3).filter(|&k| periodic[k]).chain((0..3).filter(|&k| !periodic[k])).enumerate() {
        axes[slot] = k;
    }
    let n_periodic = periodic.iter().filter(|&&p| p).count();
    let (periodic_axes, open_axes) = axes.split_at(n_periodic);
    let mut basis = *rows;
    match n_periodic {
        0 => basis = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        1 => {
            let a = scaled(rows[periodic_axes[0]], 1.0 / lengths[periodic_axes[0]]);
            // Start from the Cartesian axis least aligned with a.
            let k = (0..3).min_by(|&p, &q| a[p].abs().total_cmp(&a[q].abs())).expect("three axes");
            let mut e = [0.0; 3];
            e[k] = 1.0;
            let u = cross(a, e);
            let u = scaled(u, 1.0 / norm(u));
            let w = cross(a, u);
            basis[open_axes[0]] = u;
            basis[open_axes[1]] = w;
        }
        2 => {
            let n = cross(rows[periodic_axes[0]], rows[periodic_axes[1]]);
            let len = norm(n);
            // A zero cross product means the two rows are parallel: leave the row as is, the
            // determinant check reports the box as singular.
            basis[open_axes[0]] = if len > 0.0 { scaled(n, 1.0 / len) } else { [0.0; 3] };
        }
        _ => {}
    }
    basis
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn open_axes_are_completed_orthonormally() {
        let b = SimulationBox::new([[3.0, 1.0, 0.0], [0.0; 3], [0.0; 3]], [true, false, false]);
        let f = Basis::new(&b).unwrap();
        for k in 1..3 {
            assert!((norm(f.rows[k]) - 1.0).abs() < 1e-14);
            let dot: f64 = (0..3).map(|c| f.rows[k][c] * f.rows[0][c]).sum();
            assert!(dot.abs() < 1e-14);
            assert!((f.face_distance[k] - 1.0).abs() < 1e-14);
        }
        assert!((f.face_distance[0] - 10f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn singular_boxes_are_refused() {
        let flat = SimulationBox::new([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 1e-13]], [true; 3]);
        assert!(matches!(Basis::new(&flat), Err(Error::SingularBox { .. })));
        let parallel = SimulationBox::new([[1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0; 3]], [true, true, false]);
        assert!(matches!(Basis::new(&parallel), Err(Error::SingularBox { .. })));
        let zero = SimulationBox::new([[0.0; 3]; 3], [false, true, false]);
        assert!(matches!(Basis::new(&zero), Err(Error::SingularBox { .. })));
        let nan = SimulationBox::new([[f64::NAN, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [true; 3]);
        assert_eq!(Basis::new(&nan).unwrap_err(), Error::NonFiniteBox { row: 0 });
        // Rows of open axes are ignored, even NaN ones.
        let ignored = SimulationBox::new([[f64::NAN; 3], [0.0, 1.0, 0.0], [0.0; 3]], [false, true, false]);
        assert!(Basis::new(&ignored).is_ok());
    }

    #[test]
    fn face_distances_of_a_triclinic_cell() {
        let b = SimulationBox::new([[4.0, 0.0, 0.0], [2.0, 4.0, 0.0], [0.0, 0.0, 5.0]], [true; 3]);
        let f = Basis::new(&b).unwrap();
        // Area 16 spread over the other row's length.
        assert!((f.face_distance[0] - 16.0 / 20f64.sqrt()).abs() < 1e-12);
        assert!((f.face_distance[1] - 4.0).abs() < 1e-12);
        assert!((f.face_distance[2] - 5.0).abs() < 1e-12);
    }
}
