//! Studies: each turns an experiment spec into a result struct (pure: no printing, no exit).
//!
//! An experiment file is TOML with a `kind` field naming the study and the study's own fields:
//! ```toml
//! kind = "chi2"
//! samples = 1000000
//! seed = 7
//! ```
//! Unknown fields are errors that name the field.
//!
//! A spec may carry overrides per [`Scale`] in `[scale.quick]` and `[scale.full]` tables: the
//! chosen scale's table is merged over the top-level fields (tables merge key by key), so one file
//! gives both the CI-sized run and the publication-sized one:
//! ```toml
//! kind = "convergence"
//! replicates = 128
//! [scale.full]
//! replicates = 1024
//! ```

pub mod bench;
pub mod bsdf;
pub mod chi2;
pub mod convergence;
pub mod image;
pub mod lecture;
pub mod pointsets;
pub mod render;

pub mod experiment;
pub mod registry;
pub mod shard;

// The catalog moved under `chi2`; lecture and bench use it at its old path.
pub use chi2::catalog;
pub use experiment::{Env, Error, Executed, Kind, Verdict, WriteOptions, execute};
pub use registry::{Experiment, kind_names};

use std::path::Path;

/// A malformed spec.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpecError {
    /// The file could not be read.
    #[error("cannot read {path}: {msg}")]
    Read {
        /// Path.
        path: String,
        /// Cause.
        msg: String,
    },
    /// The file is not valid TOML or does not match the study's fields.
    #[error("{path}: {msg}")]
    Parse {
        /// Path.
        path: String,
        /// Cause (names the field).
        msg: String,
    },
    /// A spec whose fields are each well-formed but do not fit together (the message names them).
    #[error("{0}")]
    Invalid(String),
    /// A field has an invalid value.
    #[error("field `{field}` = {value} is invalid: must be {expected}{hint}")]
    Field {
        /// Field name.
        field: &'static str,
        /// The value given.
        value: String,
        /// What is allowed.
        expected: &'static str,
        /// Extra help (starts with "; " when present).
        hint: String,
    },
}

impl SpecError {
    /// Shorthand for [`SpecError::Field`].
    pub fn field(
        field: &'static str,
        value: impl std::fmt::Display,
        expected: &'static str,
    ) -> SpecError {
        SpecError::Field {
            field,
            value: value.to_string(),
            expected,
            hint: String::new(),
        }
    }

    /// Add a hint to a [`SpecError::Field`].
    pub fn with_hint(self, hint: impl std::fmt::Display) -> SpecError {
        match self {
            SpecError::Field {
                field,
                value,
                expected,
                ..
            } => SpecError::Field {
                field,
                value,
                expected,
                hint: format!("; {hint}"),
            },
            e => e,
        }
    }
}

/// How big a run is: `quick` for CI and the committed report, `full` for publication-quality
/// numbers. Selects the `[scale.quick]` or `[scale.full]` overrides of a spec.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Scale {
    /// CI-sized (the default).
    #[default]
    Quick,
    /// Publication-sized.
    Full,
}

impl Scale {
    /// The name used in spec files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Scale::Quick => "quick",
            Scale::Full => "full",
        }
    }
}

impl std::str::FromStr for Scale {
    type Err = String;
    fn from_str(s: &str) -> Result<Scale, String> {
        match s {
            "quick" => Ok(Scale::Quick),
            "full" => Ok(Scale::Full),
            _ => Err(format!("unknown scale `{s}` (quick or full)")),
        }
    }
}

/// Merge `over` into `base`: tables merge key by key, anything else replaces.
fn merge_into(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge_into(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// Take the `scale` table out of `table` and apply the overrides of `scale`.
pub(crate) fn apply_scale(
    path: &str,
    table: &mut toml::Table,
    scale: Scale,
) -> Result<(), SpecError> {
    let Some(v) = table.remove("scale") else {
        return Ok(());
    };
    let err = |msg: String| SpecError::Parse {
        path: path.into(),
        msg,
    };
    let toml::Value::Table(scales) = v else {
        return Err(err(format!(
            "field `scale` must be a table of `[scale.quick]` / `[scale.full]` overrides, found {v}"
        )));
    };
    let mut chosen = None;
    for (name, over) in scales {
        let s: Scale = name
            .parse()
            .map_err(|e: String| err(format!("in `[scale.{name}]`: {e}")))?;
        let toml::Value::Table(over) = over else {
            return Err(err(format!("`scale.{name}` must be a table of overrides")));
        };
        if over.contains_key("kind") || over.contains_key("scale") {
            return Err(err(format!(
                "`[scale.{name}]` may not override `kind` or `scale`"
            )));
        }
        if s == scale {
            chosen = Some(over);
        }
    }
    if let Some(over) = chosen {
        merge_into(table, over);
    }
    Ok(())
}

/// Parse an experiment from TOML text at the quick scale (`path` is only used in messages).
pub fn parse(path: &str, text: &str) -> Result<Experiment, SpecError> {
    parse_scaled(path, text, Scale::Quick)
}

/// Parse an experiment from TOML text, applying the overrides of `scale`.
pub fn parse_scaled(path: &str, text: &str, scale: Scale) -> Result<Experiment, SpecError> {
    let mut table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| SpecError::Parse {
            path: path.into(),
            msg: e.to_string().trim().to_string(),
        })?;
    let kind = match table.remove("kind") {
        Some(toml::Value::String(k)) => k,
        Some(v) => {
            return Err(SpecError::Parse {
                path: path.into(),
                msg: format!("field `kind` must be a string, found {v}"),
            });
        }
        None => {
            return Err(SpecError::Parse {
                path: path.into(),
                msg: format!("missing field `kind` (one of {})", kind_names().join(", ")),
            });
        }
    };
    apply_scale(path, &mut table, scale)?;
    registry::parse(path, &kind, table)
}

/// Read a spec file of kind `K` (a subcommand's own spec, where `kind` may be left out), applying
/// the overrides of `scale`.
pub fn load_kind<K: Kind>(path: &Path, scale: Scale) -> Result<K::Spec, SpecError> {
    let p = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| SpecError::Read {
        path: p.clone(),
        msg: e.to_string(),
    })?;
    let err = |msg: String| SpecError::Parse {
        path: p.clone(),
        msg,
    };
    let mut table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| err(e.to_string().trim().to_string()))?;
    match table.remove("kind") {
        None => {}
        Some(toml::Value::String(k)) if k == K::NAME => {}
        Some(v) => {
            return Err(err(format!(
                "field `kind` must be \"{}\", found {v}",
                K::NAME
            )));
        }
    }
    apply_scale(&p, &mut table, scale)?;
    <K::Spec as serde::Deserialize>::deserialize(toml::Value::Table(table))
        .map_err(|e| err(e.to_string().trim().to_string()))
}

/// Read and parse an experiment file, applying the overrides of `scale`.
pub fn load_scaled(path: &Path, scale: Scale) -> Result<Experiment, SpecError> {
    let p = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| SpecError::Read {
        path: p.clone(),
        msg: e.to_string(),
    })?;
    parse_scaled(&p, &text, scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_fields_are_named() {
        let e = parse("x.toml", "kind = \"chi2\"\nsampels = 5\n").unwrap_err();
        assert!(e.to_string().contains("sampels"), "{e}");
        let e = parse("x.toml", "samples = 5\n").unwrap_err();
        assert!(e.to_string().contains("kind"), "{e}");
        let e = parse("x.toml", "kind = \"nope\"\n").unwrap_err();
        assert!(e.to_string().contains("nope"), "{e}");
        assert!(
            parse("x.toml", "kind = \"chi2\"\nseed = 3\n")
                .unwrap()
                .spec::<chi2::Chi2>()
                .is_some_and(|s| s.seed == 3)
        );
    }

    #[test]
    fn scale_overrides_merge_over_the_top_level() {
        let text = "kind = \"chi2\"\nseed = 3\nsamples = 1000\n[scale.full]\nsamples = 5000\n[scale.quick]\nseed = 4\n";
        let q = parse_scaled("x.toml", text, Scale::Quick).unwrap();
        let q = q.spec::<chi2::Chi2>().unwrap();
        assert_eq!((q.seed, q.samples), (4, 1000));
        let f = parse_scaled("x.toml", text, Scale::Full).unwrap();
        let f = f.spec::<chi2::Chi2>().unwrap();
        assert_eq!((f.seed, f.samples), (3, 5000));
        // Unknown scales and unknown fields inside an override are named.
        let e = parse("x.toml", "kind = \"chi2\"\n[scale.huge]\nseed = 1\n").unwrap_err();
        assert!(e.to_string().contains("huge"), "{e}");
        let e = parse("x.toml", "kind = \"chi2\"\n[scale.quick]\nsede = 1\n").unwrap_err();
        assert!(e.to_string().contains("sede"), "{e}");
        let e = parse("x.toml", "kind = \"chi2\"\nscale = \"quick\"\n").unwrap_err();
        assert!(e.to_string().contains("scale"), "{e}");
    }
}
