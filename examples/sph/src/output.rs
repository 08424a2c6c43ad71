//! What a run writes: frames through chemfiles (XYZ, readable by OVITO), side views (CSV,
//! drawn by plot.py) and per-frame figures (CSV).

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

/// A side view's points: every particle projected on the plane of `view` ("xz" or "yz"),
/// written as CSV (`kind` is fluid, wall or moving; `speed` in m/s) for plot.py to draw with
/// axes, the time and a speed scale. The first line holds the time and the view's bounds.
pub fn side_view(
    path: &Path,
    s: &Solver,
    moving: &[bool],
    view: &str,
    bounds: ([f64; 2], [f64; 2]),
) -> std::io::Result<()> {
    let horizontal = if view == "yz" { 1 } else { 0 };
    let mut out = BufWriter::new(File::create(path)?);
    let ([x0, z0], [x1, z1]) = bounds;
    writeln!(out, "# time {:.6} view {view} bounds {x0:.6} {z0:.6} {x1:.6} {z1:.6} spacing {:.6}", s.time, s.dx)?;
    writeln!(out, "kind,h,z,speed")?;
    for i in 0..s.len() {
        let kind = match s.body[i] {
            FLUID => "fluid",
            b if moving[b as usize] => "moving",
            _ => "wall",
        };
        let speed = (s.v[i][0].powi(2) + s.v[i][1].powi(2) + s.v[i][2].powi(2)).sqrt();
        writeln!(out, "{kind},{:.6},{:.6},{speed:.5}", s.x[i][horizontal], s.x[i][2])?;
    }
    out.flush()
}

/// The per-frame table.
pub struct Table {
    out: BufWriter<File>,
}

pub const COLUMNS: &str = "frame,time,steps,particles,fluid,pairs,search_ms_per_step,rebuilds,cell_bytes,search_bytes,\
front_x,radius_max,escaped,column_height,top_z,rho_min,rho_max,kinetic,potential,elastic,inflow_energy,wall_work,\
dissipated,octree_ms,grid_ms,octree_cell_bytes,grid_cell_bytes,octree_literal_ms,grid_literal_ms,\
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
