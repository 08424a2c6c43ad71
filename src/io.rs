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
/// Whatever chemfiles reports (a missing file, an unknown format, a malformed record), and a
/// file in which chemfiles found no atom at all (random bytes read as PDB, say): never 0
/// points. chemfiles' own messages that are no valid UTF-8, which would panic inside the
/// chemfiles crate, come back as errors too.
///
/// ```no_run
/// let (points, simbox) = octocell::io::read_system("data/droplet.xyz", "").unwrap();
/// ```
pub fn read_system(path: impl AsRef<Path>, format: &str) -> Result<(Vec<[f64; 3]>, SimulationBox), chemfiles::Error> {
    let path = path.as_ref();
    route_warnings();
    let frame = quietly(|| {
        let mut trajectory = Trajectory::open_with_format(path, 'r', format)?;
        let mut frame = Frame::new();
        trajectory.read(&mut frame)?;
        Ok(frame)
    })?;
    if frame.size() == 0 {
        let what =
            if format.is_empty() { "a file of its extension's format".to_string() } else { format!("a {format} file") };
        return Err(chemfiles::Error {
            status: chemfiles::Status::FormatError,
            message: format!("no atom found in {}: it is not {what}, or it is empty", path.display()),
        });
    }
    Ok(frame_system(&frame))
}

thread_local! {
    /// Whether this thread is inside a chemfiles call made by `quietly`.
    static IN_CHEMFILES: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs a chemfiles call, turning a panic of the chemfiles crate (it panics on messages that
/// are no valid UTF-8) into an error, without printing it.
fn quietly<T>(call: impl FnOnce() -> Result<T, chemfiles::Error>) -> Result<T, chemfiles::Error> {
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !IN_CHEMFILES.with(|c| c.get()) {
                previous(info);
            }
        }));
    });
    IN_CHEMFILES.with(|c| c.set(true));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(call));
    IN_CHEMFILES.with(|c| c.set(false));
    result.unwrap_or_else(|_| {
        Err(chemfiles::Error {
            status: chemfiles::Status::FormatError,
            message: "chemfiles could not read the file, and its message is no valid text (a binary file?)".into(),
        })
    })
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

/// chemfiles' warnings since the last call, as text (bytes that are no valid UTF-8 replaced),
/// instead of chemfiles printing them on standard error itself. The first call routes them
/// here; they are kept until taken. chemfiles' own Rust callback would panic on a warning that
/// is no valid UTF-8 (random bytes read as PDB make many): this one reads every warning.
///
/// ```
/// assert!(octocell::io::chemfiles_warnings().is_empty());
/// ```
pub fn chemfiles_warnings() -> Vec<String> {
    route_warnings();
    std::mem::take(&mut *WARNINGS.lock().unwrap_or_else(|e| e.into_inner()))
}

/// Hands chemfiles our warning callback, once.
#[allow(unsafe_code)]
fn route_warnings() {
    static ROUTED: std::sync::Once = std::sync::Once::new();
    ROUTED.call_once(|| {
        // SAFETY: a plain C function that reads its argument as chemfiles documents it, kept
        // for the life of the process.
        let _ = unsafe { chemfiles_sys::chfl_set_warning_callback(keep_warning) };
    });
}

/// Warnings not taken yet (at most `MAX_WARNINGS`, then a count).
static WARNINGS: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());
const MAX_WARNINGS: usize = 100;

#[allow(unsafe_code)]
extern "C" fn keep_warning(message: *const std::ffi::c_char) {
    if message.is_null() {
        return;
    }
    // SAFETY: chemfiles passes a NUL-terminated string valid during the call.
    let text = unsafe { std::ffi::CStr::from_ptr(message) }.to_string_lossy();
    // Binary garbage from the file stays off the terminal: control characters become '?', and
    // a warning is cut at 200 characters.
    let mut shown: String = text.chars().take(200).map(|c| if c.is_control() { '?' } else { c }).collect();
    if text.chars().nth(200).is_some() {
        shown.push_str("...");
    }
    let mut warnings = WARNINGS.lock().unwrap_or_else(|e| e.into_inner());
    match warnings.len() {
        n if n < MAX_WARNINGS => warnings.push(shown),
        MAX_WARNINGS => warnings.push("(more warnings left out)".into()),
        _ => {}
    }
}
