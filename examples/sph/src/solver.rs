//! Weakly compressible SPH (Monaghan 1994) on octocell's neighbour search.
//!
//! - Kernel: cubic spline, smoothing length h = 1.2 dx, influence radius r_e = 2h (the cutoff
//!   of the neighbour search and the leaf side of the octree).
//! - Density by the continuity equation; wall particles are dynamic boundaries (Crespo et al.
//!   2007): fixed or moved as prescribed, their density follows the continuity equation and
//!   never drops below rho0, so that they only push the fluid back. Fluid density is free: the
//!   Tait pressure goes negative below rho0 (a tension), which holds the free surface together
//!   as it does in delta-SPH (Marrone et al. 2011); clamping it at 0 let spray separate and
//!   lose density without bound (docs/simulations.md, "No density floor").
//! - Time integration: kick-drift-kick (velocity Verlet) for positions and velocities, exact
//!   for a constant acceleration; densities advanced a whole step by the half-step velocities,
//!   like positions (a leapfrog for the acoustic coupling). One search per step.
//! - Time step: the smallest of courant r_e / v_max (the paper's Courant condition on particle
//!   speed), 0.4 h / (c0 + v_max) (acoustic), 0.25 sqrt(h / a_max) (forces) and
//!   0.125 h^2 rho0 / mu (viscous), cut to land on frame times.
//!
//! Only the effects a scene lists are computed: the pair loop is compiled once per set of pair
//! effects (`pair_loop::<FLAGS>`), so an absent effect has no code in the loop that runs.

use crate::geometry::{build, spacing, Particles, FLUID};
use crate::scene::{Equation, Scene};
use octocell::{Algorithm, Error, NeighborSearch, Options, SimulationBox};
use std::time::Instant;

/// Smoothing length over spacing.
pub const H_OVER_DX: f64 = 1.2;

// Bits of the set of effects evaluated (`Solver::evaluated`) and of the pair-loop flags.
pub const PRESSURE: u32 = 1;
pub const VISCOSITY: u32 = 2;
pub const SURFACE_TENSION: u32 = 4;
pub const DENSITY_DIFFUSION: u32 = 8;
pub const NO_SLIP: u32 = 16;
pub const GRAVITY: u32 = 32;
pub const INFLOW: u32 = 64;
pub const MOVING_WALLS: u32 = 128;
pub const WALL_BOUNDARY: u32 = 256;
/// Names of the bits, in order.
pub const EFFECT_NAMES: [&str; 9] = [
    "pressure",
    "viscosity",
    "surface_tension",
    "density_diffusion",
    "no_slip",
    "gravity",
    "inflow",
    "moving_walls",
    "wall_boundary",
];

/// Neighbour-search figures of the steps since the last `take_search_stats`.
#[derive(Debug, Clone, Copy, Default)]
pub struct SearchStats {
    pub steps: usize,
    pub seconds: f64,
    pub max_cell_bytes: usize,
    pub max_search_bytes: usize,
    pub rebuilds: u64,
    pub pairs: usize,
}

pub struct Solver {
    pub scene: Scene,
    pub dx: f64,
    pub h: f64,
    pub re: f64,
    pub mass: f64,
    pub x: Vec<[f64; 3]>,
    pub v: Vec<[f64; 3]>,
    pub rho: Vec<f64>,
    pub body: Vec<u16>,
    pub time: f64,
    pub steps: usize,
    /// Effects whose code ran (bits above).
    pub evaluated: u32,
    pub simbox: SimulationBox,
    a: Vec<[f64; 3]>,
    drho: Vec<f64>,
    p: Vec<f64>,
    /// Surface normals of Akinci et al. (2013), only with surface tension.
    normal: Vec<[f64; 3]>,
    moving: Vec<bool>,
    search: NeighborSearch,
    options: Options,
    stats: SearchStats,
    builds_at_last_take: u64,
    /// Distance the last inflow layer has travelled from the gate.
    inflow_travel: f64,
    b_tait: f64,
    c0: f64,
    /// Energy brought in so far: by the inflow gate, and the work of the walls on the fluid
    /// (non-zero only for moving walls), J.
    pub inflow_energy: f64,
    pub wall_work: f64,
    /// The walls' power on the fluid at the last `rates`, W.
    wall_power: f64,
}

/// The energy of the particles at one instant, J.
#[derive(Debug, Clone, Copy, Default)]
pub struct Energy {
    /// Fluid: sum m |v|^2 / 2.
    pub kinetic: f64,
    /// Fluid in the gravity field: -sum m g . x (0 without gravity).
    pub potential: f64,
    /// Fluid and walls: sum m e(rho), e(rho) = integral from rho0 to rho of p / rho^2, the
    /// energy the equation of state stores in compression (and, for Tait, in tension).
    pub elastic: f64,
}

impl Energy {
    pub fn total(&self) -> f64 {
        self.kinetic + self.potential + self.elastic
    }
}

impl Solver {
    /// Builds the particles of a checked scene; `threads` for the neighbour search.
    pub fn new(scene: Scene, threads: usize) -> Solver {
        let dx = spacing(&scene);
        let particles = build(&scene, dx);
        Solver::from_particles(scene, dx, particles, threads)
    }

    pub fn from_particles(scene: Scene, dx: f64, particles: Particles, threads: usize) -> Solver {
        let h = H_OVER_DX * dx;
        let re = 2.0 * h;
        let rho0 = scene.density;
        let e = &scene.effects;
        let c0 = e.pressure.as_ref().map_or(0.0, |p| p.sound_speed);
        let b_tait = rho0 * c0 * c0 / 7.0;
        let simbox = match &e.periodic_box {
            Some(b) => SimulationBox::new(
                [[b.lengths[0], 0.0, 0.0], [0.0, b.lengths[1], 0.0], [0.0, 0.0, b.lengths[2]]],
                b.periodic,
            ),
            None => SimulationBox::open(),
        };
        let algorithm = match scene.search.algorithm.as_str() {
            "octree" => Algorithm::Octree,
            "grid" => Algorithm::Grid,
            _ => Algorithm::Auto,
        };
        let options = Options::new(re)
            .algorithm(algorithm)
            .skin(scene.search.skin * dx)
            .return_shifts(false)
            .return_vectors(true)
            .n_threads(threads);
        let mut moving = vec![false; scene.wall.len()];
        if let Some(m) = &e.moving_walls {
            for (b, w) in scene.wall.iter().enumerate() {
                moving[b] = m.bodies.iter().any(|n| n == w.name());
            }
        }
        let n = particles.len();
        let mut solver = Solver {
            dx,
            h,
            re,
            mass: rho0 * dx.powi(3),
            x: particles.x,
            v: particles.v,
            rho: vec![rho0; n],
            body: particles.body,
            time: 0.0,
            steps: 0,
            evaluated: 0,
            simbox,
            a: vec![[0.0; 3]; n],
            drho: vec![0.0; n],
            p: vec![0.0; n],
            normal: Vec::new(),
            moving,
            search: NeighborSearch::new(),
            options,
            stats: SearchStats::default(),
            builds_at_last_take: 0,
            inflow_travel: 0.0,
            b_tait,
            c0,
            inflow_energy: 0.0,
            wall_work: 0.0,
            wall_power: 0.0,
            scene,
        };
        solver.hydrostatic_start(&particles.surface);
        solver
    }

    /// Fluid at rest under gravity starts at its hydrostatic density (Tait only), so that a
    /// tank at rest stays at rest.
    fn hydrostatic_start(&mut self, surface: &[f64]) {
        let (Some(g), Some(p)) = (&self.scene.effects.gravity, &self.scene.effects.pressure) else {
            return;
        };
        if p.equation != Equation::Tait || g.acceleration[0] != 0.0 || g.acceleration[1] != 0.0 {
            return;
        }
        let g = -g.acceleration[2];
        let rho0 = self.scene.density;
        let density_at = |depth: f64| rho0 * (1.0 + rho0 * g * depth.max(0.0) / self.b_tait).powf(1.0 / 7.0);
        // Walls under the fluid (within r_e of its horizontal extent) carry the same column.
        let (mut lo, mut hi, mut top) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2], f64::NEG_INFINITY);
        for i in (0..self.x.len()).filter(|&i| self.body[i] == FLUID) {
            for k in 0..2 {
                lo[k] = lo[k].min(self.x[i][k] - self.re);
                hi[k] = hi[k].max(self.x[i][k] + self.re);
            }
            top = top.max(surface[i]);
        }
        for i in 0..self.x.len() {
            let x = self.x[i];
            self.rho[i] = if self.body[i] == FLUID {
                density_at(surface[i] - x[2])
            } else if (0..2).all(|k| x[k] >= lo[k] && x[k] <= hi[k]) {
                density_at(top - x[2])
            } else {
                rho0
            };
        }
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    pub fn is_fluid(&self, i: usize) -> bool {
        self.body[i] == FLUID
    }

    /// The neighbour-search figures since the last call.
    pub fn take_search_stats(&mut self) -> SearchStats {
        let mut s = std::mem::take(&mut self.stats);
        s.rebuilds = self.search.builds() - self.builds_at_last_take;
        self.builds_at_last_take = self.search.builds();
        s
    }

    fn pressure_of(&self, rho: f64) -> f64 {
        let p = self.scene.effects.pressure.as_ref().expect("pressure listed");
        match p.equation {
            Equation::Tait => self.b_tait * ((rho / self.scene.density).powi(7) - 1.0),
            Equation::IdealGas => self.c0 * self.c0 * rho,
        }
    }

    /// The pressure of every particle (0 when the scene has no pressure effect).
    pub fn pressures(&self) -> Vec<f64> {
        if self.scene.effects.pressure.is_none() {
            return vec![0.0; self.len()];
        }
        self.rho.iter().map(|&r| self.pressure_of(r)).collect()
    }

    /// e(rho) = integral from rho0 to rho of p(r) / r^2 dr, per unit mass.
    fn elastic_of(&self, rho: f64) -> f64 {
        let Some(p) = &self.scene.effects.pressure else { return 0.0 };
        let rho0 = self.scene.density;
        match p.equation {
            Equation::Tait => {
                let b = self.b_tait;
                b * ((rho / rho0).powi(6) / (6.0 * rho0) - 1.0 / (6.0 * rho0) + 1.0 / rho - 1.0 / rho0)
            }
            Equation::IdealGas => self.c0 * self.c0 * (rho / rho0).ln(),
        }
    }

    /// Potential energy per unit mass at `x`.
    fn potential_of(&self, x: [f64; 3]) -> f64 {
        self.scene.effects.gravity.as_ref().map_or(0.0, |g| -dot(g.acceleration, x))
    }

    /// The particles' energy now. With `inflow_energy + wall_work` added to the energy at
    /// the start, the difference from this is what viscosity, density diffusion, the walls'
    /// density floor and the time integration dissipated.
    pub fn energy(&self) -> Energy {
        let mut e = Energy::default();
        for i in 0..self.len() {
            e.elastic += self.mass * self.elastic_of(self.rho[i]);
            if self.is_fluid(i) {
                e.kinetic += 0.5 * self.mass * dot(self.v[i], self.v[i]);
                e.potential += self.mass * self.potential_of(self.x[i]);
            }
        }
        e
    }

    /// Advances to time `until` (a frame time).
    pub fn advance_to(&mut self, until: f64) -> Result<(), Error> {
        if self.steps == 0 && self.time == 0.0 {
            self.rates()?;
        }
        while self.time < until * (1.0 - 1e-12) {
            let dt = self.time_step().min(until - self.time);
            self.step(dt)?;
        }
        Ok(())
    }

    fn time_step(&self) -> f64 {
        let mut v_max: f64 = 0.0;
        let mut a_max: f64 = 0.0;
        for i in 0..self.len() {
            if self.is_fluid(i) || self.moving[self.body[i] as usize] {
                v_max = v_max.max(norm(self.v[i]));
            }
            if self.is_fluid(i) {
                a_max = a_max.max(norm(self.a[i]));
            }
        }
        let e = &self.scene.effects;
        if let Some(inflow) = &e.inflow {
            v_max = v_max.max(norm(inflow.velocity));
        }
        if let Some(m) = &e.moving_walls {
            v_max = v_max.max(norm(m.velocity));
        }
        let mut dt = f64::INFINITY;
        if v_max > 0.0 {
            dt = dt.min(self.scene.courant * self.re / v_max);
        }
        if e.pressure.is_some() {
            dt = dt.min(0.4 * self.h / (self.c0 + v_max));
        }
        if a_max > 0.0 {
            dt = dt.min(0.25 * (self.h / a_max).sqrt());
        }
        if let Some(visc) = &e.viscosity {
            dt = dt.min(0.125 * self.h * self.h * self.scene.density / visc.dynamic);
        }
        dt
    }

    /// One step: kick the velocities half a step, advance the densities a whole step with
    /// those half-step velocities (on the list of the current positions), drift, search and
    /// compute the forces at the new positions, kick the second half. Densities and positions
    /// are both advanced by half-step velocities, so the acoustic coupling of density and
    /// velocity is a leapfrog (stable for c0 dt / h below 2) rather than a forward Euler.
    fn step(&mut self, dt: f64) -> Result<(), Error> {
        self.kick(0.5 * dt);
        let wall_velocity = self.wall_velocity();
        for i in 0..self.len() {
            if !self.is_fluid(i) && self.moving[self.body[i] as usize] {
                self.v[i] = wall_velocity;
            }
        }
        if self.scene.effects.pressure.is_some() {
            self.advance_densities(dt);
        }
        for i in 0..self.len() {
            if self.is_fluid(i) || self.moving[self.body[i] as usize] {
                for c in 0..3 {
                    self.x[i][c] += dt * self.v[i][c];
                }
            }
        }
        self.time += dt;
        if self.scene.effects.inflow.is_some() {
            self.inflow(dt);
        }
        let power_before = self.wall_power;
        self.rates()?;
        self.wall_work += 0.5 * dt * (power_before + self.wall_power);
        self.kick(0.5 * dt);
        self.steps += 1;
        Ok(())
    }

    /// Velocity of the moving walls at the current time.
    fn wall_velocity(&mut self) -> [f64; 3] {
        match &self.scene.effects.moving_walls {
            Some(m) => {
                self.evaluated |= MOVING_WALLS;
                if self.time >= m.start && self.time < m.stop {
                    m.velocity
                } else {
                    [0.0; 3]
                }
            }
            None => [0.0; 3],
        }
    }

    fn kick(&mut self, half: f64) {
        for i in 0..self.len() {
            if self.is_fluid(i) {
                for c in 0..3 {
                    self.v[i][c] += half * self.a[i][c];
                }
            }
        }
    }

    /// rho += dt drho/dt (continuity, and density diffusion if listed) over the pairs of the
    /// last search; wall densities never drop below rho0.
    fn advance_densities(&mut self, dt: f64) {
        self.drho.iter_mut().for_each(|d| *d = 0.0);
        let search = std::mem::take(&mut self.search);
        {
            let list = search.list();
            let (pairs, vectors) = (list.pairs(), list.vectors().expect("vectors requested"));
            if self.scene.effects.density_diffusion.is_some() {
                self.density_loop::<true>(pairs, vectors);
            } else {
                self.density_loop::<false>(pairs, vectors);
            }
        }
        self.search = search;
        // Walls never below rho0: a dynamic boundary only pushes (below rho0 its pressure would
        // pull the fluid onto it). The fluid has no floor.
        let rho0 = self.scene.density;
        for i in 0..self.len() {
            self.rho[i] += dt * self.drho[i];
            if !self.is_fluid(i) {
                self.rho[i] = self.rho[i].max(rho0);
            }
        }
    }

    /// The density rates: continuity for every pair with a fluid particle, and the diffusion
    /// of Molteni & Colagrossi between fluid particles when `DIFFUSION`.
    fn density_loop<const DIFFUSION: bool>(&mut self, pairs: &[[u32; 2]], vectors: &[[f64; 3]]) {
        let (m, h) = (self.mass, self.h);
        let e = &self.scene.effects;
        let diffusion_scale = e.density_diffusion.as_ref().map_or(0.0, |d| 2.0 * d.delta * h * self.c0 * m);
        let kernel = CubicSpline::new(h);
        if DIFFUSION {
            self.evaluated |= DENSITY_DIFFUSION;
        }
        for (&[i, j], r) in pairs.iter().zip(vectors) {
            let (i, j) = (i as usize, j as usize);
            let (fi, fj) = (self.body[i] == FLUID, self.body[j] == FLUID);
            if !fi && !fj {
                continue;
            }
            let d = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
            if d == 0.0 {
                continue;
            }
            let dw = kernel.derivative(d);
            // grad_i W = dW/dr (x_i - x_j) / r, and x_i - x_j = -r_ij.
            let grad = [-dw / d * r[0], -dw / d * r[1], -dw / d * r[2]];
            let rate = m * dot(sub(self.v[i], self.v[j]), grad);
            self.drho[i] += rate;
            self.drho[j] += rate;
            if DIFFUSION && fi && fj {
                let f = diffusion_scale * (-dw) / d;
                let (ri, rj) = (self.rho[i], self.rho[j]);
                self.drho[i] += f * (rj - ri) / rj;
                self.drho[j] += f * (ri - rj) / ri;
            }
        }
    }

    /// Adds the layers of fluid the gate has let in during the last `dt`.
    fn inflow(&mut self, dt: f64) {
        let inflow = self.scene.effects.inflow.clone().expect("listed");
        if self.time <= inflow.start || self.time - dt >= inflow.stop {
            return;
        }
        self.evaluated |= INFLOW;
        let axis = (0..3).find(|&k| inflow.velocity[k] != 0.0).expect("checked: one axis");
        let speed = inflow.velocity[axis];
        let open = (self.time.min(inflow.stop) - (self.time - dt).max(inflow.start)).max(0.0);
        self.inflow_travel += speed.abs() * open;
        let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
        let dx = self.dx;
        while self.inflow_travel >= dx {
            self.inflow_travel -= dx;
            // The new layer sits where a layer let in `inflow_travel` ago would be now.
            let along = inflow.min[axis] + speed.signum() * self.inflow_travel;
            let nu = ((inflow.max[u] - inflow.min[u]) / dx).round().max(1.0) as usize;
            let nw = ((inflow.max[w] - inflow.min[w]) / dx).round().max(1.0) as usize;
            for a in 0..nu {
                for b in 0..nw {
                    let mut x = [0.0; 3];
                    x[axis] = along;
                    x[u] = inflow.min[u] + (a as f64 + 0.5) * dx;
                    x[w] = inflow.min[w] + (b as f64 + 0.5) * dx;
                    self.inflow_energy +=
                        self.mass * (0.5 * dot(inflow.velocity, inflow.velocity) + self.potential_of(x));
                    self.x.push(x);
                    self.v.push(inflow.velocity);
                    self.rho.push(self.scene.density);
                    self.body.push(FLUID);
                    self.a.push([0.0; 3]);
                    self.drho.push(0.0);
                    self.p.push(0.0);
                }
            }
        }
    }

    /// Accelerations and density rates at the current state.
    fn rates(&mut self) -> Result<(), Error> {
        let n = self.len();
        self.a.iter_mut().for_each(|a| *a = [0.0; 3]);
        let e = &self.scene.effects;
        let mut flags = 0;
        if e.pressure.is_some() {
            flags |= PRESSURE;
        }
        if e.viscosity.is_some() {
            flags |= VISCOSITY;
        }
        if e.surface_tension.is_some() {
            flags |= SURFACE_TENSION;
        }
        if e.viscosity.is_some() && e.wall_boundary.as_ref().is_some_and(|w| w.no_slip) {
            flags |= NO_SLIP;
        }
        if flags != 0 && e.moving_walls.is_some() {
            flags |= MOVING_WALLS; // their work on the fluid, for the energy budget
        }
        if flags != 0 {
            if flags & PRESSURE != 0 {
                for i in 0..n {
                    self.p[i] = self.pressure_of(self.rho[i]);
                }
                if e.wall_boundary.is_some() {
                    self.evaluated |= WALL_BOUNDARY;
                }
            }
            let start = Instant::now();
            let list = self.search.compute(&self.x, &self.simbox, &self.options)?;
            self.stats.seconds += start.elapsed().as_secs_f64();
            self.stats.steps += 1;
            self.stats.max_cell_bytes = self.stats.max_cell_bytes.max(list.cell_bytes());
            self.stats.max_search_bytes = self.stats.max_search_bytes.max(list.search_bytes());
            self.stats.pairs = list.len();
            self.evaluated |= flags;
            if flags & PRESSURE != 0 && self.scene.effects.density_diffusion.is_some() {
                // The diffusion runs in the density loop, with the pressure.
                self.evaluated |= DENSITY_DIFFUSION;
            }
            // The list is borrowed from the search while the loop writes the rates.
            let search = std::mem::take(&mut self.search);
            {
                let list = search.list();
                let (pairs, vectors) = (list.pairs(), list.vectors().expect("vectors requested"));
                if flags & SURFACE_TENSION != 0 {
                    self.surface_normals(pairs, vectors);
                }
                dispatch_pair_loop(self, flags, pairs, vectors);
            }
            self.search = search;
        }
        if let Some(g) = &self.scene.effects.gravity {
            self.evaluated |= GRAVITY;
            let g = g.acceleration;
            for i in 0..n {
                if self.body[i] == FLUID {
                    for c in 0..3 {
                        self.a[i][c] += g[c];
                    }
                }
            }
        }
        Ok(())
    }

    /// n_i = r_e sum_j m / rho_j grad_i W_ij over fluid neighbours: large at the surface,
    /// pointing out of the fluid.
    fn surface_normals(&mut self, pairs: &[[u32; 2]], vectors: &[[f64; 3]]) {
        self.normal.clear();
        self.normal.resize(self.len(), [0.0; 3]);
        let kernel = CubicSpline::new(self.h);
        let scale = self.re * self.mass;
        for (&[i, j], r) in pairs.iter().zip(vectors) {
            let (i, j) = (i as usize, j as usize);
            if self.body[i] != FLUID || self.body[j] != FLUID {
                continue;
            }
            let d = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
            if d == 0.0 {
                continue;
            }
            // grad_i W = dW/dr (x_i - x_j) / r = -dW/dr r_ij / r; grad_j W = -grad_i W.
            let g = -kernel.derivative(d) / d;
            for c in 0..3 {
                self.normal[i][c] += scale / self.rho[j] * g * r[c];
                self.normal[j][c] -= scale / self.rho[i] * g * r[c];
            }
        }
    }

    /// The pair loop with the pair effects of `FLAGS` compiled in and the others compiled out.
    fn pair_loop<const FLAGS: u32>(&mut self, pairs: &[[u32; 2]], vectors: &[[f64; 3]]) {
        let pressure = FLAGS & PRESSURE != 0;
        let wall_work = FLAGS & MOVING_WALLS != 0;
        let mut wall_power = 0.0;
        let viscosity = FLAGS & VISCOSITY != 0;
        let tension = FLAGS & SURFACE_TENSION != 0;
        let no_slip = FLAGS & NO_SLIP != 0;
        let e = &self.scene.effects;
        let (m, h) = (self.mass, self.h);
        let mu2 = e.viscosity.as_ref().map_or(0.0, |v| 2.0 * v.dynamic);
        let gamma = e.surface_tension.as_ref().map_or(0.0, |s| s.cohesion);
        let gamma_m = gamma * m;
        let rho0 = self.scene.density;
        let cohesion = Cohesion::new(self.re);
        let eta2 = 0.01 * h * h;
        let kernel = CubicSpline::new(h);
        for (&[i, j], r) in pairs.iter().zip(vectors) {
            let (i, j) = (i as usize, j as usize);
            let (fi, fj) = (self.body[i] == FLUID, self.body[j] == FLUID);
            if !fi && !fj {
                continue;
            }
            // x_i - x_j = -r_ij.
            let xij = [-r[0], -r[1], -r[2]];
            let d2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
            let d = d2.sqrt();
            if d == 0.0 {
                continue;
            }
            let dw = kernel.derivative(d);
            let grad = [dw / d * xij[0], dw / d * xij[1], dw / d * xij[2]];
            let vij = sub(self.v[i], self.v[j]);
            let mut ai = [0.0; 3];
            if pressure {
                let (ri, rj) = (self.rho[i], self.rho[j]);
                let s = -m * (self.p[i] / (ri * ri) + self.p[j] / (rj * rj));
                add_scaled(&mut ai, s, grad);
            }
            if viscosity && (fi && fj || no_slip) {
                let s = m * mu2 / (self.rho[i] * self.rho[j]) * dw * d / (d2 + eta2);
                add_scaled(&mut ai, s, vij);
            }
            if tension && fi && fj {
                // Akinci et al. (2013): cohesion plus curvature, corrected by
                // K = 2 rho0 / (rho_i + rho_j) for particles short of neighbours.
                let k = 2.0 * rho0 / (self.rho[i] + self.rho[j]);
                add_scaled(&mut ai, -k * gamma_m * cohesion.value(d) / d, xij);
                add_scaled(&mut ai, -k * gamma, sub(self.normal[i], self.normal[j]));
            }
            if fi {
                add_scaled(&mut self.a[i], 1.0, ai);
            }
            if fj {
                add_scaled(&mut self.a[j], -1.0, ai);
            }
            if wall_work && fi != fj {
                // The wall's force on the fluid particle times the wall's velocity (0 if fixed).
                let (wall, sign) = if fi { (j, m) } else { (i, -m) };
                wall_power += sign * dot(ai, self.v[wall]);
            }
        }
        if wall_work {
            self.wall_power = wall_power;
        }
    }
}

/// Calls `pair_loop::<flags>` with `flags` made a compile-time constant.
fn dispatch_pair_loop(s: &mut Solver, flags: u32, pairs: &[[u32; 2]], vectors: &[[f64; 3]]) {
    macro_rules! arms {
        ($($n:literal)*) => {
            match flags {
                $($n => s.pair_loop::<$n>(pairs, vectors),)*
                _ => unreachable!("pair flags are PRESSURE, VISCOSITY, SURFACE_TENSION, NO_SLIP, MOVING_WALLS"),
            }
        };
    }
    arms!(0 1 2 3 4 5 6 7 16 17 18 19 20 21 22 23 128 129 130 131 132 133 134 135 144 145 146 147 148 149 150 151)
}

/// The cubic spline kernel in 3-D (Monaghan & Lattanzio 1985), support 2h.
#[derive(Debug, Clone, Copy)]
pub struct CubicSpline {
    h: f64,
    sigma: f64,
}

impl CubicSpline {
    pub fn new(h: f64) -> Self {
        CubicSpline { h, sigma: 1.0 / (std::f64::consts::PI * h * h * h) }
    }

    pub fn value(&self, d: f64) -> f64 {
        let q = d / self.h;
        if q < 1.0 {
            self.sigma * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
        } else if q < 2.0 {
            self.sigma * 0.25 * (2.0 - q).powi(3)
        } else {
            0.0
        }
    }

    /// dW/dr.
    pub fn derivative(&self, d: f64) -> f64 {
        let q = d / self.h;
        if q < 1.0 {
            self.sigma / self.h * (-3.0 * q + 2.25 * q * q)
        } else if q < 2.0 {
            -self.sigma / self.h * 0.75 * (2.0 - q).powi(2)
        } else {
            0.0
        }
    }
}

/// The cohesion spline of Akinci, Akinci & Teschner (2013), support r_e.
#[derive(Debug, Clone, Copy)]
pub struct Cohesion {
    r: f64,
    scale: f64,
}

impl Cohesion {
    pub fn new(support: f64) -> Self {
        Cohesion { r: support, scale: 32.0 / (std::f64::consts::PI * support.powi(9)) }
    }

    pub fn value(&self, d: f64) -> f64 {
        let (h, c) = (self.r, (self.r - d).powi(3) * d.powi(3));
        if d > h {
            0.0
        } else if 2.0 * d > h {
            self.scale * c
        } else {
            self.scale * (2.0 * c - h.powi(6) / 64.0)
        }
    }
}

fn norm(v: [f64; 3]) -> f64 {
    dot(v, v).sqrt()
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn add_scaled(a: &mut [f64; 3], s: f64, b: [f64; 3]) {
    for c in 0..3 {
        a[c] += s * b[c];
    }
}

/// The names of the effects in a set of bits.
pub fn effect_names(bits: u32) -> Vec<&'static str> {
    EFFECT_NAMES.iter().enumerate().filter(|(k, _)| bits & (1 << k) != 0).map(|(_, n)| *n).collect()
}
