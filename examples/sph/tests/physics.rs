//! Physical checks of the SPH example on small sizes, and the refusal of bad scenes.

use octocell_sph::run::{run, RunOptions};
use octocell_sph::scene::{Resolution, Scene};
use octocell_sph::solver::{effect_names, Solver, GRAVITY, PRESSURE};
use std::path::Path;

fn scene(name: &str) -> Scene {
    Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)).unwrap()
}

/// A run's options, its output in `dir`, which the test removes when it ends.
fn quiet(dir: &tempfile::TempDir) -> RunOptions {
    RunOptions { out: dir.path().to_path_buf(), threads: 1, frame_every: 0, quiet: true }
}

fn scratch() -> tempfile::TempDir {
    tempfile::Builder::new().prefix("octocell-sph-test-").tempdir().unwrap()
}

/// Gravity only: no pair effect, no neighbour search, and kick-drift-kick is exact for a
/// constant acceleration.
#[test]
fn free_fall_is_exact_and_evaluates_only_gravity() {
    let s = scene("free_fall.toml");
    let mut solver = Solver::new(s.clone(), 1);
    let start = solver.x.clone();
    solver.advance_to(s.duration).unwrap();
    let (t, g) = (solver.time, 9.81);
    for (x, x0) in solver.x.iter().zip(&start) {
        let want = x0[2] - 0.5 * g * t * t;
        assert!((x[2] - want).abs() <= 1e-12 * x0[2].abs().max(1.0), "{} vs {want}", x[2]);
        assert_eq!((x[0], x[1]), (x0[0], x0[1]));
    }
    assert_eq!(solver.evaluated, GRAVITY, "{:?}", effect_names(solver.evaluated));
    assert_eq!(solver.take_search_stats().steps, 0, "no neighbour search without a pair effect");
}

/// Pressure in a tank at rest follows rho0 g depth: averaged over horizontal slabs away from
/// the walls (single particles carry the acoustic noise of weakly compressible SPH).
#[test]
fn tank_at_rest_holds_hydrostatic_pressure() {
    let s = scene("tank_at_rest.toml");
    let mut solver = Solver::new(s.clone(), 1);
    solver.advance_to(0.3).unwrap();
    let p = solver.pressures();
    let (rho0, g, height) = (1000.0, 9.81, 0.3);
    let slabs = [(0.05, 0.09), (0.09, 0.13), (0.13, 0.17), (0.17, 0.21), (0.21, 0.25)];
    let mut report = Vec::new();
    for (top, bottom) in slabs {
        let (mut sum, mut want, mut count) = (0.0, 0.0, 0);
        for i in 0..solver.len() {
            let x = solver.x[i];
            let depth = height - x[2];
            let interior = x[0] > 0.04 && x[0] < 0.16;
            if solver.is_fluid(i) && interior && depth >= top && depth < bottom {
                sum += p[i];
                want += rho0 * g * depth;
                count += 1;
            }
        }
        assert!(count > 20, "{count} particles in slab {top}..{bottom}");
        report.push((0.5 * (top + bottom) * 1000.0, sum / count as f64, want / count as f64));
    }
    let worst = report.iter().map(|(_, got, want)| ((got - want) / want).abs()).fold(0.0, f64::max);
    // At rest on the whole: the root-mean-square speed stays far below sqrt(g H) = 1.7 m/s.
    let fluid: Vec<usize> = (0..solver.len()).filter(|&i| solver.is_fluid(i)).collect();
    let v2: f64 = fluid.iter().map(|&i| solver.v[i].iter().map(|v| v * v).sum::<f64>()).sum();
    let rms = (v2 / fluid.len() as f64).sqrt();
    println!("tank at rest: rms speed {rms:.4} m/s; slab (depth mm, mean p Pa, rho0 g depth Pa): {report:.0?}");
    assert!(worst < 0.10, "slab pressure off hydrostatic by {:.1}%", 100.0 * worst);
    assert!(rms < 0.05, "rms speed {rms} m/s");
}

/// Martin & Moyce (1952), n^2 = 2: surge front Z = x/a against T = t sqrt(2 g / a), as the
/// table is usually reproduced; and the shallow-water front speed 2 sqrt(g H) as a bound.
pub const MARTIN_MOYCE: [(f64, f64); 10] = [
    (0.41, 1.11),
    (0.84, 1.22),
    (1.19, 1.44),
    (1.43, 1.67),
    (1.63, 1.89),
    (1.83, 2.11),
    (1.98, 2.33),
    (2.20, 2.56),
    (2.32, 2.78),
    (2.51, 3.00),
];

#[test]
fn dam_break_front_follows_martin_and_moyce() {
    let mut s = scene("dam_break.toml");
    // Spacing a / 14: the column is exactly a x 2a and the periodic slice a / 2 holds 7 layers.
    s.resolution = Resolution { spacing: Some(0.146 / 14.0), particles: None };
    s.duration = 0.25;
    s.frames = 25;
    s.search.compare = false;
    s.output.pictures.clear();
    let out = scratch();
    let summary = run(s, &quiet(&out)).unwrap();
    let a: f64 = 0.146;
    let time_scale = (2.0 * 9.81 / a).sqrt();
    let mut errors = Vec::new();
    for &(t_nd, z) in &MARTIN_MOYCE {
        let t = t_nd / time_scale;
        // Front at time t, interpolated between frames.
        let f = &summary.frames;
        let k = f.iter().position(|r| r.time >= t).expect("run covers T = 2.51");
        let (r0, r1) = (f[k - 1], f[k]);
        let x = r0.front_x + (r1.front_x - r0.front_x) * (t - r0.time) / (r1.time - r0.time);
        // The front is the leading edge of the fluid that hangs together.
        let ours = x / a;
        errors.push((ours - z) / z);
    }
    let worst = errors.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    let shown: Vec<String> = errors.iter().map(|e| format!("{:+.1}%", 100.0 * e)).collect();
    println!(
        "dam break, {} particles: front vs Martin & Moyce at T = 0.41 .. 2.51: {}",
        summary.particles,
        shown.join(" ")
    );
    assert!(worst < 0.2, "front off Martin & Moyce by up to {:.0}%: {errors:?}", 100.0 * worst);
    // Never faster than the shallow-water front 2 sqrt(g H), H = 2a.
    let bound = 2.0 * (9.81 * 2.0 * a).sqrt();
    for w in summary.frames.windows(2) {
        let speed = (w[1].front_x - w[0].front_x) / (w[1].time - w[0].time);
        assert!(speed <= bound, "front speed {speed} above 2 sqrt(gH) = {bound}");
    }
    assert!(summary.frames.iter().all(|f| f.finite && f.escaped == 0));
}

#[test]
fn every_shipped_scene_parses() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut count = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        count += 1;
    }
    assert!(count >= 6);
}

#[test]
fn bad_scenes_are_refused_with_a_message_naming_what_is_valid() {
    let good = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/tank_at_rest.toml")).unwrap();
    Scene::parse(&good).unwrap();
    let cases = [
        // An unknown effect lists the valid ones.
        (good.replace("[effects.viscosity]", "[effects.viscocity]"), "expected one of"),
        // A missing parameter is named.
        (good.replace("dynamic = 0.2", ""), "missing field `dynamic`"),
        // A zero coefficient: leave the effect out instead.
        (good.replace("dynamic = 0.2", "dynamic = 0.0"), "leave the effect out"),
        // Walls but no wall boundary.
        (good.replace("[effects.wall_boundary]\nno_slip = true", ""), "wall_boundary"),
        // An unknown shape.
        (good.replace("shape = \"container\"", "shape = \"bucket\""), "container"),
        (good.replace("open = [\"top\"]", "open = [\"roof\"]"), "valid sides are"),
        (good.replace("algorithm = \"octree\"", "algorithm = \"kd\""), "octree, grid, auto"),
        (good.replace("equation = \"tait\"", "equation = \"cole\""), "tait"),
        (good.replace("spacing = 0.01", "spacing = 0.01\nparticles = 10"), "exactly one"),
    ];
    for (text, message) in cases {
        let err = Scene::parse(&text).expect_err(message).to_string();
        assert!(err.contains(message), "{err:?} should contain {message:?}");
    }
}

#[test]
fn a_scene_without_an_effect_does_not_evaluate_it() {
    let s = scene("tank_at_rest.toml");
    let mut solver = Solver::new(s, 1);
    solver.advance_to(0.01).unwrap();
    let names = effect_names(solver.evaluated);
    assert!(!names.contains(&"surface_tension") && !names.contains(&"inflow") && !names.contains(&"moving_walls"));
    assert!(solver.evaluated & PRESSURE != 0);
}

/// The tank at rest over its whole run: no energy appears (what the fluid holds never exceeds
/// what it started with by more than the time integration's error), and what is lost stays
/// within 0.5% of the column's potential energy M g H / 2.
#[test]
fn tank_at_rest_keeps_its_energy() {
    let s = scene("tank_at_rest.toml");
    let out = scratch();
    let summary = run(s, &quiet(&out)).unwrap();
    let f = &summary.frames;
    let (fluid, g, height) = (f[0].fluid as f64, 9.81, 0.3);
    let scale = fluid * 1000.0 * 0.01f64.powi(3) * g * height / 2.0;
    let worst = f.iter().map(|r| r.dissipated() / scale).fold(0.0f64, |m, d| if d.abs() > m.abs() { d } else { m });
    let lowest = f.iter().map(|r| r.dissipated() / scale).fold(f64::INFINITY, f64::min);
    println!(
        "tank at rest: energy lost over {} frames at most {:.3}% of M g H / 2 ({scale:.3} J)",
        f.len(),
        100.0 * worst
    );
    assert!(worst.abs() < 0.005, "energy changed by {:.3}% of M g H / 2", 100.0 * worst);
    assert!(lowest > -1e-4, "energy appeared: {:.4}% of M g H / 2", 100.0 * lowest);
}

/// The waterfall at a coarse spacing, every frame: no fluid particle rises higher than the
/// head its sources give it, and the fluid never holds more energy than was supplied. Before
/// the car moves, every wall is fixed: no particle can rise above the gate's head, its highest
/// layer + |v_in|^2 / 2g. Once the car moves, in the car's frame the car is fixed and the floor
/// and the container slide along their own faces (pressure is normal to a face, and this scene
/// has no wall friction), so no wall does work: the bound is the gate's head in that frame,
/// its highest layer + |v_in - U|^2 / 2g. (Pressure could in principle hand one particle the
/// energy of others; a particle scattered by a density floor did: 1.36 m.)
#[test]
fn waterfall_particles_rise_no_higher_than_their_energy_allows() {
    let mut s = scene("waterfall.toml");
    s.resolution = Resolution { spacing: Some(0.025), particles: None };
    s.search.compare = false;
    s.output.pictures.clear();
    let (inflow, car) = (s.effects.inflow.clone().unwrap(), s.effects.moving_walls.clone().unwrap());
    let dx = 0.025;
    let layers = ((inflow.max[2] - inflow.min[2]) / dx).round();
    let gate_top = inflow.min[2] + (layers - 0.5) * dx;
    let g = 9.81;
    let v_in2: f64 = inflow.velocity.iter().map(|v| v * v).sum();
    let head = gate_top + v_in2 / (2.0 * g);
    let relative2: f64 = (0..3).map(|k| (inflow.velocity[k] - car.velocity[k]).powi(2)).sum();
    let car_bound = gate_top + relative2 / (2.0 * g);
    let out = scratch();
    let summary = run(s, &quiet(&out)).unwrap();
    let mut highest: f64 = f64::NEG_INFINITY;
    for r in summary.frames.iter().filter(|r| r.fluid > 0) {
        let bound = if r.time <= car.start { head } else { car_bound };
        assert!(r.top_z <= bound, "t = {}: a fluid particle at z = {} above the bound {bound}", r.time, r.top_z);
        assert!(r.dissipated() >= -1e-3 * r.energy_supplied, "t = {}: energy appeared: {:?}", r.time, r);
        assert!(r.finite);
        highest = highest.max(r.top_z);
    }
    let last = summary.frames.last().unwrap();
    println!(
        "waterfall: highest fluid particle {highest:.4} m over {} frames (gate head {head:.4} m, in the car's frame {car_bound:.4} m); \
         energy supplied {:.1} J, held {:.1} J, dissipated {:.1} J",
        summary.frames.len(),
        last.energy_supplied,
        last.energy.total(),
        last.dissipated()
    );
    assert_eq!(last.time, 1.5, "ran to the end");
}
