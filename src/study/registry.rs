//! The registry of experiment kinds: the one list from which spec parsing, `mcverify run`,
//! `mcverify report` (its order), the kinds list and the subcommand shortcuts derive.

use super::experiment::{Error, Executed, Kind, Verdict, WriteOptions, execute};
use super::{SpecError, bench, chi2, convergence, lecture, pointsets, render};
use std::any::Any;
use std::path::Path;

/// The kinds, in the order `mcverify report` runs them (specs of one kind by file name).
pub static REGISTRY: &[Entry] = &[
    Entry::of::<lecture::Lecture>(),
    Entry::of::<chi2::Chi2>(),
    Entry::of::<chi2::Chi2FalseAlarm>(),
    Entry::of::<chi2::Chi2Power>(),
    Entry::of::<pointsets::Pointsets>(),
    Entry::of::<convergence::Convergence>(),
    Entry::of::<render::Render>(),
    Entry::of::<bench::Bench>(),
];

/// Parses a spec's fields as one kind.
type ParseFn = fn(&str, toml::Table) -> Result<Box<dyn Loaded>, SpecError>;

/// One registered kind: its name and how to parse its spec.
pub struct Entry {
    /// The `kind` of its spec files.
    pub name: &'static str,
    /// [`Kind::VOLATILE`].
    pub volatile: bool,
    parse: ParseFn,
}

impl Entry {
    /// The entry of kind `K`.
    pub const fn of<K: Kind>() -> Entry {
        Entry {
            name: K::NAME,
            volatile: K::VOLATILE,
            parse: parse_kind::<K>,
        }
    }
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

fn parse_kind<K: Kind>(path: &str, table: toml::Table) -> Result<Box<dyn Loaded>, SpecError> {
    let spec =
        <K::Spec as serde::Deserialize>::deserialize(toml::Value::Table(table)).map_err(|e| {
            SpecError::Parse {
                path: path.into(),
                msg: e.to_string().trim().to_string(),
            }
        })?;
    Ok(Box::new(Typed::<K>(spec)))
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
        Experiment(Box::new(Typed::<K>(spec)))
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
}

struct Typed<K: Kind>(K::Spec);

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
}
