//! The theory a convergence study is held to: the expected RMSE slope of each sampler on each kind
//! of integrand, and the band the gate allows around it.

use crate::estimate::integrand::Integrand;
use crate::estimate::integrands::Smoothness;
use crate::sampler::SamplerKind;

/// The expected slope and band of one series, or `None` when it is not held to a rate: the
/// estimator that is biased by design, and the warped lecture estimators for every sampler but
/// the independent one.
pub fn expected_for(sampler: &SamplerKind, f: &Integrand) -> Option<(f64, [f64; 2])> {
    if f.biased_by_design() {
        None
    } else if f.structured() && *sampler != SamplerKind::Independent {
        // Warped lecture estimators are often functions of one coordinate (the polar maps'
        // radius), where 1D-stratifying samplers reach N^-3/2: no 2D rate applies.
        None
    } else {
        expected_slope(sampler, f.smoothness(), f.dims())
    }
}

/// Why a series has no theory band (`None` when it has one): the report lists these series as
/// measured findings with this reason.
pub fn no_rate_reason(sampler: &SamplerKind, f: &Integrand) -> Option<&'static str> {
    if expected_for(sampler, f).is_some() {
        return None;
    }
    use crate::sampler::SobolRandomize as S;
    Some(if f.biased_by_design() {
        "biased by design: the bias check must find it, no rate applies"
    } else if f.structured() {
        "a warped lecture estimator, often a function of one coordinate: no 2D rate applies"
    } else if f.dims() > 2 {
        "Halton's and XOR-Sobol's (log N)^d factors leave no certain rate at these N in 6-8D"
    } else if matches!(sampler, SamplerKind::Sobol { randomize: S::Xor })
        && f.smoothness() == Smoothness::DiagonalStep
    {
        "the diagonal edge y < x lines up with the digital net's digit structure, and an XOR digital shift keeps that alignment: no reliable rate (measured erratic across N ladders)"
    } else {
        "no theory rate for this sampler and integrand"
    })
}

/// The theoretical RMSE slope of a sampler on an integrand of the given smoothness, and the band
/// the gate holds measured slopes to; `None` where theory gives no reliable rate.
///
/// In 2D (N points, h = N^-1/2 the stratum size):
/// - independent, Latin hypercube: N^-1/2 (LHS only removes the additive part of the variance);
/// - jittered: N^-3/4 on discontinuities (sqrt(N) strata are cut, each contributing O(h^2 / N)...
///   summed: O(N^-3/2) variance), N^-1 on smooth integrands (O(h^2) variance per stratum);
/// - Kensler's *correlated* multi-jittering: N^-3/4 on smooth and discontinuous integrands alike,
///   since one sub-cell permutation per column makes a smooth integrand's linear error terms add
///   coherently along each of the sqrt(N) columns (uncorrelated multi-jittering would reach N^-1);
/// - permuted/Owen Halton and XOR-scrambled Sobol: N^-3/4 on discontinuities, about N^-1 on smooth
///   integrands (log factors aside); Owen-scrambled Sobol: N^-3/2 on smooth integrands (Owen 1997;
///   MSE slope about -3), N^-3/4 on discontinuities;
/// - PMJ02 (Owen-scrambled pairs of a (0,2)-sequence): as Owen-Sobol, N^-3/2 smooth, N^-3/4 on
///   discontinuities, N^-1 on the axis-aligned step;
/// - an axis-aligned step is a 1D problem for every sampler that stratifies each coordinate to
///   1/N (LHS, CMJ, Halton, Sobol): N^-1; jittered still sees sqrt(N) cut strata: N^-3/4;
/// - the diagonal step y < x lines up with the digit structure of digital nets, and an XOR digital
///   shift gives no reliable rate there (measured erratic), so it is reported but not held.
///
/// In 6-8 dimensions only independent-like samplers have a certain rate at these N; QMC must beat
/// N^-0.7; PMJ02 (independent shuffled pairs) is held to N^-1/2.
pub fn expected_slope(
    sampler: &SamplerKind,
    smooth: Smoothness,
    dims: usize,
) -> Option<(f64, [f64; 2])> {
    use crate::sampler::{HaltonRandomize as H, SobolRandomize as S};
    use Smoothness::*;
    if dims > 2 {
        // Owen-scrambled nets are never asymptotically worse than plain Monte Carlo (variance at
        // most a constant times sigma^2 / N, Owen 1997) and approach N^-1 or better on smooth
        // integrands; Halton's and XOR-Sobol's (log N)^d factors leave no certain rate at these N
        // (measured: permuted Halton -0.64 on the 8D oscillatory integrand up to N = 16384).
        return match sampler {
            SamplerKind::Independent | SamplerKind::Lhs => Some((-0.5, [-0.62, -0.38])),
            SamplerKind::Sobol { randomize: S::Owen } => Some((-1.0, [-1.6, -0.7])),
            // PMJ02's pairs are independently shuffled and scrambled: Monte Carlo across pairs,
            // so N^-1/2 once cross-pair interactions dominate (never worse: each pair is an
            // Owen-scrambled net); the within-pair stratification removes the pairs' own ANOVA
            // terms, which can steepen the slope before that, hence the wider lower edge.
            SamplerKind::Pmj02 => Some((-0.5, [-0.65, -0.4])),
            _ => None,
        };
    }
    let qmc = matches!(
        sampler,
        SamplerKind::Halton {
            randomize: H::Permute | H::Owen | H::Offset
        } | SamplerKind::Sobol {
            randomize: S::Xor | S::Owen
        }
    );
    let e = match (sampler, smooth) {
        (SamplerKind::Independent, _) => -0.5,
        // PMJ02: an Owen-scrambled (0,2)-sequence (every power-of-two prefix a (0,m,2)-net, nested
        // uniform scrambling): N^-3/2 on smooth integrands like Owen-Sobol (Owen 1997),
        // N^-3/4 on discontinuities, N^-1 on the axis-aligned step (each axis stratified to 1/N).
        (SamplerKind::Pmj02, Smooth) => -1.5,
        (SamplerKind::Pmj02, AxisAlignedStep) => -1.0,
        (SamplerKind::Pmj02, _) => -0.75,
        (SamplerKind::Lhs, AxisAlignedStep) => -1.0,
        (SamplerKind::Lhs, _) => -0.5,
        (SamplerKind::Stratified { .. }, Smooth) => -1.0,
        (SamplerKind::Stratified { .. }, _) => -0.75,
        (SamplerKind::Cmj { .. }, AxisAlignedStep) => -1.0,
        (SamplerKind::Cmj { .. }, _) => -0.75,
        (SamplerKind::Sobol { randomize: S::Xor }, DiagonalStep) => return None,
        (SamplerKind::Sobol { randomize: S::Owen }, Smooth) => -1.5,
        (_, AxisAlignedStep) if qmc => -1.0,
        (_, Smooth) if qmc => -1.0,
        (_, _) if qmc => -0.75,
        _ => return None,
    };
    // Bands: +-0.1 around -0.5 (that rate is exact), +-0.15 around the other rates (which carry
    // log factors and pre-asymptotic terms at these N); Owen-Sobol on smooth integrands is held
    // to [-1.7, -1.3] (flatter than -1.3 means the scrambling is not nested).
    let band = if e == -0.5 {
        [-0.6, -0.4]
    } else if e == -1.5 {
        [-1.7, -1.3]
    } else {
        [e - 0.15, e + 0.15]
    };
    Some((e, band))
}
