//! The lecture's sampling figures, computed live, each with the number that explains it
//! (*Monte Carlo Integration II*: disk warps, the polar map's Jacobian, rejection sampling,
//! uniform vs cosine-weighted hemisphere directions).
//!
//! - Disk samples by the naive polar map `r = u1`, the sqrt polar map `r = sqrt(u1)` and the
//!   concentric map (Shirley and Chiu 1997): the fraction of samples inside `r < 1/2` is `1/2`
//!   for the naive map (its density `1/(2 pi r)` clumps at the centre) and `1/4` for the uniform
//!   maps.
//! - A histogram of naive polar samples against the density computed through the Jacobian of
//!   `(u1, u2) -> (u1 cos 2 pi u2, u1 sin 2 pi u2)`, `|J| = 2 pi r`, so `p(x) = 1/(2 pi r)`: the
//!   chi-square test accepts that density and rejects the uniform `1/pi` claim.
//! - Rejection sampling from the square: the acceptance rate against `pi/4` with its exact
//!   binomial interval.
//! - Uniform vs cosine-weighted hemisphere directions: `E[cos theta]` is `1/2` and `2/3`
//!   (PBRT 4th ed. §A.5.3), the fraction within 60 degrees of the normal (`cos theta > 1/2`) is
//!   `1/2` and `3/4`.
//!
//! Every random stream is keyed by (seed, figure name), and each figure draws sequentially from
//! one stream: the result does not depend on the thread count.

use crate::rng;
use crate::stats::chi2::{Config, Outcome};
use crate::study::SpecError;
use crate::study::catalog;
use crate::warp;
use glam::{DVec2, DVec3};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// Spec of the lecture-figures experiment (`kind = "lecture"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// Master seed.
    #[serde(default)]
    pub seed: u64,
    /// Points per scatter panel.
    #[serde(default = "default_scatter")]
    pub scatter_points: usize,
    /// Samples behind every measured fraction and mean.
    #[serde(default = "default_samples")]
    pub samples: u64,
    /// Samples in the polar-map histogram (the lecture uses 100k).
    #[serde(default = "default_histogram_samples")]
    pub histogram_samples: u64,
    /// Histogram cells per axis over [-1, 1]^2.
    #[serde(default = "default_histogram_res")]
    pub histogram_res: u32,
    /// Significance level of the figure's chi-square tests.
    #[serde(default = "default_alpha")]
    pub alpha: f64,
}

fn default_scatter() -> usize {
    2000
}
fn default_samples() -> u64 {
    1_000_000
}
fn default_histogram_samples() -> u64 {
    100_000
}
fn default_histogram_res() -> u32 {
    50
}
fn default_alpha() -> f64 {
    0.01
}

impl Default for Spec {
    fn default() -> Self {
        Spec {
            seed: 0,
            scatter_points: default_scatter(),
            samples: default_samples(),
            histogram_samples: default_histogram_samples(),
            histogram_res: default_histogram_res(),
            alpha: default_alpha(),
        }
    }
}

/// Largest sample count a lecture spec may ask for (the figures are illustrations).
pub const MAX_SAMPLES: u64 = 1_000_000_000;

impl Spec {
    /// Check every field.
    pub fn validate(&self) -> Result<(), SpecError> {
        if self.scatter_points == 0 || self.scatter_points > 1_000_000 {
            return Err(SpecError::field(
                "scatter_points",
                self.scatter_points,
                "in 1..=1000000",
            ));
        }
        for (name, v) in [
            ("samples", self.samples),
            ("histogram_samples", self.histogram_samples),
        ] {
            if !(1000..=MAX_SAMPLES).contains(&v) {
                return Err(SpecError::field(name, v, "in 1000..=1000000000"));
            }
        }
        if !(2..=1024).contains(&self.histogram_res) {
            return Err(SpecError::field(
                "histogram_res",
                self.histogram_res,
                "in 2..=1024",
            ));
        }
        if !(self.alpha > 0.0 && self.alpha < 1.0) {
            return Err(SpecError::field("alpha", self.alpha, "in (0, 1)"));
        }
        Ok(())
    }
}

/// A measured probability with its exact 99 % interval, next to the value theory gives.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fraction {
    /// What is counted.
    pub what: String,
    /// Measured fraction.
    pub measured: f64,
    /// Clopper-Pearson 99 % interval.
    pub interval_99: [f64; 2],
    /// The theoretical value.
    pub expected: f64,
    /// Whether `expected` lies in the interval.
    pub consistent: bool,
}

fn fraction(what: &str, k: u64, n: u64, expected: f64) -> Fraction {
    // Clopper-Pearson wants u32 counts. Unreachable below MAX_SAMPLES = 1e9 (4e9 / pi < 2^32);
    // above it, thinning both counts by s keeps the rate and widens the interval by ~sqrt(s).
    let (k32, n32) = if n <= u32::MAX as u64 {
        (k as u32, n as u32)
    } else {
        let s = n.div_ceil(u32::MAX as u64);
        ((k / s) as u32, (n / s) as u32)
    };
    let iv = crate::study::chi2::clopper_pearson(k32, n32, 0.01);
    Fraction {
        what: what.into(),
        measured: k as f64 / n as f64,
        interval_99: iv,
        expected,
        consistent: iv[0] <= expected && expected <= iv[1],
    }
}

/// One disk warp of the first figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DiskPanel {
    /// Warp id.
    pub warp: String,
    /// Fraction of samples with `r < 1/2` (uniform: 1/4; naive polar: 1/2).
    pub inner_fraction: Fraction,
    /// Scatter points (not written to JSON).
    #[serde(skip)]
    pub points: Vec<DVec2>,
}

/// The polar-map histogram figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PolarHistogram {
    /// Samples.
    pub samples: u64,
    /// Cells per axis over [-1, 1]^2.
    pub res: u32,
    /// Chi-square p-value of the samples against the Jacobian density `1/(2 pi r)`.
    pub p_value_jacobian: Option<f64>,
    /// Whether that test accepted (it should).
    pub accepted_jacobian: bool,
    /// Chi-square p-value of the same map against the uniform claim `1/pi`.
    pub p_value_uniform_claim: Option<f64>,
    /// Whether that test rejected (it should).
    pub rejected_uniform_claim: bool,
    /// Observed density per cell (count / (N area)), row-major, row 0 at `y = -1`.
    #[serde(skip)]
    pub observed_density: Vec<f64>,
    /// Jacobian density averaged over each cell (expected count / (N area)).
    #[serde(skip)]
    pub expected_density: Vec<f64>,
}

/// Rejection sampling from the square.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rejection {
    /// Accepted samples.
    pub accepted: u64,
    /// Candidate points drawn (two uniforms each).
    pub candidates: u64,
    /// Acceptance rate against pi/4. The interval is Clopper-Pearson for `accepted` successes
    /// in `candidates` trials; the trial count is itself random (sampling stops at a fixed
    /// number of successes), so the interval is approximate, and very close at these counts.
    pub acceptance: Fraction,
    /// Uniforms consumed per accepted sample (theory 8/pi = 2.546).
    pub uniforms_per_sample: f64,
}

/// One hemisphere warp of the last figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HemispherePanel {
    /// Warp id.
    pub warp: String,
    /// Mean of `cos theta` (uniform 1/2, cosine 2/3) and its standard error.
    pub mean_cos: [f64; 2],
    /// Theoretical mean of `cos theta`.
    pub mean_cos_expected: f64,
    /// Fraction with `cos theta > 1/2` (uniform 1/2, cosine 3/4).
    pub steep_fraction: Fraction,
    /// Directions (not written to JSON).
    #[serde(skip)]
    pub points: Vec<DVec3>,
}

/// Everything the lecture figures show.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LectureResult {
    /// Naive polar, sqrt polar, concentric.
    pub disks: Vec<DiskPanel>,
    /// Naive polar samples against the Jacobian density.
    pub polar_histogram: PolarHistogram,
    /// Rejection from the square.
    pub rejection: Rejection,
    /// Uniform and cosine-weighted hemisphere.
    pub hemispheres: Vec<HemispherePanel>,
    /// Whether every number agrees with theory (and the two chi-square tests went the right way).
    pub passed: bool,
    /// What did not agree.
    pub failures: Vec<String>,
}

fn uniform2(r: &mut impl Rng) -> DVec2 {
    DVec2::new(
        rng::u64_to_unit(r.next_u64()),
        rng::u64_to_unit(r.next_u64()),
    )
}

fn polar_histogram(spec: &Spec) -> Result<PolarHistogram, SpecError> {
    let cfg = Config {
        samples: spec.histogram_samples,
        seed: spec.seed,
        resolution: Some([spec.histogram_res; 2]),
        alpha: spec.alpha,
        ..Config::default()
    };
    let run = |id: &str| -> Result<Outcome, SpecError> {
        let case = catalog::suite()
            .into_iter()
            .find(|c| c.id == id)
            .ok_or_else(|| SpecError::field("warp", id.to_string(), "a registered warp id"))?;
        case.run(&cfg).map_err(|e| SpecError::Parse {
            path: "lecture".into(),
            msg: e.to_string(),
        })
    };
    let right = run("naive_disk_polar")?;
    let wrong = run("planted_naive_disk_claimed_uniform")?;
    let (mut obs, mut exp) = (Vec::new(), Vec::new());
    if let Some(h) = &right.histogram {
        // The naive polar warp's bounding box is [-1, 1]^2: cell area 4 / (nx ny).
        let area = 4.0 / (h.nx as f64 * h.ny as f64);
        let scale = 1.0 / (spec.histogram_samples as f64 * area);
        obs = h.observed.iter().map(|&c| c as f64 * scale).collect();
        exp = h.expected.iter().map(|&c| c * scale).collect();
    }
    Ok(PolarHistogram {
        samples: spec.histogram_samples,
        res: spec.histogram_res,
        p_value_jacobian: right.p_value,
        accepted_jacobian: right.accepted,
        p_value_uniform_claim: wrong.p_value,
        rejected_uniform_claim: !wrong.accepted,
        observed_density: obs,
        expected_density: exp,
    })
}

/// Run the lecture figures.
pub fn run(spec: &Spec) -> Result<LectureResult, SpecError> {
    spec.validate()?;
    let n = spec.samples;
    type DiskMap = fn(DVec2) -> DVec2;
    let maps: [(&str, DiskMap, f64); 3] = [
        ("naive_disk_polar", warp::square_to_naive_disk_polar, 0.5),
        (
            "uniform_disk_polar",
            warp::square_to_uniform_disk_polar,
            0.25,
        ),
        (
            "uniform_disk_concentric",
            warp::square_to_uniform_disk_concentric,
            0.25,
        ),
    ];
    let mut failures = Vec::new();
    let disks: Vec<DiskPanel> = maps
        .iter()
        .map(|&(id, map, expected)| {
            let mut r = rng::stream(spec.seed, &format!("lecture/disk/{id}"), 0);
            let mut points = Vec::with_capacity(spec.scatter_points);
            let mut inner = 0u64;
            for i in 0..n {
                let p = map(uniform2(&mut r));
                inner += u64::from(p.length_squared() < 0.25);
                if (i as usize) < spec.scatter_points {
                    points.push(p);
                }
            }
            DiskPanel {
                warp: id.into(),
                inner_fraction: fraction("samples with r < 1/2", inner, n, expected),
                points,
            }
        })
        .collect();
    for d in &disks {
        if !d.inner_fraction.consistent {
            failures.push(format!("{}: r < 1/2 fraction", d.warp));
        }
    }

    let polar_histogram = polar_histogram(spec)?;
    if !polar_histogram.accepted_jacobian {
        failures.push("naive polar rejected against its Jacobian density".into());
    }
    if !polar_histogram.rejected_uniform_claim {
        failures.push("naive polar accepted as uniform".into());
    }

    let rejection = {
        let mut r = rng::stream(spec.seed, "lecture/rejection", 0);
        let mut uniforms = 0u64;
        let mut next = || {
            uniforms += 1;
            rng::u64_to_unit(r.next_u64())
        };
        for _ in 0..n {
            std::hint::black_box(warp::sample_uniform_disk_rejection(&mut next));
        }
        let candidates = uniforms / 2;
        Rejection {
            accepted: n,
            candidates,
            acceptance: fraction(
                "accepted candidates",
                n,
                candidates,
                std::f64::consts::FRAC_PI_4,
            ),
            uniforms_per_sample: uniforms as f64 / n as f64,
        }
    };
    if !rejection.acceptance.consistent {
        failures.push("rejection acceptance rate vs pi/4".into());
    }

    type HemiMap = fn(DVec2) -> DVec3;
    let hemis: [(&str, HemiMap, f64, f64); 2] = [
        (
            "uniform_hemisphere",
            warp::square_to_uniform_hemisphere,
            0.5,
            0.5,
        ),
        (
            "cosine_hemisphere",
            warp::square_to_cosine_hemisphere,
            2.0 / 3.0,
            0.75,
        ),
    ];
    let hemispheres: Vec<HemispherePanel> = hemis
        .iter()
        .map(|&(id, map, mean_expected, steep_expected)| {
            let mut r = rng::stream(spec.seed, &format!("lecture/hemisphere/{id}"), 0);
            let mut points = Vec::with_capacity(spec.scatter_points);
            let (mut s, mut s2, mut steep) = (0.0, 0.0, 0u64);
            for i in 0..n {
                let w = map(uniform2(&mut r));
                s += w.z;
                s2 += w.z * w.z;
                steep += u64::from(w.z > 0.5);
                if (i as usize) < spec.scatter_points {
                    points.push(w);
                }
            }
            let mean = s / n as f64;
            let var = (s2 / n as f64 - mean * mean).max(0.0);
            HemispherePanel {
                warp: id.into(),
                mean_cos: [mean, (var / n as f64).sqrt()],
                mean_cos_expected: mean_expected,
                steep_fraction: fraction(
                    "directions with cos theta > 1/2",
                    steep,
                    n,
                    steep_expected,
                ),
                points,
            }
        })
        .collect();
    for h in &hemispheres {
        // 3.29 standard errors: the two-sided 0.1 % level.
        if (h.mean_cos[0] - h.mean_cos_expected).abs() > 3.29 * h.mean_cos[1] {
            failures.push(format!("{}: mean cos theta", h.warp));
        }
        if !h.steep_fraction.consistent {
            failures.push(format!("{}: cos theta > 1/2 fraction", h.warp));
        }
    }
    Ok(LectureResult {
        disks,
        polar_histogram,
        rejection,
        hemispheres,
        passed: failures.is_empty(),
        failures,
    })
}

/// The lecture's sampling figures with their numbers (`kind = "lecture"`).
pub struct Lecture;

impl super::Kind for Lecture {
    const NAME: &'static str = "lecture";
    type Spec = Spec;
    type Result = LectureResult;
    fn seed(spec: &Spec) -> u64 {
        spec.seed
    }
    fn validate(spec: &Spec) -> Result<(), SpecError> {
        spec.validate()
    }
    fn run(spec: &Spec, _: &mut super::Env) -> Result<LectureResult, super::Error> {
        Ok(run(spec)?)
    }
    fn write(
        dir: &std::path::Path,
        spec: &Spec,
        r: &LectureResult,
        _: super::WriteOptions,
    ) -> Result<(), super::Error> {
        Ok(crate::report::lecture::write(dir, spec, r)?)
    }
    fn verdict(_: &Spec, r: &LectureResult) -> super::Verdict {
        super::Verdict {
            passed: r.passed,
            summary: format!(
                "lecture figures: naive polar {:.3} inside r < 1/2 (uniform 0.25), rejection acceptance {:.4} (pi/4 = 0.7854), mean cos uniform {:.3} / cosine {:.3}: {}",
                r.disks[0].inner_fraction.measured,
                r.rejection.acceptance.measured,
                r.hemispheres[0].mean_cos[0],
                r.hemispheres[1].mean_cos[0],
                super::experiment::verdict_text(r.passed, &r.failures, "; ")
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_run_agrees_with_theory() {
        // Seven interval checks at 99 % and two chi-square tests at 1 %: a false alarm on some
        // seed has probability about 8 %; seed 0 is fixed, so this is a regression test of the
        // numbers, and the planted claim must be rejected (its power at 10^5 samples is ~1).
        let r = run(&Spec {
            samples: 100_000,
            ..Spec::default()
        })
        .unwrap();
        assert!(r.passed, "{:?}", r.failures);
        assert!((r.disks[0].inner_fraction.measured - 0.5).abs() < 0.01);
        assert!((r.rejection.uniforms_per_sample - 8.0 / std::f64::consts::PI).abs() < 0.02);
        assert_eq!(
            r.polar_histogram.observed_density.len(),
            (r.polar_histogram.res * r.polar_histogram.res) as usize
        );
    }

    #[test]
    fn bad_fields_are_named() {
        let e = run(&Spec {
            samples: 10,
            ..Spec::default()
        })
        .unwrap_err();
        assert!(e.to_string().contains("samples"), "{e}");
        let e = run(&Spec {
            histogram_res: 0,
            ..Spec::default()
        })
        .unwrap_err();
        assert!(e.to_string().contains("histogram_res"), "{e}");
    }
}
