//! What a run writes: frames through chemfiles (XYZ, readable by OVITO), side-view pictures
//! (PNG) and per-frame figures (CSV).

use crate::geometry::FLUID;
use crate::solver::Solver;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// Appends frames to one XYZ trajectory: fluid particles are named O, fixed walls C, moving
/// walls N, so that OVITO colours them apart.
pub struct FrameWriter {
    trajectory: chemfiles::Trajectory,
}

impl FrameWriter {
    pub fn create(path: &Path) -> Result<FrameWriter, chemfiles::Error> {
        Ok(FrameWriter { trajectory: chemfiles::Trajectory::open(path, 'w')? })
    }

    pub fn write(&mut self, s: &Solver, moving: &[bool]) -> Result<(), chemfiles::Error> {
        let mut frame = chemfiles::Frame::new();
        let (fluid, wall, mover) = (chemfiles::Atom::new("O"), chemfiles::Atom::new("C"), chemfiles::Atom::new("N"));
        let rows = s.simbox.rows();
        let periodic = s.simbox.periodic();
        for i in 0..s.len() {
            let mut x = s.x[i];
            // Periodic axes are shown wrapped into the box.
            for k in 0..3 {
                if periodic[k] {
                    x[k] = x[k].rem_euclid(rows[k][k]);
                }
            }
            let atom = match s.body[i] {
                FLUID => &fluid,
                b if moving[b as usize] => &mover,
                _ => &wall,
            };
            frame.add_atom(atom, x, Some(s.v[i]));
        }
        if periodic.iter().any(|&p| p) {
            frame.set_cell(&octocell::io::cell_from_box(&s.simbox));
        }
        frame.set("time", s.time);
        self.trajectory.write(&frame)
    }
}

/// A side view: the particles projected on the plane of `view` ("xz" or "yz"), walls grey,
/// moving walls orange, fluid blue getting lighter with speed.
pub fn picture(
    path: &Path,
    s: &Solver,
    moving: &[bool],
    view: &str,
    bounds: ([f64; 2], [f64; 2]),
) -> std::io::Result<()> {
    let horizontal = if view == "yz" { 1 } else { 0 };
    let ([x0, z0], [x1, z1]) = bounds;
    let width = 960usize;
    let height = ((width as f64 * (z1 - z0) / (x1 - x0)).round() as usize).clamp(120, 1600);
    let scale = width as f64 / (x1 - x0);
    let mut image = vec![255u8; width * height * 3];
    let radius = (0.5 * s.dx * scale).max(0.7);
    let v_ref = s.scene.effects.gravity.as_ref().map_or(1.0, |g| {
        let g = (g.acceleration[0].powi(2) + g.acceleration[1].powi(2) + g.acceleration[2].powi(2)).sqrt();
        (2.0 * g * (z1 - z0).max(s.dx)).sqrt()
    });
    // Walls first, fluid on top.
    for pass in 0..2 {
        for i in 0..s.len() {
            let fluid = s.body[i] == FLUID;
            if fluid != (pass == 1) {
                continue;
            }
            let colour = if fluid {
                let speed = (s.v[i][0].powi(2) + s.v[i][1].powi(2) + s.v[i][2].powi(2)).sqrt();
                let t = (speed / v_ref).min(1.0);
                [(30.0 + 170.0 * t) as u8, (90.0 + 140.0 * t) as u8, 220]
            } else if moving[s.body[i] as usize] {
                [230, 130, 30]
            } else {
                [150, 150, 150]
            };
            let px = (s.x[i][horizontal] - x0) * scale;
            let pz = (z1 - s.x[i][2]) * scale;
            disc(&mut image, width, height, px, pz, radius, colour);
        }
    }
    let file = BufWriter::new(File::create(path)?);
    let mut encoder = png::Encoder::new(file, width as u32, height as u32);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
    writer.write_image_data(&image).map_err(std::io::Error::other)
}

fn disc(image: &mut [u8], width: usize, height: usize, cx: f64, cy: f64, r: f64, colour: [u8; 3]) {
    let (xa, xb) = ((cx - r).floor().max(0.0) as usize, ((cx + r).ceil() as usize).min(width));
    let (ya, yb) = ((cy - r).floor().max(0.0) as usize, ((cy + r).ceil() as usize).min(height));
    for y in ya..yb {
        for x in xa..xb {
            let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
            if dx * dx + dy * dy <= r * r {
                image[3 * (y * width + x)..3 * (y * width + x) + 3].copy_from_slice(&colour);
            }
        }
    }
}

/// The per-frame table.
pub struct Table {
    out: BufWriter<File>,
}

pub const COLUMNS: &str = "frame,time,steps,particles,fluid,pairs,search_ms_per_step,rebuilds,cell_bytes,search_bytes,\
front_x,radius_max,escaped,octree_ms,grid_ms,octree_cell_bytes,grid_cell_bytes,octree_literal_ms,grid_literal_ms,\
octree_literal_cell_bytes,grid_literal_cell_bytes";

impl Table {
    pub fn create(path: &Path) -> std::io::Result<Table> {
        let mut out = BufWriter::new(File::create(path)?);
        writeln!(out, "{COLUMNS}")?;
        Ok(Table { out })
    }

    pub fn row(&mut self, values: &[String]) -> std::io::Result<()> {
        writeln!(self.out, "{}", values.join(","))?;
        self.out.flush()
    }
}
