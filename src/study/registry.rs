//! The registry of experiment kinds: the one list from which spec parsing, `mcverify run`,
//! `mcverify report` (its order), the kinds list and the subcommand shortcuts derive.

use super::experiment::{Error, Executed, Kind, Verdict, WriteOptions, execute};
use super::shard::{self, Header, Shard, Sharded};
use super::{SpecError, bench, bsdf, chi2, convergence, image, lecture, pointsets, render};
use std::any::Any;
use std::path::{Path, PathBuf};

/// The kinds, in the order `mcverify report` runs them (specs of one kind by file name).
pub static REGISTRY: &[Entry] = &[
    Entry::of::<lecture::Lecture>(),
    Entry::sharded::<chi2::Chi2>(),
    Entry::sharded::<chi2::Chi2FalseAlarm>(),
    Entry::sharded::<chi2::Chi2Power>(),
    Entry::sharded::<bsdf::BsdfGate>(),
    Entry::of::<pointsets::Pointsets>(),
    Entry::sharded::<convergence::Convergence>(),
    Entry::sharded::<render::Render>(),
    Entry::sharded::<image::Image>(),
    Entry::of::<bench::Bench>(),
];

/// Parses a spec's fields as one kind.
type ParseFn = fn(&str, toml::Table) -> Result<Box<dyn Loaded>, SpecError>;
/// Merges the checked partials of one kind into a directory.
type MergeFn =
    fn(&[(Header, PathBuf)], &Path, WriteOptions, &mut dyn FnMut(&str)) -> Result<Verdict, Error>;

/// One registered kind: its name, how to parse its spec, and (for kinds that shard) how to merge
/// its partials.
pub struct Entry {
    /// The `kind` of its spec files.
    pub name: &'static str,
    /// [`Kind::VOLATILE`].
    pub volatile: bool,
    parse: ParseFn,
    merge: Option<MergeFn>,
}

impl Entry {
    /// The entry of kind `K`, which does not shard.
    pub const fn of<K: Kind>() -> Entry {
        Entry {
            name: K::NAME,
            volatile: K::VOLATILE,
            parse: parse_kind::<K>,
            merge: None,
        }
    }

    /// The entry of kind `K`, which shards.
    pub const fn sharded<K: Sharded>() -> Entry {
        Entry {
            name: K::NAME,
            volatile: K::VOLATILE,
            parse: parse_sharded::<K>,
            merge: Some(merge_kind::<K>),
        }
    }

    /// Whether its runs shard.
    pub fn shards(&self) -> bool {
        self.merge.is_some()
    }
}

/// The names of the kinds that shard.
pub fn sharded_kind_names() -> Vec<&'static str> {
    REGISTRY
        .iter()
        .filter(|e| e.shards())
        .map(|e| e.name)
        .collect()
}

/// Merge partial files (of any kind that shards) into `out`, after checking that they are the
/// shards of one run, each once; returns the verdict and the partials read in shard order.
pub fn merge(
    parts: &[PathBuf],
    out: &Path,
    opts: WriteOptions,
    progress: &mut dyn FnMut(&str),
) -> Result<(Verdict, Vec<PathBuf>), Error> {
    let ordered = shard::check_headers(parts)?;
    let kind = &ordered[0].0.kind;
    let entry = entry(kind).ok_or_else(|| {
        Error::other(shard::MergeError(format!(
            "merge: {} is a partial of unknown kind `{kind}`",
            ordered[0].1.display()
        )))
    })?;
    let Some(merge) = entry.merge else {
        return Err(Error::other(shard::MergeError(format!(
            "merge: kind `{kind}` does not shard"
        ))));
    };
    let verdict = merge(&ordered, out, opts, progress)?;
    Ok((verdict, ordered.into_iter().map(|(_, p)| p).collect()))
}

fn merge_kind<K: Sharded>(
    ordered: &[(Header, PathBuf)],
    out: &Path,
    opts: WriteOptions,
    progress: &mut dyn FnMut(&str),
) -> Result<Verdict, Error> {
    Ok(shard::merge::<K>(ordered, out, opts, progress)?.verdict)
}

/// The names of every kind, in registry order.
pub fn kind_names() -> Vec<&'static str> {
    REGISTRY.iter().map(|e| e.name).collect()
}

/// The registered kind `name`.
pub fn entry(name: &str) -> Option<&'static Entry> {
    REGISTRY.iter().find(|e| e.name == name)
}

/// The registry position of kind `name` (`None` for an unknown kind).
pub fn rank(name: &str) -> Option<usize> {
    REGISTRY.iter().position(|e| e.name == name)
}

/// Parse the fields of a spec (its `kind` and `scale` already taken out) as kind `kind`.
pub(crate) fn parse(path: &str, kind: &str, table: toml::Table) -> Result<Experiment, SpecError> {
    let entry = entry(kind).ok_or_else(|| SpecError::Parse {
        path: path.into(),
        msg: format!(
            "unknown experiment kind `{kind}` (known: {})",
            kind_names().join(", ")
        ),
    })?;
    Ok(Experiment((entry.parse)(path, table)?))
}

fn parse_spec<K: Kind>(path: &str, table: toml::Table) -> Result<K::Spec, SpecError> {
    <K::Spec as serde::Deserialize>::deserialize(toml::Value::Table(table)).map_err(|e| {
        SpecError::Parse {
            path: path.into(),
            msg: e.to_string().trim().to_string(),
        }
    })
}

fn parse_kind<K: Kind>(path: &str, table: toml::Table) -> Result<Box<dyn Loaded>, SpecError> {
    Ok(Box::new(Typed::<K>(parse_spec::<K>(path, table)?, None)))
}

fn parse_sharded<K: Sharded>(path: &str, table: toml::Table) -> Result<Box<dyn Loaded>, SpecError> {
    let spec = parse_spec::<K>(path, table)?;
    Ok(Box::new(Typed::<K>(spec, Some(shard::run_shard::<K>))))
}

/// An experiment read from a spec file: a spec of some registered kind.
pub struct Experiment(Box<dyn Loaded>);

impl std::fmt::Debug for Experiment {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Experiment({})", self.0.kind())
    }
}

impl Experiment {
    /// A spec of kind `K`.
    pub fn new<K: Kind>(spec: K::Spec) -> Experiment {
        Experiment(Box::new(Typed::<K>(spec, None)))
    }
    /// A spec of kind `K`, which shards.
    pub fn new_sharded<K: Sharded>(spec: K::Spec) -> Experiment {
        Experiment(Box::new(Typed::<K>(spec, Some(shard::run_shard::<K>))))
    }
    /// The spec's `kind`.
    pub fn kind(&self) -> &'static str {
        self.0.kind()
    }
    /// Check the values the spec's types cannot ([`Kind::validate`]).
    pub fn validate(&self) -> Result<(), SpecError> {
        self.0.validate()
    }
    /// The spec, if it is of kind `K`.
    pub fn spec<K: Kind>(&self) -> Option<&K::Spec> {
        self.0.as_any().downcast_ref::<K::Spec>()
    }
    /// Run it through [`execute`] into `out`.
    pub fn execute(
        &self,
        out: &Path,
        opts: WriteOptions,
        progress: &mut dyn FnMut(&str),
    ) -> Result<Verdict, Error> {
        self.0.execute(out, opts, progress)
    }
    /// Whether its kind shards.
    pub fn shards(&self) -> bool {
        entry(self.kind()).is_some_and(Entry::shards)
    }
    /// Run shard `shard` of it and write the partial into `out` ([`shard::run_shard`]); an error
    /// naming the kinds that shard if this one does not.
    pub fn run_shard(
        &self,
        shard: Shard,
        out: &Path,
        progress: &mut dyn FnMut(&str),
    ) -> Result<PathBuf, Error> {
        self.0.run_shard(shard, out, progress)
    }
}

trait Loaded: Send + Sync {
    fn kind(&self) -> &'static str;
    fn validate(&self) -> Result<(), SpecError>;
    fn execute(
        &self,
        out: &Path,
        opts: WriteOptions,
        progress: &mut dyn FnMut(&str),
    ) -> Result<Verdict, Error>;
    fn as_any(&self) -> &dyn Any;
    fn run_shard(
        &self,
        shard: Shard,
        out: &Path,
        progress: &mut dyn FnMut(&str),
    ) -> Result<PathBuf, Error>;
}

/// Runs one shard of a spec of kind `K`.
type ShardFn<K> =
    fn(&<K as Kind>::Spec, Shard, &Path, &mut dyn FnMut(&str)) -> Result<PathBuf, Error>;

struct Typed<K: Kind>(K::Spec, Option<ShardFn<K>>);

impl<K: Kind> Loaded for Typed<K> {
    fn kind(&self) -> &'static str {
        K::NAME
    }
    fn validate(&self) -> Result<(), SpecError> {
        K::validate(&self.0)
    }
    fn execute(
        &self,
        out: &Path,
        opts: WriteOptions,
        progress: &mut dyn FnMut(&str),
    ) -> Result<Verdict, Error> {
        let Executed { verdict, .. } = execute::<K>(&self.0, out, opts, progress)?;
        Ok(verdict)
    }
    fn as_any(&self) -> &dyn Any {
        &self.0
    }
    fn run_shard(
        &self,
        shard: Shard,
        out: &Path,
        progress: &mut dyn FnMut(&str),
    ) -> Result<PathBuf, Error> {
        match self.1 {
            Some(f) => f(&self.0, shard, out, progress),
            None => Err(Error::Spec(SpecError::Invalid(format!(
                "kind `{}` does not shard (kinds that do: {})",
                K::NAME,
                sharded_kind_names().join(", ")
            )))),
        }
    }
}
