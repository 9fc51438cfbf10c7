//! Studies: each turns an experiment spec into a result struct (pure: no printing, no exit).
//!
//! An experiment file is TOML with a `kind` field naming the study and the study's own fields:
//! ```toml
//! kind = "chi2"
//! samples = 1000000
//! seed = 7
//! ```
//! Unknown fields are errors that name the field.

pub mod catalog;
pub mod chi2;
pub mod convergence;
pub mod pointsets;
pub mod render;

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

/// An experiment read from a spec file.
#[derive(Debug, Clone, PartialEq)]
pub enum Experiment {
    /// The chi-square gate suite.
    Chi2(chi2::Spec),
    /// The chi-square false-alarm study.
    Chi2FalseAlarm(chi2::FalseAlarmSpec),
    /// The chi-square power study.
    Chi2Power(chi2::PowerSpec),
    /// The convergence study.
    Convergence(convergence::Spec),
    /// The point-set study.
    Pointsets(Box<pointsets::PointsetsSpec>),
    /// Renderer convergence (RMSE vs spp per strategy x sampler).
    Render(render::Spec),
}

impl Experiment {
    /// Check the values the spec's types cannot (ranges, and the upper limits that keep a run
    /// from allocating or computing without bound); the message names the field and the limit.
    /// Every study's `run` checks this too before it allocates; files (scenes) are not opened.
    pub fn validate(&self) -> Result<(), String> {
        match self {
            Experiment::Chi2(s) => s.validate().map_err(|e| e.to_string()),
            Experiment::Chi2FalseAlarm(s) => s.validate().map_err(|e| e.to_string()),
            Experiment::Chi2Power(s) => s.validate().map_err(|e| e.to_string()),
            Experiment::Convergence(s) => s.validate().map_err(|e| e.to_string()),
            Experiment::Pointsets(s) => s.validate().map_err(|e| e.to_string()),
            Experiment::Render(s) => s.validate(),
        }
    }
}

/// Known experiment kinds.
pub const KINDS: &[&str] = &[
    "chi2",
    "chi2_false_alarm",
    "chi2_power",
    "convergence",
    "pointsets",
    "render",
];

fn parse_as<T: serde::de::DeserializeOwned>(
    path: &str,
    table: toml::Table,
) -> Result<T, SpecError> {
    T::deserialize(toml::Value::Table(table)).map_err(|e| SpecError::Parse {
        path: path.into(),
        msg: e.to_string().trim().to_string(),
    })
}

/// Parse an experiment from TOML text (`path` is only used in messages).
pub fn parse(path: &str, text: &str) -> Result<Experiment, SpecError> {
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
                msg: format!("missing field `kind` (one of {})", KINDS.join(", ")),
            });
        }
    };
    match kind.as_str() {
        "chi2" => Ok(Experiment::Chi2(parse_as(path, table)?)),
        "chi2_false_alarm" => Ok(Experiment::Chi2FalseAlarm(parse_as(path, table)?)),
        "chi2_power" => Ok(Experiment::Chi2Power(parse_as(path, table)?)),
        "convergence" => Ok(Experiment::Convergence(parse_as(path, table)?)),
        "pointsets" => Ok(Experiment::Pointsets(Box::new(parse_as(path, table)?))),
        "render" => Ok(Experiment::Render(parse_as(path, table)?)),
        k => Err(SpecError::Parse {
            path: path.into(),
            msg: format!(
                "unknown experiment kind `{k}` (known: {})",
                KINDS.join(", ")
            ),
        }),
    }
}

/// Read and parse an experiment file.
pub fn load(path: &Path) -> Result<Experiment, SpecError> {
    let p = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| SpecError::Read {
        path: p.clone(),
        msg: e.to_string(),
    })?;
    parse(&p, &text)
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
            matches!(parse("x.toml", "kind = \"chi2\"\nseed = 3\n").unwrap(), Experiment::Chi2(s) if s.seed == 3)
        );
    }
}
