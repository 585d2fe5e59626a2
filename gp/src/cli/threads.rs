//! The `--threads` option of the commands that evaluate in parallel.

/// Sizes rayon's global pool for `--threads T` (default: all cores). Results never depend on it.
pub(super) fn use_threads(threads: Option<usize>) -> anyhow::Result<()> {
    if let Some(t) = threads {
        anyhow::ensure!(t >= 1, "--threads must be at least 1");
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global()?;
    }
    Ok(())
}
