//! The study's gates: every guaranteed stratification property holds, the high Halton pair's
//! artefact is measured and removed by digit permutation, and Sobol's t-values counted from its
//! points equal those from its generator matrices.

use super::result::{Gate, Lecture, StratRow};
use super::spec::LectureSpec;

/// The gates, in the order `result.json` lists them.
pub(super) fn gates(
    lec: &LectureSpec,
    strat: &[StratRow],
    lecture: &Lecture,
    net_disagreements: &[String],
) -> Vec<Gate> {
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
    let nets = Gate {
        name: "Sobol t-values: counting = generator matrices".into(),
        pass: net_disagreements.is_empty(),
        detail: if net_disagreements.is_empty() {
            "every counted t-value of Sobol's sets and projections equals its matrices' t-value"
                .into()
        } else {
            net_disagreements.join("; ")
        },
    };
    vec![stratification, artefact, nets]
}
