//! Sharding: one experiment split into `n` independent processes (a Slurm array, a Kubernetes
//! Indexed Job, or a loop of shell commands), each writing a *partial* file, and the merge that
//! turns the partials back into exactly the `result.json` (and plots) the unsharded run writes.
//!
//! A kind that shards ([`Sharded`]) numbers its work in *units* (a seed of a study, a replicate, a
//! block of 2^20 samples of one test) and says how a range of units is computed and how the
//! records of every unit, in unit order, become its result. Shard `m` of `n` covers the units
//! `[m U / n, (m + 1) U / n)`. Byte identity holds because a unit's record depends on the spec and
//! the unit's index alone (every stream is keyed by (seed, experiment, index)), and because the
//! records are combined in one fixed order whatever the shard count: integer histograms add
//! exactly, and floating-point values are kept per unit (never summed per shard), so the merge
//! forms the same sums, in the same order, as the unsharded run.
//!
//! A partial file is JSON: a header ([`Header`]: the spec itself and its hash, the seed, `m/n`,
//! the unit range, and the build fingerprint) and the kind's data. It is written atomically, so an
//! interrupted shard leaves no partial behind.

use super::experiment::{Env, Error, Executed, Kind, WriteOptions, finish};
use crate::output::{self, OutputError};
use serde::{Deserialize, Serialize, de::DeserializeOwned};
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::time::{Instant, SystemTime};

mod args;
pub use args::{MAX_SHARDS, Shard, ShardArg};

/// A kind whose runs split into independent units (see the module docs).
pub trait Sharded: Kind {
    /// What a shard computes for its range of units: the units' records, or sums that combine
    /// exactly (integer counts).
    type Partial: Serialize + DeserializeOwned;
    /// How many units the run has.
    fn units(spec: &Self::Spec) -> Result<u64, Error>;
    /// The records of the units `range` (a sub-range of `0..units`).
    fn run_units(
        spec: &Self::Spec,
        range: Range<u64>,
        env: &mut Env,
    ) -> Result<Self::Partial, Error>;
    /// The result from the partials of consecutive ranges that together cover every unit, in unit
    /// order (read one at a time, so they need not all be in memory at once).
    fn assemble(
        spec: &Self::Spec,
        parts: &mut dyn Iterator<Item = Result<Self::Partial, Error>>,
        env: &mut Env,
    ) -> Result<Self::Result, Error>;
}

/// What produced a partial: results of different builds are merged only when every code path they
/// took is known to give the same bits.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Fingerprint {
    /// Crate version.
    pub version: String,
    /// Git revision the binary was built from (`unknown` outside a checkout).
    pub git_revision: String,
    /// `rustc --version` of the build.
    pub rustc: String,
    /// The vector path the hot loops dispatched to at run time (`avx512`, `avx2` or `baseline`).
    pub simd: String,
}

impl Fingerprint {
    /// This build on this machine.
    pub fn current() -> Fingerprint {
        Fingerprint {
            version: env!("CARGO_PKG_VERSION").into(),
            git_revision: env!("MCVERIFY_GIT_REVISION").into(),
            rustc: env!("MCVERIFY_RUSTC_VERSION").into(),
            simd: crate::stats::chi2::simd_path().into(),
        }
    }

    /// The fields that must agree for a merge. The vector path may differ: the dispatched copies
    /// of the hot loops compute bit-identical results (IEEE operations lane by lane, no
    /// contraction into FMA; tested in `stats::chi2::binning` and the renderer's integrator), so
    /// nodes with and without AVX-512 merge.
    fn must_match(&self) -> (&str, &str, &str) {
        (&self.version, &self.git_revision, &self.rustc)
    }
}

/// The header of a partial file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Always `"mcverify-partial"`.
    pub format: String,
    /// The experiment kind.
    pub kind: String,
    /// A 64-bit hash of the spec's JSON (hex).
    pub spec_hash: String,
    /// The spec's master seed, when it has one.
    pub seed: Option<u64>,
    /// This shard.
    pub shard: Shard,
    /// The units this shard covers.
    pub units: [u64; 2],
    /// All units of the run.
    pub total_units: u64,
    /// What produced it.
    pub fingerprint: Fingerprint,
}

const FORMAT: &str = "mcverify-partial";

#[derive(Serialize)]
struct PartialOut<'a, S: Serialize, P: Serialize> {
    header: Header,
    spec: &'a S,
    data: &'a P,
}

#[derive(Deserialize)]
struct PartialIn<D> {
    header: Header,
    spec: serde_json::Value,
    data: D,
}

/// A partial read for its header and spec: the data is scanned but not kept.
type PartialHead = PartialIn<serde::de::IgnoredAny>;

/// The spec's JSON and its hash: the merge compares hashes and rebuilds the spec from the JSON.
fn spec_json<S: Serialize>(spec: &S) -> (serde_json::Value, String) {
    let v = serde_json::to_value(spec).expect("specs always serialise");
    let text = serde_json::to_string(&v).expect("JSON values always print");
    (v, format!("{:016x}", crate::rng::hash_str(&text)))
}

/// Run shard `shard` of `spec` and write its partial into `out`; returns the partial's path.
pub fn run_shard<K: Sharded>(
    spec: &K::Spec,
    shard: Shard,
    out: &Path,
    progress: &mut dyn FnMut(&str),
) -> Result<PathBuf, Error> {
    K::validate(spec)?;
    output::ensure_dir(out)?;
    let total = K::units(spec)?;
    let range = shard.range(total);
    progress(&format!(
        "{} shard {}/{}: units {}..{} of {total}",
        K::NAME,
        shard.m,
        shard.n,
        range.start,
        range.end
    ));
    let mut env = Env {
        cache_dir: out,
        facts: BTreeMap::new(),
        progress,
    };
    let data = K::run_units(spec, range.clone(), &mut env)?;
    let (v, hash) = spec_json(spec);
    let header = Header {
        format: FORMAT.into(),
        kind: K::NAME.into(),
        seed: v.get("seed").and_then(serde_json::Value::as_u64),
        spec_hash: hash,
        shard,
        units: [range.start, range.end],
        total_units: total,
        fingerprint: Fingerprint::current(),
    };
    let path = out.join(shard.file_name());
    let text = serde_json::to_string(&PartialOut {
        header,
        spec,
        data: &data,
    })
    .expect("partials always serialise");
    output::write_text(&path, &text)?;
    Ok(path)
}

/// A merge that cannot go ahead; the message names the offending files.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct MergeError(pub String);

/// The headers of `parts`, checked against each other: one kind, spec, seed, shard count and unit
/// total, matching builds, and each shard exactly once. Returns them in shard order.
pub fn check_headers(parts: &[PathBuf]) -> Result<Vec<(Header, PathBuf)>, Error> {
    if parts.is_empty() {
        return Err(Error::other(MergeError(
            "merge: no partial files given".into(),
        )));
    }
    let mut heads = Vec::new();
    for p in parts {
        heads.push((read_header(p)?, p.clone()));
    }
    let (first, first_path) = heads[0].clone();
    let name = |p: &Path| p.display().to_string();
    for (h, p) in &heads[1..] {
        let differs = |what: &str, a: String, b: String| {
            Error::other(MergeError(format!(
                "merge: {} and {} are shards of different runs ({what}: {a} against {b})",
                name(&first_path),
                name(p)
            )))
        };
        if h.kind != first.kind {
            return Err(differs("kind", first.kind.clone(), h.kind.clone()));
        }
        if h.seed != first.seed {
            return Err(differs(
                "seed",
                format!("{:?}", first.seed),
                format!("{:?}", h.seed),
            ));
        }
        if h.spec_hash != first.spec_hash {
            return Err(differs(
                "spec hash",
                first.spec_hash.clone(),
                h.spec_hash.clone(),
            ));
        }
        if h.shard.n != first.shard.n {
            return Err(differs(
                "shard count",
                first.shard.n.to_string(),
                h.shard.n.to_string(),
            ));
        }
        if h.total_units != first.total_units {
            return Err(differs(
                "units",
                first.total_units.to_string(),
                h.total_units.to_string(),
            ));
        }
        if h.fingerprint.must_match() != first.fingerprint.must_match() {
            return Err(differs(
                "build (version, git revision, rustc)",
                format!("{:?}", first.fingerprint.must_match()),
                format!("{:?}", h.fingerprint.must_match()),
            ));
        }
    }
    let n = first.shard.n as usize;
    let mut slot: Vec<Option<usize>> = vec![None; n];
    for (i, (h, p)) in heads.iter().enumerate() {
        let m = h.shard.m as usize;
        if let Some(j) = slot[m] {
            return Err(Error::other(MergeError(format!(
                "merge: {} and {} are both shard {m}/{n}",
                name(&heads[j].1),
                name(p)
            ))));
        }
        if h.units != {
            let r = h.shard.range(h.total_units);
            [r.start, r.end]
        } {
            return Err(Error::other(MergeError(format!(
                "merge: {} claims units {:?}, not those of shard {m}/{n}",
                name(p),
                h.units
            ))));
        }
        slot[m] = Some(i);
    }
    let missing: Vec<String> = (0..n)
        .filter(|&m| slot[m].is_none())
        .map(|m| format!("{m}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(Error::other(MergeError(format!(
            "merge: missing shard(s) {} (given {} of {n} partials; the first is {})",
            missing.join(", "),
            heads.len(),
            name(&first_path)
        ))));
    }
    let mut ordered = Vec::with_capacity(n);
    for s in slot {
        ordered.push(heads[s.expect("every slot is filled")].clone());
    }
    Ok(ordered)
}

fn corrupt(p: &Path, why: impl std::fmt::Display) -> Error {
    Error::other(MergeError(format!(
        "merge: {} is not a complete mcverify partial: {why}",
        p.display()
    )))
}

fn read_partial<D: DeserializeOwned>(p: &Path) -> Result<PartialIn<D>, Error> {
    let text = std::fs::read_to_string(p).map_err(|e| {
        Error::Output(OutputError::Io {
            path: p.to_path_buf(),
            source: e,
        })
    })?;
    let part: PartialIn<D> = serde_json::from_str(&text).map_err(|e| corrupt(p, e))?;
    if part.header.format != FORMAT {
        return Err(corrupt(p, format!("format `{}`", part.header.format)));
    }
    Ok(part)
}

fn read_header(p: &Path) -> Result<Header, Error> {
    let part: PartialHead = read_partial(p)?;
    // The header's hash must be the spec's own: a hand-edited spec is a different run.
    let text = serde_json::to_string(&part.spec).expect("JSON values always print");
    if format!("{:016x}", crate::rng::hash_str(&text)) != part.header.spec_hash {
        return Err(corrupt(p, "its spec does not match its spec hash"));
    }
    Ok(part.header)
}

/// The spec kind `K` recorded in a partial (the merge needs no spec file).
pub fn spec_of<K: Kind>(path: &Path) -> Result<K::Spec, Error> {
    let part: PartialHead = read_partial(path)?;
    let spec: K::Spec = serde_json::from_value(part.spec).map_err(|e| corrupt(path, e))?;
    // The spec must survive its JSON round trip, or the merged run would not be the one run.
    if spec_json(&spec).1 != part.header.spec_hash {
        return Err(corrupt(path, "its spec does not read back as written"));
    }
    Ok(spec)
}

/// Merge the partials `ordered` (checked by [`check_headers`]) of kind `K` into `out`: the same
/// `result.json` and plots the unsharded run writes, then `run.json`.
pub fn merge<K: Sharded>(
    ordered: &[(Header, PathBuf)],
    out: &Path,
    opts: WriteOptions,
    progress: &mut dyn FnMut(&str),
) -> Result<Executed<K::Result>, Error> {
    let spec = spec_of::<K>(&ordered[0].1)?;
    K::validate(&spec)?;
    output::ensure_dir(out)?;
    let started = SystemTime::now();
    let t0 = Instant::now();
    let mut env = Env {
        cache_dir: out,
        facts: BTreeMap::new(),
        progress,
    };
    let mut parts = ordered.iter().map(|(_, p)| -> Result<K::Partial, Error> {
        let part: PartialIn<K::Partial> = read_partial(p)?;
        Ok(part.data)
    });
    let result = K::assemble(&spec, &mut parts, &mut env)?;
    drop(parts);
    let t_merge = t0.elapsed().as_secs_f64();
    finish::<K>(
        out,
        &spec,
        result,
        opts,
        (started, t0),
        ("merge", t_merge),
        env.facts,
    )
}

/// Run every unit of `spec` through [`Sharded::run_units`] and [`Sharded::assemble`]: what a
/// sharded kind's [`Kind::run`] is, so that one process and `n` shards compute the same records
/// and combine them the same way.
pub fn run_whole<K: Sharded>(spec: &K::Spec, env: &mut Env) -> Result<K::Result, Error> {
    let total = K::units(spec)?;
    let part = K::run_units(spec, 0..total, env)?;
    K::assemble(spec, &mut std::iter::once(Ok(part)), env)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_tile_the_units() {
        for total in [0u64, 1, 5, 44 * 200, u64::MAX / 3] {
            for n in [1u32, 2, 3, 7, 1000] {
                let mut next = 0;
                for m in 0..n {
                    let r = Shard::new(m, n).unwrap().range(total);
                    assert_eq!(r.start, next);
                    next = r.end;
                }
                assert_eq!(next, total);
            }
        }
    }
}
