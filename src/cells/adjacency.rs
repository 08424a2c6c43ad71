//! Adjacent-leaf finding in the octree: the paper's Algorithm 2 and its two 208-entry tables.
//!
//! Child positions inside a node are numbered 0..7 with bit 0 = x, bit 1 = y, bit 2 = z (the
//! paper's figure 6). The 26 directions are numbered by (dx, dy, dz) in lexicographic order with
//! dx most significant, skipping (0, 0, 0); direction b owns entries 8b..8b+7 of both tables,
//! one per child position.

/// Number of entries in `POS` and `UPPER`: 26 directions x 8 child positions.
///
/// ```
/// assert_eq!(octocell::tables::TABLE_LEN, 208);
/// ```
pub const TABLE_LEN: usize = 208;

/// The table block (start index / 8) of a direction, or None for (0, 0, 0).
///
/// ```
/// use octocell::tables::direction_block;
/// assert_eq!(direction_block([-1, -1, -1]), Some(0));
/// assert_eq!(direction_block([1, 1, 1]), Some(25)); // entries 200..207
/// ```
pub const fn direction_block(d: [i32; 3]) -> Option<usize> {
    let t = ((d[0] + 1) * 9 + (d[1] + 1) * 3 + (d[2] + 1)) as usize;
    if t == 13 {
        None
    } else if t < 13 {
        Some(t)
    } else {
        Some(t - 1)
    }
}

/// The direction of a table block.
///
/// ```
/// assert_eq!(octocell::tables::block_direction(9), [0, -1, -1]); // entries 72..79
/// ```
pub const fn block_direction(block: usize) -> [i32; 3] {
    let t = if block < 13 { block } else { block + 1 } as i32;
    [t / 9 - 1, (t / 3) % 3 - 1, t % 3 - 1]
}

/// Generates both tables from the rule the paper's Table A.1 follows: moving by d_a != 0 along
/// axis a flips bit a of the child position, and the parent must move along a too exactly when
/// (d_a = +1 and bit a = 1) or (d_a = -1 and bit a = 0). `upper` holds the start index of the
/// direction to follow one level up, -1 when the neighbour is a sibling.
const fn generate_tables() -> ([u8; TABLE_LEN], [i16; TABLE_LEN]) {
    let mut pos = [0u8; TABLE_LEN];
    let mut upper = [0i16; TABLE_LEN];
    let mut block = 0;
    while block < 26 {
        let d = block_direction(block);
        let mut p = 0;
        while p < 8 {
            let mut flipped = p;
            let mut up = [0i32; 3];
            let mut a = 0;
            while a < 3 {
                let bit = (p >> a) & 1;
                if d[a] != 0 {
                    flipped ^= 1 << a;
                    if (d[a] == 1 && bit == 1) || (d[a] == -1 && bit == 0) {
                        up[a] = d[a];
                    }
                }
                a += 1;
            }
            pos[block * 8 + p] = flipped as u8;
            upper[block * 8 + p] = match direction_block(up) {
                Some(b) => (b * 8) as i16,
                None => -1,
            };
            p += 1;
        }
        block += 1;
    }
    (pos, upper)
}

const TABLES: ([u8; TABLE_LEN], [i16; TABLE_LEN]) = generate_tables();
/// Position of the same-size neighbour, per (direction, child position): the paper's `pos`.
///
/// ```
/// // Table 4 of the paper: the -x-y-z block flips all three bits.
/// assert_eq!(&octocell::tables::POS[..8], &[7, 6, 5, 4, 3, 2, 1, 0]);
/// ```
pub const POS: [u8; TABLE_LEN] = TABLES.0;
/// Start index of the direction to continue one level up, or -1: the paper's `upper`.
///
/// ```
/// assert_eq!(&octocell::tables::UPPER[..8], &[0, 72, 24, 96, 8, 80, 32, -1]);
/// ```
pub const UPPER: [i16; TABLE_LEN] = TABLES.1;

/// Deepest octree the search supports (leaf coordinates are `u32`).
pub const MAX_DEPTH: usize = 32;

/// Algorithm 2 for one direction: from a leaf's path (`stack[d]` is the node at level d with
/// level 0 the lowest inner node, `index[d]` the child position taken below it), finds the
/// lowest inner node that holds the same-size neighbour leaf and the neighbour's slot in it.
/// Returns None when the neighbour would lie outside the root cube or in an empty subtree.
///
/// `child(node, position)` returns the child node id or `None`.
#[inline(always)]
pub fn adjacent_leaf(
    pp: usize,
    stack: &[u32],
    index: &[u8],
    child: impl Fn(u32, u8) -> Option<u32>,
) -> Option<(u32, u8)> {
    let depth = stack.len();
    let mut index_a = [0u8; MAX_DEPTH];
    // Steps (2)-(9): climb while the neighbour is not a sibling.
    let mut p = pp as i16;
    let mut d = 0;
    loop {
        if d == depth {
            return None; // climbed past the root: the neighbour is outside the cube
        }
        let k = p as usize + index[d] as usize;
        index_a[d] = POS[k];
        p = UPPER[k];
        if p < 0 {
            break;
        }
        d += 1;
    }
    // Steps (11)-(15): descend along the mirrored positions back to the lowest inner node.
    let mut q = stack[d];
    while d > 0 {
        q = child(q, index_a[d])?;
        d -= 1;
    }
    Some((q, index_a[0]))
}

/// Samet's recursive neighbour finding (H. Samet, "Neighbor finding in images represented by
/// octrees", CVGIP 46, 1989), kept to measure Algorithm 2 against it as the paper does. Same
/// arguments and result as [`adjacent_leaf`], with the direction `dir` itself: at each level the
/// position is mirrored along the axes of `dir` (Samet's REFLECT), and the parent's neighbour is
/// needed, in the direction of the axes along which the move leaves the parent (his ADJ,
/// COMMON_EDGE and COMMON_FACE), by a recursive call; a sibling ends the recursion.
pub fn samet_adjacent_leaf(
    dir: [i32; 3],
    stack: &[u32],
    index: &[u8],
    child: &impl Fn(u32, u8) -> Option<u32>,
) -> Option<(u32, u8)> {
    let Some(&o) = index.first() else {
        return None; // above the root: outside the cube
    };
    let mut up = [0; 3];
    let mut mirrored = o;
    for a in 0..3 {
        if dir[a] != 0 {
            let bit = (o >> a) & 1;
            mirrored ^= 1 << a;
            if (dir[a] > 0) == (bit == 1) {
                up[a] = dir[a];
            }
        }
    }
    let node = if up == [0; 3] {
        stack[0]
    } else {
        let (parent, position) = samet_adjacent_leaf(up, &stack[1..], &index[1..], child)?;
        child(parent, position)?
    };
    Some((node, mirrored))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table A.1 of the paper, transcribed: (pos, upper) for indices 0..207.
    #[rustfmt::skip]
    const PAPER_POS: [u8; TABLE_LEN] = [
        7,6,5,4,3,2,1,0, 3,2,1,0,7,6,5,4, 7,6,5,4,3,2,1,0, 5,4,7,6,1,0,3,2,
        1,0,3,2,5,4,7,6, 5,4,7,6,1,0,3,2, 7,6,5,4,3,2,1,0, 3,2,1,0,7,6,5,4,
        7,6,5,4,3,2,1,0, 6,7,4,5,2,3,0,1, 2,3,0,1,6,7,4,5, 6,7,4,5,2,3,0,1,
        4,5,6,7,0,1,2,3, 4,5,6,7,0,1,2,3, 6,7,4,5,2,3,0,1, 2,3,0,1,6,7,4,5,
        6,7,4,5,2,3,0,1, 7,6,5,4,3,2,1,0, 3,2,1,0,7,6,5,4, 7,6,5,4,3,2,1,0,
        5,4,7,6,1,0,3,2, 1,0,3,2,5,4,7,6, 5,4,7,6,1,0,3,2, 7,6,5,4,3,2,1,0,
        3,2,1,0,7,6,5,4, 7,6,5,4,3,2,1,0,
    ];
    #[rustfmt::skip]
    const PAPER_UPPER: [i16; TABLE_LEN] = [
        0,72,24,96,8,80,32,-1,        8,80,32,-1,8,80,32,-1,
        8,80,32,-1,16,88,40,104,      24,96,24,96,32,-1,32,-1,
        32,-1,32,-1,32,-1,32,-1,      32,-1,32,-1,40,104,40,104,
        24,96,48,112,32,-1,56,120,    32,-1,56,120,32,-1,56,120,
        32,-1,56,120,40,104,64,128,   72,72,96,96,80,80,-1,-1,
        80,80,-1,-1,80,80,-1,-1,      80,80,-1,-1,88,88,104,104,
        96,96,96,96,-1,-1,-1,-1,      -1,-1,-1,-1,104,104,104,104,
        96,96,112,112,-1,-1,120,120,  -1,-1,120,120,-1,-1,120,120,
        -1,-1,120,120,104,104,128,128, 72,136,96,160,80,144,-1,168,
        80,144,-1,168,80,144,-1,168,  80,144,-1,168,88,152,104,176,
        96,160,96,160,-1,168,-1,168,  -1,168,-1,168,-1,168,-1,168,
        -1,168,-1,168,104,176,104,176, 96,160,112,184,-1,168,120,192,
        -1,168,120,192,-1,168,120,192, -1,168,120,192,104,176,128,200,
    ];

    #[test]
    fn generated_tables_match_table_a1_entry_by_entry() {
        for k in 0..TABLE_LEN {
            assert_eq!(POS[k], PAPER_POS[k], "pos[{k}]");
            assert_eq!(UPPER[k], PAPER_UPPER[k], "upper[{k}]");
        }
    }

    #[test]
    fn directions_and_blocks_round_trip() {
        assert_eq!(block_direction(0), [-1, -1, -1]);
        assert_eq!(block_direction(25), [1, 1, 1]);
        assert_eq!(direction_block([0, 0, 0]), None);
        for b in 0..26 {
            assert_eq!(direction_block(block_direction(b)), Some(b));
        }
    }

    /// Algorithm 2 on a full tree of depth 3 (8^3 leaves) finds, for every leaf and direction,
    /// exactly the leaf at coordinate + direction, or nothing outside the cube; so does Samet's
    /// recursive method.
    #[test]
    fn algorithm_2_agrees_with_coordinate_arithmetic() {
        const DEPTH: usize = 3;
        let side = 1u32 << DEPTH;
        // Node ids: a node at level d covering coordinates (c >> (d + 1)) gets a unique id.
        let id = |level: usize, c: [u32; 3]| -> u32 {
            let s = side >> (level + 1);
            let (x, y, z) = (c[0] >> (level + 1), c[1] >> (level + 1), c[2] >> (level + 1));
            (level as u32) << 24 | (x + s * (y + s * z))
        };
        let decode = |node: u32| -> (usize, [u32; 3]) {
            let level = (node >> 24) as usize;
            let s = side >> (level + 1);
            let r = node & 0xff_ffff;
            (level, [r % s, (r / s) % s, r / (s * s)])
        };
        let child = |node: u32, pos: u8| -> Option<u32> {
            let (level, c) = decode(node);
            let base = [c[0] << 1, c[1] << 1, c[2] << 1];
            let cc = [base[0] | (pos as u32 & 1), base[1] | (pos as u32 >> 1 & 1), base[2] | (pos as u32 >> 2 & 1)];
            // child at level-1 covering cc << level
            Some(id(level - 1, [cc[0] << level, cc[1] << level, cc[2] << level]))
        };
        for x in 0..side {
            for y in 0..side {
                for z in 0..side {
                    let c = [x, y, z];
                    let stack: Vec<u32> = (0..DEPTH).map(|d| id(d, c)).collect();
                    let index: Vec<u8> =
                        (0..DEPTH).map(|d| ((x >> d & 1) | (y >> d & 1) << 1 | (z >> d & 1) << 2) as u8).collect();
                    for b in 0..26 {
                        let dir = block_direction(b);
                        let t = [x as i32 + dir[0], y as i32 + dir[1], z as i32 + dir[2]];
                        let inside = t.iter().all(|&v| v >= 0 && v < side as i32);
                        let found = adjacent_leaf(8 * b, &stack, &index, child);
                        assert_eq!(samet_adjacent_leaf(dir, &stack, &index, &child), found, "Samet's, {c:?} {dir:?}");
                        if !inside {
                            assert_eq!(found, None);
                            continue;
                        }
                        let t = [t[0] as u32, t[1] as u32, t[2] as u32];
                        let (node, slot) = found.expect("inside the cube");
                        assert_eq!(node, id(0, t), "leaf {c:?} direction {dir:?}");
                        let want = (t[0] & 1) | (t[1] & 1) << 1 | (t[2] & 1) << 2;
                        assert_eq!(slot as u32, want);
                    }
                }
            }
        }
    }
}
