//! Initial particles of a scene on the lattice of the spacing.

use crate::scene::{FluidShape, Scene, WallShape};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// The particles a scene starts with: fluid first, then walls.
#[derive(Debug, Clone, Default)]
pub struct Particles {
    pub x: Vec<[f64; 3]>,
    pub v: Vec<[f64; 3]>,
    /// Wall body of each wall particle (index into `Scene::wall`); fluid particles hold `FLUID`.
    pub body: Vec<u16>,
    /// Free-surface height of the fluid block each fluid particle started in (for a
    /// hydrostatic start).
    pub surface: Vec<f64>,
}

/// `body` of a fluid particle.
pub const FLUID: u16 = u16::MAX;

impl Particles {
    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    pub fn fluid_count(&self) -> usize {
        self.body.iter().filter(|&&b| b == FLUID).count()
    }

    fn push(&mut self, x: [f64; 3], v: [f64; 3], body: u16, surface: f64) {
        self.x.push(x);
        self.v.push(v);
        self.body.push(body);
        self.surface.push(surface);
    }
}

/// Lattice sites `min + (i + 0.5) dx` inside `min..max` along one axis.
fn sites(min: f64, max: f64, dx: f64) -> impl Iterator<Item = f64> {
    let n = ((max - min) / dx).round().max(1.0) as i64;
    (0..n).map(move |i| min + (i as f64 + 0.5) * dx)
}

/// The particles of `scene` at spacing `dx`.
pub fn build(scene: &Scene, dx: f64) -> Particles {
    let mut p = Particles::default();
    for shape in &scene.fluid {
        match shape {
            FluidShape::Box { min, max } => {
                for x in sites(min[0], max[0], dx) {
                    for y in sites(min[1], max[1], dx) {
                        for z in sites(min[2], max[2], dx) {
                            p.push([x, y, z], [0.0; 3], FLUID, max[2]);
                        }
                    }
                }
            }
            FluidShape::Sphere { center, radius } => {
                let (lo, hi) = (center.map(|c| c - radius), center.map(|c| c + radius));
                for x in sites(lo[0], hi[0], dx) {
                    for y in sites(lo[1], hi[1], dx) {
                        for z in sites(lo[2], hi[2], dx) {
                            let d2 = (x - center[0]).powi(2) + (y - center[1]).powi(2) + (z - center[2]).powi(2);
                            if d2 <= radius * radius {
                                p.push([x, y, z], [0.0; 3], FLUID, hi[2]);
                            }
                        }
                    }
                }
            }
            FluidShape::Gas { min, max, fraction, speed, seed } => {
                let mut rng = StdRng::seed_from_u64(*seed);
                let mut rand = move || rng.random::<f64>();
                let volume: f64 = (0..3).map(|k| max[k] - min[k]).product();
                let count = (fraction * volume / dx.powi(3)).round() as usize;
                for _ in 0..count {
                    let x = [0, 1, 2].map(|k| min[k] + rand() * (max[k] - min[k]));
                    // A uniformly random direction.
                    let (u, phi) = (2.0 * rand() - 1.0, std::f64::consts::TAU * rand());
                    let s = (1.0 - u * u).sqrt();
                    let v = [speed * s * phi.cos(), speed * s * phi.sin(), speed * u];
                    p.push(x, v, FLUID, max[2]);
                }
            }
        }
    }
    for (b, shape) in scene.wall.iter().enumerate() {
        let body = b as u16;
        match shape {
            WallShape::Container { min, max, layers, open, .. } => {
                let pad = *layers as f64 * dx;
                let is_open = |side: &str| open.iter().any(|s| s == side);
                // The lattice of the inner box extended by `layers` sites on every side.
                let outer_min = min.map(|m| m - pad);
                let outer_max = max.map(|m| m + pad);
                for x in sites(outer_min[0], outer_max[0], dx) {
                    for y in sites(outer_min[1], outer_max[1], dx) {
                        for z in sites(outer_min[2], outer_max[2], dx) {
                            let c = [x, y, z];
                            let inside = (0..3).all(|k| c[k] > min[k] && c[k] < max[k]);
                            if inside {
                                continue;
                            }
                            // A site beyond an open side belongs to no wall.
                            let beyond = [
                                ("-x", c[0] < min[0]),
                                ("+x", c[0] > max[0]),
                                ("-y", c[1] < min[1]),
                                ("+y", c[1] > max[1]),
                                ("bottom", c[2] < min[2]),
                                ("top", c[2] > max[2]),
                            ];
                            if beyond.iter().any(|&(side, out)| out && is_open(side)) {
                                continue;
                            }
                            p.push(c, [0.0; 3], body, 0.0);
                        }
                    }
                }
            }
            WallShape::Solid { min, max, .. } => {
                for x in sites(min[0], max[0], dx) {
                    for y in sites(min[1], max[1], dx) {
                        for z in sites(min[2], max[2], dx) {
                            p.push([x, y, z], [0.0; 3], body, 0.0);
                        }
                    }
                }
            }
        }
    }
    p
}

/// The spacing the scene asks for: given, or the one whose particle count (fluid and walls at
/// the start) is closest to the requested count.
pub fn spacing(scene: &Scene) -> f64 {
    if let Some(dx) = scene.resolution.spacing {
        return dx;
    }
    let target = scene.resolution.particles.expect("checked: spacing or particles") as f64;
    // Counts fall roughly as dx^-3: bisect on log(dx), then keep the closest of the neighbours.
    let count = |dx: f64| build(scene, dx).len() as f64;
    // Start coarse (a tenth of the largest extent) and halve until the count is reached, so
    // that no trial builds more than about 8 times the requested particles.
    let extent = scene_extent(scene);
    let mut hi = extent / 10.0;
    while count(hi) > target {
        hi *= 2.0;
    }
    let mut lo = hi;
    while count(lo) < target {
        hi = lo;
        lo /= 2.0;
    }
    for _ in 0..40 {
        let mid = (lo * hi).sqrt();
        if count(mid) > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    if (count(lo) - target).abs() < (count(hi) - target).abs() {
        lo
    } else {
        hi
    }
}

/// The largest extent of the scene's shapes along an axis.
fn scene_extent(scene: &Scene) -> f64 {
    let boxes = scene.fluid.iter().map(|f| match f {
        FluidShape::Box { min, max } | FluidShape::Gas { min, max, .. } => (*min, *max),
        FluidShape::Sphere { center, radius } => (center.map(|c| c - radius), center.map(|c| c + radius)),
    });
    let walls = scene.wall.iter().map(|w| match w {
        WallShape::Container { min, max, .. } | WallShape::Solid { min, max, .. } => (*min, *max),
    });
    boxes.chain(walls).map(|(lo, hi)| (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max)).fold(1e-3, f64::max)
}
