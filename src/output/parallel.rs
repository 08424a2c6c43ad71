//! Threads: the pool a call runs on, and pairs found in chunks on several threads, appended to
//! the list in chunk order so that every thread count gives the same list.

use crate::memory::vec_bytes;
use crate::options::Options;
use crate::output::list::{PairBuffers, RowSlots, Wanted};
use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex, MutexGuard, OnceLock, PoisonError};

/// Bytes of rows one parallel chunk should find: a chunk's buffer stays in the core's cache
/// until it is appended, and the buffers held at once stay small beside the search itself.
const CHUNK_BYTES: usize = 64 * 1024;
/// How a kind of work is cut into chunks: items (points, candidates) per chunk before any run
/// has told how many rows an item brings, and the bounds of that number (the fewest keep the
/// per-chunk work small beside the search, the most leave enough chunks to balance threads).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Chunking {
    /// Which record of the last runs (`Parallel::last_run`) this kind reads and writes.
    kind: usize,
    first: usize,
    fewest: usize,
    most: usize,
}

/// Chunks of leaves, counted in points. The first run's chunks are the smallest: the buffers
/// keep the capacity their largest chunk grew them to, and 256 dense points (8,000 rows) grew
/// each to 16,384 rows, five times what the later chunks of `CHUNK_BYTES` need.
pub(crate) const LEAF_CHUNKS: Chunking = Chunking { kind: 0, first: 64, fewest: 64, most: 4096 };
/// Chunks of the Verlet filter, counted in candidates.
pub(crate) const FILTER_CHUNKS: Chunking = Chunking { kind: 1, first: 1 << 14, fewest: 1 << 10, most: 1 << 16 };
/// Fewer points than this are searched on one thread whatever `n_threads` says: waking the
/// pool and merging the chunks costs more than it saves (measured: 10,648 dense points took
/// 10% longer on 2 threads than on 1, 32,768 took 25% less).
pub(crate) const PARALLEL_POINTS: usize = 16384;
/// Fewer Verlet candidates than this are filtered on one thread.
pub(crate) const PARALLEL_CANDIDATES: usize = 1 << 17;

/// Most threads a call runs on, as a multiple of the cores: `n_threads` above it is clamped.
pub const MAX_THREADS_PER_CORE: usize = 4;

/// The threads a call on `points` points may use: one below `PARALLEL_POINTS` (no pool is
/// woken or built for a small input), else `n_threads` (0 = rayon's global pool) clamped to
/// `MAX_THREADS_PER_CORE` times the available cores.
pub(crate) fn thread_count(options: &Options, points: usize) -> usize {
    if points < PARALLEL_POINTS {
        return 1;
    }
    let cores = cores();
    match options.n_threads {
        0 => rayon::current_num_threads(),
        n => n.min(MAX_THREADS_PER_CORE * cores),
    }
}

/// The cores this process may run on, asked of the system once: the answer reads the affinity
/// mask and the cgroup's quota files, 39 us a time here, and a call asked it three times.
fn cores() -> usize {
    static CORES: OnceLock<usize> = OnceLock::new();
    *CORES.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// The threads a call runs on: rayon's global pool when it has the threads asked for, else a
/// pool of that size kept for the next calls.
#[derive(Debug, Default)]
pub(crate) struct Pool(Option<(usize, rayon::ThreadPool)>);

impl Pool {
    /// Runs the whole call `work` on a pool of `threads` (on the calling thread when `threads`
    /// is 1), so that each parallel phase inside it splits from a pool thread and finds the
    /// others awake.
    ///
    /// `work` runs on the pool's first thread, and the others spin until it returns, taking
    /// the pool's work as it comes ([`rayon::yield_now`]). Between two phases an idle rayon
    /// thread falls asleep after a few dozen yields, and waking it took 50-100 us here, in
    /// each parallel phase of the call (the binning, the columns, the chunks; the caller,
    /// outside the pool, slept and was woken as often). Threads spin only when the pool has no
    /// more threads than cores; more share the cores with the first one. Called from a pool of
    /// `threads`, `work` runs there, on the calling thread, beside whatever else that pool runs.
    pub fn run<R: Send>(&mut self, threads: usize, work: impl FnOnce() -> R + Send) -> R {
        if threads <= 1 || rayon::current_thread_index().is_some() && rayon::current_num_threads() == threads {
            return work();
        }
        let global = rayon::current_thread_index().is_none() && rayon::current_num_threads() == threads;
        if !global && self.0.as_ref().map(|(n, _)| *n) != Some(threads) {
            // Threads the system refuses to start: the call runs on the calling thread, its
            // phases on rayon's global pool.
            let Ok(built) = rayon::ThreadPoolBuilder::new().num_threads(threads).build() else {
                self.0 = None;
                return work();
            };
            self.0 = Some((threads, built));
        }
        let pool = if global { None } else { self.0.as_ref().map(|(_, built)| built) };
        if threads > cores() {
            return match pool {
                Some(built) => built.install(work),
                None => rayon::scope(|_| work()),
            };
        }
        let (work, result, done) = (Mutex::new(Some(work)), Mutex::new(None), AtomicBool::new(false));
        let thread = |context: rayon::BroadcastContext| {
            if context.index() == 0 {
                // Set even if `work` panics: the panic then reaches the caller through rayon.
                let _done = SetOnDrop(&done);
                let work = lock(&work).take().expect("one thread runs the call");
                *lock(&result) = Some(work());
            } else {
                while !done.load(Ordering::Acquire) {
                    if rayon::yield_now() != Some(rayon::Yield::Executed) {
                        std::hint::spin_loop();
                    }
                }
            }
        };
        match pool {
            Some(built) => built.broadcast(thread),
            None => rayon::broadcast(thread),
        };
        let result = result.into_inner().unwrap_or_else(PoisonError::into_inner);
        result.expect("the first thread ran the call")
    }
}

/// Sets its flag when dropped.
struct SetOnDrop<'a>(&'a AtomicBool);

impl Drop for SetOnDrop<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Release);
    }
}

/// The chunk buffers and the rows per item of the last runs, kept for the next calls.
#[derive(Debug, Default)]
pub(crate) struct Parallel {
    /// Chunk buffers kept for the next run: one per thread, and those that waited.
    buffers: Vec<PairBuffers>,
    /// (rows, items) of the last run of each kind of work.
    last_run: [(usize, usize); 2],
}

impl Parallel {
    /// Items per chunk of this kind of work for a list of the `wanted` columns, from the rows
    /// per item of its last run. Chunks need not be the same from call to call: the list is
    /// the same whatever they are (ranges appended in order).
    pub fn chunk_items(&self, chunking: Chunking, wanted: Wanted) -> usize {
        let (rows, items) = self.last_run[chunking.kind];
        if rows == 0 || items == 0 {
            return chunking.first;
        }
        (CHUNK_BYTES / chunk_columns(wanted).row_bytes() * items / rows).clamp(chunking.fewest, chunking.most)
    }

    /// Runs `work` over `ranges` (that cover `items` points or candidates) on the threads of
    /// the current pool (the call's, [`Pool::run`]) and appends what it finds to `out` in the
    /// order of the ranges, whatever the thread count.
    ///
    /// Threads take the ranges in order, each with a state from `states` (made by `Default`
    /// when there are too few; all are put back) and a buffer of one chunk. A finished chunk
    /// gets its rows' offset in `out` as soon as the chunks before it have theirs (under one
    /// lock, which holds only that sum), and is then copied there outside the lock by the
    /// thread that gave it the offset (its own chunk, or chunks that waited for it), beside the
    /// other threads' copies; its buffer is then reused. The list grows only while no copy is
    /// under way. A thread that is more than `threads` chunks ahead of the first chunk without
    /// an offset waits, and at most `threads + 1` buffers are out at once, so that a stalled
    /// thread cannot make the others pile up buffers: the pairs are held twice only a few
    /// chunks at a time, never the whole list. The one chunk of slack in the first rule lets a
    /// thread whose chunk finished before the one ahead of it go on: a thread that waited at
    /// `threads` chunks ahead stalled on every chunk that finished out of order (two threads on
    /// a million points: 1.0x one thread, 1.7x with the slack). A chunk that ran out of memory
    /// or past the limit, or a growth of the list that would, sets `out.failure`.
    pub fn run_chunks<R: Sync, C: Default + Send>(
        &mut self,
        (chunking, items): (Chunking, usize),
        ranges: &[R],
        states: &mut Vec<C>,
        out: &mut PairBuffers,
        work: impl Fn(&R, &mut C, &mut PairBuffers) + Sync,
    ) {
        // The pool's threads are the call's (or rayon's global ones, where the call's could
        // not be started): the rules below hold for as many as run.
        let threads = rayon::current_num_threads();
        let wanted = chunk_columns(out.wanted);
        let rows = out.len();
        let slots = out.slots();
        let waiting = (0..ranges.len()).map(|_| None).collect();
        let order = Mutex::new(Order {
            next: 0,
            waiting,
            out,
            rows,
            slots,
            copying: 0,
            growing: false,
            held: 0,
            stop: false,
            sleeping: 0,
        });
        let caught_up = Condvar::new();
        let free = Mutex::new(std::mem::take(&mut self.buffers));
        let shared_states = Mutex::new(std::mem::take(states));
        let claimed = AtomicUsize::new(0);
        let worker = || {
            // A worker that panics stops the others instead of leaving them waiting for it.
            let _stop = StopOnPanic(&order, &caught_up);
            let mut state = lock(&shared_states).pop().unwrap_or_default();
            loop {
                let c = claimed.fetch_add(1, Ordering::Relaxed);
                if c >= ranges.len() {
                    break;
                }
                {
                    let mut o = lock(&order);
                    while !o.stop && (c > o.next + threads || o.held > threads) {
                        o = sleep(o, &caught_up);
                    }
                    if o.stop {
                        break;
                    }
                    o.held += 1;
                }
                let mut buffer = lock(&free).pop().unwrap_or_default();
                buffer.reset(wanted);
                work(&ranges[c], &mut state, &mut buffer);
                let (placed, slots, done) = Order::finish(&order, &caught_up, c, buffer);
                for (at, chunk) in &placed {
                    // SAFETY: `finish` gave this chunk rows no other chunk has, within the
                    // capacity of `slots`, and the list grows only while no copy is counted.
                    #[allow(unsafe_code)]
                    unsafe {
                        slots.write(*at, chunk)
                    };
                }
                let (copied, returned) = (!placed.is_empty(), done.len() + placed.len());
                lock(&free).extend(done.into_iter().chain(placed.into_iter().map(|(_, chunk)| chunk)));
                let wake = {
                    let mut o = lock(&order);
                    o.copying -= usize::from(copied);
                    o.held -= returned;
                    o.sleeping > 0
                };
                // A notification is a system call even when no thread waits.
                if wake {
                    caught_up.notify_all();
                }
            }
            lock(&shared_states).push(state);
        };
        rayon::broadcast(|_| worker());
        let order = order.into_inner().unwrap_or_else(PoisonError::into_inner);
        let mut buffers = free.into_inner().unwrap_or_else(PoisonError::into_inner);
        // Chunks still waiting after a failure.
        buffers.extend(order.waiting.into_iter().flatten());
        self.buffers = buffers;
        *states = shared_states.into_inner().unwrap_or_else(PoisonError::into_inner);
        let rows = if order.out.failure.is_some() {
            0
        } else {
            // SAFETY: every chunk given rows below `order.rows` was copied there (the workers
            // have returned), within the capacity the last slots were taken at.
            #[allow(unsafe_code)]
            unsafe {
                order.out.set_rows(order.rows)
            };
            order.rows
        };
        self.last_run[chunking.kind] = (rows, items);
    }

    /// Bytes of the chunk buffers.
    pub fn chunk_bytes(&self) -> usize {
        self.buffers.iter().map(PairBuffers::bytes).sum::<usize>() + vec_bytes(&self.buffers)
    }
}

/// The columns of a chunk of a list of the `wanted` columns: the same, with 32-bit indices (a
/// list of 64-bit ones widens them as it copies them, while they are in the core's cache).
fn chunk_columns(wanted: Wanted) -> Wanted {
    Wanted { wide: false, ..wanted }
}

/// The chunks that wait for the ones before them and the rows given so far: under one lock,
/// chunks get their offsets strictly in order.
struct Order<'a> {
    /// The first chunk without an offset.
    next: usize,
    waiting: Vec<Option<PairBuffers>>,
    out: &'a mut PairBuffers,
    /// Rows of `out` given to chunks so far (its length once they are copied).
    rows: usize,
    /// Where the chunks are copied; taken again whenever the list grows.
    slots: RowSlots,
    /// Threads copying chunks into `out` outside the lock: the list may not grow meanwhile.
    copying: usize,
    /// Chunk buffers out of the free ones (being filled, waiting, being copied): at most one
    /// more than the threads, so that copies outside the lock cost no more memory than the
    /// in-order wait already holds (a chunk per thread) and one copy under way.
    held: usize,
    /// A thread waits for those copies to grow the list, holding the next chunk: chunks that
    /// finish meanwhile wait for it to place them.
    growing: bool,
    /// The list failed, or a worker panicked: the others take no more chunks.
    stop: bool,
    /// Threads waiting on the condition variable: the others wake them only when there are.
    sleeping: usize,
}

/// Chunks given their rows, with the slots to copy them through; and chunks whose buffers are
/// free without a copy (after a failure).
type Placed = (Vec<(usize, PairBuffers)>, RowSlots, Vec<PairBuffers>);

/// Waits on `caught_up` with the order's lock `o`, counted in `sleeping` meanwhile.
fn sleep<'g, 'a>(mut o: MutexGuard<'g, Order<'a>>, caught_up: &Condvar) -> MutexGuard<'g, Order<'a>> {
    o.sleeping += 1;
    let mut o = caught_up.wait(o).unwrap_or_else(PoisonError::into_inner);
    o.sleeping -= 1;
    o
}

impl Order<'_> {
    /// Chunk `c` is finished: gives it, and the chunks after it that were waiting for it, their
    /// rows in the list. The caller copies the chunks returned and then uncounts its copy
    /// (`copying`), which this counts when it returns any.
    fn finish(order: &Mutex<Order>, caught_up: &Condvar, c: usize, chunk: PairBuffers) -> Placed {
        let mut o = lock(order);
        o.waiting[c] = Some(chunk);
        let (mut placed, mut done) = (Vec::new(), Vec::new());
        if o.growing {
            return (placed, o.slots, done);
        }
        loop {
            let next = o.next;
            let Some(chunk) = o.waiting.get_mut(next).and_then(Option::take) else {
                break;
            };
            o.next += 1;
            if o.out.failure.is_some() {
                done.push(chunk);
                continue;
            }
            if let Some(failure) = &chunk.failure {
                o.out.failure = Some(failure.clone());
                done.push(chunk);
                continue;
            }
            let end = o.rows + chunk.len();
            if end > o.slots.capacity() {
                // Growing moves the columns: first the rows given out must all be written,
                // this thread's own (copied here, under the lock: growth is rare, and none
                // in the steady state of a list kept from call to call) and the others'.
                for (at, chunk) in placed.drain(..) {
                    // SAFETY: as for the copies outside the lock; no growth since the slots.
                    #[allow(unsafe_code)]
                    unsafe {
                        o.slots.write(at, &chunk)
                    };
                    done.push(chunk);
                }
                o.growing = true;
                while o.copying > 0 && !o.stop {
                    o = sleep(o, caught_up);
                }
                o.growing = false;
                if o.stop {
                    // A worker panicked (its copy may never end): the call fails anyway.
                    done.push(chunk);
                    continue;
                }
                let rows = o.rows;
                // SAFETY: every row below `rows` is written: no copy is under way, and this
                // thread's own were just made.
                #[allow(unsafe_code)]
                unsafe {
                    o.out.set_rows(rows)
                };
                if let Err(failure) = o.out.reserve_rows(end) {
                    o.out.failure = Some(failure);
                    done.push(chunk);
                    continue;
                }
                o.slots = o.out.slots();
            }
            placed.push((o.rows, chunk));
            o.rows = end;
        }
        o.stop |= o.out.failure.is_some();
        if !placed.is_empty() {
            o.copying += 1;
        }
        (placed, o.slots, done)
    }
}

/// Sets `stop` and wakes the waiting workers when the worker holding it unwinds.
struct StopOnPanic<'a, 'b>(&'a Mutex<Order<'b>>, &'a Condvar);

impl Drop for StopOnPanic<'_, '_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            lock(self.0).stop = true;
            self.1.notify_all();
        }
    }
}

/// A lock that a panicking worker left poisoned still guards valid data: the panic itself
/// reaches the caller through rayon.
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Contiguous leaf ranges of about `per_chunk` points each, from the leaf starts of points
/// sorted by leaf.
pub(crate) fn leaf_chunks(start: &[u32], points: usize, per_chunk: usize) -> Vec<Range<usize>> {
    let leaves = start.len() - 1;
    let chunks = (points / per_chunk.max(1)).max(1);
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

/// Ranges of `per_chunk` Verlet candidates.
pub(crate) fn candidate_chunks(candidates: usize, per_chunk: usize) -> Vec<Range<usize>> {
    (0..candidates).step_by(per_chunk.max(1)).map(|a| a..(a + per_chunk).min(candidates)).collect()
}
