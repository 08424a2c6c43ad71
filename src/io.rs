//! Structure files through chemfiles (feature `chemfiles`): XYZ, extended XYZ, PDB, LAMMPS
//! data and the other formats chemfiles reads.
//!
//! chemfiles stores cell vectors as the COLUMNS of its matrix; octocell as rows. The conversion
//! happens here and nowhere else.

use crate::SimulationBox;
use chemfiles::{CellShape, Frame, Trajectory, UnitCell};
use std::path::Path;

/// The box of a chemfiles cell: periodic on all axes, or open for an infinite cell.
///
/// ```
/// let cell = chemfiles::UnitCell::new([10.0, 20.0, 30.0]);
/// let b = octocell::io::box_from_cell(&cell);
/// assert_eq!(b.rows()[1], [0.0, 20.0, 0.0]);
/// assert_eq!(b.periodic(), [true; 3]);
/// ```
pub fn box_from_cell(cell: &UnitCell) -> SimulationBox {
    match cell.shape() {
        CellShape::Infinite => return SimulationBox::open(),
        // chemfiles builds its matrix from lengths and angles: cos(90 degrees) leaves 1e-15
        // off the diagonal. An orthorhombic cell is exactly its lengths.
        CellShape::Orthorhombic => return SimulationBox::orthorhombic(cell.lengths()),
        CellShape::Triclinic => {}
    }
    let m = cell.matrix();
    let rows = [[m[0][0], m[1][0], m[2][0]], [m[0][1], m[1][1], m[2][1]], [m[0][2], m[1][2], m[2][2]]];
    SimulationBox::new(rows, [true; 3])
}

/// A chemfiles cell for a box (chemfiles has no per-axis periodicity: an open box, or one
/// with any open axis, becomes an infinite cell).
///
/// ```
/// let b = octocell::SimulationBox::cubic(5.0);
/// let cell = octocell::io::cell_from_box(&b);
/// assert_eq!(cell.lengths(), [5.0, 5.0, 5.0]);
/// ```
pub fn cell_from_box(simbox: &SimulationBox) -> UnitCell {
    if simbox.periodic() != [true; 3] {
        return UnitCell::infinite();
    }
    let r = simbox.rows();
    UnitCell::from_matrix([[r[0][0], r[1][0], r[2][0]], [r[0][1], r[1][1], r[2][1]], [r[0][2], r[1][2], r[2][2]]])
}

/// Positions and box of a chemfiles frame.
///
/// ```
/// let mut frame = chemfiles::Frame::new();
/// frame.add_atom(&chemfiles::Atom::new("Ar"), [1.0, 2.0, 3.0], None);
/// let (points, b) = octocell::io::frame_system(&frame);
/// assert_eq!(points, vec![[1.0, 2.0, 3.0]]);
/// assert_eq!(b.periodic(), [false; 3]);
/// ```
pub fn frame_system(frame: &Frame) -> (Vec<[f64; 3]>, SimulationBox) {
    (frame.positions().to_vec(), box_from_cell(&frame.cell()))
}

/// Reads the first frame of a structure file; `format` is a chemfiles format name ("XYZ",
/// "PDB", "LAMMPS Data", ...) or empty to guess from the extension.
///
/// # Errors
/// Whatever chemfiles reports: a missing file, an unknown format, a malformed record.
///
/// ```no_run
/// let (points, simbox) = octocell::io::read_system("data/droplet.xyz", "").unwrap();
/// ```
pub fn read_system(path: impl AsRef<Path>, format: &str) -> Result<(Vec<[f64; 3]>, SimulationBox), chemfiles::Error> {
    let mut trajectory = Trajectory::open_with_format(path.as_ref(), 'r', format)?;
    let mut frame = Frame::new();
    trajectory.read(&mut frame)?;
    Ok(frame_system(&frame))
}

/// Writes one frame of point particles named `name`, with the box as its cell.
///
/// # Errors
/// Whatever chemfiles reports when opening or writing the file.
///
/// ```no_run
/// octocell::io::write_system("out.xyz", &[[0.0; 3]], &octocell::SimulationBox::cubic(3.0), "Ar").unwrap();
/// ```
pub fn write_system(
    path: impl AsRef<Path>,
    points: &[[f64; 3]],
    simbox: &SimulationBox,
    name: &str,
) -> Result<(), chemfiles::Error> {
    let mut frame = Frame::new();
    let atom = chemfiles::Atom::new(name);
    for p in points {
        frame.add_atom(&atom, *p, None);
    }
    frame.set_cell(&cell_from_box(simbox));
    let mut trajectory = Trajectory::open(path.as_ref(), 'w')?;
    trajectory.write(&frame)
}

/// Stops chemfiles from printing its own warnings on standard error; its errors still come
/// back as values (and say the same thing).
///
/// ```
/// octocell::io::silence_chemfiles_warnings();
/// ```
pub fn silence_chemfiles_warnings() {
    chemfiles::set_warning_callback(|_: &str| {});
}
