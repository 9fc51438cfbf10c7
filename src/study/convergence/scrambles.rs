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
//!
//! For products of exponentials the two variances are also computed exactly
//! ([`exponential_product_variances`]), with no sampling: that XOR beats Owen on `exponential_6d`
//! is a property of the integrand and of Sobol's generator matrices at these N, not of our
//! scrambling code ([`FINDING`] says why; `tests/owen_scrambling.rs` holds the measured MSEs to
//! the exact values).
use super::measure::Errors;
use super::{Integrand, StudySampler};
use crate::sampler::{SOBOL_DIMS, SamplerKind, SobolRandomize, sobol_u32};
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
    /// The exact variance of the Owen estimator (ideal nested uniform scrambling), for products of
    /// exponentials at a power-of-two N ([`exponential_product_variances`]); `None` otherwise.
    pub exact_owen: Option<f64>,
    /// The exact variance of the XOR (random digital shift) estimator, where `exact_owen` is given.
    pub exact_xor: Option<f64>,
}

/// Why a random digital shift can beat Owen scrambling on a smooth product at practical N: the
/// text the report prints under the comparison table (the figures are from the exact formulas of
/// [`exponential_product_variances`] and from independent reference scramblings; see
/// `tests/owen_scrambling.rs`).
pub const FINDING: &str = "On `exponential_6d` XOR beating Owen is not a scrambling bug. \
The exact variances (columns 'exact', computed from the scramblings' definitions with no sampling) \
match the measured MSEs, and an independent full nested uniform scramble (a random flip tree from \
a strong hash, not our hash) gives the same MSE as our Owen code: ratio 0.92-1.08 on \
`exponential_6d`, `oscillatory_8d` and a 2D product at N = 2^10..2^14 (1024 replicates, each ratio \
+-6 %), and Matousek's random linear scramble agrees within its larger spread. Our Sobol does not \
shuffle the index (Burley's index scramble); at N = 2^m the point set is the whole net either way. \
Why: the Walsh coefficients of `prod exp(-c_j x_j)` have energy `I^2 prod tanh^2(c_j 2^-b / 2)` \
over the nonzero digits b of each index, so each extra digit costs a factor. Both variances sum \
over the Walsh indices k in the net's dual: the shift pays the energy of k itself, Owen \
scrambling the mean energy of k's block (the indices with the same leading digit per coordinate). \
A block's mean is dominated by its few indices with one nonzero digit per coordinate, while the \
dual vectors of Sobol's first six dimensions are mostly many-digit indices of far smaller energy. \
Exactly: XOR / Owen = 0.93 (2^10), 0.27 (2^12), 0.21 (2^14), 0.12 (2^16), 0.29 (2^22), \
0.36 (2^24), 1.09 (2^25), 1.02 (2^26); the shift's one-dimensional dual terms (single digits past \
digit m, which Sobol's triangular matrices always put in the dual) decay only as N^-2 and grow \
from 7 % of its variance at 2^14 to about half by 2^22, so Owen's N^-3 (log N)^5 wins beyond \
about N = 2^25. In 2D (`exp(-x - 1.5 y)`, dimensions 0-1) those 1D terms are the whole shift \
variance and Owen is 200-2600x lower at 2^10..2^14. On `oscillatory_8d` (not a product of \
real exponentials, so no exact column) Owen is lower at 2^12 and 2^14 and XOR at 2^11 (0.71).";

/// Exact variances `(owen, xor)` of the mean of `f(x) = prod_j exp(-c_j x_j)` over the first
/// `n = 2^m` points of Sobol dimensions `0..c.len()`, Owen-scrambled (ideal nested uniform
/// scrambling; digits past the 32nd independent per point, as ours) and XOR-scrambled (one
/// uniform 53-bit shift per dimension). `None` unless `n` is a power of two with `1 <= n <= 2^24`
/// (the cost is `O(n d)`), `1 <= d <= 1024` and every rate finite.
///
/// Derivation (ours, from Owen 1997's pair structure). The first `2^m` points form a group `P`
/// under digit-wise XOR `(+)`, so both variances are `(1/N) sum_(x in P) prod_j W_j(x_j) - I^2`
/// with `I = prod_j (1 - e^-c_j) / c_j`. With the digits `y_b` of a uniform `y` independent bits,
/// `y + (y (+) z) = sum_b 2^-b (z_b ? 1 : 2 y_b)`, so for `g(y) = exp(-c y)` and
/// `tau_b = tanh^2(c 2^-b / 2)`:
/// - shift: `W(z) = int g(y) g(y (+) z) dy = I_g^2 prod_(b=1..53) (1 + tau_b)` with the sign
///   of `tau_b` negative where digit `b` of `z` is 1;
/// - nested uniform: two scrambled points whose originals share exactly `c` leading digits are
///   uniform with `c` common leading digits and independent below digit `c + 1`, so
///   `W(z) = I_g^2 prod_(b <= c) (1 + tau_b) (1 - tau_(c+1))` (`c` = leading zero digits of `z`;
///   `z = 0`: `int g^2`).
///
/// Sums are compensated (Kahan); relative accuracy is about `1e-16 N / (variance / I^2)`.
pub fn exponential_product_variances(c: &[f64], n: u64) -> Option<(f64, f64)> {
    const DIGITS: usize = 53;
    if !n.is_power_of_two() || n > 1 << 24 || c.is_empty() || c.len() > SOBOL_DIMS {
        return None;
    }
    if c.iter().any(|r| !r.is_finite()) {
        return None;
    }
    let integral: f64 = c
        .iter()
        .map(|&r| if r == 0.0 { 1.0 } else { -(-r).exp_m1() / r })
        .product();
    // Per dimension: tau_b (b = 1..53 at index b - 1), the shift's log-factors per byte of the 32
    // leading digits plus the zero tail, and the prefix sums of ln(1 + tau) for the nested case.
    struct Dim {
        tau: Vec<f64>,
        bytes: [[f64; 256]; 4],
        tail: f64,
        prefix: Vec<f64>,
    }
    let dims: Vec<Dim> = c
        .iter()
        .map(|&r| {
            let tau: Vec<f64> = (1..=DIGITS as i32)
                .map(|b| (r * 0.5f64.powi(b) / 2.0).tanh().powi(2))
                .collect();
            let mut bytes = [[0.0; 256]; 4];
            for (p, table) in bytes.iter_mut().enumerate() {
                for (v, slot) in table.iter_mut().enumerate() {
                    *slot = (0..8)
                        .map(|q| {
                            let t = tau[8 * p + q];
                            if (v >> (7 - q)) & 1 == 1 {
                                (-t).ln_1p()
                            } else {
                                t.ln_1p()
                            }
                        })
                        .sum();
                }
            }
            let tail = tau[32..].iter().map(|t| t.ln_1p()).sum();
            let mut prefix = vec![0.0];
            for (b, t) in tau.iter().enumerate() {
                prefix.push(prefix[b] + t.ln_1p());
            }
            Dim {
                tau,
                bytes,
                tail,
                prefix,
            }
        })
        .collect();
    let (mut owen, mut owen_c, mut xor, mut xor_c) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let add = |sum: &mut f64, comp: &mut f64, x: f64| {
        let y = x - *comp;
        let t = *sum + y;
        *comp = (t - *sum) - y;
        *sum = t;
    };
    for i in 0..n {
        let (mut lo, mut lx) = (0.0, 0.0);
        for (j, d) in dims.iter().enumerate() {
            let z = sobol_u32(j, i as u32);
            lx += d.tail
                + (0..4)
                    .map(|p| d.bytes[p][((z >> (24 - 8 * p)) & 255) as usize])
                    .sum::<f64>();
            lo += if z == 0 {
                d.prefix[DIGITS]
            } else {
                let lead = z.leading_zeros() as usize;
                d.prefix[lead] + (-d.tau[lead]).ln_1p()
            };
        }
        add(&mut owen, &mut owen_c, lo.exp_m1());
        add(&mut xor, &mut xor_c, lx.exp_m1());
    }
    let scale = integral * integral / n as f64;
    Some((owen * scale, xor * scale))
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
            let exact = match integrands[k] {
                Integrand::HighDim { f } => f
                    .exponential_rates()
                    .and_then(|c| exponential_product_variances(&c, n)),
                _ => None,
            };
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
                exact_owen: exact.map(|e| e.0),
                exact_xor: exact.map(|e| e.1),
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

    /// At N = 1 both scramblings put one uniform point: the variance is the plain Monte Carlo one,
    /// `int f^2 - I^2`, in closed form for a product of exponentials.
    #[test]
    fn one_point_has_the_monte_carlo_variance() {
        let c = [1.0, 1.5, 2.0];
        let i: f64 = c.iter().map(|&c: &f64| -(-c).exp_m1() / c).product();
        let f2: f64 = c
            .iter()
            .map(|&c: &f64| -(-2.0 * c).exp_m1() / (2.0 * c))
            .product();
        let (owen, xor) = exponential_product_variances(&c, 1).unwrap();
        for v in [owen, xor] {
            assert!(
                (v - (f2 - i * i)).abs() < 1e-12 * f2,
                "{v} vs {}",
                f2 - i * i
            );
        }
    }
}
