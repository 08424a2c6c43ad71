//! The command-line tool on small files of each format, checked against the library's brute
//! force on the same points, and its refusals of bad input.

use octocell::{neighbor_list, Algorithm, Options, SimulationBox};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::path::PathBuf;
use std::process::Command;

const POINTS: [[f64; 3]; 6] =
    [[0.5, 0.5, 0.5], [1.5, 0.5, 0.5], [9.7, 0.5, 0.5], [5.0, 5.0, 5.0], [5.0, 5.9, 5.0], [0.5, 9.9, 9.9]];

fn scratch(name: &str) -> PathBuf {
    // One folder per test (the harness names each test's thread after it): tests run in
    // parallel and write files of the same names.
    let test = std::thread::current().name().unwrap_or("main").replace("::", "-");
    let dir = std::env::temp_dir().join(format!("octocell-cli-test-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn octocell(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_octocell")).args(args).output().unwrap();
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

/// Sorted (min, max, |S|) triples: enough to compare lists that may orient pairs differently.
fn expected(simbox: &SimulationBox, cutoff: f64) -> Vec<(u32, u32, [i32; 3])> {
    let o = Options { algorithm: Algorithm::BruteForce, ..Options::new(cutoff) };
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
    ]
}

#[test]
fn every_format_gives_the_brute_force_pairs() {
    for (name, text, simbox) in files() {
        let path = scratch(name);
        std::fs::write(&path, text).unwrap();
        let out = scratch(&format!("{name}.pairs"));
        let format = if name.ends_with(".data") { "LAMMPS Data" } else { "" };
        let (ok, stdout, stderr) = octocell(&[
            path.to_str().unwrap(),
            "--format",
            format,
            "--cutoff",
            "1.2",
            "--algorithm",
            "octree",
            "--distances",
            "--text",
            out.to_str().unwrap(),
        ]);
        assert!(ok, "{name}: {stderr}");
        let want = expected(&simbox, 1.2);
        assert_eq!(read_text(&out), want, "{name}");
        assert!(stdout.contains(&format!("{} pairs", want.len())), "{stdout}");
        assert!(stdout.contains("cell_bytes") && stdout.contains("search_bytes"), "{stdout}");
    }
}

#[test]
fn npy_output_reads_back() {
    let (name, text, simbox) = files().remove(1);
    let path = scratch(name);
    std::fs::write(&path, text).unwrap();
    let dir = scratch("npy");
    let (ok, _, stderr) =
        octocell(&[path.to_str().unwrap(), "--cutoff", "1.2", "--full", "--distances", "--npy", dir.to_str().unwrap()]);
    assert!(ok, "{stderr}");
    let pairs: Vec<u32> =
        npyz::NpyFile::new(&std::fs::read(dir.join("pairs.npy")).unwrap()[..]).unwrap().into_vec().unwrap();
    let shifts: Vec<i32> =
        npyz::NpyFile::new(&std::fs::read(dir.join("shifts.npy")).unwrap()[..]).unwrap().into_vec().unwrap();
    let d: Vec<f64> =
        npyz::NpyFile::new(&std::fs::read(dir.join("distances.npy")).unwrap()[..]).unwrap().into_vec().unwrap();
    let want = expected(&simbox, 1.2);
    assert_eq!(pairs.len(), 4 * want.len()); // full list: both orientations
    assert_eq!(shifts.len(), 3 * d.len());
    let mut got: Vec<_> = (0..d.len())
        .map(|n| canonical(pairs[2 * n], pairs[2 * n + 1], [shifts[3 * n], shifts[3 * n + 1], shifts[3 * n + 2]]))
        .collect();
    got.sort();
    got.dedup();
    assert_eq!(got, want);
    assert!(d.iter().all(|&x| x < 1.2 && x > 0.0));
}

#[test]
fn bad_input_is_refused_with_a_message() {
    let (name, text, _) = files().remove(1);
    let path = scratch(name);
    std::fs::write(&path, text).unwrap();
    let p = path.to_str().unwrap();
    let nan = scratch("nan.xyz");
    std::fs::write(&nan, "2\n\nAr 0 0 0\nAr nan 0 0\n").unwrap();
    let cases: [(Vec<&str>, &str); 5] = [
        (vec!["/nonexistent/file.xyz"], "cannot read /nonexistent/file.xyz"),
        (vec![p, "--cutoff", "-1"], "cutoff must be finite and positive, got -1"),
        (vec![p, "--pbc", "12"], "--pbc takes three 0/1 digits"),
        (vec![nan.to_str().unwrap()], "can not parse 'nan' as a double"),
        (vec![p, "--algorithm", "hash"], "invalid value 'hash'"),
    ];
    for (args, words) in cases {
        let (ok, _, stderr) = octocell(&args);
        assert!(!ok, "{args:?} should fail");
        assert!(stderr.contains(words), "{args:?}: {stderr}");
    }
}

#[test]
fn a_file_chemfiles_cannot_parse_is_an_error_with_its_warnings_as_text() {
    // Random bytes named .pdb: chemfiles reads no atom and warns about records that are no
    // valid UTF-8 (its own callback panicked on them).
    let path = scratch("random.pdb");
    let mut rng = StdRng::seed_from_u64(7);
    let bytes: Vec<u8> = (0..20_000).map(|_| rng.random()).collect();
    std::fs::write(&path, bytes).unwrap();
    let (ok, stdout, stderr) = octocell(&[path.to_str().unwrap(), "--cutoff", "2"]);
    assert!(!ok, "{stdout}");
    assert!(stderr.contains("no atom found in"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(stderr.contains("warning from chemfiles: PDB reader"), "{stderr}");
}
