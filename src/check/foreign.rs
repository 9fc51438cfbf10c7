//! The adapter from code that works on batches of rows (a warp written in Python, C or C++) to
//! the chi-square test: the same test, checks and reasons a Rust [`crate::warp::Warp`] gets.
//!
//! Points are rows of `dim` doubles (1 on the line, 2 in the plane, 3 on the sphere); uniform
//! inputs are rows of 2. The code under test is called in batches, never once per point:
//! - `sample` once per work unit of `batch` samples (a map) or per chunk of
//!   [`crate::stats::chi2::CHUNK`] samples (a stream consumer), with the inputs the Rust test
//!   gives those samples, so a port of a Rust warp bins into the same counts;
//! - `pdf` once for the first samples' checks and once per *refinement level* of the cell
//!   integrals: the adaptive cubature is run over every cell against a memo of known values; the
//!   points it misses are evaluated in one batch, and it runs again over the cells that missed
//!   some, until none does.
//!   Missing values read as 0 meanwhile, which makes a rule's two estimates agree, so a miss
//!   never triggers a refinement: each round adds exactly the next level of the true refinement
//!   tree, and the last round, which misses nothing, computes what direct evaluation computes;
//! - `inverse` once for the first samples' round trips.
//!
//! A callback that fails (returns `Err`) ends the test with its message as the reason.

use crate::rng;
use crate::stats::chi2::batch::Row;
use crate::stats::chi2::{
    BatchMapSource, BatchResult, BatchStreamSource, Config, IntegralCache, Outcome, Source, abort,
    case_key, guarded, run_cached, test_grid, uniform_grid,
};
use crate::stats::domain::{
    CellIntegrals, CellValue, DensityFault, Domain, DomainError, Grid, SLOW, cell_integral,
    check_support,
};
use crate::support::{PointKind, Support};
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hash, Hasher};

/// A batch callback over rows: reads `input` (whole rows), fills all of `output`.
pub type RowFn<'a> = dyn Fn(&[f64], &mut [f64]) -> BatchResult + Sync + 'a;

/// A stream-consuming batch sampler: `sample(state, output)` fills `output` (whole point rows)
/// with points drawn from the PCG stream of 128-bit state `state` (see
/// [`crate::stats::chi2::BatchStreamSource`]).
pub type StreamFn<'a> = dyn Fn(u128, &mut [f64]) -> BatchResult + Sync + 'a;

/// How a foreign warp draws its samples.
#[derive(Clone, Copy)]
pub enum ForeignSampler<'a> {
    /// A map of uniform points: input rows of 2 uniforms, output rows of `dim`.
    Map(&'a RowFn<'a>),
    /// A sampler consuming a random stream (rejection sampling).
    Stream(&'a StreamFn<'a>),
}

/// A warp described by batch callbacks.
#[derive(Clone)]
pub struct ForeignWarp<'a> {
    /// Name: keys the random stream (with the seed) and the integral cache.
    pub name: String,
    /// Line, plane or sphere.
    pub kind: PointKind,
    /// Histogram bounds (ignored on the sphere).
    pub bounds: (DVec2, DVec2),
    /// Where the claimed density is positive (and smooth on each piece).
    pub support: Support,
    /// Rows per callback (at least 1).
    pub batch: usize,
    /// The sampler.
    pub sample: ForeignSampler<'a>,
    /// The claimed density: input point rows, output one value per row.
    pub pdf: &'a RowFn<'a>,
    /// The inverse, if declared: input point rows, output rows of 2 (line: 1) uniforms.
    pub inverse: Option<&'a RowFn<'a>>,
}

/// Run the chi-square test on a foreign warp; `cache` (when given) memoises the cell integrals
/// under the warp's name, domain and resolution. Errors are bad settings (see
/// [`Config::validate`]) or a support of the wrong kind; everything the code under test does
/// wrong is a rejected [`Outcome`] with its reason.
pub fn test_foreign(
    w: &ForeignWarp,
    cfg: &Config,
    cache: Option<&IntegralCache>,
) -> Result<Outcome, DomainError> {
    match w.kind {
        PointKind::Line => typed::<f64>(w, cfg, cache),
        PointKind::Plane => typed::<DVec2>(w, cfg, cache),
        PointKind::Sphere => typed::<DVec3>(w, cfg, cache),
    }
}

/// A memo key: the bit patterns of a point's coordinates, hashed by [`KeyHasher`].
#[derive(Clone, Copy, PartialEq, Eq)]
struct Key([u64; 3]);

impl Hash for Key {
    fn hash<H: Hasher>(&self, h: &mut H) {
        let [x, y, z] = self.0;
        h.write_u64(rng::mix64(x ^ rng::mix64(y ^ rng::mix64(z))));
    }
}

/// The hasher of [`Key`]s, which mix their bits themselves (SipHash, the default, costs more
/// than the rest of a lookup, and the keys are no attacker's).
#[derive(Default)]
pub(crate) struct KeyHasher(u64);

impl Hasher for KeyHasher {
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 = rng::mix64(self.0 ^ *b as u64);
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = x;
    }
    fn finish(&self) -> u64 {
        self.0
    }
}

/// Values of a batch callback at points already evaluated, keyed by the points' bits. It is
/// filled between the phases that read it, never while one runs, so reads take no lock (an
/// `RwLock` read is an atomic write to one shared cache line, which the cubature's worker
/// threads bounced between them on every lookup).
struct Memo<V> {
    map: HashMap<Key, V, BuildHasherDefault<KeyHasher>>,
}

impl<V: Copy> Memo<V> {
    fn new() -> Self {
        Memo {
            map: HashMap::default(),
        }
    }
    fn get<P: Row>(&self, p: P) -> Option<V> {
        self.map.get(&Key(p.key())).copied()
    }
    fn insert_all<P: Row>(&mut self, points: &[P], values: impl IntoIterator<Item = V>) {
        self.map.reserve(points.len());
        for (p, v) in points.iter().zip(values) {
            self.map.insert(Key(p.key()), v);
        }
    }
}

/// `f` over `points` in batches of `batch` rows, `out_dim` outputs per row; a failure aborts the
/// test.
fn eval_rows<P: Row>(f: &RowFn, points: &[P], batch: usize, out_dim: usize) -> Vec<f64> {
    let mut out = vec![0.0; points.len() * out_dim];
    let mut rows = Vec::new();
    for (ps, os) in points
        .chunks(batch.max(1))
        .zip(out.chunks_mut(batch.max(1) * out_dim))
    {
        rows.clear();
        rows.resize(ps.len() * P::DIM, 0.0);
        for (p, r) in ps.iter().zip(rows.chunks_mut(P::DIM)) {
            p.write(r);
        }
        if let Err(why) = f(&rows, os) {
            abort(why);
        }
    }
    out
}

fn typed<P: Row>(
    w: &ForeignWarp,
    cfg: &Config,
    cache: Option<&IntegralCache>,
) -> Result<Outcome, DomainError> {
    cfg.validate()?;
    let domain = Domain::of_kind(w.kind, w.bounds);
    let key = case_key(cfg.seed, &w.name);
    let batch = w.batch.max(1);
    // The rule's grid calls the density (which may fail or panic): inside the guard, whose
    // fallback grid is free.
    let fallback = uniform_grid(domain, cfg)?;
    guarded(&w.name, &fallback, cfg, || {
        let local = IntegralCache::default();
        let cache = cache.unwrap_or(&local);
        let mut integrate = |g: &Grid| integrals_by_level::<P>(g, &w.support, w.pdf, batch);
        let grid = test_grid(
            &w.name,
            domain,
            &w.support,
            cfg,
            Some(cache),
            &mut integrate,
        )?;
        match w.sample {
            ForeignSampler::Map(f) => {
                // The rows go to the callback and from it to the histogram as they are.
                let src = BatchMapSource::new(key, batch as u64, f);
                with_source::<P, _>(w, &grid, &src, cfg, cache)
            }
            ForeignSampler::Stream(f) => {
                let src = BatchStreamSource::new(key, |state: u128, n: usize, out: &mut Vec<P>| {
                    let mut rows = vec![0.0; n * P::DIM];
                    f(state, &mut rows)?;
                    out.extend(rows.chunks(P::DIM).map(P::read));
                    Ok(())
                });
                with_source(w, &grid, &src, cfg, cache)
            }
        }
    })
}

/// Prefetch the density and inverse in batches, then run the test against the memos.
fn with_source<P: Row, S: Source<P>>(
    w: &ForeignWarp,
    grid: &Grid,
    src: &S,
    cfg: &Config,
    cache: &IntegralCache,
) -> Result<Outcome, DomainError> {
    let mut pdf_memo = Memo::<f64>::new();
    let mut inv_memo = Memo::<DVec2>::new();
    let batch = w.batch.max(1);
    guarded(&w.name, grid, cfg, || {
        prefetch_first(w, grid, src, cfg, &mut pdf_memo, &mut inv_memo);
        // The cell integrals go into the cache, where the test below finds them.
        cache.get_or_compute(&w.name, grid, || {
            integrals_by_level::<P>(grid, &w.support, w.pdf, batch)
        })?;
        let (pdf_memo, inv_memo) = (&pdf_memo, &inv_memo);
        let pdf = |p: P| {
            pdf_memo
                .get(p)
                .unwrap_or_else(|| eval_rows(w.pdf, &[p], 1, 1)[0])
        };
        let inverse = w.inverse.map(|inv| {
            let in_dim = if P::KIND == PointKind::Line { 1 } else { 2 };
            move |p: P| {
                let u = inv_memo.get(p).unwrap_or_else(|| {
                    let r = eval_rows(inv, &[p], 1, in_dim);
                    DVec2::new(r[0], *r.get(1).unwrap_or(&0.0))
                });
                Some(u)
            }
        });
        run_cached(
            &w.name,
            grid.domain,
            &w.support,
            src,
            pdf,
            inverse,
            cfg,
            Some(cache),
        )
    })
}

/// The density at the first samples the test checks, and the inverse at those whose round trip
/// it checks, each in batches (samples that cannot be binned are left out, as the checks leave
/// them out).
fn prefetch_first<P: Row, S: Source<P>>(
    w: &ForeignWarp,
    grid: &Grid,
    src: &S,
    cfg: &Config,
    pdf_memo: &mut Memo<f64>,
    inv_memo: &mut Memo<DVec2>,
) {
    // The density at the first samples serves both their positivity and the Jacobian checks.
    let n_pdf = cfg.pdf_checks.max(cfg.jacobian_checks);
    let n_first = n_pdf.max(cfg.inverse_checks).min(cfg.samples);
    if n_first == 0 {
        return;
    }
    let first: Vec<P> = src.first(n_first);
    let ok = |p: &&P| !(p.bin_fast(grid) == SLOW && p.bin_exact(grid).is_err());
    let n_pdf = (n_pdf as usize).min(first.len());
    let pts: Vec<P> = first[..n_pdf].iter().filter(ok).copied().collect();
    pdf_memo.insert_all(&pts, eval_rows(w.pdf, &pts, w.batch, 1));
    if let Some(inv) = w.inverse
        && src.input_of(0).is_some()
    {
        let n_inv = (cfg.inverse_checks as usize).min(first.len());
        let pts: Vec<P> = first[..n_inv].iter().filter(ok).copied().collect();
        let d = if P::KIND == PointKind::Line { 1 } else { 2 };
        let vals = eval_rows(inv, &pts, w.batch, d);
        let us = vals
            .chunks(d)
            .map(|r| DVec2::new(r[0], *r.get(1).unwrap_or(&0.0)));
        inv_memo.insert_all(&pts, us);
    }
}

/// Rounds of the cubature (see the module docs), each over the cells the last round left
/// incomplete: a cell whose round missed no value is final, so the deep refinements of a few
/// cells do not make every other cell's cubature run again. Each cell keeps its own memo, freed
/// when the cell is final. At most `MAX_ROUNDS` rounds (the cubature refines at most 10 levels
/// per piece; a cell's pieces are integrated one after the other, each adding its own levels).
fn integrals_by_level<P: Row>(
    grid: &Grid,
    support: &Support,
    pdf: &RowFn,
    batch: usize,
) -> Result<Result<CellIntegrals, DensityFault>, DomainError> {
    const MAX_ROUNDS: usize = 256;
    check_support(grid, support)?;
    let cells = grid.cells();
    let mut memos: Vec<Memo<f64>> = (0..cells).map(|_| Memo::new()).collect();
    let mut done: Vec<Option<CellValue>> = vec![None; cells];
    let mut pending: Vec<u32> = (0..cells as u32).collect();
    for _ in 0..MAX_ROUNDS {
        let memos_now = &memos;
        let round: Vec<(CellValue, Vec<P>)> = pending
            .par_iter()
            .with_max_len(1)
            .map(|&i| {
                let memo = &memos_now[i as usize];
                let mut missing = Vec::new();
                let v = cell_integral(grid, support, i, &mut |c| {
                    let p = P::from_param(c);
                    memo.get(p).unwrap_or_else(|| {
                        missing.push(p);
                        0.0
                    })
                });
                (v, missing)
            })
            .collect();
        // The misses of every incomplete cell, each cell's without repeats, in one batch.
        let mut still = Vec::new();
        let mut points: Vec<P> = Vec::new();
        let mut owners: Vec<(u32, usize)> = Vec::new();
        for (&i, (v, mut missing)) in pending.iter().zip(round) {
            if missing.is_empty() {
                done[i as usize] = Some(v);
                memos[i as usize] = Memo::new();
                continue;
            }
            missing.sort_unstable_by_key(|p| p.key());
            missing.dedup_by_key(|p| p.key());
            owners.push((i, missing.len()));
            points.extend(missing);
            still.push(i);
        }
        if still.is_empty() {
            return Ok(CellIntegrals::from_cells(done.into_iter().flatten()));
        }
        let values = eval_rows(pdf, &points, batch, 1);
        let mut at = 0;
        for (i, len) in owners {
            let range = at..at + len;
            memos[i as usize].insert_all(&points[range.clone()], values[range].iter().copied());
            at += len;
        }
        pending = still;
    }
    abort(format!(
        "the cell integrals needed more than {MAX_ROUNDS} rounds of density evaluations"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::warp::{CosineHemisphere, Warp};

    fn cosine_rows(u: &[f64], out: &mut [f64]) -> BatchResult {
        for (u, o) in u.chunks(2).zip(out.chunks_mut(3)) {
            let p = CosineHemisphere.sample(DVec2::new(u[0], u[1]));
            o.copy_from_slice(&[p.x, p.y, p.z]);
        }
        Ok(())
    }
    fn cosine_pdf(p: &[f64], out: &mut [f64]) -> BatchResult {
        for (p, o) in p.chunks(3).zip(out.iter_mut()) {
            *o = CosineHemisphere.pdf(DVec3::new(p[0], p[1], p[2]));
        }
        Ok(())
    }
    fn cosine_inverse(p: &[f64], out: &mut [f64]) -> BatchResult {
        for (p, o) in p.chunks(3).zip(out.chunks_mut(2)) {
            let u = CosineHemisphere
                .inverse(DVec3::new(p[0], p[1], p[2]))
                .unwrap_or(DVec2::NAN);
            o.copy_from_slice(&[u.x, u.y]);
        }
        Ok(())
    }

    fn cosine(batch: usize) -> ForeignWarp<'static> {
        ForeignWarp {
            name: CosineHemisphere.name(),
            kind: PointKind::Sphere,
            bounds: PointKind::Sphere.default_bounds(),
            support: CosineHemisphere.support(),
            batch,
            sample: ForeignSampler::Map(&cosine_rows),
            pdf: &cosine_pdf,
            inverse: Some(&cosine_inverse),
        }
    }

    /// An accepted outcome equal to the Rust test's in every number it reports.
    fn assert_same_outcome(out: &Outcome, direct: &Outcome) {
        assert!(out.accepted, "{}", out.reason);
        assert_eq!(out.histogram, direct.histogram);
        assert_eq!(out.statistic, direct.statistic);
        assert_eq!(out.p_value, direct.p_value);
        assert_eq!(out.pdf_integral, direct.pdf_integral);
        assert_eq!(out.unconverged_cells, direct.unconverged_cells);
        assert_eq!(out.max_inverse_error, direct.max_inverse_error);
    }

    /// The batched path gives the outcome the Rust adapter gives, to the bit, for any batch size.
    #[test]
    fn batches_reproduce_the_rust_test() {
        let cfg = Config {
            samples: 200_000,
            seed: 7,
            ..Config::default()
        };
        let direct = crate::check::test_warp(&CosineHemisphere, &cfg).unwrap();
        for batch in [1000, 1 << 20] {
            assert_same_outcome(&test_foreign(&cosine(batch), &cfg, None).unwrap(), &direct);
        }
    }

    /// On the disk the cells refine unevenly (the naive polar map's density 1 / (2 pi r) is
    /// singular at the centre, and thin strips near it refine to the depth limit): the cells
    /// computed again only while they miss values still give the Rust test's outcome, to the bit.
    #[test]
    fn cells_that_refine_alone_still_reproduce_the_rust_test() {
        use crate::warp::NaiveDiskPolar;
        let rows = |u: &[f64], out: &mut [f64]| -> BatchResult {
            for (u, o) in u.chunks(2).zip(out.chunks_mut(2)) {
                let p = NaiveDiskPolar.sample(DVec2::new(u[0], u[1]));
                o.copy_from_slice(&[p.x, p.y]);
            }
            Ok(())
        };
        let pdf = |p: &[f64], out: &mut [f64]| -> BatchResult {
            for (p, o) in p.chunks(2).zip(out.iter_mut()) {
                *o = NaiveDiskPolar.pdf(DVec2::new(p[0], p[1]));
            }
            Ok(())
        };
        let w = ForeignWarp {
            name: NaiveDiskPolar.name(),
            kind: PointKind::Plane,
            bounds: (DVec2::splat(-1.0), DVec2::ONE),
            support: NaiveDiskPolar.support(),
            batch: 1 << 16,
            sample: ForeignSampler::Map(&rows),
            pdf: &pdf,
            inverse: None,
        };
        let cfg = Config {
            samples: 100_000,
            seed: 3,
            inverse_checks: 0,
            ..Config::default()
        };
        let direct = crate::check::test_warp(&NaiveDiskPolar, &cfg).unwrap();
        assert_same_outcome(&test_foreign(&w, &cfg, None).unwrap(), &direct);
    }

    /// A failing callback rejects the test with its own words, whichever callback it is.
    #[test]
    fn a_failing_callback_is_the_reason() {
        let cfg = Config {
            samples: 10_000,
            ..Config::default()
        };
        let fail = |_: &[f64], _: &mut [f64]| -> BatchResult { Err("boom in pdf".into()) };
        let w = ForeignWarp {
            pdf: &fail,
            ..cosine(4096)
        };
        let out = test_foreign(&w, &cfg, None).unwrap();
        assert!(!out.accepted);
        assert_eq!(out.reason, "boom in pdf");
        let w = ForeignWarp {
            sample: ForeignSampler::Map(&fail),
            ..cosine(4096)
        };
        assert_eq!(test_foreign(&w, &cfg, None).unwrap().reason, "boom in pdf");
    }

    /// A density computed in f32 (values noisy at ~1e-7 relative) is integrated at the f32
    /// precision's cubature tolerance, so its cells converge instead of refining to the depth
    /// limit, and the correct f32 code is accepted.
    #[test]
    fn an_f32_density_is_accepted() {
        let pdf_f32 = |p: &[f64], out: &mut [f64]| -> BatchResult {
            for (p, o) in p.chunks(3).zip(out.iter_mut()) {
                let z = p[2] as f32;
                *o = if z >= 0.0 {
                    (z * std::f32::consts::FRAC_1_PI) as f64
                } else {
                    0.0
                };
            }
            Ok(())
        };
        let w = ForeignWarp {
            pdf: &pdf_f32,
            ..cosine(1 << 16)
        };
        let cfg = Config {
            samples: 100_000,
            precision: crate::stats::chi2::Precision::F32,
            ..Config::default()
        };
        let t = std::time::Instant::now();
        let out = test_foreign(&w, &cfg, None).unwrap();
        assert!(out.accepted, "{}", out.reason);
        assert_eq!(out.unconverged_cells, 0);
        assert!(t.elapsed().as_secs() < 60, "took {:?}", t.elapsed());
    }

    /// A stream sampler's chunks read the stream the Rust stream source reads.
    #[test]
    fn a_stream_sampler_is_tested_too() {
        use rand::Rng;
        let sample = |state: u128, out: &mut [f64]| -> BatchResult {
            let mut r = rand_pcg::Pcg64Mcg::new(state);
            for o in out.chunks_mut(2) {
                let (x, y) = (r.next_u64(), r.next_u64());
                o.copy_from_slice(&[crate::rng::u64_to_unit(x), crate::rng::u64_to_unit(y)]);
            }
            Ok(())
        };
        let pdf = |p: &[f64], out: &mut [f64]| -> BatchResult {
            out.iter_mut().zip(p.chunks(2)).for_each(|(o, _)| *o = 1.0);
            Ok(())
        };
        let w = ForeignWarp {
            name: "uniform square (stream)".into(),
            kind: PointKind::Plane,
            bounds: (DVec2::ZERO, DVec2::ONE),
            support: Support::Whole,
            batch: 1 << 16,
            sample: ForeignSampler::Stream(&sample),
            pdf: &pdf,
            inverse: None,
        };
        let cfg = Config {
            samples: 300_000,
            ..Config::default()
        };
        let out = test_foreign(&w, &cfg, None).unwrap();
        assert!(out.accepted, "{}", out.reason);
        assert_eq!(out.samples, 300_000);
    }
}
