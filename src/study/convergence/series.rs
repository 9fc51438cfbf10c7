//! The fitted series of a convergence study: per (sampler, integrand), the log-log RMSE slope with
//! its bootstrap interval, checked against the theory band, the bias check over the ladder, and
//! per sampler the check that its replicates are different randomisations.

use super::measure::Errors;
use super::records::mean_var;
use super::result::Series;
use super::sampler::StudySampler;
use super::theory::expected_for;
use crate::estimate::integrand::Integrand;
use crate::estimate::integrands::Smoothness;
use crate::estimate::integrands::Square;
use crate::stats::chi2::chi2_sf;
use crate::stats::fit::{bootstrap_slope, fit_power_law, rms};
use rayon::prelude::*;
use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

/// Every series, sampler-major, and the failures they found (in the same order).
pub fn series(
    spec: &super::Spec,
    errors: &Errors,
    samplers: &[StudySampler],
    integrands: &[Integrand],
    bias_alpha: f64,
) -> (Vec<Series>, Vec<String>) {
    let m = spec.replicates as f64;
    // Series in parallel (each bootstrap is independent and keyed by its position), collected in
    // sampler-major order, so the result does not depend on the thread count.
    let differ: Vec<bool> = samplers
        .par_iter()
        .enumerate()
        .map(|(si, s)| replicates_differ(spec, errors, si, s))
        .collect();
    let pairs: Vec<(usize, usize)> = (0..samplers.len())
        .flat_map(|si| (0..integrands.len()).map(move |k| (si, k)))
        .collect();
    let fits: Vec<Fit> = pairs
        .par_iter()
        .map(|&(si, k)| Fit::new(spec, errors, si, &samplers[si], k))
        .collect();
    let mut series = Vec::new();
    let mut failures = Vec::new();
    for (&(si, k), fit) in pairs.iter().zip(fits) {
        let (s, f) = (&samplers[si], &integrands[k]);
        let exp = expected_for(&s.kind, f);
        // Zero-variance estimators (cosine sampling of cos/pi) have no slope to hold.
        let zero_variance = fit.points.iter().all(|p| p.1 < 1e-13);
        let slope_ok = zero_variance
            || match (exp, fit.slope) {
                (Some((_, band)), Some(sl)) => slope_in_band(sl, fit.interval, band),
                (Some(_), None) => false,
                (None, _) => true,
            };
        let (chi, bias_p) = bias(errors.series(si, k), &errors.ladder, f, m);
        // The lecture's wrongly weighted estimator must be *found* biased.
        let bias_ok = (bias_p >= bias_alpha) != f.biased_by_design();
        let one = Series {
            sampler: s.id.clone(),
            integrand: f.id(),
            slope: fit.slope,
            slope_interval: fit.interval,
            expected: exp.map(|e| e.0),
            band: exp.map(|e| e.1),
            fit_n: fit.n,
            bias_chi2: chi,
            bias_p,
            slope_ok,
            bias_ok,
            replicates_differ: differ[si],
        };
        failures.extend(failures_of(&one, f));
        series.push(one);
    }
    (series, failures)
}

/// The slope is held to its band by its interval: the point estimate inside the band *and* the
/// bootstrap interval (when there is one) overlapping it.
fn slope_in_band(slope: f64, interval: Option<[f64; 2]>, [lo, hi]: [f64; 2]) -> bool {
    slope >= lo && slope <= hi && interval.is_none_or(|[a, b]| a <= hi && b >= lo)
}

/// Whether a randomised sampler's replicates are different randomisations: the point sets of
/// the first (up to) 64 replicates at the ladder's smallest N, built exactly as the
/// measurement builds them, are pairwise different (compared by a hash of their bits). A
/// sampler that ignores its seed (every replicate the same set) fails, whatever its errors:
/// its RMSE would measure one point set, not the randomisation. Deterministic samplers (the
/// regular grid, unrandomised Halton and Sobol) pass trivially.
fn replicates_differ(spec: &super::Spec, errors: &Errors, si: usize, s: &StudySampler) -> bool {
    if !s.randomized() {
        return true;
    }
    let Some(&n) = errors.ladder.first() else {
        return true;
    };
    let reps = spec.replicates.min(64);
    // The measurement built this set at this (N, seed) already, so it builds again.
    let Ok(mut set) = s.build(n, super::measure::set_seed(spec, si, s, n)) else {
        return true;
    };
    let mut buf = vec![0.0; n as usize * 2];
    let mut hashes: Vec<u64> = (0..reps)
        .map(|r| {
            set.fill_set(r, 2, &mut buf);
            buf.iter().fold(0x5eed, |h, v| {
                crate::rng::mix64(h ^ v.to_bits()).wrapping_add(1)
            })
        })
        .collect();
    hashes.sort_unstable();
    hashes.dedup();
    hashes.len() == reps as usize
}

/// The slope fit of one series.
struct Fit {
    /// The Ns fitted.
    n: Vec<u64>,
    /// (N, RMSE) at those Ns.
    points: Vec<(f64, f64)>,
    slope: Option<f64>,
    interval: Option<[f64; 2]>,
}

impl Fit {
    /// Fit sampler `si` on integrand `k` over N >= `fit_min_n` (powers of two only for Sobol and PMJ02).
    fn new(spec: &super::Spec, errors: &Errors, si: usize, s: &StudySampler, k: usize) -> Fit {
        let ladder = &errors.ladder;
        let fit_idx: Vec<usize> = (0..ladder.len())
            .filter(|&i| {
                ladder[i] >= spec.fit_min_n && (!s.is_sobol() || ladder[i].is_power_of_two())
            })
            .collect();
        let n: Vec<u64> = fit_idx.iter().map(|&i| ladder[i]).collect();
        let points: Vec<(f64, f64)> = fit_idx
            .iter()
            .map(|&i| (ladder[i] as f64, rms(errors.at(si, k, i))))
            .collect();
        let slope = fit_power_law(&points).map(|p| p.slope);
        let ns: Vec<f64> = n.iter().map(|&n| n as f64).collect();
        let errs: Vec<Vec<f64>> = fit_idx
            .iter()
            .map(|&i| errors.at(si, k, i).to_vec())
            .collect();
        let interval = bootstrap_slope(
            &ns,
            &errs,
            spec.bootstrap as usize,
            0.01,
            crate::rng::derive(spec.seed, (si * 1000 + k) as u64),
        );
        Fit {
            n,
            points,
            slope,
            interval,
        }
    }
}

/// The bias statistic of one series and its p-value: per N a two-sided test of "mean error 0"
/// over the `m` replicates ([`bias_p_at`]), its p-value mapped to the chi-square(1) value with
/// the same tail, `z^2 = Phi^-1(p / 2)^2`, and the sum over N referred to chi-square with one
/// degree of freedom per N (exact for independent N; the replicates are the same
/// randomisations at every N, so the N are positively dependent and the level is approximate).
fn bias(per_n: &[Vec<f64>], ladder: &[u64], f: &Integrand, m: f64) -> (f64, f64) {
    let mut chi = 0.0;
    let mut dof = 0;
    let normal = Normal::standard();
    // Indicator integrands (values 0 or 1) give estimates on a lattice of spacing 1/N.
    let lattice = matches!(f, Integrand::Square { .. }) && f.smoothness() != Smoothness::Smooth;
    // The fixed indicators' integral, for the lattice tests.
    let fixed = match f {
        Integrand::Square {
            f: Square::QuarterDisk | Square::Step | Square::Triangle,
        } => Some(f.instance(0, 0).integral()),
        _ => None,
    };
    for (e, &n) in per_n.iter().zip(ladder) {
        let (mean, var) = mean_var(e, m);
        if var > 1e-30 {
            let p = bias_p_at(e, n, fixed, m);
            let z = normal.inverse_cdf((0.5 * p).min(0.5));
            chi += z * z;
            dof += 1;
        } else if mean.abs() > if lattice { 1.0 / n as f64 } else { 1e-12 } {
            // A deterministic error: infinitely significant bias. For an indicator, an error
            // below 1/N can be an unbiased estimator on a lattice of values that every replicate
            // happened to land on the same point of (Owen-scrambled Sobol on the step x < 1/pi at
            // N = 1024 gives 326/1024 with probability 0.95, so 32 replicates agree 19 % of the
            // time): not testable at this N.
            chi = f64::INFINITY;
            dof += 1;
        }
    }
    let p = if dof == 0 { 1.0 } else { chi2_sf(chi, dof) };
    (chi, p)
}

/// Two-sided p-value of "mean error 0" at one N from the replicate errors `e`.
///
/// In general Student's t with `m - 1` degrees of freedom (the variance is estimated from the
/// same replicates, so the normal reference would be too liberal at small `m`).
///
/// For a fixed indicator of integral `I` (`fixed`) the estimate is a count: `e = k / N - I`.
/// A sampler that stratifies the indicator's boundary to 1/N (CMJ, LHS, nets on an axis-aligned
/// step) puts `k` on the two counts around `N I` nearly always, and then the sample variance
/// comes from a handful of replicates (CMJ on the step at N = 1024: `N I = 325.95`, so the count
/// is 325 with probability 0.05 and one of 96 replicates met it); the t reference is far too
/// liberal for so skewed a mean. So:
/// - when every `k` is `a = floor(N I)` or `a + 1`, the test is the exact binomial one: an
///   unbiased count on those two values has `P(k = a + 1) = N I - a` exactly;
/// - otherwise the t statistic uses at least the smallest variance any integer count with mean
///   `N I` has, `f (1 - f) / N^2` with `f = N I - a` (the two-point distribution's).
fn bias_p_at(e: &[f64], n: u64, fixed: Option<f64>, m: f64) -> f64 {
    let (mean, mut var) = mean_var(e, m);
    if let Some(integral) = fixed {
        let ni = n as f64 * integral;
        let a = ni.floor();
        let frac = ni - a;
        let counts: Vec<f64> = e
            .iter()
            .map(|x| ((x + integral) * n as f64).round())
            .collect();
        if frac > 0.0 && counts.iter().all(|&k| k == a || k == a + 1.0) {
            let hits = counts.iter().filter(|&&k| k == a + 1.0).count() as u64;
            return crate::stats::binomial_two_sided(hits, e.len() as u64, frac).unwrap_or(1.0);
        }
        var = var.max(frac * (1.0 - frac) / (n as f64 * n as f64));
    }
    match StudentsT::new(0.0, 1.0, m - 1.0) {
        Ok(t) => 2.0 * t.sf(mean.abs() / (var / m).sqrt()),
        Err(_) => 1.0,
    }
}

/// What one series failed, slope first.
fn failures_of(s: &Series, f: &Integrand) -> Vec<String> {
    let name = format!("{} on {}", s.sampler, s.integrand);
    let mut out = Vec::new();
    if !s.replicates_differ {
        out.push(format!(
            "{name}: replicates are not different randomisations (two or more of the first 64 point sets are identical): the sampler ignores its seed"
        ));
    }
    if !s.slope_ok {
        out.push(format!(
            "{name}: slope {:?} (interval {:?}) outside {:?}",
            s.slope, s.slope_interval, s.band
        ));
    }
    if !s.bias_ok {
        let p = s.bias_p;
        if f.biased_by_design() {
            out.push(format!(
                "{name}: its bias (by design) went undetected (p = {p:.2e})"
            ));
        } else {
            out.push(format!("{name}: biased (p = {p:.2e})"));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Unbiased normal errors, m = 4 replicates at 3 N, 4000 series (seed fixed), level 5 %: the
    /// t reference holds the level (at most 5 % + 3 standard errors), while the normal reference
    /// it replaced rejects about 30 % (each N's (mean / se)^2 is 3 F(1, 3), not chi-square(1)).
    #[test]
    fn the_bias_check_holds_its_level_with_few_replicates() {
        let f = Integrand::parse("gaussian").unwrap();
        let (m, runs) = (4usize, 4000u64);
        let ladder = [64u64, 256, 1024];
        let normal = |r: u64, i: u64| {
            let u = |j: u64| {
                ((crate::rng::mix64(crate::rng::mix64(r ^ 0xb1a5) ^ (2 * i + j)) >> 11) as f64
                    + 0.5)
                    / (1u64 << 53) as f64
            };
            (-2.0 * u(0).ln()).sqrt() * (std::f64::consts::TAU * u(1)).cos()
        };
        let (mut t_rejects, mut z_rejects) = (0, 0);
        for r in 0..runs {
            let per_n: Vec<Vec<f64>> = (0..ladder.len() as u64)
                .map(|k| (0..m as u64).map(|j| normal(r, k * 16 + j)).collect())
                .collect();
            let (_, p) = bias(&per_n, &ladder, &f, m as f64);
            t_rejects += (p < 0.05) as u32;
            let z2: f64 = per_n
                .iter()
                .map(|e| {
                    let (mean, var) = mean_var(e, m as f64);
                    mean * mean / (var / m as f64)
                })
                .sum();
            z_rejects += (chi2_sf(z2, ladder.len() as u32) < 0.05) as u32;
        }
        let limit = (0.05 * runs as f64 + 3.0 * (0.05 * 0.95 * runs as f64).sqrt()) as u32;
        assert!(t_rejects <= limit, "t: {t_rejects} of {runs}");
        assert!(z_rejects > 2 * limit, "normal: {z_rejects} of {runs}");
    }

    /// An unbiased count on the two values around `N I` (a sampler that stratifies the step's
    /// edge: `k = a + 1` with probability `f = N I - a`), m = 96 replicates at the gate's N, 4000
    /// series (seed fixed), level 1 %: the exact lattice test holds the level; Student's t on
    /// the same errors (what the check did before) rejects far more often, since a few replicates
    /// make the whole sample variance. (Measured at this seed: 16 exact rejections, 173 by t.)
    #[test]
    fn the_bias_check_holds_its_level_on_a_two_point_count() {
        let f = Integrand::parse("step").unwrap();
        let integral = f.instance(0, 0).integral();
        let (m, runs, alpha) = (96usize, 4000u64, 0.01);
        let ladder = [16u64, 64, 256, 1024, 4096, 16384];
        let (mut exact_rejects, mut t_rejects) = (0, 0);
        for r in 0..runs {
            let per_n: Vec<Vec<f64>> = ladder
                .iter()
                .map(|&n| {
                    let ni = n as f64 * integral;
                    let (a, frac) = (ni.floor(), ni - ni.floor());
                    (0..m as u64)
                        .map(|j| {
                            let u = (crate::rng::mix64(crate::rng::mix64(r ^ n) ^ j) >> 11) as f64
                                / (1u64 << 53) as f64;
                            (a + (u < frac) as u64 as f64) / n as f64 - integral
                        })
                        .collect()
                })
                .collect();
            exact_rejects += (bias(&per_n, &ladder, &f, m as f64).1 < alpha) as u32;
            let (mut chi, mut dof) = (0.0, 0);
            let t = StudentsT::new(0.0, 1.0, m as f64 - 1.0).unwrap();
            for e in &per_n {
                let (mean, var) = mean_var(e, m as f64);
                if var > 1e-30 {
                    let p = 2.0 * t.sf(mean.abs() / (var / m as f64).sqrt());
                    let z = Normal::standard().inverse_cdf(0.5 * p);
                    chi += z * z;
                    dof += 1;
                }
            }
            t_rejects += (dof > 0 && chi2_sf(chi, dof) < alpha) as u32;
        }
        let limit = (alpha * runs as f64 + 3.0 * (alpha * runs as f64).sqrt()) as u32;
        assert!(exact_rejects <= limit, "exact: {exact_rejects} of {runs}");
        assert!(t_rejects > 2 * limit, "t: {t_rejects} of {runs}");
    }

    #[test]
    fn a_slope_is_held_by_its_interval() {
        let band = [-1.6, -1.4];
        assert!(slope_in_band(-1.5, Some([-1.55, -1.45]), band));
        assert!(slope_in_band(-1.5, None, band));
        assert!(!slope_in_band(-1.3, Some([-1.5, -1.1]), band));
        // An interval entirely outside the band fails even with the estimate inside it.
        assert!(!slope_in_band(-1.45, Some([-1.39, -1.2]), band));
    }
}
