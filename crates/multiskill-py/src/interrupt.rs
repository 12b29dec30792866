//! Batch work that Ctrl-C can stop: the rows are processed with the GIL released in slices
//! of about `SLICE`, and between slices Python's signal handlers run (a KeyboardInterrupt
//! raised there ends the batch). Issue #19: a long `check_batch` ignored Ctrl-C until it
//! finished.

use std::ops::Range;
use std::time::{Duration, Instant};

use pyo3::prelude::*;

/// How long one slice runs before the signals are looked at: short enough that Ctrl-C feels
/// immediate, long enough that re-taking the GIL costs nothing next to the work.
const SLICE: Duration = Duration::from_millis(50);

/// Calls `work(range)` on consecutive ranges covering `0..n`, each with the GIL released,
/// sized so that a range takes about `SLICE` (the first is one row; each next one is scaled
/// by the time the last took). Returns early with Python's error when a signal handler
/// raises one, or with an `InvalidArgumentError` when `work` fails (its message).
pub fn in_slices<F>(py: Python<'_>, n: usize, mut work: F) -> PyResult<()>
where
    F: FnMut(Range<usize>) -> Result<(), String> + Send,
{
    let (mut start, mut rows) = (0, 1usize);
    while start < n {
        let end = (start + rows).min(n);
        let (done, took) = py.detach(|| {
            let t = Instant::now();
            (work(start..end), t.elapsed())
        });
        done.map_err(|m| crate::errors::invalid_argument(py, m))?;
        start = end;
        py.check_signals()?;
        // Scale the next slice to SLICE, at most ×8 at a time (the first rows may be cheap).
        let per_row = took.as_secs_f64() / (rows as f64);
        let want = if per_row > 0.0 { (SLICE.as_secs_f64() / per_row) as usize } else { rows * 8 };
        rows = want.clamp(1, rows.saturating_mul(8));
    }
    Ok(())
}
