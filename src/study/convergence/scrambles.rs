//! Owen scrambling against XOR (random digital shift) scrambling of Sobol, told apart by a
//! variance-ratio test at one fixed N rather than by slopes: at N <= 2^16 in 6 to 8 dimensions the
//! `(log N)^d` factors of both rates are far from their asymptotes (Owen 1997: variance
//! `O(N^-3 (log N)^(d-1))` for smooth integrands; a digital shift keeps the net and its
//! `O(N^-2 (log N)^(2d))`), so which one is lower at a practical N is a measurement.
//!
//! At the ladder's largest N, each scrambling's `R` replicate errors `e_r` (against the exact
//! integral; both estimators are unbiased) give `MSE = sum e_r^2 / R`. With Gaussian errors (the
//! central limit theorem of Loh 2003 for scrambled nets; an assumption for the shift) `R MSE /
//! sigma^2` is chi-square with `R` degrees of freedom, so `F = MSE_xor / MSE_owen` is
//! `F(R, R)`-distributed when the variances are equal: two-sided p-value
//! `2 min(P(F <= f), P(F >= f))`, at level 1 % Bonferroni-corrected over the comparisons. The result
//! is reported, not gated: neither order is a claim of the theory at these N.

use super::measure::Errors;
use super::{Integrand, StudySampler};
use crate::sampler::{SamplerKind, SobolRandomize};
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, FisherSnedecor};

/// Owen- against XOR-scrambled Sobol on one integrand at one N.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScrambleComparison {
    /// Integrand id.
    pub integrand: String,
    /// Its dimension.
    pub dims: usize,
    /// Samples per estimate (the ladder's largest N).
    pub n: u64,
    /// Replicates per scrambling.
    pub replicates: usize,
    /// Mean squared error of Owen-scrambled Sobol.
    pub mse_owen: f64,
    /// Mean squared error of XOR-scrambled Sobol.
    pub mse_xor: f64,
    /// `mse_xor / mse_owen`.
    pub ratio: f64,
    /// Two-sided p-value of the F test of equal variances.
    pub p_value: f64,
    /// Level of each comparison (1 % over the comparisons).
    pub alpha: f64,
    /// Whether the test tells them apart (`p_value < alpha`), and then which is lower.
    pub lower: Option<String>,
}

fn position(samplers: &[StudySampler], r: SobolRandomize) -> Option<usize> {
    samplers
        .iter()
        .position(|s| s.kind == SamplerKind::Sobol { randomize: r })
}

fn mse(e: &[f64]) -> f64 {
    e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64
}

/// Two-sided p-value of `f` under `F(d, d)`.
fn f_two_sided(f: f64, d: f64) -> f64 {
    match FisherSnedecor::new(d, d) {
        Ok(dist) if f.is_finite() && f > 0.0 => (2.0 * dist.cdf(f).min(dist.sf(f))).min(1.0),
        _ => f64::NAN,
    }
}

/// The comparisons on every integrand of at least 6 dimensions, when both scramblings are in the
/// study (empty otherwise).
pub fn compare(
    errors: &Errors,
    samplers: &[StudySampler],
    integrands: &[Integrand],
    ladder: &[u64],
) -> Vec<ScrambleComparison> {
    let (Some(owen), Some(xor)) = (
        position(samplers, SobolRandomize::Owen),
        position(samplers, SobolRandomize::Xor),
    ) else {
        return Vec::new();
    };
    let Some((last, &n)) = ladder.iter().enumerate().max_by_key(|(_, n)| **n) else {
        return Vec::new();
    };
    let wanted: Vec<usize> = (0..integrands.len())
        .filter(|&k| integrands[k].dims() >= 6)
        .collect();
    let alpha = 0.01 / wanted.len().max(1) as f64;
    wanted
        .into_iter()
        .map(|k| {
            let (eo, ex) = (errors.at(owen, k, last), errors.at(xor, k, last));
            let (mse_owen, mse_xor) = (mse(eo), mse(ex));
            let ratio = mse_xor / mse_owen;
            let replicates = eo.len().min(ex.len());
            let p_value = f_two_sided(ratio, replicates as f64);
            let lower = (p_value < alpha).then(|| if ratio > 1.0 { "owen" } else { "xor" }.into());
            ScrambleComparison {
                integrand: integrands[k].id(),
                dims: integrands[k].dims(),
                n,
                replicates,
                mse_owen,
                mse_xor,
                ratio,
                p_value,
                alpha,
                lower,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The F p-value is 1 at a ratio of 1, symmetric in the ratio and its inverse, and small for a
    /// ratio of 2 at 96 degrees of freedom (P(F(96, 96) >= 2) is about 4e-4).
    #[test]
    fn the_f_p_value_is_two_sided() {
        assert!((f_two_sided(1.0, 96.0) - 1.0).abs() < 1e-9);
        assert!((f_two_sided(2.0, 96.0) - f_two_sided(0.5, 96.0)).abs() < 1e-9);
        let p = f_two_sided(2.0, 96.0);
        assert!(p > 1e-4 && p < 2e-3, "{p}");
        assert!(f_two_sided(f64::NAN, 96.0).is_nan());
    }
}
