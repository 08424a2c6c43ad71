//! Threads: the pool a call runs on, and pairs found in chunks on several threads, appended to
//! the list in chunk order so that every thread count gives the same list.

use crate::memory::vec_bytes;
use crate::options::Options;
use crate::output::list::PairBuffers;
use rayon::prelude::*;
use std::ops::Range;

/// Points per parallel chunk of leaves (chunks do not depend on the thread count, so every
/// thread count gives the same list in the same order).
pub(crate) const POINTS_PER_CHUNK: usize = 4096;
/// Fewer points than this are searched on one thread whatever `n_threads` says: waking the
/// pool and merging the chunks costs more than it saves (measured: 10,648 dense points took
/// 10% longer on 2 threads than on 1, 32,768 took 25% less).
pub(crate) const PARALLEL_POINTS: usize = 4 * POINTS_PER_CHUNK;
/// Verlet candidates per parallel chunk of the filter.
pub(crate) const CANDIDATES_PER_CHUNK: usize = 1 << 16;

/// Most threads a call runs on, as a multiple of the cores: `n_threads` above it is clamped.
pub const MAX_THREADS_PER_CORE: usize = 4;

/// The threads a call on `points` points may use: one below `PARALLEL_POINTS` (no pool is
/// woken or built for a small input), else `n_threads` (0 = rayon's global pool) clamped to
/// `MAX_THREADS_PER_CORE` times the available cores.
pub(crate) fn thread_count(options: &Options, points: usize) -> usize {
    if points < PARALLEL_POINTS {
        return 1;
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    match options.n_threads {
        0 => rayon::current_num_threads(),
        n => n.min(MAX_THREADS_PER_CORE * cores),
    }
}

/// A pool of the size the last call asked for (when it is not rayon's global one), and the
/// per-chunk pair buffers, both kept for the next calls.
#[derive(Debug, Default)]
pub(crate) struct Parallel {
    pool: Option<(usize, rayon::ThreadPool)>,
    chunks: Vec<PairBuffers>,
}

impl Parallel {
    /// Runs `work` on rayon's global pool when it has `threads` threads, else on a pool of that
    /// size kept for the next calls.
    pub fn install(&mut self, threads: usize, work: impl FnOnce() + Send) {
        install(&mut self.pool, threads, work)
    }

    /// Runs `work` over `ranges` in parallel, each range with its own state and its own pair
    /// buffer, then appends the buffers to `out` in the order of the ranges, copying them in
    /// parallel too. A chunk that ran out of memory or past the limit, or a concatenation that
    /// would, sets `out.failure` and appends nothing.
    pub fn run_chunks<R: Sync, C: Send>(
        &mut self,
        threads: usize,
        ranges: &[R],
        states: &mut [C],
        out: &mut PairBuffers,
        work: impl Fn(&R, &mut C, &mut PairBuffers) + Sync,
    ) {
        if self.chunks.len() < ranges.len() {
            self.chunks.resize_with(ranges.len(), PairBuffers::default);
        }
        let chunks = &mut self.chunks[..ranges.len()];
        let wanted = out.wanted;
        install(&mut self.pool, threads, || {
            chunks.par_iter_mut().zip(states.par_iter_mut()).zip(ranges.par_iter()).for_each(
                |((buffer, state), range)| {
                    buffer.reset(wanted);
                    work(range, state, buffer);
                },
            );
            if let Err(failure) = out.concat(chunks) {
                out.failure = Some(failure);
            }
        });
    }

    /// Bytes of the chunk buffers.
    pub fn chunk_bytes(&self) -> usize {
        self.chunks.iter().map(PairBuffers::bytes).sum::<usize>() + vec_bytes(&self.chunks)
    }
}

fn install(pool: &mut Option<(usize, rayon::ThreadPool)>, threads: usize, work: impl FnOnce() + Send) {
    if threads == rayon::current_num_threads() {
        return work();
    }
    if pool.as_ref().map(|(n, _)| *n) != Some(threads) {
        // Threads the system refuses to start: the call runs on rayon's global pool instead.
        let Ok(built) = rayon::ThreadPoolBuilder::new().num_threads(threads).build() else {
            *pool = None;
            return work();
        };
        *pool = Some((threads, built));
    }
    match pool {
        Some((_, built)) => built.install(work),
        None => work(),
    }
}

/// Contiguous leaf ranges of about `POINTS_PER_CHUNK` points each, from the leaf starts of
/// points sorted by leaf.
pub(crate) fn leaf_chunks(start: &[u32], points: usize) -> Vec<Range<usize>> {
    let leaves = start.len() - 1;
    let chunks = (points / POINTS_PER_CHUNK).clamp(1, 1024);
    let mut ranges = Vec::with_capacity(chunks);
    let mut begin = 0;
    for c in 1..=chunks {
        let target = (points * c / chunks) as u32;
        let end = if c == chunks { leaves } else { begin + start[begin..leaves].partition_point(|&s| s < target) };
        if end > begin {
            ranges.push(begin..end);
            begin = end;
        }
    }
    if ranges.is_empty() {
        ranges.push(0..leaves);
    }
    ranges
}

/// Ranges of `CANDIDATES_PER_CHUNK` Verlet candidates.
pub(crate) fn candidate_chunks(candidates: usize) -> Vec<Range<usize>> {
    (0..candidates).step_by(CANDIDATES_PER_CHUNK).map(|a| a..(a + CANDIDATES_PER_CHUNK).min(candidates)).collect()
}
