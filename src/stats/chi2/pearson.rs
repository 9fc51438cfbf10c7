//! Pearson's statistic with Mitsuba's pooling of small cells, and the chi-square tail
//! probabilities (the p-value and the Sidak correction).

use statrs::distribution::{ChiSquared, ContinuousCDF};

/// Result of pooling and summing.
pub(super) struct Pearson {
    pub(super) statistic: f64,
    pub(super) cells: u32,
    pub(super) pooled: u32,
}

/// Pearson's statistic with Mitsuba's pooling: cells sorted by expected count (ties by index) are
/// accumulated into a pool until it reaches `min_expected`; a final small pool joins the last term.
pub(super) fn pearson(observed: &[u64], expected: &[f64], min_expected: f64) -> Pearson {
    // Sorted by (expected, index): a total order, so the unstable sort is deterministic. The keys
    // are the bits of positive doubles (NaN and zero are left out), which order like the numbers,
    // and sort as plain integer pairs (faster than comparing through the indices).
    let mut keys: Vec<(u64, u32)> = Vec::with_capacity(expected.len());
    keys.extend(
        (0..expected.len())
            .filter(|&i| expected[i] > 0.0)
            .map(|i| (expected[i].to_bits(), i as u32)),
    );
    keys.sort_unstable();
    // At most one term per cell: allocated once (no regrowth, whose fresh pages fault).
    let mut terms: Vec<(f64, f64)> = Vec::with_capacity(keys.len());
    let (mut po, mut pe, mut pooled, mut in_pool) = (0.0, 0.0, 0u32, 0u32);
    for &(_, i) in &keys {
        let i = i as usize;
        let (o, e) = (observed[i] as f64, expected[i]);
        if e < min_expected || in_pool > 0 {
            po += o;
            pe += e;
            in_pool += 1;
            if pe >= min_expected {
                terms.push((po, pe));
                if in_pool > 1 {
                    pooled += in_pool;
                }
                (po, pe, in_pool) = (0.0, 0.0, 0);
            }
        } else {
            terms.push((o, e));
        }
    }
    if in_pool > 0 {
        if let Some(last) = terms.last_mut() {
            last.0 += po;
            last.1 += pe;
        } else {
            terms.push((po, pe));
        }
        pooled += in_pool;
    }
    let statistic = terms.iter().map(|&(o, e)| (o - e) * (o - e) / e).sum();
    Pearson {
        statistic,
        cells: terms.len() as u32,
        pooled,
    }
}

/// Upper-tail probability of the chi-square distribution: `P(chi^2_dof >= x)`.
pub fn chi2_sf(x: f64, dof: u32) -> f64 {
    if dof == 0 {
        return 1.0;
    }
    ChiSquared::new(dof as f64)
        .map(|d| d.sf(x))
        .unwrap_or(f64::NAN)
}

/// The Sidak-corrected per-test level giving a family-wise false-alarm rate `alpha` over `tests`
/// independent tests: `1 - (1 - alpha)^(1/tests)`.
pub fn sidak(alpha: f64, tests: usize) -> f64 {
    1.0 - (1.0 - alpha).powf(1.0 / tests.max(1) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pooling_keeps_every_count() {
        let o = [1u64, 0, 2, 10, 20, 3];
        let e = [1.0, 0.5, 2.5, 10.0, 20.0, 2.0];
        let p = pearson(&o, &e, 5.0);
        // Pool {0.5, 1, 2, 2.5} reaches 6 >= 5; then 10 and 20 stand alone.
        assert_eq!(p.cells, 3);
        assert_eq!(p.pooled, 4);
        let want = (6.0f64 - 6.0).powi(2) / 6.0 + 0.0 + 0.0;
        assert!((p.statistic - want).abs() < 1e-12);
    }

    #[test]
    fn survival_function_is_accurate_in_the_tail() {
        // P(chi^2_2 >= x) = exp(-x / 2) exactly.
        for x in [0.5, 10.0, 200.0, 1200.0] {
            let p = chi2_sf(x, 2);
            assert!(
                ((p - (-x / 2.0f64).exp()) / (-x / 2.0f64).exp()).abs() < 1e-9,
                "x = {x}: {p}"
            );
        }
    }

    #[test]
    fn sidak_is_exact_for_independent_tests() {
        let a = sidak(0.01, 50);
        assert!(((1.0 - a).powi(50) - 0.99).abs() < 1e-14);
    }
}
