//! Structure files through chemfiles: XYZ, extended XYZ, PDB, CIF, LAMMPS data, GRO and the
//! other formats chemfiles reads.
//!
//! chemfiles stores cell vectors as the COLUMNS of its matrix; octocell as rows. The conversion
//! happens here and nowhere else.

use super::{ReadError, System};
use crate::SimulationBox;
use chemfiles::{CellShape, Frame, MemoryTrajectoryReader, Property, Trajectory, UnitCell};
use std::path::{Path, PathBuf};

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

/// A file chemfiles reads, on disk or in memory.
pub(super) struct ChemfilesFile {
    path: PathBuf,
    trajectory: Source,
    format: String,
    frames: usize,
}

enum Source {
    File(Trajectory),
    Memory(MemoryTrajectoryReader<'static>),
}

impl ChemfilesFile {
    pub(super) fn open(path: &Path, format: &str) -> Result<ChemfilesFile, ReadError> {
        route_warnings();
        if format == "XYZ" {
            refuse_ignored_lattice(path)?;
        }
        let trajectory = quietly(|| Trajectory::open_with_format(path, 'r', format)).map_err(|e| whole(path, e))?;
        Ok(ChemfilesFile::new(path, Source::File(trajectory), format))
    }

    pub(super) fn from_bytes(path: &Path, bytes: &'static [u8], format: &str) -> Result<ChemfilesFile, ReadError> {
        route_warnings();
        let reader = quietly(|| MemoryTrajectoryReader::new(bytes, format)).map_err(|e| whole(path, e))?;
        Ok(ChemfilesFile::new(path, Source::Memory(reader), format))
    }

    fn new(path: &Path, mut trajectory: Source, format: &str) -> ChemfilesFile {
        let frames = match &mut trajectory {
            Source::File(t) => t.nsteps(),
            Source::Memory(t) => t.nsteps(),
        };
        ChemfilesFile { path: path.to_path_buf(), trajectory, format: format.to_string(), frames }
    }

    pub(super) fn len(&self) -> usize {
        self.frames
    }

    pub(super) fn read(&mut self, step: usize) -> Result<System, ReadError> {
        let record = format!("frame {step}");
        let fail = |message: String| ReadError::new(&self.path, &record, message);
        let trajectory: &mut Trajectory = match &mut self.trajectory {
            Source::File(t) => t,
            Source::Memory(t) => t,
        };
        let frame = quietly(|| {
            let mut frame = Frame::new();
            trajectory.read_step(step, &mut frame)?;
            Ok(frame)
        })
        .map_err(|e| fail(e.message))?;
        if frame.size() == 0 {
            let what = format!("a {} file", self.format);
            return Err(fail(format!("no atom found: it is not {what}, or it is empty")));
        }
        if let Some(k) = frame.positions().iter().position(|p| p.iter().any(|v| !v.is_finite())) {
            return Err(fail(format!("atom {k} has a position that is not finite: {:?}", frame.positions()[k])));
        }
        let (simbox, assumed) = self.frame_box(&frame).map_err(fail)?;
        Ok(System { points: frame.positions().to_vec(), simbox, assumed })
    }

    /// The frame's box, periodic per axis as the file says, else by ASE's convention.
    fn frame_box(&self, frame: &Frame) -> Result<(SimulationBox, Option<String>), String> {
        let cell = frame.cell();
        let has_cell = cell.shape() != CellShape::Infinite;
        let format = self.format.split(" / ").next().unwrap_or("");
        if format == "XYZ" {
            // Extended XYZ's pbc="T T F" is a frame property to chemfiles; ASE takes a file
            // with a Lattice and no pbc as periodic on every axis.
            match frame.get("pbc") {
                Some(Property::String(text)) => {
                    let periodic = parse_pbc(&text)?;
                    if periodic.iter().any(|&p| p) && !has_cell {
                        return Err(format!("pbc=\"{text}\" makes an axis periodic, but the frame has no Lattice"));
                    }
                    return Ok((SimulationBox::new(box_from_cell(&cell).rows(), periodic), None));
                }
                Some(Property::Bool(p)) => {
                    if p && !has_cell {
                        return Err("pbc=T makes the axes periodic, but the frame has no Lattice".into());
                    }
                    return Ok((SimulationBox::new(box_from_cell(&cell).rows(), [p; 3]), None));
                }
                Some(other) => return Err(format!("its pbc property {other:?} is not three of T and F")),
                None => {}
            }
            if has_cell {
                let words = "the extended XYZ has a Lattice and no pbc: periodic on every axis (as ASE reads it)";
                return Ok((box_from_cell(&cell), Some(words.into())));
            }
            return Ok((SimulationBox::open(), Some("the XYZ file has no Lattice: open on every axis".into())));
        }
        if has_cell {
            let words = format!(
                "{format} files carry no periodicity flags: the cell is periodic on every axis (as ASE reads it)"
            );
            Ok((box_from_cell(&cell), Some(words)))
        } else {
            Ok((SimulationBox::open(), Some(format!("the {format} file has no cell: open on every axis"))))
        }
    }
}

/// Extended XYZ's pbc: three of T/F (True/False, 1/0), as ASE writes and reads it.
fn parse_pbc(text: &str) -> Result<[bool; 3], String> {
    let flags: Vec<Option<bool>> = text
        .split_whitespace()
        .map(|w| match w.to_ascii_lowercase().as_str() {
            "t" | "true" | "1" => Some(true),
            "f" | "false" | "0" => Some(false),
            _ => None,
        })
        .collect();
    match flags.as_slice() {
        [Some(a), Some(b), Some(c)] => Ok([*a, *b, *c]),
        _ => Err(format!("its pbc=\"{text}\" is not three of T and F")),
    }
}

/// chemfiles reads the extended XYZ comment line only when its Properties start with
/// species:S:1:pos:R:3; any other Lattice line would be dropped without a word.
fn refuse_ignored_lattice(path: &Path) -> Result<(), ReadError> {
    use std::io::BufRead;
    let Ok(file) = std::fs::File::open(path) else { return Ok(()) }; // chemfiles reports it
    let comment = std::io::BufReader::new(file).split(b'\n').nth(1).and_then(|l| l.ok()).unwrap_or_default();
    let comment = String::from_utf8_lossy(&comment);
    if comment.contains("Lattice=") && !comment.contains("species:S:1:pos:R:3") {
        return Err(ReadError::new(
            path,
            "line 2",
            "a Lattice whose Properties do not start with species:S:1:pos:R:3: chemfiles would drop the cell",
        ));
    }
    Ok(())
}

/// A chemfiles error about the file as a whole.
fn whole(path: &Path, error: chemfiles::Error) -> ReadError {
    ReadError::new(path, "", error.message)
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
