//! From positions to leaves: wrapping on periodic axes, leaf coordinates, the stencil reach.
//!
//! Every algorithm (octree, grid, brute force) starts from the same `Binning`, so they all test
//! the same wrapped positions with the same shift vectors and agree to the last bit.

use crate::error::{Error, MAX_CUTOFF, MIN_CUTOFF};
use crate::geometry::simulation_box::{Basis, SimulationBox};
use crate::memory::{resize_exact, vec_bytes};
use rayon::prelude::*;

/// Leaves are enlarged by this relative amount (plus an absolute amount proportional to the
/// coordinate scale, see `LEAF_MARGIN_ABSOLUTE`) so that rounding in the fractional transform can
/// never put two points closer than the cutoff more than one leaf apart.
const LEAF_MARGIN_RELATIVE: f64 = 1e-9;
const LEAF_MARGIN_ABSOLUTE: f64 = 1e-12;
/// Largest `Options::leaf_divisions`.
pub const MAX_LEAF_DIVISIONS: u32 = 4;
/// Leaf coordinates are `u32` and octree depth at most 31.
pub(crate) const MAX_LEAVES_PER_AXIS: f64 = (1u64 << 31) as f64;
/// Points further than this many periods from the box are refused (image counts are i32).
const MAX_IMAGE: f64 = 1e9;
/// Refuse systems that would visit more periodic images than this per leaf.
const MAX_STENCIL: f64 = 1e6;

/// Points per parallel chunk of the binning.
const PARALLEL_CHUNK: usize = 4096;

/// A binned point: wrapped position, leaf coordinates, image.
type Binned = ([f64; 3], [u32; 3], [i32; 3]);

/// `x.floor()` without the call into libm that baseline x86-64 makes (its `roundsd` needs
/// SSE4.1): 5% of a sparse search's time went there. Floats from 2^52 up are integers; -0.0
/// gives 0.0.
#[inline(always)]
pub(crate) fn floor(x: f64) -> f64 {
    if x.abs() >= 4503599627370496.0 {
        return x;
    }
    let t = x as i64 as f64;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

/// The wrapped position, leaf coordinates and image of one point, or the periods it lies from
/// the box when that is more than `MAX_IMAGE`.
#[inline(always)]
fn bin_point(p: &[f64; 3], basis: &Basis, dims: [u32; 3], lowest: [f64; 3], leaf_side: f64) -> Result<Binned, f64> {
    let mut s = basis.fractional(*p);
    let mut image = [0i32; 3];
    let mut c = [0u32; 3];
    for k in 0..3 {
        let cell = if basis.periodic[k] {
            // Most points lie in the primary cell: no period to remove (the floor, its checks
            // and casts took half of the binning).
            if !(0.0..1.0).contains(&s[k]) {
                let n = floor(s[k]);
                if n.abs() > MAX_IMAGE {
                    return Err(n);
                }
                image[k] = n as i32;
                s[k] -= n;
            }
            s[k] * dims[k] as f64
        } else {
            (s[k] - lowest[k]) / leaf_side
        };
        // Clamping only moves points that rounding put a hair outside their leaf (the cast
        // truncates, which is the floor from 0 up).
        c[k] = (cell.max(0.0) as u32).min(dims[k] - 1);
    }
    let x = if image == [0; 3] {
        *p
    } else {
        let v = basis.shift_vector(image);
        [p[0] - v[0], p[1] - v[1], p[2] - v[2]]
    };
    Ok((x, c, image))
}

/// Positions prepared for a search.
#[derive(Debug, Default)]
pub(crate) struct Binning {
    pub basis: Option<Basis>,
    /// Leaves along each axis (on periodic axes they tile the period exactly).
    pub dims: [u32; 3],
    /// How many leaves apart two points closer than the cutoff can be, per axis.
    pub reach: [i32; 3],
    /// Positions with whole cell vectors removed on periodic axes: x' = x - image . rows.
    pub wrapped: Vec<[f64; 3]>,
    /// The whole cell vectors removed from each point; empty when no axis is periodic or no
    /// point lay outside the box (then every image is zero, and no pair's shift reads it).
    pub image: Vec<[i32; 3]>,
    /// Leaf coordinates of each point.
    pub coords: Vec<[u32; 3]>,
    pub cutoff2: f64,
    pub inclusive: bool,
    /// Leaf offsets within reach that are positive in lexicographic order: meeting each image
    /// pair (i, j, S) / (j, i, -S) from exactly one side.
    pub half_stencil: Vec<[i32; 3]>,
    /// The width of a leaf along each axis, in the units distances take: a displacement of
    /// length r moves a point by at most r / leaf_width[k] leaves along axis k.
    pub leaf_width: [f64; 3],
    /// Where leaf 0 begins along each axis, as a distance from the plane s_k = 0 (the lowest
    /// point on open axes, 0 on periodic ones): leaf c spans origin + [c, c + 1) leaf_width.
    pub origin: [f64; 3],
}

impl Binning {
    /// Validates the input and bins it into leaves of side `cutoff / divisions`. On periodic
    /// axes the leaf count is a multiple of `tile` (a power of two; 1 for any count), so that
    /// cells of `tile` leaves per side tile the period exactly; the caller checks that the
    /// period holds `tile` leaves. On error `self` may be partly overwritten, but it is private
    /// scratch: nothing the caller sees has changed.
    #[allow(clippy::too_many_arguments)]
    pub fn prepare(
        &mut self,
        points: &[[f64; 3]],
        simbox: &SimulationBox,
        cutoff: f64,
        inclusive: bool,
        divisions: u32,
        tile: u32,
        parallel: bool,
    ) -> Result<(), Error> {
        validate_cutoff(points.len(), cutoff)?;
        if !(1..=MAX_LEAF_DIVISIONS).contains(&divisions) {
            return Err(Error::InvalidLeafDivisions(divisions));
        }
        let basis = Basis::new(simbox)?;
        let periodic = basis.periodic;

        // One pass: the points are finite, their coordinate scale, and the extent of open axes
        // (measured from the lowest point).
        let Extent { lowest, highest, scale } = extent(points, &basis, parallel)?;
        // The reach of the cutoff; leaves are a `divisions`-th of it.
        let reach_side = cutoff * (1.0 + LEAF_MARGIN_RELATIVE) + LEAF_MARGIN_ABSOLUTE * scale;
        let leaf_side = reach_side / divisions as f64;

        let mut dims = [1u32; 3];
        let mut reach = [divisions as i32; 3];
        let mut stencil = 1.0;
        for k in 0..3 {
            let leaves = if periodic[k] {
                let tile = tile as f64;
                (basis.face_distance[k] / (leaf_side * tile)).floor().max(1.0) * tile
            } else if points.is_empty() {
                1.0
            } else {
                ((highest[k] - lowest[k]) / leaf_side).floor() + 1.0
            };
            if leaves.is_nan() || leaves >= MAX_LEAVES_PER_AXIS {
                // The cutoff whose leaves would fit: the extent over the leaf budget.
                let min_cutoff = (leaves * reach_side) / (MAX_LEAVES_PER_AXIS - 1.0);
                return Err(Error::ExtentTooLarge { axis: k, leaves, min_cutoff });
            }
            dims[k] = leaves as u32;
            if periodic[k] {
                // Leaves are at least `leaf_side` wide unless the box is narrower than the cutoff,
                // where one leaf spans the box and several images must be visited.
                let width = basis.face_distance[k] / leaves;
                reach[k] = (reach_side / width).ceil().clamp(1.0, 1e9) as i32;
            }
            stencil *= (2 * reach[k] + 1) as f64;
        }
        if stencil > MAX_STENCIL {
            return Err(Error::TooManyImages { images: stencil });
        }

        let any_periodic = periodic.iter().any(|&p| p);
        let n = points.len();
        resize_exact(&mut self.wrapped, n, [0.0; 3]);
        resize_exact(&mut self.coords, n, [0; 3]);
        resize_exact(&mut self.image, if any_periodic { n } else { 0 }, [0; 3]);
        let leaf_of = |p: &[f64; 3]| bin_point(p, &basis, dims, lowest, leaf_side);
        // Whether any point was wrapped, besides the columns.
        let fill = |points: &[[f64; 3]], wrapped: &mut [[f64; 3]], coords: &mut [[u32; 3]], image: &mut [[i32; 3]]| {
            let mut any = 0;
            for (k, p) in points.iter().enumerate() {
                let (x, c, i) = leaf_of(p)?;
                wrapped[k] = x;
                coords[k] = c;
                if !image.is_empty() {
                    image[k] = i;
                    any |= i[0] | i[1] | i[2];
                }
            }
            Ok::<bool, f64>(any != 0)
        };
        let outcome = if parallel && n >= 4 * PARALLEL_CHUNK {
            // Chunks of points on the threads of the current pool.
            let mut image: Vec<&mut [[i32; 3]]> = if any_periodic {
                self.image.chunks_mut(PARALLEL_CHUNK).collect()
            } else {
                (0..n.div_ceil(PARALLEL_CHUNK)).map(|_| &mut [][..]).collect()
            };
            points
                .par_chunks(PARALLEL_CHUNK)
                .zip(self.wrapped.par_chunks_mut(PARALLEL_CHUNK))
                .zip(self.coords.par_chunks_mut(PARALLEL_CHUNK))
                .zip(image.par_iter_mut())
                .map(|(((p, w), c), i)| fill(p, w, c, i))
                .try_reduce(|| false, |a, b| Ok(a | b))
        } else {
            fill(points, &mut self.wrapped, &mut self.coords, &mut self.image)
        };
        if outcome == Ok(false) {
            self.image.clear();
        }
        if outcome.is_err() {
            // The first failing point of the whole input, whichever chunk failed first.
            let (index, images) =
                points.iter().enumerate().find_map(|(k, p)| leaf_of(p).err().map(|n| (k, n))).expect("a failing point");
            return Err(Error::FarOutsideBox { index, images });
        }
        self.half_stencil.clear();
        for dx in -reach[0]..=reach[0] {
            for dy in -reach[1]..=reach[1] {
                for dz in -reach[2]..=reach[2] {
                    if [dx, dy, dz] > [0, 0, 0] {
                        self.half_stencil.push([dx, dy, dz]);
                    }
                }
            }
        }
        self.dims = dims;
        self.reach = reach;
        // Fractional coordinates move by at most r / face_distance (1 on open axes).
        self.leaf_width =
            [0, 1, 2].map(|k| if periodic[k] { basis.face_distance[k] / dims[k] as f64 } else { leaf_side });
        self.origin = [0, 1, 2].map(|k| if periodic[k] { 0.0 } else { lowest[k] });
        self.cutoff2 = cutoff * cutoff;
        self.inclusive = inclusive;
        self.basis = Some(basis);
        Ok(())
    }

    /// Merges the leaves by `levels`: 2^levels leaves per side become one (the last along an
    /// axis may hold fewer), for leaves that would hold too few points. Only with a reach of one
    /// leaf: merged leaves are at least as wide, so pairs within the cutoff stay within one leaf.
    pub fn coarsen(&mut self, levels: usize) {
        debug_assert!(self.reach == [1; 3]);
        for c in &mut self.coords {
            *c = c.map(|v| v >> levels);
        }
        self.dims = self.dims.map(|d| d.div_ceil(1 << levels));
        self.leaf_width = self.leaf_width.map(|w| w * (1u64 << levels) as f64);
    }

    /// The width of the narrowest axis of the leaves, in cutoffs.
    pub fn narrowest_leaf(&self) -> f64 {
        self.leaf_width.iter().fold(f64::INFINITY, |w, &l| w.min(l)) / self.squared_limit().sqrt()
    }

    pub fn basis(&self) -> &Basis {
        self.basis.as_ref().expect("prepare succeeded")
    }

    /// The largest squared distance that passes the cutoff test: cutoff^2 when inclusive, the
    /// float just below it when strict (d^2 < c^2 and d^2 <= prev(c^2) agree on every float).
    #[inline]
    pub fn squared_limit(&self) -> f64 {
        squared_limit(self.cutoff2, self.inclusive)
    }

    /// The image of point `i` (zero where there are none).
    #[inline(always)]
    pub fn image(&self, i: usize) -> [i32; 3] {
        self.image.get(i).copied().unwrap_or([0; 3])
    }

    /// Whether a squared distance passes the cutoff test.
    #[inline(always)]
    pub fn accepts(&self, d2: f64) -> bool {
        d2 <= self.squared_limit()
    }

    /// Bytes held by the per-point arrays.
    pub fn bytes(&self) -> usize {
        vec_bytes(&self.wrapped) + vec_bytes(&self.image) + vec_bytes(&self.coords) + vec_bytes(&self.half_stencil)
    }

    /// Every offset within reach but (0, 0, 0), as the paper's per-point search visits them.
    pub fn full_stencil(&self) -> impl Iterator<Item = [i32; 3]> + '_ {
        self.half_stencil.iter().flat_map(|&d| [[-d[0], -d[1], -d[2]], d])
    }

    /// The leaf reached from `coord` by `offset`, with the leaf-level shift, or None when it
    /// falls outside an open axis.
    #[inline]
    pub fn offset_leaf(&self, coord: [u32; 3], offset: [i32; 3]) -> Option<([u32; 3], [i32; 3])> {
        self.offset_leaf_in(self.dims, coord, offset)
    }

    /// [`offset_leaf`](Self::offset_leaf) among cells of `dims` per axis that tile the period
    /// (the cells of one level of the octree).
    #[inline]
    pub fn offset_leaf_in(&self, dims: [u32; 3], coord: [u32; 3], offset: [i32; 3]) -> Option<([u32; 3], [i32; 3])> {
        let periodic = self.basis().periodic;
        let mut target = [0u32; 3];
        let mut shift = [0i32; 3];
        for k in 0..3 {
            let m = dims[k] as i64;
            let t = coord[k] as i64 + offset[k] as i64;
            if periodic[k] {
                let q = t.div_euclid(m);
                shift[k] = q as i32;
                target[k] = (t - q * m) as u32;
            } else if t < 0 || t >= m {
                return None;
            } else {
                target[k] = t as u32;
            }
        }
        Some((target, shift))
    }
}

/// The largest squared distance passing the cutoff test for `cutoff2` = cutoff^2.
#[inline]
pub(crate) fn squared_limit(cutoff2: f64, inclusive: bool) -> f64 {
    if inclusive {
        cutoff2
    } else {
        cutoff2.next_down()
    }
}

/// The checks of every search: a finite positive cutoff whose square is a normal double, a
/// point count the indices address, finite coordinates.
pub(crate) fn validate(points: &[[f64; 3]], cutoff: f64) -> Result<(), Error> {
    validate_cutoff(points.len(), cutoff)?;
    first_non_finite(points)
}

/// The cutoff, and the number of points, without reading the points.
fn validate_cutoff(points: usize, cutoff: f64) -> Result<(), Error> {
    if !(cutoff.is_finite() && cutoff > 0.0) {
        return Err(Error::InvalidCutoff(cutoff));
    }
    if !(MIN_CUTOFF..=MAX_CUTOFF).contains(&cutoff) {
        return Err(Error::CutoffOutOfRange(cutoff));
    }
    if points >= u32::MAX as usize {
        return Err(Error::TooManyPoints(points));
    }
    Ok(())
}

/// What the binning reads from the points before it bins them.
struct Extent {
    /// The lowest and highest fractional coordinate along each open axis (infinite on
    /// periodic ones).
    lowest: [f64; 3],
    highest: [f64; 3],
    /// [`Basis::coordinate_scale`].
    scale: f64,
}

/// One set of `extent`'s running values, per axis: the lowest and highest fractional
/// coordinate, the largest magnitude, and a sum of 0 * x that only a coordinate that is not
/// finite makes NaN.
#[derive(Clone, Copy)]
struct Running {
    lowest: [f64; 3],
    highest: [f64; 3],
    largest: [f64; 3],
    finite: [f64; 3],
}

impl Running {
    const START: Running =
        Running { lowest: [f64::INFINITY; 3], highest: [f64::NEG_INFINITY; 3], largest: [0.0; 3], finite: [0.0; 3] };

    /// Plain compares (`minsd`, `maxsd`), not `f64::min`'s NaN handling: a NaN is caught by
    /// `finite` instead.
    #[inline(always)]
    fn add(&mut self, p: &[f64; 3], s: Option<[f64; 3]>) {
        for k in 0..3 {
            self.finite[k] += 0.0 * p[k];
            let m = p[k].abs();
            self.largest[k] = if m > self.largest[k] { m } else { self.largest[k] };
            if let Some(s) = s {
                self.lowest[k] = if s[k] < self.lowest[k] { s[k] } else { self.lowest[k] };
                self.highest[k] = if s[k] > self.highest[k] { s[k] } else { self.highest[k] };
            }
        }
    }

    fn join(self, o: Running) -> Running {
        let pick = |a: [f64; 3], b: [f64; 3], f: fn(f64, f64) -> f64| [0, 1, 2].map(|k| f(a[k], b[k]));
        Running {
            lowest: pick(self.lowest, o.lowest, f64::min),
            highest: pick(self.highest, o.highest, f64::max),
            largest: pick(self.largest, o.largest, f64::max),
            finite: pick(self.finite, o.finite, |a, b| a + b),
        }
    }
}

/// The extent of the points on the open axes of `basis` and their coordinate scale, in one
/// pass, or the error of the first coordinate that is not finite. Four sets of running values
/// kept in registers: a single running maximum is a chain of dependent instructions (the
/// three passes this replaced took a tenth of a sparse search). `parallel`: in chunks on the
/// threads of the current pool, joined after (minima and maxima: the same values in any order).
fn extent(points: &[[f64; 3]], basis: &Basis, parallel: bool) -> Result<Extent, Error> {
    let run = |points: &[[f64; 3]]| {
        if basis.periodic.contains(&false) {
            running::<true>(points, basis)
        } else {
            running::<false>(points, basis)
        }
    };
    let all = if parallel && points.len() >= 4 * PARALLEL_CHUNK {
        points.par_chunks(PARALLEL_CHUNK).map(run).reduce(|| Running::START, Running::join)
    } else {
        run(points)
    };
    if all.finite.iter().any(|f| f.is_nan()) {
        first_non_finite(points)?;
    }
    let rows = (0..3).filter(|&k| basis.periodic[k]).flat_map(|k| basis.rows[k]);
    let scale = rows.fold(all.largest.iter().fold(0.0f64, |m, &v| m.max(v)), |m, v| m.max(v.abs()));
    // Periodic axes keep infinite bounds: only open ones are measured.
    let open = |v: [f64; 3], none: f64| [0, 1, 2].map(|k| if basis.periodic[k] { none } else { v[k] });
    Ok(Extent { lowest: open(all.lowest, f64::INFINITY), highest: open(all.highest, f64::NEG_INFINITY), scale })
}

/// `extent`'s running values over the points, with the fractional coordinates when `OPEN`
/// (some axis is open). Four points at a time into four sets.
fn running<const OPEN: bool>(points: &[[f64; 3]], basis: &Basis) -> Running {
    let fractional = |p: &[f64; 3]| OPEN.then(|| basis.fractional(*p));
    let [mut r0, mut r1, mut r2, mut r3] = [Running::START; 4];
    let chunks = points.chunks_exact(4);
    for p in chunks.remainder() {
        r0.add(p, fractional(p));
    }
    for four in chunks {
        r0.add(&four[0], fractional(&four[0]));
        r1.add(&four[1], fractional(&four[1]));
        r2.add(&four[2], fractional(&four[2]));
        r3.add(&four[3], fractional(&four[3]));
    }
    r0.join(r1).join(r2.join(r3))
}

/// The error of the first coordinate that is not finite, if any.
fn first_non_finite(points: &[[f64; 3]]) -> Result<(), Error> {
    for (index, p) in points.iter().enumerate() {
        for (axis, &value) in p.iter().enumerate() {
            if !value.is_finite() {
                return Err(Error::NonFinitePosition { index, axis, value });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{extent, floor, Basis, SimulationBox};
    use crate::error::Error;

    /// The extent measured in chunks on 2 and 3 threads is the one pass's, bit for bit, in
    /// open, mixed and periodic boxes; and a coordinate that is not finite, anywhere in the
    /// points, gives the one pass's error (the first such coordinate).
    #[test]
    fn extent_in_chunks_is_the_one_pass() {
        let mut random = crate::test_random::unit_random(3);
        let mut points: Vec<[f64; 3]> = (0..50_000).map(|_| [0; 3].map(|_| (random() - 0.3) * 40.0)).collect();
        let rows = [[30.0, 0.0, 0.0], [4.0, 30.0, 0.0], [0.0, -3.0, 30.0]];
        let bits = |e: &super::Extent| (e.lowest.map(f64::to_bits), e.highest.map(f64::to_bits), e.scale.to_bits());
        for periodic in [[false; 3], [true, false, true], [true; 3]] {
            let basis = Basis::new(&SimulationBox::new(rows, periodic)).expect("a box");
            let want = extent(&points, &basis, false).expect("finite points");
            for threads in [2, 3] {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a pool");
                let got = pool.install(|| extent(&points, &basis, true)).expect("finite points");
                assert_eq!(bits(&got), bits(&want), "{periodic:?} on {threads} threads");
            }
        }
        points[31_000][2] = f64::INFINITY;
        points[45_000][0] = f64::NAN;
        let basis = Basis::new(&SimulationBox::open()).expect("a box");
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().expect("a pool");
        match pool.install(|| extent(&points, &basis, true)) {
            Err(Error::NonFinitePosition { index: 31_000, axis: 2, .. }) => {}
            Err(e) => panic!("the first coordinate that is not finite, not {e}"),
            Ok(_) => panic!("the first coordinate that is not finite, not an extent"),
        }
    }

    #[test]
    fn floor_is_the_floor_of_libm() {
        let mut values = vec![0.0, -0.0, 0.5, -0.5, 1.0, -1.0, 1e-300, -1e-300, 2.5e15, -2.5e15, 1e30, -1e30];
        values.extend([4503599627370495.5, -4503599627370495.5, 4503599627370496.0, 9.3e18, -9.3e18]);
        let mut next = crate::test_random::random_states(99);
        for _ in 0..10_000 {
            let state = next();
            let unit = (state >> 11) as f64 / (1u64 << 53) as f64;
            values.push((unit - 0.5) * 10f64.powi((state % 40) as i32 - 20));
            values.push(f64::from_bits(state >> 2));
        }
        for x in values.into_iter().filter(|x| x.is_finite()) {
            // Equal as numbers: -0.0 gives 0.0, which no caller tells apart.
            assert_eq!(floor(x), x.floor(), "{x:e}");
        }
    }
}
