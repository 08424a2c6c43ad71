//! Structure files (feature `chemfiles`): every frame of a file as points and a box, read as
//! ASE reads the same file, or refused with a message that names the file and the record.
//!
//! Formats come from the extension ([`format_of`]) or from a name. LAMMPS text dumps are read
//! by octocell itself (`lammps_dump.rs`); every other format through chemfiles
//! (`chemfiles_files.rs`), with the per-axis `pbc` of extended XYZ applied on top.
//!
//! Periodicity, where the file says nothing about it (formats without flags), follows ASE: a
//! cell is periodic on every axis, no cell is open on every axis. [`StructureFile::assumed`]
//! says which convention was taken, so that a tool can tell its user.

mod chemfiles_files;
mod lammps_dump;

pub use chemfiles_files::{box_from_cell, cell_from_box, chemfiles_warnings, frame_system, write_system};

use crate::geometry::simulation_box::Basis;
use crate::{Error, SimulationBox};
use std::path::{Path, PathBuf};

/// The format name octocell reads LAMMPS text dumps under (chemfiles calls it "LAMMPS").
pub const LAMMPS_DUMP: &str = "LAMMPS dump";

/// Extensions and the format each stands for. A compressed file (`.gz`, `.xz`, `.bz2`) is
/// named by the extension before its compression's.
pub const EXTENSIONS: [(&str, &str); 27] = [
    ("xyz", "XYZ"),
    ("extxyz", "XYZ"),
    ("pdb", "PDB"),
    ("ent", "PDB"),
    ("cif", "CIF"),
    ("mmcif", "mmCIF"),
    ("data", "LAMMPS Data"),
    ("lmp", "LAMMPS Data"),
    ("lammpsdata", "LAMMPS Data"),
    ("lammpstrj", LAMMPS_DUMP),
    ("dump", LAMMPS_DUMP),
    ("lammpsdump", LAMMPS_DUMP),
    ("gro", "GRO"),
    ("mol2", "MOL2"),
    ("sdf", "SDF"),
    ("xtc", "XTC"),
    ("trr", "TRR"),
    ("dcd", "DCD"),
    ("nc", "Amber NetCDF"),
    ("ncrst", "Amber Restart"),
    ("arc", "Tinker"),
    ("cssr", "CSSR"),
    ("tng", "TNG"),
    ("mmtf", "MMTF"),
    ("cml", "CML"),
    ("tpr", "TPR"),
    ("smi", "SMI"),
];

/// The points and box of one frame.
#[derive(Clone, Debug)]
pub struct System {
    /// Positions as the file gives them (in Angstrom for formats whose unit is nm).
    pub points: Vec<[f64; 3]>,
    /// The cell as rows, periodic per axis.
    pub simbox: SimulationBox,
    /// The periodicity convention taken where the file says nothing, in words.
    pub assumed: Option<String>,
}

/// A file that could not be read: the file, the record (a line, a frame, a property) and
/// what is wrong with it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ReadError {
    /// The file.
    pub path: PathBuf,
    /// Where in the file ("line 12", "frame 3"), or empty when it is the file as a whole.
    pub record: String,
    /// What is wrong.
    pub message: String,
}

impl ReadError {
    pub(crate) fn new(path: &Path, record: &str, message: impl Into<String>) -> ReadError {
        ReadError { path: path.to_path_buf(), record: record.to_string(), message: message.into() }
    }
}

impl std::fmt::Display for ReadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.record.is_empty() {
            write!(f, "{}: {}", self.path.display(), self.message)
        } else {
            write!(f, "{}: {}: {}", self.path.display(), self.record, self.message)
        }
    }
}

impl std::error::Error for ReadError {}

/// The format of `path`: `format` when it is given, else the one of its extension.
///
/// # Errors
/// An unknown or missing extension with no `format`, or a compressed LAMMPS dump.
///
/// ```
/// assert_eq!(octocell::io::format_of("a/b.extxyz".as_ref(), "").unwrap(), "XYZ");
/// assert_eq!(octocell::io::format_of("b.data.gz".as_ref(), "").unwrap(), "LAMMPS Data / GZ");
/// assert_eq!(octocell::io::format_of("b.dump".as_ref(), "").unwrap(), "LAMMPS dump");
/// assert_eq!(octocell::io::format_of("b.txt".as_ref(), "XYZ").unwrap(), "XYZ");
/// assert!(octocell::io::format_of("b.txt".as_ref(), "").is_err());
/// ```
pub fn format_of(path: &Path, format: &str) -> Result<String, ReadError> {
    if !format.is_empty() {
        // chemfiles' name of the dump format is read by octocell's own reader.
        return Ok(if format == "LAMMPS" { LAMMPS_DUMP.to_string() } else { format.to_string() });
    }
    let name = path.file_name().map(|n| n.to_string_lossy().to_lowercase()).unwrap_or_default();
    let mut parts: Vec<&str> = name.split('.').skip(1).collect();
    let compression = match parts.last() {
        Some(&"gz") => Some("GZ"),
        Some(&"xz") => Some("XZ"),
        Some(&"bz2") => Some("BZ2"),
        _ => None,
    };
    if compression.is_some() {
        parts.pop();
    }
    let extension = parts.last().copied().unwrap_or("");
    let Some(&(_, format)) = EXTENSIONS.iter().find(|(e, _)| *e == extension) else {
        let known: Vec<&str> = EXTENSIONS.iter().map(|e| e.0).collect();
        return Err(ReadError::new(
            path,
            "",
            format!("no known extension (one of .{}): give the format's name", known.join(", .")),
        ));
    };
    match compression {
        None => Ok(format.to_string()),
        Some(_) if format == LAMMPS_DUMP => {
            Err(ReadError::new(path, "", "compressed LAMMPS dumps are not read: decompress the file first"))
        }
        Some(c) => Ok(format!("{format} / {c}")),
    }
}

/// An open structure file: its frames read one at a time, in any order.
pub struct StructureFile {
    path: PathBuf,
    format: String,
    reader: Reader,
    assumed: Vec<String>,
}

enum Reader {
    Chemfiles(chemfiles_files::ChemfilesFile),
    Dump(lammps_dump::DumpFile),
}

impl StructureFile {
    /// Opens `path` as `format` (a name of [`EXTENSIONS`], any chemfiles format name, or
    /// empty to take the extension's).
    ///
    /// # Errors
    /// A missing or unreadable file, an unknown format, a file with no frame.
    ///
    /// ```no_run
    /// let mut file = octocell::io::StructureFile::open("run.lammpstrj", "").unwrap();
    /// for step in 0..file.len() {
    ///     let system = file.read(step).unwrap();
    ///     println!("frame {step}: {} points", system.points.len());
    /// }
    /// ```
    pub fn open(path: impl AsRef<Path>, format: &str) -> Result<StructureFile, ReadError> {
        let path = path.as_ref();
        if path.is_dir() {
            return Err(ReadError::new(path, "", "is a directory, not a structure file"));
        }
        let format = format_of(path, format)?;
        let reader = if format == LAMMPS_DUMP {
            Reader::Dump(lammps_dump::DumpFile::open(path)?)
        } else {
            Reader::Chemfiles(chemfiles_files::ChemfilesFile::open(path, &format)?)
        };
        StructureFile { path: path.to_path_buf(), format, reader, assumed: Vec::new() }.nonempty()
    }

    /// Reads a file held in memory, `name` standing for its path in messages.
    ///
    /// # Errors
    /// As [`open`](Self::open); a LAMMPS dump cannot be read from memory.
    ///
    /// ```
    /// let text: &'static [u8] = b"2\n\nAr 0 0 0\nAr 1 0 0\n";
    /// let mut file = octocell::io::StructureFile::from_bytes("two.xyz", text, "XYZ").unwrap();
    /// assert_eq!(file.read(0).unwrap().points.len(), 2);
    /// ```
    pub fn from_bytes(name: &str, bytes: &'static [u8], format: &str) -> Result<StructureFile, ReadError> {
        let path = Path::new(name);
        let format = format_of(path, format)?;
        if format == LAMMPS_DUMP {
            return Err(ReadError::new(path, "", "a LAMMPS dump is read from a file, not from memory"));
        }
        let reader = Reader::Chemfiles(chemfiles_files::ChemfilesFile::from_bytes(path, bytes, &format)?);
        StructureFile { path: path.to_path_buf(), format, reader, assumed: Vec::new() }.nonempty()
    }

    fn nonempty(self) -> Result<StructureFile, ReadError> {
        if self.is_empty() {
            let message = format!("no frame: the file is empty, or it is no {} file", self.format);
            return Err(ReadError::new(&self.path, "", message));
        }
        Ok(self)
    }

    /// The file's format name.
    pub fn format(&self) -> &str {
        &self.format
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        match &self.reader {
            Reader::Chemfiles(file) => file.len(),
            Reader::Dump(file) => file.len(),
        }
    }

    /// Whether the file holds no frame (never, for a file that opened).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Frame `step` (0-based): its points and box, checked. The convention taken for its
    /// periodicity, if the file does not say, is also kept in [`assumed`](Self::assumed).
    ///
    /// # Errors
    /// A step past the end, a malformed or truncated record, a non-finite position, a frame
    /// with no atom, a cell that is singular or not finite on a periodic axis.
    pub fn read(&mut self, step: usize) -> Result<System, ReadError> {
        if step >= self.len() {
            return Err(ReadError::new(
                &self.path,
                &format!("frame {step}"),
                format!("the file has {} frames (0 to {})", self.len(), self.len().saturating_sub(1)),
            ));
        }
        let system = match &mut self.reader {
            Reader::Chemfiles(file) => file.read(step)?,
            Reader::Dump(file) => file.read(step)?,
        };
        check_cell(&self.path, step, &system)?;
        if let Some(words) = &system.assumed {
            if !self.assumed.contains(words) {
                self.assumed.push(words.clone());
            }
        }
        Ok(system)
    }

    /// The periodicity conventions taken so far, each once.
    pub fn assumed(&self) -> &[String] {
        &self.assumed
    }
}

/// A periodic box must be one the search can use: a singular or non-finite cell is the
/// file's fault, and said so, rather than the search's.
fn check_cell(path: &Path, step: usize, system: &System) -> Result<(), ReadError> {
    let record = format!("the cell of frame {step}");
    let rows = system.simbox.rows();
    let why = match Basis::new(&system.simbox) {
        Ok(_) => return Ok(()),
        Err(Error::NonFiniteBox { row }) => format!("row {row} is not finite: {:?}", rows[row]),
        Err(Error::BoxOverflow { row, .. }) => format!("row {row} is too long to use: {:?}", rows[row]),
        Err(Error::SingularBox { .. }) => {
            format!("its periodic rows {rows:?} (periodic {:?}) are singular or zero", system.simbox.periodic())
        }
        Err(other) => other.to_string(),
    };
    Err(ReadError::new(path, &record, why))
}

/// Reads the first frame of a structure file; `format` is a format name or empty to take the
/// extension's (see [`StructureFile::open`]).
///
/// # Errors
/// As [`StructureFile::open`] and [`StructureFile::read`].
///
/// ```no_run
/// use octocell::{neighbor_list, Options};
/// let (points, simbox) = octocell::io::read_system("droplet.xyz", "").unwrap();
/// let list = neighbor_list(&points, &simbox, &Options::new(2.5)).unwrap();
/// println!("{} pairs", list.len());
/// ```
pub fn read_system(path: impl AsRef<Path>, format: &str) -> Result<(Vec<[f64; 3]>, SimulationBox), ReadError> {
    let system = StructureFile::open(path, format)?.read(0)?;
    Ok((system.points, system.simbox))
}
