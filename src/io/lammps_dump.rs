//! LAMMPS text dumps (`dump atom`, `dump custom`), read here rather than through chemfiles:
//! chemfiles 0.10 takes a triclinic dump's bounding box for its cell and drops the boundary
//! flags. The layout is that of LAMMPS's `dump` command:
//!
//! ```text
//! ITEM: TIMESTEP
//! 100
//! ITEM: NUMBER OF ATOMS
//! 2
//! ITEM: BOX BOUNDS xy xz yz pp pp ff     (or "pp pp ff" alone, or "abc origin pp pp ff")
//! xlo_bound xhi_bound xy
//! ylo_bound yhi_bound xz
//! zlo_bound zhi_bound yz
//! ITEM: ATOMS id type x y z             (or xs ys zs, xu yu zu, xsu ysu zsu)
//! 1 1 0.5 0.5 0.5
//! 2 1 1.5 0.5 0.5
//! ```
//!
//! As ASE reads them: atoms sorted by id; coordinates from x, else xs, else xu, else xsu;
//! an axis periodic when its flag is `pp`. Dumps older than LAMMPS's 7Jul09 version have no
//! flags (ASE cannot read them): they are taken as periodic on every axis, LAMMPS's default.

use super::{ReadError, System};
use crate::SimulationBox;
use std::fs::File;
use std::io::{BufRead, BufReader, Seek, SeekFrom};
use std::path::{Path, PathBuf};

/// A dump file with the offset of each frame, found when it is opened.
pub(super) struct DumpFile {
    path: PathBuf,
    file: BufReader<File>,
    /// Byte offset and line number (1-based) of each frame's `ITEM: TIMESTEP` line.
    frames: Vec<(u64, usize)>,
}

/// The coordinate columns ASE and LAMMPS know, in the order ASE prefers them, and whether
/// they are fractions of the box.
const COORDINATES: [([&str; 3], bool); 4] =
    [(["x", "y", "z"], false), (["xs", "ys", "zs"], true), (["xu", "yu", "zu"], false), (["xsu", "ysu", "zsu"], true)];

impl DumpFile {
    pub(super) fn open(path: &Path) -> Result<DumpFile, ReadError> {
        let fail = |message: String| ReadError::new(path, "", message);
        let file = File::open(path).map_err(|e| fail(e.to_string()))?;
        let mut reader = BufReader::new(file);
        let mut frames = Vec::new();
        let (mut offset, mut number, mut line) = (0u64, 0usize, Vec::new());
        loop {
            line.clear();
            let n = reader.read_until(b'\n', &mut line).map_err(|e| fail(e.to_string()))?;
            if n == 0 {
                break;
            }
            number += 1;
            if line.starts_with(b"ITEM: TIMESTEP") {
                frames.push((offset, number));
            } else if number == 1 {
                return Err(ReadError::new(path, "line 1", "expected 'ITEM: TIMESTEP': this is no LAMMPS text dump"));
            }
            offset += n as u64;
        }
        if frames.is_empty() {
            return Err(fail("the file is empty: no 'ITEM: TIMESTEP'".into()));
        }
        Ok(DumpFile { path: path.to_path_buf(), file: reader, frames })
    }

    pub(super) fn len(&self) -> usize {
        self.frames.len()
    }

    /// Frame `step` (0-based).
    pub(super) fn read(&mut self, step: usize) -> Result<System, ReadError> {
        let (offset, first_line) = self.frames[step];
        self.file.seek(SeekFrom::Start(offset)).map_err(|e| ReadError::new(&self.path, "", e.to_string()))?;
        let end = self.frames.get(step + 1).map_or(usize::MAX, |f| f.1);
        let mut lines =
            Lines { file: &mut self.file, path: &self.path, number: first_line - 1, end, text: String::new() };
        read_frame(&mut lines, step)
    }
}

/// The lines of one frame, numbered as in the file.
struct Lines<'a> {
    file: &'a mut BufReader<File>,
    path: &'a Path,
    /// The number of the line last read.
    number: usize,
    /// The first line of the next frame.
    end: usize,
    text: String,
}

impl Lines<'_> {
    /// Reads the next line of the frame into `text`: false at its end.
    fn advance(&mut self) -> Result<bool, ReadError> {
        if self.number + 1 >= self.end {
            return Ok(false);
        }
        self.text.clear();
        let n = self.file.read_line(&mut self.text).map_err(|e| self.error(e.to_string()))?;
        if n == 0 {
            return Ok(false);
        }
        self.number += 1;
        let kept = self.text.trim_end().len();
        self.text.truncate(kept);
        Ok(true)
    }

    /// The next line, which must exist: `what` names what it should hold.
    fn expect(&mut self, what: &str) -> Result<String, ReadError> {
        if self.advance()? {
            Ok(self.text.clone())
        } else {
            Err(ReadError::new(
                self.path,
                &format!("line {}", self.number + 1),
                format!("the frame ends before {what}"),
            ))
        }
    }

    fn error(&self, message: impl Into<String>) -> ReadError {
        ReadError::new(self.path, &format!("line {}", self.number), message)
    }
}

fn read_frame(lines: &mut Lines, step: usize) -> Result<System, ReadError> {
    lines.expect("ITEM: TIMESTEP")?;
    lines.expect("the timestep")?;
    let mut count: Option<usize> = None;
    let mut cell: Option<Cell> = None;
    let mut line = lines.expect("ITEM: NUMBER OF ATOMS")?;
    loop {
        let Some(item) = line.strip_prefix("ITEM: ") else {
            return Err(lines.error(format!("expected an ITEM line, found '{}'", shorten(&line))));
        };
        if item.starts_with("NUMBER OF ATOMS") {
            let text = lines.expect("the number of atoms")?;
            count =
                Some(text.trim().parse().map_err(|_| lines.error(format!("'{}' is no atom count", shorten(&text))))?);
        } else if let Some(words) = item.strip_prefix("BOX BOUNDS") {
            cell = Some(read_cell(lines, words)?);
        } else if let Some(columns) = item.strip_prefix("ATOMS") {
            let count = count.ok_or_else(|| lines.error("ITEM: ATOMS before ITEM: NUMBER OF ATOMS"))?;
            let cell = cell.ok_or_else(|| lines.error("ITEM: ATOMS before ITEM: BOX BOUNDS"))?;
            let points = read_atoms(lines, columns, count, &cell, step)?;
            return Ok(System { points, simbox: SimulationBox::new(cell.rows, cell.periodic), assumed: cell.assumed });
        } else {
            // ITEM: UNITS, ITEM: TIME, ...: skip its lines.
            loop {
                if !lines.advance()? {
                    return Err(lines.error("the frame ends before ITEM: ATOMS"));
                }
                if lines.text.starts_with("ITEM:") {
                    break;
                }
            }
            line = lines.text.clone();
            continue;
        }
        line = lines.expect("ITEM: ATOMS")?;
    }
}

struct Cell {
    rows: [[f64; 3]; 3],
    origin: [f64; 3],
    periodic: [bool; 3],
    assumed: Option<String>,
}

/// The box of `ITEM: BOX BOUNDS <words>` and its three lines.
fn read_cell(lines: &mut Lines, words: &str) -> Result<Cell, ReadError> {
    let words: Vec<&str> = words.split_whitespace().collect();
    let general = words.first() == Some(&"abc");
    let tilted = words.contains(&"xy");
    let flags: Vec<&str> =
        words.iter().copied().filter(|w| !matches!(*w, "abc" | "origin" | "xy" | "xz" | "yz")).collect();
    let (periodic, assumed) = match flags.as_slice() {
        [] => (
            [true; 3],
            Some("the dump has no boundary flags: periodic on every axis (LAMMPS's default boundary)".to_string()),
        ),
        [a, b, c] => {
            let mut periodic = [false; 3];
            for (k, flag) in [a, b, c].iter().enumerate() {
                let valid = flag.len() == 2 && flag.chars().all(|c| "pfsm".contains(c));
                let mixed = flag.contains('p') && **flag != "pp";
                if !valid || mixed {
                    return Err(lines.error(format!(
                        "boundary flag '{flag}' of axis {}: LAMMPS flags are pp, or two of f, s, m",
                        "xyz".as_bytes()[k] as char
                    )));
                }
                periodic[k] = **flag == "pp";
            }
            (periodic, None)
        }
        _ => return Err(lines.error(format!("expected three boundary flags in ITEM: BOX BOUNDS, got {flags:?}"))),
    };
    let width = if general {
        4
    } else if tilted {
        3
    } else {
        2
    };
    let mut values = [[0.0; 4]; 3];
    let mut at_line = [0; 3];
    for (row, at) in values.iter_mut().zip(&mut at_line) {
        let text = lines.expect("the three lines of BOX BOUNDS")?;
        let numbers: Vec<f64> = text
            .split_whitespace()
            .map(|w| w.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| lines.error(format!("'{}' is no line of {width} numbers", shorten(&text))))?;
        if numbers.len() != width || numbers.iter().any(|v| !v.is_finite()) {
            return Err(lines.error(format!("expected {width} finite numbers, got '{}'", shorten(&text))));
        }
        row[..width].copy_from_slice(&numbers);
        *at = lines.number;
    }
    let check = |lo: f64, hi: f64, axis: usize, lines: &Lines| {
        if hi > lo {
            Ok(hi - lo)
        } else {
            let record = format!("line {}", at_line[axis]);
            let name = "xyz".as_bytes()[axis] as char;
            Err(ReadError::new(
                lines.path,
                &record,
                format!("the box bounds of axis {name} are empty or reversed ({lo} to {hi})"),
            ))
        }
    };
    if general {
        let rows = [
            [values[0][0], values[0][1], values[0][2]],
            [values[1][0], values[1][1], values[1][2]],
            [values[2][0], values[2][1], values[2][2]],
        ];
        return Ok(Cell { rows, origin: [values[0][3], values[1][3], values[2][3]], periodic, assumed });
    }
    // Triclinic dumps give the bounding box of the tilted cell; LAMMPS's dump documentation
    // gives the cell from it: xlo = xlo_bound - min(0, xy, xz, xy + xz), and so on.
    let (xy, xz, yz) = if tilted { (values[0][2], values[1][2], values[2][2]) } else { (0.0, 0.0, 0.0) };
    let xlo = values[0][0] - 0f64.min(xy).min(xz).min(xy + xz);
    let xhi = values[0][1] - 0f64.max(xy).max(xz).max(xy + xz);
    let ylo = values[1][0] - 0f64.min(yz);
    let yhi = values[1][1] - 0f64.max(yz);
    let (zlo, zhi) = (values[2][0], values[2][1]);
    let a = check(xlo, xhi, 0, lines)?;
    let b = check(ylo, yhi, 1, lines)?;
    let c = check(zlo, zhi, 2, lines)?;
    Ok(Cell { rows: [[a, 0.0, 0.0], [xy, b, 0.0], [xz, yz, c]], origin: [xlo, ylo, zlo], periodic, assumed })
}

/// The `count` atom lines after `ITEM: ATOMS <columns>`, sorted by id when there is one.
fn read_atoms(
    lines: &mut Lines,
    columns: &str,
    count: usize,
    cell: &Cell,
    step: usize,
) -> Result<Vec<[f64; 3]>, ReadError> {
    let names: Vec<&str> = columns.split_whitespace().collect();
    let find = |name: &str| names.iter().position(|n| *n == name);
    let Some((at, scaled)) =
        COORDINATES.iter().find_map(|(axes, scaled)| Some(([find(axes[0])?, find(axes[1])?, find(axes[2])?], *scaled)))
    else {
        return Err(lines.error("no coordinate columns (x y z, xs ys zs, xu yu zu or xsu ysu zsu) in ITEM: ATOMS"));
    };
    let id = find("id");
    let mut atoms: Vec<(i64, [f64; 3])> = Vec::with_capacity(count.min(1 << 24));
    for k in 0..count {
        if !lines.advance()? {
            return Err(
                lines.error(format!("the frame ends after {k} of its {count} atoms (truncated, or a wrong count)"))
            );
        }
        let text = lines.text.as_str();
        let fields: Vec<&str> = text.split_whitespace().collect();
        if fields.len() != names.len() {
            return Err(lines.error(format!(
                "atom {} of frame {step}: {} values for {} columns in '{}'",
                k + 1,
                fields.len(),
                names.len(),
                shorten(text)
            )));
        }
        let mut x = [0.0; 3];
        for (axis, &column) in at.iter().enumerate() {
            x[axis] = match fields[column].parse::<f64>() {
                Ok(v) if v.is_finite() => v,
                _ => {
                    return Err(lines.error(format!(
                        "atom {} of frame {step}: '{}' is no finite coordinate",
                        k + 1,
                        shorten(fields[column])
                    )))
                }
            };
        }
        let key = match id {
            Some(column) => fields[column].parse::<i64>().map_err(|_| {
                lines.error(format!("atom {} of frame {step}: '{}' is no atom id", k + 1, shorten(fields[column])))
            })?,
            None => k as i64,
        };
        if scaled {
            let s = x;
            for (axis, value) in x.iter_mut().enumerate() {
                *value = cell.origin[axis]
                    + s[0] * cell.rows[0][axis]
                    + s[1] * cell.rows[1][axis]
                    + s[2] * cell.rows[2][axis];
            }
        }
        atoms.push((key, x));
    }
    if id.is_some() {
        atoms.sort_by_key(|a| a.0);
        if let Some(w) = atoms.windows(2).find(|w| w[0].0 == w[1].0) {
            return Err(ReadError::new(
                lines.path,
                &format!("frame {step}"),
                format!("atom id {} appears twice", w[0].0),
            ));
        }
    }
    Ok(atoms.into_iter().map(|a| a.1).collect())
}

/// A piece of a line fit for a message.
fn shorten(text: &str) -> String {
    let mut short: String = text.chars().take(60).map(|c| if c.is_control() { '?' } else { c }).collect();
    if text.chars().nth(60).is_some() {
        short.push_str("...");
    }
    short
}
