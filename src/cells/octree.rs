//! The octree of the paper's Algorithm 1: a cube of 2^D leaves, all leaves at one depth, inner
//! nodes created only where points are.
//!
//! Every node is an array of 8 `u32`. Nodes above the lowest level hold child node ids; the
//! lowest inner nodes hold one entry per child leaf (the paper's `hoc`): whatever the search
//! stores there (the head of a point chain, or a leaf number). `EMPTY` marks an absent child.

use crate::cells::adjacency::{adjacent_leaf, direction_block, MAX_DEPTH, POS, UPPER};
use crate::cells::faces::{for_each_bit, Entries, StencilFaces};
use crate::cells::levels::CoarseCells;
use crate::cells::morton::{morton_coord, MortonSort};
use crate::cells::sorted_points::{collect_half_neighbors, LeafSet, SortedPoints};
use crate::cells::EMPTY;
use crate::geometry::binning::Binning;
use crate::memory::{resize_exact, vec_bytes};
use std::ops::ControlFlow;

/// Where a leaf sits in the tree: the node at each level and the child position taken.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LeafPath {
    /// `stack[d]` is the node at level d (0 = lowest inner node, depth-1 = root).
    pub stack: [u32; MAX_DEPTH],
    /// `index[d]` is the child position taken below `stack[d]`.
    pub index: [u8; MAX_DEPTH],
}

impl LeafPath {
    /// The lowest inner node and the leaf's entry in it.
    #[inline]
    pub fn slot(&self) -> (u32, u8) {
        (self.stack[0], self.index[0])
    }
}

#[derive(Debug, Default)]
pub(crate) struct Octree {
    /// Levels of inner nodes; the cube has 2^depth leaves per side.
    depth: usize,
    nodes: Vec<[u32; 8]>,
}

/// Levels of the smallest cube of side 2^n leaves (n >= 1) that covers `dims` leaves.
pub(crate) fn cube_depth(dims: [u32; 3]) -> usize {
    let largest = dims.iter().copied().max().unwrap_or(1).max(2);
    let depth = (u32::BITS - (largest - 1).leading_zeros()) as usize;
    debug_assert!(depth <= MAX_DEPTH && (1u64 << depth) >= largest as u64);
    depth
}

/// Child position of leaf coordinates at level d (bit 0 = x, 1 = y, 2 = z).
#[inline(always)]
fn child_position(coord: [u32; 3], level: usize) -> u8 {
    ((coord[0] >> level & 1) | (coord[1] >> level & 1) << 1 | (coord[2] >> level & 1) << 2) as u8
}

impl Octree {
    /// Step (1): the smallest cube of side 2^n leaves (n >= 1) that covers `dims` leaves.
    pub fn reset(&mut self, dims: [u32; 3]) {
        self.reset_depth(cube_depth(dims));
    }

    /// Step (1) for a cube of 2^`depth` leaves per side.
    pub fn reset_depth(&mut self, depth: usize) {
        self.depth = depth;
        self.nodes.clear();
        self.nodes.push([EMPTY; 8]); // the root
    }

    #[cfg(test)]
    pub fn depth(&self) -> usize {
        self.depth
    }

    const ROOT: u32 = 0;

    /// Step (3): walks from the root to the leaf of `coord`, creating the missing inner nodes,
    /// and returns the leaf's path.
    #[inline]
    pub fn insert(&mut self, coord: [u32; 3]) -> LeafPath {
        self.insert_cell(coord, 0)
    }

    /// Step (3) for a cell of `level` (0: a leaf; a cell of level l > 0 is the node at level
    /// l - 1, 2^l leaves per side): walks from the root to the cell that holds leaf `coord`,
    /// creating the missing nodes, the cell's own among them. The path is filled from `level`
    /// up; the cell is the entry `(stack[level], index[level])`.
    #[inline]
    pub fn insert_cell(&mut self, coord: [u32; 3], level: usize) -> LeafPath {
        let mut path = LeafPath { stack: [0; MAX_DEPTH], index: [0; MAX_DEPTH] };
        self.walk_creating(&mut path, coord, self.depth - 1, level);
        path
    }

    /// Step (3) for the leaves in Morton order: `path` is the last leaf's, and `top` the
    /// highest level whose child position differs from it (the nodes above are shared), or
    /// depth - 1 for the first leaf (`path` then all zeros, the root's id). Walks from `top`
    /// only, creating the missing nodes, and leaves the new leaf's path in `path`.
    #[inline]
    pub fn insert_next(&mut self, path: &mut LeafPath, coord: [u32; 3], top: usize) {
        self.walk_creating(path, coord, top, 0);
    }

    /// Walks from the node `path.stack[top]` (the root at depth - 1) down to level `bottom`
    /// towards leaf `coord`, creating the missing nodes and filling `path` on the way.
    #[inline(always)]
    fn walk_creating(&mut self, path: &mut LeafPath, coord: [u32; 3], top: usize, bottom: usize) {
        let mut node = path.stack[top];
        for level in (bottom..=top).rev() {
            let pos = child_position(coord, level);
            path.stack[level] = node;
            path.index[level] = pos;
            if level > 0 {
                let mut child = self.nodes[node as usize][pos as usize];
                if child == EMPTY {
                    child = self.nodes.len() as u32;
                    self.nodes.push([EMPTY; 8]);
                    self.nodes[node as usize][pos as usize] = child;
                }
                node = child;
            }
        }
    }

    /// The path of an existing leaf's parent chain, or None when a node on the way is absent.
    #[inline]
    pub fn find(&self, coord: [u32; 3]) -> Option<LeafPath> {
        self.find_cell(coord, 0)
    }

    /// The path of the cell of `level` that holds leaf `coord` (as [`insert_cell`](Self::insert_cell)
    /// fills it), or None when a node above the cell is absent.
    #[inline]
    pub fn find_cell(&self, coord: [u32; 3], level: usize) -> Option<LeafPath> {
        let mut path = LeafPath { stack: [0; MAX_DEPTH], index: [0; MAX_DEPTH] };
        let mut node = Self::ROOT;
        for level in (level..self.depth).rev() {
            let pos = child_position(coord, level);
            path.stack[level] = node;
            path.index[level] = pos;
            if level > 0 {
                node = self.nodes[node as usize][pos as usize];
                if node == EMPTY {
                    return None;
                }
            }
        }
        Some(path)
    }

    /// The entry of a leaf in its lowest inner node.
    #[inline(always)]
    pub fn entry(&self, (node, pos): (u32, u8)) -> u32 {
        self.nodes[node as usize][pos as usize]
    }

    #[inline(always)]
    pub fn set_entry(&mut self, (node, pos): (u32, u8), value: u32) {
        self.nodes[node as usize][pos as usize] = value;
    }

    /// Algorithm 2: the entry of the same-size neighbour leaf in direction `d` (each component
    /// -1, 0 or +1, not all 0), or None when it lies outside the cube or is absent.
    #[inline(always)]
    pub fn adjacent(&self, path: &LeafPath, d: [i32; 3]) -> Option<(u32, u8)> {
        self.adjacent_at(path, d, 0)
    }

    /// Algorithm 2 at the depth of the cells of `level`: the slot of the same-size neighbour
    /// of the cell whose path (from `level` up) is `path`, or None outside the cube or in an
    /// absent subtree. The climb and the descent are those of the leaves, over the levels above.
    #[inline(always)]
    pub fn adjacent_at(&self, path: &LeafPath, d: [i32; 3], level: usize) -> Option<(u32, u8)> {
        let pp = 8 * direction_block(d).expect("a direction, not (0, 0, 0)");
        let nodes = &self.nodes;
        adjacent_leaf(pp, &path.stack[level..self.depth], &path.index[level..self.depth], |q, pos| {
            let c = nodes[q as usize][pos as usize];
            (c != EMPTY).then_some(c)
        })
    }

    /// Nodes in the arena (node ids are below it).
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// The slot of the leaf at offset `d` from the leaf at `coord` (whose path is `path`), with
    /// the leaf-level periodic shift. Algorithm 2 inside the cube; periodic wraps and reaches
    /// beyond one leaf are looked up from the root. Inlined: returned through the stack, its
    /// Option was written in two stores and read back in one load that spans them, which stalls
    /// store forwarding (that one load took 8% of an unmerged 10,000-point gas's time).
    #[inline(always)]
    pub fn neighbor_slot(
        &self,
        binning: &Binning,
        path: &LeafPath,
        coord: [u32; 3],
        d: [i32; 3],
    ) -> Option<((u32, u8), [i32; 3])> {
        if let Some(d) = within_cube_step(binning, coord, d) {
            return self.adjacent(path, d).map(|slot| (slot, [0; 3]));
        }
        let (t, shift) = binning.offset_leaf(coord, d)?;
        self.find(t).map(|p| (p.slot(), shift))
    }

    /// Visits the leaf entries that are not `EMPTY` in Morton order (children 0..7 depth
    /// first), letting `f` replace each.
    pub fn renumber_leaves(&mut self, mut f: impl FnMut(u32) -> u32) {
        // Explicit stack of (node, level, next child): no recursion.
        let mut stack = [(0u32, 0usize, 0u8); MAX_DEPTH];
        let mut top = 0;
        stack[0] = (Self::ROOT, self.depth - 1, 0);
        loop {
            let (node, level, next) = stack[top];
            if next == 8 {
                if top == 0 {
                    break;
                }
                top -= 1;
                continue;
            }
            stack[top].2 += 1;
            let entry = self.nodes[node as usize][next as usize];
            if entry == EMPTY {
                continue;
            }
            if level == 0 {
                self.nodes[node as usize][next as usize] = f(entry);
            } else {
                top += 1;
                stack[top] = (entry, level - 1, 0);
            }
        }
    }

    /// Bytes of the node arena.
    pub fn bytes(&self) -> usize {
        vec_bytes(&self.nodes)
    }
}

/// The 27 nodes around the node of each level on the path of the last leaf met (the node
/// itself at the centre, index 13), so that a leaf's neighbour is one entry read, not a climb and
/// a descent of its own.
///
/// Algorithm 2 climbs from a cell while its neighbour is not a sibling (`UPPER` >= 0), then
/// descends along the mirrored positions (`POS`). A node's neighbour in direction d is therefore
/// child `POS` of its parent (`UPPER` < 0) or of the parent's neighbour in direction `UPPER`:
/// each level's 27 nodes are found from the level above by one table step each, and the climbs
/// that the leaves below one node share are taken once. The leaves come in Morton order, depth
/// first, so each node's 27 are found once per search.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ParentNodes {
    /// Coordinates of the parent (leaf coordinates / 2), and the path of its last leaf.
    parent: [u32; 3],
    path: LeafPath,
    /// `centre[d]`: the node at level d that `around[d]` belongs to (`EMPTY`: none yet).
    centre: [u32; MAX_DEPTH],
    /// `around[d][k]`: the node at level d at offset (k / 9 - 1, k / 3 % 3 - 1, k % 3 - 1) in
    /// nodes of that level from `centre[d]`, or `EMPTY` (absent, or outside the cube).
    around: [[u32; 27]; MAX_DEPTH],
}

impl Default for ParentNodes {
    fn default() -> Self {
        ParentNodes {
            parent: [u32::MAX; 3],
            path: LeafPath { stack: [0; MAX_DEPTH], index: [0; MAX_DEPTH] },
            centre: [EMPTY; MAX_DEPTH],
            around: [[EMPTY; 27]; MAX_DEPTH],
        }
    }
}

/// The index among 27 (offsets (-1, -1, -1) to (1, 1, 1), the centre at 13) of a table block.
#[inline(always)]
fn around_index(block: usize) -> usize {
    if block < 13 {
        block
    } else {
        block + 1
    }
}

impl ParentNodes {
    /// Moves to the path of a leaf under a new parent: the levels whose node changed get their
    /// 27 nodes again, from the root's down, each from the level above.
    fn enter(&mut self, tree: &Octree, path: LeafPath) {
        self.path = path;
        let top = tree.depth - 1;
        // The highest level whose node changed; every level below it changed too.
        let Some(from) = (0..=top).rev().find(|&d| self.centre[d] != path.stack[d]) else {
            return;
        };
        for d in (0..=from).rev() {
            let mut around = [EMPTY; 27];
            around[13] = path.stack[d];
            if d < top {
                for block in 0..26 {
                    around[around_index(block)] = self.step(tree, d, block);
                }
            }
            self.around[d] = around;
            self.centre[d] = path.stack[d];
        }
    }

    /// Moves to the leaf at `coord`: a sibling of the last leaf takes the same path but for
    /// the last step; a leaf under a new parent is found from the root.
    #[inline(always)]
    fn visit(&mut self, tree: &Octree, coord: [u32; 3]) {
        let parent = coord.map(|c| c >> 1);
        if self.parent == parent {
            self.path.index[0] = child_position(coord, 0);
        } else {
            self.enter(tree, tree.find(coord).expect("every numbered leaf is in the tree"));
            self.parent = parent;
        }
    }

    /// Algorithm 2's step from level d + 1 (whose 27 nodes are known) to the neighbour of the
    /// path's node at level d in the direction of table `block`: child `POS` of the parent, or
    /// of the parent's neighbour in direction `UPPER`.
    #[inline(always)]
    fn step(&self, tree: &Octree, d: usize, block: usize) -> u32 {
        // The node at level d is child `p` of the node at level d + 1.
        let k = 8 * block + self.path.index[d + 1] as usize;
        let host =
            if UPPER[k] < 0 { self.path.stack[d + 1] } else { self.around[d + 1][around_index(UPPER[k] as usize / 8)] };
        if host == EMPTY {
            EMPTY
        } else {
            tree.nodes[host as usize][POS[k] as usize]
        }
    }
}

/// The share of a leaf's half-stencil neighbours its box must skip for the boxes to be kept
/// ([`OctreeLeaves::bound_leaves`]).
const BOXES_PAY: f64 = 0.25;

/// The share of the 13 half-stencil neighbours (3 across a face, 6 across an edge, 4 across a
/// corner) whose box lies beyond the cutoff of a leaf's, for leaves `width` cutoffs wide
/// holding `points` points spread uniformly: a neighbour across j faces is skipped when no
/// point lies within the cutoff of all j faces, each point missing them with probability
/// 1 - width^-j.
fn skipped_share(width: f64, points: f64) -> f64 {
    if width <= 1.0 {
        return 0.0;
    }
    let missed = |faces: i32| (1.0 - width.powi(-faces)).powf(points);
    (3.0 * missed(1) + 6.0 * missed(2) + 4.0 * missed(3)) / 13.0
}

/// Whether leaves `width` cutoffs wide holding `points` points each keep their boxes
/// ([`OctreeLeaves::bound_leaves`]; the merge's cost asks it of each level).
pub(crate) fn boxes_pay(width: f64, points: f64) -> bool {
    skipped_share(width, points) >= BOXES_PAY
}

/// The octree with points sorted by leaf in Morton order, for the leaf-pair traversal.
#[derive(Debug, Default)]
pub(crate) struct OctreeLeaves {
    tree: Octree,
    /// Leaf coordinates by leaf number.
    leaf_coord: Vec<[u32; 3]>,
    sorted: SortedPoints,
    /// Leaf number of each point (scratch for the sort).
    leaf: Vec<u32>,
    /// First-seen leaf number to Morton leaf number (scratch, for the deepest cubes only).
    renumber: Vec<u32>,
    /// The leaves that read their neighbours by `HALF_STEPS`, and the entries each keeps.
    faces: StencilFaces,
}

impl OctreeLeaves {
    /// `morton` holds the points sorted for this binning ([`MortonSort::sort`]); `parallel`
    /// lets the gathering of the points run on rayon's threads.
    pub fn build(&mut self, binning: &Binning, morton: &MortonSort, parallel: bool) {
        // Algorithm 1, steps (1)-(3): the cube, then one walk from the root per leaf creating
        // the missing nodes. The points come in the Morton order of their leaves (a radix
        // sort): the walks then create the nodes depth first, each next to its neighbours in
        // memory, and meet the leaves in the order the search visits them.
        self.tree.reset(binning.dims);
        debug_assert_eq!(morton.depth, self.tree.depth);
        self.faces = StencilFaces::new(binning);
        self.leaf_coord.clear();
        if morton.whole_keys() {
            // Whole keys: a run of equal keys is one leaf, the runs already in Morton order.
            morton.leaf_starts(&mut self.sorted.start);
            let mut path = LeafPath { stack: [0; MAX_DEPTH], index: [0; MAX_DEPTH] };
            let mut last = None;
            for leaf in 0..self.sorted.start.len() - 1 {
                let key = morton.keys()[self.sorted.start[leaf] as usize];
                // Three key bits a level: the highest bit that differs from the last leaf's
                // key is the highest level whose child position differs.
                let top =
                    last.map_or(self.tree.depth - 1, |last: u64| (63 - (last ^ key).leading_zeros()) as usize / 3);
                let coord = morton_coord(key);
                self.tree.insert_next(&mut path, coord, top);
                self.tree.set_entry(path.slot(), leaf as u32);
                self.leaf_coord.push(coord);
                last = Some(key);
            }
            self.sorted.gather(binning, &morton.order, parallel);
            self.bound_leaves(binning);
            self.leaf = Vec::new();
            return;
        }
        // A cube deeper than a key holds (2^21 leaves per axis): the keys ordered the points by
        // their coarser cells only. Number the leaves in Morton order and sort again.
        resize_exact(&mut self.leaf, binning.coords.len(), 0);
        for &i in &morton.order {
            let coord = binning.coords[i as usize];
            let slot = self.tree.insert(coord).slot();
            let mut entry = self.tree.entry(slot);
            if entry == EMPTY {
                entry = self.leaf_coord.len() as u32;
                self.leaf_coord.push(coord);
                self.tree.set_entry(slot, entry);
            }
            self.leaf[i as usize] = entry;
        }
        let leaves = self.leaf_coord.len();
        resize_exact(&mut self.renumber, leaves, 0);
        let mut next = 0u32;
        let renumber = &mut self.renumber;
        self.tree.renumber_leaves(|first_seen| {
            renumber[first_seen as usize] = next;
            next += 1;
            next - 1
        });
        for (leaf, &coord) in self.leaf.iter_mut().zip(&binning.coords) {
            *leaf = self.renumber[*leaf as usize];
            self.leaf_coord[*leaf as usize] = coord;
        }
        self.sorted.sort(binning, &self.leaf, leaves, parallel);
        self.bound_leaves(binning);
    }

    /// The leaves' boxes and margins, which let the search skip neighbours beyond the cutoff,
    /// where they pay for their cost: when they would skip at least `BOXES_PAY` of the 13
    /// half-stencil neighbours ([`skipped_share`]). Where they skip fewer, they cost more than
    /// the tests they save (bench_native, octree, 4 interleaved rounds, with and without:
    /// the 10,000 gas at 2 merged levels, a share of 0.52, 1.52 and 1.71 ms; at 1 level, 0.59,
    /// 1.97 and 2.95 ms; the open floor at 1 level, 0.12, 7.69 and 7.37 ms; the 32,768 liquid,
    /// 0, 11.62 and 11.10 ms).
    fn bound_leaves(&mut self, binning: &Binning) {
        let leaves = self.sorted.start.len() - 1;
        let per_leaf = self.sorted.order.len() as f64 / leaves.max(1) as f64;
        if boxes_pay(binning.narrowest_leaf(), per_leaf) {
            self.sorted.bound_leaves(binning, |leaf| (self.leaf_coord[leaf], 1));
        } else {
            self.sorted.unbound_leaves();
        }
    }

    /// Tree nodes, leaf starts and leaf coordinates: the part that follows space.
    pub fn cell_bytes(&self) -> usize {
        self.tree.bytes() + vec_bytes(&self.sorted.start) + vec_bytes(&self.leaf_coord)
    }

    pub fn search_bytes(&self) -> usize {
        self.cell_bytes() + self.sorted.point_bytes() + vec_bytes(&self.leaf) + vec_bytes(&self.renumber)
    }
}

impl LeafSet for OctreeLeaves {
    fn sorted(&self) -> &SortedPoints {
        &self.sorted
    }

    #[inline]
    fn for_each_half_neighbor(
        &self,
        binning: &Binning,
        leaf: usize,
        cache: &mut CoarseCells,
        mut f: impl FnMut(u32, [i32; 3]) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let coord = self.leaf_coord[leaf];
        let nodes = &mut cache.parent;
        nodes.visit(&self.tree, coord);
        let cutoff = binning.squared_limit().sqrt();
        self.sorted.for_each_near_direction(leaf, cutoff, &binning.half_stencil, |d| {
            if within_cube_step(binning, coord, d).is_some() {
                // The step seen from the parent: the parent's offset and the child position.
                let t = [0, 1, 2].map(|k| (coord[k] & 1) as i32 + d[k]);
                let up = t.map(|t| t.div_euclid(2));
                let node = nodes.around[0][((up[0] + 1) * 9 + (up[1] + 1) * 3 + up[2] + 1) as usize];
                let position = (t[0] & 1 | (t[1] & 1) << 1 | (t[2] & 1) << 2) as u8;
                let entry = if node == EMPTY { EMPTY } else { self.tree.entry((node, position)) };
                return if entry == EMPTY { ControlFlow::Continue(()) } else { f(entry, [0; 3]) };
            }
            if let Some((slot, shift)) = self.tree.neighbor_slot(binning, &nodes.path, coord, d) {
                let entry = self.tree.entry(slot);
                if entry != EMPTY {
                    return f(entry, shift);
                }
            }
            ControlFlow::Continue(())
        })
    }

    /// A leaf reads each neighbour inside the leaves at a fixed place among the 27 nodes around
    /// its parent (`HALF_STEPS`), and keeps the occupied ones without a branch, as the grid's
    /// addition path does; the entries that cross a periodic face are looked up from the root.
    #[inline(always)]
    fn half_neighbors(&self, binning: &Binning, leaf: usize, cache: &mut CoarseCells, out: &mut Vec<(u32, [i32; 3])>) {
        let coord = self.leaf_coord[leaf];
        let Some(Entries { inside, wrapped }) = self.faces.entries(coord).filter(|_| binning.reach == [1; 3]) else {
            return collect_half_neighbors(self, binning, leaf, cache, out);
        };
        debug_assert_eq!(binning.half_stencil, HALF_STENCIL);
        let cutoff = binning.squared_limit().sqrt();
        let near = self.sorted.near_directions(leaf, cutoff, &HALF_STENCIL).unwrap_or(u32::MAX);
        let keep = inside & near;
        let nodes = &mut cache.parent;
        nodes.visit(&self.tree, coord);
        // An absent node reads the leaf's own node instead, and the entry is dropped.
        let own = nodes.path.stack[0];
        out.clear();
        out.resize(HALF_STENCIL.len(), (0, [0; 3]));
        let mut kept = 0;
        for (e, &[around, position]) in HALF_STEPS[child_position(coord, 0) as usize].iter().enumerate() {
            let node = nodes.around[0][around as usize];
            let present = node != EMPTY;
            let entry = self.tree.nodes[if present { node } else { own } as usize][position as usize];
            out[kept].0 = entry;
            kept += usize::from(keep >> e & 1 != 0 && present && entry != EMPTY);
        }
        out.truncate(kept);
        // The shifted entries after the unshifted ones, each part in stencil order: the order
        // the search gathers them in anyway.
        for_each_bit(wrapped & near, |e| {
            if let Some((slot, shift)) = self.tree.neighbor_slot(binning, &nodes.path, coord, HALF_STENCIL[e]) {
                let entry = self.tree.entry(slot);
                if entry != EMPTY {
                    out.push((entry, shift));
                }
            }
        });
    }
}

/// The half stencil of adjacent leaves, in the order `Binning::prepare` builds it at a reach
/// of one leaf: the offsets above (0, 0, 0) in lexicographic order.
const HALF_STENCIL: [[i32; 3]; 13] = {
    let mut stencil = [[0; 3]; 13];
    let (mut e, mut k) = (0, 14);
    while k < 27 {
        stencil[e] = [k / 9 - 1, k / 3 % 3 - 1, k % 3 - 1];
        e += 1;
        k += 1;
    }
    stencil
};

/// Algorithm 2's steps to the 13 leaves of `HALF_STENCIL`, seen from the parent, for a leaf at
/// each child position p: `HALF_STEPS[p][e]` is the parent's neighbour (its index among the 27
/// of `ParentNodes::around`) that holds the leaf of entry e, and that leaf's child position in
/// it. The climb of Algorithm 2 is one level at most here, taken once per parent.
const HALF_STEPS: [[[u8; 2]; 13]; 8] = {
    let mut steps = [[[0; 2]; 13]; 8];
    let mut p = 0;
    while p < 8 {
        let mut e = 0;
        while e < 13 {
            let (mut around, mut position, mut k) = (0, 0, 0);
            while k < 3 {
                // The child's coordinate in its parent's frame, one step on: -1 to 2.
                let t = (p >> k & 1) as i32 + HALF_STENCIL[e][k];
                let up = t.div_euclid(2);
                around = around * 3 + (up + 1) as u8;
                position |= ((t & 1) as u8) << k;
                k += 1;
            }
            steps[p][e] = [around, position];
            e += 1;
        }
        p += 1;
    }
    steps
};

/// `d` when Algorithm 2 can follow it: a step of at most one leaf per axis that stays inside
/// the leaves of the binning without wrapping. Otherwise the target is looked up from the root.
#[inline(always)]
pub(crate) fn within_cube_step(binning: &Binning, coord: [u32; 3], d: [i32; 3]) -> Option<[i32; 3]> {
    within_cube_step_in(binning.dims, coord, d)
}

/// [`within_cube_step`] for cells of `dims` per axis (the cells of one level).
#[inline(always)]
pub(crate) fn within_cube_step_in(dims: [u32; 3], coord: [u32; 3], d: [i32; 3]) -> Option<[i32; 3]> {
    for k in 0..3 {
        let t = coord[k] as i64 + d[k] as i64;
        if d[k].abs() > 1 || t < 0 || t >= dims[k] as i64 {
            return None;
        }
    }
    Some(d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_is_the_smallest_cube() {
        let mut t = Octree::default();
        for (dims, depth) in [([1, 1, 1], 1), ([2, 1, 1], 1), ([3, 1, 1], 2), ([4, 4, 4], 2), ([5, 2, 9], 4)] {
            t.reset(dims);
            assert_eq!(t.depth(), depth, "{dims:?}");
        }
    }

    /// The 27 nodes `ParentNodes` keeps at each level are those Algorithm 2 finds for that
    /// level's node on its own (`adjacent_at`), on a sparse random tree, leaf after leaf in
    /// Morton order as the search meets them.
    #[test]
    fn parent_nodes_are_algorithm_2s_neighbours() {
        let mut next = crate::test_random::random_states(5);
        let mut random = move || (next() >> 33) as u32 % 32;
        let mut t = Octree::default();
        t.reset([32, 32, 32]);
        let mut coords: Vec<[u32; 3]> = (0..300).map(|_| [random(), random(), random()]).collect();
        coords.sort_by_key(|&c| crate::cells::morton::morton_key(c));
        coords.dedup();
        for &c in &coords {
            t.insert(c);
        }
        let mut nodes = ParentNodes::default();
        for &c in &coords {
            let path = t.find(c).expect("inserted");
            nodes.enter(&t, path);
            for d in 0..t.depth {
                assert_eq!(nodes.centre[d], path.stack[d]);
                for k in (0..27).filter(|&k| k != 13) {
                    let dir = [k as i32 / 9 - 1, k as i32 / 3 % 3 - 1, k as i32 % 3 - 1];
                    let want = t.adjacent_at(&path, dir, d + 1).map_or(EMPTY, |slot| t.entry(slot));
                    assert_eq!(nodes.around[d][k], want, "leaf {c:?}, level {d}, direction {dir:?}");
                }
            }
        }
    }

    #[test]
    fn leaves_come_out_in_morton_order() {
        let mut t = Octree::default();
        t.reset([8, 8, 8]);
        let coords = [[7, 7, 7], [0, 0, 0], [1, 0, 0], [0, 1, 0], [4, 0, 0], [3, 3, 3]];
        for (n, &c) in coords.iter().enumerate() {
            let p = t.insert(c);
            t.set_entry(p.slot(), n as u32);
        }
        let mut seen = Vec::new();
        t.renumber_leaves(|e| {
            seen.push(e);
            e
        });
        // Morton order of the coordinates above: (0,0,0) (1,0,0) (0,1,0) (3,3,3) (4,0,0) (7,7,7).
        assert_eq!(seen, vec![1, 2, 3, 5, 4, 0]);
        assert!(t.find([2, 2, 2]).map(|p| t.entry(p.slot())) == Some(EMPTY) || t.find([2, 2, 2]).is_none());
        assert_eq!(t.find([3, 3, 3]).map(|p| t.entry(p.slot())), Some(5));
    }
}
