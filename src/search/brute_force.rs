//! All pairs and all periodic images: the oracle the other searches are tested against.

use crate::geometry::binning::Binning;
use crate::search::{input_shift, norm2, pair_vector, PairSink};
use std::ops::ControlFlow;

/// Every (i, j, S) with i < j, and (i, i, S) for S > 0 in lexicographic order, over every
/// image that can be within the cutoff.
pub(crate) fn search_all_pairs<S: PairSink>(binning: &Binning, sink: &mut S) -> ControlFlow<()> {
    let basis = binning.basis();
    let mut range = [0i32; 3];
    for k in 0..3 {
        if basis.periodic[k] {
            // Wrapped fractional coordinates differ by at most 1 (plus rounding) per axis, so
            // |S_k| <= cutoff / h_k + 1.
            let cutoff = binning.cutoff2.sqrt();
            range[k] = (cutoff / basis.face_distance[k] + 1.0 + 1e-6).floor() as i32;
        }
    }
    let n = binning.wrapped.len();
    for sx in -range[0]..=range[0] {
        for sy in -range[1]..=range[1] {
            for sz in -range[2]..=range[2] {
                let s = [sx, sy, sz];
                let v = basis.shift_vector(s);
                for i in 0..n {
                    let xi = binning.wrapped[i];
                    let first = if s > [0, 0, 0] { i } else { i + 1 };
                    for j in first..n {
                        let r = pair_vector(xi, binning.wrapped[j], v);
                        let d2 = norm2(r);
                        if binning.accepts(d2) {
                            sink.pair(i as u32, j as u32, input_shift(s, binning.image(i), binning.image(j)), r, d2)?;
                        }
                    }
                }
            }
        }
    }
    ControlFlow::Continue(())
}
