//! The study's gates: every guaranteed stratification property holds, and the high Halton pair's
//! artefact is measured and removed by digit permutation.

use super::result::{Gate, Lecture, StratRow};
use super::spec::LectureSpec;

/// The gates, in the order `result.json` lists them.
pub(super) fn gates(lec: &LectureSpec, strat: &[StratRow], lecture: &Lecture) -> Vec<Gate> {
    let broken: Vec<String> = strat
        .iter()
        .filter(|r| r.guaranteed && !r.result.pass)
        .map(|r| {
            format!(
                "{} rep {}: {} ({})",
                r.sampler, r.replicate, r.property, r.result.check
            )
        })
        .collect();
    let stratification = Gate {
        name: "guaranteed stratification holds".into(),
        pass: broken.is_empty(),
        detail: if broken.is_empty() {
            format!(
                "{} guaranteed checks pass",
                strat.iter().filter(|r| r.guaranteed).count()
            )
        } else {
            broken.join("; ")
        },
    };
    let bases = lecture.bases;
    let artefact = Gate {
        name: format!(
            "Halton({},{}) artefact is measured and removed by digit permutation",
            bases[0], bases[1]
        ),
        pass: lecture.artefact_ratio > lec.artefact_factor,
        detail: format!(
            "CD plain / CD permuted = {:.3} (gate > {}); plain {:.3e}, permuted {:.3e}",
            lecture.artefact_ratio,
            lec.artefact_factor,
            lecture.halton_high_pair[0].cd,
            lecture.halton_high_pair[2].cd
        ),
    };
    vec![stratification, artefact]
}
