//! The observed counts: samples drawn in parallel work units and binned into integer counts, with
//! the hot loop compiled for wider vector units and picked at run time.

use super::source::{Bad, Source, earliest};
use crate::stats::domain::{DomainPoint, Grid};
use rayon::prelude::*;

/// Sample one work unit and add it to `hist`; returns the unit's first invalid sample. Compiled
/// for the baseline and, picked at run time, for AVX2 and AVX-512: the copies compute
/// bit-identical results (IEEE operations lane by lane, and Rust never contracts `a * b + c` into
/// an FMA on its own); they only run faster.
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512dq+avx512vl+avx2+fma+bmi1+bmi2",
    "x86_64+avx2+fma+bmi1+bmi2",
))]
fn process_chunk<P: DomainPoint, S: Source<P>>(
    src: &S,
    grid: &Grid,
    chunk: u64,
    n: usize,
    hist: &mut [u32],
) -> Bad<P> {
    src.fill(chunk, n, grid, hist)
}

/// Histogram of `samples` draws from `src` on `grid`, and the first invalid sample if any.
pub fn histogram<P: DomainPoint, S: Source<P>>(
    src: &S,
    grid: &Grid,
    samples: u64,
) -> (Vec<u64>, Bad<P>) {
    let units = samples.div_ceil(src.unit().max(1));
    histogram_units(src, grid, samples, 0..units)
}

/// Which copy of the hot loops this machine runs (`avx512`, `avx2` or `baseline`): the copies
/// compute the same bits, but a sharded run records the path in its fingerprint.
pub fn simd_path() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        let avx2 = is_x86_feature_detected!("avx2")
            && is_x86_feature_detected!("fma")
            && is_x86_feature_detected!("bmi1")
            && is_x86_feature_detected!("bmi2");
        let avx512 = is_x86_feature_detected!("avx512f")
            && is_x86_feature_detected!("avx512dq")
            && is_x86_feature_detected!("avx512vl");
        if avx2 && avx512 {
            return "avx512";
        }
        if avx2 {
            return "avx2";
        }
    }
    "baseline"
}

/// The counts of the work units `units` of a test of `samples` draws (unit `k` holds samples
/// `k * unit ..`, the last one possibly short): a shard of a test counts a range of units, and
/// counts of consecutive ranges add up to [`histogram`]'s exactly.
///
/// Work units are taken one at a time (rayon's default splitting hands out runs of units, and the
/// thread holding the last run works alone while the other idles); each thread adds into its own
/// counts, and the counts are integers, so the sum is the same for any thread count and schedule.
pub fn histogram_units<P: DomainPoint, S: Source<P>>(
    src: &S,
    grid: &Grid,
    samples: u64,
    range: std::ops::Range<u64>,
) -> (Vec<u64>, Bad<P>) {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::{Mutex, PoisonError, TryLockError};
    let cells = grid.cells();
    let unit = src.unit().max(1);
    let units = range.end.min(samples.div_ceil(unit));
    // Counts are u32 within a pass (half the cache footprint of u64, which the scatter feels); a
    // pass covers fewer than 2^32 samples, so no cell can overflow, and passes add up in u64.
    let units_per_pass = (u32::MAX as u64 / unit).max(1);
    // One accumulator per thread of the current pool, allocated by the thread that first uses it.
    let accs: Vec<Mutex<(Vec<u32>, Bad<P>)>> = (0..rayon::current_num_threads())
        .map(|_| Mutex::new((Vec::new(), None)))
        .collect();
    let spill: Mutex<Vec<(Vec<u32>, Bad<P>)>> = Mutex::new(Vec::new());
    let add_unit = |(h, b): &mut (Vec<u32>, Bad<P>), u: u64, n: usize| {
        if h.is_empty() {
            h.resize(cells, 0);
        }
        let found = process_chunk(src, grid, u, n, h);
        *b = earliest(b.take(), found);
    };
    // A unit that unwinds (a batch callback aborting the test, or a panic) decides the test; the
    // units not yet started are skipped, so a long test ends within one unit of the abort (a
    // Ctrl-C from Python cancels the callbacks and must not wait for 10^9 more samples).
    let stop = AtomicBool::new(false);
    struct StopOnUnwind<'a>(&'a AtomicBool);
    impl Drop for StopOnUnwind<'_> {
        fn drop(&mut self) {
            if std::thread::panicking() {
                self.0.store(true, Ordering::Relaxed);
            }
        }
    }
    let mut total = vec![0u64; cells];
    let mut bad = None;
    let mut first = range.start;
    while first < units {
        let last = (first + units_per_pass).min(units);
        (first as usize..last as usize)
            .into_par_iter()
            .with_max_len(1)
            .for_each(|u| {
                if stop.load(Ordering::Relaxed) {
                    return;
                }
                let _stop = StopOnUnwind(&stop);
                let u = u as u64;
                let n = (samples - u * unit).min(unit) as usize;
                let slot = rayon::current_thread_index().unwrap_or(0) % accs.len();
                match accs[slot].try_lock() {
                    Ok(mut acc) => add_unit(&mut acc, u, n),
                    Err(TryLockError::Poisoned(e)) => add_unit(&mut e.into_inner(), u, n),
                    // Only if the sampler itself calls rayon and this thread, waiting inside it,
                    // takes another unit: count that unit apart (never block on our own lock).
                    Err(TryLockError::WouldBlock) => {
                        let mut own = (Vec::new(), None);
                        add_unit(&mut own, u, n);
                        spill
                            .lock()
                            .unwrap_or_else(PoisonError::into_inner)
                            .push(own);
                    }
                }
            });
        let mut spilled =
            std::mem::take(&mut *spill.lock().unwrap_or_else(PoisonError::into_inner));
        for acc in &accs {
            let mut acc = acc.lock().unwrap_or_else(PoisonError::into_inner);
            spilled.push(std::mem::take(&mut *acc));
        }
        for (h, b) in spilled {
            for (t, v) in total.iter_mut().zip(&h) {
                *t += *v as u64;
            }
            bad = earliest(bad, b);
        }
        first = last;
    }
    (total, bad)
}
