//! `octocell`: the neighbour lists of a structure file's frames, or, with `--demo`, of the
//! shipped droplet searched with the octree and the grid.

mod output;

use clap::{Parser, ValueEnum};
use octocell::io::{StructureFile, System};
use octocell::{Algorithm, NeighborSearch, Options, SimulationBox, Traversal};
use output::{Column, OutputFormat, Outputs};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// The demo system, inside the binary so that it works wherever the tool is installed:
/// 20,000 particles of a Lennard-Jones droplet in a periodic box of side 1000.
const DEMO: &[u8] = include_bytes!("../data/droplet.xyz");
/// The demo's cutoff, in its Lennard-Jones units.
const DEMO_CUTOFF: f64 = 2.5;

#[derive(Parser, Debug)]
#[command(version, about = "Neighbour lists with octocell's octree linked-list cell list")]
struct Args {
    /// Structure file: XYZ and extended XYZ, PDB, CIF, LAMMPS data and dumps, GROMACS .gro, or
    /// another format chemfiles reads (see --format).
    file: Option<PathBuf>,
    /// Search the shipped droplet (20,000 points, cutoff 2.5 unless --cutoff) with both the
    /// octree and the grid, instead of a file.
    #[arg(long, conflicts_with = "file")]
    demo: bool,
    /// Format name when the extension does not tell: XYZ, PDB, CIF, "LAMMPS Data",
    /// "LAMMPS dump", GRO, or any chemfiles format name.
    #[arg(long, default_value = "")]
    format: String,
    /// Pairs closer than this are listed, in the file's length unit (Angstrom for .gro, which
    /// chemfiles converts from nm). Required, except with --demo.
    #[arg(long, allow_negative_numbers = true)]
    cutoff: Option<f64>,
    /// Which search runs.
    #[arg(long, value_enum, default_value_t = AlgorithmArg::Auto)]
    algorithm: AlgorithmArg,
    /// How the octree and grid walk their cells.
    #[arg(long, value_enum, default_value_t = TraversalArg::LeafPairs)]
    traversal: TraversalArg,
    /// Full list (both (i, j, S) and (j, i, -S)) instead of a half list.
    #[arg(long)]
    full: bool,
    /// Inclusive cutoff test r <= cutoff (LAMMPS) instead of r < cutoff.
    #[arg(long)]
    inclusive: bool,
    /// Periodicity per axis as three 0/1 digits (e.g. 110 for a slab), overriding the file's.
    #[arg(long)]
    pbc: Option<String>,
    /// Threads: 0 = all cores.
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Frames to search: "all", one frame ("3"), or a range "start:end" or "start:end:step" (end excluded,
    /// either end may be left out). The first frame by default.
    #[arg(long, default_value = "0")]
    frames: String,
    /// Verlet skin: from frame to frame, the search keeps its candidates at cutoff + skin and
    /// rebuilds them only when particles moved more than the skin allows.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    skin: f64,
    /// Searches per frame; the median time is reported (for timing).
    #[arg(long, default_value_t = 1)]
    repeat: usize,
    /// Where the list goes: FILE.csv, FILE.npz, FILE.txt (or any other name with --output-format),
    /// a folder of .npy files (one per column), or "-" for standard output (text or CSV).
    /// With several frames, "{frame}" in the name is replaced by the frame's number; without
    /// it, text and CSV get a leading frame column.
    #[arg(short, long)]
    output: Option<String>,
    /// The format of --output when its name does not tell.
    #[arg(long, value_enum)]
    output_format: Option<OutputFormat>,
    /// Columns of the list, comma-separated: i, j, shift, distance, vector.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "i,j,shift")]
    columns: Vec<Column>,
    /// Write the per-frame table (frame, points, pairs, ms, cell_bytes, search_bytes,
    /// rebuilt) as CSV to this file, or "-" for standard output.
    #[arg(long)]
    summary: Option<String>,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum AlgorithmArg {
    Auto,
    Octree,
    Grid,
    BruteForce,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum TraversalArg {
    LeafPairs,
    PerParticle,
}

fn main() -> ExitCode {
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        // A reader that stopped reading (`| head`) wants no more and no message.
        Err(message) if message == output::CLOSED_STDOUT => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("octocell: {message}");
            ExitCode::FAILURE
        }
    }
}

/// Reports go to standard output, unless it carries the data: then to standard error.
struct Report {
    to_stderr: bool,
    bar: indicatif::ProgressBar,
}

impl Report {
    fn line(&self, text: &str) {
        self.bar.suspend(|| {
            if self.to_stderr {
                eprintln!("{text}");
            } else {
                println!("{text}");
            }
        });
    }
}

/// One row of the per-frame table.
struct FrameRow {
    frame: usize,
    points: usize,
    pairs: usize,
    ms: f64,
    cell_bytes: usize,
    search_bytes: usize,
    rebuilt: bool,
}

const SUMMARY_HEADER: &str = "frame,points,pairs,ms,cell_bytes,search_bytes,rebuilt";

impl FrameRow {
    fn csv(&self) -> String {
        let FrameRow { frame, points, pairs, ms, cell_bytes, search_bytes, rebuilt } = self;
        format!("{frame},{points},{pairs},{ms:.3},{cell_bytes},{search_bytes},{}", *rebuilt as u8)
    }
}

fn run(args: Args) -> Result<(), String> {
    let opened = match &args.file {
        Some(path) => StructureFile::open(path, &args.format),
        None if args.demo => StructureFile::from_bytes("droplet.xyz (demo)", DEMO, "XYZ"),
        None => return Err("give a structure file and --cutoff, or --demo".into()),
    };
    show_chemfiles_warnings(None);
    let mut file = opened.map_err(|e| format!("cannot read {e}"))?;
    let cutoff = match args.cutoff {
        Some(cutoff) => cutoff,
        None if args.demo => DEMO_CUTOFF,
        None => return Err("--cutoff is required, in the file's length unit (only --demo has a default)".into()),
    };
    let pbc = args.pbc.as_deref().map(parse_pbc).transpose()?;
    let frames = parse_frames(&args.frames, file.len())?;
    let columns = output::columns(&args.columns)?;
    let mut outputs = match &args.output {
        Some(path) => Some(Outputs::new(path, args.output_format, &columns, frames.len())?),
        None => None,
    };
    let summary_to_stdout = args.summary.as_deref() == Some("-");
    let stdout_is_data = outputs.as_ref().is_some_and(|o| o.to_stdout()) || summary_to_stdout;
    if outputs.as_ref().is_some_and(|o| o.to_stdout()) && summary_to_stdout {
        return Err("--output - and --summary - would share standard output: send one to a file".into());
    }
    let mut summary = match &args.summary {
        Some(path) if path != "-" => Some(output::Staged::file(PathBuf::from(path))?),
        _ => None,
    };

    let mut options = Options::new(cutoff)
        .full(args.full)
        .inclusive(args.inclusive)
        .return_distances(columns.contains(&Column::Distance))
        .return_vectors(columns.contains(&Column::Vector))
        .n_threads(args.threads)
        .skin(args.skin)
        .traversal(match args.traversal {
            TraversalArg::LeafPairs => Traversal::LeafPairs,
            TraversalArg::PerParticle => Traversal::PerParticle,
        });
    let algorithms = if args.demo && matches!(args.algorithm, AlgorithmArg::Auto) {
        vec![Algorithm::Octree, Algorithm::Grid]
    } else {
        vec![match args.algorithm {
            AlgorithmArg::Auto => Algorithm::Auto,
            AlgorithmArg::Octree => Algorithm::Octree,
            AlgorithmArg::Grid => Algorithm::Grid,
            AlgorithmArg::BruteForce => Algorithm::BruteForce,
        }]
    };

    let steps = (frames.len() * algorithms.len() * args.repeat.max(1)) as u64;
    let bar = if steps > 1 && std::io::stderr().is_terminal() {
        let bar = indicatif::ProgressBar::new(steps);
        let style = indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} searches, {elapsed} (eta {eta})")
            .map_err(|e| e.to_string())?;
        bar.set_style(style);
        bar
    } else {
        indicatif::ProgressBar::hidden()
    };
    let report = Report { to_stderr: stdout_is_data, bar };
    let single = frames.len() == 1;
    if !single {
        report.line(&format!(
            "{:>6} {:>9} {:>11} {:>10} {:>11} {:>12} {:>7}",
            "frame", "points", "pairs", "ms", "cell_bytes", "search_bytes", "rebuilt"
        ));
    }
    let mut searches: Vec<NeighborSearch> = algorithms.iter().map(|_| NeighborSearch::new()).collect();
    let mut rows = Vec::new();
    let mut assumptions_shown = 0;
    for &frame in &frames {
        let read = file.read(frame);
        show_chemfiles_warnings(Some(&report.bar));
        let System { points, mut simbox, .. } = read.map_err(|e| format!("cannot read {e}"))?;
        if let Some(pbc) = pbc {
            simbox = SimulationBox::new(simbox.rows(), pbc);
        }
        for words in &file.assumed()[assumptions_shown..] {
            report.bar.suspend(|| eprintln!("octocell: {words} (--pbc to change)"));
        }
        assumptions_shown = file.assumed().len();
        if single {
            report.line(&format!(
                "{}: {} points ({}), box rows {:?}, periodic {:?}",
                args.file.as_ref().map_or("droplet.xyz (demo)".into(), |p| p.display().to_string()),
                points.len(),
                file.format(),
                simbox.rows(),
                simbox.periodic()
            ));
        }
        let mut counts = Vec::new();
        for (search, &algorithm) in searches.iter_mut().zip(&algorithms) {
            options.algorithm = algorithm;
            let mut times = Vec::new();
            for _ in 0..args.repeat.max(1) {
                let start = Instant::now();
                search.compute(&points, &simbox, &options).map_err(|e| format!("frame {frame}: {e}"))?;
                times.push(start.elapsed().as_secs_f64());
                report.bar.inc(1);
            }
            times.sort_by(f64::total_cmp);
            let list = search.list();
            let ms = times[times.len() / 2] * 1e3;
            if single {
                report.line(&format!(
                    "{:<12} {} pairs ({} list, r {} {}), {:.3} ms (median of {}), cell_bytes {}, search_bytes {}",
                    format!("{:?}", list.algorithm()),
                    list.len(),
                    if options.full { "full" } else { "half" },
                    if options.inclusive { "<=" } else { "<" },
                    options.cutoff,
                    ms,
                    times.len(),
                    list.cell_bytes(),
                    list.search_bytes(),
                ));
            }
            counts.push(list.len());
            let row = FrameRow {
                frame,
                points: points.len(),
                pairs: list.len(),
                ms,
                cell_bytes: list.cell_bytes(),
                search_bytes: list.search_bytes(),
                rebuilt: list.rebuilt(),
            };
            if !single {
                report.line(&format!(
                    "{:>6} {:>9} {:>11} {:>10.3} {:>11} {:>12} {:>7}",
                    row.frame, row.points, row.pairs, row.ms, row.cell_bytes, row.search_bytes, row.rebuilt as u8
                ));
            }
            rows.push(row);
        }
        if counts.windows(2).any(|w| w[0] != w[1]) {
            return Err(format!("frame {frame}: the algorithms disagree on the pair count: {counts:?}"));
        }
        if let Some(outputs) = &mut outputs {
            outputs.write(searches.last().expect("one algorithm at least").list(), frame)?;
        }
    }
    report.bar.finish_and_clear();
    let table = std::iter::once(SUMMARY_HEADER.to_string())
        .chain(rows.iter().map(FrameRow::csv))
        .map(|line| line + "\n")
        .collect::<String>();
    if summary_to_stdout {
        std::io::stdout().lock().write_all(table.as_bytes()).map_err(output::stdout_error)?;
    }
    if let Some(staged) = &mut summary {
        staged.write_all(table.as_bytes())?;
    }
    // Every output is complete: only now do the files take their names.
    if let Some(outputs) = outputs {
        outputs.commit()?;
    }
    if let Some(staged) = summary {
        staged.commit()?;
    }
    Ok(())
}

/// chemfiles' warnings, as text, on stderr.
fn show_chemfiles_warnings(bar: Option<&indicatif::ProgressBar>) {
    for warning in octocell::io::chemfiles_warnings() {
        let line = || eprintln!("octocell: warning from chemfiles: {warning}");
        match bar {
            Some(bar) => bar.suspend(line),
            None => line(),
        }
    }
}

fn parse_pbc(text: &str) -> Result<[bool; 3], String> {
    let digits: Vec<char> = text.chars().collect();
    if digits.len() != 3 || digits.iter().any(|c| *c != '0' && *c != '1') {
        return Err(format!("--pbc takes three 0/1 digits such as 111 or 110, got {text:?}"));
    }
    Ok([digits[0] == '1', digits[1] == '1', digits[2] == '1'])
}

/// The frames of `--frames` in a file of `count` frames.
fn parse_frames(text: &str, count: usize) -> Result<Vec<usize>, String> {
    let bad = || format!("--frames takes \"all\", a frame number or start:end[:step], got {text:?}");
    let number = |s: &str, default: usize| -> Result<usize, String> {
        if s.is_empty() {
            Ok(default)
        } else {
            s.parse().map_err(|_| bad())
        }
    };
    let frames: Vec<usize> = if text == "all" {
        (0..count).collect()
    } else if text.contains(':') {
        let parts: Vec<&str> = text.split(':').collect();
        if parts.len() > 3 {
            return Err(bad());
        }
        let start = number(parts[0], 0)?;
        let end = number(parts[1], count)?.min(count);
        let step = number(parts.get(2).copied().unwrap_or(""), 1)?;
        if step == 0 {
            return Err(bad());
        }
        (start..end).step_by(step).collect()
    } else {
        let frame = number(text, 0)?;
        if frame >= count {
            return Err(format!("--frames {frame}: the file has {count} frames (0 to {})", count.saturating_sub(1)));
        }
        vec![frame]
    };
    if frames.is_empty() {
        return Err(format!("--frames {text} selects no frame of the {count} in the file"));
    }
    Ok(frames)
}
