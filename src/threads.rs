//! The worker threads that the parallel loops (pair forces, the Langevin update, the
//! per-aggregate analysis) share: rayon's global pool, sized once by `--threads`.
//!
//! Results never depend on the number of threads: each particle's Brownian draws come from its
//! own stream, parallel loops write one slot per item, and every sum over items runs in item
//! order afterwards (`tests/threads.rs` compares every output file of 1- and 2-thread runs).

use crate::error::{Error, Result};

/// Sizes the global pool: `Some(n)` threads (n >= 1), or all cores when `None`. Call once,
/// before any parallel work. Its threads get the main thread's 8 MiB of stack: a command runs on
/// one of them ([`on_pool`]).
pub fn configure(threads: Option<usize>) -> Result<()> {
    if threads == Some(0) {
        return Err(Error::Input("--threads 0: allowed 1 or more".into()));
    }
    let builder = rayon::ThreadPoolBuilder::new().stack_size(WORKER_STACK_BYTES);
    let builder = match threads {
        Some(n) => builder.num_threads(n),
        None => builder,
    };
    builder.build_global().map_err(|e| match threads {
        Some(n) => Error::Input(format!("--threads {n}: the thread pool could not start ({e})")),
        None => Error::Input(format!("the thread pool could not start ({e})")),
    })
}

/// Stack of each worker thread (bytes): the main thread's on Linux.
const WORKER_STACK_BYTES: usize = 8 << 20;

/// Runs `command` on a worker thread of the global pool and waits for it. Its parallel loops then
/// start from inside the pool: called from the main thread instead, each loop that splits puts
/// the caller to sleep and wakes a worker, and back (two futex calls a loop; about 1 s of system
/// time in 4.5 s of a 4000-sphere run of 1500 steps on one thread).
pub fn on_pool<R: Send>(command: impl FnOnce() -> R + Send) -> R {
    rayon::scope(|_| command())
}

/// Threads the parallel loops use (the global pool's size).
pub fn count() -> usize {
    rayon::current_num_threads()
}

/// `a` and `b`, beside each other on two threads when `parallel`, else one after the other (the
/// same results either way when they share nothing). A join called from outside the pool, as the
/// run's step loop is, wakes a worker and puts the caller to sleep until it is done: tens of
/// microseconds, more than small work gains (a two-particle scene's step took 40 us instead of
/// 3 us with two joins a step).
pub fn join_if<RA: Send, RB: Send>(parallel: bool, a: impl FnOnce() -> RA + Send, b: impl FnOnce() -> RB + Send) -> (RA, RB) {
    if parallel {
        rayon::join(a, b)
    } else {
        (a(), b())
    }
}

/// Items per task of [`par_filter_map_into`].
const FILTER_CHUNK: usize = 1024;

/// Sets `out` to `make(item)` for each item of `items` that `keep` selects, in item order, made
/// in parallel into `out`'s own storage (no list of pieces to join, no allocation once `out` has
/// grown to the size it needs, no placeholder written first: a step's bonds are several
/// megabytes, and allocating them afresh each step cost page faults). `make` gives `Some`
/// exactly for the items `keep` selects (it panics otherwise, leaving `out` empty).
pub fn par_filter_map_into<T: Sync, U: Send>(
    items: &[T],
    out: &mut Vec<U>,
    keep: impl Fn(&T) -> bool + Sync,
    make: impl Fn(&T) -> Option<U> + Sync,
) {
    use rayon::prelude::*;
    let counts: Vec<usize> = items.par_chunks(FILTER_CHUNK).map(|c| c.iter().filter(|x| keep(x)).count()).collect();
    let total: usize = counts.iter().sum();
    out.clear();
    out.reserve(total);
    let mut pieces = Vec::with_capacity(counts.len());
    let mut rest = &mut out.spare_capacity_mut()[..total];
    for &n in &counts {
        let (piece, tail) = rest.split_at_mut(n);
        pieces.push(piece);
        rest = tail;
    }
    items.par_chunks(FILTER_CHUNK).zip(pieces).for_each(|(chunk, piece)| {
        let mut made = chunk.iter().filter_map(&make);
        for slot in piece.iter_mut() {
            slot.write(made.next().expect("make gives Some for every item keep selects"));
        }
    });
    // SAFETY: every one of the first `total` slots was written just above (each piece's slots
    // in turn, or the loop panicked before this line).
    unsafe { out.set_len(total) };
}

#[cfg(test)]
mod tests {
    use super::par_filter_map_into;

    #[test]
    fn filtered_items_come_out_in_order_whatever_the_threads_and_the_old_contents() {
        let items: Vec<u32> = (0..5000).collect();
        let expected: Vec<u64> = items.iter().filter(|&&x| x % 3 == 1).map(|&x| u64::from(x) * 7).collect();
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let mut out = vec![99u64; 12_000];
            pool.install(|| par_filter_map_into(&items, &mut out, |&x| x % 3 == 1, |&x| (x % 3 == 1).then_some(u64::from(x) * 7)));
            assert_eq!(out, expected, "{threads} threads");
        }
        let mut out = vec![1u64; 3];
        par_filter_map_into(&items[..0], &mut out, |_| true, |&x| Some(u64::from(x)));
        assert!(out.is_empty());
    }
}
