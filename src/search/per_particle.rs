//! The paper's literal Algorithm 1: build and search together, one point at a time.
//!
//! Step (2): for each point i in input order, step (3): find (creating it if needed) the leaf
//! that holds i, step (4): test the points already inserted in that leaf and in its adjacent
//! leaves, then chain i into its leaf (`next[i]` = old head). Every unordered pair is met
//! exactly once, when its later point is inserted.

use crate::cells::chains::ChainIndex;
use crate::cells::EMPTY;
use crate::geometry::binning::Binning;
use crate::memory::resize_exact;
use crate::search::{input_shift, norm2, pair_vector, PairSink};
use std::ops::ControlFlow;

/// Runs Algorithm 1 over every point with `cells` as the leaf structure (already reset).
pub(crate) fn search_per_particle<C: ChainIndex, S: PairSink>(
    binning: &Binning,
    cells: &mut C,
    next: &mut Vec<u32>,
    sink: &mut S,
) -> ControlFlow<()> {
    let n = binning.wrapped.len();
    resize_exact(next, n, EMPTY);
    let basis = binning.basis();
    for i in 0..n {
        let coord = binning.coords[i];
        let (location, slot) = cells.insert(coord);
        // Chain i first so that its own periodic images are met too.
        next[i] = cells.head(slot);
        cells.set_head(slot, i as u32);
        let xi = binning.wrapped[i];
        let mut j = next[i];
        while j != EMPTY {
            visit(binning, i, j as usize, [0; 3], pair_vector(xi, binning.wrapped[j as usize], [0.0; 3]), sink)?;
            j = next[j as usize];
        }
        for d in binning.full_stencil() {
            let Some((slot, shift)) = cells.neighbor(binning, &location, coord, d) else {
                continue;
            };
            let v = basis.shift_vector(shift);
            let mut j = cells.head(slot);
            while j != EMPTY {
                // (i, i, S) and (i, i, -S) are one pair: keep the positive offset.
                if j as usize != i || d > [0, 0, 0] {
                    let r = pair_vector(xi, binning.wrapped[j as usize], v);
                    visit(binning, i, j as usize, shift, r, sink)?;
                }
                j = next[j as usize];
            }
        }
    }
    ControlFlow::Continue(())
}

#[inline(always)]
fn visit<S: PairSink>(
    binning: &Binning,
    i: usize,
    j: usize,
    shift: [i32; 3],
    r: [f64; 3],
    sink: &mut S,
) -> ControlFlow<()> {
    let d2 = norm2(r);
    if binning.accepts(d2) {
        sink.pair(i as u32, j as u32, input_shift(shift, binning.image(i), binning.image(j)), r, d2)
    } else {
        ControlFlow::Continue(())
    }
}
