//! The worker threads that the parallel loops (pair forces, the Langevin update, the
//! per-aggregate analysis) share: rayon's global pool, sized once by `--threads`.
//!
//! Results never depend on the number of threads: each particle's Brownian draws come from its
//! own stream, parallel loops write one slot per item, and every sum over items runs in item
//! order afterwards (`tests/threads.rs` compares every output file of 1- and 2-thread runs).

use crate::error::{Error, Result};

/// Sizes the global pool: `Some(n)` threads (n >= 1), or all cores when `None`. Call once,
/// before any parallel work.
pub fn configure(threads: Option<usize>) -> Result<()> {
    let Some(n) = threads else { return Ok(()) };
    if n == 0 {
        return Err(Error::Input("--threads 0: allowed 1 or more".into()));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build_global()
        .map_err(|e| Error::Input(format!("--threads {n}: the thread pool could not start ({e})")))
}

/// Threads the parallel loops use (the global pool's size).
pub fn count() -> usize {
    rayon::current_num_threads()
}
