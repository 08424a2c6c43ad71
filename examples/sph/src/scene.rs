//! Scene files (TOML): what to build and which effects to simulate. Parsing refuses unknown
//! names (listing the valid ones) and missing parameters; `Scene::check` then refuses
//! inconsistent scenes, all before anything runs.

use serde::Deserialize;
use std::fmt;
use std::path::Path;

/// A whole scene.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    pub name: String,
    /// Simulated time, s.
    pub duration: f64,
    /// Frames written over the duration (frame 0 is the initial state, not counted).
    pub frames: usize,
    /// Courant number of the particle-speed condition dt <= courant * r_e / v_max.
    pub courant: f64,
    pub resolution: Resolution,
    /// Rest density of the fluid (and mass of every particle, rho0 * spacing^3), kg/m^3.
    pub density: f64,
    pub search: Search,
    #[serde(default)]
    pub fluid: Vec<FluidShape>,
    #[serde(default)]
    pub wall: Vec<WallShape>,
    pub effects: Effects,
    #[serde(default)]
    pub output: Output,
}

/// Exactly one of the two: a particle spacing, or a particle count (fluid plus walls) for which
/// the spacing is found.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Resolution {
    pub spacing: Option<f64>,
    pub particles: Option<usize>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Search {
    /// "octree", "grid" or "auto".
    pub algorithm: String,
    /// Verlet skin in units of the spacing (0: a fresh search every step).
    pub skin: f64,
    /// Also time the octree and the grid side by side on every frame.
    pub compare: bool,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case", deny_unknown_fields)]
pub enum FluidShape {
    /// A block of fluid on the lattice of the spacing.
    Box { min: [f64; 3], max: [f64; 3] },
    /// A ball of fluid.
    Sphere { center: [f64; 3], radius: f64 },
    /// Randomly placed particles filling `fraction` of the lattice sites of a block, with
    /// random velocities of magnitude `speed`: a dilute gas.
    Gas { min: [f64; 3], max: [f64; 3], fraction: f64, speed: f64, seed: u64 },
}

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case", deny_unknown_fields)]
pub enum WallShape {
    /// `layers` of wall particles around the inner box `min..max`, leaving out the sides
    /// listed in `open` ("top", "bottom", "-x", "+x", "-y", "+y").
    Container { name: String, min: [f64; 3], max: [f64; 3], layers: usize, open: Vec<String> },
    /// A box filled with wall particles (a floor, a car).
    Solid { name: String, min: [f64; 3], max: [f64; 3] },
}

impl WallShape {
    pub fn name(&self) -> &str {
        match self {
            WallShape::Container { name, .. } | WallShape::Solid { name, .. } => name,
        }
    }
}

/// The effects to simulate. Only those listed are computed.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Effects {
    pub gravity: Option<Gravity>,
    pub pressure: Option<Pressure>,
    pub viscosity: Option<Viscosity>,
    pub surface_tension: Option<SurfaceTension>,
    pub density_diffusion: Option<DensityDiffusion>,
    pub wall_boundary: Option<WallBoundary>,
    pub inflow: Option<Inflow>,
    pub moving_walls: Option<MovingWalls>,
    pub periodic_box: Option<PeriodicBox>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gravity {
    /// m/s^2.
    pub acceleration: [f64; 3],
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Equation {
    /// Tait: p = B ((rho/rho0)^7 - 1), B = rho0 c^2 / 7 (negative below rho0: a tension).
    Tait,
    /// p = c^2 rho.
    IdealGas,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pressure {
    pub equation: Equation,
    /// Numerical speed of sound, m/s.
    pub sound_speed: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Viscosity {
    /// Dynamic viscosity, Pa s (laminar viscosity of Morris et al. 1997).
    pub dynamic: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceTension {
    /// Surface tension coefficient gamma of Akinci et al. (2013): cohesion
    /// -gamma m_i m_j C(r) r_hat with their spline C (repulsive below r_e/2, attractive
    /// beyond, so that particles do not clump) plus curvature -gamma m_i (n_i - n_j).
    pub cohesion: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DensityDiffusion {
    /// delta of Molteni & Colagrossi (2009), typically 0.1.
    pub delta: f64,
}

/// Wall particles (dynamic boundary: their density follows the continuity equation, their
/// pressure pushes the fluid back; Crespo et al. 2007).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallBoundary {
    /// Walls take part in the viscosity (no-slip) as well as in the pressure.
    pub no_slip: bool,
}

/// Layers of fluid entering through a gate: the rectangle of `min..max` across the flow, at
/// `min` along it; `velocity` along one axis.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Inflow {
    pub min: [f64; 3],
    pub max: [f64; 3],
    pub velocity: [f64; 3],
    pub start: f64,
    pub stop: f64,
}

/// Wall bodies moving at a constant velocity between `start` and `stop`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MovingWalls {
    pub bodies: Vec<String>,
    pub velocity: [f64; 3],
    pub start: f64,
    pub stop: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PeriodicBox {
    /// Orthorhombic box from the origin.
    pub lengths: [f64; 3],
    pub periodic: [bool; 3],
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Frames rendered as PNG side views.
    #[serde(default)]
    pub pictures: Vec<usize>,
    /// The plane of the side view: "xz" or "yz".
    #[serde(default = "default_view")]
    pub view: String,
    /// Write every frame to frames.xyz.
    #[serde(default = "default_true")]
    pub frames: bool,
}

impl Default for Output {
    fn default() -> Self {
        Output { pictures: Vec::new(), view: default_view(), frames: true }
    }
}

fn default_view() -> String {
    "xz".into()
}

fn default_true() -> bool {
    true
}

/// Why a scene was refused.
#[derive(Debug)]
pub struct SceneError(pub String);

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SceneError {}

fn refuse<T>(message: impl Into<String>) -> Result<T, SceneError> {
    Err(SceneError(message.into()))
}

const SIDES: [&str; 6] = ["-x", "+x", "-y", "+y", "bottom", "top"];

impl Scene {
    /// Reads and checks a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| SceneError(format!("{}: {e}", path.display())))?;
        Scene::parse(&text).map_err(|e| SceneError(format!("{}: {e}", path.display())))
    }

    /// Parses and checks a scene.
    pub fn parse(text: &str) -> Result<Scene, SceneError> {
        let scene: Scene = toml::from_str(text).map_err(|e| SceneError(e.to_string()))?;
        scene.check()?;
        Ok(scene)
    }

    /// Refuses what cannot be simulated as written.
    pub fn check(&self) -> Result<(), SceneError> {
        let positive = |what: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                refuse(format!("{what} must be positive, got {v}"))
            }
        };
        positive("duration", self.duration)?;
        positive("density", self.density)?;
        if self.frames == 0 {
            return refuse("frames must be at least 1");
        }
        if !(self.courant > 0.0 && self.courant <= 1.0) {
            return refuse(format!("courant must be in (0, 1], got {}", self.courant));
        }
        match (self.resolution.spacing, self.resolution.particles) {
            (Some(s), None) => positive("resolution.spacing", s)?,
            (None, Some(n)) if n > 0 => {}
            _ => return refuse("resolution needs exactly one of `spacing` (m) or `particles` (a count above 0)"),
        }
        if !["octree", "grid", "auto"].contains(&self.search.algorithm.as_str()) {
            return refuse(format!(
                "search.algorithm must be one of octree, grid, auto; got {:?}",
                self.search.algorithm
            ));
        }
        if !(self.search.skin.is_finite() && self.search.skin >= 0.0) {
            return refuse(format!("search.skin must be at least 0, got {}", self.search.skin));
        }
        if !["xz", "yz"].contains(&self.output.view.as_str()) {
            return refuse(format!("output.view must be xz or yz, got {:?}", self.output.view));
        }
        if let Some(&f) = self.output.pictures.iter().find(|&&f| f > self.frames) {
            return refuse(format!("output.pictures lists frame {f}, but the scene has frames 0 to {}", self.frames));
        }
        if self.fluid.is_empty() && self.effects.inflow.is_none() {
            return refuse("the scene has no fluid: add a [[fluid]] block or an inflow effect");
        }
        for f in &self.fluid {
            match f {
                FluidShape::Box { min, max } => check_box("fluid box", min, max)?,
                FluidShape::Sphere { radius, .. } => positive("fluid sphere radius", *radius)?,
                FluidShape::Gas { min, max, fraction, speed, .. } => {
                    check_box("fluid gas", min, max)?;
                    if !(*fraction > 0.0 && *fraction <= 1.0) {
                        return refuse(format!("fluid gas fraction must be in (0, 1], got {fraction}"));
                    }
                    if !(speed.is_finite() && *speed >= 0.0) {
                        return refuse(format!("fluid gas speed must be at least 0, got {speed}"));
                    }
                }
            }
        }
        let mut names: Vec<&str> = Vec::new();
        for w in &self.wall {
            if names.contains(&w.name()) {
                return refuse(format!("two walls are named {:?}", w.name()));
            }
            names.push(w.name());
            match w {
                WallShape::Container { min, max, layers, open, .. } => {
                    check_box("wall container", min, max)?;
                    if *layers == 0 {
                        return refuse("wall container layers must be at least 1");
                    }
                    if let Some(side) = open.iter().find(|s| !SIDES.contains(&s.as_str())) {
                        return refuse(format!("unknown open side {side:?}: valid sides are {}", SIDES.join(", ")));
                    }
                }
                WallShape::Solid { min, max, .. } => check_box("wall solid", min, max)?,
            }
        }
        let e = &self.effects;
        let listed = [
            e.gravity.is_some(),
            e.pressure.is_some(),
            e.viscosity.is_some(),
            e.surface_tension.is_some(),
            e.density_diffusion.is_some(),
            e.wall_boundary.is_some(),
            e.inflow.is_some(),
            e.moving_walls.is_some(),
            e.periodic_box.is_some(),
        ];
        if !listed.iter().any(|&l| l) {
            return refuse("no effect is listed: add at least one [effects.<name>] table");
        }
        if let Some(g) = &e.gravity {
            if g.acceleration.iter().any(|v| !v.is_finite()) || g.acceleration == [0.0; 3] {
                return refuse("gravity acceleration must be finite and not zero (leave the effect out instead)");
            }
        }
        if let Some(p) = &e.pressure {
            positive("pressure sound_speed", p.sound_speed)?;
        }
        if let Some(v) = &e.viscosity {
            positive("viscosity dynamic (leave the effect out for none)", v.dynamic)?;
        }
        if let Some(s) = &e.surface_tension {
            positive("surface_tension cohesion (leave the effect out for none)", s.cohesion)?;
        }
        if let Some(d) = &e.density_diffusion {
            positive("density_diffusion delta (leave the effect out for none)", d.delta)?;
            if e.pressure.is_none() {
                return refuse(
                    "density_diffusion needs the pressure effect (it smooths the density that sets pressure)",
                );
            }
        }
        match (&e.wall_boundary, self.wall.is_empty()) {
            (Some(_), true) => return refuse("wall_boundary is listed but the scene has no [[wall]]"),
            (None, false) => return refuse("the scene has walls: list [effects.wall_boundary] to make them act"),
            (Some(_), false) if e.pressure.is_none() => {
                return refuse("wall_boundary needs the pressure effect: walls hold the fluid back by pressure")
            }
            _ => {}
        }
        if let Some(i) = &e.inflow {
            let axes: Vec<usize> = (0..3).filter(|&k| i.velocity[k] != 0.0).collect();
            if axes.len() != 1 || !i.velocity[axes[0]].is_finite() {
                return refuse("inflow velocity must be finite and along one axis, e.g. [1.0, 0.0, 0.0]");
            }
            let a = axes[0];
            if (0..3).any(|k| k != a && i.max[k].partial_cmp(&i.min[k]) != Some(std::cmp::Ordering::Greater)) {
                return refuse("inflow gate min..max must span the two axes across the flow");
            }
            if !(i.start >= 0.0 && i.stop > i.start) {
                return refuse("inflow needs 0 <= start < stop");
            }
        }
        if let Some(m) = &e.moving_walls {
            if m.bodies.is_empty() {
                return refuse("moving_walls lists no body");
            }
            for b in &m.bodies {
                if !names.contains(&b.as_str()) {
                    return refuse(format!("moving_walls names {b:?}, but the walls are: {}", names.join(", ")));
                }
            }
            if m.velocity == [0.0; 3] || m.velocity.iter().any(|v| !v.is_finite()) {
                return refuse("moving_walls velocity must be finite and not zero");
            }
            if !(m.start >= 0.0 && m.stop > m.start) {
                return refuse("moving_walls needs 0 <= start < stop");
            }
        }
        if let Some(b) = &e.periodic_box {
            if !b.periodic.iter().any(|&p| p) {
                return refuse("periodic_box has no periodic axis (leave the effect out instead)");
            }
            for k in 0..3 {
                if b.periodic[k] {
                    positive("periodic_box length", b.lengths[k])?;
                }
            }
        }
        let pair_effect = e.pressure.is_some() || e.viscosity.is_some() || e.surface_tension.is_some();
        if !pair_effect && e.gravity.is_none() && e.moving_walls.is_none() && e.inflow.is_none() {
            return refuse("nothing moves: list gravity, pressure, viscosity, surface_tension, inflow or moving_walls");
        }
        Ok(())
    }
}

fn check_box(what: &str, min: &[f64; 3], max: &[f64; 3]) -> Result<(), SceneError> {
    if (0..3).all(|k| min[k].is_finite() && max[k].is_finite() && max[k] > min[k]) {
        Ok(())
    } else {
        refuse(format!("{what}: max must exceed min on every axis, got min {min:?} max {max:?}"))
    }
}
