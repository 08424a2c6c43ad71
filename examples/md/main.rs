//! Lennard-Jones molecular dynamics (velocity Verlet) on octocell's Verlet lists: a dilute gas
//! in a periodic box, or a droplet in vacuum. Reports energy drift per particle and time.
//!
//! ```text
//! cargo run --release --example md -- gas --steps 2000 --skin 0.3
//! cargo run --release --example md -- droplet --policy interval=10 --verify
//! ```
//!
//! Reduced units (sigma = epsilon = mass = 1), cutoff 2.5 with the energy shifted to 0 there.
//! Rebuild policies: `check` (the library's Verlet list: rebuilt when two displacements could
//! close the skin; exact), `every` (a fresh search every step, no skin), `interval=N` (a list at
//! cutoff + skin rebuilt every N steps whatever happens: may miss pairs, which `--verify`
//! counts against a fresh search every step).

use octocell::{NeighborSearch, Options, SimulationBox};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::ops::ControlFlow;
use std::time::Instant;

const CUTOFF: f64 = 2.5;

#[derive(Clone, Copy, PartialEq)]
enum Policy {
    Check,
    Every,
    Interval(usize),
}

struct Args {
    system: String,
    n: usize,
    steps: usize,
    dt: f64,
    skin: f64,
    policy: Policy,
    verify: bool,
    threads: usize,
}

fn parse_args() -> Result<Args, String> {
    let mut it = std::env::args().skip(1);
    let mut a = Args {
        system: String::new(),
        n: 4000,
        steps: 2000,
        dt: 0.005,
        skin: 0.3,
        policy: Policy::Check,
        verify: false,
        threads: 1,
    };
    while let Some(arg) = it.next() {
        let mut value = |name: &str| it.next().ok_or(format!("{name} needs a value"));
        match arg.as_str() {
            "--n" => a.n = value("--n")?.parse().map_err(|e| format!("--n: {e}"))?,
            "--steps" => a.steps = value("--steps")?.parse().map_err(|e| format!("--steps: {e}"))?,
            "--dt" => a.dt = value("--dt")?.parse().map_err(|e| format!("--dt: {e}"))?,
            "--skin" => a.skin = value("--skin")?.parse().map_err(|e| format!("--skin: {e}"))?,
            "--threads" => a.threads = value("--threads")?.parse().map_err(|e| format!("--threads: {e}"))?,
            "--verify" => a.verify = true,
            "--policy" => {
                let v = value("--policy")?;
                a.policy = match v.as_str() {
                    "check" => Policy::Check,
                    "every" => Policy::Every,
                    _ => match v.strip_prefix("interval=").map(str::parse::<usize>) {
                        Some(Ok(n)) if n > 0 => Policy::Interval(n),
                        _ => return Err(format!("--policy must be check, every or interval=N, got {v:?}")),
                    },
                }
            }
            s if !s.starts_with('-') && a.system.is_empty() => a.system = s.to_string(),
            s => return Err(format!("unknown argument {s:?}")),
        }
    }
    if a.system != "gas" && a.system != "droplet" {
        return Err("first argument: the system, gas or droplet".into());
    }
    Ok(a)
}

/// fcc sites of lattice constant `a` in a cube of `cells` cells.
fn fcc(cells: usize, a: f64) -> Vec<[f64; 3]> {
    let mut x = Vec::new();
    for i in 0..cells {
        for j in 0..cells {
            for k in 0..cells {
                for b in [[0.25, 0.25, 0.25], [0.75, 0.75, 0.25], [0.75, 0.25, 0.75], [0.25, 0.75, 0.75]] {
                    x.push([(i as f64 + b[0]) * a, (j as f64 + b[1]) * a, (k as f64 + b[2]) * a]);
                }
            }
        }
    }
    x
}

/// The starting system: positions, box, and velocities at temperature `t`.
fn system(name: &str, n: usize) -> (Vec<[f64; 3]>, SimulationBox, f64) {
    if name == "gas" {
        // Density 0.01 at T = 1.5: an fcc lattice of that density, every site jittered.
        let cells = ((n as f64 / 4.0).cbrt().ceil()) as usize;
        let a = (4.0 / 0.01f64).cbrt();
        let mut rng = StdRng::seed_from_u64(3);
        let mut rand = move || rng.random::<f64>();
        let x = fcc(cells, a).into_iter().take(n).map(|p| p.map(|c| c + 0.3 * a * (rand() - 0.5))).collect();
        (x, SimulationBox::cubic(cells as f64 * a), 1.5)
    } else {
        // A ball cut from an fcc solid at density 0.8, melting at T = 0.7, in vacuum.
        let a = (4.0 / 0.8f64).cbrt();
        let radius = (3.0 * n as f64 / (4.0 * std::f64::consts::PI * 0.8)).cbrt();
        let cells = (2.0 * radius / a).ceil() as usize + 1;
        let centre = cells as f64 * a / 2.0;
        let mut x: Vec<[f64; 3]> = fcc(cells, a)
            .into_iter()
            .filter(|p| p.iter().map(|c| (c - centre).powi(2)).sum::<f64>() <= radius * radius)
            .collect();
        x.truncate(n);
        (x, SimulationBox::open(), 0.7)
    }
}

fn thermal_velocities(n: usize, temperature: f64) -> Vec<[f64; 3]> {
    let mut rng = StdRng::seed_from_u64(17);
    let mut rand = move || rng.random::<f64>();
    let mut gauss = move || {
        let (u, v) = (rand().max(1e-300), rand());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    };
    let mut v: Vec<[f64; 3]> = (0..n).map(|_| [0; 3].map(|_| gauss() * temperature.sqrt())).collect();
    let mean = [0, 1, 2].map(|c| v.iter().map(|p| p[c]).sum::<f64>() / n as f64);
    for p in &mut v {
        for c in 0..3 {
            p[c] -= mean[c];
        }
    }
    v
}

/// Lennard-Jones with the energy shifted to 0 at the cutoff: (energy, force factor f with
/// F_i = -f r_ij) of a pair at squared distance r2.
#[inline]
fn lj(r2: f64) -> (f64, f64) {
    let inv6 = 1.0 / (r2 * r2 * r2);
    let c6 = 1.0 / CUTOFF.powi(6);
    let shift = 4.0 * (c6 * c6 - c6);
    (4.0 * inv6 * (inv6 - 1.0) - shift, 24.0 * inv6 * (2.0 * inv6 - 1.0) / r2)
}

/// Forces and potential energy from one pair visit.
fn add_pair(f: &mut [[f64; 3]], i: usize, j: usize, r: [f64; 3], r2: f64) -> f64 {
    let (u, s) = lj(r2);
    for c in 0..3 {
        f[i][c] -= s * r[c];
        f[j][c] += s * r[c];
    }
    u
}

/// The candidate list of the `interval` policy: pairs and shift vectors at cutoff + skin,
/// kept for N steps whatever the particles do.
struct FixedList {
    pairs: Vec<[u32; 2]>,
    shifts: Vec<[f64; 3]>,
}

fn main() {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    let (mut x, simbox, temperature) = system(&args.system, args.n);
    let n = x.len();
    let mut v = thermal_velocities(n, temperature);
    let mut f = vec![[0.0; 3]; n];
    let skin = if args.policy == Policy::Every { 0.0 } else { args.skin };
    let options =
        Options::new(CUTOFF).skin(if args.policy == Policy::Check { skin } else { 0.0 }).n_threads(args.threads);
    let mut search = NeighborSearch::new();
    let mut exact = NeighborSearch::new();
    let mut fixed: Option<FixedList> = None;
    let rows = simbox.rows();
    let (mut missed, mut builds) = (0usize, 0u64);
    // Forces at the current positions by the chosen policy; returns (energy, pairs used).
    let mut forces = |x: &[[f64; 3]], f: &mut Vec<[f64; 3]>, step: usize| -> (f64, usize) {
        f.iter_mut().for_each(|p| *p = [0.0; 3]);
        let mut energy = 0.0;
        let mut pairs = 0;
        match args.policy {
            Policy::Check | Policy::Every => {
                let _ = search
                    .for_each_pair(x, &simbox, &options, |p| {
                        energy += add_pair(f, p.i, p.j, p.vector, p.distance2);
                        pairs += 1;
                        ControlFlow::Continue(())
                    })
                    .expect("valid system");
            }
            Policy::Interval(every) => {
                if step.is_multiple_of(every) || fixed.is_none() {
                    let build = Options::new(CUTOFF).cutoff(CUTOFF + skin).n_threads(args.threads);
                    let list = search.compute(x, &simbox, &build).expect("valid system");
                    let shifts = list.shifts().expect("shifts");
                    let vector = |s: [i32; 3]| [0, 1, 2].map(|c| (0..3).map(|k| s[k] as f64 * rows[k][c]).sum::<f64>());
                    fixed = Some(FixedList {
                        pairs: list.pairs().to_vec(),
                        shifts: shifts.iter().map(|&s| vector(s)).collect(),
                    });
                }
                let list = fixed.as_ref().expect("built");
                for (&[i, j], s) in list.pairs.iter().zip(&list.shifts) {
                    let (i, j) = (i as usize, j as usize);
                    let r = [x[j][0] - x[i][0] + s[0], x[j][1] - x[i][1] + s[1], x[j][2] - x[i][2] + s[2]];
                    let r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
                    if r2 < CUTOFF * CUTOFF {
                        energy += add_pair(f, i, j, r, r2);
                        pairs += 1;
                    }
                }
            }
        }
        (energy, pairs)
    };
    let kinetic = |v: &[[f64; 3]]| 0.5 * v.iter().map(|p| p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sum::<f64>();
    let (u0, _) = forces(&x, &mut f, 0);
    let e0 = (u0 + kinetic(&v)) / n as f64;
    let mut samples = vec![(0.0, e0)];
    let start = Instant::now();
    let mut pairs_used = 0;
    // The --verify searches are timed apart and left out of the time per step.
    let mut verify_seconds = 0.0;
    for step in 1..=args.steps {
        for i in 0..n {
            for c in 0..3 {
                v[i][c] += 0.5 * args.dt * f[i][c];
                x[i][c] += args.dt * v[i][c];
            }
        }
        let (u, pairs) = forces(&x, &mut f, step);
        pairs_used = pairs;
        for i in 0..n {
            for c in 0..3 {
                v[i][c] += 0.5 * args.dt * f[i][c];
            }
        }
        if args.verify {
            let verify_start = Instant::now();
            let mut count = 0;
            let _ = exact
                .for_each_pair(&x, &simbox, &Options::new(CUTOFF), |_| {
                    count += 1;
                    ControlFlow::Continue(())
                })
                .expect("valid system");
            missed += count - pairs;
            verify_seconds += verify_start.elapsed().as_secs_f64();
        }
        if step % 10 == 0 || step == args.steps {
            samples.push((step as f64 * args.dt, (u + kinetic(&v)) / n as f64));
        }
    }
    let seconds = start.elapsed().as_secs_f64() - verify_seconds;
    builds += match args.policy {
        Policy::Interval(every) => args.steps.div_ceil(every) as u64 + 1,
        _ => search.builds(),
    };
    // Drift: least-squares slope of the energy per particle against time.
    let m = samples.len() as f64;
    let (st, se) = samples.iter().fold((0.0, 0.0), |(a, b), &(t, e)| (a + t, b + e));
    let (mt, me) = (st / m, se / m);
    let slope = samples.iter().map(|&(t, e)| (t - mt) * (e - me)).sum::<f64>()
        / samples.iter().map(|&(t, _)| (t - mt).powi(2)).sum::<f64>();
    let e_end = samples.last().expect("samples").1;
    let policy = match args.policy {
        Policy::Check => "check".to_string(),
        Policy::Every => "every".to_string(),
        Policy::Interval(k) => format!("interval={k}"),
    };
    println!(
        "system {} n {n} steps {} dt {} skin {skin} policy {policy}: {:.4} ms/step, builds {builds}, pairs {pairs_used}, \
         E/N start {e0:.6} end {e_end:.6}, drift {slope:.3e} per particle per time unit{}",
        args.system,
        args.steps,
        args.dt,
        1e3 * seconds / args.steps as f64,
        if args.verify { format!(", pairs missed {missed} in all steps") } else { String::new() }
    );
}
