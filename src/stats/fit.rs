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
/// replicate errors at `n[k]`; each of `b` resamples redraws every N's replicates with
/// replacement (from the stream keyed by `seed`), recomputes the RMSEs and refits.
pub fn bootstrap_slope(
    n: &[f64],
    errors: &[Vec<f64>],
    b: usize,
    a: f64,
    seed: u64,
) -> Option<[f64; 2]> {
    let mut slopes = Vec::with_capacity(b);
    let mut buf = Vec::new();
    for i in 0..b {
        let mut r = rng::stream(seed, "bootstrap", i as u64);
        let pts: Vec<(f64, f64)> = n
            .iter()
            .zip(errors)
            .map(|(&x, e)| {
                buf.clear();
                buf.extend((0..e.len()).map(|_| e[(r.next_u64() % e.len() as u64) as usize]));
                (x, rms(&buf))
            })
            .collect();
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
}
