//! The shape every experiment kind has: a spec, a pure run, a writer and a verdict ([`Kind`]),
//! and the one runner ([`execute`]) that `mcverify run`, `mcverify report` and the subcommand
//! shortcuts all go through (run -> write -> `run.json`).

use super::SpecError;
use crate::output::{self, OutputError};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Instant, SystemTime};

/// Every error an experiment can end with. Input errors (a spec, scene, mesh or point file that
/// cannot be used) exit 2 in the CLI like every other error; a failed gate is not an error but a
/// [`Verdict`].
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A malformed spec (names the field and the limit).
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// A result could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// Anything else a kind reports (a scene that cannot be loaded, a point file that cannot be
    /// read); the message is the kind's own.
    #[error(transparent)]
    Other(Box<dyn std::error::Error + Send + Sync>),
}

impl Error {
    /// Wrap a kind's own error.
    pub fn other(e: impl std::error::Error + Send + Sync + 'static) -> Error {
        Error::Other(Box::new(e))
    }
}

/// How a run ended: whether its gate passed, and one line for the terminal and the index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Verdict {
    /// `false` when a gate failed (exit 1).
    pub passed: bool,
    /// One-line summary of the numbers that decided.
    pub summary: String,
}

/// What the writer is asked to produce besides `result.json`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WriteOptions {
    /// Draw the plots (tables and `result.json` are always written).
    pub plots: bool,
}

impl Default for WriteOptions {
    fn default() -> Self {
        WriteOptions { plots: true }
    }
}

/// What a run may use besides its spec: where a cache of expensive inputs may live between runs
/// (the render reference), a sink for volatile facts (timings, cache hits: they go to `run.json`,
/// never to `result.json`) and a progress sink.
pub struct Env<'a> {
    /// The output directory, where a kind may keep a cache keyed by a hash of its inputs.
    pub cache_dir: &'a Path,
    /// Volatile facts for `run.json`.
    pub facts: BTreeMap<String, f64>,
    /// Progress lines (the CLI prints them on stderr).
    pub progress: &'a mut dyn FnMut(&str),
}

/// One experiment kind. Adding a kind is one module implementing this trait plus one line in
/// [`super::registry::REGISTRY`].
pub trait Kind: 'static {
    /// The `kind` of its spec files.
    const NAME: &'static str;
    /// Whether its results are measurements of this machine (timings) rather than of the code:
    /// `mcverify report` then re-runs it only when asked (`--bench`), so that a plain report run
    /// leaves the committed report alone.
    const VOLATILE: bool = false;
    /// What a spec file (after the `[scale.*]` overrides) deserialises into.
    type Spec: serde::de::DeserializeOwned
        + serde::Serialize
        + std::fmt::Debug
        + Send
        + Sync
        + 'static;
    /// The result struct (the deterministic part of `result.json`).
    type Result: serde::Serialize;
    /// Check what the spec's types cannot: ranges and the limits that keep a run from
    /// allocating without bound; the message names the field and the limit.
    fn validate(spec: &Self::Spec) -> Result<(), SpecError>;
    /// The experiment itself: spec in, result out; no printing, no exiting, and no files but the
    /// declared cache in [`Env::cache_dir`].
    fn run(spec: &Self::Spec, env: &mut Env) -> Result<Self::Result, Error>;
    /// Write `result.json` (and tables and plots) into `dir`.
    fn write(
        dir: &Path,
        spec: &Self::Spec,
        result: &Self::Result,
        opts: WriteOptions,
    ) -> Result<(), Error>;
    /// The gate's verdict and the one-line summary.
    fn verdict(spec: &Self::Spec, result: &Self::Result) -> Verdict;
}

/// A finished run: its result (for `--json` and tables) and verdict.
pub struct Executed<R> {
    /// The result struct.
    pub result: R,
    /// The verdict.
    pub verdict: Verdict,
}

/// The one runner: validate, check the output directory, run, write, then `run.json` (the
/// volatile facts: time, host, git revision, timings).
pub fn execute<K: Kind>(
    spec: &K::Spec,
    out: &Path,
    opts: WriteOptions,
    progress: &mut dyn FnMut(&str),
) -> Result<Executed<K::Result>, Error> {
    K::validate(spec)?;
    // The output directory is checked before the work, not after an hour of it.
    output::ensure_dir(out)?;
    let started = SystemTime::now();
    let t0 = Instant::now();
    let mut env = Env {
        cache_dir: out,
        facts: BTreeMap::new(),
        progress,
    };
    let result = K::run(spec, &mut env)?;
    let t_run = t0.elapsed().as_secs_f64();
    finish::<K>(
        out,
        spec,
        result,
        opts,
        (started, t0),
        ("run", t_run),
        env.facts,
    )
}

/// After a run (or a merge): write its files, then `run.json` with the phase's time (`phase`:
/// its name and seconds) and the run's facts, and judge it.
pub(crate) fn finish<K: Kind>(
    out: &Path,
    spec: &K::Spec,
    result: K::Result,
    opts: WriteOptions,
    (started, t0): (SystemTime, Instant),
    phase: (&str, f64),
    facts: BTreeMap<String, f64>,
) -> Result<Executed<K::Result>, Error> {
    K::write(out, spec, &result, opts)?;
    let mut info = output::RunInfo::collect(started, t0.elapsed().as_secs_f64());
    info.timings.insert(phase.0.into(), phase.1);
    info.timings.extend(facts);
    output::write_json(&out.join("run.json"), &info)?;
    let verdict = K::verdict(spec, &result);
    Ok(Executed { result, verdict })
}

/// `PASS`, or `FAIL: ` and what failed, joined by `sep`.
pub fn verdict_text<S: AsRef<str>>(passed: bool, failures: &[S], sep: &str) -> String {
    if passed {
        "PASS".into()
    } else {
        let f: Vec<&str> = failures.iter().map(AsRef::as_ref).collect();
        format!("FAIL: {}", f.join(sep))
    }
}
