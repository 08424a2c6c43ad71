//! `sph SCENE.toml`: runs a scene and writes frames, figures, side views and plots.

use clap::Parser;
use octocell_sph::run::{plot, run, RunOptions};
use octocell_sph::scene::{Resolution, Scene};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(about = "Weakly compressible SPH driven by a scene file, on octocell's neighbour search")]
struct Args {
    /// The scene file (TOML); see examples/sph/scenes.
    scene: PathBuf,
    /// Output folder (default: `out/` and the scene file name without `.toml`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override the resolution with a particle count (fluid and walls at the start).
    #[arg(long)]
    particles: Option<usize>,
    /// Override the resolution with a spacing, m.
    #[arg(long, conflicts_with = "particles")]
    spacing: Option<f64>,
    /// Override the simulated time, s (frames are kept: each is shorter).
    #[arg(long)]
    duration: Option<f64>,
    /// Threads of the neighbour search (0 = all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Write every n-th frame to frames.xyz (0: none).
    #[arg(long, default_value_t = 1)]
    frame_every: usize,
    /// Skip the PNG plots (they need python3 with matplotlib).
    #[arg(long)]
    no_plot: bool,
    /// Skip the side-by-side octree and grid timings of every frame.
    #[arg(long)]
    no_compare: bool,
}

fn main() -> ExitCode {
    let args = Args::parse();
    // chemfiles' warnings are routed away from stderr (kept, at most 100, and never shown).
    let _ = octocell::io::chemfiles_warnings();
    let mut scene = match Scene::load(&args.scene) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if args.particles.is_some() || args.spacing.is_some() {
        scene.resolution = Resolution { spacing: args.spacing, particles: args.particles };
    }
    if let Some(d) = args.duration {
        scene.duration = d;
    }
    if args.no_compare {
        scene.search.compare = false;
    }
    if let Err(e) = scene.check() {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    let stem = args.scene.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let out = args.out.unwrap_or_else(|| PathBuf::from("out").join(stem));
    let options = RunOptions { out: out.clone(), threads: args.threads, frame_every: args.frame_every, quiet: false };
    match run(scene, &options) {
        Ok(summary) => {
            println!(
                "done: {} steps, {} particles at the end, wall {:.2} s (neighbour search {:.2} s), effects evaluated {:?}",
                summary.steps, summary.particles, summary.wall_seconds, summary.search_seconds, summary.effects
            );
            println!("wrote {}/frames.csv{}", out.display(), if options.frame_every > 0 { ", frames.xyz" } else { "" });
            for p in &summary.side_views {
                println!("side view {}", p.display());
            }
            if !args.no_plot {
                if let Err(e) = plot(&out) {
                    eprintln!("warning: {e}");
                }
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
