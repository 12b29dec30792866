//! How many threads a batch call uses (`threads=` of `Scene.check_batch`, `Humanoid.ik_batch`).
//!
//! A batch splits its rows over Rayon's threads, each with its own workspace (a `Checker`, a
//! configuration buffer), made once per piece of work, never per row; every row is computed
//! exactly as the single-thread path computes it, so the results are the same whatever the
//! thread count. Rows are grouped in pieces of at least [`MIN_ROWS_PER_TASK`] so that a
//! workspace's set-up is paid rarely.

use pyo3::prelude::*;

use crate::errors::invalid_argument;

/// The fewest rows one Rayon task takes (a workspace is made per task).
pub const MIN_ROWS_PER_TASK: usize = 64;

/// Where a batch runs.
pub enum Threads {
    /// In the calling thread (the single-thread path; `threads=1`).
    One,
    /// On Rayon's global pool: all cores (`threads=None`; `RAYON_NUM_THREADS` caps it).
    All,
    /// On a pool of its own of this many threads.
    Exactly(usize),
}

/// `threads=` as given from Python: None (all cores) or a whole number >= 1.
pub fn parse_threads(py: Python<'_>, threads: Option<i64>) -> PyResult<Threads> {
    match threads {
        None => Ok(Threads::All),
        Some(1) => Ok(Threads::One),
        Some(k) if k > 1 => Ok(Threads::Exactly(k as usize)),
        Some(k) => Err(invalid_argument(py, format!("threads: expected None (all cores) or a whole number >= 1, got {k}"))),
    }
}

impl Threads {
    /// Runs `parallel` (which uses Rayon's parallel iterators) where `self` says, or `serial`
    /// for one thread. A panic in either reaches the caller (and `guard`) as a panic.
    pub fn run<R: Send>(&self, serial: impl FnOnce() -> R, parallel: impl FnOnce() -> R + Send) -> Result<R, String> {
        match self {
            Threads::One => Ok(serial()),
            Threads::All => Ok(parallel()),
            Threads::Exactly(k) => {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(*k).build().map_err(|e| format!("threads: cannot start {k} threads: {e}"))?;
                Ok(pool.install(parallel))
            }
        }
    }
}
