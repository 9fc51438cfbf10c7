//! Pearson's chi-square goodness-of-fit test of a sampler against the density it claims.
//!
//! Procedure (after Mitsuba 3's `mitsuba.chi2`, with exact cell probabilities):
//! 1. draw N samples in fixed chunks of 2^16, each chunk from its own keyed stream, and count them
//!    in the cells of a [`Grid`] (integer counts, so the histogram is the same for any thread count);
//! 2. fail at once, with the reason, if a sample is NaN/infinite or leaves the domain, if the claimed
//!    density is NaN, negative or zero at a sampled point, or if an inverse misses its round trip;
//! 3. expected count per cell = N x the integral of the density over the cell
//!    ([`super::domain::cell_integrals`], exact at support boundaries); fail if the density returns
//!    NaN/negative values, integrates to something other than 1, or if samples land in cells where it
//!    integrates to 0;
//! 4. pool cells with expected count < 5 (ascending order, as Mitsuba does), compute
//!    `X^2 = sum (O - E)^2 / E` with `dof = cells - 1`, and the p-value `P(chi^2_dof >= X^2)` with
//!    statrs' survival function (accurate far into the tail, unlike `1 - cdf`);
//! 5. accept iff every check passed and `p >= alpha`. Under the null hypothesis, p is uniform, so a
//!    correct sampler is rejected with probability alpha: the test's false-alarm rate.

use super::domain::{
    CellIntegrals, DensityFault, Domain, DomainError, DomainPoint, Grid, Invalid, SLOW,
    cell_integrals,
};
use crate::rng::{self, Counter};
use crate::support::Support;
use crate::warp::Warp;
use glam::DVec2;
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use serde::Serialize;
use statrs::distribution::{ChiSquared, ContinuousCDF};

/// Samples per chunk of a stream-consuming sampler (each chunk reads its own keyed stream); fixed,
/// never derived from the thread count.
pub const CHUNK: u64 = 1 << 16;
/// Samples per work unit of a map (its samples depend on their index only, so units can be small
/// enough to balance the threads: at 5 ns per sample a unit is about 0.1 ms).
pub const MAP_UNIT: u64 = 1 << 14;
const BATCH: usize = 256;

/// Settings of one test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Config {
    /// Number of samples N.
    pub samples: u64,
    /// Master seed; the test's stream is keyed by (seed, test name).
    pub seed: u64,
    /// Cells `[nx, ny]` (sphere: `[phi, z]`); `None` picks [`default_resolution`].
    pub resolution: Option<[u32; 2]>,
    /// Significance level of this one test (its false-alarm rate).
    pub alpha: f64,
    /// Cells whose expected count is below this are pooled.
    pub min_expected: f64,
    /// How many of the first samples have their density checked (NaN, negative, zero).
    pub pdf_checks: u64,
    /// How many of the first samples have their inverse round trip checked.
    pub inverse_checks: u64,
    /// Largest allowed `|u - inverse(sample(u))|` (max norm).
    pub inverse_tolerance: f64,
    /// Largest allowed `|integral of pdf - 1|`.
    pub integral_tolerance: f64,
    /// How many of the first points to keep for scatter plots.
    pub keep_points: usize,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            samples: 1_000_000,
            seed: 0,
            resolution: None,
            alpha: 0.01,
            min_expected: 5.0,
            pdf_checks: 4096,
            inverse_checks: 4096,
            inverse_tolerance: 1e-6,
            integral_tolerance: 1e-3,
            keep_points: 2000,
        }
    }
}

/// Default resolution: 64 cells on a line, 50 x 50 in the plane, 101 (phi) x 50 (z) on the sphere.
pub fn default_resolution(domain: &Domain) -> [u32; 2] {
    match domain {
        Domain::Line { .. } => [64, 1],
        Domain::Plane { .. } => [50, 50],
        Domain::Sphere => [101, 50],
    }
}

/// Observed and expected counts per cell (for plots; not serialised).
#[derive(Debug, Clone, PartialEq)]
pub struct Histogram {
    /// Cells along x (phi on the sphere).
    pub nx: u32,
    /// Cells along y (z on the sphere).
    pub ny: u32,
    /// Observed counts, row-major.
    pub observed: Vec<u64>,
    /// Expected counts, row-major.
    pub expected: Vec<f64>,
}

/// The result of one test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    /// Warp name with parameters.
    pub name: String,
    /// Histogram domain.
    pub domain: Domain,
    /// Number of samples drawn.
    pub samples: u64,
    /// Cells `[nx, ny]`.
    pub resolution: [u32; 2],
    /// Pearson's statistic, when it could be computed.
    pub statistic: Option<f64>,
    /// Degrees of freedom (pooled cells - 1).
    pub dof: Option<u32>,
    /// P-value `P(chi^2_dof >= statistic)`.
    pub p_value: Option<f64>,
    /// Significance level the p-value was compared to.
    pub alpha: f64,
    /// Whether the test accepted the claimed density.
    pub accepted: bool,
    /// Why it was accepted or rejected (the first failed check).
    pub reason: String,
    /// Integral of the claimed density over the domain.
    pub pdf_integral: Option<f64>,
    /// Cells that entered the statistic after pooling.
    pub cells_used: u32,
    /// Cells merged into pools because their expected count was small.
    pub cells_pooled: u32,
    /// Largest inverse round-trip error seen, if the warp has an inverse.
    pub max_inverse_error: Option<f64>,
    /// Cells whose expected count's cubature hit its depth limit before its tolerance (0 when the
    /// support is described completely; otherwise those cells may be slightly off).
    pub unconverged_cells: u32,
    /// Counts, for plots.
    #[serde(skip)]
    pub histogram: Option<Histogram>,
    /// First points in parameter coordinates, for scatter plots.
    #[serde(skip)]
    pub points: Vec<DVec2>,
}

/// Where samples come from: either a deterministic map of uniform points, or a sampler that
/// consumes a stream (rejection sampling).
pub trait Source<P: DomainPoint>: Sync {
    /// Samples per work unit: unit `k` holds samples `k * UNIT ..`.
    const UNIT: u64;
    /// Draw the `n` samples of unit `unit` and add them to `hist` (cells of `grid`); return the
    /// unit's first invalid sample.
    fn fill(&self, unit: u64, n: usize, grid: &Grid, hist: &mut [u32]) -> Bad<P>;
    /// The first `n` samples in order (for checks and plots).
    fn first(&self, n: u64) -> Vec<P>;
    /// The uniform input of sample `i`, for maps (`None` for samplers consuming a stream).
    fn input_of(&self, i: u64) -> Option<DVec2>;
}

/// Count one sample whose fast bin is `b` (exact path when `b` is [`SLOW`]).
#[inline(always)]
fn count<P: DomainPoint>(
    b: u32,
    index: u64,
    p: impl FnOnce() -> P,
    grid: &Grid,
    hist: &mut [u32],
    bad: &mut Bad<P>,
) {
    // One bounds check decides both "fast bin" and "in range": SLOW (u32::MAX) is never a cell
    // index (grids have at most 4096^2 cells), so it falls through to the exact path. Testing
    // `b != SLOW` before an indexed add cost two branches per sample (the loop took ~2.5x longer).
    if let Some(c) = hist.get_mut(b as usize) {
        *c += 1;
        return;
    }
    let p = p();
    match p.bin_exact(grid) {
        Ok(c) => hist[c as usize] += 1,
        Err(e) => {
            if bad.is_none() {
                *bad = Some((index, e, p));
            }
        }
    }
}

/// A map `u -> P` of uniform points; sample `i` uses `u_i = (U(2i), U(2i+1))` of a counter-based
/// stream, so it does not depend on chunking at all.
pub struct MapSource<F> {
    counter: Counter,
    map: F,
}

impl<F> MapSource<F> {
    /// The map `f`, fed by the stream with key `key`.
    pub fn new(key: u64, map: F) -> Self {
        MapSource {
            counter: Counter { key },
            map,
        }
    }

    /// The uniform input of sample `i`.
    #[inline(always)]
    pub fn input(&self, i: u64) -> DVec2 {
        DVec2::new(
            rng::u64_to_unit52(self.counter.u64_at(2 * i)),
            rng::u64_to_unit52(self.counter.u64_at(2 * i + 1)),
        )
    }
}

impl<P: DomainPoint, F: Fn(DVec2) -> P + Sync> Source<P> for MapSource<F> {
    const UNIT: u64 = MAP_UNIT;

    /// Sampling and fast binning are fused in one branch-free loop (the point never leaves
    /// registers, so the loop vectorises); the rare samples the fast path cannot place are redrawn
    /// from their index and placed exactly.
    #[inline(always)]
    fn fill(&self, unit: u64, n: usize, grid: &Grid, hist: &mut [u32]) -> Bad<P> {
        let mut bad = None;
        let mut bins = [0u32; BATCH];
        let base = unit * MAP_UNIT;
        let mut done = 0usize;
        while done < n {
            let m = BATCH.min(n - done);
            let first = base + done as u64;
            let bins = &mut bins[..m];
            #[allow(clippy::needless_range_loop)]
            for i in 0..bins.len() {
                bins[i] = (self.map)(self.input(first + i as u64)).bin_fast(grid);
            }
            for (i, &b) in bins[..m].iter().enumerate() {
                let k = first + i as u64;
                count(b, k, || (self.map)(self.input(k)), grid, hist, &mut bad);
            }
            done += m;
        }
        bad
    }

    fn first(&self, n: u64) -> Vec<P> {
        (0..n as usize)
            .into_par_iter()
            .with_min_len(512)
            .map(|i| (self.map)(self.input(i as u64)))
            .collect()
    }

    fn input_of(&self, i: u64) -> Option<DVec2> {
        Some(self.input(i))
    }
}

/// A sampler consuming a stream: chunk `c` reads the PCG stream keyed by `(key, c)`.
pub struct StreamSource<F> {
    key: u64,
    sample: F,
}

impl<F> StreamSource<F> {
    /// The sampler `f`, fed by streams derived from `key`.
    pub fn new(key: u64, sample: F) -> Self {
        StreamSource { key, sample }
    }
}

impl<P: DomainPoint, F: Fn(&mut Pcg64Mcg) -> P + Sync> Source<P> for StreamSource<F> {
    const UNIT: u64 = CHUNK;

    fn fill(&self, chunk: u64, n: usize, grid: &Grid, hist: &mut [u32]) -> Bad<P> {
        let mut rng = rng::stream_from_key(rng::derive(self.key, chunk));
        let mut bad = None;
        let base = chunk * CHUNK;
        for i in 0..n {
            let p = (self.sample)(&mut rng);
            count(
                p.bin_fast(grid),
                base + i as u64,
                || p,
                grid,
                hist,
                &mut bad,
            );
        }
        bad
    }

    fn first(&self, n: u64) -> Vec<P> {
        let mut out = Vec::with_capacity(n as usize);
        let mut chunk = 0;
        while (out.len() as u64) < n {
            let mut rng = rng::stream_from_key(rng::derive(self.key, chunk));
            let take = (n - out.len() as u64).min(CHUNK);
            out.extend((0..take).map(|_| (self.sample)(&mut rng)));
            chunk += 1;
        }
        out
    }

    fn input_of(&self, _: u64) -> Option<DVec2> {
        None
    }
}

type Bad<P> = Option<(u64, Invalid, P)>;

/// What the checks of the first samples found: the first sample (lowest index) whose density is
/// not positive, the first whose inverse misses its round trip (index, error, u, inverse), and the
/// largest round-trip error.
#[derive(Default)]
struct Checks {
    bad_pdf: Option<(usize, f64)>,
    bad_inverse: Option<(usize, f64, DVec2, DVec2)>,
    max_inverse_error: Option<f64>,
}

impl Checks {
    /// Combine two blocks' findings (associative, so the result is the same for any split).
    fn merge(a: Checks, b: Checks) -> Checks {
        fn lowest<T>(x: Option<(usize, T)>, y: Option<(usize, T)>) -> Option<(usize, T)> {
            match (x, y) {
                (Some(x), Some(y)) => Some(if y.0 < x.0 { y } else { x }),
                (x, None) => x,
                (None, y) => y,
            }
        }
        let bad_inverse = lowest(
            a.bad_inverse.map(|(i, e, u, v)| (i, (e, u, v))),
            b.bad_inverse.map(|(i, e, u, v)| (i, (e, u, v))),
        )
        .map(|(i, (e, u, v))| (i, e, u, v));
        Checks {
            bad_pdf: lowest(a.bad_pdf, b.bad_pdf),
            bad_inverse,
            max_inverse_error: match (a.max_inverse_error, b.max_inverse_error) {
                (Some(x), Some(y)) => Some(x.max(y)),
                (x, y) => x.or(y),
            },
        }
    }
}

fn earliest<P>(a: Bad<P>, b: Bad<P>) -> Bad<P> {
    match (a, b) {
        (Some(x), Some(y)) => Some(if y.0 < x.0 { y } else { x }),
        (x, None) => x,
        (None, y) => y,
    }
}

/// Sample one work unit and add it to `hist`; returns the unit's first invalid sample.
#[inline(always)]
fn process_chunk<P: DomainPoint, S: Source<P>>(
    src: &S,
    grid: &Grid,
    chunk: u64,
    n: usize,
    hist: &mut [u32],
) -> Bad<P> {
    src.fill(chunk, n, grid, hist)
}

/// Runtime dispatch to copies of [`process_chunk`] compiled for wider vector units. The copies
/// compute bit-identical results (IEEE operations lane by lane, and Rust never contracts a*b+c into
/// an FMA on its own); they only run faster.
#[allow(unsafe_code)]
mod dispatch {
    use super::*;

    #[inline]
    pub(super) fn process<P: DomainPoint, S: Source<P>>(
        src: &S,
        grid: &Grid,
        chunk: u64,
        n: usize,
        hist: &mut [u32],
    ) -> Bad<P> {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::is_x86_feature_detected as has;
            if has!("avx512f")
                && has!("avx512dq")
                && has!("avx512vl")
                && has!("avx2")
                && has!("fma")
            {
                // SAFETY: `avx512` is only compiled with target features, all of which were just
                // detected on this CPU, so it executes no unsupported instruction.
                return unsafe { avx512(src, grid, chunk, n, hist) };
            }
            if has!("avx2") && has!("fma") {
                // SAFETY: as above, for AVX2 and FMA.
                return unsafe { avx2(src, grid, chunk, n, hist) };
            }
        }
        process_chunk(src, grid, chunk, n, hist)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,bmi1,bmi2")]
    fn avx2<P: DomainPoint, S: Source<P>>(
        src: &S,
        grid: &Grid,
        chunk: u64,
        n: usize,
        hist: &mut [u32],
    ) -> Bad<P> {
        process_chunk(src, grid, chunk, n, hist)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma,bmi1,bmi2")]
    fn avx512<P: DomainPoint, S: Source<P>>(
        src: &S,
        grid: &Grid,
        chunk: u64,
        n: usize,
        hist: &mut [u32],
    ) -> Bad<P> {
        process_chunk(src, grid, chunk, n, hist)
    }
}

/// Histogram of `samples` draws from `src` on `grid`, and the first invalid sample if any.
///
/// Work units are taken one at a time (rayon's default splitting hands out runs of units, and the
/// thread holding the last run works alone while the other idles); each thread adds into its own
/// counts, and the counts are integers, so the sum is the same for any thread count and schedule.
pub fn histogram<P: DomainPoint, S: Source<P>>(
    src: &S,
    grid: &Grid,
    samples: u64,
) -> (Vec<u64>, Bad<P>) {
    use std::sync::{Mutex, PoisonError, TryLockError};
    let cells = grid.cells();
    let units = samples.div_ceil(S::UNIT);
    // Counts are u32 within a pass (half the cache footprint of u64, which the scatter feels); a
    // pass covers fewer than 2^32 samples, so no cell can overflow, and passes add up in u64.
    let units_per_pass = u32::MAX as u64 / S::UNIT;
    // One accumulator per thread of the current pool, allocated by the thread that first uses it.
    let accs: Vec<Mutex<(Vec<u32>, Bad<P>)>> = (0..rayon::current_num_threads())
        .map(|_| Mutex::new((Vec::new(), None)))
        .collect();
    let spill: Mutex<Vec<(Vec<u32>, Bad<P>)>> = Mutex::new(Vec::new());
    let add_unit = |(h, b): &mut (Vec<u32>, Bad<P>), u: u64, n: usize| {
        if h.is_empty() {
            h.resize(cells, 0);
        }
        let found = dispatch::process(src, grid, u, n, h);
        *b = earliest(b.take(), found);
    };
    let mut total = vec![0u64; cells];
    let mut bad = None;
    let mut first = 0;
    while first < units {
        let last = (first + units_per_pass).min(units);
        (first as usize..last as usize)
            .into_par_iter()
            .with_max_len(1)
            .for_each(|u| {
                let u = u as u64;
                let n = (samples - u * S::UNIT).min(S::UNIT) as usize;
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

/// Memo of cell integrals per (domain, resolution): the expected counts of a test do not depend on
/// the seed, so studies that repeat a test over many seeds integrate once.
#[derive(Debug, Default)]
pub struct IntegralCache {
    map: std::sync::Mutex<Vec<CacheEntry>>,
}

/// (test name, domain, resolution) and its integrals.
type CacheEntry = (String, Domain, [u32; 2], Integrals);

/// Shared cell integrals, or the density's fault.
type Integrals = std::sync::Arc<Result<CellIntegrals, DensityFault>>;

impl IntegralCache {
    /// Keyed by the test's name (which names the density and its parameters), domain and
    /// resolution.
    fn get_or_compute(
        &self,
        name: &str,
        grid: &Grid,
        f: impl FnOnce() -> Result<Result<CellIntegrals, DensityFault>, DomainError>,
    ) -> Result<Integrals, DomainError> {
        let res = [grid.nx, grid.ny];
        let hit = self
            .map
            .lock()
            .expect("cache lock")
            .iter()
            .find(|(n, d, r, _)| n == name && *d == grid.domain && *r == res)
            .map(|e| e.3.clone());
        if let Some(hit) = hit {
            return Ok(hit);
        }
        let v = std::sync::Arc::new(f()?);
        self.map
            .lock()
            .expect("cache lock")
            .push((name.to_string(), grid.domain, res, v.clone()));
        Ok(v)
    }
}

/// Result of pooling and summing.
struct Pearson {
    statistic: f64,
    cells: u32,
    pooled: u32,
}

/// Pearson's statistic with Mitsuba's pooling: cells sorted by expected count (ties by index) are
/// accumulated into a pool until it reaches `min_expected`; a final small pool joins the last term.
fn pearson(observed: &[u64], expected: &[f64], min_expected: f64) -> Pearson {
    // Sorted by (expected, index): a total order, so the unstable sort is deterministic. The keys
    // are the bits of positive doubles (NaN and zero are left out), which order like the numbers,
    // and sort as plain integer pairs (faster than comparing through the indices).
    let mut keys: Vec<(u64, u32)> = Vec::with_capacity(expected.len());
    keys.extend(
        (0..expected.len())
            .filter(|&i| expected[i] > 0.0)
            .map(|i| (expected[i].to_bits(), i as u32)),
    );
    keys.sort_unstable();
    // At most one term per cell: allocated once (no regrowth, whose fresh pages fault).
    let mut terms: Vec<(f64, f64)> = Vec::with_capacity(keys.len());
    let (mut po, mut pe, mut pooled, mut in_pool) = (0.0, 0.0, 0u32, 0u32);
    for &(_, i) in &keys {
        let i = i as usize;
        let (o, e) = (observed[i] as f64, expected[i]);
        if e < min_expected || in_pool > 0 {
            po += o;
            pe += e;
            in_pool += 1;
            if pe >= min_expected {
                terms.push((po, pe));
                if in_pool > 1 {
                    pooled += in_pool;
                }
                (po, pe, in_pool) = (0.0, 0.0, 0);
            }
        } else {
            terms.push((o, e));
        }
    }
    if in_pool > 0 {
        if let Some(last) = terms.last_mut() {
            last.0 += po;
            last.1 += pe;
        } else {
            terms.push((po, pe));
        }
        pooled += in_pool;
    }
    let statistic = terms.iter().map(|&(o, e)| (o - e) * (o - e) / e).sum();
    Pearson {
        statistic,
        cells: terms.len() as u32,
        pooled,
    }
}

/// Upper-tail probability of the chi-square distribution: `P(chi^2_dof >= x)`.
pub fn chi2_sf(x: f64, dof: u32) -> f64 {
    if dof == 0 {
        return 1.0;
    }
    ChiSquared::new(dof as f64)
        .map(|d| d.sf(x))
        .unwrap_or(f64::NAN)
}

/// The Sidak-corrected per-test level giving a family-wise false-alarm rate `alpha` over `tests`
/// independent tests: `1 - (1 - alpha)^(1/tests)`.
pub fn sidak(alpha: f64, tests: usize) -> f64 {
    1.0 - (1.0 - alpha).powf(1.0 / tests.max(1) as f64)
}

fn fmt_point(c: impl std::fmt::Debug) -> String {
    format!("{c:?}")
}

/// Test `samples` drawn by `src` against the density `pdf` on `domain`, whose support is described
/// by `support`; `inverse` (for maps) is checked on the first samples. See the module docs.
#[allow(clippy::too_many_arguments)]
pub fn run<P, S, D, I>(
    name: &str,
    domain: Domain,
    support: &Support,
    src: &S,
    pdf: D,
    inverse: Option<I>,
    cfg: &Config,
) -> Result<Outcome, DomainError>
where
    P: DomainPoint,
    S: Source<P>,
    D: Fn(P) -> f64 + Sync,
    I: Fn(P) -> Option<DVec2> + Sync,
{
    run_cached(name, domain, support, src, pdf, inverse, cfg, None)
}

/// Most samples of one test (2^40).
pub const MAX_SAMPLES: u64 = 1 << 40;
/// Most samples whose density, inverse or position are checked or kept (`pdf_checks`,
/// `inverse_checks`, `keep_points`): 2^24, as they are held in memory.
pub const MAX_CHECKS: u64 = 1 << 24;

impl Config {
    /// Check the settings before anything is allocated: `samples` at most 2^40; `pdf_checks`,
    /// `inverse_checks` and `keep_points` at most 2^24; `alpha` in [0, 1]; `min_expected` and the
    /// tolerances not NaN or negative. (The resolution is checked with the domain.)
    pub fn validate(&self) -> Result<(), DomainError> {
        let bad = |msg: String| Err(DomainError::Config(msg));
        if self.samples > MAX_SAMPLES {
            return bad(format!(
                "samples = {} is above the limit of 2^40 = {MAX_SAMPLES}",
                self.samples
            ));
        }
        for (field, v) in [
            ("pdf_checks", self.pdf_checks),
            ("inverse_checks", self.inverse_checks),
            ("keep_points", self.keep_points as u64),
        ] {
            if v > MAX_CHECKS {
                return bad(format!(
                    "{field} = {v} is above the limit of 2^24 = {MAX_CHECKS}"
                ));
            }
        }
        if !(0.0..=1.0).contains(&self.alpha) {
            return bad(format!("alpha = {} must lie in [0, 1]", self.alpha));
        }
        for (field, v) in [
            ("min_expected", self.min_expected),
            ("inverse_tolerance", self.inverse_tolerance),
            ("integral_tolerance", self.integral_tolerance),
        ] {
            if !(v >= 0.0) {
                return bad(format!("{field} = {v} must be a number >= 0"));
            }
        }
        Ok(())
    }
}

/// The text of a panic payload (`panic!` with a message carries a `&str` or a `String`).
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(a panic without a message)".into())
}

/// A rejected outcome for a test whose code under test panicked.
fn panicked(name: String, domain: Domain, res: [u32; 2], cfg: &Config, msg: &str) -> Outcome {
    Outcome {
        name,
        domain,
        samples: cfg.samples,
        resolution: res,
        statistic: None,
        dof: None,
        p_value: None,
        alpha: cfg.alpha,
        accepted: false,
        reason: format!("the warp panicked: {msg}"),
        pdf_integral: None,
        cells_used: 0,
        cells_pooled: 0,
        max_inverse_error: None,
        unconverged_cells: 0,
        histogram: None,
        points: Vec::new(),
    }
}

/// [`run`] with an optional [`IntegralCache`] shared by repeated tests of the same density.
///
/// A panic in the code under test (the source, `pdf` or `inverse`, on any thread of the
/// parallel passes) is caught: the outcome is rejected, its reason "the warp panicked: " and the
/// panic's message. (The panic hook still prints the panic as usual, on standard error.)
#[allow(clippy::too_many_arguments)]
pub fn run_cached<P, S, D, I>(
    name: &str,
    domain: Domain,
    support: &Support,
    src: &S,
    pdf: D,
    inverse: Option<I>,
    cfg: &Config,
    cache: Option<&IntegralCache>,
) -> Result<Outcome, DomainError>
where
    P: DomainPoint,
    S: Source<P>,
    D: Fn(P) -> f64 + Sync,
    I: Fn(P) -> Option<DVec2> + Sync,
{
    cfg.validate()?;
    let res = cfg
        .resolution
        .unwrap_or_else(|| default_resolution(&domain));
    let grid = Grid::new(domain, res)?;
    // Rayon re-raises a panic of any worker on this thread once the parallel pass has finished.
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        run_checked(name, grid, support, src, pdf, inverse, cfg, cache)
    }))
    .unwrap_or_else(|payload| {
        Ok(panicked(
            name.to_string(),
            domain,
            res,
            cfg,
            &panic_message(payload.as_ref()),
        ))
    })
}

/// The body of [`run_cached`], on a validated config and grid.
#[allow(clippy::too_many_arguments)]
fn run_checked<P, S, D, I>(
    name: &str,
    grid: Grid,
    support: &Support,
    src: &S,
    pdf: D,
    inverse: Option<I>,
    cfg: &Config,
    cache: Option<&IntegralCache>,
) -> Result<Outcome, DomainError>
where
    P: DomainPoint,
    S: Source<P>,
    D: Fn(P) -> f64 + Sync,
    I: Fn(P) -> Option<DVec2> + Sync,
{
    let domain = grid.domain;
    let res = [grid.nx, grid.ny];
    let mut out = Outcome {
        name: name.to_string(),
        domain,
        samples: cfg.samples,
        resolution: res,
        statistic: None,
        dof: None,
        p_value: None,
        alpha: cfg.alpha,
        accepted: false,
        reason: String::new(),
        pdf_integral: None,
        cells_used: 0,
        cells_pooled: 0,
        max_inverse_error: None,
        unconverged_cells: 0,
        histogram: None,
        points: Vec::new(),
    };
    let mut fail: Option<String> = None;
    let note = |msg: String, fail: &mut Option<String>| {
        if fail.is_none() {
            *fail = Some(msg);
        }
    };

    // 1.-3. The histogram (with the validity of every sample), the density and inverse checks of
    // the first samples, and the expected counts do not depend on each other: side by side they
    // make one parallel phase instead of two.
    let compute = || cell_integrals(&grid, support, |c| pdf(P::from_param(c)));
    let n_first = cfg
        .pdf_checks
        .max(cfg.inverse_checks)
        .max(cfg.keep_points as u64)
        .min(cfg.samples);
    let first_checks = || {
        let first = src.first(n_first);
        // One parallel pass over the first samples checks everything (without a per-sample record:
        // each block keeps only its first offence and its largest round-trip error).
        let n_pdf = (cfg.pdf_checks as usize).min(first.len());
        let n_inv = if inverse.is_some() {
            (cfg.inverse_checks as usize).min(first.len())
        } else {
            0
        };
        let probe = |i: usize, p: P| {
            let mut c = Checks::default();
            // A sample the histogram rejects (not finite, outside the domain) ends the test with
            // that reason; the density and inverse are never asked about it.
            if p.bin_fast(&grid) == SLOW && p.bin_exact(&grid).is_err() {
                return c;
            }
            if i < n_pdf {
                let v = pdf(p);
                if !(v > 0.0) {
                    c.bad_pdf = Some((i, v));
                }
            }
            if let (true, Some(inv)) = (i < n_inv, &inverse)
                && let Some(u) = src.input_of(i as u64)
                && let Some(back) = inv(p)
            {
                let err = if P::DOMAIN == "line" {
                    (back.x - u.x).abs()
                } else {
                    (back - u).abs().max_element()
                };
                let err = if err.is_nan() { f64::INFINITY } else { err };
                c.max_inverse_error = Some(err);
                if err > cfg.inverse_tolerance {
                    c.bad_inverse = Some((i, err, u, back));
                }
            }
            c
        };
        let checks = first[..n_pdf.max(n_inv)]
            .par_iter()
            .with_min_len(256)
            .enumerate()
            .map(|(i, &p)| probe(i, p))
            .reduce(Checks::default, Checks::merge);
        let points: Vec<DVec2> = first[..cfg.keep_points.min(first.len())]
            .par_iter()
            .with_min_len(256)
            .map(|p| p.to_param())
            .collect();
        (first, checks, points)
    };
    let (caller, caller_cpu) = (
        rayon::current_thread_index(),
        crate::placement::current_cpu(),
    );
    let ((observed, bad), (integrals, (first, checks, points))) = rayon::join(
        || histogram(src, &grid, cfg.samples),
        || {
            // A worker that takes this half must not share a CPU with the caller, which samples
            // meanwhile (see `placement`).
            if let Some(cpu) = caller_cpu
                && rayon::current_thread_index() != caller
            {
                crate::placement::move_off(cpu, rayon::current_num_threads());
            }
            rayon::join(
                || match cache {
                    Some(c) => c.get_or_compute(name, &grid, compute),
                    None => compute().map(std::sync::Arc::new),
                },
                first_checks,
            )
        },
    );
    if let Some((i, why, p)) = bad {
        let msg = match why {
            Invalid::NonFinite => format!("sample {i} is not finite: {}", fmt_point(p)),
            Invalid::Outside => format!(
                "sample {i} lies outside the {} domain: {}",
                P::DOMAIN,
                fmt_point(p)
            ),
            Invalid::NotUnit(len) => format!(
                "sample {i} is not a unit vector (length {len}): {}",
                fmt_point(p)
            ),
        };
        out.reason = msg;
        return Ok(out);
    }

    out.points = points;
    if let Some((i, v)) = checks.bad_pdf {
        let p = first[i];
        let msg = if v == 0.0 {
            format!(
                "the pdf is 0 at sample {i} = {}: the warp produces points its density calls impossible",
                fmt_point(p)
            )
        } else {
            format!("the pdf is {v} at sample {i} = {}", fmt_point(p))
        };
        note(msg, &mut fail);
    }
    if inverse.is_some() {
        // `None` from the inverse means "no inverse here": such samples are skipped.
        if let Some((i, err, u, back)) = checks.bad_inverse {
            note(
                format!(
                    "the inverse misses its round trip by {err:.3e} at sample {i}: u = {}, inverse(sample(u)) = {}",
                    fmt_point(u),
                    fmt_point(back)
                ),
                &mut fail,
            );
        }
        out.max_inverse_error = checks.max_inverse_error;
    }
    drop(first);

    // 3. Expected counts.
    let integrals = integrals?;
    let integrals = match integrals.as_ref() {
        Ok(v) => {
            out.unconverged_cells = v.unconverged;
            &v.values
        }
        Err(DensityFault { at, value }) => {
            let (at, value) = (*at, *value);
            note(
                format!(
                    "the pdf is {value} at {} (found while integrating it)",
                    fmt_point(P::from_param(at))
                ),
                &mut fail,
            );
            out.reason = fail.unwrap_or_default();
            return Ok(out);
        }
    };
    let total: f64 = integrals.iter().sum();
    out.pdf_integral = Some(total);
    if (total - 1.0).abs() > cfg.integral_tolerance {
        note(
            format!("the pdf integrates to {total:.6} over the domain, not 1"),
            &mut fail,
        );
    }
    let n = cfg.samples as f64;
    let expected: Vec<f64> = integrals.iter().map(|v| v * n).collect();
    let (mut stray, mut stray_cells, mut first_stray) = (0u64, 0u32, None);
    for (i, (&o, &e)) in observed.iter().zip(&expected).enumerate() {
        if e == 0.0 && o > 0 {
            stray += o;
            stray_cells += 1;
            first_stray.get_or_insert(i);
        }
    }
    if let Some(i) = first_stray {
        note(
            format!(
                "{stray} samples fell in {stray_cells} cells where the pdf integrates to 0 (first: cell ({}, {}))",
                i as u32 % grid.nx,
                i as u32 / grid.nx
            ),
            &mut fail,
        );
    }

    // 4. Pearson's statistic and its p-value.
    let pr = pearson(&observed, &expected, cfg.min_expected);
    let dof = pr.cells.saturating_sub(1);
    let p = chi2_sf(pr.statistic, dof);
    out.statistic = Some(pr.statistic);
    out.dof = Some(dof);
    out.p_value = Some(p);
    out.cells_used = pr.cells;
    out.cells_pooled = pr.pooled;
    out.histogram = Some(Histogram {
        nx: grid.nx,
        ny: grid.ny,
        observed,
        expected,
    });
    if dof == 0 {
        note(
            format!(
                "too few samples for a test: after pooling cells with expected count < {}, {} cell(s) remain (dof = 0)",
                cfg.min_expected, pr.cells
            ),
            &mut fail,
        );
    }
    if stray == 0 && !(p >= cfg.alpha) {
        note(
            format!(
                "p = {p:.3e} < alpha = {:.3e}: the samples do not follow the claimed pdf (chi^2 = {:.1}, dof = {dof})",
                cfg.alpha, pr.statistic
            ),
            &mut fail,
        );
    }
    match fail {
        Some(msg) => out.reason = msg,
        None => {
            out.accepted = true;
            out.reason = format!("p = {p:.3e} >= alpha = {:.3e}", cfg.alpha);
        }
    }
    if out.unconverged_cells > 0 {
        out.reason.push_str(&format!(
            " ({} cells' expected counts did not reach the cubature tolerance: describe the density's support and kinks with `Warp::support`)",
            out.unconverged_cells
        ));
    }
    Ok(out)
}

/// Histogram domain for a warp: its bounding box in the plane or on the line, the sphere for
/// directions.
pub fn warp_domain<W: Warp>(w: &W) -> Domain
where
    W::Point: DomainPoint,
{
    let (lo, hi) = w.bounds();
    match <W::Point as DomainPoint>::DOMAIN {
        "line" => Domain::Line {
            min: lo.x,
            max: hi.x,
        },
        "plane" => Domain::Plane { min: lo, max: hi },
        _ => Domain::Sphere,
    }
}

/// Test a [`Warp`]: its samples of uniform points against its `pdf`, with its support, bounds and
/// inverse. The stream is keyed by `(cfg.seed, warp name)`.
///
/// ```
/// use mcverify::stats::chi2::{test_warp, Config};
/// let out = test_warp(&mcverify::warp::CosineHemisphere, &Config { samples: 100_000, ..Config::default() }).unwrap();
/// assert!(out.accepted, "{}", out.reason);
/// ```
pub fn test_warp<W: Warp>(w: &W, cfg: &Config) -> Result<Outcome, DomainError>
where
    W::Point: DomainPoint,
{
    test_warp_cached(w, cfg, None)
}

/// [`test_warp`] with an optional [`IntegralCache`].
pub fn test_warp_cached<W: Warp>(
    w: &W,
    cfg: &Config,
    cache: Option<&IntegralCache>,
) -> Result<Outcome, DomainError>
where
    W::Point: DomainPoint,
{
    // The warp's own descriptions run under the same guard as its sampling (see `run_cached`).
    let described = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        (w.name(), warp_domain(w), w.support())
    }));
    let (name, domain, support) = match described {
        Ok(d) => d,
        Err(payload) => {
            let domain = match <W::Point as DomainPoint>::DOMAIN {
                "line" => Domain::Line { min: 0.0, max: 1.0 },
                "plane" => Domain::Plane {
                    min: DVec2::splat(-1.0),
                    max: DVec2::ONE,
                },
                _ => Domain::Sphere,
            };
            let res = cfg
                .resolution
                .unwrap_or_else(|| default_resolution(&domain));
            let msg = panic_message(payload.as_ref());
            return Ok(panicked(
                "(unnamed warp)".into(),
                domain,
                res,
                cfg,
                &format!("{msg} (in name, bounds or support)"),
            ));
        }
    };
    let key = case_key(cfg.seed, &name);
    let src = MapSource::new(key, |u| w.sample(u));
    run_cached(
        &name,
        domain,
        &support,
        &src,
        |p| w.pdf(p),
        Some(|p| w.inverse(p)),
        cfg,
        cache,
    )
}

/// Stream key of the test named `name` under `seed`.
pub fn case_key(seed: u64, name: &str) -> u64 {
    rng::derive(rng::key(seed, "chi2", 0), rng::hash_str(name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pooling_keeps_every_count() {
        let o = [1u64, 0, 2, 10, 20, 3];
        let e = [1.0, 0.5, 2.5, 10.0, 20.0, 2.0];
        let p = pearson(&o, &e, 5.0);
        // Pool {0.5, 1, 2, 2.5} reaches 6 >= 5; then 10 and 20 stand alone.
        assert_eq!(p.cells, 3);
        assert_eq!(p.pooled, 4);
        let want = (6.0f64 - 6.0).powi(2) / 6.0 + 0.0 + 0.0;
        assert!((p.statistic - want).abs() < 1e-12);
    }

    #[test]
    fn survival_function_is_accurate_in_the_tail() {
        // P(chi^2_2 >= x) = exp(-x / 2) exactly.
        for x in [0.5, 10.0, 200.0, 1200.0] {
            let p = chi2_sf(x, 2);
            assert!(
                ((p - (-x / 2.0f64).exp()) / (-x / 2.0f64).exp()).abs() < 1e-9,
                "x = {x}: {p}"
            );
        }
    }

    #[test]
    fn sidak_is_exact_for_independent_tests() {
        let a = sidak(0.01, 50);
        assert!(((1.0 - a).powi(50) - 0.99).abs() < 1e-14);
    }
}
