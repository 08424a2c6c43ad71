//! A whole run: frames, figures, side views.

use crate::geometry::FLUID;
use crate::output::{side_view, FrameWriter, Table};
use crate::scene::Scene;
use crate::solver::{effect_names, Energy, Solver};
use octocell::{Algorithm, NeighborSearch, Options, Traversal};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How to run a scene.
#[derive(Debug, Clone)]
pub struct RunOptions {
    pub out: PathBuf,
    pub threads: usize,
    /// Write every n-th frame to frames.xyz (0: none).
    pub frame_every: usize,
    pub quiet: bool,
}

/// What a run measured, frame by frame.
#[derive(Debug, Clone, Default)]
pub struct Summary {
    pub particles: usize,
    pub spacing: f64,
    pub steps: usize,
    pub wall_seconds: f64,
    pub search_seconds: f64,
    pub frames: Vec<FrameRecord>,
    pub effects: Vec<&'static str>,
    /// The side views written (the frames of `output.pictures`), for plot.py to draw.
    pub side_views: Vec<PathBuf>,
}

#[derive(Debug, Clone, Copy, Default)]
pub struct FrameRecord {
    pub time: f64,
    /// The leading edge along +x of the fluid that hangs together (`leading_edge`), m.
    pub front_x: f64,
    /// Height of the fluid at its back (within 1.5 spacings of its smallest x) above its
    /// lowest point, particle volumes included: a dam break's residual column, m.
    pub column_height: f64,
    /// Highest fluid particle's centre, m.
    pub top_z: f64,
    pub radius_max: f64,
    pub escaped: usize,
    pub fluid: usize,
    pub finite: bool,
    pub energy: Energy,
    /// Energy at the start plus what the inflow and the walls brought in since, J.
    pub energy_supplied: f64,
    pub rho_min: f64,
    pub rho_max: f64,
}

impl FrameRecord {
    /// What viscosity, density diffusion, the walls' density floor and the time integration
    /// took from the energy supplied, J.
    pub fn dissipated(&self) -> f64 {
        self.energy_supplied - self.energy.total()
    }
}

/// The leading edge along +x of a cloud of particles of spacing `dx`: walking from the
/// smallest x up, the first gap wider than `gap` ends the body (spray ahead of it is not
/// the front); the edge is the last centre plus half a spacing (the particle's volume), so
/// that a block's edge is where its fluid ends at every resolution.
pub fn leading_edge(mut xs: Vec<f64>, dx: f64, gap: f64) -> f64 {
    xs.sort_by(f64::total_cmp);
    let Some(&first) = xs.first() else { return f64::NAN };
    let mut edge = first;
    for &x in &xs[1..] {
        if x - edge > gap {
            break;
        }
        edge = x;
    }
    edge + 0.5 * dx
}

/// The octree and the grid timed side by side on one frame: (ms, cell_bytes) of each form.
struct Comparison {
    searches: Vec<(Algorithm, Traversal, NeighborSearch)>,
}

impl Comparison {
    fn new() -> Self {
        let forms = [
            (Algorithm::Octree, Traversal::LeafPairs),
            (Algorithm::Grid, Traversal::LeafPairs),
            (Algorithm::Octree, Traversal::PerParticle),
            (Algorithm::Grid, Traversal::PerParticle),
        ];
        Comparison { searches: forms.into_iter().map(|(a, t)| (a, t, NeighborSearch::new())).collect() }
    }

    fn measure(&mut self, s: &Solver, threads: usize) -> Vec<(f64, usize)> {
        let mut out = Vec::new();
        for (algorithm, traversal, search) in &mut self.searches {
            let options = Options::new(s.re)
                .algorithm(*algorithm)
                .traversal(*traversal)
                .return_shifts(false)
                .return_vectors(true)
                .n_threads(threads);
            let start = Instant::now();
            match search.compute(&s.x, &s.simbox, &options) {
                Ok(list) => out.push((1e3 * start.elapsed().as_secs_f64(), list.cell_bytes())),
                Err(_) => out.push((f64::NAN, 0)), // the grid refuses boxes over its cell limit
            }
        }
        out
    }
}

/// Runs a checked scene to its end.
pub fn run(scene: Scene, options: &RunOptions) -> Result<Summary, Box<dyn std::error::Error>> {
    std::fs::create_dir_all(&options.out)?;
    let start = Instant::now();
    let mut s = Solver::new(scene.clone(), options.threads);
    let moving: Vec<bool> = scene
        .wall
        .iter()
        .map(|w| scene.effects.moving_walls.as_ref().is_some_and(|m| m.bodies.iter().any(|b| b == w.name())))
        .collect();
    // The walls' extent: fluid outside it (sideways or below) has escaped.
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for i in 0..s.len() {
        for k in 0..3 {
            lo[k] = lo[k].min(s.x[i][k]);
            hi[k] = hi[k].max(s.x[i][k]);
        }
    }
    let walls_extent = if s.body.iter().any(|&b| b != FLUID) {
        let (mut wlo, mut whi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for i in (0..s.len()).filter(|&i| s.body[i] != FLUID) {
            for k in 0..3 {
                wlo[k] = wlo[k].min(s.x[i][k]);
                whi[k] = whi[k].max(s.x[i][k]);
            }
        }
        Some((wlo, whi))
    } else {
        None
    };
    if let Some(inflow) = &scene.effects.inflow {
        for k in 0..3 {
            lo[k] = lo[k].min(inflow.min[k]);
            hi[k] = hi[k].max(inflow.max[k]);
        }
    }
    let h = if scene.output.view == "yz" { 1 } else { 0 };
    let margin = 0.15 * (hi[h] - lo[h]).max(hi[2] - lo[2]);
    let view_bounds = ([lo[h] - margin, lo[2] - margin], [hi[h] + margin, hi[2] + margin]);

    let mut writer = if options.frame_every > 0 && scene.output.frames {
        Some(FrameWriter::create(&options.out.join("frames.xyz"))?)
    } else {
        None
    };
    let mut table = Table::create(&options.out.join("frames.csv"))?;
    let mut comparison = scene.search.compare.then(Comparison::new);
    let mut summary = Summary { particles: s.len(), spacing: s.dx, ..Summary::default() };
    if !options.quiet {
        println!(
            "{}: {} particles ({} fluid), spacing {:.5} m, r_e {:.5} m, effects {:?}",
            scene.name,
            s.len(),
            s.body.iter().filter(|&&b| b == FLUID).count(),
            s.dx,
            s.re,
            listed_effects(&scene)
        );
    }
    let mut energy_at_start = 0.0;
    for frame in 0..=scene.frames {
        let until = scene.duration * frame as f64 / scene.frames as f64;
        s.advance_to(until)?;
        let stats = s.take_search_stats();
        summary.search_seconds += stats.seconds;
        let fluid: Vec<usize> = (0..s.len()).filter(|&i| s.body[i] == FLUID).collect();
        let finite = s.x.iter().chain(&s.v).all(|p| p.iter().all(|v| v.is_finite()));
        let front_x = leading_edge(fluid.iter().map(|&i| s.x[i][0]).collect(), s.dx, s.re);
        let back = fluid.iter().map(|&i| s.x[i][0]).fold(f64::INFINITY, f64::min) + 1.5 * s.dx;
        let bottom = fluid.iter().map(|&i| s.x[i][2]).fold(f64::INFINITY, f64::min);
        let top_z = fluid.iter().map(|&i| s.x[i][2]).fold(f64::NEG_INFINITY, f64::max);
        let back_top =
            fluid.iter().filter(|&&i| s.x[i][0] <= back).map(|&i| s.x[i][2]).fold(f64::NEG_INFINITY, f64::max);
        let column_height = back_top - bottom + s.dx;
        let (rho_min, rho_max) =
            fluid.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &i| (lo.min(s.rho[i]), hi.max(s.rho[i])));
        let energy = s.energy();
        if frame == 0 {
            energy_at_start = energy.total();
        }
        let energy_supplied = energy_at_start + s.inflow_energy + s.wall_work;
        // Largest distance of a fluid particle from the fluid's centroid (a droplet's roundness).
        let mut centroid = [0.0; 3];
        for &i in &fluid {
            for k in 0..3 {
                centroid[k] += s.x[i][k] / fluid.len() as f64;
            }
        }
        let radius_max = fluid
            .iter()
            .map(|&i| (0..3).map(|k| (s.x[i][k] - centroid[k]).powi(2)).sum::<f64>().sqrt())
            .fold(0.0, f64::max);
        // Sideways along open axes, or below the walls (periodic axes have no outside).
        let periodic = s.simbox.periodic();
        let escaped = walls_extent.map_or(0, |(wlo, whi)| {
            fluid
                .iter()
                .filter(|&&i| {
                    let x = s.x[i];
                    (0..2).any(|k| !periodic[k] && (x[k] < wlo[k] || x[k] > whi[k])) || !periodic[2] && x[2] < wlo[2]
                })
                .count()
        });
        let record = FrameRecord {
            time: s.time,
            front_x,
            column_height,
            top_z,
            radius_max,
            escaped,
            fluid: fluid.len(),
            finite,
            energy,
            energy_supplied,
            rho_min,
            rho_max,
        };
        summary.frames.push(record);
        let compared = comparison.as_mut().map(|c| c.measure(&s, options.threads));
        let per_step = if stats.steps > 0 { 1e3 * stats.seconds / stats.steps as f64 } else { f64::NAN };
        let mut row = vec![
            frame.to_string(),
            format!("{:.6}", s.time),
            s.steps.to_string(),
            s.len().to_string(),
            fluid.len().to_string(),
            stats.pairs.to_string(),
            format!("{per_step:.4}"),
            stats.rebuilds.to_string(),
            stats.max_cell_bytes.to_string(),
            stats.max_search_bytes.to_string(),
            format!("{front_x:.6}"),
            format!("{radius_max:.6}"),
            escaped.to_string(),
            format!("{column_height:.6}"),
            format!("{top_z:.6}"),
            format!("{rho_min:.3}"),
            format!("{rho_max:.3}"),
        ];
        row.extend(
            [energy.kinetic, energy.potential, energy.elastic, s.inflow_energy, s.wall_work, record.dissipated()]
                .map(|v| format!("{v:.6e}")),
        );
        match &compared {
            Some(c) => {
                row.extend([c[0].0, c[1].0].map(|v| format!("{v:.4}")));
                row.extend([c[0].1, c[1].1].map(|v| v.to_string()));
                row.extend([c[2].0, c[3].0].map(|v| format!("{v:.4}")));
                row.extend([c[2].1, c[3].1].map(|v| v.to_string()));
            }
            None => row.extend(std::iter::repeat_n(String::new(), 8)),
        }
        table.row(&row)?;
        if let Some(w) = writer.as_mut() {
            if frame % options.frame_every == 0 {
                w.write(&s, &moving)?;
            }
        }
        if scene.output.pictures.contains(&frame) {
            let path = options.out.join(format!("frame_{frame:04}.csv"));
            side_view(&path, &s, &moving, &scene.output.view, view_bounds)?;
            summary.side_views.push(path);
        }
        if !finite {
            return Err(format!("frame {frame}: a position or velocity is not finite").into());
        }
        if !options.quiet && (frame % (scene.frames / 10).max(1) == 0 || frame == scene.frames) {
            println!(
                "frame {frame:4}  t {:.4} s  steps {:6}  particles {:7}  search {per_step:.3} ms/step  cell {} B  front x {front_x:.4}  escaped {escaped}",
                s.time,
                s.steps,
                s.len(),
                stats.max_cell_bytes
            );
        }
    }
    summary.steps = s.steps;
    summary.particles = s.len();
    summary.wall_seconds = start.elapsed().as_secs_f64();
    summary.effects = effect_names(s.evaluated);
    Ok(summary)
}

/// The effects a scene lists, by name.
pub fn listed_effects(scene: &Scene) -> Vec<&'static str> {
    let e = &scene.effects;
    [
        ("gravity", e.gravity.is_some()),
        ("pressure", e.pressure.is_some()),
        ("viscosity", e.viscosity.is_some()),
        ("surface_tension", e.surface_tension.is_some()),
        ("density_diffusion", e.density_diffusion.is_some()),
        ("wall_boundary", e.wall_boundary.is_some()),
        ("inflow", e.inflow.is_some()),
        ("moving_walls", e.moving_walls.is_some()),
        ("periodic_box", e.periodic_box.is_some()),
    ]
    .into_iter()
    .filter(|(_, on)| *on)
    .map(|(n, _)| n)
    .collect()
}

/// Makes the plots of a run's frames.csv with the plotting script beside this crate.
pub fn plot(out: &Path) -> Result<(), String> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("plot.py");
    let status =
        std::process::Command::new("python3").arg(&script).arg(out).status().map_err(|e| {
            format!("python3 not found ({e}): run `python3 {} {}` later", script.display(), out.display())
        })?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{} failed on {}", script.display(), out.display()))
    }
}
