//! The batched calls' blocks: rows handed to rayon with the GIL released, the GIL taken
//! between two blocks to check for signals (Ctrl-C).

use crate::errors::IntoPyResult;
use pyo3::prelude::*;

/// Rows per block of the batched robot calls: between two blocks the GIL is taken to check
/// for signals, so Ctrl-C lands within a fraction of a second however large the batch.
pub(crate) const SIGNAL_BLOCK: usize = 8192;

/// Runs `f` on blocks of [`SIGNAL_BLOCK`] rows of `qs` (K × n) and `out` (K × per) with the
/// GIL released, checking for signals between blocks.
pub(crate) fn blocked<F>(
    py: Python<'_>,
    n: usize,
    per: usize,
    qs: &[f64],
    out: &mut [f64],
    f: F,
) -> PyResult<()>
where
    F: Fn(&[f64], &mut [f64]) -> osmc_core::Result<()> + Sync,
{
    blocked_by(py, SIGNAL_BLOCK, n, per, qs, out, f)
}

/// [`blocked`] with `block` rows per block (fewer for costlier rows, e.g. the MLP). `qs` is
/// checked as a whole first, so errors name the row of the whole batch.
pub(crate) fn blocked_by<F>(
    py: Python<'_>,
    block: usize,
    n: usize,
    per: usize,
    qs: &[f64],
    out: &mut [f64],
    f: F,
) -> PyResult<()>
where
    F: Fn(&[f64], &mut [f64]) -> osmc_core::Result<()> + Sync,
{
    osmc_core::batch::check_rows(n, "Q", qs).py_err()?;
    if per == 0 || qs.is_empty() {
        return Ok(());
    }
    for (qb, ob) in qs.chunks(block * n).zip(out.chunks_mut(block * per)) {
        py.detach(|| f(qb, ob)).py_err()?;
        py.check_signals()?;
    }
    Ok(())
}
