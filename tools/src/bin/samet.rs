//! The paper's table-driven adjacent-leaf search (Algorithm 2) against Samet's recursive
//! neighbour finding, on the same octree: every leaf of a ball of leaves (a droplet) in a cube
//! of 2^depth leaves per side, its 26 neighbours each. The two methods take turns for several
//! rounds; the fastest round of each is reported (the paper: Algorithm 2 is 1.9-2.0x faster).
//!
//! `cargo run --release -p octocell-tools --bin samet [DEPTH]`
use octocell::tables::{adjacent_leaf, block_direction, samet_adjacent_leaf, MAX_DEPTH};
use std::hint::black_box;
use std::time::Instant;

const EMPTY: u32 = u32::MAX;

/// A pointer octree as the library builds it: nodes of 8 children, the lowest level holding
/// leaf numbers, and each leaf's path (node and child position per level, level 0 lowest).
struct Tree {
    depth: usize,
    nodes: Vec<[u32; 8]>,
    paths: Vec<([u32; MAX_DEPTH], [u8; MAX_DEPTH])>,
}

impl Tree {
    fn new(depth: usize) -> Self {
        Tree { depth, nodes: vec![[EMPTY; 8]], paths: Vec::new() }
    }

    fn insert(&mut self, c: [u32; 3]) {
        let (mut stack, mut index) = ([0u32; MAX_DEPTH], [0u8; MAX_DEPTH]);
        let mut node = 0u32;
        for level in (0..self.depth).rev() {
            let pos = ((c[0] >> level & 1) | (c[1] >> level & 1) << 1 | (c[2] >> level & 1) << 2) as u8;
            stack[level] = node;
            index[level] = pos;
            if level > 0 {
                let next = self.nodes[node as usize][pos as usize];
                node = if next == EMPTY {
                    self.nodes.push([EMPTY; 8]);
                    let id = (self.nodes.len() - 1) as u32;
                    self.nodes[node as usize][pos as usize] = id;
                    id
                } else {
                    next
                };
            } else {
                self.nodes[node as usize][pos as usize] = self.paths.len() as u32;
            }
        }
        self.paths.push((stack, index));
    }
}

fn main() {
    let depth: usize = std::env::args().nth(1).and_then(|d| d.parse().ok()).unwrap_or(6);
    let side = 1u32 << depth;
    let mut tree = Tree::new(depth);
    let (centre, radius) = (side as f64 / 2.0, side as f64 * 0.45);
    for x in 0..side {
        for y in 0..side {
            for z in 0..side {
                let r = [x, y, z].map(|v| v as f64 + 0.5 - centre);
                if r[0] * r[0] + r[1] * r[1] + r[2] * r[2] < radius * radius {
                    tree.insert([x, y, z]);
                }
            }
        }
    }
    let nodes = &tree.nodes;
    let child = |q: u32, pos: u8| {
        let c = nodes[q as usize][pos as usize];
        (c != EMPTY).then_some(c)
    };
    let directions: Vec<[i32; 3]> = (0..26).map(block_direction).collect();
    // Both must find the same neighbours.
    let mut found = 0usize;
    for (stack, index) in &tree.paths {
        for (b, &dir) in directions.iter().enumerate() {
            let a = adjacent_leaf(8 * b, &stack[..depth], &index[..depth], child);
            let s = samet_adjacent_leaf(dir, &stack[..depth], &index[..depth], &child);
            assert_eq!(a, s, "the two methods disagree");
            found += a.is_some() as usize;
        }
    }
    let lookups = tree.paths.len() * 26;
    let mut best = [f64::INFINITY; 2];
    for _round in 0..9 {
        for (method, best) in best.iter_mut().enumerate() {
            let t = Instant::now();
            let mut sum = 0u64;
            for (stack, index) in &tree.paths {
                for (b, &dir) in directions.iter().enumerate() {
                    let (stack, index) = (black_box(&stack[..depth]), black_box(&index[..depth]));
                    let r = if method == 0 {
                        adjacent_leaf(8 * b, stack, index, child)
                    } else {
                        samet_adjacent_leaf(dir, stack, index, &child)
                    };
                    sum += r.map_or(0, |(q, p)| q as u64 + p as u64);
                }
            }
            black_box(sum);
            *best = best.min(t.elapsed().as_secs_f64());
        }
    }
    let ns = best.map(|s| s * 1e9 / lookups as f64);
    println!(
        "depth {depth}: {} leaves, {lookups} lookups ({found} neighbours found); Algorithm 2 {:.1} ns, \
         Samet recursive {:.1} ns per lookup; Samet / Algorithm 2 = {:.2}",
        tree.paths.len(),
        ns[0],
        ns[1],
        ns[1] / ns[0]
    );
}
