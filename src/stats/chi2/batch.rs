//! Sources whose code under test works on batches (callbacks from Python or C): a batched map of
//! uniform points and a batched stream consumer, and [`Abort`], how a failing callback ends a test
//! with its own reason.
//!
//! A batched map sees exactly the uniform inputs [`MapSource`] gives sample `i` (they depend on
//! `i` alone), and a batched stream consumer chunk `c`'s stream keyed as [`StreamSource`] keys it,
//! so a port of a warp to another language, tested here at the same seed and N, bins the same
//! points into the same integer counts.

#[cfg(doc)]
use super::source::StreamSource;
use super::source::{Bad, CHUNK, MapSource, Source, count, first_by_units};
use crate::rng;
use crate::stats::domain::{DomainPoint, Grid};
use glam::DVec2;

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

/// A map of uniform points evaluated in batches of `batch` inputs: `map(u, out)` pushes one point
/// per input of `u`.
pub struct BatchMapSource<F> {
    inputs: MapSource<()>,
    batch: u64,
    map: F,
}

impl<F> BatchMapSource<F> {
    /// The batched map `map`, fed by the stream with key `key`, `batch` samples per call (at
    /// least 1).
    pub fn new(key: u64, batch: u64, map: F) -> Self {
        BatchMapSource {
            inputs: MapSource::new(key, ()),
            batch: batch.max(1),
            map,
        }
    }

    /// Samples `first .. first + n` as a batch.
    fn points<P>(&self, first: u64, n: usize) -> Vec<P>
    where
        F: Fn(&[DVec2], &mut Vec<P>) -> BatchResult,
    {
        let u: Vec<DVec2> = (0..n as u64)
            .map(|i| self.inputs.input(first + i))
            .collect();
        self.eval(&u)
    }

    /// The map at `u`, in batches of at most `batch` inputs.
    fn eval<P>(&self, u: &[DVec2]) -> Vec<P>
    where
        F: Fn(&[DVec2], &mut Vec<P>) -> BatchResult,
    {
        let mut all = Vec::with_capacity(u.len());
        for u in u.chunks(self.batch as usize) {
            all.extend(self.call(u));
        }
        all
    }

    /// One call of the map on `u`.
    fn call<P>(&self, u: &[DVec2]) -> Vec<P>
    where
        F: Fn(&[DVec2], &mut Vec<P>) -> BatchResult,
    {
        let mut out = Vec::with_capacity(u.len());
        let r = (self.map)(u, &mut out);
        checked(r, out, u.len(), "a batch of", "inputs")
    }
}

impl<P: DomainPoint, F: Fn(&[DVec2], &mut Vec<P>) -> BatchResult + Sync> Source<P>
    for BatchMapSource<F>
{
    fn unit(&self) -> u64 {
        self.batch
    }

    fn fill(&self, unit: u64, n: usize, grid: &Grid, hist: &mut [u32]) -> Bad<P> {
        let base = unit * self.batch;
        count_all(self.points(base, n), base, grid, hist)
    }

    fn first(&self, n: u64) -> Vec<P> {
        first_by_units(n, self.batch, |u, take| self.points(u * self.batch, take))
    }

    fn input_of(&self, i: u64) -> Option<DVec2> {
        Some(self.inputs.input(i))
    }

    fn map_at(&self, u: &[DVec2]) -> Option<Vec<P>> {
        Some(self.eval(u))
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
        checked(r, out, n, "a chunk of", "samples")
    }
}

impl<P: DomainPoint, F: Fn(u128, usize, &mut Vec<P>) -> BatchResult + Sync> Source<P>
    for BatchStreamSource<F>
{
    fn unit(&self) -> u64 {
        CHUNK
    }

    fn fill(&self, chunk: u64, n: usize, grid: &Grid, hist: &mut [u32]) -> Bad<P> {
        count_all(self.chunk(chunk, n), chunk * CHUNK, grid, hist)
    }

    fn first(&self, n: u64) -> Vec<P> {
        first_by_units(n, CHUNK, |c, take| self.chunk(c, take))
    }

    fn input_of(&self, _: u64) -> Option<DVec2> {
        None
    }
}

/// A callback's points, or the end of the test: its own error, or a count other than the `n`
/// asked for (`what` and `unit` word the reason).
fn checked<P>(r: BatchResult, out: Vec<P>, n: usize, what: &str, unit: &str) -> Vec<P> {
    if let Err(why) = r {
        abort(why);
    }
    if out.len() != n {
        abort(format!(
            "the sampler returned {} points for {what} {n} {unit}",
            out.len()
        ));
    }
    out
}

/// Bin `points`, samples `base ..`, into `hist`; the first invalid one.
fn count_all<P: DomainPoint>(points: Vec<P>, base: u64, grid: &Grid, hist: &mut [u32]) -> Bad<P> {
    let mut bad = None;
    for (i, p) in points.into_iter().enumerate() {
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
        let batched = BatchMapSource::new(key, 1000, |u: &[DVec2], out: &mut Vec<DVec2>| {
            out.extend_from_slice(u);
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
