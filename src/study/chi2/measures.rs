//! The two measures the false-alarm study (and the lecture's fractions) rest on: the exact
//! binomial interval of a rate and the Kolmogorov-Smirnov distance of p-values from uniform.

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
}
