//! nalgebra's points and vectors as the rows of three doubles octocell reads and writes,
//! without a copy: `Point3<f64>` and `Vector3<f64>` are three contiguous doubles, and
//! bytemuck checks it at compile time.

use nalgebra::{Point3, Vector3};

/// nalgebra points as the rows a search takes.
///
/// ```
/// use nalgebra::Point3;
/// use octocell::{neighbor_list, rows_of_points, Options, SimulationBox};
/// let points = vec![Point3::new(0.0, 0.0, 0.0), Point3::new(0.5, 0.0, 0.0)];
/// let list = neighbor_list(rows_of_points(&points), &SimulationBox::open(), &Options::new(1.0)).unwrap();
/// assert_eq!(list.len(), 1);
/// ```
pub fn rows_of_points(points: &[Point3<f64>]) -> &[[f64; 3]] {
    bytemuck::cast_slice(points)
}

/// The vectors r_ij of a list (or any rows of three) as nalgebra vectors.
///
/// ```
/// use nalgebra::Vector3;
/// use octocell::{neighbor_list, vectors_of_rows, Options, SimulationBox};
/// let o = Options::new(1.0).return_vectors(true);
/// let list = neighbor_list(&[[0.0; 3], [0.0, 0.5, 0.0]], &SimulationBox::open(), &o).unwrap();
/// let r: &[Vector3<f64>] = vectors_of_rows(list.vectors().unwrap());
/// assert_eq!(r[0].norm(), 0.5);
/// ```
pub fn vectors_of_rows(rows: &[[f64; 3]]) -> &[Vector3<f64>] {
    bytemuck::cast_slice(rows)
}
