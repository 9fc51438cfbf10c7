//! Convergence fits: least-squares lines ([`fit_line`], with the slope's standard error), the
//! slope of `log y` against `log x` ([`fit_power_law`]), and a bootstrap confidence interval over
//! the replicates that produced each `y`.

use crate::rng;
use rand::Rng;
use serde::Serialize;

/// A fitted power law `y = exp(intercept) x^slope`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PowerLaw {
    /// Exponent (the slope on log-log axes).
    pub slope: f64,
    /// Intercept of `ln y` at `ln x = 0`.
    pub intercept: f64,
    /// Coefficient of determination of the log-log fit.
    pub r2: f64,
}

/// A least-squares line `y = intercept + slope x`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LineFit {
    /// Slope.
    pub slope: f64,
    /// Value at `x = 0`.
    pub intercept: f64,
    /// Standard error of the slope from the residuals (NaN with only two points).
    pub slope_se: f64,
    /// Coefficient of determination (1 when `y` has no spread).
    pub r2: f64,
}

/// Ordinary least squares of `y` on `x`; `None` with fewer than two points or no spread in x.
/// The one least-squares fit of the crate: log-log slopes of convergence studies, the benchmark
/// and the render study all come through here.
pub fn fit_line(pts: &[(f64, f64)]) -> Option<LineFit> {
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return None;
    }
    // Means first, then centred sums: the order the committed reports were computed in.
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let syy: f64 = pts.iter().map(|p| (p.1 - my).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let rss: f64 = pts
        .iter()
        .map(|p| (p.1 - intercept - slope * p.0).powi(2))
        .sum();
    let slope_se = if pts.len() > 2 {
        (rss / (n - 2.0) / sxx).sqrt()
    } else {
        f64::NAN
    };
    let r2 = if syy > 0.0 {
        sxy * sxy / (sxx * syy)
    } else {
        1.0
    };
    Some(LineFit {
        slope,
        intercept,
        slope_se,
        r2,
    })
}

/// Ordinary least squares of `ln y` on `ln x` over the points with `x, y > 0`; `None` with fewer
/// than two such points or no spread in x.
pub fn fit_power_law(points: &[(f64, f64)]) -> Option<PowerLaw> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    fit_line(&pts).map(|l| PowerLaw {
        slope: l.slope,
        intercept: l.intercept,
        r2: l.r2,
    })
}

/// Root mean square of `e`.
pub fn rms(e: &[f64]) -> f64 {
    (e.iter().map(|v| v * v).sum::<f64>() / e.len().max(1) as f64).sqrt()
}

/// Percentile bootstrap interval (level `1 - a`) of the RMSE slope: `errors[k]` holds the
/// replicate errors at `n[k]`, replicate `r` at every N being the same randomisation (so errors
/// are correlated across N). Each of `b` resamples draws one set of replicate indices with
/// replacement (from the stream keyed by `seed` and the resample's index) and uses it at *every*
/// N, which keeps that correlation (Efron and Tibshirani, *An Introduction to the Bootstrap*,
/// 1993, ch. 6: resample the independent units, here the replicates), then recomputes the RMSEs
/// and refits. The interval is conditional on the ladder `n`: it says how the fitted slope over
/// these N varies with the randomisation, not what the asymptotic rate is. `None` when the N
/// hold different replicate counts, no replicates, or fewer than two resamples fit.
pub fn bootstrap_slope(
    n: &[f64],
    errors: &[Vec<f64>],
    b: usize,
    a: f64,
    seed: u64,
) -> Option<[f64; 2]> {
    let m = errors.first()?.len();
    if m == 0 || errors.iter().any(|e| e.len() != m) {
        return None;
    }
    let mut slopes = Vec::with_capacity(b);
    let mut idx = vec![0usize; m];
    let mut pts = vec![(0.0, 0.0); n.len()];
    for i in 0..b {
        let mut r = rng::stream(seed, "bootstrap", i as u64);
        for j in idx.iter_mut() {
            *j = (r.next_u64() % m as u64) as usize;
        }
        for ((p, &x), e) in pts.iter_mut().zip(n).zip(errors) {
            let ss: f64 = idx.iter().map(|&j| e[j] * e[j]).sum();
            *p = (x, (ss / m as f64).sqrt());
        }
        if let Some(f) = fit_power_law(&pts) {
            slopes.push(f.slope);
        }
    }
    if slopes.len() < 2 {
        return None;
    }
    slopes.sort_by(f64::total_cmp);
    let q =
        |p: f64| slopes[((p * (slopes.len() - 1) as f64).round() as usize).min(slopes.len() - 1)];
    Some([q(a / 2.0), q(1.0 - a / 2.0)])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_known_slope() {
        let pts: Vec<(f64, f64)> = (2..16)
            .map(|k| (2f64.powi(k), 3.0 * 2f64.powi(k).powf(-0.75)))
            .collect();
        let f = fit_power_law(&pts).unwrap();
        assert!(
            (f.slope + 0.75).abs() < 1e-12
                && (f.intercept - 3f64.ln()).abs() < 1e-10
                && (f.r2 - 1.0).abs() < 1e-12
        );
        assert!(fit_power_law(&pts[..1]).is_none());
    }

    #[test]
    fn line_fit_of_an_exact_line_has_zero_slope_error() {
        let pts: Vec<(f64, f64)> = (0..8)
            .map(|k| ((1u32 << k) as f64).ln())
            .map(|x| (x, 0.3 - 0.5 * x))
            .collect();
        let l = fit_line(&pts).unwrap();
        assert!((l.slope + 0.5).abs() < 1e-12 && l.slope_se < 1e-12);
        assert!(fit_line(&pts[..2]).unwrap().slope_se.is_nan());
        assert!(fit_line(&[(1.0, 2.0), (1.0, 3.0)]).is_none());
    }

    #[test]
    fn bootstrap_interval_covers_the_true_slope_of_noisy_data() {
        // Synthetic replicate errors e ~ N(0, sigma(N)^2) with sigma = N^-1: RMSE slope -1. With
        // 256 replicates per N, the 99 % interval must cover -1 (this seed; fails with prob. ~1 %).
        let ns: Vec<f64> = (2..14).map(|k| 2f64.powi(k)).collect();
        let mut r = rng::stream(3, "synthetic", 0);
        let errors: Vec<Vec<f64>> = ns
            .iter()
            .map(|&n| {
                (0..256)
                    .map(|_| {
                        // Box-Muller normal.
                        let (u1, u2) = (
                            rng::u64_to_unit(r.next_u64()).max(1e-300),
                            rng::u64_to_unit(r.next_u64()),
                        );
                        (-2.0 * u1.ln()).sqrt() * (crate::math::TAU * u2).cos() / n
                    })
                    .collect()
            })
            .collect();
        let [lo, hi] = bootstrap_slope(&ns, &errors, 400, 0.01, 9).unwrap();
        assert!(lo < -1.0 && -1.0 < hi && hi - lo < 0.1, "[{lo}, {hi}]");
    }

    #[test]
    fn bootstrap_resamples_replicates_jointly_across_n() {
        // Replicate r's error is z_r / N at every N (one randomisation, perfectly correlated
        // across N): every joint resample has RMSE(N) = c / N with one c, so slope -1 exactly
        // and an interval of width 0. Resampling each N on its own would scatter the slope.
        let ns: Vec<f64> = (2..12).map(|k| 2f64.powi(k)).collect();
        let z: Vec<f64> = (0..64).map(|r| (r as f64 * 0.37).sin() + 0.1).collect();
        let errors: Vec<Vec<f64>> = ns
            .iter()
            .map(|&n| z.iter().map(|&z| z / n).collect())
            .collect();
        let [lo, hi] = bootstrap_slope(&ns, &errors, 500, 0.01, 4).unwrap();
        assert!(
            (lo + 1.0).abs() < 1e-9 && (hi + 1.0).abs() < 1e-9,
            "[{lo}, {hi}]"
        );
        // Unequal replicate counts have no joint resample.
        let mut ragged = errors.clone();
        ragged[3].pop();
        assert!(bootstrap_slope(&ns, &ragged, 10, 0.01, 4).is_none());
    }
}
