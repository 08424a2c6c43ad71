//! The list's columns written as text, CSV, one .npz or a folder of .npy files. Files are
//! written under a temporary name beside their place and take their name only when the whole
//! run succeeded: a failed run leaves nothing behind.

use clap::ValueEnum;
use npyz::WriterBuilder;
use octocell::NeighborList;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// A column of the list.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Column {
    /// First point of the pair.
    I,
    /// Second point.
    J,
    /// Periodic shift S (three integers): r_ij = x_j - x_i + S . box.
    Shift,
    /// |r_ij|.
    Distance,
    /// r_ij (three numbers).
    Vector,
}

/// How the list is written.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum OutputFormat {
    /// Columns separated by spaces, no header.
    Text,
    /// Comma-separated with a header line.
    Csv,
    /// One NumPy archive: an array per column.
    Npz,
    /// A folder with one .npy file per column.
    Npy,
}

/// The columns asked for, each once, in the order given.
pub fn columns(asked: &[Column]) -> Result<Vec<Column>, String> {
    let mut columns = Vec::new();
    for c in asked {
        if !columns.contains(c) {
            columns.push(*c);
        }
    }
    if columns.is_empty() {
        return Err("--columns needs at least one of i, j, shift, distance, vector".into());
    }
    Ok(columns)
}

/// Names of a column's fields in a CSV header, and of its array in .npz and .npy.
fn header(column: Column) -> &'static [&'static str] {
    match column {
        Column::I => &["i"],
        Column::J => &["j"],
        Column::Shift => &["shift_a", "shift_b", "shift_c"],
        Column::Distance => &["distance"],
        Column::Vector => &["vector_x", "vector_y", "vector_z"],
    }
}

fn array_name(column: Column) -> &'static str {
    match column {
        Column::I => "i",
        Column::J => "j",
        Column::Shift => "shift",
        Column::Distance => "distance",
        Column::Vector => "vector",
    }
}

/// The error of a write to standard output after its reader closed it (`| head`): the run
/// stops there, quietly.
pub const CLOSED_STDOUT: &str = "standard output was closed";

pub fn stdout_error(e: std::io::Error) -> String {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        CLOSED_STDOUT.to_string()
    } else {
        format!("cannot write to standard output: {e}")
    }
}

/// Where the lists of a run go.
pub struct Outputs {
    /// The name given, "-" for standard output.
    path: String,
    format: OutputFormat,
    columns: Vec<Column>,
    /// One output per frame, named by `{frame}` in the path.
    per_frame: bool,
    /// Several frames in one text or CSV stream: a leading frame column.
    frame_column: bool,
    /// The one stream of a run that writes a single file.
    stream: Option<Staged>,
    /// Files finished and waiting for the end of the run.
    done: Vec<Staged>,
    header_written: bool,
}

impl Outputs {
    pub fn new(path: &str, format: Option<OutputFormat>, columns: &[Column], frames: usize) -> Result<Outputs, String> {
        let to_stdout = path == "-";
        let format = match format {
            Some(f) => f,
            None if to_stdout => OutputFormat::Text,
            None => format_of(path)?,
        };
        if to_stdout && matches!(format, OutputFormat::Npz | OutputFormat::Npy) {
            return Err("--output - writes text or CSV: give a file name for .npz or .npy".into());
        }
        if !to_stdout {
            // Before any search: a run that cannot write its output stops at once.
            let place = Path::new(path);
            let parent = place.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
            if !parent.is_dir() {
                return Err(format!("cannot write {path}: there is no folder {}", parent.display()));
            }
            if format != OutputFormat::Npy && place.is_dir() {
                return Err(format!("cannot write {path}: it is a directory"));
            }
        }
        let per_frame = path.contains("{frame}");
        if frames > 1 && !per_frame && matches!(format, OutputFormat::Npz | OutputFormat::Npy) {
            return Err(format!(
                "{frames} frames into one {path}: put {{frame}} in the name (e.g. pairs_{{frame}}.npz) for one file per frame"
            ));
        }
        Ok(Outputs {
            path: path.to_string(),
            format,
            columns: columns.to_vec(),
            per_frame,
            frame_column: frames > 1 && !per_frame,
            stream: None,
            done: Vec::new(),
            header_written: false,
        })
    }

    pub fn to_stdout(&self) -> bool {
        self.path == "-"
    }

    /// Writes the list of `frame`.
    pub fn write(&mut self, list: &NeighborList, frame: usize) -> Result<(), String> {
        let shown = self.path.clone();
        let fail = |e: std::io::Error| format!("cannot write {shown}: {e}");
        if self.to_stdout() {
            let mut out = BufWriter::new(std::io::stdout().lock());
            self.write_rows(&mut out, list, frame).map_err(stdout_error)?;
            return out.flush().map_err(stdout_error);
        }
        let path = PathBuf::from(self.path.replace("{frame}", &frame.to_string()));
        match self.format {
            OutputFormat::Text | OutputFormat::Csv => {
                if self.per_frame {
                    self.header_written = false;
                    let mut staged = Staged::file(path)?;
                    self.write_rows(staged.writer(), list, frame).map_err(fail)?;
                    self.done.push(staged);
                } else {
                    let mut staged = match self.stream.take() {
                        Some(s) => s,
                        None => Staged::file(path)?,
                    };
                    let result = self.write_rows(staged.writer(), list, frame);
                    self.stream = Some(staged);
                    result.map_err(fail)?;
                }
            }
            OutputFormat::Npz => {
                let mut staged = Staged::file(path)?;
                write_npz(staged.writer(), list, &self.columns).map_err(fail)?;
                self.done.push(staged);
            }
            OutputFormat::Npy => {
                let staged = Staged::folder(path)?;
                write_npy(&staged.temporary, list, &self.columns).map_err(fail)?;
                self.done.push(staged);
            }
        }
        Ok(())
    }

    fn write_rows(&mut self, out: &mut impl Write, list: &NeighborList, frame: usize) -> std::io::Result<()> {
        let csv = self.format == OutputFormat::Csv;
        let sep = if csv { "," } else { " " };
        if csv && !self.header_written {
            let mut names: Vec<&str> = if self.frame_column { vec!["frame"] } else { vec![] };
            names.extend(self.columns.iter().flat_map(|c| header(*c).iter().copied()));
            writeln!(out, "{}", names.join(","))?;
            self.header_written = true;
        }
        let pairs = list.pairs();
        let shifts = list.shifts();
        let distances = list.distances();
        let vectors = list.vectors();
        for (n, [i, j]) in pairs.iter().enumerate() {
            let mut first = true;
            let mut field = |out: &mut dyn Write, value: &dyn std::fmt::Debug| -> std::io::Result<()> {
                if !first {
                    out.write_all(sep.as_bytes())?;
                }
                first = false;
                write!(out, "{value:?}")
            };
            if self.frame_column {
                field(out, &frame)?;
            }
            for column in &self.columns {
                match column {
                    Column::I => field(out, i)?,
                    Column::J => field(out, j)?,
                    Column::Shift => {
                        for v in shifts.expect("shifts are always computed")[n] {
                            field(out, &v)?;
                        }
                    }
                    Column::Distance => field(out, &distances.expect("asked for")[n])?,
                    Column::Vector => {
                        for v in vectors.expect("asked for")[n] {
                            field(out, &v)?;
                        }
                    }
                }
            }
            writeln!(out)?;
        }
        Ok(())
    }

    /// Gives every output its name; before this, a failure leaves nothing.
    pub fn commit(mut self) -> Result<(), String> {
        if let Some(stream) = self.stream.take() {
            self.done.push(stream);
        }
        for staged in std::mem::take(&mut self.done) {
            staged.commit()?;
        }
        Ok(())
    }
}

/// The output format of a file name.
fn format_of(path: &str) -> Result<OutputFormat, String> {
    let p = Path::new(path);
    if path.ends_with('/') || p.is_dir() {
        return Ok(OutputFormat::Npy);
    }
    match p.extension().map(|e| e.to_string_lossy().to_lowercase()).as_deref() {
        Some("csv") => Ok(OutputFormat::Csv),
        Some("npz") => Ok(OutputFormat::Npz),
        Some("txt" | "dat") => Ok(OutputFormat::Text),
        None => Ok(OutputFormat::Npy),
        Some(other) => Err(format!(
            "--output {path}: .{other} is no output format (.csv, .npz, .txt, a folder for .npy): give --output-format"
        )),
    }
}

fn write_npz(out: &mut BufWriter<File>, list: &NeighborList, columns: &[Column]) -> std::io::Result<()> {
    let mut npz = npyz::npz::NpzWriter::new(out);
    let n = list.len() as u64;
    // Stored, as numpy.savez does; zip64 when an array may pass 4 GiB.
    let options = npyz::zip::write::FileOptions::default()
        .compression_method(npyz::zip::CompressionMethod::Stored)
        .large_file(n * 24 >= u32::MAX as u64);
    for &column in columns {
        let name = array_name(column);
        match column {
            Column::I | Column::J => {
                let k = (column == Column::J) as usize;
                let mut w = npz.array::<u32>(name, options)?.default_dtype().shape(&[n]).begin_nd()?;
                w.extend(list.pairs().iter().map(|p| p[k]))?;
                w.finish()?;
            }
            Column::Shift => {
                let mut w = npz.array::<i32>(name, options)?.default_dtype().shape(&[n, 3]).begin_nd()?;
                w.extend(list.shifts().expect("computed").iter().flatten().copied())?;
                w.finish()?;
            }
            Column::Distance => {
                let mut w = npz.array::<f64>(name, options)?.default_dtype().shape(&[n]).begin_nd()?;
                w.extend(list.distances().expect("asked for").iter().copied())?;
                w.finish()?;
            }
            Column::Vector => {
                let mut w = npz.array::<f64>(name, options)?.default_dtype().shape(&[n, 3]).begin_nd()?;
                w.extend(list.vectors().expect("asked for").iter().flatten().copied())?;
                w.finish()?;
            }
        }
    }
    npz.zip_writer().finish().map_err(std::io::Error::other)?;
    Ok(())
}

fn write_npy(dir: &Path, list: &NeighborList, columns: &[Column]) -> std::io::Result<()> {
    let n = list.len() as u64;
    for &column in columns {
        let path = dir.join(format!("{}.npy", array_name(column)));
        match column {
            Column::I => write_array(&path, &[n], list.pairs().iter().map(|p| p[0]))?,
            Column::J => write_array(&path, &[n], list.pairs().iter().map(|p| p[1]))?,
            Column::Shift => write_array(&path, &[n, 3], list.shifts().expect("computed").iter().flatten().copied())?,
            Column::Distance => write_array(&path, &[n], list.distances().expect("asked for").iter().copied())?,
            Column::Vector => {
                write_array(&path, &[n, 3], list.vectors().expect("asked for").iter().flatten().copied())?
            }
        }
    }
    Ok(())
}

fn write_array<T: npyz::AutoSerialize>(
    path: &Path,
    shape: &[u64],
    data: impl Iterator<Item = T>,
) -> std::io::Result<()> {
    let file = BufWriter::new(File::create(path)?);
    let mut writer = npyz::WriteOptions::new().default_dtype().shape(shape).writer(file).begin_nd()?;
    writer.extend(data)?;
    writer.finish()
}

/// A file or folder written under a temporary name beside `path`, renamed to `path` by
/// `commit` and removed if dropped before.
pub struct Staged {
    path: PathBuf,
    temporary: PathBuf,
    writer: Option<BufWriter<File>>,
    committed: bool,
}

impl Staged {
    fn temporary_name(path: &Path) -> Result<PathBuf, String> {
        let name = path.file_name().ok_or_else(|| format!("cannot write {}: no file name", path.display()))?;
        let parent = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        Ok(parent.join(format!(".{}.octocell-partial-{}", name.to_string_lossy(), std::process::id())))
    }

    pub fn file(path: PathBuf) -> Result<Staged, String> {
        if path.is_dir() {
            return Err(format!("cannot write {}: it is a directory", path.display()));
        }
        let temporary = Staged::temporary_name(&path)?;
        let file = File::create(&temporary).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        Ok(Staged { path, temporary, writer: Some(BufWriter::new(file)), committed: false })
    }

    fn folder(path: PathBuf) -> Result<Staged, String> {
        if path.exists() && !path.is_dir() {
            return Err(format!("cannot write .npy files into {}: it is a file", path.display()));
        }
        let temporary = Staged::temporary_name(&path)?;
        std::fs::create_dir_all(&temporary).map_err(|e| format!("cannot write into {}: {e}", path.display()))?;
        Ok(Staged { path, temporary, writer: None, committed: false })
    }

    fn writer(&mut self) -> &mut BufWriter<File> {
        self.writer.as_mut().expect("a staged file")
    }

    pub fn write_all(&mut self, bytes: &[u8]) -> Result<(), String> {
        let path = self.path.display().to_string();
        self.writer().write_all(bytes).map_err(|e| format!("cannot write {path}: {e}"))
    }

    pub fn commit(mut self) -> Result<(), String> {
        let fail = |e: std::io::Error| format!("cannot write {}: {e}", self.path.display());
        match self.writer.take() {
            Some(mut writer) => {
                writer.flush().map_err(fail)?;
                writer.get_ref().sync_all().map_err(fail)?;
                drop(writer);
                std::fs::rename(&self.temporary, &self.path).map_err(fail)?;
            }
            None if !self.path.exists() => std::fs::rename(&self.temporary, &self.path).map_err(fail)?,
            None => {
                for entry in std::fs::read_dir(&self.temporary).map_err(fail)? {
                    let entry = entry.map_err(fail)?;
                    std::fs::rename(entry.path(), self.path.join(entry.file_name())).map_err(fail)?;
                }
                std::fs::remove_dir(&self.temporary).map_err(fail)?;
            }
        }
        self.committed = true;
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.committed {
            self.writer = None;
            let _ = if self.temporary.is_dir() {
                std::fs::remove_dir_all(&self.temporary)
            } else {
                std::fs::remove_file(&self.temporary)
            };
        }
    }
}
