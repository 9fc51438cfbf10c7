//! Sources whose code under test works on batches (callbacks from Python or C): a batched map of
//! uniform points and a batched stream consumer, the row layout they exchange points in
//! ([`Row`]), and [`Abort`], how a failing callback ends a test with its own reason.
//!
//! A batched map sees exactly the uniform inputs [`MapSource`] gives sample `i` (they depend on
//! `i` alone), and a batched stream consumer chunk `c`'s stream keyed as [`StreamSource`] keys it,
//! so a port of a warp to another language, tested here at the same seed and N, bins the same
//! points into the same integer counts.

#[cfg(doc)]
use super::source::StreamSource;
use super::source::{Bad, CHUNK, MapSource, Source, count_all, first_by_units};
use crate::rng;
use crate::stats::domain::{DomainPoint, Grid};
use glam::{DVec2, DVec3};
use std::sync::{Mutex, PoisonError};

/// Why the code under test stopped a test (a callback returned an error): the outcome is
/// rejected with this text as its reason. Raised by [`abort`].
#[derive(Debug, Clone, PartialEq)]
pub struct Abort(pub String);

/// End the running test with `reason` as its outcome's reason. It unwinds to the test's guard
/// (`run_cached`) without calling the panic hook, so nothing is printed; outside a test it is a
/// panic like any other.
pub fn abort(reason: String) -> ! {
    std::panic::resume_unwind(Box::new(Abort(reason)))
}

/// A batch callback's signature: fill `out` with the images of the inputs, one per input, or say
/// why not.
pub type BatchResult = Result<(), String>;

/// A point type read from and written to rows of doubles: `DIM` coordinates per row (line 1,
/// plane 2, sphere 3), the layout batch callbacks exchange with the harness.
pub trait Row: DomainPoint {
    /// Coordinates per row.
    const DIM: usize;
    /// The point of the row `r` (at least `DIM` values).
    fn read(r: &[f64]) -> Self;
    /// Write the point into the row `r` (at least `DIM` values).
    fn write(self, r: &mut [f64]);
    /// The bit patterns of the coordinates (an exact memo key).
    fn key(self) -> [u64; 3];
}

impl Row for f64 {
    const DIM: usize = 1;
    #[inline(always)]
    fn read(r: &[f64]) -> f64 {
        r[0]
    }
    fn write(self, r: &mut [f64]) {
        r[0] = self;
    }
    fn key(self) -> [u64; 3] {
        [self.to_bits(), 0, 0]
    }
}

impl Row for DVec2 {
    const DIM: usize = 2;
    #[inline(always)]
    fn read(r: &[f64]) -> DVec2 {
        DVec2::new(r[0], r[1])
    }
    fn write(self, r: &mut [f64]) {
        r[..2].copy_from_slice(&[self.x, self.y]);
    }
    fn key(self) -> [u64; 3] {
        [self.x.to_bits(), self.y.to_bits(), 0]
    }
}

impl Row for DVec3 {
    const DIM: usize = 3;
    #[inline(always)]
    fn read(r: &[f64]) -> DVec3 {
        DVec3::new(r[0], r[1], r[2])
    }
    fn write(self, r: &mut [f64]) {
        r[..3].copy_from_slice(&[self.x, self.y, self.z]);
    }
    fn key(self) -> [u64; 3] {
        [self.x.to_bits(), self.y.to_bits(), self.z.to_bits()]
    }
}

/// The row buffers of one call of a batched map: its input (rows of 2 uniforms) and output
/// (rows of `dim` coordinates).
#[derive(Default)]
struct Buffers {
    input: Vec<f64>,
    output: Vec<f64>,
}

/// A map of uniform points evaluated in batches of `batch` inputs: `map(u, out)` reads `n` rows
/// of 2 uniforms from `u` (row-major) and fills `out`, `n` rows of the point type's
/// [`Row::DIM`] coordinates, zero on entry.
///
/// The rows go to the callback and the histogram as they are: no per-point vectors are built.
/// The buffers are reused from call to call (kept in `spare`, one set per call in flight): a
/// batch of 2^20 rows is 16 MB in and up to 24 MB out, and fresh buffers of that size are fresh
/// pages each time, which the kernel maps and zeroes (the larger part of the harness's own time
/// in a Python test at 10^7 samples, measured with perf).
pub struct BatchMapSource<F> {
    inputs: MapSource<()>,
    batch: u64,
    map: F,
    spare: Mutex<Vec<Buffers>>,
}

impl<F: Fn(&[f64], &mut [f64]) -> BatchResult> BatchMapSource<F> {
    /// The batched map `map`, fed by the stream with key `key`, `batch` samples per call (at
    /// least 1).
    pub fn new(key: u64, batch: u64, map: F) -> Self {
        BatchMapSource {
            inputs: MapSource::new(key, ()),
            batch: batch.max(1),
            map,
            spare: Mutex::new(Vec::new()),
        }
    }

    fn take(&self) -> Buffers {
        let mut spare = self.spare.lock().unwrap_or_else(PoisonError::into_inner);
        spare.pop().unwrap_or_default()
    }

    fn give(&self, b: Buffers) {
        let mut spare = self.spare.lock().unwrap_or_else(PoisonError::into_inner);
        spare.push(b);
    }

    /// One call of the map on the rows in `b.input`, into `b.output`; a failure aborts the test.
    fn call<P: Row>(&self, b: &mut Buffers) {
        let n = b.input.len() / 2;
        b.output.clear();
        b.output.resize(n * P::DIM, 0.0);
        if let Err(why) = (self.map)(&b.input, &mut b.output) {
            abort(why);
        }
    }

    /// The inputs of samples `first .. first + n`, as rows, into `b.input`. Written row by row
    /// into a buffer of the final length (a loop that vectorises; extending from a flattened
    /// iterator did not, and took ~5 ns per sample); a reused buffer keeps its length, so
    /// nothing is zeroed first.
    #[inline(always)]
    fn inputs_of(&self, b: &mut Buffers, first: u64, n: usize) {
        b.input.resize(2 * n, 0.0);
        for (i, row) in b.input.chunks_exact_mut(2).enumerate() {
            let u = self.inputs.input(first + i as u64);
            row[0] = u.x;
            row[1] = u.y;
        }
    }

    /// Samples `first .. first + n` (`n` at most `batch`) as points.
    fn points<P: Row>(&self, first: u64, n: usize) -> Vec<P> {
        let mut b = self.take();
        self.inputs_of(&mut b, first, n);
        self.call::<P>(&mut b);
        let points = b.output.chunks_exact(P::DIM).map(P::read).collect();
        self.give(b);
        points
    }
}

impl<P: Row, F: Fn(&[f64], &mut [f64]) -> BatchResult + Sync> Source<P> for BatchMapSource<F> {
    fn unit(&self) -> u64 {
        self.batch
    }

    /// Inlined into the binning's per-target copies, so the two-phase loop is compiled for the
    /// wider vector units too.
    #[inline(always)]
    fn fill(&self, unit: u64, n: usize, grid: &Grid, hist: &mut [u32]) -> Bad<P> {
        let base = unit * self.batch;
        let mut b = self.take();
        self.inputs_of(&mut b, base, n);
        self.call::<P>(&mut b);
        let rows = &b.output;
        let bad = count_all(n, |i| P::read(&rows[i * P::DIM..]), base, grid, hist);
        self.give(b);
        bad
    }

    fn first(&self, n: u64) -> Vec<P> {
        first_by_units(n, self.batch, |u, take| self.points(u * self.batch, take))
    }

    fn input_of(&self, i: u64) -> Option<DVec2> {
        Some(self.inputs.input(i))
    }

    fn map_at(&self, u: &[DVec2]) -> Option<Vec<P>> {
        let mut b = self.take();
        let mut all = Vec::with_capacity(u.len());
        for u in u.chunks(self.batch as usize) {
            b.input.clear();
            b.input.extend(u.iter().flat_map(|v| [v.x, v.y]));
            self.call::<P>(&mut b);
            all.extend(b.output.chunks_exact(P::DIM).map(P::read));
        }
        self.give(b);
        Some(all)
    }
}

/// A sampler consuming a stream, called once per chunk of [`CHUNK`] samples: `sample(state, n,
/// out)` pushes `n` points drawn from the PCG stream whose 128-bit state is `state` (a
/// `rand_pcg::Pcg64Mcg`: multiply by PCG's 128-bit multiplier, then output XSL-RR, i.e. numpy's
/// `PCG64` with increment 0), the stream [`StreamSource`] gives chunk `c`.
pub struct BatchStreamSource<F> {
    key: u64,
    sample: F,
}

impl<F> BatchStreamSource<F> {
    /// The batched sampler `sample`, fed by streams derived from `key`.
    pub fn new(key: u64, sample: F) -> Self {
        BatchStreamSource { key, sample }
    }

    fn chunk<P>(&self, chunk: u64, n: usize) -> Vec<P>
    where
        F: Fn(u128, usize, &mut Vec<P>) -> BatchResult,
    {
        let state = rng::stream_from_key(rng::derive(self.key, chunk)).state();
        let mut out = Vec::with_capacity(n);
        let r = (self.sample)(state, n, &mut out);
        if let Err(why) = r {
            abort(why);
        }
        if out.len() != n {
            abort(format!(
                "the sampler returned {} points for a chunk of {n} samples",
                out.len()
            ));
        }
        out
    }
}

impl<P: DomainPoint, F: Fn(u128, usize, &mut Vec<P>) -> BatchResult + Sync> Source<P>
    for BatchStreamSource<F>
{
    fn unit(&self) -> u64 {
        CHUNK
    }

    #[inline(always)]
    fn fill(&self, chunk: u64, n: usize, grid: &Grid, hist: &mut [u32]) -> Bad<P> {
        let points = self.chunk(chunk, n);
        count_all(n, |i| points[i], chunk * CHUNK, grid, hist)
    }

    fn first(&self, n: u64) -> Vec<P> {
        first_by_units(n, CHUNK, |c, take| self.chunk(c, take))
    }

    fn input_of(&self, _: u64) -> Option<DVec2> {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::chi2::StreamSource;
    use rand::Rng;

    /// The batched sources draw what the per-sample ones draw, for any batch size.
    #[test]
    fn batches_see_the_per_sample_streams() {
        let key = 12345;
        let one = MapSource::new(key, |u: DVec2| u);
        let batched = BatchMapSource::new(key, 1000, |u: &[f64], out: &mut [f64]| {
            out.copy_from_slice(u);
            Ok(())
        });
        let a: Vec<DVec2> = one.first(2500);
        let b: Vec<DVec2> = batched.first(2500);
        assert_eq!(a, b);
        let s = StreamSource::new(key, |r: &mut crate::stats::chi2::source::StreamRng| {
            DVec2::splat(rng::u64_to_unit(r.next_u64()))
        });
        let bs = BatchStreamSource::new(key, |state: u128, n, out: &mut Vec<DVec2>| {
            // The state is the generator's: rebuilding it reproduces the stream.
            let mut r = rand_pcg::Pcg64Mcg::new(state);
            out.extend((0..n).map(|_| DVec2::splat(rng::u64_to_unit(r.next_u64()))));
            Ok(())
        });
        let (x, y): (Vec<DVec2>, Vec<DVec2>) = (s.first(70_000), bs.first(70_000));
        assert_eq!(x, y);
    }
}
