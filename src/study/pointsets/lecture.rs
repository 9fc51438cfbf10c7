//! The lecture's point-set figures: the default RNG against plain Halton(2, 3), and a high Halton
//! pair (bases 29 and 31 by default) under each randomisation, with the numbers that make the
//! point (CD, L2-star, the largest low-frequency spectral peak).

use super::result::{Lecture, LecturePanel};
use super::run::{build, to_pairs};
use super::spec::PointsetsSpec;
use crate::sampler::radical_inverse::PRIMES;
use crate::sampler::{HaltonRandomize, PointSet, SamplerKind};
use crate::stats::discrepancy::{Method, discrepancy};
use crate::stats::spectrum::{self, Spectrum};
use crate::study::Error;

/// The lecture figures of a spec.
pub(super) fn lecture(spec: &PointsetsSpec) -> Result<Lecture, Error> {
    let lec = &spec.lecture;
    let [a, b] = lec.halton_pair;
    let indep = build(&SamplerKind::Independent, lec.n, 2, spec.seed, 0)?;
    let h23k = SamplerKind::Halton {
        randomize: HaltonRandomize::None,
    };
    let h23 = build(&h23k, lec.n, 2, spec.seed, 0)?;
    let rng_vs_halton23 = vec![
        panel(format!("independent (default RNG), n={}", lec.n), &indep),
        panel(format!("Halton(2,3) plain, n={}", lec.n), &h23),
    ];
    let bases = [PRIMES[a], PRIMES[b]];
    let mut halton_high_pair = Vec::new();
    for r in HaltonRandomize::ALL {
        let k = SamplerKind::Halton { randomize: r };
        let ps = build(&k, lec.n, b as u64 + 1, spec.seed, 0)?;
        halton_high_pair.push(panel(
            format!("Halton({},{}) {}", bases[0], bases[1], r.name()),
            &ps.project2(a, b),
        ));
    }
    // Plain over permuted (ALL's order: none, offset, permute, owen).
    let artefact_ratio = halton_high_pair[0].cd / halton_high_pair[2].cd;
    Ok(Lecture {
        rng_vs_halton23,
        halton_high_pair,
        bases,
        artefact_ratio,
    })
}

fn panel(label: String, ps: &PointSet) -> LecturePanel {
    let s = spectrum::periodogram(ps, 16);
    LecturePanel {
        label,
        cd: discrepancy(ps, Method::Centered),
        l2_star: discrepancy(ps, Method::L2Star),
        peak_power: peak_within(&s, 16.0),
        points: to_pairs(ps, ps.n),
    }
}

/// The largest periodogram value at `0 < |k| <= r`.
fn peak_within(s: &Spectrum, r: f64) -> f64 {
    let k = s.k_max as i32;
    let mut best = 0.0f64;
    for ky in -k..=k {
        for kx in -k..=k {
            let d = ((kx * kx + ky * ky) as f64).sqrt();
            if d > 0.0 && d <= r {
                best = best.max(s.at(kx, ky));
            }
        }
    }
    best
}
