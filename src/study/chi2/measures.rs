//! The measures the false-alarm study (and the lecture's fractions) rest on: the exact binomial
//! interval of a rate, the Kolmogorov-Smirnov distance and the Anderson-Darling statistic of
//! p-values from uniform, and the exact binomial upper tail a warp's rejection count is judged by.

/// Clopper-Pearson (exact binomial) interval for `k` successes in `n` trials at confidence `1 - a`.
pub fn clopper_pearson(k: u32, n: u32, a: f64) -> [f64; 2] {
    use statrs::distribution::{Beta, ContinuousCDF};
    let lo = if k == 0 {
        0.0
    } else {
        Beta::new(k as f64, (n - k + 1) as f64)
            .map(|b| b.inverse_cdf(a / 2.0))
            .unwrap_or(0.0)
    };
    let hi = if k == n {
        1.0
    } else {
        Beta::new((k + 1) as f64, (n - k) as f64)
            .map(|b| b.inverse_cdf(1.0 - a / 2.0))
            .unwrap_or(1.0)
    };
    [lo, hi]
}

/// Kolmogorov-Smirnov distance of a sample from the uniform distribution on [0, 1].
pub fn ks_uniform(values: &[f64]) -> f64 {
    let mut v: Vec<f64> = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len() as f64;
    v.iter()
        .enumerate()
        .map(|(i, &x)| (x - i as f64 / n).max((i + 1) as f64 / n - x))
        .fold(0.0, f64::max)
}

/// The Anderson-Darling statistic of a sample from the uniform distribution on [0, 1] and its
/// p-value: `A^2 = -n - (1/n) sum_i (2i - 1) [ln u_(i) + ln(1 - u_(n+1-i))]` over the sorted
/// sample (values clamped to [1e-300, 1 - 2^-53] so a p-value of exactly 0 or 1 stays finite).
/// It weighs the tails by `1 / (F (1 - F))`, so it sees a test whose small p-values are too
/// frequent long before Kolmogorov-Smirnov does. The p-value uses the limiting distribution by
/// Marsaglia and Marsaglia's approximation ("Evaluating the Anderson-Darling distribution", J.
/// Stat. Software 9(2), 2004; absolute error below 2e-6), whose finite-n error is below 1e-3
/// for n >= 20. `(NaN, 1)` for an empty sample.
pub fn anderson_darling_uniform(values: &[f64]) -> (f64, f64) {
    if values.is_empty() {
        return (f64::NAN, 1.0);
    }
    let mut v: Vec<f64> = values
        .iter()
        .map(|&x| x.clamp(1e-300, 1.0 - f64::EPSILON / 2.0))
        .collect();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let s: f64 = (0..n)
        .map(|i| (2 * i + 1) as f64 * (v[i].ln() + (1.0 - v[n - 1 - i]).ln()))
        .sum();
    let a2 = -(n as f64) - s / n as f64;
    (a2, 1.0 - ad_limit_cdf(a2))
}

/// The limiting distribution function of `A^2` (Marsaglia and Marsaglia 2004, `ADinf`).
fn ad_limit_cdf(z: f64) -> f64 {
    if !(z > 0.0) {
        return 0.0;
    }
    if z < 2.0 {
        (-1.233_714_1 / z).exp() / z.sqrt()
            * (2.00012
                + (0.247105 - (0.0649821 - (0.0347962 - (0.011672 - 0.00168691 * z) * z) * z) * z)
                    * z)
    } else {
        (-(1.0776
            - (2.30695 - (0.43424 - (0.082433 - (0.008056 - 0.0003146 * z) * z) * z) * z) * z)
            .exp())
        .exp()
    }
}

/// `P(X >= k)` for `X ~ Binomial(n, p)`: how surprising `k` rejections in `n` tests at level `p`
/// are (the one-sided test of an inflated false-alarm rate).
pub fn binomial_upper_tail(k: u32, n: u32, p: f64) -> f64 {
    use statrs::distribution::{Binomial, DiscreteCDF};
    if k == 0 {
        return 1.0;
    }
    Binomial::new(p.clamp(0.0, 1.0), n as u64).map_or(1.0, |b| b.sf(k as u64 - 1))
}

/// The smallest rejection count of `n` tests at level `p` that a per-warp test at level `level`
/// flags (`binomial_upper_tail(k, n, p) < level`), or `n + 1` when none does.
pub fn flagged_count(n: u32, p: f64, level: f64) -> u32 {
    (0..=n)
        .find(|&k| binomial_upper_tail(k, n, p) < level)
        .unwrap_or(n + 1)
}

/// The smallest inflation `x` (on a grid of 0.1 from 1 to 100) of the rate `p` such that a warp
/// whose tests reject at rate `x p` is flagged with probability at least `power` by
/// [`flagged_count`]'s rule at `level`; `None` when even 100x is not.
pub fn detectable_inflation(n: u32, p: f64, level: f64, power: f64) -> Option<f64> {
    let k = flagged_count(n, p, level);
    (10..=1000)
        .map(|t| t as f64 / 10.0)
        .find(|&x| binomial_upper_tail(k, n, (x * p).min(1.0)) >= power)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clopper_pearson_brackets_the_rate() {
        let [lo, hi] = clopper_pearson(20, 2000, 0.01);
        assert!(
            lo < 0.01 && 0.01 < hi && lo > 0.004 && hi < 0.018,
            "{lo} {hi}"
        );
        assert_eq!(clopper_pearson(0, 10, 0.01)[0], 0.0);
    }

    #[test]
    fn ks_of_a_uniform_grid_is_small() {
        let v: Vec<f64> = (0..1000).map(|i| (i as f64 + 0.5) / 1000.0).collect();
        assert!(ks_uniform(&v) <= 0.0005 + 1e-12);
    }

    #[test]
    fn anderson_darling_matches_known_values() {
        // The limiting distribution's 95 % and 99 % points are 2.492 and 3.857 (Stephens 1974).
        assert!((ad_limit_cdf(2.492) - 0.95).abs() < 5e-4);
        assert!((ad_limit_cdf(3.857) - 0.99).abs() < 5e-4);
        // A uniform grid fits; p-values piled near 0 (an inflated false-alarm rate) do not.
        let grid: Vec<f64> = (0..200).map(|i| (i as f64 + 0.5) / 200.0).collect();
        assert!(anderson_darling_uniform(&grid).1 > 0.9);
        let skewed: Vec<f64> = grid.iter().map(|u| u * u).collect();
        assert!(anderson_darling_uniform(&skewed).1 < 1e-6);
    }

    #[test]
    fn the_per_warp_rule_and_its_power() {
        // 40 tests at 1 %: P(X >= 5) = 4.92e-5 < 1.1e-4 <= P(X >= 4) = 6.86e-4.
        assert_eq!(flagged_count(40, 0.01, 1.1e-4), 5);
        assert!((binomial_upper_tail(5, 40, 0.01) - 4.9154e-5).abs() < 1e-8);
        assert!((binomial_upper_tail(4, 40, 0.01) - 6.8561e-4).abs() < 1e-8);
        // 40 seeds cannot see a 5x inflation with power 0.9 (the point); 500 can.
        assert!(detectable_inflation(40, 0.01, 1.1e-4, 0.9).unwrap() > 5.0);
        assert!(detectable_inflation(500, 0.01, 1.1e-4, 0.9).unwrap() <= 5.0);
    }
}
