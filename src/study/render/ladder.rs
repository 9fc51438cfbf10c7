//! The convergence ladder of one (strategy, sampler): images at spp = 1, 2, 4, ..., `max_spp`
//! (each rendered `replicates` times, independently) compared with the reference, the log-log
//! slope of their RMSE, the MSE ratio against the independent sampler, and the grid image.

use super::outcome::{Curve, Point};
use super::{Spec, StudyError};
use crate::render::film::{self, ErrorStats, Image};
use crate::render::integrator::Integrator;
use crate::render::samplers::SamplerName;
use crate::stats::fit::fit_line;

/// What the ladder compares against.
pub(super) struct Target<'a> {
    /// The reference image.
    pub reference: &'a Image,
    /// Its per-pixel variance (subtracted from the squared errors).
    pub variance: &'a Image,
}

/// The curve and grid image of estimator `it` with `sampler`; `image(Some((n, r)))` is
/// replicate r of its image at n spp, `image(None)` its grid image (at `grid_spp`).
pub(super) fn curve(
    spec: &Spec,
    target: &Target,
    it: &Integrator,
    sampler: SamplerName,
    image: &mut dyn FnMut(Option<(u32, u32)>) -> Result<Image, StudyError>,
) -> Result<(Curve, Image), StudyError> {
    let mut points = Vec::new();
    for n in (0..=spec.max_spp.trailing_zeros()).map(|k| 1u32 << k) {
        let mut stats = Vec::with_capacity(spec.replicates as usize);
        for r in 0..spec.replicates {
            let img = image(Some((n, r)))?;
            stats.push(film::error_stats(
                &img,
                target.reference,
                Some(target.variance),
            ));
        }
        let e = mean_of_replicates(&stats);
        points.push(Point {
            spp: n,
            rmse: e.rmse,
            rmse_se: e.rmse_se,
            rel_mse: e.rel_mse,
            rel_mse_se: e.rel_mse_se,
        });
    }
    let fit: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.spp >= spec.fit_from_spp && p.rmse > 0.0)
        .map(|p| ((p.spp as f64).ln(), p.rmse.ln()))
        .collect();
    let (slope, slope_se) = fit_line(&fit).map_or((f64::NAN, f64::NAN), |l| (l.slope, l.slope_se));
    let grid = image(None)?;
    let curve = Curve {
        strategy: it.label(),
        sampler: sampler.as_str().into(),
        points,
        slope,
        slope_se,
        mse_ratio: None,
        grid_image: format!(
            "{}-{}-{}spp.png",
            it.label(),
            sampler.as_str(),
            spec.grid_spp
        ),
    };
    Ok((curve, grid))
}

/// The errors of `R` independent renders of one image: MSE and relative MSE are averaged (each
/// replicate's is unbiased, so their mean is, with variance 1/R of one), RMSE is the root of the
/// mean MSE. Standard errors: replicate r's `se(MSE_r) = 2 RMSE_r se(RMSE_r)` (the delta method of
/// [`film::error_stats`], inverted), so `se(mean MSE) = sqrt(sum se(MSE_r)^2) / R`, and again
/// `se(RMSE) = se(MSE) / (2 RMSE)`. One replicate is returned unchanged.
fn mean_of_replicates(stats: &[ErrorStats]) -> ErrorStats {
    if let [one] = stats {
        return *one;
    }
    let r = stats.len() as f64;
    let mse_se = |e: &ErrorStats| {
        if e.rmse > 0.0 {
            2.0 * e.rmse * e.rmse_se
        } else {
            e.rmse_se * e.rmse_se
        }
    };
    let mse = stats.iter().map(|e| e.rmse * e.rmse).sum::<f64>() / r;
    let se = stats.iter().map(|e| mse_se(e).powi(2)).sum::<f64>().sqrt() / r;
    let rmse = mse.sqrt();
    ErrorStats {
        rmse,
        rmse_se: if rmse > 0.0 {
            se / (2.0 * rmse)
        } else {
            se.sqrt()
        },
        rel_mse: stats.iter().map(|e| e.rel_mse).sum::<f64>() / r,
        rel_mse_se: stats
            .iter()
            .map(|e| e.rel_mse_se.powi(2))
            .sum::<f64>()
            .sqrt()
            / r,
    }
}

/// Set each curve's MSE ratio against the independent sampler's curve of the same strategy at
/// the largest spp, `(RMSE / RMSE_independent)^2` (below 1: the sampler helps). `curves` is in
/// strategy-major order with `samplers` curves per strategy; without an independent curve the
/// ratios stay `None`, and so does the independent curve's own.
pub(super) fn set_mse_ratios(curves: &mut [Curve], samplers: usize) {
    for group in curves.chunks_mut(samplers.max(1)) {
        let base = group
            .iter()
            .find(|c| c.sampler == SamplerName::INDEPENDENT.as_str())
            .and_then(|c| c.points.last())
            .map(|p| p.rmse * p.rmse);
        let Some(base) = base.filter(|b| *b > 0.0) else {
            continue;
        };
        for c in group.iter_mut() {
            if c.sampler != SamplerName::INDEPENDENT.as_str()
                && let Some(p) = c.points.last()
            {
                c.mse_ratio = Some(p.rmse * p.rmse / base);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stats(rmse: f64, rmse_se: f64) -> ErrorStats {
        ErrorStats {
            rmse,
            rmse_se,
            rel_mse: rmse,
            rel_mse_se: rmse_se,
        }
    }

    #[test]
    fn one_replicate_is_unchanged_and_several_average_the_mse() {
        let a = stats(0.3, 0.01);
        assert_eq!(mean_of_replicates(&[a]), a);
        let m = mean_of_replicates(&[stats(0.3, 0.01), stats(0.4, 0.02)]);
        assert!((m.rmse - (0.125f64).sqrt()).abs() < 1e-15);
        // se(MSE) per replicate: 0.006 and 0.016; of the mean: sqrt(0.006^2 + 0.016^2) / 2.
        let se = (0.006f64.powi(2) + 0.016f64.powi(2)).sqrt() / 2.0;
        assert!((m.rmse_se - se / (2.0 * m.rmse)).abs() < 1e-15);
        assert!((m.rel_mse - 0.35).abs() < 1e-15);
    }

    fn curve(sampler: &str, rmse: f64) -> Curve {
        Curve {
            strategy: "s".into(),
            sampler: sampler.into(),
            points: vec![Point {
                spp: 8,
                rmse,
                rmse_se: 0.0,
                rel_mse: 0.0,
                rel_mse_se: 0.0,
            }],
            slope: -0.5,
            slope_se: 0.0,
            mse_ratio: None,
            grid_image: String::new(),
        }
    }

    #[test]
    fn mse_ratios_are_against_the_same_strategys_independent_curve() {
        // Two strategies x (sobol-owen, independent): the base is found wherever it is listed.
        let mut c = vec![
            curve("sobol-owen", 0.1),
            curve("independent", 0.2),
            curve("sobol-owen", 0.3),
            curve("independent", 0.6),
        ];
        set_mse_ratios(&mut c, 2);
        assert_eq!(c[0].mse_ratio, Some(0.25));
        assert_eq!(c[1].mse_ratio, None);
        assert!((c[2].mse_ratio.unwrap() - 0.25).abs() < 1e-15);
        // Without an independent curve there is nothing to compare with.
        let mut c = vec![curve("sobol-owen", 0.1), curve("cmj", 0.2)];
        set_mse_ratios(&mut c, 2);
        assert!(c.iter().all(|c| c.mse_ratio.is_none()));
    }
}
