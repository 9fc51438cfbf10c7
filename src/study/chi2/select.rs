//! Which catalog cases a spec's `warps` patterns pick, and the error of a picked case that cannot
//! be run.

use super::catalog::{self, Case};
use crate::stats::domain::DomainError;
use crate::study::SpecError;

/// A registered case whose test could not be set up (a run failure, not a spec error: the
/// registered cases have valid domains at the settings the studies use).
#[derive(Debug, thiserror::Error)]
#[error("chi-square case `{case}` could not be set up: {source}")]
pub struct CaseError {
    /// The case's name.
    pub case: String,
    /// What the test reported.
    pub source: DomainError,
}

impl CaseError {
    /// The error of `case` failing with `source`.
    pub fn new(case: &Case, source: DomainError) -> CaseError {
        CaseError {
            case: case.name.clone(),
            source,
        }
    }
}

/// The cases of the registry matching `patterns`, planted ones only if `planted`.
pub fn select(patterns: &[String], planted: bool) -> Result<Vec<Case>, SpecError> {
    let cases: Vec<Case> = catalog::suite_where(|id| {
        (planted || !id.starts_with("planted_"))
            && patterns.iter().any(|p| catalog::may_match(p, id))
    })
    .into_iter()
    .filter(|c| (planted || !c.planted) && patterns.iter().any(|p| catalog::matches(p, c)))
    .collect();
    if cases.is_empty() {
        let ids: std::collections::BTreeSet<&str> = catalog::suite().iter().map(|c| c.id).collect();
        let known = ids.into_iter().collect::<Vec<_>>().join(", ");
        return Err(SpecError::field(
            "warps",
            format!("{patterns:?}"),
            "ids or globs matching at least one registered case",
        )
        .with_hint(format!("known ids: {known}")));
    }
    Ok(cases)
}
