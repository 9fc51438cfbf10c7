//! Owen- and XOR-scrambled Sobol held to their exact variances on smooth products (the lecture
//! study's finding that XOR beats Owen on `exponential_6d` is the integrand's and Sobol's, not a
//! scrambling bug), an independent nested uniform scramble held to the same exact variance, and
//! the per-dimension properties the scrambles need: perfect 1D stratification at every power of
//! two, and independent scrambles across dimensions.

use glam::UVec2;
use mcverify::estimate::integrands::HighDim;
use mcverify::rng::mix64;
use mcverify::sampler::{Sampler, Sobol, SobolRandomize, sobol_u32};
use mcverify::study::convergence::scrambles::exponential_product_variances;

/// Bound on |z| of a mean of squared errors against its exact value: 5 standard errors, two-sided
/// false-alarm rate 5.7e-7 per check under the normal approximation of a mean of 512 squared
/// errors (their skewness, about 2.8 for Gaussian errors, shrinks to 0.12 in the mean).
const Z_BOUND: f64 = 5.0;
/// Replicates per MSE: the standard error of an MSE is about `sqrt(2 / 512) = 6 %` of it, so the
/// 5-sigma bound detects a variance 35 % off.
const REPLICATES: u32 = 512;

fn exp2_rates() -> Vec<f64> {
    vec![1.0, 1.5]
}

fn exp6_rates() -> Vec<f64> {
    HighDim::Exponential6.exponential_rates().unwrap()
}

fn product_exponential(c: &[f64], x: &[f64]) -> f64 {
    c.iter().zip(x).map(|(c, x)| -c * x).sum::<f64>().exp()
}

fn integral(c: &[f64]) -> f64 {
    c.iter().map(|&c| -(-c).exp_m1() / c).product()
}

/// `(MSE, z)` of replicate errors against the exact variance `v`: `z = (MSE - v) / se`, with the
/// standard error of the mean of the squared errors estimated from them.
fn mse_z(errors: &[f64], v: f64) -> (f64, f64) {
    let r = errors.len() as f64;
    let sq: Vec<f64> = errors.iter().map(|e| e * e).collect();
    let mse = sq.iter().sum::<f64>() / r;
    let var = sq.iter().map(|s| (s - mse).powi(2)).sum::<f64>() / (r - 1.0);
    (mse, (mse - v) / (var / r).sqrt())
}

/// Errors of the crate's Sobol (as the convergence study draws it: replicate r is pixel (r, 0)).
fn sobol_errors(c: &[f64], n: u32, randomize: SobolRandomize, seed: u64) -> Vec<f64> {
    let d = c.len();
    let exact = integral(c);
    let mut s = Sobol::new(n, randomize, seed).unwrap();
    let mut buf = vec![0.0; n as usize * d];
    (0..REPLICATES)
        .map(|r| {
            s.fill(UVec2::new(r, 0), 0, d as u32, &mut buf);
            buf.chunks_exact(d)
                .map(|x| product_exponential(c, x))
                .sum::<f64>()
                / n as f64
                - exact
        })
        .collect()
}

#[test]
fn owen_and_xor_mses_match_their_exact_variances() {
    // Seeds fixed before the run; 8 checks at 5.7e-7 each (family-wise below 5e-6).
    for (name, c) in [("exp2", exp2_rates()), ("exp6", exp6_rates())] {
        for n in [1u32 << 12, 1 << 14] {
            let (v_owen, v_xor) = exponential_product_variances(&c, n as u64).unwrap();
            for (randomize, v) in [(SobolRandomize::Owen, v_owen), (SobolRandomize::Xor, v_xor)] {
                let e = sobol_errors(&c, n, randomize, 2026);
                let (mse, z) = mse_z(&e, v);
                assert!(
                    z.abs() < Z_BOUND,
                    "{name} N={n} {randomize:?}: MSE {mse:.4e} vs exact {v:.4e} (z {z:.2})"
                );
            }
        }
    }
}

#[test]
fn the_check_tells_owen_from_xor() {
    // Power: XOR's errors against Owen's exact variance (and the reverse) are rejected, so the
    // check above could fail on a scramble whose variance is not the nested uniform one.
    let c = exp6_rates();
    let n = 1u32 << 12;
    let (v_owen, v_xor) = exponential_product_variances(&c, n as u64).unwrap();
    let (_, z) = mse_z(&sobol_errors(&c, n, SobolRandomize::Xor, 2026), v_owen);
    assert!(z < -Z_BOUND, "XOR against Owen's variance: z {z:.2}");
    let (_, z) = mse_z(&sobol_errors(&c, n, SobolRandomize::Owen, 2026), v_xor);
    assert!(z > Z_BOUND, "Owen against XOR's variance: z {z:.2}");
}

/// An independent nested uniform scramble of the 20 leading digits: digit `t`'s flip is one bit of
/// a strong hash of (dimension key, t, the t digits above), a fresh random tree per replicate;
/// the digits below are independent uniform (at `N = 2^12` every point is alone in its depth-12
/// node of every dimension, so that is what nested uniform scrambling gives there).
fn reference_nested(x: u32, key: u64, index: u64) -> f64 {
    const DEEP: u32 = 20;
    let mut y = 0u64;
    for t in 0..DEEP {
        let prefix = if t == 0 { 0 } else { (x >> (32 - t)) as u64 };
        let flip = mix64(mix64(key ^ t as u64) ^ prefix) & 1;
        y = (y << 1) | (((x >> (31 - t)) & 1) as u64 ^ flip);
    }
    let low = mix64(mix64(key ^ 0x006c_6f77) ^ index) >> (64 - (53 - DEEP));
    ((y << (53 - DEEP)) | low) as f64 / (1u64 << 53) as f64
}

#[test]
fn an_independent_nested_uniform_scramble_has_the_exact_variance() {
    // The exact Owen variance does not lean on our hash: a scramble that shares no code with it
    // (random flip tree per node) matches it too. One check at 5.7e-7.
    let c = exp6_rates();
    let n = 1u32 << 12;
    let exact = integral(&c);
    let (v_owen, _) = exponential_product_variances(&c, n as u64).unwrap();
    let mut x = vec![0.0; c.len()];
    let e: Vec<f64> = (0..REPLICATES as u64)
        .map(|r| {
            let keys: Vec<u64> = (0..c.len() as u64)
                .map(|j| mix64(mix64(0x7265_6600 ^ r) ^ j))
                .collect();
            let mut sum = 0.0;
            for i in 0..n {
                for (j, xj) in x.iter_mut().enumerate() {
                    *xj = reference_nested(sobol_u32(j, i), keys[j], i as u64);
                }
                sum += product_exponential(&c, &x);
            }
            sum / n as f64 - exact
        })
        .collect();
    let (mse, z) = mse_z(&e, v_owen);
    assert!(
        z.abs() < Z_BOUND,
        "reference MSE {mse:.4e} vs exact {v_owen:.4e} (z {z:.2})"
    );
}

#[test]
fn the_exact_variances_state_the_finding() {
    // Deterministic (the Sobol direction numbers are fixed): XOR's variance is about a fifth of
    // Owen's on exponential_6d at the lecture study's N = 2^14 (0.207), while in 2D, where the
    // shift's one-dimensional N^-2 terms are its whole variance, Owen is 2600x lower.
    let (o6, x6) = exponential_product_variances(&exp6_rates(), 1 << 14).unwrap();
    assert!(
        (0.15..0.3).contains(&(x6 / o6)),
        "exp6 XOR / Owen {}",
        x6 / o6
    );
    let (o2, x2) = exponential_product_variances(&exp2_rates(), 1 << 14).unwrap();
    assert!(x2 / o2 > 1000.0, "exp2 XOR / Owen {}", x2 / o2);
    // Bad sizes are refused, not computed.
    assert!(exponential_product_variances(&exp2_rates(), 3000).is_none());
    assert!(exponential_product_variances(&[], 1024).is_none());
    assert!(exponential_product_variances(&[f64::NAN], 1024).is_none());
}

#[test]
fn every_dimension_is_stratified_in_one_dimension() {
    // Each of dimensions 0..8 alone puts one point in each of the N intervals [k/N, (k+1)/N) for
    // every N = 2^m, m <= 12 (each 1D projection is a (0, m)-net; scrambling keeps it).
    for randomize in SobolRandomize::ALL {
        for m in 0..=12u32 {
            let n = 1u32 << m;
            let mut s = Sobol::new(n, randomize, 7).unwrap();
            let mut buf = vec![0.0; n as usize * 8];
            for pixel in [UVec2::ZERO, UVec2::new(5, 1)] {
                s.fill(pixel, 0, 8, &mut buf);
                for j in 0..8 {
                    let mut seen = vec![false; n as usize];
                    for p in buf.chunks_exact(8) {
                        let k = (p[j] * n as f64) as usize;
                        assert!(!seen[k], "{randomize:?} N={n} dim {j}: interval {k} twice");
                        seen[k] = true;
                    }
                }
            }
        }
    }
}

#[test]
fn dimension_scrambles_are_independent() {
    // Point 0's value in each dimension is that dimension's scramble of 0 (Owen) or its mask
    // (XOR): uniform, and independent across dimensions when the per-dimension seeds are. Over
    // 4096 replicates the sample correlation of every pair of dimensions 0..8 is within
    // 5 / sqrt(4096) of 0 (normal approximation; 2 x 28 pairs at 5.7e-7 each, 3.2e-5 in all),
    // and the replicates differ.
    const R: u32 = 4096;
    for randomize in [SobolRandomize::Owen, SobolRandomize::Xor] {
        let mut s = Sobol::new(1, randomize, 11).unwrap();
        let mut v = vec![[0.0f64; 8]; R as usize];
        for (r, row) in v.iter_mut().enumerate() {
            s.fill(UVec2::new(r as u32, 0), 0, 8, row);
        }
        for j in 0..8 {
            for k in j + 1..8 {
                let corr =
                    12.0 * v.iter().map(|p| (p[j] - 0.5) * (p[k] - 0.5)).sum::<f64>() / R as f64;
                assert!(
                    corr.abs() * (R as f64).sqrt() < Z_BOUND,
                    "{randomize:?}: dims {j} and {k} correlate ({corr:.4})"
                );
            }
        }
        assert!(v.windows(2).all(|w| w[0] != w[1]), "{randomize:?}");
    }
}
