//! Where samples come from: a map of uniform points ([`MapSource`]) or a sampler consuming a stream
//! ([`StreamSource`]), each filling a histogram one work unit at a time; and the two-phase loop
//! that every source, batched ones included, bins through (`count_all`).

use crate::rng::{self, Counter};
use crate::stats::domain::{DomainPoint, FastCodes, Grid, Invalid};
use glam::DVec2;
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;

/// Samples per chunk of a stream-consuming sampler (each chunk reads its own keyed stream); fixed,
/// never derived from the thread count.
pub const CHUNK: u64 = 1 << 16;
/// Samples per work unit of a map (its samples depend on their index only, so units can be small
/// enough to balance the threads: at 5 ns per sample a unit is about 0.1 ms).
pub const MAP_UNIT: u64 = 1 << 14;
/// Points per step of the two-phase binning loops.
const BATCH: usize = 256;

/// Where samples come from: either a deterministic map of uniform points, or a sampler that
/// consumes a stream (rejection sampling).
pub trait Source<P: DomainPoint>: Sync {
    /// Samples per work unit: unit `k` holds samples `k * unit() ..`. For a map the histogram
    /// does not depend on it (sample `i` is a function of `i` alone); a stream consumer's does.
    fn unit(&self) -> u64;
    /// Draw the `n` samples of unit `unit` and add them to `hist` (cells of `grid`); return the
    /// unit's first invalid sample.
    fn fill(&self, unit: u64, n: usize, grid: &Grid, hist: &mut [u32]) -> Bad<P>;
    /// The first `n` samples in order (for checks and plots).
    fn first(&self, n: u64) -> Vec<P>;
    /// The uniform input of sample `i`, for maps (`None` for samplers consuming a stream).
    fn input_of(&self, i: u64) -> Option<DVec2>;
    /// The map at arbitrary uniform inputs, for maps (`None` for samplers consuming a stream): the
    /// Jacobian check differentiates the map with it.
    fn map_at(&self, _u: &[DVec2]) -> Option<Vec<P>> {
        None
    }
}

/// A batch of [`BATCH`] points' fast-path codes, field by field: separate arrays take the
/// vector registers' lanes as they are (an array of the structs kept the loop scalar).
struct Codes {
    x: [f64; BATCH],
    sx: [u32; BATCH],
    sy: [u32; BATCH],
}

impl Codes {
    fn new() -> Codes {
        Codes {
            x: [0.0; BATCH],
            sx: [0; BATCH],
            sy: [0; BATCH],
        }
    }

    #[inline(always)]
    fn set(&mut self, i: usize, c: FastCodes) {
        self.x[i] = c.x;
        self.sx[i] = c.sx;
        self.sy[i] = c.sy;
    }

    #[inline(always)]
    fn get(&self, i: usize) -> FastCodes {
        FastCodes {
            x: self.x[i],
            sx: self.sx[i],
            sy: self.sy[i],
        }
    }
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

/// Bin the `n` points `point(0 .. n)`, samples `base ..`, into `hist`; the first invalid one.
/// Two phases per step of [`BATCH`] points: the axes' codes of the fast parameter coordinates
/// in a loop free of branches and table lookups (it vectorises: bounds-checked lookups inside
/// it had kept the cosine-hemisphere test scalar, at 61 instead of 21 ns per sample per thread
/// on this repository's AVX2 host, `mcverify bench chi2`), then the codes' cells and the
/// counts; a point the fast path cannot place is computed again (`point(k)`) and placed
/// exactly. The counts are those of a point-by-point loop.
#[inline(always)]
pub(super) fn count_all<P: DomainPoint>(
    n: usize,
    point: impl Fn(usize) -> P,
    base: u64,
    grid: &Grid,
    hist: &mut [u32],
) -> Bad<P> {
    let mut bad = None;
    let mut codes = Codes::new();
    let mut done = 0;
    while done < n {
        let m = BATCH.min(n - done);
        for i in 0..m {
            codes.set(i, grid.fast_codes(point(done + i).fast_param(grid)));
        }
        for i in 0..m {
            let k = done + i;
            let b = grid.cell_of_codes::<P>(codes.get(i));
            count(b, base + k as u64, || point(k), grid, hist, &mut bad);
        }
        done += m;
    }
    bad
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
    fn unit(&self) -> u64 {
        MAP_UNIT
    }

    /// Binned by `count_all`, whose first loop (uniforms, map, the axes' codes) vectorises
    /// with the map inlined into it; the rare samples the fast path cannot place are mapped
    /// again from their index and placed exactly.
    #[inline(always)]
    fn fill(&self, unit: u64, n: usize, grid: &Grid, hist: &mut [u32]) -> Bad<P> {
        let base = unit * MAP_UNIT;
        count_all(
            n,
            |i| (self.map)(self.input(base + i as u64)),
            base,
            grid,
            hist,
        )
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

    fn map_at(&self, u: &[DVec2]) -> Option<Vec<P>> {
        Some(u.iter().map(|&u| (self.map)(u)).collect())
    }
}

/// Draws a stream sampler may take for one sample unless told otherwise: a rejection sampler
/// accepting one proposal in a million stays far inside it, and a loop that can never accept is
/// stopped after about 50 ms instead of hanging the test.
pub const DEFAULT_STREAM_BUDGET: u64 = 1 << 24;

/// The stream a stream-consuming sampler draws from: the chunk's keyed PCG stream (the same
/// numbers as `Pcg64Mcg`), with a budget of draws per sample. Past the budget the test ends,
/// rejected with a reason naming the budget: a sampler that never returns cannot hang a gate, and
/// the verdict does not depend on the machine's speed.
pub struct StreamRng {
    inner: Pcg64Mcg,
    left: u64,
    budget: u64,
}

impl StreamRng {
    fn new(inner: Pcg64Mcg, budget: u64) -> StreamRng {
        StreamRng {
            inner,
            left: budget,
            budget,
        }
    }

    /// A new sample starts: its budget is full again.
    #[inline(always)]
    fn next_sample(&mut self) {
        self.left = self.budget;
    }

    #[inline(always)]
    fn spend(&mut self, draws: u64) {
        if self.left < draws {
            super::batch::abort(format!(
                "the sampler drew more than {} random numbers for one sample without returning it (a rejection loop that cannot accept?); a sampler that needs more sets StreamSource::with_budget",
                self.budget
            ));
        }
        self.left -= draws;
    }
}

impl rand::TryRng for StreamRng {
    type Error = std::convert::Infallible;
    #[inline(always)]
    fn try_next_u32(&mut self) -> Result<u32, Self::Error> {
        self.spend(1);
        Ok(rand::Rng::next_u32(&mut self.inner))
    }
    #[inline(always)]
    fn try_next_u64(&mut self) -> Result<u64, Self::Error> {
        self.spend(1);
        Ok(rand::Rng::next_u64(&mut self.inner))
    }
    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Self::Error> {
        self.spend((dst.len() as u64).div_ceil(8).max(1));
        rand::Rng::fill_bytes(&mut self.inner, dst);
        Ok(())
    }
}

/// A sampler consuming a stream: chunk `c` reads the PCG stream keyed by `(key, c)`, through a
/// [`StreamRng`] that bounds the draws per sample.
pub struct StreamSource<F> {
    key: u64,
    sample: F,
    budget: u64,
}

impl<F> StreamSource<F> {
    /// The sampler `f`, fed by streams derived from `key`, with [`DEFAULT_STREAM_BUDGET`] draws
    /// per sample.
    pub fn new(key: u64, sample: F) -> Self {
        StreamSource {
            key,
            sample,
            budget: DEFAULT_STREAM_BUDGET,
        }
    }

    /// The same with at most `draws` random numbers per sample (at least 1).
    pub fn with_budget(self, draws: u64) -> Self {
        StreamSource {
            budget: draws.max(1),
            ..self
        }
    }

    fn stream(&self, chunk: u64) -> StreamRng {
        StreamRng::new(
            rng::stream_from_key(rng::derive(self.key, chunk)),
            self.budget,
        )
    }
}

impl<P: DomainPoint, F: Fn(&mut StreamRng) -> P + Sync> Source<P> for StreamSource<F> {
    fn unit(&self) -> u64 {
        CHUNK
    }

    /// The draws are sequential, so each step's points are kept ([`BATCH`] of them) and binned
    /// by `count_all`.
    #[inline(always)]
    fn fill(&self, chunk: u64, n: usize, grid: &Grid, hist: &mut [u32]) -> Bad<P> {
        let mut rng = self.stream(chunk);
        let mut bad = None;
        let mut points = [P::default(); BATCH];
        let mut done = 0;
        while done < n {
            let m = BATCH.min(n - done);
            for p in &mut points[..m] {
                rng.next_sample();
                *p = (self.sample)(&mut rng);
            }
            let base = chunk * CHUNK + done as u64;
            bad = earliest(bad, count_all(m, |i| points[i], base, grid, hist));
            done += m;
        }
        bad
    }

    fn first(&self, n: u64) -> Vec<P> {
        first_by_units(n, CHUNK, |chunk, take| {
            let mut rng = self.stream(chunk);
            (0..take)
                .map(|_| {
                    rng.next_sample();
                    (self.sample)(&mut rng)
                })
                .collect()
        })
    }

    fn input_of(&self, _: u64) -> Option<DVec2> {
        None
    }
}

/// The first `n` samples, unit after unit (`unit` samples each): `draw(u, take)` gives the first
/// `take` samples of unit `u`.
pub(super) fn first_by_units<P>(
    n: u64,
    unit: u64,
    mut draw: impl FnMut(u64, usize) -> Vec<P>,
) -> Vec<P> {
    let mut out = Vec::with_capacity(n as usize);
    let mut u = 0;
    while (out.len() as u64) < n {
        let take = (n - out.len() as u64).min(unit) as usize;
        out.extend(draw(u, take));
        u += 1;
    }
    out
}

/// The first invalid sample of a work unit: its index, why, and the point.
pub type Bad<P> = Option<(u64, Invalid, P)>;

/// The lower-indexed of two findings (associative, so any split of the units gives the same).
pub(super) fn earliest<P>(a: Bad<P>, b: Bad<P>) -> Bad<P> {
    match (a, b) {
        (Some(x), Some(y)) => Some(if y.0 < x.0 { y } else { x }),
        (x, None) => x,
        (None, y) => y,
    }
}
