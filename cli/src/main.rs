//! `octocell`: the neighbour list of a structure file, or, with no file, the shipped default
//! system (a liquid droplet in a large periodic box) searched with the octree and the grid.

use clap::{Parser, ValueEnum};
use npyz::WriterBuilder;
use octocell::{Algorithm, NeighborList, NeighborSearch, Options, SimulationBox, Traversal};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// The default system: 20,000 particles of a Lennard-Jones droplet in a periodic box of side 1000.
const DEFAULT_SYSTEM: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/droplet.xyz");

#[derive(Parser, Debug)]
#[command(version, about = "Neighbour lists with octocell's octree linked-list cell list")]
struct Args {
    /// Structure file read through chemfiles (XYZ, extended XYZ with its lattice, PDB, LAMMPS
    /// data, ...). Without one, the default droplet is searched with both octree and grid.
    file: Option<PathBuf>,
    /// chemfiles format name when the extension does not tell (e.g. "LAMMPS Data").
    #[arg(long, default_value = "")]
    format: String,
    /// Pairs closer than this are listed.
    #[arg(long, default_value_t = 2.5, allow_negative_numbers = true)]
    cutoff: f64,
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
    /// Also output the distance of each pair.
    #[arg(long)]
    distances: bool,
    /// Periodicity per axis as three 0/1 digits (e.g. 110 for a slab), overriding the file's.
    #[arg(long)]
    pbc: Option<String>,
    /// Threads: 0 = all cores.
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Searches to time; the median is printed.
    #[arg(long, default_value_t = 3)]
    repeat: usize,
    /// Write the pairs as text (i j S0 S1 S2, then d with --distances) to this file, "-" for
    /// standard output.
    #[arg(long)]
    text: Option<PathBuf>,
    /// Write the pairs as NumPy arrays into this folder: pairs.npy (n x 2 uint32),
    /// shifts.npy (n x 3 int32), distances.npy (n float64, with --distances).
    #[arg(long)]
    npy: Option<PathBuf>,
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
        Err(message) => {
            eprintln!("octocell: {message}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: Args) -> Result<(), String> {
    let default = args.file.is_none();
    let path = args.file.clone().unwrap_or_else(|| PathBuf::from(DEFAULT_SYSTEM));
    let read = octocell::io::read_system(&path, &args.format);
    // chemfiles' warnings, as text, on stderr.
    for warning in octocell::io::chemfiles_warnings() {
        eprintln!("octocell: warning from chemfiles: {warning}");
    }
    let (points, mut simbox) = read.map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    if let Some(pbc) = &args.pbc {
        simbox = SimulationBox::new(simbox.rows(), parse_pbc(pbc)?);
    }
    println!(
        "{}: {} points, box rows {:?}, periodic {:?}",
        path.display(),
        points.len(),
        simbox.rows(),
        simbox.periodic()
    );

    let mut options = Options {
        full: args.full,
        inclusive: args.inclusive,
        return_distances: args.distances,
        n_threads: args.threads,
        traversal: match args.traversal {
            TraversalArg::LeafPairs => Traversal::LeafPairs,
            TraversalArg::PerParticle => Traversal::PerParticle,
        },
        ..Options::new(args.cutoff)
    };
    let algorithms = if default && matches!(args.algorithm, AlgorithmArg::Auto) {
        vec![Algorithm::Octree, Algorithm::Grid]
    } else {
        vec![match args.algorithm {
            AlgorithmArg::Auto => Algorithm::Auto,
            AlgorithmArg::Octree => Algorithm::Octree,
            AlgorithmArg::Grid => Algorithm::Grid,
            AlgorithmArg::BruteForce => Algorithm::BruteForce,
        }]
    };
    let mut counts = Vec::new();
    let mut search = NeighborSearch::new();
    for algorithm in algorithms {
        options.algorithm = algorithm;
        // A fresh state per algorithm so that memory figures are this algorithm's alone.
        search = NeighborSearch::new();
        let mut times = Vec::new();
        for _ in 0..args.repeat.max(1) {
            let start = Instant::now();
            search.compute(&points, &simbox, &options).map_err(|e| e.to_string())?;
            times.push(start.elapsed().as_secs_f64());
        }
        times.sort_by(f64::total_cmp);
        let list = search.list();
        println!(
            "{:<12} {} pairs ({} list, r {} {}), {:.3} ms (median of {}), cell_bytes {}, search_bytes {}",
            format!("{:?}", list.algorithm()),
            list.len(),
            if options.full { "full" } else { "half" },
            if options.inclusive { "<=" } else { "<" },
            options.cutoff,
            times[times.len() / 2] * 1e3,
            times.len(),
            list.cell_bytes(),
            list.search_bytes(),
        );
        counts.push(list.len());
    }
    if counts.windows(2).any(|w| w[0] != w[1]) {
        return Err(format!("the algorithms disagree on the pair count: {counts:?}"));
    }
    let list = search.list();
    if let Some(path) = &args.text {
        write_text(list, path).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    if let Some(dir) = &args.npy {
        write_npy(list, dir).map_err(|e| format!("cannot write into {}: {e}", dir.display()))?;
    }
    Ok(())
}

fn parse_pbc(text: &str) -> Result<[bool; 3], String> {
    let digits: Vec<char> = text.chars().collect();
    if digits.len() != 3 || digits.iter().any(|c| *c != '0' && *c != '1') {
        return Err(format!("--pbc takes three 0/1 digits such as 111 or 110, got {text:?}"));
    }
    Ok([digits[0] == '1', digits[1] == '1', digits[2] == '1'])
}

fn write_text(list: &NeighborList, path: &Path) -> std::io::Result<()> {
    let sink: Box<dyn Write> = if path.as_os_str() == "-" {
        Box::new(std::io::stdout().lock())
    } else {
        Box::new(std::fs::File::create(path)?)
    };
    let mut out = BufWriter::new(sink);
    let shifts = list.shifts().expect("shifts are always requested");
    for (n, [i, j]) in list.pairs().iter().enumerate() {
        let s = shifts[n];
        write!(out, "{i} {j} {} {} {}", s[0], s[1], s[2])?;
        if let Some(d) = list.distances() {
            write!(out, " {:.17}", d[n])?;
        }
        writeln!(out)?;
    }
    out.flush()
}

fn write_npy(list: &NeighborList, dir: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let n = list.len() as u64;
    write_array(&dir.join("pairs.npy"), &[n, 2], list.pairs().iter().flatten().copied())?;
    let shifts = list.shifts().expect("shifts are always requested");
    write_array(&dir.join("shifts.npy"), &[n, 3], shifts.iter().flatten().copied())?;
    if let Some(d) = list.distances() {
        write_array(&dir.join("distances.npy"), &[n], d.iter().copied())?;
    }
    Ok(())
}

fn write_array<T: npyz::AutoSerialize>(
    path: &Path,
    shape: &[u64],
    data: impl Iterator<Item = T>,
) -> std::io::Result<()> {
    let file = BufWriter::new(std::fs::File::create(path)?);
    let mut writer = npyz::WriteOptions::new().default_dtype().shape(shape).writer(file).begin_nd()?;
    writer.extend(data)?;
    writer.finish()
}
