//! The BSDF adapter for a model written in another language (Python, C, C++): batch callbacks
//! on flat rows, tested by the very code that tests a Rust [`Bsdf`] ([`crate::check::bsdf`]),
//! with the same outcome, bit for bit, that [`test_bsdf`](crate::check::bsdf::test_bsdf) gives
//! the same model.
//!
//! How: per incident direction, *replay to a fixed point*. A [`Bsdf`] that answers from memos
//! keyed by the exact bits of its arguments runs the Rust checks; a value it does not know is a
//! *miss*, recorded and answered neutrally (`pdf` and `eval` 0, `sample` a placeholder
//! direction). After a run, the misses are evaluated in one batch per callback and the run is
//! repeated; the first run without a miss saw only true values, so it computed what direction
//! evaluation computes, and only its verdict counts (a run with misses may stop early, say at a
//! "sample pdf" failure caused by a placeholder: that verdict is dropped, and the next run goes
//! further). A miss read as 0 never triggers a cubature refinement (a rule's two estimates then
//! agree), so each run adds one refinement level of the cell integrals, as in
//! [`crate::check::foreign`]. So that the rounds are few, the values the checks are known to
//! need are evaluated before they are asked for: the pointwise samples and their `pdf`/`eval`
//! (and the reversed `eval` of a reciprocal model) and the fixed grid before the first run, and
//! the chi-square test's sample stream (chunk by chunk, drawing the redraws a `None` causes in
//! further batches) as soon as a run reaches it. At most [`MAX_ROUNDS`] runs per direction.
//!
//! Memory: the memos hold every row evaluated for one direction (about 100 bytes per
//! chi-square sample, plus the redraws) and are dropped before the next; `samples` and `checks`
//! are limited to [`MAX_ROWS`] each. Callbacks are called from the calling thread only, one at
//! a time, with at most `batch` rows.
//!
//! Errors: a callback that returns `Err(why)` ends the test at that direction with the check
//! [`Check::Callback`] and a reason naming the callback and quoting `why`. Values that are NaN,
//! infinite, negative or not unit directions reach the Rust checks as they are, so they are
//! rejected with the reasons a Rust model gets.

use crate::bsdf::{Bsdf, BsdfSample, Lobes, side_band};
use crate::check::bsdf::{
    BsdfConfig, BsdfOutcome, Check, IncidentOutcome, case_name, fmt_dir, incident_sweep, input_ok,
    sweep, test_incident, validate,
};
use crate::check::foreign::KeyHasher;
use crate::rng::{self, Counter};
use crate::stats::chi2::{BatchResult, CHUNK, DEFAULT_STREAM_BUDGET, case_key};
use crate::stats::domain::DomainError;
use crate::support::Support;
use glam::{DVec2, DVec3};
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hash, Hasher};
use std::sync::{Mutex, PoisonError};

/// Replay runs per incident direction at most (the cubature refines at most 10 levels per
/// piece, the pdf's and the albedo's integrals one after the other).
pub const MAX_ROUNDS: usize = 256;
/// Largest `samples` and `checks` the foreign adapter accepts (its memos hold every row).
pub const MAX_ROWS: u64 = 20_000_000;

/// A batch callback over rows of `(wi, wo)` (6 doubles): fills one value per row. (`Sync` so
/// that a test can run on another thread than its caller's; the adapter itself calls it from
/// one thread at a time.)
pub type PairFn<'a> = dyn Fn(&[f64], &mut [f64]) -> BatchResult + Sync + 'a;

/// The batch sampler: input rows of `(wi, u_lobe, u1, u2)` (6 doubles), output rows of `(wo,
/// pdf, weight)` (5 doubles) and one flag per row, `true` when a direction was returned (a
/// `false` row is [`Bsdf::sample`]'s `None`; its 5 values are ignored).
pub type SampleFn<'a> = dyn Fn(&[f64], &mut [f64], &mut [bool]) -> BatchResult + Sync + 'a;

/// A BSDF described by batch callbacks (conventions of [`crate::bsdf`]: local frame, z = the
/// normal, both directions pointing away from the surface, `eval` without the cosine, `pdf`
/// w.r.t. solid angle, `weight = eval |cos theta_o| / pdf`).
pub struct ForeignBsdf<'a> {
    /// Name: keys the random streams (with the seed and `wi`), as [`Bsdf::name`] does.
    pub name: String,
    /// The sides it scatters to.
    pub lobes: Lobes,
    /// Whether it claims (generalised) reciprocity.
    pub reciprocal: bool,
    /// Whether it claims to lose no energy.
    pub lossless: bool,
    /// Index of refraction on the side of a direction (`None`: 1 everywhere).
    pub ior: Option<&'a (dyn Fn(DVec3) -> f64 + Sync + 'a)>,
    /// Where `pdf(wi, .)` is positive, per `wi` (`None`: the hemispheres of its lobes, as
    /// [`Bsdf::support`]'s default).
    pub support: Option<&'a (dyn Fn(DVec3) -> Support + Sync + 'a)>,
    /// Rows per callback (at least 1).
    pub batch: usize,
    /// The sampler.
    pub sample: &'a SampleFn<'a>,
    /// `f(wi, wo)`.
    pub eval: &'a PairFn<'a>,
    /// The sampling density of `wo` given `wi`.
    pub pdf: &'a PairFn<'a>,
}

/// Test a foreign BSDF over its default sweep ([`incident_sweep`]).
pub fn test_foreign_bsdf(f: &ForeignBsdf, cfg: &BsdfConfig) -> Result<BsdfOutcome, DomainError> {
    test_foreign_bsdf_at(f, &incident_sweep(f.lobes), cfg)
}

/// Test a foreign BSDF at the incident directions `wis`: the outcome
/// [`test_bsdf_at`](crate::check::bsdf::test_bsdf_at) gives the same model (but the wall
/// times). Errors are bad settings only.
pub fn test_foreign_bsdf_at(
    f: &ForeignBsdf,
    wis: &[DVec3],
    cfg: &BsdfConfig,
) -> Result<BsdfOutcome, DomainError> {
    validate(cfg)?;
    for (field, v) in [("samples", cfg.samples), ("checks", cfg.checks)] {
        if v > MAX_ROWS {
            return Err(DomainError::Config(format!(
                "{field} = {v} exceeds {MAX_ROWS}, the most a foreign BSDF test holds in memory"
            )));
        }
    }
    if let Some(k) = cfg.grid.iter().find(|&&k| k == 0 || k > 4096) {
        return Err(DomainError::Config(format!(
            "grid = {:?}: each count must be in [1, 4096] (found {k})",
            cfg.grid
        )));
    }
    sweep(f.name.clone(), wis, cfg, |name, wi, alpha| {
        incident(f, name, wi, cfg, alpha)
    })
}

/// One direction: the replay rounds of the module docs.
fn incident(
    f: &ForeignBsdf,
    name: &str,
    wi: DVec3,
    cfg: &BsdfConfig,
    alpha: f64,
) -> Result<IncidentOutcome, DomainError> {
    let t0 = std::time::Instant::now();
    let mut memo = Memos::default();
    let mut stream_done = false;
    let case = case_name(name, wi);
    // A direction the input check rejects is rejected before any callback runs.
    let first = if input_ok(wi, f.lobes) {
        prefetch_first(f, &mut memo, wi, &case, cfg)
    } else {
        Ok(())
    };
    if let Err(why) = first {
        return Ok(callback_failed(wi, why, t0));
    }
    for _ in 0..MAX_ROUNDS {
        let replay = Replay::new(f, &memo);
        let mut out = test_incident(&replay, name, wi, cfg, alpha)?;
        let mut misses = replay.into_misses();
        if misses.is_empty() {
            out.seconds = t0.elapsed().as_secs_f64();
            return Ok(out);
        }
        if !misses.sample.is_empty() && !stream_done {
            // Only the chi-square stream's samples were not evaluated before the first run.
            stream_done = true;
            if let Err(why) = prefetch_stream(f, &mut memo, wi, &case, cfg) {
                return Ok(callback_failed(wi, why, t0));
            }
            misses
                .sample
                .retain(|r| !memo.sample.map.contains_key(&Key::of(r)));
        }
        if let Err(why) = evaluate(f, &mut memo, &misses) {
            return Ok(callback_failed(wi, why, t0));
        }
    }
    Ok(IncidentOutcome {
        reason: format!(
            "callback: the checks still asked for new values after {MAX_ROUNDS} rounds of batch evaluations (wi = {})",
            fmt_dir(wi)
        ),
        ..callback_failed(wi, String::new(), t0)
    })
}

/// The rejection a failing callback gives.
fn callback_failed(wi: DVec3, why: String, t0: std::time::Instant) -> IncidentOutcome {
    IncidentOutcome {
        wi,
        theta_deg: if wi.is_finite() {
            wi.z.clamp(-1.0, 1.0).acos().to_degrees()
        } else {
            f64::NAN
        },
        passed: false,
        check: Some(Check::Callback),
        reason: format!("callback: {why} (wi = {})", fmt_dir(wi)),
        pdf_integral: None,
        returned_fraction: None,
        chi2: None,
        furnace: None,
        seconds: t0.elapsed().as_secs_f64(),
    }
}

/// A memo key: the bits of six doubles.
#[derive(Clone, Copy, PartialEq, Eq)]
struct Key([u64; 6]);

impl Key {
    fn of(r: &[f64; 6]) -> Key {
        Key(r.map(f64::to_bits))
    }
}

impl Hash for Key {
    fn hash<H: Hasher>(&self, h: &mut H) {
        let mut x = 0u64;
        for &k in &self.0 {
            x = rng::mix64(x ^ k);
        }
        h.write_u64(x);
    }
}

/// Values at known rows; written between runs only, so a run reads it without a lock.
struct Memo<V> {
    map: HashMap<Key, V, BuildHasherDefault<KeyHasher>>,
}

impl<V> Default for Memo<V> {
    fn default() -> Self {
        Memo {
            map: HashMap::default(),
        }
    }
}

#[derive(Default)]
struct Memos {
    sample: Memo<Option<BsdfSample>>,
    pdf: Memo<f64>,
    eval: Memo<f64>,
}

/// Rows missed in one run: `(wi, u_lobe, u1, u2)` for `sample`, `(wi, wo)` for the others.
#[derive(Default)]
struct Misses {
    sample: Vec<[f64; 6]>,
    pdf: Vec<[f64; 6]>,
    eval: Vec<[f64; 6]>,
}

impl Misses {
    fn is_empty(&self) -> bool {
        self.sample.is_empty() && self.pdf.is_empty() && self.eval.is_empty()
    }
}

/// The [`Bsdf`] a run tests: answers from the memos, records misses. One list per worker
/// thread (and one for any other thread), so that threads missing at once do not queue on one
/// lock.
struct Replay<'m> {
    lobes: Lobes,
    reciprocal: bool,
    lossless: bool,
    name: String,
    ior: Option<&'m (dyn Fn(DVec3) -> f64 + Sync + 'm)>,
    support: Option<&'m (dyn Fn(DVec3) -> Support + Sync + 'm)>,
    memo: &'m Memos,
    misses: Vec<Mutex<Misses>>,
}

fn pair(a: DVec3, b: DVec3) -> [f64; 6] {
    [a.x, a.y, a.z, b.x, b.y, b.z]
}

impl<'m> Replay<'m> {
    fn new(f: &'m ForeignBsdf, memo: &'m Memos) -> Self {
        let lists = rayon::current_num_threads() + 1;
        Replay {
            lobes: f.lobes,
            reciprocal: f.reciprocal,
            lossless: f.lossless,
            name: f.name.clone(),
            ior: f.ior,
            support: f.support,
            memo,
            misses: (0..lists).map(|_| Mutex::new(Misses::default())).collect(),
        }
    }

    fn miss(&self, add: impl FnOnce(&mut Misses)) {
        let slot = rayon::current_thread_index().map_or(0, |i| i + 1) % self.misses.len();
        add(&mut self.misses[slot]
            .lock()
            .unwrap_or_else(PoisonError::into_inner));
    }

    /// All misses, each row once.
    fn into_misses(self) -> Misses {
        let mut all = Misses::default();
        for m in self.misses {
            let m = m.into_inner().unwrap_or_else(PoisonError::into_inner);
            all.sample.extend(m.sample);
            all.pdf.extend(m.pdf);
            all.eval.extend(m.eval);
        }
        for v in [&mut all.sample, &mut all.pdf, &mut all.eval] {
            v.sort_unstable_by_key(|r| r.map(f64::to_bits));
            v.dedup_by_key(|r| r.map(f64::to_bits));
        }
        all
    }
}

impl Bsdf for Replay<'_> {
    fn name(&self) -> String {
        self.name.clone()
    }
    fn sample(&self, wi: DVec3, u_lobe: f64, u: DVec2) -> Option<BsdfSample> {
        let row = [wi.x, wi.y, wi.z, u_lobe, u.x, u.y];
        if let Some(&s) = self.memo.sample.map.get(&Key::of(&row)) {
            return s;
        }
        self.miss(|m| m.sample.push(row));
        // A placeholder that every consumer accepts as a direction, so that a chi-square
        // stream meeting misses takes one draw per sample (a `None` would redraw it forever).
        let z = if wi.z < 0.0 { -1.0 } else { 1.0 };
        let z = if self.lobes.reflection { z } else { -z };
        Some(BsdfSample {
            wo: DVec3::new(0.0, 0.0, z),
            pdf: 1.0,
            weight: 0.0,
        })
    }
    fn eval(&self, wi: DVec3, wo: DVec3) -> f64 {
        let row = pair(wi, wo);
        if let Some(&v) = self.memo.eval.map.get(&Key::of(&row)) {
            return v;
        }
        self.miss(|m| m.eval.push(row));
        0.0
    }
    fn pdf(&self, wi: DVec3, wo: DVec3) -> f64 {
        let row = pair(wi, wo);
        if let Some(&v) = self.memo.pdf.map.get(&Key::of(&row)) {
            return v;
        }
        self.miss(|m| m.pdf.push(row));
        0.0
    }
    fn lobes(&self) -> Lobes {
        self.lobes
    }
    fn reciprocal(&self) -> bool {
        self.reciprocal
    }
    fn lossless(&self) -> bool {
        self.lossless
    }
    fn ior(&self, w: DVec3) -> f64 {
        self.ior.map_or(1.0, |f| f(w))
    }
    fn support(&self, wi: DVec3) -> Support {
        if let Some(s) = self.support {
            return s(wi);
        }
        // The trait's default (an override cannot call it).
        let up = wi.z > 0.0;
        let mut pieces = Vec::new();
        if self.lobes.reflection {
            pieces.push(side_band(up, 0.0, 1.0));
        }
        if self.lobes.transmission {
            pieces.push(side_band(!up, 0.0, 1.0));
        }
        Support::Sphere(pieces)
    }
}

/// `sample` at `rows` in batches, into the memo; returns the results in order.
fn call_sample(
    f: &ForeignBsdf,
    memo: &mut Memos,
    rows: &[[f64; 6]],
) -> Result<Vec<Option<BsdfSample>>, String> {
    let batch = f.batch.max(1);
    let mut results = Vec::with_capacity(rows.len());
    let mut input = Vec::new();
    let mut out = Vec::new();
    let mut valid = Vec::new();
    for chunk in rows.chunks(batch) {
        input.clear();
        input.extend(chunk.iter().flatten());
        out.clear();
        out.resize(chunk.len() * 5, 0.0);
        valid.clear();
        valid.resize(chunk.len(), false);
        (f.sample)(&input, &mut out, &mut valid).map_err(|why| failed("sample", why))?;
        for ((row, o), &ok) in chunk.iter().zip(out.chunks_exact(5)).zip(&valid) {
            let s = ok.then(|| BsdfSample {
                wo: DVec3::new(o[0], o[1], o[2]),
                pdf: o[3],
                weight: o[4],
            });
            memo.sample.map.insert(Key::of(row), s);
            results.push(s);
        }
    }
    Ok(results)
}

/// The reason a failing callback gives: its own words when they name it already (the Python
/// package's "the pdf callback raised ..."), else `the {what} callback failed: {why}`.
fn failed(what: &str, why: String) -> String {
    if why.starts_with(&format!("the {what} callback")) {
        why
    } else {
        format!("the {what} callback failed: {why}")
    }
}

/// `g` (`pdf` or `eval`, named `what`) at `rows` in batches, into `memo`.
fn call_pair(
    g: &PairFn,
    what: &str,
    batch: usize,
    memo: &mut Memo<f64>,
    rows: &[[f64; 6]],
) -> Result<(), String> {
    let mut input = Vec::new();
    let mut out = Vec::new();
    memo.map.reserve(rows.len());
    for chunk in rows.chunks(batch.max(1)) {
        input.clear();
        input.extend(chunk.iter().flatten());
        out.clear();
        out.resize(chunk.len(), 0.0);
        g(&input, &mut out).map_err(|why| failed(what, why))?;
        for (row, &v) in chunk.iter().zip(&out) {
            memo.map.insert(Key::of(row), v);
        }
    }
    Ok(())
}

/// Evaluate one run's misses.
fn evaluate(f: &ForeignBsdf, memo: &mut Memos, m: &Misses) -> Result<(), String> {
    call_sample(f, memo, &m.sample)?;
    call_pair(f.pdf, "pdf", f.batch, &mut memo.pdf, &m.pdf)?;
    call_pair(f.eval, "eval", f.batch, &mut memo.eval, &m.eval)
}

/// The values the pointwise checks (step 2) and the grid checks (step 3) of
/// [`crate::check::bsdf`] read, in batches: the samples of the checked draws, `pdf` and `eval`
/// at their directions, and at the grid's cell centres (`eval(wo, wi)` too for a reciprocal
/// model).
fn prefetch_first(
    f: &ForeignBsdf,
    memo: &mut Memos,
    wi: DVec3,
    case: &str,
    cfg: &BsdfConfig,
) -> Result<(), String> {
    // The uniforms of the pointwise pass: sample i reads values 3i .. 3i + 2 of this counter.
    let counter = Counter {
        key: rng::derive(case_key(cfg.seed, case), 1),
    };
    let u = |i: u64| rng::u64_to_unit52(counter.u64_at(i));
    let rows: Vec<[f64; 6]> = (0..cfg.checks)
        .map(|i| [wi.x, wi.y, wi.z, u(3 * i), u(3 * i + 1), u(3 * i + 2)])
        .collect();
    let samples = call_sample(f, memo, &rows)?;
    drop(rows);
    let mut wos: Vec<DVec3> = samples.iter().flatten().map(|s| s.wo).collect();
    let [nphi, nz] = cfg.grid;
    for j in 0..nz {
        for i in 0..nphi {
            let c = DVec2::new(
                (i as f64 + 0.5) / nphi as f64 * std::f64::consts::TAU,
                -1.0 + (j as f64 + 0.5) * 2.0 / nz as f64,
            );
            wos.push(crate::stats::domain::DomainPoint::from_param(c));
        }
    }
    let fwd: Vec<[f64; 6]> = wos.iter().map(|&wo| pair(wi, wo)).collect();
    call_pair(f.pdf, "pdf", f.batch, &mut memo.pdf, &fwd)?;
    let mut evals = fwd;
    if f.reciprocal {
        evals.extend(wos.iter().map(|&wo| pair(wo, wi)));
    }
    call_pair(f.eval, "eval", f.batch, &mut memo.eval, &evals)
}

/// The chi-square test's sample stream (see `chi_square` in [`crate::check::bsdf`]): chunk `c`
/// of [`CHUNK`] samples reads the PCG stream keyed by `(case key, c)`, three uniforms per draw,
/// and a `None` is redrawn. The draws of a chunk are a fixed sequence whatever `sample`
/// returns, so they are evaluated in batches: as many draws as samples first, then as many more
/// as the returned fraction so far says are still needed, until the chunk has its samples (or
/// one sample has used up the stream's budget, where the Rust test stops).
fn prefetch_stream(
    f: &ForeignBsdf,
    memo: &mut Memos,
    wi: DVec3,
    case: &str,
    cfg: &BsdfConfig,
) -> Result<(), String> {
    let key = case_key(cfg.seed, case);
    // Draws of three uniforms one sample may take before the stream's budget stops it.
    let max_attempts = DEFAULT_STREAM_BUDGET / 3 + 1;
    let chunks = cfg.samples.div_ceil(CHUNK);
    for c in 0..chunks {
        let n = (cfg.samples - c * CHUNK).min(CHUNK);
        let mut r = rng::stream_from_key(rng::derive(key, c));
        let (mut got, mut drawn, mut attempts) = (0u64, 0u64, 0u64);
        let mut want = n;
        while got < n && attempts < max_attempts {
            let rows: Vec<[f64; 6]> = (0..want)
                .map(|_| {
                    let mut u = || rng::u64_to_unit52(rand::Rng::next_u64(&mut r));
                    let (a, b, c) = (u(), u(), u());
                    [wi.x, wi.y, wi.z, a, b, c]
                })
                .collect();
            drawn += want;
            for s in call_sample(f, memo, &rows)? {
                if got == n {
                    break;
                }
                if s.is_some() {
                    got += 1;
                    attempts = 0;
                } else {
                    attempts += 1;
                }
            }
            // The returned fraction so far (at least 1 %: a lower one is the budget's business)
            // sizes the next batch, with a margin so that one more batch usually suffices.
            let frac = (got as f64 / drawn as f64).max(0.01);
            let left = (n - got) as f64;
            want = ((left / frac) * 1.1 + 64.0).min(16.0 * CHUNK as f64) as u64;
        }
    }
    Ok(())
}
