//! The command-line tool on small files of each format, checked against the library's brute
//! force on the same points, and its refusals of bad input.

use octocell::{neighbor_list, Algorithm, Options, SimulationBox};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};
use std::process::Command;

const POINTS: [[f64; 3]; 6] =
    [[0.5, 0.5, 0.5], [1.5, 0.5, 0.5], [9.7, 0.5, 0.5], [5.0, 5.0, 5.0], [5.0, 5.9, 5.0], [0.5, 9.9, 9.9]];

/// One folder per test, removed when the test ends: tests run in parallel and write files of
/// the same names, and a copy of the binary is 150 MB.
struct Scratch(tempfile::TempDir);

impl Scratch {
    fn new() -> Self {
        Scratch(tempfile::Builder::new().prefix("octocell-cli-test-").tempdir().unwrap())
    }

    fn file(&self, name: &str) -> PathBuf {
        self.0.path().join(name)
    }
}

fn octocell(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_octocell")).args(args).output().unwrap();
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

/// Sorted (min, max, |S|) triples: enough to compare lists that may orient pairs differently.
fn expected(simbox: &SimulationBox, cutoff: f64) -> Vec<(u32, u32, [i32; 3])> {
    let o = Options::new(cutoff).algorithm(Algorithm::BruteForce);
    let list = neighbor_list(&POINTS, simbox, &o).unwrap();
    let mut v: Vec<_> =
        list.pairs().iter().zip(list.shifts().unwrap()).map(|(p, s)| canonical(p[0], p[1], *s)).collect();
    v.sort();
    v
}

fn canonical(i: u32, j: u32, s: [i32; 3]) -> (u32, u32, [i32; 3]) {
    if (i, j, s) <= (j, i, [-s[0], -s[1], -s[2]]) {
        (i, j, s)
    } else {
        (j, i, [-s[0], -s[1], -s[2]])
    }
}

fn read_text(path: &PathBuf) -> Vec<(u32, u32, [i32; 3])> {
    let mut v: Vec<_> = std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            let n = |k: usize| f[k].parse::<i64>().unwrap();
            canonical(n(0) as u32, n(1) as u32, [n(2) as i32, n(3) as i32, n(4) as i32])
        })
        .collect();
    v.sort();
    v
}

/// A LAMMPS dump of POINTS in the 10-cube, one frame per timestep given.
fn dump(steps: &[u32]) -> String {
    let mut text = String::new();
    for step in steps {
        text += &format!(
            "ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS pp pp pp\n0 10\n0 10\n0 10\nITEM: ATOMS id type x y z\n",
            POINTS.len()
        );
        for (n, p) in POINTS.iter().enumerate().rev() {
            text += &format!("{} 1 {} {} {}\n", n + 1, p[0], p[1], p[2]);
        }
    }
    text
}

fn files() -> Vec<(&'static str, String, SimulationBox)> {
    let cube = SimulationBox::cubic(10.0);
    let mut xyz = format!("{}\nplain XYZ: no cell\n", POINTS.len());
    let mut ext = format!(
        "{}\nLattice=\"10.0 0.0 0.0 0.0 10.0 0.0 0.0 0.0 10.0\" Properties=species:S:1:pos:R:3 pbc=\"T T T\"\n",
        POINTS.len()
    );
    let mut pdb = String::from("CRYST1   10.000   10.000   10.000  90.00  90.00  90.00 P 1           1\n");
    let mut lmp = format!(
        "test\n\n{} atoms\n1 atom types\n\n0.0 10.0 xlo xhi\n0.0 10.0 ylo yhi\n0.0 10.0 zlo zhi\n\nAtoms # atomic\n\n",
        POINTS.len()
    );
    for (n, p) in POINTS.iter().enumerate() {
        xyz += &format!("Ar {} {} {}\n", p[0], p[1], p[2]);
        ext += &format!("Ar {} {} {}\n", p[0], p[1], p[2]);
        pdb += &format!(
            "ATOM  {:>5}  AR   AR A   1    {:>8.3}{:>8.3}{:>8.3}  1.00  0.00          AR\n",
            n + 1,
            p[0],
            p[1],
            p[2]
        );
        lmp += &format!("{} 1 {} {} {}\n", n + 1, p[0], p[1], p[2]);
    }
    pdb += "END\n";
    vec![
        ("plain.xyz", xyz, SimulationBox::open()),
        ("extended.xyz", ext, cube),
        ("cell.pdb", pdb, cube),
        ("atoms.data", lmp, cube),
        ("frames.lammpstrj", dump(&[0]), cube),
    ]
}

/// The files left in a folder.
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into()).collect();
    names.sort();
    names
}

fn npy<T: npyz::Deserialize>(path: &Path) -> Vec<T> {
    npyz::NpyFile::new(&std::fs::read(path).unwrap()[..]).unwrap().into_vec().unwrap()
}

#[test]
fn every_format_is_known_by_its_extension_and_gives_the_brute_force_pairs() {
    let scratch = Scratch::new();
    for (name, text, simbox) in files() {
        let path = scratch.file(name);
        std::fs::write(&path, text).unwrap();
        let out = scratch.file(&format!("{name}.txt"));
        let (ok, stdout, stderr) = octocell(&[
            path.to_str().unwrap(),
            "--cutoff",
            "1.2",
            "--algorithm",
            "octree",
            "--output",
            out.to_str().unwrap(),
        ]);
        assert!(ok, "{name}: {stderr}");
        let want = expected(&simbox, 1.2);
        assert_eq!(read_text(&out), want, "{name}");
        assert!(stdout.contains(&format!("{} pairs", want.len())), "{stdout}");
        assert!(stdout.contains("(median of 1)"), "one search by default: {stdout}");
        assert!(stdout.contains("cell_bytes") && stdout.contains("search_bytes"), "{stdout}");
    }
}

#[test]
fn standard_output_carries_only_the_data() {
    let scratch = Scratch::new();
    let (name, text, simbox) = files().remove(1);
    let path = scratch.file(name);
    std::fs::write(&path, text).unwrap();
    for format in ["text", "csv"] {
        let (ok, stdout, stderr) =
            octocell(&[path.to_str().unwrap(), "--cutoff", "1.2", "-o", "-", "--output-format", format]);
        assert!(ok, "{stderr}");
        assert!(stderr.contains("pairs (half list"), "the report goes to stderr: {stderr}");
        let mut lines: Vec<&str> = stdout.lines().collect();
        if format == "csv" {
            assert_eq!(lines.remove(0), "i,j,shift_a,shift_b,shift_c");
        }
        let sep = if format == "csv" { ',' } else { ' ' };
        let mut got: Vec<_> = lines
            .iter()
            .map(|l| {
                let v: Vec<i64> = l.split(sep).map(|f| f.parse().unwrap()).collect();
                canonical(v[0] as u32, v[1] as u32, [v[2] as i32, v[3] as i32, v[4] as i32])
            })
            .collect();
        got.sort();
        assert_eq!(got, expected(&simbox, 1.2), "{format}");
    }
}

#[test]
fn columns_in_csv_npz_and_npy_agree_with_the_brute_force() {
    let scratch = Scratch::new();
    let (name, text, simbox) = files().remove(1);
    let path = scratch.file(name);
    std::fs::write(&path, text).unwrap();
    let (csv, npz, dir) = (scratch.file("list.csv"), scratch.file("list.npz"), scratch.file("columns"));
    let want = expected(&simbox, 1.2);
    for out in [&csv, &npz, &dir] {
        let (ok, _, stderr) = octocell(&[
            path.to_str().unwrap(),
            "--cutoff",
            "1.2",
            "--full",
            "--columns",
            "i,j,shift,distance,vector",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(ok, "{stderr}");
    }
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("i,j,shift_a,shift_b,shift_c,distance,vector_x,vector_y,vector_z"));
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|f| f.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 2 * want.len());
    for r in &rows {
        // The vector is x_j - x_i + S . box, and the distance its length.
        let (i, j) = (r[0] as usize, r[1] as usize);
        for k in 0..3 {
            let v = POINTS[j][k] - POINTS[i][k] + 10.0 * r[2 + k];
            assert!((v - r[6 + k]).abs() < 1e-12, "{r:?}");
        }
        assert!((r[5] - (r[6] * r[6] + r[7] * r[7] + r[8] * r[8]).sqrt()).abs() < 1e-12);
    }
    let mut archive = npyz::npz::NpzArchive::open(&npz).unwrap();
    let mut names: Vec<String> = archive.array_names().map(String::from).collect();
    names.sort();
    assert_eq!(names, ["distance", "i", "j", "shift", "vector"]);
    let from_npz: Vec<u32> = archive.by_name("i").unwrap().unwrap().into_vec().unwrap();
    let (i, j, s, d): (Vec<u32>, Vec<u32>, Vec<i32>, Vec<f64>) =
        (npy(&dir.join("i.npy")), npy(&dir.join("j.npy")), npy(&dir.join("shift.npy")), npy(&dir.join("distance.npy")));
    assert_eq!(from_npz, i);
    assert_eq!(npy::<f64>(&dir.join("vector.npy")).len(), 3 * i.len());
    let mut got: Vec<_> = (0..i.len()).map(|n| canonical(i[n], j[n], [s[3 * n], s[3 * n + 1], s[3 * n + 2]])).collect();
    got.sort();
    got.dedup();
    assert_eq!(got, want);
    assert!(d.iter().zip(&rows).all(|(a, r)| *a == r[5]), "the same distances in .npy and CSV");
}

#[test]
fn every_frame_of_a_trajectory_with_a_summary_and_one_file_per_frame() {
    let scratch = Scratch::new();
    let path = scratch.file("three.dump");
    std::fs::write(&path, dump(&[0, 10, 20])).unwrap();
    let pattern = scratch.file("frame{frame}.npz");
    let summary = scratch.file("summary.csv");
    let (ok, stdout, stderr) = octocell(&[
        path.to_str().unwrap(),
        "--cutoff",
        "1.2",
        "--frames",
        "all",
        "--skin",
        "0.5",
        "-o",
        pattern.to_str().unwrap(),
        "--summary",
        summary.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    let want = expected(&SimulationBox::cubic(10.0), 1.2).len();
    let table = std::fs::read_to_string(&summary).unwrap();
    let rows: Vec<Vec<&str>> = table.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows[0], ["frame", "points", "pairs", "ms", "cell_bytes", "search_bytes", "rebuilt"]);
    assert_eq!(rows.len(), 4, "{table}");
    for (k, row) in rows[1..].iter().enumerate() {
        assert_eq!((row[0], row[1], row[2]), (k.to_string().as_str(), "6", want.to_string().as_str()));
        // The points do not move: the skin keeps the first frame's candidates.
        assert_eq!(row[6], if k == 0 { "1" } else { "0" }, "{table}");
        assert!(scratch.file(&format!("frame{k}.npz")).exists());
    }
    assert_eq!(stdout.lines().count(), 4, "a header and one line per frame: {stdout}");
    // stderr is no terminal here: no progress bar.
    assert!(!stderr.contains('\r') && !stderr.contains("searches"), "{stderr:?}");
    // A range, and a text stream of several frames gets a frame column.
    let out = scratch.file("two.csv");
    let (ok, _, stderr) = octocell(&[
        path.to_str().unwrap(),
        "--cutoff",
        "1.2",
        "--frames",
        "1:3",
        "-o",
        out.to_str().unwrap(),
        "--columns",
        "i,j",
    ]);
    assert!(ok, "{stderr}");
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("frame,i,j\n"), "{text}");
    assert_eq!(text.lines().filter(|l| l.starts_with("1,")).count(), want);
    assert_eq!(text.lines().filter(|l| l.starts_with("2,")).count(), want);
    assert_eq!(text.lines().count(), 1 + 2 * want);
}

#[test]
fn the_cutoff_is_required_and_the_demo_runs_from_anywhere() {
    let scratch = Scratch::new();
    let (name, text, _) = files().remove(1);
    let path = scratch.file(name);
    std::fs::write(&path, text).unwrap();
    let (ok, _, stderr) = octocell(&[path.to_str().unwrap()]);
    assert!(!ok && stderr.contains("--cutoff is required"), "{stderr}");
    // A copy of the binary far from the source tree, as `cargo install` leaves it.
    let copy = scratch.file("octocell-installed");
    std::fs::copy(env!("CARGO_BIN_EXE_octocell"), &copy).unwrap();
    let out = Command::new(&copy).args(["--demo", "--threads", "1"]).current_dir("/").output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("20000 points"), "{stdout}");
    assert_eq!(stdout.matches("496840 pairs").count(), 2, "octree and grid: {stdout}");
}

#[test]
fn bad_input_is_refused_with_a_message_and_leaves_no_output() {
    let scratch = Scratch::new();
    let (name, text, _) = files().remove(1);
    let path = scratch.file(name);
    std::fs::write(&path, text).unwrap();
    let p = path.to_str().unwrap();
    let bad = |file: &str, text: &str| {
        let path = scratch.file(file);
        std::fs::write(&path, text).unwrap();
        path.to_str().unwrap().to_string()
    };
    let empty = bad("empty.xyz", "");
    let truncated = bad("truncated.xyz", "3\n\nAr 0 0 0\nAr 1 0 0\n");
    let nan = bad("nan.xyz", "2\n\nAr 0 0 0\nAr nan 0 0\n");
    let mut short = dump(&[0]);
    short.truncate(short.rfind("\n2 1").unwrap() + 1);
    let short = bad("short.dump", &short);
    let nan_dump = bad("nan.dump", &dump(&[0]).replace("\n1 1 0.5", "\n1 1 nan"));
    let reversed = bad("reversed.dump", &dump(&[0]).replace("0 10\n0 10\n0 10", "0 10\n10 0\n0 10"));
    let singular = bad(
        "singular.extxyz",
        "1\nLattice=\"10 0 0 20 0 0 0 0 10\" Properties=species:S:1:pos:R:3 pbc=\"T T T\"\nAr 0 0 0\n",
    );
    let second_frame_cut = bad("cut.dump", &dump(&[0, 10])[..dump(&[0, 10]).len() - 20]);
    let outdir = scratch.file("outputs");
    std::fs::create_dir_all(&outdir).unwrap();
    let out = |name: &str| outdir.join(name).to_str().unwrap().to_string();
    let dir = scratch.file("").to_str().unwrap().to_string();
    let cases: Vec<(Vec<String>, String)> = vec![
        (vec![empty.clone()], format!("{empty}: no frame: the file is empty")),
        (vec![truncated.clone()], format!("{truncated}: frame 0: error while reading")),
        (vec![nan.clone()], "can not parse 'nan' as a double".into()),
        (vec![short.clone()], format!("{short}: line 13: the frame ends after 4 of its 6 atoms")),
        (vec![nan_dump.clone()], format!("{nan_dump}: line 15: atom 6 of frame 0: 'nan' is no finite coordinate")),
        (vec![reversed.clone()], format!("{reversed}: line 7: the box bounds of axis y are empty or reversed")),
        (vec![singular.clone()], format!("{singular}: the cell of frame 0: its periodic rows")),
        (
            vec![second_frame_cut.clone(), "--frames".into(), "all".into()],
            format!("{second_frame_cut}: line 29: atom 5 of frame 1: 4 values for 5 columns"),
        ),
        (vec![dir.clone()], format!("{dir}: is a directory")),
        (
            vec![p.into(), "-o".into(), "/nonexistent/pairs.csv".into()],
            "cannot write /nonexistent/pairs.csv: there is no folder /nonexistent".into(),
        ),
        (
            vec![p.into(), "-o".into(), outdir.to_str().unwrap().into(), "--output-format".into(), "csv".into()],
            "it is a directory".into(),
        ),
        (vec![p.into(), "-o".into(), out("x.json")], ".json is no output format".into()),
        (vec![p.into(), "--frames".into(), "4".into()], "--frames 4: the file has 1 frames".into()),
        (vec![p.into(), "--pbc".into(), "12".into()], "--pbc takes three 0/1 digits".into()),
        (vec![p.into(), "--algorithm".into(), "hash".into()], "invalid value 'hash'".into()),
        (vec!["/nonexistent/file.xyz".into()], "cannot read /nonexistent/file.xyz".into()),
    ];
    for (mut args, words) in cases {
        if !args.iter().any(|a| a == "--cutoff") {
            args.extend(["--cutoff".into(), "1.2".into()]);
        }
        if !args.iter().any(|a| a == "-o") {
            args.extend(["-o".into(), out("pairs_{frame}.npz"), "--summary".into(), out("summary.csv")]);
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = Command::new(env!("CARGO_BIN_EXE_octocell")).args(&args).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} should fail");
        if !words.contains("invalid value") {
            assert_eq!(out.status.code(), Some(1), "{args:?}");
        }
        assert!(stderr.contains(&words), "{args:?}: {stderr}");
        // Only the per-frame report of frames that were searched before the failure.
        let report = String::from_utf8_lossy(&out.stdout);
        assert!(report.lines().all(|l| l.contains("frame") || l.trim_start().starts_with('0')), "{args:?}: {report}");
        assert!(listing(&outdir).is_empty(), "{args:?} left {:?}", listing(&outdir));
    }
    // The cut trajectory's first frame was searched and written before the second failed:
    // it is not left behind either (checked above); whole, the same run leaves both frames.
    let good = bad("good.dump", &dump(&[0, 10]));
    let (ok, _, stderr) = octocell(&[&good, "--cutoff", "1.2", "--frames", "all", "-o", &out("pairs_{frame}.npz")]);
    assert!(ok, "{stderr}");
    assert_eq!(listing(&outdir), ["pairs_0.npz", "pairs_1.npz"]);
}

#[test]
fn a_file_chemfiles_cannot_parse_is_an_error_with_its_warnings_as_text() {
    let scratch = Scratch::new();
    // Random bytes named .pdb: chemfiles reads no atom and warns about records that are no
    // valid UTF-8 (its own callback panicked on them).
    let path = scratch.file("random.pdb");
    let mut rng = StdRng::seed_from_u64(7);
    let bytes: Vec<u8> = (0..20_000).map(|_| rng.random()).collect();
    std::fs::write(&path, bytes).unwrap();
    let (ok, stdout, stderr) = octocell(&[path.to_str().unwrap(), "--cutoff", "2"]);
    assert!(!ok, "{stdout}");
    assert!(stderr.contains("no atom found"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(stderr.contains("warning from chemfiles: PDB reader"), "{stderr}");
}

#[test]
fn a_progress_bar_on_a_terminal_only() {
    let scratch = Scratch::new();
    // `script` (util-linux) gives the tool a terminal.
    if Command::new("script").arg("--version").output().is_err() {
        eprintln!("skipped: no `script` to make a terminal");
        return;
    }
    let path = scratch.file("many.dump");
    std::fs::write(&path, dump(&(0..20).collect::<Vec<_>>())).unwrap();
    let command = format!(
        "{} {} --cutoff 1.2 --frames all --summary - >/dev/null",
        env!("CARGO_BIN_EXE_octocell"),
        path.display()
    );
    let out = Command::new("script").args(["-qec", &command, "/dev/null"]).output().unwrap();
    let terminal = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{terminal}");
    assert!(terminal.contains("20/20 searches"), "{terminal:?}");
    let (ok, _, stderr) = octocell(&[path.to_str().unwrap(), "--cutoff", "1.2", "--frames", "all", "--summary", "-"]);
    assert!(ok && !stderr.contains("searches"), "{stderr:?}");
}
