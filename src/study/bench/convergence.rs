//! The convergence part: wall time of the convergence gate study and, optionally, of the
//! default study with fewer replicates.

use super::BenchError;
use super::harness::{Repeat, measure};
use super::result::StudyTime;
use super::spec::Spec;
use crate::study::convergence;

pub(super) fn convergence_part(
    spec: &Spec,
    progress: &mut dyn FnMut(&str),
) -> Result<Vec<StudyTime>, BenchError> {
    let c = &spec.convergence;
    let mut studies = Vec::new();
    if c.gate {
        studies.push(("gate", convergence::Spec::gate()));
    }
    if let Some(r) = c.default_replicates {
        studies.push((
            "default",
            convergence::Spec {
                replicates: r,
                ..convergence::Spec::default()
            },
        ));
    }
    let mut out = Vec::new();
    for (name, s) in studies {
        let (time, r) = measure(Repeat::times(c.repeats), |_| convergence::run(&s))
            .map_err(BenchError::Convergence)?;
        progress(&format!(
            "convergence {name} study ({} replicates, {} series): {:.2} s{}",
            s.replicates,
            r.series.len(),
            time.best,
            if r.passed { "" } else { " (its checks failed)" }
        ));
        out.push(StudyTime {
            study: name.into(),
            replicates: s.replicates,
            series: r.series.len(),
            records: r.records.len(),
            time,
            passed: r.passed,
            failures: r.failures.clone(),
        });
    }
    Ok(out)
}
