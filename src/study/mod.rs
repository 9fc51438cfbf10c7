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
pub mod catalog;
pub mod chi2;
pub mod convergence;
pub mod lecture;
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
    /// The benchmark (timings; writes `bench.json`, not `result.json`).
    Bench(Box<bench::Spec>),
    /// The convergence study.
    Convergence(convergence::Spec),
    /// The point-set study.
    Pointsets(Box<pointsets::PointsetsSpec>),
    /// Renderer convergence (RMSE vs spp per strategy x sampler).
    Render(render::Spec),
    /// The lecture's sampling figures with their numbers.
    Lecture(lecture::Spec),
}

impl Experiment {
    /// The spec's `kind`.
    pub fn kind(&self) -> &'static str {
        match self {
            Experiment::Chi2(_) => "chi2",
            Experiment::Chi2FalseAlarm(_) => "chi2_false_alarm",
            Experiment::Chi2Power(_) => "chi2_power",
            Experiment::Convergence(_) => "convergence",
            Experiment::Pointsets(_) => "pointsets",
            Experiment::Render(_) => "render",
            Experiment::Lecture(_) => "lecture",
            Experiment::Bench(_) => "bench",
        }
    }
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
            Experiment::Lecture(s) => s.validate().map_err(|e| e.to_string()),
            Experiment::Bench(s) => s.validate().map_err(|e| e.to_string()),
        }
    }
}

/// Known experiment kinds.
pub const KINDS: &[&str] = &[
    "bench",
    "chi2",
    "chi2_false_alarm",
    "chi2_power",
    "convergence",
    "lecture",
    "pointsets",
    "render",
];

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

fn parse_as<T: serde::de::DeserializeOwned>(
    path: &str,
    table: toml::Table,
) -> Result<T, SpecError> {
    T::deserialize(toml::Value::Table(table)).map_err(|e| SpecError::Parse {
        path: path.into(),
        msg: e.to_string().trim().to_string(),
    })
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
                msg: format!("missing field `kind` (one of {})", KINDS.join(", ")),
            });
        }
    };
    apply_scale(path, &mut table, scale)?;
    match kind.as_str() {
        "chi2" => Ok(Experiment::Chi2(parse_as(path, table)?)),
        "chi2_false_alarm" => Ok(Experiment::Chi2FalseAlarm(parse_as(path, table)?)),
        "chi2_power" => Ok(Experiment::Chi2Power(parse_as(path, table)?)),
        "bench" => {
            let spec: bench::Spec = parse_as(path, table)?;
            spec.validate()?;
            Ok(Experiment::Bench(Box::new(spec)))
        }
        "convergence" => Ok(Experiment::Convergence(parse_as(path, table)?)),
        "pointsets" => Ok(Experiment::Pointsets(Box::new(parse_as(path, table)?))),
        "render" => Ok(Experiment::Render(parse_as(path, table)?)),
        "lecture" => Ok(Experiment::Lecture(parse_as(path, table)?)),
        k => Err(SpecError::Parse {
            path: path.into(),
            msg: format!(
                "unknown experiment kind `{k}` (known: {})",
                KINDS.join(", ")
            ),
        }),
    }
}

/// Read and parse an experiment file at the quick scale.
pub fn load(path: &Path) -> Result<Experiment, SpecError> {
    load_scaled(path, Scale::Quick)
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
            matches!(parse("x.toml", "kind = \"chi2\"\nseed = 3\n").unwrap(), Experiment::Chi2(s) if s.seed == 3)
        );
    }

    #[test]
    fn scale_overrides_merge_over_the_top_level() {
        let text = "kind = \"chi2\"\nseed = 3\nsamples = 1000\n[scale.full]\nsamples = 5000\n[scale.quick]\nseed = 4\n";
        let Experiment::Chi2(q) = parse_scaled("x.toml", text, Scale::Quick).unwrap() else {
            panic!()
        };
        assert_eq!((q.seed, q.samples), (4, 1000));
        let Experiment::Chi2(f) = parse_scaled("x.toml", text, Scale::Full).unwrap() else {
            panic!()
        };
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
